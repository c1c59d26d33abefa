//! [`Logger`]: one method per message type, each writing the message's entities.

use std::collections::HashMap;

use foothold_protocol::{
    Clock, GoalAck, GroundReactionForces, GroundTruth, Header, Health, HeightMap, JointState,
    Keyframe, Leg, PlanarRegions, PointCloud, Pose, Pose2, RobotState, StairPhase, StairState,
};
use rerun::RecordingStream;

use crate::colors::{height_color, id_color};
use crate::entities as e;
use crate::robot_model::{RobotModel, Shape};

/// Name of the sim-time timeline.
pub const SIM_TIME: &str = "sim_time";
/// Name of the wall-time timeline.
pub const WALL_TIME: &str = "wall_time";

/// Logs foothold messages to a Rerun recording.
pub struct Logger {
    rec: RecordingStream,
    model: Option<RobotModel>,
    links_logged: bool,
    terrain_logged: bool,
    /// Sim time of the last logged bulky message per kind (height map, planes, cloud), s.
    last_bulky_s: HashMap<&'static str, f64>,
    /// Bulky messages (height maps, planes, clouds) are logged at most this often, s.
    /// Default 0.1 (10 Hz): the viewer does not need the sensor's 80 Hz, and a 20 s recording
    /// stays around 20 MB.
    pub bulky_period_s: f64,
    /// Counts of messages logged, by kind (for tests and the health report).
    pub counts: HashMap<&'static str, u64>,
}

type RrResult = Result<(), rerun::RecordingStreamError>;

fn translation(pose: &Pose) -> [f32; 3] {
    pose.translation_m.map(|v| v as f32)
}

fn transform(pose: &Pose) -> rerun::Transform3D {
    let [x, y, z, w] = pose.rotation_xyzw.map(|v| v as f32);
    rerun::Transform3D::from_translation_rotation(
        translation(pose),
        rerun::Quaternion::from_xyzw([x, y, z, w]),
    )
}

fn grid_transform(pose: &Pose2) -> rerun::Transform3D {
    rerun::Transform3D::from_translation_rotation(
        [pose.x_m as f32, pose.y_m as f32, 0.0],
        rerun::RotationAxisAngle::new(
            [0.0, 0.0, 1.0],
            rerun::Angle::from_radians(pose.yaw_rad as f32),
        ),
    )
}

/// Roll, pitch, yaw (rad) of a quaternion `[x, y, z, w]`.
fn euler(q: [f64; 4]) -> [f64; 3] {
    let [x, y, z, w] = q;
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    [roll, pitch, yaw]
}

fn cell_centre(map: &HeightMap, index: usize) -> [f32; 3] {
    let cols = map.cols.max(1) as usize;
    let (row, col) = (index / cols, index % cols);
    let r = map.resolution_m;
    [
        (row as f32 + 0.5) * r - map.rows as f32 * r / 2.0,
        (col as f32 + 0.5) * r - map.cols as f32 * r / 2.0,
        map.heights_m[index],
    ]
}

impl Logger {
    /// A logger writing to `rec`, drawing the robot from `model` if given.
    pub fn new(rec: RecordingStream, model: Option<RobotModel>) -> Self {
        Logger {
            rec,
            model,
            links_logged: false,
            terrain_logged: false,
            last_bulky_s: HashMap::new(),
            bulky_period_s: 0.1,
            counts: HashMap::new(),
        }
    }

    /// The recording.
    pub fn recording(&self) -> &RecordingStream {
        &self.rec
    }

    /// True when a bulky message of `kind` at `header` should be skipped (rate limit).
    fn skip_bulky(&mut self, header: &Header, kind: &'static str) -> bool {
        let t = header.stamp.secs();
        match self.last_bulky_s.get(kind) {
            Some(&last) if t >= last && t - last < self.bulky_period_s => true,
            _ => {
                self.last_bulky_s.insert(kind, t);
                false
            }
        }
    }

    fn stamp(&mut self, header: &Header, kind: &'static str) {
        *self.counts.entry(kind).or_default() += 1;
        match header.stamp.clock {
            Clock::Sim => self.rec.set_duration_secs(SIM_TIME, header.stamp.secs()),
            Clock::Wall => self
                .rec
                .set_timestamp_nanos_since_epoch(WALL_TIME, header.stamp.ns),
        }
        if header.stamp.clock == Clock::Sim {
            let now = foothold_protocol::Stamp::wall_now();
            self.rec.set_timestamp_nanos_since_epoch(WALL_TIME, now.ns);
        }
    }

