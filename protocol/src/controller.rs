//! The seam between simulator and robot for in-process lockstep runs.
//!
//! The simulator calls [`Controller::control`] once per control tick with the sensor data of that
//! tick and applies the returned command until the next tick, exactly as the Zenoh endpoint does
//! with commands that arrive over the network. The same robot code sits behind both.

use crate::{GroundTruth, ImuSample, JointCommand, JointState, PointCloud};

/// The sensor data of one control tick.
#[derive(Clone, Copy, Debug)]
pub struct ControlInput<'a> {
    /// The IMU sample of this tick.
    pub imu: &'a ImuSample,
    /// The joint encoders of this tick.
    pub joints: &'a JointState,
    /// A point cloud, on the ticks where the depth sensor produced one.
    pub cloud: Option<&'a PointCloud>,
    /// Ground truth, offered for ablations; a controller that estimates its state ignores it.
    pub truth: &'a GroundTruth,
}

/// A robot controller driven in lockstep by the simulator.
pub trait Controller {
    /// The command for this tick. A controller that cannot compute one must still return a
    /// safe command (e.g. hold the current joint positions) and report why elsewhere.
    fn control(&mut self, input: &ControlInput<'_>) -> JointCommand;
}
