//! The whole pipeline behind one `update`: buffers sized once in `new`, reused every tick.
//!
//! Stages: binning (highest z per cell) -> 3x3 median (spikes, holes) -> top-surface heights
//! (mean of each cell's points near its filtered highest z) -> PCA normals -> BFS planes ->
//! erosion and distance-to-edge -> stairs (estimate, candidate counts, state machine).

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Point3};
use thiserror::Error;

use super::config::{ConfigError, PerceptionConfig};
use super::erosion::{distance_to_edge, erode_planes};
use super::heightmap::{
    GridGeometry, GridPose, PointLocator, PointStats, SurfaceParams, SurfaceScratch, bin_highest_z,
    refine_surface_heights,
};
use super::median::{MedianParams, median_filter_3x3};
use super::memory::carry_over;
use super::normals::{NormalField, estimate_normals};
use super::segmentation::{CellData, PlanarRegion, SegmentationParams, Segmenter, Segments};
use super::stairs::{ProbeCrossing, StairEstimate, StairParams, estimate_stairs};
use super::state_machine::{
    StairMachineInput, StairState, StairStateMachine, count_foothold_candidates,
};

/// Why an update was refused. The previous output is left untouched.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum PerceptionError {
    /// A pose had a NaN or infinite component.
    #[error("pose `{pose}` is not finite")]
    NonFinitePose {
        /// `"body_from_sensor"` or `"world_from_body"`.
        pose: &'static str,
    },
    /// The cloud had more points than `max_points`.
    #[error("cloud of {points} points exceeds max_points = {max_points}")]
    TooManyPoints {
        /// Points received.
        points: usize,
        /// The configured limit.
        max_points: usize,
    },
}

/// Wall time of each stage of the last update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimings {
    /// Transform and bin the points.
    pub binning: Duration,
    /// 3x3 median filter.
    pub median: Duration,
    /// Top-surface heights (two more passes over the cloud).
    pub surface: Duration,
    /// PCA normals.
    pub normals: Duration,
    /// BFS planar regions.
    pub segmentation: Duration,
    /// Erosion and distance-to-edge.
    pub erosion: Duration,
    /// Stair estimate, candidate counts and state machine.
    pub stairs: Duration,
    /// The whole update.
    pub total: Duration,
}

/// Counters of the last update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PerceptionStats {
    /// What happened to each point.
    pub points: PointStats,
    /// Cells with a height after the median filter.
    pub valid_cells: usize,
    /// Cells with data judged holes by the median stage.
    pub hole_cells: usize,
    /// Cells judged outliers by the median stage (given the median).
    pub spike_cells: usize,
    /// Cells with a normal.
    pub normal_cells: usize,
    /// Safe cells after erosion.
    pub safe_cells: usize,
    /// Per-stage wall time.
    pub timings: StageTimings,
}

