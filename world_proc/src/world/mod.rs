//! The world's main loop, in the step order of `docs/protocol.md`:
//!
//! 1. publish `state(n)` (every body, status, tick, time);
//! 2. wait until the radio has delivered every frame due at tick n into the inboxes;
//! 3. wake the agents and wait until every live agent's command for tick n has arrived, or
//!    the watchdog;
//! 4. hand `state(n)` to the radio, which routes the frames sent at n with it and fills the
//!    inboxes of n + 1 while the world applies the motor commands, steps physics by 2.5 ms,
//!    and judges the contacts: tick n + 1.
//!
//! Between ticks the world answers the control channel, injects faults that are due, and
//! keeps the pace. An agent whose process exits is marked `crashed`, one that misses the
//! watchdog is killed and marked `hung`; either leaves the barrier and its body leaves the
//! world. The radio has no stand-in: if it dies or hangs, the run stops with results up to
//! that tick.

mod control;
mod deaths;
mod report;

use crate::coverage::Coverage;
use crate::physics::{Geometry, Physics, PhysicsParams, PlacedMesh, UavState};
use crate::progress::{Progress, ProgressMode};
use crate::results::{
    DeathCause, FaultRecord, Recorder, ResultsError, RunEnd, Summary, TickCost, Timing,
    TrafficRecorder,
};
use crate::supervisor::{SpawnError, Supervisor, agent_command, describe_exit};
use core::time::Duration;
use protocol::control::ControlServer;
use protocol::frames::yaw_from_heading_deg;
use protocol::ipc::{self, CleanupReport};
use protocol::lockstep::WorldLink;
use protocol::mission::{AgentLaunch, AgentRole, Mission, RadioLaunch, ScheduledFault};
use protocol::radio::{RadioCounters, put_uplink};
use protocol::radio_link::{InboxReader, WorldRadioLink};
use protocol::rng::Rng;
use protocol::services::{RunNamespace, ServiceSizes};
use protocol::wire::{
    AgentCommand, AgentStatus, BodyState, CommandKind, NO_BASE_STATION, RunPhase, StateHeader,
    state_flags,
};
use protocol::{signals, sim_time_s, ticks_in};
use std::path::PathBuf;
use std::process::ExitStatus;
use std::time::Instant;

/// How long the world waits on agents before it looks for exited processes.
const REAP_SLICE: Duration = Duration::from_millis(10);
/// How long a paused world waits for a request before it looks at its children.
const PAUSE_SLICE: Duration = Duration::from_millis(100);
/// How long agents have to exit on their own once the run is over.
const EXIT_GRACE: Duration = Duration::from_secs(2);
/// The tick of the radio's stats sample that says it is connected.
const RADIO_READY_TICK: u64 = u64::MAX;

/// How to run a mission.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldOptions {
    /// Names the run's services; unique among running simulations.
    pub run_name: String,
    /// iceoryx2 prefix shared with the agents.
    pub ipc_prefix: String,
    /// The `uavsim` executable, started as `uavsim agent` for built-in behaviours and as
    /// `uavsim radio`.
    pub uavsim_exe: PathBuf,
    /// Where results go; `None` writes nothing.
    pub out_dir: Option<PathBuf>,
    /// The benchmark's floor: no physics, no control, agents answer at once.
    pub bare: bool,
    /// Progress on stderr.
    pub progress: ProgressMode,
    /// Simulated seconds per wall second; 0 runs as fast as possible.
    pub pace: f64,
}

/// What a finished run reports.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// `summary.json`.
    pub summary: Summary,
    /// `timing.json`.
    pub timing: Timing,
}

