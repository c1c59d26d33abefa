//! Stair geometry from the segmented planes: riser, tread and angle of the steps ahead.
//!
//! Along the probe row (fixed grid y, default the body's centre line) the level planes are listed
//! in the order they are met going forward (+x), each with its smallest x on that row (the
//! paper's "minimum position"); to be robust to a single missing cell, that smallest x is the
//! median over the probe column and its neighbours within `probe_half_width_cells`. Three consecutive level planes each higher than the last by a
//! riser-sized step are "a step before the stairs, the first step plane, the second step plane":
//! the first plane must have a lower plane before it, so that its smallest x is a real riser and
//! not the map's back edge. Then `riser = h(second) - h(first)` (region mean heights) and
//! `tread = x_min(second) - x_min(first)`. Both planes lose the same border row to the normal test
//! at their risers, so the tread is off by less than one cell. The triple chosen is the first
//! whose second riser is at or ahead of the body (x >= 0), else the last one found.
//! Only ascending stairs (going +x) are measured; descending ones give no estimate.

use super::heightmap::GridGeometry;
use super::segmentation::{NO_PLANE, PlanarRegion};

/// Thresholds of the stair estimate, derived from the perception config.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StairParams {
    /// Grid y of the probe row, m.
    pub probe_y_m: f64,
    /// Columns on each side of the probe column whose smallest x enters the median.
    pub probe_half_width_cells: usize,
    /// Smallest rise between consecutive planes counted as a step, m.
    pub min_riser_m: f64,
    /// Largest rise counted as a step, m.
    pub max_riser_m: f64,
    /// Cosine of the largest tilt of a tread plane's normal from vertical.
    pub cos_max_tilt: f32,
}

/// Riser, tread and angle of the stairs ahead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StairEstimate {
    /// Height of the second step plane above the first, m.
    pub riser_m: f64,
    /// Difference of the planes' smallest x along the probe row, m.
    pub tread_m: f64,
    /// `atan(riser / tread)`, rad.
    pub angle_rad: f64,
    /// Plane id of the first step plane.
    pub first_plane_id: u32,
    /// Plane id of the second step plane.
    pub second_plane_id: u32,
    /// Smallest grid x of the first step plane on the probe row (cell centre), m.
    pub first_step_x_m: f64,
    /// Smallest grid x of the second step plane on the probe row (cell centre), m.
    pub second_step_x_m: f64,
}

/// Most columns in the probe band (the median buffer is on the stack).
pub const MAX_PROBE_COLUMNS: usize = 33;

/// A level plane met on the probe row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProbeCrossing {
    /// Its plane id.
    pub plane_id: u32,
    /// Grid x of its first cell on the probe row (cell centre), m.
    pub min_x_m: f64,
    /// Its region's mean height, m.
    pub height_m: f64,
}

/// Estimates the stairs ahead; `crossings` is scratch (cleared; reserve `geometry.rows`).
pub fn estimate_stairs(
    geometry: &GridGeometry,
    plane_id: &[u32],
    regions: &[PlanarRegion],
    params: &StairParams,
    crossings: &mut Vec<ProbeCrossing>,
) -> Option<StairEstimate> {
    crossings.clear();
    let (_, col) = geometry.cell_at(0.0, params.probe_y_m)?;
    for row in 0..geometry.rows {
        let id = plane_id[geometry.index(row, col)];
        if id == NO_PLANE || crossings.iter().any(|c| c.plane_id == id) {
            continue;
        }
        let Some(region) = (id as usize).checked_sub(1).and_then(|k| regions.get(k)) else {
            continue;
        };
        if region.normal[2] < params.cos_max_tilt {
            continue;
        }
        let min_row = median_min_row(geometry, plane_id, id, col, params.probe_half_width_cells);
        crossings.push(ProbeCrossing {
            plane_id: id,
            min_x_m: geometry.cell_centre_m(min_row.unwrap_or(row), col)[0],
            height_m: f64::from(region.centroid_m[2]),
        });
    }
    let is_step = |low: &ProbeCrossing, high: &ProbeCrossing| {
        let rise = high.height_m - low.height_m;
        rise >= params.min_riser_m && rise <= params.max_riser_m
    };
    let mut chosen = None;
    for w in crossings.windows(3) {
        if is_step(&w[0], &w[1]) && is_step(&w[1], &w[2]) {
            chosen = Some((w[1], w[2]));
            if w[2].min_x_m >= 0.0 {
                break;
            }
        }
    }
    let (first, second) = chosen?;
    let riser_m = second.height_m - first.height_m;
    let tread_m = second.min_x_m - first.min_x_m;
    // Consecutive crossings have increasing x, so tread >= one cell > 0: atan2 is safe anyway.
    Some(StairEstimate {
        riser_m,
        tread_m,
        angle_rad: riser_m.atan2(tread_m),
        first_plane_id: first.plane_id,
        second_plane_id: second.plane_id,
        first_step_x_m: first.min_x_m,
        second_step_x_m: second.min_x_m,
    })
}

