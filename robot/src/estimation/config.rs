//! Settings of the state estimator, with documented defaults and validation, and its errors.

use thiserror::Error;

/// Settings of [`StateEstimator`](super::StateEstimator): noise terms of the linear Kalman filter
/// (Bledt et al. 2018) and the contact bookkeeping.
///
/// Process noises are white-noise densities: over a step of `dt_s` a term `sigma` adds
/// `sigma^2 * dt_s` to the variance. Measurement noises are standard deviations of one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorConfig {
    /// Gravitational acceleration along world -z, m/s^2. Default 9.81 (the simulator's).
    pub gravity_mps2: f64,
    /// Body position random walk beyond `v dt`, m/sqrt(s). Default 0.002.
    pub body_position_noise_m_per_sqrt_s: f64,
    /// Acceleration noise driving the body velocity (accelerometer white noise and orientation
    /// error times gravity; a constant or slowly drifting accelerometer bias is a state of its
    /// own, see [`accel_bias_random_walk_mps2_per_sqrt_s`](Self::accel_bias_random_walk_mps2_per_sqrt_s)),
    /// m/s^2/sqrt(Hz). Default 0.003: the simulator's IMU (0.02 m/s^2 white accelerometer
    /// noise and 0.001 rad orientation noise, times gravity, at 500 Hz) has about 0.001; three
    /// times that leaves room for model error. A larger value hands the velocity to leg
    /// odometry, which reads the feet's stance slip (a few cm/s in the simulator) as body
    /// motion.
    pub acceleration_noise_mps2_per_sqrt_hz: f64,
    /// Random walk of the accelerometer bias (body frame), m/s^2/sqrt(s). Default 0.001: a
    /// MEMS accelerometer's bias drifts with temperature by a few 0.01 m/s^2 over tens of
    /// minutes, and 0.001 allows about 0.03 m/s^2 in 15 min. With the acceleration noise
    /// `sigma_a` it sets how the bias is learnt once settled: steady-state standard deviation
    /// about `sqrt(sigma_a * sigma_b)` (0.0017 m/s^2 with the defaults) over a memory of about
    /// `sqrt(sigma_a / sigma_b)` (3 s), long against the few tenths of a second that a creeping
    /// stance foot misleads leg odometry, so stance slip barely leaks into the bias. 0 models
    /// a constant bias.
    pub accel_bias_random_walk_mps2_per_sqrt_s: f64,
    /// Random walk of a foot in contact (how much it may slip), m/sqrt(s). Default 0.01: the
    /// simulated feet creep 1-3 cm/s under load, so a foot may move about a centimetre over a
    /// second of stance; a smaller value makes the anchors drag the body estimate along.
    pub stance_foot_noise_m_per_sqrt_s: f64,
    /// Random walk of a foot in swing or just touching down, m/sqrt(s). Default 10 (the foot
    /// state then follows the leg kinematics and anchors nothing).
    pub swing_foot_noise_m_per_sqrt_s: f64,
    /// Leg kinematics measurement `p_foot - p_body = R foot_in_body(q)`, per axis, m. Default
    /// 0.004 (encoder noise, orientation error times the leg length, foot rolling, link
    /// tolerances; of 0.001, 0.002 and 0.004 the last gave the smallest errors standing and on
    /// the synthetic crawl of the tests).
    pub foot_position_noise_m: f64,
    /// Leg odometry measurement `v_body = -R (J qd + w x foot_in_body)` of a stance foot, per
    /// axis, m/s. Default 0.05 (joint rate noise times the leg length, small foot motion).
    pub foot_velocity_noise_mps: f64,
    /// Foot height measurement `p_foot_z = terrain height` of a stance foot, m. Default 0.002.
    pub foot_height_noise_m: f64,
    /// When no terrain height is given for a stance foot, hold the foot's estimated height at
    /// touchdown as its height measurement. Default true (keeps body z from drifting in stance).
    pub hold_touchdown_height: bool,
    /// After a touchdown, treat the foot as still swinging for this long, s (its foot state
    /// settles on the kinematics and its velocity is not trusted). The touchdown step itself is
    /// always treated so. Default 0.02 (ten steps at 500 Hz).
    pub touchdown_settle_s: f64,
    /// A settled stance foot whose leg odometry, low-passed, disagrees with the mean of the
    /// other settled feet by more than this horizontally is creeping: it anchors nothing and
    /// re-anchors where it is, m/s. Default 0.025. The chi-square gate on single samples only
    /// catches fast slips (its threshold is about 0.2 m/s at the odometry noise); a foot
    /// creeping back at 3-5 cm/s on a stair tread passes it and drags the estimate along
    /// (measured: 24 cm over Stairs II at mu 0.4). 0 turns the test off.
    pub creep_speed_mps: f64,
    /// Time constant of the low-pass on that disagreement, s. Default 0.05.
    pub creep_filter_s: f64,
    /// Initial standard deviation of the body position, m. Default 0.01.
    pub initial_position_std_m: f64,
    /// Initial standard deviation of the body velocity, m/s. Default 0.05.
    pub initial_velocity_std_mps: f64,
    /// Initial standard deviation of each foot position relative to the body, m. Default 0.01.
    pub initial_foot_std_m: f64,
    /// Initial standard deviation of each axis of the accelerometer bias (body frame; the
    /// estimate starts at zero), m/s^2. Default 0.1: about 10 mg, the turn-on bias of a
    /// consumer-grade MEMS accelerometer.
    pub initial_accel_bias_std_mps2: f64,
    /// Longest step accepted, s; a longer gap is rejected, not integrated. Default 0.1.
    pub max_dt_s: f64,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        EstimatorConfig {
            gravity_mps2: 9.81,
            body_position_noise_m_per_sqrt_s: 0.002,
            acceleration_noise_mps2_per_sqrt_hz: 0.003,
            accel_bias_random_walk_mps2_per_sqrt_s: 0.001,
            stance_foot_noise_m_per_sqrt_s: 0.01,
            swing_foot_noise_m_per_sqrt_s: 10.0,
            foot_position_noise_m: 0.004,
            foot_velocity_noise_mps: 0.05,
            foot_height_noise_m: 0.002,
            hold_touchdown_height: true,
            touchdown_settle_s: 0.02,
            creep_speed_mps: 0.025,
            creep_filter_s: 0.05,
            initial_position_std_m: 0.01,
            initial_velocity_std_mps: 0.05,
            initial_foot_std_m: 0.01,
            initial_accel_bias_std_mps2: 0.1,
            max_dt_s: 0.1,
        }
    }
}

