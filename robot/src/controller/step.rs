//! One control tick: state, perception, gait and keyframes, MPC, joint control.

use foothold_protocol::{
    ControlInput, Fallback, ForceSource, GroundReactionForces, JointCommand, JointTarget, Keyframe,
    Leg, RobotState, StateSource, Twist, frames,
};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::inputs::{BodyEstimate, InputError, isometry, leg_joints, pose};
use super::outbox::Outgoing;
use super::reference::BodyMotion;
use super::{RobotController, StateSourceKind};
use crate::control::{JointControlInput, LegCommand, MpcInput, MpcStatus, SrbState};
use crate::estimation::{EstimatorInput, JointReadings};
use crate::messages;
use crate::planning::{
    BodyPoseQuery, FootstepQuery, GaitPhase, SwingTrajectory, plan_body_pose, plan_foothold,
};

/// The planner's state between ticks.
#[derive(Clone, Debug, Default)]
pub(super) struct PlanState {
    pub initialised: bool,
    /// Where each stance foot is planted, world, m.
    pub feet_in_world: [Vector3<f64>; 4],
    /// The body motion of the current shift (held during the swing).
    pub body: Option<BodyMotion>,
    /// The chosen foothold of the leg that swings next, world, m.
    pub next_foothold: Option<(Leg, Vector3<f64>)>,
    /// The swing in progress.
    pub swing: Option<(Leg, SwingTrajectory, f64)>,
    /// A keyframe must be planned before the gait may go on.
    pub keyframe_pending: bool,
    pub keyframe_index: u64,
    pub goal_reached: bool,
    pub fallen: bool,
    pub last_body_xy: [f64; 2],
}

impl PlanState {
    pub fn body_xy(&self) -> [f64; 2] {
        self.last_body_xy
    }
}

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

