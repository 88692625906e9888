//! The router under `logDistance`: a routed frame is queued for the air ([`crate::air`])
//! with the power every agent within its reach receives (log-distance loss, shadowing at the
//! tick it was sent, the line of sight, all as of its routing); the air's events then run in
//! time order up to the start of the tick being filled (frames sent at that tick or later
//! sense the channel no earlier), and a frame on the air is decided once it has ended by
//! then, since nothing that starts later can overlap it. Every (frame, addressee within
//! reach) ends in exactly one counter:
//!
//! 1. the sender's queue was full: `lost_queue_overflow`;
//! 2. the sender found the channel busy at every try: `lost_channel_access`;
//! 3. the power is below the sensitivity: `lost_blocked` when the line of sight is blocked,
//!    `lost_below_sensitivity` otherwise;
//! 4. other frames overlap it and it is not captured: `lost_collided`;
//! 5. the error curve's draw at its SINR: `lost_faded`;
//! 6. the channel's fixed loss chance: `lost_loss_draw`;
//! 7. otherwise delivered (or `lost_receiver_dead` when its receiver has died by then).
//!
//! A frame is due at `⌈end / tick⌉ + latency` ticks: queueing, backoff, turnaround and
//! airtime, then the channel's fixed latency. Draws come from the radio's stream in a fixed
//! order: first backoffs as frames are routed, then the air's events in time order (their
//! backoffs), then each decided frame's draws by its place on the air and its addressees'
//! slots.

use super::{Router, Sender, StoredFrame, WorldView, lost};
use crate::air::{Access, ChannelAir, Heard, Interference, OnAir, TICK_NS, captured};
use crate::propagation::{
    LogDistance, ShadowMemo, channel_index, distance2_m2, error_rate, milliwatts,
};
use crate::sight::Sight;
use model::radio::{Channel, Destination, RadioCounters, UplinkFrame};

/// What the router keeps under `logDistance`.
pub(in crate::router) struct PhyState {
    model: LogDistance,
    /// Each channel's air (short, long).
    air: [ChannelAir; 2],
    /// The line of sight; `None` when the mission has no meshes or does not ask for it.
    pub(in crate::router) sight: Option<Sight>,
    /// Whether a mesh lies within the box of this step's agents: if not, no link is
    /// blocked and none is looked up.
    sight_near: bool,
    /// Every agent's counters on each channel (short, long).
    pub(in crate::router) channel_counters: [Vec<RadioCounters>; 2],
    /// Frames waiting for the air or on it, by key (the order they were routed), with their
    /// receptions and bytes in arenas.
    on_air: Vec<Transmission>,
    receptions: Vec<Reception>,
    bytes: Vec<u8>,
    next_key: u64,
    /// What each receiver hears, rebuilt at each step with a decision.
    hearing: Vec<Interference>,
    /// Scratch: the agents a frame reaches besides its addressees, and the arenas' next
    /// contents when the air is pruned.
    bystanders: Vec<u32>,
    next_receptions: Vec<Reception>,
    next_bytes: Vec<u8>,
    /// Each channel's frames that went on the air, by index into `on_air` (rebuilt when it
    /// is pruned), for carrier sense.
    sent: [Vec<usize>; 2],
    /// Each channel's shadowing values of the links in use.
    shadow_memo: [ShadowMemo; 2],
    /// Each channel's error curve input above which a frame cannot err
    /// ([`error_rate::clear_sinr`]), dB.
    clear_curve_db: [f64; 2],
    /// What each channel's curve takes over the SINR, dB: Eb/N0 = SINR · B/R for BPSK and
    /// FSK, the SINR itself for O-QPSK (its curve is the chip-level SINR's).
    curve_gain_db: [f64; 2],
    /// Each channel's squared distance within which a frame in line of sight is received
    /// without error whatever the shadowing, m² ([`sure_distance2_m2`]).
    sure_d2_m2: [f64; 2],
    /// What each receiver itself sends on the channel being decided, rebuilt with `hearing`.
    sending: Vec<Vec<OnAir>>,
}

