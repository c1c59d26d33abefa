//! 3x3 median filter that removes outliers from the binned height map, and turns deep one-cell
//! holes into invalid cells instead of filling them.
//!
//! Rule per cell with data: `m` = median of the valid values in its 3x3 neighbourhood (itself
//! included; lower median for an even count). A cell more than `spike_height_m` above `m` is an
//! outlier and takes `m`; a cell more than `hole_depth_m` below `m` is a hole (below); any other
//! cell keeps its own value. Replacing only outliers (a "conditional" median) keeps step edges
//! unbiased: a plain median gives the cell at the foot of a riser the largest of its six
//! lower-level neighbours (about +1.5 sigma of the height noise), which tilts the plane's border
//! normals and biases the riser estimate. At the map border the window is padded by
//! replicating the border cells (OpenCV's `BORDER_REPLICATE`), so a slope running off the map
//! is not taken for an outlier in its last row. If the cell's own value lies more than
//! `hole_depth_m` below `m`, the cell is a hole (a trench floor seen through a narrow gap, or a
//! return through the surface) and becomes invalid; otherwise its height is `m`. A plain median
//! would lift a one-cell trench to the platform height and report the gap as ground. Cells without
//! data stay invalid: the filter never fills them. The medians of the final decision are taken
//! over neighbours already cleaned of spikes by a first pass (see [`median_filter_3x3`]).

use super::heightmap::{EMPTY_CELL, GridGeometry};

/// What the median stage did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MedianStats {
    /// Cells with a height after filtering.
    pub valid_cells: usize,
    /// Cells with data that were judged holes and made invalid.
    pub holes: usize,
    /// Cells judged outliers and given their neighbourhood's median.
    pub spikes: usize,
}

#[inline(always)]
fn sort2(v: &mut [f32; 9], a: usize, b: usize) {
    let lo = v[a].min(v[b]);
    let hi = v[a].max(v[b]);
    v[a] = lo;
    v[b] = hi;
}

/// Median of nine values with the 19-comparator network (Paeth; Devillard's `opt_med9`).
#[inline]
pub fn median9(mut v: [f32; 9]) -> f32 {
    for (a, b) in [
        (1, 2),
        (4, 5),
        (7, 8),
        (0, 1),
        (3, 4),
        (6, 7),
        (1, 2),
        (4, 5),
        (7, 8),
        (0, 3),
        (5, 8),
        (4, 7),
        (3, 6),
        (1, 4),
        (2, 5),
        (4, 7),
        (4, 2),
        (6, 4),
        (4, 2),
    ] {
        sort2(&mut v, a, b);
    }
    v[4]
}

/// Lower median of the first `n` (1..=9) values, by insertion sort.
fn median_small(v: &mut [f32; 9], n: usize) -> f32 {
    for i in 1..n {
        let mut j = i;
        while j > 0 && v[j - 1] > v[j] {
            v.swap(j - 1, j);
            j -= 1;
        }
    }
    v[(n - 1) / 2]
}

/// Thresholds of the median stage, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MedianParams {
    /// A cell this far above its neighbourhood median is an outlier.
    pub spike_height_m: f32,
    /// A cell this far below its neighbourhood median is a hole.
    pub hole_depth_m: f32,
}

/// What the rule makes of one cell.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Verdict {
    /// Keeps its own value.
    Keep,
    /// An outlier: takes the window's median.
    Spike(f32),
    /// A hole: becomes invalid.
    Hole,
}

/// Judges `own` against the 3x3 window of `z` around `(row, col)` (padded by replicating the
/// border cells). In the interior with all nine values present, "the median is below
/// `own - spike`" is "at least 5 of the 9 are", and "above `own + hole`" likewise, so only
/// spikes pay for the sorting network; elsewhere the lower median of the values with data is
/// taken. `Keep` when the window holds no data.
#[inline]
fn judge(
    z: &[f32],
    (rows, cols): (usize, usize),
    (row, col): (usize, usize),
    own: f32,
    params: &MedianParams,
) -> Verdict {
    let spike_below = own - params.spike_height_m;
    let hole_above = own + params.hole_depth_m;
    if row > 0 && row + 1 < rows && col > 0 && col + 1 < cols {
        let i = row * cols + col;
        let window = [
            z[i - cols - 1],
            z[i - cols],
            z[i - cols + 1],
            z[i - 1],
            z[i],
            z[i + 1],
            z[i + cols - 1],
            z[i + cols],
            z[i + cols + 1],
        ];
        if window.iter().all(|&v| v != EMPTY_CELL) {
            let below = window.iter().filter(|&&v| v < spike_below).count();
            let above = window.iter().filter(|&&v| v > hole_above).count();
            return if below >= 5 {
                Verdict::Spike(median9(window))
            } else if above >= 5 {
                Verdict::Hole
            } else {
                Verdict::Keep
            };
        }
    }
    let window_rows = [row.saturating_sub(1), row, (row + 1).min(rows - 1)];
    let window_cols = [col.saturating_sub(1), col, (col + 1).min(cols - 1)];
    let mut window = [0.0f32; 9];
    let mut n = 0;
    for r in window_rows {
        for c in window_cols {
            let v = z[r * cols + c];
            if v != EMPTY_CELL {
                window[n] = v;
                n += 1;
            }
        }
    }
    if n == 0 {
        return Verdict::Keep;
    }
    let median = median_small(&mut window, n);
    if own < median - params.hole_depth_m {
        Verdict::Hole
    } else if own > median + params.spike_height_m {
        Verdict::Spike(median)
    } else {
        Verdict::Keep
    }
}

