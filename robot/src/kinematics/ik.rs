//! Inverse kinematics of one leg (damped least squares / Levenberg-Marquardt on the generic
//! chain, within joint limits) and the reachability check the footstep planner uses.

use nalgebra::{Matrix3, Vector3};

use super::leg::LegKinematics;

/// Settings of [`LegKinematics::inverse_kinematics`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkConfig {
    /// Foot position error accepted as a solution, m. Default 1e-6.
    pub tolerance_m: f64,
    /// Most Newton steps per seed. Default 50.
    pub max_iterations: u32,
    /// Starting damping of the least-squares step, m (the lambda in `J^T (J J^T + lambda^2 I)^-1`).
    /// Default 1e-3.
    pub initial_damping_m: f64,
    /// Largest joint step per iteration (norm), rad. Default 0.5.
    pub max_step_rad: f64,
    /// When the seed, the nominal configuration and the middle of the range all fail, also start
    /// from poses of a 7 x 9 x 6 grid over the joint ranges: for each of the 7 hip ab/adduction
    /// values, the pose whose foot is nearest the target (up to ~0.1 ms, only on failure; finds
    /// unusual poses such as a foot above the hip or a leg stretched forwards). Default true.
    pub global_search: bool,
}

impl Default for IkConfig {
    fn default() -> Self {
        IkConfig {
            tolerance_m: 1e-6,
            max_iterations: 50,
            initial_damping_m: 1e-3,
            max_step_rad: 0.5,
            global_search: true,
        }
    }
}

/// Outcome of an inverse-kinematics solve: a status, not an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IkStatus {
    /// The foot reaches the target within the tolerance, inside the joint limits.
    Converged,
    /// No seed reached the target: `q` is the closest configuration found, inside the limits.
    Unreachable,
    /// The target was not finite; `q` is the seed clamped into the limits.
    InvalidTarget,
}

/// Joint angles for a foot target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkSolution {
    /// Joint angles `[haa, hfe, kfe]`, rad, inside the limits.
    pub q: [f64; 3],
    /// Whether the target was reached.
    pub status: IkStatus,
    /// Distance from the foot at `q` to the target, m.
    pub residual_m: f64,
    /// Newton steps taken over all seeds tried.
    pub iterations: u32,
}

impl IkSolution {
    /// True when the target was reached.
    pub fn is_converged(&self) -> bool {
        self.status == IkStatus::Converged
    }
}

/// How well a leg reaches a foothold: what the planner's kinematic score needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reachability {
    /// The foot can be placed there within the IK tolerance and the joint limits.
    pub reachable: bool,
    /// Distance of the closest reachable foot position, m.
    pub residual_m: f64,
    /// Smallest distance of any joint to its limit at the solution, rad (larger is better).
    pub min_limit_margin_rad: f64,
    /// The joint angles found, rad.
    pub q: [f64; 3],
}

/// Extra seeds of the global search: one per hip ab/adduction value of the grid.
const GLOBAL_SEEDS: usize = 7;
/// Grid of the global search, points per joint (haa, hfe, kfe): 378 forward kinematics.
const GLOBAL_GRID: [usize; 3] = [GLOBAL_SEEDS, 9, 6];
/// Slack on the sampled reach before a target counts as out of reach, m.
const REACH_MARGIN_M: f64 = 0.01;
/// Grid size per joint for the nominal-configuration search.
const NOMINAL_GRID: usize = 41;
/// Nominal foot depth below the hip flexion joint, as a fraction of thigh + shank length.
const NOMINAL_DEPTH_FRACTION: f64 = 0.78;

