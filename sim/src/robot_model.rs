//! The robot as data: a quadruped URDF read into legs, joints, torque limits and feet, and built
//! into rapier bodies, colliders and one multibody (reduced coordinates) with `rapier3d-urdf`.
//!
//! Nothing here knows a particular robot. Legs are found by structure: the four revolute chains
//! that hang from the trunk (the link the first movable joints attach to). Each leg is named by
//! where its first joint sits in the trunk frame (x > 0 front, y > 0 left), and its joints by chain
//! order: first hip ab/adduction, second hip flexion, third knee. The foot is the sphere
//! collision at the end of the chain. Links on fixed joints (IMU links, shoulder covers, feet) are
//! merged into their parents first ([`crate::lumping`]). Effort limits, joint damping and joint
//! friction come from the URDF (which `rapier3d-urdf` ignores); a joint without a positive effort
//! limit is refused.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use foothold_protocol::Leg;
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};
use urdf_rs::{Geometry, JointType, Robot};

use crate::lumping::lump_fixed_joints;
use crate::terrain::{ROBOT_GROUP, TERRAIN_GROUP};

/// The default robot, compiled in: `assets/robots/canine.urdf`.
const CANINE_URDF: &str = include_str!("../../assets/robots/canine.urdf");

/// Why a URDF cannot be used as a quadruped.
#[derive(Debug, thiserror::Error)]
pub enum RobotModelError {
    /// The file could not be read.
    #[error("cannot read URDF {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The XML is not a URDF urdf-rs understands.
    #[error("URDF {origin} does not parse: {message}")]
    Parse {
        /// File path or `builtin canine`.
        origin: String,
        /// What the parser said.
        message: String,
    },
    /// The kinematic tree is not a quadruped with three revolute joints per leg.
    #[error("URDF {origin}: {message}")]
    Structure {
        /// File path or `builtin canine`.
        origin: String,
        /// What is missing or ambiguous.
        message: String,
    },
}

/// The role of a joint in its leg, by chain order from the trunk.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointRole {
    /// First revolute joint from the trunk.
    HipAbduction,
    /// Second.
    HipFlexion,
    /// Third.
    Knee,
}

impl JointRole {
    const IN_CHAIN_ORDER: [JointRole; 3] = [
        JointRole::HipAbduction,
        JointRole::HipFlexion,
        JointRole::Knee,
    ];
}

/// One actuated joint.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatedJoint {
    /// URDF joint name.
    pub name: String,
    /// The leg it belongs to.
    pub leg: Leg,
    /// Its place in the leg.
    pub role: JointRole,
    /// Torque limit from the URDF `<limit effort>`, Nm.
    pub effort_limit_nm: f64,
    /// Position limits `[lower, upper]` from the URDF, rad (`None` for a continuous joint).
    pub position_limits_rad: Option<[f64; 2]>,
    /// Viscous joint damping from `<dynamics damping>`, Nm s/rad (0 when absent).
    pub damping_nms_per_rad: f64,
    /// Dry joint friction from `<dynamics friction>`, Nm (0 when absent).
    pub friction_nm: f64,
    /// Index of the URDF joint.
    urdf_joint: usize,
}

/// One foot.
#[derive(Clone, Debug, PartialEq)]
pub struct Foot {
    /// Link carrying the foot sphere (after fixed joints are merged: usually the shank).
    pub link_name: String,
    /// Sphere radius, m.
    pub radius_m: f64,
    /// Sphere centre in the link frame, m.
    pub center_in_link_m: [f64; 3],
    urdf_link: usize,
}

/// A quadruped read from a URDF.
#[derive(Clone, Debug)]
pub struct RobotModel {
    /// `<robot name>`.
    pub name: String,
    /// Where it was read from (a path, or `builtin canine`).
    pub origin: String,
    /// The 12 actuated joints, legs in wire order (LF, RF, LB, RB), each in chain order.
    pub joints: Vec<ActuatedJoint>,
    /// Feet in wire order.
    pub feet: [Foot; 4],
    /// The trunk link's name.
    pub trunk_link_name: String,
    /// Total mass, kg.
    pub mass_kg: f64,
    trunk_urdf_link: usize,
    urdf: Robot,
    mesh_dir: PathBuf,
}

impl RobotModel {
    /// The bundled canine (`assets/robots/canine.urdf`).
    pub fn canine() -> Result<RobotModel, RobotModelError> {
        RobotModel::from_urdf_str(CANINE_URDF, "builtin canine", Path::new("."))
    }

