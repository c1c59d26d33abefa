//! The body state the estimator publishes, and the same from the simulator's ground truth.

use foothold_protocol::{GroundTruth, Header, Pose, RobotState, StateSource, Twist};
use nalgebra::{Isometry3, Translation3, Vector3};

use super::input::{InputError, unit_quaternion_from_xyzw, vector_from_array};

/// Body pose, twist, feet and contacts: the state perception, planning and control read, from
/// the estimator or (for ablations) from ground truth. Per-leg arrays in
/// [`Leg`](foothold_protocol::Leg) order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyState {
    /// Body (trunk) pose, `world_from_body`, m.
    pub world_from_body: Isometry3<f64>,
    /// Body velocity, world frame, m/s.
    pub linear_velocity_in_world_mps: Vector3<f64>,
    /// Body angular velocity, world frame, rad/s.
    pub angular_velocity_in_world_radps: Vector3<f64>,
    /// Foot points (the URDF foot link origins), world frame, m.
    pub feet_in_world_m: [Vector3<f64>; 4],
    /// Whether each foot is on the ground.
    pub contact: [bool; 4],
}

impl Default for BodyState {
    /// At the world origin, at rest, feet at the origin, no contact.
    fn default() -> Self {
        BodyState {
            world_from_body: Isometry3::identity(),
            linear_velocity_in_world_mps: Vector3::zeros(),
            angular_velocity_in_world_radps: Vector3::zeros(),
            feet_in_world_m: [Vector3::zeros(); 4],
            contact: [false; 4],
        }
    }
}

impl BodyState {
    /// The simulator's ground truth as a body state (pose, twist, feet and contacts), checked for
    /// finite values and a unit quaternion.
    pub fn from_ground_truth(truth: &GroundTruth) -> Result<BodyState, InputError> {
        let rotation =
            unit_quaternion_from_xyzw(&truth.world_from_body.rotation_xyzw, "ground-truth pose")?;
        let translation =
            vector_from_array(&truth.world_from_body.translation_m, "ground-truth pose")?;
        let mut feet_in_world_m = [Vector3::zeros(); 4];
        for (foot, wire) in feet_in_world_m.iter_mut().zip(&truth.foot_in_world_m) {
            *foot = vector_from_array(wire, "ground-truth foot position")?;
        }
        Ok(BodyState {
            world_from_body: Isometry3::from_parts(Translation3::from(translation), rotation),
            linear_velocity_in_world_mps: vector_from_array(
                &truth.twist_in_world.linear_mps,
                "ground-truth linear velocity",
            )?,
            angular_velocity_in_world_radps: vector_from_array(
                &truth.twist_in_world.angular_radps,
                "ground-truth angular velocity",
            )?,
            feet_in_world_m,
            contact: truth.contacts,
        })
    }

    /// The wire message for this state.
    pub fn to_robot_state(&self, header: Header, source: StateSource) -> RobotState {
        let q = self.world_from_body.rotation.quaternion();
        RobotState {
            header,
            world_from_body: Pose {
                translation_m: self.world_from_body.translation.vector.into(),
                rotation_xyzw: [q.i, q.j, q.k, q.w],
            },
            twist_in_world: Twist {
                linear_mps: self.linear_velocity_in_world_mps.into(),
                angular_radps: self.angular_velocity_in_world_radps.into(),
            },
            contacts: self.contact,
            source,
        }
    }
}