/// Median over the columns `centre +- half_width` (clipped to the map and to
/// [`MAX_PROBE_COLUMNS`]) of the first row holding plane `id`; columns without it are skipped.
fn median_min_row(
    geometry: &GridGeometry,
    plane_id: &[u32],
    id: u32,
    centre: usize,
    half_width: usize,
) -> Option<usize> {
    let half_width = half_width.min((MAX_PROBE_COLUMNS - 1) / 2);
    let first = centre.saturating_sub(half_width);
    let last = (centre + half_width).min(geometry.cols - 1);
    let mut rows = [0usize; MAX_PROBE_COLUMNS];
    let mut n = 0;
    for col in first..=last {
        if let Some(row) = (0..geometry.rows).find(|&r| plane_id[geometry.index(r, col)] == id) {
            rows[n] = row;
            n += 1;
        }
    }
    let found = &mut rows[..n];
    found.sort_unstable();
    // Lower median: with an even count, the earlier row (a missing first cell only delays).
    found.get(n.saturating_sub(1) / 2).copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn region(id: u32, height: f32) -> PlanarRegion {
        PlanarRegion {
            id,
            normal: [0.0, 0.0, 1.0],
            centroid_m: [0.0, 0.0, height],
            cell_count: 10,
            area_m2: 0.009,
            boundary: 0..0,
        }
    }

    fn params() -> StairParams {
        StairParams {
            probe_y_m: 0.0,
            probe_half_width_cells: 2,
            min_riser_m: 0.05,
            max_riser_m: 0.3,
            cos_max_tilt: 10.0f32.to_radians().cos(),
        }
    }

    /// Plane ids by row band on a 33 x 33, 3 cm grid (every column alike).
    fn ids(g: &GridGeometry, bands: &[(usize, usize, u32)]) -> Vec<u32> {
        (0..g.cells())
            .map(|i| {
                let row = g.row_col(i).0;
                bands
                    .iter()
                    .find(|(a, b, _)| (*a..*b).contains(&row))
                    .map_or(NO_PLANE, |b| b.2)
            })
            .collect()
    }

    #[test]
    fn three_rising_planes_give_riser_and_tread() {
        let g = GridGeometry::from_lengths(1.0, 1.0, 0.03);
        let plane_id = ids(&g, &[(0, 15, 1), (18, 23, 2), (25, 29, 3)]);
        let regions = [region(1, 0.0), region(2, 0.15), region(3, 0.30)];
        let mut scratch = Vec::new();
        let e = estimate_stairs(&g, &plane_id, &regions, &params(), &mut scratch)
            .expect("three rising planes are stairs");
        assert_eq!((e.first_plane_id, e.second_plane_id), (2, 3));
        assert!((e.riser_m - 0.15).abs() < 1e-6);
        assert!((e.tread_m - 7.0 * 0.03).abs() < 1e-9);
        assert!((e.angle_rad - (0.15f64).atan2(0.21)).abs() < 1e-6);
    }

    #[test]
    fn one_missing_cell_on_the_probe_row_does_not_move_the_tread() {
        let g = GridGeometry::from_lengths(1.0, 1.0, 0.03);
        let mut plane_id = ids(&g, &[(0, 15, 1), (18, 23, 2), (25, 29, 3)]);
        plane_id[g.index(25, 16)] = NO_PLANE;
        let regions = [region(1, 0.0), region(2, 0.15), region(3, 0.30)];
        let mut scratch = Vec::new();
        let e = estimate_stairs(&g, &plane_id, &regions, &params(), &mut scratch)
            .expect("three rising planes are stairs");
        assert!((e.tread_m - 7.0 * 0.03).abs() < 1e-9);
    }

    #[test]
    fn flat_ground_or_one_step_gives_no_estimate() {
        let g = GridGeometry::from_lengths(1.0, 1.0, 0.03);
        let mut scratch = Vec::new();
        let flat = ids(&g, &[(0, 33, 1)]);
        assert!(estimate_stairs(&g, &flat, &[region(1, 0.0)], &params(), &mut scratch).is_none());
        let step = ids(&g, &[(0, 15, 1), (18, 33, 2)]);
        let regions = [region(1, 0.0), region(2, 0.15)];
        assert!(estimate_stairs(&g, &step, &regions, &params(), &mut scratch).is_none());
    }

    #[test]
    fn descending_steps_give_no_estimate() {
        let g = GridGeometry::from_lengths(1.0, 1.0, 0.03);
        let plane_id = ids(&g, &[(0, 15, 1), (18, 23, 2), (25, 29, 3)]);
        let regions = [region(1, 0.30), region(2, 0.15), region(3, 0.0)];
        let mut scratch = Vec::new();
        assert!(estimate_stairs(&g, &plane_id, &regions, &params(), &mut scratch).is_none());
    }
}