    /// Reads a URDF file; meshes (if any) are looked up next to it.
    pub fn load(path: impl AsRef<Path>) -> Result<RobotModel, RobotModelError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| RobotModelError::Read {
            path: path.to_owned(),
            source,
        })?;
        let mesh_dir = path.parent().unwrap_or(Path::new(".")).to_owned();
        RobotModel::from_urdf_str(&text, &path.display().to_string(), &mesh_dir)
    }

    /// The bundled canine for `None`, else the file.
    pub fn load_or_canine(path: Option<&Path>) -> Result<RobotModel, RobotModelError> {
        match path {
            Some(p) => RobotModel::load(p),
            None => RobotModel::canine(),
        }
    }

    /// Reads a URDF from text; `origin` names it in errors.
    pub fn from_urdf_str(
        text: &str,
        origin: &str,
        mesh_dir: &Path,
    ) -> Result<RobotModel, RobotModelError> {
        let parsed = urdf_rs::read_from_string(text).map_err(|err| RobotModelError::Parse {
            origin: origin.to_owned(),
            message: err.to_string(),
        })?;
        let urdf = lump_fixed_joints(&parsed);
        let structure = |message: String| RobotModelError::Structure {
            origin: origin.to_owned(),
            message,
        };
        Analysis::new(&urdf)
            .and_then(|a| a.into_model(urdf.clone(), origin, mesh_dir))
            .map_err(structure)
    }

    /// The URDF with fixed joints merged: the links of
    /// [`Simulation::link_poses_in_world`](crate::Simulation::link_poses_in_world), with their
    /// visuals, for viewers.
    pub fn merged_urdf(&self) -> &Robot {
        &self.urdf
    }

    /// The joint names in wire order (the order of [`foothold_protocol::JointState`]).
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Index of `(leg, role)` in [`Self::joints`].
    pub fn joint_index(leg: Leg, role: JointRole) -> usize {
        let r = match role {
            JointRole::HipAbduction => 0,
            JointRole::HipFlexion => 1,
            JointRole::Knee => 2,
        };
        3 * leg.index() + r
    }

    /// Builds the robot into the sets: one body per URDF link, colliders with Coulomb friction
    /// `mu` (combine rule `Min`) that collide with the terrain only, and one multibody with self
    /// contacts off, its root at `world_from_trunk` and every joint at angle 0.
    pub(crate) fn insert(
        &self,
        mu: f64,
        world_from_trunk: Pose,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        multibodies: &mut MultibodyJointSet,
    ) -> Result<RobotBodies, String> {
        let options = UrdfLoaderOptions {
            create_colliders_from_collision_shapes: true,
            create_colliders_from_visual_shapes: false,
            apply_imported_mass_props: true,
            enable_joint_collisions: false,
            make_roots_fixed: false,
            collider_blueprint: ColliderBuilder::default()
                .density(0.0)
                .friction(mu as Real)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .restitution(0.0)
                .collision_groups(InteractionGroups::new(
                    ROBOT_GROUP,
                    TERRAIN_GROUP,
                    InteractionTestMode::And,
                )),
            rigid_body_blueprint: RigidBodyBuilder::dynamic().can_sleep(false),
            ..UrdfLoaderOptions::default()
        };
        let mut robot = UrdfRobot::from_robot(&self.urdf, options, &self.mesh_dir);
        let robot_link_names: Vec<String> = robot
            .links
            .iter()
            .map(|l| self.urdf.links[l.urdf_link_index].name.clone())
            .collect();
        // An empty root welded to the trunk is squeezed away and its child forced fixed: this is a
        // free-floating robot, so every link is dynamic.
        for link in &mut robot.links {
            link.body.set_body_type(RigidBodyType::Dynamic, false);
        }
        let urdf_to_rapier: HashMap<usize, usize> = robot
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.urdf_link_index, i))
            .collect();
        // Joint frames: the axis in the child link, by URDF joint index.
        let axis_in_child: HashMap<usize, Vector> = robot
            .joints
            .iter()
            .map(|j| (j.source_urdf_joint_index(), j.joint.local_axis2()))
            .collect();
        let trunk_rapier = *urdf_to_rapier
            .get(&self.trunk_urdf_link)
            .ok_or("the trunk link was dropped by the loader")?;
        let world_from_urdf_root = {
            // Links are placed relative to the URDF root at identity: shift them so the trunk
            // lands at `world_from_trunk`.
            let root_from_trunk = *robot.links[trunk_rapier].body.position();
            world_from_trunk * root_from_trunk.inverse()
        };
        robot.append_transform(&world_from_urdf_root);
        let handles = robot.insert_using_multibody_joints(
            bodies,
            colliders,
            multibodies,
            UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
        );
        let body_of = |urdf_link: usize| -> Result<RigidBodyHandle, String> {
            urdf_to_rapier
                .get(&urdf_link)
                .map(|&i| handles.links[i].body)
                .ok_or_else(|| format!("link {} was dropped by the loader", urdf_link))
        };
        let trunk = body_of(self.trunk_urdf_link)?;
        let multibody = multibodies
            .rigid_body_link(trunk)
            .map(|l| l.multibody)
            .ok_or("the trunk is not part of a multibody")?;
        let mut joints = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            let urdf_joint = &self.urdf.joints[j.urdf_joint];
            let child = body_of(self.link_index(&urdf_joint.child.link)?)?;
            let parent = body_of(self.link_index(&urdf_joint.parent.link)?)?;
            let link_id = multibodies
                .rigid_body_link(child)
                .map(|l| l.id)
                .ok_or_else(|| format!("joint {} is not in the multibody", j.name))?;
            let axis = *axis_in_child
                .get(&j.urdf_joint)
                .ok_or_else(|| format!("joint {} was dropped by the loader", j.name))?;
            joints.push(JointBodies {
                child,
                parent,
                link_id,
                axis_in_child: axis,
            });
        }
        let mut feet = Vec::with_capacity(4);
        for foot in &self.feet {
            let body = body_of(foot.urdf_link)?;
            let collider = bodies[body]
                .colliders()
                .iter()
                .copied()
                .find(|&c| colliders[c].shape().as_ball().is_some())
                .ok_or_else(|| format!("foot link {} has no sphere collider", foot.link_name))?;
            feet.push(FootBodies { body, collider });
        }
        let trunk_colliders = bodies[trunk].colliders().to_vec();
        let all_bodies = handles.links.iter().map(|l| l.body).collect();
        let link_bodies = robot_link_names
            .into_iter()
            .zip(handles.links.iter().map(|l| l.body))
            .collect();
        let feet: [FootBodies; 4] = feet
            .try_into()
            .map_err(|_| "expected four feet".to_owned())?;
        Ok(RobotBodies {
            multibody,
            trunk,
            trunk_colliders,
            joints,
            feet,
            all_bodies,
            link_bodies,
        })
    }

    fn link_index(&self, name: &str) -> Result<usize, String> {
        self.urdf
            .links
            .iter()
            .position(|l| l.name == name)
            .ok_or_else(|| format!("no link named {name}"))
    }
}

