//! `[Sensors]`: the preset every UAV's sensors start from and the figures that replace the
//! preset's; `i\sensors` names another preset for one UAV.

use super::bounds::{self, Range};
use super::context::{At, Ctx};
use super::keys::Keys;
use crate::MissionError;
use crate::document::Section;
use model::sensors::{PRESETS, SensorSpec};

/// `[Sensors]`'s figures: key, the range, what it is, and the field it sets.
type Figure = (
    &'static str,
    Range,
    &'static str,
    fn(&mut SensorSpec) -> &mut f64,
);

/// Every figure key but `headingNoise` (degrees in the file, radians in the spec), in the
/// order of docs/mission-files.md.
const FIGURES: [Figure; 18] = [
    (
        "gyroNoiseDensity",
        bounds::NOISE_DENSITY,
        "a noise density in rad/s/√Hz",
        |s| &mut s.imu.gyro_noise_density_rad_s_sqrt_hz,
    ),
    (
        "gyroBiasRandomWalk",
        bounds::NOISE_DENSITY,
        "a random walk in rad/s/√s",
        |s| &mut s.imu.gyro_bias_random_walk_rad_s_sqrt_s,
    ),
    ("gyroBias", bounds::GYRO_RAD_S, "a bias in rad/s", |s| {
        &mut s.imu.gyro_turn_on_bias_rad_s
    }),
    (
        "gyroRange",
        bounds::GYRO_RANGE_RAD_S,
        "a full scale in rad/s",
        |s| &mut s.imu.gyro_range_rad_s,
    ),
    (
        "accelNoiseDensity",
        bounds::NOISE_DENSITY,
        "a noise density in m/s²/√Hz",
        |s| &mut s.imu.accel_noise_density_m_s2_sqrt_hz,
    ),
    (
        "accelBiasRandomWalk",
        bounds::NOISE_DENSITY,
        "a random walk in m/s²/√s",
        |s| &mut s.imu.accel_bias_random_walk_m_s2_sqrt_s,
    ),
    ("accelBias", bounds::ACCEL_M_S2, "a bias in m/s²", |s| {
        &mut s.imu.accel_turn_on_bias_m_s2
    }),
    (
        "accelRange",
        bounds::ACCEL_RANGE_M_S2,
        "a full scale in m/s²",
        |s| &mut s.imu.accel_range_m_s2,
    ),
    (
        "positionRate",
        bounds::SENSOR_RATE_HZ,
        "a rate in Hz",
        |s| &mut s.position.rate_hz,
    ),
    (
        "positionLatency",
        bounds::SENSOR_LATENCY_S,
        "a latency in seconds",
        |s| &mut s.position.latency_s,
    ),
    (
        "positionNoise",
        bounds::SENSOR_NOISE_M,
        "a standard deviation in metres",
        |s| &mut s.position.noise_m,
    ),
    (
        "positionVerticalNoise",
        bounds::SENSOR_NOISE_M,
        "a standard deviation in metres",
        |s| &mut s.position.vertical_noise_m,
    ),
    (
        "positionCorrelationTime",
        bounds::CORRELATION_TIME_S,
        "a time in seconds",
        |s| &mut s.position.correlation_time_s,
    ),
    (
        "velocityNoise",
        bounds::SENSOR_NOISE_M,
        "a standard deviation in m/s",
        |s| &mut s.position.velocity_noise_m_s,
    ),
    (
        "baroRate",
        bounds::SENSOR_RATE_OR_OFF_HZ,
        "a rate in Hz",
        |s| &mut s.baro.rate_hz,
    ),
    (
        "baroNoise",
        bounds::SENSOR_NOISE_M,
        "a standard deviation in metres",
        |s| &mut s.baro.noise_m,
    ),
    (
        "baroDrift",
        bounds::NOISE_DENSITY,
        "a random walk in m/√s",
        |s| &mut s.baro.drift_m_sqrt_s,
    ),
    (
        "headingRate",
        bounds::SENSOR_RATE_OR_OFF_HZ,
        "a rate in Hz",
        |s| &mut s.heading.rate_hz,
    ),
];

/// The sensors every UAV gets unless it names its own preset: `None` (`ideal`) without the
/// section or with `preset=ideal` and no figure.
pub fn sensors(ctx: &Ctx, section: Option<&Section>) -> Result<Option<SensorSpec>, MissionError> {
    let Some(section) = section else {
        return Ok(None);
    };
    let keys = Keys::whole(section);
    let mut known = vec!["preset"];
    known.extend(FIGURES.iter().map(|f| f.0));
    known.push("headingNoise");
    keys.refuse_unknown(ctx, &known)?;
    let preset = keys.read("preset", None, |at, v| preset(ctx, at, v).map(Some))?;
    let figures = keys
        .fields
        .iter()
        .filter(|(k, _)| !k.eq_ignore_ascii_case("preset"));
    let mut spec = match preset.flatten() {
        Some(spec) => spec,
        None => {
            if let Some((_, e)) = figures.clone().next() {
                return Err(ctx.invalid(
                    keys.at(e),
                    "a [Sensors] preset other than ideal (mocap or gps) for its figures to replace",
                    &e.value,
                ));
            }
            return Ok(None);
        }
    };
    for (key, range, what, field) in FIGURES {
        *field(&mut spec) = keys.read(key, *field(&mut spec), |at, v| {
            ctx.in_range(at, v, range, what)
        })?;
    }
    spec.heading.noise_rad = keys.read("headingNoise", spec.heading.noise_rad, |at, v| {
        ctx.in_range(
            at,
            v,
            bounds::HEADING_NOISE_DEG,
            "a standard deviation in degrees",
        )
        .map(f64::to_radians)
    })?;
    Ok(Some(spec))
}

/// A preset's name: its figures, `None` for `ideal`.
pub fn preset(ctx: &Ctx, at: At, value: &str) -> Result<Option<SensorSpec>, MissionError> {
    let name = value.trim();
    if name == "ideal" {
        return Ok(None);
    }
    SensorSpec::preset(name).map(Some).ok_or_else(|| {
        ctx.invalid(
            at,
            &format!("a sensor preset: one of {}", PRESETS.join(", ")),
            value,
        )
    })
}
