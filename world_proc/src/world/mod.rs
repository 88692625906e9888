//! The world's main loop: it steps the tick order written down once, in section 4 of
//! `docs/protocol.md` ([`World::fly`] calls one function per step: publish the state, wait
//! for the radio's inboxes, collect every live agent's command, hand the state to the radio,
//! step physics and judge the contacts).
//!
//! Between ticks the world answers the control channel, injects faults that are due, and
//! keeps the pace. An agent whose process exits is marked `crashed`, one that misses the
//! watchdog is killed and marked `hung`; either leaves the barrier and its body leaves the
//! world. The radio has no stand-in: if it dies or hangs, the run stops with results up to
//! that tick.

mod clock;
mod control;
mod deaths;
mod faults;
mod hosts;
mod inbox;
mod links;
mod radio;
mod recording;
mod report;
mod scoring;
mod swarm;

use crate::physics::{Geometry, Physics, PhysicsParams, UavState};
use crate::progress::{Progress, ProgressMode};
use crate::results::{ResultsError, RunEnd, Summary, TickCost, Timing};
use clock::Clock;
use core::time::Duration;
use faults::Faults;
use inbox::{Binding, Inbox, SlotView, Verdict};
use model::frames::yaw_from_heading_deg;
use model::mission::{AgentLaunch, AgentRole, AgentSpec, Mission, RadioLaunch};
use model::outcome::{DeathCause, cause_name};
use model::wire::{
    AgentStatus, BodyState, CommandKind, NO_BASE_STATION, RunPhase, StateHeader, state_flags,
};
use model::{sim_time_s, ticks_in};
use protocol::control::{ControlServer, ManualMode};
use protocol::ipc::{self, CleanupReport};
use protocol::lockstep::WorldLink;
use protocol::radio_link::WorldRadioLink;
use protocol::services::ServiceSizes;
use protocol::signals;
use radio::RadioProc;
use recording::Recording;
use scoring::Scoring;
use std::panic::AssertUnwindSafe;
use std::path::PathBuf;
use std::time::Instant;
use supervisor::{AgentBounds, SpawnError, Supervisor, agent_command, out_of_memory};
pub use swarm::{SwarmRecorder, SwarmSummary};

/// How long the world waits on agents before it looks for exited processes.
const REAP_SLICE: Duration = Duration::from_millis(10);
/// How long a paused world waits for a request before it looks at its children.
const PAUSE_SLICE: Duration = Duration::from_millis(100);
/// How long the world pauses after a wake that brought no new answer (see [`World::barrier`]).
const STALLED_WAKE_PAUSE: Duration = Duration::from_micros(500);
/// How long agents have to exit on their own once the run is over.
const EXIT_GRACE: Duration = Duration::from_secs(2);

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
    /// How agents on other hosts join (`uavsim run --listen`); `None` flies every agent
    /// here.
    pub hosts: Option<HostsOptions>,
}

/// How a run whose mission places agents on other hosts links them: a gateway process
/// beside the world listens for their relays (docs/hosts.md).
#[derive(Debug, Clone, PartialEq)]
pub struct HostsOptions {
    /// The Zenoh endpoint relays connect to (`tcp/127.0.0.1:7447`).
    pub listen: String,
    /// The gateway's executable, `uavsim-host`.
    pub exe: PathBuf,
    /// A Zenoh configuration file (JSON5) to start from: TLS, access control.
    pub zenoh_config: Option<PathBuf>,
    /// The key every relay must present to join.
    pub key: Option<String>,
    /// The bytes of the mission file, whose digest a relay may check.
    pub mission_digest: String,
}

/// What a finished run reports.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// `summary.json`.
    pub summary: Summary,
    /// `timing.json`.
    pub timing: Timing,
    /// False when a second termination signal stopped the world before it wrote its
    /// results: what is in the results folder is incomplete.
    pub results_complete: bool,
}

/// Why the world could not run the mission.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// Signal handling, the world's iceoryx2 node or the run name failed.
    #[error(transparent)]
    Join(#[from] ipc::JoinError),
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
    /// A write of the results failed while the run flew (a full disk): the run stopped at
    /// once, every file ends at its last complete row, and no summary was written.
    #[error(
        "{error}; the run stopped at tick {tick}, its files end at their last complete row, and it wrote no summary"
    )]
    WriteFailed {
        /// The tick the run stopped at.
        tick: u64,
        /// The write that failed.
        error: ResultsError,
    },
    /// The mission places agents on other hosts (named here), and the run was not given a
    /// link for their relays.
    #[error(
        "the mission places agents on other hosts ({0}) ([Global] hosts or N\\host): start it with --listen ENDPOINT (for instance --listen tcp/0.0.0.0:7447) and a relay on each host"
    )]
    NoListen(String),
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

/// The mode and setpoint of an agent's last command, for the control channel's status.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LastCommand {
    mode: u32,
    setpoint: [f32; 4],
}

/// The input of a UAV flown by hand, and when it came: it lapses after
/// [`control::MANUAL_HOLD`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct ManualInput {
    mode: ManualMode,
    axes: [f32; 4],
    received_at: Instant,
}

/// The world's view of one agent process.
struct Slot {
    id: u32,
    role: AgentRole,
    status: AgentStatus,
    death: Option<Death>,
    answered: bool,
    last_command: Option<LastCommand>,
    /// Set while it is flown by hand.
    manual: Option<ManualInput>,
    /// Ticks its fallen body has lain still on the ground (a dead UAV's, until it leaves).
    rest_ticks: u32,
    /// Its process's index in the supervisor; `None` for an agent on another host.
    proc: Option<usize>,
    /// The host it flies on, as an index into the gateway's hosts; `None` here.
    host: Option<usize>,
}

/// What a child process of the world is, by its index in the supervisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Child {
    /// The agent of a slot.
    Agent(usize),
    /// The radio.
    Radio,
    /// The gateway of the agents on other hosts.
    Gateway,
}

/// What the run does after a step or a wait.
#[derive(Debug, Clone, PartialEq)]
enum Next {
    /// The run goes on.
    GoOn,
    /// The run stops: the world publishes the state once more, as aborted, and ends.
    Stop(StopReason),
}

/// Why a run stops before its end.
#[derive(Debug, Clone, PartialEq)]
enum StopReason {
    /// A termination signal came.
    Interrupted,
    /// The radio failed: why.
    Failed(String),
    /// Writing the results failed (the error is in [`Flight::write_error`]).
    WriteFailed,
}

