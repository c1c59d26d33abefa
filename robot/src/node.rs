//! The robot as a Zenoh node: sensor data in, joint commands and everything the stack produces
//! out. The only module of this crate that touches the network; it wires a
//! [`RobotController`] to its key expressions and nothing more.
//!
//! Each control tick is driven by a `sensors/joints` sample: the node pairs it with the newest
//! IMU sample, the newest point cloud (if one arrived) and the newest ground truth, answers
//! with a `cmd/joints` command stamped like the joint state (the simulator matches them in
//! lockstep), then publishes the controller's outbox. Goals (binary or JSON) are reviewed
//! between ticks and acknowledged on `goal/ack`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use foothold_protocol::transport::{TransportError, TypedPublisher, TypedSubscriber};
use foothold_protocol::{
    ControlInput, Controller, GoalAck, GroundReactionForces, GroundTruth, Health, HeightMap,
    ImuSample, JointCommand, JointState, Keyframe, Keys, PlanarRegions, PointCloud, RobotState,
    StairState, decode_goal,
};

use crate::controller::{Outgoing, RobotController};

/// Why the node stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum RobotNodeError {
    /// Zenoh failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
}

/// What the node did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RobotNodeReport {
    /// Ticks answered.
    pub ticks: u64,
    /// Samples that did not decode.
    pub decode_errors: u64,
    /// Ticks without an IMU sample of the same stamp (the newest older one was used).
    pub imu_mismatches: u64,
    /// Goals received.
    pub goals: u64,
    /// Messages the network refused to send.
    pub publish_errors: u64,
}

struct Publishers {
    command: TypedPublisher<JointCommand>,
    height_map: TypedPublisher<HeightMap>,
    planes: TypedPublisher<PlanarRegions>,
    stairs: TypedPublisher<StairState>,
    keyframe: TypedPublisher<Keyframe>,
    grf: TypedPublisher<GroundReactionForces>,
    state: TypedPublisher<RobotState>,
    ack: TypedPublisher<GoalAck>,
    health: TypedPublisher<Health>,
}

impl Publishers {
    fn new(session: &zenoh::Session, keys: &Keys) -> Result<Self, TransportError> {
        Ok(Publishers {
            command: TypedPublisher::new(session, keys.joint_command())?,
            height_map: TypedPublisher::new(session, keys.height_map())?,
            planes: TypedPublisher::new(session, keys.planes())?,
            stairs: TypedPublisher::new(session, keys.stairs())?,
            keyframe: TypedPublisher::new(session, keys.keyframe())?,
            grf: TypedPublisher::new(session, keys.grf())?,
            state: TypedPublisher::new(session, keys.state())?,
            ack: TypedPublisher::new(session, keys.goal_ack())?,
            health: TypedPublisher::new(session, keys.health("robot"))?,
        })
    }

    fn publish(&self, message: &Outgoing) -> Result<(), TransportError> {
        match message {
            Outgoing::HeightMap(m) => self.height_map.put(m),
            Outgoing::Planes(m) => self.planes.put(m),
            Outgoing::Stairs(m) => self.stairs.put(m),
            Outgoing::Keyframe(m) => self.keyframe.put(m),
            Outgoing::Forces(m) => self.grf.put(m),
            Outgoing::State(m) => self.state.put(m),
            Outgoing::GoalAck(m) => self.ack.put(m),
            Outgoing::Health(m) => self.health.put(m),
        }
    }
}

/// Newest decodable message in `subscriber`, counting the ones that fail to decode.
fn newest<M: foothold_protocol::Message>(
    subscriber: &TypedSubscriber<M>,
    decode_errors: &mut u64,
) -> Result<Option<M>, TransportError> {
    let mut newest = None;
    while let Some(sample) = subscriber.try_recv()? {
        match sample {
            Ok(message) => newest = Some(message),
            Err(_) => *decode_errors += 1,
        }
    }
    Ok(newest)
}

/// Runs `controller` on `session` until `stop` is set or `until` passes.
pub fn run(
    session: &zenoh::Session,
    keys: &Keys,
    controller: &mut RobotController,
    stop: &AtomicBool,
    until: Option<Instant>,
) -> Result<RobotNodeReport, RobotNodeError> {
    let joints = TypedSubscriber::<JointState>::fifo(session, keys.joints())?;
    let imu = TypedSubscriber::<ImuSample>::latest(session, keys.imu(), 8)?;
    let cloud = TypedSubscriber::<PointCloud>::latest(session, keys.cloud(), 1)?;
    let truth = TypedSubscriber::<GroundTruth>::latest(session, keys.truth(), 1)?;
    let goals = TypedSubscriber::fifo_with_decoder(session, keys.goal(), decode_goal)?;
    let publishers = Publishers::new(session, keys)?;
    let mut report = RobotNodeReport::default();
    let mut last_imu: Option<ImuSample> = None;
    let mut last_truth = GroundTruth::default();
    while !stop.load(Ordering::Relaxed) && until.is_none_or(|t| Instant::now() < t) {
        while let Some(goal) = goals.try_recv()? {
            report.goals += 1;
            controller.handle_goal(goal);
        }
        let joint_state = match joints.recv_timeout(Duration::from_millis(50))? {
            Some(Ok(state)) => state,
            Some(Err(_)) => {
                report.decode_errors += 1;
                continue;
            }
            None => {
                // No simulator ticking: still answer goals and publish what is pending.
                for message in controller.drain_outbox() {
                    if publishers.publish(&message).is_err() {
                        report.publish_errors += 1;
                    }
                }
                continue;
            }
        };
        if let Some(sample) = newest(&imu, &mut report.decode_errors)? {
            last_imu = Some(sample);
        }
        if let Some(sample) = newest(&truth, &mut report.decode_errors)? {
            last_truth = sample;
        }
        let Some(imu_sample) = &last_imu else {
            continue; // no IMU yet: nothing to estimate from
        };
        if imu_sample.header.stamp != joint_state.header.stamp {
            report.imu_mismatches += 1;
        }
        let fresh_cloud = newest(&cloud, &mut report.decode_errors)?;
        let command = controller.control(&ControlInput {
            imu: imu_sample,
            joints: &joint_state,
            cloud: fresh_cloud.as_ref(),
            truth: &last_truth,
        });
        report.ticks += 1;
        if publishers.command.put(&command).is_err() {
            report.publish_errors += 1;
        }
        for message in controller.drain_outbox() {
            if publishers.publish(&message).is_err() {
                report.publish_errors += 1;
            }
        }
    }
    Ok(report)
}
