//! A quadruped from any URDF: find the body and the four 3-joint legs, classify them by hip
//! position, fold fixed joints into the transforms and lump link masses.

use std::path::Path;

use foothold_protocol::Leg;
use nalgebra::{Unit, Vector3};
use urdf_rs::{Geometry, JointType, Robot};

use super::error::KinematicsError;
use super::inertia::RigidBodyInertia;
use super::leg::{ChainJoint, JointLimits, KFE, LegKinematics};
use super::urdf_tree::{JointKind, UrdfTree, link_inertia};

/// The canine robot's URDF (`assets/robots/canine.urdf`), built into the crate: foothold's default.
pub const CANINE_URDF: &str = include_str!("../../../assets/robots/canine.urdf");

/// A hip closer than this to the body's x-z or y-z plane cannot be classified, m.
const CLASSIFY_EPS_M: f64 = 1e-4;
/// A foot closer than this to the knee axis origin is no foot, m.
const MIN_FOOT_OFFSET_M: f64 = 1e-3;

/// A quadruped's kinematic and mass model: body frame = the link the four legs hang from (the
/// trunk), legs in [`Leg`] order, joints of each leg in order `[haa, hfe, kfe]`.
#[derive(Clone, Debug)]
pub struct QuadrupedModel {
    name: String,
    body_link: String,
    legs: [LegKinematics; 4],
    body_inertia: RigidBodyInertia,
    total_mass_kg: f64,
}

impl QuadrupedModel {
    /// Load a URDF file.
    pub fn from_urdf_path(path: impl AsRef<Path>) -> Result<Self, KinematicsError> {
        let robot = urdf_rs::read_file(path)?;
        Self::from_urdf(&robot)
    }

    /// Load a URDF from its XML text.
    pub fn from_urdf_str(xml: &str) -> Result<Self, KinematicsError> {
        let robot = urdf_rs::read_from_string(xml)?;
        Self::from_urdf(&robot)
    }

    /// The built-in canine robot ([`CANINE_URDF`]).
    pub fn canine() -> Result<Self, KinematicsError> {
        Self::from_urdf_str(CANINE_URDF)
    }

    /// Build the model from a parsed URDF.
    pub fn from_urdf(robot: &Robot) -> Result<Self, KinematicsError> {
        let tree = UrdfTree::new(robot)?;
        let hips: Vec<usize> = (0..robot.joints.len())
            .filter(|&j| tree.joint_kind[j] == JointKind::Actuated && tree.actuated_above[j] == 0)
            .collect();
        if hips.len() != 4 {
            return Err(KinematicsError::NotFourLegs {
                found: hips.len(),
                joints: hips
                    .iter()
                    .map(|&j| tree.joint_name(j).to_owned())
                    .collect(),
            });
        }
        let body = lowest_common_ancestor(&tree, hips.iter().map(|&j| tree.joint_parent[j]));

        // Everything rigidly attached to the body, the body itself included.
        let body_group = tree.fixed_group(body);
        let mut body_inertia = RigidBodyInertia::ZERO;
        let mut total_mass_kg = 0.0;
        for (link, body_from_link) in &body_group {
            let inertia = link_inertia(&robot.links[*link])?.transformed(body_from_link);
            total_mass_kg += inertia.mass_kg;
            body_inertia = body_inertia.combined(&inertia);
        }

        let mut slots: [Option<LegKinematics>; 4] = [None, None, None, None];
        for &hip in &hips {
            let body_from_hip_parent = body_group
                .iter()
                .find(|(link, _)| *link == tree.joint_parent[hip])
                .map(|(_, t)| *t)
                .ok_or_else(|| {
                    KinematicsError::NotATree(format!(
                        "hip joint `{}` is not rigidly attached to the body `{}`",
                        tree.joint_name(hip),
                        tree.link_name(body)
                    ))
                })?;
            let mut leg = build_leg(&tree, hip, &body_from_hip_parent)?;
            total_mass_kg += leg.mass_kg();
            let which = classify(&leg, tree.joint_name(hip))?;
            leg.leg = which;
            let slot = &mut slots[which.index()];
            if let Some(other) = slot {
                return Err(KinematicsError::LegLayout(format!(
                    "legs starting at `{}` and `{}` are both {which}",
                    other.joints[0].name,
                    tree.joint_name(hip)
                )));
            }
            *slot = Some(leg);
        }
        let [Some(lf), Some(rf), Some(lb), Some(rb)] = slots else {
            // Four distinct legs filled four slots; unreachable, but no panic on outside data.
            return Err(KinematicsError::LegLayout(
                "a quadrant has no leg".to_owned(),
            ));
        };
        let mut legs = [lf, rf, lb, rb];
        for leg in &mut legs {
            (leg.nominal_q, leg.max_reach_m) = leg.find_nominal_q();
        }
        Ok(QuadrupedModel {
            name: robot.name.clone(),
            body_link: tree.link_name(body).to_owned(),
            legs,
            body_inertia,
            total_mass_kg,
        })
    }