    /// World axes and the static parts of the scene.
    pub fn log_static_scene(&self) -> RrResult {
        self.rec
            .log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        self.rec.log_static(
            e::HEIGHT_MAP_IMAGE,
            &rerun::TextDocument::new("height map, rows forward (up), columns left"),
        )?;
        Ok(())
    }

    fn log_link_shapes(&mut self) -> RrResult {
        let Some(model) = &self.model else {
            return Ok(());
        };
        for link in model.links() {
            for (k, (link_from_shape, shape)) in link.shapes.iter().enumerate() {
                let path = format!("{}/{}/shape_{k}", e::LINKS, link.link);
                let t = link_from_shape.translation.vector.map(|v| v as f32);
                let q = link_from_shape.rotation.coords.map(|v| v as f32);
                self.rec.log_static(
                    path.as_str(),
                    &rerun::Transform3D::from_translation_rotation(
                        [t.x, t.y, t.z],
                        rerun::Quaternion::from_xyzw([q.x, q.y, q.z, q.w]),
                    ),
                )?;
                let color = [150, 160, 175];
                match *shape {
                    Shape::Box { half_size_m } => self.rec.log_static(
                        path.as_str(),
                        &rerun::Boxes3D::from_half_sizes([half_size_m])
                            .with_colors([color])
                            .with_fill_mode(rerun::FillMode::Solid),
                    )?,
                    Shape::Sphere { radius_m } => self.rec.log_static(
                        path.as_str(),
                        &rerun::Ellipsoids3D::from_radii([radius_m])
                            .with_colors([[40, 40, 40]])
                            .with_fill_mode(rerun::FillMode::Solid),
                    )?,
                    Shape::Cylinder { radius_m, length_m }
                    | Shape::Capsule { radius_m, length_m } => {
                        // Both drawn as capsules centred on the link's z axis.
                        self.rec.log_static(
                            path.as_str(),
                            &rerun::Capsules3D::from_lengths_and_radii([length_m], [radius_m])
                                .with_translations([[0.0, 0.0, -length_m / 2.0]])
                                .with_colors([color]),
                        )?
                    }
                }
            }
        }
        Ok(())
    }

    /// Joint angles: the robot's links, posed.
    pub fn log_joint_state(&mut self, joints: &JointState) -> RrResult {
        self.stamp(&joints.header, "JointState");
        if !self.links_logged {
            self.log_link_shapes()?;
            self.links_logged = true;
        }
        let Some(model) = &self.model else {
            return Ok(());
        };
        let positions: HashMap<&str, f64> = joints
            .names
            .iter()
            .map(String::as_str)
            .zip(joints.position_rad.iter().copied())
            .collect();
        for (link, body_from_link) in model.link_poses(&positions) {
            let t = body_from_link.translation.vector.map(|v| v as f32);
            let q = body_from_link.rotation.coords.map(|v| v as f32);
            self.rec.log(
                format!("{}/{link}", e::LINKS),
                &rerun::Transform3D::from_translation_rotation(
                    [t.x, t.y, t.z],
                    rerun::Quaternion::from_xyzw([q.x, q.y, q.z, q.w]),
                ),
            )?;
        }
        Ok(())
    }

    /// Ground truth: the body pose, contact forces, slip and fall plots.
    pub fn log_ground_truth(&mut self, truth: &GroundTruth) -> RrResult {
        self.stamp(&truth.header, "GroundTruth");
        self.rec.log(e::BODY, &transform(&truth.world_from_body))?;
        let [roll, pitch, yaw] = euler(truth.world_from_body.rotation_xyzw);
        for (name, value) in [("roll_deg", roll), ("pitch_deg", pitch), ("yaw_deg", yaw)] {
            self.rec.log(
                format!("{}/{name}", e::PLOT_BODY),
                &rerun::Scalars::single(value.to_degrees()),
            )?;
        }
        self.rec.log(
            format!("{}/com_height_m", e::PLOT_BODY),
            &rerun::Scalars::single(truth.world_from_body.translation_m[2]),
        )?;
        for leg in Leg::ALL {
            self.rec.log(
                format!("{}/{}", e::PLOT_SLIP, leg.name()),
                &rerun::Scalars::single(truth.foot_slip_m[leg.index()]),
            )?;
        }
        self.rec.log(
            format!("{}/max", e::PLOT_SLIP),
            &rerun::Scalars::single(truth.max_slip_m),
        )?;
        if truth.fallen {
            self.rec.log(
                e::LOGS,
                &rerun::TextLog::new("fall detected").with_level(rerun::TextLogLevel::ERROR),
            )?;
        }
        Ok(())
    }

