//! `foothold bench <perception|mpc|sim> [--json]`.

use std::process::ExitCode;

use crate::BenchTarget;

pub fn run(target: BenchTarget, _json: bool) -> anyhow::Result<ExitCode> {
    anyhow::bail!("benchmark {target:?} is not implemented yet in this build")
}
