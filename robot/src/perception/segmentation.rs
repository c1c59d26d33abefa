//! Planar regions by BFS over cells with a normal.
//!
//! Only cells with a normal tilted at most `max_plane_tilt` from vertical take part. Seeds are
//! taken in index order, first among "stable" cells (normal within half the threshold of its
//! 4-neighbours'), then among the rest. A neighbour joins the region when it has a normal, is not yet
//! visited, its normal is within the threshold angle of the region's running mean normal, and its
//! height differs from the current cell's by less than the step threshold. Comparing with the
//! mean rather than with the neighbour itself (the paper's wording) stops slow drift across a
//! rounded kink and is robust to per-cell noise: at 1 cm sensor noise a 3 cm cell's PCA normal
//! scatters by ~3 degrees, so the difference of two neighbours' normals often exceeds 10 degrees
//! while each stays well within 10 degrees of the mean. Regions with fewer than
//! the minimum cell count are not planes: their cells get id 0 (and stay visited).
//!
//! An accepted region then grows by a plane test (see `Segmenter::grow_by_plane_fit`): cells
//! whose 3x3 window is truncated (map border, voids, holes), and whose normals are therefore too
//! noisy for the angle test, join when every height in their window lies on the region's fitted
//! plane. Cells whose full window fails the angle test, or whose window reaches another level
//! (the rows at a riser), never join, so the margins at edges are those of the noise-free case.
//! The region's normal is the least-squares plane of all its cells, each weighted by the number
//! of samples its height averages.
//!
//! Boundary representation: a region's boundary is the list of its cells (flat indices, BFS order)
//! with at least one 4-neighbour outside the region or off the map, stored contiguously in one
//! shared buffer; [`PlanarRegion::boundary`] is the range into it. Not a polygon.

use std::ops::Range;

use super::config::Connectivity;
use super::heightmap::GridGeometry;
use super::normals::{Moments, pca_normal};

/// Plane id of a cell in no planar region.
pub const NO_PLANE: u32 = 0;

/// One planar region. All vectors in the grid frame (z is world z).
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarRegion {
    /// Region id, 1-based and consecutive in discovery order; never [`NO_PLANE`].
    pub id: u32,
    /// Unit normal of the least-squares (PCA) plane through all its cell centres and heights
    /// (z >= 0), each cell weighted by the samples its height averages; the mean cell normal if its cells are collinear. A fit over the whole region
    /// averages the height noise of every cell, where a mean of per-cell normals would also
    /// average the lean of border cells whose windows straddle the edge.
    pub normal: [f32; 3],
    /// Mean of its cell centres and heights, m.
    pub centroid_m: [f32; 3],
    /// Number of cells.
    pub cell_count: u32,
    /// `cell_count * resolution_m^2`, m^2.
    pub area_m2: f32,
    /// Range of this region's boundary cells in the shared boundary buffer.
    pub boundary: Range<usize>,
}

/// Thresholds of the BFS, derived from the perception config.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentationParams {
    /// Cosine of the largest angle between joined normals.
    pub cos_max_angle: f32,
    /// Cosine of the largest tilt from vertical of a plane cell's normal.
    pub cos_max_tilt: f32,
    /// Largest height difference between joined neighbours, m.
    pub max_step_m: f32,
    /// 4- or 8-neighbour joins.
    pub connectivity: Connectivity,
    /// Regions with fewer cells are not planes.
    pub min_region_cells: usize,
    /// Regions with fewer interior cells (all four edge-neighbours on the map and in the region:
    /// the cells [`super::erosion::erode_planes`] keeps) are not planes.
    pub min_interior_cells: usize,
    /// Largest vertical distance from a region's fitted plane of the heights in a truncated
    /// window for its cell to join by the plane test, m; 0 turns that test off.
    pub fit_tolerance_m: f32,
}

/// Per-cell inputs of the segmentation stage, `geometry.cells()` entries each.
pub struct CellData<'a> {
    /// Cell heights, m (NaN where invalid).
    pub heights_m: &'a [f32],
    /// Number of samples each height averages: a region's plane fit weighs its cells by them
    /// (at least 1).
    pub weights: &'a dyn Fn(usize) -> f32,
    /// Unit normals.
    pub normals: &'a [[f32; 3]],
    /// True where a normal was estimated.
    pub has_normal: &'a [bool],
}

