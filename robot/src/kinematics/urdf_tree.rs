//! The URDF's links and joints as an indexed tree, and the fixed transforms between its links.

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use urdf_rs::{JointType, Robot};

use super::error::KinematicsError;
use super::inertia::RigidBodyInertia;

/// How a joint moves, as far as the leg model cares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum JointKind {
    /// Revolute or continuous: an actuated leg joint.
    Actuated,
    /// Rigid: folded into the transforms.
    Fixed,
}

/// A URDF robot as a tree with a single root: links and joints by index.
pub(crate) struct UrdfTree<'a> {
    pub(crate) robot: &'a Robot,
    /// Per joint: parent and child link indices, and kind.
    pub(crate) joint_parent: Vec<usize>,
    pub(crate) joint_child: Vec<usize>,
    pub(crate) joint_kind: Vec<JointKind>,
    /// Per joint: pose of the joint frame in the parent link frame.
    pub(crate) parent_from_joint: Vec<Isometry3<f64>>,
    /// Per link: the joint whose child it is (`None` only for the root).
    pub(crate) parent_joint: Vec<Option<usize>>,
    /// Per link: joints whose parent it is, in file order.
    pub(crate) child_joints: Vec<Vec<usize>>,
    /// Per joint: how many actuated joints lie strictly between the root and it.
    pub(crate) actuated_above: Vec<usize>,
}

/// `xyz` + `rpy` (URDF: fixed-axis roll, pitch, yaw, i.e. `Rz(y) Ry(p) Rx(r)`) as an isometry.
pub(crate) fn pose_to_isometry(
    pose: &urdf_rs::Pose,
    name: &str,
) -> Result<Isometry3<f64>, KinematicsError> {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    if ![x, y, z, roll, pitch, yaw].iter().all(|v| v.is_finite()) {
        return Err(KinematicsError::NonFinite {
            name: name.to_owned(),
            what: "origin",
        });
    }
    Ok(Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    ))
}

