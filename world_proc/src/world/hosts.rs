//! Agents on other hosts: one gateway process beside the world speaks for all of them
//! (`uavsim-host gateway`, docs/hosts.md). Each remote agent has a slot, a publisher and a
//! binding like a local one; the barrier counts each host once. What only a host can say —
//! that an agent's process ended there, that its relay's watchdog fired, that the host
//! itself failed — comes as a `left` command; the world's own judgements (a kill, a broken
//! command) reach the relay as the agent's status in the next state.

use super::{Child, World, WorldError};
use core::time::Duration;
use model::mission::{GatewayLaunch, HostPlan};
use model::outcome::DeathCause;
use model::wire::{AgentStatus, LeftCause};

/// What the world waits for a host beyond the watchdog before it gives up on the gateway:
/// the relay's watchdog fires first (it reports its hung agents), then the gateway's on the
/// relay (it reports the host failed), then this.
pub(super) const HOST_GRACE: Duration = Duration::from_secs(2);

/// The gateway process.
pub(super) struct Gateway {
    /// Its index in the supervisor.
    proc: usize,
    /// The hosts' names, as `Slot::host` indexes them.
    names: Vec<String>,
}

impl World<'_> {
    /// One plan per host of the mission, empty of agents yet.
    pub(super) fn host_plans(&self) -> Vec<HostPlan> {
        self.mission
            .hosts()
            .into_iter()
            .map(|name| HostPlan {
                name: name.to_string(),
                agents: Vec::new(),
            })
            .collect()
    }

    /// Starts the gateway of the agents in `plans`, when the mission places any on another
    /// host.
    pub(super) fn spawn_gateway(&mut self, plans: Vec<HostPlan>) -> Result<(), WorldError> {
        if plans.is_empty() {
            return Ok(());
        }
        let Some(opts) = self.opts.hosts.as_ref() else {
            return Err(WorldError::NoListen(self.mission.hosts().join(", ")));
        };
        let mission = self.mission;
        let launch = GatewayLaunch {
            run_name: self.opts.run_name.clone(),
            agent_memory_limit_mb: mission.agent_memory_limit_mb,
            ipc_prefix: self.opts.ipc_prefix.clone(),
            listen: opts.listen.clone(),
            zenoh_config: opts.zenoh_config.as_ref().map(|p| p.display().to_string()),
            key: opts.key.clone(),
            mission_source: mission.source.clone(),
            mission_digest: opts.mission_digest.clone(),
            watchdog_s: mission.watchdog_s,
            startup_timeout_s: mission.startup_timeout_s,
            python: mission.python.clone(),
            agent_count: self.slots.len() as u32,
            uav_count: self.uav_count as u32,
            hosts: plans,
        };
        let names = launch.hosts.iter().map(|h| h.name.clone()).collect();
        let args = vec![
            "gateway".to_string(),
            "--run".to_string(),
            self.opts.run_name.clone(),
        ];
        let exe = opts.exe.clone();
        let proc = self.start("the host gateway", &exe, &args, &launch, Child::Gateway)?;
        self.gateway = Some(Gateway { proc, names });
        Ok(())
    }

    /// Hosts with a live agent: each answers the barrier once.
    pub(super) fn hosts_alive(&self) -> u32 {
        let Some(gateway) = &self.gateway else {
            return 0;
        };
        (0..gateway.names.len())
            .filter(|&h| {
                self.slots
                    .iter()
                    .any(|s| s.host == Some(h) && s.status == AgentStatus::Alive)
            })
            .count() as u32
    }

    /// A `left` command of the gateway for `slot` at `tick`: the agent is gone as its host
    /// says (`payload`: the cause byte, then the text).
    pub(super) fn host_reported_left(&mut self, slot: usize, payload: &[u8], tick: u64) {
        let host = self.host_name(slot);
        let text = super::inbox::reported_text(payload.get(1..).unwrap_or_default());
        let (status, cause) = match payload.first().and_then(|&b| LeftCause::try_from(b).ok()) {
            Some(LeftCause::Exited) => (AgentStatus::Crashed, DeathCause::Crashed),
            Some(LeftCause::Hung) => (AgentStatus::Hung, DeathCause::Hung),
            Some(LeftCause::Protocol) => (AgentStatus::Crashed, DeathCause::Protocol),
            Some(LeftCause::Memory) => (AgentStatus::Crashed, DeathCause::Memory),
            Some(LeftCause::Host) | None => (AgentStatus::Crashed, DeathCause::Host),
        };
        let detail = format!("on host {host}: {text}");
        self.mark_dead(slot, status, cause, detail, tick, None);
    }

    /// The name of the host `slot` flies on.
    fn host_name(&self, slot: usize) -> String {
        match (&self.gateway, self.slots[slot].host) {
            (Some(g), Some(h)) => g.names.get(h).cloned().unwrap_or_default(),
            _ => String::new(),
        }
    }

    /// The gateway exited: every agent it spoke for is gone with cause `host`. During
    /// start-up that fails the run (it could not listen, say: its message is above).
    pub(super) fn gateway_exited(&mut self, tick: u64, how: &str) -> Option<String> {
        if self.starting {
            return Some(format!("the host gateway exited during start-up ({how})"));
        }
        self.end_remote_agents(tick, &format!("the host gateway ended ({how})"));
        None
    }

    /// The agents on other hosts did not answer `tick` within the watchdog and the grace
    /// after it, and the gateway did not say why: it is killed, and they are gone with
    /// cause `host`.
    pub(super) fn gateway_overdue(&mut self, tick: u64) {
        if let Some(proc) = self.gateway.as_ref().map(|g| g.proc) {
            self.supervisor.kill(proc);
        }
        let why = format!(
            "no answer to tick {tick} through the host gateway within the watchdog of {} s and {} s more; the gateway was killed",
            self.mission.watchdog_s,
            HOST_GRACE.as_secs()
        );
        self.end_remote_agents(tick, &why);
    }

    /// Marks every live agent on another host crashed with cause `host` at `tick`.
    fn end_remote_agents(&mut self, tick: u64, why: &str) {
        for slot in 0..self.slots.len() {
            if self.slots[slot].host.is_some() && self.slots[slot].status == AgentStatus::Alive {
                let detail = format!("on host {}: {why}", self.host_name(slot));
                self.mark_dead(
                    slot,
                    AgentStatus::Crashed,
                    DeathCause::Host,
                    detail,
                    tick,
                    None,
                );
            }
        }
    }
}
