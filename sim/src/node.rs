//! The simulator as a Zenoh node: sensors and ground truth out, joint commands in.
//!
//! Publishes `sensors/imu` and `sensors/joints` every control tick, `sensors/cloud` on the ticks
//! the depth sensor scans, `sim/truth` at [`NodeConfig::truth_rate_hz`]; takes `cmd/joints`.
//!
//! [`Pacing::Lockstep`]: after publishing a tick's readings the node waits (up to a timeout) for
//! the command whose `header.stamp` equals that tick's stamp, then steps. A command for an
//! earlier tick is late; none before the timeout is missing; both are counted and the newest
//! command received stays in force. Until the first command ever arrives (no robot yet) the
//! node holds the standing pose and runs at real-time pace instead of waiting every tick.
//!
//! [`Pacing::RealTime`]: the node steps at wall-clock pace and applies the newest command
//! received before each tick.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use foothold_protocol::transport::{
    NodeRole, TransportError, TypedPublisher, TypedSubscriber, ZenohOptions, open_session,
};
use foothold_protocol::{
    Controller, GroundTruth, Header, ImuSample, JointCommand, JointState, Keys, PointCloud,
    SimTerrain, TerrainBox, frames,
};
use serde::Serialize;

use crate::world::Simulation;

/// How the node paces simulated time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pacing {
    /// Wait for each tick's command, up to `command_timeout_s`.
    Lockstep {
        /// How long to wait for a tick's command, s.
        command_timeout_s: f64,
    },
    /// Step at wall-clock pace with the newest command received.
    RealTime,
}

/// Node settings.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeConfig {
    /// The robot's name in key expressions. Default `default`.
    pub robot_name: String,
    /// How to open the Zenoh session. Default: loopback peers.
    pub zenoh: ZenohOptions,
    /// Pacing. Default lockstep with a 0.05 s command timeout.
    pub pacing: Pacing,
    /// Ground truth publication rate, Hz. Default 50.
    pub truth_rate_hz: f64,
    /// Stop after this much sim time, s. Default `None` (until `stop` is set).
    pub duration_s: Option<f64>,
    /// Before the first tick, wait up to this long for a subscriber to `sensors/joints` (a
    /// robot or a viewer), so the first readings are not published into the void, s.
    /// Default 2.
    pub start_wait_s: f64,
}

impl Default for NodeConfig {
    fn default() -> Self {
        NodeConfig {
            robot_name: "default".to_owned(),
            zenoh: ZenohOptions::default(),
            pacing: Pacing::Lockstep {
                command_timeout_s: 0.05,
            },
            truth_rate_hz: 50.0,
            duration_s: None,
            start_wait_s: 2.0,
        }
    }
}

/// Why the node stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The robot name cannot be used in a key.
    #[error(transparent)]
    BadRobotName(#[from] foothold_protocol::keys::BadRobotName),
    /// Zenoh failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
}

/// What happened while the node ran.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct NodeReport {
    /// Control ticks run.
    pub ticks: u64,
    /// Sim time at the end, s.
    pub sim_time_s: f64,
    /// Commands received and applied.
    pub commands_received: u64,
    /// Commands that answered an earlier tick than the one waited for.
    pub late_commands: u64,
    /// Ticks whose command did not arrive before the timeout (lockstep only).
    pub missing_commands: u64,
    /// Commands the simulator refused (unknown joints, bad values).
    pub rejected_commands: u64,
    /// Messages on `cmd/joints` that did not decode.
    pub decode_errors: u64,
    /// The robot fell.
    pub fell: bool,
    /// Horizontal distance from the trunk to the scenario's goal at the end, m.
    pub distance_to_goal_m: f64,
    /// Largest foot slip of the run (before any fall), m.
    pub max_slip_m: f64,
}

struct Endpoint {
    imu: TypedPublisher<ImuSample>,
    joints: TypedPublisher<JointState>,
    cloud: TypedPublisher<PointCloud>,
    truth: TypedPublisher<GroundTruth>,
    terrain: TypedPublisher<SimTerrain>,
    commands: TypedSubscriber<JointCommand>,
}

impl Endpoint {
    fn publish(&self, sim: &Simulation, with_truth: bool) -> Result<(), TransportError> {
        self.imu.put(sim.imu())?;
        self.joints.put(sim.joints())?;
        if let Some(cloud) = sim.fresh_cloud() {
            self.cloud.put(cloud)?;
        }
        if with_truth {
            self.truth.put(sim.ground_truth())?;
        }
        Ok(())
    }
}

