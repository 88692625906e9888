//! The resolved mission: what the world runs and what each agent is handed. The `mission`
//! crate builds it from an INI file; `uavsim check` prints it as JSON.

use crate::airframe::Airframe;
use crate::coverage::Area;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// What the world hands the radio process on its standard input, as JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RadioLaunch {
    /// The run, which names its services.
    pub run_name: String,
    /// The iceoryx2 prefix of the run.
    pub ipc_prefix: String,
    /// The mission seed (the radio draws from its own stream of it).
    pub seed: u64,
    /// The channels.
    pub radio: RadioParams,
    /// Agent id of every UAV, by slot.
    pub uav_ids: Vec<u32>,
    /// The base station's id and position, when there is one (its slot is `uav_ids.len()`).
    pub base_station: Option<(u32, [f64; 3])>,
    /// Physics ticks between two barriers (`controlRate`): the radio hands out at each
    /// barrier the frames due up to the next.
    #[serde(default = "every_tick")]
    pub control_period_ticks: u32,
    /// The world's static geometry, for the line of sight: only under `logDistance` with
    /// `lineOfSight`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world: Option<WorldSpec>,
}

/// What the world hands the host gateway (`uavsim-host gateway`) on its standard input, as
/// JSON: the link to listen on and, for every host, the launch description of each agent
/// its relay starts there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GatewayLaunch {
    /// The run, which names its services.
    pub run_name: String,
    /// `[Global] agentMemoryLimit`, MB: what each agent process on a relay may allocate.
    #[serde(default = "default_agent_memory_limit_mb")]
    pub agent_memory_limit_mb: u64,
    /// The iceoryx2 prefix of the run on the world's host.
    pub ipc_prefix: String,
    /// The Zenoh endpoint relays connect to (`tcp/127.0.0.1:7447`).
    pub listen: String,
    /// A Zenoh configuration file (JSON5) to start from: TLS, access control.
    pub zenoh_config: Option<String>,
    /// The key a relay must present to join, when the run has one.
    pub key: Option<String>,
    /// The mission file, as given, and a digest of its bytes (FNV-1a, 64 bits, hex): a
    /// relay that names another mission is refused.
    pub mission_source: String,
    /// See `mission_source`.
    pub mission_digest: String,
    /// `[Global] watchdog`, s.
    pub watchdog_s: f64,
    /// `[Global] startupTimeout`, s.
    pub startup_timeout_s: f64,
    /// `[Global] python`, as written: a relay finds the interpreter on its host from it.
    pub python: Option<String>,
    /// Agents of the run (UAVs and the base station), to size the services on every host.
    pub agent_count: u32,
    /// Number of UAVs (entries of the world state).
    pub uav_count: u32,
    /// Every host but the world's, with its agents.
    pub hosts: Vec<HostPlan>,
}

/// One host of a run and the agents it flies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HostPlan {
    /// The host's name (`uavsim host --name`).
    pub name: String,
    /// The launch description of each agent, in slot order; its relay puts its own
    /// iceoryx2 prefix in.
    pub agents: Vec<AgentLaunch>,
}

/// FNV-1a, 64 bits, as 16 hex digits: a digest that tells two mission files apart (not a
/// defence against a forger: the key is).
pub fn digest_hex(bytes: &[u8]) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{hash:016x}")
}

/// `[Global] agentMemoryLimit` when a mission gives none, MB: a hundred times what the
/// largest example's agent allocates (a Python agent's `VmData` is 10.8 MB, a Rust agent's
/// 1.6 MB), so that a behaviour may load numpy and more, while one that runs away is stopped
/// long before it can take a machine of 24 GB with it.
pub const DEFAULT_AGENT_MEMORY_LIMIT_MB: u64 = 1024;

/// [`DEFAULT_AGENT_MEMORY_LIMIT_MB`], for serde defaults.
pub fn default_agent_memory_limit_mb() -> u64 {
    DEFAULT_AGENT_MEMORY_LIMIT_MB
}

fn is_default_agent_memory_limit(mb: &u64) -> bool {
    *mb == DEFAULT_AGENT_MEMORY_LIMIT_MB
}