    /// The point cloud, in the sensor frame under its mount.
    pub fn log_point_cloud(&mut self, cloud: &PointCloud) -> RrResult {
        if self.skip_bulky(&cloud.header, "PointCloud") {
            return Ok(());
        }
        self.stamp(&cloud.header, "PointCloud");
        self.rec
            .log(e::DEPTH_SENSOR, &transform(&cloud.body_from_sensor))?;
        self.rec.log(
            e::CLOUD,
            &rerun::Points3D::new(cloud.points_m.iter().copied())
                .with_radii([0.004])
                .with_colors([[200, 200, 200]]),
        )
    }

    /// The simulated terrain as solid boxes (logged once: it does not change).
    pub fn log_terrain(&mut self, terrain: &foothold_protocol::SimTerrain) -> RrResult {
        *self.counts.entry("SimTerrain").or_default() += 1;
        if self.terrain_logged {
            return Ok(());
        }
        self.terrain_logged = true;
        let centres: Vec<[f32; 3]> = terrain
            .boxes
            .iter()
            .map(|b| translation(&b.world_from_box))
            .collect();
        let rotations: Vec<rerun::Quaternion> = terrain
            .boxes
            .iter()
            .map(|b| {
                let [x, y, z, w] = b.world_from_box.rotation_xyzw.map(|v| v as f32);
                rerun::Quaternion::from_xyzw([x, y, z, w])
            })
            .collect();
        self.rec.log_static(
            e::TERRAIN,
            &rerun::Boxes3D::from_centers_and_half_sizes(
                centres,
                terrain
                    .boxes
                    .iter()
                    .map(|b| b.half_extents_m.map(|v| v as f32)),
            )
            .with_quaternions(rotations)
            .with_colors([[120, 110, 95]])
            .with_fill_mode(rerun::FillMode::Solid),
        )
    }

    /// The estimated state.
    pub fn log_robot_state(&mut self, state: &RobotState) -> RrResult {
        self.stamp(&state.header, "RobotState");
        self.rec
            .log(e::ESTIMATE, &transform(&state.world_from_body))?;
        self.rec
            .log(e::ESTIMATE, &rerun::TransformAxes3D::new(0.15))?;
        Ok(())
    }