/// A frame routed for the air.
#[derive(Debug, Clone)]
struct Transmission {
    key: u64,
    /// The frame; its `bytes` lie in the state's arena, its `receivers` are unused.
    frame: StoredFrame,
    /// When it is on the air; `None` while it waits for it.
    on_air: Option<OnAir>,
    /// Its receptions in the state's arena.
    receptions: core::ops::Range<usize>,
    /// Bits on the air, for the error curve.
    bits: u64,
    /// Decided, or dropped: nothing more to do but interfere.
    decided: bool,
}

/// How a frame reaches one agent within its reach.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fate {
    /// An addressee above the sensitivity: decided when the frame has ended.
    Open,
    /// An addressee below the sensitivity, in line of sight.
    Below,
    /// An addressee below the sensitivity, its line of sight blocked.
    Blocked,
    /// Not addressed: the frame only interferes there (and keeps it from sending).
    Bystander,
}

/// One agent within a frame's reach.
#[derive(Debug, Clone, Copy)]
struct Reception {
    to: u32,
    /// Received power, dBm.
    power_dbm: f64,
    /// The same in mW, for the interference sums: only on a channel with a capacity (0
    /// otherwise, where frames overlap nothing).
    power_mw: f64,
    fate: Fate,
}

impl PhyState {
    /// The state of `model` for `agents` (UAVs, then the base station).
    pub(in crate::router) fn new(model: &LogDistance, agents: usize) -> Self {
        Self {
            air: [
                ChannelAir::new(&model.params.short, agents),
                ChannelAir::new(&model.params.long, agents),
            ],
            model: *model,
            sight: None,
            sight_near: false,
            channel_counters: [
                vec![RadioCounters::default(); agents],
                vec![RadioCounters::default(); agents],
            ],
            on_air: Vec::new(),
            receptions: Vec::new(),
            bytes: Vec::new(),
            next_key: 0,
            hearing: vec![Interference::default(); agents],
            bystanders: Vec::new(),
            next_receptions: Vec::new(),
            next_bytes: Vec::new(),
            sent: Default::default(),
            shadow_memo: [
                ShadowMemo::for_agents(agents),
                ShadowMemo::for_agents(agents),
            ],
            clear_curve_db: [
                10.0 * error_rate::clear_sinr(model.params.short.modulation).log10(),
                10.0 * error_rate::clear_sinr(model.params.long.modulation).log10(),
            ],
            curve_gain_db: [
                curve_gain_db(&model.params.short),
                curve_gain_db(&model.params.long),
            ],
            sending: vec![Vec::new(); agents],
            sure_d2_m2: [
                sure_distance2_m2(&model.params.short),
                sure_distance2_m2(&model.params.long),
            ],
        }
    }

    /// Takes the full computation for every link, near ones too (tests compare the two).
    #[cfg(test)]
    pub(in crate::router) fn without_shortcut(&mut self) {
        self.sure_d2_m2 = [0.0; 2];
    }

    /// The first tick at which a frame of the air can be due: one on it when it has ended,
    /// or a waiting one were it to find the channel idle at its next sensing (given each
    /// channel's fixed latency in ticks); `u64::MAX` when nothing waits. The air's events
    /// between run late, at that step, in their time order: nothing sees them before.
    pub(in crate::router) fn next_decision_tick(&self, short_ticks: u64, long_ticks: u64) -> u64 {
        let due = |end_ns: u64, channel: Channel| {
            let latency = match channel {
                Channel::ShortRange => short_ticks,
                Channel::LongRange => long_ticks,
            };
            end_ns.div_ceil(TICK_NS).saturating_add(latency)
        };
        let on_air = self
            .on_air
            .iter()
            .filter(|t| !t.decided)
            .filter_map(|t| Some(due(t.on_air?.end_ns, t.frame.channel)))
            .min()
            .unwrap_or(u64::MAX);
        let waiting = [Channel::ShortRange, Channel::LongRange]
            .into_iter()
            .filter_map(|channel| {
                let end_ns = self.air[channel_index(channel)].earliest_end_ns()?;
                Some(due(end_ns, channel))
            })
            .min()
            .unwrap_or(u64::MAX);
        on_air.min(waiting)
    }

