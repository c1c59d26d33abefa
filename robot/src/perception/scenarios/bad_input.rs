//! Bad input: empty, non-finite, far and oversized clouds, poses with NaN, invalid settings.

use super::*;

// ---------------------------------------------------------------------------------------------
// Bad input

fn level_pose() -> Isometry3<f64> {
    Isometry3::translation(0.0, 0.0, BODY_HEIGHT_M)
}

#[test]
fn empty_cloud_gives_an_all_invalid_map_not_an_error() {
    let mut perception = TerrainPerception::new(PerceptionConfig::default()).unwrap();
    let out = perception
        .update(&[], &example_body_from_sensor(), &level_pose())
        .unwrap();
    assert_eq!(out.stats.points.received, 0);
    assert!(out.valid.iter().all(|v| !v));
    assert!(out.heights_m.iter().all(|h| h.is_nan()));
    assert!(out.regions.is_empty() && out.stairs.is_none());
    assert_eq!(out.candidates, [0; 4]);
    assert_eq!(out.stair_state, StairState::OnGround);
}

#[test]
fn all_nan_cloud_is_dropped_and_counted() {
    let points = vec![[f32::NAN, 0.0, f32::NAN]; 1000];
    let mut perception = TerrainPerception::new(PerceptionConfig::default()).unwrap();
    let out = perception
        .update(&points, &example_body_from_sensor(), &level_pose())
        .unwrap();
    assert_eq!(out.stats.points.non_finite, 1000);
    assert_eq!(out.stats.points.binned, 0);
    assert!(out.valid.iter().all(|v| !v));
}

#[test]
fn far_and_off_map_points_are_dropped_and_counted() {
    let points = [[1e30, 0.0, 0.0], [5.0, 0.0, 0.0], [0.0, 0.0, -0.4]];
    let mut perception = TerrainPerception::new(PerceptionConfig::default()).unwrap();
    let out = perception
        .update(&points, &Isometry3::identity(), &level_pose())
        .unwrap();
    let s = out.stats.points;
    assert_eq!((s.out_of_range, s.outside_map, s.binned), (1, 1, 1));
}

#[test]
fn pose_with_nan_is_a_typed_error_and_keeps_the_previous_output() {
    let terrain = Terrain::flat();
    let mut points = Vec::new();
    generate_cloud(
        &terrain,
        &dense(),
        &level_pose(),
        &example_body_from_sensor(),
        &mut points,
    );
    let mut perception = TerrainPerception::new(PerceptionConfig::default()).unwrap();
    perception
        .update(&points, &example_body_from_sensor(), &level_pose())
        .unwrap();
    let bad = Isometry3::translation(f64::NAN, 0.0, 0.0);
    assert_eq!(
        perception
            .update(&points, &example_body_from_sensor(), &bad)
            .unwrap_err(),
        PerceptionError::NonFinitePose {
            pose: "world_from_body"
        }
    );
    assert_eq!(
        perception.update(&points, &bad, &level_pose()).unwrap_err(),
        PerceptionError::NonFinitePose {
            pose: "body_from_sensor"
        }
    );
    assert_eq!(perception.output().regions.len(), 1);
}

#[test]
fn ten_million_points_are_refused_by_default_and_binned_when_allowed() {
    // Points spread over 3 m x 3 m: most fall off the 1 m map and are counted there.
    let cloud = CloudConfig {
        points: 10_000_000,
        half_extent_m: [1.5, 1.5],
        ..CloudConfig::default()
    };
    let mut points = Vec::new();
    let pose = level_pose();
    generate_cloud(
        &Terrain::flat(),
        &cloud,
        &pose,
        &example_body_from_sensor(),
        &mut points,
    );
    let mut perception = TerrainPerception::new(PerceptionConfig::default()).unwrap();
    assert_eq!(
        perception
            .update(&points, &example_body_from_sensor(), &pose)
            .unwrap_err(),
        PerceptionError::TooManyPoints {
            points: 10_000_000,
            max_points: 4_000_000
        }
    );
    let config = PerceptionConfig {
        max_points: 20_000_000,
        ..PerceptionConfig::default()
    };
    let mut perception = TerrainPerception::new(config).unwrap();
    let out = perception
        .update(&points, &example_body_from_sensor(), &pose)
        .unwrap();
    let s = out.stats.points;
    assert_eq!(s.received, 10_000_000);
    assert_eq!(
        s.binned + s.outside_map + s.out_of_range + s.non_finite,
        s.received
    );
    // The map covers 0.99^2 of 9 m^2: about 10.9 % of the points.
    assert!((s.binned as f64 / 1e7 - 0.99 * 0.99 / 9.0).abs() < 0.002);
    assert_eq!(out.regions.len(), 1);
}

#[test]
fn invalid_config_is_refused_when_built() {
    let config = PerceptionConfig {
        resolution_m: -0.03,
        ..PerceptionConfig::default()
    };
    let err = TerrainPerception::new(config).unwrap_err();
    assert_eq!(err.field, "resolution_m");
}
