//! The safe force distribution used when the MPC's solve fails: the weight shared over the stance
//! feet so that the body is in static balance, as far as the bounds allow.

use nalgebra::{Matrix3, Vector3};

/// Static balance of a body of weight `m g` on its stance feet: normal forces only (always inside
/// every friction cone), `sum fz = m g` and no moment about the CoM, least squares when the feet
/// cannot balance exactly, then clipped into `[fz_min, fz_max]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticBalance {
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Gravitational acceleration, m/s^2.
    pub gravity_mps2: f64,
    /// Smallest normal force on a stance foot, N.
    pub fz_min_n: f64,
    /// Largest normal force on a stance foot, N.
    pub fz_max_n: f64,
}

impl StaticBalance {
    /// Forces on the feet in world, N, for feet at `foot_from_com_in_world_m` (m) and the stance
    /// flags. Swing legs and non-finite foot positions get zero force.
    ///
    /// With `n` stance feet at `(x_i, y_i)` relative to the CoM, the normal forces solve
    /// `[1 .. 1; y_1 .. y_n; x_1 .. x_n] fz = [m g; 0; 0]` (force, roll moment, pitch moment) in
    /// the minimum-norm least-squares sense (regularised, so two feet or collinear feet still give
    /// an answer), then are clipped into the bounds and rescaled towards `m g` twice.
    pub fn forces(
        &self,
        foot_from_com_in_world_m: &[Vector3<f64>; 4],
        stance: &[bool; 4],
    ) -> [Vector3<f64>; 4] {
        let mut out = [Vector3::zeros(); 4];
        let usable: [bool; 4] = std::array::from_fn(|i| {
            stance[i] && foot_from_com_in_world_m[i].iter().all(|v| v.is_finite())
        });
        let count = usable.iter().filter(|s| **s).count();
        let weight_n = self.mass_kg * self.gravity_mps2;
        if count == 0 || !weight_n.is_finite() || weight_n <= 0.0 {
            return out;
        }
        // Rows of A (3 x n) are [1, y_i, x_i]; A A^T is 3 x 3.
        let mut aat = Matrix3::zeros();
        for i in (0..4).filter(|&i| usable[i]) {
            let r = foot_from_com_in_world_m[i];
            let column = Vector3::new(1.0, r.y, r.x);
            aat += column * column.transpose();
        }
        let regularisation = 1e-9 * (1.0 + aat.trace());
        aat += Matrix3::identity() * regularisation;
        let rhs = Vector3::new(weight_n, 0.0, 0.0);
        let multipliers = aat
            .cholesky()
            .map(|c| c.solve(&rhs))
            .unwrap_or_else(|| Vector3::new(weight_n / count as f64, 0.0, 0.0));
        let mut fz = [0.0; 4];
        for i in (0..4).filter(|&i| usable[i]) {
            let r = foot_from_com_in_world_m[i];
            fz[i] = Vector3::new(1.0, r.y, r.x).dot(&multipliers);
        }
        for _ in 0..2 {
            for i in (0..4).filter(|&i| usable[i]) {
                fz[i] = fz[i].clamp(self.fz_min_n, self.fz_max_n);
            }
            let total: f64 = fz.iter().sum();
            if total > 0.0 {
                let scale = weight_n / total;
                fz.iter_mut().for_each(|f| *f *= scale);
            }
        }
        for i in (0..4).filter(|&i| usable[i]) {
            out[i] = Vector3::new(0.0, 0.0, fz[i].clamp(self.fz_min_n, self.fz_max_n));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BALANCE: StaticBalance = StaticBalance {
        mass_kg: 18.0,
        gravity_mps2: 9.81,
        fz_min_n: 10.0,
        fz_max_n: 250.0,
    };

    fn feet(dx: f64, dy: f64) -> [Vector3<f64>; 4] {
        [
            Vector3::new(0.22 - dx, 0.16 - dy, -0.35),
            Vector3::new(0.22 - dx, -0.16 - dy, -0.35),
            Vector3::new(-0.22 - dx, 0.16 - dy, -0.35),
            Vector3::new(-0.22 - dx, -0.16 - dy, -0.35),
        ]
    }

    fn moment(feet: &[Vector3<f64>; 4], forces: &[Vector3<f64>; 4]) -> Vector3<f64> {
        feet.iter().zip(forces).map(|(r, f)| r.cross(f)).sum()
    }

    #[test]
    fn four_feet_share_the_weight_equally_with_no_moment() {
        let feet = feet(0.0, 0.0);
        let forces = BALANCE.forces(&feet, &[true; 4]);
        for f in &forces {
            assert!((f.z - 18.0 * 9.81 / 4.0).abs() < 1e-6);
            assert_eq!((f.x, f.y), (0.0, 0.0));
        }
        assert!(moment(&feet, &forces).norm() < 1e-6);
    }

    #[test]
    fn three_feet_balance_a_com_inside_their_triangle() {
        // CoM shifted towards the stance triangle RF, LB, RB (LF swinging).
        let feet = feet(-0.04, -0.04);
        let stance = [false, true, true, true];
        let forces = BALANCE.forces(&feet, &stance);
        assert_eq!(forces[0], Vector3::zeros());
        let total: f64 = forces.iter().map(|f| f.z).sum();
        assert!((total - 18.0 * 9.81).abs() < 1e-6);
        assert!(moment(&feet, &forces).norm() < 1e-6);
        assert!(forces[1..].iter().all(|f| f.z >= 10.0));
    }

    #[test]
    fn no_stance_or_bad_feet_give_zero_forces() {
        let feet = feet(0.0, 0.0);
        assert_eq!(BALANCE.forces(&feet, &[false; 4]), [Vector3::zeros(); 4]);
        let mut nan = feet;
        nan[2].x = f64::NAN;
        let forces = BALANCE.forces(&nan, &[true; 4]);
        assert_eq!(forces[2], Vector3::zeros());
        assert!(forces.iter().all(|f| f.iter().all(|v| v.is_finite())));
    }
}
