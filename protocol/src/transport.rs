//! Zenoh session set-up, in one place, and typed publish/subscribe (feature `zenoh`).
//!
//! By default every node is a Zenoh *peer* on loopback with multicast and gossip scouting off, so
//! it works in CI and on a laptop with no network: each node role listens on its own port
//! (`port_base + offset`, see [`NodeRole`]) and connects to the others' ports, retrying in the
//! background until they come up. A standard Zenoh JSON5 config file replaces all of that to
//! join a router (`zenohd`) or reach another machine.

use std::marker::PhantomData;
use std::path::PathBuf;
use std::time::Duration;

use zenoh::Wait;
use zenoh::handlers::{FifoChannelHandler, RingChannel, RingChannelHandler};
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::Sample;

use crate::codec::{DecodeError, Message, decode, encode};

/// Default first loopback port (Zenoh's usual port).
pub const DEFAULT_PORT_BASE: u16 = 7447;

/// Which node a session belongs to: it decides the loopback port it listens on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeRole {
    /// The robot node, `port_base + 0`.
    Robot,
    /// The simulator node, `port_base + 1`.
    Sim,
    /// The viewer bridge, `port_base + 2`.
    Viz,
    /// A short-lived client (`foothold goal`, tests): listens nowhere, connects to all.
    Client,
}

impl NodeRole {
    const LISTENING: [NodeRole; 3] = [NodeRole::Robot, NodeRole::Sim, NodeRole::Viz];

    fn port_offset(self) -> Option<u16> {
        match self {
            NodeRole::Robot => Some(0),
            NodeRole::Sim => Some(1),
            NodeRole::Viz => Some(2),
            NodeRole::Client => None,
        }
    }
}

/// How to open a Zenoh session.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ZenohOptions {
    /// A Zenoh JSON5 config file; when set, it is used as is and the loopback settings below
    /// are ignored. Default: none.
    pub config_file: Option<PathBuf>,
    /// First loopback port of the default peer mesh. Default: [`DEFAULT_PORT_BASE`].
    pub port_base: u16,
}

impl Default for ZenohOptions {
    fn default() -> Self {
        ZenohOptions {
            config_file: None,
            port_base: DEFAULT_PORT_BASE,
        }
    }
}

/// Why a session or a declaration failed.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// The config file could not be read or parsed.
    #[error("zenoh config {path}: {reason}")]
    Config {
        /// The file.
        path: PathBuf,
        /// What Zenoh said.
        reason: String,
    },
    /// Zenoh refused to open the session (e.g. the listen port is taken).
    #[error("cannot open the zenoh session: {0}")]
    Open(String),
    /// A publisher or subscriber could not be declared.
    #[error("cannot declare {what} on {key}: {reason}")]
    Declare {
        /// Publisher or subscriber.
        what: &'static str,
        /// The key expression.
        key: String,
        /// What Zenoh said.
        reason: String,
    },
    /// A put failed.
    #[error("cannot publish on {key}: {reason}")]
    Put {
        /// The key expression.
        key: String,
        /// What Zenoh said.
        reason: String,
    },
    /// The subscriber's channel is closed (the session ended).
    #[error("subscriber on {key} closed")]
    Closed {
        /// The key expression.
        key: String,
    },
}

fn insert(config: &mut zenoh::Config, key: &str, json5: &str) -> Result<(), TransportError> {
    config
        .insert_json5(key, json5)
        .map_err(|err| TransportError::Open(format!("config {key} = {json5}: {err}")))
}

/// The Zenoh config for `role` under `options`.
pub fn zenoh_config(
    role: NodeRole,
    options: &ZenohOptions,
) -> Result<zenoh::Config, TransportError> {
    if let Some(path) = &options.config_file {
        return zenoh::Config::from_file(path).map_err(|err| TransportError::Config {
            path: path.clone(),
            reason: err.to_string(),
        });
    }
    let endpoint = |r: NodeRole| {
        r.port_offset().map(|offset| {
            format!(
                "\"tcp/127.0.0.1:{}\"",
                options.port_base.saturating_add(offset)
            )
        })
    };
    let listen: Vec<String> = endpoint(role).into_iter().collect();
    let connect: Vec<String> = NodeRole::LISTENING
        .into_iter()
        .filter(|r| *r != role)
        .filter_map(endpoint)
        .collect();
    let mut config = zenoh::Config::default();
    insert(&mut config, "mode", "\"peer\"")?;
    insert(&mut config, "scouting/multicast/enabled", "false")?;
    insert(&mut config, "scouting/gossip/enabled", "false")?;
    insert(
        &mut config,
        "listen/endpoints",
        &format!("[{}]", listen.join(",")),
    )?;
    insert(
        &mut config,
        "connect/endpoints",
        &format!("[{}]", connect.join(",")),
    )?;
    // Peers that are not up yet are retried in the background instead of failing the open
    // (an infinite timeout with exit_on_failure off spawns background connectors; a timeout of 0
    // would try each endpoint once and never again).
    insert(&mut config, "connect/timeout_ms", "-1")?;
    insert(&mut config, "connect/exit_on_failure", "false")?;
    // A dead or slow subscriber (a viewer that was killed) must not hold up a control loop:
    // droppable samples wait at most 0.1 ms for queue space (Zenoh's default is 1 ms, and 50 ms
    // for fragmented ones such as point clouds and height maps).
    insert(
        &mut config,
        "transport/link/tx/queue/congestion_control/drop",
        "{ wait_before_drop: 100, max_wait_before_drop_fragments: 1000 }",
    )?;
    insert(
        &mut config,
        "connect/retry",
        "{ period_init_ms: 50, period_max_ms: 1000, period_increase_factor: 2 }",
    )?;
    Ok(config)
}

