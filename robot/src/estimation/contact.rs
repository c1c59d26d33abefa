//! A simple contact estimate: planned stance confirmed by the foot force that the joint torques
//! imply (`f = -J^-T tau`, quasi-static: leg inertia and gravity ignored).

use nalgebra::{UnitQuaternion, Vector3};

use super::config::EstimatorError;
use crate::kinematics::{LegKinematics, QuadrupedModel};

/// Settings of [`ContactEstimator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactConfig {
    /// Smallest ground-on-foot force along world +z that confirms a planned contact, N. Default
    /// 25: above the ~10 N a swinging canine leg's own weight shows at the foot, below the ~44 N
    /// of a quarter of its 18 kg.
    pub min_normal_force_n: f64,
    /// Smallest `|det J|` (m^3) at which the force is computed; a leg nearer a singularity
    /// (straight knee) reports no force and keeps its planned contact. Default 1e-5.
    pub min_jacobian_determinant_m3: f64,
}

impl Default for ContactConfig {
    fn default() -> Self {
        ContactConfig {
            min_normal_force_n: 25.0,
            min_jacobian_determinant_m3: 1e-5,
        }
    }
}

impl ContactConfig {
    /// Check every field; called by [`ContactEstimator::new`].
    pub fn validate(&self) -> Result<(), EstimatorError> {
        if !(self.min_normal_force_n.is_finite() && self.min_normal_force_n >= 0.0) {
            return Err(EstimatorError::InvalidConfig {
                field: "min_normal_force_n",
                reason: format!("{} N must be finite and >= 0", self.min_normal_force_n),
            });
        }
        if !(self.min_jacobian_determinant_m3.is_finite() && self.min_jacobian_determinant_m3 > 0.0)
        {
            return Err(EstimatorError::InvalidConfig {
                field: "min_jacobian_determinant_m3",
                reason: format!("{} must be positive", self.min_jacobian_determinant_m3),
            });
        }
        Ok(())
    }
}

/// Contact per leg, with the evidence behind it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactEstimate {
    /// Planned stance and, where a force could be computed, that force above the threshold.
    pub contact: [bool; 4],
    /// Ground-on-foot force along world +z, N; `None` where the leg is near a singularity or
    /// an input is not finite (the planned contact is then kept).
    pub normal_force_n: [Option<f64>; 4],
}

/// Confirms planned contacts with the foot forces implied by joint torques.
#[derive(Clone, Debug)]
pub struct ContactEstimator {
    config: ContactConfig,
    legs: [LegKinematics; 4],
}

impl ContactEstimator {
    /// An estimator for `model`'s legs.
    pub fn new(
        config: ContactConfig,
        model: &QuadrupedModel,
    ) -> Result<ContactEstimator, EstimatorError> {
        config.validate()?;
        Ok(ContactEstimator {
            config,
            legs: model.legs().clone(),
        })
    }

    /// Ground-on-foot force of one leg in the body frame, N: `-J^-T tau` (the joint controller's
    /// `tau = -J^T f` inverted). `None` near a singularity or for non-finite input.
    pub fn foot_force_in_body_n(
        &self,
        leg: usize,
        q_rad: &[f64; 3],
        effort_nm: &[f64; 3],
    ) -> Option<Vector3<f64>> {
        let kinematics = self.legs.get(leg)?;
        if !q_rad.iter().chain(effort_nm).all(|v| v.is_finite()) {
            return None;
        }
        let jacobian = kinematics.jacobian(q_rad);
        if jacobian.determinant().abs() < self.config.min_jacobian_determinant_m3 {
            return None;
        }
        let force = jacobian
            .transpose()
            .lu()
            .solve(&(-Vector3::from(*effort_nm)))?;
        force.iter().all(|v| v.is_finite()).then_some(force)
    }

    /// Planned contact AND a normal force above [`ContactConfig::min_normal_force_n`]; a
    /// non-finite orientation leaves every leg at its planned contact, with no force.
    pub fn estimate(
        &self,
        world_from_body: &UnitQuaternion<f64>,
        q_rad: &[[f64; 3]; 4],
        effort_nm: &[[f64; 3]; 4],
        planned: [bool; 4],
    ) -> ContactEstimate {
        let mut estimate = ContactEstimate {
            contact: planned,
            normal_force_n: [None; 4],
        };
        if !world_from_body.coords.iter().all(|v| v.is_finite()) {
            return estimate;
        }
        for leg in 0..4 {
            let Some(force_in_body) = self.foot_force_in_body_n(leg, &q_rad[leg], &effort_nm[leg])
            else {
                continue;
            };
            let normal_n = (world_from_body * force_in_body).z;
            estimate.normal_force_n[leg] = Some(normal_n);
            estimate.contact[leg] = planned[leg] && normal_n >= self.config.min_normal_force_n;
        }
        estimate
    }
}
