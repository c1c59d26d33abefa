//! Ground truth for scoring: trunk pose and twist, foot contacts and forces from the narrow
//! phase, per-foot slip, the fall detector and progress to the goal.
//!
//! Contact forces are the solver's impulses of the last physics step divided by its length, read
//! from each foot collider's contact pairs: per solver contact, a normal impulse along the
//! manifold normal and a 2-D friction impulse in the solver's tangent basis (built from the
//! normal exactly as rapier builds it). A foot is in contact while its contact force exceeds a
//! threshold; it leaves contact only after staying below it for a release time, so a sliding
//! foot that chatters keeps its touchdown point. Slip (counted once the spawn has settled) is
//! the horizontal distance from that touchdown point, 0 in swing; the maximum is kept until the
//! first fall (as the paper's Table 2 counts it). The robot has fallen when trunk roll or pitch
//! leaves its limits or the trunk itself carries a contact force; the flag latches.

use foothold_protocol::{GroundTruth, Header, Pose as WirePose, Stamp, Twist, frames};
use nalgebra::{UnitQuaternion, Vector3};
use rapier3d::prelude::*;
use rapier3d::utils::OrthonormalBasis;

use crate::scenario::{InvalidField, check_positive, check_range};

/// Contact, slip and fall detection settings.
#[derive(Clone, Debug, PartialEq)]
pub struct TruthConfig {
    /// A foot is in contact while its contact force exceeds this, N. Default 1.
    pub contact_force_threshold_n: f64,
    /// A foot leaves contact after this long below the threshold, s. Default 0.01.
    pub contact_release_s: f64,
    /// Fall when |roll| exceeds this, rad. Default 0.8 (46 degrees).
    pub roll_limit_rad: f64,
    /// Fall when |pitch| exceeds this, rad. Default 1.1 (63 degrees; Stairs II is 36.9).
    pub pitch_limit_rad: f64,
    /// Fall when the trunk's contact force exceeds this, N. Default 1.
    pub trunk_contact_threshold_n: f64,
    /// Slip is measured from this sim time on, s: before it the feet settle from the spawn
    /// drop (a few millimetres while the legs take the load). Default 0.5.
    pub slip_from_s: f64,
}

impl Default for TruthConfig {
    fn default() -> Self {
        TruthConfig {
            contact_force_threshold_n: 1.0,
            contact_release_s: 0.01,
            roll_limit_rad: 0.8,
            pitch_limit_rad: 1.1,
            trunk_contact_threshold_n: 1.0,
            slip_from_s: 0.5,
        }
    }
}

impl TruthConfig {
    pub(crate) fn check(&self) -> Result<(), InvalidField> {
        check_positive(
            "truth.contact_force_threshold_n",
            self.contact_force_threshold_n,
            1.0e4,
        )?;
        check_range("truth.contact_release_s", self.contact_release_s, 0.0, 1.0)?;
        check_positive("truth.roll_limit_rad", self.roll_limit_rad, 3.2)?;
        check_positive("truth.pitch_limit_rad", self.pitch_limit_rad, 3.2)?;
        check_positive(
            "truth.trunk_contact_threshold_n",
            self.trunk_contact_threshold_n,
            1.0e4,
        )?;
        check_range("truth.slip_from_s", self.slip_from_s, 0.0, 1.0e5)
    }
}

/// Why the fall detector fired.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FallReason {
    /// Trunk roll beyond the limit, rad.
    Roll(f64),
    /// Trunk pitch beyond the limit, rad.
    Pitch(f64),
    /// The trunk touched the terrain with this force, N.
    TrunkContact(f64),
}

/// The physical state one ground-truth update reads.
pub(crate) struct PhysicsView<'a> {
    pub(crate) narrow_phase: &'a NarrowPhase,
    pub(crate) dt_s: f64,
    pub(crate) world_from_body: Pose,
    pub(crate) twist_in_world: Twist,
    pub(crate) joint_position_rad: &'a [f64],
    pub(crate) foot_colliders: [ColliderHandle; 4],
    pub(crate) foot_centers_in_world_m: [[f64; 3]; 4],
    pub(crate) trunk_colliders: &'a [ColliderHandle],
    pub(crate) goal_xy_m: [f64; 2],
}

/// Keeps the contact and slip state between ticks and the reused [`GroundTruth`] message.
#[derive(Clone, Debug)]
pub(crate) struct GroundTruthTracker {
    config: TruthConfig,
    last_contact_s: [f64; 4],
    touchdown_xy_m: [[f64; 2]; 4],
    fall: Option<FallReason>,
    truth: GroundTruth,
}

