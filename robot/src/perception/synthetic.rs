//! Synthetic terrains with known geometry, and the point clouds a sensor would return from them,
//! for tests and benchmarks.
//!
//! Terrains are height functions of world x, y (features run along world +x); `None` is a void
//! that returns no points (a pit, water, the inside of a narrow trench). Clouds sample the top
//! surfaces uniformly over a square around the body in the grid frame (no occlusion, no vertical
//! faces: with max-z binning a riser's points land in the cell that already holds the upper tread
//! when the riser lies inside a cell), then move them into the sensor frame. Noise is Gaussian
//! along world z (a downward-looking depth sensor's error is mostly along its ray); outliers are
//! points moved in z by a uniform offset. Randomness comes from a seeded SplitMix64 and
//! Box-Muller, so the same config gives the same cloud on every machine.

use std::f64::consts::TAU;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};

use super::heightmap::GridPose;

/// A terrain with known geometry; all lengths in m, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Terrain {
    /// Level ground at `height_m`.
    Flat {
        /// Ground height, m.
        height_m: f64,
    },
    /// Level ground at 0 up to `start_x_m`, then a slope rising along +x.
    Ramp {
        /// World x where the slope starts, m.
        start_x_m: f64,
        /// Slope angle, rad.
        slope_rad: f64,
    },
    /// Ground at 0, then `steps` steps rising along +x; riser k (0-based) at
    /// `first_riser_x_m + k * tread_m`; the top tread extends forever.
    Stairs {
        /// World x of the first riser, m.
        first_riser_x_m: f64,
        /// Tread depth, m.
        tread_m: f64,
        /// Riser height, m.
        riser_m: f64,
        /// Number of steps.
        steps: u32,
    },
    /// Square stones with tops at z = 0, centred on a `pitch_m` lattice through the world origin,
    /// over a void (water, no returns).
    SteppingStones {
        /// Stone edge, m.
        stone_size_m: f64,
        /// Distance between stone centres, m.
        pitch_m: f64,
    },
    /// Two platforms at z = 0 separated by a trench across x in `[start_x_m, start_x_m + width_m)`.
    Gap {
        /// World x where the trench starts, m.
        start_x_m: f64,
        /// Trench width, m.
        width_m: f64,
        /// `None`: the trench returns no points; `Some(d)`: its floor at z = -d returns points.
        floor_depth_m: Option<f64>,
    },
}

impl Terrain {
    /// Level ground at z = 0.
    pub fn flat() -> Self {
        Self::Flat { height_m: 0.0 }
    }

    /// A 15 degree ramp starting at `start_x_m`.
    pub fn ramp_15_deg(start_x_m: f64) -> Self {
        Self::Ramp {
            start_x_m,
            slope_rad: 15.0f64.to_radians(),
        }
    }

    /// The paper's Stairs I: tread 0.30 m, riser 0.135 m, 10 steps.
    pub fn stairs_i(first_riser_x_m: f64) -> Self {
        Self::Stairs {
            first_riser_x_m,
            tread_m: 0.30,
            riser_m: 0.135,
            steps: 10,
        }
    }

    /// The paper's Stairs II: tread 0.20 m, riser 0.15 m, 10 steps.
    pub fn stairs_ii(first_riser_x_m: f64) -> Self {
        Self::Stairs {
            first_riser_x_m,
            tread_m: 0.20,
            riser_m: 0.15,
            steps: 10,
        }
    }

    /// Stones of 0.18 m on a 0.30 m pitch (0.12 m gaps).
    pub fn stepping_stones() -> Self {
        Self::SteppingStones {
            stone_size_m: 0.18,
            pitch_m: 0.30,
        }
    }

    /// A 5 cm trench starting at `start_x_m`.
    pub fn gap_5_cm(start_x_m: f64, floor_depth_m: Option<f64>) -> Self {
        Self::Gap {
            start_x_m,
            width_m: 0.05,
            floor_depth_m,
        }
    }