    /// The robot's name from the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The link whose frame is the body frame (the lowest common ancestor of the four hips).
    pub fn body_link_name(&self) -> &str {
        &self.body_link
    }

    /// The same model with point feet (radius 0, so planted feet do not roll): for synthetic
    /// trajectories whose feet are fixed points.
    #[cfg(test)]
    pub(crate) fn with_point_feet(mut self) -> Self {
        for leg in &mut self.legs {
            leg.foot_radius_m = 0.0;
        }
        self
    }

    /// One leg.
    pub fn leg(&self, leg: Leg) -> &LegKinematics {
        &self.legs[leg.index()]
    }

    /// All legs in [`Leg`] order (LF, RF, LB, RB).
    pub fn legs(&self) -> &[LegKinematics; 4] {
        &self.legs
    }

    /// URDF joint names, `[leg][haa, hfe, kfe]`, to map `JointState` names to legs.
    pub fn joint_names(&self) -> [[&str; 3]; 4] {
        [
            self.legs[0].joint_names(),
            self.legs[1].joint_names(),
            self.legs[2].joint_names(),
            self.legs[3].joint_names(),
        ]
    }

    /// The leg and the joint's index in `[haa, hfe, kfe]` for a URDF joint name.
    pub fn joint_index(&self, joint_name: &str) -> Option<(Leg, usize)> {
        Leg::ALL.into_iter().find_map(|leg| {
            self.legs[leg.index()]
                .joint_names()
                .iter()
                .position(|n| *n == joint_name)
                .map(|i| (leg, i))
        })
    }

    /// Effort limits, `[leg * 3 + joint]`, N m, in the order of [`JointTargets`] arrays.
    ///
    /// [`JointTargets`]: crate::control::JointTargets
    pub fn effort_limits_nm(&self) -> [f64; 12] {
        let mut out = [0.0; 12];
        for (l, leg) in self.legs.iter().enumerate() {
            out[l * 3..l * 3 + 3].copy_from_slice(&leg.effort_limits_nm());
        }
        out
    }

    /// Mass of every link, kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.total_mass_kg
    }

    /// Mass properties of the body and all links rigidly attached to it, body frame.
    pub fn trunk_inertia(&self) -> RigidBodyInertia {
        self.body_inertia
    }

    /// Mass properties of the whole robot at joint angles `q[leg][joint]`, body frame: the single
    /// rigid body the MPC assumes (its `com_m` is where the body frame sits relative to the CoM).
    pub fn composite_inertia(&self, q: &[[f64; 3]; 4]) -> RigidBodyInertia {
        self.legs
            .iter()
            .zip(q.iter())
            .fold(self.body_inertia, |acc, (leg, q_leg)| {
                acc.combined(&leg.inertia_in_body(q_leg))
            })
    }

    /// Each leg's nominal (bent-knee, foot below hip) configuration, rad.
    pub fn nominal_q(&self) -> [[f64; 3]; 4] {
        self.legs.each_ref().map(|l| l.nominal_q())
    }
}

/// The deepest link that is an ancestor of (or equal to) all given links.
fn lowest_common_ancestor(tree: &UrdfTree<'_>, links: impl Iterator<Item = usize>) -> usize {
    let mut common: Option<Vec<usize>> = None;
    for link in links {
        let path = tree.path_from_root(link);
        common = Some(match common {
            None => path,
            Some(prefix) => prefix
                .iter()
                .zip(path.iter())
                .take_while(|(a, b)| a == b)
                .map(|(a, _)| *a)
                .collect(),
        });
    }
    // Every path starts at the single root, so the prefix is never empty.
    common.and_then(|p| p.last().copied()).unwrap_or(0)
}

