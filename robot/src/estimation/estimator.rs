//! The state estimator: a linear Kalman filter over body position, body velocity and the four
//! foot positions (world frame) and the accelerometer bias (body frame), fusing the IMU with
//! leg kinematics (Bledt et al. 2018, "MIT Cheetah 3", section on state estimation).
//! Orientation comes from the IMU's AHRS.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::config::{EstimatorConfig, EstimatorError};
use super::contact::{ContactConfig, ContactEstimator};
use super::input::EstimatorInput;
use super::kalman::{
    ACCEL_BIAS, BODY_POSITION, BODY_VELOCITY, Gaussian, MeasurementMatrix, MeasurementVector,
    StateMatrix, StateVector, foot_position, height_row, odometry_row, relative_position_row,
};
use super::state::BodyState;
use crate::kinematics::{LegKinematics, QuadrupedModel};

/// Chi-square gate (3 degrees of freedom, 99.9 %) on a stance foot's odometry innovation.
const SLIP_GATE_CHI2: f64 = 16.27;

/// Contact phase of one leg, as the filter tracks it.
#[derive(Clone, Copy, Debug, PartialEq)]
enum LegPhase {
    /// Off the ground.
    Swing,
    /// On the ground for `since_s` seconds (0 on the touchdown step); `held_z_m` is the foot's
    /// estimated height while it settled, the height measurement once it has.
    Stance { since_s: f64, held_z_m: f64 },
}

/// Body state estimator. Build it once with [`StateEstimator::new`], [`reset`] it to the
/// initial pose, then [`update`] it at every IMU/encoder step; everything is fixed-size and
/// allocation-free after `new`.
///
/// Process model (world frame, `R` = IMU orientation, `g = [0, 0, -gravity]`, `f` the
/// accelerometer reading and `b` its bias, both in the body frame):
/// `p += v dt + (R (f - b) + g) dt^2 / 2`, `v += (R (f - b) + g) dt`, feet constant, with a
/// small foot random walk in stance and a huge one in swing (and while a touchdown settles), and
/// `b` a slow random walk. The bias is observable through leg odometry and the anchored feet:
/// a bias the filter has not removed makes the IMU-propagated velocity drift away from them.
/// Measurements per leg: `p_foot - p_body = R foot_in_body(q)` always; for settled stance feet
/// `v_body = v_roll - R (J qd + w x foot_in_body(q))` (the foot does not slide; its centre rolls
/// at `v_roll`, see [`LegKinematics::rolling_velocity_in_body`]) and `p_foot_z` = the
/// terrain height given, or the height held since touchdown. Measurements that do not apply
/// have zero rows (no information), so the update is one fixed 28-row correction.
///
/// [`reset`]: StateEstimator::reset
/// [`update`]: StateEstimator::update
#[derive(Clone, Debug)]
pub struct StateEstimator {
    config: EstimatorConfig,
    legs: [LegKinematics; 4],
    contact: ContactEstimator,
    filter: Gaussian,
    phases: [LegPhase; 4],
    /// Per leg, the low-passed disagreement of its odometry with the other settled feet's,
    /// world frame, m/s (zero off the ground).
    creep_mps: [Vector3<f64>; 4],
    state: BodyState,
    is_reset: bool,
    rejected_steps: u64,
}

impl StateEstimator {
    /// An estimator for `model`; call [`StateEstimator::reset`] before the first update.
    pub fn new(
        config: EstimatorConfig,
        model: &QuadrupedModel,
    ) -> Result<StateEstimator, EstimatorError> {
        config.validate()?;
        Ok(StateEstimator {
            config,
            legs: model.legs().clone(),
            contact: ContactEstimator::new(ContactConfig::default(), model)?,
            filter: Gaussian {
                x: StateVector::zeros(),
                p: StateMatrix::identity(),
            },
            phases: [LegPhase::Swing; 4],
            creep_mps: [Vector3::zeros(); 4],
            state: BodyState::default(),
            is_reset: false,
            rejected_steps: 0,
        })
    }

