//! Fixed joints merged away: every link welded to its parent by a `fixed` joint is folded into
//! that parent (mass, centre of mass and inertia combined exactly, collisions and visuals moved
//! into the parent's frame, child joints re-attached), as Gazebo's URDF import does.
//!
//! Physically nothing changes (a weld is a weld), but the multibody gets fewer links, and rapier's
//! per-substep mass-matrix update costs a term per link: the canine goes from 17 links to 13,
//! the Unitree A1 from 23 to 13. An empty root welded to one child (the A1's `base`) is dropped
//! instead, so the trunk keeps its own frame.

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use urdf_rs::{Inertia, JointType, Pose, Robot, Vec3};

fn isometry(pose: &Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

fn pose(iso: &Isometry3<f64>) -> Pose {
    let t = iso.translation.vector;
    let (roll, pitch, yaw) = iso.rotation.euler_angles();
    Pose {
        xyz: Vec3([t.x, t.y, t.z]),
        rpy: Vec3([roll, pitch, yaw]),
    }
}

fn inertia_matrix(i: &Inertia) -> Matrix3<f64> {
    Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    )
}

fn is_empty(link: &urdf_rs::Link) -> bool {
    link.inertial.mass.value <= 0.0 && link.collision.is_empty()
}

/// Returns `robot` with its fixed joints merged away.
pub(crate) fn lump_fixed_joints(robot: &Robot) -> Robot {
    let mut robot = robot.clone();
    drop_empty_welded_root(&mut robot);
    while let Some(j) = robot
        .joints
        .iter()
        .position(|j| j.joint_type == JointType::Fixed)
    {
        let joint = robot.joints.remove(j);
        let Some(child_i) = robot.links.iter().position(|l| l.name == joint.child.link) else {
            continue;
        };
        let child = robot.links.remove(child_i);
        let Some(parent) = robot.links.iter_mut().find(|l| l.name == joint.parent.link) else {
            continue;
        };
        let parent_from_child = isometry(&joint.origin);
        merge_inertial(parent, &child, &parent_from_child);
        for mut c in child.collision {
            c.origin = pose(&(parent_from_child * isometry(&c.origin)));
            parent.collision.push(c);
        }
        for mut v in child.visual {
            v.origin = pose(&(parent_from_child * isometry(&v.origin)));
            parent.visual.push(v);
        }
        let parent_name = parent.name.clone();
        for other in robot
            .joints
            .iter_mut()
            .filter(|o| o.parent.link == child.name)
        {
            other.parent.link = parent_name.clone();
            other.origin = pose(&(parent_from_child * isometry(&other.origin)));
        }
    }
    robot
}

/// A massless, collision-free root with a single fixed child is only an anchor for the
/// floating base (URDFs often start with one, e.g. `base`): drop it so the child (the trunk) is the root with its own frame.
fn drop_empty_welded_root(robot: &mut Robot) {
    loop {
        let is_child = |name: &str| robot.joints.iter().any(|j| j.child.link == name);
        let Some(root_i) = robot.links.iter().position(|l| !is_child(&l.name)) else {
            return;
        };
        let root_name = robot.links[root_i].name.clone();
        let below: Vec<usize> = robot
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.parent.link == root_name)
            .map(|(i, _)| i)
            .collect();
        let [j] = below[..] else { return };
        if robot.joints[j].joint_type != JointType::Fixed || !is_empty(&robot.links[root_i]) {
            return;
        }
        robot.joints.remove(j);
        robot.links.remove(root_i);
    }
}

/// Adds `child`'s mass properties, placed by `parent_from_child`, to `parent`'s.
fn merge_inertial(
    parent: &mut urdf_rs::Link,
    child: &urdf_rs::Link,
    parent_from_child: &Isometry3<f64>,
) {
    let m_p = parent.inertial.mass.value;
    let m_c = child.inertial.mass.value;
    let m = m_p + m_c;
    if m_c <= 0.0 {
        return;
    }
    let parent_from_pcom = isometry(&parent.inertial.origin);
    let parent_from_ccom = parent_from_child * isometry(&child.inertial.origin);
    let c_p = parent_from_pcom.translation.vector;
    let c_c = parent_from_ccom.translation.vector;
    let com = (c_p * m_p + c_c * m_c) / m;
    // Inertias about each body's own centre of mass, rotated into the parent frame, then moved
    // to the combined centre of mass (parallel axis theorem).
    let rotated = |rotation: &UnitQuaternion<f64>, i: &Inertia| {
        let r = rotation.to_rotation_matrix();
        r.matrix() * inertia_matrix(i) * r.matrix().transpose()
    };
    let shift =
        |mass: f64, d: Vector3<f64>| (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * mass;
    let inertia = rotated(&parent_from_pcom.rotation, &parent.inertial.inertia)
        + shift(m_p, c_p - com)
        + rotated(&parent_from_ccom.rotation, &child.inertial.inertia)
        + shift(m_c, c_c - com);
    parent.inertial.mass.value = m;
    parent.inertial.origin = pose(&Isometry3::from_parts(
        Translation3::from(Point3::from(com).coords),
        UnitQuaternion::identity(),
    ));
    parent.inertial.inertia = Inertia {
        ixx: inertia[(0, 0)],
        ixy: inertia[(0, 1)],
        ixz: inertia[(0, 2)],
        iyy: inertia[(1, 1)],
        iyz: inertia[(1, 2)],
        izz: inertia[(2, 2)],
    };
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    const A1: &str = include_str!("../tests/fixtures/unitree-a1.urdf");

    #[test]
    fn lumping_keeps_the_a1_mass_and_leaves_only_revolute_joints() {
        let robot = urdf_rs::read_from_string(A1).unwrap();
        let lumped = lump_fixed_joints(&robot);
        let mass = |r: &Robot| r.links.iter().map(|l| l.inertial.mass.value).sum::<f64>();
        assert!((mass(&robot) - mass(&lumped)).abs() < 1e-12);
        assert_eq!(lumped.links.len(), 13);
        assert!(
            lumped
                .joints
                .iter()
                .all(|j| j.joint_type == JointType::Revolute)
        );
        assert_eq!(lumped.links[0].name, "trunk");
    }

    #[test]
    fn a_welded_point_mass_lands_at_its_place_with_its_parallel_axis_inertia() {
        let text = r#"<robot name="t">
          <link name="a"><inertial><origin xyz="0 0 0"/><mass value="1"/>
            <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
          <link name="b"><inertial><origin xyz="0 0 0"/><mass value="1"/>
            <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
          <joint name="w" type="fixed"><parent link="a"/><child link="b"/>
            <origin xyz="2 0 0" rpy="0 0 1.0"/></joint>
        </robot>"#;
        let lumped = lump_fixed_joints(&urdf_rs::read_from_string(text).unwrap());
        let i = &lumped.links[0].inertial;
        assert!((i.mass.value - 2.0).abs() < 1e-12);
        assert!((i.origin.xyz.0[0] - 1.0).abs() < 1e-12);
        // Two unit masses 1 m either side of the COM along x: +2 about y and z.
        assert!((i.inertia.ixx - 1.0).abs() < 1e-12);
        assert!((i.inertia.iyy - 3.0).abs() < 1e-12);
        assert!((i.inertia.izz - 3.0).abs() < 1e-12);
    }
}
