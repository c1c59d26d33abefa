//! The whole robot stack behind one [`Controller`]: sensor data in, joint commands out, and the
//! messages to publish in an outbox. Sans-IO: the Zenoh node and the in-process lockstep runner
//! drive the same [`RobotController`].
//!
//! Each control tick (the simulator's 500 Hz): read the joints and the state (estimator, or
//! ground truth for ablations); run perception when a cloud arrived (80 Hz); step the crawl gait
//! and plan the next keyframe when a body shift starts (footstep + body pose); sample the body
//! reference and the swing trajectory; solve the MPC at `mpc_rate_hz` (50 Hz); compute joint PD
//! targets plus `J^T f` feed-forward.

mod config;
/// Ground reaction forces (MPC) and joint targets.
mod forces;
mod inputs;
/// The gait, footstep and body-pose planning, swing trajectories.
mod keyframes;
mod outbox;
mod reference;
/// One control tick: state, perception, plan, forces.
mod step;

pub use config::{PlannerKind, RobotConfig, RobotConfigError, StateSourceKind};
pub use inputs::{BodyEstimate, InputError, LegJoints, isometry, leg_joints, pose};
pub use outbox::Outgoing;
pub use reference::{BodyMotion, BodySample};

use foothold_protocol::{
    ControlInput, Controller, DecodeError, Fallback, Goal, GoalAck, Header, Health, JointCommand,
    JointTarget, LoopRate, Stamp, frames,
};
use nalgebra::Vector3;

use crate::control::{JointControlError, JointController, Mpc, MpcError, SrbBody};
use crate::estimation::{EstimatorError, StateEstimator};
use crate::goal::{GoalContext, review_goal};
use crate::kinematics::QuadrupedModel;
use crate::perception::{ConfigError, TerrainPerception};
use crate::planning::{Candidate, CrawlGait};

