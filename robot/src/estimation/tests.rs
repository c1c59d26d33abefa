//! Standing still, bad inputs, wire conversions and contact detection.

use foothold_protocol::{GroundTruth, ImuSample, JointState, Pose, StateSource, Twist};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::*;
use crate::kinematics::QuadrupedModel;

fn canine() -> QuadrupedModel {
    QuadrupedModel::canine().expect("the built-in canine URDF loads")
}

/// The nominal stance: body at the height that puts the nominal feet on z = 0, level.
fn standing_pose(model: &QuadrupedModel) -> (Isometry3<f64>, [[f64; 3]; 4]) {
    let q = model.nominal_q();
    let mean_foot_z = model
        .legs()
        .iter()
        .zip(&q)
        .map(|(leg, q)| leg.foot_in_body(q).z)
        .sum::<f64>()
        / 4.0;
    (Isometry3::translation(0.0, 0.0, -mean_foot_z), q)
}

fn resting_input(q: [[f64; 3]; 4]) -> EstimatorInput {
    EstimatorInput {
        dt_s: 0.002,
        world_from_body: UnitQuaternion::identity(),
        angular_velocity_in_body_radps: Vector3::zeros(),
        specific_force_in_body_mps2: Vector3::new(0.0, 0.0, 9.81),
        q_rad: q,
        qd_radps: [[0.0; 3]; 4],
        contact: [true; 4],
        contact_z_m: [None; 4],
    }
}

fn noise(rng: &mut ChaCha8Rng, std: f64) -> f64 {
    Normal::new(0.0, std).expect("positive std").sample(rng)
}

fn noise3(rng: &mut ChaCha8Rng, std: f64) -> Vector3<f64> {
    Vector3::new(noise(rng, std), noise(rng, std), noise(rng, std))
}

/// The accelerometer bias of the standing and crawling tests, body frame, m/s^2 (5-8 mg).
const ACCEL_BIAS_MPS2: Vector3<f64> = Vector3::new(0.05, -0.03, 0.08);

/// Worst position error (m) and speed (m/s) standing still for 10 s at 500 Hz.
fn stand(config: EstimatorConfig, seed: u64) -> (f64, f64) {
    let (worst_position_m, worst_velocity_mps, _) =
        stand_with_bias(config, seed, ACCEL_BIAS_MPS2, 0.0);
    (worst_position_m, worst_velocity_mps)
}

/// Stand still, level and turned `yaw_rad` about world z, for 10 s at 500 Hz with an
/// accelerometer bias of `bias_mps2` (body frame): worst position error (m), worst speed (m/s)
/// and the estimator at the end.
fn stand_with_bias(
    config: EstimatorConfig,
    seed: u64,
    bias_mps2: Vector3<f64>,
    yaw_rad: f64,
) -> (f64, f64, StateEstimator) {
    let model = canine();
    let (mut world_from_body, q) = standing_pose(&model);
    let heading = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_rad);
    world_from_body.rotation = heading;
    let mut estimator = StateEstimator::new(config, &model).expect("valid");
    estimator.reset(world_from_body, &q).expect("finite");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Noise about twice the simulator's defaults, plus an accelerometer bias the filter starts
    // out not knowing: it must learn it from leg odometry and the anchored feet.
    let mut worst_position_m: f64 = 0.0;
    let mut worst_velocity_mps: f64 = 0.0;
    for _ in 0..5000 {
        // The body stays level; the AHRS reports it with noise, the accelerometer reads
        // gravity with noise and bias.
        let mut input = resting_input(q);
        input.world_from_body = heading * UnitQuaternion::from_scaled_axis(noise3(&mut rng, 0.002));
        input.angular_velocity_in_body_radps = noise3(&mut rng, 0.005);
        input.specific_force_in_body_mps2 =
            Vector3::new(0.0, 0.0, 9.81) + bias_mps2 + noise3(&mut rng, 0.05);
        for (leg_q, leg_qd) in input.q_rad.iter_mut().zip(input.qd_radps.iter_mut()) {
            for j in 0..3 {
                leg_q[j] += noise(&mut rng, 2e-4);
                leg_qd[j] += noise(&mut rng, 0.02);
            }
        }
        let state = estimator.update(&input).expect("valid input");
        let error = state.world_from_body.translation.vector - world_from_body.translation.vector;
        worst_position_m = worst_position_m.max(error.norm());
        worst_velocity_mps = worst_velocity_mps.max(state.linear_velocity_in_world_mps.norm());
        let p = estimator.covariance();
        assert_eq!(*p, p.transpose(), "covariance stays exactly symmetric");
    }
    assert_eq!(estimator.rejected_steps(), 0);
    (worst_position_m, worst_velocity_mps, estimator)
}

