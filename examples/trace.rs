//! Prints a trial as it runs: ground truth every 20 ms, keyframes, forces, estimator error.
//! `cargo run --release --example trace -- flat 0.8 10` (scenario, friction, seconds; GT=1 for
//! ground-truth state). A debugging aid: it unwraps instead of reporting errors.
#![allow(clippy::unwrap_used)]
//! Debug trace of one trial: `trace [scenario] [mu] [seconds]`.
//!
//! Prints ground truth every 20 ms, keyframes, and the controller's estimator error every 0.1 s.
//! Beside the controller it runs a shadow [`StateEstimator`] fed with the same sensor data and
//! the controller's planned contacts, so the estimator can be studied while the controller walks
//! on ground truth. Environment:
//! - `GT=1`: the controller uses ground truth (the shadow estimator still runs);
//! - `SEED=n`: the simulator seed;
//! - `FROM=t0 TO=t1`: print every tick in `[t0, t1]` (errors, contacts, the swing foot);
//! - `SHADOW=truth`: feed the shadow the simulator's contacts instead of the planned ones;
//!   `SHADOW=force`: the planned ones confirmed by the [`ContactEstimator`] (joint torques).
use foothold_protocol::Controller;
use foothold_robot::controller::{Outgoing, RobotConfig, RobotController, StateSourceKind};
use foothold_robot::estimation::{
    BodyState, ContactConfig, ContactEstimator, EstimatorInput, ImuReading, JointReadings,
    StateEstimator,
};
use foothold_robot::kinematics::QuadrupedModel;
use foothold_sim::{Scenario, SimConfig, Simulation};

