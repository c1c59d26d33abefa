//! End-to-end tests of the pipeline on the synthetic terrains, with answers derived from their
//! geometry.
//!
//! Default map: 33 x 33 cells of 3 cm, body at the origin with yaw 0, so row `r` spans grid (and
//! world) x in `[(r - 16.5) * 0.03, (r - 15.5) * 0.03)` and cell centres sit on multiples of 3 cm.
//! Terrain edges are placed at least 1.5 cm inside a cell where possible, so which cell holds
//! the upper side of an edge is decided by the geometry, not by where the samples happened to
//! fall. The noise-free runs use a dense cloud (60 000 points, ~55 per cell) so that every part of
//! a cell that is 0.5 cm wide holds points (P(empty) ~ e^-9 per cell): the answer is then a pure
//! function of the geometry and can be checked cell by cell.
//!
//! What the geometry predicts (derived in the module docs of `segmentation` and `erosion`): a
//! riser lying in row `k` makes row `k` the upper tread's first row; rows `k - 1` and `k` see
//! both levels in their 3x3 and get tilted normals, so the lower plane ends at `k - 2` and the
//! upper starts at `k + 1`; erosion then removes one more row on each side and the map's border
//! ring. A void (no points) does not tilt normals, so a plane bordering a void reaches the void.

#![allow(clippy::unwrap_used)]

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use super::synthetic::{
    CloudConfig, Terrain, body_pose_over, example_body_from_sensor, generate_cloud,
};
use super::*;

const RES_M: f64 = 0.03;
/// Rows (= columns) of the default map.
const N: usize = 33;
/// Body height above the ground under it.
const BODY_HEIGHT_M: f64 = 0.35;

fn dense() -> CloudConfig {
    CloudConfig {
        points: 60_000,
        ..CloudConfig::default()
    }
}

/// The noise: 1 cm Gaussian z noise and 2 % outliers, at the paper's 20 000 points.
fn noisy(seed: u64) -> CloudConfig {
    noisy_with(seed, PAPER_POINTS)
}

/// Points of the paper's cloud over the 1 m map.
const PAPER_POINTS: usize = 20_000;

/// The noise at `points` points over the map.
fn noisy_with(seed: u64, points: usize) -> CloudConfig {
    CloudConfig {
        noise_std_m: 0.01,
        outlier_fraction: 0.02,
        seed,
        points,
        ..CloudConfig::default()
    }
}

/// One update of a fresh pipeline with `config` on `terrain` seen from `world_from_body` through
/// [`example_body_from_sensor`].
fn observe_from(
    config: PerceptionConfig,
    terrain: &Terrain,
    world_from_body: &Isometry3<f64>,
    cloud: &CloudConfig,
) -> TerrainOutput {
    let mut perception = TerrainPerception::new(config).unwrap();
    let mut points = Vec::new();
    generate_cloud(
        terrain,
        cloud,
        world_from_body,
        &example_body_from_sensor(),
        &mut points,
    );
    perception
        .update(&points, &example_body_from_sensor(), world_from_body)
        .unwrap()
        .clone()
}

fn observe_with(config: PerceptionConfig, terrain: &Terrain, cloud: &CloudConfig) -> TerrainOutput {
    let pose = body_pose_over(terrain, [0.0, 0.0], BODY_HEIGHT_M, 0.0, 0.0);
    observe_from(config, terrain, &pose, cloud)
}

fn observe(terrain: &Terrain, cloud: &CloudConfig) -> TerrainOutput {
    observe_with(PerceptionConfig::default(), terrain, cloud)
}

/// Row of the default map holding grid x.
fn row_at(x_m: f64) -> usize {
    GridGeometry::from_lengths(1.0, 1.0, RES_M)
        .cell_at(x_m, 0.0)
        .unwrap()
        .0
}

fn angle_deg(n: [f32; 3], reference: [f64; 3]) -> f64 {
    let dot: f64 = (0..3).map(|k| f64::from(n[k]) * reference[k]).sum();
    let norm: f64 = n.iter().map(|v| f64::from(*v).powi(2)).sum::<f64>().sqrt();
    (dot / norm.max(1e-12)).clamp(-1.0, 1.0).acos().to_degrees()
}

