//! The robot's estimated state and the simulator's ground truth.

use serde::{Deserialize, Serialize};

use crate::{Header, Pose, Twist};

/// Where a [`RobotState`] came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum StateSource {
    /// The state estimator (IMU + leg kinematics).
    #[default]
    Estimator,
    /// The simulator's ground truth (ablation experiments only).
    GroundTruth,
}

/// The robot's estimate of its own state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct RobotState {
    /// Frame is `world`.
    pub header: Header,
    /// Body pose `world_from_body`.
    pub world_from_body: Pose,
    /// Body twist, both parts in the world frame.
    pub twist_in_world: Twist,
    /// Foot contact per leg (LF, RF, LB, RB).
    pub contacts: [bool; 4],
    /// Estimator or ground truth.
    pub source: StateSource,
}

/// What the physics says, for scoring and for the viewer. Never an input to the robot unless an
/// ablation asks for ground-truth state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct GroundTruth {
    /// Frame is `world`.
    pub header: Header,
    /// True trunk pose `world_from_body`.
    pub world_from_body: Pose,
    /// True trunk twist, both parts in the world frame.
    pub twist_in_world: Twist,
    /// Joint angles in the order of the simulator's [`crate::JointState`], rad.
    pub joint_position_rad: Vec<f64>,
    /// Per-leg contact state from the physics (LF, RF, LB, RB).
    pub contacts: [bool; 4],
    /// Per-leg total contact force on the foot, world frame, N.
    pub contact_force_in_world_n: [[f64; 3]; 4],
    /// Per-leg foot position (collider centre), world frame, m.
    pub foot_in_world_m: [[f64; 3]; 4],
    /// Per-leg slip of the current contact: horizontal distance from touchdown, m (0 in swing).
    pub foot_slip_m: [f64; 4],
    /// Largest slip of any foot since the start, m.
    pub max_slip_m: f64,
    /// The fall detector has fired.
    pub fallen: bool,
    /// Horizontal distance from the trunk to the scenario's goal, m.
    pub distance_to_goal_m: f64,
}
