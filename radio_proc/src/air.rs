//! A channel with a capacity: how long a frame takes on the air, how a transmitter's frames
//! queue for it, how transmitters share it, and which frames overlapping at a receiver
//! survive.
//!
//! - **Airtime**: `8·(message + overhead) / bit rate`, in whole nanoseconds (rounded up).
//! - **Sharing**: IEEE 802.15.4's unslotted CSMA-CA (IEEE 802.15.4-2006 §7.5.1.4). A frame
//!   reaches its radio at a random time within `ready_jitter_s` of its tick (radios' clocks
//!   are not the simulation's). At the head of its transmitter's queue it waits a seeded random 0..2^BE − 1 backoff slots
//!   (BE from `backoff_exponent`), then senses the channel: busy when the transmitter
//!   receives some frame at or above `cca_threshold_dbm`. Idle: it goes on air after the
//!   turnaround. Busy: BE grows by one (up to `max_backoff_exponent`) and it backs off again;
//!   after `max_backoffs` busy tries it is dropped (a channel access failure). Without carrier
//!   sense the frame goes after its first backoff (ALOHA with random backoff). Transmitters
//!   that sense within one turnaround of each other both go: the vulnerable window.
//! - **Queue**: a transmitter sends one frame at a time; its next frame contends once the one
//!   before has ended. A frame that finds `queue_frames` frames already waiting behind the
//!   one contending or on air is dropped.
//! - **Interference** (the rule the tests check): at a receiver, a frame survives collision
//!   when `P / (N + Σ I) ≥ capture threshold`, where `P` is its received power, `N` the noise
//!   floor and `Σ I` the received power of every other frame on the channel whose time on air
//!   overlaps its own at all (mW, summed however briefly each overlaps: the worst moment
//!   bound). Without any overlapping frame it cannot collide; either way the error curve is
//!   then drawn at that SINR. Frames beyond an interferer's reach (below the sensitivity
//!   whatever the shadowing) add no interference, and a transmitter still hears frames while
//!   it sends (the radio is not taken as half-duplex).
//!
//! The channel is a discrete-event simulation in simulated time, nanoseconds from tick 0 so
//! that every comparison is exact. Events (a frame sensing the channel) run in time order,
//! ties by the order they were made, and only below a horizon: the start of the tick whose
//! frames have not been routed yet, since those sense no earlier than it.

use model::phy::ChannelPhy;
use model::rng::Rng;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

/// Nanoseconds in a tick (2.5 ms).
pub const TICK_NS: u64 = 2_500_000;

/// When a frame is on the air.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OnAir {
    /// It starts, ns.
    pub start_ns: u64,
    /// It ends, ns (equal to the start without a capacity).
    pub end_ns: u64,
}

/// What became of a frame that contended for the air.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// It went on the air.
    Sent(OnAir),
    /// It found the channel busy at every try and was dropped.
    Failed,
    /// Its sender died before it went on the air; it was dropped from the queue.
    Dropped,
}

/// A frame waiting in its transmitter's queue.
#[derive(Debug, Clone, Copy)]
struct Waiting {
    /// The caller's name for it.
    key: u64,
    /// When it was handed over, ns.
    ready_ns: u64,
    airtime_ns: u64,
    /// Busy channels found so far, and the backoff exponent now.
    busy_tries: u32,
    exponent: u32,
}

/// One channel's air.
#[derive(Debug, Clone)]
pub struct ChannelAir {
    /// Bits a second; `None`: frames take no airtime and never queue.
    bit_rate_bps: Option<f64>,
    overhead_bytes: u64,
    queue_frames: usize,
    slot_ns: u64,
    min_exponent: u32,
    max_exponent: u32,
    max_backoffs: u32,
    carrier_sense: bool,
    turnaround_ns: u64,
    jitter_ns: u64,
    /// Each transmitter's queue, by sender slot: the head contends, or is on the air until
    /// `busy_until_ns`.
    queues: Vec<VecDeque<Waiting>>,
    /// When each transmitter's last frame on the air ends, ns.
    busy_until_ns: Vec<u64>,
    /// Transmitters whose head senses the channel at a time: (time ns, order made, sender).
    events: BinaryHeap<Reverse<(u64, u64, usize)>>,
    made: u64,
}

