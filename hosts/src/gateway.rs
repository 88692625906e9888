//! The gateway: one process beside the world, started by it, that speaks in the world's run
//! for every agent on another host.
//!
//! Per tick, in the order of docs/protocol.md: woken by the barrier, it takes the state (and
//! the inbox of the tick) and sends it to every relay; each relay answers with the commands
//! of its live agents; the gateway publishes them, each from its slot's own publisher, and
//! arrives at the barrier once for that relay. A relay that leaves, loses the link or misses
//! the watchdog (and a second more) has its agents reported gone with cause `host`; the run
//! goes on. The gateway ends with the run, and when its world dies (SIGTERM from the
//! kernel), which closes the link and so ends every relay.

use crate::link::{self, End, HostKeys};
use crate::message::{Accepted, Down, Join, JoinReply, LINK_VERSION, Up, left};
use model::mission::{GatewayLaunch, HostPlan};
use model::wire::{AgentStatus, LeftCause, RunPhase};
use protocol::gateway_link::GatewayLink;
use protocol::ipc;
use protocol::signals;
use std::sync::mpsc;
use std::time::{Duration, Instant};
use zenoh::Wait as _;

/// How long the gateway waits on the barrier before it looks at the link again.
const BARRIER_SLICE: Duration = Duration::from_millis(10);
/// What a relay has beyond the watchdog to answer a tick: its own watchdog on its agents
/// fires first and it reports them.
const RELAY_GRACE: Duration = Duration::from_secs(1);
/// How long the gateway waits at the end for relays to say their agents are gone.
const BYE_WAIT: Duration = Duration::from_secs(2);

