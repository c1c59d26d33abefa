//! The gait and its keyframes: footstep and body-pose planning when a shift starts, the swing
//! trajectory when a foot lifts, standing over the feet when there is nothing to do.

use foothold_protocol::{Keyframe, Leg, frames};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::RobotController;
use super::inputs::pose;
use super::outbox::Outgoing;
use super::reference::BodyMotion;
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

fn yaw_of(pose: &Isometry3<f64>) -> f64 {
    pose.rotation.euler_angles().2
}

impl RobotController {
    /// Distance to the goal and the heading towards it, if walking.
    pub(super) fn goal_direction(&self, world_from_body: &Isometry3<f64>) -> Option<(f64, f64)> {
        let goal = self.goal.as_ref()?;
        let p = world_from_body.translation.vector;
        let (dx, dy) = (goal.x_m - p.x, goal.y_m - p.y);
        Some((dx.hypot(dy), dy.atan2(dx)))
    }

    pub(super) fn step_plan(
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
            )
            .with_hold_fraction(self.config.swing_hold_fraction),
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
}
