//! Tests of the URDF loader, forward kinematics, Jacobian and inverse kinematics on the canine and
//! the third-party Unitree A1.
#![allow(clippy::unwrap_used)]

use std::sync::LazyLock;

use foothold_protocol::Leg;
use nalgebra::Vector3;
use proptest::prelude::*;

use super::*;

const A1_URDF: &str = include_str!("../../../assets/robots/unitree-a1.urdf");

static CANINE: LazyLock<QuadrupedModel> = LazyLock::new(|| QuadrupedModel::canine().unwrap());
static A1: LazyLock<QuadrupedModel> =
    LazyLock::new(|| QuadrupedModel::from_urdf_str(A1_URDF).unwrap());

fn canine() -> &'static QuadrupedModel {
    &CANINE
}

fn a1() -> &'static QuadrupedModel {
    &A1
}

#[test]
fn canine_loads_with_legs_classified_and_named() {
    let model = canine();
    assert_eq!(model.body_link_name(), "trunk");
    for leg in Leg::ALL {
        let l = model.leg(leg);
        assert_eq!(l.leg(), leg);
        let name = leg.name();
        assert_eq!(
            l.joint_names(),
            [
                format!("{name}_haa").as_str(),
                format!("{name}_hfe").as_str(),
                format!("{name}_kfe").as_str()
            ]
        );
        assert_eq!(l.foot_link_name(), format!("{name}_foot"));
        assert_eq!(l.foot_radius_m(), 0.02);
        let hip = l.hip_in_body();
        assert_eq!(hip.x > 0.0, leg.is_front());
        assert_eq!(hip.y > 0.0, leg.is_left());
    }
    assert_eq!(model.joint_index("RB_kfe"), Some((Leg::RB, KFE)));
    assert_eq!(model.joint_index("nope"), None);
}

#[test]
fn canine_weighs_about_18_kg() {
    let model = canine();
    // Mass budget of the URDF: 12 kg trunk + 4 x 1.5 kg legs.
    assert!((model.total_mass_kg() - 18.0).abs() < 1e-9);
    assert!((model.trunk_inertia().mass_kg - 12.0).abs() < 1e-9);
    let composite = model.composite_inertia(&model.nominal_q());
    assert!((composite.mass_kg - 18.0).abs() < 1e-9);
    // Legs hang below the trunk: the CoM drops and stays centred in y (left-right symmetric).
    // All knees point backwards, so it also moves back by about a centimetre.
    assert!(composite.com_m.z < 0.0 && composite.com_m.z > -0.05);
    assert!(
        composite.com_m.x < 0.0 && composite.com_m.x > -0.02,
        "{:?}",
        composite.com_m
    );
    assert!(composite.com_m.y.abs() < 1e-9);
    let i = composite.inertia_about_com_kgm2;
    assert!(i[(0, 0)] > 0.0628 && i[(1, 1)] > 0.2644 && i[(2, 2)] > 0.2984);
}

#[test]
fn canine_straight_leg_hangs_0_45_m_below_the_hip_flexion_joint() {
    let model = canine();
    let lf = model.leg(Leg::LF);
    let foot = lf.foot_in_body(&[0.0; 3]);
    assert!((foot - Vector3::new(0.22, 0.16, -0.45)).norm() < 1e-12);
    let rb = model.leg(Leg::RB);
    let foot = rb.foot_in_body(&[0.0; 3]);
    assert!((foot - Vector3::new(-0.22, -0.16, -0.45)).norm() < 1e-12);
}

#[test]
fn canine_nominal_stance_has_bent_knees_and_stands_about_0_35_m() {
    let model = canine();
    for leg in model.legs() {
        let q = leg.nominal_q();
        assert!(q[KFE] < -0.5, "{:?}", q);
        let foot = leg.foot_in_body(&q);
        assert!((-0.40..=-0.33).contains(&foot.z), "{foot:?}");
        assert!((foot.x - leg.hip_in_body().x).abs() < 1e-3);
    }
}

#[test]
fn a1_loads_with_legs_classified_by_position_not_name() {
    let model = a1();
    assert_eq!(model.body_link_name(), "trunk");
    let expected = [
        (Leg::LF, "FL"),
        (Leg::RF, "FR"),
        (Leg::LB, "RL"),
        (Leg::RB, "RR"),
    ];
    for (leg, prefix) in expected {
        let l = model.leg(leg);
        assert_eq!(
            l.joint_names(),
            [
                format!("{prefix}_hip_joint").as_str(),
                format!("{prefix}_thigh_joint").as_str(),
                format!("{prefix}_calf_joint").as_str()
            ]
        );
        assert_eq!(l.foot_link_name(), format!("{prefix}_foot"));
        assert_eq!(l.foot_radius_m(), 0.02);
        assert_eq!(l.effort_limits_nm(), [33.5; 3]);
    }
    // Fixed joints folded in: hip (0.1805, -0.047) + thigh offset -0.0838 + 0.2 + 0.2 down.
    let foot = model.leg(Leg::RF).foot_in_body(&[0.0; 3]);
    assert!((foot - Vector3::new(0.1805, -0.1308, -0.4)).norm() < 1e-12);
    // Every link counted once: the published masses sum to 13.741 kg.
    let robot = urdf_rs::read_from_string(A1_URDF).unwrap();
    let sum: f64 = robot.links.iter().map(|l| l.inertial.mass.value).sum();
    assert!((model.total_mass_kg() - sum).abs() < 1e-9);
    assert!((sum - 13.741).abs() < 1e-9);
}

