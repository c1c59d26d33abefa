//! Settings of the whole robot stack.

use crate::control::{JointControlConfig, MpcConfig};
use crate::estimation::EstimatorConfig;
use crate::goal::GoalPolicy;
use crate::perception::PerceptionConfig;
use crate::planning::{BodyPoseConfig, CrawlTiming, FootstepConfig};

/// Which footstep and body-pose planner runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PlannerKind {
    /// The method: friction shrinks the footstep search region, scores slopes against the
    /// friction cone and reduces the CoM motion.
    #[default]
    FrictionAware,
    /// The paper's baseline: the same stack with friction left out of footstep and body-pose
    /// planning (the MPC keeps the true friction cone).
    Baseline,
}

/// Where the body state comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum StateSourceKind {
    /// The Kalman filter on IMU, encoders and leg kinematics (the default).
    #[default]
    Estimator,
    /// The simulator's ground truth (ablations only).
    GroundTruth,
}

/// Everything the robot stack is configured by.
#[derive(Clone, Debug)]
pub struct RobotConfig {
    /// Terrain perception. Default [`PerceptionConfig::default`] (the paper's 3 cm cells,
    /// shoulders set from the URDF) on a 1.5 m x 1.5 m map: the paper's 1.0 m map ends 0.5 m
    /// ahead of the body, where a front foot's widened search region (0.34 m nominal reach
    /// plus 0.225 m) does not fit, and stepping stones 0.35 m apart half fall off it.
    pub perception: PerceptionConfig,
    /// Footstep planner. Default [`FootstepConfig::default`].
    pub footstep: FootstepConfig,
    /// Body pose planner. Default [`BodyPoseConfig::default`].
    pub body_pose: BodyPoseConfig,
    /// Crawl timing. Default [`CrawlTiming::default`].
    pub gait: CrawlTiming,
    /// MPC. Default [`MpcConfig::default`].
    pub mpc: MpcConfig,
    /// Joint PD and feed-forward. Default [`JointControlConfig::default`].
    pub joint: JointControlConfig,
    /// State estimator. Default [`EstimatorConfig::default`].
    pub estimator: EstimatorConfig,
    /// Goal acceptance. Default [`GoalPolicy::default`].
    pub goal_policy: GoalPolicy,
    /// Planner variant. Default friction-aware.
    pub planner: PlannerKind,
    /// State source. Default the estimator.
    pub state_source: StateSourceKind,
    /// Ground friction coefficient used by the planners and the MPC's cones. Default 0.4.
    pub mu: f64,
    /// MPC rate, Hz (at most the control rate). Default 50.
    pub mpc_rate_hz: f64,
    /// Peak body speed of a shift, m/s: longer shifts are stretched in time. Default 0.25.
    pub max_body_speed_mps: f64,
    /// Forward advance of each foot per gait cycle, m. Default 0.20.
    pub stride_m: f64,
    /// Swing apex above the highest of lift-off, touchdown and the terrain between, m.
    /// Default 0.06.
    pub swing_clearance_m: f64,
    /// The swing ends this far below the foothold, so the foot reaches the ground despite
    /// tracking error, m. Default 0.01. The cost: the swing PD presses the landed foot into the
    /// ground until the swing ends, along the leg rather than straight down (at mu 0.2 a front
    /// foot's first touchdown slid 1.4 cm; 0.28 cm at 0.005 with a 0.15 hold).
    pub touchdown_depth_m: f64,
    /// Fraction of each swing the foot spends at rest on its touchdown point before the leg
    /// turns to stance, in `[0, 0.5]`. Default 0. The joint PD lags the swing, so the foot lands
    /// while the reference still moves; a hold lets it settle. With 0.15 and a 0.005 m depth
    /// the robot crossed the stones at mu 0.2 in 6 of 10 seeds (0 of 3 with the defaults), but
    /// Stairs II at mu 0.2 in 9 of 10 (10 of 10) and one Stairs II seed at 0.8 slipped 11 cm
    /// (3-5 cm): the shorter motion lags more on long steps.
    pub swing_hold_fraction: f64,
    /// The goal counts as reached within this horizontal distance of the body estimate, m.
    /// Default 0.03: under the scenarios' 5 cm with room for the estimator's few millimetres
    /// (at 5 cm a robot whose estimate said 4.9 cm stopped 5.2 cm short).
    pub goal_tolerance_m: f64,
    /// Period of Health reports, s. Default 1.
    pub health_period_s: f64,
    /// Period of RobotState reports, s. Default 0.02 (50 Hz).
    pub state_period_s: f64,
}

impl Default for RobotConfig {
    fn default() -> Self {
        RobotConfig {
            perception: PerceptionConfig {
                length_x_m: 1.5,
                length_y_m: 1.5,
                ..PerceptionConfig::default()
            },
            footstep: FootstepConfig::default(),
            body_pose: BodyPoseConfig::default(),
            gait: CrawlTiming::default(),
            mpc: MpcConfig::default(),
            joint: JointControlConfig::default(),
            estimator: EstimatorConfig::default(),
            goal_policy: GoalPolicy::default(),
            planner: PlannerKind::default(),
            state_source: StateSourceKind::default(),
            mu: 0.4,
            mpc_rate_hz: 50.0,
            max_body_speed_mps: 0.4,
            stride_m: 0.28,
            swing_clearance_m: 0.06,
            touchdown_depth_m: 0.01,
            swing_hold_fraction: 0.0,
            goal_tolerance_m: 0.03,
            health_period_s: 1.0,
            state_period_s: 0.02,
        }
    }
}

/// A setting out of range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("robot config: {field} {reason}")]
pub struct RobotConfigError {
    /// The field.
    pub field: &'static str,
    /// What is wrong.
    pub reason: &'static str,
}

impl RobotConfig {
    /// Checks the stack-level fields (each sub-config validates itself when built).
    pub fn validate(&self) -> Result<(), RobotConfigError> {
        const POSITIVE: &str = "must be a positive finite number";
        const NON_NEGATIVE: &str = "must be a finite number >= 0";
        let positive = |v: f64| (v.is_finite() && v > 0.0, POSITIVE);
        let non_negative = |v: f64| (v.is_finite() && v >= 0.0, NON_NEGATIVE);
        let checks = [
            ("mu", positive(self.mu)),
            ("mpc_rate_hz", positive(self.mpc_rate_hz)),
            ("max_body_speed_mps", positive(self.max_body_speed_mps)),
            ("stride_m", non_negative(self.stride_m)),
            ("swing_clearance_m", positive(self.swing_clearance_m)),
            ("goal_tolerance_m", positive(self.goal_tolerance_m)),
            ("touchdown_depth_m", non_negative(self.touchdown_depth_m)),
            (
                "swing_hold_fraction",
                (
                    (0.0..=0.5).contains(&self.swing_hold_fraction),
                    "must lie in [0, 0.5]",
                ),
            ),
            ("health_period_s", positive(self.health_period_s)),
            ("state_period_s", positive(self.state_period_s)),
            ("gait.shift_s", positive(self.gait.shift_s)),
            ("gait.swing_s", positive(self.gait.swing_s)),
        ];
        match checks.iter().find(|(_, (ok, _))| !ok) {
            Some((field, (_, reason))) => Err(RobotConfigError { field, reason }),
            None => Ok(()),
        }
    }

    /// This config with the planner flags set for `planner`.
    pub fn with_planner(mut self, planner: PlannerKind) -> Self {
        self.planner = planner;
        let aware = planner == PlannerKind::FrictionAware;
        self.footstep.friction_aware = aware;
        self.body_pose.friction_aware = aware;
        self
    }
}
