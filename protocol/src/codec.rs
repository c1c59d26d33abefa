//! The one wire encoding: a 4-byte envelope, then the message as postcard.
//!
//! ```text
//! byte 0..2  magic  b"FH"
//! byte 2     PROTOCOL_VERSION
//! byte 3     MessageKind (u8)
//! byte 4..   postcard (serde) body; little-endian varints, IEEE floats as 4 or 8 raw bytes
//! ```
//!
//! Postcard is compact for bulk data (a point is 12 bytes, a height-map cell a few bytes) and has
//! no schema to ship. Decoding never panics: wrong magic, version or kind, truncated, oversize,
//! trailing or random bytes are each a [`DecodeError`]. Goals are also accepted as JSON
//! ([`decode_goal`]).

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::{
    Goal, GoalAck, GroundReactionForces, GroundTruth, Health, HeightMap, ImuSample, JointCommand,
    JointState, Keyframe, PlanarRegions, PointCloud, RobotState, SimTerrain, StairState,
};

/// First two bytes of every message.
pub const MAGIC: [u8; 2] = *b"FH";
/// Bumped on every change of any message's layout (the golden-bytes tests pin it).
pub const PROTOCOL_VERSION: u8 = 1;
/// Envelope length in bytes.
pub const ENVELOPE_LEN: usize = 4;
/// Largest message [`decode`] accepts, bytes (64 MiB: a 5-million-point cloud).
pub const MAX_MESSAGE_BYTES: usize = 64 << 20;

/// The type tag in byte 3 of the envelope.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum MessageKind {
    /// [`PointCloud`]
    PointCloud = 1,
    /// [`ImuSample`]
    ImuSample = 2,
    /// [`JointState`]
    JointState = 3,
    /// [`JointCommand`]
    JointCommand = 4,
    /// [`RobotState`]
    RobotState = 5,
    /// [`HeightMap`]
    HeightMap = 6,
    /// [`PlanarRegions`]
    PlanarRegions = 7,
    /// [`StairState`]
    StairState = 8,
    /// [`Keyframe`]
    Keyframe = 9,
    /// [`GroundReactionForces`]
    GroundReactionForces = 10,
    /// [`Goal`]
    Goal = 11,
    /// [`GoalAck`]
    GoalAck = 12,
    /// [`Health`]
    Health = 13,
    /// [`GroundTruth`]
    GroundTruth = 14,
    /// [`SimTerrain`]
    SimTerrain = 15,
}

/// A type that travels on the wire.
pub trait Message: Serialize + DeserializeOwned {
    /// Its tag in the envelope.
    const KIND: MessageKind;
}

macro_rules! impl_message {
    ($($ty:ident),* $(,)?) => {
        $(impl Message for $ty {
            const KIND: MessageKind = MessageKind::$ty;
        })*
    };
}

impl_message!(
    PointCloud,
    ImuSample,
    JointState,
    JointCommand,
    RobotState,
    HeightMap,
    PlanarRegions,
    StairState,
    Keyframe,
    GroundReactionForces,
    Goal,
    GoalAck,
    Health,
    GroundTruth,
    SimTerrain,
);

/// Why bytes could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// Fewer bytes than the envelope.
    #[error("message truncated: {len} bytes, the envelope alone is {ENVELOPE_LEN}")]
    Truncated {
        /// Bytes received.
        len: usize,
    },
    /// Larger than [`MAX_MESSAGE_BYTES`].
    #[error("message of {len} bytes exceeds the {limit} byte limit")]
    Oversize {
        /// Bytes received.
        len: usize,
        /// The limit.
        limit: usize,
    },
    /// Not a foothold message.
    #[error("bad magic {found:02x?}, expected {MAGIC:02x?}: not a foothold message")]
    BadMagic {
        /// The first two bytes.
        found: [u8; 2],
    },
    /// A different protocol version.
    #[error("protocol version {found}, this build speaks {PROTOCOL_VERSION}")]
    WrongVersion {
        /// The version byte received.
        found: u8,
    },
    /// A message of another type.
    #[error("expected a {expected:?} message, got kind {found}")]
    WrongKind {
        /// The type asked for.
        expected: MessageKind,
        /// The kind byte received.
        found: u8,
    },
    /// The body does not parse as the expected type.
    #[error("malformed {kind:?} body: {reason}")]
    Malformed {
        /// The type asked for.
        kind: MessageKind,
        /// What postcard or serde_json said.
        reason: String,
    },
    /// Bytes left over after the body.
    #[error("{count} trailing bytes after a {kind:?} body")]
    TrailingBytes {
        /// The type asked for.
        kind: MessageKind,
        /// Leftover bytes.
        count: usize,
    },
}

/// Encodes `message` with its envelope.
pub fn encode<M: Message>(message: &M) -> Vec<u8> {
    let mut out = Vec::with_capacity(64);
    out.extend_from_slice(&MAGIC);
    out.push(PROTOCOL_VERSION);
    out.push(M::KIND as u8);
    // Serialising our own plain-data types into a Vec cannot fail: postcard only errors on
    // unsupported serde features (maps with unknown length, etc.), which no message uses.
    match postcard::to_extend(message, out) {
        Ok(bytes) => bytes,
        Err(err) => unreachable!("postcard cannot fail on foothold messages: {err}"),
    }
}

/// Decodes a message of type `M`, checking envelope, size and trailing bytes.
pub fn decode<M: Message>(bytes: &[u8]) -> Result<M, DecodeError> {
    decode_with_limit(bytes, MAX_MESSAGE_BYTES)
}

/// [`decode`] with a caller-chosen size limit.
pub fn decode_with_limit<M: Message>(bytes: &[u8], limit: usize) -> Result<M, DecodeError> {
    if bytes.len() > limit {
        return Err(DecodeError::Oversize {
            len: bytes.len(),
            limit,
        });
    }
    let (envelope, body) = match bytes.split_first_chunk::<ENVELOPE_LEN>() {
        Some(split) => split,
        None => return Err(DecodeError::Truncated { len: bytes.len() }),
    };
    if envelope[..2] != MAGIC {
        return Err(DecodeError::BadMagic {
            found: [envelope[0], envelope[1]],
        });
    }
    if envelope[2] != PROTOCOL_VERSION {
        return Err(DecodeError::WrongVersion { found: envelope[2] });
    }
    if envelope[3] != M::KIND as u8 {
        return Err(DecodeError::WrongKind {
            expected: M::KIND,
            found: envelope[3],
        });
    }
    let (message, rest) =
        postcard::take_from_bytes::<M>(body).map_err(|err| DecodeError::Malformed {
            kind: M::KIND,
            reason: err.to_string(),
        })?;
    if !rest.is_empty() {
        return Err(DecodeError::TrailingBytes {
            kind: M::KIND,
            count: rest.len(),
        });
    }
    Ok(message)
}

/// Decodes a goal sent either in the binary encoding or as a JSON object (first non-space byte
/// `{`). The goal is not validated here: see [`Goal::validate`].
pub fn decode_goal(bytes: &[u8]) -> Result<Goal, DecodeError> {
    let first = bytes.iter().find(|b| !b.is_ascii_whitespace());
    if first == Some(&b'{') {
        if bytes.len() > MAX_MESSAGE_BYTES {
            return Err(DecodeError::Oversize {
                len: bytes.len(),
                limit: MAX_MESSAGE_BYTES,
            });
        }
        return serde_json::from_slice(bytes).map_err(|err| DecodeError::Malformed {
            kind: MessageKind::Goal,
            reason: err.to_string(),
        });
    }
    decode(bytes)
}