    /// The power received over a link, dBm, and whether its line of sight is blocked.
    fn link(&mut self, asked: &LinkAsked) -> (f64, bool) {
        let (from_id, from_m) = asked.from;
        let (to_id, to_m) = asked.to;
        let blocked =
            self.sight_near && self.sight.as_mut().is_some_and(|s| s.blocked(from_m, to_m));
        let d2 = distance2_m2(from_m, to_m);
        let time_s = asked.sent_tick as f64 * model::TICK_S;
        let budget = self.model.budget(if asked.channel == 0 {
            Channel::ShortRange
        } else {
            Channel::LongRange
        });
        let memo = &mut self.shadow_memo[asked.channel];
        let power_dbm = budget.received_dbm_memo(from_id, to_id, d2, time_s, blocked, memo);
        (power_dbm, blocked)
    }

    /// Whether the agent in `slot` hears a frame on `channel` at `t_ns` at or above the
    /// channel's carrier-sense threshold (its own frames aside).
    fn busy(&self, channel: Channel, slot: usize, t_ns: u64) -> bool {
        let threshold_dbm = self.model.budget(channel).phy.cca_threshold_dbm;
        // Only the frames that went on the air (not those still queued), by their index.
        self.sent[channel_index(channel)].iter().any(|&index| {
            let Some(t) = self.on_air.get(index) else {
                return false;
            };
            t.frame.from_slot != slot
                && t.on_air
                    .is_some_and(|on| on.start_ns <= t_ns && t_ns < on.end_ns)
                && self
                    .power_at(t, slot)
                    .is_some_and(|dbm| dbm >= threshold_dbm)
        })
    }

    /// The power `t` reaches `slot` with, dBm, if it reaches it: its receptions are its
    /// addressees then the agents it only reaches, each part in slot order (a unicast's one
    /// addressee first).
    fn power_at(&self, t: &Transmission, slot: usize) -> Option<f64> {
        let receptions = self.receptions.get(t.receptions.clone())?;
        let (first, rest) = receptions.split_first()?;
        if first.to as usize == slot {
            return Some(first.power_dbm);
        }
        // Past the first, in slot order either way.
        rest.binary_search_by_key(&(slot as u32), |r| r.to)
            .ok()
            .map(|i| rest[i].power_dbm)
    }
}

