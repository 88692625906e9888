//! The relay: on a host other than the world's, it joins a run through the world's gateway,
//! starts the agents the mission places on its host, and is their world.
//!
//! On its host it creates the run's services under its own iceoryx2 prefix, as the world
//! does, so the agents (the same executables, Rust or Python) cannot tell the difference.
//! Per tick: a state from the gateway is published there (its inbox first), the barrier
//! opened for its live agents, their commands collected and sent back in one batch. An agent
//! whose process ends, or that misses the watchdog (killed), is reported gone; one the world
//! has marked dead (in the state's status) is killed. When the run ends, the link closes or
//! the gateway gives up on it, the agents are told the run is over, and the relay exits
//! within two seconds, leaving nothing in shared memory.

use crate::link::{self, End, HostKeys};
use crate::message::{Accepted, Down, Join, JoinReply, LINK_VERSION, Up, left};
use model::wire::{AgentCommand, AgentStatus, CommandKind, LeftCause, RunPhase, StateHeader};
use protocol::ipc;
use protocol::lockstep::{CommandOrigin, WorldLink};
use protocol::radio_link::InboxPublisher;
use protocol::services::ServiceSizes;
use protocol::signals;
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::{Duration, Instant};
use supervisor::{AgentBounds, Supervisor, agent_command, out_of_memory};
use zenoh::Wait as _;

/// How long agents have to exit on their own once the run is over.
const EXIT_GRACE: Duration = Duration::from_secs(2);
/// How long the relay waits on its agents before it looks for exited processes.
const REAP_SLICE: Duration = Duration::from_millis(10);
/// After the gateway's token went, how long the relay still waits for the world's final
/// state: the token and the states come through different subscribers, whose callbacks
/// need not run in the order the gateway sent them.
const GONE_GRACE: Duration = Duration::from_secs(1);
/// How long a request to join waits for the gateway's answer.
const JOIN_TIMEOUT: Duration = Duration::from_secs(10);

/// What the relay is told on its command line.
#[derive(Debug, Clone)]
pub struct RelayOptions {
    /// The gateway's endpoint.
    pub connect: String,
    /// This host's name in the mission.
    pub name: String,
    /// The run's key, if it has one.
    pub key: Option<String>,
    /// The run it means to join, if it says.
    pub run: Option<String>,
    /// The digest of the mission file it means to fly, if it says.
    pub mission_digest: Option<String>,
    /// A Zenoh configuration file to start from.
    pub zenoh_config: Option<PathBuf>,
    /// `uavsim`, for the built-in behaviours.
    pub uavsim_exe: PathBuf,
}