/// Build one leg from its first joint: three revolute joints, fixed links folded in, foot found.
fn build_leg(
    tree: &UrdfTree<'_>,
    hip: usize,
    body_from_hip_parent: &nalgebra::Isometry3<f64>,
) -> Result<LegKinematics, KinematicsError> {
    let hip_name = tree.joint_name(hip).to_owned();
    let mut chain: Vec<usize> = std::iter::once(hip)
        .chain(
            tree.joints_below(tree.joint_child[hip])
                .into_iter()
                .filter(|&j| tree.joint_kind[j] == JointKind::Actuated),
        )
        .collect();
    chain.sort_by_key(|&j| tree.actuated_above[j]);
    let depths: Vec<usize> = chain.iter().map(|&j| tree.actuated_above[j]).collect();
    if depths != [0, 1, 2] {
        return Err(KinematicsError::NotThreeRevolute {
            hip_joint: hip_name,
            reason: format!(
                "{} actuated joints ({:?}) at depths {depths:?}",
                chain.len(),
                chain
                    .iter()
                    .map(|&j| tree.joint_name(j))
                    .collect::<Vec<_>>()
            ),
        });
    }
    let ids = [chain[0], chain[1], chain[2]];

    let mut joints = Vec::with_capacity(3);
    for (i, &j) in ids.iter().enumerate() {
        let prev_from_parent_link = if i == 0 {
            *body_from_hip_parent
        } else {
            // Only fixed joints lie between the previous joint's child and this joint's parent.
            let prev_child = tree.joint_child[ids[i - 1]];
            tree.fixed_transform_down(prev_child, tree.joint_parent[j])
                .ok_or_else(|| KinematicsError::NotThreeRevolute {
                    hip_joint: hip_name.clone(),
                    reason: format!(
                        "joint `{}` does not follow `{}` in one chain",
                        tree.joint_name(j),
                        tree.joint_name(ids[i - 1])
                    ),
                })?
        };
        joints.push(ChainJoint {
            name: tree.joint_name(j).to_owned(),
            prev_from_joint: prev_from_parent_link * tree.parent_from_joint[j],
            axis: joint_axis(&tree.robot.joints[j])?,
            limits: joint_limits(&tree.robot.joints[j])?,
        });
    }

    // Mass lumped on each moving frame.
    let mut segments = [RigidBodyInertia::ZERO; 3];
    for (i, &j) in ids.iter().enumerate() {
        for (link, frame_from_link) in tree.fixed_group(tree.joint_child[j]) {
            let inertia = link_inertia(&tree.robot.links[link])?.transformed(&frame_from_link);
            segments[i] = segments[i].combined(&inertia);
        }
    }

    // The foot: the sphere collision farthest from the knee among the links rigidly attached
    // after the knee; without one, the farthest such link origin.
    let knee = ids[KFE];
    let shank_group = tree.fixed_group(tree.joint_child[knee]);
    let mut sphere: Option<(Vector3<f64>, f64, usize)> = None;
    let mut farthest_origin: Option<(Vector3<f64>, usize)> = None;
    for (link, shank_from_link) in &shank_group {
        let origin = shank_from_link.translation.vector;
        if farthest_origin.is_none_or(|(best, _)| origin.norm() > best.norm()) {
            farthest_origin = Some((origin, *link));
        }
        for collision in &tree.robot.links[*link].collision {
            if let Geometry::Sphere { radius } = collision.geometry {
                let link_from_col =
                    super::urdf_tree::pose_to_isometry(&collision.origin, tree.link_name(*link))?;
                let centre = (shank_from_link * link_from_col).translation.vector;
                if radius.is_finite()
                    && radius >= 0.0
                    && sphere.is_none_or(|(best, _, _)| centre.norm() > best.norm())
                {
                    sphere = Some((centre, radius, *link));
                }
            }
        }
    }
    let (foot_in_shank, foot_radius_m, foot_link) = match (sphere, farthest_origin) {
        (Some((centre, radius, link)), _) if centre.norm() >= MIN_FOOT_OFFSET_M => {
            (centre, radius, link)
        }
        (_, Some((origin, link))) if origin.norm() >= MIN_FOOT_OFFSET_M => (origin, 0.0, link),
        _ => {
            return Err(KinematicsError::NoFoot {
                hip_joint: hip_name,
                knee_joint: tree.joint_name(knee).to_owned(),
            });
        }
    };

    let [haa, hfe, kfe]: [ChainJoint; 3] =
        joints
            .try_into()
            .map_err(|_| KinematicsError::NotThreeRevolute {
                hip_joint: hip_name.clone(),
                reason: "internal: chain length".to_owned(),
            })?;
    let mut leg = LegKinematics {
        leg: Leg::LF,
        joints: [haa, hfe, kfe],
        foot_in_shank,
        foot_radius_m,
        foot_link: tree.link_name(foot_link).to_owned(),
        segments,
        nominal_q: [0.0; 3],
        max_reach_m: f64::INFINITY,
    };
    leg.nominal_q = leg.clamp_to_limits(&[0.0; 3]);
    Ok(leg)
}

