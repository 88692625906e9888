//! The run namespace and every service name, in one place.
//!
//! A run named `hover-1a2b` owns the services `uavsim/hover-1a2b/...`. Two runs never
//! share a service, even under the same iceoryx2 prefix.

use iceoryx2::prelude::ServiceName;

/// How many viewers (or other read-only observers) may subscribe to a run's state at once.
pub const MAX_OBSERVERS: usize = 8;

/// Errors of [`RunNamespace::new`].
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum NamespaceError {
    /// A run name is 1 to 64 characters of letters, digits, `-`, `_` and `.`.
    #[error("invalid run name '{0}': use 1 to 64 letters, digits, '-', '_' or '.'")]
    InvalidRunName(String),
    /// iceoryx2 refused the composed service name.
    #[error("invalid service name '{0}'")]
    InvalidServiceName(String),
}

/// The services of one run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunNamespace {
    run_name: String,
}

impl RunNamespace {
    /// The namespace of the run `run_name`.
    pub fn new(run_name: &str) -> Result<Self, NamespaceError> {
        let valid = !run_name.is_empty()
            && run_name.len() <= 64
            && run_name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
        if !valid {
            return Err(NamespaceError::InvalidRunName(run_name.to_string()));
        }
        Ok(Self {
            run_name: run_name.to_string(),
        })
    }

    /// The run's name.
    pub fn run_name(&self) -> &str {
        &self.run_name
    }

    /// The root every service name of this run starts with.
    pub fn root(&self) -> String {
        format!("uavsim/{}", self.run_name)
    }

    fn service(&self, leaf: &str) -> Result<ServiceName, NamespaceError> {
        let name = format!("{}/{leaf}", self.root());
        ServiceName::new(&name).map_err(|_| NamespaceError::InvalidServiceName(name))
    }

    /// Publish-subscribe `[BodyState]` with `StateHeader`: the world's state every tick.
    pub fn state(&self) -> Result<ServiceName, NamespaceError> {
        self.service("world/state")
    }

    /// Event: the world notifies it once `state(n)` is published, for observers (the agents
    /// wait on the run's tick barrier, `crate::barrier`).
    pub fn tick_event(&self) -> Result<ServiceName, NamespaceError> {
        self.service("world/tick")
    }

    /// Publish-subscribe `AgentCommand`: the answers of the agents of one group
    /// ([`AGENTS_PER_GROUP`]).
    pub fn commands(&self, group: usize) -> Result<ServiceName, NamespaceError> {
        self.service(&format!("agents/commands/{group}"))
    }

    /// Request-response JSON bytes: the control channel (`crate::control`).
    pub fn control(&self) -> Result<ServiceName, NamespaceError> {
        self.service("control")
    }

    /// Event: a control client announces a request (a paused world blocks on it).
    pub fn control_wake(&self) -> Result<ServiceName, NamespaceError> {
        self.service("control/wake")
    }

    /// Event: the world wakes the radio, to route (a new `radio/route` sample) or to see that
    /// the run is over.
    pub fn radio_tick_event(&self) -> Result<ServiceName, NamespaceError> {
        self.service("radio/tick")
    }

    /// Publish-subscribe `[BodyState]` with `StateHeader`: `state(n)` handed to the radio
    /// once every agent answered tick n, to route the frames sent at n with.
    pub fn radio_route(&self) -> Result<ServiceName, NamespaceError> {
        self.service("radio/route")
    }

    /// Event: the radio wakes the world once the frames due at tick n are in the inboxes.
    pub fn radio_done_event(&self) -> Result<ServiceName, NamespaceError> {
        self.service("radio/done")
    }

    /// Publish-subscribe bytes with `UplinkBatchHeader`: every uplink of a tick, handed by
    /// the world to the radio with `radio/route`.
    pub fn radio_uplinks(&self) -> Result<ServiceName, NamespaceError> {
        self.service("radio/uplinks")
    }

    /// Publish-subscribe bytes with `InboxHeader`: every frame due at a tick, per receiver.
    pub fn radio_inbox(&self) -> Result<ServiceName, NamespaceError> {
        self.service("radio/inbox")
    }

    /// Publish-subscribe bytes: the live feed of the run's Foxglove channels
    /// ([`crate::live_feed`]).
    pub fn live_feed(&self) -> Result<ServiceName, NamespaceError> {
        self.service("world/live")
    }

    /// Publish-subscribe `[RadioCounters]` with `RadioStatsHeader`: the radio's counters.
    pub fn radio_stats(&self) -> Result<ServiceName, NamespaceError> {
        self.service("radio/stats")
    }
}

/// Agents per command group: agent slot s publishes on group
/// `s / AGENTS_PER_GROUP`.
///
/// iceoryx2's subscriber looks for a sample by scanning its publishers from the first, so
/// one subscriber taking a sample from each of N publishers checks N²/2 queues: at 100 agents
/// that was 60 µs of every tick in the world alone. Groups of 10 keep it near 5 N.
pub const AGENTS_PER_GROUP: usize = 10;

/// The group of agent `slot` (see [`AGENTS_PER_GROUP`]).
pub fn group_of(slot: usize) -> usize {
    slot / AGENTS_PER_GROUP
}

/// Sizes every service of a run (iceoryx2's defaults are far smaller).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServiceSizes {
    /// Number of agent processes taking part in the barrier (UAVs and the base station).
    pub agents: usize,
    /// Number of UAVs: entries of the world state.
    pub bodies: usize,
}

impl ServiceSizes {
    /// Subscribers of the state: every agent, the radio and the observers.
    pub fn state_subscribers(&self) -> usize {
        self.agents + 1 + MAX_OBSERVERS
    }

    /// Nodes that may open a service: the world, the radio, every agent, the observers, and
    /// slack for tools such as `uavsim ctl`.
    pub fn nodes(&self) -> usize {
        self.agents + MAX_OBSERVERS + 5
    }

    /// Listeners of the tick event: every agent and the observers.
    pub fn tick_listeners(&self) -> usize {
        self.agents + MAX_OBSERVERS
    }

    /// Command groups: at least one.
    pub fn groups(&self) -> usize {
        self.agents.div_ceil(AGENTS_PER_GROUP).max(1)
    }

    /// Publishers of one command group.
    pub fn group_ports(&self) -> usize {
        AGENTS_PER_GROUP.min(self.agents.max(1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_names_are_checked() {
        assert!(RunNamespace::new("hover-1a2b").is_ok());
        assert!(RunNamespace::new("a.b_c-9").is_ok());
        for bad in ["", "a/b", "with space", &"x".repeat(65)] {
            assert_eq!(
                RunNamespace::new(bad),
                Err(NamespaceError::InvalidRunName(bad.to_string()))
            );
        }
    }

    #[test]
    fn services_live_under_the_run_root() {
        let ns = RunNamespace::new("r1").unwrap();
        assert_eq!(ns.state().unwrap().as_str(), "uavsim/r1/world/state");
        assert_eq!(
            ns.commands(3).unwrap().as_str(),
            "uavsim/r1/agents/commands/3"
        );
        assert_eq!(group_of(9), 0);
        assert_eq!(group_of(10), 1);
        let sizes = ServiceSizes {
            agents: 101,
            bodies: 100,
        };
        assert_eq!((sizes.groups(), sizes.group_ports()), (11, 10));
        assert_ne!(
            RunNamespace::new("r2").unwrap().state().unwrap(),
            ns.state().unwrap()
        );
    }
}