impl LegKinematics {
    /// Joint angles placing the foot at `foot_in_body` (m), starting from `seed` (rad), then from
    /// the leg's nominal configuration and the middle of its range if that fails.
    /// Allocation-free; typically a few microseconds.
    pub fn inverse_kinematics(
        &self,
        foot_in_body: &Vector3<f64>,
        seed: &[f64; 3],
        config: &IkConfig,
    ) -> IkSolution {
        let seed = if seed.iter().all(|v| v.is_finite()) {
            self.clamp_to_limits(seed)
        } else {
            self.nominal_q
        };
        if !foot_in_body.iter().all(|v| v.is_finite()) {
            return IkSolution {
                q: seed,
                status: IkStatus::InvalidTarget,
                residual_m: f64::INFINITY,
                iterations: 0,
            };
        }
        let limits = self.joint_limits();
        let finite_span = |i: usize| {
            let lo = limits[i].lower_rad.max(-std::f64::consts::PI);
            let hi = limits[i].upper_rad.min(std::f64::consts::PI);
            (lo, hi)
        };
        let at = |i: usize, fraction: f64| {
            let (lo, hi) = finite_span(i);
            lo + (hi - lo) * fraction
        };
        let mid = [at(0, 0.5), at(1, 0.5), at(2, 0.5)];
        let mut seeds = [[0.0; 3]; 3 + GLOBAL_SEEDS];
        seeds[0] = seed;
        seeds[1] = self.nominal_q;
        seeds[2] = mid;
        let mut n_seeds = 3;
        let mut global_started = false;
        let mut best = IkSolution {
            q: seed,
            status: IkStatus::Unreachable,
            residual_m: f64::INFINITY,
            iterations: 0,
        };
        let mut iterations = 0;
        let in_reach =
            (foot_in_body - self.hip_in_body()).norm() <= self.max_reach_m + REACH_MARGIN_M;
        let mut next = 0;
        while next < n_seeds {
            let (q, residual_m, used) =
                self.levenberg_marquardt(foot_in_body, &seeds[next], config);
            next += 1;
            iterations += used;
            if residual_m < best.residual_m {
                best.q = q;
                best.residual_m = residual_m;
            }
            if residual_m <= config.tolerance_m {
                best.status = IkStatus::Converged;
                break;
            }
            if next == n_seeds && config.global_search && in_reach && !global_started {
                global_started = true;
                for grid_seed in self.nearest_grid_poses(foot_in_body, &at) {
                    seeds[n_seeds] = grid_seed;
                    n_seeds += 1;
                }
            }
        }
        best.iterations = iterations;
        best
    }

    /// Whether (and how comfortably) the foot can be placed at `foot_in_body`, m.
    ///
    /// Targets beyond the leg's reach (distance from the hip, see
    /// [`LegKinematics::max_reach_m`]) are rejected without iterating, so scoring many far
    /// candidates stays cheap.
    pub fn reachability(&self, foot_in_body: &Vector3<f64>, config: &IkConfig) -> Reachability {
        let distance = (foot_in_body - self.hip_in_body()).norm();
        if !distance.is_finite() || distance > self.max_reach_m + REACH_MARGIN_M {
            return Reachability {
                reachable: false,
                residual_m: if distance.is_finite() {
                    distance - self.max_reach_m
                } else {
                    f64::INFINITY
                },
                min_limit_margin_rad: f64::NEG_INFINITY,
                q: self.nominal_q,
            };
        }
        let solution = self.inverse_kinematics(foot_in_body, &self.nominal_q, config);
        let limits = self.joint_limits();
        let min_limit_margin_rad = (0..3)
            .map(|i| limits[i].margin_rad(solution.q[i]))
            .fold(f64::INFINITY, f64::min);
        Reachability {
            reachable: solution.is_converged(),
            residual_m: solution.residual_m,
            min_limit_margin_rad,
            q: solution.q,
        }
    }

    /// Projected Levenberg-Marquardt from one start: returns (q, residual, iterations).
    fn levenberg_marquardt(
        &self,
        target: &Vector3<f64>,
        start: &[f64; 3],
        config: &IkConfig,
    ) -> ([f64; 3], f64, u32) {
        let mut q = self.clamp_to_limits(start);
        let (foot, mut jacobian) = self.foot_and_jacobian(&q);
        let mut error = target - foot;
        let mut residual = error.norm();
        let mut damping = config.initial_damping_m.max(1e-9);
        let mut iterations = 0;
        while iterations < config.max_iterations && residual > config.tolerance_m {
            iterations += 1;
            let normal = jacobian * jacobian.transpose() + Matrix3::identity() * damping * damping;
            let Some(cholesky) = normal.cholesky() else {
                damping *= 10.0;
                continue;
            };
            let mut step = jacobian.transpose() * cholesky.solve(&error);
            let step_norm = step.norm();
            if step_norm > config.max_step_rad {
                step *= config.max_step_rad / step_norm;
            }
            let trial = self.clamp_to_limits(&[q[0] + step[0], q[1] + step[1], q[2] + step[2]]);
            let (trial_foot, trial_jacobian) = self.foot_and_jacobian(&trial);
            let trial_error = target - trial_foot;
            let trial_residual = trial_error.norm();
            if trial_residual < residual {
                q = trial;
                jacobian = trial_jacobian;
                error = trial_error;
                residual = trial_residual;
                damping = (damping * 0.3).max(1e-9);
            } else {
                damping *= 4.0;
                // Damping this large means no step helps: a local minimum (out of reach or
                // pinned at a limit).
                if damping > 1e3 {
                    break;
                }
            }
        }
        (q, residual, iterations)
    }

