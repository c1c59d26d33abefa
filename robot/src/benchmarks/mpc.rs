//! `foothold bench mpc`: time the MPC solve (horizon 10, four legs, friction cones on) over a
//! crawl schedule with deterministically varied initial states.

use std::time::Instant;

use foothold_protocol::Leg;
use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::Serialize;

use crate::control::{Mpc, MpcConfig, MpcInput, MpcStatus, SrbBody, SrbState};
use crate::kinematics::QuadrupedModel;

/// Steps a leg swings in the benchmark's crawl (0.24 s at 0.03 s).
const SWING_STEPS: usize = 8;
/// All-stance steps between two swings.
const DOUBLE_STANCE_STEPS: usize = 2;
/// Solves run before timing starts (caches, page faults).
const WARMUP_SOLVES: usize = 20;
/// Friction coefficient of the benchmark (the paper's hard case is 0.2-0.4).
const BENCH_MU: f64 = 0.4;

/// What `run` measured.
#[derive(Clone, Debug, Serialize)]
pub struct MpcBenchReport {
    /// Robot whose mass and inertia were used.
    pub robot: String,
    /// Timed solves.
    pub iterations: usize,
    /// MPC horizon, steps.
    pub horizon: usize,
    /// MPC step, s.
    pub dt_s: f64,
    /// Friction coefficient of the cones.
    pub mu: f64,
    /// Number of decision variables and constraint rows of the QP.
    pub variables: usize,
    /// Building the QP and clarabel's solver once, ms.
    pub setup_ms: f64,
    /// Median wall time of one `Mpc::solve` (updates included), ms.
    pub median_ms: f64,
    /// 99th percentile, ms.
    pub p99_ms: f64,
    /// Mean, ms.
    pub mean_ms: f64,
    /// Slowest solve, ms.
    pub max_ms: f64,
    /// Mean interior-point iterations.
    pub mean_solver_iterations: f64,
    /// Most interior-point iterations of one solve.
    pub max_solver_iterations: u32,
    /// Solves during which the thread was taken off the CPU (its scheduler timeslice count,
    /// `/proc/thread-self/schedstat`, moved): their wall time includes someone else's work.
    /// `None` where the count cannot be read (not Linux).
    pub disturbed_solves: Option<usize>,
    /// 99th percentile over the solves that kept the CPU throughout, ms (equal to `p99_ms`
    /// where the count cannot be read). On a shared VM the p99 of all solves mostly measures
    /// preemption; this one measures the solver.
    pub undisturbed_p99_ms: f64,
    /// Solves that ended `Solved`.
    pub solved: usize,
    /// Solves that ended `AlmostSolved`.
    pub almost_solved: usize,
    /// Solves that fell back to static balance.
    pub fallback: usize,
    /// Requests refused as malformed (should be 0).
    pub errors: usize,
}

/// Crawl schedule: each leg in the crawl order swings for [`SWING_STEPS`], with
/// [`DOUBLE_STANCE_STEPS`] of four-leg stance after each swing.
fn crawl_phase(step: usize) -> [bool; 4] {
    let period = SWING_STEPS + DOUBLE_STANCE_STEPS;
    let step = step % (4 * period);
    let mut stance = [true; 4];
    if step % period < SWING_STEPS {
        stance[Leg::CRAWL_SWING_ORDER[step / period].index()] = false;
    }
    stance
}

