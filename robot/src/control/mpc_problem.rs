//! The MPC as a sparse conic QP for clarabel: where each variable and row lives, and the one
//! routine that writes the constraint matrix, used both to build its sparsity and to refill it.
//!
//! Variables `z = [x_1 .. x_N, u_0 .. u_{N-1}]` (13 N + 12 N). Clarabel form: `A z + s = b`,
//! `s` in the cones, minimise `z^T P z / 2 + q^T z`. Rows, per step `k` of the horizon:
//! - zero cone, dynamics (13): `e x_{k+1} - f x_k - g_k u_k = 0` (`b = f x_0` at `k = 0`), the
//!   exact discretisation in its sparse form ([`StepRows`]);
//! - non-negative cone (8): `fz - fz_min >= 0`, `fz_max - fz >= 0` for stance;
//! - second-order cones (4 x 3): `(mu fz + s_leg, fx, fy)` with `s_leg = 0` in stance, the exact
//!   Coulomb cone `||(fx, fy)|| <= mu fz`.
//!
//! Contact changes keep the sparsity, so the solver is updated in place instead of rebuilt
//! (about 0.3 ms saved per tick): a swing leg's columns of `g_k` are explicitly stored zeros, so
//! its force does not act on the body (the same as a zero force in the model), and its bounds and
//! cone are relaxed through `b` only (`fz >= -1 N`, `fz <= 1 N`, `s_leg = 1 N`). The force weight
//! `R` then drives that decoupled force to 0, strictly inside the relaxed set (an interior-point
//! method needs an interior); the MPC reports swing forces as exactly 0. This replaces the
//! selector-row trick of `clarabel-mpc.md` (12 N more equality rows) with no extra rows.

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;

use super::srb_model::{INPUT_DIM, STATE_DIM, StepRows, e_pattern, f_pattern, g_pattern};

/// How far swing-leg bounds and cones are relaxed, N: the decoupled swing force settles at 0,
/// strictly inside them (interior-point methods need an interior).
pub(crate) const SWING_RELAXATION_N: f64 = 1.0;

/// Rows per step in each block.
const DYNAMICS_ROWS: usize = STATE_DIM;
const BOUND_ROWS: usize = 8;
const CONE_ROWS: usize = 12;

/// Index arithmetic of the QP for a horizon `n`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct QpLayout {
    pub(crate) n: usize,
}

impl QpLayout {
    pub(crate) fn variables(&self) -> usize {
        (STATE_DIM + INPUT_DIM) * self.n
    }

    pub(crate) fn rows(&self) -> usize {
        (DYNAMICS_ROWS + BOUND_ROWS + CONE_ROWS) * self.n
    }

    /// State `i` of `x_k`, `k` in `1..=n`.
    pub(crate) fn x(&self, k: usize, i: usize) -> usize {
        (k - 1) * STATE_DIM + i
    }

    /// Force component `j` (`3 leg + axis`) of `u_k`, `k` in `0..n`.
    pub(crate) fn u(&self, k: usize, j: usize) -> usize {
        STATE_DIM * self.n + INPUT_DIM * k + j
    }

    pub(crate) fn dynamics_row(&self, k: usize, i: usize) -> usize {
        DYNAMICS_ROWS * k + i
    }

    fn bounds_start(&self) -> usize {
        DYNAMICS_ROWS * self.n
    }

    /// Lower (`upper = false`) or upper normal-force bound row of a leg.
    pub(crate) fn bound_row(&self, k: usize, leg: usize, upper: bool) -> usize {
        self.bounds_start() + BOUND_ROWS * k + 2 * leg + usize::from(upper)
    }

    fn cones_start(&self) -> usize {
        self.bounds_start() + BOUND_ROWS * self.n
    }

    /// Row `c` (0: `mu fz`, 1: `fx`, 2: `fy`) of a leg's friction cone.
    pub(crate) fn cone_row(&self, k: usize, leg: usize, c: usize) -> usize {
        self.cones_start() + CONE_ROWS * k + 3 * leg + c
    }

    /// The cones, in row order.
    pub(crate) fn cones(&self) -> Vec<SupportedConeT<f64>> {
        let mut cones = vec![
            SupportedConeT::ZeroConeT(DYNAMICS_ROWS * self.n),
            SupportedConeT::NonnegativeConeT(BOUND_ROWS * self.n),
        ];
        cones.extend((0..4 * self.n).map(|_| SupportedConeT::SecondOrderConeT(3)));
        cones
    }
}