/// The world process while it runs a mission.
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
    /// Every child the supervisor started, by its index there.
    children: Vec<Child>,
    /// With agents on other hosts: their gateway.
    gateway: Option<hosts::Gateway>,
    /// True until the first tick: a gateway that exits then fails the run.
    starting: bool,
    /// What faults strike the UAVs, and when ([`faults`]).
    faults: Faults,
    /// UAVs by slot, then the base station.
    slots: Vec<Slot>,
    uav_count: usize,
    bodies: Vec<BodyState>,
    /// The commands of the latest look, which of them are heard, and the frames of the tick's
    /// admitted ones ([`inbox`]).
    inbox: Inbox,
    /// What the results keep of each tick ([`recording`]).
    recording: Recording,
    cost: TickCost,
    /// Ticks completed so far (what the results cover if the loop panics).
    ticks_flown: u64,
    scoring: Option<Scoring>,
    /// With a radio: the pairs delivered between, for the Foxglove stream's lines.
    links: Option<links::RadioLinks>,
    /// With `swarmMetrics=true`: the swarm's metrics at every sample ([`swarm`]).
    swarm: Option<SwarmRecorder>,
}

/// How the tick loop ended, for the results.
struct Flight {
    end: RunEnd,
    /// Why the run failed, when it did.
    failure: Option<String>,
    /// The write that failed and stopped the run, when one did: the run writes nothing more.
    write_error: Option<ResultsError>,
    /// Ticks stepped.
    ticks: u64,
    /// Wall time from the start of [`run`] to the first tick, s.
    startup_s: f64,
    /// Wall time of the tick loop, s.
    wall_s: f64,
    /// CPU time of the world and of the children still running at its end, over the tick
    /// loop, s.
    cpu_s: f64,
}

/// Splits the wall time of a tick into the parts of [`TickCost`]: each charge is the time
/// since the one before (or the start).
struct TickTimer {
    since: Instant,
}

impl TickTimer {
    /// A timer whose first charge counts from now.
    fn start() -> Self {
        Self {
            since: Instant::now(),
        }
    }

    /// Adds the wall time since the last charge to `part_us`, µs.
    fn charge(&mut self, part_us: &mut f64) {
        let now = Instant::now();
        *part_us += (now - self.since).as_secs_f64() * 1e6;
        self.since = now;
    }
}

/// Loads the terrain and obstacles of the mission.
fn geometry(mission: &Mission) -> Result<Geometry, WorldError> {
    Geometry::load(&mission.world).map_err(|e| WorldError::Model {
        path: e.path,
        source: e.source,
    })
}

/// Runs `mission` to its end (or to an interruption or failure) and writes the results.
pub fn run(mission: &Mission, opts: &WorldOptions) -> Result<RunReport, WorldError> {
    let started = Instant::now();
    // A large swarm needs more descriptors than the usual soft limit; without the raise the
    // run still goes as far as the limit allows, and says why it stops.
    if let Err(e) = supervisor::raise_open_file_limit() {
        log::warn!("cannot raise the open file limit: {e}");
    }
    let geometry = geometry(mission)?;
    let ipc::Joined { config, node, ns } = ipc::join_run(
        &opts.ipc_prefix,
        &ipc::world_node_name(&opts.run_name),
        &opts.run_name,
    )?;
    // Before the run's services are created: a dead run of the same name left its own.
    let mut stale = ipc::cleanup_dead_nodes(&config, ipc::NODE_NAME_PREFIX);
    let (barriers, failed) = protocol::ipc::remove_stale_barriers(&config, &opts.ipc_prefix);
    stale.removed.extend(
        barriers
            .iter()
            .map(|run| format!("the tick barrier of {run}")),
    );
    stale.failed.extend(failed);
    report_stale(&stale);
    let uav_count = mission.agents.len();
    let sizes = ServiceSizes {
        agents: uav_count + usize::from(mission.base_station.is_some()),
        bodies: uav_count,
    };
    let link = WorldLink::create(&node, &ns, sizes, &opts.ipc_prefix)?;
    let control = ControlServer::create(&node, &ns)?;
    // The feed and the links only draw: a failure costs a warning, never the run.
    let live = protocol::live_feed::LiveFeedPublisher::create(&node, &ns, sizes.nodes())
        .map_err(|e| log::warn!("no live feed for Foxglove relays: {e}"))
        .ok();
    let radio_link = if mission.radio.enabled {
        Some(WorldRadioLink::create(&node, &ns, sizes)?)
    } else {
        None
    };
    let scoring = Scoring::open(mission, &node, &ns)?;
    let links = if mission.radio.enabled {
        let mut ids: Vec<u32> = mission.agents.iter().map(|a| a.id).collect();
        ids.extend(mission.base_station.as_ref().map(|b| b.id));
        links::RadioLinks::open(&node, &ns, ids)
            .map_err(|e| log::warn!("no radio links in the Foxglove stream: {e}"))
            .ok()
    } else {
        None
    };
    let mut world = World::new(mission, opts, config, link, control, scoring, &geometry);
    world.links = links;
    // Before any process starts: the CSV files are written as the run flies.
    world.open_results(&geometry, live)?;
    world.refresh_bodies();
    // A panic is a bug, but still a clean end: children stopped, results up to the last
    // complete tick, shared memory removed. So is a child that cannot be started.
    let outcome = match world.spawn(radio_link) {
        Err(e) => Err(e),
        Ok(()) => match std::panic::catch_unwind(AssertUnwindSafe(|| world.fly(started))) {
            Ok(outcome) => outcome,
            Err(payload) => Ok(world.after_panic(started, panic_message(payload.as_ref()))),
        },
    };
    // Whatever happened, every process goes and what they left is cleaned, once the world's
    // own ports are closed: a run short of descriptors cannot clean while it holds them.
    world.supervisor.stop_all(EXIT_GRACE);
    let config = world.config.clone();
    let outcome = outcome.map(|mut flight| {
        let write_error = flight.write_error.take();
        (flight.ticks, write_error, world.report(flight))
    });
    drop(world);
    drop(node);
    clean_after_children(&config);
    let (ticks, write_error, results) = outcome?;
    if let Some(error) = write_error {
        results.records.close_after_failure();
        return Err(WorldError::WriteFailed { tick: ticks, error });
    }
    // A second Ctrl-C: the user will not wait for the results to be written.
    let results_complete = !signals::stop_at_once();
    if let Some(dir) = opts.out_dir.as_ref().filter(|_| results_complete) {
        crate::output::write_all(
            dir,
            mission,
            &results.summary,
            results.records,
            &results.timing,
        )?;
    }
    Ok(RunReport {
        summary: results.summary,
        timing: results.timing,
        results_complete,
    })
}

/// Removes what the run's processes left in shared memory; says what it could not remove.
fn clean_after_children(config: &iceoryx2::config::Config) {
    let report = ipc::cleanup_dead_nodes(config, ipc::NODE_NAME_PREFIX);
    if !report.failed.is_empty() {
        log::warn!(
            "could not remove what {} dead process(es) left in shared memory ({}): `uavsim clean` removes it",
            report.failed.len(),
            report.failed.join(", ")
        );
    }
}

