//! Physics tests: standing, slip, sensors, determinism, torque limits, the A1. Run in release
//! (`cargo test --release -p foothold-sim`): the physics is ~100x slower unoptimised.
#![allow(clippy::unwrap_used)]

use foothold_protocol::{JointCommand, JointTarget};
use foothold_sim::{Scenario, SimConfig, Simulation};
use nalgebra::{UnitQuaternion, Vector3};

const A1_URDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/unitree-a1.urdf"
);
const G_MPS2: f64 = 9.81;

fn flat(mu: f64) -> Scenario {
    Scenario::builtin("flat")
        .unwrap()
        .with_friction(mu)
        .unwrap()
}

/// A 20-degree ramp rising along +x; the robot starts on it with its trunk parallel to it.
fn ramp(mu: f64) -> Scenario {
    let angle = 20f64.to_radians();
    let text = format!(
        r#"
name = "ramp"
seed = 3
time_limit_s = 20.0
[friction]
mu = {mu}
[start]
x_m = 0.0
y_m = 0.0
pitch_rad = {pitch}
[goal]
x_m = 3.0
y_m = 0.0
[terrain]
kind = "ramp"
angle_rad = {angle}
length_m = 40.0
"#,
        pitch = -angle
    );
    Scenario::from_toml_str(&text, "test ramp").unwrap()
}

fn trunk_z(sim: &Simulation) -> f64 {
    sim.ground_truth().world_from_body.translation_m[2]
}

/// Holds the stand pose for `seconds`; returns (trunk height range after the first second,
/// deepest foot penetration seen).
fn stand_for(sim: &mut Simulation, seconds: f64) -> (f64, f64) {
    let mut stand = sim.stand_controller();
    let (mut z_min, mut z_max, mut deepest) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    while sim.sim_time_s() < seconds {
        sim.step_with(&mut stand).unwrap();
        let truth = sim.ground_truth();
        assert!(
            truth.world_from_body.is_finite(),
            "state blew up at {} s",
            sim.sim_time_s()
        );
        let v = truth.twist_in_world.linear_mps;
        assert!(
            v.iter().all(|c| c.abs() < 5.0),
            "trunk speed {v:?} at {} s",
            sim.sim_time_s()
        );
        deepest = sim.foot_penetration_m().into_iter().fold(deepest, f64::max);
        // The first second is the spawn drop: feet touch down and the legs take the load.
        if sim.sim_time_s() >= 1.0 {
            z_min = z_min.min(trunk_z(sim));
            z_max = z_max.max(trunk_z(sim));
        }
    }
    (z_max - z_min, deepest)
}

#[test]
fn standing_on_pd_holds_for_10_s_at_every_paper_friction() {
    for mu in [0.1, 0.2, 0.4, 0.8] {
        let mut sim = Simulation::new(&flat(mu), &SimConfig::default()).unwrap();
        let (drift_m, deepest_m) = stand_for(&mut sim, 10.0);
        let truth = sim.ground_truth();
        // Issue tolerances: 1 cm of height drift, 5 mm of penetration (240 Hz contacts sink
        // about 0.2 mm under this load).
        assert!(drift_m < 0.01, "mu {mu}: trunk height drifted {drift_m} m");
        assert!(deepest_m < 0.005, "mu {mu}: a foot sank {deepest_m} m");
        assert!(!truth.fallen, "mu {mu}: fell ({:?})", sim.fall_reason());
        assert_eq!(truth.contacts, [true; 4], "mu {mu}");
        // Feet under the hips need no friction to stand: they must not creep, even at 0.1.
        assert!(
            truth.max_slip_m < 0.002,
            "mu {mu}: slip {} m",
            truth.max_slip_m
        );
    }
}

#[test]
fn standing_feet_carry_exactly_the_robot_weight() {
    let mut sim = Simulation::new(&flat(0.8), &SimConfig::default()).unwrap();
    stand_for(&mut sim, 2.0);
    let truth = sim.ground_truth();
    let total: Vector3<f64> = truth
        .contact_force_in_world_n
        .iter()
        .map(|f| Vector3::new(f[0], f[1], f[2]))
        .sum();
    let weight = sim.model().mass_kg * G_MPS2;
    // At rest the contact forces balance gravity; 1 % allows the residual sway of the PD.
    assert!(
        (total.z - weight).abs() < 0.01 * weight,
        "{total:?} vs {weight} N"
    );
    assert!(total.xy().norm() < 0.01 * weight, "{total:?}");
}

