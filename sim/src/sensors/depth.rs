//! A depth sensor on the trunk, made by ray casting against the terrain colliders.
//!
//! Rays form a grid uniform in azimuth and elevation over the field of view, in the sensor frame
//! (x along the view axis, z up). Each ray is cast through rapier's query pipeline against the
//! terrain only: over a BVH of the (static) terrain colliders, with the robot's collision group
//! filtered out as well. A hit becomes a point in the sensor frame, with Gaussian range noise along the ray and
//! random dropout; rays that hit nothing within range are absent, as in a real sensor.

use foothold_protocol::{Header, PointCloud, Pose as WirePose, Stamp, frames};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::*;

use super::gaussian;
use crate::scenario::{InvalidField, check_positive, check_range};
use crate::terrain::TERRAIN_GROUP;

/// Depth sensor settings.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthConfig {
    /// Produce point clouds at all. Default true.
    pub enabled: bool,
    /// Mounting pose `body_from_sensor` of the (front) camera. Default: 0.25 m ahead of the
    /// trunk origin (the canine's front face), pitched 65 degrees down: with the default field
    /// of view it sees from about 0.05 m ahead of the trunk origin (standing) to well beyond the
    /// 1 m map, so the treads of stairs ahead are seen from above.
    pub body_from_sensor: WirePose,
    /// A second camera of the same kind and rate, `body_from_second_sensor`; its hits are
    /// expressed in the first camera's frame, so the rig still gives one [`PointCloud`] in the
    /// frame of `body_from_sensor`. Default: a rear camera mirroring the front one (0.25 m
    /// behind the trunk origin, looking back and 65 degrees down), so the ground under the hind
    /// feet is seen too. `None` for a single camera.
    pub second_body_from_sensor: Option<WirePose>,
    /// Horizontal field of view, rad. Default 90 degrees.
    pub horizontal_fov_rad: f64,
    /// Vertical field of view, rad. Default 110 degrees.
    pub vertical_fov_rad: f64,
    /// Rays per row. Default 48.
    pub width_px: usize,
    /// Rows. Default 44.
    pub height_px: usize,
    /// Scan rate, Hz. Default 80 (the paper's terrain-awareness rate). Scans happen on the first
    /// control tick at or after each period.
    pub rate_hz: f64,
    /// Hits closer than this are dropped, m. Default 0.05.
    pub min_range_m: f64,
    /// Rays reach this far, m. Default 3.
    pub max_range_m: f64,
    /// Standard deviation of the range noise along each ray, m. Default 0.003.
    pub range_noise_m: f64,
    /// Probability that a hit is dropped. Default 0.01.
    pub dropout_probability: f64,
}

impl Default for DepthConfig {
    fn default() -> Self {
        let (s, c) = (0.5 * 65f64.to_radians()).sin_cos();
        DepthConfig {
            enabled: true,
            body_from_sensor: WirePose {
                translation_m: [0.25, 0.0, 0.0],
                rotation_xyzw: [0.0, s, 0.0, c],
            },
            // Rz(pi) * Ry(65 deg): the view axis points back and down.
            second_body_from_sensor: Some(WirePose {
                translation_m: [-0.25, 0.0, 0.0],
                rotation_xyzw: [-s, 0.0, c, 0.0],
            }),
            horizontal_fov_rad: 90f64.to_radians(),
            vertical_fov_rad: 110f64.to_radians(),
            width_px: 48,
            height_px: 44,
            rate_hz: 80.0,
            min_range_m: 0.05,
            max_range_m: 3.0,
            range_noise_m: 0.003,
            dropout_probability: 0.01,
        }
    }
}

impl DepthConfig {
    pub(crate) fn check(&self) -> Result<(), InvalidField> {
        if !self.body_from_sensor.is_finite() {
            return Err(InvalidField::new(
                "depth.body_from_sensor",
                "must be finite",
            ));
        }
        let mounts = [
            ("depth.body_from_sensor", Some(&self.body_from_sensor)),
            (
                "depth.second_body_from_sensor",
                self.second_body_from_sensor.as_ref(),
            ),
        ];
        for (field, mount) in mounts {
            let Some(mount) = mount else { continue };
            if !mount.is_finite() {
                return Err(InvalidField::new(field, "must be finite"));
            }
            let q = mount.rotation_xyzw;
            let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            if (norm - 1.0).abs() > 1.0e-3 {
                return Err(InvalidField::new(
                    field,
                    format!("rotation must be a unit quaternion, norm is {norm}"),
                ));
            }
        }
        check_positive("depth.horizontal_fov_rad", self.horizontal_fov_rad, 3.1)?;
        check_positive("depth.vertical_fov_rad", self.vertical_fov_rad, 3.1)?;
        for (field, n) in [
            ("depth.width_px", self.width_px),
            ("depth.height_px", self.height_px),
        ] {
            if n == 0 || n > 4096 {
                return Err(InvalidField::new(
                    field,
                    format!("must be in [1, 4096], got {n}"),
                ));
            }
        }
        check_positive("depth.rate_hz", self.rate_hz, 1000.0)?;
        check_range("depth.min_range_m", self.min_range_m, 0.0, 100.0)?;
        check_positive("depth.max_range_m", self.max_range_m, 1000.0)?;
        if self.max_range_m <= self.min_range_m {
            return Err(InvalidField::new(
                "depth.max_range_m",
                "must exceed depth.min_range_m",
            ));
        }
        check_range("depth.range_noise_m", self.range_noise_m, 0.0, 1.0)?;
        check_range(
            "depth.dropout_probability",
            self.dropout_probability,
            0.0,
            1.0,
        )
    }