/// Time `iterations` MPC solves of the canine crawling.
pub fn run(iterations: usize) -> MpcBenchReport {
    let config = MpcConfig::default();
    let n = config.horizon;
    let (robot, body, nominal_feet) = match QuadrupedModel::canine() {
        Ok(model) => {
            let q = model.nominal_q();
            let composite = model.composite_inertia(&q);
            let feet = Leg::ALL.map(|l| model.leg(l).foot_in_body(&q[l.index()]) - composite.com_m);
            (
                model.name().to_owned(),
                SrbBody::from_inertia(&composite),
                feet,
            )
        }
        // The URDF is built into the crate; should it not load, time an 18 kg box instead.
        Err(_) => (
            "18 kg box".to_owned(),
            SrbBody {
                mass_kg: 18.0,
                inertia_in_body_kgm2: Matrix3::from_diagonal(&Vector3::new(0.15, 0.4, 0.45)),
            },
            [
                Vector3::new(0.22, 0.16, -0.35),
                Vector3::new(0.22, -0.16, -0.35),
                Vector3::new(-0.22, 0.16, -0.35),
                Vector3::new(-0.22, -0.16, -0.35),
            ],
        ),
    };
    let mut report = MpcBenchReport {
        robot,
        iterations,
        horizon: n,
        dt_s: config.dt_s,
        mu: BENCH_MU,
        variables: 25 * n,
        setup_ms: 0.0,
        median_ms: 0.0,
        p99_ms: 0.0,
        mean_ms: 0.0,
        max_ms: 0.0,
        mean_solver_iterations: 0.0,
        max_solver_iterations: 0,
        disturbed_solves: None,
        undisturbed_p99_ms: 0.0,
        solved: 0,
        almost_solved: 0,
        fallback: 0,
        errors: 0,
    };
    let started = Instant::now();
    let Ok(mut mpc) = Mpc::new(config, body) else {
        report.errors = iterations;
        return report;
    };
    report.setup_ms = started.elapsed().as_secs_f64() * 1e3;

    let mut reference = vec![SrbState::at_rest(Vector3::zeros(), 0.0); n];
    let mut schedule = vec![[true; 4]; n];
    let mut times_ms = Vec::with_capacity(iterations);
    let mut undisturbed_ms = Vec::with_capacity(iterations);
    let mut disturbed = 0usize;
    let mut switches_readable = true;
    let mut solver_iterations = 0u64;
    for i in 0..WARMUP_SOLVES + iterations {
        // Deterministic variation: incommensurate sines of the solve index.
        let t = i as f64;
        let yaw = (0.37 * t).sin() * std::f64::consts::PI;
        let state = SrbState {
            rpy_rad: Vector3::new(0.05 * (1.3 * t).sin(), 0.05 * (0.7 * t).cos(), yaw),
            com_in_world_m: Vector3::new(0.02 * (0.9 * t).sin(), 0.02 * (1.1 * t).cos(), 0.36),
            angular_velocity_in_world_radps: Vector3::new(
                0.2 * (2.1 * t).sin(),
                0.2 * (1.7 * t).sin(),
                0.1 * (0.3 * t).cos(),
            ),
            com_velocity_in_world_mps: Vector3::new(
                0.04 + 0.05 * (0.5 * t).sin(),
                0.05 * (0.8 * t).cos(),
                0.02 * (1.9 * t).sin(),
            ),
        };
        let heading = Rotation3::from_euler_angles(0.0, 0.0, yaw);
        let forward = heading * Vector3::new(0.04, 0.0, 0.0);
        let base = SrbState::at_rest(Vector3::new(0.0, 0.0, 0.36), yaw);
        for (k, r) in reference.iter_mut().enumerate() {
            let stance = crawl_phase(i + k + 1);
            // Lean away from the swing leg, as the planner puts the CoM in the stance triangle.
            let lean = Leg::ALL
                .iter()
                .filter(|l| !stance[l.index()])
                .map(|l| -0.3 * nominal_feet[l.index()])
                .sum::<Vector3<f64>>();
            let lean = heading * Vector3::new(lean.x, lean.y, 0.0);
            *r = SrbState {
                com_in_world_m: base.com_in_world_m
                    + forward * (config.dt_s * (k + 1) as f64)
                    + lean,
                com_velocity_in_world_mps: forward,
                ..base
            };
        }
        for (k, s) in schedule.iter_mut().enumerate() {
            *s = crawl_phase(i + k);
        }
        // Feet where the nominal stance puts them for a body at `base`.
        let feet = nominal_feet.map(|f| heading * f + base.com_in_world_m - state.com_in_world_m);
        let input = MpcInput {
            state: &state,
            reference: &reference,
            foot_from_com_in_world_m: feet,
            contact_schedule: &schedule,
            mu: BENCH_MU,
        };
        let slices_before = scheduler_timeslices();
        let tick = Instant::now();
        let result = mpc.solve(&input);
        let elapsed_ms = tick.elapsed().as_secs_f64() * 1e3;
        let slices_after = scheduler_timeslices();
        if i < WARMUP_SOLVES {
            continue;
        }
        times_ms.push(elapsed_ms);
        match (slices_before, slices_after) {
            (Some(a), Some(b)) if a == b => undisturbed_ms.push(elapsed_ms),
            (Some(_), Some(_)) => disturbed += 1,
            _ => switches_readable = false,
        }
        match result {
            Ok(out) => {
                solver_iterations += u64::from(out.iterations);
                report.max_solver_iterations = report.max_solver_iterations.max(out.iterations);
                match out.status {
                    MpcStatus::Solved => report.solved += 1,
                    MpcStatus::AlmostSolved => report.almost_solved += 1,
                    MpcStatus::Fallback(_) => report.fallback += 1,
                }
            }
            Err(_) => report.errors += 1,
        }
    }
    if times_ms.is_empty() {
        return report;
    }
    times_ms.sort_by(f64::total_cmp);
    let at = |p: f64| times_ms[((times_ms.len() - 1) as f64 * p).round() as usize];
    report.median_ms = at(0.5);
    report.p99_ms = at(0.99);
    report.max_ms = at(1.0);
    report.mean_ms = times_ms.iter().sum::<f64>() / times_ms.len() as f64;
    report.mean_solver_iterations = solver_iterations as f64 / times_ms.len() as f64;
    report.undisturbed_p99_ms = report.p99_ms;
    if switches_readable {
        report.disturbed_solves = Some(disturbed);
        undisturbed_ms.sort_by(f64::total_cmp);
        if let Some(last) = undisturbed_ms.len().checked_sub(1) {
            report.undisturbed_p99_ms = undisturbed_ms[(last as f64 * 0.99).round() as usize];
        }
    }
    report
}

/// Times this thread has been put on a CPU (the third field of `/proc/thread-self/schedstat`),
/// or `None` where that file does not exist.
fn scheduler_timeslices() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().nth(2)?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crawl_swings_one_leg_at_a_time_in_the_paper_order() {
        let mut order = Vec::new();
        for step in 0..40 {
            let stance = crawl_phase(step);
            assert!(stance.iter().filter(|s| !**s).count() <= 1);
            if let Some(leg) = Leg::ALL.iter().find(|l| !stance[l.index()])
                && order.last() != Some(leg)
            {
                order.push(*leg);
            }
        }
        assert_eq!(order, Leg::CRAWL_SWING_ORDER.to_vec());
    }

    #[test]
    fn a_short_run_solves_every_tick() {
        let report = run(30);
        assert_eq!(report.iterations, 30);
        assert_eq!(report.solved + report.almost_solved, 30, "{report:?}");
        assert!(report.median_ms > 0.0 && report.p99_ms >= report.median_ms);
    }
}
