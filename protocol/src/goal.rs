//! Goals sent by a person or a program, and the robot's acknowledgement.

use serde::{Deserialize, Serialize};

use crate::Header;

/// A navigation goal in the world frame.
///
/// Besides the binary encoding, a goal is accepted as JSON so anyone can send one from any Zenoh
/// client: `{"x_m": 1.0, "y_m": 0.0, "yaw_rad": 0.0}` (the short names `x`, `y`, `yaw` also
/// work; `yaw_rad`, `id` and `header` are optional).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Goal {
    /// Frame is `world`; optional in JSON.
    #[serde(default)]
    pub header: Header,
    /// Sender-chosen id echoed in the acknowledgement; optional in JSON.
    #[serde(default)]
    pub id: u64,
    /// Goal x, world frame, m.
    #[serde(alias = "x")]
    pub x_m: f64,
    /// Goal y, world frame, m.
    #[serde(alias = "y")]
    pub y_m: f64,
    /// Heading to hold at the goal, rad; `None` keeps the heading of arrival.
    #[serde(default, alias = "yaw")]
    pub yaw_rad: Option<f64>,
}

/// Why a goal was refused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum GoalRejection {
    /// A coordinate is NaN or infinite.
    NotFinite,
    /// The goal is farther than the robot accepts, m.
    OutOfRange {
        /// The goal's distance from the robot, m.
        distance_m: f64,
        /// The limit, m.
        limit_m: f64,
    },
    /// The robot is not in a state to walk (fallen, no state estimate, ...).
    Unsafe(String),
    /// The sender may not send goals.
    NotAuthorised,
    /// The bytes were not a goal (bad JSON, wrong message, truncated...).
    Malformed(String),
}

impl std::fmt::Display for GoalRejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GoalRejection::NotFinite => f.write_str("goal coordinates must be finite numbers"),
            GoalRejection::OutOfRange {
                distance_m,
                limit_m,
            } => write!(
                f,
                "goal is {distance_m:.2} m away, beyond the {limit_m:.2} m limit"
            ),
            GoalRejection::Unsafe(why) => write!(f, "unsafe: {why}"),
            GoalRejection::NotAuthorised => f.write_str("sender is not allowed to send goals"),
            GoalRejection::Malformed(why) => write!(f, "not a goal: {why}"),
        }
    }
}

/// The robot's answer to one goal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct GoalAck {
    /// Frame is `world`.
    pub header: Header,
    /// The goal's id.
    pub goal_id: u64,
    /// The goal as received.
    pub goal_x_m: f64,
    /// The goal as received.
    pub goal_y_m: f64,
    /// `Ok` with the plan, or the reason for refusing it.
    pub result: Option<Result<GoalPlan, GoalRejection>>,
}

/// What the robot will do about an accepted goal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct GoalPlan {
    /// Straight-line distance from the robot to the goal, m.
    pub distance_m: f64,
    /// Heading the robot will walk at, rad.
    pub heading_rad: f64,
}

impl Goal {
    /// Why this goal cannot be used, if it cannot.
    pub fn validate(&self) -> Result<(), GoalRejection> {
        let yaw_ok = self.yaw_rad.is_none_or(f64::is_finite);
        if self.x_m.is_finite() && self.y_m.is_finite() && yaw_ok {
            Ok(())
        } else {
            Err(GoalRejection::NotFinite)
        }
    }
}
