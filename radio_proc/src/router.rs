//! The channel model, apart from any process: frames in, deliveries and counters out.
//!
//! To fill the inboxes of tick `now` the router takes the frames sent at earlier ticks (in
//! practice at `now − 1`) and routes them with the world view it is given — the radio process
//! gives it `state(now − 1)`, where everyone was when the frames left — in a fixed order: sent
//! tick, sender slot, the sender's sequence. It draws losses from its seeded stream and files
//! each delivery under its due tick, `sent + latency` (latency in whole ticks, at least one).
//! Then it hands out every delivery due at `now` whose receiver is alive in that view.

use protocol::mission::RadioParams;
use protocol::radio::{
    Channel, Destination, InboxBuilder, InboxHeader, RadioCounters, UplinkHeader, decode_uplink,
};
use protocol::rng::Rng;
use std::collections::{BTreeMap, HashMap};

/// One agent's frames of one tick, as the world's batch handed them over.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Uplink {
    /// Who sent them, when, and the sender's counters.
    pub header: UplinkHeader,
    /// The encoded frames.
    pub payload: Vec<u8>,
}

/// What the router needs of the state it routes with.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WorldView {
    /// Position of every UAV by slot, m.
    pub positions_m: Vec<[f64; 3]>,
    /// Whether each UAV is alive, by slot.
    pub alive: Vec<bool>,
    /// Whether the base station is alive.
    pub base_alive: bool,
}

#[derive(Debug, Clone)]
struct StoredFrame {
    from_slot: usize,
    from_id: u32,
    channel: Channel,
    broadcast: bool,
    sent_tick: u64,
    seq: u32,
    /// Where its bytes sit in the bucket's arena.
    bytes: core::ops::Range<usize>,
    /// Where its receivers sit in the bucket's list of receivers.
    receivers: core::ops::Range<usize>,
}

/// Everything due at one tick: frames, and their bytes and receivers each in one arena (a
/// broadcast to 99 UAVs is one frame and 99 slots, not 99 entries).
#[derive(Debug, Default)]
struct Bucket {
    frames: Vec<StoredFrame>,
    bytes: Vec<u8>,
    /// Receiver slots, frame after frame.
    receivers: Vec<u32>,
}

/// The channel model of a run.
pub struct Router {
    params: RadioParams,
    short_latency_ticks: u64,
    long_latency_ticks: u64,
    uav_ids: Vec<u32>,
    slot_of_id: HashMap<u32, usize>,
    base: Option<(u32, [f64; 3])>,
    rng: Rng,
    counters: Vec<RadioCounters>,
    due: BTreeMap<u64, Bucket>,
    inbox: InboxBuilder,
    /// Scratch list of one frame's receivers, kept to save an allocation per frame.
    receivers: Vec<usize>,
}

/// Squared distance, m²: compared with the squared range, no square root per pair.
fn distance2_m2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// A loss draw. A probability of exactly 0 or 1 needs no draw; the stream then stays
/// untouched, which is as deterministic since the probability is fixed for the run.
fn lost(rng: &mut Rng, p: f64) -> bool {
    if p <= 0.0 {
        false
    } else if p >= 1.0 {
        true
    } else {
        rng.chance(p)
    }
}

impl Router {
    /// A router for UAVs with `uav_ids` (by slot) and an optional base station (id,
    /// position), drawing from the radio's stream of `seed`.
    pub fn new(
        params: RadioParams,
        seed: u64,
        uav_ids: Vec<u32>,
        base: Option<(u32, [f64; 3])>,
    ) -> Self {
        let slot_of_id = uav_ids
            .iter()
            .enumerate()
            .map(|(slot, id)| (*id, slot))
            .collect();
        let agents = uav_ids.len() + usize::from(base.is_some());
        Self {
            short_latency_ticks: RadioParams::latency_ticks(params.short_latency_s),
            long_latency_ticks: RadioParams::latency_ticks(params.long_latency_s),
            params,
            uav_ids,
            slot_of_id,
            base,
            rng: Rng::for_stream(seed, protocol::rng::stream::RADIO),
            counters: vec![RadioCounters::default(); agents],
            due: BTreeMap::new(),
            inbox: InboxBuilder::default(),
            receivers: Vec::new(),
        }
    }