/// Total contact force on `collider` from its contact pairs, world frame, N.
pub(crate) fn contact_force_on(
    narrow_phase: &NarrowPhase,
    collider: ColliderHandle,
    dt_s: f64,
) -> Vector3<f64> {
    let mut impulse = Vector::ZERO;
    for pair in narrow_phase.contact_pairs_with(collider) {
        // The impulses are the ones applied to collider1; flip them for collider2.
        let sign: Real = if pair.collider1 == collider {
            1.0
        } else {
            -1.0
        };
        for manifold in pair.solver_manifolds() {
            let force_dir1 = -manifold.data.normal;
            let tangent1 = force_dir1.orthonormal_vector();
            let tangent2 = force_dir1.cross(tangent1);
            for contact in &manifold.data.solver_contacts {
                let id = contact.contact_indices()[0] as usize;
                let Some(point) = manifold.points.get(id) else {
                    continue;
                };
                let t = point.data.tangent_impulse;
                impulse +=
                    sign * (force_dir1 * point.data.impulse + tangent1 * t.x + tangent2 * t.y);
            }
        }
    }
    let inv_dt = if dt_s > 0.0 { 1.0 / dt_s } else { 0.0 };
    Vector3::new(impulse.x as f64, impulse.y as f64, impulse.z as f64) * inv_dt
}

/// `world_from_body` in wire form.
pub(crate) fn wire_pose(pose: &Pose) -> WirePose {
    let t = pose.translation;
    let q = pose.rotation;
    WirePose {
        translation_m: [t.x as f64, t.y as f64, t.z as f64],
        rotation_xyzw: [q.x as f64, q.y as f64, q.z as f64, q.w as f64],
    }
}

/// Roll and pitch of a rotation (ZYX Euler angles), rad.
pub(crate) fn roll_pitch(rotation: &UnitQuaternion<f64>) -> (f64, f64) {
    let (roll, pitch, _) = rotation.euler_angles();
    (roll, pitch)
}

impl GroundTruthTracker {
    pub(crate) fn new(config: TruthConfig, joints: usize) -> Self {
        GroundTruthTracker {
            config,
            last_contact_s: [f64::NEG_INFINITY; 4],
            touchdown_xy_m: [[0.0; 2]; 4],
            fall: None,
            truth: GroundTruth {
                header: Header::new(Stamp::default(), frames::WORLD, 0),
                joint_position_rad: vec![0.0; joints],
                ..GroundTruth::default()
            },
        }
    }

    /// Updates contacts, slip, the fall detector and the message at sim time `t_s`.
    pub(crate) fn update(&mut self, stamp: Stamp, seq: u64, t_s: f64, view: &PhysicsView<'_>) {
        let c = &self.config;
        let truth = &mut self.truth;
        truth.header.stamp = stamp;
        truth.header.seq = seq;
        truth.world_from_body = wire_pose(&view.world_from_body);
        truth.twist_in_world = view.twist_in_world;
        truth
            .joint_position_rad
            .copy_from_slice(view.joint_position_rad);
        let falling_now = self.fall.is_some();
        for leg in 0..4 {
            let force = contact_force_on(view.narrow_phase, view.foot_colliders[leg], view.dt_s);
            truth.contact_force_in_world_n[leg] = [force.x, force.y, force.z];
            let foot = view.foot_centers_in_world_m[leg];
            truth.foot_in_world_m[leg] = foot;
            // The magnitude: friction never acts without a normal force, so this is zero
            // exactly when the normal force is, on any slope or riser.
            let loaded = force.norm() > c.contact_force_threshold_n;
            let settling = t_s < c.slip_from_s;
            if loaded {
                if !truth.contacts[leg] || settling {
                    self.touchdown_xy_m[leg] = [foot[0], foot[1]];
                }
                truth.contacts[leg] = true;
                self.last_contact_s[leg] = t_s;
            } else if truth.contacts[leg] && t_s - self.last_contact_s[leg] > c.contact_release_s {
                truth.contacts[leg] = false;
            }
            truth.foot_slip_m[leg] = if truth.contacts[leg] {
                let [x0, y0] = self.touchdown_xy_m[leg];
                (foot[0] - x0).hypot(foot[1] - y0)
            } else {
                0.0
            };
            if !falling_now {
                truth.max_slip_m = truth.max_slip_m.max(truth.foot_slip_m[leg]);
            }
        }
        let q = view.world_from_body.rotation;
        let rotation = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q.w as f64, q.x as f64, q.y as f64, q.z as f64,
        ));
        let (roll, pitch) = roll_pitch(&rotation);
        if self.fall.is_none() {
            let trunk_force: f64 = view
                .trunk_colliders
                .iter()
                .map(|&co| contact_force_on(view.narrow_phase, co, view.dt_s).norm())
                .sum();
            self.fall = if roll.abs() > c.roll_limit_rad {
                Some(FallReason::Roll(roll))
            } else if pitch.abs() > c.pitch_limit_rad {
                Some(FallReason::Pitch(pitch))
            } else if trunk_force > c.trunk_contact_threshold_n {
                Some(FallReason::TrunkContact(trunk_force))
            } else {
                None
            };
        }
        truth.fallen = self.fall.is_some();
        let p = view.world_from_body.translation;
        truth.distance_to_goal_m =
            (view.goal_xy_m[0] - p.x as f64).hypot(view.goal_xy_m[1] - p.y as f64);
    }

    /// The latest ground truth.
    pub(crate) fn truth(&self) -> &GroundTruth {
        &self.truth
    }

    /// Why the robot fell, if it did.
    pub(crate) fn fall_reason(&self) -> Option<FallReason> {
        self.fall
    }
}
