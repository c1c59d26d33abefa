//! The stand controller: joint PD holding a nominal standing pose, used when no robot
//! controller is connected and as the pose the robot spawns in.
//!
//! The pose is three angles per leg by joint role (hip ab/ad, hip flexion, knee), the same for
//! every leg, from [`StandConfig`]: nothing robot-specific lives in code. The defaults suit
//! legs whose joints are at 0 when the leg hangs straight down, with knees bending backwards
//! for negative angles (the canine and the Unitree A1): they fold each leg so the foot sits
//! about under the hip.

use foothold_protocol::{ControlInput, Controller, Header, JointCommand, JointTarget, frames};

use crate::robot_model::{JointRole, RobotModel};
use crate::scenario::{InvalidField, check_range};

/// The standing pose and its PD gains.
#[derive(Clone, Debug, PartialEq)]
pub struct StandConfig {
    /// Hip ab/adduction angle, rad. Default 0.
    pub hip_abduction_rad: f64,
    /// Hip flexion angle, rad. Default 0.68.
    pub hip_flexion_rad: f64,
    /// Knee angle, rad. Default -1.36 (twice the hip flexion and opposite: foot under the hip
    /// for equal thigh and shank lengths).
    pub knee_rad: f64,
    /// Position gain, Nm/rad. Default 150.
    pub kp: f64,
    /// Velocity gain, Nm s/rad. Default 4.
    pub kd: f64,
}

impl Default for StandConfig {
    fn default() -> Self {
        StandConfig {
            hip_abduction_rad: 0.0,
            hip_flexion_rad: 0.68,
            knee_rad: -1.36,
            kp: 150.0,
            kd: 4.0,
        }
    }
}

impl StandConfig {
    pub(crate) fn check(&self) -> Result<(), InvalidField> {
        check_range("stand.hip_abduction_rad", self.hip_abduction_rad, -3.2, 3.2)?;
        check_range("stand.hip_flexion_rad", self.hip_flexion_rad, -3.2, 3.2)?;
        check_range("stand.knee_rad", self.knee_rad, -3.2, 3.2)?;
        check_range("stand.kp", self.kp, 0.0, 1.0e4)?;
        check_range("stand.kd", self.kd, 0.0, 1.0e3)
    }

    /// The angle for a joint role, rad.
    pub fn angle_rad(&self, role: JointRole) -> f64 {
        match role {
            JointRole::HipAbduction => self.hip_abduction_rad,
            JointRole::HipFlexion => self.hip_flexion_rad,
            JointRole::Knee => self.knee_rad,
        }
    }

    /// PD hold targets for every joint of `model`, wire order.
    pub fn targets(&self, model: &RobotModel) -> Vec<JointTarget> {
        model
            .joints
            .iter()
            .map(|j| JointTarget {
                position_rad: self.angle_rad(j.role),
                velocity_radps: 0.0,
                kp: self.kp,
                kd: self.kd,
                torque_ff_nm: 0.0,
            })
            .collect()
    }
}

/// Holds the standing pose on joint PD.
#[derive(Clone, Debug)]
pub struct StandController {
    command: JointCommand,
}

impl StandController {
    /// A stand controller for `model`.
    pub fn new(model: &RobotModel, config: &StandConfig) -> Self {
        StandController {
            command: JointCommand {
                header: Header::new(Default::default(), frames::BODY, 0),
                names: model.joint_names(),
                targets: config.targets(model),
            },
        }
    }
}

impl Controller for StandController {
    fn control(&mut self, input: &ControlInput<'_>) -> JointCommand {
        self.command.header.stamp = input.joints.header.stamp;
        self.command.header.seq = input.joints.header.seq;
        self.command.clone()
    }
}
