//! The wire encoding: round trips for every message, typed errors for every kind of bad bytes,
//! and golden bytes that pin the format.

use foothold_protocol::*;
use proptest::prelude::*;

fn header() -> impl Strategy<Value = Header> {
    (any::<i64>(), any::<bool>(), "[a-z_]{0,12}", any::<u64>()).prop_map(
        |(ns, wall, frame, seq)| Header {
            stamp: Stamp {
                ns,
                clock: if wall { Clock::Wall } else { Clock::Sim },
            },
            frame_id: frame,
            seq,
        },
    )
}

fn f() -> impl Strategy<Value = f64> {
    -1e6..1e6f64
}

fn v3() -> impl Strategy<Value = [f64; 3]> {
    [f(), f(), f()]
}

fn pose() -> impl Strategy<Value = Pose> {
    (v3(), [f(), f(), f(), f()]).prop_map(|(t, q)| Pose {
        translation_m: t,
        rotation_xyzw: q,
    })
}

fn points() -> impl Strategy<Value = Vec<[f32; 3]>> {
    prop::collection::vec([-50f32..50.0, -50f32..50.0, -50f32..50.0], 0..200)
}

fn leg() -> impl Strategy<Value = Option<Leg>> {
    (0usize..5).prop_map(Leg::from_index)
}

fn height_map() -> impl Strategy<Value = HeightMap> {
    (header(), 1u32..12, 1u32..12, any::<u64>()).prop_map(|(header, rows, cols, seed)| {
        let n = (rows * cols) as usize;
        let bit = |i: usize, k: u64| (seed.rotate_left(i as u32 + k as u32) & 1) == 1;
        HeightMap {
            header,
            world_from_grid: Pose2 {
                x_m: seed as f64 * 1e-12,
                y_m: -1.5,
                yaw_rad: 0.25,
            },
            resolution_m: 0.03,
            rows,
            cols,
            heights_m: (0..n).map(|i| i as f32 * 0.01).collect(),
            valid: (0..n).map(|i| bit(i, 1)).collect(),
            normals: (0..n).map(|i| [0.0, (i % 3) as f32 * 0.1, 1.0]).collect(),
            plane_ids: (0..n).map(|i| (i % 4) as u32).collect(),
            safe: (0..n).map(|i| bit(i, 2)).collect(),
            edge: (0..n).map(|i| bit(i, 3)).collect(),
            distance_to_edge_m: (0..n).map(|i| i as f32 * 0.03).collect(),
        }
    })
}

/// Encodes, decodes, and checks equality and the envelope.
fn round_trip<M: Message + PartialEq + std::fmt::Debug>(message: &M) -> Result<(), TestCaseError> {
    let bytes = encode(message);
    prop_assert_eq!(&bytes[..2], b"FH");
    prop_assert_eq!(bytes[2], PROTOCOL_VERSION);
    prop_assert_eq!(bytes[3], M::KIND as u8);
    let back: M = decode(&bytes).map_err(|e| TestCaseError::fail(e.to_string()))?;
    prop_assert_eq!(&back, message);
    // Every strict prefix is an error, never a panic or a wrong message.
    for cut in [0, 1, 3, bytes.len() / 2, bytes.len() - 1] {
        if cut < bytes.len() {
            prop_assert!(decode::<M>(&bytes[..cut]).is_err());
        }
    }
    Ok(())
}

