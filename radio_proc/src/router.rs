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

use crate::propagation::{Model, Propagation as _, Reach, channel_index};
use model::mission::RadioParams;
use model::radio::{
    Channel, Destination, InboxBuilder, InboxHeader, RadioCounters, UplinkFrame, UplinkHeader,
    UplinkSpan, check_frame_count, decode_uplink_into,
};
use model::rng::Rng;
use std::collections::{BTreeMap, HashMap};

mod grid;
mod phy;
use grid::Grid;
use phy::PhyState;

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

impl StoredFrame {
    /// `frame` of `sender` on `channel`, sent at `sent_tick` and routed at step `now`, its
    /// bytes and receivers not stored yet.
    fn routed(
        sender: &Sender,
        channel: Channel,
        sent_tick: u64,
        frame: &UplinkFrame,
        now: u64,
    ) -> Self {
        Self {
            from_slot: sender.slot,
            from_id: sender.id,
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
        }
    }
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

impl Bucket {
    /// Moves `other`'s frames after this bucket's, with their bytes and receivers; the
    /// emptied bucket is dropped (merging happens only between barriers below 400 Hz).
    fn append(&mut self, other: Bucket) {
        let (bytes_at, receivers_at) = (self.bytes.len(), self.receivers.len());
        self.bytes.extend_from_slice(&other.bytes);
        self.receivers.extend_from_slice(&other.receivers);
        self.frames.extend(other.frames.into_iter().map(|mut f| {
            f.bytes = f.bytes.start + bytes_at..f.bytes.end + bytes_at;
            f.receivers = f.receivers.start + receivers_at..f.receivers.end + receivers_at;
            f
        }));
    }
}

/// Who sent an uplink, as routing needs it.
#[derive(Debug, Clone, Copy)]
struct Sender {
    slot: usize,
    id: u32,
    position_m: [f64; 3],
    /// True for the base station.
    base: bool,
}

/// The channel model of a run.
pub struct Router {
    params: RadioParams,
    /// Who a frame can reach, and its chance of loss.
    model: Model,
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
    /// The UAVs of this step's view by cell, built at the step's first broadcast when the
    /// swarm is large enough to gain from it, and the scratch list of a broadcast's
    /// candidates.
    grid: Grid,
    grid_state: GridState,
    near: Vec<u32>,
    /// The swarm size from which broadcasts use the grid (`grid::MIN_UAVS`; tests set it
    /// to compare with a scan).
    grid_from_uavs: usize,
    /// Under `logDistance`: the air, the line of sight, the frames on the air and each
    /// channel's counters. Picks then make no loss draw; the air decides each delivery.
    phy: Option<Box<PhyState>>,
    /// The totals and each channel's counters, as published.
    published: Vec<RadioCounters>,
}

/// Whether this step's view has its grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum GridState {
    /// Not built for this step's view yet.
    Stale,
    Built,
    /// The range is one the grid cannot serve, or the swarm too small or too crowded for
    /// it to pay: broadcasts scan.
    Unused,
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
        let model = Model::new(&params, seed);
        let phy = model
            .log_distance()
            .map(|m| Box::new(PhyState::new(m, agents)));
        Self {
            short_latency_ticks: RadioParams::latency_ticks(params.short_latency_s),
            long_latency_ticks: RadioParams::latency_ticks(params.long_latency_s),
            model,
            phy,
            published: Vec::new(),
            params,
            uav_ids,
            slot_of_id,
            base,
            rng: Rng::for_stream(seed, model::rng::stream::RADIO),
            counters: vec![RadioCounters::default(); agents],
            due: BTreeMap::new(),
            spare: Vec::new(),
            inbox: InboxBuilder::default(),
            receivers: Vec::new(),
            live: Vec::new(),
            spans: Vec::new(),
            seen_alive: (Vec::new(), false),
            last_death: 0,
            grid: Grid::default(),
            grid_state: GridState::Stale,
            near: Vec::new(),
            grid_from_uavs: grid::MIN_UAVS,
        }
    }

    /// The earliest tick with a delivery due, or with a frame on the air whose fate is
    /// decided then; `u64::MAX` when none is.
    pub fn next_due_tick(&self) -> u64 {
        let filed = self.due.keys().next().copied().unwrap_or(u64::MAX);
        let on_air = self.phy.as_ref().map_or(u64::MAX, |phy| {
            phy.next_decision_tick(self.short_latency_ticks, self.long_latency_ticks)
        });
        filed.min(on_air)
    }

    /// The counters to publish, and how many channels they count apart (0, or 2 under
    /// `logDistance`): every agent's totals, then every agent's on each channel.
    pub fn stats(&mut self) -> (&[RadioCounters], u32) {
        self.published.clear();
        self.published.extend_from_slice(&self.counters);
        let channels = match &self.phy {
            None => 0,
            Some(phy) => {
                for channel in &phy.channel_counters {
                    self.published.extend_from_slice(channel);
                }
                phy.channel_counters.len() as u32
            }
        };
        (&self.published, channels)
    }

    /// Gives the line of sight to a `logDistance` router (the radio process loads it from the
    /// mission's world); any other model ignores it.
    pub fn set_sight(&mut self, sight: crate::sight::Sight) {
        if let Some(phy) = self.phy.as_mut() {
            phy.sight = Some(sight);
        }
    }

    /// Adds to the counters of `slot`, and to its counters on `channel` when channels are
    /// counted apart.
    fn count(&mut self, slot: usize, channel: Channel, add: impl Fn(&mut RadioCounters)) {
        if let Some(c) = self.counters.get_mut(slot) {
            add(c);
        }
        if let Some(phy) = self.phy.as_mut()
            && let Some(c) = phy.channel_counters[channel_index(channel)].get_mut(slot)
        {
            add(c);
        }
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

    /// The frames due at or before `now` in one bucket, in due order; `None` when none are.
    fn take_due(&mut self, now: u64) -> Option<Bucket> {
        let mut merged: Option<Bucket> = None;
        while let Some(entry) = self.due.first_entry() {
            if *entry.key() > now {
                break;
            }
            let bucket = entry.remove();
            match merged.as_mut() {
                None => merged = Some(bucket),
                Some(into) => {
                    into.append(bucket);
                }
            }
        }
        merged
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
        // Everything due by `now`: at 400 Hz only the bucket of `now` (earlier ones were
        // handed out at their ticks); between barriers several, merged in due order.
        let filed = self.take_due(now);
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
        self.grid_state = GridState::Stale;
        let base_m = self.base.map(|(_, at)| at);
        if let Some(phy) = self.phy.as_mut() {
            phy.look_for_meshes(world, base_m);
        }
        if let Some(mut bucket) = filed {
            for frame in &bucket.frames {
                let receivers = &bucket.receivers[frame.receivers.clone()];
                self.hand_out_live(world, frame, &bucket.bytes[frame.bytes.clone()], receivers);
            }
            bucket.frames.clear();
            bucket.bytes.clear();
            bucket.receivers.clear();
            self.spare.push(bucket);
        }
        for uplink in uplinks.iter() {
            if self.phy.is_some() {
                // The air as it is when these frames are handed over (an uplink from the
                // future is refused when routed, and runs the air no further than now).
                let tick = uplink.header.tick.min(now);
                self.run_air_until(world, tick.saturating_mul(crate::air::TICK_NS));
            }
            self.route(now, world, uplink);
        }
        if self.phy.is_some() {
            self.decide_on_air(now, world);
        }
        if self.inbox.delivery_count() == 0 {
            return None;
        }
        for (receiver, counters) in self.counters.iter_mut().enumerate() {
            counters.received += u64::from(self.inbox.received_by(receiver as u32));
        }
        Some(self.inbox.finish(now))
    }

    /// Routes the frames of one uplink sent before `now` with `world`, in the sender's
    /// order: each frame is checked, counted as sent, given its receivers (with the loss
    /// draws), and handed out now or filed under its due tick.
    fn route(&mut self, now: u64, world: &WorldView, uplink: &Uplink) {
        let Some(sender) = self.accept_uplink(now, world, uplink) else {
            return;
        };
        let mut receivers = std::mem::take(&mut self.receivers);
        let spans = std::mem::take(&mut self.spans);
        for span in &spans {
            let frame = UplinkFrame {
                destination: span.destination,
                seq: span.seq,
                bytes: &uplink.payload[span.bytes.clone()],
            };
            self.route_frame(
                now,
                world,
                &sender,
                uplink.header.tick,
                &frame,
                &mut receivers,
            );
        }
        self.receivers = receivers;
        self.spans = spans;
    }

    /// Keeps the sender's own counters from `uplink` and decodes its frames into
    /// `self.spans`; returns the sender, or `None` when the uplink is refused (malformed or
    /// not sent before `now`: counted) or its sender is unknown.
    fn accept_uplink(&mut self, now: u64, world: &WorldView, uplink: &Uplink) -> Option<Sender> {
        let header = &uplink.header;
        let slot = header.slot as usize;
        let counters = self.counters.get_mut(slot)?;
        // The sender's own counters are cumulative; take the newest.
        counters.refused_over_size = counters
            .refused_over_size
            .max(u64::from(header.refused_oversize));
        counters.refused_over_rate = counters
            .refused_over_rate
            .max(u64::from(header.refused_rate));
        counters.received_malformed = counters.received_malformed.max(u64::from(header.malformed));
        let decoded = decode_uplink_into(
            &uplink.payload,
            header.frame_count,
            self.params.max_frames_per_tick,
            &mut self.spans,
        );
        if decoded.is_err() || header.tick >= now {
            counters.rejected_malformed_uplink = counters
                .rejected_malformed_uplink
                .saturating_add(u64::from(header.frame_count.max(1)));
            return None;
        }
        if slot == self.base_slot()
            && let Some((id, position_m)) = self.base
        {
            return Some(Sender {
                slot,
                id,
                position_m,
                base: true,
            });
        }
        let position_m = *world.positions_m.get(slot)?;
        Some(Sender {
            slot,
            id: self.uav_ids[slot],
            position_m,
            base: false,
        })
    }

    /// Routes one frame of `sender`, sent at `sent_tick`: a frame too big or to a
    /// destination the sender cannot reach is counted as malformed; one with receivers is
    /// handed out now when due now (routed with the view it is due in, every receiver is
    /// alive), filed otherwise.
    fn route_frame(
        &mut self,
        now: u64,
        world: &WorldView,
        sender: &Sender,
        sent_tick: u64,
        frame: &UplinkFrame,
        receivers: &mut Vec<u32>,
    ) {
        if !self.valid_frame(sender, frame) {
            self.counters[sender.slot].rejected_malformed_uplink += 1;
            return;
        }
        // The base station talks only on the long-range link.
        let channel = if sender.base {
            Channel::LongRange
        } else {
            frame.destination.channel()
        };
        self.count(sender.slot, channel, |c| c.sent += 1);
        receivers.clear();
        match frame.destination {
            Destination::Uav(id) => self.pick_uav(world, sender, id, channel, receivers),
            Destination::Broadcast => self.pick_neighbours(world, sender, channel, receivers),
            Destination::AllUavs => self.pick_all_uavs(world, sender, channel, receivers),
            Destination::BaseStation => {
                self.pick_base_station(sender, channel, world.base_alive, receivers)
            }
        }
        if self.phy.is_some() {
            // On the air even without a receiver: it takes airtime and interferes.
            self.put_on_air(now, world, sender, sent_tick, frame, channel, receivers);
            return;
        }
        if receivers.is_empty() {
            return;
        }
        let stored = StoredFrame::routed(sender, channel, sent_tick, frame, now);
        // Due now (a one-tick latency): straight into the inbox, after the filed ones.
        // Saturating: a latency beyond the clock (`1e300` s) is never due.
        let due = sent_tick.saturating_add(self.latency_ticks(channel));
        self.hand_out_or_file(now, world, due, stored, frame.bytes, receivers);
    }

    /// True when `frame` fits the size limit and its destination is one `sender` may use:
    /// the base station sends to UAVs, one or all; a UAV to one UAV, its neighbours or the
    /// base station.
    fn valid_frame(&self, sender: &Sender, frame: &UplinkFrame) -> bool {
        if frame.bytes.len() > self.params.max_frame_bytes as usize {
            return false;
        }
        match frame.destination {
            Destination::Uav(_) => true,
            Destination::Broadcast | Destination::BaseStation => !sender.base,
            Destination::AllUavs => sender.base,
        }
    }

    /// The fixed loss chance of `channel`, 0..1.
    fn fixed_loss(&self, channel: Channel) -> f64 {
        match channel {
            Channel::ShortRange => self.params.short_loss,
            Channel::LongRange => self.params.long_loss,
        }
    }

    /// The latency of `channel`, whole ticks.
    fn latency_ticks(&self, channel: Channel) -> u64 {
        match channel {
            Channel::ShortRange => self.short_latency_ticks,
            Channel::LongRange => self.long_latency_ticks,
        }
    }

    /// Whether a frame on `channel` from `sender` reaches the UAV in `slot` of `world`; a
    /// view without the receiver's position has it out of reach.
    fn reach_uav(
        &self,
        world: &WorldView,
        sender: &Sender,
        channel: Channel,
        slot: usize,
    ) -> Reach {
        world.positions_m.get(slot).map_or(Reach::OutOfRange, |at| {
            self.model.reach(channel, sender.position_m, *at)
        })
    }

    /// To the UAV with `id`: lost when it is unknown or dead, out of reach, or in the loss
    /// draw.
    fn pick_uav(
        &mut self,
        world: &WorldView,
        sender: &Sender,
        id: u32,
        channel: Channel,
        receivers: &mut Vec<u32>,
    ) {
        let to = match self.slot_of_id.get(&id).copied() {
            Some(to) if world.alive.get(to).copied().unwrap_or(false) => to,
            _ => {
                self.count(sender.slot, channel, |c| c.lost_receiver_dead += 1);
                return;
            }
        };
        match self.reach_uav(world, sender, channel, to) {
            Reach::OutOfRange => self.count(sender.slot, channel, |c| c.lost_out_of_range += 1),
            Reach::Within { loss } => {
                self.keep_or_lose(sender, channel, to as u32, loss, receivers)
            }
        }
    }

    /// To every other live UAV within range, by slot, a loss draw each; those out of range
    /// are not counted as lost (a broadcast has no addressee). In a large swarm only the UAVs
    /// the grid puts near the sender are tested, in the same slot order, so the receivers and
    /// the draws are those of a test of every slot.
    fn pick_neighbours(
        &mut self,
        world: &WorldView,
        sender: &Sender,
        channel: Channel,
        receivers: &mut Vec<u32>,
    ) {
        let mut near = std::mem::take(&mut self.near);
        near.clear();
        if self.grid_state == GridState::Stale {
            let large = self.uav_ids.len() >= self.grid_from_uavs;
            // No receiver beyond the model's farthest reach: the grid's cells are that wide.
            let range_m = self.model.max_range_m(channel);
            let built = large
                && grid::spreads_beyond_a_window(range_m, &world.positions_m, &world.alive)
                && self.grid.build(range_m, &world.positions_m, &world.alive)
                && self.grid.pays_off();
            self.grid_state = if built {
                GridState::Built
            } else {
                GridState::Unused
            };
        }
        let narrowed = self.grid_state == GridState::Built
            && self.grid.candidates(sender.position_m, &mut near);
        if narrowed {
            // A view longer than the swarm has no UAVs past its slots.
            let uavs = self.uav_ids.len();
            for to in near.iter().map(|to| *to as usize).filter(|to| *to < uavs) {
                self.offer_neighbour(world, sender, channel, to, receivers);
            }
        } else {
            for to in 0..self.uav_ids.len() {
                self.offer_neighbour(world, sender, channel, to, receivers);
            }
        }
        self.near = near;
    }

    /// Adds UAV `to` to a broadcast's `receivers` when it is alive, not the sender, within
    /// reach, and not lost in its loss draw.
    fn offer_neighbour(
        &mut self,
        world: &WorldView,
        sender: &Sender,
        channel: Channel,
        to: usize,
        receivers: &mut Vec<u32>,
    ) {
        if to == sender.slot || !world.alive.get(to).copied().unwrap_or(false) {
            return;
        }
        // A broadcast has no addressee: one out of reach is not counted as lost.
        if let Reach::Within { loss } = self.reach_uav(world, sender, channel, to) {
            self.keep_or_lose(sender, channel, to as u32, loss, receivers);
        }
    }

    /// From the base station to every live UAV within reach, by slot, a loss draw each.
    fn pick_all_uavs(
        &mut self,
        world: &WorldView,
        sender: &Sender,
        channel: Channel,
        receivers: &mut Vec<u32>,
    ) {
        for to in 0..world.alive.len().min(self.uav_ids.len()) {
            if !world.alive[to] {
                continue;
            }
            if let Reach::Within { loss } = self.reach_uav(world, sender, channel, to) {
                self.keep_or_lose(sender, channel, to as u32, loss, receivers);
            }
        }
    }

    /// To the base station (`base_alive` in the view): lost when there is none or it is
    /// dead, out of reach, or in the loss draw.
    fn pick_base_station(
        &mut self,
        sender: &Sender,
        channel: Channel,
        base_alive: bool,
        receivers: &mut Vec<u32>,
    ) {
        let Some((_, base_m)) = self.base.filter(|_| base_alive) else {
            self.count(sender.slot, channel, |c| c.lost_receiver_dead += 1);
            return;
        };
        match self.model.reach(channel, sender.position_m, base_m) {
            Reach::OutOfRange => self.count(sender.slot, channel, |c| c.lost_out_of_range += 1),
            Reach::Within { loss } => {
                let base_slot = self.base_slot() as u32;
                self.keep_or_lose(sender, channel, base_slot, loss, receivers);
            }
        }
    }

    /// The loss draw of a delivery from `sender` to slot `to` on `channel`: kept in
    /// `receivers`, or counted as lost. Under `logDistance` it is kept undrawn: the air draws
    /// when the frame has ended.
    fn keep_or_lose(
        &mut self,
        sender: &Sender,
        channel: Channel,
        to: u32,
        loss: f64,
        receivers: &mut Vec<u32>,
    ) {
        if self.phy.is_none() && lost(&mut self.rng, loss) {
            self.count(sender.slot, channel, |c| c.lost_loss_draw += 1);
        } else {
            receivers.push(to);
        }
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

    /// A frame whose receivers are decided: handed out now when it is due by `now` (to
    /// those still alive), filed under `due` otherwise.
    fn hand_out_or_file(
        &mut self,
        now: u64,
        world: &WorldView,
        due: u64,
        frame: StoredFrame,
        bytes: &[u8],
        receivers: &[u32],
    ) {
        if due > now {
            self.file(due, frame, bytes, receivers);
        } else {
            self.hand_out_live(world, &frame, bytes, receivers);
        }
    }

    /// Delivers `frame` to those of `receivers` alive in `world`: all of them when nobody
    /// died since it was routed, without a look.
    fn hand_out_live(
        &mut self,
        world: &WorldView,
        frame: &StoredFrame,
        bytes: &[u8],
        receivers: &[u32],
    ) {
        if self.last_death <= frame.routed_at {
            self.hand_out(frame, bytes, receivers, 0);
            return;
        }
        // A receiver may have died since the frame was routed.
        let mut live = std::mem::take(&mut self.live);
        live.clear();
        live.extend(
            receivers
                .iter()
                .copied()
                .filter(|to| self.alive(world, *to)),
        );
        let dead = receivers.len() - live.len();
        self.hand_out(frame, bytes, &live, dead);
        self.live = live;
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
        let (delivered, dead) = (receivers.len() as u64, dead as u64);
        self.count(frame.from_slot, frame.channel, |c| {
            c.delivered += delivered;
            c.lost_receiver_dead += dead;
        });
        if let Some(phy) = self.phy.as_mut() {
            let on_channel = &mut phy.channel_counters[channel_index(frame.channel)];
            for to in receivers {
                if let Some(c) = on_channel.get_mut(*to as usize) {
                    c.received += 1;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
