//! Single-rigid-body model of the robot, linearised about the planned yaw (Di Carlo et al. 2018,
//! "Dynamic Locomotion in the MIT Cheetah 3 Through Convex Model-Predictive Control"), and its
//! exact zero-order-hold discretisation.
//!
//! State `x` (13): roll, pitch, yaw (rad); CoM position in world (m); angular velocity in world
//! (rad/s); CoM velocity in world (m/s); gravity (m/s^2, a constant state so the model stays
//! linear without an affine term). Input `u` (12): ground reaction forces on the feet in world,
//! N, leg order LF, RF, LB, RB, each `[fx, fy, fz]`.
//!
//! Continuous model, for small roll and pitch:
//! `d rpy/dt = Rz(yaw)^T w`, `dp/dt = v`, `dw/dt = I_w^-1 sum r_i x f_i`,
//! `dv/dt = sum f_i / m - g e_z`, with `I_w = Rz(yaw) I_body Rz(yaw)^T` and `r_i` the foot position
//! relative to the CoM in world.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use crate::kinematics::RigidBodyInertia;

/// Number of states.
pub const STATE_DIM: usize = 13;
/// Number of inputs (three force components per foot).
pub const INPUT_DIM: usize = 12;

/// Offsets of the state blocks in the 13-vector.
pub(crate) const RPY: usize = 0;
pub(crate) const POS: usize = 3;
pub(crate) const OMEGA: usize = 6;
pub(crate) const VEL: usize = 9;
pub(crate) const GRAVITY: usize = 12;

/// Continuous-time state matrix (13 x 13).
pub type StateMatrix = SMatrix<f64, STATE_DIM, STATE_DIM>;
/// Input matrix (13 x 12).
pub type InputMatrix = SMatrix<f64, STATE_DIM, INPUT_DIM>;
/// A state as a vector.
pub type StateVector = SVector<f64, STATE_DIM>;

/// The body state the MPC sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SrbState {
    /// Roll, pitch, yaw (Z-Y-X Euler angles, world from body), rad.
    pub rpy_rad: Vector3<f64>,
    /// CoM position in world, m.
    pub com_in_world_m: Vector3<f64>,
    /// Angular velocity in world axes, rad/s.
    pub angular_velocity_in_world_radps: Vector3<f64>,
    /// CoM velocity in world, m/s.
    pub com_velocity_in_world_mps: Vector3<f64>,
}

impl SrbState {
    /// At rest, level, with the CoM at `com_in_world_m` and heading `yaw_rad`.
    pub fn at_rest(com_in_world_m: Vector3<f64>, yaw_rad: f64) -> SrbState {
        SrbState {
            rpy_rad: Vector3::new(0.0, 0.0, yaw_rad),
            com_in_world_m,
            angular_velocity_in_world_radps: Vector3::zeros(),
            com_velocity_in_world_mps: Vector3::zeros(),
        }
    }

    /// The 13-vector `[rpy, p, w, v, g]`.
    pub fn to_vector(&self, gravity_mps2: f64) -> StateVector {
        let mut x = StateVector::zeros();
        x.fixed_rows_mut::<3>(RPY).copy_from(&self.rpy_rad);
        x.fixed_rows_mut::<3>(POS).copy_from(&self.com_in_world_m);
        x.fixed_rows_mut::<3>(OMEGA)
            .copy_from(&self.angular_velocity_in_world_radps);
        x.fixed_rows_mut::<3>(VEL)
            .copy_from(&self.com_velocity_in_world_mps);
        x[GRAVITY] = gravity_mps2;
        x
    }

    /// The state from a 13-vector (the gravity entry is dropped).
    pub fn from_vector(x: &StateVector) -> SrbState {
        SrbState {
            rpy_rad: x.fixed_rows::<3>(RPY).into_owned(),
            com_in_world_m: x.fixed_rows::<3>(POS).into_owned(),
            angular_velocity_in_world_radps: x.fixed_rows::<3>(OMEGA).into_owned(),
            com_velocity_in_world_mps: x.fixed_rows::<3>(VEL).into_owned(),
        }
    }

    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        [
            &self.rpy_rad,
            &self.com_in_world_m,
            &self.angular_velocity_in_world_radps,
            &self.com_velocity_in_world_mps,
        ]
        .iter()
        .all(|v| v.iter().all(|c| c.is_finite()))
    }
}