/// The physics of the mission, with every UAV at its start.
fn new_physics(mission: &Mission, geometry: &Geometry) -> Physics {
    let mut physics = Physics::new(
        PhysicsParams {
            gravity_m_s2: mission.gravity_m_s2,
            ..Default::default()
        },
        geometry,
    );
    for agent in &mission.agents {
        physics.add_uav(
            agent.airframe,
            agent.initial_pos_m,
            yaw_from_heading_deg(agent.initial_heading_deg),
        );
    }
    if let Some(spec) = &mission.wind {
        let ids: Vec<u32> = mission.agents.iter().map(|a| a.id).collect();
        physics.set_wind(crate::wind::Wind::new(spec, mission.seed, &ids));
    }
    physics
}

/// A slot for every UAV, in mission order, then one for the base station (their faults are
/// [`Faults::of_mission`]'s).
fn new_slots(mission: &Mission) -> Vec<Slot> {
    let mut slots = Vec::with_capacity(mission.agents.len() + 1);
    let hosts = mission.hosts();
    for (slot, agent) in mission.agents.iter().enumerate() {
        let host = mission.placement.get(slot).cloned().flatten();
        slots.push(Slot {
            host: host.and_then(|h| hosts.iter().position(|n| *n == h)),
            ..Slot::new(agent.id, AgentRole::Uav)
        });
    }
    if let Some(base) = &mission.base_station {
        slots.push(Slot::new(base.id, AgentRole::BaseStation));
    }
    slots
}

fn report_stale(stale: &CleanupReport) {
    if !stale.removed.is_empty() {
        log::info!(
            "removed what {} dead process(es) of earlier runs left in shared memory: {}",
            stale.removed.len(),
            stale.removed.join(", ")
        );
    }
    if !stale.failed.is_empty() {
        log::info!(
            "could not clean up after dead process(es): {}",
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
            last_command: None,
            manual: None,
            rest_ticks: 0,
            proc: None,
            host: None,
        }
    }
}

impl<'a> World<'a> {
    /// The world of `mission` before any process starts: every UAV at its start in physics,
    /// the random fault times drawn, nothing recorded yet.
    fn new(
        mission: &'a Mission,
        opts: &'a WorldOptions,
        config: iceoryx2::config::Config,
        link: WorldLink,
        control: ControlServer,
        scoring: Option<Scoring>,
        geometry: &Geometry,
    ) -> Self {
        let uav_count = mission.agents.len();
        let physics = new_physics(mission, geometry);
        let faults = Faults::of_mission(mission);
        let slots = new_slots(mission);
        let interval_ticks = ticks_in(mission.sample_interval_s).max(1);
        let with_sensors = mission.agents.iter().any(|a| a.sensors.is_some());
        let recording = Recording::new(
            uav_count,
            interval_ticks,
            with_sensors,
            mission.wind.is_some(),
        );
        Self {
            mission,
            opts,
            config,
            link,
            radio: None,
            control: Some(control),
            clock: Clock::new(!mission.auto_start, opts.pace),
            physics,
            supervisor: Supervisor::new(),
            children: Vec::new(),
            gateway: None,
            starting: true,
            faults,
            inbox: Inbox::new(slots.len()),
            slots,
            uav_count,
            bodies: vec![BodyState::default(); uav_count],
            recording,
            cost: TickCost::default(),
            ticks_flown: 0,
            scoring,
            links: None,
            swarm: mission
                .swarm_metrics
                .map(|spec| SwarmRecorder::new(mission, spec, geometry)),
        }
    }
}

