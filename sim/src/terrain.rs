//! Terrains: the scenario's `[terrain]` table turned into a few fixed boxes.
//!
//! Every terrain is a list of cuboids ([`TerrainBox`]) on one fixed body: exact flat faces and
//! sharp edges (what the perception's plane segmentation is meant to find), cheap sphere-box
//! contacts, and few colliders for the broad phase and the depth sensor's ray casts. World frame:
//! z up, the robot walks along +x, the ground top is z = 0 unless a terrain says otherwise.

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d::parry::query::{Ray, RayCast};
use rapier3d::parry::shape::Cuboid;
use rapier3d::prelude::*;
use serde::Deserialize;

use crate::scenario::{InvalidField, check_positive, check_range};

/// Collision group of the terrain (rays and robot colliders test against it).
pub const TERRAIN_GROUP: Group = Group::GROUP_1;
/// Collision group of the robot's colliders; they collide with the terrain only.
pub const ROBOT_GROUP: Group = Group::GROUP_2;

/// Stream of the seeded generator used for terrain generation (sensor noise uses another).
const TERRAIN_RNG_STREAM: u64 = 1;

/// The `[terrain]` table of a scenario; `kind` selects the variant.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TerrainSpec {
    /// A flat ground plane.
    Flat {
        /// Side of the square ground, m. Default 20.
        #[serde(default = "default_ground_m")]
        size_m: f64,
    },
    /// A straight staircase up along +x, with a flat run-up before it and a landing after it.
    Stairs {
        /// Number of steps (risers), at least 1.
        steps: u32,
        /// Tread depth, m.
        tread_m: f64,
        /// Riser height, m.
        riser_m: f64,
        /// Stair width along y, m. Default 2.
        #[serde(default = "default_width_m")]
        width_m: f64,
        /// x of the first riser, m (the run-up is the ground before it).
        start_x_m: f64,
        /// Flat landing after the last riser, m. Default 2.
        #[serde(default = "default_landing_m")]
        landing_m: f64,
    },
    /// Square stepping stones standing in a pit, across `length_m` along +x.
    Stones {
        /// x where the pit starts, m.
        start_x_m: f64,
        /// Length of the stone field along x, m.
        length_m: f64,
        /// Width of the stone field along y, m. Default 1.
        #[serde(default = "default_stone_field_width_m")]
        width_m: f64,
        /// Side of a stone's square top, m.
        stone_size_m: f64,
        /// Gap between neighbouring stones, m.
        gap_m: f64,
        /// Depth of the pit floor below the stone tops, m. Default 0.5.
        #[serde(default = "default_pit_depth_m")]
        pit_depth_m: f64,
        /// Each stone's top is raised or lowered by up to this, m (seeded). Default 0.
        #[serde(default)]
        height_jitter_m: f64,
        /// Each stone is shifted in x and y by up to this, m (seeded). Default 0.
        #[serde(default)]
        offset_jitter_m: f64,
        /// Flat landing after the stones, m. Default 2.
        #[serde(default = "default_landing_m")]
        landing_m: f64,
    },
    /// A gap across the path.
    Gap {
        /// x where the gap starts, m.
        gap_x_m: f64,
        /// Gap width along x, m.
        gap_width_m: f64,
        /// Depth of the gap's floor, m. Default 0.5.
        #[serde(default = "default_pit_depth_m")]
        depth_m: f64,
        /// Ground width along y, m. Default 2.
        #[serde(default = "default_width_m")]
        width_m: f64,
        /// Flat ground after the gap, m. Default 2.
        #[serde(default = "default_landing_m")]
        landing_m: f64,
    },
    /// Random blocks on flat ground (seeded).
    Uneven {
        /// x where the blocks start, m.
        start_x_m: f64,
        /// Length of the block field along x, m.
        length_m: f64,
        /// Width of the block field along y, m. Default 1.6.
        #[serde(default = "default_uneven_width_m")]
        width_m: f64,
        /// Side of each square block, m.
        block_size_m: f64,
        /// Block heights are uniform in [0, max_height_m], m.
        max_height_m: f64,
    },
    /// A plane inclined about the y axis, rising along +x, through the origin.
    Ramp {
        /// Inclination, rad (positive rises along +x).
        angle_rad: f64,
        /// Length along the slope, m. Default 10.
        #[serde(default = "default_ground_m_half")]
        length_m: f64,
        /// Width along y, m. Default 4.
        #[serde(default = "default_ramp_width_m")]
        width_m: f64,
    },
}

