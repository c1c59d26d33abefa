//! The robot's shape for the viewer, from its URDF: each link's collision (or visual) primitives
//! and the forward kinematics of the whole tree for a set of joint angles.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

/// A primitive shape in its link's frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A box with these half extents, m.
    Box {
        /// Half extents, m.
        half_size_m: [f32; 3],
    },
    /// A sphere, m.
    Sphere {
        /// Radius, m.
        radius_m: f32,
    },
    /// A cylinder along its local z, m.
    Cylinder {
        /// Radius, m.
        radius_m: f32,
        /// Length, m.
        length_m: f32,
    },
    /// A capsule along its local z, m (`length_m` between the cap centres).
    Capsule {
        /// Radius, m.
        radius_m: f32,
        /// Length, m.
        length_m: f32,
    },
}

/// One link's shapes.
#[derive(Clone, Debug)]
pub struct LinkShapes {
    /// URDF link name.
    pub link: String,
    /// Shapes with their pose in the link frame (`link_from_shape`).
    pub shapes: Vec<(Isometry3<f64>, Shape)>,
}

#[derive(Clone, Debug)]
struct Joint {
    name: String,
    parent: String,
    child: String,
    parent_from_joint: Isometry3<f64>,
    axis: Unit<Vector3<f64>>,
    kind: JointKind,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum JointKind {
    Fixed,
    Revolute,
    Prismatic,
}

/// Why a URDF cannot be drawn.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// urdf-rs could not read it.
    #[error("cannot read URDF: {0}")]
    Parse(String),
    /// No link is free of a parent joint.
    #[error("URDF has no root link")]
    NoRoot,
}

/// The robot as the viewer draws it.
#[derive(Clone, Debug)]
pub struct RobotModel {
    root: String,
    /// Joints in topological order (parents before children).
    joints: Vec<Joint>,
    links: Vec<LinkShapes>,
}

fn isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = *pose.xyz;
    let [r, p, yaw] = *pose.rpy;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    )
}

fn shape(geometry: &urdf_rs::Geometry) -> Option<Shape> {
    match geometry {
        urdf_rs::Geometry::Box { size } => Some(Shape::Box {
            half_size_m: [
                size[0] as f32 / 2.0,
                size[1] as f32 / 2.0,
                size[2] as f32 / 2.0,
            ],
        }),
        urdf_rs::Geometry::Sphere { radius } => Some(Shape::Sphere {
            radius_m: *radius as f32,
        }),
        urdf_rs::Geometry::Cylinder { radius, length } => Some(Shape::Cylinder {
            radius_m: *radius as f32,
            length_m: *length as f32,
        }),
        urdf_rs::Geometry::Capsule { radius, length } => Some(Shape::Capsule {
            radius_m: *radius as f32,
            length_m: *length as f32,
        }),
        // Meshes are often missing (`package://` paths); the collision primitives suffice.
        urdf_rs::Geometry::Mesh { .. } => None,
    }
}