/// Plane rows of a level-stepped terrain whose risers lie in `riser_rows` (ascending): each
/// level's rows, less one row on each side that has a riser. A level of fewer than 3 rows is no
/// plane: the erosion would leave it no safe cell (`min_region_safe_cells`).
fn stepped_plane_rows(riser_rows: &[usize]) -> Vec<(usize, usize)> {
    let mut bounds = vec![0];
    bounds.extend_from_slice(riser_rows);
    bounds.push(N);
    bounds
        .windows(2)
        .enumerate()
        .map(|(k, w)| {
            let lo = if k == 0 { w[0] } else { w[0] + 1 };
            let hi = if w[1] == N { N - 1 } else { w[1] - 2 };
            (lo, hi)
        })
        .filter(|(lo, hi)| lo + 2 <= *hi)
        .collect()
}

/// Checks plane, safe and edge masks cell by cell against full-width row bands of planes.
fn assert_row_band_masks(out: &TerrainOutput, bands: &[(usize, usize)]) {
    assert_eq!(out.regions.len(), bands.len(), "plane count");
    for row in 0..N {
        let band = bands.iter().find(|(lo, hi)| (*lo..=*hi).contains(&row));
        for col in 0..N {
            let i = out.geometry.index(row, col);
            assert_eq!(
                out.plane_id[i] != NO_PLANE,
                band.is_some(),
                "plane at ({row}, {col})"
            );
            let safe =
                band.is_some_and(|(lo, hi)| row > *lo && row < *hi) && col > 0 && col + 1 < N;
            assert_eq!(out.safe[i], safe, "safe at ({row}, {col})");
            assert_eq!(
                out.edge[i],
                band.is_some() && !safe,
                "edge at ({row}, {col})"
            );
        }
    }
}

/// Under noise a plane may lose cells to outlier clusters, and a thin strip at the map border
/// may split off a fragment, so "the plane count is right" is checked as: every true plane (a
/// row band of the noise-free answer) is recovered by its own region covering at least 70 % of
/// its noise-free safe cells (its plane cells if it has none), and regions that recover no true
/// plane hold under 10 % of all plane cells. Returns the recovering region of each band.
fn assert_planes_recovered(out: &TerrainOutput, bands: &[(usize, usize)], seed: u64) -> Vec<u32> {
    let mut dominant = Vec::new();
    for &(lo, hi) in bands {
        let mut cells: Vec<usize> = Vec::new();
        for row in lo + 1..hi {
            cells.extend((1..N - 1).map(|col| out.geometry.index(row, col)));
        }
        if cells.is_empty() {
            cells = (lo..=hi)
                .flat_map(|row| (0..N).map(move |col| row * N + col))
                .collect();
        }
        let mut votes = vec![0usize; out.regions.len() + 1];
        for &i in &cells {
            votes[out.plane_id[i] as usize] += 1;
        }
        votes[NO_PLANE as usize] = 0;
        let (id, &count) = votes.iter().enumerate().max_by_key(|(_, c)| **c).unwrap();
        assert!(
            count * 10 >= cells.len() * 7,
            "seed {seed}: band {lo}..={hi} best covered {count} of {}",
            cells.len()
        );
        assert!(
            !dominant.contains(&(id as u32)),
            "seed {seed}: two bands share region {id}"
        );
        dominant.push(id as u32);
    }
    let total: u32 = out.regions.iter().map(|r| r.cell_count).sum();
    let fragments: u32 = out
        .regions
        .iter()
        .filter(|r| !dominant.contains(&r.id))
        .map(|r| r.cell_count)
        .sum();
    assert!(
        fragments * 10 < total,
        "seed {seed}: fragments hold {fragments} of {total}"
    );
    dominant
}

