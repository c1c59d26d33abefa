//! `foothold bench latency`: cloud-to-height-map latency through Zenoh.
//!
//! A simulator session publishes real sensor data (the simulator standing on Stairs II, stepped
//! in process) and a robot node answers on its own session, both on loopback as in the demo.
//! Each frame publishes a point cloud, then that tick's IMU and joint state (the joint state
//! triggers the robot's tick); the latency is from the cloud's `put` to the arrival of the
//! height map computed from it.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use foothold_protocol::transport::{
    NodeRole, TypedPublisher, TypedSubscriber, ZenohOptions, open_session,
};
use foothold_protocol::{
    Controller, GroundTruth, HeightMap, ImuSample, JointState, Keys, PointCloud,
};
use foothold_robot::controller::{RobotConfig, RobotController};
use foothold_robot::kinematics::QuadrupedModel;
use foothold_sim::{Scenario, SimConfig, Simulation};
use serde::Serialize;

/// The report.
#[derive(Debug, Serialize)]
pub struct LatencyReport {
    /// Frames measured.
    pub frames: usize,
    /// Frames whose height map never arrived.
    pub lost: usize,
    /// Median latency, ms.
    pub median_ms: f64,
    /// 99th percentile, ms.
    pub p99_ms: f64,
    /// Largest, ms.
    pub max_ms: f64,
    /// Points per cloud.
    pub points: usize,
}

pub fn run(frames: usize, port_base: u16) -> anyhow::Result<LatencyReport> {
    let options = ZenohOptions {
        port_base,
        ..ZenohOptions::default()
    };
    let keys = Keys::new("latency")?;
    let scenario = Scenario::builtin("stairs-2")?;
    let mut sim = Simulation::new(&scenario, &SimConfig::default())?;
    let mut stand = sim.stand_controller();

    let controller = RobotController::new(QuadrupedModel::canine()?, RobotConfig::default())?;
    let stop = Arc::new(AtomicBool::new(false));
    let robot = crate::nodes::spawn_robot_node(controller, &keys, &options, &stop)?;

    let session = open_session(NodeRole::Sim, &options)?;
    let cloud_pub = TypedPublisher::<PointCloud>::new(&session, keys.cloud())?;
    let imu_pub = TypedPublisher::<ImuSample>::new(&session, keys.imu())?;
    let joints_pub = TypedPublisher::<JointState>::new(&session, keys.joints())?;
    let truth_pub = TypedPublisher::<GroundTruth>::new(&session, keys.truth())?;
    let maps = TypedSubscriber::<HeightMap>::fifo(&session, keys.height_map())?;
    if !joints_pub.wait_for_subscriber(Duration::from_secs(10)) {
        anyhow::bail!("the robot node did not subscribe");
    }
    std::thread::sleep(Duration::from_millis(200));

    let mut latencies_ms = Vec::with_capacity(frames);
    let mut lost = 0;
    let mut points = 0;
    let mut frame = 0;
    while frame < frames + 10 {
        let _ = sim.step_with(&mut stand);
        truth_pub.put(sim.ground_truth())?;
        let Some(cloud) = sim.fresh_cloud().cloned() else {
            imu_pub.put(sim.imu())?;
            joints_pub.put(sim.joints())?;
            continue;
        };
        points = cloud.points_m.len();
        let sent = Instant::now();
        cloud_pub.put(&cloud)?;
        imu_pub.put(sim.imu())?;
        joints_pub.put(sim.joints())?;
        let deadline = sent + Duration::from_millis(500);
        let mut arrived = None;
        while let Some(left) = deadline.checked_duration_since(Instant::now()) {
            match maps.recv_timeout(left)? {
                Some(Ok(map)) if map.header.stamp == cloud.header.stamp => {
                    arrived = Some(sent.elapsed());
                    break;
                }
                Some(_) => continue,
                None => break,
            }
        }
        // The first frames warm up the route and the robot's buffers.
        if frame >= 10 {
            match arrived {
                Some(latency) => latencies_ms.push(latency.as_secs_f64() * 1e3),
                None => lost += 1,
            }
        }
        frame += 1;
    }
    stop.store(true, Ordering::Relaxed);
    let _ = robot.join();
    let _ = stand.control(&sim.control_input());
    latencies_ms.sort_by(f64::total_cmp);
    let pct = |p: f64| {
        latencies_ms
            .get(((latencies_ms.len().max(1) - 1) as f64 * p).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    Ok(LatencyReport {
        frames: latencies_ms.len(),
        lost,
        median_ms: pct(0.5),
        p99_ms: pct(0.99),
        max_ms: latencies_ms.last().copied().unwrap_or(f64::NAN),
        points,
    })
}