/// Output buffers of the segmentation stage.
pub struct Segments<'a> {
    /// Plane id per cell ([`NO_PLANE`] for none).
    pub plane_id: &'a mut [u32],
    /// The regions, by id (`regions[id - 1]`); cleared first. Capacity is reserved by the caller.
    pub regions: &'a mut Vec<PlanarRegion>,
    /// Boundary cells of all regions, see [`PlanarRegion::boundary`]; cleared first.
    pub boundary_cells: &'a mut Vec<u32>,
}

const N4: [(isize, isize); 4] = [(-1, 0), (1, 0), (0, -1), (0, 1)];
const N8: [(isize, isize); 8] = [
    (-1, 0),
    (1, 0),
    (0, -1),
    (0, 1),
    (-1, -1),
    (-1, 1),
    (1, -1),
    (1, 1),
];

/// Scratch space of the BFS, sized once.
#[derive(Clone, Debug)]
pub struct Segmenter {
    queue: Vec<u32>,
    visited: Vec<bool>,
}

#[inline]
fn dot(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn neighbour(geometry: &GridGeometry, row: usize, col: usize, d: (isize, isize)) -> Option<usize> {
    let r = row.checked_add_signed(d.0)?;
    let c = col.checked_add_signed(d.1)?;
    (r < geometry.rows && c < geometry.cols).then(|| r * geometry.cols + c)
}

impl Segmenter {
    /// Scratch for a grid of `cells` cells.
    pub fn new(cells: usize) -> Self {
        Self {
            queue: Vec::with_capacity(cells),
            visited: vec![false; cells],
        }
    }

    /// Segments the map into planar regions.
    pub fn segment(
        &mut self,
        geometry: &GridGeometry,
        cells: &CellData<'_>,
        params: &SegmentationParams,
        out: Segments<'_>,
    ) {
        let &CellData {
            heights_m,
            weights,
            normals,
            has_normal,
        } = cells;
        let Segments {
            plane_id,
            regions,
            boundary_cells,
        } = out;
        plane_id.fill(NO_PLANE);
        regions.clear();
        boundary_cells.clear();
        self.visited.fill(false);
        let offsets: &[(isize, isize)] = match params.connectivity {
            Connectivity::Four => &N4,
            Connectivity::Eight => &N8,
        };
        let res = geometry.resolution_m as f32;
        // Seeds: first only "stable" cells (normal within half the threshold of every 4-neighbour
        // with a normal, at least 3 of them), then any cell left. A seed whose own normal is off
        // by noise would otherwise start a tilted region that steals level cells.
        let cos_half = (0.5 * params.cos_max_angle.clamp(-1.0, 1.0).acos()).cos();
        let stable = |cell: usize| {
            let (row, col) = geometry.row_col(cell);
            let mut agreeing = 0;
            for &d in &N4 {
                if let Some(j) = neighbour(geometry, row, col, d).filter(|&j| has_normal[j]) {
                    if dot(&normals[j], &normals[cell]) < cos_half {
                        return false;
                    }
                    agreeing += 1;
                }
            }
            agreeing >= 3
        };
        let mut next_id: u32 = 1;
        let cols = geometry.cols;
        let seeds = (0..geometry.cells()).chain(0..geometry.cells());
        for (k, seed) in seeds.enumerate() {
            let first_pass = k < geometry.cells();
            if self.visited[seed] || !has_normal[seed] || normals[seed][2] < params.cos_max_tilt {
                continue;
            }
            if first_pass && !stable(seed) {
                continue;
            }
            // The queue holds `(row << 16) | col` (both < 4096): no division per cell.
            let (seed_row, seed_col) = geometry.row_col(seed);
            self.queue.clear();
            self.queue.push(pack(seed_row, seed_col));
            self.visited[seed] = true;
            plane_id[seed] = next_id;
            let fit = RegionFit::new(geometry, heights_m, (seed_row, seed_col));
            let mut moments = Moments::default();
            fit.add(&mut moments, heights_m, weights, (seed_row, seed_col));
            let mut normal_sum = normals[seed].map(f64::from);
            let mut head = 0;
            while head < self.queue.len() {
                let (row, col) = unpack(self.queue[head]);
                head += 1;
                let cell = row * cols + col;
                let own_height = heights_m[cell];
                // "Within the angle of the running mean normal", as dot(n, sum) >= cos * |sum|:
                // one square root per cell and no division. Upward unit normals never cancel,
                // so |sum| >= 1.
                let [sx, sy, sz] = normal_sum;
                let sum_norm = (sx * sx + sy * sy + sz * sz).sqrt();
                let sum = normal_sum.map(|v| v as f32);
                let min_dot = params.cos_max_angle * sum_norm as f32;
                for &d in offsets {
                    let Some((r, c)) = step(geometry, row, col, d) else {
                        continue;
                    };
                    let j = r * cols + c;
                    if self.visited[j] || !has_normal[j] {
                        continue;
                    }
                    let n = &normals[j];
                    if n[2] < params.cos_max_tilt
                        || dot(n, &sum) < min_dot
                        || (heights_m[j] - own_height).abs() >= params.max_step_m
                    {
                        continue;
                    }
                    self.visited[j] = true;
                    plane_id[j] = next_id;
                    for (sum, v) in normal_sum.iter_mut().zip(n) {
                        *sum += f64::from(*v);
                    }
                    fit.add(&mut moments, heights_m, weights, (r, c));
                    self.queue.push(pack(r, c));
                }
            }
            if self.queue.len() < params.min_region_cells {
                unlabel(&self.queue, cols, plane_id);
                continue;
            }
            let bfs_cells = self.queue.len();
            if params.fit_tolerance_m > 0.0 {
                self.grow_by_plane_fit(
                    geometry,
                    heights_m,
                    weights,
                    has_normal,
                    params,
                    offsets,
                    (&fit, &mut moments),
                    next_id,
                    plane_id,
                );
            }
            // Centroid, plane-fit normal and boundary cells; a region with too few interior
            // (non-boundary) cells is dropped here.
            let start = boundary_cells.len();
            let mut centroid = [0.0f64; 3];
            for &packed in &self.queue {
                let (row, col) = unpack(packed);
                centroid[0] += row as f64;
                centroid[1] += col as f64;
                centroid[2] += f64::from(heights_m[row * cols + col]);
                let on_boundary = N4.iter().any(|&d| {
                    step(geometry, row, col, d)
                        .is_none_or(|(r, c)| plane_id[r * cols + c] != next_id)
                });
                if on_boundary {
                    boundary_cells.push((row * cols + col) as u32);
                }
            }
            let count = self.queue.len();
            if count - (boundary_cells.len() - start) < params.min_interior_cells {
                boundary_cells.truncate(start);
                unlabel(&self.queue, cols, plane_id);
                // Cells the plane test added were judged against this plane only: another
                // region's BFS may still take them.
                for &packed in &self.queue[bfs_cells..] {
                    let (row, col) = unpack(packed);
                    self.visited[row * cols + col] = false;
                }
                continue;
            }
            let sum_norm = (normal_sum[0] * normal_sum[0]
                + normal_sum[1] * normal_sum[1]
                + normal_sum[2] * normal_sum[2])
                .sqrt();
            let normal = match pca_normal(&moments) {
                Some(fit) => [
                    fit.normal.x as f32,
                    fit.normal.y as f32,
                    fit.normal.z as f32,
                ],
                // A region in one row or column has no plane fit: its mean cell normal.
                None if sum_norm > 1e-6 => normal_sum.map(|s| (s / sum_norm) as f32),
                None => [0.0, 0.0, 1.0],
            };
            regions.push(PlanarRegion {
                id: next_id,
                normal,
                centroid_m: {
                    let [row, col, h] = centroid.map(|v| v / count as f64);
                    let [x, y] = [
                        (row + 0.5) * geometry.resolution_m - 0.5 * geometry.length_x_m(),
                        (col + 0.5) * geometry.resolution_m - 0.5 * geometry.length_y_m(),
                    ];
                    [x as f32, y as f32, h as f32]
                },
                cell_count: count as u32,
                area_m2: count as f32 * res * res,
                boundary: start..boundary_cells.len(),
            });
            next_id += 1;
        }
    }

    /// Plane test for cells the normal test cannot judge: after the BFS, the region's plane is
    /// fitted (cells weighted by their samples) and any cell outside every plane, 4-/8-adjacent
    /// to the region (per `offsets`), with a normal but a truncated 3x3 window (fewer than 8
    /// valid neighbours: at the map border, a void or a hole), within the step threshold of the
    /// cell it is reached from, and whose window's heights all lie within `fit_tolerance_m` of
    /// the plane, joins it; joined cells are searched from in turn (against the same plane) and
    /// added to the region's moments.
    ///
    /// Why: a truncated window's PCA normal scatters 2 to 4 times as much as a full one's
    /// (under 1 cm noise ~4 degrees on a straight border, ~7 in a corner), so the normal test
    /// rejects rims and border rows that are plainly on the plane, and the region's own fit then
    /// loses the cells that give it its lever arm. A full window that fails the normal test
    /// straddles an edge and stays out; so does a truncated window that holds a height off the
    /// plane, such as the cells at a riser, whose windows reach the other level.
    #[allow(clippy::too_many_arguments)]
    fn grow_by_plane_fit(
        &mut self,
        geometry: &GridGeometry,
        heights_m: &[f32],
        weights: &dyn Fn(usize) -> f32,
        has_normal: &[bool],
        params: &SegmentationParams,
        offsets: &[(isize, isize)],
        (fit, moments): (&RegionFit, &mut Moments),
        id: u32,
        plane_id: &mut [u32],
    ) {
        let Some(plane) = fit.plane(moments) else {
            return;
        };
        let cols = geometry.cols;
        let tolerance = f64::from(params.fit_tolerance_m);
        let on_plane = |row: usize, col: usize| -> bool {
            let mut window = [(0usize, 0usize); 8];
            let mut valid_neighbours = 0;
            for d in N8 {
                if let Some((r, c)) = step(geometry, row, col, d)
                    && heights_m[r * cols + c].is_finite()
                {
                    window[valid_neighbours] = (r, c);
                    valid_neighbours += 1;
                }
            }
            valid_neighbours < 8
                && std::iter::once((row, col))
                    .chain(window[..valid_neighbours].iter().copied())
                    .all(|(r, c)| {
                        let h = heights_m[r * cols + c];
                        fit.height_above(&plane, (r, c), h).abs() <= tolerance
                    })
        };
        let mut head = 0;
        while head < self.queue.len() {
            let (row, col) = unpack(self.queue[head]);
            head += 1;
            let cell = row * cols + col;
            for &d in offsets {
                let Some((r, c)) = step(geometry, row, col, d) else {
                    continue;
                };
                let j = r * cols + c;
                if plane_id[j] != NO_PLANE
                    || !has_normal[j]
                    || (heights_m[j] - heights_m[cell]).abs() >= params.max_step_m
                    || !on_plane(r, c)
                {
                    continue;
                }
                self.visited[j] = true;
                plane_id[j] = id;
                fit.add(moments, heights_m, weights, (r, c));
                self.queue.push(pack(r, c));
            }
        }
    }
}

#[inline]
fn pack(row: usize, col: usize) -> u32 {
    // row, col < MAX_CELLS_PER_AXIS = 4096 < 2^16.
    ((row as u32) << 16) | col as u32
}

#[inline]
fn unpack(packed: u32) -> (usize, usize) {
    ((packed >> 16) as usize, (packed & 0xFFFF) as usize)
}

/// The neighbour of `(row, col)` at offset `d`, if on the map.
#[inline]
fn step(
    geometry: &GridGeometry,
    row: usize,
    col: usize,
    d: (isize, isize),
) -> Option<(usize, usize)> {
    let r = row.checked_add_signed(d.0)?;
    let c = col.checked_add_signed(d.1)?;
    (r < geometry.rows && c < geometry.cols).then_some((r, c))
}

/// A fitted plane in a [`RegionFit`]'s local frame: a point on it and its unit normal (z > 0).
#[derive(Clone, Copy, Debug)]
struct Plane {
    point: [f64; 3],
    normal: [f64; 3],
}

/// Accumulates a region's weighted plane fit in a frame at its seed cell (x, y from the seed's
/// centre, heights from the seed's), which keeps the sums well conditioned.
#[derive(Clone, Copy, Debug)]
struct RegionFit {
    origin: (usize, usize),
    origin_height_m: f64,
    resolution_m: f64,
    cols: usize,
}

impl RegionFit {
    fn new(geometry: &GridGeometry, heights_m: &[f32], (row, col): (usize, usize)) -> Self {
        Self {
            origin: (row, col),
            origin_height_m: f64::from(heights_m[geometry.index(row, col)]),
            resolution_m: geometry.resolution_m,
            cols: geometry.cols,
        }
    }

    #[inline]
    fn local(&self, (row, col): (usize, usize), height_m: f32) -> [f64; 3] {
        [
            (row as f64 - self.origin.0 as f64) * self.resolution_m,
            (col as f64 - self.origin.1 as f64) * self.resolution_m,
            f64::from(height_m) - self.origin_height_m,
        ]
    }

    /// Adds cell `(row, col)` with its weight (at least 1).
    #[inline]
    fn add(
        &self,
        moments: &mut Moments,
        heights_m: &[f32],
        weights: &dyn Fn(usize) -> f32,
        (row, col): (usize, usize),
    ) {
        let i = row * self.cols + col;
        moments.add_weighted(
            self.local((row, col), heights_m[i]),
            f64::from(weights(i).max(1.0)),
        );
    }

    /// The least-squares plane of `moments`; `None` for collinear cells or a vertical plane.
    fn plane(&self, moments: &Moments) -> Option<Plane> {
        let fit = pca_normal(moments)?;
        let point = moments.mean()?;
        (fit.normal.z > 1e-6).then_some(Plane {
            point,
            normal: [fit.normal.x, fit.normal.y, fit.normal.z],
        })
    }

    /// Height of `height_m` at cell `(row, col)` above `plane`, along z, m.
    #[inline]
    fn height_above(&self, plane: &Plane, cell: (usize, usize), height_m: f32) -> f64 {
        let [x, y, z] = self.local(cell, height_m);
        let [px, py, pz] = plane.point;
        let [nx, ny, nz] = plane.normal;
        z - (pz - (nx * (x - px) + ny * (y - py)) / nz)
    }
}

/// Returns the cells of a rejected region (packed in `queue`) to [`NO_PLANE`].
fn unlabel(queue: &[u32], cols: usize, plane_id: &mut [u32]) {
    for &packed in queue {
        let (row, col) = unpack(packed);
        plane_id[row * cols + col] = NO_PLANE;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> SegmentationParams {
        SegmentationParams {
            cos_max_angle: 10.0f32.to_radians().cos(),
            cos_max_tilt: 30.0f32.to_radians().cos(),
            max_step_m: 0.04,
            connectivity: Connectivity::Four,
            min_region_cells: 4,
            min_interior_cells: 0,
            fit_tolerance_m: 0.01,
        }
    }

    struct Run {
        plane_id: Vec<u32>,
        regions: Vec<PlanarRegion>,
        boundary: Vec<u32>,
    }

    fn run(g: &GridGeometry, heights: &[f32], normals: &[[f32; 3]], has: &[bool]) -> Run {
        run_with(g, heights, normals, has, &params())
    }

    fn run_with(
        g: &GridGeometry,
        heights: &[f32],
        normals: &[[f32; 3]],
        has: &[bool],
        params: &SegmentationParams,
    ) -> Run {
        let mut r = Run {
            plane_id: vec![0; g.cells()],
            regions: Vec::new(),
            boundary: Vec::new(),
        };
        Segmenter::new(g.cells()).segment(
            g,
            &CellData {
                heights_m: heights,
                weights: &|_| 1.0,
                normals,
                has_normal: has,
            },
            params,
            Segments {
                plane_id: &mut r.plane_id,
                regions: &mut r.regions,
                boundary_cells: &mut r.boundary,
            },
        );
        r
    }

    #[test]
    fn two_flat_levels_split_by_height_even_with_equal_normals() {
        let g = GridGeometry::from_lengths(0.3, 0.18, 0.03);
        let heights: Vec<f32> = (0..g.cells())
            .map(|i| if g.row_col(i).0 < 5 { 0.0 } else { 0.1 })
            .collect();
        let normals = vec![[0.0, 0.0, 1.0]; g.cells()];
        let has = vec![true; g.cells()];
        let r = run(&g, &heights, &normals, &has);
        assert_eq!(r.regions.len(), 2);
        assert_eq!(r.regions[0].cell_count, 5 * 6);
        assert!((r.regions[1].centroid_m[2] - 0.1).abs() < 1e-6);
        // Every cell of a 5x6 block touches a side except the 3x4 interior.
        assert_eq!(r.regions[0].boundary.len(), 5 * 6 - 3 * 4);
        for &c in &r.boundary[r.regions[0].boundary.clone()] {
            assert_eq!(r.plane_id[c as usize], 1);
        }
    }

    #[test]
    fn regions_below_the_minimum_size_are_not_planes() {
        let g = GridGeometry::from_lengths(0.3, 0.3, 0.03);
        let heights = vec![0.0; g.cells()];
        let normals = vec![[0.0, 0.0, 1.0]; g.cells()];
        let mut has = vec![false; g.cells()];
        for (r, c) in [(1, 1), (1, 2), (2, 1)] {
            has[g.index(r, c)] = true;
        }
        let r = run(&g, &heights, &normals, &has);
        assert!(r.regions.is_empty());
        assert!(r.plane_id.iter().all(|&id| id == NO_PLANE));
    }

    #[test]
    fn a_strip_the_erosion_would_empty_is_not_a_plane() {
        // Rows 0-1: a two-row strip at the grid border, a 0.1 m step below rows 2-9. Every strip
        // cell touches the border or the step, so it has no interior cell.
        let g = GridGeometry::from_lengths(0.3, 0.3, 0.03);
        let heights: Vec<f32> = (0..g.cells())
            .map(|i| if g.row_col(i).0 < 2 { 0.0 } else { 0.1 })
            .collect();
        let normals = vec![[0.0, 0.0, 1.0]; g.cells()];
        let has = vec![true; g.cells()];
        let keep_all = run(&g, &heights, &normals, &has);
        assert_eq!(keep_all.regions.len(), 2);
        let with_interior = SegmentationParams {
            min_interior_cells: 1,
            ..params()
        };
        let r = run_with(&g, &heights, &normals, &has, &with_interior);
        assert_eq!(r.regions.len(), 1);
        assert_eq!(r.regions[0].id, 1);
        assert_eq!(r.regions[0].cell_count, 8 * 10);
        assert_eq!(r.boundary.len(), 8 * 10 - 6 * 8);
        for i in 0..g.cells() {
            let expected = if g.row_col(i).0 < 2 { NO_PLANE } else { 1 };
            assert_eq!(r.plane_id[i], expected, "cell {i}");
        }
    }

    #[test]
    fn a_gradual_bend_does_not_chain_two_slopes_into_one_plane() {
        let params = SegmentationParams {
            cos_max_tilt: 0.0,
            fit_tolerance_m: 0.0,
            ..params()
        };
        // Tilt limit and plane test off: this is about the angle test alone (its flat heights do
        // not match its normals, so the plane test would join every truncated border cell).
        // Normals turn by 3 degrees per row: each neighbour pair is within 10 degrees, but the
        // region mean test stops the region after ~10 degrees of total turn.
        let g = GridGeometry::from_lengths(0.6, 0.09, 0.03);
        let heights = vec![0.0; g.cells()];
        let normals: Vec<[f32; 3]> = (0..g.cells())
            .map(|i| {
                let a = (3.0 * g.row_col(i).0 as f32).to_radians();
                [-a.sin(), 0.0, a.cos()]
            })
            .collect();
        let has = vec![true; g.cells()];
        let r = run_with(&g, &heights, &normals, &has, &params);
        assert!(r.regions.len() >= 3, "{} regions", r.regions.len());
    }
}