impl ChannelAir {
    /// The air of a channel of `phy` for `senders` transmitters.
    pub fn new(phy: &ChannelPhy, senders: usize) -> Self {
        let ns = |s: f64| (s * 1e9).round() as u64;
        Self {
            bit_rate_bps: phy.bit_rate_bps,
            overhead_bytes: u64::from(phy.overhead_bytes),
            queue_frames: phy.queue_frames as usize,
            slot_ns: ns(phy.backoff_slot_s),
            min_exponent: phy.backoff_exponent.min(16),
            max_exponent: phy
                .max_backoff_exponent
                .min(16)
                .max(phy.backoff_exponent.min(16)),
            max_backoffs: phy.max_backoffs,
            carrier_sense: phy.carrier_sense,
            turnaround_ns: ns(phy.turnaround_s),
            jitter_ns: ns(phy.ready_jitter_s),
            queues: vec![VecDeque::new(); senders],
            busy_until_ns: vec![0; senders],
            events: BinaryHeap::new(),
            made: 0,
        }
    }

    /// True when frames take airtime (the channel has a bit rate).
    pub fn has_capacity(&self) -> bool {
        self.bit_rate_bps.is_some()
    }

    /// Bits a frame of `message_bytes` takes on the air.
    pub fn frame_bits(&self, message_bytes: usize) -> u64 {
        8 * (message_bytes as u64 + self.overhead_bytes)
    }

    /// Time on air of a frame of `message_bytes`, ns.
    pub fn airtime_ns(&self, message_bytes: usize) -> u64 {
        match self.bit_rate_bps {
            None => 0,
            // At least a nanosecond: on a channel with a bit rate every frame takes time.
            Some(rate) => {
                (((self.frame_bits(message_bytes) as f64) * 1e9 / rate).ceil() as u64).max(1)
            }
        }
    }

    /// Queues a frame of `message_bytes` that `sender` hands over at `ready_ns`, named
    /// `key`: false when the sender's queue is full (dropped, no draw). Frames of one sender
    /// come in time order, and the events before `ready_ns` must have run (the queue is
    /// then as it is at that time). The frame contends once [`Self::run_until`] reaches its
    /// time.
    pub fn enqueue(
        &mut self,
        sender: usize,
        key: u64,
        mut ready_ns: u64,
        message_bytes: usize,
        rng: &mut Rng,
    ) -> bool {
        let airtime_ns = self.airtime_ns(message_bytes);
        if self.jitter_ns > 0 {
            ready_ns = ready_ns.saturating_add(rng.next_u64() % self.jitter_ns);
        }
        let on_air = self
            .busy_until_ns
            .get(sender)
            .is_some_and(|end| *end > ready_ns);
        let Some(queue) = self.queues.get_mut(sender) else {
            return false;
        };
        // One contending or on air and `queue_frames` waiting.
        if queue.len() + usize::from(on_air) > self.queue_frames {
            return false;
        }
        queue.push_back(Waiting {
            key,
            ready_ns,
            airtime_ns,
            busy_tries: 0,
            exponent: self.min_exponent,
        });
        if queue.len() == 1 {
            let free_ns = self.busy_until_ns[sender].max(ready_ns);
            self.contend_at(sender, free_ns, self.min_exponent, rng);
        }
        true
    }

    /// The earliest time a frame senses the channel, ns; `None` when none waits.
    pub fn next_event_ns(&self) -> Option<u64> {
        self.events.peek().map(|Reverse((t, _, _))| *t)
    }

    /// The earliest a waiting frame can end on the air, ns: were a frame of its sender's
    /// queue to find the channel idle at the sender's next sensing (the head may be dropped
    /// there and the next one go at once: the shortest in the queue bounds them all).
    /// Nothing the air does before then can be seen in an inbox.
    pub fn earliest_end_ns(&self) -> Option<u64> {
        self.events
            .iter()
            .filter_map(|Reverse((t, _, sender))| {
                let queue = self.queues.get(*sender)?;
                let shortest = queue.iter().map(|w| w.airtime_ns).min()?;
                Some(
                    t.saturating_add(self.turnaround_ns)
                        .saturating_add(shortest),
                )
            })
            .min()
    }

