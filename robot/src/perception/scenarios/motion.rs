//! The map under body motion: a pitched and rolled body, a robot and terrain moved together, and
//! the stair state machine on a walk up Stairs II.

use super::*;

// ---------------------------------------------------------------------------------------------
// Pose handling

#[test]
fn body_pitch_and_roll_do_not_tilt_the_gravity_aligned_map() {
    let terrain = Terrain::flat();
    let pose = Isometry3::from_parts(
        Translation3::new(-3.0, 7.0, BODY_HEIGHT_M),
        UnitQuaternion::from_euler_angles(0.1, -0.2, 2.0),
    );
    let out = observe_from(PerceptionConfig::default(), &terrain, &pose, &dense());
    assert_eq!(out.regions.len(), 1);
    assert!(angle_deg(out.regions[0].normal, UP) < 1e-3);
    assert!(out.regions[0].centroid_m[2].abs() < 1e-5);
    assert!((out.world_from_grid.yaw_rad - 2.0).abs() < 1e-9);
}

#[test]
fn moving_robot_and_stairs_together_gives_the_same_map() {
    let here = observe(&Terrain::stairs_ii(0.03), &dense());
    // A body position on the 3 cm lattice: the grid origin is the body's position rounded to
    // whole cells.
    let terrain = Terrain::stairs_ii(5.04);
    let pose = body_pose_over(&terrain, [5.01, -3.99], BODY_HEIGHT_M, 0.0, 0.0);
    let there = observe_from(PerceptionConfig::default(), &terrain, &pose, &dense());
    assert_eq!(here.plane_id, there.plane_id);
    assert_eq!(here.safe, there.safe);
}

// ---------------------------------------------------------------------------------------------
// Stair state machine driven by the real pipeline

/// Body x, z and pitch for a robot walking along +x over `terrain`: the body sits
/// `BODY_HEIGHT_M` above the mean ground under its hips (+-0.2 m) and pitches to their slope.
fn walking_pose(terrain: &Terrain, x_m: f64) -> Isometry3<f64> {
    let front = terrain.height_at(x_m + 0.2, 0.0).unwrap_or(0.0);
    let rear = terrain.height_at(x_m - 0.2, 0.0).unwrap_or(0.0);
    // Nose up is a negative rotation about +y.
    let pitch = -(front - rear).atan2(0.4);
    Isometry3::from_parts(
        Translation3::new(x_m, 0.0, 0.5 * (front + rear) + BODY_HEIGHT_M),
        UnitQuaternion::from_euler_angles(0.0, pitch, 0.0),
    )
}

#[test]
fn walking_up_stairs_ii_goes_through_all_four_stair_states_in_order() {
    // Five Stairs II steps from x = 1.0 (top landing from 1.8 m), walked in 1 cm steps (one map
    // per cm, as at 80 Hz and 0.8 m/s... far faster than the paper's 4 cm/s, so fewer updates
    // per phase than in reality: a harder test of the debounce).
    let terrain = Terrain::Stairs {
        first_riser_x_m: 1.0,
        tread_m: 0.20,
        riser_m: 0.15,
        steps: 5,
    };
    let mut perception = TerrainPerception::new(PerceptionConfig::default()).unwrap();
    let mut points = Vec::new();
    let mut visited = vec![StairState::OnGround];
    let mut stairs_seen = false;
    let mut trace = String::new();
    for k in 0..=300u32 {
        let x = 0.0 + 0.01 * f64::from(k);
        let pose = walking_pose(&terrain, x);
        let cloud = CloudConfig {
            seed: k.into(),
            ..CloudConfig::default()
        };
        generate_cloud(
            &terrain,
            &cloud,
            &pose,
            &example_body_from_sensor(),
            &mut points,
        );
        let out = perception
            .update(&points, &example_body_from_sensor(), &pose)
            .unwrap();
        if let Some(e) = out.stairs {
            stairs_seen = true;
            assert!(
                (e.riser_m - 0.15).abs() <= 0.01,
                "x {x}: riser {}",
                e.riser_m
            );
            assert!(
                (e.tread_m - 0.20).abs() <= 0.03 + 1e-9,
                "x {x}: tread {}",
                e.tread_m
            );
        }
        if visited.last() != Some(&out.stair_state) {
            visited.push(out.stair_state);
        }
        let input = StairMachineInput {
            candidates: out.candidates,
            disc_cells: out.candidate_disc_cells,
            body_pitch_rad: 0.0,
        };
        trace.push_str(&format!(
            "x {x:.2} c {:?} d {:+.2} pitch {:.1} {:?}\n",
            out.candidates,
            input.difference(),
            pose.rotation.euler_angles().1.to_degrees(),
            out.stair_state
        ));
    }
    if std::env::var_os("FOOTHOLD_TRACE").is_some() {
        println!("{trace}");
    }
    assert!(stairs_seen);
    assert_eq!(
        visited,
        [
            StairState::OnGround,
            StairState::StartStairs,
            StairState::OnStairs,
            StairState::EndStairs,
            StairState::OnGround,
        ]
    );
}
