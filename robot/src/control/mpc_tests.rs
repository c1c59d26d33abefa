//! MPC tests on the canine: standing, three-leg stance, fallback, turning, malformed requests.
#![allow(clippy::unwrap_used)]

use clarabel::solver::SolverStatus;
use foothold_protocol::Leg;
use nalgebra::Vector3;

use super::*;
use crate::kinematics::QuadrupedModel;

const MU: f64 = 0.4;
/// Clarabel's tolerances are 1e-6 relative on forces of ~50 N: 1e-4 N covers cone and bound
/// residuals with a margin.
const FEASIBILITY_TOL_N: f64 = 1e-4;
/// Total normal force vs m g: the force weight R and the 1e-6 gap tolerance leave it within about
/// 1 N (clarabel-mpc.md); 3 N is "a few".
const WEIGHT_TOL_N: f64 = 3.0;

struct Setup {
    body: SrbBody,
    /// Feet relative to the CoM, level body, yaw 0.
    feet: [Vector3<f64>; 4],
}

fn setup() -> Setup {
    let model = QuadrupedModel::canine().unwrap();
    let q = model.nominal_q();
    let composite = model.composite_inertia(&q);
    let feet = Leg::ALL.map(|leg| model.leg(leg).foot_in_body(&q[leg.index()]) - composite.com_m);
    Setup {
        body: SrbBody::from_inertia(&composite),
        feet,
    }
}

fn mpc(config: MpcConfig) -> Mpc {
    Mpc::new(config, setup().body).unwrap()
}

fn weight_n() -> f64 {
    setup().body.mass_kg * 9.81
}

fn check_forces(out: &MpcOutput, stance: [bool; 4], config: &MpcConfig) {
    for (leg, f) in out.forces_in_world_n.iter().enumerate() {
        if !stance[leg] {
            assert_eq!(*f, Vector3::zeros(), "swing leg {leg}");
            continue;
        }
        let tangential = (f.x * f.x + f.y * f.y).sqrt();
        assert!(
            tangential <= MU * f.z + FEASIBILITY_TOL_N,
            "leg {leg} outside cone: {f:?}"
        );
        assert!(
            f.z >= config.fz_min_n - FEASIBILITY_TOL_N,
            "leg {leg}: {f:?}"
        );
        assert!(
            f.z <= config.fz_max_n + FEASIBILITY_TOL_N,
            "leg {leg}: {f:?}"
        );
    }
}

fn total(out: &MpcOutput) -> Vector3<f64> {
    out.forces_in_world_n.iter().sum()
}

#[test]
fn standing_on_four_feet_carries_the_weight_inside_the_cones() {
    let config = MpcConfig::default();
    let mut mpc = mpc(config);
    let s = setup();
    let state = SrbState::at_rest(Vector3::new(0.0, 0.0, 0.36), 0.0);
    let reference = vec![state; config.horizon];
    let schedule = vec![[true; 4]; config.horizon];
    let out = mpc
        .solve(&MpcInput {
            state: &state,
            reference: &reference,
            foot_from_com_in_world_m: s.feet,
            contact_schedule: &schedule,
            mu: MU,
        })
        .unwrap();
    assert_eq!(out.status, MpcStatus::Solved);
    check_forces(&out, [true; 4], &config);
    let sum = total(&out);
    assert!(
        (sum.z - weight_n()).abs() < WEIGHT_TOL_N,
        "{sum:?} vs {}",
        weight_n()
    );
    assert!(sum.x.abs() < 0.5 && sum.y.abs() < 0.5, "{sum:?}");
    assert!(out.iterations > 0 && out.solve_time_s > 0.0);
    // The plan keeps the body where it is.
    let last = mpc.predicted_state(config.horizon).unwrap();
    assert!((last.com_in_world_m - state.com_in_world_m).norm() < 2e-3);
    assert!(mpc.predicted_state(0).is_none());
}

#[test]
fn three_leg_stance_gives_the_swing_leg_exactly_zero_and_still_carries_the_weight() {
    let config = MpcConfig::default();
    let mut mpc = mpc(config);
    let s = setup();
    // LF swings: the CoM sits 4 cm back and 4 cm right, inside the triangle RF, LB, RB.
    let shift = Vector3::new(-0.04, -0.04, 0.0);
    let feet = s.feet.map(|f| f - shift);
    let state = SrbState::at_rest(Vector3::new(0.0, 0.0, 0.36) + shift, 0.0);
    let reference = vec![state; config.horizon];
    let stance = [false, true, true, true];
    let schedule = vec![stance; config.horizon];
    let out = mpc
        .solve(&MpcInput {
            state: &state,
            reference: &reference,
            foot_from_com_in_world_m: feet,
            contact_schedule: &schedule,
            mu: MU,
        })
        .unwrap();
    assert_eq!(out.status, MpcStatus::Solved);
    assert_eq!(out.force(Leg::LF), Vector3::zeros());
    check_forces(&out, stance, &config);
    assert!((total(&out).z - weight_n()).abs() < WEIGHT_TOL_N);
}

