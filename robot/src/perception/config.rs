//! Configuration of the perception pipeline: documented defaults, checked once when the pipeline
//! is built.

use std::f64::consts::FRAC_PI_2;

use thiserror::Error;

use super::heightmap::GridGeometry;
use super::state_machine::StairStateMachineConfig;

/// Which neighbours the plane BFS joins.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Connectivity {
    /// Up, down, left, right: regions never leak through a diagonal contact.
    #[default]
    Four,
    /// The 8 surrounding cells.
    Eight,
}

/// A configuration value out of range.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
#[error("invalid perception config: `{field}` {reason}")]
pub struct ConfigError {
    /// The offending field.
    pub field: &'static str,
    /// What it must satisfy.
    pub reason: &'static str,
}

/// Most cells along one grid axis (a 4096 x 4096 map is 16.7 M cells).
pub const MAX_CELLS_PER_AXIS: usize = 4096;

/// Settings of [`super::TerrainPerception`]. Defaults are the paper's where it gives one.
#[derive(Clone, Debug, PartialEq)]
pub struct PerceptionConfig {
    /// Map length along grid x (robot heading), m, rounded to whole cells. Default 1.0.
    pub length_x_m: f64,
    /// Map length along grid y (robot left), m, rounded to whole cells. Default 1.0.
    pub length_y_m: f64,
    /// Cell edge, m. Default 0.03.
    pub resolution_m: f64,
    /// Points farther than this from the sensor are dropped, m. Default 10.0.
    pub max_range_m: f64,
    /// Clouds with more points are refused with [`super::PerceptionError::TooManyPoints`], which
    /// bounds the update's latency (binning costs a few ns per point). Default 4 000 000.
    pub max_points: usize,
    /// A cell more than this above the median of its 3x3 neighbourhood is an outlier and takes
    /// the median (see `median`), m. Default 0.02 (5 sigma of the scatter of a cell's highest z
    /// at 1 cm sensor noise, 0.4 cm; far below any step).
    pub spike_height_m: f64,
    /// A cell more than this below the median of its 3x3 neighbourhood is a hole and becomes
    /// invalid rather than filled (see `median`), m. Default 0.05.
    pub hole_depth_m: f64,
    /// Thickness of a cell's top layer, m: a cell's height is the mean of its points at most this
    /// below its filtered highest z (then of those within half of it of that mean; see
    /// `heightmap::refine_surface_heights`). Default 0.04 (4 sigma of 1 cm sensor noise, so the
    /// layer holds nearly all of a level cell's points; below `stair_min_riser_m`, so a cell that
    /// a riser crosses keeps only its upper level).
    pub surface_layer_m: f64,
    /// Valid neighbours (of 8) a cell needs for a normal; 3..=8. Default 3.
    pub min_normal_neighbours: usize,
    /// Largest angle between normals joined into one plane, rad: a neighbour joins when its
    /// normal is within this of the region's running mean normal (see `segmentation`).
    /// Default 0.1745 (10 degrees).
    pub normal_angle_threshold_rad: f64,
    /// Cells whose normal is tilted more than this from vertical join no plane, rad: steeper than
    /// a foot can stand on, and the tilt of the cells that straddle a riser (70+ degrees for the
    /// paper's stairs at 3 cm), which would otherwise form thin "riser planes". Default 0.5236
    /// (30 degrees).
    pub max_plane_tilt_rad: f64,
    /// Largest height difference between joined neighbours, m. Default 0.04 (above the rise of a
    /// 35 degree slope across a 3 cm diagonal, 0.030 m; below any riser worth the name).
    pub max_step_m: f64,
    /// A cell whose 3x3 window is truncated (map border, void, hole), whose normal is too noisy
    /// for the angle test, joins an adjacent plane when every height in its window lies within
    /// this of the plane's fit, m; 0 turns this off (see `segmentation`). Default 0.01 (3 sigma
    /// of a cell height's scatter at 1 cm sensor noise and ~18 points per cell, 0.3 cm; below
    /// the 1.2 cm by which a 15 degree slope leaves a level plane 1.5 cells past its kink).
    pub plane_fit_tolerance_m: f64,
    /// Neighbourhood of the plane BFS. Default [`Connectivity::Four`].
    pub connectivity: Connectivity,
    /// Regions with fewer cells are not planes. Default 20 (0.018 m^2 at 3 cm: several foot
    /// contacts; smaller patches under 1 cm noise are mostly fragments of outlier clusters).
    pub min_region_cells: usize,
    /// Regions with fewer safe cells (cells the 3x3 cross erosion keeps) are not planes either.
    /// Default 1: a region the erosion empties, such as a strip two cells wide at the map border
    /// or between two edges, holds no foothold, and its plane fit is too short in one direction
    /// to give its normal to a degree (a 6.5 cm strip under 1 cm noise: ~0.85 degrees, 1 sigma).
    /// As in ETH's convex_plane_decomposition, which drops regions that vanish under erosion.
    /// 0 keeps them.
    pub min_region_safe_cells: usize,
    /// Grid y of the row along which stair steps are probed, m. Default 0.0 (body centre line).
    pub stair_probe_y_m: f64,
    /// Half width of the band around the probe row whose per-column smallest x is taken as a
    /// median, m (rounded to cells, at most 16). Default 0.06 (2 cells each side at 3 cm).
    pub stair_probe_half_width_m: f64,
    /// Smallest riser counted as a stair step, m. Default 0.05.
    pub stair_min_riser_m: f64,
    /// Largest riser counted as a stair step, m. Default 0.30.
    pub stair_max_riser_m: f64,
    /// Largest tilt of a tread plane's normal from vertical, rad. Default 0.1745 (10 degrees).
    pub stair_max_tilt_rad: f64,
    /// Shoulder x, y in the body frame, m, order LF, RF, LB, RB; the node should set these from
    /// the URDF's hip joints (`RobotController` does). Default +-0.2 x, +-0.1 y (about the canine's).
    pub shoulders_in_body_m: [[f64; 2]; 4],
    /// Foothold candidates are safe cells within this of a shoulder's x, y, m. Default 0.10.
    pub candidate_radius_m: f64,
    /// Cells the current cloud does not cover keep their height from the previous map (at the
    /// same world position), so ground seen earlier, e.g. under the rear legs, stays known.
    /// Default true.
    pub remember_unseen_cells: bool,
    /// The map's axes follow the body's yaw only once it has turned this far from them, rad;
    /// between such turns the grid moves by whole cells (its origin snapped to the lattice of
    /// its heading), so memory carries cells over exactly instead of resampling them every
    /// update. Default 0.1 (6 degrees).
    pub map_yaw_step_rad: f64,
    /// Stair state machine thresholds. Default [`StairStateMachineConfig::default`].
    pub stair_state_machine: StairStateMachineConfig,
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        Self {
            length_x_m: 1.0,
            length_y_m: 1.0,
            resolution_m: 0.03,
            max_range_m: 10.0,
            max_points: 4_000_000,
            spike_height_m: 0.02,
            hole_depth_m: 0.05,
            surface_layer_m: 0.04,
            min_normal_neighbours: 3,
            normal_angle_threshold_rad: 10.0f64.to_radians(),
            max_plane_tilt_rad: 30.0f64.to_radians(),
            max_step_m: 0.04,
            plane_fit_tolerance_m: 0.01,
            connectivity: Connectivity::Four,
            min_region_cells: 20,
            min_region_safe_cells: 1,
            stair_probe_y_m: 0.0,
            stair_probe_half_width_m: 0.06,
            stair_min_riser_m: 0.05,
            stair_max_riser_m: 0.30,
            stair_max_tilt_rad: 10.0f64.to_radians(),
            shoulders_in_body_m: [[0.2, 0.1], [0.2, -0.1], [-0.2, 0.1], [-0.2, -0.1]],
            candidate_radius_m: 0.10,
            remember_unseen_cells: true,
            map_yaw_step_rad: 0.1,
            stair_state_machine: StairStateMachineConfig::default(),
        }
    }
}

fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

impl PerceptionConfig {
    /// Checks every field; the first violation is returned.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let fail = |field, reason| Err(ConfigError { field, reason });
        if !positive(self.resolution_m) {
            return fail("resolution_m", "must be finite and > 0");
        }
        for (field, length) in [
            ("length_x_m", self.length_x_m),
            ("length_y_m", self.length_y_m),
        ] {
            let cells = length / self.resolution_m;
            if !(length.is_finite() && (2.5..=MAX_CELLS_PER_AXIS as f64).contains(&cells)) {
                return fail(field, "must span 3..=4096 cells");
            }
        }
        if !positive(self.max_range_m) {
            return fail("max_range_m", "must be finite and > 0");
        }
        if self.max_points == 0 {
            return fail("max_points", "must be at least 1");
        }
        if !positive(self.spike_height_m) {
            return fail("spike_height_m", "must be finite and > 0");
        }
        if !positive(self.hole_depth_m) {
            return fail("hole_depth_m", "must be finite and > 0");
        }
        if !positive(self.surface_layer_m) {
            return fail("surface_layer_m", "must be finite and > 0");
        }
        if !(3..=8).contains(&self.min_normal_neighbours) {
            return fail("min_normal_neighbours", "must be in 3..=8");
        }
        let angle = |v: f64| positive(v) && v < FRAC_PI_2;
        if !angle(self.normal_angle_threshold_rad) {
            return fail("normal_angle_threshold_rad", "must be in (0, pi/2)");
        }
        if !angle(self.max_plane_tilt_rad) {
            return fail("max_plane_tilt_rad", "must be in (0, pi/2)");
        }
        if !positive(self.max_step_m) {
            return fail("max_step_m", "must be finite and > 0");
        }
        if !(self.plane_fit_tolerance_m.is_finite() && self.plane_fit_tolerance_m >= 0.0) {
            return fail("plane_fit_tolerance_m", "must be finite and >= 0");
        }
        if self.min_region_cells == 0 {
            return fail("min_region_cells", "must be at least 1");
        }
        let half_y = 0.5 * self.geometry().length_y_m();
        if !(self.stair_probe_y_m.is_finite() && self.stair_probe_y_m.abs() < half_y) {
            return fail("stair_probe_y_m", "must lie on the map");
        }
        if !(self.stair_probe_half_width_m.is_finite() && self.stair_probe_half_width_m >= 0.0) {
            return fail("stair_probe_half_width_m", "must be finite and >= 0");
        }
        if !positive(self.stair_min_riser_m) {
            return fail("stair_min_riser_m", "must be finite and > 0");
        }
        if !(positive(self.stair_max_riser_m) && self.stair_max_riser_m > self.stair_min_riser_m) {
            return fail(
                "stair_max_riser_m",
                "must be finite and > stair_min_riser_m",
            );
        }
        if !angle(self.stair_max_tilt_rad) {
            return fail("stair_max_tilt_rad", "must be in (0, pi/2)");
        }
        if !self
            .shoulders_in_body_m
            .iter()
            .flatten()
            .all(|v| v.is_finite())
        {
            return fail("shoulders_in_body_m", "must be finite");
        }
        if !positive(self.candidate_radius_m) {
            return fail("candidate_radius_m", "must be finite and > 0");
        }
        if !(self.map_yaw_step_rad.is_finite() && self.map_yaw_step_rad >= 0.0) {
            return fail("map_yaw_step_rad", "must be finite and >= 0");
        }
        self.stair_state_machine
            .check()
            .or_else(|(field, reason)| fail(field, reason))
    }

    /// The grid these settings describe.
    pub fn geometry(&self) -> GridGeometry {
        GridGeometry::from_lengths(self.length_x_m, self.length_y_m, self.resolution_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_config_is_valid_and_paper_sized() {
        let c = PerceptionConfig::default();
        assert_eq!(c.validate(), Ok(()));
        assert_eq!(c.geometry().cells(), 33 * 33);
    }

    #[test]
    fn bad_values_name_their_field() {
        let cases: [(PerceptionConfig, &str); 5] = [
            (
                PerceptionConfig {
                    resolution_m: f64::NAN,
                    ..Default::default()
                },
                "resolution_m",
            ),
            (
                PerceptionConfig {
                    length_x_m: 0.05,
                    ..Default::default()
                },
                "length_x_m",
            ),
            (
                PerceptionConfig {
                    length_y_m: 1e6,
                    ..Default::default()
                },
                "length_y_m",
            ),
            (
                PerceptionConfig {
                    min_normal_neighbours: 2,
                    ..Default::default()
                },
                "min_normal_neighbours",
            ),
            (
                PerceptionConfig {
                    stair_probe_y_m: 0.6,
                    ..Default::default()
                },
                "stair_probe_y_m",
            ),
        ];
        for (config, field) in cases {
            assert_eq!(config.validate().map_err(|e| e.field), Err(field));
        }
    }
}