impl World<'_> {
    /// Starts every agent, then the radio (when the mission has one). Agents get the indices
    /// 0..N of the supervisor in mission order, the base station N, the radio last.
    fn spawn(&mut self, radio_link: Option<WorldRadioLink>) -> Result<(), WorldError> {
        let mission = self.mission;
        let base_station_id = mission.base_station.as_ref().map(|b| b.id);
        let mut entries: Vec<(AgentRole, AgentSpec)> = mission
            .agents
            .iter()
            .map(|a| (AgentRole::Uav, a.clone()))
            .collect();
        if let Some(base) = &mission.base_station {
            entries.push((AgentRole::BaseStation, base.as_agent()));
        }
        let python = crate::python::interpreter(mission);
        let mut remote = self.host_plans();
        for (slot, (role, agent)) in entries.into_iter().enumerate() {
            let (exe, args) = agent_command(
                &self.opts.uavsim_exe,
                agent.executable.as_deref(),
                &python,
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
            if let Some(host) = self.slots[slot].host {
                remote[host].agents.push(launch);
                continue;
            }
            let proc = self.start(&who, &exe, &args, &launch, Child::Agent(slot))?;
            self.slots[slot].proc = Some(proc);
        }
        self.spawn_gateway(remote)?;
        if let Some(link) = radio_link {
            let launch = RadioLaunch {
                run_name: self.opts.run_name.clone(),
                ipc_prefix: self.opts.ipc_prefix.clone(),
                seed: mission.seed,
                radio: mission.radio,
                uav_ids: mission.agents.iter().map(|a| a.id).collect(),
                base_station: mission.base_station.as_ref().map(|b| (b.id, b.position_m)),
                control_period_ticks: mission.control_period_ticks,
                world: mission
                    .radio
                    .propagation
                    .phy()
                    .filter(|phy| phy.line_of_sight)
                    .map(|_| mission.world.clone()),
            };
            let args = vec![
                "radio".to_string(),
                "--run".to_string(),
                self.opts.run_name.clone(),
            ];
            let exe = self.opts.uavsim_exe.clone();
            let proc = self.start("the radio", &exe, &args, &launch, Child::Radio)?;
            self.radio = Some(RadioProc::new(link, proc, self.slots.len()));
        }
        Ok(())
    }

    /// Starts one child process and notes what it is.
    fn start(
        &mut self,
        who: &str,
        exe: &std::path::Path,
        args: &[String],
        launch: &impl serde::Serialize,
        child: Child,
    ) -> Result<usize, WorldError> {
        let agent = matches!(child, Child::Agent(_))
            .then(|| AgentBounds::of_limit_mb(self.mission.agent_memory_limit_mb));
        let proc = self.supervisor.spawn(who, exe, args, launch, agent)?;
        debug_assert_eq!(proc, self.children.len());
        self.children.push(child);
        Ok(proc)
    }

    /// Kills the process of the agent in `slot`, when it runs here (an agent on another
    /// host is ended by its relay, which sees its status in the next state).
    fn kill_process_of(&mut self, slot: usize) {
        if let Some(proc) = self.slots[slot].proc {
            self.supervisor.kill(proc);
        }
    }

    /// Start-up, then the ticks until the end of the mission (or until the run stops), then
    /// the last state.
    fn fly(&mut self, started: Instant) -> Result<Flight, WorldError> {
        let total_ticks = ticks_in(self.mission.duration_s);
        let mut progress = Progress::new(self.opts.progress, total_ticks);
        let ready = self.wait_until_ready()?;
        self.starting = false;
        if ready == Next::GoOn {
            self.announce_paused_start();
        }
        // CPU time is counted over the same span as the wall time: the tick loop.
        self.supervisor.mark_cpu_start();
        let loop_started = Instant::now();
        let mut tick = 0u64;
        let mut write_error = None;
        let stop = match ready {
            Next::Stop(why) => Some(why),
            Next::GoOn => loop {
                if let Next::Stop(why) = self.between_ticks(tick, total_ticks)? {
                    break Some(why);
                }
                if tick >= total_ticks {
                    break None;
                }
                #[cfg(feature = "fault-injection")]
                injected::panic_if_due(tick);
                if self.is_barrier_tick(tick) {
                    if let Next::Stop(why) = self.fly_tick(tick, total_ticks)? {
                        break Some(why);
                    }
                } else {
                    self.physics_tick(tick);
                }
                tick += 1;
                self.ticks_flown = tick;
                self.after_tick(tick);
                if let Some(error) = self.results_error() {
                    write_error = Some(error);
                    break Some(StopReason::WriteFailed);
                }
                progress.update(tick, self.alive_uavs(), self.uav_count);
                if let Next::Stop(why) = self.keep_pace(tick)? {
                    break Some(why);
                }
            },
        };
        // The tick loop's time, without the last state's bookkeeping: reading every child's
        // memory takes about half a millisecond a process, a twentieth of a 4 s run's time
        // at 100 UAVs, and is no part of a tick.
        let wall_s = loop_started.elapsed().as_secs_f64();
        let cpu_s = self.supervisor.cpu_since_start_ns() as f64 * 1e-9;
        let phase = match stop {
            None => RunPhase::Finished,
            Some(_) => RunPhase::Aborted,
        };
        self.publish_last_state(tick, phase)?;
        progress.finish();
        let (end, failure) = match stop {
            None => (RunEnd::Completed, None),
            Some(StopReason::Interrupted) => (RunEnd::Interrupted, None),
            Some(StopReason::Failed(mut why)) => {
                // Often the real cause, in a run started with --ignore-limits.
                why.push_str(&self.starved_of_open_files().unwrap_or_default());
                log::error!("{why}; the run stops at tick {tick}");
                (RunEnd::Failed, Some(why))
            }
            // Named once, by the caller, with the tick.
            Some(StopReason::WriteFailed) => (RunEnd::Failed, None),
        };
        Ok(Flight {
            end,
            failure,
            write_error,
            ticks: tick,
            startup_s: (loop_started - started).as_secs_f64(),
            wall_s,
            cpu_s,
        })
    }

    /// The flight of a tick loop that panicked with `message`: failed after the last complete
    /// tick. The agents are told the run is over, if the world still can.
    fn after_panic(&mut self, started: Instant, message: String) -> Flight {
        let ticks = self.ticks_flown;
        let why = format!("the world panicked: {message}");
        log::error!("{why}; the run stops at tick {ticks}");
        let _ = std::panic::catch_unwind(AssertUnwindSafe(|| {
            self.publish_last_state(ticks, RunPhase::Aborted)
        }));
        Flight {
            end: RunEnd::Failed,
            failure: Some(why),
            write_error: None,
            ticks,
            startup_s: 0.0,
            wall_s: started.elapsed().as_secs_f64(),
            // Not counted when the loop broke off.
            cpu_s: 0.0,
        }
    }

    /// Says, for a run that starts paused, how to start it.
    fn announce_paused_start(&self) {
        if self.clock.paused() {
            log::info!(
                "run {} starts paused (autoStart=false): `uavsim ctl {} resume` starts it",
                self.opts.run_name,
                self.opts.run_name
            );
        }
    }

    /// Between ticks, before `tick` is published: answers the control channel, holds while
    /// paused (never at the end: the last state is always published), then injects the
    /// faults due.
    fn between_ticks(&mut self, tick: u64, total_ticks: u64) -> Result<Next, WorldError> {
        let mut paused_state_published = false;
        loop {
            self.serve_control(tick);
            if !self.clock.paused() || tick >= total_ticks {
                break;
            }
            // Resumed, stepped or stopped: it looks again either way.
            if let Next::Stop(why) = self.pause(tick, &mut paused_state_published)? {
                return Ok(Next::Stop(why));
            }
        }
        self.inject_faults(tick);
        Ok(Next::GoOn)
    }

    /// Tick `tick` to `tick + 1`, steps 1 to 4 of the protocol, each charged to its part of
    /// the tick's cost. A radio wait that stops the run is charged to nothing, a barrier that
    /// does to the barrier (as `timing.json` always counted them).
    fn fly_tick(&mut self, tick: u64, total_ticks: u64) -> Result<Next, WorldError> {
        self.refresh_bodies();
        let mut timer = TickTimer::start();
        self.publish(tick, RunPhase::Running)?;
        timer.charge(&mut self.cost.state_us);
        if let Next::Stop(why) = self.wait_for_inboxes(tick)? {
            return Ok(Next::Stop(why));
        }
        self.note_links(tick);
        timer.charge(&mut self.cost.radio_us);
        let commands = self.collect_commands(tick)?;
        timer.charge(&mut self.cost.barrier_us);
        if let Next::Stop(why) = commands {
            return Ok(Next::Stop(why));
        }
        self.hand_to_radio(tick, total_ticks)?;
        timer.charge(&mut self.cost.radio_us);
        self.step_physics(tick);
        timer.charge(&mut self.cost.physics_us);
        Ok(Next::GoOn)
    }

    /// True at the ticks the agents compute (`controlRate`: every tick at 400 Hz).
    fn is_barrier_tick(&self, tick: u64) -> bool {
        tick.is_multiple_of(u64::from(self.mission.control_period_ticks.max(1)))
    }

    /// A tick between two barriers (`controlRate` below 400 Hz): physics steps with the
    /// motor commands of the last barrier, and the state is taken in and recorded; nobody is
    /// woken and nothing is published (observers see the states of barrier ticks).
    fn physics_tick(&mut self, tick: u64) {
        self.refresh_bodies();
        self.take_in(tick);
        if let Some(radio) = &self.radio {
            self.recording.traffic_row_when_due(tick, radio.counters());
        }
        let mut timer = TickTimer::start();
        self.step_physics(tick);
        timer.charge(&mut self.cost.physics_us);
    }

    /// The last state, finished or aborted: published after a last look at the children's
    /// memory, taken in and recorded, then announced to agents and radio, which exit.
    fn publish_last_state(&mut self, tick: u64, phase: RunPhase) -> Result<(), WorldError> {
        self.refresh_bodies();
        // Before the children learn that the run is over and go.
        self.supervisor.sample_peak_rss();
        let mut timer = TickTimer::start();
        self.publish(tick, phase)?;
        timer.charge(&mut self.cost.state_us);
        self.observe(tick);
        self.record(tick);
        // Nobody answers the last state: its rows go without estimates.
        self.recording.write_pending_rows();
        if let Some(radio) = &self.radio {
            self.recording.traffic_row(tick, radio.counters());
        }
        self.link.wake_agents(self.barrier_count())?;
        if let Some(radio) = &self.radio {
            radio.wake()?;
        }
        Ok(())
    }

    /// The answers the barrier awaits: every live agent here (UAVs and the base station),
    /// and one per host with a live agent, whose gateway answers for all of them at once.
    fn barrier_count(&self) -> u32 {
        let here = self
            .slots
            .iter()
            .filter(|s| s.status == AgentStatus::Alive && s.host.is_none())
            .count() as u32;
        here + self.hosts_alive()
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
            .map_or(NO_BASE_STATION, |s| u32::from(u8::from(s.status)))
    }

    fn publish(&self, tick: u64, phase: RunPhase) -> Result<(), WorldError> {
        let header = StateHeader {
            tick,
            sim_time_s: sim_time_s(tick),
            phase: phase.into(),
            body_count: self.bodies.len() as u32,
            base_station: self.base_station_status(),
            flags: if self.radio.as_ref().is_some_and(|r| r.routing_for(tick)) {
                state_flags::INBOX
            } else {
                0
            },
        };
        self.link.publish(header, &self.bodies)?;
        Ok(())
    }

    /// Copies the physical state of every live UAV, and of every dead one still falling,
    /// into the published bodies, with the manual input of those flown by hand.
    fn refresh_bodies(&mut self) {
        // The clock is read only while someone flies by hand.
        let mut now = None;
        for (slot, body) in self.bodies.iter_mut().enumerate() {
            let s = &mut self.slots[slot];
            // A client that stopped sending (closed, killed) hands the UAV back.
            if s.manual.is_some_and(|m| {
                *now.get_or_insert_with(Instant::now) - m.received_at > control::MANUAL_HOLD
            }) {
                s.manual = None;
            }
            let (mode, axes) = s.manual.map_or((0, [0.0; 4]), |m| (m.mode.into(), m.axes));
            body.manual_mode = mode;
            body.manual_axes = axes;
            let status = s.status;
            body.agent_id = s.id;
            body.status = status.into();
            if let Some(s) = self.physics.uav_state(slot) {
                write_body(body, &s);
                // Distance flown: a fall is not flight.
                if status == AgentStatus::Alive {
                    self.recording.track(slot, s.position_m);
                }
            }
        }
    }

    /// What the world keeps of `state(tick)`, once, in the order it always had: the state,
    /// then the sample; the pictures received at `tick` come after
    /// ([`World::score_base_inbox`]). It is called from both waits that may come first, the
    /// radio's and the agents', and does its work in the first.
    fn take_in(&mut self, tick: u64) {
        self.recording.write_rows_before(tick);
        self.observe(tick);
        if self.recording.due(tick) {
            self.record(tick);
        }
    }

    /// What the world takes from `state(tick)` once: the closest approach of the live UAVs
    /// in the air. Pictures come with the commands ([`World::take_commands`]).
    fn observe(&mut self, tick: u64) {
        let physics = &self.physics;
        let flying = self
            .bodies
            .iter()
            .enumerate()
            .filter(|(slot, b)| b.status() == AgentStatus::Alive && !physics.touching_static(*slot))
            .map(|(_, b)| (glam::DVec3::from_array(b.position_m), b.agent_id));
        self.recording.observe(tick, flying);
    }

    /// Records the rows of `tick` once: every live UAV, then the coverage sample.
    fn record(&mut self, tick: u64) {
        let physics = &self.physics;
        let uavs = self.slots[..self.uav_count]
            .iter()
            .enumerate()
            .filter(|(_, s)| s.status == AgentStatus::Alive)
            .filter_map(|(slot, s)| Some((slot, s.id, physics.uav_state(slot)?)));
        if !self.recording.record(tick, uavs) {
            return;
        }
        if let Some(scoring) = &mut self.scoring {
            scoring.sample(tick);
        }
        if let Some(swarm) = &mut self.swarm {
            let uavs = self.bodies.iter().zip(&self.slots).map(|(b, s)| {
                let alive = s.status == AgentStatus::Alive;
                (s.id, b.position_m, b.vel_in_world_m_s, alive)
            });
            swarm.sample(tick, uavs);
        }
        self.log_sample(tick);
    }

    /// What the Foxglove stream takes of the sample at `tick` besides the rows (the agents'
    /// statuses; while it is written, the wind met, the radio's counters, the coverage).
    fn log_sample(&mut self, tick: u64) {
        let Some(writing) = self.recording.foxglove_mut().map(|log| log.writing()) else {
            return;
        };
        let links = if writing { self.link_lines() } else { None };
        let Some(log) = self.recording.foxglove_mut() else {
            return;
        };
        let mut statuses = self.slots[..self.uav_count]
            .iter()
            .enumerate()
            .map(|(slot, s)| {
                let cause = s.death.as_ref().map(|d| cause_name(d.cause).to_string());
                (slot, s.status, cause)
            });
        let winds = self.physics.wind().filter(|_| writing).map(|wind| {
            (0..self.uav_count)
                .filter(|&slot| self.slots[slot].status == AgentStatus::Alive)
                .map(|slot| {
                    let at = glam::DVec3::from_array(self.bodies[slot].position_m);
                    (at, wind.last_m_s(slot))
                })
                .collect()
        });
        let counters = self.radio.as_ref().map(|r| r.counters());
        let coverage = self.scoring.as_ref().map(|s| s.coverage());
        log.sample(
            tick,
            crate::results::SampleExtras {
                statuses: &mut statuses,
                winds,
                radio: counters,
                links,
                coverage,
            },
        );
    }

    /// While the Foxglove stream is written: the pairs the radio delivered between at
    /// `tick`, for the next sample's lines.
    fn note_links(&mut self, tick: u64) {
        let writing = self
            .recording
            .foxglove_mut()
            .is_some_and(|log| log.writing());
        if let (true, Some(links)) = (writing, self.links.as_mut())
            && let Err(e) = links.note_inbox(tick)
        {
            log::warn!("the radio links stop being drawn at tick {tick}: {e}");
            self.links = None;
        }
    }

    /// The lines of the radio links since the last sample: the ends' positions (the base
    /// station's is its mast's), and how many links there were in all.
    fn link_lines(&mut self) -> Option<(Vec<(glam::DVec3, glam::DVec3)>, usize)> {
        let (pairs, total) = self.links.as_mut()?.take();
        let base = self.mission.base_station.as_ref().map(|b| b.position_m);
        let at = |slot: usize| {
            self.bodies
                .get(slot)
                .map(|b| b.position_m)
                .or(base)
                .map(glam::DVec3::from_array)
        };
        let lines = pairs
            .into_iter()
            .filter_map(|(a, b)| Some((at(a)?, at(b)?)))
            .collect();
        Some((lines, total))
    }

    /// An event at `tick` on the Foxglove stream's `/events`, while it is written.
    fn log_event(
        &mut self,
        tick: u64,
        level: foxglove_msgs::LogLevel,
        message: impl FnOnce() -> String,
    ) {
        if let Some(log) = self.recording.foxglove_mut() {
            log.event(tick, level, message);
        }
    }

    /// Follows the picture reports delivered at `tick` and scores those at the base station.
    fn score_base_inbox(&mut self, tick: u64) -> Result<(), WorldError> {
        let Some(scoring) = &mut self.scoring else {
            return Ok(());
        };
        // The radio filled this inbox a tick ago: a base station that died since never
        // read it.
        let base_alive = self
            .slots
            .get(scoring.base_slot())
            .is_some_and(|s| s.status == AgentStatus::Alive);
        scoring.score_base_inbox(tick, base_alive)
    }

    /// Waits for the radio and every agent to connect; agents that die or time out are
    /// marked, a radio that does neither fails the run. When start-up stops the run, the
    /// processes that never connected are killed at once: they may not have subscribed to
    /// the state yet, so they would not see the last one and would wait out the exit grace.
    fn wait_until_ready(&mut self) -> Result<Next, WorldError> {
        let mut ready = vec![false; self.slots.len()];
        let mut radio_ready = self.radio.is_none();
        let next = self.wait_for_connections(&mut ready, &mut radio_ready)?;
        if let Next::Stop(_) = next {
            for (slot, _) in ready.iter().enumerate().filter(|(_, r)| !**r) {
                self.kill_process_of(slot);
            }
            if let (Some(radio), false) = (&self.radio, radio_ready) {
                let proc = radio.proc();
                self.supervisor.kill(proc);
            }
        }
        Ok(next)
    }

    /// The loop of [`Self::wait_until_ready`]: marks in `ready` (by slot) and `radio_ready`
    /// who has connected.
    fn wait_for_connections(
        &mut self,
        ready: &mut [bool],
        radio_ready: &mut bool,
    ) -> Result<Next, WorldError> {
        let deadline = deadline_in(self.mission.startup_timeout_s);
        loop {
            self.note_ready_agents(ready)?;
            *radio_ready |= self.radio_connected()?;
            let waiting: Vec<usize> = (0..self.slots.len())
                .filter(|&s| self.slots[s].status == AgentStatus::Alive && !ready[s])
                .collect();
            if waiting.is_empty() && *radio_ready {
                return Ok(Next::GoOn);
            }
            if signals::termination_signal().is_some() {
                return Ok(Next::Stop(StopReason::Interrupted));
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(self.startup_timed_out(&waiting, *radio_ready));
            }
            let slice = REAP_SLICE.min(deadline - now);
            let woken = match &self.radio {
                Some(radio) if !*radio_ready => radio.wait(slice)?,
                _ => self.link.wait(slice)?,
            };
            if !woken && let Some(why) = self.reap(0, "during start-up: ") {
                return Ok(Next::Stop(StopReason::Failed(why)));
            }
        }
    }

    /// Marks in `ready`, by slot, the agents whose `ready` command has come; each slot is
    /// bound to the publisher of its first.
    fn note_ready_agents(&mut self, ready: &mut [bool]) -> Result<(), WorldError> {
        self.inbox.begin_tick();
        self.drain_commands()?;
        self.admit_commands(0, Binding::Open);
        for (c, _) in self.inbox.admitted() {
            if c.kind() == Ok(CommandKind::Ready)
                && let Some(r) = ready.get_mut(c.slot as usize)
            {
                *r = true;
            }
        }
        Ok(())
    }

    /// True when the radio's stats say it is connected.
    fn radio_connected(&self) -> Result<bool, WorldError> {
        match &self.radio {
            Some(radio) => radio.connected(),
            None => Ok(false),
        }
    }

    /// The start-up timeout expired: without the radio the run fails; agents still
    /// `waiting` (by slot) are killed and marked hung, and the run goes on without them.
    fn startup_timed_out(&mut self, waiting: &[usize], radio_ready: bool) -> Next {
        let timeout = self.mission.startup_timeout_s;
        if !radio_ready {
            return Next::Stop(StopReason::Failed(format!(
                "the radio did not connect within the start-up timeout of {timeout} s"
            )));
        }
        let why = self.starved_of_open_files().unwrap_or_default();
        let cause = format!("did not connect within the start-up timeout of {timeout} s{why}");
        for &slot in waiting {
            self.kill_and_mark(slot, AgentStatus::Hung, DeathCause::Hung, cause.clone(), 0);
        }
        Next::GoOn
    }

    /// Why the run failed or an agent did not connect, when the world or the radio has run out
    /// of open files (a run started with `--ignore-limits`): which, how many, and what the
    /// mission needs.
    fn starved_of_open_files(&self) -> Option<String> {
        let radio = self
            .radio
            .as_ref()
            .and_then(|r| self.supervisor.pid(r.proc()));
        let starved: Vec<String> = [
            ("the world", Some(std::process::id())),
            ("the radio", radio),
        ]
        .into_iter()
        .filter_map(|(who, pid)| {
            let (open, limit) = crate::limits::out_of_open_files(pid?)?;
            Some(format!(
                "{who} has {open} files open of its limit of {limit}"
            ))
        })
        .collect();
        if starved.is_empty() {
            return None;
        }
        let (need, who) = crate::limits::Needs::of(self.mission).open_files();
        Some(format!(
            ": {}; the mission needs {need} in the {who} process (`ulimit -n {need}`)",
            starved.join(" and ")
        ))
    }

    /// Step 2: waits until the radio has filled the inboxes of `tick`, when it was handed
    /// the state of the tick before (see [`World::hand_to_radio`]); meanwhile takes in
    /// `state(tick)`.
    fn wait_for_inboxes(&mut self, tick: u64) -> Result<Next, WorldError> {
        let Some(radio) = &mut self.radio else {
            return Ok(Next::GoOn);
        };
        if !radio.woken_for(tick) {
            self.recording.traffic_row_when_due(tick, radio.counters());
            return Ok(Next::GoOn);
        }
        // Worked out while the radio still fills the inboxes, not while the agents think.
        self.take_in(tick);
        self.wait_for_radio(tick)
    }

    /// Waits until the radio says it filled the inboxes of `tick`, or the watchdog; a radio
    /// that exits or misses the watchdog (then it is killed) stops the run.
    fn wait_for_radio(&mut self, tick: u64) -> Result<Next, WorldError> {
        let watchdog = self.mission.watchdog_s;
        let deadline = deadline_in(watchdog);
        loop {
            if self.radio_answered(tick)? {
                return Ok(Next::GoOn);
            }
            if signals::termination_signal().is_some() {
                return Ok(Next::Stop(StopReason::Interrupted));
            }
            // Borrowed anew each round: `reap` below needs the whole world.
            let Some(radio) = self.radio.as_mut() else {
                return Ok(Next::GoOn);
            };
            let now = Instant::now();
            if now >= deadline {
                let proc = radio.proc();
                self.supervisor.kill(proc);
                return Ok(Next::Stop(StopReason::Failed(format!(
                    "the radio did not answer tick {tick} within the watchdog of {watchdog} s; killed"
                ))));
            }
            if !radio.wait(REAP_SLICE.min(deadline - now))?
                && let Some(why) = self.reap(tick, "")
            {
                return Ok(Next::Stop(StopReason::Failed(why)));
            }
        }
    }

    /// True when the radio's latest stats are those of `tick`; then keeps its counters and
    /// next due tick, and the traffic row when one is due. Without a radio, true.
    fn radio_answered(&mut self, tick: u64) -> Result<bool, WorldError> {
        let Some(radio) = self.radio.as_mut() else {
            return Ok(true);
        };
        if !radio.answered(tick)? {
            return Ok(false);
        }
        self.recording.traffic_row_when_due(tick, radio.counters());
        Ok(true)
    }

    /// Step 3: wakes the agents and collects their commands for `tick`; meanwhile takes in
    /// `state(tick)` (unless the radio's wait did) and scores what the base station received.
    fn collect_commands(&mut self, tick: u64) -> Result<Next, WorldError> {
        self.link.wake_agents(self.barrier_count())?;
        self.take_in(tick);
        self.score_base_inbox(tick)?;
        self.barrier(tick)
    }

    /// Waits until every live agent's command for `tick` has come; those that miss the
    /// watchdog are killed and marked hung, those that exit crashed. A radio that exits
    /// stops the run.
    fn barrier(&mut self, tick: u64) -> Result<Next, WorldError> {
        for s in &mut self.slots {
            s.answered = s.status != AgentStatus::Alive;
        }
        // The frames of the tick before were handed to the radio with it.
        self.inbox.begin_tick();
        let deadline = deadline_in(self.mission.watchdog_s);
        // Agents on other hosts have their relay's watchdog, then their gateway's: the world
        // gives up on the gateway only after both.
        let host_deadline = self.gateway.as_ref().map(|_| deadline + hosts::HOST_GRACE);
        let mut overdue_here = false;
        let (mut answered, mut woken) = (0, false);
        loop {
            self.drain_commands()?;
            self.admit_commands(tick, Binding::Closed);
            self.take_commands(tick);
            let now_answered = self.slots.iter().filter(|s| s.answered).count();
            if now_answered == self.slots.len() {
                return Ok(Next::GoOn);
            }
            if woken && now_answered == answered {
                // Woken without a new answer: more arrivals than answers (a host's report of
                // its agents, say) keep the barrier open, and waiting on it would spin. Look
                // again a little later, as after a timeout.
                std::thread::sleep(STALLED_WAKE_PAUSE);
                if let Some(why) = self.reap(tick, "") {
                    return Ok(Next::Stop(StopReason::Failed(why)));
                }
            }
            answered = now_answered;
            if signals::termination_signal().is_some() {
                return Ok(Next::Stop(StopReason::Interrupted));
            }
            let now = Instant::now();
            if now >= deadline && !overdue_here {
                self.kill_unanswered(tick);
                overdue_here = true;
                continue;
            }
            let until = match (overdue_here, host_deadline) {
                (false, _) => deadline,
                (true, Some(host_deadline)) => host_deadline,
                (true, None) => return Ok(Next::GoOn),
            };
            if now >= until {
                self.gateway_overdue(tick);
                return Ok(Next::GoOn);
            }
            // Agents that died since the tick opened will not answer.
            self.link.expect(self.barrier_count());
            woken = self.link.wait(REAP_SLICE.min(until - now))?;
            if !woken && let Some(why) = self.reap(tick, "") {
                return Ok(Next::Stop(StopReason::Failed(why)));
            }
        }
    }

    /// Receives every command waiting, with the frames each carries: the inbox's next look.
    fn drain_commands(&mut self) -> Result<(), WorldError> {
        self.inbox.begin_look();
        let inbox = &mut self.inbox;
        self.link
            .drain(|origin, c, frames| inbox.push(origin, c, frames))?;
        Ok(())
    }

    /// Judges each command just drained ([`Inbox::judge`]) and acts on its verdict at `tick`:
    /// a host's report ends its agent as the report says, a broken command ends its agent.
    fn admit_commands(&mut self, tick: u64, binding: Binding) {
        for index in self.inbox.this_look() {
            let slot = self.inbox.command(index).slot as usize;
            let view = self.slots.get(slot).map(|s| SlotView {
                agent_id: s.id,
                alive: s.status == AgentStatus::Alive,
                remote: s.host.is_some(),
            });
            match self
                .inbox
                .judge(index, view, binding, &self.mission.radio, tick)
            {
                Verdict::Admit => self.inbox.admit(index),
                Verdict::Drop(_) => {}
                Verdict::HostReport => {
                    let payload = self.inbox.frames(index).to_vec();
                    self.host_reported_left(slot, &payload, tick);
                }
                Verdict::End { cause, detail } => {
                    self.kill_and_mark(slot, AgentStatus::Crashed, cause, detail, tick);
                }
            }
        }
    }

    /// Takes the first command of `tick` of each agent from the drained ones that were
    /// admitted: its uplink goes into the radio's batch, a UAV's motors to physics, its
    /// camera's request to the scorer, which takes the picture from the UAV's true pose in
    /// `state(tick)`.
    fn take_commands(&mut self, tick: u64) {
        for (c, frames) in self.inbox.admitted() {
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
                radio.add_uplink(uplink, frames);
            }
            match (s.role, c.kind()) {
                (AgentRole::Uav, Ok(CommandKind::Motors)) => {
                    s.answered = true;
                    s.last_command = Some(LastCommand {
                        mode: c.mode,
                        setpoint: c.setpoint,
                    });
                    self.physics.set_command(slot, c.motors);
                    if let (Some(estimate), Some(body)) = (c.estimate_m(), self.bodies.get(slot)) {
                        self.recording
                            .note_estimate(slot, tick, estimate, body.position_m);
                    }
                    if c.picture != 0
                        && let (Some(scoring), Some(body)) =
                            (self.scoring.as_mut(), self.bodies.get(slot))
                    {
                        let taken = scoring.take_picture(slot, tick, c.picture, body);
                        if let (Some(_), Some(log)) = (taken, self.recording.foxglove_mut()) {
                            let [x, y, z] = body.position_m;
                            log.event(tick, foxglove_msgs::LogLevel::Info, || {
                                format!(
                                    "UAV {} took picture {} at ({x:.1}, {y:.1}, {z:.1}) m",
                                    s.id, c.picture
                                )
                            });
                        }
                    }
                }
                (AgentRole::BaseStation, Ok(CommandKind::Done)) => s.answered = true,
                _ => {}
            }
        }
    }

    /// The watchdog expired at `tick`: every agent here that did not answer is killed and
    /// marked hung (those on other hosts are their relays' to judge).
    fn kill_unanswered(&mut self, tick: u64) {
        let cause = format!(
            "no answer to tick {tick} within the watchdog of {} s; killed",
            self.mission.watchdog_s
        );
        for slot in 0..self.slots.len() {
            if !self.slots[slot].answered && self.slots[slot].host.is_none() {
                self.kill_and_mark(
                    slot,
                    AgentStatus::Hung,
                    DeathCause::Hung,
                    cause.clone(),
                    tick,
                );
            }
        }
    }

    /// Step 4, once every agent answered `tick`: hands `state(tick)` to the radio, which
    /// routes the frames sent at `tick` with it and fills the inboxes of `tick + 1` while
    /// physics steps. With nothing sent and nothing due at `tick + 1` the radio would only
    /// repeat its counters, so it is left asleep: the result is the same, and a mission that
    /// does not use the radio does not pay for it. Nobody reads the inboxes of the last tick
    /// (the run ends there), so they are never filled.
    fn hand_to_radio(&mut self, tick: u64, total_ticks: u64) -> Result<(), WorldError> {
        let base_station = self.base_station_status();
        let Some(radio) = &mut self.radio else {
            return Ok(());
        };
        // The next barrier: the radio fills its inboxes with everything due by then.
        let next = tick + u64::from(self.mission.control_period_ticks.max(1));
        let state = StateHeader {
            tick,
            sim_time_s: sim_time_s(tick),
            phase: RunPhase::Running.into(),
            body_count: self.bodies.len() as u32,
            base_station,
            flags: 0,
        };
        radio.hand_over(state, &self.bodies, self.inbox.bytes(), next, total_ticks)
    }

    /// Step 4, the world's part: the motor commands applied, physics stepped by one tick and
    /// the contacts of `tick + 1` judged (none of it in a bare run).
    fn step_physics(&mut self, tick: u64) {
        if !self.opts.bare {
            self.physics.step();
            self.tally_wind();
            self.judge_contacts(tick + 1);
        }
    }

    /// With wind: adds the air each live UAV met in the step just taken to its tally.
    fn tally_wind(&mut self) {
        let Some(wind) = self.physics.wind() else {
            return;
        };
        for slot in 0..self.uav_count {
            if self.slots[slot].status == AgentStatus::Alive {
                let (met, airspeed) = (wind.last_m_s(slot).length(), wind.last_airspeed_m_s(slot));
                self.recording.note_wind(slot, met, airspeed);
            }
        }
    }

    /// Marks agents whose process exited as crashed (they leave the barrier); returns why
    /// the run must stop when the radio exited.
    fn reap(&mut self, tick: u64, context: &str) -> Option<String> {
        let mut failure = None;
        for (proc, status) in self.supervisor.reap() {
            let slot = match self.children[proc] {
                Child::Agent(slot) => slot,
                Child::Radio => {
                    failure = Some(format!(
                        "the radio process stopped at tick {tick} ({})",
                        self.supervisor.describe_end(proc, status)
                    ));
                    continue;
                }
                Child::Gateway => {
                    let how = self.supervisor.describe_end(proc, status);
                    if let Some(why) = self.gateway_exited(tick, &how) {
                        failure = Some(why);
                    }
                    continue;
                }
            };
            if self.slots[slot].status != AgentStatus::Alive {
                continue;
            }
            self.slots[slot].answered = true;
            let (cause, detail) = if out_of_memory(status) {
                let limit = self.mission.agent_memory_limit_mb;
                let detail = format!(
                    "{context}over its memory limit of {limit} MiB ([Global] agentMemoryLimit): an allocation failed"
                );
                (DeathCause::Memory, detail)
            } else {
                (
                    DeathCause::Crashed,
                    format!("{context}{}", self.supervisor.describe_end(proc, status)),
                )
            };
            self.mark_dead(slot, AgentStatus::Crashed, cause, detail, tick, None);
        }
        failure
    }
}

