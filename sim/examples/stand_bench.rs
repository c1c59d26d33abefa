//! The simulator benchmark without the CLI: `cargo run --release -p foothold-sim --example
//! stand_bench [-- ROBOT.urdf]` prints the report (the full robot standing on Stairs II with
//! depth sensing, one core, 1 ms step).

use std::process::ExitCode;

use foothold_sim::SimBenchConfig;

fn main() -> ExitCode {
    let mut config = SimBenchConfig::default();
    config.sim.robot.urdf_path = std::env::args().nth(1).map(Into::into);
    match foothold_sim::bench::run(&config) {
        Ok(report) => {
            println!("{report:#?}");
            ExitCode::SUCCESS
        }
        Err(err) => {
            eprintln!("error: {err}");
            ExitCode::FAILURE
        }
    }
}
