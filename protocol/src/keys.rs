//! Key expressions: every topic is `foothold/<robot>/<path>`.
//!
//! | key (after `foothold/<robot>/`) | message | rate | publisher |
//! |---|---|---|---|
//! | `sensors/cloud` | [`PointCloud`](crate::PointCloud) | 80 Hz | sim |
//! | `sensors/imu` | [`ImuSample`](crate::ImuSample) | 500 Hz (each control tick) | sim |
//! | `sensors/joints` | [`JointState`](crate::JointState) | 500 Hz (each control tick) | sim |
//! | `sim/truth` | [`GroundTruth`](crate::GroundTruth) | 50 Hz | sim |
//! | `sim/terrain` | [`SimTerrain`](crate::SimTerrain) | 1 Hz | sim |
//! | `cmd/joints` | [`JointCommand`](crate::JointCommand) | 500 Hz | robot |
//! | `state` | [`RobotState`](crate::RobotState) | 50 Hz | robot |
//! | `perception/heightmap` | [`HeightMap`](crate::HeightMap) | 80 Hz (per cloud) | robot |
//! | `perception/planes` | [`PlanarRegions`](crate::PlanarRegions) | 80 Hz (per cloud) | robot |
//! | `perception/stairs` | [`StairState`](crate::StairState) | 80 Hz (per cloud) | robot |
//! | `plan/keyframe` | [`Keyframe`](crate::Keyframe) | per keyframe (~1-3 Hz) | robot |
//! | `control/grf` | [`GroundReactionForces`](crate::GroundReactionForces) | 50 Hz | robot |
//! | `goal` | [`Goal`](crate::Goal) (binary or JSON) | on demand | any client |
//! | `goal/ack` | [`GoalAck`](crate::GoalAck) | per goal | robot |
//! | `health/<node>` | [`Health`](crate::Health) | 1 Hz | each node |

/// Why a robot name cannot be used in a key expression.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("robot name {0:?} is not usable in a key expression: use 1-64 characters of [A-Za-z0-9_-]")]
pub struct BadRobotName(pub String);

/// The key expressions of one robot.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Keys {
    prefix: String,
}

macro_rules! keys {
    ($($(#[$doc:meta])* $name:ident => $path:literal,)*) => {
        impl Keys {
            $($(#[$doc])* pub fn $name(&self) -> String {
                format!("{}/{}", self.prefix, $path)
            })*

            /// Every fixed key with its path, for tables and tests.
            pub fn all(&self) -> Vec<(&'static str, String)> {
                vec![$(($path, self.$name()),)*]
            }
        }
    };
}

keys! {
    /// Point clouds from the depth sensor.
    cloud => "sensors/cloud",
    /// IMU samples.
    imu => "sensors/imu",
    /// Joint encoder readings.
    joints => "sensors/joints",
    /// Simulator ground truth.
    truth => "sim/truth",
    /// The simulated terrain, for viewers.
    terrain => "sim/terrain",
    /// Joint commands to the robot's joints.
    joint_command => "cmd/joints",
    /// The robot's state estimate.
    state => "state",
    /// Height maps.
    height_map => "perception/heightmap",
    /// Planar regions.
    planes => "perception/planes",
    /// Stair state.
    stairs => "perception/stairs",
    /// Keyframes.
    keyframe => "plan/keyframe",
    /// Ground reaction forces.
    grf => "control/grf",
    /// Goals in.
    goal => "goal",
    /// Goal acknowledgements out.
    goal_ack => "goal/ack",
}

impl Keys {
    /// Keys of the robot called `robot` (`default` is the usual name).
    pub fn new(robot: &str) -> Result<Self, BadRobotName> {
        let ok = (1..=64).contains(&robot.len())
            && robot
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
        if ok {
            Ok(Keys {
                prefix: format!("foothold/{robot}"),
            })
        } else {
            Err(BadRobotName(robot.to_owned()))
        }
    }

    /// Health reports of one node.
    pub fn health(&self, node: &str) -> String {
        format!("{}/health/{node}", self.prefix)
    }

    /// Every key of this robot (`foothold/<robot>/**`), for a viewer or a logger.
    pub fn everything(&self) -> String {
        format!("{}/**", self.prefix)
    }

    /// `foothold/<robot>`.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_have_the_robot_prefix() {
        let keys = Keys::new("canine").expect("valid name");
        assert_eq!(keys.height_map(), "foothold/canine/perception/heightmap");
        assert_eq!(keys.health("robot"), "foothold/canine/health/robot");
        assert!(
            keys.all()
                .iter()
                .all(|(_, k)| k.starts_with("foothold/canine/"))
        );
    }

    #[test]
    fn wildcards_and_slashes_are_refused_in_robot_names() {
        for bad in ["", "a/b", "*", "a**", "x$y", "a b", &"x".repeat(65)] {
            assert!(Keys::new(bad).is_err(), "{bad:?} accepted");
        }
    }
}
