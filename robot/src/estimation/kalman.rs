//! The linear Kalman filter's fixed-size algebra: state layout, prediction and a Joseph-form
//! correction. Pure functions of values: the caller commits the result only when it is finite.

use nalgebra::{SMatrix, SVector};

/// Length of the state `[p_body, v_body, p_foot_LF, p_foot_RF, p_foot_LB, p_foot_RB, b_accel]`:
/// positions and velocity in the world frame (m, m/s), the accelerometer bias in the body (IMU)
/// frame (m/s^2).
pub const STATE_DIM: usize = 21;
/// Rows of the measurement: 12 foot positions relative to the body, 12 body velocities from leg
/// odometry, 4 foot heights.
pub const MEASUREMENT_DIM: usize = 28;

/// The filter state, see [`STATE_DIM`].
pub type StateVector = SVector<f64, STATE_DIM>;
/// A state covariance or transition.
pub type StateMatrix = SMatrix<f64, STATE_DIM, STATE_DIM>;
/// A measurement vector (or the diagonal of its noise covariance), see [`MEASUREMENT_DIM`].
pub type MeasurementVector = SVector<f64, MEASUREMENT_DIM>;
/// The measurement matrix `H`, `z = H x + noise`.
pub type MeasurementMatrix = SMatrix<f64, MEASUREMENT_DIM, STATE_DIM>;

/// First index of the body position in the state.
pub(crate) const BODY_POSITION: usize = 0;
/// First index of the body velocity in the state.
pub(crate) const BODY_VELOCITY: usize = 3;

/// First index of the accelerometer bias (body frame) in the state.
pub(crate) const ACCEL_BIAS: usize = 18;

/// First index of foot `leg`'s position in the state.
pub(crate) const fn foot_position(leg: usize) -> usize {
    6 + 3 * leg
}

/// First measurement row of foot `leg`'s position relative to the body.
pub(crate) const fn relative_position_row(leg: usize) -> usize {
    3 * leg
}

/// First measurement row of the body velocity seen through foot `leg`.
pub(crate) const fn odometry_row(leg: usize) -> usize {
    12 + 3 * leg
}

/// Measurement row of foot `leg`'s height.
pub(crate) const fn height_row(leg: usize) -> usize {
    24 + leg
}

/// Mean and covariance of the filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Gaussian {
    /// Mean.
    pub(crate) x: StateVector,
    /// Covariance, symmetric positive definite.
    pub(crate) p: StateMatrix,
}

impl Gaussian {
    /// `x' = A x + b`, `P' = A P A^T + Q` with `Q` diagonal.
    pub(crate) fn predicted(
        &self,
        a: &StateMatrix,
        b: &StateVector,
        q_diagonal: &StateVector,
    ) -> Gaussian {
        let x = a * self.x + b;
        let mut p = a * self.p * a.transpose();
        for i in 0..STATE_DIM {
            p[(i, i)] += q_diagonal[i];
        }
        Gaussian { x, p }
    }

    /// Kalman correction with `z = H x + v`, `v ~ N(0, diag(r_diagonal))`, covariance in Joseph
    /// form `(I - K H) P (I - K H)^T + K R K^T`, then symmetrised. A row of `H` that is all zero,
    /// with a zero entry in `z`, carries no information (its gain column is zero).
    ///
    /// Errors when the innovation covariance is not positive definite or the result not finite.
    pub(crate) fn corrected(
        &self,
        h: &MeasurementMatrix,
        z: &MeasurementVector,
        r_diagonal: &MeasurementVector,
    ) -> Result<Gaussian, &'static str> {
        let hp = h * self.p;
        let mut s = hp * h.transpose();
        for i in 0..MEASUREMENT_DIM {
            s[(i, i)] += r_diagonal[i];
        }
        let s = (s + s.transpose()) * 0.5;
        let cholesky = s
            .cholesky()
            .ok_or("innovation covariance not positive definite")?;
        // K^T = S^-1 H P (S and P symmetric).
        let gain = cholesky.solve(&hp).transpose();
        let x = self.x + gain * (z - h * self.x);
        let i_kh = StateMatrix::identity() - gain * h;
        let mut gain_r = gain;
        for (j, mut column) in gain_r.column_iter_mut().enumerate() {
            column *= r_diagonal[j];
        }
        let p = i_kh * self.p * i_kh.transpose() + gain_r * gain.transpose();
        let p = (p + p.transpose()) * 0.5;
        if !x.iter().chain(p.iter()).all(|v| v.is_finite()) {
            return Err("non-finite state after the correction");
        }
        Ok(Gaussian { x, p })
    }
}
