//! In-process lockstep trials: a [`Controller`] and the simulation, tick by tick, until the
//! goal, a fall or the time limit. Fast and deterministic: no network, no wall clock.

use foothold_protocol::Controller;
use serde::Serialize;

use crate::world::Simulation;

/// How a trial ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum TrialOutcome {
    /// The trunk came within the goal tolerance.
    ReachedGoal,
    /// The fall detector fired.
    Fell,
    /// The scenario's time limit passed.
    TimedOut,
}

/// The result of one trial.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrialResult {
    /// Scenario name.
    pub scenario: String,
    /// Friction coefficient.
    pub mu: f64,
    /// Seed.
    pub seed: u64,
    /// How it ended.
    pub outcome: TrialOutcome,
    /// The goal was reached (before any fall).
    pub reached_goal: bool,
    /// The robot fell.
    pub fell: bool,
    /// Sim time at the end, s.
    pub time_s: f64,
    /// Progress towards the goal divided by time, m/s.
    pub avg_speed_mps: f64,
    /// Largest foot slip before any fall, m.
    pub max_slip_m: f64,
    /// Horizontal distance from the trunk to the goal at the end, m.
    pub distance_to_goal_m: f64,
    /// Commands the simulator refused (bad names or values); the previous one was held.
    pub rejected_commands: u64,
}

/// Runs `controller` on `sim` until the goal is reached, the robot falls, or the scenario's
/// time limit passes.
pub fn run_trial(sim: &mut Simulation, controller: &mut dyn Controller) -> TrialResult {
    let time_limit_s = sim.scenario().time_limit_s;
    let tolerance_m = sim.scenario().goal.tolerance_m;
    let outcome = loop {
        let truth = sim.ground_truth();
        if truth.fallen {
            break TrialOutcome::Fell;
        }
        if truth.distance_to_goal_m <= tolerance_m {
            break TrialOutcome::ReachedGoal;
        }
        if sim.sim_time_s() >= time_limit_s {
            break TrialOutcome::TimedOut;
        }
        // A refused command is counted by the simulation and the previous one is held.
        let _ = sim.step_with(controller);
    };
    let truth = sim.ground_truth();
    let time_s = sim.sim_time_s();
    TrialResult {
        scenario: sim.scenario().name.clone(),
        mu: sim.scenario().friction.mu,
        seed: sim.scenario().seed,
        outcome,
        reached_goal: outcome == TrialOutcome::ReachedGoal,
        fell: outcome == TrialOutcome::Fell,
        time_s,
        avg_speed_mps: if time_s > 0.0 {
            sim.progress_m() / time_s
        } else {
            0.0
        },
        max_slip_m: truth.max_slip_m,
        distance_to_goal_m: truth.distance_to_goal_m,
        rejected_commands: sim.rejected_commands(),
    }
}