    /// Start from a known pose at rest, standing: feet from forward kinematics of `q_rad`, all
    /// four in settled stance at their current heights, velocity zero, covariance from the
    /// config's initial standard deviations (the feet's relative to the body). A non-finite pose
    /// or angle changes nothing.
    pub fn reset(
        &mut self,
        world_from_body: Isometry3<f64>,
        q_rad: &[[f64; 3]; 4],
    ) -> Result<(), EstimatorError> {
        let pose_finite = world_from_body
            .translation
            .vector
            .iter()
            .chain(world_from_body.rotation.coords.iter())
            .all(|v| v.is_finite());
        if !pose_finite {
            return Err(EstimatorError::NonFiniteInput("reset pose"));
        }
        if !q_rad.iter().flatten().all(|v| v.is_finite()) {
            return Err(EstimatorError::NonFiniteInput("reset joint angle"));
        }
        let c = &self.config;
        let body_variance = c.initial_position_std_m.powi(2);
        let mut x = StateVector::zeros();
        let mut p = StateMatrix::zeros();
        x.fixed_rows_mut::<3>(BODY_POSITION)
            .copy_from(&world_from_body.translation.vector);
        // The feet are placed relative to the body: body and feet share the body's absolute
        // uncertainty (fully correlated), and each foot adds its own. A first noisy kinematic
        // measurement then moves the feet, not the body.
        let positions = [
            BODY_POSITION,
            foot_position(0),
            foot_position(1),
            foot_position(2),
            foot_position(3),
        ];
        for &row in &positions {
            for &column in &positions {
                p.fixed_view_mut::<3, 3>(row, column)
                    .fill_diagonal(body_variance);
            }
        }
        p.fixed_view_mut::<3, 3>(BODY_VELOCITY, BODY_VELOCITY)
            .fill_diagonal(c.initial_velocity_std_mps.powi(2));
        // The bias starts at zero, uncorrelated with the pose (a reset is a fresh filter: what
        // an earlier run learned about the bias is dropped with the rest).
        p.fixed_view_mut::<3, 3>(ACCEL_BIAS, ACCEL_BIAS)
            .fill_diagonal(c.initial_accel_bias_std_mps2.powi(2));
        let mut feet_in_world_m = [Vector3::zeros(); 4];
        for (leg, kinematics) in self.legs.iter().enumerate() {
            let foot =
                world_from_body.transform_point(&kinematics.foot_in_body(&q_rad[leg]).into());
            feet_in_world_m[leg] = foot.coords;
            let row = foot_position(leg);
            x.fixed_rows_mut::<3>(row).copy_from(&foot.coords);
            p.fixed_view_mut::<3, 3>(row, row)
                .fill_diagonal(body_variance + c.initial_foot_std_m.powi(2));
            self.phases[leg] = LegPhase::Stance {
                since_s: f64::INFINITY,
                held_z_m: foot.z,
            };
        }
        self.filter = Gaussian { x, p };
        self.creep_mps = [Vector3::zeros(); 4];
        self.state = BodyState {
            world_from_body,
            linear_velocity_in_world_mps: Vector3::zeros(),
            angular_velocity_in_world_radps: Vector3::zeros(),
            feet_in_world_m,
            contact: [true; 4],
        };
        self.is_reset = true;
        Ok(())
    }

    /// One filter step. On any error the state, covariance and contact bookkeeping stay as they
    /// were, the rejection is counted ([`StateEstimator::rejected_steps`]) and the caller keeps
    /// [`StateEstimator::state`].
    pub fn update(&mut self, input: &EstimatorInput) -> Result<&BodyState, EstimatorError> {
        match self.step(input) {
            Ok(()) => Ok(&self.state),
            Err(error) => {
                self.rejected_steps += 1;
                Err(error)
            }
        }
    }

    /// The latest estimate.
    pub fn state(&self) -> &BodyState {
        &self.state
    }

    /// The filter's covariance, in the order `[p_body, v_body, p_foot x 4, b_accel]` (m, m/s,
    /// m/s^2; the bias in the body frame).
    pub fn covariance(&self) -> &StateMatrix {
        &self.filter.p
    }

