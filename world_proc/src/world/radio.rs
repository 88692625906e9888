//! The radio hand-off part of the world: the radio process's index among the children, the
//! world's end of its services, the uplinks taken this tick, whether the radio is routing for
//! a tick and when frames are next due, its counters as it last published them, and how often
//! it was woken. The world hands it the state; it decides whether waking the radio would
//! change anything.

use super::WorldError;
use model::radio::{RadioCounters, UplinkHeader};
use model::wire::{BodyState, StateHeader};
use protocol::radio_link::WorldRadioLink;
use std::time::Duration;

/// Ticks the radio was woken for, and ticks it was left asleep.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct RadioWakes {
    pub(super) ticks_woken: u64,
    pub(super) ticks_asleep: u64,
}

/// The radio process and the world's end of its services.
pub(super) struct RadioProc {
    link: WorldRadioLink,
    /// Its index in the supervisor.
    proc: usize,
    /// True when some agent sent an uplink this tick: the radio has frames to route.
    uplink_pending: bool,
    /// The uplinks taken this tick, for the radio: each header, and where its frames lie in
    /// the inbox's bytes (they are copied once, into the radio's batch).
    uplinks: Vec<(UplinkHeader, core::ops::Range<usize>)>,
    /// The tick whose inboxes the radio is filling, when it was handed a state.
    routing_for: Option<u64>,
    /// The next tick with frames due, as the radio last said.
    next_due_tick: u64,
    wakes: RadioWakes,
    counters: Vec<RadioCounters>,
    /// Under `logDistance`: every agent's counters on the short-range channel, then on the
    /// long-range one; empty otherwise.
    channels: Vec<RadioCounters>,
}

impl RadioProc {
    /// The radio started as child `proc`, reached through `link`, with counters for `agents`.
    pub(super) fn new(link: WorldRadioLink, proc: usize, agents: usize) -> Self {
        Self {
            link,
            proc,
            uplink_pending: false,
            uplinks: Vec::new(),
            routing_for: None,
            next_due_tick: u64::MAX,
            wakes: RadioWakes::default(),
            counters: vec![RadioCounters::default(); agents],
            channels: Vec::new(),
        }
    }

    /// Its index among the world's children.
    pub(super) fn proc(&self) -> usize {
        self.proc
    }

    /// Every agent's counters, as the radio last published them.
    pub(super) fn counters(&self) -> &[RadioCounters] {
        &self.counters
    }

    /// Every agent's counters on the short-range and on the long-range channel, when the
    /// radio counts them apart (`logDistance`).
    pub(super) fn channel_counters(&self) -> Option<(&[RadioCounters], &[RadioCounters])> {
        if self.channels.is_empty() {
            return None;
        }
        Some(self.channels.split_at(self.channels.len() / 2))
    }

    /// How often it was woken, and left asleep.
    pub(super) fn wakes(&self) -> RadioWakes {
        self.wakes
    }

    /// True while it fills the inboxes of `tick` (it was handed the state before).
    pub(super) fn routing_for(&self, tick: u64) -> bool {
        self.routing_for == Some(tick)
    }

    /// Step 2's question: does the world wait for the radio at `tick`? Counts the answer.
    pub(super) fn woken_for(&mut self, tick: u64) -> bool {
        let woken = self.routing_for(tick);
        if woken {
            self.wakes.ticks_woken += 1;
        } else {
            self.wakes.ticks_asleep += 1;
        }
        woken
    }

    /// An agent may have sent frames it did not live to report: the radio routes this tick.
    pub(super) fn note_frames_may_wait(&mut self) {
        self.uplink_pending = true;
    }

    /// Takes an agent's uplink of this tick: its frames lie at `frames` in the inbox's bytes.
    pub(super) fn add_uplink(&mut self, uplink: UplinkHeader, frames: core::ops::Range<usize>) {
        self.uplink_pending = true;
        self.uplinks.push((uplink, frames));
    }

    /// Step 4: hands `state` (of its tick) and this tick's uplinks (their frames in
    /// `frames`) to the radio when that changes something: frames were sent, or some are
    /// due by `next`, the next barrier, which is not past the run's `total_ticks`. Nobody
    /// reads the inboxes of the last tick, so they are never filled.
    pub(super) fn hand_over(
        &mut self,
        state: StateHeader,
        bodies: &[BodyState],
        frames: &[u8],
        next: u64,
        total_ticks: u64,
    ) -> Result<(), WorldError> {
        let wake = next < total_ticks && (self.uplink_pending || self.next_due_tick <= next);
        let routed = if wake {
            self.routing_for = Some(next);
            self.link.route(state, bodies, &self.uplinks, frames)
        } else {
            Ok(())
        };
        // Handed over or not, the ranges are of this tick's frames alone.
        self.uplink_pending = false;
        self.uplinks.clear();
        Ok(routed?)
    }

    /// True when the radio's latest stats are those of `tick`; then keeps its counters and
    /// its next due tick.
    pub(super) fn answered(&mut self, tick: u64) -> Result<bool, WorldError> {
        let Some(stats) = self.link.latest_stats()? else {
            return Ok(false);
        };
        let header = *stats.user_header();
        if header.tick != tick {
            return Ok(false);
        }
        self.next_due_tick = header.next_due_tick;
        // The totals, then each channel counted apart; a sample shorter than its header says
        // (the radio writes both: a bug) keeps what it holds.
        let payload = stats.payload();
        let agents = (header.agent_count as usize).min(payload.len());
        self.counters.clear();
        self.counters.extend_from_slice(&payload[..agents]);
        self.channels.clear();
        if header.channel_count == 2 && payload.len() >= 3 * agents {
            self.channels
                .extend_from_slice(&payload[agents..3 * agents]);
        }
        Ok(true)
    }

    /// True when the radio's stats say it is connected.
    pub(super) fn connected(&self) -> Result<bool, WorldError> {
        Ok(self.link.latest_stats()?.is_some_and(|stats| {
            stats.user_header().tick == protocol::radio_link::RADIO_READY_TICK
        }))
    }

    /// Waits up to `timeout` for the radio's signal; true when it came.
    pub(super) fn wait(&self, timeout: Duration) -> Result<bool, WorldError> {
        Ok(self.link.wait(timeout)?)
    }

    /// Wakes the radio without a state to route: it looks at the newest state's phase.
    pub(super) fn wake(&self) -> Result<(), WorldError> {
        Ok(self.link.wake_radio()?)
    }
}
