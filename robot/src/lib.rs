//! # foothold-robot
//!
//! The robot side of foothold: everything between sensor data and joint commands, written as plain
//! functions and structs that know nothing of Zenoh or Rerun (sans-IO). Only [`node`] touches the
//! network.
//!
//! Data flow: [`perception`] turns a point cloud and the estimated pose into a height map, normals,
//! planar regions, edge margins and a stair state; [`kinematics`] gives each leg's forward and
//! inverse kinematics and foot Jacobian from the robot's URDF; [`control`] turns planned body and
//! foot trajectories into ground reaction forces (linear MPC with friction cones) and joint
//! commands (joint PD plus `J^T f`).

pub mod benchmarks;
pub mod control;
pub mod controller;
pub mod estimation;
pub mod goal;
pub mod kinematics;
pub mod messages;
pub mod node;
pub mod perception;
pub mod planning;
