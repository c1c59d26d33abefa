//! Joint-level control: per-joint position/velocity targets, PD gains and the feed-forward torque
//! `tau = -J^T f` that makes a stance foot deliver the MPC's ground reaction force.
//!
//! Sign of the feed-forward torque, by virtual work. `f` is the force the ground applies on the
//! foot (what the MPC plans), expressed in the body frame, and `J = d foot_in_body / d q`. For the
//! (light) leg in static balance under its motor torques `tau` and the ground force, the virtual
//! work of a virtual displacement `dq` vanishes: `tau . dq + f . (J dq) = 0` for every `dq`, so
//! `tau = -J^T f`. Read the other way round: with `tau = -J^T f` the foot pushes the ground with
//! `-f`, and the ground pushes the robot with `f`. Example: a standing canine leg (knee bent
//! backwards, `kfe < 0`) under an upward `f` needs a positive (extending) knee torque.
//! `f` arrives in world axes and is rotated into the body frame first:
//! `f_body = world_from_body^-1 f_world`.

use foothold_protocol::Leg;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use thiserror::Error;

use crate::kinematics::{IkConfig, IkStatus, LegKinematics, QuadrupedModel};

/// PD gains for the three joints of a leg, `[haa, hfe, kfe]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointGains {
    /// Position gains, N m/rad.
    pub kp_nm_per_rad: [f64; 3],
    /// Velocity gains, N m s/rad.
    pub kd_nms_per_rad: [f64; 3],
}

/// Settings of [`JointController`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointControlConfig {
    /// Gains of stance legs, where the feed-forward torque does most of the work. Default
    /// kp `[40, 40, 40]` N m/rad, kd `[4, 4, 4]` N m s/rad. The force-controlled stance has no
    /// other damping of the diagonal rocking mode: at kd 1 a standing robot rocked on its
    /// diagonals, feet lifting 2-3 mm; at kd 2 the lightly loaded front feet on Stairs II
    /// chattered (0 to 120 N every few ms, friction saturated) and slid off the nosings.
    pub stance: JointGains,
    /// Gains of swing legs, tracking the swing trajectory. Default kp `[80, 80, 80]` N m/rad,
    /// kd `[2, 2, 2]` N m s/rad.
    pub swing: JointGains,
    /// Inverse kinematics settings for the position targets. Default [`IkConfig::default`].
    pub ik: IkConfig,
    /// Damping of the least-squares inverse `J^T (J J^T + lambda^2 I)^-1` that turns foot
    /// velocities into joint velocities, m; keeps `qd_des` finite at singular poses. Default 1e-3.
    pub velocity_damping_m: f64,
}

impl Default for JointControlConfig {
    fn default() -> Self {
        JointControlConfig {
            stance: JointGains {
                kp_nm_per_rad: [40.0; 3],
                kd_nms_per_rad: [4.0; 3],
            },
            swing: JointGains {
                kp_nm_per_rad: [80.0; 3],
                kd_nms_per_rad: [2.0; 3],
            },
            ik: IkConfig::default(),
            velocity_damping_m: 1e-3,
        }
    }
}

/// A setting out of range.
#[derive(Debug, Error, PartialEq)]
#[error("invalid joint control setting `{field}`: {reason}")]
pub struct JointControlError {
    /// The field's name.
    pub field: &'static str,
    /// What is wrong.
    pub reason: String,
}

impl JointControlConfig {
    /// Gains finite and non-negative, damping positive.
    pub fn validate(&self) -> Result<(), JointControlError> {
        let gains = [("stance", &self.stance), ("swing", &self.swing)];
        for (field, g) in gains {
            let all = g.kp_nm_per_rad.iter().chain(&g.kd_nms_per_rad);
            if let Some(v) = all.copied().find(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(JointControlError {
                    field,
                    reason: format!("gain {v} must be finite and >= 0"),
                });
            }
        }
        if !(self.velocity_damping_m.is_finite() && self.velocity_damping_m > 0.0) {
            return Err(JointControlError {
                field: "velocity_damping_m",
                reason: format!("{} must be positive", self.velocity_damping_m),
            });
        }
        Ok(())
    }
}

/// What one leg should do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegCommand {
    /// Desired foot position in the body frame, m.
    pub foot_in_body_m: Vector3<f64>,
    /// Desired foot velocity relative to the body, body axes, m/s.
    pub foot_velocity_in_body_mps: Vector3<f64>,
    /// Stance (true) or swing.
    pub in_stance: bool,
    /// Ground reaction force to deliver (ground on foot), world axes, N; ignored in swing.
    pub grf_in_world_n: Vector3<f64>,
}

/// Everything the joint controller needs for one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointControlInput {
    /// Per leg, in [`Leg`] order.
    pub legs: [LegCommand; 4],
    /// Measured joint angles, `[leg * 3 + joint]`, rad: IK seed and the Jacobian's pose.
    pub q_measured_rad: [f64; 12],
    /// Body orientation (world from body), to bring forces into the body frame.
    pub world_from_body: UnitQuaternion<f64>,
}

