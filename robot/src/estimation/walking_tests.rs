//! Synthetic crawl: a ground-truth trajectory, sensors synthesised from it with noise and an
//! accelerometer bias (which the filter estimates), and the estimator's error after 3 m.

use foothold_protocol::Leg;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::*;
use crate::kinematics::{IkConfig, QuadrupedModel};

/// Estimator and sensor rate, s.
const DT_S: f64 = 0.002;
/// Forward speed after the ramp, m/s.
const SPEED_MPS: f64 = 0.1;
/// The speed ramps up (half a cosine) over this long from rest, s.
const RAMP_S: f64 = 1.0;
/// Total time: 0.5 s of ramp deficit + 30 s at speed = exactly 3 m, s.
const DURATION_S: f64 = 30.5;
/// Crawl cycle (each leg swings once), s; step length is `SPEED_MPS * CYCLE_S` = 0.2 m.
const CYCLE_S: f64 = 2.0;
/// The gait starts after this long standing, s.
const GAIT_START_S: f64 = 0.5;
/// Each leg's slot is a quarter cycle; the swing starts this far into it, s.
const SWING_OFFSET_S: f64 = 0.05;
/// Swing duration, s (the rest of the slot is four-leg support).
const SWING_S: f64 = 0.4;
/// Swing apex height, m.
const CLEARANCE_M: f64 = 0.06;
/// Central-difference step for true velocities and rates, s.
const DIFF_H_S: f64 = 1e-4;
const GRAVITY_MPS2: f64 = 9.81;

/// Sensor noise, about twice the simulator's defaults, and an accelerometer bias the filter
/// starts out not knowing.
struct SensorNoise {
    orientation_rad: f64,
    gyro_radps: f64,
    accel_mps2: f64,
    accel_bias_mps2: Vector3<f64>,
    encoder_rad: f64,
    encoder_rate_radps: f64,
}

const NOISE: SensorNoise = SensorNoise {
    orientation_rad: 0.002,
    gyro_radps: 0.005,
    accel_mps2: 0.05,
    accel_bias_mps2: Vector3::new(0.05, -0.03, 0.08),
    encoder_rad: 2e-4,
    encoder_rate_radps: 0.02,
};

/// The true motion: body pose and feet as functions of time.
struct Trajectory {
    height_m: f64,
    nominal_feet_in_body_m: [Vector3<f64>; 4],
}

impl Trajectory {
    fn new(model: &QuadrupedModel) -> Trajectory {
        let q = model.nominal_q();
        let nominal_feet_in_body_m: [Vector3<f64>; 4] =
            std::array::from_fn(|leg| model.legs()[leg].foot_in_body(&q[leg]));
        let height_m = -nominal_feet_in_body_m.iter().map(|f| f.z).sum::<f64>() / 4.0;
        Trajectory {
            height_m,
            nominal_feet_in_body_m,
        }
    }

    /// Forward distance, m: a half-cosine speed ramp, then constant speed.
    fn forward_m(t_s: f64) -> f64 {
        if t_s < RAMP_S {
            SPEED_MPS
                * (t_s / 2.0
                    - RAMP_S / (2.0 * std::f64::consts::PI)
                        * (std::f64::consts::PI * t_s / RAMP_S).sin())
        } else {
            SPEED_MPS * (RAMP_S / 2.0 + t_s - RAMP_S)
        }
    }

    /// Body pose: forward motion with lateral sway, bobbing, and small roll, pitch and yaw.
    fn world_from_body(&self, t_s: f64) -> Isometry3<f64> {
        let w = 2.0 * std::f64::consts::PI / CYCLE_S;
        let position = Vector3::new(
            Self::forward_m(t_s),
            0.01 * (1.0 - (w * t_s).cos()),
            self.height_m + 0.005 * (1.0 - (2.0 * w * t_s).cos()),
        );
        let rotation = UnitQuaternion::from_euler_angles(
            0.02 * (w * t_s).sin(),
            0.02 * (2.0 * w * t_s + 0.3).sin(),
            0.03 * (0.2 * t_s).sin(),
        );
        Isometry3::from_parts(Translation3::from(position), rotation)
    }

    /// Start of swing `n` (0, 1, ...) of `leg`, s.
    fn swing_start_s(leg: Leg, n: usize) -> f64 {
        let slot = Leg::CRAWL_SWING_ORDER
            .iter()
            .position(|l| *l == leg)
            .unwrap_or(0);
        GAIT_START_S + CYCLE_S * n as f64 + CYCLE_S / 4.0 * slot as f64 + SWING_OFFSET_S
    }

