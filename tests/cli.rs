//! The `foothold` command line: help, goals over Zenoh, refusal of bad goals.

mod common;

use std::process::Command;

use foothold_protocol::transport::{NodeRole, TypedSubscriber, ZenohOptions, open_session};
use foothold_protocol::{Goal, Keys};

#[test]
fn help_lists_every_subcommand() {
    let out = Command::new(common::foothold_bin())
        .arg("--help")
        .output()
        .expect("runs");
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    for sub in ["demo", "sim", "robot", "viz", "goal", "run", "bench"] {
        assert!(
            help.lines().any(|l| l.trim_start().starts_with(sub)),
            "{sub} missing from --help:\n{help}"
        );
    }
}

#[test]
fn goal_command_publishes_a_goal_a_subscriber_receives() {
    let port_base = common::free_port_base();
    let options = ZenohOptions {
        port_base,
        ..ZenohOptions::default()
    };
    // Stand in for the robot: a session with the robot's role, subscribed to its goal key.
    let session = open_session(NodeRole::Robot, &options).expect("session");
    let keys = Keys::new("default").expect("name");
    let goals = TypedSubscriber::<Goal>::fifo_with_decoder(
        &session,
        keys.goal(),
        foothold_protocol::decode_goal,
    )
    .expect("sub");
    let out = Command::new(common::foothold_bin())
        .args(["goal", "1", "0", "--yaw", "0.5", "--id", "42"])
        .args([
            "--port-base",
            &port_base.to_string(),
            "--ack-timeout-s",
            "0",
        ])
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "goal failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let goal = goals
        .recv_timeout(common::TIMEOUT)
        .expect("open")
        .expect("a goal arrived")
        .expect("decodes");
    assert_eq!(
        (goal.id, goal.x_m, goal.y_m, goal.yaw_rad),
        (42, 1.0, 0.0, Some(0.5))
    );
}

#[test]
fn non_finite_goals_are_refused_before_anything_is_sent() {
    for args in [["nan", "0"], ["0", "inf"], ["-inf", "1"]] {
        let out = Command::new(common::foothold_bin())
            .args(["goal", "--connect-timeout-s", "0.1", "--"])
            .args(args)
            .output()
            .expect("runs");
        assert!(!out.status.success(), "{args:?} accepted");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("finite"), "unclear message: {stderr}");
    }
}

#[test]
fn goal_without_a_robot_fails_with_a_clear_message() {
    let port_base = common::free_port_base();
    let out = Command::new(common::foothold_bin())
        .args(["goal", "1", "0", "--connect-timeout-s", "0.5"])
        .args(["--port-base", &port_base.to_string()])
        .output()
        .expect("runs");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("is the robot running"));
}