/// Why the world could not run the mission.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// Signal handlers could not be installed.
    #[error("cannot set up signal handling: {0}")]
    Signals(std::io::Error),
    /// The iceoryx2 configuration was refused.
    #[error(transparent)]
    Config(#[from] ipc::ConfigError),
    /// The world's iceoryx2 node could not be created.
    #[error(transparent)]
    Node(#[from] ipc::NodeError),
    /// The run name was refused.
    #[error(transparent)]
    Namespace(#[from] protocol::services::NamespaceError),
    /// The run's services could not be created (for instance, the name is taken).
    #[error(transparent)]
    Link(#[from] protocol::lockstep::CreateError),
    /// Publishing or collecting failed.
    #[error(transparent)]
    Transfer(#[from] protocol::lockstep::TransferError),
    /// A terrain or obstacle model could not be loaded.
    #[error("cannot load {path}: {source}")]
    Model {
        /// The OBJ file.
        path: String,
        /// Why.
        source: mission::obj::ObjError,
    },
    /// A process could not be started; nothing was run.
    #[error(transparent)]
    Spawn(#[from] SpawnError),
    /// Results could not be written.
    #[error(transparent)]
    Results(#[from] ResultsError),
    /// The world could not watch the base station's inbox to score coverage.
    #[error("cannot watch the base station's inbox: {0}")]
    Observer(protocol::lockstep::OpenError),
}

/// How and when an agent left the run.
#[derive(Debug, Clone, PartialEq)]
struct Death {
    cause: DeathCause,
    detail: String,
    tick: u64,
    position_m: [f64; 3],
    other: Option<u32>,
}

/// The world's view of one agent process.
struct Slot {
    id: u32,
    role: AgentRole,
    status: AgentStatus,
    death: Option<Death>,
    answered: bool,
    faults: Vec<FaultRecord>,
    /// Time alive and off the ground, s.
    flight_s: f64,
    /// Flight time at which each random fault kind strikes (infinite for a zero rate), s.
    random_at_s: [f64; 3],
    scheduled: Vec<ScheduledFault>,
    /// Mode and setpoint of its last command, for the control channel's status.
    last_command: Option<(u32, [f32; 4])>,
    /// Flown by hand: mode, axes and when the input last came (it lapses after a second).
    manual: Option<(protocol::control::ManualMode, [f32; 4], Instant)>,
}

/// The radio process and the world's end of its services.
struct RadioProc {
    link: WorldRadioLink,
    /// Its index in the supervisor.
    proc: usize,
    /// True when some agent sent an uplink this tick: the radio has frames to route.
    uplink_pending: bool,
    /// The uplinks of this tick, for the radio ([`protocol::radio::put_uplink`]), and how many.
    batch: Vec<u8>,
    batch_count: u32,
    /// The tick whose inboxes the radio is filling, when it was handed a state.
    routing_for: Option<u64>,
    /// The next tick with frames due, as the radio last said.
    next_due_tick: u64,
    /// Ticks the radio was woken for, and ticks it was left asleep.
    steps: (u64, u64),
    counters: Vec<RadioCounters>,
    traffic: TrafficRecorder,
}

/// How a wait of the world ended.
enum Step {
    Complete,
    Interrupted,
    /// The radio failed: why.
    Failed(String),
}

impl Step {
    /// True when the run must stop; then notes how.
    fn stops(self, interrupted: &mut bool, failure: &mut Option<String>) -> bool {
        match self {
            Step::Complete => false,
            Step::Interrupted => {
                *interrupted = true;
                true
            }
            Step::Failed(why) => {
                *failure = Some(why);
                true
            }
        }
    }
}

/// Pause, step budget and pacing, all set through the control channel.
struct Clock {
    paused: bool,
    /// Ticks left before pausing again, after a `step` request.
    step_budget: Option<u64>,
    pace: f64,
    /// Wall time and tick the pace counts from (reset on every change).
    anchor: Option<(Instant, u64)>,
}

struct World<'a> {
    mission: &'a Mission,
    opts: &'a WorldOptions,
    config: iceoryx2::config::Config,
    link: WorldLink,
    radio: Option<RadioProc>,
    control: Option<ControlServer>,
    clock: Clock,
    physics: Physics,
    supervisor: Supervisor,
    rng: Rng,
    /// UAVs by slot, then the base station.
    slots: Vec<Slot>,
    uav_count: usize,
    bodies: Vec<BodyState>,
    /// The commands of one drain, with where the frames each carries sit in `inbox_bytes`.
    inbox: Vec<(AgentCommand, core::ops::Range<usize>)>,
    inbox_bytes: Vec<u8>,
    recorder: Recorder,
    last_recorded: Option<u64>,
    /// The last tick [`World::observe`] took in.
    observed: Option<u64>,
    cost: TickCost,
    /// Coverage scored from the base station's inbox, for missions with areas and a base.
    scoring: Option<(Coverage, InboxReader)>,
    /// The closest two live UAVs came: distance between centres, m, tick, and their ids.
    closest: Option<(f64, u64, [u32; 2])>,
    /// Positions and ids of the UAVs in the air this tick (kept to reuse its allocation).
    flying: Vec<(glam::DVec3, u32)>,
}

/// What `fly` returns: how the run ended, why it failed, ticks, start-up and loop wall time.
type Flight = (RunEnd, Option<String>, u64, f64, f64);

/// Loads the terrain and obstacles of the mission.
fn geometry(mission: &Mission) -> Result<Geometry, WorldError> {
    let load = |path: &str| {
        mission::obj::load(std::path::Path::new(path)).map_err(|source| WorldError::Model {
            path: path.to_string(),
            source,
        })
    };
    let terrain = match &mission.world.terrain {
        Some(path) => Some(load(path)?),
        None => None,
    };
    let mut obstacles = Vec::new();
    for o in &mission.world.obstacles {
        obstacles.push(PlacedMesh {
            mesh: load(&o.model)?,
            position_m: o.position_m,
            // A heading turns the model clockwise seen from above.
            yaw_rad: -o.heading_deg.to_radians(),
            scale: o.scale,
        });
    }
    Ok(Geometry { terrain, obstacles })
}

/// Runs `mission` to its end (or to an interruption or failure) and writes the results.
pub fn run(mission: &Mission, opts: &WorldOptions) -> Result<RunReport, WorldError> {
    let started = Instant::now();
    signals::install_termination_handlers().map_err(WorldError::Signals)?;
    let geometry = geometry(mission)?;
    let config = ipc::config(&opts.ipc_prefix)?;
    let stale = ipc::cleanup_dead_nodes(&config, ipc::NODE_NAME_PREFIX);
    report_stale(&stale);
    let node = ipc::create_node(&config, &ipc::world_node_name(&opts.run_name))?;
    let ns = RunNamespace::new(&opts.run_name)?;
    let uav_count = mission.agents.len();
    let sizes = ServiceSizes {
        agents: uav_count + usize::from(mission.base_station.is_some()),
        bodies: uav_count,
    };
    let link = WorldLink::create(&node, &ns, sizes)?;
    let control = ControlServer::create(&node, &ns)?;
    let radio_link = if mission.radio.enabled {
        Some(WorldRadioLink::create(&node, &ns, sizes)?)
    } else {
        None
    };
    let scoring = match Coverage::new(mission) {
        Some(coverage) => Some((
            coverage,
            InboxReader::open(&node, &ns).map_err(WorldError::Observer)?,
        )),
        None => None,
    };

    let mut physics = Physics::new(
        PhysicsParams {
            gravity_m_s2: mission.gravity_m_s2,
            ..Default::default()
        },
        &geometry,
    );
    for agent in &mission.agents {
        physics.add_uav(
            agent.airframe,
            agent.initial_pos_m,
            yaw_from_heading_deg(agent.initial_heading_deg),
        );
    }
    // Random faults: three draws per UAV, in slot order, whatever the rates, so that one
    // agent's rates never shift another's draws.
    let mut rng = Rng::for_stream(mission.seed, protocol::rng::stream::WORLD);
    let mut slots: Vec<Slot> = Vec::with_capacity(sizes.agents);
    for agent in &mission.agents {
        let mut random_at_s = [f64::INFINITY; 3];
        for (k, kind) in protocol::mission::FaultKind::ALL.iter().enumerate() {
            let u = rng.uniform();
            let per_s = agent.fault_rates.of(*kind) / 3600.0;
            if per_s > 0.0 {
                random_at_s[k] = -(1.0 - u).ln() / per_s;
            }
        }
        slots.push(Slot {
            random_at_s,
            scheduled: agent.scheduled_faults.clone(),
            ..Slot::new(agent.id, AgentRole::Uav)
        });
    }
    if let Some(base) = &mission.base_station {
        slots.push(Slot::new(base.id, AgentRole::BaseStation));
    }
    let interval_ticks = ticks_in(mission.sample_interval_s).max(1);
    let mut world = World {
        mission,
        opts,
        config,
        link,
        radio: None,
        control: Some(control),
        clock: Clock {
            paused: !mission.auto_start,
            step_budget: None,
            pace: opts.pace,
            anchor: None,
        },
        physics,
        supervisor: Supervisor::new(),
        rng,
        slots,
        uav_count,
        bodies: vec![BodyState::default(); uav_count],
        inbox: Vec::with_capacity(sizes.agents * 2),
        inbox_bytes: Vec::new(),
        recorder: Recorder::new(uav_count, interval_ticks),
        last_recorded: None,
        observed: None,
        cost: TickCost::default(),
        scoring,
        closest: None,
        flying: Vec::with_capacity(uav_count),
    };
    world.refresh_bodies();
    world.spawn(radio_link)?;
    let outcome = world.fly(started);
    // Whatever happened, every process goes and what they left is cleaned.
    world.supervisor.stop_all(EXIT_GRACE);
    ipc::cleanup_dead_nodes(&world.config, ipc::NODE_NAME_PREFIX);
    let flight = outcome?;
    let report = world.report(flight);
    drop(world);
    drop(node);
    if let Some(dir) = &opts.out_dir {
        let (summary, timing, records) = &report;
        crate::results::write_all(dir, mission, summary, records, timing)?;
    }
    let (summary, timing, _) = report;
    Ok(RunReport { summary, timing })
}

fn report_stale(stale: &CleanupReport) {
    if !stale.removed.is_empty() {
        eprintln!(
            "uavsim: removed what {} dead process(es) of earlier runs left in shared memory: {}",
            stale.removed.len(),
            stale.removed.join(", ")
        );
    }
    if !stale.failed.is_empty() {
        eprintln!(
            "uavsim: could not clean up after dead process(es): {}",
            stale.failed.join(", ")
        );
    }
}

impl Slot {
    fn new(id: u32, role: AgentRole) -> Self {
        Self {
            id,
            role,
            status: AgentStatus::Alive,
            death: None,
            answered: false,
            faults: Vec::new(),
            flight_s: 0.0,
            random_at_s: [f64::INFINITY; 3],
            scheduled: Vec::new(),
            last_command: None,
            manual: None,
        }
    }
}

impl World<'_> {
    /// Starts every agent, then the radio (when the mission has one). Agents get the indices
    /// 0..N of the supervisor in mission order, the base station N, the radio last.
    fn spawn(&mut self, radio_link: Option<WorldRadioLink>) -> Result<(), WorldError> {
        let mission = self.mission;
        let base_station_id = mission.base_station.as_ref().map(|b| b.id);
        let mut entries: Vec<(AgentRole, protocol::mission::AgentSpec)> = mission
            .agents
            .iter()
            .map(|a| (AgentRole::Uav, a.clone()))
            .collect();
        if let Some(base) = &mission.base_station {
            entries.push((AgentRole::BaseStation, base.as_agent()));
        }
        for (slot, (role, agent)) in entries.into_iter().enumerate() {
            let (exe, args) = agent_command(
                &self.opts.uavsim_exe,
                agent.executable.as_deref(),
                &self.opts.run_name,
                agent.id,
            );
            let launch = AgentLaunch {
                role,
                radio: mission.radio,
                base_station_id,
                run_name: self.opts.run_name.clone(),
                ipc_prefix: self.opts.ipc_prefix.clone(),
                slot: slot as u32,
                uav_count: self.uav_count as u32,
                seed: mission.seed,
                gravity_m_s2: mission.gravity_m_s2,
                bare: self.opts.bare,
                areas: mission.areas.clone(),
                camera: mission.camera,
                agent,
            };
            let who = match role {
                AgentRole::Uav => format!("agent {}", launch.agent.id),
                AgentRole::BaseStation => format!("base station {}", launch.agent.id),
            };
            self.supervisor.spawn(&who, &exe, &args, &launch)?;
        }
        if let Some(link) = radio_link {
            let launch = RadioLaunch {
                run_name: self.opts.run_name.clone(),
                ipc_prefix: self.opts.ipc_prefix.clone(),
                seed: mission.seed,
                radio: mission.radio,
                uav_ids: mission.agents.iter().map(|a| a.id).collect(),
                base_station: mission.base_station.as_ref().map(|b| (b.id, b.position_m)),
            };
            let args = vec![
                "radio".to_string(),
                "--run".to_string(),
                self.opts.run_name.clone(),
            ];
            let proc = self
                .supervisor
                .spawn("the radio", &self.opts.uavsim_exe, &args, &launch)?;
            self.radio = Some(RadioProc {
                link,
                proc,
                uplink_pending: false,
                batch: Vec::new(),
                batch_count: 0,
                routing_for: None,
                next_due_tick: u64::MAX,
                steps: (0, 0),
                counters: vec![RadioCounters::default(); self.slots.len()],
                traffic: TrafficRecorder::default(),
            });
        }
        Ok(())
    }

    /// Startup, then the tick loop.
    fn fly(&mut self, started: Instant) -> Result<Flight, WorldError> {
        let total_ticks = ticks_in(self.mission.duration_s);
        let mut progress = Progress::new(self.opts.progress, total_ticks);
        let mut failure = None;
        let mut interrupted = false;
        self.wait_until_ready()?
            .stops(&mut interrupted, &mut failure);
        if self.clock.paused && !interrupted && failure.is_none() {
            eprintln!(
                "uavsim: run {} starts paused (autoStart=false): `uavsim ctl {} resume` starts it",
                self.opts.run_name, self.opts.run_name
            );
        }
        let loop_started = Instant::now();
        let startup_s = (loop_started - started).as_secs_f64();
        let mut tick = 0u64;
        let mut paused_at: Option<u64> = None;
        let end = loop {
            let stopping = interrupted || failure.is_some();
            if !stopping {
                self.serve_control(tick)?;
                if self.clock.paused && tick < total_ticks {
                    // Resumed, stepped or stopped: the loop looks again either way.
                    self.pause(tick, &mut paused_at)?
                        .stops(&mut interrupted, &mut failure);
                    continue;
                }
                paused_at = None;
                self.inject_faults(tick);
            }
            self.refresh_bodies();
            let stopping = interrupted || failure.is_some();
            let phase = if stopping {
                RunPhase::Aborted
            } else if tick >= total_ticks {
                RunPhase::Finished
            } else {
                RunPhase::Running
            };
            if phase != RunPhase::Running {
                // Before the children learn that the run is over and go.
                self.supervisor.sample_peak_rss();
            }
            let t_publish = Instant::now();
            self.publish(tick, phase)?;
            let t_radio = Instant::now();
            self.cost.state_us += (t_radio - t_publish).as_secs_f64() * 1e6;
            if phase != RunPhase::Running {
                self.observe(tick);
                self.record(tick);
                if let Some(radio) = self.radio.as_mut() {
                    radio.traffic.row_once(tick, &radio.counters);
                }
                // Agents and radio learn that the run is over.
                self.link.wake_agents()?;
                if let Some(radio) = &self.radio {
                    radio.link.wake_radio()?;
                }
                break match (phase, &failure) {
                    (RunPhase::Finished, _) => RunEnd::Completed,
                    (_, Some(_)) => RunEnd::Failed,
                    _ => RunEnd::Interrupted,
                };
            }
            // What the world keeps of state(n) it works out while it would wait: for the radio
            // when the radio is still filling the inboxes of n, else for the agents.
            if self
                .radio
                .as_ref()
                .is_some_and(|r| r.routing_for == Some(tick))
            {
                self.take_in(tick);
            }
            let radio = self.radio_step(tick)?;
            if radio.stops(&mut interrupted, &mut failure) {
                continue;
            }
            let t_barrier = Instant::now();
            self.cost.radio_us += (t_barrier - t_radio).as_secs_f64() * 1e6;
            self.link.wake_agents()?;
            self.take_in(tick);
            self.score_base_inbox(tick)?;
            let barrier = self.barrier(tick)?;
            self.cost.barrier_us += t_barrier.elapsed().as_secs_f64() * 1e6;
            if barrier.stops(&mut interrupted, &mut failure) {
                continue;
            }
            let t_route = Instant::now();
            self.hand_to_radio(tick, total_ticks)?;
            let t_physics = Instant::now();
            self.cost.radio_us += (t_physics - t_route).as_secs_f64() * 1e6;
            if !self.opts.bare {
                self.physics.step();
                self.judge_contacts(tick + 1);
            }
            self.cost.physics_us += t_physics.elapsed().as_secs_f64() * 1e6;
            tick += 1;
            self.after_tick(tick);
            progress.update(tick, self.alive_uavs(), self.uav_count);
            if let Step::Failed(why) = self.keep_pace(tick)? {
                failure = Some(why);
            }
        };
        progress.finish();
        if let Some(why) = &failure {
            eprintln!("uavsim: error: {why}; the run stops at tick {tick}");
        }
        Ok((
            end,
            failure,
            tick,
            startup_s,
            loop_started.elapsed().as_secs_f64(),
        ))
    }

    fn alive_uavs(&self) -> usize {
        self.slots
            .iter()
            .filter(|s| s.role == AgentRole::Uav && s.status == AgentStatus::Alive)
            .count()
    }

    fn base_station_status(&self) -> u32 {
        self.slots
            .iter()
            .find(|s| s.role == AgentRole::BaseStation)
            .map_or(NO_BASE_STATION, |s| s.status as u32)
    }

    fn publish(&self, tick: u64, phase: RunPhase) -> Result<(), WorldError> {
        let header = StateHeader {
            tick,
            sim_time_s: sim_time_s(tick),
            phase: phase as u32,
            body_count: self.bodies.len() as u32,
            base_station: self.base_station_status(),
            flags: if self
                .radio
                .as_ref()
                .is_some_and(|r| r.routing_for == Some(tick))
            {
                state_flags::INBOX
            } else {
                0
            },
        };
        self.link.publish(header, &self.bodies)?;
        Ok(())
    }

    /// Copies the physical state of every live UAV into the published bodies, with the
    /// manual input of those flown by hand.
    fn refresh_bodies(&mut self) {
        let now = Instant::now();
        for (slot, body) in self.bodies.iter_mut().enumerate() {
            let s = &mut self.slots[slot];
            // A client that stopped sending (closed, killed) hands the UAV back.
            if s.manual
                .is_some_and(|(_, _, at)| now - at > control::MANUAL_HOLD)
            {
                s.manual = None;
            }
            let (mode, axes) = s.manual.map_or((0, [0.0; 4]), |(m, a, _)| (m as u8, a));
            body.manual_mode = mode;
            body.manual_axes = axes;
            let status = s.status;
            body.agent_id = s.id;
            body.status = status as u8;
            if status != AgentStatus::Alive {
                continue;
            }
            if let Some(s) = self.physics.uav_state(slot) {
                write_body(body, &s);
                self.recorder.track(slot, s.position_m);
            }
        }
    }

    /// What the world keeps of `state(tick)`, once, in the order it always had: the state,
    /// then the sample; the pictures received at `tick` come after
    /// ([`World::score_base_inbox`]).
    fn take_in(&mut self, tick: u64) {
        self.observe(tick);
        if self.recorder.due(tick) {
            self.record(tick);
        }
    }

    /// What the world takes from `state(tick)` once: the closest approach and the pictures
    /// the camera footprints allow (an interrupted tick comes round again).
    fn observe(&mut self, tick: u64) {
        if self.observed == Some(tick) {
            return;
        }
        self.observed = Some(tick);
        self.note_closest_approach(tick);
        if let Some((coverage, _)) = &mut self.scoring {
            coverage.observe_state(tick, &self.bodies);
        }
    }

    /// Keeps the smallest distance between two live UAVs in the air (the first tick it
    /// happened); UAVs parked side by side on the ground do not count.
    fn note_closest_approach(&mut self, tick: u64) {
        // Squared distances over the UAVs in the air, gathered once: N² compares, N lookups.
        let mut flying = std::mem::take(&mut self.flying);
        flying.clear();
        flying.extend(
            self.bodies
                .iter()
                .enumerate()
                .filter(|(slot, b)| {
                    b.status() == AgentStatus::Alive && !self.physics.touching_static(*slot)
                })
                .map(|(_, b)| (glam::DVec3::from_array(b.position_m), b.agent_id)),
        );
        let mut best = self.closest.map_or(f64::INFINITY, |(d, _, _)| d * d);
        for (i, (a, id_a)) in flying.iter().enumerate() {
            for (b, id_b) in &flying[i + 1..] {
                let d2 = a.distance_squared(*b);
                if d2 < best {
                    best = d2;
                    self.closest = Some((d2.sqrt(), tick, [*id_a, *id_b]));
                }
            }
        }
        self.flying = flying;
    }

    fn record(&mut self, tick: u64) {
        if self.last_recorded == Some(tick) {
            return;
        }
        self.last_recorded = Some(tick);
        for slot in 0..self.uav_count {
            let s = &self.slots[slot];
            if s.status != AgentStatus::Alive {
                continue;
            }
            if let Some(state) = self.physics.uav_state(slot) {
                self.recorder.row(tick, slot, s.id, s.status, &state);
            }
        }
        if let Some((coverage, _)) = &mut self.scoring {
            coverage.sample(tick);
        }
    }

    /// Scores the pictures the base station received at `tick`.
    fn score_base_inbox(&mut self, tick: u64) -> Result<(), WorldError> {
        let Some((coverage, observer)) = &mut self.scoring else {
            return Ok(());
        };
        let base_slot = coverage.base_slot();
        // A malformed inbox is the radio's fault and is counted by the base station itself;
        // the world scores the frames it could read.
        let _ = observer.take(tick, base_slot, coverage.frames_buffer())?;
        // The radio filled this inbox a tick ago: a base station that died since never
        // read it.
        if self.slots.get(base_slot as usize).map(|s| s.status) != Some(AgentStatus::Alive) {
            coverage.frames_buffer().clear();
        }
        coverage.observe_base_frames(tick);
        Ok(())
    }

    /// Waits for the radio and every agent to connect; agents that die or time out are
    /// marked, a radio that does neither fails the run.
    fn wait_until_ready(&mut self) -> Result<Step, WorldError> {
        let deadline = Instant::now() + Duration::from_secs_f64(self.mission.startup_timeout_s);
        let mut ready = vec![false; self.slots.len()];
        let mut radio_ready = self.radio.is_none();
        loop {
            self.inbox.clear();
            let inbox = &mut self.inbox;
            self.link.drain(|c, _| inbox.push((*c, 0..0)))?;
            for (c, _) in &self.inbox {
                if c.kind == CommandKind::Ready as u32
                    && let Some(r) = ready.get_mut(c.slot as usize)
                {
                    *r = true;
                }
            }
            if let Some(radio) = &self.radio
                && let Some(stats) = radio.link.latest_stats()?
            {
                radio_ready |= stats.user_header().tick == RADIO_READY_TICK;
            }
            let waiting: Vec<usize> = (0..self.slots.len())
                .filter(|&s| self.slots[s].status == AgentStatus::Alive && !ready[s])
                .collect();
            if waiting.is_empty() && radio_ready {
                return Ok(Step::Complete);
            }
            if signals::termination_signal().is_some() {
                return Ok(Step::Interrupted);
            }
            let now = Instant::now();
            if now >= deadline {
                let timeout = self.mission.startup_timeout_s;
                if !radio_ready {
                    return Ok(Step::Failed(format!(
                        "the radio did not connect within the start-up timeout of {timeout} s"
                    )));
                }
                let cause = format!("did not connect within the start-up timeout of {timeout} s");
                for slot in waiting {
                    self.supervisor.kill(slot);
                    self.mark_dead(
                        slot,
                        AgentStatus::Hung,
                        DeathCause::Hung,
                        cause.clone(),
                        0,
                        None,
                    );
                }
                return Ok(Step::Complete);
            }
            let slice = REAP_SLICE.min(deadline - now);
            let woken = match &self.radio {
                Some(radio) if !radio_ready => radio.link.wait(slice)?,
                _ => self.link.wait(slice)?,
            };
            if !woken && let Some(why) = self.reap(0, "during start-up: ") {
                return Ok(Step::Failed(why));
            }
        }
    }

    /// Once every agent answered `tick`: hands `state(tick)` to the radio, which routes the
    /// frames sent at `tick` with it and fills the inboxes of `tick + 1` while physics steps.
    /// With nothing sent and nothing due at `tick + 1` the radio would only repeat its
    /// counters, so it is left asleep: the result is the same, and a mission that does not use
    /// the radio does not pay for it. Nobody reads the inboxes of the last tick (the run ends
    /// there), so they are never filled.
    fn hand_to_radio(&mut self, tick: u64, total_ticks: u64) -> Result<(), WorldError> {
        let base_station = self.base_station_status();
        let Some(radio) = &mut self.radio else {
            return Ok(());
        };
        let next = tick + 1;
        let wake = next < total_ticks && (radio.uplink_pending || radio.next_due_tick <= next);
        if wake {
            radio.routing_for = Some(next);
            let header = StateHeader {
                tick,
                sim_time_s: sim_time_s(tick),
                phase: RunPhase::Running as u32,
                body_count: self.bodies.len() as u32,
                base_station,
                flags: 0,
            };
            radio
                .link
                .route(header, &self.bodies, &radio.batch, radio.batch_count)?;
        }
        radio.uplink_pending = false;
        radio.batch.clear();
        radio.batch_count = 0;
        Ok(())
    }

    /// Step 2: waits until the radio has filled the inboxes of `tick`, when it was handed
    /// the state of the tick before (see [`World::hand_to_radio`]).
    fn radio_step(&mut self, tick: u64) -> Result<Step, WorldError> {
        let Some(radio) = &mut self.radio else {
            return Ok(Step::Complete);
        };
        if radio.routing_for != Some(tick) {
            radio.steps.1 += 1;
            if self.recorder.due(tick) {
                radio.traffic.row_once(tick, &radio.counters);
            }
            return Ok(Step::Complete);
        }
        radio.steps.0 += 1;
        let watchdog = self.mission.watchdog_s;
        let deadline = Instant::now() + Duration::from_secs_f64(watchdog);
        loop {
            // Borrowed anew each round: `reap` below needs the whole world.
            let Some(radio) = self.radio.as_mut() else {
                return Ok(Step::Complete);
            };
            if let Some(stats) = radio.link.latest_stats()? {
                let header = *stats.user_header();
                if header.tick == tick {
                    radio.next_due_tick = header.next_due_tick;
                    radio.counters.clear();
                    radio.counters.extend_from_slice(stats.payload());
                    drop(stats);
                    if self.recorder.due(tick) {
                        radio.traffic.row_once(tick, &radio.counters);
                    }
                    return Ok(Step::Complete);
                }
            }
            if signals::termination_signal().is_some() {
                return Ok(Step::Interrupted);
            }
            let now = Instant::now();
            if now >= deadline {
                let proc = radio.proc;
                self.supervisor.kill(proc);
                return Ok(Step::Failed(format!(
                    "the radio did not answer tick {tick} within the watchdog of {watchdog} s; killed"
                )));
            }
            if !radio.link.wait(REAP_SLICE.min(deadline - now))?
                && let Some(why) = self.reap(tick, "")
            {
                return Ok(Step::Failed(why));
            }
        }
    }

    /// Step 3: collects the command of every live agent for `tick`.
    fn barrier(&mut self, tick: u64) -> Result<Step, WorldError> {
        for s in &mut self.slots {
            s.answered = s.status != AgentStatus::Alive;
        }
        let watchdog = Duration::from_secs_f64(self.mission.watchdog_s);
        let deadline = Instant::now() + watchdog;
        loop {
            self.inbox.clear();
            self.inbox_bytes.clear();
            let (inbox, bytes) = (&mut self.inbox, &mut self.inbox_bytes);
            self.link.drain(|c, frames| {
                let at = bytes.len();
                bytes.extend_from_slice(frames);
                inbox.push((*c, at..bytes.len()));
            })?;
            for (c, frames) in &self.inbox {
                let slot = c.slot as usize;
                let Some(s) = self.slots.get_mut(slot) else {
                    continue;
                };
                if c.tick != tick || s.answered {
                    continue;
                }
                if let Some(uplink) = c.uplink_header()
                    && let Some(radio) = self.radio.as_mut()
                {
                    radio.uplink_pending = true;
                    put_uplink(&mut radio.batch, &uplink, &self.inbox_bytes[frames.clone()]);
                    radio.batch_count += 1;
                }
                match (s.role, c.kind) {
                    (AgentRole::Uav, k) if k == CommandKind::Motors as u32 => {
                        s.answered = true;
                        s.last_command = Some((c.mode, c.setpoint));
                        self.physics.set_command(slot, c.motors);
                    }
                    (AgentRole::BaseStation, k) if k == CommandKind::Done as u32 => {
                        s.answered = true
                    }
                    _ => {}
                }
            }
            if self.slots.iter().all(|s| s.answered) {
                return Ok(Step::Complete);
            }
            if signals::termination_signal().is_some() {
                return Ok(Step::Interrupted);
            }
            let now = Instant::now();
            if now >= deadline {
                let cause = format!(
                    "no answer to tick {tick} within the watchdog of {} s; killed",
                    self.mission.watchdog_s
                );
                for slot in 0..self.slots.len() {
                    if !self.slots[slot].answered {
                        self.supervisor.kill(slot);
                        self.mark_dead(
                            slot,
                            AgentStatus::Hung,
                            DeathCause::Hung,
                            cause.clone(),
                            tick,
                            None,
                        );
                    }
                }
                return Ok(Step::Complete);
            }
            if !self.link.wait(REAP_SLICE.min(deadline - now))?
                && let Some(why) = self.reap(tick, "")
            {
                return Ok(Step::Failed(why));
            }
        }
    }

    /// Marks agents whose process exited as crashed (they leave the barrier); returns why
    /// the run must stop when the radio exited.
    fn reap(&mut self, tick: u64, context: &str) -> Option<String> {
        let mut failure = None;
        for (proc, status) in self.supervisor.reap() {
            if self.radio.as_ref().is_some_and(|r| r.proc == proc) {
                failure = Some(radio_died(tick, status));
                continue;
            }
            if self.slots[proc].status != AgentStatus::Alive {
                continue;
            }
            self.slots[proc].answered = true;
            let detail = format!("{context}{}", describe_exit(status));
            self.mark_dead(
                proc,
                AgentStatus::Crashed,
                DeathCause::Crashed,
                detail,
                tick,
                None,
            );
        }
        failure
    }
}

fn radio_died(tick: u64, status: ExitStatus) -> String {
    format!(
        "the radio process stopped at tick {tick} ({})",
        describe_exit(status)
    )
}

fn write_body(body: &mut BodyState, s: &UavState) {
    body.position_m = s.position_m.to_array();
    let q = s.world_from_body;
    body.world_from_body_xyzw = [q.x, q.y, q.z, q.w];
    body.vel_in_world_m_s = s.vel_in_world_m_s.to_array();
    body.rate_in_body_rad_s = s.rate_in_body_rad_s.to_array();
    body.motor_thrust_n = s.thrust_n.map(|t| t as f32);
    body.battery_fraction = s.battery_fraction as f32;
    body.faults = s.faults;
}
