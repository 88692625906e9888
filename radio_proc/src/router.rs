//! The channel model, apart from any process: frames in, deliveries and counters out.
//!
//! To fill the inboxes of tick `now` the router first hands out the frames filed for `now` at
//! earlier ticks, to every receiver alive in the world view it is given. Then it takes the
//! frames sent since (in practice at `now − 1`) and routes them with that view — the radio
//! process gives it `state(now − 1)`, where everyone was when the frames left — in a fixed
//! order: sent tick, sender slot, the sender's sequence. It draws losses from its seeded stream;
//! a frame due at `sent + latency` (latency in whole ticks, at least one) is handed out at once
//! when that is `now`, and filed under its due tick otherwise. A receiver gets its frames in
//! that order: filed ones, then those routed now.

use protocol::mission::RadioParams;
use protocol::radio::{
    Channel, Destination, InboxBuilder, InboxHeader, RadioCounters, UplinkFrame, UplinkHeader,
    UplinkSpan, check_frame_count, decode_uplink_into,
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
    /// The step (`now`) it was routed at, with the view of that step.
    routed_at: u64,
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
    /// Buckets handed out, emptied, for the next ticks to file into: their arenas keep their
    /// size (a tick of broadcasts at 100 UAVs fills some 40 KB of receivers).
    spare: Vec<Bucket>,
    inbox: InboxBuilder,
    /// Scratch lists of one frame's receivers and of those alive when it is due, kept to save
    /// allocations per frame.
    receivers: Vec<u32>,
    live: Vec<u32>,
    /// Scratch list of one uplink's frames.
    spans: Vec<UplinkSpan>,
    /// Who was alive in the last view (UAVs, then the base station), and the last step whose
    /// view had someone dead who was alive in the one before: a frame routed after it has only
    /// live receivers, and is handed out without looking again.
    seen_alive: (Vec<bool>, bool),
    last_death: u64,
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
            spare: Vec::new(),
            inbox: InboxBuilder::default(),
            receivers: Vec::new(),
            live: Vec::new(),
            spans: Vec::new(),
            seen_alive: (Vec::new(), false),
            last_death: 0,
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

    fn file(&mut self, due: u64, mut frame: StoredFrame, bytes: &[u8], receivers: &[u32]) {
        let spare = &mut self.spare;
        let bucket = self
            .due
            .entry(due)
            .or_insert_with(|| spare.pop().unwrap_or_default());
        frame.bytes = bucket.bytes.len()..bucket.bytes.len() + bytes.len();
        bucket.bytes.extend_from_slice(bytes);
        frame.receivers = bucket.receivers.len()..bucket.receivers.len() + receivers.len();
        bucket.receivers.extend_from_slice(receivers);
        bucket.frames.push(frame);
    }

    /// Hands out every frame due at `now` and returns their inbox (`None` when nothing is
    /// due): those filed earlier, then `uplinks` routed with `world`. `uplinks` is left sorted
    /// in routing order, its buffers for the caller to use again.
    pub fn step(
        &mut self,
        now: u64,
        world: &WorldView,
        uplinks: &mut [Uplink],
    ) -> Option<(InboxHeader, &[u8])> {
        uplinks.sort_by_key(|u| (u.header.tick, u.header.slot));
        // Anything due earlier was handed out at its tick; a bucket is only ever due now.
        let filed = self.due.remove(&now);
        // The inbox is sized by the frames the uplinks can really hold: a count over the
        // limit or over what its payload holds is refused when the uplink is routed, and
        // sizes nothing (a count of 4294967295 would ask for gigabytes of rows).
        let limit = self.params.max_frames_per_tick;
        let sent = uplinks.iter().fold(0usize, |sum, u| {
            let count = check_frame_count(u.header.frame_count, u.payload.len(), limit);
            sum.saturating_add(count.unwrap_or(0))
        });
        self.inbox.begin(
            self.counters.len() as u32,
            filed
                .as_ref()
                .map_or(0, |b| b.frames.len())
                .saturating_add(sent),
        );
        self.note_deaths(now, world);
        if let Some(mut bucket) = filed {
            let mut live = std::mem::take(&mut self.live);
            for frame in &bucket.frames {
                let receivers = &bucket.receivers[frame.receivers.clone()];
                if self.last_death <= frame.routed_at {
                    self.hand_out(frame, &bucket.bytes[frame.bytes.clone()], receivers, 0);
                    continue;
                }
                // A receiver may have died since the frame was routed.
                live.clear();
                live.extend(
                    receivers
                        .iter()
                        .copied()
                        .filter(|to| self.alive(world, *to)),
                );
                let dead = frame.receivers.len() - live.len();
                self.hand_out(frame, &bucket.bytes[frame.bytes.clone()], &live, dead);
            }
            self.live = live;
            bucket.frames.clear();
            bucket.bytes.clear();
            bucket.receivers.clear();
            self.spare.push(bucket);
        }
        for uplink in uplinks.iter() {
            self.route(now, world, uplink);
        }
        if self.inbox.delivery_count() == 0 {
            return None;
        }
        for (receiver, counters) in self.counters.iter_mut().enumerate() {
            counters.received += u64::from(self.inbox.received_by(receiver as u32));
        }
        Some(self.inbox.finish(now))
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
        let decoded = decode_uplink_into(
            &uplink.payload,
            uplink.header.frame_count,
            self.params.max_frames_per_tick,
            &mut self.spans,
        );
        if decoded.is_err() || uplink.header.tick >= now {
            counters.rejected_malformed_uplink = counters
                .rejected_malformed_uplink
                .saturating_add(u64::from(uplink.header.frame_count.max(1)));
            return;
        }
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
        let spans = std::mem::take(&mut self.spans);
        for span in &spans {
            let frame = UplinkFrame {
                destination: span.destination,
                seq: span.seq,
                bytes: &uplink.payload[span.bytes.clone()],
            };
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
                        // A view without the receiver's position has it out of range.
                        let in_range = from_base
                            || world
                                .positions_m
                                .get(to)
                                .is_some_and(|at| distance2_m2(from_pos, *at) <= range2);
                        if !in_range {
                            self.counters[slot].lost_out_of_range += 1;
                        } else if lost(&mut self.rng, loss) {
                            self.counters[slot].lost_loss_draw += 1;
                        } else {
                            receivers.push(to as u32);
                        }
                    }
                    _ => self.counters[slot].lost_receiver_dead += 1,
                },
                Destination::Broadcast => {
                    for to in 0..self.uav_ids.len() {
                        // A UAV the view does not have is neither alive nor in range.
                        let (Some(true), Some(at)) =
                            (world.alive.get(to).copied(), world.positions_m.get(to))
                        else {
                            continue;
                        };
                        if to == slot || distance2_m2(from_pos, *at) > range2 {
                            continue;
                        }
                        if lost(&mut self.rng, loss) {
                            self.counters[slot].lost_loss_draw += 1;
                        } else {
                            receivers.push(to as u32);
                        }
                    }
                }
                Destination::AllUavs => {
                    for (to, alive) in world.alive.iter().take(self.uav_ids.len()).enumerate() {
                        if !*alive {
                            continue;
                        }
                        if lost(&mut self.rng, loss) {
                            self.counters[slot].lost_loss_draw += 1;
                        } else {
                            receivers.push(to as u32);
                        }
                    }
                }
                Destination::BaseStation => {
                    if self.base.is_none() || !world.base_alive {
                        self.counters[slot].lost_receiver_dead += 1;
                    } else if lost(&mut self.rng, loss) {
                        self.counters[slot].lost_loss_draw += 1;
                    } else {
                        receivers.push(self.base_slot() as u32);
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
                routed_at: now,
                bytes: 0..0,
                receivers: 0..0,
            };
            // Due now (a one-tick latency): straight into the inbox, after the filed ones.
            // Saturating: a latency beyond the clock (`1e300` s) is never due.
            let due = sent_tick.saturating_add(latency);
            if due <= now {
                // Routed with the view it is due in: every receiver is alive.
                self.hand_out(&stored, frame.bytes, &receivers, 0);
            } else {
                self.file(due, stored, frame.bytes, &receivers);
            }
        }
        self.receivers = receivers;
        self.spans = spans;
    }

    /// Marks step `now` as one with a death when `world` has someone dead who was alive in
    /// the view before (or the views differ in size).
    fn note_deaths(&mut self, now: u64, world: &WorldView) {
        let (alive, base_alive) = &mut self.seen_alive;
        let died = alive.len() != world.alive.len()
            || alive.iter().zip(&world.alive).any(|(was, is)| *was && !*is)
            || (*base_alive && !world.base_alive);
        if died {
            self.last_death = now;
        }
        alive.clear();
        alive.extend_from_slice(&world.alive);
        *base_alive = world.base_alive;
    }

    /// Whether slot `to` is a live receiver in `world`.
    fn alive(&self, world: &WorldView, to: u32) -> bool {
        let to = to as usize;
        if to == self.base_slot() && self.base.is_some() {
            world.base_alive
        } else {
            to < self.counters.len() && world.alive.get(to).copied().unwrap_or(false)
        }
    }

    /// Delivers `frame` to `receivers` (all alive; `dead` more were not) and counts it for
    /// the sender; receivers count their frames when the inbox is done.
    fn hand_out(&mut self, frame: &StoredFrame, bytes: &[u8], receivers: &[u32], dead: usize) {
        if !receivers.is_empty() {
            let index = self.inbox.add_frame(
                frame.from_id,
                frame.channel,
                frame.broadcast,
                frame.sent_tick,
                frame.seq,
                bytes,
            );
            self.inbox.deliver_to(index, receivers);
        }
        let sender = &mut self.counters[frame.from_slot];
        sender.delivered += receivers.len() as u64;
        sender.lost_receiver_dead += dead as u64;
    }
}

#[cfg(test)]
mod tests;