    /// The height map: 3D cells coloured by height, edges, and a 2D image.
    pub fn log_height_map(&mut self, map: &HeightMap) -> RrResult {
        if self.skip_bulky(&map.header, "HeightMap") {
            return Ok(());
        }
        self.stamp(&map.header, "HeightMap");
        if !map.is_consistent() {
            return self.rec.log(
                e::LOGS,
                &rerun::TextLog::new("inconsistent height map dropped")
                    .with_level(rerun::TextLogLevel::WARN),
            );
        }
        self.rec
            .log(e::GRID, &grid_transform(&map.world_from_grid))?;
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for (h, _) in map.heights_m.iter().zip(&map.valid).filter(|(_, v)| **v) {
            lo = lo.min(*h);
            hi = hi.max(*h);
        }
        let span = (hi - lo).max(1e-3);
        let valid = (0..map.cell_count()).filter(|&i| map.valid[i]);
        let (points, colors): (Vec<[f32; 3]>, Vec<[u8; 3]>) = valid
            .map(|i| {
                (
                    cell_centre(map, i),
                    height_color((map.heights_m[i] - lo) / span),
                )
            })
            .unzip();
        let radius = map.resolution_m * 0.5;
        self.rec.log(
            e::HEIGHT_MAP,
            &rerun::Points3D::new(points)
                .with_colors(colors)
                .with_radii([radius]),
        )?;
        let planes: Vec<usize> = (0..map.cell_count())
            .filter(|&i| map.plane_ids[i] != foothold_protocol::NO_PLANE && map.safe[i])
            .collect();
        self.rec.log(
            e::PLANES,
            &rerun::Points3D::new(planes.iter().map(|&i| {
                let [x, y, z] = cell_centre(map, i);
                [x, y, z + 0.003]
            }))
            .with_colors(planes.iter().map(|&i| id_color(map.plane_ids[i])))
            .with_radii([radius * 0.8])
            .with_class_ids(planes.iter().map(|&i| map.plane_ids[i] as u16)),
        )?;
        self.rec.log(
            e::EDGES,
            &rerun::Points3D::new((0..map.cell_count()).filter(|&i| map.edge[i]).map(|i| {
                let [x, y, z] = cell_centre(map, i);
                [x, y, z + 0.005]
            }))
            .with_colors([[230, 30, 30]])
            .with_radii([radius * 0.6]),
        )?;
        // 2D: row 0 (the back of the map) at the bottom of the image, columns mirrored so the
        // robot's left is the image's left.
        let (rows, cols) = (map.rows as usize, map.cols as usize);
        let mut rgb = vec![0u8; rows * cols * 3];
        for img_row in 0..rows {
            for img_col in 0..cols {
                let (row, col) = (rows - 1 - img_row, cols - 1 - img_col);
                let i = row * cols + col;
                let c = if map.valid[i] {
                    height_color((map.heights_m[i] - lo) / span)
                } else {
                    [0, 0, 0]
                };
                rgb[(img_row * cols + img_col) * 3..][..3].copy_from_slice(&c);
            }
        }
        self.rec.log(
            e::HEIGHT_MAP_IMAGE,
            &rerun::Image::from_rgb24(rgb, [cols as u32, rows as u32]),
        )
    }

    /// Planar regions: boundaries and a count.
    pub fn log_planes(&mut self, planes: &PlanarRegions) -> RrResult {
        if self.skip_bulky(&planes.header, "PlanarRegions") {
            return Ok(());
        }
        self.stamp(&planes.header, "PlanarRegions");
        self.rec.log(
            e::PLANE_BOUNDARIES,
            &rerun::Points3D::new(
                planes
                    .regions
                    .iter()
                    .flat_map(|r| r.boundary_m.iter().copied()),
            )
            .with_colors(
                planes
                    .regions
                    .iter()
                    .flat_map(|r| std::iter::repeat_n(id_color(r.id), r.boundary_m.len())),
            )
            .with_radii([0.006]),
        )?;
        self.rec.log(
            format!("{}/plane_count", e::PLOT_STAIRS),
            &rerun::Scalars::single(planes.regions.len() as f64),
        )
    }

    /// Stair state: phase (0..3) and geometry as time series.
    pub fn log_stair_state(&mut self, stairs: &StairState) -> RrResult {
        self.stamp(&stairs.header, "StairState");
        let phase = match stairs.phase {
            StairPhase::OnGround => 0.0,
            StairPhase::StartStairs => 1.0,
            StairPhase::OnStairs => 2.0,
            StairPhase::EndStairs => 3.0,
        };
        self.rec.log(
            format!("{}/phase", e::PLOT_STAIRS),
            &rerun::Scalars::single(phase),
        )?;
        for (name, value) in [
            ("riser_m", stairs.riser_m),
            ("tread_m", stairs.tread_m),
            ("angle_deg", stairs.angle_rad.map(f32::to_degrees)),
        ] {
            if let Some(v) = value {
                self.rec.log(
                    format!("{}/{name}", e::PLOT_STAIRS),
                    &rerun::Scalars::single(v as f64),
                )?;
            }
        }
        for (name, value) in [
            ("front_candidates", stairs.front_candidates),
            ("rear_candidates", stairs.rear_candidates),
        ] {
            self.rec.log(
                format!("{}/{name}", e::PLOT_STAIRS),
                &rerun::Scalars::single(value as f64),
            )?;
        }
        Ok(())
    }

