//! `foothold demo --headless --save run.rrd --duration 20` writes a recording that an
//! independent reader (the `rerun` CLI of `rerun-sdk==0.36.3`, installed by the test command)
//! accepts, with the height map, planes, stair state, keyframes and forces in it.

mod common;

use std::process::Command;

fn rerun_cli() -> std::path::PathBuf {
    // The test command puts the pinned rerun CLI on PATH (.venv/bin).
    std::path::PathBuf::from("rerun")
}

#[test]
fn headless_demo_records_an_rrd_the_rerun_cli_accepts_with_every_kind_of_entity() {
    let dir = std::env::temp_dir().join(format!("foothold-demo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let rrd = dir.join("run.rrd");
    let port_base = common::free_port_base();
    let out = Command::new(common::foothold_bin())
        .args(["--port-base", &port_base.to_string()])
        .args(["demo", "--headless", "--save"])
        .arg(&rrd)
        .args(["--duration", "20"])
        .output()
        .expect("demo runs");
    assert!(
        out.status.success(),
        "demo failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let verify = Command::new(rerun_cli())
        .args(["rrd", "verify"])
        .arg(&rrd)
        .output()
        .expect("the rerun CLI is installed (run the tests with ./scripts/test.sh)");
    assert!(
        verify.status.success(),
        "rerun rrd verify refused the recording: {}{}",
        String::from_utf8_lossy(&verify.stdout),
        String::from_utf8_lossy(&verify.stderr)
    );
    let print = Command::new(rerun_cli())
        .args(["rrd", "print"])
        .arg(&rrd)
        .output()
        .expect("rerun rrd print runs");
    assert!(print.status.success());
    let listing = String::from_utf8_lossy(&print.stdout);
    for (entity, archetype) in [
        ("/world/grid/heightmap", "Points3D"),
        ("/world/grid/planes", "Points3D"),
        ("/plots/stairs/phase", "Scalars"),
        ("/world/plan/footholds", "Points3D"),
        ("/world/plan/support_polygon", "LineStrips3D"),
        ("/world/control/grf", "Arrows3D"),
        ("/maps/heightmap", "Image"),
        ("/world/body/depth_sensor/cloud", "Points3D"),
        ("/world/terrain", "Boxes3D"),
    ] {
        let found = listing
            .lines()
            .any(|line| line.contains(entity) && line.contains(archetype));
        assert!(
            found,
            "no {archetype} on {entity} in the recording:\n{}",
            &listing[..listing.len().min(4000)]
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