    /// Surface height at world `(x_m, y_m)`, or `None` over a void.
    pub fn height_at(&self, x_m: f64, y_m: f64) -> Option<f64> {
        match *self {
            Self::Flat { height_m } => Some(height_m),
            Self::Ramp {
                start_x_m,
                slope_rad,
            } => Some((x_m - start_x_m).max(0.0) * slope_rad.tan()),
            Self::Stairs {
                first_riser_x_m,
                tread_m,
                riser_m,
                steps,
            } => {
                if x_m < first_riser_x_m {
                    return Some(0.0);
                }
                let k = ((x_m - first_riser_x_m) / tread_m).floor() + 1.0;
                Some(k.min(f64::from(steps)) * riser_m)
            }
            Self::SteppingStones {
                stone_size_m,
                pitch_m,
            } => {
                let dx = x_m - (x_m / pitch_m).round() * pitch_m;
                let dy = y_m - (y_m / pitch_m).round() * pitch_m;
                let half = 0.5 * stone_size_m;
                (dx.abs() <= half && dy.abs() <= half).then_some(0.0)
            }
            Self::Gap {
                start_x_m,
                width_m,
                floor_depth_m,
            } => {
                if (start_x_m..start_x_m + width_m).contains(&x_m) {
                    floor_depth_m.map(|d| -d)
                } else {
                    Some(0.0)
                }
            }
        }
    }
}

/// How to sample a cloud.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CloudConfig {
    /// Samples drawn uniformly over the square; those over a void return nothing, as a real
    /// sensor's rays into a pit do, so the density on surfaces does not depend on how much void
    /// there is. Default 20 000.
    pub points: usize,
    /// Half size of the sampled square around the body, grid frame `[x, y]`, m.
    /// Default `[0.5, 0.5]` (the paper's map).
    pub half_extent_m: [f64; 2],
    /// Standard deviation of the Gaussian z noise, m. Default 0.
    pub noise_std_m: f64,
    /// Fraction of points that are outliers. Default 0.
    pub outlier_fraction: f64,
    /// Outliers move in z by a uniform offset in `[-outlier_offset_m, outlier_offset_m]`, m.
    /// Default 0.3.
    pub outlier_offset_m: f64,
    /// Seed of the generator. Default 7.
    pub seed: u64,
}

impl Default for CloudConfig {
    fn default() -> Self {
        Self {
            points: 20_000,
            half_extent_m: [0.5, 0.5],
            noise_std_m: 0.0,
            outlier_fraction: 0.0,
            outlier_offset_m: 0.3,
            seed: 7,
        }
    }
}

/// SplitMix64 (Steele, Lea, Flood 2014) with Box-Muller normals: tiny, deterministic, good enough
/// for test data.
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
    spare_normal: Option<f64>,
}

impl SplitMix64 {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            state: seed,
            spare_normal: None,
        }
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Standard normal.
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        // 1 - uniform() is in (0, 1]: ln never sees 0.
        let radius = (-2.0 * (1.0 - self.uniform()).ln()).sqrt();
        let (sin, cos) = (TAU * self.uniform()).sin_cos();
        self.spare_normal = Some(radius * sin);
        radius * cos
    }
}

/// A sensor 0.25 m ahead of and 0.05 m above the body origin, pitched 60 degrees down, rolled a
/// little: a mount that exercises every term of the transform.
pub fn example_body_from_sensor() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.25, 0.0, 0.05),
        UnitQuaternion::from_euler_angles(0.05, 60.0f64.to_radians(), 0.0),
    )
}

/// Body at `(x, y)` at `height_m` above `terrain`'s surface there (0 over a void), with `yaw_rad`
/// and `pitch_rad`.
pub fn body_pose_over(
    terrain: &Terrain,
    xy_m: [f64; 2],
    height_m: f64,
    yaw_rad: f64,
    pitch_rad: f64,
) -> Isometry3<f64> {
    let ground = terrain.height_at(xy_m[0], xy_m[1]).unwrap_or(0.0);
    Isometry3::from_parts(
        Translation3::new(xy_m[0], xy_m[1], ground + height_m),
        UnitQuaternion::from_euler_angles(0.0, pitch_rad, yaw_rad),
    )
}

