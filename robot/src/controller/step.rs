//! One control tick: state, perception, then the plan (see `keyframes`) and the forces and
//! joint targets (see `forces`).

use foothold_protocol::{
    ControlInput, Fallback, JointCommand, RobotState, StateSource, Twist, frames,
};
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

use super::inputs::{BodyEstimate, InputError, isometry, leg_joints, pose};
use super::outbox::Outgoing;
use super::reference::BodyMotion;
use super::{RobotController, StateSourceKind};
use crate::estimation::{EstimatorInput, JointReadings};
use crate::messages;

/// The IMU's orientation estimate, if it is a usable quaternion.
fn imu_orientation(imu: &foothold_protocol::ImuSample) -> Option<UnitQuaternion<f64>> {
    let [x, y, z, w] = imu.orientation_xyzw;
    let q = nalgebra::Quaternion::new(w, x, y, z);
    q.coords
        .iter()
        .all(|v| v.is_finite())
        .then(|| UnitQuaternion::try_new(q, 1e-6))
        .flatten()
}

impl RobotController {
    pub(super) fn tick(&mut self, input: &ControlInput<'_>) -> Result<JointCommand, InputError> {
        let t_s = input.imu.header.stamp.secs();
        let dt_s = match self.last_t_s {
            Some(last) => (t_s - last).clamp(0.0, 0.05),
            None => 0.0,
        };
        self.last_t_s = Some(t_s);
        self.counters.ticks += 1;
        let joints = leg_joints(&self.model, input.joints)?;
        let body = self.body_estimate(input, &joints, dt_s)?;
        self.last_body = Some(body);
        let world_from_body = body.world_from_body;
        self.plan.last_body_xy = [
            world_from_body.translation.vector.x,
            world_from_body.translation.vector.y,
        ];
        let feet_now: [Vector3<f64>; 4] = std::array::from_fn(|l| {
            let foot = self.model.legs()[l].foot_in_body(&joints.q[l]);
            (world_from_body * Point3::from(foot)).coords
        });
        if !self.plan.initialised {
            self.plan.initialised = true;
            self.plan.feet_in_world = feet_now;
            self.plan.body = Some(BodyMotion::hold(world_from_body));
            self.plan.keyframe_pending = true;
        }
        let (roll, pitch, _) = world_from_body.rotation.euler_angles();
        if roll.abs() > 1.0 || pitch.abs() > 1.0 {
            if !self.plan.fallen {
                self.note("body tilt beyond 57 degrees: fallen, standing still".into());
            }
            self.plan.fallen = true;
            self.fallback = Fallback::Stand;
        }

        self.roll_planted_feet(&body, &joints, dt_s);
        if let Some(cloud) = input.cloud {
            self.perceive(cloud, &world_from_body);
        }
        self.step_plan(dt_s, &world_from_body, &feet_now);
        if t_s >= self.next_mpc_t_s {
            self.next_mpc_t_s = t_s + 1.0 / self.config.mpc_rate_hz;
            self.solve_mpc(&body, &joints);
        }
        let command = self.joint_command(input, &body, &joints);
        if t_s >= self.next_state_t_s {
            self.next_state_t_s = t_s + self.config.state_period_s;
            self.push_state(&body, &joints);
        }
        if t_s >= self.next_health_t_s {
            self.next_health_t_s = t_s + self.config.health_period_s;
            self.push_health();
        }
        Ok(command)
    }

    /// A planted ball foot rolls as its shank turns: its centre (the point stance control holds)
    /// moves by `w_foot x (r n)`. Holding it fixed instead would have the stance PD push it
    /// back along the ground.
    fn roll_planted_feet(
        &mut self,
        body: &BodyEstimate,
        joints: &super::inputs::LegJoints,
        dt_s: f64,
    ) {
        let swing = self.plan.swing.as_ref().map(|(leg, _, _)| leg.index());
        let body_from_world = body.world_from_body.rotation.inverse();
        let w_body = body_from_world * body.angular_velocity_in_world;
        let up_in_body = body_from_world * Vector3::z();
        for (l, kinematics) in self.model.legs().iter().enumerate() {
            if Some(l) == swing {
                continue;
            }
            let v = kinematics.rolling_velocity_in_body(
                &joints.q[l],
                &joints.qd[l],
                &w_body,
                &up_in_body,
            );
            self.plan.feet_in_world[l] += body.world_from_body.rotation * v * dt_s;
        }
    }

