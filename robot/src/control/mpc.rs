//! Linear MPC of the ground reaction forces (MIT Cheetah 3 convex MPC, Di Carlo et al. 2018) with
//! exact second-order friction cones, solved by clarabel in the sparse formulation.
//!
//! The problem and the `DefaultSolver` are built once in [`Mpc::new`]; each [`Mpc::solve`]
//! rewrites the constraint values, `b` and `q` in place (same sparsity for every yaw and contact
//! schedule, see [`mpc_problem`](super::mpc_problem)) and solves. Measured on the team's VM: the
//! setup costs about 0.3 ms, an update a few microseconds.
//!
//! Clarabel settings, and why (see `shared/notes/clarabel-mpc.md`):
//! - `iterative_refinement_enable = false`: refinement was ~45 % of the solve time; forces moved
//!   by 0.06 N without it;
//! - `tol_gap_abs = tol_gap_rel = 1e-6` ([`MpcConfig::gap_tolerance`]): 11 instead of 13
//!   iterations, total normal force within 1 N;
//! - `presolve_enable = false`, `input_sparse_dropzeros = false`: in-place updates need the
//!   structure the solver was built with, explicit zeros included;
//! - `verbose = false`; everything else at clarabel's defaults (equilibration on, computed once
//!   from the build-time data and reused).

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus};
use foothold_protocol::Leg;
use nalgebra::Vector3;

use super::fallback::StaticBalance;
use super::mpc_config::{MpcConfig, MpcError};
use super::mpc_problem::{QpLayout, SWING_RELAXATION_N, StampedMatrix};
use super::srb_model::{
    GRAVITY, RPY, STATE_DIM, SrbBody, SrbState, StateVector, StepRows, world_inertia_inverse,
};

/// One MPC request.
#[derive(Clone, Copy, Debug)]
pub struct MpcInput<'a> {
    /// The body now.
    pub state: &'a SrbState,
    /// Desired body state at `t + (k + 1) dt`, `k` in `0..horizon`. Its yaw is also the yaw the
    /// model is linearised about at step `k + 1` (yaws are unwrapped to follow the current one).
    pub reference: &'a [SrbState],
    /// Each foot's position relative to the CoM, world axes, now, m. Feet are assumed fixed in
    /// the world over the horizon, the CoM following the reference; for a leg in swing now, pass
    /// its planned foothold.
    pub foot_from_com_in_world_m: [Vector3<f64>; 4],
    /// Stance flags per step: `contact_schedule[k][leg]` holds over `[t + k dt, t + (k+1) dt)`.
    pub contact_schedule: &'a [[bool; 4]],
    /// Friction coefficient of the exact cones, `||(fx, fy)|| <= mu fz` (positive).
    pub mu: f64,
}

/// Why the output is the static-balance fallback rather than the MPC solution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FallbackReason {
    /// Clarabel stopped without a solution (infeasible, iteration limit, numerical error...).
    Solver(SolverStatus),
    /// Clarabel refused the in-place data update.
    UpdateRejected,
    /// The solver reported success but a force was not finite.
    NonFiniteSolution,
}

/// How the forces were obtained: like clarabel's `SolverStatus`, a status and not an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MpcStatus {
    /// Solved to the configured tolerances.
    Solved,
    /// Solved to clarabel's reduced tolerances: usable.
    AlmostSolved,
    /// The solve failed: the forces are [`StaticBalance`] forces for the current stance.
    Fallback(FallbackReason),
}

impl MpcStatus {
    /// True for [`MpcStatus::Fallback`].
    pub fn is_fallback(&self) -> bool {
        matches!(self, MpcStatus::Fallback(_))
    }
}

/// The MPC's answer for the current step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpcOutput {
    /// Ground reaction force on each foot (ground on robot), world axes, N, for step 0.
    /// Exactly zero for legs in swing at step 0.
    pub forces_in_world_n: [Vector3<f64>; 4],
    /// How they were obtained.
    pub status: MpcStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Wall time of the whole call (updates and solve), s.
    pub solve_time_s: f64,
}