/// Everything one update produces, as plain data. Per-cell vectors have `geometry.cells()`
/// entries in the layout of [`super::heightmap`]: row-major, `row * cols + col`, rows along grid
/// +x (forward), columns along grid +y (left), centre of `(row, col)` at
/// [`GridGeometry::cell_centre_m`].
#[derive(Clone, Debug)]
pub struct TerrainOutput {
    /// Grid layout.
    pub geometry: GridGeometry,
    /// The grid frame in the world (body x, y and yaw; z is world z).
    pub world_from_grid: GridPose,
    /// World z of each cell's top surface, m: the mean of its points near its median-filtered
    /// highest z (see `heightmap::refine_surface_heights`); NaN where not `valid`.
    pub heights_m: Vec<f32>,
    /// True where the cell has a height. Invalid cells are never zero-height ground.
    pub valid: Vec<bool>,
    /// Unit normal per cell, grid frame, z >= 0; `[0, 0, 0]` where `has_normal` is false.
    pub normals: Vec<[f32; 3]>,
    /// True where a normal was estimated (valid cell with >= `min_normal_neighbours`).
    pub has_normal: Vec<bool>,
    /// Surface variation `lambda_min / trace` of the PCA per cell (0 = planar); 0 without normal.
    pub curvature: Vec<f32>,
    /// Planar region id per cell; 0 ([`super::NO_PLANE`]) for none.
    pub plane_id: Vec<u32>,
    /// Safe foothold cells: plane cells left by the 3x3 cross erosion.
    pub safe: Vec<bool>,
    /// Plane cells removed by the erosion (nosings, rims, the map border).
    pub edge: Vec<bool>,
    /// Distance from each cell's centre to the nearest unsafe cell's centre, m (0 if unsafe).
    pub distance_to_edge_m: Vec<f32>,
    /// Planar regions, `regions[id - 1]` has id `id`.
    pub regions: Vec<PlanarRegion>,
    /// Boundary cells of all regions (flat indices); region `r`'s are
    /// `boundary_cells[r.boundary.clone()]`.
    pub boundary_cells: Vec<u32>,
    /// Riser and tread of the stairs ahead, when seen.
    pub stairs: Option<StairEstimate>,
    /// Foothold candidates (safe cells within `candidate_radius_m` of each shoulder) per leg,
    /// order LF, RF, LB, RB.
    pub candidates: [u32; 4],
    /// Cells of each leg's search disc that lie on the map (the most candidates it could have).
    pub candidate_disc_cells: [u32; 4],
    /// Stair state after this update.
    pub stair_state: StairState,
    /// Counters and timings.
    pub stats: PerceptionStats,
}

impl TerrainOutput {
    fn new(geometry: GridGeometry, min_region_cells: usize) -> Self {
        let n = geometry.cells();
        Self {
            geometry,
            world_from_grid: GridPose::default(),
            heights_m: vec![f32::NAN; n],
            valid: vec![false; n],
            normals: vec![[0.0; 3]; n],
            has_normal: vec![false; n],
            curvature: vec![0.0; n],
            plane_id: vec![0; n],
            safe: vec![false; n],
            edge: vec![false; n],
            distance_to_edge_m: vec![0.0; n],
            // At most one region per `min_region_cells` cells: pushes never reallocate.
            regions: Vec::with_capacity(n / min_region_cells + 1),
            boundary_cells: Vec::with_capacity(n),
            stairs: None,
            candidates: [0; 4],
            candidate_disc_cells: [0; 4],
            stair_state: StairState::OnGround,
            stats: PerceptionStats::default(),
        }
    }

    /// The boundary cells (flat indices) of `region`.
    pub fn region_boundary(&self, region: &PlanarRegion) -> &[u32] {
        self.boundary_cells
            .get(region.boundary.clone())
            .unwrap_or_default()
    }
}

fn is_finite_pose(pose: &Isometry3<f64>) -> bool {
    pose.translation.vector.iter().all(|v| v.is_finite())
        && pose.rotation.coords.iter().all(|v| v.is_finite())
}

/// Terrain perception: point cloud and pose in, [`TerrainOutput`] out.
#[derive(Clone, Debug)]
pub struct TerrainPerception {
    config: PerceptionConfig,
    geometry: GridGeometry,
    highest_z: Vec<f32>,
    median_scratch: Vec<f32>,
    surface: SurfaceScratch,
    /// Cell and z of each binned point of the current cloud; grows to the largest cloud seen.
    binned: Vec<(u32, f32)>,
    segmenter: Segmenter,
    crossings: Vec<ProbeCrossing>,
    machine: StairStateMachine,
    output: TerrainOutput,
    /// Updates run so far (map memory starts from the second).
    updates: u64,
    /// Heading of the map's axes, rad (see [`PerceptionConfig::map_yaw_step_rad`]).
    map_yaw_rad: Option<f64>,
}

