//! Body pose planning (the paper's Eq. 3-4): pitch from the stairs, roll 0, yaw towards the goal,
//! CoM inside the support triangle of the stance feet, shifted by stair phase and friction.
//!
//! The paper's equations were lost from its text; we implement what it describes:
//! - **Pitch**: on stairs, the stair angle `atan(riser / tread)`; at the start and end of the
//!   stairs, the slope of the line through the mean front and mean rear foot; on the ground, 0.
//!   (z up, x forward: climbing means nose up, a negative pitch about +y.)
//! - **CoM**: the centre of the four feet, shifted along the heading by the walking lead
//!   (`lead_m`, a quarter stride) and by `lambda_phase * hip_base_m` (the front-rear hip
//!   distance), uphill on stairs, then friction-scaled: the sideways part of the motion from
//!   the current CoM to that target, and the stair shift, are multiplied by
//!   `1 - lambda_frict * (1 - min(mu / mu_ref, 1))`, so that on slippery ground the body sways
//!   less and the contact forces stay closer to vertical; the progress along the heading is
//!   the walk itself and is not scaled (scaling it too made the body lag its feet, and at
//!   mu 0.2 on Stairs II the friction-aware planner then slipped more than the baseline: 4/5
//!   and 8-11 cm, against 5/5 and 6-9 cm now). Then it is moved (towards the
//!   triangle's incentre) just far enough to be `support_margin_m` inside the support triangle
//!   of the three stance feet: the smallest shift that is statically stable, which keeps the
//!   crawl's body sway small.
//! - The baseline planner (`friction_aware = false`) drops the friction scaling.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};

use crate::perception::StairState;

/// Parameters of the body pose planner.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyPoseConfig {
    /// Body height above the mean height of the four feet (sphere centres), m. Default 0.33.
    pub nominal_height_m: f64,
    /// CoM shift at Start Stairs, fraction of the hip base. Default 0.1 (the paper's Stairs II).
    pub lambda_start: f64,
    /// CoM shift On Stairs, fraction of the hip base. Default 0.1.
    pub lambda_on: f64,
    /// CoM shift at End Stairs, fraction of the hip base. Default 0.04.
    pub lambda_end: f64,
    /// How much low friction reduces the CoM motion. Default 0.25.
    pub lambda_frict: f64,
    /// Friction at and above which the CoM motion is not reduced. Default 0.8.
    pub mu_ref: f64,
    /// Smallest distance of the CoM from the support triangle's edges, m. Default 0.04.
    pub support_margin_m: f64,
    /// Largest yaw change per keyframe, rad. Default 0.15.
    pub max_yaw_step_rad: f64,
    /// Largest |pitch|, rad. Default 0.7 (40 deg).
    pub max_pitch_rad: f64,
    /// Include friction (the method) or not (the baseline). Default true.
    pub friction_aware: bool,
}

impl Default for BodyPoseConfig {
    fn default() -> Self {
        BodyPoseConfig {
            nominal_height_m: 0.33,
            lambda_start: 0.1,
            lambda_on: 0.1,
            lambda_end: 0.04,
            lambda_frict: 0.25,
            mu_ref: 0.8,
            support_margin_m: 0.04,
            max_yaw_step_rad: 0.15,
            max_pitch_rad: 0.7,
            friction_aware: true,
        }
    }
}

/// What the body pose planner needs.
#[derive(Clone, Copy, Debug)]
pub struct BodyPoseQuery {
    /// Stair phase from perception.
    pub stair_state: StairState,
    /// Stair angle from perception, rad, when stairs are seen (positive going up).
    pub stair_angle_rad: Option<f64>,
    /// All four feet at the end of the keyframe, world frame, m (LF, RF, LB, RB).
    pub feet_in_world: [Vector3<f64>; 4],
    /// The leg that will swing next (its foot is excluded from the support triangle).
    pub swing_leg: usize,
    /// The body's current pose.
    pub world_from_body: Isometry3<f64>,
    /// Heading from the body to the goal, rad.
    pub heading_to_goal_rad: f64,
    /// Front-rear hip distance, m.
    pub hip_base_m: f64,
    /// Ground friction coefficient.
    pub mu: f64,
    /// How far the CoM target leads the centre of the feet along the heading, m (a quarter
    /// stride while walking, 0 when standing). Without a lead the body waits over its feet,
    /// and a front foot whose next stone lies beyond reach from there steps in place forever.
    pub lead_m: f64,
}

/// The planned body pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyPose {
    /// `world_from_body` at the end of the body shift.
    pub world_from_body: Isometry3<f64>,
    /// The support triangle the CoM was placed in, world frame.
    pub support_triangle: [Vector3<f64>; 3],
    /// Distance of the CoM from the triangle's nearest edge, m (negative: outside).
    pub support_margin_m: f64,
}

fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI
}

