//! # foothold-viz
//!
//! The viewer bridge: subscribes to a robot's key expressions over Zenoh and logs everything to
//! Rerun, with a default blueprint, to one of three sinks (a running viewer, a web viewer served
//! from this process, or an `.rrd` file). The only crate that knows Rerun.
//!
//! Recordings have two timelines: `sim_time` (from the messages' sim stamps) and `wall_time`.

pub mod blueprint;
pub mod bridge;
mod colors;
pub mod entities;
pub mod logger;
pub mod robot_model;
pub mod sink;

pub use blueprint::{default_blueprint, send_default_blueprint};
pub use bridge::{BridgeStats, Dispatch, dispatch};
pub use logger::{Logger, SIM_TIME, WALL_TIME};
pub use robot_model::RobotModel;
pub use sink::{OpenRecording, Sink, SinkError, WebOptions};
