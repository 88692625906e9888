//! The world's main loop, in the step order of `docs/protocol.md`:
//!
//! 1. publish `state(n)` (every body, status, tick, time) and wake the agents;
//! 2. (radio: deliver frames due at n — not yet part of the run);
//! 3. wait until every live agent's command for tick n has arrived, or the watchdog;
//! 4. apply the motor commands, step physics by 2.5 ms: tick n + 1.
//!
//! An agent whose process exits is marked `crashed`, one that misses the watchdog is killed
//! and marked `hung`; either leaves the barrier and its body leaves the world.

use crate::physics::{Physics, PhysicsParams, UavState};
use crate::progress::{Progress, ProgressMode};
use crate::results::{
    self, AgentRecord, Recorder, ResultsError, RunEnd, Summary, TickCost, Timing,
};
use crate::supervisor::{SpawnError, Supervisor, agent_command, describe_exit};
use core::time::Duration;
use protocol::frames::yaw_from_heading_deg;
use protocol::ipc::{self, CleanupReport};
use protocol::lockstep::WorldLink;
use protocol::mission::{AgentLaunch, Mission};
use protocol::services::{RunNamespace, ServiceSizes};
use protocol::wire::{AgentCommand, AgentStatus, BodyState, CommandKind, RunPhase, StateHeader};
use protocol::{signals, sim_time_s, ticks_in};
use std::path::PathBuf;
use std::time::Instant;

/// How long the world waits on agents before it looks for exited processes.
const REAP_SLICE: Duration = Duration::from_millis(10);
/// How long agents have to exit on their own once the run is over.
const EXIT_GRACE: Duration = Duration::from_secs(2);

/// How to run a mission.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldOptions {
    /// Names the run's services; unique among running simulations.
    pub run_name: String,
    /// iceoryx2 prefix shared with the agents.
    pub ipc_prefix: String,
    /// The `uavsim` executable, started as `uavsim agent` for built-in behaviours.
    pub uavsim_exe: PathBuf,
    /// Where results go; `None` writes nothing.
    pub out_dir: Option<PathBuf>,
    /// The benchmark's floor: no physics, no control, agents answer at once.
    pub bare: bool,
    /// Progress on stderr.
    pub progress: ProgressMode,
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
    /// An agent process could not be started; nothing was run.
    #[error(transparent)]
    Spawn(#[from] SpawnError),
    /// Results could not be written.
    #[error(transparent)]
    Results(#[from] ResultsError),
}

/// The world's view of one UAV.
struct Slot {
    id: u32,
    status: AgentStatus,
    cause: Option<String>,
    death_tick: Option<u64>,
    answered: bool,
}

/// Whether the barrier finished or the run was asked to stop.
enum Barrier {
    Complete,
    Interrupted,
}

struct World<'a> {
    mission: &'a Mission,
    opts: &'a WorldOptions,
    config: iceoryx2::config::Config,
    link: WorldLink,
    physics: Physics,
    supervisor: Supervisor,
    slots: Vec<Slot>,
    bodies: Vec<BodyState>,
    inbox: Vec<AgentCommand>,
    recorder: Recorder,
    last_recorded: Option<u64>,
    cost: TickCost,
}