impl TerrainPerception {
    /// Validates `config` and sizes every buffer.
    pub fn new(config: PerceptionConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let geometry = config.geometry();
        let n = geometry.cells();
        Ok(Self {
            geometry,
            highest_z: vec![0.0; n],
            median_scratch: vec![0.0; n],
            surface: SurfaceScratch::new(n),
            binned: Vec::new(),
            segmenter: Segmenter::new(n),
            crossings: Vec::with_capacity(geometry.rows),
            machine: StairStateMachine::new(config.stair_state_machine),
            output: TerrainOutput::new(geometry, config.min_region_cells),
            config,
            updates: 0,
            map_yaw_rad: None,
        })
    }

    /// The grid pose for a body pose: the map heading (kept until the body has turned more than
    /// `map_yaw_step_rad` from it), the body's x, y rounded to the lattice of whole cells along
    /// that heading. Successive grids then share cell centres and memory moves cells exactly.
    fn grid_pose_for(&mut self, world_from_body: &Isometry3<f64>) -> GridPose {
        let body = GridPose::from_world_from_body(world_from_body);
        let yaw_rad = match self.map_yaw_rad {
            Some(yaw) if wrap_angle(body.yaw_rad - yaw).abs() <= self.config.map_yaw_step_rad => {
                yaw
            }
            _ => body.yaw_rad,
        };
        self.map_yaw_rad = Some(yaw_rad);
        let (sin, cos) = yaw_rad.sin_cos();
        let res = self.geometry.resolution_m;
        let along = ((cos * body.x_m + sin * body.y_m) / res).round() * res;
        let across = ((-sin * body.x_m + cos * body.y_m) / res).round() * res;
        GridPose {
            x_m: cos * along - sin * across,
            y_m: sin * along + cos * across,
            yaw_rad,
        }
    }

    /// The settings in use.
    pub fn config(&self) -> &PerceptionConfig {
        &self.config
    }

    /// The grid layout.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// The last successful update's output (all cells invalid before the first).
    pub fn output(&self) -> &TerrainOutput {
        &self.output
    }

    /// Resets the stair state machine to [`StairState::OnGround`].
    pub fn reset_stair_state(&mut self) {
        self.machine.reset();
        self.output.stair_state = StairState::OnGround;
    }

