//! Frame ids used in [`crate::Header::frame_id`].
//!
//! All frames are right-handed, z up, x forward, y left (REP 103).

/// The inertial world frame of the scenario; gravity is -z.
pub const WORLD: &str = "world";
/// The trunk (base) link of the robot.
pub const BODY: &str = "body";
/// The depth sensor's optical-less frame: x forward along the view axis, z up.
pub const DEPTH_SENSOR: &str = "depth_sensor";
/// The IMU frame (coincides with the body frame in our robots).
pub const IMU: &str = "imu";
/// The robot-centric height map grid: centred at the body's x, y; z is world z; axes rotated by
/// the body yaw only.
pub const GRID: &str = "grid";
