//! Debug trace of one trial: prints ground truth every 20 ms.
use foothold_protocol::Controller;
use foothold_robot::controller::{RobotConfig, RobotController, StateSourceKind};
use foothold_robot::kinematics::QuadrupedModel;
use foothold_sim::{Scenario, SimConfig, Simulation};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    { let m = QuadrupedModel::canine().unwrap(); for l in m.legs() { println!("{:?} hip {:?} nominal foot {:?} reach {}", l.leg(), l.hip_in_body().as_slice(), l.foot_in_body(&l.nominal_q()).as_slice(), l.max_reach_m()); } }
    let name = args.get(1).map(String::as_str).unwrap_or("flat");
    let mu: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.8);
    let secs: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(5.0);
    let scenario = Scenario::builtin_or_load(name).unwrap().with_friction(mu).unwrap();
    let mut sim = Simulation::new(&scenario, &SimConfig::default()).unwrap();
    let model = QuadrupedModel::canine().unwrap();
    let config = RobotConfig { mu, state_source: StateSourceKind::GroundTruth, ..RobotConfig::default() };
    let mut robot = RobotController::new(model, config).unwrap();
    let _ = robot.control(&sim.control_input());
    let goal = foothold_protocol::Goal { x_m: scenario.goal.x_m, y_m: scenario.goal.y_m, ..Default::default() };
    println!("{:?}", robot.handle_goal(Ok(goal)).result);
    let mut k = 0;
    while sim.sim_time_s() < secs {
        let _ = sim.step_with(&mut robot);
        for o in robot.drain_outbox() {
            match o {
                foothold_robot::controller::Outgoing::Keyframe(kf) => println!("  keyframe {} swing {:?} body {:?} feet {:?}", kf.index, kf.swing_leg, kf.world_from_body.translation_m, kf.footholds_in_world_m),
                foothold_robot::controller::Outgoing::Health(h) => if !h.notes.is_empty() { println!("  health {:?}", h.notes) },
                foothold_robot::controller::Outgoing::Forces(f) if k % 10 == 0 => println!("  grf {:?} {:?}", f.force_in_world_n.map(|v| v.map(|x| (x * 10.0).round() / 10.0)), f.source),
                _ => {}
            }
        }
        k += 1;
        if k % 10 == 0 {
            let t = sim.ground_truth();
            let q = t.world_from_body.rotation_xyzw;
            let p = t.world_from_body.translation_m;
            println!("t={:.3} p=({:.3},{:.3},{:.3}) q=({:.3},{:.3},{:.3},{:.3}) contacts={:?} fallen={}", sim.sim_time_s(), p[0], p[1], p[2], q[0], q[1], q[2], q[3], t.contacts, t.fallen);
            if t.fallen { break; }
        }
    }
}
#[allow(dead_code)]
fn nominal() {}
