//! `foothold sim`, `foothold robot`, `foothold viz` and `foothold demo`: the nodes, alone or
//! together in one process as Zenoh peers.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Args;
use foothold_protocol::transport::{NodeRole, TypedPublisher, open_session, wait_for_peers};
use foothold_protocol::{Goal, Keys};
use foothold_robot::controller::{RobotConfig, RobotController};
use foothold_robot::kinematics::QuadrupedModel;
use foothold_sim::{NodeConfig, Pacing};
use foothold_viz::{Logger, RobotModel, Sink, WebOptions};

use crate::NetworkArgs;
use crate::run::{Planner, StateSourceArg, TrialArgs, scenario_goal, simulation};

#[derive(Args, Debug, Clone)]
pub struct SimArgs {
    /// Scenario: a shipped name or a TOML file.
    #[arg(long, default_value = "stairs-2")]
    scenario: String,
    /// Ground friction (overrides the scenario's).
    #[arg(long)]
    friction: Option<f64>,
    /// Random seed (overrides the scenario's).
    #[arg(long)]
    seed: Option<u64>,
    /// The robot's URDF (default: the bundled canine).
    #[arg(long, value_name = "FILE.urdf")]
    robot: Option<PathBuf>,
    /// Step at wall-clock pace with the newest command, instead of lockstep on sim time.
    #[arg(long)]
    free_run: bool,
    /// Stop after this much sim time, s (default: run until killed).
    #[arg(long)]
    duration: Option<f64>,
}

#[derive(Args, Debug, Clone)]
pub struct RobotArgs {
    /// The robot's URDF (default: the bundled canine).
    #[arg(long, value_name = "FILE.urdf")]
    robot: Option<PathBuf>,
    /// Ground friction the planners and the MPC assume.
    #[arg(long, default_value_t = 0.4)]
    friction: f64,
    /// Footstep and body-pose planner.
    #[arg(long, value_enum, default_value_t = Planner::FrictionAware)]
    planner: Planner,
    /// Where the body state comes from.
    #[arg(long, value_enum, default_value_t = StateSourceArg::Estimator)]
    state_source: StateSourceArg,
    /// Stop after this many wall seconds (default: run until killed).
    #[arg(long)]
    duration: Option<f64>,
}

#[derive(Args, Debug, Clone)]
pub struct VizArgs {
    /// Stream to a running Rerun viewer (`rerun`), optionally at this gRPC URL.
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = "")]
    connect: Option<String>,
    /// Serve the web viewer from this process and print its URL.
    #[arg(long)]
    serve_web: bool,
    /// Write a headless .rrd recording.
    #[arg(long, value_name = "FILE")]
    save: Option<PathBuf>,
    /// Address the web viewer binds (0.0.0.0 to reach it from other machines).
    #[arg(long, default_value = "127.0.0.1")]
    bind: String,
    /// Host name browsers use to reach this machine (for the printed URL).
    #[arg(long, default_value = "localhost")]
    public_host: String,
    /// HTTP port of the web viewer.
    #[arg(long, default_value_t = 9090)]
    web_port: u16,
    /// gRPC port the web viewer reads from.
    #[arg(long, default_value_t = 9876)]
    grpc_port: u16,
    /// URDF to draw the robot from (default: the bundled canine).
    #[arg(long, value_name = "FILE.urdf")]
    robot: Option<PathBuf>,
    /// Stop after this many wall seconds (default: run until killed).
    #[arg(long)]
    duration: Option<f64>,
}

impl VizArgs {
    fn sink(&self) -> Sink {
        if let Some(path) = &self.save {
            Sink::Save { path: path.clone() }
        } else if let Some(url) = &self.connect {
            Sink::Connect {
                url: (!url.is_empty()).then(|| url.clone()),
            }
        } else {
            Sink::ServeWeb(WebOptions {
                bind_ip: self.bind.clone(),
                public_host: self.public_host.clone(),
                web_port: self.web_port,
                grpc_port: self.grpc_port,
                ..WebOptions::default()
            })
        }
    }

    fn model(&self) -> anyhow::Result<RobotModel> {
        Ok(match &self.robot {
            Some(path) => RobotModel::from_file(path)?,
            None => RobotModel::from_urdf_str(foothold_robot::kinematics::CANINE_URDF)?,
        })
    }
}

