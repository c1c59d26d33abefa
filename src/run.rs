//! `foothold run`: one trial in process, simulator and robot in lockstep.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Args, ValueEnum};
use foothold_protocol::{Controller, Goal, Header, Stamp, frames};
use foothold_robot::controller::{PlannerKind, RobotConfig, RobotController, StateSourceKind};
use foothold_robot::kinematics::QuadrupedModel;
use foothold_sim::{Scenario, SimConfig, Simulation};
use serde::Serialize;

#[derive(Args, Debug, Clone)]
pub struct TrialArgs {
    /// Scenario: a shipped name (flat, stairs-1, stairs-2, stones, gap, uneven) or a TOML file.
    #[arg(long, default_value = "flat")]
    pub scenario: String,
    /// Ground friction coefficient (overrides the scenario's).
    #[arg(long)]
    pub friction: Option<f64>,
    /// Random seed (overrides the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Footstep and body-pose planner.
    #[arg(long, value_enum, default_value_t = Planner::FrictionAware)]
    pub planner: Planner,
    /// Where the robot's body state comes from.
    #[arg(long, value_enum, default_value_t = StateSourceArg::Estimator)]
    pub state_source: StateSourceArg,
    /// The robot's URDF (default: the bundled canine).
    #[arg(long, value_name = "FILE.urdf")]
    pub robot: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub trial: TrialArgs,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Planner {
    /// The method: friction in footstep and body-pose planning.
    FrictionAware,
    /// The same stack without friction in the planners.
    Baseline,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateSourceArg {
    /// Kalman filter on IMU, encoders and leg kinematics.
    Estimator,
    /// The simulator's ground truth (ablation).
    GroundTruth,
}

/// Everything a trial needs, built from the arguments.
pub struct Trial {
    pub scenario: Scenario,
    pub sim: Simulation,
    pub robot: RobotController,
}

/// The scenario `name_or_path` with friction and seed overridden where given, and the
/// simulation of it with the robot from `urdf` (the bundled canine by default).
pub fn simulation(
    name_or_path: &str,
    friction: Option<f64>,
    seed: Option<u64>,
    urdf: Option<&PathBuf>,
) -> anyhow::Result<(Scenario, Simulation)> {
    let mut scenario = Scenario::builtin_or_load(name_or_path)?;
    if let Some(mu) = friction {
        scenario = scenario.with_friction(mu)?;
    }
    if let Some(seed) = seed {
        scenario.seed = seed;
    }
    let mut config = SimConfig::default();
    config.robot.urdf_path = urdf.cloned();
    let sim = Simulation::new(&scenario, &config)?;
    Ok((scenario, sim))
}

impl TrialArgs {
    pub fn build(&self) -> anyhow::Result<Trial> {
        let (scenario, sim) = simulation(
            &self.scenario,
            self.friction,
            self.seed,
            self.robot.as_ref(),
        )?;
        let model = match &self.robot {
            Some(path) => QuadrupedModel::from_urdf_path(path),
            None => QuadrupedModel::canine(),
        }
        .context("reading the robot's URDF for its kinematics")?;
        let planner = match self.planner {
            Planner::FrictionAware => PlannerKind::FrictionAware,
            Planner::Baseline => PlannerKind::Baseline,
        };
        let config = RobotConfig {
            mu: scenario.friction.mu,
            state_source: match self.state_source {
                StateSourceArg::Estimator => StateSourceKind::Estimator,
                StateSourceArg::GroundTruth => StateSourceKind::GroundTruth,
            },
            ..RobotConfig::default()
        }
        .with_planner(planner);
        let robot = RobotController::new(model, config)?;
        Ok(Trial {
            scenario,
            sim,
            robot,
        })
    }
}

/// The goal of a scenario as a message.
pub fn scenario_goal(scenario: &Scenario) -> Goal {
    Goal {
        header: Header::new(Stamp::sim_from_secs(0.0), frames::WORLD, 0),
        id: 1,
        x_m: scenario.goal.x_m,
        y_m: scenario.goal.y_m,
        yaw_rad: None,
    }
}

#[derive(Serialize)]
struct RunReport {
    #[serde(flatten)]
    trial: foothold_sim::TrialResult,
    planner: &'static str,
    state_source: &'static str,
    mpc_solve_ms: Percentiles,
    keyframes: u64,
    mpc_fallbacks: u64,
    /// Distance between the robot's body estimate and the true body position at the end, m.
    final_state_error_m: Option<f64>,
    wall_s: f64,
}

#[derive(Serialize)]
struct Percentiles {
    median: Option<f64>,
    p99: Option<f64>,
}

pub fn run(args: &RunArgs) -> anyhow::Result<ExitCode> {
    let Trial {
        scenario,
        mut sim,
        mut robot,
    } = args.trial.build()?;
    // The goal reaches the robot as a message, exactly as over Zenoh.
    let first = sim.control_input();
    let _ = robot.control(&first);
    let ack = robot.handle_goal(Ok(scenario_goal(&scenario)));
    if let Some(Err(why)) = &ack.result {
        anyhow::bail!("the robot refused the scenario's goal: {why}");
    }
    let start = std::time::Instant::now();
    let result = foothold_sim::run_trial(&mut sim, &mut robot);
    let truth = sim.ground_truth().world_from_body.translation_m;
    let final_state_error_m = robot.body_state().map(|body| {
        let p = body.world_from_body.translation.vector;
        ((p.x - truth[0]).powi(2) + (p.y - truth[1]).powi(2) + (p.z - truth[2]).powi(2)).sqrt()
    });
    let mut solves = robot.solve_times_ms().to_vec();
    solves.sort_by(f64::total_cmp);
    let pct = |p: f64| {
        (!solves.is_empty()).then(|| solves[((solves.len() - 1) as f64 * p).round() as usize])
    };
    let report = RunReport {
        planner: match args.trial.planner {
            Planner::FrictionAware => "friction-aware",
            Planner::Baseline => "baseline",
        },
        state_source: match args.trial.state_source {
            StateSourceArg::Estimator => "estimator",
            StateSourceArg::GroundTruth => "ground-truth",
        },
        mpc_solve_ms: Percentiles {
            median: pct(0.5),
            p99: pct(0.99),
        },
        keyframes: robot.counters.keyframes,
        mpc_fallbacks: robot.counters.mpc_fallbacks,
        final_state_error_m,
        wall_s: start.elapsed().as_secs_f64(),
        trial: result,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        let t = &report.trial;
        println!(
            "{} mu={} seed={} planner={}: {:?} after {:.1} s, {:.3} m/s, max slip {:.3} m, {:.3} m to goal ({} keyframes, {:.1} s wall)",
            t.scenario,
            t.mu,
            t.seed,
            report.planner,
            t.outcome,
            t.time_s,
            t.avg_speed_mps,
            t.max_slip_m,
            t.distance_to_goal_m,
            report.keyframes,
            report.wall_s
        );
    }
    Ok(if report.trial.reached_goal {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(4)
    })
}
