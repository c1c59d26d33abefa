//! State estimation from the IMU, joint encoders and contact (sans-IO).
//!
//! [`StateEstimator`] is the linear Kalman filter of MIT Cheetah 3 (Bledt et al. 2018): state
//! `[p_body, v_body, p_foot x 4]` in the world frame and the accelerometer bias `b_accel` in the
//! body frame (21), orientation taken from the IMU's AHRS, the bias-corrected accelerometer
//! driving the prediction and leg kinematics (foot positions, leg odometry, foot heights)
//! correcting it (and, through the velocity, estimating the bias). Feet in contact are anchors; swinging feet follow the kinematics.
//! Frames: world z up, gravity -z; the IMU frame is the body (trunk) frame. Per-leg arrays follow
//! [`Leg`](foothold_protocol::Leg) order (LF, RF, LB, RB).
//!
//! Invariant: a rejected step (bad input, numerical failure) changes nothing; no NaN reaches the
//! filter. Choosing ground truth instead of the estimate is the caller's switch:
//! [`BodyState::from_ground_truth`] gives the same type.

/// Settings, defaults, validation and errors.
mod config;
/// Contact confirmed by foot forces from joint torques.
mod contact;
/// The filter: contact phases, prediction and measurement models.
mod estimator;
/// Per-step input, validation and conversion from wire messages.
mod input;
/// Fixed-size Kalman algebra and the state layout.
mod kalman;
/// The published body state and its ground-truth counterpart.
mod state;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod walking_tests;

pub use config::{EstimatorConfig, EstimatorError};
pub use contact::{ContactConfig, ContactEstimate, ContactEstimator};
pub use estimator::StateEstimator;
pub use input::{EstimatorInput, ImuReading, InputError, JointReadings};
pub use kalman::{MEASUREMENT_DIM, STATE_DIM, StateMatrix};
pub use state::BodyState;
