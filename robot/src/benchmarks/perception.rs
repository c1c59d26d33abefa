//! Perception benchmark: the whole pipeline on Stairs II, at the paper's size and at a large size.
//!
//! Cases (one core, release build):
//! - `paper`: 1.0 m x 1.0 m map at 3 cm (33 x 33 cells) from 20 000 points; target median
//!   <= 0.5 ms (the paper ran at 80 Hz, 12.5 ms: the target is 25 times faster).
//! - `large`: 4.0 m x 4.0 m at 2 cm (200 x 200 = 40 000 cells, 36 times the paper's) from
//!   200 000 points; target median <= 10 ms.
//!
//! Each case builds one [`TerrainPerception`], generates one noisy cloud (1 cm noise, 2 %
//! outliers) before timing, runs `warmup` untimed updates and then `iterations` timed ones.

use std::time::Instant;

use serde::Serialize;
use thiserror::Error;

use crate::perception::synthetic::{
    CloudConfig, Terrain, body_pose_over, example_body_from_sensor, generate_cloud,
};
use crate::perception::{
    ConfigError, PerceptionConfig, PerceptionError, StageTimings, TerrainPerception,
};

/// The pipeline refused the benchmark's own input: a bug, reported rather than panicking.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum PerceptionBenchError {
    /// A case's config did not validate.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// An update failed.
    #[error(transparent)]
    Update(#[from] PerceptionError),
}

/// How long to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PerceptionBenchConfig {
    /// Timed updates per case. Default 500.
    pub iterations: usize,
    /// Untimed updates first (caches, branch predictors). Default 20.
    pub warmup: usize,
    /// Seed of the synthetic cloud. Default 7.
    pub seed: u64,
}

impl Default for PerceptionBenchConfig {
    fn default() -> Self {
        Self {
            iterations: 500,
            warmup: 20,
            seed: 7,
        }
    }
}

/// Per-stage medians, ms.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StageMedians {
    /// Transform and bin the points.
    pub binning: f64,
    /// 3x3 median filter.
    pub median: f64,
    /// Top-surface heights.
    pub surface: f64,
    /// PCA normals.
    pub normals: f64,
    /// BFS planar regions.
    pub segmentation: f64,
    /// Erosion and distance-to-edge.
    pub erosion: f64,
    /// Stair estimate, candidate counts and state machine.
    pub stairs: f64,
}

/// One case's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PerceptionCaseReport {
    /// Map length along x and y, m.
    pub map_m: [f64; 2],
    /// Cell edge, m.
    pub resolution_m: f64,
    /// Cells in the map.
    pub cells: usize,
    /// Points per cloud.
    pub points: usize,
    /// Timed updates.
    pub iterations: usize,
    /// Median wall time of a whole update, ms.
    pub median_ms: f64,
    /// 99th percentile, ms.
    pub p99_ms: f64,
    /// Fastest update, ms.
    pub min_ms: f64,
    /// Target for the median, ms.
    pub target_ms: f64,
    /// `median_ms <= target_ms`.
    pub meets_target: bool,
    /// Planar regions found (a sanity check that the work was real).
    pub regions: usize,
    /// Per-stage medians, ms.
    pub stages: StageMedians,
}

/// The benchmark's result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PerceptionBenchReport {
    /// 1.0 m map, 3 cm cells, 20 000 points.
    pub paper: PerceptionCaseReport,
    /// 4.0 m map, 2 cm cells, 200 000 points.
    pub large: PerceptionCaseReport,
}

/// Value at quantile `q` (nearest rank) of `sorted`, or 0 when empty.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

fn median_of(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    quantile(values, 0.5)
}

struct Case {
    length_m: f64,
    resolution_m: f64,
    points: usize,
    target_ms: f64,
}

