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
        inside.then(|| (row as usize, col as usize))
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

/// Bins `points` (sensor frame) into `highest_z` (one entry per cell, world z in m, or
/// [`EMPTY_CELL`]), keeping the highest z per cell. O(points); allocates nothing.
///
/// `grid_from_sensor` maps sensor-frame points into the grid frame. Points farther than
/// `max_range_m` from the sensor origin, outside the map, or not finite are dropped and counted.
pub fn bin_highest_z(
    points: &[[f32; 3]],
    grid_from_sensor: &Isometry3<f64>,
    max_range_m: f64,
    geometry: &GridGeometry,
    highest_z: &mut [f32],
) -> PointStats {
    highest_z.fill(EMPTY_CELL);
    let rotation = grid_from_sensor.rotation.to_rotation_matrix();
    let m = rotation.matrix().cast::<f32>();
    let t = grid_from_sensor.translation.vector.cast::<f32>();
    let inv_res = (1.0 / geometry.resolution_m) as f32;
    let half_rows = 0.5 * geometry.rows as f32;
    let half_cols = 0.5 * geometry.cols as f32;
    let rows_f = geometry.rows as f32;
    let cols_f = geometry.cols as f32;
    let cols = geometry.cols;
    let max_range_sq = (max_range_m * max_range_m) as f32;

    let mut stats = PointStats {
        received: points.len(),
        ..PointStats::default()
    };
    for &[x, y, z] in points {
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            stats.non_finite += 1;
            continue;
        }
        if x * x + y * y + z * z > max_range_sq {
            stats.out_of_range += 1;
            continue;
        }
        let gx = m[(0, 0)] * x + m[(0, 1)] * y + m[(0, 2)] * z + t.x;
        let gy = m[(1, 0)] * x + m[(1, 1)] * y + m[(1, 2)] * z + t.y;
        let gz = m[(2, 0)] * x + m[(2, 1)] * y + m[(2, 2)] * z + t.z;
        let row_f = gx * inv_res + half_rows;
        let col_f = gy * inv_res + half_cols;
        // Written so that NaN fails too; `as usize` of a value in [0, n) is its floor.
        if !(row_f >= 0.0 && row_f < rows_f && col_f >= 0.0 && col_f < cols_f) {
            stats.outside_map += 1;
            continue;
        }
        match highest_z.get_mut(row_f as usize * cols + col_f as usize) {
            Some(cell) => {
                if gz > *cell {
                    *cell = gz;
                }
                stats.binned += 1;
            }
            None => stats.outside_map += 1,
        }
    }
    stats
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
        let stats = bin_highest_z(&points, &Isometry3::identity(), 10.0, &g, &mut z);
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
