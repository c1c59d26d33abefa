//! How commands become joint torques.
//!
//! ## Torques
//! A [`JointCommand`](foothold_protocol::JointCommand) sets, per joint, a
//! [`JointTarget`](foothold_protocol::JointTarget): position and velocity targets, gains `kp`,
//! `kd` and a feed-forward torque. The command is held until the next one (a control tick is
//! 2 ms by default). At **every physics
//! step** (1 ms by default) the simulator acts as the joint's motor driver: it reads the joint
//! angle `q` and rate `qd` from the multibody's reduced coordinates and computes
//!
//! `tau = kp * (q_des - q) + kd * (qd_des - qd) + tau_ff`,
//!
//! clamps it to `[-effort, +effort]` from the URDF `<limit effort>`, and applies it as an
//! equal-and-opposite torque pair about the joint axis in the world frame: `+tau * axis` on the
//! child link, `-tau * axis` on the parent link. rapier maps body torques to generalized forces
//! through the multibody Jacobian (`J^T`), and the pair's projection on the joint's own degree
//! of freedom is exactly `tau` (on every other degree of freedom the two cancel), so the joint
//! sees the clamped torque and nothing else: the effort reported in
//! [`JointState::effort_nm`](foothold_protocol::JointState) is the torque that acted.
//!
//! Why not rapier's multibody motors: their PD force cannot be read back or clamped to the
//! URDF limit together with a feed-forward term, and the notes measured the explicit pair as
//! exact. The explicit PD at 1 ms is stable for the gains we use (kp up to ~300 Nm/rad, kd up to
//! ~8 Nm s/rad): the lightest link the canine's knee moves (shank and foot, about 0.009 kg m^2
//! about the knee) gives `dt * sqrt(kp / I) = 0.18` at kp 300, well inside the explicit limit of 2,
//! and `kd * dt / I = 0.9 < 2`. URDF joint damping and dry friction are passed to rapier's
//! implicit per-dof damping and friction; the default 0.1 damping rapier gives every angular dof
//! (the floating base included) is removed.
//!
//! ## Friction
//! Terrain and robot colliders carry the scenario's Coulomb coefficient `mu` with
//! `CoefficientCombineRule::Min`, so every foot contact sees exactly `mu` (rapier's default rule
//! averages the two). rapier has one coefficient (no static/kinetic split) and solves a Coulomb
//! cone per contact point for multibodies: the tangential impulse is clamped to `mu` times the
//! normal impulse, so a foot sticks while the required tangential force is inside the cone and
//! slides along the cone's edge once it is not. Friction is solved in the velocity pass only
//! (`friction_in_bias_pass` off): with it on, the position-correction pass dragged walking stance
//! feet backwards by 4 cm per step at friction-to-load ratios of 0.1, at any `mu` (even 2.0),
//! while their contact points had zero velocity; off, stance feet move only by rolling
//! (about 1 cm per step, the ball's radius times the shank's rotation) and standing feet still
//! hold on a 20 degree ramp at mu 0.8.

use foothold_protocol::{JointCommand, JointTarget};
use rapier3d::prelude::*;

use crate::robot_model::{RobotBodies, RobotModel};

/// Why a command was refused (the previous one stays in force).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CommandError {
    /// `names` and `targets` differ in length.
    #[error("command has {names} names but {targets} targets")]
    LengthMismatch {
        /// Number of names.
        names: usize,
        /// Number of targets.
        targets: usize,
    },
    /// A name is not one of the robot's actuated joints.
    #[error("command names unknown joint {0:?}")]
    UnknownJoint(String),
    /// A target has a non-finite value or a negative gain.
    #[error("command target for {0:?} is not finite or has a negative gain")]
    InvalidTarget(String),
}

/// The joint motor drivers: held targets, the torque applied in the last step.
#[derive(Clone, Debug)]
pub(crate) struct Actuation {
    names: Vec<String>,
    effort_limits_nm: Vec<f64>,
    targets: Vec<JointTarget>,
    /// For the last command's name order: joint index of each entry (reused when the next
    /// command has the same names, the usual case).
    command_order: Vec<usize>,
    command_names: Vec<String>,
    applied_nm: Vec<f64>,
    q_rad: Vec<f64>,
    qd_radps: Vec<f64>,
}