    /// Standard deviation of the body position per world axis, m.
    pub fn position_std_m(&self) -> Vector3<f64> {
        self.filter
            .p
            .fixed_view::<3, 3>(BODY_POSITION, BODY_POSITION)
            .diagonal()
            .map(|v| v.max(0.0).sqrt())
    }

    /// The estimated accelerometer bias, body (IMU) frame, m/s^2: the filter subtracts it from
    /// the specific force before integrating.
    pub fn accel_bias_mps2(&self) -> Vector3<f64> {
        self.filter.x.fixed_rows::<3>(ACCEL_BIAS).into_owned()
    }

    /// Standard deviation of the accelerometer bias estimate per body axis, m/s^2.
    pub fn accel_bias_std_mps2(&self) -> Vector3<f64> {
        self.filter
            .p
            .fixed_view::<3, 3>(ACCEL_BIAS, ACCEL_BIAS)
            .diagonal()
            .map(|v| v.max(0.0).sqrt())
    }

    /// Steps rejected since construction (bad input or numerical failure).
    pub fn rejected_steps(&self) -> u64 {
        self.rejected_steps
    }

    /// Whether [`StateEstimator::reset`] has been called.
    pub fn is_reset(&self) -> bool {
        self.is_reset
    }

    /// The contact confirmation for this model's legs (default [`ContactConfig`]): a planned
    /// stance is fed to [`StateEstimator::update`] as contact only when the joint torques show
    /// the foot carrying load (see the module docs).
    pub fn contact_estimator(&self) -> &ContactEstimator {
        &self.contact
    }

    /// The settings.
    pub fn config(&self) -> &EstimatorConfig {
        &self.config
    }

