//! The simulation: the rapier world with terrain and robot, stepped tick by tick.
//!
//! One control tick (2 ms by default) is a whole number of physics steps (1 ms by default).
//! Each physics step: the joint drivers compute and apply torques from the held targets
//! ([`crate::actuation`]), then rapier steps. After the tick's last step the sensors and the
//! ground truth are sampled, stamped with the tick's sim time; a controller answers those
//! readings with the command for the next tick. The same seed gives the same trajectory, bit for
//! bit: rapier runs single-threaded and every random draw comes from the scenario's seed.

use std::time::{Duration, Instant};

use foothold_protocol::{
    ControlInput, Controller, GroundTruth, ImuSample, JointCommand, JointState, PointCloud, Stamp,
    Twist,
};
use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::*;

use crate::SimError;
use crate::actuation::{Actuation, CommandError, read_joints};
use crate::config::SimConfig;
use crate::ground_truth::{FallReason, GroundTruthTracker, PhysicsView};
use crate::robot_model::{RobotBodies, RobotModel};
use crate::scenario::Scenario;
use crate::sensors::{DepthSensor, Encoders, Imu, TrunkMotion, terrain_only_filter};
use crate::stand::StandController;
use crate::terrain::Terrain;

/// Stream of the seeded generator used for sensor noise.
const SENSOR_RNG_STREAM: u64 = 2;

/// Wall time spent in each stage since the simulation was built.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimes {
    /// rapier's step.
    pub physics: Duration,
    /// Computing and applying joint torques.
    pub actuation: Duration,
    /// Depth ray casting.
    pub depth: Duration,
    /// IMU and encoders.
    pub proprioception: Duration,
    /// Ground truth (contact forces, slip, falls).
    pub ground_truth: Duration,
    /// Physics steps taken.
    pub steps: u64,
    /// Control ticks taken.
    pub ticks: u64,
    /// Depth scans taken.
    pub scans: u64,
}

fn robot_error(origin: &str, message: &str) -> SimError {
    SimError::Robot {
        origin: origin.to_owned(),
        message: message.to_owned(),
    }
}

/// A running simulation of one scenario.
pub struct Simulation {
    config: SimConfig,
    scenario: Scenario,
    model: RobotModel,
    world: PhysicsWorld,
    terrain: Terrain,
    terrain_bvh: BroadPhaseBvh,
    robot: RobotBodies,
    actuation: Actuation,
    depth: DepthSensor,
    imu: Imu,
    encoders: Encoders,
    truth: GroundTruthTracker,
    rng: ChaCha8Rng,
    steps_per_tick: usize,
    tick: u64,
    next_scan_s: f64,
    cloud_fresh: bool,
    scans: u64,
    q_rad: Vec<f64>,
    qd_radps: Vec<f64>,
    rejected_commands: u64,
    start_xy_m: [f64; 2],
    times: StageTimes,
}