impl Actuation {
    pub(crate) fn new(model: &RobotModel, initial: Vec<JointTarget>) -> Self {
        let n = model.joints.len();
        Actuation {
            names: model.joint_names(),
            effort_limits_nm: model.joints.iter().map(|j| j.effort_limit_nm).collect(),
            targets: initial,
            command_order: Vec::with_capacity(n),
            command_names: Vec::with_capacity(n),
            applied_nm: vec![0.0; n],
            q_rad: vec![0.0; n],
            qd_radps: vec![0.0; n],
        }
    }

    /// Takes a command: the named joints get new targets, the others keep theirs.
    pub(crate) fn set_command(&mut self, command: &JointCommand) -> Result<(), CommandError> {
        if command.names.len() != command.targets.len() {
            return Err(CommandError::LengthMismatch {
                names: command.names.len(),
                targets: command.targets.len(),
            });
        }
        if command.names != self.command_names {
            let mut order = Vec::with_capacity(command.names.len());
            for name in &command.names {
                let i = self
                    .names
                    .iter()
                    .position(|n| n == name)
                    .ok_or_else(|| CommandError::UnknownJoint(name.clone()))?;
                order.push(i);
            }
            self.command_order = order;
            self.command_names.clone_from(&command.names);
        }
        if let Some((name, _)) = command
            .names
            .iter()
            .zip(&command.targets)
            .find(|(_, t)| !t.is_valid())
        {
            return Err(CommandError::InvalidTarget(name.clone()));
        }
        for (&i, target) in self.command_order.iter().zip(&command.targets) {
            self.targets[i] = *target;
        }
        Ok(())
    }

    /// Reads the joints, computes the clamped PD + feed-forward torques and applies them as
    /// torque pairs for the coming physics step.
    pub(crate) fn apply(
        &mut self,
        robot: &RobotBodies,
        bodies: &mut RigidBodySet,
        multibodies: &MultibodyJointSet,
    ) {
        read_joints(robot, multibodies, &mut self.q_rad, &mut self.qd_radps);
        for &b in &robot.all_bodies {
            if let Some(rb) = bodies.get_mut(b) {
                rb.reset_torques(false);
            }
        }
        for (i, joint) in robot.joints.iter().enumerate() {
            let t = &self.targets[i];
            let limit = self.effort_limits_nm[i];
            let tau = (t.kp * (t.position_rad - self.q_rad[i])
                + t.kd * (t.velocity_radps - self.qd_radps[i])
                + t.torque_ff_nm)
                .clamp(-limit, limit);
            self.applied_nm[i] = tau;
            let Some(axis_in_world) = bodies
                .get(joint.child)
                .map(|rb| *rb.rotation() * joint.axis_in_child)
            else {
                continue;
            };
            let torque = axis_in_world * tau as Real;
            if let Some(rb) = bodies.get_mut(joint.child) {
                rb.add_torque(torque, false);
            }
            if let Some(rb) = bodies.get_mut(joint.parent) {
                rb.add_torque(-torque, false);
            }
        }
    }

    /// Torque applied in the last step, Nm, wire order.
    pub(crate) fn applied_nm(&self) -> &[f64] {
        &self.applied_nm
    }
}

/// Joint angles and rates from the multibody's reduced coordinates, wire order.
pub(crate) fn read_joints(
    robot: &RobotBodies,
    multibodies: &MultibodyJointSet,
    q_rad: &mut [f64],
    qd_radps: &mut [f64],
) {
    let Some(mb) = multibodies.get_multibody(robot.multibody) else {
        return;
    };
    let velocities = mb.generalized_velocity();
    for (i, joint) in robot.joints.iter().enumerate() {
        if let Some(link) = mb.link(joint.link_id) {
            // A revolute joint's free coordinate is its angle about the joint's x axis (the
            // URDF axis): spatial index 3.
            q_rad[i] = link.joint().coords()[3] as f64;
            qd_radps[i] = velocities.get(link.assembly_id()).copied().unwrap_or(0.0) as f64;
        }
    }
}