fn run_case(
    case: &Case,
    bench: &PerceptionBenchConfig,
) -> Result<PerceptionCaseReport, PerceptionBenchError> {
    let config = PerceptionConfig {
        length_x_m: case.length_m,
        length_y_m: case.length_m,
        resolution_m: case.resolution_m,
        ..PerceptionConfig::default()
    };
    let mut perception = TerrainPerception::new(config)?;
    // Stairs II starting just ahead of the body, seen through the example sensor mount.
    let terrain = Terrain::stairs_ii(0.03);
    let world_from_body = body_pose_over(&terrain, [0.0, 0.0], 0.35, 0.0, 0.0);
    let body_from_sensor = example_body_from_sensor();
    let half = 0.5 * case.length_m;
    let cloud = CloudConfig {
        points: case.points,
        half_extent_m: [half, half],
        noise_std_m: 0.01,
        outlier_fraction: 0.02,
        seed: bench.seed,
        ..CloudConfig::default()
    };
    let mut points = Vec::new();
    generate_cloud(
        &terrain,
        &cloud,
        &world_from_body,
        &body_from_sensor,
        &mut points,
    );

    for _ in 0..bench.warmup {
        perception.update(&points, &body_from_sensor, &world_from_body)?;
    }
    let n = bench.iterations.max(1);
    let mut total_ms = Vec::with_capacity(n);
    let mut stage_ms: [Vec<f64>; 7] = std::array::from_fn(|_| Vec::with_capacity(n));
    let mut regions = 0;
    for _ in 0..n {
        let start = Instant::now();
        let out = perception.update(&points, &body_from_sensor, &world_from_body)?;
        total_ms.push(start.elapsed().as_secs_f64() * 1e3);
        let StageTimings {
            binning,
            median,
            surface,
            normals,
            segmentation,
            erosion,
            stairs,
            ..
        } = out.stats.timings;
        for (v, d) in stage_ms.iter_mut().zip([
            binning,
            median,
            surface,
            normals,
            segmentation,
            erosion,
            stairs,
        ]) {
            v.push(d.as_secs_f64() * 1e3);
        }
        regions = out.regions.len();
    }
    total_ms.sort_by(f64::total_cmp);
    let [
        binning,
        median,
        surface,
        normals,
        segmentation,
        erosion,
        stairs,
    ] = stage_ms.map(|mut v| median_of(&mut v));
    let median_ms = quantile(&total_ms, 0.5);
    let geometry = perception.geometry();
    Ok(PerceptionCaseReport {
        map_m: [geometry.length_x_m(), geometry.length_y_m()],
        resolution_m: geometry.resolution_m,
        cells: geometry.cells(),
        points: points.len(),
        iterations: n,
        median_ms,
        p99_ms: quantile(&total_ms, 0.99),
        min_ms: total_ms.first().copied().unwrap_or(0.0),
        target_ms: case.target_ms,
        meets_target: median_ms <= case.target_ms,
        regions,
        stages: StageMedians {
            binning,
            median,
            surface,
            normals,
            segmentation,
            erosion,
            stairs,
        },
    })
}

/// Runs both cases. Errors only if the pipeline refuses the benchmark's own input (a bug).
pub fn run(config: &PerceptionBenchConfig) -> Result<PerceptionBenchReport, PerceptionBenchError> {
    let paper = run_case(
        &Case {
            length_m: 1.0,
            resolution_m: 0.03,
            points: 20_000,
            target_ms: 0.5,
        },
        config,
    )?;
    let large = run_case(
        &Case {
            length_m: 4.0,
            resolution_m: 0.02,
            points: 200_000,
            target_ms: 10.0,
        },
        config,
    )?;
    Ok(PerceptionBenchReport { paper, large })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_short_run_reports_both_cases_with_real_work() {
        let report = run(&PerceptionBenchConfig {
            iterations: 3,
            warmup: 1,
            seed: 1,
        })
        .expect("benchmark input is valid");
        assert_eq!((report.paper.cells, report.paper.points), (33 * 33, 20_000));
        assert_eq!((report.large.cells, report.large.points), (40_000, 200_000));
        assert!(report.paper.regions >= 3 && report.large.regions >= 3);
        assert!(report.paper.median_ms > 0.0 && report.paper.p99_ms >= report.paper.median_ms);
        let json = serde_json::to_value(&report).expect("plain data serialises");
        assert!(json["large"]["stages"]["normals"].is_number());
    }

    /// The full benchmark, until `foothold bench perception` calls [`run`]:
    /// `cargo test --release -p foothold-robot --lib benchmarks::perception -- --ignored --nocapture`.
    #[test]
    #[ignore = "timing run, not a test"]
    fn full_run_prints_the_report() {
        let report = run(&PerceptionBenchConfig::default()).expect("benchmark input is valid");
        let json = serde_json::to_string_pretty(&report).expect("plain data serialises");
        println!("{json}");
    }

    #[test]
    fn quantile_uses_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(quantile(&v, 0.5), 50.0);
        assert_eq!(quantile(&v, 0.99), 99.0);
        assert_eq!(quantile(&[], 0.5), 0.0);
    }
}
