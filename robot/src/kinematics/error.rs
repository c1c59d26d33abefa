//! What can make a URDF unusable as a quadruped.

use thiserror::Error;

/// Why a URDF could not be turned into a [`QuadrupedModel`](super::QuadrupedModel).
#[derive(Debug, Error)]
pub enum KinematicsError {
    /// The file could not be read or the XML is not a URDF.
    #[error("cannot parse URDF: {0}")]
    Parse(#[from] urdf_rs::UrdfError),

    /// The link graph is not a tree with a single root.
    #[error("the URDF's links do not form one tree: {0}")]
    NotATree(String),

    /// A joint type the model cannot represent (prismatic, floating, planar, spherical).
    #[error("joint `{joint}` has unsupported type {kind}; legs need revolute or continuous joints")]
    UnsupportedJoint {
        /// The joint's URDF name.
        joint: String,
        /// The joint type as URDF spells it.
        kind: String,
    },

    /// The robot does not have exactly four chains of actuated joints below the body.
    #[error("expected 4 legs below the body, found {found} first actuated joints: {joints:?}")]
    NotFourLegs {
        /// How many chains start below the body.
        found: usize,
        /// The first actuated joint of each chain.
        joints: Vec<String>,
    },

    /// A leg that is not a single chain of exactly three revolute joints.
    #[error("leg starting at joint `{hip_joint}` is not a chain of 3 revolute joints: {reason}")]
    NotThreeRevolute {
        /// The leg's first joint.
        hip_joint: String,
        /// What was found instead.
        reason: String,
    },

    /// A joint axis that is zero, not finite or otherwise unusable.
    #[error("joint `{joint}` has an unusable axis {axis:?}")]
    BadAxis {
        /// The joint's URDF name.
        joint: String,
        /// The axis as written.
        axis: [f64; 3],
    },

    /// Joint limits that cannot be right (lower > upper, non-finite, non-positive effort).
    #[error("joint `{joint}` has unusable limits: {reason}")]
    BadLimits {
        /// The joint's URDF name.
        joint: String,
        /// What is wrong.
        reason: String,
    },

    /// A number in the URDF that is NaN or infinite where it must be finite.
    #[error("link or joint `{name}` has a non-finite {what}")]
    NonFinite {
        /// The link or joint name.
        name: String,
        /// Which quantity.
        what: &'static str,
    },

    /// A link whose mass or inertia cannot be right (negative mass).
    #[error("link `{link}` has unusable inertial data: {reason}")]
    BadInertia {
        /// The link's URDF name.
        link: String,
        /// What is wrong.
        reason: String,
    },

    /// No foot point distinct from the knee: no link or sphere below the knee joint.
    #[error("leg starting at joint `{hip_joint}` has no foot below its knee `{knee_joint}`")]
    NoFoot {
        /// The leg's first joint.
        hip_joint: String,
        /// The leg's knee joint.
        knee_joint: String,
    },

    /// The four hips are not one per quadrant of the body's x-y plane.
    #[error("cannot classify legs by hip position (x > 0 front, y > 0 left): {0}")]
    LegLayout(String),
}