impl Simulation {
    /// Builds the world of `scenario` with the robot standing at its start, and samples the
    /// sensors of tick 0.
    pub fn new(scenario: &Scenario, config: &SimConfig) -> Result<Simulation, SimError> {
        config.validate()?;
        scenario.validate().map_err(|f| SimError::Config {
            field: format!("scenario.{}", f.field),
            reason: f.reason,
        })?;
        let model = RobotModel::load_or_canine(config.robot.urdf_path.as_deref())?;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -config.physics.gravity_mps2 as Real);
        let p = &mut world.integration_parameters;
        p.dt = config.physics.dt_s as Real;
        p.num_solver_iterations = config.physics.solver_iterations;
        p.num_internal_pgs_iterations = config.physics.pgs_iterations;
        let softness = SpringCoefficients::new(
            config.physics.contact_natural_frequency_hz as Real,
            config.physics.contact_damping_ratio as Real,
        );
        p.static_contact_softness = softness;
        p.contact_softness = softness;
        p.friction_in_bias_pass = config.physics.friction_in_bias_pass;
        let mu = scenario.friction.mu;
        let terrain = Terrain::insert(
            &scenario.terrain,
            scenario.seed,
            mu,
            &mut world.bodies,
            &mut world.colliders,
        );
        let terrain_bvh = terrain.query_bvh(&world.colliders, &world.integration_parameters);
        let start = &scenario.start;
        let world_from_trunk = Pose::from_parts(
            Vector::new(start.x_m as Real, start.y_m as Real, 1.0),
            Rotation::from_rotation_z(start.yaw_rad as Real)
                * Rotation::from_rotation_y(start.pitch_rad as Real),
        );
        let robot = model
            .insert(
                mu,
                world_from_trunk,
                &mut world.bodies,
                &mut world.colliders,
                &mut world.multibody_joints,
            )
            .map_err(|message| SimError::Robot {
                origin: model.origin.clone(),
                message,
            })?;
        let stand_targets = config.stand.targets(&model);
        let mut sim = Simulation {
            actuation: Actuation::new(&model, stand_targets),
            depth: DepthSensor::new(config.depth.clone()),
            imu: Imu::new(config.imu.clone(), config.physics.gravity_mps2),
            encoders: Encoders::new(config.encoders.clone(), model.joint_names()),
            truth: GroundTruthTracker::new(config.truth.clone(), model.joints.len()),
            rng: {
                let mut rng = ChaCha8Rng::seed_from_u64(scenario.seed);
                rng.set_stream(SENSOR_RNG_STREAM);
                rng
            },
            steps_per_tick: config.steps_per_tick(),
            tick: 0,
            next_scan_s: 0.0,
            cloud_fresh: false,
            scans: 0,
            q_rad: vec![0.0; model.joints.len()],
            qd_radps: vec![0.0; model.joints.len()],
            rejected_commands: 0,
            start_xy_m: [start.x_m, start.y_m],
            times: StageTimes::default(),
            config: config.clone(),
            scenario: scenario.clone(),
            model,
            world,
            terrain,
            terrain_bvh,
            robot,
        };
        sim.set_up_joints()?;
        sim.place_on_terrain()?;
        // A step of zero length initialises mass properties and contacts without moving time.
        sim.world.integration_parameters.dt = 0.0;
        sim.world.step();
        sim.world.integration_parameters.dt = config.physics.dt_s as Real;
        sim.sample_tick();
        Ok(sim)
    }

    /// Joint damping and friction from the URDF; joints folded into the standing pose.
    fn set_up_joints(&mut self) -> Result<(), SimError> {
        let origin = self.model.origin.clone();
        let mb = self
            .world
            .multibody_joints
            .get_multibody_mut(self.robot.multibody)
            .ok_or_else(|| robot_error(&origin, "the robot's multibody is missing"))?;
        // Make sure the root is a free joint before reading dof indices.
        mb.forward_kinematics(&self.world.bodies, true);
        let ndofs = mb.ndofs();
        mb.damping_mut().fill(0.0);
        mb.frictions_mut().fill(0.0);
        let mut displacement: Vec<Real> = vec![0.0; ndofs];
        for (joint, bodies) in self.model.joints.iter().zip(&self.robot.joints) {
            let dof = mb
                .link(bodies.link_id)
                .map(|l| l.assembly_id())
                .filter(|&d| d < ndofs)
                .ok_or_else(|| {
                    robot_error(
                        &origin,
                        &format!("joint {} has no degree of freedom", joint.name),
                    )
                })?;
            mb.damping_mut()[dof] = joint.damping_nms_per_rad as Real;
            mb.frictions_mut()[dof] = joint.friction_nm as Real;
            displacement[dof] = self.config.stand.angle_rad(joint.role) as Real;
        }
        mb.apply_displacements(&displacement);
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
        Ok(())
    }

    /// Lowers (or raises) the robot so its lowest foot is `foot_clearance_m` above the terrain.
    fn place_on_terrain(&mut self) -> Result<(), SimError> {
        let feet = self.foot_centers_in_world_m();
        let mut lowest_clearance = f64::INFINITY;
        for (leg, foot) in feet.iter().enumerate() {
            let ground =
                self.terrain
                    .height_at(foot[0], foot[1])
                    .ok_or_else(|| SimError::Config {
                        field: "scenario.start".to_owned(),
                        reason: format!(
                            "no terrain under foot {leg} at ({:.2}, {:.2})",
                            foot[0], foot[1]
                        ),
                    })?;
            let clearance = foot[2] - self.model.feet[leg].radius_m - ground;
            lowest_clearance = lowest_clearance.min(clearance);
        }
        let dz = (self.scenario.start.foot_clearance_m - lowest_clearance) as Real;
        let origin = self.model.origin.clone();
        let mb = self
            .world
            .multibody_joints
            .get_multibody_mut(self.robot.multibody)
            .ok_or_else(|| robot_error(&origin, "the robot's multibody is missing"))?;
        let root = mb.root().rigid_body_handle();
        let Some(rb) = self.world.bodies.get_mut(root) else {
            return Err(robot_error(&origin, "the robot's root body is missing"));
        };
        let mut pose = *rb.position();
        pose.translation.z += dz;
        rb.set_position(pose, true);
        mb.forward_kinematics(&self.world.bodies, true);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
        Ok(())
    }

    /// Foot sphere centres, world frame, m, wire order.
    fn foot_centers_in_world_m(&self) -> [[f64; 3]; 4] {
        let mut out = [[0.0; 3]; 4];
        for (leg, foot) in self.robot.feet.iter().enumerate() {
            let Some(rb) = self.world.bodies.get(foot.body) else {
                continue;
            };
            let c = self.model.feet[leg].center_in_link_m;
            let p = *rb.position() * Vector::new(c[0] as Real, c[1] as Real, c[2] as Real);
            out[leg] = [p.x as f64, p.y as f64, p.z as f64];
        }
        out
    }

    /// Takes the command for the coming tick. A refused command leaves the previous one in
    /// force (and is counted in [`Self::rejected_commands`]).
    pub fn apply_command(&mut self, command: &JointCommand) -> Result<(), CommandError> {
        let result = self.actuation.set_command(command);
        if result.is_err() {
            self.rejected_commands += 1;
        }
        result
    }

    /// Runs one control tick of physics, then samples the sensors and ground truth of the next
    /// tick.
    pub fn advance(&mut self) {
        for _ in 0..self.steps_per_tick {
            let t0 = Instant::now();
            self.actuation.apply(
                &self.robot,
                &mut self.world.bodies,
                &self.world.multibody_joints,
            );
            let t1 = Instant::now();
            self.world.step();
            let t2 = Instant::now();
            self.times.actuation += t1 - t0;
            self.times.physics += t2 - t1;
            self.times.steps += 1;
        }
        self.tick += 1;
        self.times.ticks += 1;
        self.sample_tick();
    }

    /// One lockstep tick: the controller answers this tick's readings, its command is
    /// applied, physics runs to the next tick. Returns whether the command was accepted.
    pub fn step_with(&mut self, controller: &mut dyn Controller) -> Result<(), CommandError> {
        let command = controller.control(&self.control_input());
        let result = self.apply_command(&command);
        self.advance();
        result
    }

    fn sample_tick(&mut self) {
        let t_s = self.sim_time_s();
        let stamp = Stamp::sim_from_secs(t_s);
        let seq = self.tick;
        let t0 = Instant::now();
        read_joints(
            &self.robot,
            &self.world.multibody_joints,
            &mut self.q_rad,
            &mut self.qd_radps,
        );
        let Some(trunk) = self.world.bodies.get(self.robot.trunk) else {
            return;
        };
        let world_from_body = *trunk.position();
        let origin_velocity = trunk.velocity_at_point(world_from_body.translation);
        let angvel = trunk.angvel();
        let to_na = |v: Vector| Vector3::new(v.x as f64, v.y as f64, v.z as f64);
        let q = world_from_body.rotation;
        let motion = TrunkMotion {
            world_from_body: UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                q.w as f64, q.x as f64, q.y as f64, q.z as f64,
            )),
            angular_velocity_in_world_radps: to_na(angvel),
            origin_velocity_in_world_mps: to_na(origin_velocity),
        };
        let tick_s = self.steps_per_tick as f64 * self.config.physics.dt_s;
        self.imu.sample(stamp, seq, &motion, tick_s, &mut self.rng);
        self.encoders.sample(
            stamp,
            seq,
            &self.q_rad,
            &self.qd_radps,
            self.actuation.applied_nm(),
            &mut self.rng,
        );
        let t1 = Instant::now();
        self.cloud_fresh = false;
        if self.depth.enabled() && t_s + 1.0e-9 >= self.next_scan_s {
            while self.next_scan_s <= t_s + 1.0e-9 {
                self.next_scan_s += self.depth.period_s();
            }
            let queries = self.terrain_bvh.as_query_pipeline(
                self.world.narrow_phase.query_dispatcher(),
                &self.world.bodies,
                &self.world.colliders,
                terrain_only_filter(),
            );
            self.depth
                .scan(stamp, self.scans, &world_from_body, &queries, &mut self.rng);
            self.scans += 1;
            self.times.scans += 1;
            self.cloud_fresh = true;
        }
        let t2 = Instant::now();
        let twist = Twist {
            linear_mps: [
                origin_velocity.x as f64,
                origin_velocity.y as f64,
                origin_velocity.z as f64,
            ],
            angular_radps: [angvel.x as f64, angvel.y as f64, angvel.z as f64],
        };
        let feet = self.foot_centers_in_world_m();
        let view = PhysicsView {
            narrow_phase: &self.world.narrow_phase,
            dt_s: self.config.physics.dt_s,
            world_from_body,
            twist_in_world: twist,
            joint_position_rad: &self.q_rad,
            foot_colliders: self.robot.feet.map(|f| f.collider),
            foot_centers_in_world_m: feet,
            trunk_colliders: &self.robot.trunk_colliders,
            goal_xy_m: [self.scenario.goal.x_m, self.scenario.goal.y_m],
        };
        self.truth.update(stamp, seq, t_s, &view);
        let t3 = Instant::now();
        self.times.proprioception += t1 - t0;
        self.times.depth += t2 - t1;
        self.times.ground_truth += t3 - t2;
    }

    /// The readings of the current tick, as a controller sees them.
    pub fn control_input(&self) -> ControlInput<'_> {
        ControlInput {
            imu: self.imu.sample_ref(),
            joints: self.encoders.state(),
            cloud: self.cloud_fresh.then(|| self.depth.cloud()),
            truth: self.truth.truth(),
        }
    }

    /// A stand controller for this robot and this configuration's standing pose.
    pub fn stand_controller(&self) -> StandController {
        StandController::new(&self.model, &self.config.stand)
    }

    /// Sim time of the current tick, s.
    pub fn sim_time_s(&self) -> f64 {
        self.tick as f64 * self.steps_per_tick as f64 * self.config.physics.dt_s
    }

    /// Stamp of the current tick.
    pub fn stamp(&self) -> Stamp {
        Stamp::sim_from_secs(self.sim_time_s())
    }

    /// Ticks run so far.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// The current tick's IMU sample.
    pub fn imu(&self) -> &ImuSample {
        self.imu.sample_ref()
    }

    /// The current tick's encoder reading.
    pub fn joints(&self) -> &JointState {
        self.encoders.state()
    }

    /// The point cloud, if the depth sensor scanned on this tick.
    pub fn fresh_cloud(&self) -> Option<&PointCloud> {
        self.cloud_fresh.then(|| self.depth.cloud())
    }

    /// The last point cloud (possibly from an earlier tick; empty before the first scan).
    pub fn last_cloud(&self) -> &PointCloud {
        self.depth.cloud()
    }

    /// The current tick's ground truth.
    pub fn ground_truth(&self) -> &GroundTruth {
        self.truth.truth()
    }

    /// Why the fall detector fired, if it did.
    pub fn fall_reason(&self) -> Option<FallReason> {
        self.truth.fall_reason()
    }

    /// How far each foot sphere reaches into the terrain below it, m (0 when above it), wire
    /// order: the sphere's lowest point against the highest terrain surface under its centre.
    pub fn foot_penetration_m(&self) -> [f64; 4] {
        let feet = self.foot_centers_in_world_m();
        let mut out = [0.0; 4];
        for (leg, foot) in feet.iter().enumerate() {
            if let Some(ground) = self.terrain.height_at(foot[0], foot[1]) {
                out[leg] = (ground - (foot[2] - self.model.feet[leg].radius_m)).max(0.0);
            }
        }
        out
    }

    /// Horizontal distance the trunk has moved towards the goal since the start, m.
    pub fn progress_m(&self) -> f64 {
        let g = [self.scenario.goal.x_m, self.scenario.goal.y_m];
        let initial = (g[0] - self.start_xy_m[0]).hypot(g[1] - self.start_xy_m[1]);
        initial - self.truth.truth().distance_to_goal_m
    }

    /// Commands refused so far.
    pub fn rejected_commands(&self) -> u64 {
        self.rejected_commands
    }

    /// The torque each joint received in the last physics step, Nm, wire order.
    pub fn applied_torques_nm(&self) -> &[f64] {
        self.actuation.applied_nm()
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The terrain.
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// Rays per depth scan.
    pub fn rays_per_scan(&self) -> usize {
        self.depth.rays_per_scan()
    }

    /// Wall time per stage so far.
    pub fn stage_times(&self) -> StageTimes {
        self.times
    }

    /// World pose of every link body (links on fixed joints are merged into their parents),
    /// for viewers: `(URDF link name, world_from_link)`.
    pub fn link_poses_in_world(&self) -> Vec<(&str, foothold_protocol::Pose)> {
        self.robot
            .link_bodies
            .iter()
            .filter_map(|(name, h)| {
                self.world
                    .bodies
                    .get(*h)
                    .map(|rb| (name.as_str(), crate::ground_truth::wire_pose(rb.position())))
            })
            .collect()
    }

    /// DEBUG: per foot, velocity of the foot's material point at the sphere's lowest point, and
    /// the centre velocity.
    pub fn debug_foot_point_velocity(&self) -> [([f64; 3], [f64; 3]); 4] {
        std::array::from_fn(|l| {
            let foot = &self.robot.feet[l];
            let rb = &self.world.bodies[foot.body];
            let col = &self.world.colliders[foot.collider];
            let c = col.position().translation;
            let r = col.shape().as_ball().map_or(0.02, |b| b.radius);
            let low = Vector::new(c.x, c.y, c.z - r);
            let v = rb.velocity_at_point(low);
            let vc = rb.velocity_at_point(c);
            (
                [v.x as f64, v.y as f64, v.z as f64],
                [vc.x as f64, vc.y as f64, vc.z as f64],
            )
        })
    }

    /// The rapier world, read-only (for viewers and diagnostics).
    pub fn physics(&self) -> &PhysicsWorld {
        &self.world
    }
}
