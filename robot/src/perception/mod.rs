//! Terrain perception: point cloud -> height map -> normals -> planes -> edges -> stairs.
//!
//! Plain code (no I/O, no Zenoh): [`TerrainPerception::update`] takes a sensor-frame cloud, the
//! sensor mount `body_from_sensor` and the estimated `world_from_body`, and returns a
//! [`TerrainOutput`] of plain per-cell vectors plus the region list and stair state. Buffers are
//! sized once in [`TerrainPerception::new`], except the list of binned points, which grows to the
//! largest cloud seen; after that an update allocates nothing.
//!
//! The grid frame is centred at the body's x, y, has world z, and is rotated by the body yaw only
//! (grid +x = heading, +y = left). Cell `(row, col)` is at `row * cols + col`, rows along +x,
//! columns along +y; its centre is [`GridGeometry::cell_centre_m`].
//!
//! Module map:
//! - `config`: [`PerceptionConfig`] (documented defaults, validated) and [`ConfigError`].
//! - `heightmap`: grid layout, grid pose, binning of points into the highest z per cell, and
//!   each cell's top-surface height (mean of its points near its filtered highest z).
//! - `median`: two-pass 3x3 conditional median replacing outliers and marking deep holes.
//! - `memory`: cells the cloud misses keep their previous height (at the same world position).
//! - `normals`: PCA normals over 3x3 neighbourhoods: a one-square-root closed form for full
//!   windows, a closed-form 3x3 eigen solve for truncated ones.
//! - `segmentation`: BFS planar regions with an angle and a step threshold, plus a plane-fit
//!   test for cells whose truncated windows make their normals too noisy to judge.
//! - `erosion`: safe cells by 3x3 cross erosion per plane, and the distance-to-edge field.
//! - `stairs`: riser, tread and angle from the first and second step planes.
//! - `state_machine`: OnGround/StartStairs/OnStairs/EndStairs and foothold-candidate counting.
//! - `pipeline`: [`TerrainPerception`], its output, stats, timings and errors.
//! - [`synthetic`]: terrains with known answers and their point clouds, for tests and benchmarks.

mod config;
mod erosion;
mod heightmap;
mod median;
mod memory;
mod normals;
mod pipeline;
mod segmentation;
mod stairs;
mod state_machine;
pub mod synthetic;

#[cfg(test)]
mod scenarios;

pub use config::{ConfigError, Connectivity, MAX_CELLS_PER_AXIS, PerceptionConfig};
pub use erosion::{distance_to_edge, erode_planes};
pub use heightmap::{GridGeometry, GridPose, PointStats};
pub use median::{MedianParams, MedianStats, median9};
pub use normals::{Moments, PcaNormal, pca_normal, smallest_eigenpair};
pub use pipeline::{
    PerceptionError, PerceptionStats, StageTimings, TerrainOutput, TerrainPerception,
};
pub use segmentation::{NO_PLANE, PlanarRegion};
pub use stairs::StairEstimate;
pub use state_machine::{
    FootholdCandidates, StairMachineInput, StairState, StairStateMachine, StairStateMachineConfig,
    count_foothold_candidates,
};
