//! `foothold bench <perception|mpc|sim> [--json]`.

use std::process::ExitCode;

use foothold_robot::benchmarks;
use serde::Serialize;

use crate::BenchTarget;

fn print<T: Serialize + std::fmt::Debug>(report: &T, json: bool) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(report)?);
    } else {
        println!("{report:#?}");
    }
    Ok(())
}

pub fn run(
    target: BenchTarget,
    json: bool,
    network: &crate::NetworkArgs,
) -> anyhow::Result<ExitCode> {
    eprintln!(
        "benchmark {target:?}: one thread, release build; figures depend on this machine and its load"
    );
    match target {
        BenchTarget::Perception => {
            let report = benchmarks::perception::run(
                &benchmarks::perception::PerceptionBenchConfig::default(),
            )?;
            print(&report, json)?;
        }
        BenchTarget::Mpc => print(&benchmarks::mpc::run(1000), json)?,
        BenchTarget::Planning => {
            let keyframes = 2000;
            print(&benchmarks::planning::run(keyframes)?, json)?
        }
        BenchTarget::Latency => print(&crate::latency::run(200, network.port_base)?, json)?,
        BenchTarget::Sim => {
            let report = foothold_sim::bench::run(&foothold_sim::SimBenchConfig::default())?;
            print(&report, json)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
