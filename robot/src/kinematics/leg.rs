//! One leg as a chain of three revolute joints: forward kinematics and the foot Jacobian.

use foothold_protocol::Leg;
use nalgebra::{Isometry3, Matrix3, Unit, UnitQuaternion, Vector3};

use super::inertia::RigidBodyInertia;

/// Index of the hip ab/adduction joint in a leg's `[_; 3]` arrays.
pub const HAA: usize = 0;
/// Index of the hip flexion/extension joint in a leg's `[_; 3]` arrays.
pub const HFE: usize = 1;
/// Index of the knee flexion/extension joint in a leg's `[_; 3]` arrays.
pub const KFE: usize = 2;

/// Limits of one joint, as the URDF gives them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lowest angle, rad (`-inf` for a continuous joint).
    pub lower_rad: f64,
    /// Highest angle, rad (`+inf` for a continuous joint).
    pub upper_rad: f64,
    /// Largest torque magnitude the actuator may apply, N m.
    pub effort_nm: f64,
    /// Largest speed magnitude, rad/s (`+inf` when the URDF gives 0, i.e. none).
    pub velocity_radps: f64,
}

impl JointLimits {
    /// `q_rad` moved into `[lower, upper]`.
    pub fn clamp(&self, q_rad: f64) -> f64 {
        q_rad.clamp(self.lower_rad, self.upper_rad)
    }

    /// Distance to the nearer limit, rad (negative outside the range).
    pub fn margin_rad(&self, q_rad: f64) -> f64 {
        (q_rad - self.lower_rad).min(self.upper_rad - q_rad)
    }
}

/// One revolute joint of a leg, with the fixed transforms before it folded in.
#[derive(Clone, Debug)]
pub(crate) struct ChainJoint {
    /// URDF joint name.
    pub(crate) name: String,
    /// Pose of the joint frame in the previous moving frame (the body for the first joint).
    pub(crate) prev_from_joint: Isometry3<f64>,
    /// Rotation axis in the joint frame, unit length.
    pub(crate) axis: Unit<Vector3<f64>>,
    /// Limits from the URDF.
    pub(crate) limits: JointLimits,
}

/// Kinematics of one leg: foot position and Jacobian in the body (trunk) frame from the three
/// joint angles `q = [haa, hfe, kfe]`, rad. Everything here is fixed-size and allocation-free.
#[derive(Clone, Debug)]
pub struct LegKinematics {
    pub(crate) leg: Leg,
    pub(crate) joints: [ChainJoint; 3],
    /// The foot point in the frame of the link after the knee, m.
    pub(crate) foot_in_shank: Vector3<f64>,
    pub(crate) foot_radius_m: f64,
    pub(crate) foot_link: String,
    /// Mass lumped onto each moving frame (child of joint i), in that frame.
    pub(crate) segments: [RigidBodyInertia; 3],
    /// A bent-knee configuration with the foot below the hip, used to seed inverse kinematics.
    pub(crate) nominal_q: [f64; 3],
    /// Largest distance from the hip to the foot over the joint ranges, m.
    pub(crate) max_reach_m: f64,
}

impl LegKinematics {
    /// Which leg this is (classified by hip position, not by name).
    pub fn leg(&self) -> Leg {
        self.leg
    }

    /// URDF joint names in order `[haa, hfe, kfe]`.
    pub fn joint_names(&self) -> [&str; 3] {
        [
            self.joints[HAA].name.as_str(),
            self.joints[HFE].name.as_str(),
            self.joints[KFE].name.as_str(),
        ]
    }

    /// Joint limits in order `[haa, hfe, kfe]`.
    pub fn joint_limits(&self) -> [JointLimits; 3] {
        [
            self.joints[HAA].limits,
            self.joints[HFE].limits,
            self.joints[KFE].limits,
        ]
    }

    /// Effort (torque) limits in order `[haa, hfe, kfe]`, N m.
    pub fn effort_limits_nm(&self) -> [f64; 3] {
        self.joint_limits().map(|l| l.effort_nm)
    }

    /// Radius of the foot's collision sphere, m (0 when the URDF has none).
    pub fn foot_radius_m(&self) -> f64 {
        self.foot_radius_m
    }

    /// Name of the link whose origin (or sphere centre) is the foot point.
    pub fn foot_link_name(&self) -> &str {
        &self.foot_link
    }

    /// The hip (first joint) origin in the body frame, m.
    pub fn hip_in_body(&self) -> Vector3<f64> {
        self.joints[HAA].prev_from_joint.translation.vector
    }

    /// A bent-knee configuration with the foot roughly below the hip, inside the limits, rad.
    pub fn nominal_q(&self) -> [f64; 3] {
        self.nominal_q
    }