impl MpcOutput {
    /// Force on one leg, world, N.
    pub fn force(&self, leg: Leg) -> Vector3<f64> {
        self.forces_in_world_n[leg.index()]
    }
}

/// The linear MPC, its QP and its solver, built once.
pub struct Mpc {
    config: MpcConfig,
    body: SrbBody,
    layout: QpLayout,
    stamped: StampedMatrix,
    solver: DefaultSolver<f64>,
    a_values: Vec<f64>,
    b: Vec<f64>,
    q: Vec<f64>,
    models: Vec<StepRows>,
    fallback: StaticBalance,
    /// Diagonal of `Q` for one state, `[rpy, p, w, v, g]`.
    state_weights: [f64; STATE_DIM],
}

impl Mpc {
    /// Validate the settings and the body, build the QP and the solver.
    pub fn new(config: MpcConfig, body: SrbBody) -> Result<Mpc, MpcError> {
        config.validate()?;
        if !body.is_valid() {
            return Err(MpcError::InvalidBody {
                mass_kg: body.mass_kg,
            });
        }
        let layout = QpLayout { n: config.horizon };
        let w = &config.weights;
        let mut state_weights = [0.0; STATE_DIM];
        state_weights[0..3].copy_from_slice(&w.rpy);
        state_weights[3..6].copy_from_slice(&w.position);
        state_weights[6..9].copy_from_slice(&w.angular_velocity);
        state_weights[9..12].copy_from_slice(&w.linear_velocity);

        // Build-time data only sets the sparsity and clarabel's equilibration: representative
        // values (a yawed model, feet at a typical stance, every leg in stance) so that no row or
        // column is scaled from all zeros.
        let build_yaw = 0.3;
        let build_feet = [
            Vector3::new(0.2, 0.15, -0.35),
            Vector3::new(0.2, -0.15, -0.35),
            Vector3::new(-0.2, 0.15, -0.35),
            Vector3::new(-0.2, -0.15, -0.35),
        ];
        let inverse = world_inertia_inverse(&body.inertia_in_body_kgm2, build_yaw).ok_or(
            MpcError::InvalidBody {
                mass_kg: body.mass_kg,
            },
        )?;
        let model = StepRows::new(body.mass_kg, &inverse, build_yaw, &build_feet, config.dt_s);
        let models = vec![model; layout.n];
        let all_stance = vec![[true; 4]; layout.n];
        let stamped = StampedMatrix::build(&layout, &models, &all_stance, 0.5);

        let n_vars = layout.variables();
        let mut p_diagonal = vec![0.0; n_vars];
        for k in 1..=layout.n {
            let factor = if k == layout.n {
                w.terminal_factor
            } else {
                1.0
            };
            for (i, weight) in state_weights.iter().enumerate() {
                p_diagonal[layout.x(k, i)] = weight * factor;
            }
        }
        for k in 0..layout.n {
            for j in 0..12 {
                p_diagonal[layout.u(k, j)] = w.force;
            }
        }
        let p = CscMatrix::new(
            n_vars,
            n_vars,
            (0..=n_vars).collect(),
            (0..n_vars).collect(),
            p_diagonal,
        );
        let q = vec![0.0; n_vars];
        let mut b = vec![0.0; layout.rows()];
        for k in 0..layout.n {
            for leg in 0..4 {
                b[layout.bound_row(k, leg, false)] = SWING_RELAXATION_N;
                b[layout.bound_row(k, leg, true)] = SWING_RELAXATION_N;
                b[layout.cone_row(k, leg, 0)] = SWING_RELAXATION_N;
            }
        }
        let settings = DefaultSettings {
            verbose: false,
            max_iter: config.max_iterations,
            tol_gap_abs: config.gap_tolerance,
            tol_gap_rel: config.gap_tolerance,
            iterative_refinement_enable: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            ..DefaultSettings::default()
        };
        let solver = DefaultSolver::new(&p, &q, &stamped.matrix, &b, &layout.cones(), settings)
            .map_err(|e| MpcError::SolverSetup(e.to_string()))?;
        if !solver.is_data_update_allowed() {
            return Err(MpcError::SolverSetup(
                "clarabel does not allow in-place updates for this problem".to_owned(),
            ));
        }
        let a_values = stamped.matrix.nzval.clone();
        Ok(Mpc {
            fallback: StaticBalance {
                mass_kg: body.mass_kg,
                gravity_mps2: config.gravity_mps2,
                fz_min_n: config.fz_min_n,
                fz_max_n: config.fz_max_n,
            },
            config,
            body,
            layout,
            stamped,
            solver,
            a_values,
            b,
            q,
            models,
            state_weights,
        })
    }