#[test]
fn standing_still_drifts_under_one_mm_in_ten_seconds_with_noisy_imu() {
    let (worst_position_m, worst_velocity_mps) = stand(EstimatorConfig::default(), 7);
    println!(
        "standing 10 s: worst position error {:.3} mm, worst speed {:.2} mm/s",
        worst_position_m * 1e3,
        worst_velocity_mps * 1e3
    );
    // The bound is 1 mm over 10 s. The feet anchor the position: what is left is the
    // kinematic noise (~0.6 mm per sample: 2 mrad AHRS noise x ~0.3 m lever, encoder noise
    // 2e-4 rad x 0.3 m) averaged over thousands of samples, through feet allowed to creep
    // 0.01 m/sqrt(s); the bias is estimated and removed (the worst error is the same without
    // it). Measured 0.81 mm worst over the run (seed 7); 0.44 mm before the stance-foot noise
    // was raised from 0.002 to 0.01.
    assert!(worst_position_m < 1e-3, "{worst_position_m} m");
    // Leg odometry averages 0.02 rad/s rate noise x ~0.3 m over four legs at 500 Hz: a few mm/s
    // at worst (measured 5.3 mm/s peak), the bias, once learnt, adds nothing.
    assert!(worst_velocity_mps < 0.01, "{worst_velocity_mps} m/s");
}

#[test]
fn standing_still_estimates_a_constant_accelerometer_bias() {
    // Standing, the leg odometry pins the velocity, so the accelerometer's mean error shows as
    // an acceleration the feet do not confirm. The filter learns it with a steady-state
    // standard deviation of about sqrt(sigma_a sigma_b) = sqrt(0.003 x 0.001) ~ 1.7e-3 m/s^2
    // per axis (its own acceleration noise and bias random walk); the true residual is smaller
    // (the test's white noise, 0.05 m/s^2 at 500 Hz plus 2 mrad tilt x g, averages to ~1e-3
    // over the filter's ~3 s memory). We allow 4 sigma, 7.5e-3 m/s^2: a tenth of the bias
    // ignored, a fifth of the smallest bias component. Measured at most 1.6e-3.
    const TOLERANCE_MPS2: f64 = 7.5e-3;
    let quarter_turn = std::f64::consts::FRAC_PI_2;
    for (seed, bias_mps2, yaw_rad) in [
        (7, ACCEL_BIAS_MPS2, 0.0),
        // Turned a quarter: the bias is in the body frame, x forward of the body = world y.
        (8, Vector3::new(-0.15, 0.1, -0.2), quarter_turn),
        (9, Vector3::zeros(), -0.7),
    ] {
        let (_, worst_velocity_mps, estimator) =
            stand_with_bias(EstimatorConfig::default(), seed, bias_mps2, yaw_rad);
        let estimate_mps2 = estimator.accel_bias_mps2();
        let error_mps2 = estimate_mps2 - bias_mps2;
        let std_mps2 = estimator.accel_bias_std_mps2();
        println!(
            "standing 10 s, bias {:?}, yaw {yaw_rad:.2}: estimate {:?}, error {:?}, std {:?}, \
             worst speed {:.2} mm/s",
            bias_mps2.as_slice(),
            estimate_mps2.as_slice(),
            error_mps2.as_slice(),
            std_mps2.as_slice(),
            worst_velocity_mps * 1e3
        );
        for axis in 0..3 {
            assert!(
                error_mps2[axis].abs() < TOLERANCE_MPS2,
                "axis {axis}: estimate {estimate_mps2:?}, true {bias_mps2:?}"
            );
            // Learnt from 0.1 m/s^2 down to about the steady state, and consistent with it.
            assert!(std_mps2[axis] < 2.5e-3, "axis {axis}: std {std_mps2:?}");
            assert!(
                error_mps2[axis].abs() < 4.0 * std_mps2[axis],
                "axis {axis}: error {error_mps2:?}, std {std_mps2:?}"
            );
        }
        // Leg odometry noise as in the standing test, plus the transient while the bias is
        // learnt (measured 8.2 mm/s peak for the 0.27 m/s^2 bias, 5.3 for the default one).
        assert!(worst_velocity_mps < 0.02, "{worst_velocity_mps} m/s");
    }
}

