//! Height map: the grid's layout and pose in the world, and binning of a point cloud into the
//! highest z per cell.
//!
//! Grid frame: origin at the body's world x, y; z is world z (heights are world z in metres);
//! axes rotated by the body yaw only, so grid +x is the robot heading and grid +y its left.
//!
//! Layout (same as `foothold_protocol::HeightMap`): row-major, cell `(row, col)` at
//! `row * cols + col`; rows run along grid +x (forward), columns along grid +y (left). The centre of
//! cell `(row, col)` in the grid frame is
//! `x = (row + 0.5) * resolution_m - rows * resolution_m / 2`,
//! `y = (col + 0.5) * resolution_m - cols * resolution_m / 2`.

use nalgebra::{Isometry3, Vector3};

/// Value of a cell of the binning buffer that no point fell into.
pub const EMPTY_CELL: f32 = f32::NEG_INFINITY;

/// Size and layout of the robot-centric grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridGeometry {
    /// Cells along grid +x (forward).
    pub rows: usize,
    /// Cells along grid +y (left).
    pub cols: usize,
    /// Edge of a square cell, m.
    pub resolution_m: f64,
}

impl GridGeometry {
    /// The grid covering `length_x_m` x `length_y_m`, each rounded to a whole number of cells
    /// (at least one). 1.0 m at 0.03 m gives 33 x 33 cells (0.99 m).
    pub fn from_lengths(length_x_m: f64, length_y_m: f64, resolution_m: f64) -> Self {
        let cells = |length_m: f64| (length_m / resolution_m).round().max(1.0) as usize;
        Self {
            rows: cells(length_x_m),
            cols: cells(length_y_m),
            resolution_m,
        }
    }

    /// Number of cells, `rows * cols`.
    pub fn cells(&self) -> usize {
        self.rows * self.cols
    }

    /// Flat index of `(row, col)`.
    pub fn index(&self, row: usize, col: usize) -> usize {
        row * self.cols + col
    }

    /// `(row, col)` of a flat index.
    pub fn row_col(&self, index: usize) -> (usize, usize) {
        (index / self.cols, index % self.cols)
    }

    /// Covered length along grid x, `rows * resolution_m`, m.
    pub fn length_x_m(&self) -> f64 {
        self.rows as f64 * self.resolution_m
    }

    /// Covered length along grid y, `cols * resolution_m`, m.
    pub fn length_y_m(&self) -> f64 {
        self.cols as f64 * self.resolution_m
    }

    /// Centre of cell `(row, col)` in the grid frame, `[x, y]` in m.
    pub fn cell_centre_m(&self, row: usize, col: usize) -> [f64; 2] {
        [
            (row as f64 + 0.5) * self.resolution_m - 0.5 * self.length_x_m(),
            (col as f64 + 0.5) * self.resolution_m - 0.5 * self.length_y_m(),
        ]
    }

    /// The cell `(row, col)` containing grid-frame point `(x_m, y_m)`, if it is on the map.
    pub fn cell_at(&self, x_m: f64, y_m: f64) -> Option<(usize, usize)> {
        let row = (x_m / self.resolution_m + 0.5 * self.rows as f64).floor();
        let col = (y_m / self.resolution_m + 0.5 * self.cols as f64).floor();
        let inside = row >= 0.0 && row < self.rows as f64 && col >= 0.0 && col < self.cols as f64;
        inside.then_some((row as usize, col as usize))
    }
}

/// Pose of the grid frame in the world: the body's x, y and yaw (z stays world z).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GridPose {
    /// World x of the grid origin (the body's x), m.
    pub x_m: f64,
    /// World y of the grid origin (the body's y), m.
    pub y_m: f64,
    /// Rotation of the grid axes about world +z (the body's yaw), rad.
    pub yaw_rad: f64,
}

impl GridPose {
    /// The grid pose for a body pose: its x, y and its yaw (roll and pitch dropped).
    pub fn from_world_from_body(world_from_body: &Isometry3<f64>) -> Self {
        let (_roll, _pitch, yaw_rad) = world_from_body.rotation.euler_angles();
        Self {
            x_m: world_from_body.translation.x,
            y_m: world_from_body.translation.y,
            yaw_rad,
        }
    }