#[test]
fn unusable_urdfs_give_typed_errors() {
    let bad_axis = CANINE_URDF.replacen(r#"<axis xyz="1 0 0"/>"#, r#"<axis xyz="0 0 0"/>"#, 1);
    assert!(matches!(
        QuadrupedModel::from_urdf_str(&bad_axis),
        Err(KinematicsError::BadAxis { .. })
    ));
    let two_joint_leg = CANINE_URDF.replace(
        r#"<joint name="LF_kfe" type="revolute">"#,
        r#"<joint name="LF_kfe" type="fixed">"#,
    );
    assert!(matches!(
        QuadrupedModel::from_urdf_str(&two_joint_leg),
        Err(KinematicsError::NotThreeRevolute { .. })
    ));
    // RB hung from LB's hip: three legs below the trunk, one with six joints.
    let three_legs = CANINE_URDF.replace(
        "<parent link=\"trunk\"/>\n    <child link=\"RB_hip\"/>",
        "<parent link=\"LB_hip\"/>\n    <child link=\"RB_hip\"/>",
    );
    assert!(matches!(
        QuadrupedModel::from_urdf_str(&three_legs),
        Err(KinematicsError::NotFourLegs { found: 3, .. })
    ));
    let slider = CANINE_URDF.replace(
        r#"<joint name="LF_hfe" type="revolute">"#,
        r#"<joint name="LF_hfe" type="prismatic">"#,
    );
    assert!(matches!(
        QuadrupedModel::from_urdf_str(&slider),
        Err(KinematicsError::UnsupportedJoint { .. })
    ));
    let two_left_backs = CANINE_URDF.replace(
        r#"<origin xyz="-0.22 -0.09 0" rpy="0 0 0"/>"#,
        r#"<origin xyz="-0.22 0.09 0" rpy="0 0 0"/>"#,
    );
    assert!(matches!(
        QuadrupedModel::from_urdf_str(&two_left_backs),
        Err(KinematicsError::LegLayout(_))
    ));
    assert!(matches!(
        QuadrupedModel::from_urdf_str("<robot"),
        Err(KinematicsError::Parse(_))
    ));
}

#[test]
fn unreachable_target_is_a_status_with_the_closest_configuration() {
    let model = canine();
    let leg = model.leg(Leg::LF);
    let target = leg.hip_in_body() + Vector3::new(0.0, 0.07, -1.0);
    let solution = leg.inverse_kinematics(&target, &leg.nominal_q(), &IkConfig::default());
    assert_eq!(solution.status, IkStatus::Unreachable);
    // The leg reaches at most 0.45 m (plus the hip offset) towards a target 1 m away.
    assert!(solution.residual_m > 0.5 && solution.residual_m < 0.6);
    assert_eq!(solution.q, leg.clamp_to_limits(&solution.q));
    let nan = Vector3::new(f64::NAN, 0.0, 0.0);
    let solution = leg.inverse_kinematics(&nan, &leg.nominal_q(), &IkConfig::default());
    assert_eq!(solution.status, IkStatus::InvalidTarget);
    assert!(!leg.reachability(&target, &IkConfig::default()).reachable);
    let nominal_foot = leg.foot_in_body(&leg.nominal_q());
    let r = leg.reachability(&nominal_foot, &IkConfig::default());
    assert!(r.reachable && r.min_limit_margin_rad > 0.1);
}

/// Central differences have truncation error h^2/6 |d^3 p / dq^3| <= h^2/6 * 0.6 m and round-off
/// about eps * |p| / h = 2.2e-16 * 0.6 / h: with h = 1e-5 both stay below 1e-10 m/rad; 1e-8 leaves
/// a wide margin.
const FD_STEP_RAD: f64 = 1e-5;
const FD_TOLERANCE: f64 = 1e-8;

fn random_q(leg: &LegKinematics, unit: [f64; 3]) -> [f64; 3] {
    let limits = leg.joint_limits();
    [0, 1, 2].map(|i| {
        let lo = limits[i].lower_rad.max(-3.0);
        let hi = limits[i].upper_rad.min(3.0);
        lo + (hi - lo) * unit[i]
    })
}

fn check_jacobian(model: &QuadrupedModel, leg: Leg, unit: [f64; 3]) {
    let l = model.leg(leg);
    let q = random_q(l, unit);
    let (foot, jacobian) = l.foot_and_jacobian(&q);
    assert!((foot - l.foot_in_body(&q)).norm() < 1e-15);
    for i in 0..3 {
        let mut plus = q;
        let mut minus = q;
        plus[i] += FD_STEP_RAD;
        minus[i] -= FD_STEP_RAD;
        let fd = (l.foot_in_body(&plus) - l.foot_in_body(&minus)) / (2.0 * FD_STEP_RAD);
        let err = (fd - jacobian.column(i)).norm();
        assert!(err < FD_TOLERANCE, "{leg} joint {i} q {q:?}: error {err}");
    }
}

/// Targets come from FK of joint angles drawn inside the limits; IK must bring the foot back to
/// within its tolerance (1e-6 m), from the nominal seed. `walking` keeps only feet at least
/// 0.15 m below the hip and turns the global search off: the local solve alone must cover the
/// workspace a gait uses. Returns false for a skipped draw.
fn check_round_trip(model: &QuadrupedModel, leg: Leg, unit: [f64; 3], walking: bool) -> bool {
    let l = model.leg(leg);
    let q = random_q(l, unit);
    let target = l.foot_in_body(&q);
    if walking && target.z > l.hip_in_body().z - 0.15 {
        return false;
    }
    let config = IkConfig {
        global_search: !walking,
        ..IkConfig::default()
    };
    let solution = l.inverse_kinematics(&target, &l.nominal_q(), &config);
    assert!(
        solution.is_converged(),
        "{leg} q {q:?} -> {solution:?} target {target:?}"
    );
    let reached = l.foot_in_body(&solution.q);
    assert!((reached - target).norm() <= config.tolerance_m);
    assert_eq!(solution.q, l.clamp_to_limits(&solution.q));
    true
}

/// A rolling ball foot's centre moves at `w_foot x (r n)`; `w_foot` here comes from central
/// differences of the foot link's orientation (body turning at `w`, joints at `qd`).
fn check_rolling(model: &QuadrupedModel, leg: Leg, unit: [f64; 3], rate: [f64; 3]) {
    let l = model.leg(leg);
    let q = random_q(l, unit);
    let qd = rate.map(|r| 4.0 * r - 2.0);
    let w_body = Vector3::new(0.3, -0.5, 0.2);
    let normal = Vector3::new(0.1, -0.2, 1.0).normalize();
    let foot_rotation = |t: f64| {
        let q_t = [0, 1, 2].map(|i| q[i] + qd[i] * t);
        nalgebra::UnitQuaternion::from_scaled_axis(w_body * t) * l.body_from_links(&q_t)[2].rotation
    };
    let h = 1e-6;
    let in_link = (foot_rotation(-h).inverse() * foot_rotation(h)).scaled_axis() / (2.0 * h);
    let w_foot = foot_rotation(0.0) * in_link;
    let expected = w_foot.cross(&(normal * l.foot_radius_m()));
    let got = l.rolling_velocity_in_body(&q, &qd, &w_body, &normal);
    assert!(l.foot_radius_m() > 0.0);
    assert!(
        (got - expected).norm() < 1e-7,
        "{leg} q {q:?}: {got:?} vs {expected:?}"
    );
}

fn leg_strategy() -> impl Strategy<Value = Leg> {
    (0usize..4).prop_map(|i| Leg::ALL[i])
}

proptest! {
    #[test]
    fn canine_jacobian_matches_central_differences(
        leg in leg_strategy(), a in 0.0..1.0f64, b in 0.0..1.0f64, c in 0.0..1.0f64
    ) {
        check_jacobian(canine(), leg, [a, b, c]);
    }

    #[test]
    fn a1_jacobian_matches_central_differences(
        leg in leg_strategy(), a in 0.0..1.0f64, b in 0.0..1.0f64, c in 0.0..1.0f64
    ) {
        check_jacobian(a1(), leg, [a, b, c]);
    }

    #[test]
    fn canine_rolling_foot_velocity_matches_differences_of_the_foot_orientation(
        leg in leg_strategy(), a in 0.0..1.0f64, b in 0.0..1.0f64, c in 0.0..1.0f64,
        d in 0.0..1.0f64, e in 0.0..1.0f64, f in 0.0..1.0f64
    ) {
        check_rolling(canine(), leg, [a, b, c], [d, e, f]);
    }

    #[test]
    fn canine_ik_inverts_fk_over_the_whole_joint_range(
        leg in leg_strategy(), a in 0.0..1.0f64, b in 0.0..1.0f64, c in 0.0..1.0f64
    ) {
        check_round_trip(canine(), leg, [a, b, c], false);
    }

    #[test]
    fn a1_ik_inverts_fk_over_the_whole_joint_range(
        leg in leg_strategy(), a in 0.0..1.0f64, b in 0.0..1.0f64, c in 0.0..1.0f64
    ) {
        check_round_trip(a1(), leg, [a, b, c], false);
    }

    #[test]
    fn canine_local_ik_covers_the_walking_workspace(
        leg in leg_strategy(), a in 0.0..1.0f64, b in 0.0..1.0f64, c in 0.0..1.0f64
    ) {
        // Draws outside the walking workspace are skipped (not rejected: most are outside).
        check_round_trip(canine(), leg, [a, b, c], true);
    }

    #[test]
    fn a1_local_ik_covers_the_walking_workspace(
        leg in leg_strategy(), a in 0.0..1.0f64, b in 0.0..1.0f64, c in 0.0..1.0f64
    ) {
        check_round_trip(a1(), leg, [a, b, c], true);
    }
}