/// Region containing the cell at grid `(x, 0)`.
fn region_at(out: &TerrainOutput, x_m: f64) -> &PlanarRegion {
    let id = out.plane_id[out.geometry.index(row_at(x_m), N / 2)];
    assert_ne!(id, NO_PLANE, "no plane at x = {x_m}");
    &out.regions[id as usize - 1]
}

const UP: [f64; 3] = [0.0, 0.0, 1.0];

// ---------------------------------------------------------------------------------------------
// Flat ground

#[test]
fn flat_ground_is_one_plane_whose_only_edge_is_the_map_border() {
    let out = observe(&Terrain::flat(), &dense());
    assert_row_band_masks(&out, &[(0, N - 1)]);
    assert_eq!(out.regions[0].cell_count as usize, N * N);
    // Exactly coplanar heights: normals are vertical to rounding.
    for i in 0..N * N {
        assert!(angle_deg(out.normals[i], UP) < 1e-3);
    }
    assert!(out.stairs.is_none());
    // The centre is 16 cells from the unsafe border ring.
    let centre = out.distance_to_edge_m[out.geometry.index(16, 16)];
    assert!((centre - 16.0 * 0.03).abs() < 1e-5, "{centre}");
}

#[test]
fn flat_ground_with_noise_and_outliers_is_still_one_level_plane() {
    for seed in [1, 2, 3] {
        let out = observe(&Terrain::flat(), &noisy(seed));
        let ids = assert_planes_recovered(&out, &[(0, N - 1)], seed);
        // A plane fit over ~1000 heights with ~0.4 cm scatter: far inside 1 degree.
        assert!(angle_deg(out.regions[ids[0] as usize - 1].normal, UP) < 1.0);
    }
}

// ---------------------------------------------------------------------------------------------
// 15 degree ramp

#[test]
fn ramp_15_deg_is_two_planes_split_at_the_kink_with_exact_normals() {
    // The slope starts at x = 0.075, the boundary of rows 18 and 19. A cell's height is the mean
    // of its top layer, on a slope the height at its points' centroid (the cell centre to
    // sampling noise, ~0.03 mm here): rows <= 18 at 0, row 19 at 0.004 (its centre is 1.5 cm up
    // the slope), then +0.008 per row. Row 18's 3x3 tilts 3.8 degrees (joins the ground), row
    // 19's 11.3 degrees (more than 10 from the ground, 3.7 from the ramp), rows >= 20 15. (With
    // the kink at a cell centre instead, the kink row's mean height is 0.001 and its 7.6 degree
    // tilt is within 10 of both planes: a tie, not a test of the split.)
    let out = observe(&Terrain::ramp_15_deg(0.075), &dense());
    assert_row_band_masks(&out, &[(0, 18), (19, N - 1)]);
    let slope = 15.0f64.to_radians();
    let ramp_normal = [-slope.sin(), 0.0, slope.cos()];
    for i in 0..N * N {
        if out.safe[i] {
            let truth = if out.geometry.row_col(i).0 < 19 {
                UP
            } else {
                ramp_normal
            };
            assert!(angle_deg(out.normals[i], truth) < 1.0, "cell {i}");
        }
    }
    // Region means include their one kink row (3.8 of 15, 11.3 of 15 degrees off): < 0.3 degree.
    assert!(angle_deg(region_at(&out, -0.3).normal, UP) < 1.0);
    assert!(angle_deg(region_at(&out, 0.3).normal, ramp_normal) < 1.0);
    assert!(out.stairs.is_none(), "a ramp is not stairs");
}

#[test]
fn ramp_15_deg_with_noise_and_outliers_keeps_two_planes_and_their_normals() {
    let slope = 15.0f64.to_radians();
    let ramp_normal = [-slope.sin(), 0.0, slope.cos()];
    for seed in [1, 2, 3] {
        let out = observe(&Terrain::ramp_15_deg(0.06), &noisy(seed));
        let ids = assert_planes_recovered(&out, &[(0, 17), (18, N - 1)], seed);
        assert!(angle_deg(out.regions[ids[0] as usize - 1].normal, UP) < 1.0);
        assert!(angle_deg(out.regions[ids[1] as usize - 1].normal, ramp_normal) < 1.0);
    }
}