    /// Where `leg` stands after `n` swings: under its nominal spot half a cycle after touchdown
    /// (so it sits mid-range at mid-stance), on the ground z = 0.
    fn foothold_m(&self, leg: Leg, n: usize) -> Vector3<f64> {
        let nominal = self.nominal_feet_in_body_m[leg.index()];
        let body = if n == 0 {
            self.world_from_body(0.0)
        } else {
            self.world_from_body(Self::swing_start_s(leg, n - 1) + SWING_S + CYCLE_S / 2.0)
        };
        // The first foothold is where the feet stand at reset; later ones ignore the heading
        // (yaw stays under 0.03 rad).
        let nominal_in_world = if n == 0 {
            body * Point3::from(nominal)
        } else {
            Point3::from(body.translation.vector + nominal)
        };
        Vector3::new(nominal_in_world.x, nominal_in_world.y, 0.0)
    }

    /// Foot position and whether it is in stance.
    fn foot_m(&self, leg: Leg, t_s: f64) -> (Vector3<f64>, bool) {
        let mut n = 0;
        while Self::swing_start_s(leg, n) + SWING_S <= t_s {
            n += 1;
        }
        let start = Self::swing_start_s(leg, n);
        if t_s < start {
            return (self.foothold_m(leg, n), true);
        }
        let s = (t_s - start) / SWING_S;
        let blend = s * s * (3.0 - 2.0 * s);
        let from = self.foothold_m(leg, n);
        let to = self.foothold_m(leg, n + 1);
        let mut foot = from + (to - from) * blend;
        foot.z += CLEARANCE_M * 0.5 * (1.0 - (2.0 * std::f64::consts::PI * s).cos());
        (foot, false)
    }
}

/// What one run measured.
#[derive(Debug)]
struct WalkReport {
    distance_m: f64,
    final_position_error_m: f64,
    final_horizontal_error_m: f64,
    max_position_error_m: f64,
    rms_velocity_error_mps: f64,
    max_velocity_error_mps: f64,
    final_foot_error_m: f64,
}

fn walk(config: EstimatorConfig, seed: u64, terrain_heights_known: bool) -> WalkReport {
    // Point feet: the synthetic feet are fixed points in stance (ball feet would roll, which
    // the estimator models; the simulator tests cover that).
    let model = QuadrupedModel::canine()
        .expect("built-in URDF")
        .with_point_feet();
    let trajectory = Trajectory::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut gauss = |std: f64| Normal::new(0.0, std).expect("positive").sample(&mut rng);
    let ik = IkConfig::default();
    let gravity = Vector3::new(0.0, 0.0, -GRAVITY_MPS2);

    let true_q = |t_s: f64, seed_q: &[[f64; 3]; 4]| -> [[f64; 3]; 4] {
        let body = trajectory.world_from_body(t_s);
        std::array::from_fn(|l| {
            let leg = Leg::ALL[l];
            let foot = trajectory.foot_m(leg, t_s).0;
            let foot_in_body = body.inverse_transform_point(&foot.into()).coords;
            let solution = model.legs()[l].inverse_kinematics(&foot_in_body, &seed_q[l], &ik);
            assert!(solution.is_converged(), "{leg} at {t_s} s: {solution:?}");
            solution.q
        })
    };

    let mut q_true = true_q(0.0, &model.nominal_q());
    let mut estimator = StateEstimator::new(config, &model).expect("valid");
    estimator
        .reset(trajectory.world_from_body(0.0), &q_true)
        .expect("finite");

    let steps = (DURATION_S / DT_S).round() as usize;
    let mut max_position_error_m: f64 = 0.0;
    let mut max_velocity_error_mps: f64 = 0.0;
    let mut sum_sq_velocity_error = 0.0;
    let mut final_errors = (Vector3::zeros(), 0.0);
    for k in 1..=steps {
        let t_s = k as f64 * DT_S;
        let h = DIFF_H_S;
        let body = trajectory.world_from_body(t_s);
        let (before, after) = (
            trajectory.world_from_body(t_s - h),
            trajectory.world_from_body(t_s + h),
        );
        let p = body.translation.vector;
        let v_body = (after.translation.vector - before.translation.vector) / (2.0 * h);
        let a_body = (after.translation.vector - 2.0 * p + before.translation.vector) / (h * h);
        let w_in_body = (before.rotation.inverse() * after.rotation).scaled_axis() / (2.0 * h);
        let rotation = body.rotation;

        q_true = true_q(t_s, &q_true);
        let mut input = EstimatorInput {
            dt_s: DT_S,
            world_from_body: rotation
                * UnitQuaternion::from_scaled_axis(Vector3::new(
                    gauss(NOISE.orientation_rad),
                    gauss(NOISE.orientation_rad),
                    gauss(NOISE.orientation_rad),
                )),
            angular_velocity_in_body_radps: w_in_body
                + Vector3::new(
                    gauss(NOISE.gyro_radps),
                    gauss(NOISE.gyro_radps),
                    gauss(NOISE.gyro_radps),
                ),
            specific_force_in_body_mps2: rotation.inverse() * (a_body - gravity)
                + NOISE.accel_bias_mps2
                + Vector3::new(
                    gauss(NOISE.accel_mps2),
                    gauss(NOISE.accel_mps2),
                    gauss(NOISE.accel_mps2),
                ),
            q_rad: [[0.0; 3]; 4],
            qd_radps: [[0.0; 3]; 4],
            contact: [false; 4],
            contact_z_m: [None; 4],
        };
        for (l, leg) in Leg::ALL.into_iter().enumerate() {
            let (foot, stance) = trajectory.foot_m(leg, t_s);
            let v_foot =
                (trajectory.foot_m(leg, t_s + h).0 - trajectory.foot_m(leg, t_s - h).0) / (2.0 * h);
            let foot_in_body = rotation.inverse() * (foot - p);
            // d/dt foot_in_body = R^T (v_foot - v_body) - w x foot_in_body = J qd.
            let jacobian = model.legs()[l].jacobian(&q_true[l]);
            let rhs = rotation.inverse() * (v_foot - v_body) - w_in_body.cross(&foot_in_body);
            let qd = jacobian.lu().solve(&rhs).expect("regular leg");
            for j in 0..3 {
                input.q_rad[l][j] = q_true[l][j] + gauss(NOISE.encoder_rad);
                input.qd_radps[l][j] = qd[j] + gauss(NOISE.encoder_rate_radps);
            }
            input.contact[l] = stance;
            if terrain_heights_known && stance {
                input.contact_z_m[l] = Some(0.0);
            }
        }
        let state = estimator.update(&input).expect("valid input");
        let position_error = state.world_from_body.translation.vector - p;
        let velocity_error = state.linear_velocity_in_world_mps - v_body;
        max_position_error_m = max_position_error_m.max(position_error.norm());
        max_velocity_error_mps = max_velocity_error_mps.max(velocity_error.norm());
        sum_sq_velocity_error += velocity_error.norm_squared();
        let foot_error = (0..4)
            .map(|l| (state.feet_in_world_m[l] - trajectory.foot_m(Leg::ALL[l], t_s).0).norm())
            .fold(0.0, f64::max);
        final_errors = (position_error, foot_error);
    }
    let distance = trajectory.world_from_body(DURATION_S).translation.vector
        - trajectory.world_from_body(0.0).translation.vector;
    WalkReport {
        distance_m: distance.x,
        final_position_error_m: final_errors.0.norm(),
        final_horizontal_error_m: final_errors.0.xy().norm(),
        max_position_error_m,
        rms_velocity_error_mps: (sum_sq_velocity_error / steps as f64).sqrt(),
        max_velocity_error_mps,
        final_foot_error_m: final_errors.1,
    }
}