    /// Predict, correct, and commit only if everything succeeded.
    fn step(&mut self, input: &EstimatorInput) -> Result<(), EstimatorError> {
        if !self.is_reset {
            return Err(EstimatorError::NotReset);
        }
        input.validate(self.config.max_dt_s)?;
        let c = &self.config;
        let dt_s = input.dt_s;
        // Validated within 1e-2 of unit norm: renormalising is safe and keeps R orthonormal.
        let world_from_body = UnitQuaternion::new_normalize(*input.world_from_body.quaternion());
        let rotation: Matrix3<f64> = *world_from_body.to_rotation_matrix().matrix();

        // Contact phases after this step; a leg "settles" on its touchdown step and for
        // `touchdown_settle_s` after.
        let mut phases = self.phases;
        let mut settled = [false; 4];
        for (leg, phase) in phases.iter_mut().enumerate() {
            *phase = match (input.contact[leg], *phase) {
                (false, _) => LegPhase::Swing,
                (true, LegPhase::Swing) => LegPhase::Stance {
                    since_s: 0.0,
                    held_z_m: self.filter.x[foot_position(leg) + 2],
                },
                (true, LegPhase::Stance { since_s, held_z_m }) => LegPhase::Stance {
                    since_s: since_s + dt_s,
                    held_z_m,
                },
            };
            settled[leg] = matches!(*phase, LegPhase::Stance { since_s, .. }
                if since_s > c.touchdown_settle_s);
        }

        // Prediction. The known part `R f + g` enters as the input term; the bias enters through
        // `A`: d p / d b = -R dt^2 / 2, d v / d b = -R dt.
        let acceleration_in_world =
            rotation * input.specific_force_in_body_mps2 - Vector3::new(0.0, 0.0, c.gravity_mps2);
        let mut a = StateMatrix::identity();
        a.fixed_view_mut::<3, 3>(BODY_POSITION, BODY_VELOCITY)
            .fill_diagonal(dt_s);
        a.fixed_view_mut::<3, 3>(BODY_POSITION, ACCEL_BIAS)
            .copy_from(&(rotation * (-0.5 * dt_s * dt_s)));
        a.fixed_view_mut::<3, 3>(BODY_VELOCITY, ACCEL_BIAS)
            .copy_from(&(rotation * -dt_s));
        let mut b = StateVector::zeros();
        b.fixed_rows_mut::<3>(BODY_POSITION)
            .copy_from(&(acceleration_in_world * (0.5 * dt_s * dt_s)));
        b.fixed_rows_mut::<3>(BODY_VELOCITY)
            .copy_from(&(acceleration_in_world * dt_s));
        // A planted ball foot rolls: its centre (the foot point) moves by `w_foot x (r n)`.
        let angular_velocity_in_body = input.angular_velocity_in_body_radps;
        let up_in_body = rotation.transpose() * Vector3::z();
        let mut rolling_in_world = [Vector3::zeros(); 4];
        for (leg, kinematics) in self.legs.iter().enumerate() {
            if matches!(phases[leg], LegPhase::Stance { .. }) {
                rolling_in_world[leg] = rotation
                    * kinematics.rolling_velocity_in_body(
                        &input.q_rad[leg],
                        &input.qd_radps[leg],
                        &angular_velocity_in_body,
                        &up_in_body,
                    );
                b.fixed_rows_mut::<3>(foot_position(leg))
                    .copy_from(&(rolling_in_world[leg] * dt_s));
            }
        }
        let mut q_diagonal = StateVector::zeros();
        q_diagonal
            .fixed_rows_mut::<3>(BODY_POSITION)
            .fill(c.body_position_noise_m_per_sqrt_s.powi(2) * dt_s);
        q_diagonal
            .fixed_rows_mut::<3>(BODY_VELOCITY)
            .fill(c.acceleration_noise_mps2_per_sqrt_hz.powi(2) * dt_s);
        q_diagonal
            .fixed_rows_mut::<3>(ACCEL_BIAS)
            .fill(c.accel_bias_random_walk_mps2_per_sqrt_s.powi(2) * dt_s);
        for (leg, &is_settled) in settled.iter().enumerate() {
            let foot_noise = if is_settled {
                c.stance_foot_noise_m_per_sqrt_s
            } else {
                c.swing_foot_noise_m_per_sqrt_s
            };
            q_diagonal
                .fixed_rows_mut::<3>(foot_position(leg))
                .fill(foot_noise.powi(2) * dt_s);
        }
        let predicted = self.filter.predicted(&a, &b, &q_diagonal);

        // Leg odometry of the settled feet, and the creep test: each against the mean of the
        // others, low-passed.
        let legs_now: [(Vector3<f64>, Matrix3<f64>); 4] =
            std::array::from_fn(|leg| self.legs[leg].foot_and_jacobian(&input.q_rad[leg]));
        let mut odometry_in_world: [Option<Vector3<f64>>; 4] = [None; 4];
        for (leg, (foot_in_body, jacobian)) in legs_now.iter().enumerate() {
            if settled[leg] {
                let foot_velocity_in_body = jacobian * Vector3::from(input.qd_radps[leg])
                    + angular_velocity_in_body.cross(foot_in_body);
                odometry_in_world[leg] =
                    Some(rolling_in_world[leg] - rotation * foot_velocity_in_body);
            }
        }
        // Committed with the filter, below.
        let mut creep_mps = self.creep_mps;
        let mut creeping = [false; 4];
        let blend = (dt_s / c.creep_filter_s).min(1.0);
        for leg in 0..4 {
            let Some(own) = odometry_in_world[leg] else {
                if !matches!(phases[leg], LegPhase::Stance { .. }) {
                    creep_mps[leg] = Vector3::zeros();
                }
                continue;
            };
            let (mut others_sum, mut others) = (Vector3::zeros(), 0u32);
            for (other, odometry) in odometry_in_world.iter().enumerate() {
                if let Some(v) = odometry.filter(|_| other != leg) {
                    others_sum += v;
                    others += 1;
                }
            }
            if others >= 2 {
                let residual = own - others_sum / f64::from(others);
                creep_mps[leg] += (residual - creep_mps[leg]) * blend;
            }
            creeping[leg] =
                c.creep_speed_mps > 0.0 && creep_mps[leg].xy().norm() > c.creep_speed_mps;
        }

        // Measurements.
        let mut h = MeasurementMatrix::zeros();
        let mut z = MeasurementVector::zeros();
        let mut r_diagonal = MeasurementVector::repeat(1.0);
        let mut slipped = [false; 4];
        for (leg, (foot_in_body, _)) in legs_now.iter().enumerate() {
            let row = relative_position_row(leg);
            h.fixed_view_mut::<3, 3>(row, BODY_POSITION)
                .fill_diagonal(-1.0);
            h.fixed_view_mut::<3, 3>(row, foot_position(leg))
                .fill_diagonal(1.0);
            z.fixed_rows_mut::<3>(row)
                .copy_from(&(rotation * foot_in_body));
            r_diagonal
                .fixed_rows_mut::<3>(row)
                .fill(c.foot_position_noise_m.powi(2));

            if let Some(odometry) = odometry_in_world[leg] {
                if creeping[leg] {
                    slipped[leg] = true;
                    continue;
                }
                // Slip test: the odometry of a foot that slides disagrees with the IMU-propagated
                // velocity; beyond the gate the foot is no anchor this step.
                let innovation = odometry - predicted.x.fixed_rows::<3>(BODY_VELOCITY);
                let mut s_leg = predicted
                    .p
                    .fixed_view::<3, 3>(BODY_VELOCITY, BODY_VELOCITY)
                    .into_owned();
                for i in 0..3 {
                    s_leg[(i, i)] += c.foot_velocity_noise_mps.powi(2);
                }
                let slipping = s_leg
                    .cholesky()
                    .map(|ch| innovation.dot(&ch.solve(&innovation)) > SLIP_GATE_CHI2)
                    .unwrap_or(false);
                if slipping {
                    slipped[leg] = true;
                    continue;
                }
                let row = odometry_row(leg);
                h.fixed_view_mut::<3, 3>(row, BODY_VELOCITY)
                    .fill_diagonal(1.0);
                z.fixed_rows_mut::<3>(row).copy_from(&odometry);
                r_diagonal
                    .fixed_rows_mut::<3>(row)
                    .fill(c.foot_velocity_noise_mps.powi(2));
            }

            let height_m = match phases[leg] {
                LegPhase::Swing => None,
                LegPhase::Stance { held_z_m, .. } => input.contact_z_m[leg]
                    .or((settled[leg] && c.hold_touchdown_height).then_some(held_z_m)),
            };
            if let Some(height_m) = height_m {
                let row = height_row(leg);
                h[(row, foot_position(leg) + 2)] = 1.0;
                z[row] = height_m;
                r_diagonal[row] = c.foot_height_noise_m.powi(2);
            }
        }
        let corrected = predicted
            .corrected(&h, &z, &r_diagonal)
            .map_err(EstimatorError::Numerical)?;

        // Commit. Feet still settling hold their newest height; a slipping foot settles anew
        // where it now is (it follows the kinematics, then anchors again).
        for (leg, phase) in phases.iter_mut().enumerate() {
            if slipped[leg] {
                *phase = LegPhase::Stance {
                    since_s: 0.0,
                    held_z_m: corrected.x[foot_position(leg) + 2],
                };
                continue;
            }
            if let LegPhase::Stance { held_z_m, .. } = phase
                && !settled[leg]
            {
                *held_z_m = corrected.x[foot_position(leg) + 2];
            }
        }
        self.filter = corrected;
        self.phases = phases;
        self.creep_mps = creep_mps;
        let x = &self.filter.x;
        let mut feet_in_world_m = [Vector3::zeros(); 4];
        for (leg, foot) in feet_in_world_m.iter_mut().enumerate() {
            *foot = x.fixed_rows::<3>(foot_position(leg)).into_owned();
        }
        self.state = BodyState {
            world_from_body: Isometry3::from_parts(
                Translation3::from(x.fixed_rows::<3>(BODY_POSITION).into_owned()),
                world_from_body,
            ),
            linear_velocity_in_world_mps: x.fixed_rows::<3>(BODY_VELOCITY).into_owned(),
            angular_velocity_in_world_radps: rotation * angular_velocity_in_body,
            feet_in_world_m,
            contact: input.contact,
        };
        Ok(())
    }
}