#[test]
fn ramp_seen_by_a_yawed_robot_has_its_normal_rotated_into_the_grid_frame() {
    // Grid axes follow the body yaw, so a world normal (-sin 15, 0, cos 15) appears in the grid
    // frame rotated by -yaw.
    let yaw = 30.0f64.to_radians();
    let terrain = Terrain::ramp_15_deg(-2.0);
    let pose = body_pose_over(&terrain, [1.0, 0.5], BODY_HEIGHT_M, yaw, 0.0);
    let out = observe_from(PerceptionConfig::default(), &terrain, &pose, &dense());
    assert!((out.world_from_grid.yaw_rad - yaw).abs() < 1e-9);
    // The origin is the body's x, y rounded to whole cells along the grid axes.
    let offset = (out.world_from_grid.x_m - 1.0).hypot(out.world_from_grid.y_m - 0.5);
    assert!(
        offset <= 0.03 / 2f64.sqrt() + 1e-9,
        "origin {offset} m off the body"
    );
    assert_eq!(out.regions.len(), 1);
    let s = 15.0f64.to_radians().sin();
    let expected = [-s * yaw.cos(), s * yaw.sin(), 15.0f64.to_radians().cos()];
    assert!(angle_deg(out.regions[0].normal, expected) < 0.1);
}

// ---------------------------------------------------------------------------------------------
// Stairs

/// Riser rows, plane bands and the tread the pipeline should measure, for risers at `risers_x_m`.
fn stairs_answer(risers_x_m: &[f64]) -> (Vec<usize>, Vec<(usize, usize)>) {
    let riser_rows: Vec<usize> = risers_x_m.iter().map(|&x| row_at(x)).collect();
    let bands = stepped_plane_rows(&riser_rows);
    (riser_rows, bands)
}

/// Riser within 1 cm (one cell's height error: the two planes' max-z bias cancels in the
/// difference), tread within 3 cm (one cell: both planes lose the same riser row).
fn assert_stairs(out: &TerrainOutput, riser_m: f64, tread_m: f64) {
    let e = out.stairs.expect("stairs ahead");
    assert!((e.riser_m - riser_m).abs() <= 0.01, "riser {}", e.riser_m);
    assert!(
        (e.tread_m - tread_m).abs() <= 0.03 + 1e-9,
        "tread {}",
        e.tread_m
    );
    let angle = riser_m.atan2(tread_m);
    // atan's slope at these angles is < 1/tread, so 1 cm + 3 cm errors move it < 6 degrees.
    assert!((e.angle_rad - angle).abs() < 6.0f64.to_radians());
}

#[test]
fn stairs_i_gives_three_planes_riser_tread_and_exact_edges() {
    // Risers at 0.06 (row 18) and 0.36 (row 28), each 1.5 cm inside its cell.
    let (risers, bands) = stairs_answer(&[0.06, 0.36]);
    assert_eq!(risers, [18, 28]);
    let out = observe(&Terrain::stairs_i(0.06), &dense());
    assert_row_band_masks(&out, &bands);
    assert_stairs(&out, 0.135, 0.30);
    // Tread rows 19 and 29: the measured tread is exactly 10 cells.
    let e = out.stairs.unwrap();
    assert!((e.tread_m - 0.30).abs() < 1e-9);
    for i in 0..N * N {
        if out.plane_id[i] != NO_PLANE {
            assert!(angle_deg(out.normals[i], UP) < 1.0, "cell {i}");
        }
    }
}

#[test]
fn stairs_ii_gives_three_planes_riser_tread_and_exact_edges() {
    // Risers at 0.03 (row 17), 0.23 (row 24), 0.43 (row 30). The third tread's 2 rows beyond
    // the last riser are too narrow to be a plane (see the strip test below).
    let (risers, bands) = stairs_answer(&[0.03, 0.23, 0.43]);
    assert_eq!(risers, [17, 24, 30]);
    assert_eq!(bands.len(), 3);
    let out = observe(&Terrain::stairs_ii(0.03), &dense());
    assert_row_band_masks(&out, &bands);
    // First rows 18 and 25: 7 cells = 0.21 m for a 0.20 m tread (quantisation, < 1 cell).
    assert_stairs(&out, 0.15, 0.20);
    for i in 0..N * N {
        if out.plane_id[i] != NO_PLANE {
            assert!(angle_deg(out.normals[i], UP) < 1.0, "cell {i}");
        }
    }
}

