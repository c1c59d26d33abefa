//! The Zenoh side: one wildcard subscription to `foothold/<robot>/**`, each sample decoded by its
//! key and handed to the [`Logger`].

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use foothold_protocol::{
    DecodeError, GoalAck, GroundReactionForces, GroundTruth, Health, HeightMap, JointState,
    Keyframe, Keys, PlanarRegions, PointCloud, RobotState, StairState, decode,
};
use zenoh::Wait;
use zenoh::handlers::RingChannel;

use crate::logger::Logger;

/// Why the bridge stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// The subscription could not be declared.
    #[error("cannot subscribe to {key}: {reason}")]
    Subscribe {
        /// Key expression.
        key: String,
        /// What Zenoh said.
        reason: String,
    },
}

/// What the bridge did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BridgeStats {
    /// Samples logged.
    pub logged: u64,
    /// Samples that did not decode.
    pub decode_errors: u64,
    /// Samples on keys the bridge does not show.
    pub ignored: u64,
    /// Rerun logging errors.
    pub log_errors: u64,
}

/// What happened to one sample.
#[derive(Debug)]
pub enum Dispatch {
    /// Logged.
    Logged,
    /// A key the viewer does not show (commands, goals in, IMU).
    Ignored,
    /// The bytes did not decode.
    Malformed(DecodeError),
    /// Rerun refused it.
    LogFailed(rerun::RecordingStreamError),
}

/// Decodes a sample by its key and logs it.
pub fn dispatch(logger: &mut Logger, keys: &Keys, key: &str, payload: &[u8]) -> Dispatch {
    fn log<M: foothold_protocol::Message>(
        payload: &[u8],
        logger: &mut Logger,
        f: impl FnOnce(&mut Logger, &M) -> Result<(), rerun::RecordingStreamError>,
    ) -> Dispatch {
        match decode::<M>(payload) {
            Ok(message) => match f(logger, &message) {
                Ok(()) => Dispatch::Logged,
                Err(err) => Dispatch::LogFailed(err),
            },
            Err(err) => Dispatch::Malformed(err),
        }
    }
    let Some(path) = key
        .strip_prefix(keys.prefix())
        .and_then(|rest| rest.strip_prefix('/'))
    else {
        return Dispatch::Ignored;
    };
    match path {
        "sensors/cloud" => log::<PointCloud>(payload, logger, Logger::log_point_cloud),
        "sensors/joints" => log::<JointState>(payload, logger, Logger::log_joint_state),
        "sim/truth" => log::<GroundTruth>(payload, logger, Logger::log_ground_truth),
        "sim/terrain" => log::<foothold_protocol::SimTerrain>(payload, logger, Logger::log_terrain),
        "state" => log::<RobotState>(payload, logger, Logger::log_robot_state),
        "perception/heightmap" => log::<HeightMap>(payload, logger, Logger::log_height_map),
        "perception/planes" => log::<PlanarRegions>(payload, logger, Logger::log_planes),
        "perception/stairs" => log::<StairState>(payload, logger, Logger::log_stair_state),
        "plan/keyframe" => log::<Keyframe>(payload, logger, Logger::log_keyframe),
        "control/grf" => log::<GroundReactionForces>(payload, logger, Logger::log_grf),
        "goal/ack" => log::<GoalAck>(payload, logger, Logger::log_goal_ack),
        p if p.starts_with("health/") => log::<Health>(payload, logger, Logger::log_health),
        _ => Dispatch::Ignored,
    }
}

/// Subscribes to everything of `keys` and logs it until `stop` is set or `until` passes.
/// The subscription keeps only the newest samples if logging falls behind.
pub fn run(
    session: &zenoh::Session,
    keys: &Keys,
    logger: &mut Logger,
    stop: &AtomicBool,
    until: Option<Instant>,
) -> Result<BridgeStats, BridgeError> {
    let key = keys.everything();
    let subscriber = session
        .declare_subscriber(key.clone())
        .with(RingChannel::new(4096))
        .wait()
        .map_err(|err| BridgeError::Subscribe {
            key: key.clone(),
            reason: err.to_string(),
        })?;
    let mut stats = BridgeStats::default();
    while !stop.load(Ordering::Relaxed) && until.is_none_or(|t| Instant::now() < t) {
        let sample = match subscriber.recv_timeout(Duration::from_millis(50)) {
            Ok(Some(sample)) => sample,
            Ok(None) => continue,
            Err(_) => break, // session closed
        };
        let bytes = sample.payload().to_bytes();
        match dispatch(logger, keys, sample.key_expr().as_str(), &bytes) {
            Dispatch::Logged => stats.logged += 1,
            Dispatch::Ignored => stats.ignored += 1,
            Dispatch::Malformed(err) => {
                stats.decode_errors += 1;
                tracing::warn!("dropping a sample on {}: {err}", sample.key_expr());
            }
            Dispatch::LogFailed(err) => {
                stats.log_errors += 1;
                tracing::warn!("rerun refused a sample on {}: {err}", sample.key_expr());
            }
        }
    }
    Ok(stats)
}