// Tolerances. Position: the Done-when is 3 cm after 3 m; we expect millimetres. x and y
// are not observable in absolute terms, so they drift only through touchdown hand-offs: each
// new foothold inherits the body's error relative to the stance feet, about the kinematic noise
// (~0.6 mm per sample: 2 mrad AHRS noise x ~0.3 m lever) averaged over the samples since the last
// hand-off, and the feet may creep 0.01 m/sqrt(s) in stance; 60 hand-offs in 3 m random-walk
// to a millimetre or two. The accelerometer bias is estimated (learnt within the first seconds)
// and removed. Without terrain heights z drifts the same way through the held touchdown
// heights, each taken at the end of a ten-step settle (~0.6 mm, shared by four feet):
// sqrt(60) x 0.3 mm ~ 2-3 mm. Measured: 3.3-4.0 mm final, 3.6-4.4 mm worst with held heights
// (horizontal 1.5-2.1 mm), 0.7 mm with terrain heights given (1.1 mm worst). We assert the
// Done-when and a 1 cm regression bound (over twice the worst measured). Velocity: leg odometry
// is 0.02 rad/s rate noise x ~0.3 m ~ 6 mm/s per leg and sample, averaged over three or four
// legs and the filter's tens of milliseconds; measured RMS 1.8 mm/s, peak 5.1 mm/s; asserted
// 1 cm/s RMS, 3 cm/s peak.

#[test]
fn crawl_of_three_metres_ends_within_three_cm() {
    for seed in [1, 2, 3] {
        let report = walk(EstimatorConfig::default(), seed, false);
        println!("crawl, held touchdown heights, seed {seed}: {report:?}");
        assert!((report.distance_m - 3.0).abs() < 1e-9);
        assert!(
            report.final_position_error_m < 0.03,
            "Done-when: {report:?}"
        );
        assert!(report.max_position_error_m < 0.01, "regression: {report:?}");
        assert!(report.final_horizontal_error_m < 0.01, "{report:?}");
        assert!(report.rms_velocity_error_mps < 0.01, "{report:?}");
        assert!(report.max_velocity_error_mps < 0.03, "{report:?}");
        assert!(report.final_foot_error_m < 0.01, "{report:?}");
    }
}

#[test]
fn crawl_with_known_terrain_heights_ends_within_three_cm() {
    let report = walk(EstimatorConfig::default(), 4, true);
    println!("crawl, terrain heights given: {report:?}");
    assert!(
        report.final_position_error_m < 0.03,
        "Done-when: {report:?}"
    );
    assert!(report.max_position_error_m < 0.01, "regression: {report:?}");
    assert!(report.rms_velocity_error_mps < 0.01, "{report:?}");
}
