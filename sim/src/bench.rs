//! `foothold bench sim`: the full robot standing on a scenario (Stairs II by default) with depth
//! sensing, on one core, and where the time of a step goes.

use std::time::Instant;

use serde::Serialize;

use crate::SimError;
use crate::config::SimConfig;
use crate::scenario::Scenario;
use crate::world::{Simulation, StageTimes};

/// What to benchmark.
#[derive(Clone, Debug, PartialEq)]
pub struct SimBenchConfig {
    /// Builtin scenario name or scenario file. Default `stairs-2`.
    pub scenario: String,
    /// Simulated time measured, s. Default 10.
    pub sim_seconds: f64,
    /// Simulated time run before measuring (the robot settles), s. Default 0.5.
    pub warmup_s: f64,
    /// Simulator settings (robot, physics step, sensors). Default [`SimConfig::default`].
    pub sim: SimConfig,
}

impl Default for SimBenchConfig {
    fn default() -> Self {
        SimBenchConfig {
            scenario: "stairs-2".to_owned(),
            sim_seconds: 10.0,
            warmup_s: 0.5,
            sim: SimConfig::default(),
        }
    }
}

/// The result, serialisable as JSON.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimBenchReport {
    /// Scenario name.
    pub scenario: String,
    /// Robot name.
    pub robot: String,
    /// Physics step, s.
    pub dt_s: f64,
    /// Control tick, s.
    pub control_period_s: f64,
    /// Simulated seconds measured.
    pub sim_seconds: f64,
    /// Wall seconds they took.
    pub wall_seconds: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// Wall time per physics step, everything included (sensors, truth, control), ms.
    pub ms_per_step: f64,
    /// rapier's step, per physics step, ms.
    pub physics_ms_per_step: f64,
    /// Torque computation and application, per physics step, ms.
    pub actuation_ms_per_step: f64,
    /// Depth ray casting, per scan, ms.
    pub depth_ms_per_scan: f64,
    /// Depth ray casting, averaged per physics step, ms.
    pub depth_ms_per_step: f64,
    /// IMU and encoders, averaged per physics step, ms.
    pub proprioception_ms_per_step: f64,
    /// Ground truth, averaged per physics step, ms.
    pub ground_truth_ms_per_step: f64,
    /// The stand controller and the rest of the loop, averaged per physics step, ms.
    pub control_ms_per_step: f64,
    /// Rays per depth scan.
    pub rays_per_scan: usize,
    /// Depth scans per simulated second.
    pub scans_per_sim_second: f64,
    /// Physics steps measured.
    pub steps: u64,
    /// The robot was still standing at the end (a sanity check of what was measured).
    pub still_standing: bool,
}

fn ms(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1.0e3
}

/// Runs the benchmark on the calling thread.
pub fn run(config: &SimBenchConfig) -> Result<SimBenchReport, SimError> {
    let scenario = Scenario::builtin_or_load(&config.scenario)?;
    let mut sim = Simulation::new(&scenario, &config.sim)?;
    let mut stand = sim.stand_controller();
    while sim.sim_time_s() < config.warmup_s {
        let _ = sim.step_with(&mut stand);
    }
    let before: StageTimes = sim.stage_times();
    let t_start = sim.sim_time_s();
    let wall = Instant::now();
    while sim.sim_time_s() < t_start + config.sim_seconds {
        let _ = sim.step_with(&mut stand);
    }
    let wall_seconds = wall.elapsed().as_secs_f64();
    let after = sim.stage_times();
    let sim_seconds = sim.sim_time_s() - t_start;
    let steps = after.steps - before.steps;
    let scans = after.scans - before.scans;
    let per_step = |d: std::time::Duration| ms(d) / steps.max(1) as f64;
    let physics = after.physics - before.physics;
    let actuation = after.actuation - before.actuation;
    let depth = after.depth - before.depth;
    let proprio = after.proprioception - before.proprioception;
    let truth = after.ground_truth - before.ground_truth;
    let accounted = physics + actuation + depth + proprio + truth;
    let control_ms = (wall_seconds * 1.0e3 - ms(accounted)).max(0.0);
    Ok(SimBenchReport {
        scenario: scenario.name.clone(),
        robot: sim.model().name.clone(),
        dt_s: config.sim.physics.dt_s,
        control_period_s: config.sim.control_period_s,
        sim_seconds,
        wall_seconds,
        real_time_factor: sim_seconds / wall_seconds.max(1.0e-9),
        ms_per_step: wall_seconds * 1.0e3 / steps.max(1) as f64,
        physics_ms_per_step: per_step(physics),
        actuation_ms_per_step: per_step(actuation),
        depth_ms_per_scan: ms(depth) / scans.max(1) as f64,
        depth_ms_per_step: per_step(depth),
        proprioception_ms_per_step: per_step(proprio),
        ground_truth_ms_per_step: per_step(truth),
        control_ms_per_step: control_ms / steps.max(1) as f64,
        rays_per_scan: sim.rays_per_scan(),
        scans_per_sim_second: scans as f64 / sim_seconds.max(1.0e-9),
        steps,
        still_standing: !sim.ground_truth().fallen,
    })
}