impl RobotModel {
    /// Reads a URDF file.
    pub fn from_file(path: &Path) -> Result<Self, ModelError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ModelError::Parse(format!("{}: {e}", path.display())))?;
        Self::from_urdf_str(&text)
    }

    /// Reads URDF text.
    pub fn from_urdf_str(text: &str) -> Result<Self, ModelError> {
        let robot =
            urdf_rs::read_from_string(text).map_err(|e| ModelError::Parse(e.to_string()))?;
        let children: std::collections::HashSet<&str> =
            robot.joints.iter().map(|j| j.child.link.as_str()).collect();
        let root = robot
            .links
            .iter()
            .find(|l| !children.contains(l.name.as_str()))
            .ok_or(ModelError::NoRoot)?
            .name
            .clone();
        // Topological order by breadth-first walk from the root.
        let mut joints = Vec::with_capacity(robot.joints.len());
        let mut frontier = vec![root.clone()];
        while let Some(parent) = frontier.pop() {
            for j in robot.joints.iter().filter(|j| j.parent.link == parent) {
                let kind = match j.joint_type {
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                        JointKind::Revolute
                    }
                    urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                    _ => JointKind::Fixed,
                };
                let [ax, ay, az] = *j.axis.xyz;
                let axis =
                    Unit::try_new(Vector3::new(ax, ay, az), 1e-9).unwrap_or(Vector3::x_axis());
                joints.push(Joint {
                    name: j.name.clone(),
                    parent: parent.clone(),
                    child: j.child.link.clone(),
                    parent_from_joint: isometry(&j.origin),
                    axis,
                    kind,
                });
                frontier.push(j.child.link.clone());
            }
        }
        let links = robot
            .links
            .iter()
            .map(|link| {
                let mut shapes: Vec<_> = link
                    .collision
                    .iter()
                    .filter_map(|c| Some((isometry(&c.origin), shape(&c.geometry)?)))
                    .collect();
                if shapes.is_empty() {
                    shapes = link
                        .visual
                        .iter()
                        .filter_map(|v| Some((isometry(&v.origin), shape(&v.geometry)?)))
                        .collect();
                }
                LinkShapes {
                    link: link.name.clone(),
                    shapes,
                }
            })
            .collect();
        Ok(RobotModel {
            root,
            joints,
            links,
        })
    }

    /// The root (trunk) link's name.
    pub fn root(&self) -> &str {
        &self.root
    }

    /// Every link's shapes.
    pub fn links(&self) -> &[LinkShapes] {
        &self.links
    }

    /// `root_from_link` of every link for the joint positions given by name (missing joints
    /// read 0).
    pub fn link_poses(
        &self,
        joint_positions: &HashMap<&str, f64>,
    ) -> HashMap<String, Isometry3<f64>> {
        let mut poses = HashMap::with_capacity(self.joints.len() + 1);
        poses.insert(self.root.clone(), Isometry3::identity());
        for joint in &self.joints {
            let Some(parent) = poses.get(&joint.parent).copied() else {
                continue;
            };
            let q = joint_positions
                .get(joint.name.as_str())
                .copied()
                .unwrap_or(0.0);
            let q = if q.is_finite() { q } else { 0.0 };
            let motion = match joint.kind {
                JointKind::Fixed => Isometry3::identity(),
                JointKind::Revolute => Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&joint.axis, q),
                ),
                JointKind::Prismatic => Isometry3::from_parts(
                    Translation3::from(joint.axis.into_inner() * q),
                    UnitQuaternion::identity(),
                ),
            };
            poses.insert(
                joint.child.clone(),
                parent * joint.parent_from_joint * motion,
            );
        }
        poses
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO_LINKS: &str = r#"<robot name="t">
      <link name="base"><collision><geometry><box size="0.4 0.2 0.1"/></geometry></collision></link>
      <link name="arm"><collision><origin xyz="0 0 -0.1"/><geometry><cylinder radius="0.02" length="0.2"/></geometry></collision></link>
      <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
        <origin xyz="0.2 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="10"/></joint>
    </robot>"#;

    #[test]
    fn forward_kinematics_rotates_children_about_the_joint_axis() {
        let model = RobotModel::from_urdf_str(TWO_LINKS).expect("parses");
        assert_eq!(model.root(), "base");
        let q = std::f64::consts::FRAC_PI_2;
        let poses = model.link_poses(&HashMap::from([("j", q)]));
        let arm = poses["arm"];
        // The arm's -z tip (0, 0, -0.2) rotated +90 deg about y goes to (-0.2, 0, 0) from the joint.
        let tip = arm * nalgebra::Point3::new(0.0, 0.0, -0.2);
        assert!((tip - nalgebra::Point3::new(0.0, 0.0, 0.0)).norm() < 1e-12);
        assert_eq!(model.links().len(), 2);
    }
}
