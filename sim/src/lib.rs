//! # foothold-sim
//!
//! The physics world the robot walks in: a rapier3d multibody built from the robot's URDF, the
//! paper's terrains from scenario files, simulated sensors (depth, IMU, encoders) and the ground
//! truth every score comes from (falls, slip, speed).
//!
//! Invariants: the robot learns about the world only through [`sensors`]; everything scored
//! comes from the physics ([`ground_truth`]); nothing here knows a particular robot (legs and
//! joints are found in the URDF by structure); only [`node`] touches the network.
//!
//! Two ways to run, same [`Simulation`]: [`run_node`] serves sensors and ground truth over Zenoh
//! and takes joint commands (lockstep on sim time, or real-time pace); [`run_trial`] drives a
//! [`foothold_protocol::Controller`] in process, deterministically.
//!
//! How torques reach the joints and what rapier does with friction: [`actuation`].

/// How commands become clamped joint torques; what rapier does with friction.
pub mod actuation;
/// `foothold bench sim`: real-time factor and per-stage times.
pub mod bench;
/// [`SimConfig`]: robot file, physics step, rates, sensors, truth, stand pose.
mod config;
/// Contacts, contact forces, slip, falls and progress, from the physics.
pub mod ground_truth;
/// [`run_trial`]: in-process lockstep until goal, fall or time limit.
mod lockstep;
/// Fixed joints merged into their parents before the multibody is built.
mod lumping;
/// [`run_node`]: the simulator as a Zenoh node (lockstep or real time).
pub mod node;
/// [`RobotModel`]: legs, joints, limits and feet read from any quadruped URDF.
mod robot_model;
/// [`Scenario`]: scenario files, builtins, validation.
mod scenario;
/// Depth (ray casting), IMU and joint encoders.
pub mod sensors;
/// [`StandController`]: joint PD at the configured standing pose.
mod stand;
/// Terrains as fixed boxes: flat, stairs, stones, gap, uneven, ramp.
pub mod terrain;
/// [`Simulation`]: the rapier world stepped tick by tick.
mod world;

pub use actuation::CommandError;
pub use bench::{SimBenchConfig, SimBenchReport};
pub use config::{PhysicsConfig, RobotConfig, SimConfig};
pub use ground_truth::{FallReason, TruthConfig};
pub use lockstep::{TrialOutcome, TrialResult, run_trial};
pub use node::{NodeConfig, NodeError, NodeReport, Pacing, run_node};
pub use robot_model::{ActuatedJoint, Foot, JointRole, RobotModel, RobotModelError};
pub use scenario::{FrictionSpec, GoalSpec, Scenario, ScenarioError, StartPose};
pub use sensors::{DepthConfig, EncoderConfig, ImuConfig};
pub use stand::{StandConfig, StandController};
pub use terrain::{TerrainBox, TerrainSpec};
pub use world::{Simulation, StageTimes};

/// Why a simulation could not be built.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A configuration value is out of range.
    #[error("sim config: `{field}` {reason}")]
    Config {
        /// The dotted field name.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The scenario could not be loaded.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The URDF is not a usable quadruped.
    #[error(transparent)]
    RobotModel(#[from] RobotModelError),
    /// The robot could not be built into the world.
    #[error("robot {origin}: {message}")]
    Robot {
        /// Where the URDF came from.
        origin: String,
        /// What went wrong.
        message: String,
    },
}
