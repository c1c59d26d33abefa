//! Terrain perception outputs: the height map, planar regions and the stair state.

use serde::{Deserialize, Serialize};

use crate::{Header, Pose2};

/// Plane id of a cell that belongs to no planar region.
pub const NO_PLANE: u32 = 0;

/// A robot-centric 2.5D height map.
///
/// The grid frame is centred at the body's x, y, has world z, and is rotated by the body yaw
/// (`world_from_grid`). Cell `(row, col)` is stored at `row * cols + col`; its centre in the grid
/// frame is `x = (row as f32 + 0.5) * resolution_m - length_x_m / 2`,
/// `y = (col as f32 + 0.5) * resolution_m - length_y_m / 2`, so rows run forward (+x) and
/// columns to the left (+y). Every per-cell vector has `rows * cols` entries.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct HeightMap {
    /// Frame is [`crate::frames::GRID`].
    pub header: Header,
    /// The grid frame in the world: centre x, y and yaw.
    pub world_from_grid: Pose2,
    /// Cell edge, m.
    pub resolution_m: f32,
    /// Cells along grid x (forward).
    pub rows: u32,
    /// Cells along grid y (left).
    pub cols: u32,
    /// World z of each cell, m; meaningful only where `valid`.
    pub heights_m: Vec<f32>,
    /// True where the cell has data. Invalid cells are never zero-height ground.
    pub valid: Vec<bool>,
    /// Unit surface normal per cell in the grid frame (`[0, 0, 0]` where none).
    pub normals: Vec<[f32; 3]>,
    /// Planar region id per cell, [`NO_PLANE`] for none.
    pub plane_ids: Vec<u32>,
    /// True where a cell is safe to step on: inside a plane after erosion.
    pub safe: Vec<bool>,
    /// True where a plane cell was removed by erosion (plane borders: nosings, rims).
    pub edge: Vec<bool>,
    /// Distance from each cell to the nearest unsafe cell, m.
    pub distance_to_edge_m: Vec<f32>,
}

impl HeightMap {
    /// Number of cells, `rows * cols`.
    pub fn cell_count(&self) -> usize {
        self.rows as usize * self.cols as usize
    }

    /// True when every per-cell vector has `rows * cols` entries.
    pub fn is_consistent(&self) -> bool {
        let n = self.cell_count();
        self.heights_m.len() == n
            && self.valid.len() == n
            && self.normals.len() == n
            && self.plane_ids.len() == n
            && self.safe.len() == n
            && self.edge.len() == n
            && self.distance_to_edge_m.len() == n
    }
}

/// One planar region of the height map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct PlanarRegion {
    /// Region id (never [`NO_PLANE`]), matching [`HeightMap::plane_ids`].
    pub id: u32,
    /// Mean unit normal, grid frame.
    pub normal: [f32; 3],
    /// Centroid, grid frame (z is world z), m.
    pub centroid_m: [f32; 3],
    /// Number of cells.
    pub cell_count: u32,
    /// Area, m^2.
    pub area_m2: f32,
    /// Centres of the region's boundary cells, grid frame, m.
    pub boundary_m: Vec<[f32; 3]>,
}

/// The planar regions found in one height map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct PlanarRegions {
    /// Frame is [`crate::frames::GRID`]; same stamp as the height map.
    pub header: Header,
    /// The grid frame in the world, as in the height map.
    pub world_from_grid: Pose2,
    /// Regions sorted by id.
    pub regions: Vec<PlanarRegion>,
}

/// Where the robot is relative to a staircase.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum StairPhase {
    /// No stairs under the robot.
    #[default]
    OnGround,
    /// Front legs on the stairs, rear legs not yet.
    StartStairs,
    /// All legs on the stairs.
    OnStairs,
    /// Front legs past the stairs, rear legs still on them.
    EndStairs,
}

/// Stair awareness: the phase and, when stairs are seen ahead, their geometry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct StairState {
    /// Same stamp as the height map.
    pub header: Header,
    /// The state machine's phase.
    pub phase: StairPhase,
    /// Tread depth of the steps ahead, m.
    pub tread_m: Option<f32>,
    /// Riser height of the steps ahead, m (positive going up).
    pub riser_m: Option<f32>,
    /// Stair angle `atan(riser / tread)`, rad.
    pub angle_rad: Option<f32>,
    /// Foothold candidates around the front shoulders.
    pub front_candidates: u32,
    /// Foothold candidates around the rear shoulders.
    pub rear_candidates: u32,
}

/// One solid box of the simulated terrain.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct TerrainBox {
    /// Box pose `world_from_box`.
    pub world_from_box: crate::Pose,
    /// Half extents along the box's axes, m.
    pub half_extents_m: [f64; 3],
}

/// The simulator's terrain as solid boxes, for viewers (never an input to the robot, which sees
/// the terrain only through its depth sensor).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct SimTerrain {
    /// Frame is `world`.
    pub header: Header,
    /// Scenario name.
    pub scenario: String,
    /// The boxes.
    pub boxes: Vec<TerrainBox>,
}