#[test]
fn on_a_20_degree_ramp_feet_slide_at_mu_0_1_and_hold_at_0_8() {
    // tan(20 deg) = 0.36: at mu 0.1 friction cannot hold the robot (it slides, about
    // g (sin 20 - 0.1 cos 20) = 2.4 m/s^2); at 0.8 it holds with margin.
    // Legs swung back by the slope angle stand vertical, so the centre of mass is over the
    // middle of the feet (with legs square to the slope it sits 0.12 m downhill and the soft PD
    // stance tips over backwards).
    let defaults = SimConfig::default();
    let config = SimConfig {
        stand: foothold_sim::StandConfig {
            hip_flexion_rad: defaults.stand.hip_flexion_rad + 20f64.to_radians(),
            ..defaults.stand.clone()
        },
        ..defaults
    };
    let mut slides = Simulation::new(&ramp(0.1), &config).unwrap();
    stand_for(&mut slides, 1.5);
    let slip_low = slides.ground_truth().max_slip_m;
    assert!(slip_low > 0.5, "mu 0.1: max slip only {slip_low} m");

    let mut holds = Simulation::new(&ramp(0.8), &config).unwrap();
    stand_for(&mut holds, 1.5);
    let slip_high = holds.ground_truth().max_slip_m;
    // Sticking feet move only by contact compliance and PD sway: well under a centimetre.
    assert!(!holds.ground_truth().fallen, "{:?}", holds.fall_reason());
    assert_eq!(holds.ground_truth().contacts, [true; 4]);
    assert!(slip_high < 0.005, "mu 0.8: max slip {slip_high} m");
}

/// The current tick's cloud (waiting for a scan) as world points, and the trunk's x.
fn cloud_in_world(sim: &mut Simulation) -> (Vec<nalgebra::Point3<f64>>, f64) {
    let mut stand = sim.stand_controller();
    while sim.fresh_cloud().is_none() {
        sim.step_with(&mut stand).unwrap();
    }
    let cloud = sim.fresh_cloud().unwrap();
    let pose = &sim.ground_truth().world_from_body;
    let to_iso = |t: [f64; 3], q: [f64; 4]| {
        nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(t[0], t[1], t[2]),
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2])),
        )
    };
    let world_from_sensor = to_iso(pose.translation_m, pose.rotation_xyzw)
        * to_iso(
            cloud.body_from_sensor.translation_m,
            cloud.body_from_sensor.rotation_xyzw,
        );
    let points = cloud
        .points_m
        .iter()
        .map(|p| world_from_sensor * nalgebra::Point3::new(p[0] as f64, p[1] as f64, p[2] as f64))
        .collect();
    (points, pose.translation_m[0])
}