/// Under noise: every tread recovered with a level normal (within 1 degree), riser and tread;
/// and safety, the property that matters: no safe cell within the rows the geometry makes unsafe
/// at each riser.
fn assert_noisy_stairs(
    terrain: Terrain,
    risers_x_m: &[f64],
    (riser_m, tread_m): (f64, f64),
    points: usize,
) {
    let (riser_rows, bands) = stairs_answer(risers_x_m);
    for seed in [1, 2, 3] {
        let out = observe(&terrain, &noisy_with(seed, points));
        for id in assert_planes_recovered(&out, &bands, seed) {
            let tilt = angle_deg(out.regions[id as usize - 1].normal, UP);
            assert!(tilt < 1.0, "seed {seed} region {id}: {tilt} degrees");
        }
        assert_stairs(&out, riser_m, tread_m);
        for i in 0..N * N {
            let row = out.geometry.row_col(i).0;
            let near_riser = riser_rows.iter().any(|&k| row + 2 >= k && row <= k + 1);
            assert!(
                !(near_riser && out.safe[i]),
                "seed {seed}: safe cell {i} at a riser"
            );
        }
    }
}

#[test]
fn stairs_i_with_noise_and_outliers_keeps_planes_riser_and_tread() {
    assert_noisy_stairs(
        Terrain::stairs_i(0.06),
        &[0.06, 0.36],
        (0.135, 0.30),
        PAPER_POINTS,
    );
}

/// The tilt of a plane that the map shows only `extent_m` deep along x, from the heights of
/// `points` samples spread evenly over it with Gaussian noise `noise_m`: the least-squares
/// slope's standard deviation, `noise / sqrt(points * extent^2 / 12)`, in degrees. No estimator
/// does better on Gaussian noise (it is the Cramer-Rao bound of the slope).
fn tilt_sigma_deg(noise_m: f64, points: f64, extent_m: f64) -> f64 {
    (noise_m / (points * extent_m * extent_m / 12.0).sqrt()).to_degrees()
}

#[test]
fn stairs_ii_with_noise_and_outliers_keeps_planes_riser_and_tread() {
    assert_noisy_stairs(
        Terrain::stairs_ii(0.03),
        &[0.03, 0.23, 0.43],
        (0.15, 0.20),
        PAPER_POINTS,
    );
}

#[test]
fn a_tread_strip_too_narrow_to_fit_is_no_plane_even_under_noise() {
    // Stairs II's third tread shows only 6.5 cm (rows 31-32) between its riser (x = 0.43) and
    // the map's far edge (0.495): ~1300 of the 20 000 points, whose tilt along x no estimator
    // can know better than ~0.85 degrees (1 sigma). The erosion leaves it no safe cell, so it is
    // no plane: nothing may stand on it or read its normal. It becomes one when the robot is
    // close enough to see 3 rows of it.
    let sigma = tilt_sigma_deg(0.01, 20_000.0 * 0.065 * 0.99, 0.065);
    assert!(sigma > 0.8, "{sigma}");
    let strip = |out: &TerrainOutput| {
        (31..N)
            .flat_map(|row| (0..N).map(move |col| row * N + col))
            .filter(|&i| out.plane_id[i] != NO_PLANE)
            .count()
    };
    assert_eq!(strip(&observe(&Terrain::stairs_ii(0.03), &dense())), 0);
    for seed in [1, 2, 3] {
        let out = observe(&Terrain::stairs_ii(0.03), &noisy_with(seed, PAPER_POINTS));
        assert_eq!(strip(&out), 0, "seed {seed}");
    }
    // With the rule off, the strip is a plane of its own (noise-free).
    let config = PerceptionConfig {
        min_region_safe_cells: 0,
        ..PerceptionConfig::default()
    };
    let out = observe_with(config, &Terrain::stairs_ii(0.03), &dense());
    assert_eq!(out.regions.len(), 4);
    assert_eq!(strip(&out), 2 * N);
}