fn env_f64(name: &str) -> Option<f64> {
    std::env::var(name).ok().and_then(|s| s.parse().ok())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("flat");
    let mu: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.8);
    let secs: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(5.0);
    let from_s = env_f64("FROM").unwrap_or(f64::INFINITY);
    let to_s = env_f64("TO").unwrap_or(f64::NEG_INFINITY);
    let shadow_mode = std::env::var("SHADOW").unwrap_or_default();
    let mut scenario = Scenario::builtin_or_load(name)
        .unwrap()
        .with_friction(env_f64("SIM_MU").unwrap_or(mu))
        .unwrap();
    if let Some(seed) = env_f64("SEED") {
        scenario.seed = seed as u64;
    }
    let mut sim_config = SimConfig::default();
    if let Some(v) = env_f64("SUBSTEPS") {
        sim_config.physics.solver_iterations = v as usize;
    }
    if let Some(v) = env_f64("CONTACT_HZ") {
        sim_config.physics.contact_natural_frequency_hz = v;
    }
    if let Some(v) = env_f64("CONTACT_ZETA") {
        sim_config.physics.contact_damping_ratio = v;
    }
    if let Some(v) = env_f64("FRICTION_BIAS") {
        sim_config.physics.friction_in_bias_pass = v > 0.5;
    }
    if let Some(v) = env_f64("DT") {
        sim_config.physics.dt_s = v;
    }
    if let Some(v) = env_f64("PGS") {
        sim_config.physics.pgs_iterations = v as usize;
    }
    let mut sim = Simulation::new(&scenario, &sim_config).unwrap();
    let model = QuadrupedModel::canine().unwrap();
    let config = RobotConfig {
        mu,
        state_source: if std::env::var("GT").is_ok() {
            StateSourceKind::GroundTruth
        } else {
            StateSourceKind::Estimator
        },
        state_period_s: 0.002,
        ..RobotConfig::default()
    };
    let mut config = config;
    if let Some(kp) = env_f64("STANCE_KP") {
        config.joint.stance.kp_nm_per_rad = [kp; 3];
    }
    if let Some(kd) = env_f64("STANCE_KD") {
        config.joint.stance.kd_nms_per_rad = [kd; 3];
    }
    if let Some(kp) = env_f64("SWING_KP") {
        config.joint.swing.kp_nm_per_rad = [kp; 3];
    }
    if let Some(kd) = env_f64("SWING_KD") {
        config.joint.swing.kd_nms_per_rad = [kd; 3];
    }
    if let Some(v) = env_f64("CLEARANCE") {
        config.swing_clearance_m = v;
    }
    if let Some(v) = env_f64("SWING_HOLD") {
        config.swing_hold_fraction = v;
    }
    if let Some(v) = env_f64("TD_DEPTH") {
        config.touchdown_depth_m = v;
    }
    if let Some(v) = env_f64("EDGE_CLEAR") {
        config.footstep.edge_clearance_m = v;
    }
    if let Some(v) = env_f64("SWING_S") {
        config.gait.swing_s = v;
    }
    if let Some(v) = env_f64("CREEP_V") {
        config.estimator.creep_speed_mps = v;
    }
    if let Some(v) = env_f64("SETTLE") {
        config.estimator.touchdown_settle_s = v;
    }
    if let Some(v) = env_f64("CREEP_TAU") {
        config.estimator.creep_filter_s = v;
    }
    if let Some(v) = env_f64("HEIGHT") {
        config.body_pose.nominal_height_m = v;
    }
    let mut shadow_config = config.estimator;
    if let Some(v) = env_f64("ACC_NOISE") {
        shadow_config.acceleration_noise_mps2_per_sqrt_hz = v;
    }
    if let Some(v) = env_f64("STANCE_NOISE") {
        shadow_config.stance_foot_noise_m_per_sqrt_s = v;
    }
    if let Some(v) = env_f64("VEL_NOISE") {
        shadow_config.foot_velocity_noise_mps = v;
    }
    let slip_oracle_mps = env_f64("SLIP_ORACLE");
    let mut shadow = StateEstimator::new(shadow_config, &model).unwrap();
    let contact_estimator = ContactEstimator::new(ContactConfig::default(), &model).unwrap();
    let mut robot = RobotController::new(model.clone(), config).unwrap();
    let _ = robot.control(&sim.control_input());
    let goal = foothold_protocol::Goal {
        x_m: scenario.goal.x_m,
        y_m: scenario.goal.y_m,
        ..Default::default()
    };
    if std::env::var("NOGOAL").is_err() {
        println!("{:?}", robot.handle_goal(Ok(goal)).result);
    }
    let mut planned = [true; 4];
    let mut last_t: Option<f64> = None;
    let mut max_shadow_err = 0.0f64;
    let mut max_robot_err = 0.0f64;
    let mut k = 0u64;
    let mut slip_seen = [0.0f64; 4];
    let mut previous_feet = sim.ground_truth().foot_in_world_m;
    while sim.sim_time_s() < secs {
        // Shadow estimator on this tick's readings, with the planned contacts the controller
        // will use this tick (published at the end of the previous one).
        {
            let input = sim.control_input();
            let t = input.imu.header.stamp.secs();
            let truth = input.truth;
            let contact = match shadow_mode.as_str() {
                "truth" => truth.contacts,
                "force" => {
                    let readings = JointReadings::from_joint_state(&model, input.joints).unwrap();
                    let imu = ImuReading::from_imu_sample(input.imu).unwrap();
                    contact_estimator
                        .estimate(
                            &imu.world_from_body,
                            &readings.q_rad,
                            &readings.effort_nm.unwrap(),
                            planned,
                        )
                        .contact
                }
                _ => planned,
            };
            let mut contact = contact;
            if let Some(limit) = slip_oracle_mps {
                let dt = last_t.map_or(0.002, |last| (t - last).max(1e-6));
                for leg in 0..4 {
                    let d = diff(&previous_feet[leg], &truth.foot_in_world_m[leg]);
                    if norm(&d) / dt > limit {
                        contact[leg] = false;
                    }
                }
            }
            match last_t {
                None => {
                    let mut pose = BodyState::from_ground_truth(truth).unwrap().world_from_body;
                    pose.rotation = ImuReading::from_imu_sample(input.imu)
                        .unwrap()
                        .world_from_body;
                    let joints = JointReadings::from_joint_state(&model, input.joints).unwrap();
                    shadow.reset(pose, &joints.q_rad).unwrap();
                }
                Some(last) if t > last => {
                    let e = EstimatorInput::from_messages(
                        &model,
                        input.imu,
                        input.joints,
                        t - last,
                        contact,
                        [None; 4],
                    )
                    .unwrap();
                    if let Err(err) = shadow.update(&e) {
                        println!("  shadow rejected: {err}");
                    }
                }
                _ => {}
            }
            let dt_print = last_t.map_or(0.002, |last| (t - last).max(1e-6));
            last_t = Some(t);
            let s = shadow.state();
            let g = truth.world_from_body.translation_m;
            let err = diff(s.world_from_body.translation.vector.as_slice(), &g);
            max_shadow_err = max_shadow_err.max(norm(&err));
            if t >= from_s && t <= to_s {
                let gv = truth.twist_in_world.linear_mps;
                let v = s.linear_velocity_in_world_mps;
                print!(
                    "  t={t:.3} plan={} used={} true={} err=({:+.4},{:+.4},{:+.4}) v=({:+.3},{:+.3},{:+.3}) tv=({:+.3},{:+.3},{:+.3})",
                    bits(planned),
                    bits(contact),
                    bits(truth.contacts),
                    err[0],
                    err[1],
                    err[2],
                    v.x,
                    v.y,
                    v.z,
                    gv[0],
                    gv[1],
                    gv[2]
                );
                for leg in 0..4 {
                    let f = diff(
                        s.feet_in_world_m[leg].as_slice(),
                        &truth.foot_in_world_m[leg],
                    );
                    print!(" f{leg}=({:+.3},{:+.3},{:+.3})", f[0], f[1], f[2]);
                }
                let fz: Vec<f64> = truth
                    .contact_force_in_world_n
                    .iter()
                    .map(|f| (f[2] * 10.0).round() / 10.0)
                    .collect();
                let readings = JointReadings::from_joint_state(&model, input.joints).unwrap();
                let imu = ImuReading::from_imu_sample(input.imu).unwrap();
                let fe: Vec<f64> = match readings.effort_nm {
                    Some(effort) => contact_estimator
                        .estimate(&imu.world_from_body, &readings.q_rad, &effort, [true; 4])
                        .normal_force_n
                        .iter()
                        .map(|f| f.map_or(f64::NAN, |f| (f * 10.0).round() / 10.0))
                        .collect(),
                    None => vec![],
                };
                // Kinematic error of each leg: R fk(q) against the true foot relative to the true
                // body, and the true foot centre's speed (m/s), for stance diagnostics.
                let true_body = BodyState::from_ground_truth(truth).unwrap();
                print!(" kin=");
                #[allow(clippy::needless_range_loop)] // several per-leg arrays, indexed alike
                for leg in 0..4 {
                    let rel =
                        imu.world_from_body * model.legs()[leg].foot_in_body(&readings.q_rad[leg]);
                    let g = truth.foot_in_world_m[leg];
                    let b = true_body.world_from_body.translation.vector;
                    let k = [
                        rel.x - (g[0] - b.x),
                        rel.y - (g[1] - b.y),
                        rel.z - (g[2] - b.z),
                    ];
                    let d = diff(&previous_feet[leg], &g);
                    print!(
                        "({:+.4},{:+.4},{:+.4};{:+.3},{:+.3},{:+.3})",
                        k[0],
                        k[1],
                        k[2],
                        -d[0] / dt_print,
                        -d[1] / dt_print,
                        -d[2] / dt_print
                    );
                }
                println!(" Fz={fz:?} Fest={fe:?}");
            }
        }
        if std::env::var("FORCELOG").is_ok()
            && sim.sim_time_s() >= from_s
            && sim.sim_time_s() <= to_s
        {
            let t = sim.ground_truth();
            print!("  F t={:.3}", sim.sim_time_s());
            #[allow(clippy::needless_range_loop)] // several per-leg arrays, indexed alike
            for leg in 0..4 {
                let f = t.contact_force_in_world_n[leg];
                let ft = f[0].hypot(f[1]);
                let v = diff(&t.foot_in_world_m[leg], &previous_feet[leg]);
                print!(
                    " [{leg}: fz {:6.1} ft/fz {:5.2} fx {:6.1} dx {:+.2}mm]",
                    f[2],
                    if f[2] > 1.0 { ft / f[2] } else { 0.0 },
                    f[0],
                    v[0] * 1000.0
                );
            }
            println!();
            let pv = sim.debug_foot_point_velocity();
            println!(
                "    point v(mm/s) {:?}",
                pv.iter()
                    .map(|(v, c)| format!(
                        "low({:+.0},{:+.0},{:+.0}) c({:+.0},{:+.0},{:+.0})",
                        v[0] * 1e3,
                        v[1] * 1e3,
                        v[2] * 1e3,
                        c[0] * 1e3,
                        c[1] * 1e3,
                        c[2] * 1e3
                    ))
                    .collect::<Vec<_>>()
            );
        }
        if std::env::var("SLIPLOG").is_ok() {
            let t = sim.ground_truth();
            #[allow(clippy::needless_range_loop)] // several per-leg arrays, indexed alike
            for leg in 0..4 {
                if t.foot_slip_m[leg] > slip_seen[leg] + 0.005 {
                    slip_seen[leg] = t.foot_slip_m[leg];
                    println!(
                        "  slip t={:.3} leg {leg} {:.3} m at ({:.3},{:.3},{:.3})",
                        sim.sim_time_s(),
                        t.foot_slip_m[leg],
                        t.foot_in_world_m[leg][0],
                        t.foot_in_world_m[leg][1],
                        t.foot_in_world_m[leg][2]
                    );
                }
                if t.foot_slip_m[leg] == 0.0 {
                    slip_seen[leg] = 0.0;
                }
            }
        }
        previous_feet = sim.ground_truth().foot_in_world_m;
        let _ = sim.step_with(&mut robot);
        for o in robot.drain_outbox() {
            match o {
                Outgoing::Keyframe(kf) => println!(
                    "  keyframe {} swing {:?} body {:?} feet {:?}",
                    kf.index,
                    kf.swing_leg,
                    kf.world_from_body.translation_m,
                    kf.footholds_in_world_m
                ),
                Outgoing::Health(h) if !h.notes.is_empty() => {
                    println!("  health {:?}", h.notes)
                }
                Outgoing::State(st) => {
                    planned = st.contacts;
                    let t = sim.ground_truth();
                    let e = st.world_from_body.translation_m;
                    let g = t.world_from_body.translation_m;
                    let d = diff(&e, &g);
                    max_robot_err = max_robot_err.max(norm(&d));
                    if k.is_multiple_of(50) {
                        let se = shadow.state().world_from_body.translation.vector;
                        println!(
                            "  est err ({:.3},{:.3},{:.3}) shadow err ({:.3},{:.3},{:.3}) est v {:?} true v {:?}",
                            d[0],
                            d[1],
                            d[2],
                            se.x - g[0],
                            se.y - g[1],
                            se.z - g[2],
                            st.twist_in_world
                                .linear_mps
                                .map(|x| (x * 1000.0).round() / 1000.0),
                            t.twist_in_world
                                .linear_mps
                                .map(|x| (x * 1000.0).round() / 1000.0)
                        );
                    }
                }
                _ => {}
            }
        }
        k += 1;
        if k.is_multiple_of(10) {
            let t = sim.ground_truth();
            let q = t.world_from_body.rotation_xyzw;
            let p = t.world_from_body.translation_m;
            if k.is_multiple_of(50) {
                println!(
                    "t={:.3} p=({:.3},{:.3},{:.3}) q=({:.3},{:.3},{:.3},{:.3}) contacts={:?} fallen={} goal={:.3}",
                    sim.sim_time_s(),
                    p[0],
                    p[1],
                    p[2],
                    q[0],
                    q[1],
                    q[2],
                    q[3],
                    t.contacts,
                    t.fallen,
                    t.distance_to_goal_m
                );
                if std::env::var("FEET").is_ok() {
                    let f = t.foot_in_world_m;
                    println!(
                        "    feet LF({:.3},{:.3},{:.3}) RF({:.3},{:.3},{:.3}) LB({:.3},{:.3},{:.3}) RB({:.3},{:.3},{:.3})",
                        f[0][0],
                        f[0][1],
                        f[0][2],
                        f[1][0],
                        f[1][1],
                        f[1][2],
                        f[2][0],
                        f[2][1],
                        f[2][2],
                        f[3][0],
                        f[3][1],
                        f[3][2]
                    );
                }
            }
            if t.fallen {
                println!("fallen");
                break;
            }
        }
    }
    if std::env::var("MAP").is_ok() {
        // Rows along x (far side first), columns along y (left first): '.' no data, 'o' valid
        // but no plane, 'e' plane edge, 's' safe within 4.5 cm of an edge, '#' safe.
        let out = robot.terrain();
        let g = &out.geometry;
        for row in (0..g.rows).rev() {
            let line: String = (0..g.cols)
                .rev()
                .map(|col| {
                    let i = g.index(row, col);
                    if !out.valid[i] {
                        '.'
                    } else if out.safe[i] && out.distance_to_edge_m[i] >= 0.045 {
                        '#'
                    } else if out.safe[i] {
                        's'
                    } else if out.edge[i] {
                        'e'
                    } else {
                        'o'
                    }
                })
                .collect();
            let [cx, cy] = g.cell_centre_m(row, 0);
            let [wx, _] = out.world_from_grid.world_from_grid_xy([cx, cy]);
            println!("  {wx:6.3} {line}");
            if std::env::var("MAPZ").is_ok() {
                let z: Vec<String> = (0..g.cols)
                    .rev()
                    .map(|col| {
                        let i = g.index(row, col);
                        if out.valid[i] {
                            format!("{:+.0}", out.heights_m[i] * 100.0)
                        } else {
                            " .".into()
                        }
                    })
                    .collect();
                let tilt: Vec<String> = (0..g.cols)
                    .rev()
                    .map(|col| {
                        let i = g.index(row, col);
                        if out.has_normal[i] {
                            format!("{:.0}", f64::from(out.normals[i][2]).acos().to_degrees())
                        } else {
                            ".".into()
                        }
                    })
                    .collect();
                println!("         z {}", z.join(" "));
                println!("      tilt {}", tilt.join(" "));
            }
        }
    }
    println!(
        "max position error: controller {max_robot_err:.4} m, shadow {max_shadow_err:.4} m; goal {:.3} m; max slip {:.3} m; t {:.2} s",
        sim.ground_truth().distance_to_goal_m,
        sim.ground_truth().max_slip_m,
        sim.sim_time_s()
    );
}

fn bits(c: [bool; 4]) -> String {
    c.iter().map(|&b| if b { '1' } else { '0' }).collect()
}

fn diff(a: &[f64], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(v: &[f64; 3]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}
