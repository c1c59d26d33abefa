//! IMU on the trunk (the IMU frame is the body frame): orientation, angular velocity and
//! specific force, with Gaussian noise.

use foothold_protocol::{Header, ImuSample, Stamp, frames};
use nalgebra::{UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;

use super::gaussian;
use crate::scenario::{InvalidField, check_range};

/// IMU noise.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuConfig {
    /// Standard deviation of the gyro noise per axis, rad/s. Default 0.002.
    pub gyro_noise_radps: f64,
    /// Standard deviation of the accelerometer noise per axis, m/s^2. Default 0.02.
    pub accel_noise_mps2: f64,
    /// Standard deviation of the orientation estimate's error per axis, rad. Default 0.001.
    pub orientation_noise_rad: f64,
}

impl Default for ImuConfig {
    fn default() -> Self {
        ImuConfig {
            gyro_noise_radps: 0.002,
            accel_noise_mps2: 0.02,
            orientation_noise_rad: 0.001,
        }
    }
}

impl ImuConfig {
    pub(crate) fn check(&self) -> Result<(), InvalidField> {
        check_range("imu.gyro_noise_radps", self.gyro_noise_radps, 0.0, 10.0)?;
        check_range("imu.accel_noise_mps2", self.accel_noise_mps2, 0.0, 100.0)?;
        check_range(
            "imu.orientation_noise_rad",
            self.orientation_noise_rad,
            0.0,
            1.0,
        )
    }
}

/// The trunk's motion at one instant, world frame.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TrunkMotion {
    pub(crate) world_from_body: UnitQuaternion<f64>,
    pub(crate) angular_velocity_in_world_radps: Vector3<f64>,
    /// Velocity of the body-frame origin (the IMU), m/s.
    pub(crate) origin_velocity_in_world_mps: Vector3<f64>,
}

/// The IMU reading of every tick, kept in a reused message.
#[derive(Clone, Debug)]
pub struct Imu {
    config: ImuConfig,
    gravity_in_world_mps2: Vector3<f64>,
    previous_velocity_mps: Option<Vector3<f64>>,
    sample: ImuSample,
}

impl Imu {
    pub(crate) fn new(config: ImuConfig, gravity_mps2: f64) -> Self {
        Imu {
            config,
            gravity_in_world_mps2: Vector3::new(0.0, 0.0, -gravity_mps2),
            previous_velocity_mps: None,
            sample: ImuSample {
                header: Header::new(Stamp::default(), frames::IMU, 0),
                ..ImuSample::default()
            },
        }
    }

    /// Samples the IMU; the acceleration is the change of the origin's velocity over the
    /// `dt_s` since the previous sample (zero on the first sample).
    pub(crate) fn sample(
        &mut self,
        stamp: Stamp,
        seq: u64,
        motion: &TrunkMotion,
        dt_s: f64,
        rng: &mut ChaCha8Rng,
    ) {
        let v = motion.origin_velocity_in_world_mps;
        let accel_in_world = match self.previous_velocity_mps {
            Some(prev) if dt_s > 0.0 => (v - prev) / dt_s,
            _ => Vector3::zeros(),
        };
        self.previous_velocity_mps = Some(v);
        let body_from_world = motion.world_from_body.inverse();
        let specific_force = body_from_world * (accel_in_world - self.gravity_in_world_mps2);
        let omega = body_from_world * motion.angular_velocity_in_world_radps;
        let c = &self.config;
        let tilt = Vector3::new(
            gaussian(rng, c.orientation_noise_rad),
            gaussian(rng, c.orientation_noise_rad),
            gaussian(rng, c.orientation_noise_rad),
        );
        let orientation = motion.world_from_body * UnitQuaternion::from_scaled_axis(tilt);
        let s = &mut self.sample;
        s.header.stamp = stamp;
        s.header.seq = seq;
        let q = orientation.quaternion();
        s.orientation_xyzw = [q.i, q.j, q.k, q.w];
        for k in 0..3 {
            s.angular_velocity_radps[k] = omega[k] + gaussian(rng, c.gyro_noise_radps);
            s.linear_acceleration_mps2[k] = specific_force[k] + gaussian(rng, c.accel_noise_mps2);
        }
    }

    /// The latest reading.
    pub fn sample_ref(&self) -> &ImuSample {
        &self.sample
    }
}