    /// The settings it was built with.
    pub fn config(&self) -> &MpcConfig {
        &self.config
    }

    /// The rigid body it plans for.
    pub fn body(&self) -> &SrbBody {
        &self.body
    }

    /// The fallback used when a solve fails (also usable on its own).
    pub fn fallback(&self) -> &StaticBalance {
        &self.fallback
    }

    /// Plan the forces. `Err` only for a malformed request (lengths, NaN, `mu <= 0`); a failed
    /// solve returns the static-balance forces with [`MpcStatus::Fallback`].
    pub fn solve(&mut self, input: &MpcInput<'_>) -> Result<MpcOutput, MpcError> {
        let started = Instant::now();
        self.check(input)?;
        self.fill(input);
        let updated = self
            .solver
            .update_A(&self.a_values)
            .and_then(|()| self.solver.update_b(&self.b))
            .and_then(|()| self.solver.update_q(&self.q));
        let fallback_now = |reason| {
            (
                self.fallback
                    .forces(&input.foot_from_com_in_world_m, &input.contact_schedule[0]),
                MpcStatus::Fallback(reason),
            )
        };
        let (forces_in_world_n, status, iterations) = if updated.is_err() {
            let (f, s) = fallback_now(FallbackReason::UpdateRejected);
            (f, s, 0)
        } else {
            self.solver.solve();
            let solution = &self.solver.solution;
            let iterations = solution.iterations;
            let status = match solution.status {
                SolverStatus::Solved => Ok(MpcStatus::Solved),
                SolverStatus::AlmostSolved => Ok(MpcStatus::AlmostSolved),
                other => Err(FallbackReason::Solver(other)),
            };
            let stance = input.contact_schedule[0];
            let forces: [Vector3<f64>; 4] = std::array::from_fn(|leg| {
                if !stance[leg] {
                    return Vector3::zeros();
                }
                let at = |axis| solution.x[self.layout.u(0, 3 * leg + axis)];
                Vector3::new(at(0), at(1), at(2))
            });
            let finite = forces.iter().all(|f| f.iter().all(|v| v.is_finite()));
            match status {
                Ok(s) if finite => (forces, s, iterations),
                Ok(_) => {
                    let (f, s) = fallback_now(FallbackReason::NonFiniteSolution);
                    (f, s, iterations)
                }
                Err(reason) => {
                    let (f, s) = fallback_now(reason);
                    (f, s, iterations)
                }
            }
        };
        Ok(MpcOutput {
            forces_in_world_n,
            status,
            iterations,
            solve_time_s: started.elapsed().as_secs_f64(),
        })
    }

    /// The predicted state at step `k` in `1..=horizon` of the last solve (meaningless after a
    /// fallback); `None` outside the horizon.
    pub fn predicted_state(&self, k: usize) -> Option<SrbState> {
        if k == 0 || k > self.layout.n {
            return None;
        }
        let x = &self.solver.solution.x;
        let vector = StateVector::from_fn(|i, _| x[self.layout.x(k, i)]);
        Some(SrbState::from_vector(&vector))
    }