fn default_ground_m() -> f64 {
    20.0
}
fn default_ground_m_half() -> f64 {
    10.0
}
fn default_width_m() -> f64 {
    2.0
}
fn default_ramp_width_m() -> f64 {
    4.0
}
fn default_landing_m() -> f64 {
    2.0
}
fn default_pit_depth_m() -> f64 {
    0.5
}
fn default_stone_field_width_m() -> f64 {
    1.0
}
fn default_uneven_width_m() -> f64 {
    1.6
}

/// Ground before a terrain feature, m (the run-up; the robot starts on it).
const RUN_UP_M: f64 = 6.0;
/// Thickness of ground slabs, m.
const SLAB_M: f64 = 0.5;

/// One fixed cuboid of the terrain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TerrainBox {
    /// Centre in the world, m.
    pub center_m: [f64; 3],
    /// Half extents along the box's own axes, m.
    pub half_extents_m: [f64; 3],
    /// Rotation about the world y axis, rad (0 for all but ramps; positive tilts +x up).
    pub pitch_up_rad: f64,
}

impl TerrainBox {
    /// An axis-aligned box spanning `[x0, x1] x [y0, y1] x [z0, z1]`.
    fn spanning(x: [f64; 2], y: [f64; 2], z: [f64; 2]) -> Self {
        TerrainBox {
            center_m: [
                0.5 * (x[0] + x[1]),
                0.5 * (y[0] + y[1]),
                0.5 * (z[0] + z[1]),
            ],
            half_extents_m: [
                0.5 * (x[1] - x[0]).abs(),
                0.5 * (y[1] - y[0]).abs(),
                0.5 * (z[1] - z[0]).abs(),
            ],
            pitch_up_rad: 0.0,
        }
    }

    /// `world_from_box`.
    pub fn world_from_box(&self) -> Pose {
        let c = self.center_m;
        // A rotation about +y by -angle raises the +x end (right-hand rule turns +x towards -z
        // for a positive angle).
        Pose::from_parts(
            Vector::new(c[0] as Real, c[1] as Real, c[2] as Real),
            Rotation::from_rotation_y(-self.pitch_up_rad as Real),
        )
    }

    fn cuboid(&self) -> Cuboid {
        let h = self.half_extents_m;
        Cuboid::new(Vector::new(h[0] as Real, h[1] as Real, h[2] as Real))
    }
}

impl TerrainSpec {
    pub(crate) fn validate(&self) -> Result<(), InvalidField> {
        match self {
            TerrainSpec::Flat { size_m } => check_positive("terrain.size_m", *size_m, 1.0e3),
            TerrainSpec::Stairs {
                steps,
                tread_m,
                riser_m,
                width_m,
                start_x_m,
                landing_m,
            } => {
                if *steps == 0 || *steps > 200 {
                    return Err(InvalidField::new(
                        "terrain.steps",
                        format!("must be in [1, 200], got {steps}"),
                    ));
                }
                check_positive("terrain.tread_m", *tread_m, 10.0)?;
                check_positive("terrain.riser_m", *riser_m, 2.0)?;
                check_positive("terrain.width_m", *width_m, 100.0)?;
                check_range("terrain.start_x_m", *start_x_m, -1.0e3, 1.0e3)?;
                check_positive("terrain.landing_m", *landing_m, 1.0e3)
            }
            TerrainSpec::Stones {
                start_x_m,
                length_m,
                width_m,
                stone_size_m,
                gap_m,
                pit_depth_m,
                height_jitter_m,
                offset_jitter_m,
                landing_m,
            } => {
                check_range("terrain.start_x_m", *start_x_m, -1.0e3, 1.0e3)?;
                check_positive("terrain.length_m", *length_m, 1.0e3)?;
                check_positive("terrain.width_m", *width_m, 100.0)?;
                check_positive("terrain.stone_size_m", *stone_size_m, 10.0)?;
                check_range("terrain.gap_m", *gap_m, 0.0, 10.0)?;
                check_positive("terrain.pit_depth_m", *pit_depth_m, 100.0)?;
                check_range(
                    "terrain.height_jitter_m",
                    *height_jitter_m,
                    0.0,
                    0.5 * pit_depth_m,
                )?;
                check_range(
                    "terrain.offset_jitter_m",
                    *offset_jitter_m,
                    0.0,
                    0.5 * gap_m,
                )?;
                check_positive("terrain.landing_m", *landing_m, 1.0e3)?;
                if stone_size_m + gap_m > *length_m {
                    return Err(InvalidField::new(
                        "terrain.length_m",
                        "is shorter than one stone plus one gap",
                    ));
                }
                Ok(())
            }
            TerrainSpec::Gap {
                gap_x_m,
                gap_width_m,
                depth_m,
                width_m,
                landing_m,
            } => {
                check_range("terrain.gap_x_m", *gap_x_m, -1.0e3, 1.0e3)?;
                check_positive("terrain.gap_width_m", *gap_width_m, 10.0)?;
                check_positive("terrain.depth_m", *depth_m, 100.0)?;
                check_positive("terrain.width_m", *width_m, 100.0)?;
                check_positive("terrain.landing_m", *landing_m, 1.0e3)
            }
            TerrainSpec::Uneven {
                start_x_m,
                length_m,
                width_m,
                block_size_m,
                max_height_m,
            } => {
                check_range("terrain.start_x_m", *start_x_m, -1.0e3, 1.0e3)?;
                check_positive("terrain.length_m", *length_m, 1.0e3)?;
                check_positive("terrain.width_m", *width_m, 100.0)?;
                check_positive("terrain.block_size_m", *block_size_m, 10.0)?;
                check_positive("terrain.max_height_m", *max_height_m, 2.0)?;
                if length_m * width_m / (block_size_m * block_size_m) > 20_000.0 {
                    return Err(InvalidField::new(
                        "terrain.block_size_m",
                        "gives more than 20000 blocks; use larger blocks or a smaller field",
                    ));
                }
                Ok(())
            }
            TerrainSpec::Ramp {
                angle_rad,
                length_m,
                width_m,
            } => {
                check_range("terrain.angle_rad", *angle_rad, -1.2, 1.2)?;
                check_positive("terrain.length_m", *length_m, 1.0e3)?;
                check_positive("terrain.width_m", *width_m, 100.0)
            }
        }
    }

