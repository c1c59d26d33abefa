//! Linear MPC on a single rigid body and joint-level control.
//!
//! [`Mpc`] plans the ground reaction forces of the stance feet over a short horizon (Di Carlo et
//! al. 2018, with exact friction cones), [`JointController`] turns foot targets and those forces
//! into per-joint PD targets plus `tau = -J^T f`. Forces are world-frame ground-on-robot forces,
//! N; per-leg arrays follow [`Leg`](foothold_protocol::Leg) order.

/// Static-balance forces, the MPC's fallback.
mod fallback;
/// Joint targets, gains and feed-forward torques.
mod joint;
/// The MPC: build once, update in place, solve.
mod mpc;
/// MPC settings, defaults, validation and errors.
mod mpc_config;
/// The MPC's sparse QP layout and constraint stamping.
mod mpc_problem;
/// Single-rigid-body model and its discretisation.
mod srb_model;

#[cfg(test)]
mod mpc_tests;

pub use fallback::StaticBalance;
pub use joint::{
    JointControlConfig, JointControlError, JointControlInput, JointControlOutput, JointController,
    JointGains, JointTargets, LegCommand, feedforward_torque,
};
pub use mpc::{FallbackReason, Mpc, MpcInput, MpcOutput, MpcStatus};
pub use mpc_config::{MpcConfig, MpcError, MpcWeights};
pub use srb_model::{DiscreteSrb, INPUT_DIM, STATE_DIM, SrbBody, SrbState, world_inertia_inverse};