/// Runs `mission` to its end (or to an interruption) and writes the results.
pub fn run(mission: &Mission, opts: &WorldOptions) -> Result<RunReport, WorldError> {
    let started = Instant::now();
    signals::install_termination_handlers().map_err(WorldError::Signals)?;
    let config = ipc::config(&opts.ipc_prefix)?;
    let stale = ipc::cleanup_dead_nodes(&config, ipc::NODE_NAME_PREFIX);
    report_stale(&stale);
    let node = ipc::create_node(&config, &ipc::world_node_name(&opts.run_name))?;
    let ns = RunNamespace::new(&opts.run_name)?;
    let link = WorldLink::create(
        &node,
        &ns,
        ServiceSizes {
            agents: mission.agents.len(),
        },
    )?;

    let mut physics = Physics::new(PhysicsParams {
        gravity_m_s2: mission.gravity_m_s2,
        ..Default::default()
    });
    for agent in &mission.agents {
        physics.add_uav(
            agent.airframe,
            agent.initial_pos_m,
            yaw_from_heading_deg(agent.initial_heading_deg),
        );
    }
    let interval_ticks = ticks_in(mission.sample_interval_s).max(1);
    let mut world = World {
        mission,
        opts,
        config,
        link,
        physics,
        supervisor: Supervisor::new(),
        slots: mission
            .agents
            .iter()
            .map(|a| Slot {
                id: a.id,
                status: AgentStatus::Alive,
                cause: None,
                death_tick: None,
                answered: false,
            })
            .collect(),
        bodies: vec![BodyState::default(); mission.agents.len()],
        inbox: Vec::with_capacity(mission.agents.len() * 2),
        recorder: Recorder::new(mission.agents.len(), interval_ticks),
        last_recorded: None,
        cost: TickCost::default(),
    };
    world.refresh_bodies();
    world.spawn_agents()?;
    let outcome = world.fly(started);
    // Whatever happened, every agent goes and what they left is cleaned.
    world.supervisor.stop_all(EXIT_GRACE);
    ipc::cleanup_dead_nodes(&world.config, ipc::NODE_NAME_PREFIX);
    let (end, ticks, startup_s, wall_s) = outcome?;
    let World {
        recorder,
        slots,
        bodies,
        link,
        cost,
        ..
    } = world;
    drop(link);
    drop(node);

    let agents: Vec<AgentRecord> = slots
        .iter()
        .enumerate()
        .map(|(slot, s)| AgentRecord {
            id: s.id,
            status: s.status,
            cause: s.cause.clone(),
            death_tick: s.death_tick,
            death_time_s: s.death_tick.map(sim_time_s),
            final_position_m: results::rounded(glam::DVec3::from_array(bodies[slot].position_m)),
            distance_flown_m: recorder.distance_m(slot),
        })
        .collect();
    let summary = Summary {
        mission: mission.source.clone(),
        mission_type: mission.mission_type.clone(),
        seed: mission.seed,
        end,
        ticks,
        sim_time_s: sim_time_s(ticks),
        agents_alive: agents
            .iter()
            .filter(|a| a.status == AgentStatus::Alive)
            .count(),
        agents,
    };
    let (world_rss, agent_rss) = peak_rss_bytes();
    let timing = Timing {
        startup_s,
        wall_s,
        ticks,
        per_tick_us: if ticks > 0 {
            wall_s * 1e6 / ticks as f64
        } else {
            0.0
        },
        real_time_factor: if wall_s > 0.0 {
            sim_time_s(ticks) / wall_s
        } else {
            0.0
        },
        per_tick_breakdown_us: cost.per_tick(ticks),
        world_peak_rss_bytes: world_rss,
        agent_peak_rss_bytes: agent_rss,
    };
    if let Some(dir) = &opts.out_dir {
        results::write_all(dir, mission, &summary, &recorder, &timing)?;
    }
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

/// Peak resident memory of this process and of its largest waited-for child, bytes.
fn peak_rss_bytes() -> (u64, u64) {
    let max_rss = |who| {
        // SAFETY: getrusage fills the zeroed struct it is given.
        let mut usage: libc::rusage = unsafe { core::mem::zeroed() };
        if unsafe { libc::getrusage(who, &mut usage) } == 0 {
            (usage.ru_maxrss.max(0) as u64) * 1024
        } else {
            0
        }
    };
    (max_rss(libc::RUSAGE_SELF), max_rss(libc::RUSAGE_CHILDREN))
}

impl World<'_> {
    fn spawn_agents(&mut self) -> Result<(), WorldError> {
        let n = self.mission.agents.len() as u32;
        for (slot, agent) in self.mission.agents.iter().enumerate() {
            let (exe, args) = agent_command(
                &self.opts.uavsim_exe,
                agent.executable.as_deref(),
                &self.opts.run_name,
                agent.id,
            );
            let launch = AgentLaunch {
                run_name: self.opts.run_name.clone(),
                ipc_prefix: self.opts.ipc_prefix.clone(),
                slot: slot as u32,
                agent_count: n,
                seed: self.mission.seed,
                gravity_m_s2: self.mission.gravity_m_s2,
                bare: self.opts.bare,
                agent: agent.clone(),
            };
            self.supervisor.spawn(&exe, &args, &launch)?;
        }
        Ok(())
    }

    /// Startup, then the tick loop. Returns how it ended, ticks stepped, startup and loop
    /// wall times.
    fn fly(&mut self, started: Instant) -> Result<(RunEnd, u64, f64, f64), WorldError> {
        let total_ticks = ticks_in(self.mission.duration_s);
        let mut progress = Progress::new(self.opts.progress, total_ticks);
        let connected = self.wait_until_ready()?;
        let loop_started = Instant::now();
        let startup_s = (loop_started - started).as_secs_f64();
        let mut tick = 0u64;
        let mut interrupted = !connected;
        let end = loop {
            self.refresh_bodies();
            if self.recorder.due(tick) || tick == total_ticks || interrupted {
                self.record(tick);
            }
            let phase = if interrupted {
                RunPhase::Aborted
            } else if tick >= total_ticks {
                RunPhase::Finished
            } else {
                RunPhase::Running
            };
            let t_publish = Instant::now();
            self.publish(tick, phase)?;
            let t_barrier = Instant::now();
            self.cost.state_us += (t_barrier - t_publish).as_secs_f64() * 1e6;
            match phase {
                RunPhase::Aborted => break RunEnd::Interrupted,
                RunPhase::Finished => break RunEnd::Completed,
                RunPhase::Running => {}
            }
            let barrier = self.barrier(tick)?;
            let t_physics = Instant::now();
            self.cost.barrier_us += (t_physics - t_barrier).as_secs_f64() * 1e6;
            if let Barrier::Interrupted = barrier {
                interrupted = true;
                continue;
            }
            if !self.opts.bare {
                self.physics.step();
            }
            self.cost.physics_us += t_physics.elapsed().as_secs_f64() * 1e6;
            tick += 1;
            progress.update(tick, self.alive(), self.slots.len());
        };
        progress.finish();
        Ok((end, tick, startup_s, loop_started.elapsed().as_secs_f64()))
    }

    fn alive(&self) -> usize {
        self.slots
            .iter()
            .filter(|s| s.status == AgentStatus::Alive)
            .count()
    }

    fn publish(&self, tick: u64, phase: RunPhase) -> Result<(), WorldError> {
        let header = StateHeader {
            tick,
            sim_time_s: sim_time_s(tick),
            phase: phase as u32,
            body_count: self.bodies.len() as u32,
        };
        self.link.publish(header, &self.bodies)?;
        Ok(())
    }

    /// Copies the physical state of every live UAV into the published bodies.
    fn refresh_bodies(&mut self) {
        for (slot, body) in self.bodies.iter_mut().enumerate() {
            let status = self.slots[slot].status;
            body.agent_id = self.slots[slot].id;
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

    fn record(&mut self, tick: u64) {
        if self.last_recorded == Some(tick) {
            return;
        }
        self.last_recorded = Some(tick);
        for (slot, s) in self.slots.iter().enumerate() {
            if s.status != AgentStatus::Alive {
                continue;
            }
            if let Some(state) = self.physics.uav_state(slot) {
                self.recorder.row(tick, slot, s.id, s.status, &state);
            }
        }
    }

    /// Waits for every agent's ready message; agents that die or time out are marked.
    /// Returns false when the run was interrupted before it began.
    fn wait_until_ready(&mut self) -> Result<bool, WorldError> {
        let deadline = Instant::now() + Duration::from_secs_f64(self.mission.startup_timeout_s);
        let mut ready = vec![false; self.slots.len()];
        loop {
            self.inbox.clear();
            let inbox = &mut self.inbox;
            self.link.drain(|c| inbox.push(*c))?;
            for c in &self.inbox {
                if c.kind == CommandKind::Ready as u32
                    && let Some(r) = ready.get_mut(c.slot as usize)
                {
                    *r = true;
                }
            }
            let waiting: Vec<usize> = (0..self.slots.len())
                .filter(|&s| self.slots[s].status == AgentStatus::Alive && !ready[s])
                .collect();
            if waiting.is_empty() {
                return Ok(true);
            }
            if signals::termination_signal().is_some() {
                return Ok(false);
            }
            let now = Instant::now();
            if now >= deadline {
                let cause = format!(
                    "did not connect within the start-up timeout of {} s",
                    self.mission.startup_timeout_s
                );
                for slot in waiting {
                    self.supervisor.kill(slot);
                    self.mark_dead(slot, AgentStatus::Hung, cause.clone(), 0);
                }
                return Ok(true);
            }
            if !self.link.wait(REAP_SLICE.min(deadline - now))? {
                self.reap(0, "during start-up: ");
            }
        }
    }

    /// Step 3: collects the command of every live agent for `tick`.
    fn barrier(&mut self, tick: u64) -> Result<Barrier, WorldError> {
        let mut pending = 0;
        for s in &mut self.slots {
            s.answered = s.status != AgentStatus::Alive;
            pending += usize::from(!s.answered);
        }
        let watchdog = Duration::from_secs_f64(self.mission.watchdog_s);
        let deadline = Instant::now() + watchdog;
        loop {
            self.inbox.clear();
            let inbox = &mut self.inbox;
            self.link.drain(|c| inbox.push(*c))?;
            for c in &self.inbox {
                let slot = c.slot as usize;
                let Some(s) = self.slots.get_mut(slot) else {
                    continue;
                };
                if c.kind == CommandKind::Motors as u32 && c.tick == tick && !s.answered {
                    s.answered = true;
                    pending -= 1;
                    self.physics.set_command(slot, c.motors);
                }
            }
            if pending == 0 {
                return Ok(Barrier::Complete);
            }
            if signals::termination_signal().is_some() {
                return Ok(Barrier::Interrupted);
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
                        self.mark_dead(slot, AgentStatus::Hung, cause.clone(), tick);
                    }
                }
                return Ok(Barrier::Complete);
            }
            if !self.link.wait(REAP_SLICE.min(deadline - now))? {
                pending -= self.reap(tick, "");
            }
        }
    }

    /// Marks agents whose process exited as crashed; returns how many of them the barrier
    /// was still waiting for.
    fn reap(&mut self, tick: u64, context: &str) -> usize {
        let mut unanswered = 0;
        for (slot, status) in self.supervisor.reap() {
            if self.slots[slot].status != AgentStatus::Alive {
                continue;
            }
            if !self.slots[slot].answered {
                unanswered += 1;
                self.slots[slot].answered = true;
            }
            self.mark_dead(
                slot,
                AgentStatus::Crashed,
                format!("{context}{}", describe_exit(status)),
                tick,
            );
        }
        unanswered
    }

    fn mark_dead(&mut self, slot: usize, status: AgentStatus, cause: String, tick: u64) {
        let s = &mut self.slots[slot];
        if s.status != AgentStatus::Alive {
            return;
        }
        eprintln!(
            "uavsim: agent {} {} at tick {tick}: {cause}",
            s.id,
            status.as_str()
        );
        s.status = status;
        s.cause = Some(cause);
        s.death_tick = Some(tick);
        self.physics.remove_uav(slot);
        let body = &mut self.bodies[slot];
        body.status = status as u8;
        body.vel_in_world_m_s = [0.0; 3];
        body.rate_in_body_rad_s = [0.0; 3];
        body.motor_thrust_n = [0.0; 4];
        // The dead process's ports would otherwise stay registered until the run ends.
        ipc::cleanup_dead_nodes(&self.config, ipc::NODE_NAME_PREFIX);
    }
}

fn write_body(body: &mut BodyState, s: &UavState) {
    body.position_m = s.position_m.to_array();
    let q = s.world_from_body;
    body.world_from_body_xyzw = [q.x, q.y, q.z, q.w];
    body.vel_in_world_m_s = s.vel_in_world_m_s.to_array();
    body.rate_in_body_rad_s = s.rate_in_body_rad_s.to_array();
    body.motor_thrust_n = s.thrust_n.map(|t| t as f32);
}
