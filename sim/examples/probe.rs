#![allow(clippy::unwrap_used)]
use foothold_sim::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).cloned().unwrap_or("flat".into());
    let mu: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(0.8);
    let mut config = SimConfig::default();
    if let Some(p) = args.get(3) { if p != "-" { config.robot.urdf_path = Some(p.into()); } }
    if let Some(n) = args.get(4) { config.physics.solver_iterations = n.parse().unwrap(); }
    if let Some(n) = args.get(5) { config.physics.pgs_iterations = n.parse().unwrap(); }
    let scenario = if name == "ramp" {
        let text = r#"
name = "ramp"
seed = 3
time_limit_s = 20.0
[friction]
mu = 0.5
[start]
x_m = 0.0
y_m = 0.0
pitch_rad = -0.3490658503988659
[goal]
x_m = 3.0
y_m = 0.0
[terrain]
kind = "ramp"
angle_rad = 0.3490658503988659
length_m = 30.0
"#;
        Scenario::from_toml_str(text, "ramp").unwrap().with_friction(mu).unwrap()
    } else {
        Scenario::builtin(&name).unwrap().with_friction(mu).unwrap()
    };
    let mut sim = Simulation::new(&scenario, &config).unwrap();
    let mut stand = sim.stand_controller();
    let t = sim.ground_truth();
    println!("t0 z {:.4} feet {:?}", t.world_from_body.translation_m[2], t.foot_in_world_m);
    let t0 = std::time::Instant::now();
    for k in 0..5000 {
        sim.step_with(&mut stand).unwrap();
        if k % 250 == 0 {
            let t = sim.ground_truth();
            let fz: f64 = t.contact_force_in_world_n.iter().map(|f| f[2]).sum();
            let fx: f64 = t.contact_force_in_world_n.iter().map(|f| f[0]).sum();
            println!("t {:.2} z {:.5} x {:.5} fz {:.2} fx {:.2} contacts {:?} slip {:.5} pen {:?} fallen {} tau {:?}",
                sim.sim_time_s(), t.world_from_body.translation_m[2], t.world_from_body.translation_m[0], fz, fx, t.contacts, t.max_slip_m,
                sim.foot_penetration_m(), t.fallen, &sim.applied_torques_nm()[..3]);
        }
    }
    println!("wall {:?} stages {:?} mass {}", t0.elapsed(), sim.stage_times(), sim.model().mass_kg);
    println!("cloud points {}", sim.last_cloud().points_m.len());
}