/// Mass and inertia of the single rigid body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SrbBody {
    /// Total mass, kg.
    pub mass_kg: f64,
    /// Rotational inertia about the CoM in body axes, kg m^2 (symmetric positive definite).
    pub inertia_in_body_kgm2: Matrix3<f64>,
}

impl SrbBody {
    /// The whole robot as one body, e.g. from [`QuadrupedModel::composite_inertia`].
    ///
    /// [`QuadrupedModel::composite_inertia`]: crate::kinematics::QuadrupedModel::composite_inertia
    pub fn from_inertia(inertia: &RigidBodyInertia) -> SrbBody {
        SrbBody {
            mass_kg: inertia.mass_kg,
            inertia_in_body_kgm2: inertia.inertia_about_com_kgm2,
        }
    }

    /// True when the mass is positive and finite and the inertia symmetric positive definite.
    pub fn is_valid(&self) -> bool {
        let i = &self.inertia_in_body_kgm2;
        self.mass_kg.is_finite()
            && self.mass_kg > 0.0
            && i.iter().all(|v| v.is_finite())
            && (i - i.transpose()).norm() <= 1e-9 * i.norm()
            && i.cholesky().is_some()
    }
}

/// `Rz(yaw)`.
pub(crate) fn yaw_rotation(yaw_rad: f64) -> Matrix3<f64> {
    let (s, c) = yaw_rad.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// `[r]x`, the cross-product matrix.
pub(crate) fn skew(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

/// One step of the discrete model, `x_{k+1} = a x_k + b u_k`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscreteSrb {
    /// State transition (13 x 13).
    pub a: StateMatrix,
    /// Input matrix (13 x 12).
    pub b: InputMatrix,
}

impl DiscreteSrb {
    /// Exact zero-order-hold discretisation over `dt_s` of the model linearised about `yaw_rad`,
    /// with feet at `foot_from_com_in_world_m` (m). `inertia_world_inv` is `I_w^-1` for that yaw
    /// (see [`world_inertia_inverse`]).
    ///
    /// The continuous `A` is nilpotent (`A^3 = 0`) and `A^2 B = 0`, so
    /// `Ad = I + A dt + A^2 dt^2 / 2` and `Bd = B dt + A B dt^2 / 2` are exact, not truncations:
    /// a free-falling body lands exactly where `p + v dt - g dt^2 / 2` says.
    pub fn new(
        mass_kg: f64,
        inertia_world_inv: &Matrix3<f64>,
        yaw_rad: f64,
        foot_from_com_in_world_m: &[Vector3<f64>; 4],
        dt_s: f64,
    ) -> DiscreteSrb {
        let mut a = StateMatrix::zeros();
        a.fixed_view_mut::<3, 3>(RPY, OMEGA)
            .copy_from(&yaw_rotation(yaw_rad).transpose());
        a.fixed_view_mut::<3, 3>(POS, VEL)
            .copy_from(&Matrix3::identity());
        a[(VEL + 2, GRAVITY)] = -1.0;
        let mut b = InputMatrix::zeros();
        let inv_mass = 1.0 / mass_kg;
        for (i, r) in foot_from_com_in_world_m.iter().enumerate() {
            b.fixed_view_mut::<3, 3>(OMEGA, 3 * i)
                .copy_from(&(inertia_world_inv * skew(r)));
            b.fixed_view_mut::<3, 3>(VEL, 3 * i)
                .copy_from(&(Matrix3::identity() * inv_mass));
        }
        let a2 = a * a;
        let ad = StateMatrix::identity() + a * dt_s + a2 * (0.5 * dt_s * dt_s);
        let bd = b * dt_s + a * b * (0.5 * dt_s * dt_s);
        DiscreteSrb { a: ad, b: bd }
    }

    /// `x_{k+1}` from `x_k` and the forces.
    pub fn step(&self, x: &StateVector, u: &SVector<f64, INPUT_DIM>) -> StateVector {
        self.a * x + self.b * u
    }
}

/// `I_w^-1 = Rz(yaw) I_body^-1 Rz(yaw)^T`; `None` when the inertia is singular.
pub fn world_inertia_inverse(
    inertia_in_body_kgm2: &Matrix3<f64>,
    yaw_rad: f64,
) -> Option<Matrix3<f64>> {
    let rz = yaw_rotation(yaw_rad);
    inertia_in_body_kgm2
        .try_inverse()
        .map(|inv| rz * inv * rz.transpose())
}

/// One step of the model written the way the QP's equality rows hold it:
/// `e x_{k+1} = f x_k + g u_k`. The velocity rows are the plain integrators
/// (`w_{k+1} = w_k + dt I_w^-1 sum r_i x f_i`, `v_{k+1} = v_k + dt (sum f_i / m - g e_z)`); the
/// orientation and position rows use the mean of the old and new velocities
/// (`p_{k+1} = p_k + dt (v_k + v_{k+1}) / 2`, likewise `rpy` with `Rz^T w`). Velocities are linear
/// in time over a step with constant forces, so this is exactly [`DiscreteSrb`] (the test checks
/// `e Ad = f` and `e Bd = g`), with far fewer non-zeros: the forces enter 6 rows instead of 12,
/// which shrinks clarabel's KKT factor by about a quarter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct StepRows {
    pub(crate) e: StateMatrix,
    pub(crate) f: StateMatrix,
    pub(crate) g: InputMatrix,
}

