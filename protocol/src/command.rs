//! Commands from the robot's controller to the joints.

use serde::{Deserialize, Serialize};

use crate::Header;

/// The set point of one joint. The joint applies
/// `tau = kp * (position_rad - q) + kd * (velocity_radps - qd) + torque_ff_nm`,
/// clamped to its effort limit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct JointTarget {
    /// Position target, rad.
    pub position_rad: f64,
    /// Velocity target, rad/s.
    pub velocity_radps: f64,
    /// Position gain, Nm/rad.
    pub kp: f64,
    /// Velocity gain, Nm s/rad.
    pub kd: f64,
    /// Feed-forward torque, Nm.
    pub torque_ff_nm: f64,
}

impl JointTarget {
    /// True when every field is finite and the gains are not negative.
    pub fn is_valid(&self) -> bool {
        [
            self.position_rad,
            self.velocity_radps,
            self.kp,
            self.kd,
            self.torque_ff_nm,
        ]
        .iter()
        .all(|v| v.is_finite())
            && self.kp >= 0.0
            && self.kd >= 0.0
    }
}

/// Targets for a set of joints, by URDF name. `names` and `targets` have the same length.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct JointCommand {
    /// `header.stamp` is the stamp of the sensor data this command answers (lockstep matching).
    pub header: Header,
    /// URDF joint names.
    pub names: Vec<String>,
    /// One target per name.
    pub targets: Vec<JointTarget>,
}