    /// The next event before `horizon_ns`: the sender whose head senses the channel, and
    /// when; `None` when none is due before it.
    pub fn next_event_before(&self, horizon_ns: u64) -> Option<(usize, u64)> {
        self.events
            .peek()
            .map(|Reverse((t, _, sender))| (*sender, *t))
            .filter(|(_, t)| *t < horizon_ns)
    }

    /// Runs the next event ([`Self::next_event_before`]) with the channel `busy` or not for
    /// its sender then, or with its sender `dead`: what became of its frame, when it went on
    /// the air or was dropped.
    pub fn sense(&mut self, busy: bool, dead: bool, rng: &mut Rng) -> Option<(u64, Access)> {
        let Reverse((t, _, sender)) = self.events.pop()?;
        let head = self.queues.get_mut(sender)?.front_mut()?;
        if dead {
            let key = head.key;
            self.queues[sender].pop_front();
            self.next_head(sender, t, rng);
            return Some((key, Access::Dropped));
        }
        if self.carrier_sense && busy {
            head.busy_tries += 1;
            head.exponent = (head.exponent + 1).min(self.max_exponent);
            if head.busy_tries > self.max_backoffs {
                let key = head.key;
                self.queues[sender].pop_front();
                self.next_head(sender, t, rng);
                return Some((key, Access::Failed));
            }
            let exponent = head.exponent;
            self.contend_at(sender, t, exponent, rng);
            return None;
        }
        let (key, airtime_ns) = (head.key, head.airtime_ns);
        self.queues[sender].pop_front();
        let start_ns = t.saturating_add(self.turnaround_ns);
        let end_ns = start_ns.saturating_add(airtime_ns);
        self.busy_until_ns[sender] = end_ns;
        self.next_head(sender, end_ns, rng);
        Some((key, Access::Sent(OnAir { start_ns, end_ns })))
    }

    /// Runs every event before `horizon_ns` in time order: `busy(sender, t)` says whether
    /// `sender` hears a frame at `t`; `done(key, access)` learns what became of each frame.
    pub fn run_until(
        &mut self,
        horizon_ns: u64,
        rng: &mut Rng,
        mut busy: impl FnMut(usize, u64) -> bool,
        mut done: impl FnMut(u64, Access),
    ) {
        while let Some((sender, t)) = self.next_event_before(horizon_ns) {
            let is_busy = busy(sender, t);
            if let Some((key, access)) = self.sense(is_busy, false, rng) {
                done(key, access);
            }
        }
    }

    /// The sender's next frame, if any, contends from `free_ns` (or when it was handed over).
    fn next_head(&mut self, sender: usize, free_ns: u64, rng: &mut Rng) {
        if let Some(next) = self.queues[sender].front() {
            let from_ns = free_ns.max(next.ready_ns);
            let exponent = next.exponent;
            self.contend_at(sender, from_ns, exponent, rng);
        }
    }

    /// The sender's head senses the channel after a backoff of 0..2^exponent − 1 slots from
    /// `from_ns`.
    fn contend_at(&mut self, sender: usize, from_ns: u64, exponent: u32, rng: &mut Rng) {
        let slots = 1u64 << exponent;
        let backoff_ns = if slots > 1 && self.slot_ns > 0 {
            (rng.next_u64() % slots) * self.slot_ns
        } else {
            0
        };
        self.made += 1;
        self.events.push(Reverse((
            from_ns.saturating_add(backoff_ns),
            self.made,
            sender,
        )));
    }
}

/// A frame heard at one receiver: when it was on air and how strong, for the interference of
/// the others.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heard {
    /// On the air.
    pub on_air: OnAir,
    /// Received power, mW.
    pub power_mw: f64,
}

/// The frames one receiver hears on one channel, for the interference sums: sorted by start
/// and by end, with running sums of power in each order.
#[derive(Debug, Default, Clone)]
pub struct Interference {
    by_start: Vec<(u64, f64)>,
    by_end: Vec<(u64, f64)>,
}

impl Interference {
    /// Empties it, keeping the space.
    pub fn clear(&mut self) {
        self.by_start.clear();
        self.by_end.clear();
    }