/// Per-joint commands in leg order LF, RF, LB, RB x `[haa, hfe, kfe]`. The joint driver applies
/// `tau = kp (q_des - q) + kd (qd_des - qd) + tau_ff`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointTargets {
    /// Position targets, rad, inside the joint limits.
    pub q_des: [f64; 12],
    /// Velocity targets, rad/s.
    pub qd_des: [f64; 12],
    /// Position gains, N m/rad.
    pub kp: [f64; 12],
    /// Velocity gains, N m s/rad.
    pub kd: [f64; 12],
    /// Feed-forward torques, N m, clamped to the URDF effort limits.
    pub tau_ff: [f64; 12],
}

/// Joint targets plus what went wrong on the way (for Health).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointControlOutput {
    /// The commands.
    pub targets: JointTargets,
    /// Per leg: whether its foot target was reached by IK (otherwise `q_des` is the closest pose).
    pub ik_status: [IkStatus; 4],
    /// Per joint: whether `tau_ff` was clamped to the effort limit.
    pub torque_saturated: [bool; 12],
}

/// Feed-forward torques `[haa, hfe, kfe]` (N m) making the foot deliver the ground reaction force
/// `grf_in_body_n` (ground on foot, body axes, N) at joint angles `q`: `tau = -J(q)^T f`.
pub fn feedforward_torque(
    leg: &LegKinematics,
    q: &[f64; 3],
    grf_in_body_n: &Vector3<f64>,
) -> Vector3<f64> {
    -(leg.jacobian(q).transpose() * grf_in_body_n)
}

/// Turns foot commands into joint commands for one robot.
#[derive(Clone, Debug)]
pub struct JointController {
    model: QuadrupedModel,
    config: JointControlConfig,
}

impl JointController {
    /// A controller for `model` (its URDF gives Jacobians, limits and effort limits).
    pub fn new(
        model: QuadrupedModel,
        config: JointControlConfig,
    ) -> Result<JointController, JointControlError> {
        config.validate()?;
        Ok(JointController { model, config })
    }

    /// The robot model.
    pub fn model(&self) -> &QuadrupedModel {
        &self.model
    }

    /// Joint targets for one tick. Allocation-free.
    pub fn compute(&self, input: &JointControlInput) -> JointControlOutput {
        let mut out = JointControlOutput {
            targets: JointTargets::default(),
            ik_status: [IkStatus::Converged; 4],
            torque_saturated: [false; 12],
        };
        let body_from_world = input.world_from_body.inverse();
        for leg in Leg::ALL {
            let l = leg.index();
            let kin = self.model.leg(leg);
            let command = &input.legs[l];
            let measured = [
                input.q_measured_rad[3 * l],
                input.q_measured_rad[3 * l + 1],
                input.q_measured_rad[3 * l + 2],
            ];
            let measured_ok = measured.iter().all(|v| v.is_finite());
            let seed = if measured_ok {
                measured
            } else {
                kin.nominal_q()
            };
            let ik = kin.inverse_kinematics(&command.foot_in_body_m, &seed, &self.config.ik);
            out.ik_status[l] = ik.status;
            let q_des = ik.q;

            let velocity = &command.foot_velocity_in_body_mps;
            let qd_des = if velocity.iter().all(|v| v.is_finite()) {
                damped_inverse(&kin.jacobian(&q_des), self.config.velocity_damping_m) * velocity
            } else {
                Vector3::zeros()
            };

            let grf = &command.grf_in_world_n;
            let tau = if command.in_stance && grf.iter().all(|v| v.is_finite()) {
                let grf_in_body = body_from_world * grf;
                let q_jac = if measured_ok { measured } else { q_des };
                feedforward_torque(kin, &q_jac, &grf_in_body)
            } else {
                Vector3::zeros()
            };

            let gains = if command.in_stance {
                &self.config.stance
            } else {
                &self.config.swing
            };
            let effort = kin.effort_limits_nm();
            for j in 0..3 {
                let i = 3 * l + j;
                let t = &mut out.targets;
                t.q_des[i] = q_des[j];
                t.qd_des[i] = qd_des[j];
                t.kp[i] = gains.kp_nm_per_rad[j];
                t.kd[i] = gains.kd_nms_per_rad[j];
                t.tau_ff[i] = tau[j].clamp(-effort[j], effort[j]);
                out.torque_saturated[i] = tau[j].abs() > effort[j];
            }
        }
        out
    }
}