/// Why the stack could not be built.
#[derive(Debug, thiserror::Error)]
pub enum RobotBuildError {
    /// A stack-level setting.
    #[error(transparent)]
    Config(#[from] RobotConfigError),
    /// Perception settings.
    #[error("perception config: {0}")]
    Perception(#[from] ConfigError),
    /// MPC settings or body.
    #[error("mpc: {0}")]
    Mpc(#[from] MpcError),
    /// Joint control settings.
    #[error("joint control: {0:?}")]
    Joint(JointControlError),
    /// State estimator settings.
    #[error("state estimator: {0}")]
    Estimator(EstimatorError),
}

/// Counters for Health.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RobotCounters {
    /// Ticks run.
    pub ticks: u64,
    /// Clouds processed.
    pub clouds: u64,
    /// Clouds refused by perception.
    pub perception_errors: u64,
    /// MPC solves.
    pub mpc_solves: u64,
    /// MPC solves that fell back to static balance.
    pub mpc_fallbacks: u64,
    /// Keyframes planned.
    pub keyframes: u64,
    /// Ticks whose sensor data could not be used (the last command was held).
    pub bad_inputs: u64,
    /// Goals refused.
    pub goals_rejected: u64,
    /// Outgoing messages dropped because nobody drained the outbox (in-process trials).
    pub outbox_dropped: u64,
}

/// The robot stack.
pub struct RobotController {
    config: RobotConfig,
    model: QuadrupedModel,
    perception: TerrainPerception,
    has_terrain: bool,
    mpc: Mpc,
    estimator: StateEstimator,
    joints: JointController,
    command_names: Vec<String>,
    gait: CrawlGait,
    plan: keyframes::PlanState,
    goal: Option<Goal>,
    last_command: Option<JointCommand>,
    last_t_s: Option<f64>,
    next_mpc_t_s: f64,
    next_state_t_s: f64,
    next_health_t_s: f64,
    forces_in_world_n: [Vector3<f64>; 4],
    mpc_solve_ms: Vec<f64>,
    all_solve_ms: Vec<f64>,
    candidates: Vec<Candidate>,
    seq: u64,
    fallback: Fallback,
    notes: Vec<String>,
    /// Counters since start.
    pub counters: RobotCounters,
    outbox: Vec<Outgoing>,
    last_body: Option<BodyEstimate>,
}

/// Messages kept for a caller that does not drain the outbox; older ones are dropped.
const OUTBOX_CAPACITY: usize = 256;

impl RobotController {
    /// Builds the stack for `model` (the URDF the simulator uses).
    pub fn new(model: QuadrupedModel, config: RobotConfig) -> Result<Self, RobotBuildError> {
        config.validate()?;
        let config = config.clone().with_planner(config.planner);
        let mut perception_config = config.perception.clone();
        for leg in foothold_protocol::Leg::ALL {
            let hip = model.leg(leg).hip_in_body();
            perception_config.shoulders_in_body_m[leg.index()] = [hip.x, hip.y];
        }
        let perception = TerrainPerception::new(perception_config)?;
        let inertia = model.composite_inertia(&model.nominal_q());
        let mpc = Mpc::new(config.mpc, SrbBody::from_inertia(&inertia))?;
        let estimator =
            StateEstimator::new(config.estimator, &model).map_err(RobotBuildError::Estimator)?;
        let joints =
            JointController::new(model.clone(), config.joint).map_err(RobotBuildError::Joint)?;
        let command_names = model
            .joint_names()
            .iter()
            .flat_map(|leg| leg.iter().map(|n| (*n).to_owned()))
            .collect();
        Ok(RobotController {
            gait: CrawlGait::new(config.gait.clone()),
            config,
            model,
            perception,
            has_terrain: false,
            mpc,
            estimator,
            joints,
            command_names,
            plan: keyframes::PlanState::default(),
            goal: None,
            last_command: None,
            last_t_s: None,
            next_mpc_t_s: 0.0,
            next_state_t_s: 0.0,
            next_health_t_s: 0.0,
            forces_in_world_n: [Vector3::zeros(); 4],
            mpc_solve_ms: Vec::with_capacity(256),
            all_solve_ms: Vec::new(),
            candidates: Vec::with_capacity(512),
            seq: 0,
            fallback: Fallback::None,
            notes: Vec::new(),
            counters: RobotCounters::default(),
            outbox: Vec::with_capacity(16),
            last_body: None,
        })
    }

    /// The configuration in use.
    pub fn config(&self) -> &RobotConfig {
        &self.config
    }

    /// The robot model.
    pub fn model(&self) -> &QuadrupedModel {
        &self.model
    }

    /// Every MPC solve time since start, ms.
    pub fn solve_times_ms(&self) -> &[f64] {
        &self.all_solve_ms
    }

    /// The goal being walked to, if any.
    pub fn goal(&self) -> Option<&Goal> {
        self.goal.as_ref()
    }

    /// The body state used in the last tick (estimate, or ground truth in ablations).
    pub fn body_state(&self) -> Option<&BodyEstimate> {
        self.last_body.as_ref()
    }

    /// The latest terrain perception output (height map, planes, safe cells, stairs).
    pub fn terrain(&self) -> &crate::perception::TerrainOutput {
        self.perception.output()
    }

    /// Queues a message; beyond [`OUTBOX_CAPACITY`] undrained ones the oldest is dropped.
    fn publish(&mut self, message: Outgoing) {
        if self.outbox.len() >= OUTBOX_CAPACITY {
            self.outbox.remove(0);
            self.counters.outbox_dropped += 1;
        }
        self.outbox.push(message);
    }

    /// Messages produced since the last drain, oldest first.
    pub fn drain_outbox(&mut self) -> std::vec::Drain<'_, Outgoing> {
        self.outbox.drain(..)
    }

    fn header(&mut self, frame: &str) -> Header {
        self.seq += 1;
        Header::new(
            Stamp::sim_from_secs(self.last_t_s.unwrap_or(0.0)),
            frame,
            self.seq,
        )
    }

    /// Reviews a goal (or bytes that failed to decode as one) and answers. An accepted goal
    /// replaces the current one; a refused goal leaves the current goal in place.
    pub fn handle_goal(&mut self, goal: Result<Goal, DecodeError>) -> GoalAck {
        let header = self.header(frames::WORLD);
        let ack = match goal {
            Ok(goal) => {
                let context = GoalContext {
                    body_xy_m: self.plan.body_xy(),
                    unsafe_reason: self.unsafe_reason(),
                };
                let ack = review_goal(&goal, &self.config.goal_policy, &context, header);
                if matches!(ack.result, Some(Ok(_))) {
                    self.goal = Some(goal);
                    self.plan.goal_reached = false;
                }
                ack
            }
            Err(err) => GoalAck {
                header,
                goal_id: 0,
                goal_x_m: f64::NAN,
                goal_y_m: f64::NAN,
                result: Some(Err(foothold_protocol::GoalRejection::Malformed(
                    err.to_string(),
                ))),
            },
        };
        if !matches!(ack.result, Some(Ok(_))) {
            self.counters.goals_rejected += 1;
        }
        self.publish(Outgoing::GoalAck(ack.clone()));
        ack
    }

    fn unsafe_reason(&self) -> Option<&'static str> {
        if self.last_t_s.is_none() {
            Some("no sensor data yet")
        } else if self.plan.fallen {
            Some("the robot has fallen")
        } else {
            None
        }
    }