    /// Largest distance from the hip (first joint origin) to the foot within the joint limits, m.
    pub fn max_reach_m(&self) -> f64 {
        self.max_reach_m
    }

    /// `q` with each angle moved inside its limits.
    pub fn clamp_to_limits(&self, q: &[f64; 3]) -> [f64; 3] {
        [
            self.joints[HAA].limits.clamp(q[HAA]),
            self.joints[HFE].limits.clamp(q[HFE]),
            self.joints[KFE].limits.clamp(q[KFE]),
        ]
    }

    /// Pose in the body frame of the link after each joint (hip, thigh, shank), for angles `q`.
    pub fn body_from_links(&self, q: &[f64; 3]) -> [Isometry3<f64>; 3] {
        let mut frames = [Isometry3::identity(); 3];
        let mut body_from_prev = Isometry3::identity();
        for (i, joint) in self.joints.iter().enumerate() {
            let rotation = UnitQuaternion::from_axis_angle(&joint.axis, q[i]);
            body_from_prev = body_from_prev * joint.prev_from_joint * rotation;
            frames[i] = body_from_prev;
        }
        frames
    }

    /// Foot position in the body frame, m (forward kinematics).
    pub fn foot_in_body(&self, q: &[f64; 3]) -> Vector3<f64> {
        let frames = self.body_from_links(q);
        frames[KFE]
            .transform_point(&self.foot_in_shank.into())
            .coords
    }

    /// Foot Jacobian `d foot_in_body / d q`, m/rad; column `i` belongs to joint `i`.
    pub fn jacobian(&self, q: &[f64; 3]) -> Matrix3<f64> {
        self.foot_and_jacobian(q).1
    }

    /// Foot position (m) and Jacobian (m/rad) together, sharing the frame computation.
    ///
    /// Column `i` is `axis_i x (foot - origin_i)`, both in the body frame: the velocity of the foot
    /// point for a unit rate of joint `i` alone.
    pub fn foot_and_jacobian(&self, q: &[f64; 3]) -> (Vector3<f64>, Matrix3<f64>) {
        let frames = self.body_from_links(q);
        let foot = frames[KFE]
            .transform_point(&self.foot_in_shank.into())
            .coords;
        let mut jacobian = Matrix3::zeros();
        for (i, frame) in frames.iter().enumerate() {
            // The joint frame and the child link frame share origin and axis (the rotation is
            // about the axis itself), so the child frame gives both.
            let axis_in_body = frame.rotation * self.joints[i].axis.into_inner();
            let origin_in_body = frame.translation.vector;
            jacobian.set_column(i, &axis_in_body.cross(&(foot - origin_in_body)));
        }
        (foot, jacobian)
    }

    /// Velocity of the foot point (the centre of the foot sphere) in the body's axes, m/s, when
    /// the sphere rolls without slipping on a surface of unit normal `normal_in_body` while the
    /// body turns at `body_angular_velocity_radps` (body axes): `w_foot x (r n)`, with `w_foot`
    /// the foot link's angular velocity, the body's plus `sum axis_i qd_i`. A planted ball foot
    /// is not a fixed point: its centre rolls by `r` per radian the shank turns, about a
    /// centimetre per step, which stance odometry must not mistake for body motion.
    pub fn rolling_velocity_in_body(
        &self,
        q: &[f64; 3],
        qd_radps: &[f64; 3],
        body_angular_velocity_radps: &Vector3<f64>,
        normal_in_body: &Vector3<f64>,
    ) -> Vector3<f64> {
        let frames = self.body_from_links(q);
        let mut foot_angular_velocity = *body_angular_velocity_radps;
        for (i, frame) in frames.iter().enumerate() {
            foot_angular_velocity +=
                frame.rotation * self.joints[i].axis.into_inner() * qd_radps[i];
        }
        foot_angular_velocity.cross(&(normal_in_body * self.foot_radius_m))
    }

    /// Joint origins (hip, hip flexion, knee) in the body frame, m: for drawing the leg.
    pub fn joint_origins_in_body(&self, q: &[f64; 3]) -> [Vector3<f64>; 3] {
        self.body_from_links(q).map(|f| f.translation.vector)
    }

    /// Mass properties of the leg's links at angles `q`, in the body frame.
    pub fn inertia_in_body(&self, q: &[f64; 3]) -> RigidBodyInertia {
        let frames = self.body_from_links(q);
        let mut total = RigidBodyInertia::ZERO;
        for (segment, frame) in self.segments.iter().zip(frames.iter()) {
            total = total.combined(&segment.transformed(frame));
        }
        total
    }

    /// Total mass of the leg's links, kg.
    pub fn mass_kg(&self) -> f64 {
        self.segments.iter().map(|s| s.mass_kg).sum()
    }
}
