//! Simulated sensors: everything the robot learns about the world comes through here.
//!
//! All readings are stamped with sim time and made from the physics state after the step that
//! ends a control tick; noise is drawn from the scenario's seeded generator, so a seed gives the
//! same readings every run.

mod depth;
mod encoders;
mod imu;

pub(crate) use depth::terrain_only_filter;
pub use depth::{DepthConfig, DepthSensor};
pub use encoders::{EncoderConfig, Encoders};
pub(crate) use imu::TrunkMotion;
pub use imu::{Imu, ImuConfig};

use rand_distr::{Distribution, Normal};

/// One sample of zero-mean Gaussian noise with standard deviation `std` (0 gives 0 and draws
/// nothing, so noise-free configurations do not consume the generator).
pub(crate) fn gaussian(rng: &mut impl rand::Rng, std: f64) -> f64 {
    if std <= 0.0 {
        return 0.0;
    }
    Normal::new(0.0, std).map(|n| n.sample(rng)).unwrap_or(0.0)
}
