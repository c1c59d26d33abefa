//! The body reference between keyframes: a minimum-jerk blend from the pose at the start of a
//! body shift to the keyframe's pose, held during the swing that follows.

use nalgebra::{Isometry3, Vector3};

use crate::planning::min_jerk;

/// A body motion from `from` to `to` over `duration_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyMotion {
    /// Pose at the start.
    pub from: Isometry3<f64>,
    /// Pose at the end.
    pub to: Isometry3<f64>,
    /// Duration, s.
    pub duration_s: f64,
    /// Time since the start, s.
    pub elapsed_s: f64,
}

/// A sampled body reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodySample {
    /// Desired `world_from_body`.
    pub world_from_body: Isometry3<f64>,
    /// Desired linear velocity, world, m/s.
    pub linear_velocity_in_world: Vector3<f64>,
    /// Desired angular velocity, world, rad/s.
    pub angular_velocity_in_world: Vector3<f64>,
}

impl BodyMotion {
    /// Standing still at `pose`.
    pub fn hold(pose: Isometry3<f64>) -> Self {
        BodyMotion {
            from: pose,
            to: pose,
            duration_s: 1.0,
            elapsed_s: 1.0,
        }
    }

    /// The reference `t_ahead_s` after now.
    pub fn sample(&self, t_ahead_s: f64) -> BodySample {
        let u = ((self.elapsed_s + t_ahead_s) / self.duration_s.max(1e-6)).clamp(0.0, 1.0);
        let (s, ds) = min_jerk(u);
        let rate = ds / self.duration_s.max(1e-6);
        let delta = self.to.translation.vector - self.from.translation.vector;
        let rotation = self.from.rotation.slerp(&self.to.rotation, s);
        let relative = self.from.rotation.rotation_to(&self.to.rotation);
        let angular = relative.scaled_axis();
        BodySample {
            world_from_body: Isometry3::from_parts(
                (self.from.translation.vector + delta * s).into(),
                rotation,
            ),
            linear_velocity_in_world: delta * rate,
            angular_velocity_in_world: angular * rate,
        }
    }

    /// Advances time.
    pub fn advance(&mut self, dt_s: f64) {
        self.elapsed_s = (self.elapsed_s + dt_s.max(0.0)).min(self.duration_s);
    }
}
