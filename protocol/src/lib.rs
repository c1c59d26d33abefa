//! # foothold-protocol
//!
//! Every message the foothold nodes exchange, the key expressions they travel on, and the one
//! wire encoding. Plain data only: no maths library, no network (the Zenoh session set-up lives in
//! [`transport`], behind the `zenoh` feature).
//!
//! ## Encoding
//! A 4-byte envelope (`b"FH"`, [`PROTOCOL_VERSION`], [`MessageKind`]) followed by the message in
//! [postcard](https://docs.rs/postcard) (serde). Goals are also accepted as JSON. See [`codec`].
//!
//! ## Key expressions
//! Every topic is `foothold/<robot>/<path>`; the table is in [`keys`].
//!
//! ## Frames
//! `world`, `body`, `depth_sensor`, `imu`, `grid`: see [`frames`]. Units are SI and named in each
//! field (`_m`, `_rad`, `_n`, `_nm`, `_mps`).

pub mod codec;
mod command;
mod controller;
pub mod frames;
mod geometry;
mod goal;
mod header;
mod health;
pub mod keys;
mod leg;
mod plan;
mod sensors;
mod state;
mod terrain;
#[cfg(feature = "zenoh")]
pub mod transport;

pub use codec::{
    DecodeError, MAX_MESSAGE_BYTES, Message, MessageKind, PROTOCOL_VERSION, decode, decode_goal,
    encode,
};
pub use command::{JointCommand, JointTarget};
pub use controller::{ControlInput, Controller};
pub use geometry::{Pose, Pose2, Twist};
pub use goal::{Goal, GoalAck, GoalPlan, GoalRejection};
pub use header::{Clock, Header, Stamp};
pub use health::{Fallback, Health, LoopRate};
pub use keys::Keys;
pub use leg::Leg;
pub use plan::{ForceSource, GroundReactionForces, Keyframe};
pub use sensors::{ImuSample, JointState, PointCloud};
pub use state::{GroundTruth, RobotState, StateSource};
pub use terrain::{
    HeightMap, NO_PLANE, PlanarRegion, PlanarRegions, SimTerrain, StairPhase, StairState,
    TerrainBox,
};