#[derive(clap::Parser, Debug)]
pub struct DemoArgs {
    /// Scenario: a shipped name or a TOML file.
    #[arg(long, default_value = "stairs-2")]
    scenario: String,
    /// Ground friction (overrides the scenario's).
    #[arg(long, default_value_t = 0.2)]
    friction: f64,
    /// Random seed (overrides the scenario's).
    #[arg(long)]
    seed: Option<u64>,
    /// Footstep and body-pose planner.
    #[arg(long, value_enum, default_value_t = Planner::FrictionAware)]
    planner: Planner,
    /// Where the robot's body state comes from.
    #[arg(long, value_enum, default_value_t = StateSourceArg::Estimator)]
    state_source: StateSourceArg,
    /// The robot's URDF (default: the bundled canine).
    #[arg(long, value_name = "FILE.urdf")]
    robot: Option<PathBuf>,
    /// No viewer: only record (needs --save).
    #[arg(long)]
    headless: bool,
    /// Write a .rrd recording instead of serving the web viewer.
    #[arg(long, value_name = "FILE")]
    save: Option<PathBuf>,
    /// Stop after this many wall seconds (default: run until killed).
    #[arg(long)]
    duration: Option<f64>,
    /// HTTP port of the web viewer.
    #[arg(long, default_value_t = 9090)]
    web_port: u16,
    /// gRPC port the web viewer reads from.
    #[arg(long, default_value_t = 9876)]
    grpc_port: u16,
}

impl DemoArgs {
    fn trial(&self) -> TrialArgs {
        TrialArgs {
            scenario: self.scenario.clone(),
            friction: Some(self.friction),
            seed: self.seed,
            planner: self.planner,
            state_source: self.state_source,
            robot: self.robot.clone(),
        }
    }
}

fn deadline(seconds: Option<f64>) -> anyhow::Result<Option<Instant>> {
    match seconds {
        None => Ok(None),
        Some(s) if s.is_finite() && s > 0.0 => {
            Ok(Some(Instant::now() + Duration::from_secs_f64(s)))
        }
        Some(s) => anyhow::bail!("--duration must be a positive number of seconds, got {s}"),
    }
}

pub fn sim(args: &SimArgs, network: &NetworkArgs) -> anyhow::Result<ExitCode> {
    let (_, mut sim) = simulation(
        &args.scenario,
        args.friction,
        args.seed,
        args.robot.as_ref(),
    )?;
    let node = NodeConfig {
        robot_name: network.robot_name.clone(),
        zenoh: network.zenoh(),
        pacing: if args.free_run {
            Pacing::RealTime
        } else {
            NodeConfig::default().pacing
        },
        duration_s: args.duration,
        ..NodeConfig::default()
    };
    let stop = AtomicBool::new(false);
    let report = foothold_sim::run_node(&mut sim, &node, &stop)?;
    eprintln!("sim node stopped: {report:?}");
    Ok(ExitCode::SUCCESS)
}

fn build_robot(urdf: Option<&PathBuf>, config: RobotConfig) -> anyhow::Result<RobotController> {
    let model = match urdf {
        Some(path) => QuadrupedModel::from_urdf_path(path),
        None => QuadrupedModel::canine(),
    }
    .context("reading the robot's URDF")?;
    Ok(RobotController::new(model, config)?)
}

pub fn robot(args: &RobotArgs, network: &NetworkArgs) -> anyhow::Result<ExitCode> {
    let config = RobotConfig {
        mu: args.friction,
        state_source: args.state_source.into(),
        ..RobotConfig::default()
    }
    .with_planner(args.planner.into());
    let mut controller = build_robot(args.robot.as_ref(), config)?;
    let keys = Keys::new(&network.robot_name)?;
    let session = open_session(NodeRole::Robot, &network.zenoh())?;
    tracing::info!(prefix = keys.prefix(), "robot node up");
    let stop = AtomicBool::new(false);
    let report = foothold_robot::node::run(
        &session,
        &keys,
        &mut controller,
        &stop,
        deadline(args.duration)?,
    )?;
    eprintln!("robot node stopped: {report:?}");
    Ok(ExitCode::SUCCESS)
}

fn run_viz(
    sink: &Sink,
    model: RobotModel,
    session: &zenoh::Session,
    keys: &Keys,
    stop: &AtomicBool,
    until: Option<Instant>,
) -> anyhow::Result<foothold_viz::BridgeStats> {
    let recording = foothold_viz::sink::open(sink)?;
    if let Some(url) = &recording.viewer_url {
        println!("web viewer: {url}");
    }
    foothold_viz::send_default_blueprint(&recording.stream)?;
    let mut logger = Logger::new(recording.stream.clone(), Some(model));
    logger.log_static_scene()?;
    let stats = foothold_viz::bridge::run(session, keys, &mut logger, stop, until)?;
    recording.stream.flush_blocking()?;
    Ok(stats)
}

pub fn viz(args: &VizArgs, network: &NetworkArgs) -> anyhow::Result<ExitCode> {
    let keys = Keys::new(&network.robot_name)?;
    let session = open_session(NodeRole::Viz, &network.zenoh())?;
    let stop = AtomicBool::new(false);
    let stats = run_viz(
        &args.sink(),
        args.model()?,
        &session,
        &keys,
        &stop,
        deadline(args.duration)?,
    )?;
    eprintln!("viz stopped: {stats:?}");
    Ok(ExitCode::SUCCESS)
}

