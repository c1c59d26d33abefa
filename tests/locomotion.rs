//! Walking in the simulator from sensor data alone (depth cloud, IMU, encoders; the estimator
//! on), in process and in lockstep: the robot stack and the simulator exactly as `foothold run`
//! wires them. Everything asserted comes from the simulator's ground truth.

use foothold_protocol::{Controller, Goal, Header, Stamp, frames};
use foothold_robot::controller::{RobotConfig, RobotController};
use foothold_robot::kinematics::QuadrupedModel;
use foothold_sim::{Scenario, SimConfig, Simulation, TrialResult, run_trial};

struct Walk {
    sim: Simulation,
    robot: RobotController,
    result: TrialResult,
}

/// Runs `scenario` at friction `mu` until the goal, a fall or the scenario's time limit.
fn walk(scenario: &str, mu: f64, seed: u64) -> Walk {
    let mut scenario = Scenario::builtin_or_load(scenario)
        .expect("shipped scenario")
        .with_friction(mu)
        .expect("valid friction");
    scenario.seed = seed;
    let mut sim = Simulation::new(&scenario, &SimConfig::default()).expect("simulation");
    let config = RobotConfig {
        mu,
        ..RobotConfig::default()
    };
    let mut robot =
        RobotController::new(QuadrupedModel::canine().expect("canine"), config).expect("robot");
    let _ = robot.control(&sim.control_input());
    let ack = robot.handle_goal(Ok(Goal {
        header: Header::new(Stamp::sim_from_secs(0.0), frames::WORLD, 0),
        id: 1,
        x_m: scenario.goal.x_m,
        y_m: scenario.goal.y_m,
        yaw_rad: None,
    }));
    assert!(!matches!(ack.result, Some(Err(_))), "goal refused: {ack:?}");
    let result = run_trial(&mut sim, &mut robot);
    Walk { sim, robot, result }
}

/// Distance between the robot's own body estimate and the true body position, m.
fn estimator_error_m(walk: &Walk) -> f64 {
    let truth = walk.sim.ground_truth().world_from_body.translation_m;
    let estimate = walk
        .robot
        .body_state()
        .expect("a body state after walking")
        .world_from_body
        .translation
        .vector;
    ((estimate.x - truth[0]).powi(2)
        + (estimate.y - truth[1]).powi(2)
        + (estimate.z - truth[2]).powi(2))
    .sqrt()
}

#[test]
fn on_flat_ground_it_walks_three_metres_at_8_cm_s_stops_within_5_cm_and_knows_where_it_is() {
    let mut walk = walk("flat", 0.8, 1);
    let r = &walk.result;
    assert!(r.reached_goal && !r.fell, "{r:?}");
    assert!(r.avg_speed_mps >= 0.08, "{r:?}");
    // Estimator: the Done-when is 3 cm after 3 m; measured about 3 mm.
    let error_m = estimator_error_m(&walk);
    assert!(error_m < 0.03, "estimator off by {error_m} m");
    // Stance feet stick: the ball feet's centres move only by rolling (radius 2 cm times the
    // shank's turn over a stance, about 1.7 cm); with rapier's position-pass friction they
    // were dragged 4-5 cm per step.
    assert!(r.max_slip_m < 0.025, "{r:?}");
    // Then it stands: 3 s more, and the trunk stays within 5 cm of the goal, at rest.
    for _ in 0..1500 {
        walk.sim
            .step_with(&mut walk.robot)
            .expect("command accepted");
    }
    let truth = walk.sim.ground_truth();
    assert!(!truth.fallen);
    assert!(
        truth.distance_to_goal_m <= 0.05,
        "drifted to {} m",
        truth.distance_to_goal_m
    );
    let v = truth.twist_in_world.linear_mps;
    assert!(v[0].hypot(v[1]) < 0.01, "still moving at {v:?}");
}

/// Climbs `scenario` at `mu` (seed 1) to its landing, `landing_z_m` above the start, unfallen.
fn climbs_to_the_landing(scenario: &str, mu: f64, landing_z_m: f64) {
    let walk = walk(scenario, mu, 1);
    let r = &walk.result;
    assert!(r.reached_goal && !r.fell, "{r:?}");
    let z = walk.sim.ground_truth().world_from_body.translation_m[2];
    assert!(z > landing_z_m, "trunk at {z} m");
}

#[test]
fn it_climbs_stairs_i_to_the_landing_without_a_fall() {
    // 10 steps of 0.135 m: the landing is 1.35 m above the start.
    climbs_to_the_landing("stairs-1", 0.8, 1.35);
}

#[test]
fn it_climbs_stairs_ii_on_half_the_friction_without_a_fall() {
    // 10 steps of 0.15 m at 36.9 degrees, mu 0.4: the landing is 1.5 m up.
    climbs_to_the_landing("stairs-2", 0.4, 1.5);
}

#[test]
fn it_crosses_the_stepping_stones_without_a_fall() {
    let walk = walk("stones", 0.8, 1);
    let r = &walk.result;
    assert!(r.reached_goal && !r.fell, "{r:?}");
}