    fn body_estimate(
        &mut self,
        input: &ControlInput<'_>,
        joints: &super::inputs::LegJoints,
        dt_s: f64,
    ) -> Result<BodyEstimate, InputError> {
        if self.config.state_source == StateSourceKind::GroundTruth {
            return BodyEstimate::from_ground_truth(input.truth);
        }
        if !self.estimator.is_reset() {
            // The start pose is known (as for a robot localised before it sets off); from then
            // on the estimate comes from the IMU, the encoders and the planned contacts only.
            let start = BodyEstimate::from_ground_truth(input.truth)?;
            let mut world_from_body = start.world_from_body;
            if let Some(orientation) = imu_orientation(input.imu) {
                world_from_body.rotation = orientation;
            }
            self.estimator
                .reset(world_from_body, &joints.q)
                .map_err(|err| InputError::Estimator(err.to_string()))?;
        } else if dt_s > 0.0 {
            // A planned stance foot is an anchor only once the joint torques show it carrying
            // load: it may touch down late, or be unloaded (and dragged) while the body shifts.
            let planned = self.gait.phase().stance();
            let mut estimator_input = EstimatorInput::from_messages(
                &self.model,
                input.imu,
                input.joints,
                dt_s,
                planned,
                [None; 4],
            )
            .map_err(|err| InputError::Estimator(err.to_string()))?;
            let readings = JointReadings::from_joint_state(&self.model, input.joints)
                .map_err(|err| InputError::Estimator(err.to_string()))?;
            if let Some(effort_nm) = readings.effort_nm {
                estimator_input.contact = self
                    .estimator
                    .contact_estimator()
                    .estimate(
                        &estimator_input.world_from_body,
                        &estimator_input.q_rad,
                        &effort_nm,
                        planned,
                    )
                    .contact;
            }
            self.estimator
                .update(&estimator_input)
                .map_err(|err| InputError::Estimator(err.to_string()))?;
        }
        let state = self.estimator.state();
        Ok(BodyEstimate {
            world_from_body: state.world_from_body,
            linear_velocity_in_world: state.linear_velocity_in_world_mps,
            angular_velocity_in_world: state.angular_velocity_in_world_radps,
        })
    }

    fn perceive(
        &mut self,
        cloud: &foothold_protocol::PointCloud,
        world_from_body: &Isometry3<f64>,
    ) {
        let body_from_sensor = match isometry(&cloud.body_from_sensor) {
            Ok(m) => m,
            Err(err) => {
                self.counters.perception_errors += 1;
                self.note(format!("point cloud dropped: {err}"));
                return;
            }
        };
        let header = cloud.header.clone();
        match self
            .perception
            .update(&cloud.points_m, &body_from_sensor, world_from_body)
        {
            Ok(output) => {
                let messages = [
                    Outgoing::HeightMap(messages::height_map(output, &header)),
                    Outgoing::Planes(messages::planar_regions(output, &header)),
                    Outgoing::Stairs(messages::stair_state(output, &header)),
                ];
                self.counters.clouds += 1;
                self.has_terrain = true;
                for message in messages {
                    self.publish(message);
                }
            }
            Err(err) => {
                self.counters.perception_errors += 1;
                self.note(format!("point cloud refused by perception: {err}"));
            }
        }
    }

    fn push_state(&mut self, body: &BodyEstimate, _joints: &super::inputs::LegJoints) {
        let header = self.header(frames::WORLD);
        let v = body.linear_velocity_in_world;
        let w = body.angular_velocity_in_world;
        let stance = self.gait.phase().stance();
        self.publish(Outgoing::State(RobotState {
            header,
            world_from_body: pose(&body.world_from_body),
            twist_in_world: Twist {
                linear_mps: [v.x, v.y, v.z],
                angular_radps: [w.x, w.y, w.z],
            },
            contacts: stance,
            source: match self.config.state_source {
                StateSourceKind::Estimator => StateSource::Estimator,
                StateSourceKind::GroundTruth => StateSource::GroundTruth,
            },
        }));
    }
}