/// The robot node on its own Zenoh session and thread, until `stop` is set.
pub fn spawn_robot_node(
    mut controller: RobotController,
    keys: &Keys,
    options: &foothold_protocol::transport::ZenohOptions,
    stop: &Arc<AtomicBool>,
) -> anyhow::Result<
    std::thread::JoinHandle<
        Result<foothold_robot::node::RobotNodeReport, foothold_robot::node::RobotNodeError>,
    >,
> {
    let session = open_session(NodeRole::Robot, options)?;
    let (keys, stop) = (keys.clone(), stop.clone());
    Ok(std::thread::Builder::new()
        .name("robot".into())
        .spawn(move || foothold_robot::node::run(&session, &keys, &mut controller, &stop, None))?)
}

pub fn demo(args: &DemoArgs, network: &NetworkArgs) -> anyhow::Result<ExitCode> {
    if args.headless && args.save.is_none() {
        anyhow::bail!("--headless needs --save FILE.rrd (there is no viewer to show it)");
    }
    let trial = args.trial().build()?;
    let keys = Keys::new(&network.robot_name)?;
    let options = network.zenoh();
    let stop = Arc::new(AtomicBool::new(false));
    let until = deadline(args.duration)?;

    // Robot node.
    let robot = spawn_robot_node(trial.robot, &keys, &options, &stop)?;

    // Viewer bridge.
    let viz_session = open_session(NodeRole::Viz, &options)?;
    let sink = match &args.save {
        Some(path) => Sink::Save { path: path.clone() },
        None => Sink::ServeWeb(WebOptions {
            web_port: args.web_port,
            grpc_port: args.grpc_port,
            ..WebOptions::default()
        }),
    };
    let model = match &args.robot {
        Some(path) => RobotModel::from_file(path)?,
        None => RobotModel::from_urdf_str(foothold_robot::kinematics::CANINE_URDF)?,
    };
    let (viz_keys, viz_stop) = (keys.clone(), stop.clone());
    let viz = std::thread::Builder::new()
        .name("viz".into())
        .spawn(move || run_viz(&sink, model, &viz_session, &viz_keys, &viz_stop, None))?;

    // Simulator node.
    let mut sim = trial.sim;
    let sim_config = NodeConfig {
        robot_name: network.robot_name.clone(),
        zenoh: options.clone(),
        ..NodeConfig::default()
    };
    let sim_stop = stop.clone();
    let sim_thread = std::thread::Builder::new()
        .name("sim".into())
        .spawn(move || foothold_sim::run_node(&mut sim, &sim_config, &sim_stop))?;

    // Send the scenario's goal, as any client would.
    let client = open_session(NodeRole::Client, &options)?;
    let goal_publisher = TypedPublisher::<Goal>::new(&client, keys.goal())?;
    if goal_publisher.wait_for_subscriber(Duration::from_secs(10)) {
        wait_for_peers(&client, 3, Duration::from_secs(5));
        goal_publisher.put(&scenario_goal(&trial.scenario))?;
        tracing::info!(
            "goal sent: ({}, {})",
            trial.scenario.goal.x_m,
            trial.scenario.goal.y_m
        );
    } else {
        tracing::warn!("the robot node did not come up: no goal sent");
    }

    // Progress: a spinner on a terminal, a plain log line every 5 s otherwise.
    let interactive = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let bar = indicatif::ProgressBar::new_spinner();
    if let Some(t) = until {
        let mut next_line = Instant::now();
        while Instant::now() < t && !sim_thread.is_finished() {
            let left_s = (t - Instant::now()).as_secs_f64();
            if interactive {
                bar.set_message(format!("running, {left_s:.0} s left"));
                bar.tick();
            } else if Instant::now() >= next_line {
                tracing::info!("demo running, {left_s:.0} s left");
                next_line += Duration::from_secs(5);
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    } else {
        let _ = sim_thread.join();
        return Ok(ExitCode::SUCCESS);
    }
    bar.finish_and_clear();
    stop.store(true, Ordering::Relaxed);
    let sim_report = sim_thread
        .join()
        .map_err(|_| anyhow::anyhow!("the sim thread panicked"))??;
    let robot_report = robot
        .join()
        .map_err(|_| anyhow::anyhow!("the robot thread panicked"))??;
    let viz_stats = viz
        .join()
        .map_err(|_| anyhow::anyhow!("the viz thread panicked"))??;
    eprintln!("demo done: sim {sim_report:?}\n  robot {robot_report:?}\n  viz {viz_stats:?}");
    Ok(ExitCode::SUCCESS)
}

impl From<Planner> for foothold_robot::controller::PlannerKind {
    fn from(p: Planner) -> Self {
        match p {
            Planner::FrictionAware => Self::FrictionAware,
            Planner::Baseline => Self::Baseline,
        }
    }
}

impl From<StateSourceArg> for foothold_robot::controller::StateSourceKind {
    fn from(s: StateSourceArg) -> Self {
        match s {
            StateSourceArg::Estimator => Self::Estimator,
            StateSourceArg::GroundTruth => Self::GroundTruth,
        }
    }
}