#[test]
fn in_place_updates_across_contact_changes_reproduce_the_same_answer() {
    let config = MpcConfig::default();
    let mut mpc = mpc(config);
    let s = setup();
    let state = SrbState::at_rest(Vector3::new(0.0, 0.0, 0.36), 0.0);
    let reference = vec![state; config.horizon];
    let four = vec![[true; 4]; config.horizon];
    // A crawl-like schedule: RB lifts off after three steps.
    let mut crawl = four.clone();
    crawl
        .iter_mut()
        .skip(3)
        .for_each(|s| s[Leg::RB.index()] = false);
    let mut solve = |schedule: &[[bool; 4]]| {
        mpc.solve(&MpcInput {
            state: &state,
            reference: &reference,
            foot_from_com_in_world_m: s.feet,
            contact_schedule: schedule,
            mu: MU,
        })
        .unwrap()
    };
    let first = solve(&four);
    let second = solve(&crawl);
    let third = solve(&four);
    assert!(!second.status.is_fallback());
    check_forces(&second, [true; 4], &config);
    for leg in 0..4 {
        let d = first.forces_in_world_n[leg] - third.forces_in_world_n[leg];
        assert!(d.norm() < 1e-9, "leg {leg}: {d:?}");
    }
}

#[test]
fn failed_solve_returns_static_balance_forces_with_a_fallback_status() {
    let config = MpcConfig {
        max_iterations: 1,
        ..MpcConfig::default()
    };
    let mut mpc = mpc(config);
    let s = setup();
    let state = SrbState::at_rest(Vector3::new(0.0, 0.0, 0.36), 0.0);
    let reference = vec![state; config.horizon];
    let schedule = vec![[true; 4]; config.horizon];
    let out = mpc
        .solve(&MpcInput {
            state: &state,
            reference: &reference,
            foot_from_com_in_world_m: s.feet,
            contact_schedule: &schedule,
            mu: MU,
        })
        .unwrap();
    assert_eq!(
        out.status,
        MpcStatus::Fallback(FallbackReason::Solver(SolverStatus::MaxIterations))
    );
    assert_eq!(
        out.forces_in_world_n,
        mpc.fallback().forces(&s.feet, &[true; 4])
    );
    check_forces(&out, [true; 4], &config);
    assert!((total(&out).z - weight_n()).abs() < 1e-6);
}

#[test]
fn forward_velocity_reference_pushes_forward() {
    let config = MpcConfig::default();
    let mut mpc = mpc(config);
    let s = setup();
    let state = SrbState::at_rest(Vector3::new(0.0, 0.0, 0.36), 0.0);
    let reference: Vec<SrbState> = (1..=config.horizon)
        .map(|k| SrbState {
            com_in_world_m: state.com_in_world_m
                + Vector3::new(0.3 * config.dt_s * k as f64, 0.0, 0.0),
            com_velocity_in_world_mps: Vector3::new(0.3, 0.0, 0.0),
            ..state
        })
        .collect();
    let schedule = vec![[true; 4]; config.horizon];
    let out = mpc
        .solve(&MpcInput {
            state: &state,
            reference: &reference,
            foot_from_com_in_world_m: s.feet,
            contact_schedule: &schedule,
            mu: MU,
        })
        .unwrap();
    assert!(!out.status.is_fallback());
    assert!(total(&out).x > 1.0, "{:?}", total(&out));
    check_forces(&out, [true; 4], &config);
}

#[test]
fn reference_yaw_across_the_branch_cut_turns_the_short_way() {
    let config = MpcConfig::default();
    let mut mpc = mpc(config);
    let s = setup();
    // Heading 3.1 rad, wanted -3.1 rad: 0.083 rad further counter-clockwise, not 6.2 back.
    let yaw = 3.1;
    let rotation = nalgebra::Rotation3::from_euler_angles(0.0, 0.0, yaw);
    let feet = s.feet.map(|f| rotation * f);
    let state = SrbState::at_rest(Vector3::new(1.0, 2.0, 0.36), yaw);
    let reference = vec![
        SrbState {
            rpy_rad: Vector3::new(0.0, 0.0, -3.1),
            ..state
        };
        config.horizon
    ];
    let schedule = vec![[true; 4]; config.horizon];
    let out = mpc
        .solve(&MpcInput {
            state: &state,
            reference: &reference,
            foot_from_com_in_world_m: feet,
            contact_schedule: &schedule,
            mu: MU,
        })
        .unwrap();
    assert_eq!(out.status, MpcStatus::Solved);
    let yaw_moment: f64 = feet
        .iter()
        .zip(out.forces_in_world_n.iter())
        .map(|(r, f)| r.cross(f).z)
        .sum();
    assert!(yaw_moment > 0.1, "{yaw_moment}");
    assert!(yaw_moment < 20.0, "{yaw_moment}");
    check_forces(&out, [true; 4], &config);
}