/// A whole mission, every default filled in. Values are in the mission file's units
/// (headings in degrees clockwise from north).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mission {
    /// The mission file it came from, as given.
    pub source: String,
    /// `[Global] missionType`, as written.
    pub mission_type: String,
    /// `[Global] autoStart`: start stepping at once, or wait for a start request.
    pub auto_start: bool,
    /// Seed of every random stream of the run.
    pub seed: u64,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Wall-clock time an agent may take to answer one tick before it is killed as hung, s.
    pub watchdog_s: f64,
    /// Wall-clock time every agent process has to start and connect, s.
    pub startup_timeout_s: f64,
    /// Simulated interval between rows of the results time series, s.
    pub sample_interval_s: f64,
    /// What each agent process (a UAV's or the base station's) may allocate, MB: its private
    /// virtual memory (`VmData`, RLIMIT_DATA), not the shared memory it maps. Left out of
    /// `mission.json` at the default, [`DEFAULT_AGENT_MEMORY_LIMIT_MB`].
    #[serde(
        default = "default_agent_memory_limit_mb",
        skip_serializing_if = "is_default_agent_memory_limit"
    )]
    pub agent_memory_limit_mb: u64,
    /// Gravity, m/s² (down the world z axis).
    pub gravity_m_s2: f64,
    /// The radio channels.
    pub radio: RadioParams,
    /// Terrain, obstacles and what counts as a crash.
    pub world: WorldSpec,
    /// How injected faults act.
    pub faults: FaultParams,
    /// Every UAV's downward camera.
    pub camera: crate::coverage::CameraSpec,
    /// The UAVs, in file order (their slot is their index here).
    pub agents: Vec<AgentSpec>,
    /// `[BaseStation]`: a logical agent without a body; its slot follows the UAVs'.
    pub base_station: Option<BaseStationSpec>,
    /// `[AreasToExplore]`.
    pub areas: Vec<Area>,
    /// `[Global] python`: the interpreter of the mission's Python behaviours, as written
    /// (`None`: `UAVSIM_PYTHON`, else `python3` on `PATH`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub python: Option<String>,
    /// `[Global] controlRate` as physics ticks between two barriers: the world wakes the
    /// agents and takes their motor commands every this many ticks and holds the commands
    /// in between. Absent when every tick (400 Hz).
    #[serde(default = "every_tick", skip_serializing_if = "is_every_tick")]
    pub control_period_ticks: u32,
    /// `[Wind]`; `None` (calm air) when the file has no such section, and then left out
    /// of `mission.json`, whose bytes stay those of missions written before wind existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind: Option<crate::wind::WindSpec>,
    /// `[Global] swarmMetrics`: the swarm's order, safety, union and connectivity in
    /// `swarm.csv` at every sample; `None` (off) is left out of `mission.json`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swarm_metrics: Option<SwarmMetricsSpec>,
    /// `[Global] mcap`: the run is also logged as `run.mcap` (Foxglove's schemas); off
    /// (the default) is left out of `mission.json`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub mcap: bool,
    /// Where each UAV flies, by slot: `None` on the world's host, else the name of the host
    /// whose relay flies it (`[Global] hosts`, `N\host`). Placement changes no result, so
    /// `mission.json` leaves it out (and agents are never told).
    #[serde(skip)]
    pub placement: Vec<Option<String>>,
}

impl Mission {
    /// The hosts other than the world's that fly agents, each once, in slot order.
    pub fn hosts(&self) -> Vec<&str> {
        let mut hosts: Vec<&str> = Vec::new();
        for name in self.placement.iter().flatten() {
            if !hosts.contains(&name.as_str()) {
                hosts.push(name);
            }
        }
        hosts
    }
}

/// The swarm metrics' settings (`[Global] swarmMetrics=true`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SwarmMetricsSpec {
    /// `safetyDistance`: pairs of UAVs closer than this are counted, m.
    pub safety_distance_m: f64,
}

impl Default for SwarmMetricsSpec {
    /// A safety distance of 1 m (two quadrotors of 0.25 m arms a body length apart).
    fn default() -> Self {
        Self {
            safety_distance_m: 1.0,
        }
    }
}

/// The ticks between two steps of a behaviour stepped every tick (`behaviourRate` 400 Hz).
pub const EVERY_TICK: u32 = 1;