#[test]
fn bad_inputs_leave_the_state_unchanged_and_say_why() {
    let model = canine();
    let (world_from_body, q) = standing_pose(&model);
    let mut estimator = StateEstimator::new(EstimatorConfig::default(), &model).expect("valid");
    assert_eq!(
        estimator.update(&resting_input(q)).err(),
        Some(EstimatorError::NotReset)
    );
    estimator.reset(world_from_body, &q).expect("finite");
    for _ in 0..10 {
        estimator.update(&resting_input(q)).expect("valid");
    }
    let state_before = *estimator.state();
    let covariance_before = *estimator.covariance();

    let mut cases: Vec<(EstimatorInput, EstimatorError)> = Vec::new();
    for dt_s in [0.0, -0.002, f64::NAN, f64::INFINITY] {
        let mut input = resting_input(q);
        input.dt_s = dt_s;
        cases.push((input, EstimatorError::InvalidDt { dt_s }));
    }
    let mut input = resting_input(q);
    input.dt_s = 0.5;
    cases.push((
        input,
        EstimatorError::DtTooLarge {
            dt_s: 0.5,
            max_dt_s: 0.1,
        },
    ));
    let mut input = resting_input(q);
    input.specific_force_in_body_mps2.y = f64::NAN;
    cases.push((input, EstimatorError::NonFiniteInput("specific force")));
    let mut input = resting_input(q);
    input.angular_velocity_in_body_radps.z = f64::INFINITY;
    cases.push((input, EstimatorError::NonFiniteInput("angular velocity")));
    let mut input = resting_input(q);
    input.world_from_body =
        UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
    cases.push((input, EstimatorError::NonFiniteInput("orientation")));
    let mut input = resting_input(q);
    input.q_rad[2][1] = f64::NAN;
    cases.push((input, EstimatorError::NonFiniteInput("joint angle")));
    let mut input = resting_input(q);
    input.qd_radps[3][0] = f64::NEG_INFINITY;
    cases.push((input, EstimatorError::NonFiniteInput("joint rate")));
    let mut input = resting_input(q);
    input.contact_z_m[0] = Some(f64::NAN);
    cases.push((input, EstimatorError::NonFiniteInput("contact height")));

    let n_cases = cases.len() as u64;
    for (input, expected) in cases {
        let got = estimator.update(&input).err();
        // NaN != NaN: compare the variant through its message for the NaN step length.
        assert_eq!(
            got.as_ref().map(|e| e.to_string()),
            Some(expected.to_string())
        );
        assert_eq!(*estimator.state(), state_before);
        assert_eq!(*estimator.covariance(), covariance_before);
    }
    assert_eq!(
        estimator.rejected_steps(),
        n_cases + 1,
        "the NotReset step counts too"
    );
    assert!(estimator.update(&resting_input(q)).is_ok());
    assert!(
        estimator
            .reset(Isometry3::translation(f64::NAN, 0.0, 0.0), &q)
            .is_err()
    );
}

#[test]
fn config_validation_names_the_bad_field() {
    let config = EstimatorConfig {
        foot_velocity_noise_mps: -1.0,
        ..EstimatorConfig::default()
    };
    assert!(matches!(
        config.validate(),
        Err(EstimatorError::InvalidConfig {
            field: "foot_velocity_noise_mps",
            ..
        })
    ));
    let config = EstimatorConfig {
        swing_foot_noise_m_per_sqrt_s: 0.001,
        ..EstimatorConfig::default()
    };
    assert!(config.validate().is_err());
    assert!(StateEstimator::new(config, &canine()).is_err());
    let config = EstimatorConfig {
        accel_bias_random_walk_mps2_per_sqrt_s: -1e-3,
        ..EstimatorConfig::default()
    };
    assert!(matches!(
        config.validate(),
        Err(EstimatorError::InvalidConfig {
            field: "accel_bias_random_walk_mps2_per_sqrt_s",
            ..
        })
    ));
    let config = EstimatorConfig {
        initial_accel_bias_std_mps2: 0.0,
        ..EstimatorConfig::default()
    };
    assert!(matches!(
        config.validate(),
        Err(EstimatorError::InvalidConfig {
            field: "initial_accel_bias_std_mps2",
            ..
        })
    ));
    assert!(EstimatorConfig::default().validate().is_ok());
    assert!(ContactConfig::default().validate().is_ok());
}