/// Opens the session of `role`.
pub fn open_session(
    role: NodeRole,
    options: &ZenohOptions,
) -> Result<zenoh::Session, TransportError> {
    let config = zenoh_config(role, options)?;
    zenoh::open(config)
        .wait()
        .map_err(|err| TransportError::Open(err.to_string()))
}

/// A publisher of one message type. Puts never block: if the network or a subscriber cannot
/// keep up, samples are dropped (a dead viewer must not slow the robot).
pub struct TypedPublisher<M> {
    key: String,
    publisher: Publisher<'static>,
    _message: PhantomData<fn(&M)>,
}

impl<M: Message> TypedPublisher<M> {
    /// Declares a publisher of `M` on `key`.
    pub fn new(session: &zenoh::Session, key: String) -> Result<Self, TransportError> {
        let publisher = session
            .declare_publisher(key.clone())
            .congestion_control(CongestionControl::Drop)
            .wait()
            .map_err(|err| TransportError::Declare {
                what: "publisher",
                key: key.clone(),
                reason: err.to_string(),
            })?;
        Ok(TypedPublisher {
            key,
            publisher,
            _message: PhantomData,
        })
    }

    /// Encodes and publishes `message`.
    pub fn put(&self, message: &M) -> Result<(), TransportError> {
        self.publisher
            .put(encode(message))
            .wait()
            .map_err(|err| TransportError::Put {
                key: self.key.clone(),
                reason: err.to_string(),
            })
    }

    /// The key expression.
    pub fn key(&self) -> &str {
        &self.key
    }

    /// Waits until at least one subscriber matches this publisher, up to `timeout`.
    /// Returns whether one does.
    pub fn wait_for_subscriber(&self, timeout: Duration) -> bool {
        let deadline = std::time::Instant::now() + timeout;
        loop {
            let matching = self
                .publisher
                .matching_status()
                .wait()
                .map(|status| status.matching())
                .unwrap_or(false);
            if matching || std::time::Instant::now() >= deadline {
                return matching;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

enum Queue {
    Fifo(Subscriber<FifoChannelHandler<Sample>>),
    Latest(Subscriber<RingChannelHandler<Sample>>),
}

/// A subscriber of one message type.
pub struct TypedSubscriber<M> {
    key: String,
    queue: Queue,
    decoder: fn(&[u8]) -> Result<M, DecodeError>,
}

impl<M: Message> TypedSubscriber<M> {
    /// Every sample in arrival order (bounded FIFO of Zenoh's default size).
    pub fn fifo(session: &zenoh::Session, key: String) -> Result<Self, TransportError> {
        Self::fifo_with_decoder(session, key, decode::<M>)
    }

    /// Only the newest `depth` samples are kept; older ones are dropped (sensor streams).
    pub fn latest(
        session: &zenoh::Session,
        key: String,
        depth: usize,
    ) -> Result<Self, TransportError> {
        let subscriber = session
            .declare_subscriber(key.clone())
            .with(RingChannel::new(depth.max(1)))
            .wait()
            .map_err(|err| declare_error(&key, err))?;
        Ok(TypedSubscriber {
            key,
            queue: Queue::Latest(subscriber),
            decoder: decode::<M>,
        })
    }

    /// A FIFO subscriber with a custom decoder (e.g. [`crate::decode_goal`] for JSON goals).
    pub fn fifo_with_decoder(
        session: &zenoh::Session,
        key: String,
        decoder: fn(&[u8]) -> Result<M, DecodeError>,
    ) -> Result<Self, TransportError> {
        let subscriber = session
            .declare_subscriber(key.clone())
            .wait()
            .map_err(|err| declare_error(&key, err))?;
        Ok(TypedSubscriber {
            key,
            queue: Queue::Fifo(subscriber),
            decoder,
        })
    }

    /// The next message, waiting at most `timeout`. `Ok(None)` on timeout; `Ok(Some(Err(_)))`
    /// for bytes that did not decode (count them, do not stop).
    pub fn recv_timeout(
        &self,
        timeout: Duration,
    ) -> Result<Option<Result<M, DecodeError>>, TransportError> {
        let sample = match &self.queue {
            Queue::Fifo(s) => s.recv_timeout(timeout),
            Queue::Latest(s) => s.recv_timeout(timeout),
        }
        .map_err(|_| TransportError::Closed {
            key: self.key.clone(),
        })?;
        Ok(sample.map(|s| (self.decoder)(&s.payload().to_bytes())))
    }

    /// The next message if one is waiting.
    pub fn try_recv(&self) -> Result<Option<Result<M, DecodeError>>, TransportError> {
        let sample = match &self.queue {
            Queue::Fifo(s) => s.try_recv(),
            Queue::Latest(s) => s.try_recv(),
        }
        .map_err(|_| TransportError::Closed {
            key: self.key.clone(),
        })?;
        Ok(sample.map(|s| (self.decoder)(&s.payload().to_bytes())))
    }

    /// The key expression.
    pub fn key(&self) -> &str {
        &self.key
    }
}

fn declare_error(key: &str, err: zenoh::Error) -> TransportError {
    TransportError::Declare {
        what: "subscriber",
        key: key.to_owned(),
        reason: err.to_string(),
    }
}

/// Waits until `session` sees at least `peers` other peers or routers, up to `timeout`.
/// Returns the number seen.
pub fn wait_for_peers(session: &zenoh::Session, peers: usize, timeout: Duration) -> usize {
    let deadline = std::time::Instant::now() + timeout;
    loop {
        let seen =
            session.info().peers_zid().wait().count() + session.info().routers_zid().wait().count();
        if seen >= peers || std::time::Instant::now() >= deadline {
            return seen;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}