fn yaw_of(pose: &Isometry3<f64>) -> f64 {
    pose.rotation.euler_angles().2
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

    /// Distance to the goal and the heading towards it, if walking.
    fn goal_direction(&self, world_from_body: &Isometry3<f64>) -> Option<(f64, f64)> {
        let goal = self.goal.as_ref()?;
        let p = world_from_body.translation.vector;
        let (dx, dy) = (goal.x_m - p.x, goal.y_m - p.y);
        Some((dx.hypot(dy), dy.atan2(dx)))
    }

    fn step_plan(
        &mut self,
        dt_s: f64,
        world_from_body: &Isometry3<f64>,
        feet_now: &[Vector3<f64>; 4],
    ) {
        if let Some(body) = self.plan.body.as_mut() {
            body.advance(dt_s);
        }
        let walking = !self.plan.fallen && !self.plan.goal_reached && self.goal.is_some();
        if let Some((_, _, elapsed)) = self.plan.swing.as_mut() {
            *elapsed += dt_s;
        }
        let in_swing = matches!(self.gait.phase(), GaitPhase::Swing { .. });
        if !in_swing && self.plan.keyframe_pending {
            if !walking {
                self.gait.hold();
                self.stand_over_feet(world_from_body);
                return;
            }
            if !self.has_terrain {
                self.gait.hold();
                self.note("waiting for the first height map".into());
                return;
            }
            match self.plan_keyframe(world_from_body, feet_now) {
                Ok(()) => self.plan.keyframe_pending = false,
                Err(why) => {
                    self.gait.hold();
                    self.note(format!(
                        "{} not lifted: {why}",
                        self.gait.current_leg().name()
                    ));
                    return;
                }
            }
        }
        let before = self.gait.phase();
        if self.gait.advance(dt_s) {
            match (before, self.gait.phase()) {
                (GaitPhase::Shift { next_swing, .. }, GaitPhase::Swing { .. }) => {
                    self.start_swing(next_swing);
                }
                (GaitPhase::Swing { leg, .. }, _) => {
                    // The foot is planted where it actually landed, so stance PD does not fight
                    // a few millimetres of tracking error.
                    if self.plan.next_foothold.take().is_some() {
                        self.plan.feet_in_world[leg.index()] = feet_now[leg.index()];
                    }
                    self.plan.swing = None;
                    self.plan.keyframe_pending = true;
                    self.check_goal_reached(world_from_body);
                }
                _ => {}
            }
        }
    }

    fn check_goal_reached(&mut self, world_from_body: &Isometry3<f64>) {
        if let Some((distance, _)) = self.goal_direction(world_from_body)
            && distance <= self.config.goal_tolerance_m
        {
            self.plan.goal_reached = true;
        }
    }

    fn stand_over_feet(&mut self, world_from_body: &Isometry3<f64>) {
        let feet = &self.plan.feet_in_world;
        let centre = (feet[0] + feet[1] + feet[2] + feet[3]) / 4.0;
        let target = Isometry3::from_parts(
            Translation3::new(
                centre.x,
                centre.y,
                centre.z + self.config.body_pose.nominal_height_m,
            ),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_of(world_from_body)),
        );
        let current = self.plan.body.map(|b| b.sample(0.0).world_from_body);
        let from = current.unwrap_or(*world_from_body);
        if (from.translation.vector - target.translation.vector).norm() > 1e-3 {
            self.plan.body = Some(BodyMotion {
                from,
                to: target,
                duration_s: self.config.gait.shift_s * 2.0,
                elapsed_s: 0.0,
            });
        }
    }

    fn plan_keyframe(
        &mut self,
        world_from_body: &Isometry3<f64>,
        _feet_now: &[Vector3<f64>; 4],
    ) -> Result<(), crate::planning::NoFoothold> {
        let leg = self.gait.current_leg();
        let (distance, heading) = self.goal_direction(world_from_body).unwrap_or((0.0, 0.0));
        let terrain = self.perception.output();
        let hips: [Vector3<f64>; 4] = std::array::from_fn(|l| self.model.legs()[l].hip_in_body());
        let hip_base_m = ((hips[0] + hips[1]) / 2.0 - (hips[2] + hips[3]) / 2.0).norm();
        let body = plan_body_pose(
            &self.config.body_pose,
            &BodyPoseQuery {
                stair_state: terrain.stair_state,
                stair_angle_rad: terrain.stairs.map(|s| s.angle_rad),
                feet_in_world: self.plan.feet_in_world,
                swing_leg: leg.index(),
                world_from_body: *world_from_body,
                heading_to_goal_rad: heading,
                hip_base_m,
                mu: self.config.mu,
                // In a steady crawl the feet's centre advances a quarter stride per step.
                lead_m: (0.25 * self.config.stride_m).min(distance),
            },
        );
        // The swing foot's nominal foothold: the leg's stance offset (its nominal foot under
        // the hip) from the centre of the four planted feet, half a stride towards the goal
        // (less when the goal is nearer): in a steady crawl this keeps each foot's stance
        // centred under its hip.
        let advance = (self.config.stride_m * 0.5).min(distance);
        let kin = self.model.leg(leg);
        let nominal_foot_in_body = kin.foot_in_body(&kin.nominal_q());
        let feet = &self.plan.feet_in_world;
        let centre = (feet[0] + feet[1] + feet[2] + feet[3]) / 4.0;
        let yaw_rotation = nalgebra::Rotation2::new(yaw_of(&body.world_from_body));
        let nominal = centre.xy()
            + yaw_rotation * nominal_foot_in_body.xy()
            + nalgebra::Vector2::new(heading.cos(), heading.sin()) * advance;
        let foothold = plan_foothold(
            &self.config.footstep,
            &FootstepQuery {
                terrain,
                leg: self.model.leg(leg),
                world_from_body: &body.world_from_body,
                nominal_xy_in_world: [nominal.x, nominal.y],
                // Planted feet are sphere centres; the ground is a radius below.
                lift_off_z_m: self.plan.feet_in_world[leg.index()].z - kin.foot_radius_m(),
                mu: self.config.mu,
            },
            &mut self.candidates,
        )?;
        let from = self
            .plan
            .body
            .map(|b| b.sample(0.0).world_from_body)
            .unwrap_or(*world_from_body);
        // A minimum-jerk shift of length d over T peaks at 1.875 d / T: stretch the shift so
        // the body never lurches faster than `max_body_speed_mps` (a lurch unloads the feet it
        // pitches away from, and they slide).
        let distance_m = (body.world_from_body.translation.vector - from.translation.vector).norm();
        let shift_s =
            (1.875 * distance_m / self.config.max_body_speed_mps).max(self.config.gait.shift_s);
        self.gait.stretch_shift(shift_s);
        self.plan.body = Some(BodyMotion {
            from,
            to: body.world_from_body,
            duration_s: shift_s,
            elapsed_s: 0.0,
        });
        // Footholds are terrain points; the foot point is the centre of the foot sphere.
        let mut foothold = foothold;
        foothold.position_in_world.z += self.model.leg(leg).foot_radius_m();
        self.plan.next_foothold = Some((leg, foothold.position_in_world));
        self.plan.keyframe_index += 1;
        self.counters.keyframes += 1;
        let mut footholds = self.plan.feet_in_world.map(|p| [p.x, p.y, p.z]);
        let f = foothold.position_in_world;
        footholds[leg.index()] = [f.x, f.y, f.z];
        let header = self.header(frames::WORLD);
        self.publish(Outgoing::Keyframe(Keyframe {
            header,
            index: self.plan.keyframe_index,
            footholds_in_world_m: footholds,
            world_from_body: pose(&body.world_from_body),
            swing_leg: Some(leg),
            duration_s: self.config.gait.shift_s + self.config.gait.swing_s,
            candidates_in_world_m: self
                .candidates
                .iter()
                .map(|c| c.position_in_world.map(|v| v as f32).into())
                .collect(),
            support_polygon_in_world_m: body
                .support_triangle
                .iter()
                .map(|p| [p.x, p.y, p.z])
                .collect(),
        }));
        Ok(())
    }

    fn start_swing(&mut self, leg: Leg) {
        let Some((planned_leg, target)) = self.plan.next_foothold else {
            return;
        };
        if planned_leg != leg {
            return;
        }
        let start = self.plan.feet_in_world[leg.index()];
        let terrain_max = self.terrain_max_between(&start, &target);
        self.plan.swing = Some((
            leg,
            SwingTrajectory::new(
                start,
                target - Vector3::new(0.0, 0.0, self.config.touchdown_depth_m),
                terrain_max,
                self.config.swing_clearance_m,
                self.config.gait.swing_s,
            ),
            0.0,
        ));
    }

    /// Highest valid height-map cell on the segment between two feet, m.
    fn terrain_max_between(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
        let out = self.perception.output();
        let g = &out.geometry;
        let mut top = a.z.max(b.z);
        for k in 0..=20 {
            let p = a + (b - a) * (k as f64 / 20.0);
            let [gx, gy] = out.world_from_grid.grid_from_world_xy([p.x, p.y]);
            if let Some((row, col)) = g.cell_at(gx, gy) {
                let i = g.index(row, col);
                if out.valid[i] {
                    top = top.max(f64::from(out.heights_m[i]));
                }
            }
        }
        top
    }

    fn solve_mpc(&mut self, body: &BodyEstimate, joints: &super::inputs::LegJoints) {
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

    fn joint_command(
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