    /// For each hip ab/adduction value of the [`GLOBAL_GRID`], the grid pose whose foot lies
    /// nearest `target` (one seed per value keeps the seeds spread over both "branches" of the
    /// hip); `at(joint, fraction)` maps a fraction of a joint's range to an angle.
    fn nearest_grid_poses(
        &self,
        target: &Vector3<f64>,
        at: &impl Fn(usize, f64) -> f64,
    ) -> [[f64; 3]; GLOBAL_SEEDS] {
        let fraction = |i: usize, n: usize| (i as f64 + 0.5) / n as f64;
        std::array::from_fn(|a| {
            let mut nearest = (f64::INFINITY, [0.0; 3]);
            for b in 0..GLOBAL_GRID[1] {
                for c in 0..GLOBAL_GRID[2] {
                    let q = [
                        at(0, fraction(a, GLOBAL_SEEDS)),
                        at(1, fraction(b, GLOBAL_GRID[1])),
                        at(2, fraction(c, GLOBAL_GRID[2])),
                    ];
                    let distance = (self.foot_in_body(&q) - target).norm();
                    if distance < nearest.0 {
                        nearest = (distance, q);
                    }
                }
            }
            nearest.1
        })
    }

    /// A bent-knee configuration with the foot below the hip flexion joint: the best point of a
    /// grid over hip flexion and knee (hip ab/adduction at 0, clamped), refined by IK; and the
    /// largest hip-to-foot distance over that grid (the hip ab/adduction axis passes through the
    /// hip, so it does not change the distance).
    pub(crate) fn find_nominal_q(&self) -> ([f64; 3], f64) {
        let origins = self.joint_origins_in_body(&[0.0; 3]);
        let foot_straight = self.foot_in_body(&[0.0; 3]);
        let hfe_origin = origins[1];
        let thigh_m = (origins[2] - origins[1]).norm();
        let shank_m = (foot_straight - origins[2]).norm();
        let target = hfe_origin
            + Vector3::new(0.0, 0.0, -NOMINAL_DEPTH_FRACTION * (thigh_m + shank_m))
            + Vector3::new(0.0, foot_straight.y - hfe_origin.y, 0.0);
        let limits = self.joint_limits();
        let span = |i: usize| {
            let lo = limits[i].lower_rad.max(-std::f64::consts::PI);
            let hi = limits[i].upper_rad.min(std::f64::consts::PI);
            (lo, hi)
        };
        let haa = limits[0].clamp(0.0);
        let (hfe_lo, hfe_hi) = span(1);
        let (kfe_lo, kfe_hi) = span(2);
        let mut best = (f64::INFINITY, self.clamp_to_limits(&[0.0; 3]));
        let hip = self.hip_in_body();
        let mut max_reach_m: f64 = 0.0;
        for a in 0..NOMINAL_GRID {
            let hfe = hfe_lo + (hfe_hi - hfe_lo) * a as f64 / (NOMINAL_GRID - 1) as f64;
            for b in 0..NOMINAL_GRID {
                let kfe = kfe_lo + (kfe_hi - kfe_lo) * b as f64 / (NOMINAL_GRID - 1) as f64;
                let q = [haa, hfe, kfe];
                let foot = self.foot_in_body(&q);
                max_reach_m = max_reach_m.max((foot - hip).norm());
                let distance = (foot - target).norm();
                if distance < best.0 {
                    best = (distance, q);
                }
            }
        }
        let config = IkConfig::default();
        let (q, _, _) = self.levenberg_marquardt(&target, &best.1, &config);
        (q, max_reach_m)
    }
}