    /// `world_from_grid` as an isometry (z translation 0: grid z is world z).
    pub fn isometry(&self) -> Isometry3<f64> {
        Isometry3::new(
            Vector3::new(self.x_m, self.y_m, 0.0),
            Vector3::z() * self.yaw_rad,
        )
    }

    /// A grid-frame `[x, y]` in the world, m.
    pub fn world_from_grid_xy(&self, xy_in_grid_m: [f64; 2]) -> [f64; 2] {
        let (sin, cos) = self.yaw_rad.sin_cos();
        let [x, y] = xy_in_grid_m;
        [self.x_m + cos * x - sin * y, self.y_m + sin * x + cos * y]
    }

    /// A world `[x, y]` in the grid frame, m.
    pub fn grid_from_world_xy(&self, xy_in_world_m: [f64; 2]) -> [f64; 2] {
        let (sin, cos) = self.yaw_rad.sin_cos();
        let dx = xy_in_world_m[0] - self.x_m;
        let dy = xy_in_world_m[1] - self.y_m;
        [cos * dx + sin * dy, -sin * dx + cos * dy]
    }
}

/// What binning did with each point of a cloud; every received point lands in exactly one count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PointStats {
    /// Points in the cloud.
    pub received: usize,
    /// Points that fell into a cell.
    pub binned: usize,
    /// Points with a NaN or infinite coordinate, dropped.
    pub non_finite: usize,
    /// Points farther than `max_range_m` from the sensor, dropped.
    pub out_of_range: usize,
    /// Points whose x, y fell outside the map, dropped.
    pub outside_map: usize,
}

/// The sensor-to-grid transform of one update, precomputed in f32 with the cell size folded in:
/// rows 0 and 1 map a sensor-frame point to fractional grid row and column (cell units, origin
/// at the map's corner), row 2 to grid z in m. One 3x4 product and two range checks locate a
/// point; nothing else varies per point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLocator {
    /// `[row_f, col_f, z_m] = m[..][0..3] . p + m[..][3]`.
    m: [[f32; 4]; 3],
    max_range_sq: f32,
    rows_f: f32,
    cols_f: f32,
    cols: usize,
}

/// Where a point of the cloud goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PointFate {
    /// Into cell `.0` (flat index) at grid z `.1`, m.
    Cell(usize, f32),
    /// A NaN or infinite coordinate.
    NonFinite,
    /// Farther than `max_range_m` from the sensor.
    OutOfRange,
    /// Its x, y fell off the map.
    OutsideMap,
}

impl PointLocator {
    /// The locator for `grid_from_sensor` on `geometry`, dropping points beyond `max_range_m`.
    pub fn new(
        grid_from_sensor: &Isometry3<f64>,
        max_range_m: f64,
        geometry: &GridGeometry,
    ) -> Self {
        let r = grid_from_sensor.rotation.to_rotation_matrix();
        let r = r.matrix();
        let t = grid_from_sensor.translation.vector;
        let inv_res = 1.0 / geometry.resolution_m;
        // row_f = gx / res + rows / 2, col_f = gy / res + cols / 2, both folded into the matrix
        // in f64 before the one rounding to f32.
        let scale = [inv_res, inv_res, 1.0];
        let offset = [0.5 * geometry.rows as f64, 0.5 * geometry.cols as f64, 0.0];
        let m = std::array::from_fn(|k| {
            [
                (r[(k, 0)] * scale[k]) as f32,
                (r[(k, 1)] * scale[k]) as f32,
                (r[(k, 2)] * scale[k]) as f32,
                (t[k] * scale[k] + offset[k]) as f32,
            ]
        });
        Self {
            m,
            max_range_sq: (max_range_m * max_range_m) as f32,
            rows_f: geometry.rows as f32,
            cols_f: geometry.cols as f32,
            cols: geometry.cols,
        }
    }

    #[inline(always)]
    fn apply(&self, k: usize, [x, y, z]: [f32; 3]) -> f32 {
        let m = &self.m[k];
        m[0] * x + m[1] * y + m[2] * z + m[3]
    }

