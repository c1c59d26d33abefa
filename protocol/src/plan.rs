//! Planner and controller outputs: keyframes and ground reaction forces.

use serde::{Deserialize, Serialize};

use crate::{Header, Leg, Pose};

/// The next target of the crawl gait: where the feet go and where the body goes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Keyframe {
    /// Frame is `world`.
    pub header: Header,
    /// Keyframe counter.
    pub index: u64,
    /// Foothold per leg at the end of the keyframe, world frame, m.
    pub footholds_in_world_m: [[f64; 3]; 4],
    /// Body pose `world_from_body` at the end of the keyframe.
    pub world_from_body: Pose,
    /// The leg that swings in this keyframe; `None` for a body-shift-only keyframe.
    pub swing_leg: Option<Leg>,
    /// Duration, s.
    pub duration_s: f64,
    /// The candidate cells that were scored for the swing leg, world frame, m.
    pub candidates_in_world_m: Vec<[f32; 3]>,
    /// The stance support polygon (the three or four stance feet), world frame, m.
    pub support_polygon_in_world_m: Vec<[f64; 3]>,
}

/// How the forces in a [`GroundReactionForces`] were computed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub enum ForceSource {
    /// The MPC solved to tolerance.
    #[default]
    Solved,
    /// The MPC reached reduced accuracy.
    AlmostSolved,
    /// The MPC failed; a static force distribution was used instead, for the reason given.
    Fallback(String),
}

/// Ground reaction forces commanded by the MPC for the current tick.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct GroundReactionForces {
    /// Frame is `world`.
    pub header: Header,
    /// Force the ground applies on each foot, world frame, N (zero in swing).
    pub force_in_world_n: [[f64; 3]; 4],
    /// Foot positions used by the MPC, world frame, m.
    pub foot_in_world_m: [[f64; 3]; 4],
    /// Stance flag per leg.
    pub in_stance: [bool; 4],
    /// Friction coefficient of the cones.
    pub mu: f64,
    /// Solve time, ms.
    pub solve_ms: f64,
    /// Solved, almost solved, or the fallback used.
    pub source: ForceSource,
}
