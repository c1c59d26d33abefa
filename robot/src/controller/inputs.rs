//! Reading wire messages into the controller's fixed-size inputs.

use foothold_protocol::{GroundTruth, JointState, Pose};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

use crate::kinematics::QuadrupedModel;

/// Why a tick's sensor data cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InputError {
    /// A joint of the model is missing from the joint state.
    #[error("joint {0} missing from the joint state")]
    MissingJoint(String),
    /// Names and values have different lengths.
    #[error("joint state has {names} names but {positions} positions and {velocities} velocities")]
    Ragged {
        /// Names.
        names: usize,
        /// Positions.
        positions: usize,
        /// Velocities.
        velocities: usize,
    },
    /// A value is NaN or infinite.
    #[error("{0} is not finite")]
    NotFinite(&'static str),
    /// Ground truth is needed (ground-truth state, or the known start pose) but none has
    /// arrived yet.
    #[error("no ground truth received yet")]
    NoGroundTruth,
    /// The state estimator refused the tick's data.
    #[error("state estimator: {0}")]
    Estimator(String),
}

/// Joint angles and rates per leg `[haa, hfe, kfe]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LegJoints {
    /// Angles, rad.
    pub q: [[f64; 3]; 4],
    /// Rates, rad/s.
    pub qd: [[f64; 3]; 4],
}

/// Maps a joint state (by URDF names) onto the model's legs.
pub fn leg_joints(model: &QuadrupedModel, joints: &JointState) -> Result<LegJoints, InputError> {
    if joints.position_rad.len() != joints.names.len()
        || joints.velocity_radps.len() != joints.names.len()
    {
        return Err(InputError::Ragged {
            names: joints.names.len(),
            positions: joints.position_rad.len(),
            velocities: joints.velocity_radps.len(),
        });
    }
    let mut out = LegJoints::default();
    let mut seen = [[false; 3]; 4];
    for (i, name) in joints.names.iter().enumerate() {
        if let Some((leg, j)) = model.joint_index(name) {
            let (q, qd) = (joints.position_rad[i], joints.velocity_radps[i]);
            if !(q.is_finite() && qd.is_finite()) {
                return Err(InputError::NotFinite("a joint angle or rate"));
            }
            out.q[leg.index()][j] = q;
            out.qd[leg.index()][j] = qd;
            seen[leg.index()][j] = true;
        }
    }
    for (l, names) in model.joint_names().iter().enumerate() {
        for (j, name) in names.iter().enumerate() {
            if !seen[l][j] {
                return Err(InputError::MissingJoint((*name).to_owned()));
            }
        }
    }
    Ok(out)
}

/// A wire pose as an isometry (the quaternion normalised; identity rotation if degenerate).
pub fn isometry(pose: &Pose) -> Result<Isometry3<f64>, InputError> {
    if !pose.is_finite() {
        return Err(InputError::NotFinite("a pose"));
    }
    let [x, y, z] = pose.translation_m;
    let [qx, qy, qz, qw] = pose.rotation_xyzw;
    let rotation = UnitQuaternion::try_new(Quaternion::new(qw, qx, qy, qz), 1e-9)
        .ok_or(InputError::NotFinite("a rotation quaternion"))?;
    Ok(Isometry3::from_parts(Translation3::new(x, y, z), rotation))
}

/// An isometry as a wire pose.
pub fn pose(isometry: &Isometry3<f64>) -> Pose {
    let t = isometry.translation.vector;
    let q = isometry.rotation.coords;
    Pose {
        translation_m: [t.x, t.y, t.z],
        rotation_xyzw: [q.x, q.y, q.z, q.w],
    }
}

/// The body state the planners and the controller use.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyEstimate {
    /// `world_from_body`.
    pub world_from_body: Isometry3<f64>,
    /// Linear velocity, world, m/s.
    pub linear_velocity_in_world: Vector3<f64>,
    /// Angular velocity, world, rad/s.
    pub angular_velocity_in_world: Vector3<f64>,
}

impl BodyEstimate {
    /// The simulator's ground truth as an estimate (ablations).
    pub fn from_ground_truth(truth: &GroundTruth) -> Result<Self, InputError> {
        // A default message (no frame) is what a node holds before the first one arrives.
        if truth.header.frame_id.is_empty() {
            return Err(InputError::NoGroundTruth);
        }
        let v = Vector3::from(truth.twist_in_world.linear_mps);
        let w = Vector3::from(truth.twist_in_world.angular_radps);
        if !(v.iter().chain(w.iter()).all(|x| x.is_finite())) {
            return Err(InputError::NotFinite("the ground-truth twist"));
        }
        Ok(BodyEstimate {
            world_from_body: isometry(&truth.world_from_body)?,
            linear_velocity_in_world: v,
            angular_velocity_in_world: w,
        })
    }
}
