//! `[Global]`: the run's parameters, the camera, the fault parameters, and the defaults
//! every UAV falls back on (behaviour, model). Its radio keys are read in `radio`, its
//! fault rates in `faults`.

use super::context::{At, Ctx, ONE_TICK_OR_MORE};
use super::keys::Keys;
use crate::MissionError;
use crate::values;
use protocol::airframe::Airframe;
use protocol::coverage::CameraSpec;
use protocol::mission::{FaultParams, STANDARD_GRAVITY_M_S2};

/// Every key `[Global]` takes, in the order a refusal lists them.
pub const KEYS: [&str; 26] = [
    "cameraFov",
    "cellSize",
    "pictureInterval",
    "pictureMinAltitude",
    "faultPropeller",
    "faultBattery",
    "faultSoftware",
    "batteryDrainFactor",
    "missionType",
    "autoStart",
    "seed",
    "duration",
    "behaviour",
    "model",
    "watchdog",
    "startupTimeout",
    "sampleInterval",
    "gravity",
    "radio",
    "shortRange",
    "shortLatency",
    "shortLoss",
    "longLatency",
    "longLoss",
    "maxFrameSize",
    "maxFramesPerTick",
];

/// The run's own parameters, as [`protocol::mission::Mission`] holds them.
pub struct RunParams {
    /// `missionType` as written (empty when absent).
    pub mission_type: String,
    /// False: the run starts paused.
    pub auto_start: bool,
    /// Seed of every random stream.
    pub seed: u64,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Wall-clock time an agent may take to answer one tick, s.
    pub watchdog_s: f64,
    /// Wall-clock time every agent has to start and connect, s.
    pub startup_timeout_s: f64,
    /// Simulated time between trajectory rows, s (at least one tick).
    pub sample_interval_s: f64,
    /// m/s².
    pub gravity_m_s2: f64,
}

/// The run's parameters, with their defaults (docs/mission-files.md).
pub fn run_params(ctx: &Ctx, global: &Keys) -> Result<RunParams, MissionError> {
    let seconds = |at, v: &str| ctx.positive(at, v, "seconds");
    Ok(RunParams {
        mission_type: global.read("missionType", String::new(), |_, v| Ok(v.to_string()))?,
        auto_start: global.read("autoStart", true, |at, v| ctx.boolean(at, v))?,
        seed: global.read("seed", 1, |at, v| {
            values::unsigned(v)
                .ok_or_else(|| ctx.invalid(at, "a whole number from 0 to 18446744073709551615", v))
        })?,
        duration_s: global.read("duration", 60.0, seconds)?,
        watchdog_s: global.read("watchdog", 2.0, seconds)?,
        startup_timeout_s: global.read("startupTimeout", 30.0, seconds)?,
        sample_interval_s: global.read("sampleInterval", 0.1, |at, v| {
            ctx.at_least(at, v, protocol::TICK_S, ONE_TICK_OR_MORE)
        })?,
        gravity_m_s2: global.read("gravity", STANDARD_GRAVITY_M_S2, |at, v| {
            ctx.at_least(at, v, 0.0, "a non-negative acceleration in m/s²")
        })?,
    })
}

/// `[Global] model`, checked here so that a bad one is refused even when every UAV sets
/// its own: the preset's name and its airframe.
pub fn default_model(ctx: &Ctx, global: &Keys) -> Result<Option<(String, Airframe)>, MissionError> {
    global.read("model", None, |at, v| {
        Ok(Some((v.to_string(), ctx.model(at, v)?)))
    })
}

/// Where the UAVs' default behaviour is written: `[Global] behaviour`, else `missionType`.
#[derive(Clone, Copy)]
pub struct DefaultBehaviour<'a> {
    /// The key it is read from.
    pub at: At<'a>,
    /// The value as written.
    pub value: &'a str,
    /// True when it comes from `missionType` (`uav/<Behaviour>`, the paper's way).
    pub from_mission_type: bool,
}

impl DefaultBehaviour<'_> {
    /// The behaviour's name: `missionType` names it as its last `/` part.
    pub fn name(&self) -> &str {
        if self.from_mission_type {
            self.value.rsplit('/').next().unwrap_or(self.value)
        } else {
            self.value
        }
    }
}

/// The UAVs' default behaviour, if `[Global]` names one; it is resolved only when some UAV
/// needs it.
pub fn default_behaviour<'a>(global: &Keys<'a>) -> Option<DefaultBehaviour<'a>> {
    let (entry, from_mission_type) = match global.get("behaviour") {
        Some(e) => (e, false),
        None => (global.get("missionType")?, true),
    };
    Some(DefaultBehaviour {
        at: global.at(entry),
        value: &entry.value,
        from_mission_type,
    })
}

/// Every UAV's downward camera, over [`CameraSpec::default`].
pub fn camera(ctx: &Ctx, global: &Keys) -> Result<CameraSpec, MissionError> {
    let defaults = CameraSpec::default();
    Ok(CameraSpec {
        fov_deg: global.read("cameraFov", defaults.fov_deg, |at, v| {
            ctx.number_where(at, v, "a field of view in degrees between 0 and 180", |f| {
                f > 0.0 && f < 180.0
            })
        })?,
        cell_size_m: global.read("cellSize", defaults.cell_size_m, |at, v| {
            ctx.positive(at, v, "metres")
        })?,
        interval_s: global.read("pictureInterval", defaults.interval_s, |at, v| {
            ctx.at_least(at, v, protocol::TICK_S, ONE_TICK_OR_MORE)
        })?,
        min_altitude_m: global.read("pictureMinAltitude", defaults.min_altitude_m, |at, v| {
            ctx.at_least(at, v, 0.0, "an altitude of at least 0 m")
        })?,
    })
}

/// How faults play out, over [`FaultParams::default`].
pub fn fault_params(ctx: &Ctx, global: &Keys) -> Result<FaultParams, MissionError> {
    let defaults = FaultParams::default();
    Ok(FaultParams {
        battery_drain_factor: global.read(
            "batteryDrainFactor",
            defaults.battery_drain_factor,
            |at, v| ctx.at_least(at, v, 1.0, "a factor of at least 1"),
        )?,
    })
}
