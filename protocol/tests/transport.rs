//! Two Zenoh sessions in one process exchange every message type over loopback, with the
//! default peer configuration (no router, no multicast).

use std::net::TcpListener;
use std::time::{Duration, Instant};

use foothold_protocol::transport::{
    NodeRole, TypedPublisher, TypedSubscriber, ZenohOptions, open_session, wait_for_peers,
};
use foothold_protocol::*;

const TIMEOUT: Duration = Duration::from_secs(10);

/// Three consecutive free loopback ports, offset by the process id, below Linux's ephemeral
/// range (32 768 and up), where a peer retrying a connection can end up connected to itself.
fn free_port_base() -> u16 {
    let mut base = 20_000 + (std::process::id() % 3_000) as u16 * 3;
    while !(0..3).all(|i| TcpListener::bind(("127.0.0.1", base + i)).is_ok()) {
        base += 3;
    }
    base
}

fn exchange<M: Message + PartialEq + std::fmt::Debug>(
    publisher_session: &zenoh::Session,
    subscriber_session: &zenoh::Session,
    key: String,
    message: M,
) {
    let subscriber = TypedSubscriber::<M>::fifo(subscriber_session, key.clone()).expect("sub");
    let publisher = TypedPublisher::<M>::new(publisher_session, key.clone()).expect("pub");
    assert!(
        publisher.wait_for_subscriber(TIMEOUT),
        "no subscriber matched on {key}"
    );
    let deadline = Instant::now() + TIMEOUT;
    // Re-publish until it arrives: the first put can race the subscriber's declaration.
    loop {
        publisher.put(&message).expect("put");
        match subscriber
            .recv_timeout(Duration::from_millis(200))
            .expect("open")
        {
            Some(received) => {
                assert_eq!(received.expect("decodes"), message, "on {key}");
                return;
            }
            None => assert!(Instant::now() < deadline, "nothing arrived on {key}"),
        }
    }
}

#[test]
fn every_message_type_crosses_loopback_between_two_sessions() {
    let options = ZenohOptions {
        port_base: free_port_base(),
        ..ZenohOptions::default()
    };
    let robot = open_session(NodeRole::Robot, &options).expect("robot session");
    let sim = open_session(NodeRole::Sim, &options).expect("sim session");
    assert!(wait_for_peers(&sim, 1, TIMEOUT) >= 1, "peers never met");
    let keys = Keys::new("loopback").expect("name");
    let header = Header::new(Stamp::sim_from_secs(1.25), frames::WORLD, 7);

    exchange(
        &sim,
        &robot,
        keys.cloud(),
        PointCloud {
            header: header.clone(),
            body_from_sensor: Pose::IDENTITY,
            points_m: vec![[1.0, 2.0, 3.0]; 1000],
        },
    );
    exchange(
        &sim,
        &robot,
        keys.imu(),
        ImuSample {
            header: header.clone(),
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
            angular_velocity_radps: [0.1, 0.2, 0.3],
            linear_acceleration_mps2: [0.0, 0.0, 9.81],
        },
    );
    exchange(
        &sim,
        &robot,
        keys.joints(),
        JointState {
            header: header.clone(),
            names: vec!["LF_haa".into()],
            position_rad: vec![0.1],
            velocity_radps: vec![0.0],
            effort_nm: vec![1.0],
        },
    );
    exchange(
        &sim,
        &robot,
        keys.truth(),
        GroundTruth {
            header: header.clone(),
            max_slip_m: 0.01,
            ..GroundTruth::default()
        },
    );
    exchange(
        &robot,
        &sim,
        keys.joint_command(),
        JointCommand {
            header: header.clone(),
            names: vec!["LF_kfe".into()],
            targets: vec![JointTarget {
                position_rad: -1.2,
                velocity_radps: 0.0,
                kp: 200.0,
                kd: 4.0,
                torque_ff_nm: 3.5,
            }],
        },
    );
    exchange(
        &robot,
        &sim,
        keys.state(),
        RobotState {
            header: header.clone(),
            contacts: [true, false, true, true],
            ..RobotState::default()
        },
    );
    let cells = 33 * 33;
    exchange(
        &robot,
        &sim,
        keys.height_map(),
        HeightMap {
            header: header.clone(),
            world_from_grid: Pose2::default(),
            resolution_m: 0.03,
            rows: 33,
            cols: 33,
            heights_m: vec![0.15; cells],
            valid: vec![true; cells],
            normals: vec![[0.0, 0.0, 1.0]; cells],
            plane_ids: vec![1; cells],
            safe: vec![true; cells],
            edge: vec![false; cells],
            distance_to_edge_m: vec![0.3; cells],
        },
    );
    exchange(
        &robot,
        &sim,
        keys.planes(),
        PlanarRegions {
            header: header.clone(),
            world_from_grid: Pose2::default(),
            regions: vec![PlanarRegion::default()],
        },
    );
    exchange(
        &robot,
        &sim,
        keys.stairs(),
        StairState {
            header: header.clone(),
            phase: StairPhase::OnStairs,
            tread_m: Some(0.2),
            riser_m: Some(0.15),
            angle_rad: Some(0.6435),
            front_candidates: 10,
            rear_candidates: 12,
        },
    );
    exchange(
        &robot,
        &sim,
        keys.keyframe(),
        Keyframe {
            header: header.clone(),
            swing_leg: Some(Leg::RB),
            duration_s: 0.5,
            ..Keyframe::default()
        },
    );
    exchange(
        &robot,
        &sim,
        keys.grf(),
        GroundReactionForces {
            header: header.clone(),
            source: ForceSource::Fallback("solver failed".into()),
            ..GroundReactionForces::default()
        },
    );
    exchange(
        &sim,
        &robot,
        keys.goal(),
        Goal {
            header: header.clone(),
            id: 3,
            x_m: 1.0,
            y_m: 0.5,
            yaw_rad: None,
        },
    );
    exchange(
        &robot,
        &sim,
        keys.goal_ack(),
        GoalAck {
            header: header.clone(),
            goal_id: 3,
            goal_x_m: 1.0,
            goal_y_m: 0.5,
            result: Some(Err(GoalRejection::NotFinite)),
        },
    );
    exchange(
        &robot,
        &sim,
        keys.health("robot"),
        Health {
            header,
            node: "robot".into(),
            late_ticks: 2,
            ..Health::default()
        },
    );
}