    /// `body_from_sensor` as a rapier pose.
    pub(crate) fn body_from_sensor(&self) -> Pose {
        rapier_pose(&self.body_from_sensor)
    }
}

fn rapier_pose(pose: &WirePose) -> Pose {
    let t = pose.translation_m;
    let q = pose.rotation_xyzw;
    Pose::from_parts(
        Vector::new(t[0] as Real, t[1] as Real, t[2] as Real),
        Rotation::from_xyzw(q[0] as Real, q[1] as Real, q[2] as Real, q[3] as Real).normalize(),
    )
}

/// The depth sensor: ray directions computed once, the cloud buffer reused every scan.
#[derive(Clone, Debug)]
pub struct DepthSensor {
    config: DepthConfig,
    body_from_sensor: Pose,
    /// The second camera's mount, `body_from_second_sensor`, if any.
    body_from_second: Option<Pose>,
    directions_in_sensor: Vec<Vector>,
    cloud: PointCloud,
}

impl DepthSensor {
    pub(crate) fn new(config: DepthConfig) -> Self {
        let (w, h) = (config.width_px, config.height_px);
        let step = |fov: f64, n: usize| if n > 1 { fov / (n - 1) as f64 } else { 0.0 };
        let (d_az, d_el) = (
            step(config.horizontal_fov_rad, w),
            step(config.vertical_fov_rad, h),
        );
        let mut directions_in_sensor = Vec::with_capacity(w * h);
        for row in 0..h {
            // Row 0 is the top of the image (highest elevation).
            let el = 0.5 * config.vertical_fov_rad - row as f64 * d_el;
            for col in 0..w {
                // Column 0 is the left of the image (+y).
                let az = 0.5 * config.horizontal_fov_rad - col as f64 * d_az;
                directions_in_sensor.push(Vector::new(
                    (el.cos() * az.cos()) as Real,
                    (el.cos() * az.sin()) as Real,
                    el.sin() as Real,
                ));
            }
        }
        DepthSensor {
            body_from_sensor: config.body_from_sensor(),
            body_from_second: config.second_body_from_sensor.as_ref().map(rapier_pose),
            cloud: PointCloud {
                header: Header::new(Stamp::default(), frames::DEPTH_SENSOR, 0),
                body_from_sensor: config.body_from_sensor,
                points_m: Vec::with_capacity(2 * w * h),
            },
            directions_in_sensor,
            config,
        }
    }

    /// The scan period, s.
    pub fn period_s(&self) -> f64 {
        1.0 / self.config.rate_hz
    }

    /// Whether the sensor produces clouds.
    pub fn enabled(&self) -> bool {
        self.config.enabled
    }

    /// Number of rays per scan (all cameras).
    pub fn rays_per_scan(&self) -> usize {
        let cameras = 1 + usize::from(self.body_from_second.is_some());
        cameras * self.directions_in_sensor.len()
    }

    /// Casts every ray from the sensor at `world_from_body` into the terrain.
    pub(crate) fn scan(
        &mut self,
        stamp: Stamp,
        seq: u64,
        world_from_body: &Pose,
        queries: &QueryPipeline<'_>,
        rng: &mut ChaCha8Rng,
    ) {
        let c = &self.config;
        let max_range = c.max_range_m as Real;
        self.cloud.header.stamp = stamp;
        self.cloud.header.seq = seq;
        self.cloud.points_m.clear();
        // Each camera casts the same ray grid; hits land in the first camera's frame.
        let sensor_from_body = self.body_from_sensor.inverse();
        let cameras = [Some(self.body_from_sensor), self.body_from_second];
        for body_from_camera in cameras.into_iter().flatten() {
            let world_from_camera = *world_from_body * body_from_camera;
            let sensor_from_camera = sensor_from_body * body_from_camera;
            for dir in &self.directions_in_sensor {
                let ray = Ray::new(
                    world_from_camera.translation,
                    world_from_camera.rotation * *dir,
                );
                let Some((_, toi)) = queries.cast_ray(&ray, max_range, true) else {
                    continue;
                };
                if (toi as f64) < c.min_range_m {
                    continue;
                }
                if c.dropout_probability > 0.0 && rng.random::<f64>() < c.dropout_probability {
                    continue;
                }
                let range = toi as f64 + gaussian(rng, c.range_noise_m);
                let p = sensor_from_camera * (*dir * range as Real);
                self.cloud.points_m.push([p.x, p.y, p.z]);
            }
        }
    }

    /// The latest cloud.
    pub fn cloud(&self) -> &PointCloud {
        &self.cloud
    }
}

/// The ray filter: terrain colliders only (the robot's colliders are in another group).
pub(crate) fn terrain_only_filter<'a>() -> QueryFilter<'a> {
    QueryFilter::default().groups(InteractionGroups::new(
        Group::ALL,
        TERRAIN_GROUP,
        InteractionTestMode::And,
    ))
}
