//! Sensor messages published by the simulator (or a real robot's drivers).

use serde::{Deserialize, Serialize};

use crate::{Header, Pose};

/// A depth sensor's point cloud, points in the sensor frame (`header.frame_id`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct PointCloud {
    /// Stamp of the scan; frame is the sensor frame.
    pub header: Header,
    /// Where the sensor is mounted: `body_from_sensor`.
    pub body_from_sensor: Pose,
    /// Points in metres, in the sensor frame. Rays that hit nothing are absent.
    pub points_m: Vec<[f32; 3]>,
}

/// One IMU reading.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct ImuSample {
    /// Stamp of the reading; frame is the IMU frame.
    pub header: Header,
    /// Orientation `world_from_imu` as `[x, y, z, w]` (an AHRS-style estimate).
    pub orientation_xyzw: [f64; 4],
    /// Angular velocity in the IMU frame, rad/s.
    pub angular_velocity_radps: [f64; 3],
    /// Specific force (acceleration minus gravity) in the IMU frame, m/s^2: at rest it reads
    /// `+9.81` along the IMU's up axis.
    pub linear_acceleration_mps2: [f64; 3],
}

/// Joint encoder readings. `names`, `position_rad`, `velocity_radps` and `effort_nm` have the
/// same length and order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct JointState {
    /// Stamp of the reading.
    pub header: Header,
    /// URDF joint names.
    pub names: Vec<String>,
    /// Joint angles, rad.
    pub position_rad: Vec<f64>,
    /// Joint rates, rad/s.
    pub velocity_radps: Vec<f64>,
    /// Torque applied at each joint in the last step, Nm (after clamping to the effort limit).
    pub effort_nm: Vec<f64>,
}
