//! What the estimator reads each step, its validation, and its conversion from the wire's
//! [`ImuSample`] and [`JointState`].

use foothold_protocol::{ImuSample, JointState};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use thiserror::Error;

use super::config::EstimatorError;
use crate::kinematics::QuadrupedModel;

/// Largest accepted deviation of an orientation quaternion's norm from 1 (a wire quaternion is
/// normalised when within it; anything further is garbage, not rounding).
pub(crate) const UNIT_NORM_TOLERANCE: f64 = 1e-2;

/// One step of sensor data for [`StateEstimator::update`](super::StateEstimator::update). Per-leg
/// arrays follow [`Leg`](foothold_protocol::Leg) order (LF, RF, LB, RB), joints `[haa, hfe, kfe]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorInput {
    /// Time since the previous step, s (positive).
    pub dt_s: f64,
    /// The IMU's (AHRS) orientation, `world_from_body` (the IMU frame is the body frame).
    pub world_from_body: UnitQuaternion<f64>,
    /// Gyro reading, body frame, rad/s.
    pub angular_velocity_in_body_radps: Vector3<f64>,
    /// Accelerometer reading: specific force `R^T (a - g)`, body frame, m/s^2 (`+9.81` up at rest).
    pub specific_force_in_body_mps2: Vector3<f64>,
    /// Joint angles, rad.
    pub q_rad: [[f64; 3]; 4],
    /// Joint rates, rad/s.
    pub qd_radps: [[f64; 3]; 4],
    /// Whether each foot is on the ground (planned stance, or a contact estimate).
    pub contact: [bool; 4],
    /// Terrain height under each stance foot when known (the foot point's world z, m); `None`
    /// holds the height at touchdown (see
    /// [`EstimatorConfig::hold_touchdown_height`](super::EstimatorConfig::hold_touchdown_height)).
    pub contact_z_m: [Option<f64>; 4],
}

impl EstimatorInput {
    /// Check the step length and that every value is finite; `max_dt_s` is the longest step
    /// accepted.
    pub fn validate(&self, max_dt_s: f64) -> Result<(), EstimatorError> {
        if !(self.dt_s.is_finite() && self.dt_s > 0.0) {
            return Err(EstimatorError::InvalidDt { dt_s: self.dt_s });
        }
        if self.dt_s > max_dt_s {
            return Err(EstimatorError::DtTooLarge {
                dt_s: self.dt_s,
                max_dt_s,
            });
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let quaternion = self.world_from_body.quaternion();
        if !finite(quaternion.coords.as_slice()) {
            return Err(EstimatorError::NonFiniteInput("orientation"));
        }
        let norm = quaternion.norm();
        if (norm - 1.0).abs() > UNIT_NORM_TOLERANCE {
            return Err(EstimatorError::NonUnitOrientation { norm });
        }
        if !finite(self.angular_velocity_in_body_radps.as_slice()) {
            return Err(EstimatorError::NonFiniteInput("angular velocity"));
        }
        if !finite(self.specific_force_in_body_mps2.as_slice()) {
            return Err(EstimatorError::NonFiniteInput("specific force"));
        }
        if !self.q_rad.iter().all(|leg| finite(leg)) {
            return Err(EstimatorError::NonFiniteInput("joint angle"));
        }
        if !self.qd_radps.iter().all(|leg| finite(leg)) {
            return Err(EstimatorError::NonFiniteInput("joint rate"));
        }
        if !self.contact_z_m.iter().flatten().all(|z| z.is_finite()) {
            return Err(EstimatorError::NonFiniteInput("contact height"));
        }
        Ok(())
    }

    /// Build a step from the wire messages: the IMU sample, the joint state (matched to legs by
    /// URDF joint name through `model`), the step length and the contact information.
    pub fn from_messages(
        model: &QuadrupedModel,
        imu: &ImuSample,
        joints: &JointState,
        dt_s: f64,
        contact: [bool; 4],
        contact_z_m: [Option<f64>; 4],
    ) -> Result<EstimatorInput, InputError> {
        let imu = ImuReading::from_imu_sample(imu)?;
        let joints = JointReadings::from_joint_state(model, joints)?;
        Ok(EstimatorInput {
            dt_s,
            world_from_body: imu.world_from_body,
            angular_velocity_in_body_radps: imu.angular_velocity_in_body_radps,
            specific_force_in_body_mps2: imu.specific_force_in_body_mps2,
            q_rad: joints.q_rad,
            qd_radps: joints.qd_radps,
            contact,
            contact_z_m,
        })
    }
}

/// Why a wire message cannot become estimator input.
#[derive(Debug, Error, PartialEq)]
pub enum InputError {
    /// A joint of the model is not in the joint state.
    #[error("joint `{0}` of the model is missing from the joint state")]
    MissingJoint(String),
    /// A joint name appears twice in the joint state.
    #[error("joint `{0}` appears twice in the joint state")]
    DuplicateJoint(String),
    /// The joint state's arrays differ in length.
    #[error(
        "joint state has {names} names, {positions} positions, {velocities} velocities and \
         {efforts} efforts"
    )]
    LengthMismatch {
        /// Number of names.
        names: usize,
        /// Number of positions.
        positions: usize,
        /// Number of velocities.
        velocities: usize,
        /// Number of efforts.
        efforts: usize,
    },
    /// NaN or infinity in a joint reading.
    #[error("non-finite {what} of joint `{joint}`")]
    NonFiniteJoint {
        /// The joint's URDF name.
        joint: String,
        /// Which reading: "position", "velocity" or "effort".
        what: &'static str,
    },
    /// NaN or infinity in a pose, twist or IMU field.
    #[error("non-finite {0}")]
    NonFinite(&'static str),
    /// An orientation quaternion far from unit length.
    #[error("orientation quaternion has norm {norm}, not 1")]
    NonUnitOrientation {
        /// Its norm.
        norm: f64,
    },
}