/// Handles of one actuated joint in the world.
#[derive(Clone, Copy, Debug)]
pub(crate) struct JointBodies {
    /// The link the joint moves.
    pub(crate) child: RigidBodyHandle,
    /// The link it is mounted on.
    pub(crate) parent: RigidBodyHandle,
    /// The child's link id in the multibody.
    pub(crate) link_id: usize,
    /// Joint axis in the child link's frame (the URDF axis).
    pub(crate) axis_in_child: Vector,
}

/// Handles of one foot in the world.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FootBodies {
    pub(crate) body: RigidBodyHandle,
    pub(crate) collider: ColliderHandle,
}

/// The robot's handles in the world.
#[derive(Clone, Debug)]
pub(crate) struct RobotBodies {
    pub(crate) multibody: MultibodyIndex,
    pub(crate) trunk: RigidBodyHandle,
    pub(crate) trunk_colliders: Vec<ColliderHandle>,
    pub(crate) joints: Vec<JointBodies>,
    pub(crate) feet: [FootBodies; 4],
    pub(crate) all_bodies: Vec<RigidBodyHandle>,
    /// Every body with its (merged) URDF link name.
    pub(crate) link_bodies: Vec<(String, RigidBodyHandle)>,
}

/// The URDF tree, indexed.
struct Analysis<'a> {
    urdf: &'a Robot,
    link_by_name: HashMap<&'a str, usize>,
    /// Joint indices whose parent is each link.
    children: Vec<Vec<usize>>,
    /// The joint whose child is each link.
    parent_joint: Vec<Option<usize>>,
}

fn is_revolute(t: &JointType) -> bool {
    matches!(t, JointType::Revolute | JointType::Continuous)
}

