//! Swing-foot and body trajectories between keyframes.

use nalgebra::Vector3;

/// Minimum-jerk blend `s(t)` for `t` in `[0, 1]`: 0 -> 1 with zero velocity and acceleration at
/// both ends. Returns `(s, ds/dt)` with `t` in units of the segment.
pub fn min_jerk(t: f64) -> (f64, f64) {
    let t = t.clamp(0.0, 1.0);
    let t2 = t * t;
    let s = t2 * t * (10.0 - 15.0 * t + 6.0 * t2);
    let ds = 30.0 * t2 * (1.0 - t) * (1.0 - t);
    (s, ds)
}

/// A swing from lift-off to touchdown that clears the terrain in between.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingTrajectory {
    /// Lift-off point, world frame, m.
    pub start_in_world: Vector3<f64>,
    /// Touchdown point, world frame, m.
    pub end_in_world: Vector3<f64>,
    /// Apex height in the world, m: above the higher of the two end points and of the terrain
    /// between them.
    pub apex_z_m: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Fraction of the duration at the end during which the foot rests on its touchdown point
    /// (zero reference velocity), in `[0, 0.5]`; the motion fills the rest. Default 0.
    pub hold_fraction: f64,
}

impl SwingTrajectory {
    /// A swing from `start` to `end` whose apex is `clearance_m` above the highest of the two ends
    /// and `terrain_max_z_m` (the highest terrain along the way).
    pub fn new(
        start_in_world: Vector3<f64>,
        end_in_world: Vector3<f64>,
        terrain_max_z_m: f64,
        clearance_m: f64,
        duration_s: f64,
    ) -> Self {
        let top = start_in_world
            .z
            .max(end_in_world.z)
            .max(if terrain_max_z_m.is_finite() {
                terrain_max_z_m
            } else {
                f64::NEG_INFINITY
            });
        SwingTrajectory {
            start_in_world,
            end_in_world,
            apex_z_m: top + clearance_m,
            duration_s: duration_s.max(1e-3),
            hold_fraction: 0.0,
        }
    }

    /// The same swing with the foot at rest on its touchdown point for the last `fraction` of
    /// the duration (clamped to `[0, 0.5]`).
    pub fn with_hold_fraction(self, fraction: f64) -> Self {
        SwingTrajectory {
            hold_fraction: if fraction.is_finite() {
                fraction.clamp(0.0, 0.5)
            } else {
                0.0
            },
            ..self
        }
    }

    /// Position and velocity at time `t_s` since lift-off.
    ///
    /// The foot rises first and lands last: vertical motion follows two minimum-jerk halves
    /// (up to the apex, down to touchdown) while horizontal motion is a minimum-jerk blend from
    /// 15 % to 70 % of the swing, so the foot leaves the ground vertically (no scuffing a stair
    /// nosing) and spends the last 30 % descending straight onto its foothold: a foot whose
    /// joint PD still lags horizontally catches up before it touches down instead of landing
    /// short (3-4 cm short, near a nosing, with 80 % horizontal).
    pub fn sample(&self, t_s: f64) -> (Vector3<f64>, Vector3<f64>) {
        let motion_s = self.duration_s * (1.0 - self.hold_fraction);
        let u = (t_s / motion_s).clamp(0.0, 1.0);
        let (lo, hi) = (0.15, 0.7);
        let (sh, dsh) = min_jerk((u - lo) / (hi - lo));
        let horizontal_rate = dsh / (hi - lo) / motion_s;
        let delta = self.end_in_world - self.start_in_world;
        let mut p = self.start_in_world + delta * sh;
        let mut v = delta * horizontal_rate;
        let (z, vz) = if u < 0.5 {
            let (s, ds) = min_jerk(u / 0.5);
            let rise = self.apex_z_m - self.start_in_world.z;
            (self.start_in_world.z + rise * s, rise * ds / 0.5 / motion_s)
        } else {
            let (s, ds) = min_jerk((u - 0.5) / 0.5);
            let fall = self.end_in_world.z - self.apex_z_m;
            (self.apex_z_m + fall * s, fall * ds / 0.5 / motion_s)
        };
        p.z = z;
        v.z = vz;
        (p, v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_jerk_starts_and_ends_at_rest() {
        assert_eq!(min_jerk(0.0), (0.0, 0.0));
        let (s, ds) = min_jerk(1.0);
        assert!((s - 1.0).abs() < 1e-12 && ds.abs() < 1e-12);
        assert!((min_jerk(0.5).0 - 0.5).abs() < 1e-12);
    }

    #[test]
    fn swing_onto_a_step_clears_the_riser_and_lands_on_the_tread() {
        // A 15 cm step between lift-off and touchdown, 5 cm clearance.
        let start = Vector3::new(0.0, 0.1, 0.0);
        let end = Vector3::new(0.2, 0.1, 0.15);
        let swing = SwingTrajectory::new(start, end, 0.15, 0.05, 0.4);
        assert!((swing.apex_z_m - 0.20).abs() < 1e-12);
        let (p0, v0) = swing.sample(0.0);
        let (p1, v1) = swing.sample(0.4);
        assert!((p0 - start).norm() < 1e-12 && v0.norm() < 1e-12);
        assert!((p1 - end).norm() < 1e-12 && v1.norm() < 1e-12);
        // While the foot is horizontally over the riser (x in 0..0.2 before the step edge at
        // x = 0.1), it is above the step top.
        for k in 0..=400 {
            let (p, _) = swing.sample(k as f64 * 0.001);
            if p.x > 0.05 && p.x < 0.15 {
                assert!(p.z > 0.15, "foot at {p:?} would hit the nosing");
            }
        }
    }

    #[test]
    fn a_held_swing_rests_on_its_foothold_for_the_held_fraction() {
        let start = Vector3::new(0.0, 0.0, 0.0);
        let end = Vector3::new(0.2, 0.0, 0.15);
        let swing = SwingTrajectory::new(start, end, 0.15, 0.06, 0.3).with_hold_fraction(0.15);
        // The motion ends at 85 % of 0.3 s = 0.255 s; from then on the foot rests at the end.
        for k in 0..=45 {
            let t = 0.255 + k as f64 * 0.001;
            let (p, v) = swing.sample(t);
            assert!((p - end).norm() < 1e-12 && v.norm() < 1e-12, "t = {t}");
        }
        // Before it, the foot is still on its way.
        assert!((swing.sample(0.2).0 - end).norm() > 1e-3);
        // Out-of-range fractions are clamped, NaN is no hold.
        assert_eq!(swing.with_hold_fraction(0.9).hold_fraction, 0.5);
        assert_eq!(swing.with_hold_fraction(f64::NAN).hold_fraction, 0.0);
    }

    #[test]
    fn swing_velocity_matches_finite_differences() {
        let swing = SwingTrajectory::new(
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.15, -0.02, 0.05),
            0.05,
            0.06,
            0.35,
        )
        .with_hold_fraction(0.15);
        let h = 1e-6;
        for k in 1..35 {
            let t = k as f64 * 0.01;
            let (_, v) = swing.sample(t);
            let fd = (swing.sample(t + h).0 - swing.sample(t - h).0) / (2.0 * h);
            assert!((v - fd).norm() < 1e-5, "t = {t}: {v:?} vs {fd:?}");
        }
    }
}
