//! Per-leg forward/inverse kinematics and foot Jacobians, built from the URDF.
//!
//! Any quadruped URDF works: [`QuadrupedModel`] finds the four chains of three revolute joints
//! below the body, folds fixed joints (feet, IMU, shoulder links) into the transforms and classifies
//! legs by hip position (x > 0 front, y > 0 left), never by name. Frames: the body frame is the
//! frame of the link the legs hang from (`trunk`); foot positions are `foot_in_body`, m; joint
//! angles `q = [haa, hfe, kfe]`, rad. Hot paths ([`LegKinematics::foot_in_body`],
//! [`LegKinematics::jacobian`], [`LegKinematics::inverse_kinematics`]) are fixed-size and
//! allocation-free.

/// Why a URDF cannot be used.
mod error;
/// Inverse kinematics and reachability.
mod ik;
/// Mass properties and lumping.
mod inertia;
/// One leg: forward kinematics and Jacobian.
mod leg;
/// The quadruped built from a URDF.
mod model;
/// The URDF as an indexed tree (internal).
mod urdf_tree;

#[cfg(test)]
mod tests;

pub use error::KinematicsError;
pub use ik::{IkConfig, IkSolution, IkStatus, Reachability};
pub use inertia::RigidBodyInertia;
pub use leg::{HAA, HFE, JointLimits, KFE, LegKinematics};
pub use model::{CANINE_URDF, QuadrupedModel};