/// Why the relay stopped.
#[derive(Debug, thiserror::Error)]
pub enum RelayError {
    /// The link could not be opened.
    #[error(transparent)]
    Link(#[from] link::LinkError),
    /// Nobody answered at the endpoint.
    #[error("no run answered at {0} within {1} s: is `uavsim run --listen {0}` running?")]
    NoAnswer(String, u64),
    /// The run refused this relay.
    #[error("the run refused this relay: {0}")]
    Refused(String),
    /// The gateway's answer could not be read.
    #[error("the gateway's answer is not uavsim's: {0}")]
    Answer(String),
    /// A Zenoh port could not be declared.
    #[error("cannot declare {what} on the Zenoh link: {detail}")]
    Declare {
        /// Which.
        what: String,
        /// What Zenoh reported.
        detail: String,
    },
    /// Its place in shared memory could not be taken.
    #[error(transparent)]
    Join(#[from] ipc::JoinError),
    /// The run's services could not be created on this host.
    #[error("{source}{hint}")]
    Create {
        /// What failed.
        source: protocol::lockstep::CreateError,
        /// What to do about it.
        hint: String,
    },
    /// Publishing or collecting failed.
    #[error(transparent)]
    Transfer(#[from] protocol::lockstep::TransferError),
    /// An agent could not be started.
    #[error(transparent)]
    Spawn(#[from] supervisor::SpawnError),
    /// The run went on without this host.
    #[error("run {run}: {why}")]
    Lost {
        /// The run.
        run: String,
        /// What happened.
        why: String,
    },
}

impl RelayError {
    /// True for a refusal at the door (exit code 2: nothing was started).
    pub fn is_refusal(&self) -> bool {
        matches!(self, Self::Refused(_))
    }
}

fn declare_error(what: &str, e: impl core::fmt::Display) -> RelayError {
    RelayError::Declare {
        what: what.to_string(),
        detail: e.to_string(),
    }
}

/// What reaches the relay's loop from Zenoh's threads.
enum Event {
    /// A message of the gateway.
    Down(Vec<u8>),
    /// The gateway is gone.
    Gone,
}

/// How the relay's run ended.
enum RelayEnd {
    /// The world finished or stopped the run (the final state came).
    Over,
    /// The link or the gateway went: why.
    Lost(String),
    /// A termination signal came.
    Interrupted,
}

/// Joins the run at `opts.connect` and flies this host's agents to its end.
pub fn run(opts: &RelayOptions) -> Result<(), RelayError> {
    let session = link::open(End::Connect(&opts.connect), opts.zenoh_config.as_deref())?;
    let accepted = ask_to_join(&session, opts)?;
    let prefix = ipc::prefix_from_env();
    let run = accepted.run_name.clone();
    let joined = ipc::join_run(&prefix, &ipc::world_node_name(&run), &run)?;
    let sizes = ServiceSizes {
        agents: accepted.agent_count as usize,
        bodies: accepted.uav_count as usize,
    };
    let create = |source| RelayError::Create {
        source,
        hint: format!(
            " (under iceoryx2 prefix {prefix}: a relay on the world's own host needs another, UAVSIM_IPC_PREFIX)"
        ),
    };
    let world = WorldLink::create(&joined.node, &joined.ns, sizes, &prefix).map_err(create)?;
    let radio = accepted.agents.first().is_some_and(|a| a.radio.enabled);
    let inbox = if radio {
        Some(InboxPublisher::create(&joined.node, &joined.ns, sizes).map_err(create)?)
    } else {
        None
    };
    let mut relay = Relay::new(
        opts,
        accepted,
        session,
        world,
        inbox,
        &prefix,
        &joined.config,
    )?;
    let outcome = relay.fly();
    relay.finish(&outcome);
    drop(relay);
    ipc::cleanup_dead_nodes(&joined.config, ipc::NODE_NAME_PREFIX);
    match outcome? {
        RelayEnd::Over | RelayEnd::Interrupted => Ok(()),
        RelayEnd::Lost(why) => Err(RelayError::Lost { run, why }),
    }
}

/// Asks the gateway at the endpoint to take this host into its run.
fn ask_to_join(session: &zenoh::Session, opts: &RelayOptions) -> Result<Accepted, RelayError> {
    let join = Join {
        version: LINK_VERSION,
        name: opts.name.clone(),
        key: opts.key.clone(),
        run: opts.run.clone(),
        mission_digest: opts.mission_digest.clone(),
        little_endian: cfg!(target_endian = "little"),
    };
    let payload = serde_json::to_vec(&join).map_err(|e| RelayError::Answer(e.to_string()))?;
    let deadline = Instant::now() + JOIN_TIMEOUT;
    // The session may connect a moment after it opens: ask again until someone answers.
    while Instant::now() < deadline {
        let replies = session
            .get(link::JOIN)
            .payload(payload.clone())
            .timeout(Duration::from_secs(2))
            .wait()
            .map_err(|e| declare_error("the request to join", e))?;
        if let Ok(reply) = replies.recv() {
            let sample = reply
                .result()
                .map_err(|e| RelayError::Answer(format!("{:?}", e.payload().to_bytes())))?;
            let bytes = sample.payload().to_bytes();
            return match serde_json::from_slice::<JoinReply>(&bytes) {
                Ok(JoinReply::Accepted(a)) => Ok(a),
                Ok(JoinReply::Refused(why)) => Err(RelayError::Refused(why)),
                Err(e) => Err(RelayError::Answer(e.to_string())),
            };
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    Err(RelayError::NoAnswer(
        opts.connect.clone(),
        JOIN_TIMEOUT.as_secs(),
    ))
}

/// One agent of this host.
struct Agent {
    slot: u32,
    /// Its index in the supervisor.
    proc: usize,
    /// The publisher of its `ready`: the only one heard in its name.
    publisher: Option<CommandOrigin>,
    /// False once it left (ended, killed, or dead in the world).
    alive: bool,
    /// Its answer to the tick being collected.
    answered: bool,
}

/// The relay while it flies its agents.
struct Relay {
    run: String,
    /// The iceoryx2 configuration of this host's run, for dead-node cleanup.
    config: iceoryx2::config::Config,
    watchdog: Duration,
    world: WorldLink,
    inbox: Option<InboxPublisher>,
    supervisor: Supervisor,
    agents: Vec<Agent>,
    events: mpsc::Receiver<Event>,
    up: zenoh::pubsub::Publisher<'static>,
    _ports: Vec<Box<dyn std::any::Any>>,
    _session: zenoh::Session,
    /// The commands of the batch being built, with their payloads.
    batch: Vec<(AgentCommand, Vec<u8>)>,
    /// The last state published, for the final one.
    last: Option<(StateHeader, Vec<model::wire::BodyState>)>,
}

impl Relay {
    fn new(
        opts: &RelayOptions,
        accepted: Accepted,
        session: zenoh::Session,
        world: WorldLink,
        inbox: Option<InboxPublisher>,
        prefix: &str,
        config: &iceoryx2::config::Config,
    ) -> Result<Self, RelayError> {
        let keys = HostKeys::new(&accepted.run_name, &opts.name);
        let (tx, events) = mpsc::channel();
        let mut ports: Vec<Box<dyn std::any::Any>> = Vec::new();
        let down_tx = tx.clone();
        let down = session
            .declare_subscriber(keys.down.clone())
            .callback(move |sample| {
                let _ = down_tx.send(Event::Down(sample.payload().to_bytes().into_owned()));
            })
            .wait()
            .map_err(|e| declare_error(&keys.down, e))?;
        ports.push(Box::new(down));
        let gone = session
            .liveliness()
            .declare_subscriber(link::gateway_token(&accepted.run_name))
            .callback(move |sample| {
                if sample.kind() == zenoh::sample::SampleKind::Delete {
                    let _ = tx.send(Event::Gone);
                }
            })
            .wait()
            .map_err(|e| declare_error("the gateway's token", e))?;
        ports.push(Box::new(gone));
        let token = session
            .liveliness()
            .declare_token(keys.relay.clone())
            .wait()
            .map_err(|e| declare_error(&keys.relay, e))?;
        ports.push(Box::new(token));
        let up = session
            .declare_publisher(keys.up.clone())
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .express(true)
            .wait()
            .map_err(|e| declare_error(&keys.up, e))?;
        let python = supervisor::interpreter_from(accepted.python.as_deref());
        let mut supervisor = Supervisor::new();
        let mut agents = Vec::new();
        for mut launch in accepted.agents {
            launch.ipc_prefix = prefix.to_string();
            let (exe, args) = agent_command(
                &opts.uavsim_exe,
                launch.agent.executable.as_deref(),
                &python,
                &accepted.run_name,
                launch.agent.id,
            );
            let who = format!("agent {}", launch.agent.id);
            let bounds = AgentBounds::of_limit_mb(accepted.agent_memory_limit_mb);
            let proc = supervisor.spawn(&who, &exe, &args, &launch, Some(bounds))?;
            agents.push(Agent {
                slot: launch.slot,
                proc,
                publisher: None,
                alive: true,
                answered: false,
            });
        }
        log::info!(
            "host {} flies {} agent(s) of run {}",
            opts.name,
            agents.len(),
            accepted.run_name
        );
        Ok(Self {
            run: accepted.run_name,
            config: config.clone(),
            watchdog: Duration::from_secs_f64(accepted.watchdog_s),
            world,
            inbox,
            supervisor,
            agents,
            events,
            up,
            _ports: ports,
            _session: session,
            batch: Vec::new(),
            last: None,
        })
    }

    /// Start-up and the ticks, until the run ends for this host.
    fn fly(&mut self) -> Result<RelayEnd, RelayError> {
        loop {
            if signals::termination_signal().is_some() {
                return Ok(RelayEnd::Interrupted);
            }
            // Before the first state: `ready` commands go up as they come.
            self.take_commands(None);
            self.reap(0);
            if !self.batch.is_empty() {
                self.send_batch(None);
            }
            let event = match self.events.recv_timeout(REAP_SLICE) {
                Ok(event) => event,
                Err(mpsc::RecvTimeoutError::Timeout) => continue,
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Ok(RelayEnd::Lost("the link closed".to_string()));
                }
            };
            match self.on_event(event)? {
                Some(end) => return Ok(end),
                None => return self.ticks(),
            }
        }
    }

    /// The ticks, after the first state came.
    fn ticks(&mut self) -> Result<RelayEnd, RelayError> {
        loop {
            if signals::termination_signal().is_some() {
                return Ok(RelayEnd::Interrupted);
            }
            let event = match self.events.recv_timeout(Duration::from_millis(100)) {
                Ok(event) => event,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    self.reap_quietly();
                    continue;
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Ok(RelayEnd::Lost("the link closed".to_string()));
                }
            };
            if let Some(end) = self.on_event(event)? {
                return Ok(end);
            }
        }
    }

    /// One message of the gateway; `Some` when it ends the run here.
    fn on_event(&mut self, event: Event) -> Result<Option<RelayEnd>, RelayError> {
        let bytes = match event {
            Event::Gone => return self.after_gateway_gone().map(Some),
            Event::Down(bytes) => bytes,
        };
        match Down::decode(&bytes) {
            Err(e) => Ok(Some(RelayEnd::Lost(format!(
                "the gateway sent a message the relay cannot read: {e}"
            )))),
            Ok(Down::Expelled(why)) => Ok(Some(RelayEnd::Lost(format!(
                "the world's gateway gave up on this host: {why}"
            )))),
            Ok(Down::State {
                header,
                bodies,
                inbox,
            }) => self.on_state(header, bodies, inbox),
        }
    }

    /// The gateway's token went: the run ended well if the world's final state still comes
    /// within [`GONE_GRACE`]; else the link or the world is lost.
    fn after_gateway_gone(&mut self) -> Result<RelayEnd, RelayError> {
        let deadline = Instant::now() + GONE_GRACE;
        while let Some(left) = deadline.checked_duration_since(Instant::now()) {
            let Ok(event) = self.events.recv_timeout(left) else {
                break;
            };
            let Event::Down(bytes) = event else {
                continue;
            };
            if let Ok(Down::State {
                header,
                bodies,
                inbox,
            }) = Down::decode(&bytes)
                && header.phase().is_ok_and(RunPhase::is_over)
            {
                return Ok(self
                    .on_state(header, bodies, inbox)?
                    .unwrap_or(RelayEnd::Over));
            }
        }
        Ok(RelayEnd::Lost(
            "the world's gateway went away (the world ended or the link broke)".to_string(),
        ))
    }

    /// A state of the world: published here, and for a running tick the agents' answers
    /// collected and sent back.
    fn on_state(
        &mut self,
        header: StateHeader,
        bodies: Vec<model::wire::BodyState>,
        inbox: Option<(model::radio::InboxHeader, Vec<u8>)>,
    ) -> Result<Option<RelayEnd>, RelayError> {
        self.end_dead_agents(&bodies);
        if let (Some(publisher), Some((h, payload))) = (&self.inbox, &inbox) {
            publisher.publish(*h, payload)?;
        }
        self.world.publish(header, &bodies)?;
        let running = header.phase() == Ok(RunPhase::Running);
        let over = header.phase().is_ok_and(RunPhase::is_over);
        self.last = Some((header, bodies));
        if !running {
            self.world.wake_agents(self.live_count())?;
            return Ok(over.then_some(RelayEnd::Over));
        }
        self.collect(header.tick)?;
        if signals::termination_signal().is_some() {
            // Stopped mid-tick: no partial answer; the goodbye tells the gateway.
            return Ok(Some(RelayEnd::Interrupted));
        }
        self.send_batch(Some(header.tick));
        Ok(None)
    }

    /// Kills the agents the world no longer counts alive (it killed them, or they died).
    fn end_dead_agents(&mut self, bodies: &[model::wire::BodyState]) {
        let mut killed = false;
        for a in &mut self.agents {
            let dead_there = bodies
                .get(a.slot as usize)
                .is_some_and(|b| b.status() != AgentStatus::Alive);
            if a.alive && dead_there {
                a.alive = false;
                self.supervisor.kill(a.proc);
                killed = true;
            }
        }
        if killed {
            ipc::cleanup_dead_nodes(&self.config, ipc::NODE_NAME_PREFIX);
        }
    }

    fn live_count(&self) -> u32 {
        self.agents.iter().filter(|a| a.alive).count() as u32
    }

    /// Opens `tick` on this host's barrier and waits for every live agent's answer; those
    /// that exit are reported gone, those that miss the watchdog killed and reported hung.
    fn collect(&mut self, tick: u64) -> Result<(), RelayError> {
        for a in &mut self.agents {
            a.answered = !a.alive;
        }
        self.world.wake_agents(self.live_count())?;
        let deadline = Instant::now() + self.watchdog;
        loop {
            self.take_commands(Some(tick));
            self.reap(tick);
            if self.agents.iter().all(|a| a.answered) {
                return Ok(());
            }
            if signals::termination_signal().is_some() {
                return Ok(());
            }
            let now = Instant::now();
            if now >= deadline {
                self.kill_unanswered(tick);
                return Ok(());
            }
            self.world.expect(self.live_count());
            self.world.wait(REAP_SLICE.min(deadline - now))?;
        }
    }

    /// Takes the commands of this host's agents into the batch: `ready` (binding the slot
    /// to its publisher) before the first state, the answers to `tick` after.
    fn take_commands(&mut self, tick: Option<u64>) {
        let agents = &mut self.agents;
        let batch = &mut self.batch;
        let mut impostors = Vec::new();
        let _ = self.world.drain(|origin, c, payload| {
            // One publisher speaks for one slot, as beside the world.
            let taken = agents.iter().any(|a| a.publisher == Some(origin));
            let Some(a) = agents.iter_mut().find(|a| a.slot == c.slot) else {
                return;
            };
            if c.kind() == Ok(CommandKind::Ready)
                && a.publisher.is_none()
                && !taken
                && tick.is_none()
            {
                a.publisher = Some(origin);
            }
            if a.publisher != Some(origin) || !a.alive {
                return;
            }
            if c.kind() == Ok(CommandKind::Left) {
                // Only the gateway may say that an agent left; an agent that does broke the
                // protocol, as it would beside the world.
                impostors.push(a.slot);
                return;
            }
            let wanted = match tick {
                None => c.kind() == Ok(CommandKind::Ready),
                Some(t) => c.tick == t && !a.answered && c.kind() != Ok(CommandKind::Ready),
            };
            if wanted {
                a.answered = true;
                batch.push((*c, payload.to_vec()));
            }
        });
        for slot in impostors {
            self.end_impostor(slot, tick.unwrap_or(0));
        }
    }

    /// The agent in `slot` sent a host's report: killed, and reported as the world would
    /// judge it.
    fn end_impostor(&mut self, slot: u32, tick: u64) {
        let Some(a) = self.agents.iter_mut().find(|a| a.slot == slot && a.alive) else {
            return;
        };
        a.alive = false;
        a.answered = true;
        self.supervisor.kill(a.proc);
        let text = format!(
            "sent a host's report (a Left command) in tick {tick}, which only the gateway of an agent on another host may"
        );
        self.batch
            .push(left(tick, slot, LeftCause::Protocol, &text));
        ipc::cleanup_dead_nodes(&self.config, ipc::NODE_NAME_PREFIX);
    }

    /// Agents whose process ended since the last look: reported gone at `tick`.
    fn reap(&mut self, tick: u64) {
        for (proc, status) in self.supervisor.reap() {
            if let Some(a) = self.agents.iter_mut().find(|a| a.proc == proc && a.alive) {
                a.alive = false;
                a.answered = true;
                let text = self.supervisor.describe_end(proc, status);
                let cause = if out_of_memory(status) {
                    LeftCause::Memory
                } else {
                    LeftCause::Exited
                };
                self.batch.push(left(tick, a.slot, cause, &text));
            }
        }
    }

    /// Between ticks: an agent that ended is reported with the next answer.
    fn reap_quietly(&mut self) {
        let tick = self.last.as_ref().map_or(0, |(h, _)| h.tick);
        self.reap(tick);
    }

    /// The watchdog fired at `tick`: agents that did not answer are killed and reported hung.
    fn kill_unanswered(&mut self, tick: u64) {
        let text = format!(
            "no answer to tick {tick} within the watchdog of {} s; killed by its relay",
            self.watchdog.as_secs_f64()
        );
        for a in &mut self.agents {
            if !a.answered {
                a.alive = false;
                a.answered = true;
                self.supervisor.kill(a.proc);
                self.batch.push(left(tick, a.slot, LeftCause::Hung, &text));
            }
        }
        ipc::cleanup_dead_nodes(&self.config, ipc::NODE_NAME_PREFIX);
    }

    /// Sends the batch (the answer to `tick`, if given) and starts the next.
    fn send_batch(&mut self, tick: Option<u64>) {
        let up = Up::Batch {
            tick,
            commands: std::mem::take(&mut self.batch),
        };
        // A failed send is the link failing; the gateway's token says so soon.
        let _ = self.up.put(up.encode()).wait();
    }

    /// The end: the agents learn that the run is over (with the world's last state, or an
    /// aborted one when the world is gone), get two seconds to exit, and the gateway a
    /// goodbye.
    fn finish(&mut self, outcome: &Result<RelayEnd, RelayError>) {
        let over = matches!(outcome, Ok(RelayEnd::Over));
        if !over && let Some((mut header, bodies)) = self.last.take() {
            header.phase = RunPhase::Aborted.into();
            let _ = self.world.publish(header, &bodies);
            let _ = self.world.wake_agents(self.live_count());
        }
        if let Ok(RelayEnd::Lost(why)) = outcome {
            log::info!("run {}: {why}; its agents here stop", self.run);
        }
        self.supervisor.stop_all(EXIT_GRACE);
        // A partial answer would count as the host's: the goodbye alone tells the gateway,
        // which reports the agents still alive there gone unless the run has ended.
        self.batch.clear();
        let _ = self.up.put(Up::Bye.encode()).wait();
    }
}