fn is_every_tick(period: &u32) -> bool {
    *period == EVERY_TICK
}

fn every_tick() -> u32 {
    EVERY_TICK
}

/// The radio: a short-range channel between UAVs and a long-range one to the base station.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RadioParams {
    /// False runs the mission without a radio process; every send is refused.
    pub enabled: bool,
    /// Range of the short-range channel, m (3D distance between the UAVs).
    pub short_range_m: f64,
    /// Latency of the short-range channel, s (rounded to whole ticks, at least one).
    pub short_latency_s: f64,
    /// Probability that a short-range delivery is lost, 0..1.
    pub short_loss: f64,
    /// Latency of the long-range channel, s (rounded to whole ticks, at least one).
    pub long_latency_s: f64,
    /// Probability that a long-range delivery is lost, 0..1.
    pub long_loss: f64,
    /// Largest encoded message, bytes.
    pub max_frame_bytes: u32,
    /// Most frames one agent may send in one tick.
    pub max_frames_per_tick: u32,
    /// How frames travel between a sender and a receiver. Left out of `mission.json` when it
    /// is the default, so that a mission that does not choose one writes the same bytes as
    /// before there was a choice.
    #[serde(default, skip_serializing_if = "PropagationModel::is_default")]
    pub propagation: PropagationModel,
}

/// The radio's propagation model: can a frame from here reach there, and with what chance is
/// it lost (the radio process's `propagation` module implements each).
// A few hundred bytes held once per process: boxing the large variant would cost
// `RadioParams` its `Copy` for nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum PropagationModel {
    /// A disk: on the short-range channel a frame reaches every receiver within
    /// `short_range_m` (3D distance), on the long-range channel every receiver at any
    /// distance; each delivery is lost with its channel's fixed loss chance.
    #[default]
    Disk,
    /// Log-distance path loss with log-normal shadowing, a sensitivity, an error curve, the
    /// line of sight and a channel with a capacity (see [`crate::phy`]); each channel's fixed
    /// loss chance still applies on top.
    LogDistance(crate::phy::LogDistanceParams),
}

impl PropagationModel {
    /// True for the default model (kept out of `mission.json`).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// The physical layer's settings, under `logDistance`.
    pub fn phy(&self) -> Option<&crate::phy::LogDistanceParams> {
        match self {
            Self::Disk => None,
            Self::LogDistance(params) => Some(params),
        }
    }
}

impl Default for RadioParams {
    /// A short-range link of 30 m with 10 ms latency, a long-range link with 50 ms, no loss,
    /// frames up to 256 bytes, 4 per agent and tick.
    fn default() -> Self {
        Self {
            enabled: true,
            short_range_m: 30.0,
            short_latency_s: 0.01,
            short_loss: 0.0,
            long_latency_s: 0.05,
            long_loss: 0.0,
            max_frame_bytes: 256,
            max_frames_per_tick: 4,
            propagation: PropagationModel::Disk,
        }
    }
}

impl RadioParams {
    /// Latency in whole ticks: rounded, at least one.
    pub fn latency_ticks(latency_s: f64) -> u64 {
        crate::ticks_in(latency_s).max(1)
    }

    /// Largest uplink payload one agent can send in one tick, bytes (`usize::MAX` when
    /// that does not fit: both limits at their largest, 4294967295, overflow it).
    pub fn max_uplink_bytes(&self) -> usize {
        (self.max_frames_per_tick as usize).saturating_mul(
            crate::radio::UPLINK_FRAME_HEAD.saturating_add(self.max_frame_bytes as usize),
        )
    }
}

/// The base station: a logical agent at a fixed position, without a body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BaseStationSpec {
    /// `agentId`: unique among the agents.
    pub id: u32,
    /// Position (x east, y north, z up), m.
    pub position_m: [f64; 3],
    /// Behaviour: a built-in name, or the path of an agent executable as written.
    pub behaviour: String,
    /// The agent executable, resolved, when `behaviour` is a path.
    pub executable: Option<String>,
    /// Behaviour parameters.
    pub params: BTreeMap<String, ParamValue>,
    /// Ticks between two steps of its behaviour (`behaviourRate`); absent when every tick.
    #[serde(default = "every_tick", skip_serializing_if = "is_every_tick")]
    pub behaviour_period_ticks: u32,
}