/// Why the estimator cannot be built, reset or stepped. A rejected step leaves the state as it
/// was: the caller keeps the previous estimate, counts the rejection and decides what to do.
#[derive(Debug, Error, PartialEq)]
pub enum EstimatorError {
    /// A setting out of its range.
    #[error("invalid estimator setting `{field}`: {reason}")]
    InvalidConfig {
        /// The field's name.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The step length is not positive and finite.
    #[error("step length {dt_s} s must be positive and finite")]
    InvalidDt {
        /// The step length given, s.
        dt_s: f64,
    },
    /// The step length exceeds [`EstimatorConfig::max_dt_s`].
    #[error("step length {dt_s} s exceeds the largest accepted {max_dt_s} s")]
    DtTooLarge {
        /// The step length given, s.
        dt_s: f64,
        /// The limit, s.
        max_dt_s: f64,
    },
    /// NaN or infinity in an input.
    #[error("non-finite {0} in the estimator input")]
    NonFiniteInput(&'static str),
    /// The orientation quaternion is far from unit length.
    #[error("orientation quaternion has norm {norm}, not 1")]
    NonUnitOrientation {
        /// Its norm.
        norm: f64,
    },
    /// `update` was called before `reset`.
    #[error("the estimator has not been reset to an initial pose")]
    NotReset,
    /// The filter's innovation covariance was not positive definite or its result not finite:
    /// the step was dropped.
    #[error("numerical failure in the Kalman update: {0}")]
    Numerical(&'static str),
}

impl EstimatorConfig {
    /// Check every field; called by [`StateEstimator::new`](super::StateEstimator::new).
    pub fn validate(&self) -> Result<(), EstimatorError> {
        let positive = [
            ("gravity_mps2", self.gravity_mps2),
            (
                "acceleration_noise_mps2_per_sqrt_hz",
                self.acceleration_noise_mps2_per_sqrt_hz,
            ),
            (
                "swing_foot_noise_m_per_sqrt_s",
                self.swing_foot_noise_m_per_sqrt_s,
            ),
            ("foot_position_noise_m", self.foot_position_noise_m),
            ("foot_velocity_noise_mps", self.foot_velocity_noise_mps),
            ("foot_height_noise_m", self.foot_height_noise_m),
            ("initial_position_std_m", self.initial_position_std_m),
            ("initial_velocity_std_mps", self.initial_velocity_std_mps),
            ("initial_foot_std_m", self.initial_foot_std_m),
            (
                "initial_accel_bias_std_mps2",
                self.initial_accel_bias_std_mps2,
            ),
            ("max_dt_s", self.max_dt_s),
            ("creep_filter_s", self.creep_filter_s),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(EstimatorError::InvalidConfig {
                    field,
                    reason: format!("{value} must be positive and finite"),
                });
            }
        }
        let non_negative = [
            (
                "body_position_noise_m_per_sqrt_s",
                self.body_position_noise_m_per_sqrt_s,
            ),
            (
                "stance_foot_noise_m_per_sqrt_s",
                self.stance_foot_noise_m_per_sqrt_s,
            ),
            (
                "accel_bias_random_walk_mps2_per_sqrt_s",
                self.accel_bias_random_walk_mps2_per_sqrt_s,
            ),
            ("touchdown_settle_s", self.touchdown_settle_s),
            ("creep_speed_mps", self.creep_speed_mps),
        ];
        for (field, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(EstimatorError::InvalidConfig {
                    field,
                    reason: format!("{value} must be finite and >= 0"),
                });
            }
        }
        if self.swing_foot_noise_m_per_sqrt_s < self.stance_foot_noise_m_per_sqrt_s {
            return Err(EstimatorError::InvalidConfig {
                field: "swing_foot_noise_m_per_sqrt_s",
                reason: format!(
                    "{} must be at least stance_foot_noise_m_per_sqrt_s {}",
                    self.swing_foot_noise_m_per_sqrt_s, self.stance_foot_noise_m_per_sqrt_s
                ),
            });
        }
        Ok(())
    }
}