impl StepRows {
    /// The rows for one step; arguments as for [`DiscreteSrb::new`].
    pub(crate) fn new(
        mass_kg: f64,
        inertia_world_inv: &Matrix3<f64>,
        yaw_rad: f64,
        foot_from_com_in_world_m: &[Vector3<f64>; 4],
        dt_s: f64,
    ) -> StepRows {
        let half = 0.5 * dt_s;
        let rz_t = yaw_rotation(yaw_rad).transpose();
        let mut e = StateMatrix::identity();
        let mut f = StateMatrix::identity();
        e.fixed_view_mut::<3, 3>(RPY, OMEGA)
            .copy_from(&(-half * rz_t));
        f.fixed_view_mut::<3, 3>(RPY, OMEGA)
            .copy_from(&(half * rz_t));
        e.fixed_view_mut::<3, 3>(POS, VEL)
            .copy_from(&(-half * Matrix3::identity()));
        f.fixed_view_mut::<3, 3>(POS, VEL)
            .copy_from(&(half * Matrix3::identity()));
        f[(VEL + 2, GRAVITY)] = -dt_s;
        let mut g = InputMatrix::zeros();
        for (i, r) in foot_from_com_in_world_m.iter().enumerate() {
            g.fixed_view_mut::<3, 3>(OMEGA, 3 * i)
                .copy_from(&(dt_s * inertia_world_inv * skew(r)));
            g.fixed_view_mut::<3, 3>(VEL, 3 * i)
                .copy_from(&(Matrix3::identity() * (dt_s / mass_kg)));
        }
        StepRows { e, f, g }
    }
}

/// Orientation-rate entries that can be non-zero: `Rz^T` has zeros at (0,2), (1,2), (2,0), (2,1)
/// for every yaw.
const RPY_OMEGA: [(usize, usize); 5] = [(0, 0), (0, 1), (1, 0), (1, 1), (2, 2)];

/// Entries of [`StepRows::e`] that can be non-zero (row, column), whatever the yaw.
pub(crate) fn e_pattern() -> impl Iterator<Item = (usize, usize)> {
    let diagonal = (0..STATE_DIM).map(|i| (i, i));
    let rpy_omega = RPY_OMEGA.into_iter().map(|(r, c)| (RPY + r, OMEGA + c));
    let pos_vel = (0..3).map(|i| (POS + i, VEL + i));
    diagonal.chain(rpy_omega).chain(pos_vel)
}

/// Entries of [`StepRows::f`] that can be non-zero: those of `e` plus gravity into `v_z`.
pub(crate) fn f_pattern() -> impl Iterator<Item = (usize, usize)> {
    e_pattern().chain(std::iter::once((VEL + 2, GRAVITY)))
}