    /// The cell and grid z of an in-range, on-map point, else `None`. A NaN coordinate fails the
    /// map test and an infinite one the range test, so this agrees with [`Self::fate`].
    #[inline(always)]
    pub fn locate(&self, p: [f32; 3]) -> Option<(usize, f32)> {
        let [x, y, z] = p;
        if x * x + y * y + z * z > self.max_range_sq {
            return None;
        }
        let row_f = self.apply(0, p);
        let col_f = self.apply(1, p);
        // Written so that NaN fails too; `as usize` of a value in [0, n) is its floor.
        if !(row_f >= 0.0 && row_f < self.rows_f && col_f >= 0.0 && col_f < self.cols_f) {
            return None;
        }
        Some((
            row_f as usize * self.cols + col_f as usize,
            self.apply(2, p),
        ))
    }

    /// What happens to `p`, with the reason when it is dropped.
    #[inline(always)]
    pub fn fate(&self, p: [f32; 3]) -> PointFate {
        let [x, y, z] = p;
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            return PointFate::NonFinite;
        }
        match self.locate(p) {
            Some((cell, z)) => PointFate::Cell(cell, z),
            None if x * x + y * y + z * z > self.max_range_sq => PointFate::OutOfRange,
            None => PointFate::OutsideMap,
        }
    }
}

/// Bins `points` (sensor frame) into `highest_z` (one entry per cell, world z in m, or
/// [`EMPTY_CELL`]), keeping the highest z per cell, and lists every binned point's cell and z in
/// `binned` (cleared first) for the later passes. O(points); `binned` only allocates when the
/// cloud has more binned points than any before.
///
/// `locator` maps sensor-frame points into cells. Points farther than its range from the sensor
/// origin, outside the map, or not finite are dropped and counted.
pub fn bin_highest_z(
    points: &[[f32; 3]],
    locator: &PointLocator,
    highest_z: &mut [f32],
    binned: &mut Vec<(u32, f32)>,
) -> PointStats {
    highest_z.fill(EMPTY_CELL);
    binned.clear();
    let mut stats = PointStats {
        received: points.len(),
        ..PointStats::default()
    };
    for &p in points {
        // The common case first: `locate` drops every bad point too (a NaN fails its map test,
        // an infinity its range test), and only dropped points are classified.
        let located = locator
            .locate(p)
            .and_then(|(i, z)| Some((i, z, highest_z.get_mut(i)?)));
        match located {
            Some((i, z, cell)) => {
                *cell = cell.max(z);
                // i < cells <= MAX_CELLS_PER_AXIS^2 < 2^32.
                binned.push((i as u32, z));
            }
            None => match locator.fate(p) {
                PointFate::NonFinite => stats.non_finite += 1,
                PointFate::OutOfRange => stats.out_of_range += 1,
                PointFate::OutsideMap | PointFate::Cell(..) => stats.outside_map += 1,
            },
        }
    }
    stats.binned = binned.len();
    stats
}

/// Thresholds of the top-surface estimate, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceParams {
    /// Thickness of a cell's top layer below its filtered highest z.
    pub layer_m: f32,
    /// Points more than this above the filtered highest z are outliers (as in `median`).
    pub spike_height_m: f32,
}

/// Per-cell sums of the top-surface estimate, sized once.
#[derive(Clone, Debug)]
pub struct SurfaceScratch {
    /// Sum of height offsets from the window's centre and number of points in the window, per
    /// cell; after [`refine_surface_heights`], the count is that of the points its height
    /// averages.
    acc: Vec<[f32; 2]>,
}

impl SurfaceScratch {
    /// Scratch for `cells` cells.
    pub fn new(cells: usize) -> Self {
        Self {
            acc: vec![[0.0; 2]; cells],
        }
    }

    /// Points cell `i`'s top-surface height averages (0 where it kept its filtered highest z),
    /// as left by the last [`refine_surface_heights`].
    pub fn surface_points(&self, i: usize) -> f32 {
        self.acc.get(i).map_or(0.0, |a| a[1])
    }
}

