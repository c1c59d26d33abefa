//! Plain geometry on the wire: arrays, not a maths library, so the protocol stays light.

use serde::{Deserialize, Serialize};

/// A rigid transform `parent_from_child`: a point `p_child` maps to
/// `p_parent = rotation * p_child + translation`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Translation in metres.
    pub translation_m: [f64; 3],
    /// Rotation as a unit quaternion `[x, y, z, w]`.
    pub rotation_xyzw: [f64; 4],
}

impl Default for Pose {
    fn default() -> Self {
        Pose::IDENTITY
    }
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Pose = Pose {
        translation_m: [0.0; 3],
        rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
    };

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.translation_m.iter().all(|v| v.is_finite())
            && self.rotation_xyzw.iter().all(|v| v.is_finite())
    }
}

/// A planar pose: position on the ground plane and heading.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Pose2 {
    /// x in metres.
    pub x_m: f64,
    /// y in metres.
    pub y_m: f64,
    /// Heading about +z in radians.
    pub yaw_rad: f64,
}

/// Linear and angular velocity, both expressed in the header's frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Twist {
    /// Linear velocity in m/s.
    pub linear_mps: [f64; 3],
    /// Angular velocity in rad/s.
    pub angular_radps: [f64; 3],
}
