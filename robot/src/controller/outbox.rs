//! What the robot stack produces besides joint commands: messages for the node to publish.

use foothold_protocol::{
    GoalAck, GroundReactionForces, Health, HeightMap, Keyframe, PlanarRegions, RobotState,
    StairState,
};

/// One message to publish.
#[derive(Clone, Debug, PartialEq)]
pub enum Outgoing {
    /// On `perception/heightmap`.
    HeightMap(HeightMap),
    /// On `perception/planes`.
    Planes(PlanarRegions),
    /// On `perception/stairs`.
    Stairs(StairState),
    /// On `plan/keyframe`.
    Keyframe(Keyframe),
    /// On `control/grf`.
    Forces(GroundReactionForces),
    /// On `state`.
    State(RobotState),
    /// On `goal/ack`.
    GoalAck(GoalAck),
    /// On `health/robot`.
    Health(Health),
}
