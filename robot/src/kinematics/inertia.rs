//! Mass, centre of mass and rotational inertia of rigid bodies, and how to lump them.

use nalgebra::{Isometry3, Matrix3, Vector3};

/// Mass properties of a rigid body (or of several lumped into one), in some frame `F`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidBodyInertia {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass in frame `F`, m.
    pub com_m: Vector3<f64>,
    /// Rotational inertia about the centre of mass, axes of frame `F`, kg m^2.
    pub inertia_about_com_kgm2: Matrix3<f64>,
}

impl RigidBodyInertia {
    /// No mass at all (the identity of [`RigidBodyInertia::combined`]).
    pub const ZERO: RigidBodyInertia = RigidBodyInertia {
        mass_kg: 0.0,
        com_m: Vector3::new(0.0, 0.0, 0.0),
        inertia_about_com_kgm2: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// The same body expressed in frame `G`, given `g_from_f`.
    pub fn transformed(&self, g_from_f: &Isometry3<f64>) -> RigidBodyInertia {
        let rotation = g_from_f.rotation.to_rotation_matrix();
        let r = rotation.matrix();
        RigidBodyInertia {
            mass_kg: self.mass_kg,
            com_m: g_from_f.transform_point(&self.com_m.into()).coords,
            inertia_about_com_kgm2: r * self.inertia_about_com_kgm2 * r.transpose(),
        }
    }

    /// Inertia about a point `o_m` (same frame), by the parallel-axis theorem.
    pub fn inertia_about(&self, o_m: &Vector3<f64>) -> Matrix3<f64> {
        let d = self.com_m - o_m;
        self.inertia_about_com_kgm2
            + self.mass_kg * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
    }

    /// Two bodies (same frame) lumped into one. Massless parts only add their inertia.
    pub fn combined(&self, other: &RigidBodyInertia) -> RigidBodyInertia {
        let mass_kg = self.mass_kg + other.mass_kg;
        let com_m = if other.mass_kg <= 0.0 {
            self.com_m
        } else if self.mass_kg <= 0.0 {
            other.com_m
        } else {
            (self.com_m * self.mass_kg + other.com_m * other.mass_kg) / mass_kg
        };
        RigidBodyInertia {
            mass_kg,
            com_m,
            inertia_about_com_kgm2: self.inertia_about(&com_m) + other.inertia_about(&com_m),
        }
    }
}

impl Default for RigidBodyInertia {
    fn default() -> Self {
        RigidBodyInertia::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    fn point_mass(mass_kg: f64, at: Vector3<f64>) -> RigidBodyInertia {
        RigidBodyInertia {
            mass_kg,
            com_m: at,
            inertia_about_com_kgm2: Matrix3::zeros(),
        }
    }

    #[test]
    fn two_point_masses_give_the_dumbbell_inertia() {
        let a = point_mass(1.0, Vector3::new(0.5, 0.0, 0.0));
        let b = point_mass(1.0, Vector3::new(-0.5, 0.0, 0.0));
        let c = a.combined(&b);
        assert_eq!(c.mass_kg, 2.0);
        assert!(c.com_m.norm() < 1e-15);
        // 2 * 1 kg * (0.5 m)^2 about y and z, nothing about x.
        let expected = Matrix3::from_diagonal(&Vector3::new(0.0, 0.5, 0.5));
        assert!((c.inertia_about_com_kgm2 - expected).norm() < 1e-15);
    }

    #[test]
    fn transform_rotates_inertia_and_moves_com() {
        let body = RigidBodyInertia {
            mass_kg: 2.0,
            com_m: Vector3::new(1.0, 0.0, 0.0),
            inertia_about_com_kgm2: Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0)),
        };
        let g_from_f = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 1.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2),
        );
        let moved = body.transformed(&g_from_f);
        assert!((moved.com_m - Vector3::new(0.0, 1.0, 1.0)).norm() < 1e-12);
        let expected = Matrix3::from_diagonal(&Vector3::new(2.0, 1.0, 3.0));
        assert!((moved.inertia_about_com_kgm2 - expected).norm() < 1e-12);
    }

    #[test]
    fn massless_parts_do_not_move_the_com() {
        let a = point_mass(3.0, Vector3::new(0.1, 0.2, 0.3));
        let c = a.combined(&RigidBodyInertia::ZERO);
        assert_eq!(c, a);
        let z = RigidBodyInertia::ZERO.combined(&RigidBodyInertia::ZERO);
        assert!(z.com_m.iter().all(|v| v.is_finite()));
    }
}