    /// Adds a frame the receiver hears.
    pub fn add(&mut self, heard: Heard) {
        self.by_start.push((heard.on_air.start_ns, heard.power_mw));
        self.by_end.push((heard.on_air.end_ns, heard.power_mw));
    }

    /// Sorts and sums, once every frame is in: each entry's power becomes the sum up to and
    /// including it.
    pub fn prepare(&mut self) {
        for list in [&mut self.by_start, &mut self.by_end] {
            // Ties by power, so that the order (and the sums' rounding) is fixed.
            list.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
            let mut sum = 0.0;
            for entry in list.iter_mut() {
                sum += entry.1;
                entry.1 = sum;
            }
        }
    }

    /// The power of every heard frame overlapping `frame` but `frame` itself (which must
    /// have been added), mW: those that start before it ends less those that end before it
    /// starts (each of those started before it ended too). Exactly 0 when none overlaps: the
    /// counts decide that, not the difference of the sums.
    pub fn overlapping_mw(&self, frame: Heard) -> f64 {
        let OnAir { start_ns, end_ns } = frame.on_air;
        if start_ns == end_ns {
            // No airtime: it overlaps nothing.
            return 0.0;
        }
        let started = self.by_start.partition_point(|(t, _)| *t < end_ns);
        let ended = self.by_end.partition_point(|(t, _)| *t <= start_ns);
        if started <= ended + 1 {
            return 0.0;
        }
        let sum = |list: &[(u64, f64)], n: usize| if n == 0 { 0.0 } else { list[n - 1].1 };
        (sum(&self.by_start, started) - sum(&self.by_end, ended) - frame.power_mw).max(0.0)
    }
}