#[test]
fn depth_sensor_sees_a_box_edge_and_top_where_they_are() {
    // One "step" 0.2 m high and 0.4 m wide: a box whose front edge is at x = 0.6 m, seen by a
    // sensor on the trunk's front pitched 55 degrees down (so both the face and the top show).
    const EDGE_X_M: f64 = 0.6;
    const HEIGHT_M: f64 = 0.2;
    let text = format!(
        r#"
name = "box"
seed = 5
time_limit_s = 10.0
[friction]
mu = 0.8
[start]
x_m = 0.0
y_m = 0.0
[goal]
x_m = 1.0
y_m = 0.0
[terrain]
kind = "stairs"
steps = 1
tread_m = 0.4
riser_m = {HEIGHT_M}
width_m = 0.4
start_x_m = {EDGE_X_M}
landing_m = 0.4
"#
    );
    let scenario = Scenario::from_toml_str(&text, "box").unwrap();
    let half_pitch = 0.5 * 55f64.to_radians();
    let mut config = SimConfig::default();
    config.depth = foothold_sim::DepthConfig {
        body_from_sensor: foothold_protocol::Pose {
            translation_m: [0.25, 0.0, 0.0],
            rotation_xyzw: [0.0, half_pitch.sin(), 0.0, half_pitch.cos()],
        },
        second_body_from_sensor: None,
        horizontal_fov_rad: 90f64.to_radians(),
        vertical_fov_rad: 70f64.to_radians(),
        width_px: 48,
        height_px: 36,
        ..config.depth
    };
    let mut sim = Simulation::new(&scenario, &config).unwrap();
    stand_for(&mut sim, 1.0);
    let (points, _) = cloud_in_world(&mut sim);
    // One height-map cell (3 cm) is the tolerance: range noise is 3 mm, the pose is exact.
    const CELL_M: f64 = 0.03;
    let in_box_width: Vec<_> = points.iter().filter(|p| p.y.abs() < 0.2 - CELL_M).collect();
    let top: Vec<_> = in_box_width
        .iter()
        .filter(|p| p.z > HEIGHT_M - CELL_M)
        .collect();
    assert!(top.len() >= 10, "only {} points on the top", top.len());
    for p in &top {
        assert!((p.z - HEIGHT_M).abs() < CELL_M, "top point at {p:?}");
    }
    // The top starts at the edge: its nearest point is within a cell of it.
    let nearest_top_x = top.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
    assert!(
        (nearest_top_x - EDGE_X_M).abs() < CELL_M,
        "top starts at x {nearest_top_x}"
    );
    // In front of the edge the sensor reads ground level, and nothing of the ground is seen
    // behind the edge (the box hides it).
    let low: Vec<_> = in_box_width
        .iter()
        .filter(|p| p.z < 0.5 * HEIGHT_M)
        .collect();
    assert!(low.len() >= 10, "only {} ground points", low.len());
    for p in &low {
        let on_face = (p.x - EDGE_X_M).abs() < CELL_M;
        assert!(on_face || p.z.abs() < CELL_M, "ground point at {p:?}");
        assert!(
            p.x < EDGE_X_M + CELL_M,
            "ground seen behind the edge at {p:?}"
        );
    }
}

#[test]
fn depth_cloud_covers_the_ground_around_all_four_feet() {
    let mut sim = Simulation::new(&flat(0.8), &SimConfig::default()).unwrap();
    stand_for(&mut sim, 0.5);
    let (points, trunk_x) = cloud_in_world(&mut sim);
    // 5 cm bins over +-10 cm around each foot (x +-0.22, y +-0.16): each has points, so every
    // foot, the hind feet included, has ground to choose footholds from.
    for (fx, fy) in [(0.22, 0.16), (0.22, -0.16), (-0.22, 0.16), (-0.22, -0.16)] {
        for ix in -2..2 {
            for iy in -2..2 {
                let (x0, y0) = (fx + ix as f64 * 0.05, fy + iy as f64 * 0.05);
                let hits = points
                    .iter()
                    .filter(|p| {
                        let x = p.x - trunk_x;
                        x >= x0 && x < x0 + 0.05 && p.y >= y0 && p.y < y0 + 0.05
                    })
                    .count();
                assert!(
                    hits > 0,
                    "no points in the bin at x {x0:.2}, y {y0:.2} around the trunk"
                );
            }
        }
    }
}

#[test]
fn imu_at_rest_reads_gravity_up_and_no_rotation() {
    let mut sim = Simulation::new(&flat(0.8), &SimConfig::default()).unwrap();
    stand_for(&mut sim, 2.0);
    let mut stand = sim.stand_controller();
    let (mut accel, mut gyro) = (Vector3::zeros(), Vector3::zeros());
    const SAMPLES: usize = 200;
    for _ in 0..SAMPLES {
        sim.step_with(&mut stand).unwrap();
        let imu = sim.imu();
        accel += Vector3::from(imu.linear_acceleration_mps2);
        gyro += Vector3::from(imu.angular_velocity_radps);
    }
    accel /= SAMPLES as f64;
    gyro /= SAMPLES as f64;
    // The trunk stands level (tilt < 1 degree), so specific force is +g along body z; the mean
    // of 200 samples of 0.02 m/s^2 noise is within 0.01; 0.05 allows the residual sway.
    assert!(
        (accel - Vector3::new(0.0, 0.0, G_MPS2)).norm() < 0.05,
        "{accel:?}"
    );
    assert!(gyro.norm() < 0.01, "{gyro:?}");
    let q = sim.imu().orientation_xyzw;
    let tilt = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2]))
        .angle_to(&UnitQuaternion::identity());
    assert!(tilt < 1f64.to_radians(), "tilt {tilt} rad");
}