/// Filters `highest_z` (from binning, [`EMPTY_CELL`] where empty) into `heights_m` (NaN where
/// invalid) and `valid`; `cleaned` is scratch. All slices have `geometry.cells()` entries.
///
/// Two passes: the first replaces spikes by their window's median (holes keep their value);
/// the second judges every cell against the median of the first pass's values. A single pass
/// takes its medians over raw neighbours, so two outliers near a riser (say one in the lower row
/// and one a row below it, both at the upper level) make each other look like ground: the
/// upper-level outlier is kept, and the lower-row cells next to it see a majority of upper
/// values and are made holes, which leaves the riser row with a flat-looking window.
pub fn median_filter_3x3(
    geometry: &GridGeometry,
    highest_z: &[f32],
    params: &MedianParams,
    cleaned: &mut [f32],
    heights_m: &mut [f32],
    valid: &mut [bool],
) -> MedianStats {
    let shape = (geometry.rows, geometry.cols);
    for row in 0..shape.0 {
        for col in 0..shape.1 {
            let i = row * shape.1 + col;
            let own = highest_z[i];
            cleaned[i] = if own == EMPTY_CELL {
                own
            } else {
                match judge(highest_z, shape, (row, col), own, params) {
                    Verdict::Spike(median) => median,
                    Verdict::Keep | Verdict::Hole => own,
                }
            };
        }
    }
    let mut stats = MedianStats::default();
    for row in 0..shape.0 {
        for col in 0..shape.1 {
            let i = row * shape.1 + col;
            let own = highest_z[i];
            let verdict = if own == EMPTY_CELL {
                Verdict::Hole
            } else {
                judge(cleaned, shape, (row, col), own, params)
            };
            (heights_m[i], valid[i]) = match verdict {
                Verdict::Keep => (own, true),
                Verdict::Spike(median) => {
                    stats.spikes += 1;
                    (median, true)
                }
                Verdict::Hole => {
                    stats.holes += usize::from(own != EMPTY_CELL);
                    (f32::NAN, false)
                }
            };
            stats.valid_cells += usize::from(valid[i]);
        }
    }
    stats
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn median9_network_matches_sorting(values in proptest::array::uniform9(-10.0f32..10.0)) {
            let mut sorted = values;
            sorted.sort_by(f32::total_cmp);
            prop_assert_eq!(median9(values), sorted[4]);
        }
    }

    fn filter(geometry: &GridGeometry, raw: &[f32]) -> (Vec<f32>, Vec<bool>, MedianStats) {
        let mut h = vec![0.0; geometry.cells()];
        let mut v = vec![false; geometry.cells()];
        let params = MedianParams {
            spike_height_m: 0.02,
            hole_depth_m: 0.05,
        };
        let mut cleaned = vec![0.0; geometry.cells()];
        let stats = median_filter_3x3(geometry, raw, &params, &mut cleaned, &mut h, &mut v);
        (h, v, stats)
    }

    #[test]
    fn isolated_spike_is_removed_and_empty_cells_stay_invalid() {
        let g = GridGeometry::from_lengths(0.15, 0.15, 0.03);
        let mut raw = vec![0.0; g.cells()];
        raw[g.index(2, 2)] = 0.5;
        raw[g.index(0, 4)] = EMPTY_CELL;
        let (h, v, stats) = filter(&g, &raw);
        assert_eq!(h[g.index(2, 2)], 0.0);
        assert!(!v[g.index(0, 4)] && h[g.index(0, 4)].is_nan());
        assert_eq!(stats.valid_cells, g.cells() - 1);
        assert_eq!(stats.spikes, 1);
    }

    #[test]
    fn one_cell_trench_with_a_deep_floor_becomes_invalid_not_ground() {
        let g = GridGeometry::from_lengths(0.15, 0.15, 0.03);
        let mut raw = vec![0.0; g.cells()];
        for col in 0..g.cols {
            raw[g.index(2, col)] = -0.5;
        }
        let (h, v, stats) = filter(&g, &raw);
        assert_eq!(stats.holes, g.cols);
        for col in 0..g.cols {
            assert!(!v[g.index(2, col)]);
            // The rims keep the platform height: the low row is 3 of 9 values.
            assert_eq!(h[g.index(1, col)], 0.0);
            assert_eq!(h[g.index(3, col)], 0.0);
        }
    }

    #[test]
    fn noise_below_the_spike_height_is_kept_so_step_edges_stay_unbiased() {
        // Lower level with +-5 mm noise next to a 0.15 m step: a plain median would give the
        // foot-of-riser row the largest of its lower neighbours; the conditional one keeps it.
        let g = GridGeometry::from_lengths(0.18, 0.18, 0.03);
        let raw: Vec<f32> = (0..g.cells())
            .map(|i| {
                let (row, col) = g.row_col(i);
                if row >= 3 {
                    0.15
                } else {
                    0.005 * ((row + col) % 3) as f32 - 0.005
                }
            })
            .collect();
        let (h, _, stats) = filter(&g, &raw);
        assert_eq!(h, raw);
        assert_eq!(stats.spikes, 0);
    }

    #[test]
    fn a_slope_keeps_its_height_in_the_border_rows() {
        let g = GridGeometry::from_lengths(0.15, 0.15, 0.03);
        let raw: Vec<f32> = (0..g.cells())
            .map(|i| 0.01 * g.row_col(i).0 as f32)
            .collect();
        let (h, _, _) = filter(&g, &raw);
        assert_eq!(h, raw);
    }

    #[test]
    fn step_edge_is_kept_on_both_sides() {
        let g = GridGeometry::from_lengths(0.18, 0.18, 0.03);
        let raw: Vec<f32> = (0..g.cells())
            .map(|i| if g.row_col(i).0 >= 3 { 0.15 } else { 0.0 })
            .collect();
        let (h, v, _) = filter(&g, &raw);
        assert!(v.iter().all(|v| *v));
        assert_eq!(h, raw);
    }
}