#[test]
fn stairs_ii_on_the_large_map_measures_the_tread_in_whole_cells() {
    // 4 m x 4 m at 2 cm: the 0.20 m tread is 10 cells, so the quantisation error vanishes when
    // both risers sit 1 cm inside their cells (risers at 0.01 + 0.2 k, cells [0.02 j, 0.02 j+0.02)).
    let config = PerceptionConfig {
        length_x_m: 4.0,
        length_y_m: 4.0,
        resolution_m: 0.02,
        ..PerceptionConfig::default()
    };
    let cloud = CloudConfig {
        points: 400_000,
        half_extent_m: [2.0, 2.0],
        ..CloudConfig::default()
    };
    let out = observe_with(config, &Terrain::stairs_ii(0.01), &cloud);
    assert_eq!(out.geometry.cells(), 40_000);
    let e = out.stairs.expect("stairs ahead");
    assert!((e.riser_m - 0.15).abs() < 1e-3, "riser {}", e.riser_m);
    assert!((e.tread_m - 0.20).abs() < 1e-6, "tread {}", e.tread_m);
}

// ---------------------------------------------------------------------------------------------
// Stepping stones

/// Rows (and columns) of the three stones on the map: centres at -0.3, 0 and 0.3, edges at
/// centre +- 0.09, each 1.5 cm inside a cell, so each stone covers 7 cells.
const STONE_SPANS: [(usize, usize); 3] = [(3, 9), (13, 19), (23, 29)];

fn stone_of(rc: usize) -> Option<(usize, usize)> {
    STONE_SPANS
        .iter()
        .copied()
        .find(|(lo, hi)| (*lo..=*hi).contains(&rc))
}

#[test]
fn stepping_stones_are_nine_planes_with_exact_rims() {
    let out = observe(&Terrain::stepping_stones(), &dense());
    assert_eq!(out.regions.len(), 9);
    for r in &out.regions {
        assert_eq!(r.cell_count, 49);
        assert!(angle_deg(r.normal, UP) < 1e-3);
        assert_eq!(out.region_boundary(r).len(), 49 - 25);
    }
    for i in 0..N * N {
        let (row, col) = out.geometry.row_col(i);
        let stone = stone_of(row).zip(stone_of(col));
        assert_eq!(out.valid[i], stone.is_some(), "valid at ({row}, {col})");
        assert_eq!(out.plane_id[i] != NO_PLANE, stone.is_some());
        let safe =
            stone.is_some_and(|((r0, r1), (c0, c1))| row > r0 && row < r1 && col > c0 && col < c1);
        assert_eq!(out.safe[i], safe, "safe at ({row}, {col})");
    }
    // The middle of a stone is 3 cells from its rim.
    let d = out.distance_to_edge_m[out.geometry.index(16, 16)];
    assert!((d - 0.09).abs() < 1e-5, "{d}");
}

/// Under noise: nine stones, each recovered by a region of at least `min_cells` cells and tilted
/// less than `max_tilt_deg`, and no safe cell off a stone's interior.
fn assert_noisy_stones(min_cells: u32, max_tilt_deg: f64, points: usize) {
    for seed in [1, 2, 3] {
        let out = observe(&Terrain::stepping_stones(), &noisy_with(seed, points));
        assert_eq!(out.regions.len(), 9, "seed {seed}");
        for r in &out.regions {
            let tilt = angle_deg(r.normal, UP);
            assert!(
                tilt < max_tilt_deg && r.cell_count >= min_cells,
                "seed {seed} region {} of {} cells: {tilt}",
                r.id,
                r.cell_count
            );
        }
        for i in 0..N * N {
            let (row, col) = out.geometry.row_col(i);
            let interior = stone_of(row)
                .zip(stone_of(col))
                .is_some_and(|((r0, r1), (c0, c1))| row > r0 && row < r1 && col > c0 && col < c1);
            assert!(
                !out.safe[i] || interior,
                "seed {seed}: safe cell off a stone interior"
            );
        }
    }
}