#[test]
fn same_seed_gives_bitwise_identical_ground_truth_and_clouds() {
    let scenario = Scenario::builtin("uneven").unwrap();
    let run = || {
        let mut sim = Simulation::new(&scenario, &SimConfig::default()).unwrap();
        let mut stand = sim.stand_controller();
        let mut log = Vec::new();
        while sim.sim_time_s() < 1.0 {
            sim.step_with(&mut stand).unwrap();
            log.push((
                sim.ground_truth().clone(),
                sim.imu().clone(),
                sim.fresh_cloud().cloned(),
            ));
        }
        log
    };
    let (a, b) = (run(), run());
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(x == y, "runs differ at tick {i}");
    }
}

#[test]
fn joint_torque_is_clamped_to_the_urdf_effort_limit() {
    let mut sim = Simulation::new(&flat(0.8), &SimConfig::default()).unwrap();
    let names = sim.model().joint_names();
    let limits: Vec<f64> = sim
        .model()
        .joints
        .iter()
        .map(|j| j.effort_limit_nm)
        .collect();
    // A huge gain far from the target asks for kilonewton-metres.
    let command = JointCommand {
        names: names.clone(),
        targets: vec![
            JointTarget {
                position_rad: 0.0,
                kp: 1.0e4,
                ..JointTarget::default()
            };
            names.len()
        ],
        ..JointCommand::default()
    };
    sim.apply_command(&command).unwrap();
    sim.advance();
    for (tau, limit) in sim.applied_torques_nm().iter().zip(&limits) {
        assert!(tau.abs() <= *limit + 1e-12, "{tau} exceeds {limit}");
    }
    // The hip flexion and knee targets are 0.68 and 1.36 rad away: those joints saturate.
    assert_eq!(sim.applied_torques_nm()[1].abs(), limits[1]);
    assert_eq!(sim.applied_torques_nm()[2].abs(), limits[2]);
    assert_eq!(sim.joints().effort_nm[2], sim.applied_torques_nm()[2]);
}

#[test]
fn a_positive_torque_turns_a_joint_positively_about_its_axis() {
    let mut sim = Simulation::new(&flat(0.8), &SimConfig::default()).unwrap();
    let before = sim.ground_truth().joint_position_rad[0];
    // Feed-forward only (zero gains) on the LF hip ab/ad, in the air before touchdown.
    let command = JointCommand {
        names: vec![sim.model().joints[0].name.clone()],
        targets: vec![JointTarget {
            torque_ff_nm: 5.0,
            ..JointTarget::default()
        }],
        ..JointCommand::default()
    };
    sim.apply_command(&command).unwrap();
    for _ in 0..5 {
        sim.advance();
    }
    let after = sim.ground_truth().joint_position_rad[0];
    assert!(after > before + 1e-3, "{before} -> {after}");
}

#[test]
fn unitree_a1_loads_from_its_published_urdf_and_stands_for_5_s() {
    let config = SimConfig {
        robot: foothold_sim::RobotConfig {
            urdf_path: Some(A1_URDF.into()),
        },
        ..SimConfig::default()
    };
    let mut sim = Simulation::new(&flat(0.4), &config).unwrap();
    assert_eq!(sim.model().joints.len(), 12);
    let (drift_m, deepest_m) = stand_for(&mut sim, 5.0);
    assert!(drift_m < 0.01, "trunk height drifted {drift_m} m");
    assert!(deepest_m < 0.005, "a foot sank {deepest_m} m");
    assert!(!sim.ground_truth().fallen, "{:?}", sim.fall_reason());
    assert_eq!(sim.ground_truth().contacts, [true; 4]);
    // It stands up: the trunk is well above the ground (legs 0.2 + 0.2 m, folded).
    assert!(trunk_z(&sim) > 0.2, "trunk at {} m", trunk_z(&sim));
}
