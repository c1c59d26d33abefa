//! Ground reaction forces (the MPC over the planned body motion and contacts) and the joint
//! targets that deliver them (joint PD plus `J^T f`).

use foothold_protocol::{
    ControlInput, Fallback, ForceSource, GroundReactionForces, JointCommand, JointTarget, frames,
};
use nalgebra::{Point3, Vector3};

use super::RobotController;
use super::inputs::BodyEstimate;
use super::outbox::Outgoing;
use crate::control::{JointControlInput, LegCommand, MpcInput, MpcStatus, SrbState};

impl RobotController {
    pub(super) fn solve_mpc(&mut self, body: &BodyEstimate, joints: &super::inputs::LegJoints) {
        let horizon = self.config.mpc.horizon;
        let dt = self.config.mpc.dt_s;
        let Some(motion) = self.plan.body else {
            return;
        };
        let (roll, pitch, yaw) = body.world_from_body.rotation.euler_angles();
        let com = body.world_from_body.translation.vector;
        let state = SrbState {
            rpy_rad: Vector3::new(roll, pitch, yaw),
            com_in_world_m: com,
            angular_velocity_in_world_radps: body.angular_velocity_in_world,
            com_velocity_in_world_mps: body.linear_velocity_in_world,
        };
        let mut reference = Vec::with_capacity(horizon);
        let mut schedule = Vec::with_capacity(horizon);
        for k in 0..horizon {
            let sample = motion.sample((k + 1) as f64 * dt);
            let (r, p, y) = sample.world_from_body.rotation.euler_angles();
            reference.push(SrbState {
                rpy_rad: Vector3::new(r, p, y),
                com_in_world_m: sample.world_from_body.translation.vector,
                angular_velocity_in_world_radps: sample.angular_velocity_in_world,
                com_velocity_in_world_mps: sample.linear_velocity_in_world,
            });
            let stance = if self.plan.keyframe_pending && !self.plan.fallen {
                [true; 4]
            } else {
                self.gait.stance_at(k as f64 * dt)
            };
            schedule.push(stance);
        }
        let mut feet = self.plan.feet_in_world;
        if let Some((leg, target)) = self.plan.next_foothold
            && self.plan.swing.is_some()
        {
            feet[leg.index()] = target;
        }
        let foot_from_com = feet.map(|f| f - com);
        let _ = joints;
        match self.mpc.solve(&MpcInput {
            state: &state,
            reference: &reference,
            foot_from_com_in_world_m: foot_from_com,
            contact_schedule: &schedule,
            mu: self.config.mu,
        }) {
            Ok(out) => {
                self.counters.mpc_solves += 1;
                self.forces_in_world_n = out.forces_in_world_n;
                self.mpc_solve_ms.push(out.solve_time_s * 1e3);
                self.all_solve_ms.push(out.solve_time_s * 1e3);
                let source = match out.status {
                    MpcStatus::Solved => ForceSource::Solved,
                    MpcStatus::AlmostSolved => ForceSource::AlmostSolved,
                    MpcStatus::Fallback(reason) => {
                        self.counters.mpc_fallbacks += 1;
                        self.fallback = Fallback::StaticForces;
                        self.note(format!("MPC fell back to static balance: {reason:?}"));
                        ForceSource::Fallback(format!("{reason:?}"))
                    }
                };
                if !out.status.is_fallback() && self.fallback == Fallback::StaticForces {
                    self.fallback = Fallback::None;
                }
                let header = self.header(frames::WORLD);
                self.publish(Outgoing::Forces(GroundReactionForces {
                    header,
                    force_in_world_n: out.forces_in_world_n.map(|f| [f.x, f.y, f.z]),
                    foot_in_world_m: feet.map(|f| [f.x, f.y, f.z]),
                    in_stance: schedule[0],
                    mu: self.config.mu,
                    solve_ms: out.solve_time_s * 1e3,
                    source,
                }));
            }
            Err(err) => {
                self.counters.mpc_fallbacks += 1;
                let stance = schedule.first().copied().unwrap_or([true; 4]);
                self.forces_in_world_n = self.mpc.fallback().forces(&foot_from_com, &stance);
                self.fallback = Fallback::StaticForces;
                self.note(format!(
                    "MPC request refused ({err}); static balance forces"
                ));
            }
        }
    }

    pub(super) fn joint_command(
        &mut self,
        input: &ControlInput<'_>,
        body: &BodyEstimate,
        joints: &super::inputs::LegJoints,
    ) -> JointCommand {
        let reference =
            self.plan
                .body
                .map(|b| b.sample(0.0))
                .unwrap_or(super::reference::BodySample {
                    world_from_body: body.world_from_body,
                    linear_velocity_in_world: Vector3::zeros(),
                    angular_velocity_in_world: Vector3::zeros(),
                });
        let desired_from_world = reference.world_from_body.inverse();
        let body_from_world = body.world_from_body.inverse();
        let legs: [LegCommand; 4] = std::array::from_fn(|l| {
            if let Some((leg, swing, elapsed)) = &self.plan.swing
                && leg.index() == l
            {
                let (p, v) = swing.sample(*elapsed);
                let foot_in_body = body_from_world * Point3::from(p);
                let v_rel = body_from_world.rotation * (v - body.linear_velocity_in_world);
                return LegCommand {
                    foot_in_body_m: foot_in_body.coords,
                    foot_velocity_in_body_mps: v_rel,
                    in_stance: false,
                    grf_in_world_n: Vector3::zeros(),
                };
            }
            // Stance: the planted foot seen from the desired body, so joint PD pulls the body
            // towards its reference while the MPC forces carry it.
            let foot = desired_from_world * Point3::from(self.plan.feet_in_world[l]);
            LegCommand {
                foot_in_body_m: foot.coords,
                foot_velocity_in_body_mps: -(desired_from_world.rotation
                    * reference.linear_velocity_in_world),
                in_stance: true,
                grf_in_world_n: self.forces_in_world_n[l],
            }
        });
        let q_measured: [f64; 12] = std::array::from_fn(|i| joints.q[i / 3][i % 3]);
        let out = self.joints.compute(&JointControlInput {
            legs,
            q_measured_rad: q_measured,
            world_from_body: body.world_from_body.rotation,
        });
        let t = &out.targets;
        JointCommand {
            header: input.joints.header.clone(),
            names: self.command_names.clone(),
            targets: (0..12)
                .map(|i| JointTarget {
                    position_rad: t.q_des[i],
                    velocity_radps: t.qd_des[i],
                    kp: t.kp[i],
                    kd: t.kd[i],
                    torque_ff_nm: t.tau_ff[i],
                })
                .collect(),
        }
    }
}
