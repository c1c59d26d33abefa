//! `foothold`: the one command-line program. It only parses arguments and composes the crates:
//! the algorithms live in `foothold-robot`, the physics in `foothold-sim`, the viewer bridge in
//! `foothold-viz`, the messages in `foothold-protocol`.

mod bench;
mod goal;
mod latency;
mod nodes;
mod run;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};
use foothold_protocol::transport::{DEFAULT_PORT_BASE, ZenohOptions};

/// Friction-aware perceptive locomotion for quadrupeds: perception, planning, MPC, a rapier3d
/// simulator and a Rerun viewer, connected over Zenoh.
#[derive(Parser, Debug)]
#[command(name = "foothold", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    network: NetworkArgs,
}

/// How the nodes reach each other.
#[derive(Args, Debug, Clone)]
struct NetworkArgs {
    /// A Zenoh JSON5 config file (e.g. to join a `zenohd` router or another machine). Without
    /// it, nodes are peers on loopback (no multicast).
    #[arg(long, global = true, value_name = "FILE")]
    zenoh_config: Option<PathBuf>,
    /// First loopback port of the default peer mesh: robot listens on it, sim on +1, viz on +2.
    #[arg(long, global = true, default_value_t = DEFAULT_PORT_BASE)]
    port_base: u16,
    /// The robot's name in key expressions (`foothold/<name>/...`).
    #[arg(long, global = true, default_value = "default")]
    robot_name: String,
}

impl NetworkArgs {
    fn zenoh(&self) -> ZenohOptions {
        ZenohOptions {
            config_file: self.zenoh_config.clone(),
            port_base: self.port_base,
        }
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Simulator, robot and viewer in one process, as Zenoh peers (the default command):
    /// Stairs II at friction 0.2, served to a web viewer.
    Demo(nodes::DemoArgs),
    /// The simulator node: physics, sensors and ground truth over Zenoh.
    Sim(nodes::SimArgs),
    /// The robot node: perception, planning and control over Zenoh.
    Robot(nodes::RobotArgs),
    /// The viewer bridge: everything on Zenoh into Rerun (live, web, or .rrd).
    Viz(nodes::VizArgs),
    /// Send a goal to the robot and wait for its acknowledgement.
    Goal(goal::GoalArgs),
    /// One trial in process (simulator and robot in lockstep) and its result.
    Run(run::RunArgs),
    /// Benchmarks; `--json` prints a machine-readable report.
    Bench(BenchArgs),
}

#[derive(Args, Debug)]
struct BenchArgs {
    /// What to benchmark.
    target: BenchTarget,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(ValueEnum, Clone, Copy, Debug)]
enum BenchTarget {
    /// The terrain perception pipeline, paper-sized and large maps.
    Perception,
    /// The MPC solve, horizon 10, four legs, friction cones.
    Mpc,
    /// The simulator: full robot on Stairs II with depth sensing.
    Sim,
    /// Cloud-to-height-map latency through Zenoh over loopback, 200 frames.
    Latency,
    /// Footstep + body-pose planning per keyframe on a Stairs II map.
    Planning,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info,zenoh=warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    let command = match cli.command {
        Some(command) => command,
        None => Command::Demo(<nodes::DemoArgs as Parser>::parse_from(["demo"])),
    };
    let result = match command {
        Command::Demo(args) => nodes::demo(&args, &cli.network),
        Command::Sim(args) => nodes::sim(&args, &cli.network),
        Command::Robot(args) => nodes::robot(&args, &cli.network),
        Command::Viz(args) => nodes::viz(&args, &cli.network),
        Command::Goal(args) => goal::run(&args, &cli.network),
        Command::Bench(args) => bench::run(args.target, args.json, &cli.network),
        Command::Run(args) => run::run(&args),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}