    /// The earliest tick with a delivery due; `u64::MAX` when none is.
    pub fn next_due_tick(&self) -> u64 {
        self.due.keys().next().copied().unwrap_or(u64::MAX)
    }

    /// Counters of every agent by slot (UAVs, then the base station).
    pub fn counters(&self) -> &[RadioCounters] {
        &self.counters
    }

    fn base_slot(&self) -> usize {
        self.uav_ids.len()
    }

    fn file(&mut self, due: u64, mut frame: StoredFrame, bytes: &[u8], receivers: &[usize]) {
        let bucket = self.due.entry(due).or_default();
        frame.bytes = bucket.bytes.len()..bucket.bytes.len() + bytes.len();
        bucket.bytes.extend_from_slice(bytes);
        frame.receivers = bucket.receivers.len()..bucket.receivers.len() + receivers.len();
        bucket.receivers.extend(receivers.iter().map(|r| *r as u32));
        bucket.frames.push(frame);
    }

    /// Routes `uplinks` with `world`, then returns the inbox of every frame due at `now`
    /// (`None` when nothing is due). `uplinks` is left empty.
    pub fn step(
        &mut self,
        now: u64,
        world: &WorldView,
        uplinks: &mut Vec<Uplink>,
    ) -> Option<(InboxHeader, &[u8])> {
        uplinks.sort_by_key(|u| (u.header.tick, u.header.slot));
        for uplink in uplinks.drain(..) {
            self.route(now, world, &uplink);
        }
        self.deliver(now, world)
    }

