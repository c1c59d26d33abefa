//! Trials in lockstep, and every shipped scenario spawning the robot standing.
#![allow(clippy::unwrap_used)]

use foothold_sim::{Scenario, SimConfig, Simulation, TrialOutcome, run_trial};

#[test]
fn every_shipped_scenario_spawns_the_robot_standing_on_its_four_feet() {
    for name in Scenario::builtin_names() {
        let scenario = Scenario::builtin(name).unwrap();
        let mut sim = Simulation::new(&scenario, &SimConfig::default()).unwrap();
        let mut stand = sim.stand_controller();
        while sim.sim_time_s() < 2.0 {
            sim.step_with(&mut stand).unwrap();
        }
        let truth = sim.ground_truth();
        assert!(!truth.fallen, "{name}: fell ({:?})", sim.fall_reason());
        assert_eq!(truth.contacts, [true; 4], "{name}");
        // The spawn drop is 5 mm: the trunk ends within a couple of centimetres of where it
        // started, at the start pose.
        let [x, y, _] = truth.world_from_body.translation_m;
        assert!((x - scenario.start.x_m).abs() < 0.03 && (y - scenario.start.y_m).abs() < 0.03);
    }
}

#[test]
fn standing_still_times_out_without_falling_and_reports_no_progress() {
    let mut scenario = Scenario::builtin("flat").unwrap();
    scenario.time_limit_s = 1.0;
    let mut sim = Simulation::new(&scenario, &SimConfig::default()).unwrap();
    let mut stand = sim.stand_controller();
    let result = run_trial(&mut sim, &mut stand);
    assert_eq!(result.outcome, TrialOutcome::TimedOut);
    assert!(!result.reached_goal && !result.fell);
    assert!((result.time_s - 1.0).abs() < 1e-9);
    // The trunk settles by about a centimetre when the legs take the load; no walking.
    assert!(result.avg_speed_mps.abs() < 0.02, "{result:?}");
    assert!((result.distance_to_goal_m - 3.0).abs() < 0.03, "{result:?}");
    assert_eq!(result.rejected_commands, 0);
}

#[test]
fn a_goal_under_the_robot_is_reached_at_once() {
    let mut scenario = Scenario::builtin("flat").unwrap();
    scenario.goal.x_m = 0.05;
    scenario.goal.tolerance_m = 0.15;
    let mut sim = Simulation::new(&scenario, &SimConfig::default()).unwrap();
    let mut stand = sim.stand_controller();
    let result = run_trial(&mut sim, &mut stand);
    assert_eq!(result.outcome, TrialOutcome::ReachedGoal);
    assert!(result.reached_goal);
    assert_eq!(result.time_s, 0.0);
}