    /// Holds the joints where they are (used when inputs are unusable before any command).
    fn hold_command(&self, input: &ControlInput<'_>) -> JointCommand {
        if let Some(last) = &self.last_command {
            return last.clone();
        }
        let gains = &self.config.joint.stance;
        let targets = input
            .joints
            .names
            .iter()
            .enumerate()
            .map(|(i, _)| JointTarget {
                position_rad: input.joints.position_rad.get(i).copied().unwrap_or(0.0),
                velocity_radps: 0.0,
                kp: gains.kp_nm_per_rad[i % 3],
                kd: gains.kd_nms_per_rad[i % 3],
                torque_ff_nm: 0.0,
            })
            .map(|t| {
                if t.is_valid() {
                    t
                } else {
                    JointTarget::default()
                }
            })
            .collect();
        JointCommand {
            header: input.joints.header.clone(),
            names: input.joints.names.clone(),
            targets,
        }
    }

    fn push_health(&mut self) {
        let mut sorted = std::mem::take(&mut self.mpc_solve_ms);
        sorted.sort_by(f64::total_cmp);
        let pct = |p: f64| {
            (!sorted.is_empty()).then(|| sorted[((sorted.len() - 1) as f64 * p).round() as usize])
        };
        let header = self.header(frames::BODY);
        let health = Health {
            header,
            node: "robot".into(),
            loops: vec![LoopRate {
                name: "mpc".into(),
                rate_hz: sorted.len() as f64 / self.config.health_period_s,
                target_hz: self.config.mpc_rate_hz,
            }],
            mpc_solve_ms_median: pct(0.5),
            mpc_solve_ms_p99: pct(0.99),
            late_ticks: 0,
            decode_errors: self.counters.bad_inputs,
            fallback: self.fallback.clone(),
            notes: std::mem::take(&mut self.notes),
        };
        sorted.clear();
        self.mpc_solve_ms = sorted;
        self.publish(Outgoing::Health(health));
    }

    /// Records a note for the next Health report (deduplicated).
    fn note(&mut self, note: String) {
        if !self.notes.contains(&note) && self.notes.len() < 16 {
            tracing::warn!("{note}");
            self.notes.push(note);
        }
    }
}

impl Controller for RobotController {
    fn control(&mut self, input: &ControlInput<'_>) -> JointCommand {
        match self.tick(input) {
            Ok(command) => {
                if self.fallback == Fallback::HoldLastCommand {
                    self.fallback = Fallback::None;
                }
                self.last_command = Some(command.clone());
                command
            }
            Err(err) => {
                self.counters.bad_inputs += 1;
                self.fallback = Fallback::HoldLastCommand;
                self.note(format!("holding the last command: {err}"));
                self.hold_command(input)
            }
        }
    }
}
