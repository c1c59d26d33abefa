//! The nodes as separate processes talking Zenoh over loopback: goals from a Python client,
//! and a viewer that dies without slowing the robot.

mod common;

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use foothold_protocol::transport::{NodeRole, TypedSubscriber, ZenohOptions, open_session};
use foothold_protocol::{GroundTruth, Keyframe, Keys};

/// The tests of this file each start several node processes; on a 2-core machine they would
/// starve each other (and the timing-sensitive one) if they ran in parallel.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// A node process, killed when dropped.
struct Node(Child);

impl Drop for Node {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn node(port_base: u16, args: &[&str]) -> Node {
    let child = Command::new(common::foothold_bin())
        .args(["--port-base", &port_base.to_string()])
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("node starts");
    Node(child)
}

fn python() -> String {
    std::env::var("FOOTHOLD_PYTHON").unwrap_or_else(|_| "python3".into())
}

fn send_goal(port_base: u16, x: &str, y: &str) -> String {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/clients/send_goal.py");
    let out = Command::new(python())
        .args([script, &port_base.to_string(), x, y])
        .output()
        .expect("python runs (the test command installs eclipse-zenoh in .venv)");
    assert!(
        out.status.success(),
        "python client failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_owned()
}

/// Keyframes received within `window`.
fn keyframes_within(sub: &TypedSubscriber<Keyframe>, window: Duration) -> usize {
    let deadline = Instant::now() + window;
    let mut n = 0;
    while let Some(left) = deadline.checked_duration_since(Instant::now()) {
        if let Ok(Some(Ok(_))) = sub.recv_timeout(left) {
            n += 1;
        }
    }
    n
}

#[test]
fn a_python_goal_is_acknowledged_and_starts_walking_and_a_nan_goal_is_refused() {
    let _serial = serial();
    let port_base = common::free_port_base();
    let _sim = node(
        port_base,
        &["sim", "--scenario", "flat", "--friction", "0.8"],
    );
    // Ground-truth state: this test is about goal handling, not estimation (the estimator has
    // trials of its own), and must not depend on how long the robot stays up.
    let _robot = node(
        port_base,
        &[
            "robot",
            "--friction",
            "0.8",
            "--state-source",
            "ground-truth",
        ],
    );
    let options = ZenohOptions {
        port_base,
        ..ZenohOptions::default()
    };
    let session = open_session(NodeRole::Client, &options).expect("session");
    let keys = Keys::new("default").expect("name");
    let keyframes = TypedSubscriber::<Keyframe>::fifo(&session, keys.keyframe()).expect("sub");
    std::thread::sleep(Duration::from_secs(2));
    // Standing without a goal: no keyframes.
    assert_eq!(keyframes_within(&keyframes, Duration::from_secs(1)), 0);

    // 3 m ahead: far enough that the robot is still walking when the NaN goal comes.
    let verdict = send_goal(port_base, "3.0", "0.0");
    assert!(
        verdict.starts_with("ACCEPTED"),
        "goal not accepted: {verdict}"
    );
    // The plan changed: the crawl starts (a keyframe every 0.5 s of sim time).
    assert!(
        keyframes_within(&keyframes, Duration::from_secs(5)) >= 2,
        "no keyframes after an accepted goal"
    );

    let verdict = send_goal(port_base, "nan", "0.0");
    assert!(
        verdict.starts_with("REJECTED Malformed"),
        "NaN goal not refused with a reason: {verdict}"
    );
    // The robot keeps walking to its current goal.
    assert!(
        keyframes_within(&keyframes, Duration::from_secs(3)) >= 1,
        "the robot stopped after a refused goal"
    );
}

/// Sim seconds that pass on `truth` during `window` of wall time.
fn sim_seconds_within(truth: &TypedSubscriber<GroundTruth>, window: Duration) -> f64 {
    let deadline = Instant::now() + window;
    let (mut first, mut last) = (None, 0.0);
    while let Some(left) = deadline.checked_duration_since(Instant::now()) {
        if let Ok(Some(Ok(t))) = truth.recv_timeout(left) {
            let s = t.header.stamp.secs();
            first.get_or_insert(s);
            last = s;
        }
    }
    first.map_or(0.0, |f| last - f)
}

#[test]
fn a_viewer_that_dies_does_not_slow_or_stop_the_robot_loop() {
    let _serial = serial();
    let port_base = common::free_port_base();
    let dir = std::env::temp_dir().join(format!("foothold-viz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let rrd = dir.join("viz.rrd");
    let _sim = node(
        port_base,
        &["sim", "--scenario", "flat", "--friction", "0.8"],
    );
    let _robot = node(port_base, &["robot", "--friction", "0.8"]);
    let rrd_arg = rrd.to_string_lossy().into_owned();
    let mut viz = node(port_base, &["viz", "--save", &rrd_arg]);
    let options = ZenohOptions {
        port_base,
        ..ZenohOptions::default()
    };
    let session = open_session(NodeRole::Client, &options).expect("session");
    let keys = Keys::new("default").expect("name");
    let truth = TypedSubscriber::<GroundTruth>::fifo(&session, keys.truth()).expect("sub");
    // Warm up: the loop's rate settles once the robot's map has filled (its first seconds run
    // faster than what follows, with or without a viewer).
    std::thread::sleep(Duration::from_secs(8));
    let window = Duration::from_secs(3);
    let with_viewer = sim_seconds_within(&truth, window);
    let _ = viz.0.kill();
    let _ = viz.0.wait();
    // The better of two windows, so a passing burst of load from elsewhere on the machine is
    // not mistaken for the robot waiting on a dead subscriber.
    let without_viewer = sim_seconds_within(&truth, window).max(sim_seconds_within(&truth, window));
    eprintln!(
        "sim seconds per 3 s: {with_viewer:.2} with the viewer, {without_viewer:.2} after it died"
    );
    assert!(
        with_viewer > 0.5,
        "the loop was not running: {with_viewer} sim s"
    );
    // Lockstep: sim time only advances when the robot answers each tick, so the rate of sim
    // time is the robot loop's rate. That rate varies 2-3x between windows on a loaded 2-core
    // machine whether or not the viewer dies (measured with the viewer kept alive: 6.7 then 3.7
    // and 18.5 then 6.9 sim s per 3 s), so the check is against stalls, not small slowdowns:
    // a loop blocked on a dead subscriber (Zenoh's default waits up to 50 ms per fragmented
    // sample) would fall far below both bounds.
    assert!(
        without_viewer > 0.3 * with_viewer && without_viewer > 1.0,
        "robot loop slowed from {with_viewer:.2} to {without_viewer:.2} sim s per 3 s when the viewer died"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_viewer_serves_the_web_viewer_on_the_chosen_port() {
    let _serial = serial();
    use std::io::{Read, Write};
    let port_base = common::free_port_base();
    let web = common::free_port_base();
    let (web_port, grpc_port) = (web.to_string(), (web + 1).to_string());
    let _viz = node(
        port_base,
        &[
            "viz",
            "--serve-web",
            "--web-port",
            &web_port,
            "--grpc-port",
            &grpc_port,
        ],
    );
    let deadline = Instant::now() + common::TIMEOUT;
    let page = loop {
        let attempt = std::net::TcpStream::connect(("127.0.0.1", web)).and_then(|mut stream| {
            stream.write_all(b"GET / HTTP/1.0\r\nHost: localhost\r\n\r\n")?;
            let mut page = String::new();
            stream.read_to_string(&mut page)?;
            Ok(page)
        });
        match attempt {
            Ok(page) if !page.is_empty() => break page,
            _ if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(200)),
            other => panic!("no web viewer on port {web}: {other:?}"),
        }
    };
    assert!(
        page.starts_with("HTTP/1.") && page.contains(" 200 "),
        "{}",
        &page[..page.len().min(200)]
    );
    assert!(page.contains("web viewer"), "not the Rerun web viewer page");
}