proptest! {
    #[test]
    fn point_cloud_round_trips(header in header(), mount in pose(), points in points()) {
        round_trip(&PointCloud { header, body_from_sensor: mount, points_m: points })?;
    }

    #[test]
    fn imu_and_joint_state_round_trip(header in header(), q in [f(), f(), f(), f()], w in v3(), a in v3(),
                                     pos in prop::collection::vec(f(), 0..16)) {
        round_trip(&ImuSample { header: header.clone(), orientation_xyzw: q, angular_velocity_radps: w, linear_acceleration_mps2: a })?;
        let names = (0..pos.len()).map(|i| format!("j{i}")).collect();
        round_trip(&JointState { header, names, velocity_radps: pos.clone(), effort_nm: pos.clone(), position_rad: pos })?;
    }

    #[test]
    fn joint_command_round_trips(header in header(), t in prop::collection::vec((f(), f(), f(), f(), f()), 0..16)) {
        let names = (0..t.len()).map(|i| format!("LF_{i}")).collect();
        let targets = t.into_iter().map(|(a, b, c, d, e)| JointTarget { position_rad: a, velocity_radps: b, kp: c, kd: d, torque_ff_nm: e }).collect();
        round_trip(&JointCommand { header, names, targets })?;
    }

    #[test]
    fn states_round_trip(header in header(), pose in pose(), lin in v3(), ang in v3(), c in any::<[bool; 4]>(), slip in [f(), f(), f(), f()]) {
        let twist = Twist { linear_mps: lin, angular_radps: ang };
        round_trip(&RobotState { header: header.clone(), world_from_body: pose, twist_in_world: twist, contacts: c, source: StateSource::GroundTruth })?;
        round_trip(&GroundTruth {
            header, world_from_body: pose, twist_in_world: twist, joint_position_rad: slip.to_vec(),
            contacts: c, contact_force_in_world_n: [lin; 4], foot_in_world_m: [ang; 4], foot_slip_m: slip,
            max_slip_m: slip[0], fallen: c[0], distance_to_goal_m: slip[1],
        })?;
    }

    #[test]
    fn terrain_messages_round_trip(map in height_map(), boundary in points(), phase in 0u8..4, tread in prop::option::of(0f32..1.0)) {
        round_trip(&map)?;
        let region = PlanarRegion { id: 3, normal: [0.0, 0.0, 1.0], centroid_m: [0.1, 0.2, 0.3], cell_count: 40, area_m2: 0.036, boundary_m: boundary };
        round_trip(&PlanarRegions { header: map.header.clone(), world_from_grid: map.world_from_grid, regions: vec![region] })?;
        let phase = [StairPhase::OnGround, StairPhase::StartStairs, StairPhase::OnStairs, StairPhase::EndStairs][phase as usize];
        round_trip(&StairState { header: map.header.clone(), phase, tread_m: tread, riser_m: tread, angle_rad: None, front_candidates: 7, rear_candidates: 9 })?;
    }

    #[test]
    fn plan_and_control_messages_round_trip(header in header(), pose in pose(), feet in [v3(), v3(), v3(), v3()], swing in leg(),
                                            cands in points(), why in "[ -~]{0,40}", stance in any::<[bool; 4]>()) {
        round_trip(&Keyframe { header: header.clone(), index: 4, footholds_in_world_m: feet, world_from_body: pose, swing_leg: swing,
                               duration_s: 0.8, candidates_in_world_m: cands, support_polygon_in_world_m: feet[..3].to_vec() })?;
        for source in [ForceSource::Solved, ForceSource::AlmostSolved, ForceSource::Fallback(why.clone())] {
            round_trip(&GroundReactionForces { header: header.clone(), force_in_world_n: feet, foot_in_world_m: feet, in_stance: stance,
                                               mu: 0.4, solve_ms: 0.6, source })?;
        }
        round_trip(&Health { header, node: "robot".into(), loops: vec![LoopRate { name: "mpc".into(), rate_hz: 50.0, target_hz: 50.0 }],
                             mpc_solve_ms_median: Some(0.5), mpc_solve_ms_p99: None, late_ticks: 3, decode_errors: 1,
                             fallback: Fallback::Stand, notes: vec![why] })?;
    }

    #[test]
    fn goals_round_trip_in_binary_and_json(header in header(), id in any::<u64>(), x in f(), y in f(), yaw in prop::option::of(f())) {
        let goal = Goal { header: header.clone(), id, x_m: x, y_m: y, yaw_rad: yaw };
        round_trip(&goal)?;
        prop_assert_eq!(decode_goal(&encode(&goal)).map_err(|e| TestCaseError::fail(e.to_string()))?, goal.clone());
        let json = serde_json::to_vec(&goal).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(decode_goal(&json).map_err(|e| TestCaseError::fail(e.to_string()))?, goal);
        for result in [Some(Ok(GoalPlan { distance_m: x.abs(), heading_rad: 0.1 })), Some(Err(GoalRejection::NotFinite)),
                       Some(Err(GoalRejection::OutOfRange { distance_m: 20.0, limit_m: 10.0 })), None] {
            round_trip(&GoalAck { header: header.clone(), goal_id: id, goal_x_m: x, goal_y_m: y, result })?;
        }
    }

    /// Random bytes (with and without a valid envelope) never panic, whatever type is asked for.
    #[test]
    fn random_bytes_never_panic(body in prop::collection::vec(any::<u8>(), 0..512), kind in 0u8..16, envelope in any::<bool>()) {
        let mut bytes = if envelope { vec![b'F', b'H', PROTOCOL_VERSION, kind] } else { Vec::new() };
        bytes.extend_from_slice(&body);
        let _ = decode::<PointCloud>(&bytes);
        let _ = decode::<HeightMap>(&bytes);
        let _ = decode::<JointCommand>(&bytes);
        let _ = decode::<Keyframe>(&bytes);
        let _ = decode::<Health>(&bytes);
        let _ = decode::<GoalAck>(&bytes);
        let _ = decode_goal(&bytes);
    }
}