/// Why the gateway stopped.
#[derive(Debug, thiserror::Error)]
pub enum GatewayError {
    /// Its launch, its place in the world's run, the world's services or publishing into
    /// the world failed.
    #[error(transparent)]
    Attach(#[from] protocol::attach::AttachError),
    /// The Zenoh link could not be set up.
    #[error(transparent)]
    Link(#[from] link::LinkError),
    /// A Zenoh port could not be declared.
    #[error("cannot declare {what} on the Zenoh link: {detail}")]
    Declare {
        /// Which.
        what: String,
        /// What Zenoh reported.
        detail: String,
    },
}

protocol::attach_error_conversions!(GatewayError);

/// What reaches the gateway's loop from Zenoh's threads.
enum Event {
    /// A relay asks to join.
    Join(zenoh::query::Query),
    /// A message of the relay of host `usize`.
    Up(usize, Vec<u8>),
    /// The relay of host `usize` is gone (its session closed).
    Gone(usize),
}

/// One host of the run, as the gateway sees it.
struct Host {
    plan: HostPlan,
    keys: HostKeys,
    /// Set once its relay joined.
    down: Option<zenoh::pubsub::Publisher<'static>>,
    /// Why it failed, once it did: its agents are reported gone and it is heard no more.
    failed: Option<String>,
    /// Its agents gone and reported, once it failed.
    reported: bool,
    /// Said goodbye at the end.
    bye: bool,
    /// The tick it owes an answer to.
    owes: Option<u64>,
}

impl Host {
    fn slots(&self) -> impl Iterator<Item = u32> + '_ {
        self.plan.agents.iter().map(|a| a.slot)
    }
}

/// The gateway process: reads its launch description and serves the run to its end.
pub fn run() -> Result<(), GatewayError> {
    let launch: GatewayLaunch = model::mission::read_launch()?;
    let parent = signals::parent_pid();
    let joined = ipc::join_run(
        &launch.ipc_prefix,
        &format!("uavsim-gateway-{}", launch.run_name),
        &launch.run_name,
    )?;
    // The world's death ends the gateway, whose closed link ends every relay.
    if !signals::terminate_with_parent(parent).map_err(ipc::JoinError::Signals)? {
        return Ok(());
    }
    let slots: Vec<u32> = launch
        .hosts
        .iter()
        .flat_map(|h| h.agents.iter().map(|a| a.slot))
        .collect();
    let first = launch.hosts.iter().flat_map(|h| h.agents.first()).next();
    let radio = first.is_some_and(|a| a.radio.enabled);
    let max_uplink_bytes = first.map_or(0, |a| a.radio.max_uplink_bytes());
    let world = GatewayLink::open(
        &joined.node,
        &joined.ns,
        &slots,
        max_uplink_bytes,
        radio,
        &launch.ipc_prefix,
    )?;
    let zenoh_config = launch.zenoh_config.as_deref().map(std::path::Path::new);
    let session = link::open(End::Listen(&launch.listen), zenoh_config)?;
    let (ipc_prefix, run_name) = (launch.ipc_prefix.clone(), launch.run_name.clone());
    let mut gateway = Gateway::new(launch, session, world, parent)?;
    let outcome = gateway.serve();
    gateway.finish();
    drop(gateway);
    if signals::parent_pid() != parent {
        // The world died: with every agent on other hosts nobody else here cleans after it.
        ipc::cleanup_after_world(&joined.config, &ipc_prefix, &run_name);
    }
    ipc::cleanup_dead_nodes(&joined.config, ipc::NODE_NAME_PREFIX);
    outcome
}

/// The gateway while it serves a run.
struct Gateway {
    launch: GatewayLaunch,
    session: zenoh::Session,
    world: GatewayLink,
    hosts: Vec<Host>,
    events: mpsc::Receiver<Event>,
    /// Kept so that their declarations last as long as the gateway.
    _ports: Vec<Box<dyn std::any::Any>>,
    /// The world's process id: another parent means it died.
    parent: u32,
    /// The last state sent on, by tick and phase.
    forwarded: Option<(u64, u32)>,
    /// Set once the final state (finished or aborted) went out.
    ended: bool,
    /// The buffer the states are written into.
    scratch: Vec<u8>,
}

fn declare_error(what: &str, e: impl core::fmt::Display) -> GatewayError {
    GatewayError::Declare {
        what: what.to_string(),
        detail: e.to_string(),
    }
}

impl Gateway {
    fn new(
        launch: GatewayLaunch,
        session: zenoh::Session,
        world: GatewayLink,
        parent: u32,
    ) -> Result<Self, GatewayError> {
        let (tx, events) = mpsc::channel();
        let mut ports: Vec<Box<dyn std::any::Any>> = Vec::new();
        let join_tx = tx.clone();
        let queryable = session
            .declare_queryable(link::JOIN)
            .callback(move |query| {
                let _ = join_tx.send(Event::Join(query));
            })
            .wait()
            .map_err(|e| declare_error("the join queryable", e))?;
        ports.push(Box::new(queryable));
        let token = session
            .liveliness()
            .declare_token(link::gateway_token(&launch.run_name))
            .wait()
            .map_err(|e| declare_error("the gateway's token", e))?;
        ports.push(Box::new(token));
        let mut hosts = Vec::new();
        for (h, plan) in launch.hosts.iter().enumerate() {
            let keys = HostKeys::new(&launch.run_name, &plan.name);
            let up_tx = tx.clone();
            let up = session
                .declare_subscriber(keys.up.clone())
                .callback(move |sample| {
                    let _ = up_tx.send(Event::Up(h, sample.payload().to_bytes().into_owned()));
                })
                .wait()
                .map_err(|e| declare_error(&keys.up, e))?;
            ports.push(Box::new(up));
            let gone_tx = tx.clone();
            let alive = session
                .liveliness()
                .declare_subscriber(keys.relay.clone())
                .callback(move |sample| {
                    if sample.kind() == zenoh::sample::SampleKind::Delete {
                        let _ = gone_tx.send(Event::Gone(h));
                    }
                })
                .wait()
                .map_err(|e| declare_error(&keys.relay, e))?;
            ports.push(Box::new(alive));
            hosts.push(Host {
                plan: plan.clone(),
                keys,
                down: None,
                failed: None,
                reported: false,
                bye: false,
                owes: None,
            });
        }
        log::info!(
            "run {} waits for relays of host(s) {} on {}",
            launch.run_name,
            hosts
                .iter()
                .map(|h| h.plan.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            launch.listen
        );
        Ok(Self {
            launch,
            session,
            world,
            hosts,
            events,
            _ports: ports,
            parent,
            forwarded: None,
            ended: false,
            scratch: Vec::new(),
        })
    }

    /// Until the run ends: joins, states down, answers up.
    fn serve(&mut self) -> Result<(), GatewayError> {
        loop {
            while let Ok(event) = self.events.try_recv() {
                self.handle(event)?;
            }
            if signals::termination_signal().is_some() || signals::parent_pid() != self.parent {
                return Ok(());
            }
            let woken = self.world.wait(BARRIER_SLICE);
            let Some((tick, phase)) = self.forward_state(woken)? else {
                continue;
            };
            let phase = RunPhase::try_from(phase);
            if phase != Ok(RunPhase::Running) {
                if phase.is_ok_and(RunPhase::is_over) {
                    self.ended = true;
                    return Ok(());
                }
                continue;
            }
            self.collect(tick)?;
        }
    }

    /// Sends the newest state on to every relay, once per tick and phase; returns its tick
    /// and phase when it is new. A running state goes only once the barrier has opened for
    /// it (`woken`): the world publishes it before the radio has filled its inboxes, and
    /// opens the barrier after.
    fn forward_state(&mut self, woken: bool) -> Result<Option<(u64, u32)>, GatewayError> {
        let Some(state) = self.world.latest_state()? else {
            return Ok(None);
        };
        let header = *state.user_header();
        let key = (header.tick, header.phase);
        if self.forwarded == Some(key) || (header.phase() == Ok(RunPhase::Running) && !woken) {
            return Ok(None);
        }
        let scratch = &mut self.scratch;
        let with_inbox = self.world.read_inbox(header.tick, |h, payload| {
            Down::encode_state(&header, state.payload(), Some((h, payload)), scratch);
        })?;
        if with_inbox.is_none() {
            Down::encode_state(&header, state.payload(), None, scratch);
        }
        self.forwarded = Some(key);
        let running = header.phase() == Ok(RunPhase::Running);
        for host in &mut self.hosts {
            if host.failed.is_some() {
                continue;
            }
            let alive = host
                .slots()
                .any(|s| body_alive(state.payload(), s as usize));
            if let Some(down) = &host.down {
                // A send that fails is the link failing: its loss is noticed as the relay's.
                let _ = down.put(self.scratch.clone()).wait();
                if running && alive {
                    host.owes = Some(header.tick);
                }
            } else if running && alive {
                // The run started without this relay: its agents never connected and the
                // world marked them hung; if it joins now it is too late.
                host.failed = Some("the run started before its relay joined".to_string());
                host.reported = true;
            }
        }
        Ok(Some(key))
    }

    /// Waits for every relay that owes an answer to `tick`, publishing each batch as it
    /// comes; a relay that does not answer in time fails.
    fn collect(&mut self, tick: u64) -> Result<(), GatewayError> {
        let deadline =
            Instant::now() + Duration::from_secs_f64(self.launch.watchdog_s) + RELAY_GRACE;
        self.report_failed_hosts(tick)?;
        while self.hosts.iter().any(|h| h.owes == Some(tick)) {
            if signals::termination_signal().is_some() {
                return Ok(());
            }
            let now = Instant::now();
            if now >= deadline {
                let why = format!(
                    "its relay did not answer tick {tick} within the watchdog of {} s and {} s more",
                    self.launch.watchdog_s,
                    RELAY_GRACE.as_secs()
                );
                for h in 0..self.hosts.len() {
                    if self.hosts[h].owes == Some(tick) {
                        self.fail_host(h, why.clone());
                    }
                }
                self.report_failed_hosts(tick)?;
                break;
            }
            match self.events.recv_timeout(deadline - now) {
                Ok(event) => self.handle(event)?,
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
            self.report_failed_hosts(tick)?;
        }
        Ok(())
    }

    fn handle(&mut self, event: Event) -> Result<(), GatewayError> {
        match event {
            Event::Join(query) => self.answer_join(&query),
            Event::Up(h, bytes) => self.take_up(h, &bytes)?,
            Event::Gone(h) => {
                if self.hosts[h].down.is_some() && !self.hosts[h].bye {
                    self.fail_host(h, "its relay left the run or lost the link".to_string());
                }
            }
        }
        Ok(())
    }

    /// A message of host `h`'s relay: its commands go into the world, and an answer to the
    /// tick it owes counts once at the barrier.
    fn take_up(&mut self, h: usize, bytes: &[u8]) -> Result<(), GatewayError> {
        if self.hosts[h].failed.is_some() || self.hosts[h].down.is_none() {
            return Ok(());
        }
        let up = match Up::decode(bytes) {
            Ok(up) => up,
            Err(e) => {
                self.fail_host(
                    h,
                    format!("its relay sent a message the gateway cannot read: {e}"),
                );
                return Ok(());
            }
        };
        match up {
            Up::Bye => {
                self.hosts[h].bye = true;
                // Before the run's end a goodbye is a relay that stopped (Ctrl-C, SIGTERM).
                if !self.ended {
                    self.fail_host(h, "its relay stopped before the run ended".to_string());
                }
            }
            Up::Batch { tick, commands } => {
                for (command, payload) in &commands {
                    // A relay speaks only for its own agents.
                    if !self.hosts[h].slots().any(|s| s == command.slot) {
                        continue;
                    }
                    if let Err(e) = self.world.send(command, payload) {
                        self.fail_host(
                            h,
                            format!("its relay sent a command the gateway cannot pass on: {e}"),
                        );
                        return Ok(());
                    }
                }
                match tick {
                    Some(t) if self.hosts[h].owes == Some(t) => {
                        self.hosts[h].owes = None;
                        self.world.arrive();
                    }
                    Some(_) => {}
                    // Start-up: the world looks at the `ready` commands at once.
                    None => self.world.arrive(),
                }
            }
        }
        Ok(())
    }

    /// Host `h` failed: it is heard no more, and told so if it still listens.
    fn fail_host(&mut self, h: usize, why: String) {
        let host = &mut self.hosts[h];
        if host.failed.is_some() {
            return;
        }
        log::info!("host {}: {why}", host.plan.name);
        if let Some(down) = &host.down {
            let _ = down.put(Down::Expelled(why.clone()).encode()).wait();
        }
        host.failed = Some(why);
    }

    /// Reports the agents of every failed host gone at `tick` (once), and wakes the world.
    fn report_failed_hosts(&mut self, tick: u64) -> Result<(), GatewayError> {
        let mut any = false;
        for h in 0..self.hosts.len() {
            let host = &mut self.hosts[h];
            let (Some(why), false) = (&host.failed, host.reported) else {
                continue;
            };
            for slot in host.slots() {
                let (command, payload) = left(tick, slot, LeftCause::Host, why);
                self.world.send(&command, &payload)?;
            }
            host.reported = true;
            host.owes = None;
            any = true;
        }
        if any {
            self.world.arrive();
        }
        Ok(())
    }

    /// Answers a relay's request to join.
    fn answer_join(&mut self, query: &zenoh::query::Query) {
        let reply = match query
            .payload()
            .map(|p| p.to_bytes().into_owned())
            .and_then(|bytes| serde_json::from_slice::<Join>(&bytes).ok())
        {
            Some(join) => self.admit(&join),
            None => JoinReply::Refused("the request to join is not uavsim's".to_string()),
        };
        if let JoinReply::Refused(why) = &reply {
            log::info!("refused a relay: {why}");
        }
        let bytes = serde_json::to_vec(&reply).unwrap_or_default();
        let _ = query.reply(link::JOIN, bytes).wait();
    }

    /// Whether `join` may take its host's place; on success the relay's port is declared.
    fn admit(&mut self, join: &Join) -> JoinReply {
        let launch = &self.launch;
        if join.version != LINK_VERSION {
            return JoinReply::Refused(format!(
                "relay '{}' speaks version {} of the link, this run {LINK_VERSION}: use the same uavsim on every host",
                join.name, join.version
            ));
        }
        if join.little_endian != cfg!(target_endian = "little") {
            return JoinReply::Refused(format!(
                "relay '{}' runs on a host of the other byte order: the samples travel as their bytes",
                join.name
            ));
        }
        if let Some(key) = &launch.key
            && !join.key.as_deref().is_some_and(|k| same_key(k, key))
        {
            return JoinReply::Refused(format!(
                "relay '{}' did not present this run's key (--key-file)",
                join.name
            ));
        }
        if let Some(run) = &join.run
            && *run != launch.run_name
        {
            return JoinReply::Refused(format!(
                "relay '{}' asked for run {run}, but this is run {}",
                join.name, launch.run_name
            ));
        }
        if let Some(digest) = &join.mission_digest
            && *digest != launch.mission_digest
        {
            return JoinReply::Refused(format!(
                "relay '{}' brought a mission other than this run's ({}): the files differ",
                join.name, launch.mission_source
            ));
        }
        let Some(h) = self.hosts.iter().position(|h| h.plan.name == join.name) else {
            let names: Vec<&str> = self.hosts.iter().map(|h| h.plan.name.as_str()).collect();
            return JoinReply::Refused(format!(
                "run {} has no host named '{}' (its hosts: {})",
                launch.run_name,
                join.name,
                names.join(", ")
            ));
        };
        if self.hosts[h].down.is_some() {
            return JoinReply::Refused(format!(
                "a relay named '{}' has joined run {} already",
                join.name, launch.run_name
            ));
        }
        if self.forwarded.is_some() || self.hosts[h].failed.is_some() {
            return JoinReply::Refused(format!(
                "run {} started before relay '{}' joined",
                launch.run_name, join.name
            ));
        }
        let down = match self
            .session
            .declare_publisher(self.hosts[h].keys.down.clone())
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .express(true)
            .wait()
        {
            Ok(p) => p,
            Err(e) => return JoinReply::Refused(format!("the gateway cannot serve it: {e}")),
        };
        self.hosts[h].down = Some(down);
        log::info!(
            "host {} joined run {} with {} agent(s)",
            join.name,
            launch.run_name,
            self.hosts[h].plan.agents.len()
        );
        JoinReply::Accepted(Accepted {
            run_name: launch.run_name.clone(),
            agent_count: launch.agent_count,
            uav_count: launch.uav_count,
            watchdog_s: launch.watchdog_s,
            python: launch.python.clone(),
            agent_memory_limit_mb: launch.agent_memory_limit_mb,
            agents: self.hosts[h].plan.agents.clone(),
        })
    }

    /// The run is over: waits a little for the relays' goodbyes, so that the last state
    /// reaches them before the link closes.
    fn finish(&mut self) {
        let deadline = Instant::now() + BYE_WAIT;
        while self
            .hosts
            .iter()
            .any(|h| h.down.is_some() && h.failed.is_none() && !h.bye)
        {
            let now = Instant::now();
            if now >= deadline || signals::stop_at_once() {
                break;
            }
            match self.events.recv_timeout(deadline - now) {
                Ok(Event::Up(h, bytes)) if Up::decode(&bytes) == Ok(Up::Bye) => {
                    self.hosts[h].bye = true
                }
                Ok(Event::Gone(h)) => self.hosts[h].bye = true,
                Ok(_) => {}
                Err(_) => break,
            }
        }
    }
}

/// True when the body of `slot` is alive in `bodies`.
fn body_alive(bodies: &[model::wire::BodyState], slot: usize) -> bool {
    bodies
        .get(slot)
        .is_some_and(|b| b.status() == AgentStatus::Alive)
}

/// Compares two keys in time that does not depend on where they differ.
fn same_key(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    let mut diff = u8::from(a.len() != b.len());
    for i in 0..a.len().max(b.len()) {
        diff |= a.get(i).copied().unwrap_or(0) ^ b.get(i).copied().unwrap_or(0);
    }
    diff == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_match_only_when_equal() {
        assert!(same_key("s3cret", "s3cret"));
        assert!(!same_key("s3cret", "s3creT"));
        assert!(!same_key("s3cret", "s3cret2"));
        assert!(!same_key("", "x"));
        assert!(same_key("", ""));
    }
}
