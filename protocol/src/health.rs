//! Node health: loop rates, solver timings, late ticks, and the fallback in use.

use serde::{Deserialize, Serialize};

use crate::Header;

/// One loop's measured rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct LoopRate {
    /// Loop name (`perception`, `planner`, `mpc`, `pd`, `physics`, ...).
    pub name: String,
    /// Measured rate over the last report period, Hz.
    pub rate_hz: f64,
    /// The rate the loop is meant to run at, Hz.
    pub target_hz: f64,
}

/// The safe behaviour a node has fallen back to.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Fallback {
    /// Normal operation.
    #[default]
    None,
    /// Standing still on joint PD holds.
    Stand,
    /// Holding the last command.
    HoldLastCommand,
    /// The MPC failed and a static force distribution is in use.
    StaticForces,
}

/// A node's periodic report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Health {
    /// Stamp on the node's clock.
    pub header: Header,
    /// Node name (`robot`, `sim`, `viz`).
    pub node: String,
    /// Loop rates.
    pub loops: Vec<LoopRate>,
    /// Median MPC solve time over the period, ms (robot only).
    pub mpc_solve_ms_median: Option<f64>,
    /// p99 MPC solve time over the period, ms (robot only).
    pub mpc_solve_ms_p99: Option<f64>,
    /// Ticks that missed their deadline since start.
    pub late_ticks: u64,
    /// Messages that failed to decode since start.
    pub decode_errors: u64,
    /// Fallback in use.
    pub fallback: Fallback,
    /// Human-readable notes: why a fallback is in use, warnings.
    pub notes: Vec<String>,
}