impl Router {
    /// Queues `frame` of `sender`, sent at `sent_tick` on `channel`, for the air, addressed
    /// to `receivers` (all alive and within reach; no loss drawn yet), with the power each
    /// agent within its reach receives; a full queue drops it, counted.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn put_on_air(
        &mut self,
        now: u64,
        world: &WorldView,
        sender: &Sender,
        sent_tick: u64,
        frame: &UplinkFrame,
        channel: Channel,
        receivers: &[u32],
    ) {
        let c = channel_index(channel);
        let Some(phy) = self.phy.as_mut() else {
            return;
        };
        if !phy.air[c].has_capacity() {
            // No airtime: nothing can overlap it, so it is decided at once.
            self.decide_at_once(now, world, sender, sent_tick, frame, channel, receivers);
            return;
        }
        let ready_ns = sent_tick.saturating_mul(TICK_NS);
        let key = phy.next_key;
        phy.next_key += 1;
        if !phy.air[c].enqueue(sender.slot, key, ready_ns, frame.bytes.len(), &mut self.rng) {
            let dropped = receivers.len() as u64;
            self.count(sender.slot, channel, |k| k.lost_queue_overflow += dropped);
            return;
        }
        // The agents it interferes at, or keeps from sending, besides its addressees.
        let mut bystanders = std::mem::take(&mut phy.bystanders);
        bystanders.clear();
        self.within_reach(
            world,
            sender,
            channel,
            frame.destination,
            receivers,
            &mut bystanders,
        );
        let Some(phy) = self.phy.as_mut() else {
            return;
        };
        let budget = *phy.model.budget(channel);
        let start = phy.receptions.len();
        for (to, addressed) in receivers
            .iter()
            .map(|to| (*to, true))
            .chain(bystanders.iter().map(|to| (*to, false)))
        {
            let (to_id, at_m) = agent_at(self.base, &self.uav_ids, world, to);
            let link = LinkAsked {
                channel: c,
                from: (sender.id, sender.position_m),
                to: (to_id, at_m),
                sent_tick,
            };
            let (power_dbm, blocked) = phy.link(&link);
            let fate = match (addressed, power_dbm >= budget.phy.sensitivity_dbm, blocked) {
                (false, _, _) => Fate::Bystander,
                (true, true, _) => Fate::Open,
                (true, false, true) => Fate::Blocked,
                (true, false, false) => Fate::Below,
            };
            phy.receptions.push(Reception {
                to,
                power_dbm,
                power_mw: milliwatts(power_dbm),
                fate,
            });
        }
        let bytes_at = phy.bytes.len();
        phy.bytes.extend_from_slice(frame.bytes);
        phy.on_air.push(Transmission {
            key,
            frame: StoredFrame {
                bytes: bytes_at..phy.bytes.len(),
                ..StoredFrame::routed(sender, channel, sent_tick, frame, now)
            },
            on_air: None,
            receptions: start..phy.receptions.len(),
            bits: phy.air[c].frame_bits(frame.bytes.len()),
            decided: false,
        });
        phy.bystanders = bystanders;
    }

    /// A frame on a channel without a capacity: it takes no airtime and overlaps nothing, so
    /// every addressee's fate is decided at once, its draws in slot order, and what survives
    /// is handed out or filed as under `disk`.
    #[allow(clippy::too_many_arguments)]
    fn decide_at_once(
        &mut self,
        now: u64,
        world: &WorldView,
        sender: &Sender,
        sent_tick: u64,
        frame: &UplinkFrame,
        channel: Channel,
        receivers: &[u32],
    ) {
        let c = channel_index(channel);
        let fixed_loss = self.fixed_loss(channel);
        let latency = self.latency_ticks(channel);
        let Some(phy) = self.phy.as_mut() else {
            return;
        };
        let budget = *phy.model.budget(channel);
        let (clear_db, gain_db) = (phy.clear_curve_db[c], phy.curve_gain_db[c]);
        let bits = phy.air[c].frame_bits(frame.bytes.len());
        let mut kept = std::mem::take(&mut phy.bystanders);
        kept.clear();
        let mut lost_to = RadioCounters::default();
        let sure_d2 = phy.sure_d2_m2[c];
        for &to in receivers {
            let (to_id, at_m) = agent_at(self.base, &self.uav_ids, world, to);
            // Near enough that even the worst shadowing leaves it received without error
            // (and in line of sight): its fate needs no power, only the fixed loss's draw.
            let sure = distance2_m2(sender.position_m, at_m) <= sure_d2
                && !(phy.sight_near
                    && phy
                        .sight
                        .as_mut()
                        .is_some_and(|s| s.blocked(sender.position_m, at_m)));
            if sure {
                if lost(&mut self.rng, fixed_loss) {
                    lost_to.lost_loss_draw += 1;
                } else {
                    kept.push(to);
                }
                continue;
            }
            let link = LinkAsked {
                channel: c,
                from: (sender.id, sender.position_m),
                to: (to_id, at_m),
                sent_tick,
            };
            let (power_dbm, blocked) = phy.link(&link);
            if power_dbm < budget.phy.sensitivity_dbm {
                if blocked {
                    lost_to.lost_blocked += 1;
                } else {
                    lost_to.lost_below_sensitivity += 1;
                }
                continue;
            }
            // The curve's input, in dB until the curve needs it.
            let curve_db = power_dbm - budget.phy.noise_floor_dbm + gain_db;
            let error = if curve_db >= clear_db {
                0.0
            } else {
                let curve = 10f64.powf(curve_db / 10.0);
                error_rate::packet_error_rate(budget.phy.modulation, curve, bits)
            };
            if lost(&mut self.rng, error) {
                lost_to.lost_faded += 1;
            } else if lost(&mut self.rng, fixed_loss) {
                lost_to.lost_loss_draw += 1;
            } else {
                kept.push(to);
            }
        }
        self.count(sender.slot, channel, |k| k.add(&lost_to));
        if !kept.is_empty() {
            let stored = StoredFrame::routed(sender, channel, sent_tick, frame, now);
            let due = sent_tick.saturating_add(latency);
            self.hand_out_or_file(now, world, due, stored, frame.bytes, &kept);
        }
        if let Some(phy) = self.phy.as_mut() {
            phy.bystanders = kept;
        }
    }

    /// The live agents within the reach of a frame of `sender` on `channel` other than its
    /// `addressees`, by slot, into `out`: on the short range the UAVs near it, on the long
    /// range every UAV and the base station.
    fn within_reach(
        &mut self,
        world: &WorldView,
        sender: &Sender,
        channel: Channel,
        destination: Destination,
        addressees: &[u32],
        out: &mut Vec<u32>,
    ) {
        if matches!(destination, Destination::Broadcast | Destination::AllUavs) {
            // Its addressees are everyone within reach already.
            if channel == Channel::LongRange && !sender.base {
                self.base_within_reach(world, sender, channel, out);
            }
            return;
        }
        match channel {
            Channel::ShortRange => self.pick_neighbours(world, sender, channel, out),
            Channel::LongRange => {
                self.pick_all_uavs(world, sender, channel, out);
                out.retain(|to| *to as usize != sender.slot);
                self.base_within_reach(world, sender, channel, out);
            }
        }
        out.retain(|to| !addressees.contains(to));
    }

    /// Adds the base station to `out` when it is alive, not the sender and within reach.
    fn base_within_reach(
        &self,
        world: &WorldView,
        sender: &Sender,
        channel: Channel,
        out: &mut Vec<u32>,
    ) {
        use crate::propagation::{Propagation as _, Reach};
        if let Some((_, at_m)) = self.base
            && world.base_alive
            && !sender.base
            && matches!(
                self.model.reach(channel, sender.position_m, at_m),
                Reach::Within { .. }
            )
        {
            out.push(self.base_slot() as u32);
        }
    }

    /// Runs both channels' events before `horizon_ns`.
    pub(super) fn run_air_until(&mut self, world: &WorldView, horizon_ns: u64) {
        for channel in [Channel::ShortRange, Channel::LongRange] {
            self.run_air(world, channel, horizon_ns);
        }
    }

    /// Runs the air up to the start of tick `now`, decides the fate of every frame on it that
    /// has ended by then, in the order they were routed, and hands out or files what
    /// survives; forgets the frames that can no longer overlap an open one.
    pub(super) fn decide_on_air(&mut self, now: u64, world: &WorldView) {
        let horizon_ns = now.saturating_mul(TICK_NS);
        for channel in [Channel::ShortRange, Channel::LongRange] {
            self.run_air(world, channel, horizon_ns);
            self.decide_channel(now, world, channel, horizon_ns);
        }
        if let Some(phy) = self.phy.as_mut() {
            phy.prune(horizon_ns);
        }
    }

    /// Runs `channel`'s events before `horizon_ns`: frames sense the channel, go on the air
    /// or are dropped for a busy channel (counted for each addressee); the frames of a sender
    /// that has died since they were routed are dropped from its queue (counted as a full
    /// queue's: they never reach the air).
    fn run_air(&mut self, world: &WorldView, channel: Channel, horizon_ns: u64) {
        let c = channel_index(channel);
        loop {
            let Some((slot, t_ns)) = self
                .phy
                .as_ref()
                .and_then(|phy| phy.air[c].next_event_before(horizon_ns))
            else {
                return;
            };
            let dead = !self.alive(world, slot as u32);
            let Some(phy) = self.phy.as_mut() else {
                return;
            };
            let busy = !dead && phy.busy(channel, slot, t_ns);
            let Some((key, access)) = phy.air[c].sense(busy, dead, &mut self.rng) else {
                continue;
            };
            let Ok(index) = phy.on_air.binary_search_by_key(&key, |t| t.key) else {
                continue;
            };
            let t = &mut phy.on_air[index];
            if let Access::Sent(on) = access {
                t.on_air = Some(on);
                phy.sent[c].push(index);
                continue;
            }
            t.decided = true;
            let (from, range) = (t.frame.from_slot, t.receptions.clone());
            let addressees = phy.receptions[range]
                .iter()
                .filter(|r| r.fate != Fate::Bystander)
                .count() as u64;
            if access == Access::Failed {
                self.count(from, channel, |k| k.lost_channel_access += addressees);
            } else {
                self.count(from, channel, |k| k.lost_queue_overflow += addressees);
            }
        }
    }

    /// [`Self::decide_on_air`] for the frames of one channel.
    fn decide_channel(&mut self, now: u64, world: &WorldView, channel: Channel, horizon_ns: u64) {
        let ended = |t: &Transmission| {
            t.frame.channel == channel
                && !t.decided
                && t.on_air.is_some_and(|on| on.end_ns <= horizon_ns)
        };
        let Some(phy) = self.phy.as_mut() else {
            return;
        };
        if !phy.on_air.iter().any(ended) {
            return;
        }
        phy.hear(channel);
        let c = channel_index(channel);
        let (clear_curve, gain) = (
            10f64.powf(phy.clear_curve_db[c] / 10.0),
            10f64.powf(phy.curve_gain_db[c] / 10.0),
        );
        let budget = *phy.model.budget(channel);
        let noise_mw = milliwatts(budget.phy.noise_floor_dbm);
        let capture = 10f64.powf(budget.phy.capture_threshold_db / 10.0);
        let fixed_loss = self.fixed_loss(channel);
        let latency = self.latency_ticks(channel);
        let mut receivers = std::mem::take(&mut self.receivers);
        let mut bytes = Vec::new();
        for index in 0..self.phy.as_ref().map_or(0, |p| p.on_air.len()) {
            let Some(phy) = self.phy.as_mut() else {
                return;
            };
            if !ended(&phy.on_air[index]) {
                continue;
            }
            phy.on_air[index].decided = true;
            let t = phy.on_air[index].clone();
            let Some(on_air) = t.on_air else {
                continue;
            };
            receivers.clear();
            let mut lost_to = RadioCounters::default();
            for r in &phy.receptions[t.receptions.clone()] {
                match r.fate {
                    Fate::Bystander => continue,
                    Fate::Below => {
                        lost_to.lost_below_sensitivity += 1;
                        continue;
                    }
                    Fate::Blocked => {
                        lost_to.lost_blocked += 1;
                        continue;
                    }
                    Fate::Open => {}
                }
                // A receiver on the air itself on this channel hears nothing (half-duplex).
                let deaf = phy.sending[r.to as usize]
                    .iter()
                    .any(|own| own.start_ns < on_air.end_ns && own.end_ns > on_air.start_ns);
                let heard = Heard {
                    on_air,
                    power_mw: r.power_mw,
                };
                let interference_mw = phy.hearing[r.to as usize].overlapping_mw(heard);
                if deaf || !captured(r.power_mw, noise_mw, interference_mw, capture) {
                    lost_to.lost_collided += 1;
                    continue;
                }
                let curve = gain * r.power_mw / (noise_mw + interference_mw);
                let error = if curve >= clear_curve {
                    0.0
                } else {
                    error_rate::packet_error_rate(budget.phy.modulation, curve, t.bits)
                };
                if lost(&mut self.rng, error) {
                    lost_to.lost_faded += 1;
                } else if lost(&mut self.rng, fixed_loss) {
                    lost_to.lost_loss_draw += 1;
                } else {
                    receivers.push(r.to);
                }
            }
            bytes.clear();
            bytes.extend_from_slice(&phy.bytes[t.frame.bytes.clone()]);
            self.count(t.frame.from_slot, channel, |k| k.add(&lost_to));
            if receivers.is_empty() {
                continue;
            }
            let due = on_air.end_ns.div_ceil(TICK_NS).saturating_add(latency);
            self.hand_out_or_file(now, world, due, t.frame, &bytes, &receivers);
        }
        self.receivers = receivers;
    }
}