/// Write every entry of the constraint matrix, in a fixed order, through `emit(row, col, value)`.
/// The same entries are written whatever the values (zeros included), so the sparsity never
/// changes. `models[k]` is step `k`'s discrete model, `stance[k]` its contact flags.
pub(crate) fn stamp_constraints(
    layout: &QpLayout,
    models: &[StepRows],
    stance: &[[bool; 4]],
    mu: f64,
    emit: &mut impl FnMut(usize, usize, f64),
) {
    for (k, (model, contacts)) in models.iter().zip(stance.iter()).enumerate() {
        for (r, c) in e_pattern() {
            emit(
                layout.dynamics_row(k, r),
                layout.x(k + 1, c),
                model.e[(r, c)],
            );
        }
        if k >= 1 {
            for (r, c) in f_pattern() {
                emit(layout.dynamics_row(k, r), layout.x(k, c), -model.f[(r, c)]);
            }
        }
        for (r, c) in g_pattern() {
            // A swing leg's columns are stored zeros: its force does not act on the body.
            let on = if contacts[c / 3] { 1.0 } else { 0.0 };
            emit(
                layout.dynamics_row(k, r),
                layout.u(k, c),
                -on * model.g[(r, c)],
            );
        }
        for leg in 0..4 {
            let fx = layout.u(k, 3 * leg);
            let fy = fx + 1;
            let fz = fx + 2;
            emit(layout.bound_row(k, leg, false), fz, -1.0);
            emit(layout.bound_row(k, leg, true), fz, 1.0);
            emit(layout.cone_row(k, leg, 0), fz, -mu);
            emit(layout.cone_row(k, leg, 1), fx, -1.0);
            emit(layout.cone_row(k, leg, 2), fy, -1.0);
        }
    }
}

/// The constraint matrix, built once, and the map from each stamped entry to its slot in the
/// matrix's value array, for refilling it in place.
pub(crate) struct StampedMatrix {
    pub(crate) matrix: CscMatrix<f64>,
    pub(crate) slots: Vec<usize>,
}

impl StampedMatrix {
    /// Build the CSC matrix (keeping explicit zeros) from one stamping pass.
    pub(crate) fn build(
        layout: &QpLayout,
        models: &[StepRows],
        stance: &[[bool; 4]],
        mu: f64,
    ) -> StampedMatrix {
        let mut rows = Vec::new();
        let mut cols = Vec::new();
        let mut values = Vec::new();
        stamp_constraints(layout, models, stance, mu, &mut |r, c, v| {
            rows.push(r);
            cols.push(c);
            values.push(v);
        });
        let matrix = CscMatrix::new_from_triplets(
            layout.rows(),
            layout.variables(),
            rows.clone(),
            cols.clone(),
            values,
        );
        let slots = rows
            .iter()
            .zip(cols.iter())
            .map(|(&r, &c)| {
                let start = matrix.colptr[c];
                let column = &matrix.rowval[start..matrix.colptr[c + 1]];
                // Every stamped entry is in its column: new_from_triplets keeps them all.
                start + column.binary_search(&r).unwrap_or(0)
            })
            .collect();
        StampedMatrix { matrix, slots }
    }

    /// Refill `values` (laid out like `matrix.nzval`) from a stamping pass; no allocation.
    pub(crate) fn refill(
        &self,
        values: &mut [f64],
        layout: &QpLayout,
        models: &[StepRows],
        stance: &[[bool; 4]],
        mu: f64,
    ) {
        values.fill(0.0);
        let mut t = 0;
        stamp_constraints(layout, models, stance, mu, &mut |_, _, v| {
            values[self.slots[t]] += v;
            t += 1;
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn every_entry_has_its_own_slot_and_refill_reproduces_the_build() {
        let layout = QpLayout { n: 3 };
        let feet = [Vector3::new(0.2, 0.15, -0.35); 4];
        let inv = Matrix3::identity();
        let models: Vec<StepRows> = (0..3)
            .map(|k| StepRows::new(18.0, &inv, 0.2 * k as f64, &feet, 0.03))
            .collect();
        let stance = [[true, false, true, true]; 3];
        let stamped = StampedMatrix::build(&layout, &models, &stance, 0.4);
        let mut slots = stamped.slots.clone();
        slots.sort_unstable();
        slots.dedup();
        assert_eq!(slots.len(), stamped.slots.len(), "duplicate entries");
        assert_eq!(slots.len(), stamped.matrix.nzval.len());
        let mut values = vec![0.0; stamped.matrix.nzval.len()];
        stamped.refill(&mut values, &layout, &models, &stance, 0.4);
        assert_eq!(values, stamped.matrix.nzval);
        let total: usize = layout
            .cones()
            .iter()
            .map(|c| match c {
                SupportedConeT::ZeroConeT(n)
                | SupportedConeT::NonnegativeConeT(n)
                | SupportedConeT::SecondOrderConeT(n) => *n,
                _ => 0,
            })
            .sum();
        assert_eq!(total, layout.rows());
    }
}