impl<'a> Analysis<'a> {
    fn new(urdf: &'a Robot) -> Result<Self, String> {
        let link_by_name: HashMap<&str, usize> = urdf
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.as_str(), i))
            .collect();
        let mut children = vec![Vec::new(); urdf.links.len()];
        let mut parent_joint = vec![None; urdf.links.len()];
        for (j, joint) in urdf.joints.iter().enumerate() {
            let parent = *link_by_name
                .get(joint.parent.link.as_str())
                .ok_or_else(|| {
                    format!(
                        "joint {} names an unknown parent link {}",
                        joint.name, joint.parent.link
                    )
                })?;
            let child = *link_by_name.get(joint.child.link.as_str()).ok_or_else(|| {
                format!(
                    "joint {} names an unknown child link {}",
                    joint.name, joint.child.link
                )
            })?;
            children[parent].push(j);
            parent_joint[child] = Some(j);
        }
        Ok(Analysis {
            urdf,
            link_by_name,
            children,
            parent_joint,
        })
    }

    fn child_link(&self, joint: usize) -> usize {
        // Checked in `new`.
        self.link_by_name[self.urdf.joints[joint].child.link.as_str()]
    }

    fn parent_link(&self, joint: usize) -> usize {
        self.link_by_name[self.urdf.joints[joint].parent.link.as_str()]
    }

    /// The links welded to `link` by fixed joints (itself included), depth first.
    fn welded_group(&self, link: usize) -> Vec<(usize, usize)> {
        let mut out = vec![(link, 0)];
        let mut i = 0;
        while i < out.len() {
            let (l, depth) = out[i];
            for &j in &self.children[l] {
                if self.urdf.joints[j].joint_type == JointType::Fixed {
                    out.push((self.child_link(j), depth + 1));
                }
            }
            i += 1;
        }
        out
    }

    /// The movable joints directly below the welded group of `link`.
    fn movable_below(&self, link: usize) -> Vec<usize> {
        self.welded_group(link)
            .iter()
            .flat_map(|&(l, _)| self.children[l].iter().copied())
            .filter(|&j| self.urdf.joints[j].joint_type != JointType::Fixed)
            .collect()
    }

    fn into_model(self, urdf: Robot, origin: &str, mesh_dir: &Path) -> Result<RobotModel, String> {
        let roots: Vec<usize> = (0..self.urdf.links.len())
            .filter(|&l| self.parent_joint[l].is_none())
            .collect();
        let [root] = roots[..] else {
            return Err(format!("expected one root link, found {}", roots.len()));
        };
        let leg_roots = self.movable_below(root);
        if leg_roots.len() != 4 {
            return Err(format!(
                "expected 4 legs (movable joints below the root's welded links), found {}",
                leg_roots.len()
            ));
        }
        let trunk = self.parent_link(leg_roots[0]);
        if leg_roots.iter().any(|&j| self.parent_link(j) != trunk) {
            return Err("the four legs must hang from one trunk link".to_owned());
        }
        let mut legs: [Option<(Vec<usize>, Foot)>; 4] = Default::default();
        for &leg_root in &leg_roots {
            let joint = &self.urdf.joints[leg_root];
            let [x, y, _] = joint.origin.xyz.0;
            let leg = match (x > 0.0, y > 0.0) {
                (true, true) => Leg::LF,
                (true, false) => Leg::RF,
                (false, true) => Leg::LB,
                (false, false) => Leg::RB,
            };
            if legs[leg.index()].is_some() {
                return Err(format!(
                    "two legs sit in the {leg} quadrant of the trunk (joint {} at x {x}, y {y})",
                    joint.name
                ));
            }
            legs[leg.index()] = Some(self.leg_chain(leg, leg_root)?);
        }
        let mut joints = Vec::with_capacity(12);
        let mut feet = Vec::with_capacity(4);
        for (leg, entry) in Leg::ALL.into_iter().zip(legs) {
            let (chain, foot) = entry.ok_or_else(|| format!("no {leg} leg"))?;
            for (role, j) in JointRole::IN_CHAIN_ORDER.into_iter().zip(chain) {
                joints.push(self.actuated(leg, role, j)?);
            }
            feet.push(foot);
        }
        let feet: [Foot; 4] = feet
            .try_into()
            .map_err(|_| "expected four feet".to_owned())?;
        let mass_kg = self.urdf.links.iter().map(|l| l.inertial.mass.value).sum();
        Ok(RobotModel {
            name: self.urdf.name.clone(),
            origin: origin.to_owned(),
            joints,
            feet,
            trunk_link_name: self.urdf.links[trunk].name.clone(),
            mass_kg,
            trunk_urdf_link: trunk,
            urdf,
            mesh_dir: mesh_dir.to_owned(),
        })
    }

    /// The three revolute joints of a leg, in chain order, and its foot.
    fn leg_chain(&self, leg: Leg, leg_root: usize) -> Result<(Vec<usize>, Foot), String> {
        let mut chain = vec![leg_root];
        loop {
            let last = chain[chain.len() - 1];
            if !is_revolute(&self.urdf.joints[last].joint_type) {
                return Err(format!(
                    "leg {leg}: joint {} is {:?}; legs need revolute joints",
                    self.urdf.joints[last].name, self.urdf.joints[last].joint_type
                ));
            }
            let below = self.movable_below(self.child_link(last));
            match below[..] {
                [] => break,
                [next] => chain.push(next),
                _ => {
                    return Err(format!(
                        "leg {leg}: link {} has {} movable child joints; a leg is one chain",
                        self.urdf.joints[last].child.link,
                        below.len()
                    ));
                }
            }
        }
        if chain.len() != 3 {
            let names: Vec<&str> = chain
                .iter()
                .map(|&j| self.urdf.joints[j].name.as_str())
                .collect();
            return Err(format!(
                "leg {leg} has {} revolute joints ({}); need 3 (hip ab/ad, hip flexion, knee)",
                chain.len(),
                names.join(", ")
            ));
        }
        let shank = self.child_link(chain[2]);
        // The deepest sphere collision welded to the shank is the foot.
        let foot = self
            .welded_group(shank)
            .into_iter()
            .rev()
            .find_map(|(l, _)| {
                self.urdf.links[l]
                    .collision
                    .iter()
                    .find_map(|c| match c.geometry {
                        Geometry::Sphere { radius } => Some(Foot {
                            link_name: self.urdf.links[l].name.clone(),
                            radius_m: radius,
                            center_in_link_m: c.origin.xyz.0,
                            urdf_link: l,
                        }),
                        _ => None,
                    })
            })
            .ok_or_else(|| {
                format!(
                    "leg {leg}: no sphere collision at the end of the chain (below link {}); the \
                     simulator needs a sphere foot",
                    self.urdf.links[shank].name
                )
            })?;
        Ok((chain, foot))
    }

    fn actuated(&self, leg: Leg, role: JointRole, j: usize) -> Result<ActuatedJoint, String> {
        let joint = &self.urdf.joints[j];
        let effort = joint.limit.effort;
        if !(effort.is_finite() && effort > 0.0) {
            return Err(format!(
                "joint {}: no positive <limit effort=...> (got {effort}); torques are clamped to it",
                joint.name
            ));
        }
        let position_limits_rad = match joint.joint_type {
            JointType::Revolute => Some([joint.limit.lower, joint.limit.upper]),
            _ => None,
        };
        let (damping, friction) = joint
            .dynamics
            .as_ref()
            .map(|d| (d.damping, d.friction))
            .unwrap_or((0.0, 0.0));
        Ok(ActuatedJoint {
            name: joint.name.clone(),
            leg,
            role,
            effort_limit_nm: effort,
            position_limits_rad,
            damping_nms_per_rad: damping.max(0.0),
            friction_nm: friction.max(0.0),
            urdf_joint: j,
        })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn canine_has_twelve_joints_in_wire_order_with_urdf_effort_limits() {
        let model = RobotModel::canine().unwrap();
        let names = model.joint_names();
        assert_eq!(&names[..3], ["LF_haa", "LF_hfe", "LF_kfe"]);
        assert_eq!(&names[9..], ["RB_haa", "RB_hfe", "RB_kfe"]);
        assert_eq!(model.joints[0].effort_limit_nm, 30.0);
        assert_eq!(model.joints[2].effort_limit_nm, 40.0);
        assert_eq!(model.feet[0].link_name, "LF_shank");
        assert_eq!(model.feet[0].center_in_link_m, [0.0, 0.0, -0.225]);
        assert!((model.mass_kg - 18.0).abs() < 1e-9);
    }

    #[test]
    fn a1_legs_are_classified_by_geometry_not_by_name() {
        let model = RobotModel::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/unitree-a1.urdf"
        ))
        .unwrap();
        // The A1 calls its legs FR, FL, RR, RL; wire order is LF, RF, LB, RB.
        let hips: Vec<&str> = model
            .joints
            .iter()
            .step_by(3)
            .map(|j| j.name.as_str())
            .collect();
        assert_eq!(
            hips,
            [
                "FL_hip_joint",
                "FR_hip_joint",
                "RL_hip_joint",
                "RR_hip_joint"
            ]
        );
        assert_eq!(model.joints[2].name, "FL_calf_joint");
        assert_eq!(model.feet[3].link_name, "RR_calf");
        assert_eq!(model.trunk_link_name, "trunk");
    }

    #[test]
    fn a_joint_without_effort_limit_is_refused_by_name() {
        let text = CANINE_URDF.replacen("effort=\"35\"", "effort=\"0\"", 1);
        let err = RobotModel::from_urdf_str(&text, "test", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(err.contains("LF_hfe") && err.contains("effort"), "{err}");
    }
}