#[test]
fn stepping_stones_with_noise_and_outliers_stay_nine_safe_islands() {
    // Coverage: a stone is 49 cells; 35 (71 %) keeps its 5 x 5 interior and most of its rim.
    // The tilt bound here is 3 sigma of the best possible fit (see `tilt_sigma_deg`): a stone
    // returns ~650 of the 20 000 points over its 0.18 m, which fixes each tilt component to
    // ~0.43 degrees (1 sigma), so "within 1 degree" (2.3 sigma of the tilt's magnitude) fails
    // on ~4 % of stones whatever the estimator; at three times the points it holds (below).
    let sigma = tilt_sigma_deg(0.01, 20_000.0 * 0.18 * 0.18, 0.18);
    assert!((0.40..0.46).contains(&sigma), "{sigma}");
    assert_noisy_stones(35, 3.0 * sigma, PAPER_POINTS);
}

#[test]
fn stepping_stones_with_noise_and_outliers_fit_every_stone_within_one_degree_at_60k_points() {
    // At three times the paper's points a stone's tilt sigma is ~0.25 degrees per axis: the
    // 1 degree bound is 4 sigma and holds on every stone of every seed.
    let sigma = tilt_sigma_deg(0.01, 60_000.0 * 0.18 * 0.18, 0.18);
    assert!(sigma < 0.26, "{sigma}");
    assert_noisy_stones(35, 1.0, 3 * PAPER_POINTS);
}

// ---------------------------------------------------------------------------------------------
// 5 cm gap

/// Trench from x = 0.09 (row 19's centre) to 0.14: row 19 keeps platform points on its first
/// 1.5 cm, row 20 lies wholly inside the trench, row 21 has platform from 0.14 on.
const TRENCH_ROW: usize = 20;

fn assert_gap(out: &TerrainOutput) {
    assert_row_band_masks(out, &[(0, TRENCH_ROW - 1), (TRENCH_ROW + 1, N - 1)]);
    for col in 0..N {
        assert!(!out.valid[out.geometry.index(TRENCH_ROW, col)]);
    }
    assert!(out.stairs.is_none());
}

#[test]
fn gap_of_5_cm_without_returns_splits_the_ground_and_is_never_a_plane() {
    let out = observe(&Terrain::gap_5_cm(0.09, None), &dense());
    assert_gap(&out);
    assert_eq!(out.stats.hole_cells, 0);
}

#[test]
fn gap_of_5_cm_with_a_deep_floor_is_marked_a_hole_not_filled_by_the_median() {
    let out = observe(&Terrain::gap_5_cm(0.09, Some(0.5)), &dense());
    assert_gap(&out);
    assert_eq!(out.stats.hole_cells, N);
}

#[test]
fn gap_with_noise_and_outliers_is_never_a_plane_and_never_safe_at_the_rims() {
    for floor in [None, Some(0.5)] {
        for seed in [1, 2, 3] {
            let out = observe(&Terrain::gap_5_cm(0.09, floor), &noisy(seed));
            let sizes: Vec<u32> = out.regions.iter().map(|r| r.cell_count).collect();
            assert_eq!(
                out.regions.len(),
                2,
                "seed {seed} floor {floor:?}: {sizes:?}"
            );
            for col in 0..N {
                let i = out.geometry.index(TRENCH_ROW, col);
                assert_eq!(out.plane_id[i], NO_PLANE);
                for row in TRENCH_ROW - 1..=TRENCH_ROW + 1 {
                    assert!(!out.safe[out.geometry.index(row, col)]);
                }
            }
        }
    }
}

/// Empty, non-finite, far and oversized input, bad poses and configs.
mod bad_input;
/// The map under body motion: tilt, translation and the stair state machine on a walk.
mod motion;
