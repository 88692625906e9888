//! The sensors of a UAV (`[Sensors]`, `i\sensors`): what the agent runtime simulates from the
//! true state and fuses into the estimate its flight controller and behaviour see. `ideal`
//! (no [`SensorSpec`] at all) hands them the exact state, as before sensors existed.
//!
//! Figures of the presets (`docs/design.md`, "Sensors", gives the sources): the IMU is a
//! Bosch BMI088 (the Crazyflie 2.1's), the barometer a Bosch BMP388, the GPS a u-blox M8
//! class receiver; `mocap` is a motion-capture lab (Vicon, OptiTrack) sending position and
//! yaw over the radio.

use serde::{Deserialize, Serialize};

/// The preset names, in the order a refusal lists them.
pub const PRESETS: [&str; 3] = ["ideal", "mocap", "gps"];

/// Every sensor of one UAV, SI units; body frame FLU, world ENU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorSpec {
    /// The preset the figures start from (`mocap`, `gps`).
    pub preset: String,
    /// Gyroscope and accelerometer, sampled every tick.
    pub imu: ImuSpec,
    /// Position (and velocity) fixes.
    pub position: PositionSpec,
    /// Barometric altitude.
    pub baro: BaroSpec,
    /// Heading (yaw).
    pub heading: HeadingSpec,
}

/// A MEMS IMU: white noise given as a noise density, a bias that starts at a random value
/// and walks, and saturation at the range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ImuSpec {
    /// Gyro white noise, rad/s/√Hz (σ of a sample is this times √(sample rate)).
    pub gyro_noise_density_rad_s_sqrt_hz: f64,
    /// Gyro bias random walk, rad/s/√s.
    pub gyro_bias_random_walk_rad_s_sqrt_s: f64,
    /// σ of each axis' gyro bias at power-on, rad/s.
    pub gyro_turn_on_bias_rad_s: f64,
    /// Gyro full scale, ± rad/s.
    pub gyro_range_rad_s: f64,
    /// Accelerometer white noise, m/s²/√Hz.
    pub accel_noise_density_m_s2_sqrt_hz: f64,
    /// Accelerometer bias random walk, m/s²/√s.
    pub accel_bias_random_walk_m_s2_sqrt_s: f64,
    /// σ of each axis' accelerometer bias at power-on, m/s².
    pub accel_turn_on_bias_m_s2: f64,
    /// Accelerometer full scale, ± m/s².
    pub accel_range_m_s2: f64,
}

impl ImuSpec {
    /// Bosch BMI088: gyro 0.014 °/s/√Hz, ±2000 °/s, zero-rate offset ±1 °/s; accelerometer
    /// 175 µg/√Hz, ±24 g, zero-g offset ±20 mg (datasheet BST-BMI088-DS001, typical
    /// values). The datasheet gives no bias random walk: those are the MEMS defaults of
    /// rotors_simulator / PX4 SITL (3.9e-5 rad/s/√s, 6e-3 m/s²/√s).
    pub fn bmi088() -> Self {
        const G: f64 = crate::STANDARD_GRAVITY_M_S2;
        Self {
            gyro_noise_density_rad_s_sqrt_hz: 0.014f64.to_radians(),
            gyro_bias_random_walk_rad_s_sqrt_s: 3.8785e-5,
            gyro_turn_on_bias_rad_s: 1f64.to_radians(),
            gyro_range_rad_s: 2000f64.to_radians(),
            accel_noise_density_m_s2_sqrt_hz: 175e-6 * G,
            accel_bias_random_walk_m_s2_sqrt_s: 6.0e-3,
            accel_turn_on_bias_m_s2: 0.020 * G,
            accel_range_m_s2: 24.0 * G,
        }
    }
}

/// Position fixes at their own rate, delivered after a latency, with an error that may be
/// correlated in time (a first-order Gauss-Markov process), and optionally velocity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PositionSpec {
    /// Fixes per second, Hz (whole ticks between fixes).
    pub rate_hz: f64,
    /// From the instant a fix describes to the tick the agent has it, s (whole ticks).
    pub latency_s: f64,
    /// σ of the horizontal error on each of x and y, m.
    pub noise_m: f64,
    /// σ of the vertical error, m.
    pub vertical_noise_m: f64,
    /// Correlation time of the error, s; 0 for white noise.
    pub correlation_time_s: f64,
    /// σ of each velocity component of a fix, m/s; 0: fixes carry no velocity.
    pub velocity_noise_m_s: f64,
}