/// The wall-clock instant `seconds` from now. The mission reader bounds the watchdog and
/// the start-up timeout; a value beyond what a `Duration` holds waits a day instead of
/// panicking.
fn deadline_in(seconds: f64) -> Instant {
    deadline_after(Instant::now(), seconds)
}

/// The wall-clock instant `seconds` after `since`; [`control::FAR_WAIT`] after it when
/// `seconds` is negative, not finite or beyond what a `Duration` holds (where
/// `Duration::from_secs_f64` panics).
fn deadline_after(since: Instant, seconds: f64) -> Instant {
    Duration::try_from_secs_f64(seconds)
        .ok()
        .and_then(|wait| since.checked_add(wait))
        .unwrap_or(since + control::FAR_WAIT)
}

/// The text a panic was raised with.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".to_string())
}

/// Faults that only a test build can trigger: the `fault-injection` feature, which the
/// root package turns on for its tests alone.
#[cfg(feature = "fault-injection")]
mod injected {
    /// Names the tick before which the world panics.
    pub const PANIC_AT_TICK_ENV: &str = "UAVSIM_TEST_PANIC_AT_TICK";

    /// Panics before `tick` when [`PANIC_AT_TICK_ENV`] names it.
    pub fn panic_if_due(tick: u64) {
        static AT: std::sync::OnceLock<Option<u64>> = std::sync::OnceLock::new();
        let at = AT.get_or_init(|| std::env::var(PANIC_AT_TICK_ENV).ok()?.parse().ok());
        if *at == Some(tick) {
            panic!("injected by {PANIC_AT_TICK_ENV} before tick {tick}");
        }
    }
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