/// Runs the simulation as a Zenoh node until `stop` is set or `config.duration_s` of sim time
/// has passed.
pub fn run_node(
    sim: &mut Simulation,
    config: &NodeConfig,
    stop: &AtomicBool,
) -> Result<NodeReport, NodeError> {
    let keys = Keys::new(&config.robot_name)?;
    let session = open_session(NodeRole::Sim, &config.zenoh)?;
    let endpoint = Endpoint {
        imu: TypedPublisher::new(&session, keys.imu())?,
        joints: TypedPublisher::new(&session, keys.joints())?,
        cloud: TypedPublisher::new(&session, keys.cloud())?,
        truth: TypedPublisher::new(&session, keys.truth())?,
        terrain: TypedPublisher::new(&session, keys.terrain())?,
        commands: TypedSubscriber::fifo(&session, keys.joint_command())?,
    };
    tracing::info!(
        scenario = %sim.scenario().name,
        robot = %sim.model().name,
        prefix = keys.prefix(),
        "sim node up"
    );
    if !endpoint
        .joints
        .wait_for_subscriber(Duration::from_secs_f64(config.start_wait_s.max(0.0)))
    {
        tracing::info!(
            "no subscriber on {} yet; starting anyway",
            endpoint.joints.key()
        );
    }
    let mut report = NodeReport::default();
    let mut stand = sim.stand_controller();
    let mut robot_seen = false;
    let truth_period_s = 1.0 / config.truth_rate_hz.max(1.0e-3);
    let mut next_truth_s = 0.0;
    let mut next_terrain_s = 0.0;
    let terrain = SimTerrain {
        header: Header::new(sim.stamp(), frames::WORLD, 0),
        scenario: sim.scenario().name.clone(),
        boxes: sim
            .terrain()
            .boxes()
            .iter()
            .map(|b| {
                // A rotation about +y by -pitch raises the box's +x end (as `world_from_box`).
                let half = -0.5 * b.pitch_up_rad;
                TerrainBox {
                    world_from_box: foothold_protocol::Pose {
                        translation_m: b.center_m,
                        rotation_xyzw: [0.0, half.sin(), 0.0, half.cos()],
                    },
                    half_extents_m: b.half_extents_m,
                }
            })
            .collect(),
    };
    let wall_start = Instant::now();
    let sim_start_s = sim.sim_time_s();
    loop {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        if config
            .duration_s
            .is_some_and(|d| sim.sim_time_s() - sim_start_s >= d)
        {
            break;
        }
        let now_s = sim.sim_time_s();
        // The terrain, for viewers that join late: once per second of sim time.
        if now_s + 1.0e-9 >= next_terrain_s {
            next_terrain_s += 1.0;
            endpoint.terrain.put(&terrain)?;
        }
        let with_truth = now_s + 1.0e-9 >= next_truth_s;
        if with_truth {
            next_truth_s += truth_period_s;
        }
        endpoint.publish(sim, with_truth)?;
        let stamp = sim.stamp();
        let mut command = None;
        match config.pacing {
            Pacing::Lockstep { command_timeout_s } if robot_seen => {
                let deadline = Instant::now() + Duration::from_secs_f64(command_timeout_s);
                loop {
                    let left = deadline.saturating_duration_since(Instant::now());
                    match endpoint.commands.recv_timeout(left)? {
                        Some(Ok(c)) => {
                            let matches = c.header.stamp.ns >= stamp.ns;
                            if !matches {
                                report.late_commands += 1;
                            }
                            command = Some(c);
                            if matches {
                                break;
                            }
                        }
                        Some(Err(_)) => report.decode_errors += 1,
                        None => {
                            report.missing_commands += 1;
                            break;
                        }
                    }
                }
            }
            _ => {
                while let Some(received) = endpoint.commands.try_recv()? {
                    match received {
                        Ok(c) => command = Some(c),
                        Err(_) => report.decode_errors += 1,
                    }
                }
            }
        }
        match command {
            Some(c) => {
                robot_seen = true;
                report.commands_received += 1;
                if sim.apply_command(&c).is_err() {
                    report.rejected_commands += 1;
                }
            }
            None if !robot_seen => {
                let c = stand.control(&sim.control_input());
                let _ = sim.apply_command(&c);
            }
            None => {}
        }
        sim.advance();
        report.ticks += 1;
        let realtime = matches!(config.pacing, Pacing::RealTime) || !robot_seen;
        if realtime {
            pace(wall_start, sim.sim_time_s() - sim_start_s);
        }
    }
    report.sim_time_s = sim.sim_time_s();
    report.fell = sim.ground_truth().fallen;
    report.distance_to_goal_m = sim.ground_truth().distance_to_goal_m;
    report.max_slip_m = sim.ground_truth().max_slip_m;
    tracing::info!(?report, "sim node done");
    Ok(report)
}

/// Sleeps until `sim_elapsed_s` of wall time has passed since `wall_start`.
fn pace(wall_start: Instant, sim_elapsed_s: f64) {
    let target = Duration::from_secs_f64(sim_elapsed_s.max(0.0));
    let elapsed = wall_start.elapsed();
    if target > elapsed {
        std::thread::sleep(target - elapsed);
    }
}