    /// Runs the pipeline on `points` (sensor frame, m) with the sensor mount and the estimated
    /// body pose. Bad points are dropped and counted; bad poses or oversized clouds are errors
    /// that leave the previous output in place.
    pub fn update(
        &mut self,
        points: &[[f32; 3]],
        body_from_sensor: &Isometry3<f64>,
        world_from_body: &Isometry3<f64>,
    ) -> Result<&TerrainOutput, PerceptionError> {
        if !is_finite_pose(body_from_sensor) {
            return Err(PerceptionError::NonFinitePose {
                pose: "body_from_sensor",
            });
        }
        if !is_finite_pose(world_from_body) {
            return Err(PerceptionError::NonFinitePose {
                pose: "world_from_body",
            });
        }
        if points.len() > self.config.max_points {
            return Err(PerceptionError::TooManyPoints {
                points: points.len(),
                max_points: self.config.max_points,
            });
        }
        let start = Instant::now();
        let grid_pose = self.grid_pose_for(world_from_body);
        let c = &self.config;
        let g = &self.geometry;
        let out = &mut self.output;

        let grid_from_sensor = grid_pose.isometry().inverse() * world_from_body * body_from_sensor;
        let previous_grid_pose = out.world_from_grid;
        out.world_from_grid = grid_pose;
        let locator = PointLocator::new(&grid_from_sensor, c.max_range_m, g);
        let point_stats = bin_highest_z(points, &locator, &mut self.highest_z, &mut self.binned);
        // Map memory: cells this cloud misses keep their previous height (see `memory`).
        if c.remember_unseen_cells && self.updates > 0 {
            carry_over(
                g,
                &previous_grid_pose,
                &grid_pose,
                &out.heights_m,
                &out.valid,
                &mut self.highest_z,
            );
        }
        self.updates += 1;
        let t_binning = Instant::now();

        let median = median_filter_3x3(
            g,
            &self.highest_z,
            &MedianParams {
                spike_height_m: c.spike_height_m as f32,
                hole_depth_m: c.hole_depth_m as f32,
            },
            &mut self.median_scratch,
            &mut out.heights_m,
            &mut out.valid,
        );
        let t_median = Instant::now();

        refine_surface_heights(
            &self.binned,
            &SurfaceParams {
                layer_m: c.surface_layer_m as f32,
                spike_height_m: c.spike_height_m as f32,
            },
            &out.valid,
            &mut out.heights_m,
            &mut self.surface,
        );
        let t_surface = Instant::now();

        let normal_cells = estimate_normals(
            g,
            &out.heights_m,
            &out.valid,
            c.min_normal_neighbours,
            NormalField {
                normals: &mut out.normals,
                has_normal: &mut out.has_normal,
                curvature: &mut out.curvature,
            },
        );
        let t_normals = Instant::now();

        let params = SegmentationParams {
            cos_max_angle: c.normal_angle_threshold_rad.cos() as f32,
            cos_max_tilt: c.max_plane_tilt_rad.cos() as f32,
            max_step_m: c.max_step_m as f32,
            connectivity: c.connectivity,
            min_region_cells: c.min_region_cells,
            min_interior_cells: c.min_region_safe_cells,
            fit_tolerance_m: c.plane_fit_tolerance_m as f32,
        };
        let surface = &self.surface;
        self.segmenter.segment(
            g,
            &CellData {
                heights_m: &out.heights_m,
                weights: &|i| surface.surface_points(i),
                normals: &out.normals,
                has_normal: &out.has_normal,
            },
            &params,
            Segments {
                plane_id: &mut out.plane_id,
                regions: &mut out.regions,
                boundary_cells: &mut out.boundary_cells,
            },
        );
        let t_segmentation = Instant::now();

        let safe_cells = erode_planes(g, &out.plane_id, &mut out.safe, &mut out.edge);
        distance_to_edge(g, &out.safe, &mut out.distance_to_edge_m);
        let t_erosion = Instant::now();

        let stair_params = StairParams {
            probe_y_m: c.stair_probe_y_m,
            probe_half_width_cells: (c.stair_probe_half_width_m / c.resolution_m).round() as usize,
            min_riser_m: c.stair_min_riser_m,
            max_riser_m: c.stair_max_riser_m,
            cos_max_tilt: c.stair_max_tilt_rad.cos() as f32,
        };
        out.stairs = estimate_stairs(
            g,
            &out.plane_id,
            &out.regions,
            &stair_params,
            &mut self.crossings,
        );
        let shoulders_in_grid = c.shoulders_in_body_m.map(|[x, y]| {
            let in_world = world_from_body * Point3::new(x, y, 0.0);
            grid_pose.grid_from_world_xy([in_world.x, in_world.y])
        });
        let candidates =
            count_foothold_candidates(g, &out.safe, &shoulders_in_grid, c.candidate_radius_m);
        out.candidates = candidates.safe;
        out.candidate_disc_cells = candidates.disc_cells;
        let (_roll, pitch, _yaw) = world_from_body.rotation.euler_angles();
        out.stair_state = self.machine.step(&StairMachineInput {
            candidates: out.candidates,
            disc_cells: out.candidate_disc_cells,
            body_pitch_rad: pitch,
        });
        let t_stairs = Instant::now();

        out.stats = PerceptionStats {
            points: point_stats,
            valid_cells: median.valid_cells,
            hole_cells: median.holes,
            spike_cells: median.spikes,
            normal_cells,
            safe_cells,
            timings: StageTimings {
                binning: t_binning - start,
                median: t_median - t_binning,
                surface: t_surface - t_median,
                normals: t_normals - t_surface,
                segmentation: t_segmentation - t_normals,
                erosion: t_erosion - t_segmentation,
                stairs: t_stairs - t_erosion,
                total: t_stairs - start,
            },
        };
        Ok(&self.output)
    }
}

/// `a` wrapped into `[-pi, pi)`, rad.
fn wrap_angle(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}