/// `J^T (J J^T + lambda^2 I)^-1`: the inverse away from singularities, bounded near them.
fn damped_inverse(jacobian: &Matrix3<f64>, damping_m: f64) -> Matrix3<f64> {
    let normal = jacobian * jacobian.transpose() + Matrix3::identity() * damping_m * damping_m;
    normal
        .cholesky()
        .map(|c| jacobian.transpose() * c.inverse())
        .unwrap_or_else(Matrix3::zeros)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::kinematics::KFE;

    fn canine() -> QuadrupedModel {
        QuadrupedModel::canine().unwrap()
    }

    #[test]
    fn standing_leg_pushing_down_needs_an_extending_knee_torque() {
        let model = canine();
        let leg = model.leg(Leg::LF);
        let q = leg.nominal_q();
        // The ground pushes the foot up with a quarter of the weight.
        let f = Vector3::new(0.0, 0.0, 18.0 * 9.81 / 4.0);
        let tau = feedforward_torque(leg, &q, &f);
        // Knee bent backwards (kfe < 0): extending means increasing kfe, a positive torque.
        assert!(q[KFE] < 0.0);
        assert!(tau[KFE] > 0.0, "{tau:?}");
        // Lever arm of the knee: horizontal distance knee-foot (~0.15 m) times 44 N.
        assert!(tau[KFE] > 4.0 && tau[KFE] < 10.0, "{tau:?}");
    }

    #[test]
    fn feedforward_torque_is_minus_the_virtual_work_gradient() {
        // tau_i = -f . d foot / d q_i, by central differences (step 1e-6 rad: error ~1e-10).
        let model = canine();
        let f = Vector3::new(12.0, -7.0, 50.0);
        for leg in model.legs() {
            let q = leg.nominal_q();
            let tau = feedforward_torque(leg, &q, &f);
            for i in 0..3 {
                let h = 1e-6;
                let mut plus = q;
                let mut minus = q;
                plus[i] += h;
                minus[i] -= h;
                let work =
                    -f.dot(&(leg.foot_in_body(&plus) - leg.foot_in_body(&minus))) / (2.0 * h);
                assert!((work - tau[i]).abs() < 1e-7, "{} joint {i}", leg.leg());
            }
        }
    }

    fn standing_input(model: &QuadrupedModel) -> JointControlInput {
        let nominal = model.nominal_q();
        let mut q = [0.0; 12];
        let legs = Leg::ALL.map(|leg| {
            let l = leg.index();
            q[3 * l..3 * l + 3].copy_from_slice(&nominal[l]);
            LegCommand {
                foot_in_body_m: model.leg(leg).foot_in_body(&nominal[l]),
                foot_velocity_in_body_mps: Vector3::zeros(),
                in_stance: true,
                grf_in_world_n: Vector3::new(0.0, 0.0, 18.0 * 9.81 / 4.0),
            }
        });
        JointControlInput {
            legs,
            q_measured_rad: q,
            world_from_body: UnitQuaternion::identity(),
        }
    }

    #[test]
    fn standing_targets_hold_the_pose_and_carry_the_weight() {
        let model = canine();
        let controller =
            JointController::new(model.clone(), JointControlConfig::default()).unwrap();
        let input = standing_input(&model);
        let out = controller.compute(&input);
        assert_eq!(out.ik_status, [IkStatus::Converged; 4]);
        for i in 0..12 {
            assert!((out.targets.q_des[i] - input.q_measured_rad[i]).abs() < 1e-5);
            assert!(out.targets.qd_des[i].abs() < 1e-12);
            assert_eq!(out.targets.kp[i], 40.0);
        }
        for leg in 0..4 {
            assert!(out.targets.tau_ff[3 * leg + KFE] > 0.0);
        }
        assert_eq!(out.torque_saturated, [false; 12]);
    }

    #[test]
    fn forces_are_rotated_into_the_body_and_torques_clamped() {
        let model = canine();
        let controller =
            JointController::new(model.clone(), JointControlConfig::default()).unwrap();
        let mut input = standing_input(&model);
        // Body yawed by 90 degrees: a world +x force is a body -y force.
        input.world_from_body =
            UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        input.legs[0].grf_in_world_n = Vector3::new(30.0, 0.0, 0.0);
        let out = controller.compute(&input);
        let leg = model.leg(Leg::LF);
        let expected = feedforward_torque(leg, &leg.nominal_q(), &Vector3::new(0.0, -30.0, 0.0));
        for j in 0..3 {
            assert!((out.targets.tau_ff[j] - expected[j]).abs() < 1e-9);
        }
        // A huge force saturates at the URDF effort limits (30, 35, 40 N m).
        input.legs[1].grf_in_world_n = Vector3::new(0.0, 0.0, 5000.0);
        let out = controller.compute(&input);
        assert!(out.torque_saturated[3 + KFE]);
        assert_eq!(out.targets.tau_ff[3 + KFE], 40.0);
        // Swing legs get no feed-forward torque and the swing gains.
        input.legs[2].in_stance = false;
        let out = controller.compute(&input);
        assert_eq!(&out.targets.tau_ff[6..9], &[0.0; 3]);
        assert_eq!(out.targets.kp[6], 80.0);
    }
}