/// Replaces each valid cell's filtered highest z in `heights_m` by the height of its top
/// surface: the mean of its points within `[h - layer_m, h + spike_height_m]` of the filtered
/// highest z `h`, then the mean of its points within `layer_m / 2` of that mean. Cells with no
/// such point keep `h`. Two passes over `binned` (cell and z of each binned point, from
/// [`bin_highest_z`]); allocates nothing.
///
/// Why: the highest of n points with Gaussian noise sigma scatters by ~0.45 sigma (n ~ 20), and
/// an upward outlier below the spike threshold moves it fully, while the mean of the top layer
/// scatters by about sigma / sqrt(n) (0.25 cm against 0.6 cm measured at 1 cm sensor noise and
/// 18 points per cell). The layer keeps what made the highest z the paper's choice: a cell that
/// a riser crosses takes its upper level (the lower points lie a riser below, outside the
/// layer), and a deep floor seen through a gap stays out of the rim cells. On noise-free data a
/// level cell's top surface is its highest z exactly; a sloped cell's is the mean height of its
/// points (near its centre) rather than that of its top edge.
pub fn refine_surface_heights(
    binned: &[(u32, f32)],
    params: &SurfaceParams,
    valid: &[bool],
    heights_m: &mut [f32],
    scratch: &mut SurfaceScratch,
) {
    let windows = [
        (-params.layer_m, params.spike_height_m),
        (-0.5 * params.layer_m, 0.5 * params.layer_m),
    ];
    let acc = &mut scratch.acc;
    for (lo, hi) in windows {
        acc.fill([0.0; 2]);
        for &(i, z) in binned {
            let i = i as usize;
            // Invalid cells hold NaN: every comparison fails and they take nothing.
            let (Some(&h), Some(a)) = (heights_m.get(i), acc.get_mut(i)) else {
                continue;
            };
            let d = z - h;
            if d >= lo && d <= hi {
                a[0] += d;
                a[1] += 1.0;
            }
        }
        for ((h, a), &v) in heights_m.iter_mut().zip(acc.iter()).zip(valid) {
            if v && a[1] > 0.0 {
                *h += a[0] / a[1];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_geometry() -> GridGeometry {
        GridGeometry::from_lengths(1.0, 1.0, 0.03)
    }

    #[test]
    fn paper_map_has_33_by_33_cells_centred_on_the_body() {
        let g = paper_geometry();
        assert_eq!((g.rows, g.cols), (33, 33));
        // Odd cell count: the middle cell's centre is the body's x, y (to rounding).
        let [x, y] = g.cell_centre_m(16, 16);
        assert!(x.abs() < 1e-12 && y.abs() < 1e-12);
        assert_eq!(g.cell_at(0.0, 0.0), Some((16, 16)));
        assert_eq!(g.cell_at(0.6, 0.0), None);
    }

    #[test]
    fn cell_at_inverts_cell_centre() {
        let g = GridGeometry::from_lengths(4.0, 2.0, 0.02);
        for (row, col) in [(0, 0), (17, 3), (199, 99), (100, 50)] {
            let [x, y] = g.cell_centre_m(row, col);
            assert_eq!(g.cell_at(x, y), Some((row, col)));
        }
    }

    #[test]
    fn grid_pose_round_trips_world_xy() {
        let pose = GridPose {
            x_m: 3.0,
            y_m: -2.0,
            yaw_rad: 0.7,
        };
        let world = pose.world_from_grid_xy([0.4, -0.1]);
        let back = pose.grid_from_world_xy(world);
        assert!((back[0] - 0.4).abs() < 1e-12 && (back[1] + 0.1).abs() < 1e-12);
        let iso = pose.isometry() * nalgebra::Point3::new(0.4, -0.1, 0.0);
        assert!((iso.x - world[0]).abs() < 1e-12 && (iso.y - world[1]).abs() < 1e-12);
    }

    #[test]
    fn binning_keeps_the_highest_z_and_counts_every_drop() {
        let g = paper_geometry();
        let mut z = vec![0.0; g.cells()];
        let points = [
            [0.0, 0.0, 0.1],
            [0.001, 0.0, 0.3],
            [0.0, 0.001, 0.2],
            [f32::NAN, 0.0, 0.0],
            [0.0, f32::INFINITY, 0.0],
            [0.7, 0.0, 0.0],
            [20.0, 0.0, 0.0],
        ];
        let locator = PointLocator::new(&Isometry3::identity(), 10.0, &g);
        let mut binned = Vec::new();
        let stats = bin_highest_z(&points, &locator, &mut z, &mut binned);
        assert_eq!(binned.len(), 3);
        assert_eq!(
            stats,
            PointStats {
                received: 7,
                binned: 3,
                non_finite: 2,
                out_of_range: 1,
                outside_map: 1,
            }
        );
        assert_eq!(z[g.index(16, 16)], 0.3);
        assert_eq!(z.iter().filter(|v| **v != EMPTY_CELL).count(), 1);
    }
}