#[test]
fn bad_settings_and_malformed_requests_are_errors() {
    let body = setup().body;
    let invalid = [
        MpcConfig {
            horizon: 0,
            ..MpcConfig::default()
        },
        MpcConfig {
            dt_s: 0.0,
            ..MpcConfig::default()
        },
        MpcConfig {
            fz_max_n: 5.0,
            ..MpcConfig::default()
        },
        MpcConfig {
            weights: MpcWeights {
                rpy: [f64::NAN, 1.0, 1.0],
                ..MpcWeights::default()
            },
            ..MpcConfig::default()
        },
    ];
    for config in invalid {
        assert!(matches!(
            Mpc::new(config, body),
            Err(MpcError::InvalidConfig { .. })
        ));
    }
    let bad_body = SrbBody {
        mass_kg: -1.0,
        ..body
    };
    assert!(matches!(
        Mpc::new(MpcConfig::default(), bad_body),
        Err(MpcError::InvalidBody { .. })
    ));

    let config = MpcConfig::default();
    let mut mpc = mpc(config);
    let s = setup();
    let state = SrbState::at_rest(Vector3::new(0.0, 0.0, 0.36), 0.0);
    let reference = vec![state; config.horizon];
    let schedule = vec![[true; 4]; config.horizon];
    let input = MpcInput {
        state: &state,
        reference: &reference,
        foot_from_com_in_world_m: s.feet,
        contact_schedule: &schedule,
        mu: MU,
    };
    assert_eq!(
        mpc.solve(&MpcInput { mu: 0.0, ..input }),
        Err(MpcError::InvalidFriction(0.0))
    );
    assert!(matches!(
        mpc.solve(&MpcInput {
            reference: &reference[1..],
            ..input
        }),
        Err(MpcError::HorizonMismatch { .. })
    ));
    let nan_state = SrbState {
        rpy_rad: Vector3::new(f64::NAN, 0.0, 0.0),
        ..state
    };
    assert_eq!(
        mpc.solve(&MpcInput {
            state: &nan_state,
            ..input
        }),
        Err(MpcError::NonFiniteInput("state"))
    );
    // The solver still works after rejected requests.
    assert_eq!(mpc.solve(&input).unwrap().status, MpcStatus::Solved);
}

#[test]
fn first_predicted_step_follows_the_exact_model_with_swing_forces_removed() {
    let config = MpcConfig::default();
    let mut mpc = mpc(config);
    let s = setup();
    let shift = Vector3::new(-0.04, -0.04, 0.0);
    let feet = s.feet.map(|f| f - shift);
    let state = SrbState {
        angular_velocity_in_world_radps: Vector3::new(0.1, -0.2, 0.05),
        com_velocity_in_world_mps: Vector3::new(0.05, 0.0, -0.02),
        ..SrbState::at_rest(Vector3::new(0.0, 0.0, 0.36) + shift, 0.4)
    };
    let rotation = nalgebra::Rotation3::from_euler_angles(0.0, 0.0, 0.4);
    let feet = feet.map(|f| rotation * f);
    let reference = vec![SrbState::at_rest(state.com_in_world_m, 0.4); config.horizon];
    let schedule = vec![[false, true, true, true]; config.horizon];
    let out = mpc
        .solve(&MpcInput {
            state: &state,
            reference: &reference,
            foot_from_com_in_world_m: feet,
            contact_schedule: &schedule,
            mu: MU,
        })
        .unwrap();
    assert_eq!(out.status, MpcStatus::Solved);
    let inverse = world_inertia_inverse(&s.body.inertia_in_body_kgm2, 0.4).unwrap();
    let model = DiscreteSrb::new(s.body.mass_kg, &inverse, 0.4, &feet, config.dt_s);
    let u = nalgebra::SVector::<f64, INPUT_DIM>::from_iterator(
        out.forces_in_world_n.iter().flat_map(|f| f.iter().copied()),
    );
    let expected = SrbState::from_vector(&model.step(&state.to_vector(9.81), &u));
    let predicted = mpc.predicted_state(1).unwrap();
    // Equality residuals are ~1e-8 of forces of ~60 N acting over 0.03 s.
    let d = predicted.to_vector(0.0) - expected.to_vector(0.0);
    assert!(d.norm() < 1e-6, "{d:?}");
}