    /// A keyframe: footholds, candidates, support polygon, body target.
    pub fn log_keyframe(&mut self, keyframe: &Keyframe) -> RrResult {
        self.stamp(&keyframe.header, "Keyframe");
        let feet = keyframe.footholds_in_world_m.map(|p| p.map(|v| v as f32));
        self.rec.log(
            e::FOOTHOLDS,
            &rerun::Points3D::new(feet)
                .with_radii([0.02])
                .with_colors(Leg::ALL.map(|leg| {
                    if Some(leg) == keyframe.swing_leg {
                        [255, 200, 0]
                    } else {
                        [0, 180, 255]
                    }
                }))
                .with_labels(Leg::ALL.map(Leg::name)),
        )?;
        self.rec.log(
            e::CANDIDATES,
            &rerun::Points3D::new(keyframe.candidates_in_world_m.iter().copied())
                .with_radii([0.006])
                .with_colors([[255, 230, 120]]),
        )?;
        let mut polygon: Vec<[f32; 3]> = keyframe
            .support_polygon_in_world_m
            .iter()
            .map(|p| p.map(|v| v as f32))
            .collect();
        if let Some(first) = polygon.first().copied() {
            polygon.push(first);
        }
        self.rec.log(
            e::SUPPORT_POLYGON,
            &rerun::LineStrips3D::new([polygon]).with_colors([[0, 220, 120]]),
        )?;
        self.rec.log(
            e::BODY_TARGET,
            &rerun::Points3D::new([translation(&keyframe.world_from_body)])
                .with_radii([0.025])
                .with_colors([[255, 0, 255]])
                .with_labels(["CoM target"]),
        )
    }

    /// GRF arrows at the feet (scaled 1 mm per N) and the MPC solve time.
    pub fn log_grf(&mut self, grf: &GroundReactionForces) -> RrResult {
        self.stamp(&grf.header, "GroundReactionForces");
        const M_PER_N: f64 = 0.001;
        self.rec.log(
            e::GRF,
            &rerun::Arrows3D::from_vectors(
                grf.force_in_world_n
                    .map(|f| f.map(|v| (v * M_PER_N) as f32)),
            )
            .with_origins(grf.foot_in_world_m.map(|p| p.map(|v| v as f32)))
            .with_colors(
                grf.in_stance
                    .map(|s| if s { [255, 80, 40] } else { [90, 90, 90] }),
            ),
        )?;
        self.rec
            .log(e::PLOT_MPC, &rerun::Scalars::single(grf.solve_ms))?;
        if let foothold_protocol::ForceSource::Fallback(why) = &grf.source {
            self.rec.log(
                e::LOGS,
                &rerun::TextLog::new(format!("MPC fallback: {why}"))
                    .with_level(rerun::TextLogLevel::WARN),
            )?;
        }
        Ok(())
    }

    /// A goal acknowledgement: text, and the goal marker when accepted.
    pub fn log_goal_ack(&mut self, ack: &GoalAck) -> RrResult {
        self.stamp(&ack.header, "GoalAck");
        let text = match &ack.result {
            Some(Ok(plan)) => {
                self.rec.log(
                    e::GOAL,
                    &rerun::Points3D::new([[ack.goal_x_m as f32, ack.goal_y_m as f32, 0.0]])
                        .with_radii([0.04])
                        .with_colors([[0, 255, 0]])
                        .with_labels(["goal"]),
                )?;
                format!(
                    "goal {} accepted: ({:.2}, {:.2}), {:.2} m",
                    ack.goal_id, ack.goal_x_m, ack.goal_y_m, plan.distance_m
                )
            }
            Some(Err(why)) => format!("goal {} rejected: {why}", ack.goal_id),
            None => format!("goal {} acknowledged", ack.goal_id),
        };
        self.rec.log(e::LOGS, &rerun::TextLog::new(text))
    }

    /// A health report: notes as text, solve-time percentiles as plots.
    pub fn log_health(&mut self, health: &Health) -> RrResult {
        self.stamp(&health.header, "Health");
        for rate in &health.loops {
            self.rec.log(
                format!("plots/health/{}/{}_hz", health.node, rate.name),
                &rerun::Scalars::single(rate.rate_hz),
            )?;
        }
        for note in &health.notes {
            self.rec.log(
                e::LOGS,
                &rerun::TextLog::new(format!("[{}] {note}", health.node))
                    .with_level(rerun::TextLogLevel::WARN),
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_of_a_pure_pitch_is_that_pitch() {
        let pitch: f64 = 0.3;
        let q = [0.0, (pitch / 2.0).sin(), 0.0, (pitch / 2.0).cos()];
        let [r, p, y] = euler(q);
        assert!(r.abs() < 1e-12 && (p - pitch).abs() < 1e-12 && y.abs() < 1e-12);
    }
}