/// Whether a frame survives the others on the air: `power_mw / (noise_mw + interference_mw)`
/// at or above the capture threshold (linear), or no interference at all.
pub fn captured(power_mw: f64, noise_mw: f64, interference_mw: f64, capture: f64) -> bool {
    interference_mw <= 0.0 || power_mw >= capture * (noise_mw + interference_mw)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phy(bit_rate_bps: Option<f64>, queue_frames: u32, backoff_exponent: u32) -> ChannelPhy {
        ChannelPhy {
            ready_jitter_s: 0.0,
            bit_rate_bps,
            overhead_bytes: 17,
            queue_frames,
            backoff_slot_s: 320e-6,
            backoff_exponent,
            ..ChannelPhy::short_range()
        }
    }

    #[test]
    fn airtime_is_the_bits_over_the_rate() {
        let air = ChannelAir::new(&phy(Some(250_000.0), 8, 3), 1);
        // 33 + 17 bytes at 250 kbit/s: 400 bits, 1.6 ms.
        assert_eq!(air.airtime_ns(33), 1_600_000);
        // 1 + 17 bytes, 144 bits, 576 µs exactly; at 300 kbit/s 480 µs.
        assert_eq!(air.airtime_ns(1), 576_000);
        let odd = ChannelAir::new(&phy(Some(300_000.0), 8, 3), 1);
        assert_eq!(odd.airtime_ns(1), 480_000);
        // 7 bits more than 144: rounded up to the nanosecond.
        let seven = ChannelAir::new(&phy(Some(7e6), 8, 3), 1);
        assert_eq!(seven.airtime_ns(1), 20_572);
        assert_eq!(ChannelAir::new(&phy(None, 8, 3), 1).airtime_ns(100), 0);
    }

    /// Runs `air` to `horizon_ns` with a channel that is `busy` for everyone; returns what
    /// became of each key.
    fn run(air: &mut ChannelAir, horizon_ns: u64, rng: &mut Rng, busy: bool) -> Vec<(u64, Access)> {
        let mut out = Vec::new();
        air.run_until(
            horizon_ns,
            rng,
            |_, _| busy,
            |key, access| out.push((key, access)),
        );
        out
    }

    fn sent(start_ns: u64, end_ns: u64) -> Access {
        Access::Sent(OnAir { start_ns, end_ns })
    }

    #[test]
    fn a_senders_frames_go_one_after_the_other_and_overflow_is_dropped() {
        // No backoff, no turnaround: exact queueing. 400-bit frames at 250 kbit/s: 1.6 ms.
        let p = ChannelPhy {
            turnaround_s: 0.0,
            ..phy(Some(250_000.0), 2, 0)
        };
        let mut air = ChannelAir::new(&p, 2);
        let mut rng = Rng::for_stream(1, 1);
        for key in 0..3 {
            assert!(air.enqueue(0, key, 0, 33, &mut rng));
        }
        // One contending and two waiting: the fourth is dropped.
        assert!(!air.enqueue(0, 3, 0, 33, &mut rng));
        assert!(air.enqueue(1, 10, 0, 33, &mut rng));
        assert_eq!(air.next_event_ns(), Some(0));
        // Events run below the horizon only.
        let first = run(&mut air, 1_600_000, &mut rng, false);
        assert_eq!(
            first,
            vec![(0, sent(0, 1_600_000)), (10, sent(0, 1_600_000))]
        );
        let rest = run(&mut air, 10_000_000, &mut rng, false);
        assert_eq!(
            rest,
            vec![
                (1, sent(1_600_000, 3_200_000)),
                (2, sent(3_200_000, 4_800_000))
            ]
        );
        // An idle sender's frame starts when it is handed over.
        assert!(air.enqueue(1, 11, 9_000_000, 33, &mut rng));
        assert_eq!(
            run(&mut air, 20_000_000, &mut rng, false),
            vec![(11, sent(9_000_000, 10_600_000))]
        );
        assert_eq!(air.next_event_ns(), None);
    }

    #[test]
    fn a_busy_channel_is_tried_again_with_a_growing_backoff_then_given_up() {
        let p = ChannelPhy {
            turnaround_s: 0.0,
            max_backoffs: 4,
            ..phy(Some(250_000.0), 8, 3)
        };
        let mut air = ChannelAir::new(&p, 1);
        let mut rng = Rng::for_stream(2, 2);
        assert!(air.enqueue(0, 7, 0, 33, &mut rng));
        let mut times = Vec::new();
        let mut failed = Vec::new();
        air.run_until(
            u64::MAX,
            &mut rng,
            |_, t| {
                times.push(t);
                true
            },
            |key, access| failed.push((key, access)),
        );
        // The first try and four more, each a whole number of slots after the one before,
        // within 2^BE slots for BE 3, 4, 5, 5.
        assert_eq!(times.len(), 5);
        for (k, pair) in times.windows(2).enumerate() {
            let wait = pair[1] - pair[0];
            assert_eq!(wait % 320_000, 0);
            assert!(wait / 320_000 < 1 << (4 + k as u32).min(5), "{wait}");
        }
        assert_eq!(failed, vec![(7, Access::Failed)]);
        // Without carrier sense it goes after its first backoff, busy or not.
        let aloha = ChannelPhy {
            carrier_sense: false,
            ..p
        };
        let mut air = ChannelAir::new(&aloha, 1);
        assert!(air.enqueue(0, 8, 0, 33, &mut rng));
        let out = run(&mut air, u64::MAX, &mut rng, true);
        assert!(matches!(out[..], [(8, Access::Sent(_))]));
    }

    #[test]
    fn the_backoff_is_a_whole_number_of_slots_below_two_to_the_exponent() {
        let p = ChannelPhy {
            turnaround_s: 0.0,
            ..phy(Some(250_000.0), 4096, 3)
        };
        let mut air = ChannelAir::new(&p, 1000);
        let mut rng = Rng::for_stream(3, 9);
        for sender in 0..1000 {
            assert!(air.enqueue(sender, sender as u64, 1_000_000, 33, &mut rng));
        }
        let mut seen = [0u32; 8];
        for (_, access) in run(&mut air, u64::MAX, &mut rng, false) {
            let Access::Sent(on) = access else {
                panic!("dropped");
            };
            let backoff_ns = on.start_ns - 1_000_000;
            assert_eq!(backoff_ns % 320_000, 0);
            seen[(backoff_ns / 320_000) as usize] += 1;
        }
        // Every slot is used, near evenly (125 each).
        assert!(seen.iter().all(|n| (80..170).contains(n)), "{seen:?}");
    }

    #[test]
    fn the_earliest_end_is_the_shortest_frame_a_sender_may_send_next() {
        // A 256-byte frame (about 34 ms at 64 kbit/s) ahead of a 1-byte one (2.3 ms): the
        // head may be dropped at its sensing and the short one go at once.
        let p = ChannelPhy {
            turnaround_s: 0.0,
            ..phy(Some(64_000.0), 8, 0)
        };
        let mut air = ChannelAir::new(&p, 1);
        let mut rng = Rng::for_stream(6, 6);
        assert!(air.enqueue(0, 1, 1_000_000, 256, &mut rng));
        assert!(air.enqueue(0, 2, 1_000_000, 1, &mut rng));
        let short_ns = air.airtime_ns(1);
        assert_eq!(air.earliest_end_ns(), Some(1_000_000 + short_ns));
        // A dead sender's frames are dropped one by one, and the queue empties.
        assert_eq!(air.sense(false, true, &mut rng), Some((1, Access::Dropped)));
        assert_eq!(air.sense(false, true, &mut rng), Some((2, Access::Dropped)));
        assert_eq!(air.next_event_ns(), None);
        // On a channel with a bit rate even an empty frame takes a nanosecond.
        let bare = ChannelPhy {
            overhead_bytes: 0,
            ..p
        };
        assert_eq!(ChannelAir::new(&bare, 1).airtime_ns(0), 1);
    }

    #[test]
    fn the_turnaround_delays_the_start() {
        let p = phy(Some(250_000.0), 8, 0);
        let mut air = ChannelAir::new(&p, 1);
        let mut rng = Rng::for_stream(4, 4);
        assert!(air.enqueue(0, 1, 0, 33, &mut rng));
        assert_eq!(
            run(&mut air, 1, &mut rng, false),
            vec![(1, sent(192_000, 1_792_000))]
        );
    }

    fn heard(start_ns: u64, end_ns: u64, power_mw: f64) -> Heard {
        Heard {
            on_air: OnAir { start_ns, end_ns },
            power_mw,
        }
    }

    #[test]
    fn interference_sums_every_frame_overlapping_and_no_other() {
        let frames = [
            heard(0, 10, 1.0),   // the frame asked about
            heard(5, 15, 2.0),   // overlaps its end
            heard(0, 3, 4.0),    // overlaps its start
            heard(10, 20, 8.0),  // starts as it ends: no overlap
            heard(20, 30, 16.0), // after
            heard(2, 4, 32.0),   // within
        ];
        let mut i = Interference::default();
        for f in frames {
            i.add(f);
        }
        i.prepare();
        assert_eq!(i.overlapping_mw(frames[0]), 2.0 + 4.0 + 32.0);
        // The frame after: overlapped by the one starting at 10 only.
        assert_eq!(i.overlapping_mw(frames[4]), 0.0);
        assert_eq!(i.overlapping_mw(frames[3]), 2.0);
        // A brute-force sum agrees on random sets.
        let mut rng = Rng::for_stream(5, 5);
        for _ in 0..50 {
            let mut i = Interference::default();
            let set: Vec<Heard> = (0..40)
                .map(|_| {
                    let start = rng.next_u64() % 1000;
                    heard(start, start + 1 + rng.next_u64() % 100, rng.uniform())
                })
                .collect();
            for f in &set {
                i.add(*f);
            }
            i.prepare();
            for f in &set {
                let brute: f64 = set
                    .iter()
                    .filter(|g| !std::ptr::eq(*g, f))
                    .filter(|g| {
                        g.on_air.start_ns < f.on_air.end_ns && g.on_air.end_ns > f.on_air.start_ns
                    })
                    .map(|g| g.power_mw)
                    .sum();
                assert!((i.overlapping_mw(*f) - brute).abs() < 1e-12, "{brute}");
            }
        }
    }

    #[test]
    fn a_frame_is_captured_above_the_threshold_over_noise_and_interference() {
        let capture = 10f64.powf(6.0 / 10.0);
        assert!(captured(1.0, 0.0, 0.0, capture));
        // 6 dB over the interference exactly: captured; a hair under: lost.
        assert!(captured(capture, 0.0, 1.0, capture));
        assert!(!captured(capture * 0.999, 0.0, 1.0, capture));
        // Noise counts with it.
        assert!(!captured(capture, 0.5, 0.5 + 1e-9, capture));
    }
}