impl BaseStationSpec {
    /// The base station as an agent entry, the form the agent runtime hands behaviours: its
    /// model is `base-station` and its airframe is not used.
    pub fn as_agent(&self) -> AgentSpec {
        AgentSpec {
            id: self.id,
            initial_pos_m: self.position_m,
            initial_heading_deg: 0.0,
            behaviour: self.behaviour.clone(),
            executable: self.executable.clone(),
            model: BASE_STATION_MODEL.to_string(),
            airframe: Airframe::default(),
            params: self.params.clone(),
            fault_rates: FaultRates::default(),
            scheduled_faults: Vec::new(),
            behaviour_period_ticks: self.behaviour_period_ticks,
            sensors: None,
        }
    }
}

/// The `model` of the base station's agent entry.
pub const BASE_STATION_MODEL: &str = "base-station";

/// One UAV of the mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentSpec {
    /// `agentId`: unique in the mission.
    pub id: u32,
    /// Start position (x east, y north, z up), m; z is the height of the frame's bottom above
    /// the ground, 0 for a UAV standing on it.
    pub initial_pos_m: [f64; 3],
    /// Start heading, degrees clockwise from north.
    pub initial_heading_deg: f64,
    /// Behaviour: a built-in name, or the path of the user's agent executable as written.
    pub behaviour: String,
    /// The agent executable, resolved against the mission file's folder, when `behaviour`
    /// is a path; `None` for a built-in behaviour.
    pub executable: Option<String>,
    /// Airframe preset name.
    pub model: String,
    /// The airframe's parameters.
    pub airframe: Airframe,
    /// Behaviour parameters (`[Behaviour]` defaults overridden per agent).
    pub params: BTreeMap<String, ParamValue>,
    /// Random fault rates (per hour of flight), `[Global]` overridden per agent.
    pub fault_rates: FaultRates,
    /// Faults at fixed times.
    pub scheduled_faults: Vec<ScheduledFault>,
    /// Ticks between two steps of its behaviour (`behaviourRate`: 400 Hz divided by this);
    /// the flight controller runs every tick with the last setpoint. Absent when every tick.
    #[serde(default = "every_tick", skip_serializing_if = "is_every_tick")]
    pub behaviour_period_ticks: u32,
    /// Its sensors; `None` is `ideal` (the exact state), and is left out of `mission.json`,
    /// whose bytes stay those of missions written before sensors existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensors: Option<crate::sensors::SensorSpec>,
}

/// The world's static geometry and the crash rules.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorldSpec {
    /// Terrain OBJ (resolved path); `None` for a flat ground at z = 0.
    pub terrain: Option<String>,
    /// Static obstacles.
    pub obstacles: Vec<ObstacleSpec>,
    /// A UAV that touches terrain or an obstacle faster than this dies, m/s.
    pub crash_speed_m_s: f64,
    /// A UAV that touches terrain or an obstacle tilted beyond this dies, degrees.
    pub crash_tilt_deg: f64,
    /// The OBJ the viewer draws for every UAV (resolved path; body frame FLU, x forward);
    /// `None` for the shipped X quad. Physics does not use it.
    #[serde(default)]
    pub uav_model: Option<String>,
}

impl Default for WorldSpec {
    /// Flat ground, no obstacles, crashes above 2 m/s or 60°.
    fn default() -> Self {
        Self {
            terrain: None,
            obstacles: Vec::new(),
            crash_speed_m_s: 2.0,
            crash_tilt_deg: 60.0,
            uav_model: None,
        }
    }
}

/// A static obstacle from an OBJ model (coordinates in metres, z up).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObstacleSpec {
    /// `i\` index of `[Obstacles]`.
    pub id: u32,
    /// The OBJ file, resolved.
    pub model: String,
    /// Where the model's origin goes (x east, y north, z up), m.
    pub position_m: [f64; 3],
    /// Rotation about z, degrees clockwise from north (0 keeps the model as it is).
    pub heading_deg: f64,
    /// Uniform scale of the model.
    pub scale: f64,
}