impl PhyState {
    /// Notes whether a mesh lies within the box of `world`'s agents (and `base_m`): the
    /// step's links are then looked up.
    pub(in crate::router) fn look_for_meshes(
        &mut self,
        world: &WorldView,
        base_m: Option<[f64; 3]>,
    ) {
        let Some(sight) = &self.sight else {
            self.sight_near = false;
            return;
        };
        let mut low = [f64::INFINITY; 3];
        let mut high = [f64::NEG_INFINITY; 3];
        let mut unplaced = false;
        for at in world.positions_m.iter().chain(base_m.iter()) {
            unplaced |= !at.iter().all(|c| c.is_finite());
            for k in 0..3 {
                low[k] = low[k].min(at[k]);
                high[k] = high[k].max(at[k]);
            }
        }
        // A position that is not a number sees nothing: its links go to the test.
        self.sight_near = unplaced || sight.may_block_within(low, high);
    }

    /// Fills every receiver's [`Interference`] with the frames on `channel` on the air.
    fn hear(&mut self, channel: Channel) {
        for hearing in &mut self.hearing {
            hearing.clear();
        }
        for sending in &mut self.sending {
            sending.clear();
        }
        for t in self.on_air.iter().filter(|t| t.frame.channel == channel) {
            let Some(on_air) = t.on_air else {
                continue;
            };
            if let Some(sending) = self.sending.get_mut(t.frame.from_slot) {
                sending.push(on_air);
            }
            for r in &self.receptions[t.receptions.clone()] {
                if let Some(hearing) = self.hearing.get_mut(r.to as usize) {
                    hearing.add(Heard {
                        on_air,
                        power_mw: r.power_mw,
                    });
                }
            }
        }
        for hearing in &mut self.hearing {
            hearing.prepare();
        }
    }