/// The joint axis, normalised; an error for zero or non-finite axes.
fn joint_axis(joint: &urdf_rs::Joint) -> Result<Unit<Vector3<f64>>, KinematicsError> {
    let a = joint.axis.xyz.0;
    let v = Vector3::new(a[0], a[1], a[2]);
    if !v.iter().all(|c| c.is_finite()) || v.norm() < 1e-9 {
        return Err(KinematicsError::BadAxis {
            joint: joint.name.clone(),
            axis: a,
        });
    }
    Ok(Unit::new_normalize(v))
}

/// Limits of an actuated joint; continuous joints have no position limits.
fn joint_limits(joint: &urdf_rs::Joint) -> Result<JointLimits, KinematicsError> {
    let l = &joint.limit;
    let bad = |reason: String| KinematicsError::BadLimits {
        joint: joint.name.clone(),
        reason,
    };
    let (lower_rad, upper_rad) = if joint.joint_type == JointType::Continuous {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        if !(l.lower.is_finite() && l.upper.is_finite()) {
            return Err(bad(format!("non-finite range [{}, {}]", l.lower, l.upper)));
        }
        if l.lower >= l.upper {
            return Err(bad(format!(
                "empty range [{}, {}] (missing <limit>?)",
                l.lower, l.upper
            )));
        }
        (l.lower, l.upper)
    };
    if !(l.effort.is_finite() && l.effort > 0.0) {
        return Err(bad(format!("effort {} N m must be positive", l.effort)));
    }
    if !(l.velocity.is_finite() && l.velocity >= 0.0) {
        return Err(bad(format!("velocity {} rad/s", l.velocity)));
    }
    Ok(JointLimits {
        lower_rad,
        upper_rad,
        effort_nm: l.effort,
        velocity_radps: if l.velocity > 0.0 {
            l.velocity
        } else {
            f64::INFINITY
        },
    })
}

/// Front/back from the hip's x, left/right from its y (falling back to the hip flexion joint's
/// position at q = 0 when the first joint sits on the body's mid-plane).
fn classify(leg: &LegKinematics, hip_name: &str) -> Result<Leg, KinematicsError> {
    let hip = leg.hip_in_body();
    let fallback = leg.joint_origins_in_body(&[0.0; 3])[1];
    let pick = |a: f64, b: f64| if a.abs() >= CLASSIFY_EPS_M { a } else { b };
    let x = pick(hip.x, fallback.x);
    let y = pick(hip.y, fallback.y);
    if x.abs() < CLASSIFY_EPS_M || y.abs() < CLASSIFY_EPS_M {
        return Err(KinematicsError::LegLayout(format!(
            "hip `{hip_name}` at ({:.4}, {:.4}) m is on a mid-plane",
            hip.x, hip.y
        )));
    }
    Ok(match (x > 0.0, y > 0.0) {
        (true, true) => Leg::LF,
        (true, false) => Leg::RF,
        (false, true) => Leg::LB,
        (false, false) => Leg::RB,
    })
}