/// Kinds of injected fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FaultKind {
    /// One motor gives no thrust from then on.
    Propeller,
    /// The battery drains `batteryDrainFactor` times faster from then on.
    Battery,
    /// The agent's process is killed (SIGKILL), as a bug would.
    Software,
}

impl FaultKind {
    /// Every kind, in the order the world draws them.
    pub const ALL: [FaultKind; 3] = [
        FaultKind::Propeller,
        FaultKind::Battery,
        FaultKind::Software,
    ];

    /// The name used in mission files and results.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Propeller => "propeller",
            Self::Battery => "battery",
            Self::Software => "software",
        }
    }
}

/// Random fault rates, events per hour of flight (time alive and off the ground).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FaultRates {
    /// Propeller failures per hour.
    pub propeller_per_h: f64,
    /// Battery drain faults per hour.
    pub battery_per_h: f64,
    /// Software crashes per hour.
    pub software_per_h: f64,
}

impl FaultRates {
    /// The rate of `kind`, per hour.
    pub fn of(&self, kind: FaultKind) -> f64 {
        match kind {
            FaultKind::Propeller => self.propeller_per_h,
            FaultKind::Battery => self.battery_per_h,
            FaultKind::Software => self.software_per_h,
        }
    }
}

/// A fault at a fixed simulated time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScheduledFault {
    /// What fails.
    pub kind: FaultKind,
    /// When, s.
    pub at_s: f64,
    /// For a propeller fault, which motor (0..3); `None` lets the world's stream choose.
    pub motor: Option<u8>,
}

/// How faults act, once injected.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FaultParams {
    /// How many times faster a battery with a drain fault empties.
    pub battery_drain_factor: f64,
    /// How long the motors of a UAV whose agent died (crashed, hung, killed, a software
    /// fault) keep its last command before they stop, s (whole ticks; default one tick).
    /// Left out of `mission.json` at its default, so that the results of missions written
    /// before it existed keep their bytes.
    #[serde(
        default = "default_failsafe_delay_s",
        skip_serializing_if = "is_default_failsafe_delay_s"
    )]
    pub failsafe_delay_s: f64,
}

/// [`FaultParams::failsafe_delay_s`]'s default: one tick.
pub const DEFAULT_FAILSAFE_DELAY_S: f64 = crate::TICK_S;

fn default_failsafe_delay_s() -> f64 {
    DEFAULT_FAILSAFE_DELAY_S
}

fn is_default_failsafe_delay_s(s: &f64) -> bool {
    *s == DEFAULT_FAILSAFE_DELAY_S
}

impl Default for FaultParams {
    fn default() -> Self {
        Self {
            battery_drain_factor: 10.0,
            failsafe_delay_s: DEFAULT_FAILSAFE_DELAY_S,
        }
    }
}

/// A behaviour parameter's value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ParamValue {
    /// `true` or `false`.
    Bool(bool),
    /// A number.
    Number(f64),
    /// A list of points `x y z, x y z, ...`, m.
    Points(Vec<[f64; 3]>),
    /// Anything else, as written (what a user's executable receives for keys it defines).
    Text(String),
}

/// The kind of value a parameter takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// `true`/`false`.
    Bool,
    /// A finite number.
    Number,
    /// A finite number greater than zero.
    PositiveNumber,
    /// One or more points `x y z`, separated by commas.
    Points,
}

/// A parameter a built-in behaviour accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParamSpec {
    /// Key, as written in the mission file.
    pub name: &'static str,
    /// What it takes.
    pub kind: ParamKind,
    /// Default, written as in a mission file; `None` when the key is required, `Some("")`
    /// when it is optional and has no default (the behaviour then sees no value).
    pub default: Option<&'static str>,
    /// One line for the documentation and error messages, with the unit.
    pub doc: &'static str,
}

/// Where a behaviour can run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunsOn {
    /// UAVs only.
    Uav,
    /// The base station only.
    BaseStation,
    /// Either.
    Both,
}