    /// Forgets decided frames that can overlap no open frame, and no frame or carrier sense
    /// still to come (those are at `horizon_ns` or later), and compacts the arenas.
    fn prune(&mut self, horizon_ns: u64) {
        let open_from_ns = self
            .on_air
            .iter()
            .filter(|t| !t.decided)
            .filter_map(|t| t.on_air.map(|on| on.start_ns))
            .min()
            .unwrap_or(u64::MAX)
            .min(horizon_ns);
        let keep =
            |t: &Transmission| !t.decided || t.on_air.is_some_and(|on| on.end_ns > open_from_ns);
        if self.on_air.iter().all(keep) {
            return;
        }
        self.on_air.retain(keep);
        // The indices moved: the frames on the air, again.
        for sent in &mut self.sent {
            sent.clear();
        }
        for (index, t) in self.on_air.iter().enumerate() {
            if t.on_air.is_some() {
                self.sent[channel_index(t.frame.channel)].push(index);
            }
        }
        // The arenas are compacted once what they hold of forgotten frames outweighs the
        // rest: copying every step would cost as much as the air itself.
        let live: usize = self.on_air.iter().map(|t| t.receptions.len()).sum();
        if self.receptions.len() < 2 * live + 1024 {
            return;
        }
        self.next_receptions.clear();
        self.next_bytes.clear();
        for t in &mut self.on_air {
            let receptions_at = self.next_receptions.len();
            self.next_receptions
                .extend_from_slice(&self.receptions[t.receptions.clone()]);
            t.receptions = receptions_at..self.next_receptions.len();
            let bytes_at = self.next_bytes.len();
            self.next_bytes
                .extend_from_slice(&self.bytes[t.frame.bytes.clone()]);
            t.frame.bytes = bytes_at..self.next_bytes.len();
        }
        std::mem::swap(&mut self.receptions, &mut self.next_receptions);
        std::mem::swap(&mut self.bytes, &mut self.next_bytes);
    }
}

