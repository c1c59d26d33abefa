//! What every message starts with: a stamp, the clock it was read from, and a frame id.

use serde::{Deserialize, Serialize};

/// Which clock a stamp was read from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Clock {
    /// Simulated time, nanoseconds since the scenario started.
    #[default]
    Sim,
    /// Wall-clock time, nanoseconds since the Unix epoch.
    Wall,
}

/// A point in time on one clock.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct Stamp {
    /// Nanoseconds on `clock`.
    pub ns: i64,
    /// The clock `ns` was read from.
    pub clock: Clock,
}

impl Stamp {
    /// A sim-time stamp from seconds.
    pub fn sim_from_secs(t_s: f64) -> Self {
        Stamp {
            ns: (t_s * 1e9).round() as i64,
            clock: Clock::Sim,
        }
    }

    /// The wall clock now.
    pub fn wall_now() -> Self {
        let ns = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as i64)
            .unwrap_or(0);
        Stamp {
            ns,
            clock: Clock::Wall,
        }
    }

    /// Seconds on this stamp's clock.
    pub fn secs(&self) -> f64 {
        self.ns as f64 * 1e-9
    }
}

/// Stamp, frame and sequence number carried by every message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Header {
    /// When the data was measured or computed.
    pub stamp: Stamp,
    /// The frame the message's geometry is expressed in (see [`crate::frames`]).
    pub frame_id: String,
    /// Per-publisher sequence number, starting at 0; gaps mean lost messages.
    pub seq: u64,
}

impl Header {
    /// A header in `frame_id` at `stamp`.
    pub fn new(stamp: Stamp, frame_id: &str, seq: u64) -> Self {
        Header {
            stamp,
            frame_id: frame_id.to_owned(),
            seq,
        }
    }
}