/// Fills `out` (cleared first) with the sensor-frame points of `terrain` seen from
/// `world_from_body * body_from_sensor`: `config.points` samples, less those over voids.
pub fn generate_cloud(
    terrain: &Terrain,
    config: &CloudConfig,
    world_from_body: &Isometry3<f64>,
    body_from_sensor: &Isometry3<f64>,
    out: &mut Vec<[f32; 3]>,
) {
    out.clear();
    out.reserve(config.points);
    let sensor_from_world = (world_from_body * body_from_sensor).inverse();
    let grid = GridPose::from_world_from_body(world_from_body);
    let mut rng = SplitMix64::new(config.seed);
    let [hx, hy] = config.half_extent_m;
    for _ in 0..config.points {
        let in_grid = [rng.uniform_in(-hx, hx), rng.uniform_in(-hy, hy)];
        let [x, y] = grid.world_from_grid_xy(in_grid);
        let Some(mut z) = terrain.height_at(x, y) else {
            continue;
        };
        if config.noise_std_m > 0.0 {
            z += config.noise_std_m * rng.normal();
        }
        if config.outlier_fraction > 0.0 && rng.uniform() < config.outlier_fraction {
            z += rng.uniform_in(-config.outlier_offset_m, config.outlier_offset_m);
        }
        let p = sensor_from_world * Point3::new(x, y, z);
        out.push([p.x as f32, p.y as f32, p.z as f32]);
    }
}

/// A ready scene: `terrain` seen from a body `height_m` above the origin (level, heading +x)
/// through [`example_body_from_sensor`], sampled with `config`. Returns the sensor-frame points,
/// `body_from_sensor` and `world_from_body`, as [`super::TerrainPerception::update`] takes them.
pub fn scene(
    terrain: &Terrain,
    height_m: f64,
    config: &CloudConfig,
) -> (Vec<[f32; 3]>, Isometry3<f64>, Isometry3<f64>) {
    let world_from_body = body_pose_over(terrain, [0.0, 0.0], height_m, 0.0, 0.0);
    let body_from_sensor = example_body_from_sensor();
    let mut points = Vec::new();
    generate_cloud(
        terrain,
        config,
        &world_from_body,
        &body_from_sensor,
        &mut points,
    );
    (points, body_from_sensor, world_from_body)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_gives_the_same_cloud() {
        let config = CloudConfig {
            noise_std_m: 0.01,
            outlier_fraction: 0.02,
            ..CloudConfig::default()
        };
        let pose = body_pose_over(&Terrain::stairs_ii(0.1), [0.0, 0.0], 0.3, 0.2, 0.0);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        generate_cloud(
            &Terrain::stairs_ii(0.1),
            &config,
            &pose,
            &example_body_from_sensor(),
            &mut a,
        );
        generate_cloud(
            &Terrain::stairs_ii(0.1),
            &config,
            &pose,
            &example_body_from_sensor(),
            &mut b,
        );
        assert_eq!(a.len(), 20_000);
        assert_eq!(a, b);
    }

    #[test]
    fn gaussian_noise_has_the_requested_spread() {
        let mut rng = SplitMix64::new(1);
        let n = 100_000;
        let samples: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        let mean = samples.iter().sum::<f64>() / n as f64;
        let var = samples.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / n as f64;
        // Standard errors at n = 1e5: mean 0.003, variance 0.0045; 5 sigma bounds.
        assert!(mean.abs() < 0.016, "mean {mean}");
        assert!((var - 1.0).abs() < 0.023, "variance {var}");
    }

    #[test]
    fn terrain_heights_match_their_definitions() {
        let s = Terrain::stairs_ii(0.03);
        assert_eq!(s.height_at(0.0, 0.0), Some(0.0));
        assert_eq!(s.height_at(0.1, 0.0), Some(0.15));
        assert_eq!(s.height_at(0.3, 0.0), Some(0.3));
        let g = Terrain::gap_5_cm(0.09, None);
        assert_eq!(g.height_at(0.1, 0.0), None);
        assert_eq!(g.height_at(0.15, 0.0), Some(0.0));
        let st = Terrain::stepping_stones();
        assert_eq!(st.height_at(0.3, -0.3), Some(0.0));
        assert_eq!(st.height_at(0.15, 0.0), None);
    }

    #[test]
    fn an_all_void_terrain_ends_with_no_points() {
        let void = Terrain::SteppingStones {
            stone_size_m: 0.0,
            pitch_m: 1.0,
        };
        let mut out = Vec::new();
        let pose = Isometry3::translation(0.5, 0.5, 0.3);
        generate_cloud(
            &void,
            &CloudConfig::default(),
            &pose,
            &example_body_from_sensor(),
            &mut out,
        );
        assert!(out.is_empty());
    }
}