/// A link to look up: the channel's index, each end's id and position, the tick its frame
/// was sent at.
struct LinkAsked {
    channel: usize,
    from: (u32, [f64; 3]),
    to: (u32, [f64; 3]),
    sent_tick: u64,
}

/// The agent id and position of slot `to` (UAVs by slot, then the base station).
fn agent_at(
    base: Option<(u32, [f64; 3])>,
    uav_ids: &[u32],
    world: &WorldView,
    to: u32,
) -> (u32, [f64; 3]) {
    match base {
        Some((id, at)) if to as usize == uav_ids.len() => (id, at),
        _ => (
            uav_ids.get(to as usize).copied().unwrap_or(0),
            world
                .positions_m
                .get(to as usize)
                .copied()
                .unwrap_or([f64::NAN; 3]),
        ),
    }
}

/// The squared distance within which a frame in line of sight on a channel without a
/// capacity (no interference) arrives above the sensitivity and where its error curve is
/// clear, whatever the shadowing (it is clamped to ±4σ), m²; 0 when no distance is. A hair
/// short of the bound, so that rounding cannot put a link inside it that the full
/// computation would lose.
fn sure_distance2_m2(phy: &model::phy::ChannelPhy) -> f64 {
    let clear_db = 10.0 * error_rate::clear_sinr(phy.modulation).log10();
    let needed_dbm = phy
        .sensitivity_dbm
        .max(phy.noise_floor_dbm + clear_db - curve_gain_db(phy));
    let worst_shadowing_db = crate::propagation::MAX_SIGMAS * phy.shadowing_sigma_db;
    let margin_db = phy.tx_power_dbm - worst_shadowing_db - needed_dbm - phy.reference_loss_db;
    // Also when a setting is not a number: no shortcut then.
    if margin_db.is_nan() || margin_db <= 1e-6 {
        return 0.0;
    }
    let d_m =
        phy.reference_distance_m * 10f64.powf((margin_db - 1e-6) / (10.0 * phy.path_loss_exponent));
    let d2 = d_m * d_m * (1.0 - 1e-9);
    if d2.is_finite() { d2 } else { 0.0 }
}

/// What `phy`'s error curve takes over the SINR, dB: B/R for BPSK and FSK (their curves are
/// in Eb/N0, the noise floor is over the bandwidth); 0 for O-QPSK and without a bit rate.
fn curve_gain_db(phy: &model::phy::ChannelPhy) -> f64 {
    match (phy.modulation, phy.bit_rate_bps) {
        (model::phy::Modulation::Oqpsk, _) | (_, None) => 0.0,
        (_, Some(rate)) => 10.0 * (phy.bandwidth_hz / rate).log10(),
    }
}

#[cfg(test)]
mod tests;