/// Signed distance of `p` from the edges of the counter-clockwise or clockwise triangle `t`
/// (positive inside).
pub fn triangle_margin(t: &[Vector2<f64>; 3], p: &Vector2<f64>) -> f64 {
    let area2 = (t[1] - t[0]).perp(&(t[2] - t[0]));
    let sign = if area2 >= 0.0 { 1.0 } else { -1.0 };
    (0..3)
        .map(|k| {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let edge = b - a;
            let len = edge.norm().max(1e-12);
            sign * edge.perp(&(p - a)) / len
        })
        .fold(f64::INFINITY, f64::min)
}

fn incentre(t: &[Vector2<f64>; 3]) -> Vector2<f64> {
    let a = (t[1] - t[2]).norm();
    let b = (t[2] - t[0]).norm();
    let c = (t[0] - t[1]).norm();
    let sum = a + b + c;
    if sum < 1e-12 {
        return t[0];
    }
    (t[0] * a + t[1] * b + t[2] * c) / sum
}

/// Moves `p` towards the incentre until it is `margin` inside the triangle (or at the incentre
/// when the triangle is too small for the margin).
fn clamp_into(t: &[Vector2<f64>; 3], p: Vector2<f64>, margin: f64) -> Vector2<f64> {
    if triangle_margin(t, &p) >= margin {
        return p;
    }
    let centre = incentre(t);
    if triangle_margin(t, &centre) <= margin {
        return centre;
    }
    // Bisection on the segment centre -> p (the margin is concave along it).
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if triangle_margin(t, &(centre + (p - centre) * mid)) >= margin {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    centre + (p - centre) * lo
}

/// Plans the body pose for the shift before `query.swing_leg` lifts.
pub fn plan_body_pose(config: &BodyPoseConfig, query: &BodyPoseQuery) -> BodyPose {
    let stance: Vec<usize> = (0..4).filter(|&i| i != query.swing_leg).collect();
    let triangle3 = [
        query.feet_in_world[stance[0]],
        query.feet_in_world[stance[1]],
        query.feet_in_world[stance[2]],
    ];
    let triangle = triangle3.map(|p| p.xy());
    let (_, _, current_yaw) = query.world_from_body.rotation.euler_angles();
    let yaw_error = if query.heading_to_goal_rad.is_finite() {
        wrap_angle(query.heading_to_goal_rad - current_yaw)
    } else {
        0.0
    };
    let yaw = current_yaw + yaw_error.clamp(-config.max_yaw_step_rad, config.max_yaw_step_rad);
    let heading = Vector2::new(yaw.cos(), yaw.sin());

    // Pitch: from the stairs, or from the feet at the transitions.
    let feet_pitch = || {
        let f = &query.feet_in_world;
        let front = (f[0] + f[1]) * 0.5;
        let rear = (f[2] + f[3]) * 0.5;
        let run = (front - rear).xy().dot(&heading);
        if run.abs() > 1e-3 {
            -((front.z - rear.z) / run).atan()
        } else {
            0.0
        }
    };
    let pitch = match query.stair_state {
        StairState::OnGround => 0.0,
        StairState::OnStairs => query
            .stair_angle_rad
            .filter(|a| a.is_finite())
            .map(|a| -a)
            .unwrap_or_else(feet_pitch),
        StairState::StartStairs | StairState::EndStairs => feet_pitch(),
    }
    .clamp(-config.max_pitch_rad, config.max_pitch_rad);

    // CoM: incentre, stair shift uphill (pitch < 0 is nose up), friction scaling, clamp.
    let lambda = match query.stair_state {
        StairState::OnGround => 0.0,
        StairState::StartStairs => config.lambda_start,
        StairState::OnStairs => config.lambda_on,
        StairState::EndStairs => config.lambda_end,
    };
    let uphill = if pitch <= 0.0 { 1.0 } else { -1.0 };
    let f = &query.feet_in_world;
    let stance_centre = ((f[0] + f[1] + f[2] + f[3]) / 4.0).xy();
    let lead_m = if query.lead_m.is_finite() {
        query.lead_m
    } else {
        0.0
    };
    let mut target = stance_centre + heading * (uphill * lambda * query.hip_base_m + lead_m);
    if config.friction_aware {
        let t = if query.mu.is_finite() && config.mu_ref > 0.0 {
            (query.mu / config.mu_ref).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let scale = 1.0 - config.lambda_frict * (1.0 - t);
        let current = query.world_from_body.translation.vector.xy();
        let d = target - current;
        let along = heading * d.dot(&heading);
        let across = d - along;
        let stair_shift = heading * (uphill * lambda * query.hip_base_m);
        target = current + along - stair_shift * (1.0 - scale) + across * scale;
    }
    let com = clamp_into(&triangle, target, config.support_margin_m);
    // Height over the mean of all four feet, not of the three stance feet: with the front feet
    // a riser or two above the hind feet, the stance mean jumps by a third of that from one shift
    // to the next and the hind legs overreach.
    let mean_z = query.feet_in_world.iter().map(|f| f.z).sum::<f64>() / 4.0;
    let world_from_body = Isometry3::from_parts(
        Translation3::new(com.x, com.y, mean_z + config.nominal_height_m),
        UnitQuaternion::from_euler_angles(0.0, pitch, yaw),
    );
    BodyPose {
        world_from_body,
        support_triangle: triangle3,
        support_margin_m: triangle_margin(&triangle, &com),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square_feet(z_front: f64) -> [Vector3<f64>; 4] {
        [
            Vector3::new(0.2, 0.12, z_front),
            Vector3::new(0.2, -0.12, z_front),
            Vector3::new(-0.2, 0.12, 0.0),
            Vector3::new(-0.2, -0.12, 0.0),
        ]
    }

    fn query(state: StairState, swing_leg: usize, mu: f64) -> BodyPoseQuery {
        BodyPoseQuery {
            stair_state: state,
            stair_angle_rad: Some(0.6435),
            feet_in_world: square_feet(0.0),
            swing_leg,
            world_from_body: Isometry3::translation(0.0, 0.0, 0.3),
            heading_to_goal_rad: 0.0,
            hip_base_m: 0.44,
            mu,
            lead_m: 0.0,
        }
    }

    #[test]
    fn the_com_goes_inside_the_support_triangle_of_the_three_stance_feet() {
        let config = BodyPoseConfig::default();
        for swing in 0..4 {
            let pose = plan_body_pose(&config, &query(StairState::OnGround, swing, 0.8));
            assert!(
                pose.support_margin_m >= config.support_margin_m - 1e-9,
                "swing {swing}"
            );
            let (roll, pitch, yaw) = pose.world_from_body.rotation.euler_angles();
            assert!(roll.abs() < 1e-12 && pitch.abs() < 1e-12 && yaw.abs() < 1e-12);
        }
    }

    #[test]
    fn on_stairs_the_body_pitches_nose_up_by_the_stair_angle() {
        let pose = plan_body_pose(
            &BodyPoseConfig::default(),
            &query(StairState::OnStairs, 0, 0.8),
        );
        let (_, pitch, _) = pose.world_from_body.rotation.euler_angles();
        assert!((pitch + 0.6435).abs() < 1e-9);
    }

    #[test]
    fn at_the_start_of_stairs_pitch_follows_the_feet() {
        let mut q = query(StairState::StartStairs, 0, 0.8);
        q.feet_in_world = square_feet(0.15); // front feet one riser up, 0.4 m ahead
        let pose = plan_body_pose(&BodyPoseConfig::default(), &q);
        let (_, pitch, _) = pose.world_from_body.rotation.euler_angles();
        assert!((pitch + (0.15f64 / 0.4).atan()).abs() < 1e-9);
    }

    #[test]
    fn low_friction_reduces_the_com_sway_but_keeps_it_supported() {
        let config = BodyPoseConfig::default();
        // LF (about to swing) sits back, so the centre of the four feet, (-0.095, 0), is 4.9 cm
        // inside the triangle RF-LB-RB and no clamp interferes with the friction scaling.
        let mut q = query(StairState::OnGround, 0, 0.8);
        q.feet_in_world[0] = Vector3::new(-0.18, 0.12, 0.0);
        q.world_from_body = Isometry3::translation(-0.15, -0.05, 0.3);
        let start = Vector2::new(-0.15, -0.05);
        let moved = |config: &BodyPoseConfig, mu| {
            let pose = plan_body_pose(config, &BodyPoseQuery { mu, ..q });
            assert!(pose.support_margin_m >= config.support_margin_m - 1e-9);
            pose.world_from_body.translation.vector.xy() - start
        };
        // Heading +x: the sideways sway (y) is 1 - lambda_frict (1 - 0.2 / 0.8) = 0.8125 of its
        // mu = 0.8 value at mu = 0.2; the progress along the heading (x) is the same.
        let (slippery, grippy) = (moved(&config, 0.2), moved(&config, 0.8));
        assert!(grippy.y.abs() > 0.01);
        assert!((slippery.y / grippy.y - 0.8125).abs() < 1e-9);
        assert!((slippery.x - grippy.x).abs() < 1e-12);
        let baseline = BodyPoseConfig {
            friction_aware: false,
            ..config.clone()
        };
        assert!((moved(&baseline, 0.2) - moved(&baseline, 0.8)).norm() < 1e-12);
    }

    #[test]
    fn yaw_turns_towards_the_goal_in_bounded_steps() {
        let config = BodyPoseConfig::default();
        let mut q = query(StairState::OnGround, 0, 0.8);
        q.heading_to_goal_rad = 1.0;
        let (_, _, yaw) = plan_body_pose(&config, &q)
            .world_from_body
            .rotation
            .euler_angles();
        assert!((yaw - config.max_yaw_step_rad).abs() < 1e-12);
    }
}
