//! `[Global]`: the run's parameters, the camera, the fault parameters, and the defaults
//! every UAV falls back on (behaviour, model). Its radio keys are read in `radio`, its
//! fault rates in `faults`.

use super::bounds;
use super::context::{At, Ctx};
use super::keys::Keys;
use crate::MissionError;
use model::STANDARD_GRAVITY_M_S2;
use model::airframe::Airframe;
use model::coverage::CameraSpec;
use model::mission::{EVERY_TICK, FaultParams, SwarmMetricsSpec};

/// Every key `[Global]` takes, in the order a refusal lists them.
pub const KEYS: [&str; 35] = [
    "cameraFov",
    "cellSize",
    "pictureInterval",
    "pictureMinAltitude",
    "faultPropeller",
    "faultBattery",
    "faultSoftware",
    "batteryDrainFactor",
    "failsafeDelay",
    "missionType",
    "behaviourRate",
    "controlRate",
    "python",
    "hosts",
    "autoStart",
    "seed",
    "duration",
    "behaviour",
    "model",
    "watchdog",
    "startupTimeout",
    "agentMemoryLimit",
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
    "swarmMetrics",
    "safetyDistance",
    "mcap",
];

/// The run's own parameters, as [`model::mission::Mission`] holds them.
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
    /// What each agent process may allocate, MB.
    pub agent_memory_limit_mb: u64,
    /// m/s².
    pub gravity_m_s2: f64,
    /// `behaviourRate` as ticks between steps: what agents that set none get (by default
    /// the control period: a behaviour steps at every barrier).
    pub behaviour_period_ticks: u32,
    /// `controlRate` as ticks between barriers.
    pub control_period_ticks: u32,
    /// `python`: the interpreter of the Python behaviours, as written.
    pub python: Option<String>,
}

/// The run's parameters, with their defaults (docs/mission-files.md).
pub fn run_params(ctx: &Ctx, global: &Keys) -> Result<RunParams, MissionError> {
    let control_period_ticks =
        global.read("controlRate", EVERY_TICK, |at, v| ctx.control_period(at, v))?;
    let wall_clock =
        |at, v: &str| ctx.in_range(at, v, bounds::WALL_CLOCK_S, "a positive number of seconds");
    Ok(RunParams {
        mission_type: global.read("missionType", String::new(), |_, v| Ok(v.to_string()))?,
        auto_start: global.read("autoStart", true, |at, v| ctx.boolean(at, v))?,
        seed: global.read("seed", 1, |at, v| {
            ctx.whole_in(at, v, 0..=u64::MAX, "a whole number")
        })?,
        duration_s: global.read("duration", 60.0, |at, v| {
            ctx.in_range(at, v, bounds::DURATION_S, "a positive number of seconds")
        })?,
        watchdog_s: global.read("watchdog", 2.0, wall_clock)?,
        startup_timeout_s: global.read("startupTimeout", 30.0, wall_clock)?,
        sample_interval_s: global.read("sampleInterval", 0.1, |at, v| interval(ctx, at, v))?,
        agent_memory_limit_mb: global.read(
            "agentMemoryLimit",
            model::mission::DEFAULT_AGENT_MEMORY_LIMIT_MB,
            |at, v| ctx.whole_in(at, v, bounds::AGENT_MEMORY_MB, "a whole number of MB"),
        )?,
        gravity_m_s2: global.read("gravity", STANDARD_GRAVITY_M_S2, |at, v| {
            ctx.in_range(at, v, bounds::GRAVITY_M_S2, "an acceleration in m/s²")
        })?,
        behaviour_period_ticks: global.read("behaviourRate", control_period_ticks, |at, v| {
            let period = ctx.behaviour_period(at, v)?;
            ctx.behaviour_within_control(at, v, period, control_period_ticks)
        })?,
        control_period_ticks,
        python: global.read("python", None, |_, v| Ok(Some(v.to_string())))?,
    })
}

/// A simulated interval of whole ticks (`sampleInterval`, `pictureInterval`), s.
fn interval(ctx: &Ctx, at: At, value: &str) -> Result<f64, MissionError> {
    ctx.in_range(
        at,
        value,
        bounds::INTERVAL_S,
        "a number of seconds (whole 2.5 ms ticks)",
    )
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
            ctx.in_range(at, v, bounds::FOV_DEG, "a field of view in degrees")
        })?,
        cell_size_m: global.read("cellSize", defaults.cell_size_m, |at, v| {
            ctx.in_range(at, v, bounds::CELL_SIZE_M, "a length in metres")
        })?,
        interval_s: global.read("pictureInterval", defaults.interval_s, |at, v| {
            interval(ctx, at, v)
        })?,
        min_altitude_m: global.read("pictureMinAltitude", defaults.min_altitude_m, |at, v| {
            ctx.height(at, v)
        })?,
    })
}

/// `swarmMetrics` and its `safetyDistance`; `None` when off (the default), and then a
/// `safetyDistance` is refused: it would change nothing.
pub fn swarm_metrics(ctx: &Ctx, global: &Keys) -> Result<Option<SwarmMetricsSpec>, MissionError> {
    let on = global.read("swarmMetrics", false, |at, v| ctx.boolean(at, v))?;
    let defaults = SwarmMetricsSpec::default();
    if !on {
        if let Some(e) = global.get("safetyDistance") {
            return Err(ctx.invalid(
                global.at(e),
                "no safetyDistance unless swarmMetrics=true",
                &e.value,
            ));
        }
        return Ok(None);
    }
    Ok(Some(SwarmMetricsSpec {
        safety_distance_m: global.read("safetyDistance", defaults.safety_distance_m, |at, v| {
            ctx.in_range(at, v, bounds::LENGTH_M, "a distance in metres")
        })?,
    }))
}

/// `mcap`: whether the run is also logged as `run.mcap`; off by default.
pub fn mcap(ctx: &Ctx, global: &Keys) -> Result<bool, MissionError> {
    global.read("mcap", false, |at, v| ctx.boolean(at, v))
}

/// How faults play out, over [`FaultParams::default`].
pub fn fault_params(ctx: &Ctx, global: &Keys) -> Result<FaultParams, MissionError> {
    let defaults = FaultParams::default();
    Ok(FaultParams {
        battery_drain_factor: global.read(
            "batteryDrainFactor",
            defaults.battery_drain_factor,
            |at, v| ctx.in_range(at, v, bounds::DRAIN_FACTOR, "a factor"),
        )?,
        failsafe_delay_s: global.read("failsafeDelay", defaults.failsafe_delay_s, |at, v| {
            ctx.in_range(
                at,
                v,
                bounds::FAILSAFE_DELAY_S,
                "a number of seconds (whole 2.5 ms ticks)",
            )
        })?,
    })
}
