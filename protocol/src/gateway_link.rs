//! A host gateway's end of the lockstep: the ports of every agent that flies on another host,
//! held by one process beside the world.
//!
//! The world sees each remote agent as it sees a local one: a publisher of its own on the
//! agent's command group, bound to its slot by its `ready` command. But the barrier counts the
//! gateway once per relay: it publishes every command a relay collected for one tick, then
//! arrives once, and only the last awaited arrival wakes the world.

use crate::lockstep::{
    CommandService, OpenError, StateSample, TransferError, command_publisher, newest_state,
    open_commands, subscribe_state,
};
use crate::radio_link::InboxReader;
use crate::services::{RunNamespace, group_of};
use core::time::Duration;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use model::radio::InboxHeader;
use model::wire::{AgentCommand, BodyState, StateHeader};
use std::collections::BTreeMap;

/// The gateway's ports in the world's run.
pub struct GatewayLink {
    state: Subscriber<ipc::Service, [BodyState], StateHeader>,
    inbox: Option<InboxReader>,
    /// One publisher per remote slot, as each agent would have its own.
    commands: BTreeMap<u32, Publisher<ipc::Service, [u8], AgentCommand>>,
    barrier: crate::barrier::AgentBarrier,
    _services: (crate::lockstep::StateService, Vec<CommandService>),
}

impl GatewayLink {
    /// Opens the services of a running world for the agents in `slots` (whose frames of
    /// one tick take at most `max_uplink_bytes`), its inboxes when the run has a radio, and
    /// joins its tick barrier (under the iceoryx2 `prefix`).
    pub fn open(
        node: &Node<ipc::Service>,
        ns: &RunNamespace,
        slots: &[u32],
        max_uplink_bytes: usize,
        radio: bool,
        prefix: &str,
    ) -> Result<Self, OpenError> {
        let (state_service, state) = subscribe_state(node, ns)?;
        let mut services: BTreeMap<usize, CommandService> = BTreeMap::new();
        let mut commands = BTreeMap::new();
        for &slot in slots {
            let group = group_of(slot as usize);
            let service = match services.entry(group) {
                std::collections::btree_map::Entry::Occupied(e) => e.into_mut(),
                std::collections::btree_map::Entry::Vacant(e) => {
                    e.insert(open_commands(node, ns, group)?)
                }
            };
            commands.insert(slot, command_publisher(service, max_uplink_bytes)?);
        }
        let inbox = if radio {
            Some(InboxReader::open(node, ns)?)
        } else {
            None
        };
        let barrier = crate::barrier::AgentBarrier::open(prefix, ns.run_name())?;
        Ok(Self {
            state,
            inbox,
            commands,
            barrier,
            _services: (state_service, services.into_values().collect()),
        })
    }

    /// Blocks until the world opens a tick not seen yet, or `timeout`; true when woken.
    pub fn wait(&self, timeout: Duration) -> bool {
        self.barrier.wait(timeout)
    }

    /// The newest state received, dropping older ones.
    pub fn latest_state(&self) -> Result<Option<StateSample>, TransferError> {
        newest_state(&self.state)
    }

    /// Hands the whole inbox of `tick` (header and payload) to `f`, when the run has a radio
    /// and the radio published one for `tick`.
    pub fn read_inbox<R>(
        &self,
        tick: u64,
        f: impl FnOnce(&InboxHeader, &[u8]) -> R,
    ) -> Result<Option<R>, TransferError> {
        match &self.inbox {
            Some(inbox) => inbox.read(tick, f),
            None => Ok(None),
        }
    }

    /// Publishes `command` with its frames in the name of its slot, from that slot's own
    /// publisher; false for a slot this gateway does not speak for.
    pub fn send(&self, command: &AgentCommand, payload: &[u8]) -> Result<bool, TransferError> {
        let Some(publisher) = self.commands.get(&command.slot) else {
            return Ok(false);
        };
        let mut sample = publisher.loan_slice_uninit(payload.len())?;
        *sample.user_header_mut() = *command;
        sample.write_from_slice(payload).send()?;
        Ok(true)
    }

    /// Counts one relay's answer at the barrier, once its commands are published.
    pub fn arrive(&self) {
        self.barrier.arrive();
    }
}