    /// The boxes of this terrain; `seed` drives the random ones (same seed, same boxes).
    pub fn boxes(&self, seed: u64) -> Vec<TerrainBox> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(TERRAIN_RNG_STREAM);
        let mut out = Vec::new();
        let slab = [-SLAB_M, 0.0];
        match *self {
            TerrainSpec::Flat { size_m } => {
                let h = 0.5 * size_m;
                out.push(TerrainBox::spanning([-h, h], [-h, h], slab));
            }
            TerrainSpec::Stairs {
                steps,
                tread_m,
                riser_m,
                width_m,
                start_x_m,
                landing_m,
            } => {
                let hy = 0.5 * width_m.max(4.0);
                let end_x = start_x_m + steps as f64 * tread_m + landing_m;
                out.push(TerrainBox::spanning(
                    [start_x_m - RUN_UP_M, end_x],
                    [-hy, hy],
                    slab,
                ));
                let sy = [-0.5 * width_m, 0.5 * width_m];
                for i in 1..=steps {
                    let x0 = start_x_m + (i - 1) as f64 * tread_m;
                    let x1 = if i == steps { end_x } else { x0 + tread_m };
                    out.push(TerrainBox::spanning(
                        [x0, x1],
                        sy,
                        [0.0, i as f64 * riser_m],
                    ));
                }
            }
            TerrainSpec::Stones {
                start_x_m,
                length_m,
                width_m,
                stone_size_m,
                gap_m,
                pit_depth_m,
                height_jitter_m,
                offset_jitter_m,
                landing_m,
            } => {
                let hy = 0.5 * width_m.max(2.0);
                let end_x = start_x_m + length_m;
                out.push(TerrainBox::spanning(
                    [start_x_m - RUN_UP_M, start_x_m],
                    [-hy, hy],
                    slab,
                ));
                out.push(TerrainBox::spanning(
                    [end_x, end_x + landing_m],
                    [-hy, hy],
                    slab,
                ));
                let floor = [-pit_depth_m - SLAB_M, -pit_depth_m];
                out.push(TerrainBox::spanning([start_x_m, end_x], [-hy, hy], floor));
                let pitch = stone_size_m + gap_m;
                let cols = ((length_m - gap_m) / pitch).floor().max(1.0) as usize;
                let rows = ((width_m + gap_m) / pitch).floor().max(1.0) as usize;
                // Centre the grid in the field; the first stone starts one gap after the edge.
                let x_first =
                    start_x_m + 0.5 * (length_m - cols as f64 * pitch + gap_m) + 0.5 * stone_size_m;
                let y_first = -0.5 * (rows as f64 - 1.0) * pitch;
                let half = 0.5 * stone_size_m;
                for c in 0..cols {
                    for r in 0..rows {
                        let dx = offset_jitter_m * rng.random_range(-1.0..=1.0);
                        let dy = offset_jitter_m * rng.random_range(-1.0..=1.0);
                        let dz = height_jitter_m * rng.random_range(-1.0..=1.0);
                        let x = x_first + c as f64 * pitch + dx;
                        let y = y_first + r as f64 * pitch + dy;
                        out.push(TerrainBox::spanning(
                            [x - half, x + half],
                            [y - half, y + half],
                            [-pit_depth_m, dz],
                        ));
                    }
                }
            }
            TerrainSpec::Gap {
                gap_x_m,
                gap_width_m,
                depth_m,
                width_m,
                landing_m,
            } => {
                let hy = 0.5 * width_m;
                let far = gap_x_m + gap_width_m;
                out.push(TerrainBox::spanning(
                    [gap_x_m - RUN_UP_M, gap_x_m],
                    [-hy, hy],
                    slab,
                ));
                out.push(TerrainBox::spanning(
                    [far, far + landing_m],
                    [-hy, hy],
                    slab,
                ));
                let floor = [-depth_m - SLAB_M, -depth_m];
                out.push(TerrainBox::spanning([gap_x_m, far], [-hy, hy], floor));
            }
            TerrainSpec::Uneven {
                start_x_m,
                length_m,
                width_m,
                block_size_m,
                max_height_m,
            } => {
                let hy = 0.5 * width_m.max(4.0);
                let end_x = start_x_m + length_m;
                out.push(TerrainBox::spanning(
                    [start_x_m - RUN_UP_M, end_x + 2.0],
                    [-hy, hy],
                    slab,
                ));
                let cols = (length_m / block_size_m).round().max(1.0) as usize;
                let rows = (width_m / block_size_m).round().max(1.0) as usize;
                let y0 = -0.5 * rows as f64 * block_size_m;
                for c in 0..cols {
                    for r in 0..rows {
                        let h = max_height_m * rng.random_range(0.0..=1.0);
                        let x = start_x_m + c as f64 * block_size_m;
                        let y = y0 + r as f64 * block_size_m;
                        // Zero-height blocks add nothing but colliders.
                        if h > 1.0e-3 {
                            out.push(TerrainBox::spanning(
                                [x, x + block_size_m],
                                [y, y + block_size_m],
                                [0.0, h],
                            ));
                        }
                    }
                }
            }
            TerrainSpec::Ramp {
                angle_rad,
                length_m,
                width_m,
            } => {
                // The slab's top face passes through the origin: its centre sits half a slab
                // below the surface, along the slab's own normal.
                let normal = [-angle_rad.sin(), 0.0, angle_rad.cos()];
                out.push(TerrainBox {
                    center_m: [-0.5 * SLAB_M * normal[0], 0.0, -0.5 * SLAB_M * normal[2]],
                    half_extents_m: [0.5 * length_m, 0.5 * width_m, 0.5 * SLAB_M],
                    pitch_up_rad: angle_rad,
                });
            }
        }
        out
    }
}