fn joint_state(model: &QuadrupedModel, q: &[[f64; 3]; 4]) -> JointState {
    let mut joints = JointState::default();
    // Reverse order, and an extra joint the model does not know: matching is by name.
    for (l, names) in model.joint_names().iter().enumerate().rev() {
        for (j, name) in names.iter().enumerate().rev() {
            joints.names.push((*name).to_owned());
            joints.position_rad.push(q[l][j]);
            joints.velocity_radps.push(0.1 * (l * 3 + j) as f64);
            joints.effort_nm.push(-(l as f64));
        }
    }
    joints.names.push("sensor_mast".to_owned());
    joints.position_rad.push(f64::NAN);
    joints.velocity_radps.push(0.0);
    joints.effort_nm.push(0.0);
    joints
}

#[test]
fn wire_messages_become_input_by_joint_name() {
    let model = canine();
    let (_, q) = standing_pose(&model);
    let half_turn = std::f64::consts::FRAC_1_SQRT_2;
    let imu = ImuSample {
        orientation_xyzw: [0.0, 0.0, half_turn, half_turn],
        angular_velocity_radps: [0.1, 0.2, 0.3],
        linear_acceleration_mps2: [0.0, 0.0, 9.81],
        ..ImuSample::default()
    };
    let joints = joint_state(&model, &q);
    let input = EstimatorInput::from_messages(&model, &imu, &joints, 0.002, [true; 4], [None; 4])
        .expect("complete messages");
    assert_eq!(input.q_rad, q);
    assert_eq!(input.qd_radps[2][1], 0.1 * 7.0);
    assert!((input.world_from_body.angle() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert_eq!(
        input.angular_velocity_in_body_radps,
        Vector3::new(0.1, 0.2, 0.3)
    );
    let readings = JointReadings::from_joint_state(&model, &joints).expect("complete");
    assert_eq!(readings.effort_nm.map(|e| e[3][0]), Some(-3.0));

    let mut missing = joints.clone();
    let gone = missing.names.remove(0);
    missing.position_rad.remove(0);
    missing.velocity_radps.remove(0);
    missing.effort_nm.remove(0);
    assert_eq!(
        JointReadings::from_joint_state(&model, &missing),
        Err(InputError::MissingJoint(gone))
    );

    let mut nan = joints.clone();
    nan.velocity_radps[4] = f64::NAN;
    assert!(matches!(
        JointReadings::from_joint_state(&model, &nan),
        Err(InputError::NonFiniteJoint {
            what: "velocity",
            ..
        })
    ));

    let mut short = joints.clone();
    short.velocity_radps.pop();
    assert!(matches!(
        JointReadings::from_joint_state(&model, &short),
        Err(InputError::LengthMismatch { .. })
    ));

    let mut no_effort = joints;
    no_effort.effort_nm.clear();
    let readings = JointReadings::from_joint_state(&model, &no_effort).expect("efforts optional");
    assert_eq!(readings.effort_nm, None);

    let mut bad_imu = imu.clone();
    bad_imu.linear_acceleration_mps2[0] = f64::NAN;
    assert_eq!(
        ImuReading::from_imu_sample(&bad_imu),
        Err(InputError::NonFinite("IMU specific force"))
    );
    bad_imu.orientation_xyzw = [0.0; 4];
    assert!(matches!(
        ImuReading::from_imu_sample(&bad_imu),
        Err(InputError::NonUnitOrientation { .. })
    ));
}

#[test]
fn ground_truth_becomes_a_body_state_and_back() {
    let truth = GroundTruth {
        world_from_body: Pose {
            translation_m: [1.0, 2.0, 0.4],
            rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
        },
        twist_in_world: Twist {
            linear_mps: [0.1, 0.0, 0.0],
            angular_radps: [0.0, 0.0, 0.2],
        },
        contacts: [true, false, true, true],
        foot_in_world_m: [
            [1.2, 2.1, 0.0],
            [1.2, 1.9, 0.05],
            [0.8, 2.1, 0.0],
            [0.8, 1.9, 0.0],
        ],
        ..GroundTruth::default()
    };
    let state = BodyState::from_ground_truth(&truth).expect("finite");
    assert_eq!(
        state.world_from_body,
        Isometry3::from_parts(Translation3::new(1.0, 2.0, 0.4), UnitQuaternion::identity())
    );
    assert_eq!(state.feet_in_world_m[1], Vector3::new(1.2, 1.9, 0.05));
    assert_eq!(state.angular_velocity_in_world_radps.z, 0.2);
    assert_eq!(state.contact, truth.contacts);
    let wire = state.to_robot_state(Default::default(), StateSource::GroundTruth);
    assert_eq!(wire.world_from_body, truth.world_from_body);
    assert_eq!(wire.twist_in_world, truth.twist_in_world);

    let mut broken = truth;
    broken.foot_in_world_m[2][2] = f64::NAN;
    assert!(BodyState::from_ground_truth(&broken).is_err());
}

#[test]
fn contact_needs_the_plan_and_a_supporting_force() {
    let model = canine();
    let (_, q) = standing_pose(&model);
    let detector = ContactEstimator::new(ContactConfig::default(), &model).expect("valid");
    // Each foot carries a quarter of 18 kg: tau = -J^T f (the joint controller's convention).
    let grf_in_body_n = Vector3::new(0.0, 0.0, 18.0 * 9.81 / 4.0);
    let mut effort = [[0.0; 3]; 4];
    for (leg, kinematics) in model.legs().iter().enumerate() {
        let tau = -(kinematics.jacobian(&q[leg]).transpose() * grf_in_body_n);
        effort[leg] = tau.into();
    }
    effort[1] = [0.0; 3]; // RF unloaded
    let planned = [true, true, true, false]; // RB planned in swing
    let estimate = detector.estimate(&UnitQuaternion::identity(), &q, &effort, planned);
    assert_eq!(estimate.contact, [true, false, true, false]);
    let normal_n = estimate.normal_force_n[0].expect("regular leg");
    assert!((normal_n - 18.0 * 9.81 / 4.0).abs() < 1e-9, "{normal_n}");
}

/// Standing still while the LF foot creeps backwards at 4 cm/s for 2 s (its joints follow; the
/// other feet stay put): the worst body position error, m.
fn stand_with_a_creeping_foot(config: EstimatorConfig) -> f64 {
    let model = canine().with_point_feet();
    let (world_from_body, q0) = standing_pose(&model);
    let mut estimator = StateEstimator::new(config, &model).expect("valid");
    estimator.reset(world_from_body, &q0).expect("finite");
    let leg = &model.legs()[0];
    let start = leg.foot_in_body(&q0[0]);
    let ik = crate::kinematics::IkConfig::default();
    let (dt, speed) = (0.002, 0.04);
    let mut q = q0;
    let mut worst_m: f64 = 0.0;
    for k in 1..=1000 {
        let foot = start - Vector3::x() * (speed * k as f64 * dt);
        let next = leg.inverse_kinematics(&foot, &q[0], &ik);
        assert!(next.is_converged());
        let qd: [f64; 3] = std::array::from_fn(|j| (next.q[j] - q[0][j]) / dt);
        q[0] = next.q;
        let mut input = resting_input(q);
        input.qd_radps[0] = qd;
        let state = estimator.update(&input).expect("valid");
        let error = state.world_from_body.translation.vector - world_from_body.translation.vector;
        worst_m = worst_m.max(error.norm());
    }
    worst_m
}

#[test]
fn a_creeping_stance_foot_is_caught_and_does_not_drag_the_body_estimate() {
    // 4 cm/s is five times under the single-sample slip gate (about 0.2 m/s): without the creep
    // test the foot stays an anchor and drags the estimate by about a quarter of its 8 cm.
    let caught = stand_with_a_creeping_foot(EstimatorConfig::default());
    let dragged = stand_with_a_creeping_foot(EstimatorConfig {
        creep_speed_mps: 0.0,
        ..EstimatorConfig::default()
    });
    println!("creeping foot: worst body error {caught} m with the creep test, {dragged} m without");
    assert!(
        dragged > 0.01,
        "the setup must mislead the filter: {dragged} m"
    );
    assert!(caught < 0.003, "{caught} m");
}