/// Entries of [`StepRows::g`] that can be non-zero, whatever the yaw and feet.
pub(crate) fn g_pattern() -> impl Iterator<Item = (usize, usize)> {
    (0..INPUT_DIM).flat_map(|col| {
        let rotational = (0..3).map(move |r| (OMEGA + r, col));
        rotational.chain(std::iter::once((VEL + col % 3, col)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn feet() -> [Vector3<f64>; 4] {
        [
            Vector3::new(0.22, 0.16, -0.35),
            Vector3::new(0.22, -0.16, -0.35),
            Vector3::new(-0.22, 0.16, -0.35),
            Vector3::new(-0.22, -0.16, -0.35),
        ]
    }

    fn body() -> SrbBody {
        SrbBody {
            mass_kg: 18.0,
            inertia_in_body_kgm2: Matrix3::from_diagonal(&Vector3::new(0.15, 0.4, 0.45)),
        }
    }

    #[test]
    fn free_fall_step_is_exact() {
        let body = body();
        let dt = 0.03;
        let g = 9.81;
        let inv = world_inertia_inverse(&body.inertia_in_body_kgm2, 0.7).unwrap_or_default();
        let model = DiscreteSrb::new(body.mass_kg, &inv, 0.7, &feet(), dt);
        let state = SrbState {
            rpy_rad: Vector3::new(0.0, 0.0, 0.7),
            com_in_world_m: Vector3::new(1.0, 2.0, 0.4),
            angular_velocity_in_world_radps: Vector3::new(0.0, 0.0, 0.5),
            com_velocity_in_world_mps: Vector3::new(0.3, -0.1, 0.2),
        };
        let next = SrbState::from_vector(&model.step(&state.to_vector(g), &SVector::zeros()));
        let v = state.com_velocity_in_world_mps;
        let expected_p = state.com_in_world_m + v * dt + Vector3::new(0.0, 0.0, -0.5 * g * dt * dt);
        assert!((next.com_in_world_m - expected_p).norm() < 1e-15);
        let expected_v = v + Vector3::new(0.0, 0.0, -g * dt);
        assert!((next.com_velocity_in_world_mps - expected_v).norm() < 1e-15);
        // Spinning about world z at constant rate only changes yaw.
        assert!((next.rpy_rad - Vector3::new(0.0, 0.0, 0.7 + 0.5 * dt)).norm() < 1e-15);
        assert_eq!(
            next.angular_velocity_in_world_radps,
            state.angular_velocity_in_world_radps
        );
    }

    #[test]
    fn weight_carried_by_four_symmetric_feet_keeps_the_body_still() {
        let body = body();
        let g = 9.81;
        let inv = world_inertia_inverse(&body.inertia_in_body_kgm2, 0.0).unwrap_or_default();
        let model = DiscreteSrb::new(body.mass_kg, &inv, 0.0, &feet(), 0.03);
        let state = SrbState::at_rest(Vector3::new(0.0, 0.0, 0.37), 0.0);
        let mut u = SVector::<f64, INPUT_DIM>::zeros();
        for leg in 0..4 {
            u[3 * leg + 2] = body.mass_kg * g / 4.0;
        }
        let x = state.to_vector(g);
        assert!((model.step(&x, &u) - x).norm() < 1e-12);
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // (r, c) index three matrices and three masks alike
    fn sparse_step_rows_are_the_exact_discretisation_inside_their_pattern() {
        let body = body();
        let mut in_e = [[false; STATE_DIM]; STATE_DIM];
        e_pattern().for_each(|(r, c)| in_e[r][c] = true);
        let mut in_f = [[false; STATE_DIM]; STATE_DIM];
        f_pattern().for_each(|(r, c)| in_f[r][c] = true);
        let mut in_g = [[false; INPUT_DIM]; STATE_DIM];
        g_pattern().for_each(|(r, c)| in_g[r][c] = true);
        assert_eq!(e_pattern().count(), 13 + 5 + 3);
        assert_eq!(g_pattern().count(), 12 * 4);
        for yaw in [-2.0, 0.0, 0.3, 1.7] {
            let inv = world_inertia_inverse(&body.inertia_in_body_kgm2, yaw).unwrap_or_default();
            let dense = DiscreteSrb::new(body.mass_kg, &inv, yaw, &feet(), 0.03);
            let rows = StepRows::new(body.mass_kg, &inv, yaw, &feet(), 0.03);
            // e x_{k+1} = e (Ad x + Bd u) must equal f x + g u for all x, u.
            assert!((rows.e * dense.a - rows.f).norm() < 1e-14);
            assert!((rows.e * dense.b - rows.g).norm() < 1e-14);
            for r in 0..STATE_DIM {
                for c in 0..STATE_DIM {
                    assert!(in_e[r][c] || rows.e[(r, c)] == 0.0, "E({r},{c})");
                    assert!(in_f[r][c] || rows.f[(r, c)] == 0.0, "F({r},{c})");
                }
                for c in 0..INPUT_DIM {
                    assert!(in_g[r][c] || rows.g[(r, c)] == 0.0, "G({r},{c})");
                }
            }
        }
    }
}