/// The terrain inserted in the world: its boxes and the fixed body that carries them.
#[derive(Clone, Debug)]
pub struct Terrain {
    boxes: Vec<TerrainBox>,
    body: RigidBodyHandle,
    colliders: Vec<ColliderHandle>,
    /// Above every box, m (where height queries start: close, for f32 precision).
    top_m: f64,
}

impl Terrain {
    /// Inserts the boxes of `spec` as colliders with Coulomb friction `mu` (combine rule
    /// `Min`, so a contact sees exactly `mu` when the feet carry the same or a larger value).
    pub fn insert(
        spec: &TerrainSpec,
        seed: u64,
        mu: f64,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
    ) -> Terrain {
        let boxes = spec.boxes(seed);
        let body = bodies.insert(RigidBodyBuilder::fixed());
        let mut handles = Vec::with_capacity(boxes.len());
        for b in &boxes {
            let h = b.half_extents_m;
            let collider = ColliderBuilder::cuboid(h[0] as Real, h[1] as Real, h[2] as Real)
                .position(b.world_from_box())
                .friction(mu as Real)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .restitution(0.0)
                .collision_groups(InteractionGroups::new(
                    TERRAIN_GROUP,
                    Group::ALL,
                    InteractionTestMode::And,
                ))
                .build();
            handles.push(colliders.insert_with_parent(collider, body, bodies));
        }
        let top_m = boxes
            .iter()
            .map(|b| {
                let h = b.half_extents_m;
                b.center_m[2] + (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt()
            })
            .fold(0.0, f64::max)
            + 1.0;
        Terrain {
            boxes,
            body,
            colliders: handles,
            top_m,
        }
    }

    /// The boxes.
    pub fn boxes(&self) -> &[TerrainBox] {
        &self.boxes
    }

    /// A BVH over the terrain colliders only, for scene queries that must ignore the robot
    /// (the depth sensor): built once, since the terrain never moves. Query it through
    /// [`BroadPhaseBvh::as_query_pipeline`]; the world's broad phase would also walk the robot's
    /// colliders around every ray's origin only to filter them out.
    pub fn query_bvh(
        &self,
        colliders: &ColliderSet,
        params: &IntegrationParameters,
    ) -> BroadPhaseBvh {
        let mut bvh = BroadPhaseBvh::new();
        for &h in &self.colliders {
            if let Some(c) = colliders.get(h) {
                bvh.set_aabb(params, h, c.compute_aabb());
            }
        }
        bvh
    }

    /// The fixed body carrying the terrain colliders.
    pub fn body(&self) -> RigidBodyHandle {
        self.body
    }

    /// Height of the highest terrain surface under `(x, y)`, m, or `None` over a void.
    /// Exact (a vertical ray against every box); meant for spawning, not for the sim loop.
    pub fn height_at(&self, x_m: f64, y_m: f64) -> Option<f64> {
        let top = self.top_m;
        let ray = Ray::new(
            Vector::new(x_m as Real, y_m as Real, top as Real),
            Vector::new(0.0, 0.0, -1.0),
        );
        self.boxes
            .iter()
            .filter_map(|b| {
                b.cuboid()
                    .cast_ray(&b.world_from_box(), &ray, (top + 1.0e3) as Real, true)
            })
            .map(|toi| top - toi as f64)
            .reduce(f64::max)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn stairs(steps: u32, tread_m: f64, riser_m: f64) -> TerrainSpec {
        TerrainSpec::Stairs {
            steps,
            tread_m,
            riser_m,
            width_m: 2.0,
            start_x_m: 1.0,
            landing_m: 2.0,
        }
    }

    fn terrain(spec: &TerrainSpec) -> Terrain {
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        Terrain::insert(spec, 7, 0.5, &mut bodies, &mut colliders)
    }

    #[test]
    fn stairs_ii_heights_follow_tread_and_riser() {
        let t = terrain(&stairs(10, 0.20, 0.15));
        // Run-up at ground level, each tread one riser higher, landing at the top.
        // Heights are exact up to f32 rounding of box centres (< 1e-6 m).
        assert!(t.height_at(0.5, 0.0).unwrap().abs() < 1e-5);
        for i in 1..=10 {
            let x = 1.0 + (i as f64 - 0.5) * 0.20;
            let h = t.height_at(x, 0.0).unwrap();
            assert!((h - 0.15 * i as f64).abs() < 1e-5, "step {i}: {h}");
        }
        assert!((t.height_at(1.0 + 2.0 + 1.5, 0.0).unwrap() - 1.5).abs() < 1e-5);
    }

    #[test]
    fn ramp_surface_passes_through_origin_at_its_angle() {
        let angle: f64 = 20f64.to_radians();
        let t = terrain(&TerrainSpec::Ramp {
            angle_rad: angle,
            length_m: 10.0,
            width_m: 4.0,
        });
        for x in [-2.0, 0.0, 1.0, 3.0] {
            let h = t.height_at(x, 0.3).unwrap();
            assert!((h - x * angle.tan()).abs() < 1e-4, "x {x}: {h}");
        }
    }

    #[test]
    fn gap_has_no_ground_at_ground_level_inside_it() {
        let t = terrain(&TerrainSpec::Gap {
            gap_x_m: 1.0,
            gap_width_m: 0.05,
            depth_m: 0.5,
            width_m: 2.0,
            landing_m: 2.0,
        });
        assert!((t.height_at(1.025, 0.0).unwrap() + 0.5).abs() < 1e-5);
        assert!(t.height_at(0.99, 0.0).unwrap().abs() < 1e-5);
        assert!(t.height_at(1.06, 0.0).unwrap().abs() < 1e-5);
    }

    #[test]
    fn same_seed_gives_the_same_uneven_blocks() {
        let spec = TerrainSpec::Uneven {
            start_x_m: 1.0,
            length_m: 2.0,
            width_m: 1.0,
            block_size_m: 0.2,
            max_height_m: 0.05,
        };
        assert_eq!(spec.boxes(3), spec.boxes(3));
        assert_ne!(spec.boxes(3), spec.boxes(4));
    }
}
