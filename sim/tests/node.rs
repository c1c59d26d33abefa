//! The Zenoh endpoint in lockstep with a robot that answers every tick's joint reading.
#![allow(clippy::unwrap_used)]

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use foothold_protocol::transport::{
    NodeRole, TypedPublisher, TypedSubscriber, ZenohOptions, open_session,
};
use foothold_protocol::{Header, JointCommand, JointState, JointTarget, Keys, frames};
use foothold_sim::{NodeConfig, Pacing, Scenario, SimConfig, Simulation, run_node};

#[test]
fn lockstep_node_steps_on_the_robots_stamped_commands() {
    // Three free loopback ports of our own, so parallel test runs on this machine do not meet.
    let mut port_base = 20_000 + (std::process::id() % 3_000) as u16 * 3;
    while !(0..3).all(|i| std::net::TcpListener::bind(("127.0.0.1", port_base + i)).is_ok()) {
        port_base += 3;
    }
    let zenoh = ZenohOptions {
        config_file: None,
        port_base,
    };
    let robot_name = format!("simtest{port_base}");
    let config = NodeConfig {
        robot_name: robot_name.clone(),
        zenoh: zenoh.clone(),
        pacing: Pacing::Lockstep {
            command_timeout_s: 1.0,
        },
        truth_rate_hz: 50.0,
        duration_s: Some(1.0),
        start_wait_s: 30.0,
    };
    let node = std::thread::spawn(move || {
        let scenario = Scenario::builtin("flat").unwrap();
        let mut sim = Simulation::new(&scenario, &SimConfig::default()).unwrap();
        let stop = AtomicBool::new(false);
        run_node(&mut sim, &config, &stop).unwrap()
    });

    let keys = Keys::new(&robot_name).unwrap();
    let session = open_session(NodeRole::Robot, &zenoh).unwrap();
    let joints: TypedSubscriber<JointState> =
        TypedSubscriber::fifo(&session, keys.joints()).unwrap();
    let commands: TypedPublisher<JointCommand> =
        TypedPublisher::new(&session, keys.joint_command()).unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut answered = 0u64;
    while !node.is_finished() && Instant::now() < deadline {
        let Some(Ok(state)) = joints.recv_timeout(Duration::from_millis(100)).unwrap() else {
            continue;
        };
        // Hold the joints where they are, answering with the reading's stamp.
        let command = JointCommand {
            header: Header::new(state.header.stamp, frames::BODY, state.header.seq),
            names: state.names.clone(),
            targets: state
                .position_rad
                .iter()
                .map(|&q| JointTarget {
                    position_rad: q,
                    kp: 150.0,
                    kd: 4.0,
                    ..JointTarget::default()
                })
                .collect(),
        };
        commands.put(&command).unwrap();
        answered += 1;
    }
    let report = node.join().unwrap();
    // 1 s of sim time at 2 ms ticks.
    assert_eq!(report.ticks, 500, "{report:?}");
    assert!(
        report.commands_received > 100,
        "{report:?} (answered {answered})"
    );
    // Once the robot is seen, every tick waits for its answer: none should be missing.
    assert!(report.missing_commands <= 2, "{report:?}");
    assert_eq!(report.rejected_commands, 0, "{report:?}");
    assert!(!report.fell, "{report:?}");
}
