//! The simulator's settings: robot file, physics, rates, sensors, ground truth, stand pose.
//!
//! Every struct has public documented fields, the default in each field's doc and `impl Default`;
//! [`SimConfig::validate`] checks the whole tree and names the bad field.

use std::path::PathBuf;

use crate::ground_truth::TruthConfig;
use crate::scenario::{InvalidField, check_positive, check_range};
use crate::sensors::{DepthConfig, EncoderConfig, ImuConfig};
use crate::stand::StandConfig;

/// The robot to simulate.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RobotConfig {
    /// The URDF file (`--robot FILE.urdf`). Default `None`: the bundled canine
    /// (`assets/robots/canine.urdf`, compiled in).
    pub urdf_path: Option<PathBuf>,
}

/// rapier integration settings. The defaults follow the measurements in
/// `shared/notes/rapier-3d-quadruped.md`.
#[derive(Clone, Debug, PartialEq)]
pub struct PhysicsConfig {
    /// Physics step, s. Default 0.001.
    pub dt_s: f64,
    /// Solver iterations per step, which rapier runs as substeps: each substep rebuilds and
    /// factorises the multibody's mass matrix, the largest cost of a step. Default 1 (with
    /// [`Self::pgs_iterations`] 4): measured against rapier's default of 4 substeps x 1 PGS
    /// iteration, standing height agreed to 0.03 mm and a 2 s slide down a 20 degree ramp at
    /// mu 0.1 to 0.04 %, at 2.8x less cost.
    pub solver_iterations: usize,
    /// Projected Gauss-Seidel iterations inside each substep. Default 4.
    pub pgs_iterations: usize,
    /// Natural frequency of contacts against the terrain, Hz. Default 240 (feet sink about
    /// 0.2 mm; rapier's 60 Hz lets them sink about 3 mm).
    pub contact_natural_frequency_hz: f64,
    /// Damping ratio of contacts against the terrain. Default 10 (rapier's).
    pub contact_damping_ratio: f64,
    /// Solve friction in the position-correction pass too. Default false: with it, walking
    /// stance feet drift backwards by centimetres per step at any friction (see
    /// [`crate::actuation`]).
    pub friction_in_bias_pass: bool,
    /// Gravity along -z, m/s^2. Default 9.81.
    pub gravity_mps2: f64,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        PhysicsConfig {
            dt_s: 0.001,
            solver_iterations: 1,
            pgs_iterations: 4,
            contact_natural_frequency_hz: 240.0,
            contact_damping_ratio: 10.0,
            friction_in_bias_pass: false,
            gravity_mps2: 9.81,
        }
    }
}

/// Everything the simulator needs besides the scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// The robot.
    pub robot: RobotConfig,
    /// Physics step and solver.
    pub physics: PhysicsConfig,
    /// Control tick: the period at which sensors are sampled and commands taken, s.
    /// Default 0.002 (500 Hz); must be a whole number of physics steps.
    pub control_period_s: f64,
    /// Depth sensor.
    pub depth: DepthConfig,
    /// IMU.
    pub imu: ImuConfig,
    /// Joint encoders.
    pub encoders: EncoderConfig,
    /// Contact, slip and fall detection.
    pub truth: TruthConfig,
    /// The standing pose the robot spawns in and the stand controller holds.
    pub stand: StandConfig,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            robot: RobotConfig::default(),
            physics: PhysicsConfig::default(),
            control_period_s: 0.002,
            depth: DepthConfig::default(),
            imu: ImuConfig::default(),
            encoders: EncoderConfig::default(),
            truth: TruthConfig::default(),
            stand: StandConfig::default(),
        }
    }
}

impl SimConfig {
    /// Physics steps per control tick.
    pub fn steps_per_tick(&self) -> usize {
        (self.control_period_s / self.physics.dt_s).round().max(1.0) as usize
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), crate::SimError> {
        self.check().map_err(|f| crate::SimError::Config {
            field: f.field,
            reason: f.reason,
        })
    }

    fn check(&self) -> Result<(), InvalidField> {
        let p = &self.physics;
        check_range("physics.dt_s", p.dt_s, 1.0e-5, 0.01)?;
        if p.solver_iterations == 0 || p.solver_iterations > 64 {
            return Err(InvalidField::new(
                "physics.solver_iterations",
                format!("must be in [1, 64], got {}", p.solver_iterations),
            ));
        }
        if p.pgs_iterations == 0 || p.pgs_iterations > 64 {
            return Err(InvalidField::new(
                "physics.pgs_iterations",
                format!("must be in [1, 64], got {}", p.pgs_iterations),
            ));
        }
        check_positive(
            "physics.contact_natural_frequency_hz",
            p.contact_natural_frequency_hz,
            1.0e5,
        )?;
        check_positive(
            "physics.contact_damping_ratio",
            p.contact_damping_ratio,
            1.0e3,
        )?;
        check_range("physics.gravity_mps2", p.gravity_mps2, 0.0, 100.0)?;
        check_range("control_period_s", self.control_period_s, p.dt_s, 0.1)?;
        let ratio = self.control_period_s / p.dt_s;
        if (ratio - ratio.round()).abs() > 1.0e-6 {
            return Err(InvalidField::new(
                "control_period_s",
                format!(
                    "must be a whole number of physics steps ({} s), got {}",
                    p.dt_s, self.control_period_s
                ),
            ));
        }
        self.depth.check()?;
        self.imu.check()?;
        self.encoders.check()?;
        self.truth.check()?;
        self.stand.check()
    }
}