/// A unit quaternion from wire `[x, y, z, w]`, normalised when its norm is within
/// [`UNIT_NORM_TOLERANCE`] of 1.
pub(crate) fn unit_quaternion_from_xyzw(
    xyzw: &[f64; 4],
    what: &'static str,
) -> Result<UnitQuaternion<f64>, InputError> {
    if !xyzw.iter().all(|v| v.is_finite()) {
        return Err(InputError::NonFinite(what));
    }
    let quaternion = Quaternion::new(xyzw[3], xyzw[0], xyzw[1], xyzw[2]);
    let norm = quaternion.norm();
    if (norm - 1.0).abs() > UNIT_NORM_TOLERANCE {
        return Err(InputError::NonUnitOrientation { norm });
    }
    Ok(UnitQuaternion::from_quaternion(quaternion))
}

/// A finite 3-vector from a wire array.
pub(crate) fn vector_from_array(
    v: &[f64; 3],
    what: &'static str,
) -> Result<Vector3<f64>, InputError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector3::from(*v))
    } else {
        Err(InputError::NonFinite(what))
    }
}

/// An IMU sample in nalgebra types, checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuReading {
    /// Orientation `world_from_body` (IMU frame = body frame), normalised.
    pub world_from_body: UnitQuaternion<f64>,
    /// Angular velocity, body frame, rad/s.
    pub angular_velocity_in_body_radps: Vector3<f64>,
    /// Specific force, body frame, m/s^2.
    pub specific_force_in_body_mps2: Vector3<f64>,
}

impl ImuReading {
    /// Convert and check an [`ImuSample`].
    pub fn from_imu_sample(imu: &ImuSample) -> Result<ImuReading, InputError> {
        Ok(ImuReading {
            world_from_body: unit_quaternion_from_xyzw(&imu.orientation_xyzw, "IMU orientation")?,
            angular_velocity_in_body_radps: vector_from_array(
                &imu.angular_velocity_radps,
                "IMU angular velocity",
            )?,
            specific_force_in_body_mps2: vector_from_array(
                &imu.linear_acceleration_mps2,
                "IMU specific force",
            )?,
        })
    }
}

/// Joint readings per leg, in [`Leg`](foothold_protocol::Leg) order, joints `[haa, hfe, kfe]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointReadings {
    /// Joint angles, rad.
    pub q_rad: [[f64; 3]; 4],
    /// Joint rates, rad/s.
    pub qd_radps: [[f64; 3]; 4],
    /// Joint torques, N m; `None` when the joint state carries no efforts (empty array).
    pub effort_nm: Option<[[f64; 3]; 4]>,
}

impl JointReadings {
    /// Sort a [`JointState`] into legs by URDF joint name ([`QuadrupedModel::joint_index`]).
    /// Joints the model does not know are ignored; every joint of the model must be present,
    /// once, with finite values. Positions and velocities must match the names in length;
    /// efforts may be empty.
    pub fn from_joint_state(
        model: &QuadrupedModel,
        joints: &JointState,
    ) -> Result<JointReadings, InputError> {
        let n = joints.names.len();
        let has_effort = !joints.effort_nm.is_empty();
        if joints.position_rad.len() != n
            || joints.velocity_radps.len() != n
            || (has_effort && joints.effort_nm.len() != n)
        {
            return Err(InputError::LengthMismatch {
                names: n,
                positions: joints.position_rad.len(),
                velocities: joints.velocity_radps.len(),
                efforts: joints.effort_nm.len(),
            });
        }
        let mut seen = [[false; 3]; 4];
        let mut readings = JointReadings {
            q_rad: [[0.0; 3]; 4],
            qd_radps: [[0.0; 3]; 4],
            effort_nm: None,
        };
        let mut effort_nm = [[0.0; 3]; 4];
        for (k, name) in joints.names.iter().enumerate() {
            let Some((leg, j)) = model.joint_index(name) else {
                continue;
            };
            let l = leg.index();
            if seen[l][j] {
                return Err(InputError::DuplicateJoint(name.clone()));
            }
            seen[l][j] = true;
            let checked = |value: f64, what: &'static str| {
                if value.is_finite() {
                    Ok(value)
                } else {
                    Err(InputError::NonFiniteJoint {
                        joint: name.clone(),
                        what,
                    })
                }
            };
            readings.q_rad[l][j] = checked(joints.position_rad[k], "position")?;
            readings.qd_radps[l][j] = checked(joints.velocity_radps[k], "velocity")?;
            if has_effort {
                effort_nm[l][j] = checked(joints.effort_nm[k], "effort")?;
            }
        }
        for (l, names) in model.joint_names().iter().enumerate() {
            for (j, name) in names.iter().enumerate() {
                if !seen[l][j] {
                    return Err(InputError::MissingJoint((*name).to_owned()));
                }
            }
        }
        if has_effort {
            readings.effort_nm = Some(effort_nm);
        }
        Ok(readings)
    }
}