/// A link's `<inertial>` in the link frame.
pub(crate) fn link_inertia(link: &urdf_rs::Link) -> Result<RigidBodyInertia, KinematicsError> {
    let inertial = &link.inertial;
    let mass_kg = inertial.mass.value;
    let i = &inertial.inertia;
    let values = [mass_kg, i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
    if !values.iter().all(|v| v.is_finite()) {
        return Err(KinematicsError::NonFinite {
            name: link.name.clone(),
            what: "inertial",
        });
    }
    if mass_kg < 0.0 {
        return Err(KinematicsError::BadInertia {
            link: link.name.clone(),
            reason: format!("negative mass {mass_kg} kg"),
        });
    }
    let inertia = Matrix3::new(
        i.ixx, i.ixy, i.ixz, //
        i.ixy, i.iyy, i.iyz, //
        i.ixz, i.iyz, i.izz,
    );
    let link_from_inertial = pose_to_isometry(&inertial.origin, &link.name)?;
    Ok(RigidBodyInertia {
        mass_kg,
        com_m: Vector3::zeros(),
        inertia_about_com_kgm2: inertia,
    }
    .transformed(&link_from_inertial))
}

impl<'a> UrdfTree<'a> {
    /// Index the robot and check that it is one tree of revolute, continuous and fixed joints.
    pub(crate) fn new(robot: &'a Robot) -> Result<Self, KinematicsError> {
        let mut link_index: HashMap<&str, usize> = HashMap::with_capacity(robot.links.len());
        for (i, link) in robot.links.iter().enumerate() {
            if link_index.insert(link.name.as_str(), i).is_some() {
                return Err(KinematicsError::NotATree(format!(
                    "link `{}` is defined twice",
                    link.name
                )));
            }
        }
        let n_links = robot.links.len();
        let n_joints = robot.joints.len();
        let mut tree = UrdfTree {
            robot,
            joint_parent: Vec::with_capacity(n_joints),
            joint_child: Vec::with_capacity(n_joints),
            joint_kind: Vec::with_capacity(n_joints),
            parent_from_joint: Vec::with_capacity(n_joints),
            parent_joint: vec![None; n_links],
            child_joints: vec![Vec::new(); n_links],
            actuated_above: vec![0; n_joints],
        };
        for (j, joint) in robot.joints.iter().enumerate() {
            let find = |name: &str| {
                link_index.get(name).copied().ok_or_else(|| {
                    KinematicsError::NotATree(format!(
                        "joint `{}` names unknown link `{name}`",
                        joint.name
                    ))
                })
            };
            let parent = find(&joint.parent.link)?;
            let child = find(&joint.child.link)?;
            let kind = match joint.joint_type {
                JointType::Revolute | JointType::Continuous => JointKind::Actuated,
                JointType::Fixed => JointKind::Fixed,
                ref other => {
                    return Err(KinematicsError::UnsupportedJoint {
                        joint: joint.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    });
                }
            };
            if tree.parent_joint[child].is_some() {
                return Err(KinematicsError::NotATree(format!(
                    "link `{}` is the child of more than one joint",
                    joint.child.link
                )));
            }
            tree.parent_joint[child] = Some(j);
            tree.child_joints[parent].push(j);
            tree.joint_parent.push(parent);
            tree.joint_child.push(child);
            tree.joint_kind.push(kind);
            tree.parent_from_joint
                .push(pose_to_isometry(&joint.origin, &joint.name)?);
        }
        let roots: Vec<usize> = (0..n_links)
            .filter(|&l| tree.parent_joint[l].is_none())
            .collect();
        let [root] = roots[..] else {
            return Err(KinematicsError::NotATree(format!(
                "expected one root link, found {}: {:?}",
                roots.len(),
                roots
                    .iter()
                    .map(|&l| robot.links[l].name.as_str())
                    .collect::<Vec<_>>()
            )));
        };
        // Walk down from the root, counting actuated joints; every link must be reached.
        let mut reached = vec![false; n_links];
        let mut stack = vec![(root, 0usize)];
        while let Some((link, above)) = stack.pop() {
            reached[link] = true;
            for &j in &tree.child_joints[link] {
                tree.actuated_above[j] = above;
                let below = above + usize::from(tree.joint_kind[j] == JointKind::Actuated);
                stack.push((tree.joint_child[j], below));
            }
        }
        if let Some(l) = reached.iter().position(|r| !r) {
            return Err(KinematicsError::NotATree(format!(
                "link `{}` is not connected to the root (a cycle?)",
                robot.links[l].name
            )));
        }
        Ok(tree)
    }

    /// Link name by index.
    pub(crate) fn link_name(&self, link: usize) -> &str {
        &self.robot.links[link].name
    }

    /// Joint name by index.
    pub(crate) fn joint_name(&self, joint: usize) -> &str {
        &self.robot.joints[joint].name
    }

    /// Links from the root down to `link`, both included.
    pub(crate) fn path_from_root(&self, link: usize) -> Vec<usize> {
        let mut path = vec![link];
        let mut current = link;
        while let Some(j) = self.parent_joint[current] {
            current = self.joint_parent[j];
            path.push(current);
        }
        path.reverse();
        path
    }

    /// All joints in the subtree below `link`, in depth-first order.
    pub(crate) fn joints_below(&self, link: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut stack: Vec<usize> = self.child_joints[link].iter().rev().copied().collect();
        while let Some(j) = stack.pop() {
            out.push(j);
            stack.extend(self.child_joints[self.joint_child[j]].iter().rev().copied());
        }
        out
    }

    /// `ancestor_from_link` for a link below `ancestor` connected to it by fixed joints only;
    /// `None` if an actuated joint lies between or `ancestor` is not above `link`.
    pub(crate) fn fixed_transform_down(
        &self,
        ancestor: usize,
        link: usize,
    ) -> Option<Isometry3<f64>> {
        // Walking up: current_from_link = parent_from_joint * previous current_from_link.
        let mut current_from_link = Isometry3::identity();
        let mut current = link;
        while current != ancestor {
            let j = self.parent_joint[current]?;
            if self.joint_kind[j] != JointKind::Fixed {
                return None;
            }
            current_from_link = self.parent_from_joint[j] * current_from_link;
            current = self.joint_parent[j];
        }
        Some(current_from_link)
    }

    /// Every link connected to `start` through fixed joints only (up or down the tree), with
    /// `start_from_link`. Includes `start` itself.
    pub(crate) fn fixed_group(&self, start: usize) -> Vec<(usize, Isometry3<f64>)> {
        let mut out = vec![(start, Isometry3::identity())];
        let mut visited = vec![false; self.robot.links.len()];
        visited[start] = true;
        let mut next = 0;
        while next < out.len() {
            let (link, start_from_link) = out[next];
            next += 1;
            for &j in &self.child_joints[link] {
                let child = self.joint_child[j];
                if self.joint_kind[j] == JointKind::Fixed && !visited[child] {
                    visited[child] = true;
                    out.push((child, start_from_link * self.parent_from_joint[j]));
                }
            }
            if let Some(j) = self.parent_joint[link] {
                let parent = self.joint_parent[j];
                if self.joint_kind[j] == JointKind::Fixed && !visited[parent] {
                    visited[parent] = true;
                    out.push((
                        parent,
                        start_from_link * self.parent_from_joint[j].inverse(),
                    ));
                }
            }
        }
        out
    }
}