/// What the mission reader needs to know about behaviours.
pub trait BehaviourCatalog {
    /// The parameters of the built-in behaviour `name`; `None` when there is none.
    fn params_of(&self, name: &str) -> Option<&'static [ParamSpec]>;
    /// Every built-in behaviour's name.
    fn names(&self) -> Vec<&'static str>;
    /// Where the built-in behaviour `name` can run.
    fn runs_on(&self, _name: &str) -> RunsOn {
        RunsOn::Both
    }
    /// True when UAVs running the built-in behaviour `name` need a base station: a mission
    /// without `[BaseStation]` then gets one at the origin, running the same behaviour.
    fn needs_base_station(&self, _name: &str) -> bool {
        false
    }
}

impl AgentSpec {
    /// True when the agent's executable is a Python behaviour file (`.py`), which the
    /// mission's interpreter runs with the `uavsim` package.
    pub fn is_python(&self) -> bool {
        self.executable.as_deref().is_some_and(is_python_path)
    }

    /// A number parameter.
    pub fn number(&self, name: &str) -> Option<f64> {
        match self.params.get(name) {
            Some(ParamValue::Number(v)) => Some(*v),
            _ => None,
        }
    }

    /// A boolean parameter.
    pub fn flag(&self, name: &str) -> Option<bool> {
        match self.params.get(name) {
            Some(ParamValue::Bool(v)) => Some(*v),
            _ => None,
        }
    }

    /// A point-list parameter.
    pub fn points(&self, name: &str) -> Option<&[[f64; 3]]> {
        match self.params.get(name) {
            Some(ParamValue::Points(v)) => Some(v),
            _ => None,
        }
    }
}

/// True for the path of a Python behaviour file (it ends in `.py`).
pub fn is_python_path(path: &str) -> bool {
    path.ends_with(".py")
}

/// What an agent process is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AgentRole {
    /// A UAV with a body in the world state.
    Uav,
    /// The base station: no body, its slot follows the UAVs'.
    BaseStation,
}

/// What the world hands an agent process on its standard input, as JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentLaunch {
    /// UAV or base station.
    pub role: AgentRole,
    /// The radio's parameters (limits the agent enforces when it sends).
    pub radio: RadioParams,
    /// Agent id of the base station, when the mission has one.
    pub base_station_id: Option<u32>,
    /// The run, which names its services.
    pub run_name: String,
    /// The iceoryx2 prefix of the run.
    pub ipc_prefix: String,
    /// This agent's index in the state and its command's slot.
    pub slot: u32,
    /// Number of UAVs in the run (entries of the world state).
    pub uav_count: u32,
    /// The mission seed.
    pub seed: u64,
    /// Gravity, m/s².
    pub gravity_m_s2: f64,
    /// No physics and no control: answer each tick at once (the benchmark's floor).
    pub bare: bool,
    /// The areas to explore (mission parameters every behaviour may use).
    pub areas: Vec<Area>,
    /// The camera.
    pub camera: crate::coverage::CameraSpec,
    /// The agent itself.
    pub agent: AgentSpec,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn param_values_round_trip_through_json() {
        let mut params = BTreeMap::new();
        params.insert("a".to_string(), ParamValue::Number(2.5));
        params.insert("b".to_string(), ParamValue::Bool(true));
        params.insert("c".to_string(), ParamValue::Points(vec![[1.0, 2.0, 3.0]]));
        params.insert("d".to_string(), ParamValue::Text("x y".into()));
        let json = serde_json::to_string(&params).unwrap();
        assert_eq!(json, r#"{"a":2.5,"b":true,"c":[[1.0,2.0,3.0]],"d":"x y"}"#);
        let back: BTreeMap<String, ParamValue> = serde_json::from_str(&json).unwrap();
        assert_eq!(back, params);
    }
}

/// Why a child process could not read the launch description the world writes to its
/// standard input.
#[derive(Debug, thiserror::Error)]
#[error(
    "cannot read the launch description on standard input ({0}); agents and the radio are started by `uavsim run`"
)]
pub struct LaunchError(String);

/// Reads a launch description ([`AgentLaunch`], [`RadioLaunch`]) from standard input, as
/// the world writes it.
pub fn read_launch<T: serde::de::DeserializeOwned>() -> Result<T, LaunchError> {
    use std::io::Read as _;
    let mut text = String::new();
    std::io::stdin()
        .read_to_string(&mut text)
        .map_err(|e| LaunchError(e.to_string()))?;
    serde_json::from_str(&text).map_err(|e| LaunchError(e.to_string()))
}
