//! Footstep + body-pose planning per keyframe on a Stairs II height map.

use std::time::Instant;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::kinematics::QuadrupedModel;
use crate::perception::{PerceptionConfig, TerrainPerception, synthetic};
use crate::planning::{
    BodyPoseConfig, BodyPoseQuery, FootstepConfig, FootstepQuery, plan_body_pose, plan_foothold,
};

/// The result, serialisable as JSON.
#[derive(Clone, Debug, Serialize)]
pub struct PlanningBenchReport {
    /// Keyframes planned.
    pub keyframes: usize,
    /// Median time per keyframe (body pose + one foothold), ms.
    pub median_ms: f64,
    /// 99th percentile, ms.
    pub p99_ms: f64,
    /// Candidates scored per keyframe, mean.
    pub mean_candidates: f64,
}

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum PlanningBenchError {
    /// A component could not be built.
    #[error("planning benchmark set-up: {0}")]
    Setup(String),
}

/// Plans `keyframes` keyframes (each: a body pose and one foothold), cycling through the legs
/// and nominal positions over the first treads.
pub fn run(keyframes: usize) -> Result<PlanningBenchReport, PlanningBenchError> {
    let setup = |e: &dyn std::fmt::Display| PlanningBenchError::Setup(e.to_string());
    let model = QuadrupedModel::canine().map_err(|e| setup(&e))?;
    let (points, body_from_sensor, world_from_body) = synthetic::scene(
        &synthetic::Terrain::stairs_ii(0.1),
        0.35,
        &synthetic::CloudConfig::default(),
    );
    let mut perception =
        TerrainPerception::new(PerceptionConfig::default()).map_err(|e| setup(&e))?;
    let output = perception
        .update(&points, &body_from_sensor, &world_from_body)
        .map_err(|e| setup(&e))?;
    let feet = [
        Vector3::new(0.22, 0.16, 0.02),
        Vector3::new(0.22, -0.16, 0.02),
        Vector3::new(-0.22, 0.16, 0.02),
        Vector3::new(-0.22, -0.16, 0.02),
    ];
    let (footstep, body_config) = (FootstepConfig::default(), BodyPoseConfig::default());
    let mut candidates = Vec::with_capacity(512);
    let mut times_ms = Vec::with_capacity(keyframes);
    let mut scored = 0usize;
    for k in 0..keyframes {
        let leg = foothold_protocol::Leg::CRAWL_SWING_ORDER[k % 4];
        let start = Instant::now();
        let body = plan_body_pose(
            &body_config,
            &BodyPoseQuery {
                stair_state: output.stair_state,
                stair_angle_rad: output.stairs.map(|s| s.angle_rad),
                feet_in_world: feet,
                swing_leg: leg.index(),
                world_from_body: Isometry3::from_parts(
                    Translation3::new(0.0, 0.0, 0.35),
                    UnitQuaternion::identity(),
                ),
                heading_to_goal_rad: 0.0,
                hip_base_m: 0.44,
                mu: 0.4,
                lead_m: 0.07,
            },
        );
        let nominal =
            feet[leg.index()].xy() + nalgebra::Vector2::new(0.1 + 0.01 * (k % 7) as f64, 0.0);
        let _ = plan_foothold(
            &footstep,
            &FootstepQuery {
                terrain: output,
                leg: model.leg(leg),
                world_from_body: &body.world_from_body,
                nominal_xy_in_world: [nominal.x, nominal.y],
                lift_off_z_m: feet[leg.index()].z,
                mu: 0.4,
            },
            &mut candidates,
        );
        times_ms.push(start.elapsed().as_secs_f64() * 1e3);
        scored += candidates.len();
    }
    times_ms.sort_by(f64::total_cmp);
    let pct = |p: f64| times_ms[((times_ms.len() - 1) as f64 * p).round() as usize];
    Ok(PlanningBenchReport {
        keyframes,
        median_ms: pct(0.5),
        p99_ms: pct(0.99),
        mean_candidates: scored as f64 / keyframes.max(1) as f64,
    })
}
