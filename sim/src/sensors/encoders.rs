//! Joint encoders: angle and rate of every actuated joint, plus the torque applied.

use foothold_protocol::{Header, JointState, Stamp, frames};
use rand_chacha::ChaCha8Rng;

use super::gaussian;
use crate::scenario::{InvalidField, check_range};

/// Encoder noise.
#[derive(Clone, Debug, PartialEq)]
pub struct EncoderConfig {
    /// Standard deviation of the angle noise, rad. Default 1e-4 (a 14-bit encoder's step).
    pub position_noise_rad: f64,
    /// Standard deviation of the rate noise, rad/s. Default 0.01.
    pub velocity_noise_radps: f64,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        EncoderConfig {
            position_noise_rad: 1.0e-4,
            velocity_noise_radps: 0.01,
        }
    }
}

impl EncoderConfig {
    pub(crate) fn check(&self) -> Result<(), InvalidField> {
        check_range(
            "encoders.position_noise_rad",
            self.position_noise_rad,
            0.0,
            1.0,
        )?;
        check_range(
            "encoders.velocity_noise_radps",
            self.velocity_noise_radps,
            0.0,
            100.0,
        )
    }
}

/// The encoder reading of every tick, kept in a reused message.
#[derive(Clone, Debug)]
pub struct Encoders {
    config: EncoderConfig,
    state: JointState,
}

impl Encoders {
    pub(crate) fn new(config: EncoderConfig, names: Vec<String>) -> Self {
        let n = names.len();
        Encoders {
            config,
            state: JointState {
                header: Header::new(Stamp::default(), frames::BODY, 0),
                names,
                position_rad: vec![0.0; n],
                velocity_radps: vec![0.0; n],
                effort_nm: vec![0.0; n],
            },
        }
    }

    /// Samples true angles, rates and applied torques (wire order) at `stamp`.
    pub(crate) fn sample(
        &mut self,
        stamp: Stamp,
        seq: u64,
        q_rad: &[f64],
        qd_radps: &[f64],
        effort_nm: &[f64],
        rng: &mut ChaCha8Rng,
    ) {
        let s = &mut self.state;
        s.header.stamp = stamp;
        s.header.seq = seq;
        for i in 0..s.position_rad.len() {
            s.position_rad[i] = q_rad[i] + gaussian(rng, self.config.position_noise_rad);
            s.velocity_radps[i] = qd_radps[i] + gaussian(rng, self.config.velocity_noise_radps);
            s.effort_nm[i] = effort_nm[i];
        }
    }

    /// The latest reading.
    pub fn state(&self) -> &JointState {
        &self.state
    }
}
