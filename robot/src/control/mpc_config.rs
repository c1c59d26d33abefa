//! Settings of the linear MPC, with documented defaults and validation, and its errors.

use thiserror::Error;

/// Cost weights of the MPC: `sum_k (x_k - x_ref,k)^T Q (x_k - x_ref,k) + u_k^T R u_k`, with `Q`
/// diagonal and `R = force * I`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpcWeights {
    /// Roll, pitch, yaw error weights, 1/rad^2. Default `[25, 25, 10]` (a crawl lives on a level
    /// trunk: roll and pitch matter most).
    pub rpy: [f64; 3],
    /// CoM position error weights, 1/m^2. Default `[20, 20, 100]`.
    pub position: [f64; 3],
    /// Angular velocity error weights, s^2/rad^2. Default `[1, 1, 1]`.
    pub angular_velocity: [f64; 3],
    /// CoM velocity error weights, s^2/m^2. Default `[2, 2, 2]`.
    pub linear_velocity: [f64; 3],
    /// Weight on every force component, 1/N^2. Default `1e-5` (regularises internal forces).
    pub force: f64,
    /// Multiplier of `Q` at the last step of the horizon (terminal cost). Default `5`: without
    /// it the total normal force sags towards the end of the horizon.
    pub terminal_factor: f64,
}

impl Default for MpcWeights {
    fn default() -> Self {
        MpcWeights {
            rpy: [25.0, 25.0, 10.0],
            position: [20.0, 20.0, 100.0],
            angular_velocity: [1.0, 1.0, 1.0],
            linear_velocity: [2.0, 2.0, 2.0],
            force: 1e-5,
            terminal_factor: 5.0,
        }
    }
}

/// Settings of [`Mpc`](super::Mpc), fixed when it is built (the QP's structure depends on them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpcConfig {
    /// Number of steps in the horizon (at least 1). Default 10.
    pub horizon: usize,
    /// Step length, s (positive). Default 0.03 (a 0.3 s look-ahead).
    pub dt_s: f64,
    /// Smallest normal force on a stance foot, N (keeps feet loaded). Default 10.
    pub fz_min_n: f64,
    /// Largest normal force on a stance foot, N. Default 250 (1.4 times the canine's weight).
    pub fz_max_n: f64,
    /// Gravitational acceleration, m/s^2. Default 9.81.
    pub gravity_mps2: f64,
    /// Cost weights. Default [`MpcWeights::default`].
    pub weights: MpcWeights,
    /// Interior-point iteration limit; a solve that hits it falls back. Default 50 (a crawl
    /// solve takes about 11).
    pub max_iterations: u32,
    /// Clarabel's absolute and relative duality-gap tolerances (`tol_gap_abs`, `tol_gap_rel`).
    /// Default 1e-6: about 0.9 ms against 1.0 ms at 1e-8, total normal force within 1 N.
    pub gap_tolerance: f64,
}

impl Default for MpcConfig {
    fn default() -> Self {
        MpcConfig {
            horizon: 10,
            dt_s: 0.03,
            fz_min_n: 10.0,
            fz_max_n: 250.0,
            gravity_mps2: 9.81,
            weights: MpcWeights::default(),
            max_iterations: 50,
            gap_tolerance: 1e-6,
        }
    }
}

/// Why an MPC could not be built or a solve request is malformed. A solve that fails is not an
/// error: it is [`MpcStatus::Fallback`](super::MpcStatus::Fallback).
#[derive(Debug, Error, PartialEq)]
pub enum MpcError {
    /// A setting out of its range.
    #[error("invalid MPC setting `{field}`: {reason}")]
    InvalidConfig {
        /// The field's name.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Mass not positive or inertia not symmetric positive definite.
    #[error("invalid rigid body: mass {mass_kg} kg, inertia must be symmetric positive definite")]
    InvalidBody {
        /// The mass given.
        mass_kg: f64,
    },
    /// Clarabel refused the problem when it was built.
    #[error("clarabel setup failed: {0}")]
    SolverSetup(String),
    /// A per-step input slice has the wrong length.
    #[error("{what} has {found} steps, the horizon is {expected}")]
    HorizonMismatch {
        /// Which input.
        what: &'static str,
        /// The horizon.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// NaN or infinity in an input.
    #[error("non-finite {0} in the MPC input")]
    NonFiniteInput(&'static str),
    /// Friction coefficient not positive and finite.
    #[error("friction coefficient {0} must be positive and finite")]
    InvalidFriction(f64),
}

impl MpcConfig {
    /// Check every field; called by [`Mpc::new`](super::Mpc::new).
    pub fn validate(&self) -> Result<(), MpcError> {
        let bad =
            |field: &'static str, reason: String| Err(MpcError::InvalidConfig { field, reason });
        if self.horizon == 0 {
            return bad("horizon", "must be at least 1".to_owned());
        }
        if !(self.dt_s.is_finite() && self.dt_s > 0.0) {
            return bad(
                "dt_s",
                format!("{} s must be positive and finite", self.dt_s),
            );
        }
        if !(self.fz_min_n.is_finite() && self.fz_min_n >= 0.0) {
            return bad("fz_min_n", format!("{} N must be >= 0", self.fz_min_n));
        }
        if !(self.fz_max_n.is_finite() && self.fz_max_n > self.fz_min_n) {
            return bad(
                "fz_max_n",
                format!(
                    "{} N must exceed fz_min_n {} N",
                    self.fz_max_n, self.fz_min_n
                ),
            );
        }
        if !(self.gravity_mps2.is_finite() && self.gravity_mps2 >= 0.0) {
            return bad(
                "gravity_mps2",
                format!("{} must be >= 0", self.gravity_mps2),
            );
        }
        let w = &self.weights;
        let state_weights = w
            .rpy
            .iter()
            .chain(&w.position)
            .chain(&w.angular_velocity)
            .chain(&w.linear_velocity);
        for v in state_weights {
            if !(v.is_finite() && *v >= 0.0) {
                return bad(
                    "weights",
                    format!("state weight {v} must be finite and >= 0"),
                );
            }
        }
        if !(w.force.is_finite() && w.force > 0.0) {
            return bad("weights.force", format!("{} must be positive", w.force));
        }
        if !(w.terminal_factor.is_finite() && w.terminal_factor >= 0.0) {
            return bad(
                "weights.terminal_factor",
                format!("{} must be >= 0", w.terminal_factor),
            );
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be at least 1".to_owned());
        }
        if !(self.gap_tolerance.is_finite() && self.gap_tolerance > 0.0) {
            return bad(
                "gap_tolerance",
                format!("{} must be positive", self.gap_tolerance),
            );
        }
        Ok(())
    }
}