    fn route(&mut self, now: u64, world: &WorldView, uplink: &Uplink) {
        let slot = uplink.header.slot as usize;
        let Some(counters) = self.counters.get_mut(slot) else {
            return;
        };
        // The sender's own counters are cumulative; take the newest.
        counters.refused_over_size = counters
            .refused_over_size
            .max(u64::from(uplink.header.refused_oversize));
        counters.refused_over_rate = counters
            .refused_over_rate
            .max(u64::from(uplink.header.refused_rate));
        counters.received_malformed = counters
            .received_malformed
            .max(u64::from(uplink.header.malformed));
        let frames = match decode_uplink(&uplink.payload, uplink.header.frame_count) {
            Ok(frames) if uplink.header.tick < now => frames,
            _ => {
                counters.rejected_malformed_uplink += u64::from(uplink.header.frame_count.max(1));
                return;
            }
        };
        let from_base = slot == self.base_slot() && self.base.is_some();
        let (from_id, from_pos) = if from_base {
            let Some((id, pos)) = self.base else { return };
            (id, pos)
        } else {
            let Some(pos) = world.positions_m.get(slot) else {
                return;
            };
            (self.uav_ids[slot], *pos)
        };
        let sent_tick = uplink.header.tick;
        let range2 = self.params.short_range_m * self.params.short_range_m;
        let mut receivers = std::mem::take(&mut self.receivers);
        for frame in frames {
            // The base station talks only on the long-range link.
            let channel = if from_base {
                Channel::LongRange
            } else {
                frame.destination.channel()
            };
            if frame.bytes.len() > self.params.max_frame_bytes as usize {
                self.counters[slot].rejected_malformed_uplink += 1;
                continue;
            }
            let valid = match frame.destination {
                Destination::Uav(_) => true,
                Destination::Broadcast | Destination::BaseStation => !from_base,
                Destination::AllUavs => from_base,
            };
            if !valid {
                self.counters[slot].rejected_malformed_uplink += 1;
                continue;
            }
            self.counters[slot].sent += 1;
            let (loss, latency) = match channel {
                Channel::ShortRange => (self.params.short_loss, self.short_latency_ticks),
                Channel::LongRange => (self.params.long_loss, self.long_latency_ticks),
            };
            receivers.clear();
            match frame.destination {
                Destination::Uav(id) => match self.slot_of_id.get(&id).copied() {
                    Some(to) if world.alive.get(to).copied().unwrap_or(false) => {
                        let in_range =
                            from_base || distance2_m2(from_pos, world.positions_m[to]) <= range2;
                        if !in_range {
                            self.counters[slot].lost_out_of_range += 1;
                        } else if lost(&mut self.rng, loss) {
                            self.counters[slot].lost_loss_draw += 1;
                        } else {
                            receivers.push(to);
                        }
                    }
                    _ => self.counters[slot].lost_receiver_dead += 1,
                },
                Destination::Broadcast => {
                    for to in 0..self.uav_ids.len() {
                        if to == slot || !world.alive[to] {
                            continue;
                        }
                        if distance2_m2(from_pos, world.positions_m[to]) > range2 {
                            continue;
                        }
                        if lost(&mut self.rng, loss) {
                            self.counters[slot].lost_loss_draw += 1;
                        } else {
                            receivers.push(to);
                        }
                    }
                }
                Destination::AllUavs => {
                    for to in 0..self.uav_ids.len() {
                        if !world.alive[to] {
                            continue;
                        }
                        if lost(&mut self.rng, loss) {
                            self.counters[slot].lost_loss_draw += 1;
                        } else {
                            receivers.push(to);
                        }
                    }
                }
                Destination::BaseStation => {
                    if self.base.is_none() || !world.base_alive {
                        self.counters[slot].lost_receiver_dead += 1;
                    } else if lost(&mut self.rng, loss) {
                        self.counters[slot].lost_loss_draw += 1;
                    } else {
                        receivers.push(self.base_slot());
                    }
                }
            }
            if receivers.is_empty() {
                continue;
            }
            let stored = StoredFrame {
                from_slot: slot,
                from_id,
                channel,
                broadcast: matches!(
                    frame.destination,
                    Destination::Broadcast | Destination::AllUavs
                ),
                sent_tick,
                seq: frame.seq,
                bytes: 0..0,
                receivers: 0..0,
            };
            self.file(sent_tick + latency, stored, frame.bytes, &receivers);
        }
        self.receivers = receivers;
    }

    fn deliver(&mut self, now: u64, world: &WorldView) -> Option<(InboxHeader, &[u8])> {
        // Anything due earlier was delivered at its tick; a bucket is only ever due now.
        let bucket = self.due.remove(&now)?;
        self.inbox.clear();
        let base_slot = self.base_slot();
        let has_base = self.base.is_some();
        for frame in &bucket.frames {
            let mut inbox_frame = None;
            let (mut delivered, mut dead) = (0, 0);
            for &to in &bucket.receivers[frame.receivers.clone()] {
                let to = to as usize;
                let alive = if to == base_slot && has_base {
                    world.base_alive
                } else {
                    world.alive.get(to).copied().unwrap_or(false)
                };
                let Some(receiver) = self.counters.get_mut(to).filter(|_| alive) else {
                    dead += 1;
                    continue;
                };
                receiver.received += 1;
                delivered += 1;
                // Stored once, on its first live receiver.
                let index = *inbox_frame.get_or_insert_with(|| {
                    self.inbox.add_frame(
                        frame.from_id,
                        frame.channel,
                        frame.broadcast,
                        frame.sent_tick,
                        frame.seq,
                        &bucket.bytes[frame.bytes.clone()],
                    )
                });
                self.inbox.deliver(to as u32, index);
            }
            let sender = &mut self.counters[frame.from_slot];
            sender.delivered += delivered;
            sender.lost_receiver_dead += dead;
        }
        if self.inbox.delivery_count() == 0 {
            return None;
        }
        Some(self.inbox.finish(now, self.counters.len() as u32))
    }
}

#[cfg(test)]
mod tests;