/// A barometric altimeter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BaroSpec {
    /// Readings per second, Hz; 0: no barometer.
    pub rate_hz: f64,
    /// σ of a reading's white noise, m.
    pub noise_m: f64,
    /// Random walk of its offset, m/√s (weather, temperature).
    pub drift_m_sqrt_s: f64,
}

/// A heading sensor: a magnetometer's compass heading, or the yaw of a motion-capture pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeadingSpec {
    /// Readings per second, Hz; 0: none.
    pub rate_hz: f64,
    /// σ of a reading, rad.
    pub noise_rad: f64,
}

impl SensorSpec {
    /// The preset `name`; `None` for `ideal` (exact state, no sensors) and for an unknown
    /// name.
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "mocap" => Some(Self::mocap()),
            "gps" => Some(Self::gps()),
            _ => None,
        }
    }

    /// A motion-capture lab, the Crazyflie's: 100 Hz poses, 1 mm, 10 ms from camera to
    /// agent (Vicon and OptiTrack give sub-millimetre positions; the radio link adds
    /// milliseconds), yaw 0.2°; the BMI088; no barometer (indoors, next to the mocap's
    /// millimetres it adds nothing).
    pub fn mocap() -> Self {
        Self {
            preset: "mocap".to_string(),
            imu: ImuSpec::bmi088(),
            position: PositionSpec {
                rate_hz: 100.0,
                latency_s: 0.01,
                noise_m: 0.001,
                vertical_noise_m: 0.001,
                correlation_time_s: 0.0,
                velocity_noise_m_s: 0.0,
            },
            baro: BaroSpec {
                rate_hz: 0.0,
                noise_m: 0.0,
                drift_m_sqrt_s: 0.0,
            },
            heading: HeadingSpec {
                rate_hz: 100.0,
                noise_rad: 0.2f64.to_radians(),
            },
        }
    }

    /// Outdoors: a u-blox M8 class GNSS receiver at 5 Hz (it offers up to 10 Hz) with
    /// 2.5 m CEP horizontal accuracy (σ = CEP / 1.1774 = 2.1 m an axis), vertical 1.5 times
    /// that, the error correlated over 60 s, 0.05 m/s velocity accuracy, 0.1 s latency; a
    /// BMP388 barometer at 50 Hz (its ±0.08 hPa relative accuracy is ±0.66 m over its
    /// whole range; its noise resolves about 10 cm) drifting 1 cm/√s; a compass heading
    /// of 2°; the BMI088.
    pub fn gps() -> Self {
        let sigma_m = 2.5 / 1.1774;
        Self {
            preset: "gps".to_string(),
            imu: ImuSpec::bmi088(),
            position: PositionSpec {
                rate_hz: 5.0,
                latency_s: 0.1,
                noise_m: sigma_m,
                vertical_noise_m: 1.5 * sigma_m,
                correlation_time_s: 60.0,
                velocity_noise_m_s: 0.05,
            },
            baro: BaroSpec {
                rate_hz: 50.0,
                noise_m: 0.1,
                drift_m_sqrt_s: 0.01,
            },
            heading: HeadingSpec {
                rate_hz: 10.0,
                noise_rad: 2f64.to_radians(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_by_name_and_ideal_is_none() {
        assert_eq!(SensorSpec::preset("mocap"), Some(SensorSpec::mocap()));
        assert_eq!(SensorSpec::preset("gps").unwrap().preset, "gps");
        assert_eq!(SensorSpec::preset("ideal"), None);
        assert_eq!(SensorSpec::preset("lidar"), None);
        let imu = ImuSpec::bmi088();
        assert!((imu.gyro_noise_density_rad_s_sqrt_hz - 2.443e-4).abs() < 1e-7);
        assert!((imu.accel_noise_density_m_s2_sqrt_hz - 1.716e-3).abs() < 1e-6);
    }
}