#[test]
fn wrong_envelopes_give_typed_errors() {
    let goal = Goal {
        x_m: 1.0,
        ..Goal::default()
    };
    let bytes = encode(&goal);
    assert_eq!(
        decode::<Goal>(&bytes[..2]),
        Err(DecodeError::Truncated { len: 2 })
    );
    let mut bad = bytes.clone();
    bad[0] = b'X';
    assert!(matches!(
        decode::<Goal>(&bad),
        Err(DecodeError::BadMagic { .. })
    ));
    let mut bad = bytes.clone();
    bad[2] = PROTOCOL_VERSION + 1;
    assert_eq!(
        decode::<Goal>(&bad),
        Err(DecodeError::WrongVersion {
            found: PROTOCOL_VERSION + 1
        })
    );
    assert!(matches!(
        decode::<HeightMap>(&bytes),
        Err(DecodeError::WrongKind {
            expected: MessageKind::HeightMap,
            ..
        })
    ));
    let mut long = bytes.clone();
    long.push(0);
    assert!(matches!(
        decode::<Goal>(&long),
        Err(DecodeError::TrailingBytes { count: 1, .. })
    ));
    let huge = vec![0u8; 1000];
    assert!(matches!(
        codec::decode_with_limit::<Goal>(&huge, 999),
        Err(DecodeError::Oversize {
            len: 1000,
            limit: 999
        })
    ));
}

/// A point cloud claiming 2^60 points must be refused without allocating them.
#[test]
fn absurd_length_prefix_is_malformed_not_an_allocation() {
    let mut bytes = vec![b'F', b'H', PROTOCOL_VERSION, MessageKind::PointCloud as u8];
    bytes.extend_from_slice(&[0; 6]); // header: stamp 0, clock Sim, empty frame, seq 0... partial
    bytes.extend_from_slice(&[0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x0f]);
    assert!(decode::<PointCloud>(&bytes).is_err());
}

#[test]
fn json_goals_accept_short_names_and_refuse_garbage() {
    let goal = decode_goal(br#" {"x": 1.5, "y": -0.5, "yaw": 0.25} "#).expect("short names");
    assert_eq!((goal.x_m, goal.y_m, goal.yaw_rad), (1.5, -0.5, Some(0.25)));
    assert_eq!(goal.validate(), Ok(()));
    // JSON has no NaN: Python's json.dumps(float('nan')) writes NaN, which is malformed JSON.
    assert!(matches!(
        decode_goal(br#"{"x": NaN, "y": 0}"#),
        Err(DecodeError::Malformed { .. })
    ));
    assert!(decode_goal(br#"{"y": 0}"#).is_err());
    let nan = Goal {
        x_m: f64::NAN,
        ..Goal::default()
    };
    assert_eq!(nan.validate(), Err(GoalRejection::NotFinite));
}

/// Pins the wire format: if this fails, the encoding changed and PROTOCOL_VERSION must be bumped.
#[test]
fn golden_goal_bytes() {
    let goal = Goal {
        header: Header::new(
            Stamp {
                ns: 5,
                clock: Clock::Sim,
            },
            "world",
            1,
        ),
        id: 2,
        x_m: 1.0,
        y_m: 0.0,
        yaw_rad: None,
    };
    let expected: Vec<u8> = [
        &[b'F', b'H', 1, 11][..],
        &[10, 0], // stamp: zigzag varint 5, clock Sim
        &[5, b'w', b'o', b'r', b'l', b'd'],
        &[1, 2], // seq, id
        &1.0f64.to_le_bytes(),
        &0.0f64.to_le_bytes(),
        &[0], // yaw None
    ]
    .concat();
    assert_eq!(encode(&goal), expected);
}