    fn check(&self, input: &MpcInput<'_>) -> Result<(), MpcError> {
        let n = self.layout.n;
        if input.reference.len() != n {
            return Err(MpcError::HorizonMismatch {
                what: "reference",
                expected: n,
                found: input.reference.len(),
            });
        }
        if input.contact_schedule.len() != n {
            return Err(MpcError::HorizonMismatch {
                what: "contact_schedule",
                expected: n,
                found: input.contact_schedule.len(),
            });
        }
        if !(input.mu.is_finite() && input.mu > 0.0) {
            return Err(MpcError::InvalidFriction(input.mu));
        }
        if !input.state.is_finite() {
            return Err(MpcError::NonFiniteInput("state"));
        }
        if !input.reference.iter().all(SrbState::is_finite) {
            return Err(MpcError::NonFiniteInput("reference"));
        }
        let feet_finite = input
            .foot_from_com_in_world_m
            .iter()
            .all(|f| f.iter().all(|v| v.is_finite()));
        if !feet_finite {
            return Err(MpcError::NonFiniteInput("foot_from_com_in_world_m"));
        }
        Ok(())
    }

    /// Models per step, then `A` values, `b` and `q`, all in the preallocated buffers.
    fn fill(&mut self, input: &MpcInput<'_>) {
        let n = self.layout.n;
        let g = self.config.gravity_mps2;
        let dt = self.config.dt_s;
        let com_now = input.state.com_in_world_m;
        let mut yaw = input.state.rpy_rad.z;
        let mut com = com_now;
        for k in 0..n {
            if k > 0 {
                let reference = &input.reference[k - 1];
                yaw = unwrap_near(reference.rpy_rad.z, yaw);
                com = reference.com_in_world_m;
            }
            let shift = com - com_now;
            let feet = input.foot_from_com_in_world_m.map(|r| r - shift);
            // Validated SPD in `new`, so the inverse exists; identity is a never-taken guard.
            let inverse = world_inertia_inverse(&self.body.inertia_in_body_kgm2, yaw)
                .unwrap_or_else(nalgebra::Matrix3::identity);
            self.models[k] = StepRows::new(self.body.mass_kg, &inverse, yaw, &feet, dt);
        }
        self.stamped.refill(
            &mut self.a_values,
            &self.layout,
            &self.models,
            input.contact_schedule,
            input.mu,
        );

        // b: x_0 enters the first dynamics rows (`e x_1 - g u_0 = f x_0`); bounds and cones by
        // contact.
        self.b.fill(0.0);
        let x0 = input.state.to_vector(g);
        let first = self.models[0].f * x0;
        for i in 0..STATE_DIM {
            self.b[self.layout.dynamics_row(0, i)] = first[i];
        }
        for (k, contacts) in input.contact_schedule.iter().enumerate() {
            for (leg, &in_stance) in contacts.iter().enumerate() {
                let (lower, upper, cone) = if in_stance {
                    (-self.config.fz_min_n, self.config.fz_max_n, 0.0)
                } else {
                    (SWING_RELAXATION_N, SWING_RELAXATION_N, SWING_RELAXATION_N)
                };
                self.b[self.layout.bound_row(k, leg, false)] = lower;
                self.b[self.layout.bound_row(k, leg, true)] = upper;
                self.b[self.layout.cone_row(k, leg, 0)] = cone;
            }
        }

        // q = -Q x_ref (P = Q is fixed); reference yaws unwrapped like the linearisation's.
        let mut yaw = input.state.rpy_rad.z;
        for k in 1..=n {
            let mut x_ref = input.reference[k - 1].to_vector(g);
            yaw = unwrap_near(x_ref[RPY + 2], yaw);
            x_ref[RPY + 2] = yaw;
            x_ref[GRAVITY] = 0.0;
            let factor = if k == n {
                self.config.weights.terminal_factor
            } else {
                1.0
            };
            for i in 0..STATE_DIM {
                self.q[self.layout.x(k, i)] = -self.state_weights[i] * factor * x_ref[i];
            }
        }
    }
}

/// `angle_rad` plus the multiple of 2 pi that brings it nearest to `near_rad`.
fn unwrap_near(angle_rad: f64, near_rad: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    near_rad + (angle_rad - near_rad + std::f64::consts::PI).rem_euclid(tau) - std::f64::consts::PI
}
