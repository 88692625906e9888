use super::super::{Router, Uplink, WorldView};
use crate::propagation::{Propagation as _, channel_index};
use model::mission::{PropagationModel, RadioParams};
use model::phy::{ChannelPhy, LogDistanceParams};
use model::radio::{Channel, Destination, RadioCounters, inbox_frames_for};
use model::rng::Rng;

const BASE: u32 = 1000;

/// A `logDistance` radio whose channels both get `phy`.
fn params(phy: ChannelPhy) -> RadioParams {
    RadioParams {
        short_latency_s: 0.0025,
        long_latency_s: 0.0025,
        max_frames_per_tick: 8,
        propagation: PropagationModel::LogDistance(LogDistanceParams {
            short: phy,
            long: phy,
            line_of_sight: false,
        }),
        ..RadioParams::default()
    }
}

/// No shadowing, no backoff, no jitter, no turnaround, 100 kbit/s, no overhead: exact
/// airtime.
fn plain() -> ChannelPhy {
    ChannelPhy {
        shadowing_sigma_db: 0.0,
        backoff_exponent: 0,
        ready_jitter_s: 0.0,
        turnaround_s: 0.0,
        bit_rate_bps: Some(100_000.0),
        overhead_bytes: 0,
        ..ChannelPhy::short_range()
    }
}

use super::super::tests::world;

/// [`super::super::tests::uplink`] of frames given as owned bytes.
fn uplink(tick: u64, slot: u32, frames: &[(Destination, Vec<u8>)]) -> Uplink {
    let frames: Vec<(Destination, &[u8])> =
        frames.iter().map(|(d, b)| (*d, b.as_slice())).collect();
    super::super::tests::uplink(tick, slot, &frames)
}

/// Steps `now` with `uplinks`; returns (receiver, sender id, seq) delivered.
fn step(
    router: &mut Router,
    now: u64,
    w: &WorldView,
    uplinks: &mut [Uplink],
) -> Vec<(u32, u32, u32)> {
    let mut got = Vec::new();
    if let Some((header, payload)) = router.step(now, w, uplinks) {
        for r in 0..header.receiver_count {
            for f in inbox_frames_for(&header, payload, r).unwrap() {
                got.push((r, f.from, f.seq));
            }
        }
    }
    got
}

#[test]
fn airtime_and_queueing_set_when_each_frame_arrives() {
    // Three frames of 100 bytes (8 ms each at 100 kbit/s) sent at tick 0 by slot 0 to slot 1,
    // 10 m apart: they end at 8, 16 and 24 ms, ticks 3.2, 6.4 and 9.6, so they are due at
    // ⌈end⌉ + 1 tick: 5, 8 and 11.
    let w = world(&[[0.0; 3], [10.0, 0.0, 0.0]]);
    let mut r = Router::new(params(plain()), 1, vec![1, 2], None);
    let frames: Vec<(Destination, Vec<u8>)> = (0..3)
        .map(|_| (Destination::Uav(2), vec![7u8; 100]))
        .collect();
    let mut arrivals = Vec::new();
    let mut sends = vec![uplink(0, 0, &frames)];
    for now in 1..20 {
        let mut due: Vec<Uplink> = if now == 1 {
            std::mem::take(&mut sends)
        } else {
            Vec::new()
        };
        for (to, from, seq) in step(&mut r, now, &w, &mut due) {
            arrivals.push((now, to, from, seq));
        }
        if now == 1 {
            // Frames on the air keep the radio awake: the first is decided and due at 5.
            assert_eq!(r.next_due_tick(), 5);
        }
    }
    assert_eq!(arrivals, vec![(5, 1, 1, 0), (8, 1, 1, 1), (11, 1, 1, 2)]);
    let c = r.counters()[0];
    assert_eq!((c.sent, c.delivered, c.lost()), (3, 3, 0));
    assert_eq!(r.next_due_tick(), u64::MAX);
}

#[test]
fn a_full_queue_drops_and_counts_each_addressee() {
    // A queue of one behind the frame on air: of four frames sent at once two go.
    let phy = ChannelPhy {
        queue_frames: 1,
        ..plain()
    };
    let w = world(&[[0.0; 3], [10.0, 0.0, 0.0], [0.0, 10.0, 0.0]]);
    let mut r = Router::new(params(phy), 1, vec![1, 2, 3], None);
    let frames: Vec<(Destination, Vec<u8>)> = (0..4)
        .map(|_| (Destination::Broadcast, vec![1u8; 10]))
        .collect();
    let mut sends = vec![uplink(0, 0, &frames)];
    let mut delivered = 0;
    for now in 1..20 {
        let mut due: Vec<Uplink> = if now == 1 {
            std::mem::take(&mut sends)
        } else {
            Vec::new()
        };
        delivered += step(&mut r, now, &w, &mut due).len();
    }
    let c = r.counters()[0];
    assert_eq!(delivered, 4);
    assert_eq!((c.sent, c.delivered, c.lost_queue_overflow), (4, 4, 4));
}

#[test]
fn below_the_sensitivity_nothing_arrives_and_the_cause_is_counted() {
    let phy = plain();
    let w = world(&[[0.0; 3], [0.0; 3]]);
    let r = Router::new(params(phy), 1, vec![1, 2], None);
    let range_m = r.model.max_range_m(Channel::ShortRange);
    // Just inside the cutoff (no shadowing: the cutoff is the sensitivity's distance).
    let inside = world(&[[0.0; 3], [range_m * 0.999, 0.0, 0.0]]);
    let outside = world(&[[0.0; 3], [range_m * 1.001, 0.0, 0.0]]);
    drop(w);
    for (w, delivered, out_of_range) in [(inside, 1, 0), (outside, 0, 1)] {
        let mut r = Router::new(params(phy), 1, vec![1, 2], None);
        let mut sends = vec![uplink(0, 0, &[(Destination::Uav(2), vec![0u8; 4])])];
        for now in 1..10 {
            let mut due: Vec<Uplink> = if now == 1 {
                std::mem::take(&mut sends)
            } else {
                Vec::new()
            };
            step(&mut r, now, &w, &mut due);
        }
        let c = r.counters()[0];
        assert_eq!(
            (c.delivered, c.lost_out_of_range),
            (delivered, out_of_range)
        );
    }
    // With 1 dB more of required power the link inside is below the sensitivity.
    let deaf = ChannelPhy {
        sensitivity_dbm: phy.sensitivity_dbm + 1.0,
        ..phy
    };
    let at = world(&[[0.0; 3], [range_m * 0.999, 0.0, 0.0]]);
    let mut r = Router::new(params(deaf), 1, vec![1, 2], None);
    let mut sends = vec![uplink(0, 0, &[(Destination::Uav(2), vec![0u8; 4])])];
    for now in 1..10 {
        let mut due: Vec<Uplink> = if now == 1 {
            std::mem::take(&mut sends)
        } else {
            Vec::new()
        };
        step(&mut r, now, &at, &mut due);
    }
    assert_eq!(
        r.counters()[0].lost_out_of_range,
        1,
        "the cutoff shrank with it"
    );
}

/// A load: every sender (slots 1 and up) sends one frame of `bytes` to `destination` every
/// `every` ticks for `ticks` ticks, from a router of seed `seed`.
struct Load {
    seed: u64,
    ticks: u64,
    every: u64,
    bytes: usize,
    destination: Destination,
}

impl Load {
    /// Runs it over a channel of `phy` with the UAVs at `positions`, and a few ticks more
    /// for the air to empty; returns slot 0's deliveries and every agent's counters.
    fn run(&self, positions: &[[f64; 3]], phy: ChannelPhy) -> (u64, Vec<RadioCounters>) {
        let w = world(positions);
        let ids: Vec<u32> = (1..=positions.len() as u32).collect();
        let mut r = Router::new(params(phy), self.seed, ids, None);
        let mut heard = 0;
        for now in 1..self.ticks + 20 {
            let mut ups: Vec<Uplink> = if now <= self.ticks && (now - 1) % self.every == 0 {
                (1..positions.len() as u32)
                    .map(|slot| uplink(now - 1, slot, &[(self.destination, vec![0u8; self.bytes])]))
                    .collect()
            } else {
                Vec::new()
            };
            heard += step(&mut r, now, &w, &mut ups)
                .iter()
                .filter(|(to, _, _)| *to == 0)
                .count() as u64;
        }
        (heard, r.counters().to_vec())
    }
}

/// A receiver at the origin and `senders` UAVs on a circle of 20 m around it.
fn ring(senders: usize) -> Vec<[f64; 3]> {
    let mut positions = vec![[0.0; 3]];
    for k in 0..senders {
        let a = 2.0 * core::f64::consts::PI * k as f64 / senders as f64;
        positions.push([20.0 * a.cos(), 20.0 * a.sin(), 0.0]);
    }
    positions
}

#[test]
fn collisions_come_at_the_rate_the_slotted_backoff_predicts() {
    // Airtime of exactly one backoff slot (25 bytes at 100 kbit/s: 2 ms) and 2^0..: with
    // S = 2^BE slots and a frame a tick from each of n senders of equal power, two frames
    // overlap exactly when they draw the same slot (adjacent slots only touch). The capture
    // threshold of 6 dB cannot be met by equal powers, so a frame reaches the receiver when
    // no other sender drew its slot: (1 − 1/S)^(n − 1).
    let slot_s = 2e-3;
    for (senders, exponent) in [(2usize, 3u32), (4, 3), (4, 2)] {
        let phy = ChannelPhy {
            backoff_slot_s: slot_s,
            backoff_exponent: exponent,
            carrier_sense: false,
            ..plain()
        };
        // 2 ms slots and up to 8 of them: one frame a tick would queue; one every 8 ticks.
        let ticks = 4000;
        let load = Load {
            seed: 11,
            ticks,
            every: 8,
            bytes: 25,
            destination: Destination::Uav(1),
        };
        let (_, counters) = load.run(&ring(senders), phy);
        let s = f64::from(1u32 << exponent);
        let expected = (1.0 - 1.0 / s).powi(senders as i32 - 1);
        // At the receiver in the centre: each sender's deliveries to slot 0 over its sends.
        let sent: u64 = counters[1..].iter().map(|c| c.sent).sum();
        let (delivered_centre, collided_centre) = centre_fates(&counters);
        let rate = delivered_centre as f64 / sent as f64;
        let sigma = (expected * (1.0 - expected) / sent as f64).sqrt();
        assert!(
            (rate - expected).abs() < 4.0 * sigma + 0.01,
            "{senders} senders, {s} slots: {rate} against {expected}"
        );
        assert!(collided_centre > 0);
    }
}

/// The deliveries and collisions of the senders' frames at the centre, from their counters:
/// on a ring the senders also hear each other, so the centre's share is taken from the
/// receiver side: what slot 0 received, and what every sender lost to collisions at it.
fn centre_fates(counters: &[RadioCounters]) -> (u64, u64) {
    let received = counters[0].received;
    let collided: u64 = counters[1..].iter().map(|c| c.lost_collided).sum();
    (received, collided)
}

#[test]
fn a_frame_strong_enough_over_the_others_is_captured() {
    // Two senders whose frames always overlap (no backoff, same start): one 2 m from the
    // receiver, one 20 m away: 30 dB apart with n = 3, well over the 6 dB threshold.
    let w = world(&[[0.0; 3], [2.0, 0.0, 0.0], [-20.0, 0.0, 0.0]]);
    let aloha = ChannelPhy {
        carrier_sense: false,
        ..plain()
    };
    let mut r = Router::new(params(aloha), 1, vec![1, 2, 3], None);
    for now in 1..40 {
        let mut ups: Vec<Uplink> = if now <= 20 {
            vec![
                uplink(now - 1, 1, &[(Destination::Uav(1), vec![0u8; 10])]),
                uplink(now - 1, 2, &[(Destination::Uav(1), vec![0u8; 10])]),
            ]
        } else {
            Vec::new()
        };
        step(&mut r, now, &w, &mut ups);
    }
    let (near, far) = (r.counters()[1], r.counters()[2]);
    assert_eq!((near.sent, near.delivered, near.lost_collided), (20, 20, 0));
    assert_eq!((far.sent, far.delivered, far.lost_collided), (20, 0, 20));
}

#[test]
fn every_frame_and_receiver_within_reach_ends_in_one_counter() {
    // 30 UAVs over 300 m (many links near the edge: faded and below the sensitivity), a
    // base station, shadowing, fixed loss, 250 kbit/s with its backoff and a short queue:
    // every cause at once. Each sender's frames times the live agents within reach must
    // equal its deliveries plus its losses, on each channel and in total.
    // The noise 2 dB over the sensitivity: links near the edge fade (the default's 6 dB
    // margin leaves the 802.15.4 curve no errors above the sensitivity).
    let phy_short = ChannelPhy {
        queue_frames: 2,
        noise_floor_dbm: -93.0,
        ..ChannelPhy::short_range()
    };
    let radio = RadioParams {
        short_loss: 0.05,
        long_loss: 0.02,
        max_frames_per_tick: 8,
        propagation: PropagationModel::LogDistance(LogDistanceParams {
            short: phy_short,
            long: ChannelPhy::long_range(),
            line_of_sight: false,
        }),
        ..RadioParams::default()
    };
    let mut rng = Rng::for_stream(5, 5);
    let n = 30;
    let positions: Vec<[f64; 3]> = (0..n)
        .map(|_| {
            [
                rng.uniform_in(0.0, 300.0),
                rng.uniform_in(0.0, 300.0),
                rng.uniform_in(5.0, 50.0),
            ]
        })
        .collect();
    let mut w = world(&positions);
    let ids: Vec<u32> = (1..=n as u32).collect();
    let mut r = Router::new(radio, 3, ids.clone(), Some((BASE, [150.0, 150.0, 0.0])));
    let reach = r.model;
    let mut expected = vec![[0u64; 2]; n + 1];
    let ticks = 300;
    for now in 1..ticks + 200 {
        // A UAV dies half way: frames to it and on the air to it are lost to its death.
        if now == 150 {
            w.alive[7] = false;
        }
        let mut ups = Vec::new();
        if now <= ticks {
            for slot in 0..n {
                if !w.alive[slot] {
                    continue;
                }
                // A load the backoff spreads some of: every cause shows.
                let mut frames = Vec::new();
                if rng.chance(0.15) {
                    frames.push((Destination::Broadcast, vec![1u8; 40]));
                }
                if rng.chance(0.3) {
                    frames.push((Destination::Uav(ids[(slot + 1) % n]), vec![2u8; 20]));
                }
                if rng.chance(0.2) {
                    frames.push((Destination::BaseStation, vec![3u8; 30]));
                }
                for (d, _) in &frames {
                    let c = channel_index(d.channel());
                    expected[slot][c] += within_reach(&reach, &w, slot, *d, &ids);
                }
                ups.push(uplink(now - 1, slot as u32, &frames));
            }
            if now % 10 == 1 {
                let d = Destination::AllUavs;
                ups.push(uplink(now - 1, n as u32, &[(d, vec![4u8; 16])]));
                let base_m = [150.0, 150.0, 0.0];
                let live = (0..n)
                    .filter(|to| w.alive[*to])
                    .filter(|to| {
                        matches!(
                            reach.reach(Channel::LongRange, base_m, w.positions_m[*to]),
                            crate::propagation::Reach::Within { .. }
                        )
                    })
                    .count() as u64;
                expected[n][1] += live;
            }
        }
        r.step(now, &w, &mut ups);
    }
    // The overloaded long range drains its queues.
    let mut now = ticks + 200;
    while r.next_due_tick() != u64::MAX && now < 100_000 {
        now = r.next_due_tick().max(now + 1);
        r.step(now, &w, &mut []);
    }
    assert_eq!(
        r.next_due_tick(),
        u64::MAX,
        "everything decided and handed out"
    );
    let (published, channels) = r.stats();
    assert_eq!(channels, 2);
    let agents = n + 1;
    let (totals, short, long) = (
        &published[..agents],
        &published[agents..2 * agents],
        &published[2 * agents..],
    );
    let mut causes = RadioCounters::default();
    for slot in 0..agents {
        for (c, on_channel) in [short, long].iter().enumerate() {
            let k = on_channel[slot];
            assert_eq!(
                k.delivered + k.lost(),
                expected[slot][c],
                "slot {slot} channel {c}: {k:?}"
            );
        }
        let mut sum = short[slot];
        sum.add(&long[slot]);
        sum.refused_over_rate = totals[slot].refused_over_rate;
        sum.refused_over_size = totals[slot].refused_over_size;
        sum.received_malformed = totals[slot].received_malformed;
        sum.rejected_malformed_uplink = totals[slot].rejected_malformed_uplink;
        assert_eq!(
            sum, totals[slot],
            "slot {slot}: the channels add up to the totals"
        );
        causes.add(&totals[slot]);
    }
    // Every cause happened.
    for (name, n) in [
        ("below sensitivity", causes.lost_below_sensitivity),
        ("faded", causes.lost_faded),
        ("collided", causes.lost_collided),
        ("queue", causes.lost_queue_overflow),
        ("channel access", causes.lost_channel_access),
        ("loss draw", causes.lost_loss_draw),
        ("dead", causes.lost_receiver_dead),
        ("out of range", causes.lost_out_of_range),
    ] {
        assert!(n > 0, "no {name}: {causes:?}");
    }
    // What was delivered was received.
    assert_eq!(
        causes.delivered,
        totals.iter().map(|c| c.received).sum::<u64>()
    );
}

/// The live agents a frame of `slot` to `destination` counts once each: for a broadcast those
/// within reach, for a unicast its one addressee (whatever its fate).
fn within_reach(
    model: &crate::propagation::Model,
    w: &WorldView,
    slot: usize,
    destination: Destination,
    ids: &[u32],
) -> u64 {
    use crate::propagation::Reach;
    match destination {
        Destination::Broadcast => (0..ids.len())
            .filter(|to| *to != slot && w.alive[*to])
            .filter(|to| {
                matches!(
                    model.reach(Channel::ShortRange, w.positions_m[slot], w.positions_m[*to]),
                    Reach::Within { .. }
                )
            })
            .count() as u64,
        _ => 1,
    }
}

#[test]
fn the_same_seed_gives_the_same_deliveries() {
    let phy = ChannelPhy::short_range();
    let load = Load {
        seed: 11,
        ticks: 200,
        every: 1,
        bytes: 30,
        destination: Destination::Broadcast,
    };
    let run = || load.run(&ring(6), phy);
    assert_eq!(run(), run());
    // And the backoff spreads a loaded channel: some frames get through, some collide.
    let (heard, counters) = run();
    assert!(heard > 0);
    assert!(counters.iter().map(|c| c.lost_collided).sum::<u64>() > 0);
}

/// Senders at `positions[1..]` each send one 25-byte frame (2 ms) to slot 0 every 8 ticks
/// for 4000 ticks over a channel of `phy`; returns the fraction of their frames that slot 0
/// lost to collisions.
fn collided_fraction(positions: &[[f64; 3]], phy: ChannelPhy) -> f64 {
    let load = Load {
        seed: 21,
        ticks: 4000,
        every: 8,
        bytes: 25,
        destination: Destination::Uav(1),
    };
    let (_, counters) = load.run(positions, phy);
    let senders = &counters[1..];
    let sent: u64 = senders.iter().map(|c| c.sent).sum();
    senders.iter().map(|c| c.lost_collided).sum::<u64>() as f64 / sent as f64
}

#[test]
fn carrier_sense_spares_senders_that_hear_each_other_but_not_hidden_ones() {
    // Radios whose clocks differ by up to a slot: two that draw the same slot sense within
    // the turnaround of each other (and both go) a fraction 2·0.192/2 − (0.192/2)² ≈ 0.19 of
    // the time, so 1/8 · 0.19 ≈ 2.4 % collide.
    let phy = ChannelPhy {
        backoff_slot_s: 2e-3,
        backoff_exponent: 3,
        ready_jitter_s: 2e-3,
        turnaround_s: 192e-6,
        ..plain()
    };
    let aloha = ChannelPhy {
        carrier_sense: false,
        ready_jitter_s: 0.0,
        ..phy
    };
    // Two senders 4 m apart, 20 m from the receiver: each hears the other far above the
    // carrier-sense threshold.
    let close = [[0.0; 3], [20.0, 2.0, 0.0], [20.0, -2.0, 0.0]];
    // Two senders on opposite sides, 120 m apart: each reaches the receiver (60 m: −93.4
    // dBm, above −95) but hears the other at −102.4 dBm, below the threshold of −85: hidden.
    let hidden = [[0.0; 3], [60.0, 0.0, 0.0], [-60.0, 0.0, 0.0]];
    let r = Router::new(params(phy), 1, vec![1, 2, 3], None);
    assert!(r.model.max_range_m(Channel::ShortRange) > 60.0);
    // ALOHA: they collide when they draw the same of 8 slots, 1/8 of the time.
    for positions in [&close, &hidden] {
        let f = collided_fraction(positions, aloha);
        assert!((f - 0.125).abs() < 0.03, "ALOHA {f}");
    }
    // CSMA: the close pair defers to each other but within the vulnerable window; the
    // hidden pair cannot, and collides as ALOHA does.
    let f = collided_fraction(&close, phy);
    assert!((0.01..0.04).contains(&f), "close {f}");
    // Hidden, with clocks a slot apart: frames overlap when they draw the same slot (1/8)
    // or adjacent ones with the later clock first (7/64): 15/64.
    let f = collided_fraction(&hidden, phy);
    assert!((f - 15.0 / 64.0).abs() < 0.045, "hidden {f}");
}

#[test]
fn an_obstacle_between_blocks_and_a_link_beside_it_does_not() {
    use mission::obj::{Geometry, Mesh, PlacedMesh};
    // A wall 10 m long, 20 m tall, across x = 0.
    let mut vertices = Vec::new();
    for i in 0..8 {
        let c = |bit: usize, half: f64| if i & bit == 0 { -half } else { half };
        vertices.push([c(1, 0.5), c(2, 5.0), if i & 4 == 0 { 0.0 } else { 20.0 }]);
    }
    let faces = [
        [0, 1, 3, 2],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 3, 7, 6],
        [0, 2, 6, 4],
        [1, 3, 7, 5],
    ];
    let triangles = faces
        .iter()
        .flat_map(|[a, b, c, d]| [[*a, *b, *c], [*a, *c, *d]])
        .collect();
    let geometry = Geometry {
        terrain: None,
        obstacles: vec![PlacedMesh {
            mesh: Mesh {
                vertices,
                triangles,
            },
            position_m: [0.0; 3],
            yaw_rad: 0.0,
            scale: 1.0,
        }],
    };
    let mut radio = params(plain());
    if let PropagationModel::LogDistance(p) = &mut radio.propagation {
        p.line_of_sight = true;
        // 30 dB for the wall: 40 m away is −40.05 − 48.1 − 30 = −118 dBm, deaf.
        p.short.blocked_loss_db = 30.0;
    }
    // Slot 0 sends to 1 through the wall, and to 2 past its end (the link crosses x = 0 at
    // y = 15).
    let w = world(&[[-20.0, 0.0, 5.0], [20.0, 0.0, 5.0], [20.0, 30.0, 5.0]]);
    let mut r = Router::new(radio, 1, vec![1, 2, 3], None);
    r.set_sight(crate::sight::Sight::new(&geometry));
    let mut delivered = Vec::new();
    for now in 1..30 {
        let mut ups = if now == 1 {
            vec![uplink(
                0,
                0,
                &[
                    (Destination::Uav(2), vec![1u8; 8]),
                    (Destination::Uav(3), vec![2u8; 8]),
                ],
            )]
        } else {
            Vec::new()
        };
        delivered.extend(step(&mut r, now, &w, &mut ups));
    }
    assert_eq!(delivered.iter().map(|d| d.0).collect::<Vec<_>>(), vec![2]);
    let c = r.counters()[0];
    assert_eq!(
        (c.delivered, c.lost_blocked, c.lost_below_sensitivity),
        (1, 1, 0)
    );
}

#[test]
fn a_radio_on_the_air_hears_nothing_and_a_dead_senders_queue_is_dropped() {
    // Half-duplex: two UAVs 10 m apart send to each other at the same instant (no backoff,
    // no carrier sense): each is on the air while the other's frame arrives.
    let aloha = ChannelPhy {
        carrier_sense: false,
        ..plain()
    };
    let w = world(&[[0.0; 3], [10.0, 0.0, 0.0]]);
    let mut r = Router::new(params(aloha), 1, vec![1, 2], None);
    let mut ups = vec![
        uplink(0, 0, &[(Destination::Uav(2), vec![0u8; 10])]),
        uplink(0, 1, &[(Destination::Uav(1), vec![0u8; 10])]),
    ];
    let mut got = step(&mut r, 1, &w, &mut ups);
    for now in 2..10 {
        got.extend(step(&mut r, now, &w, &mut []));
    }
    assert!(got.is_empty(), "{got:?}");
    for c in &r.counters()[..2] {
        assert_eq!((c.sent, c.lost_collided), (1, 1), "{c:?}");
    }
    // A sender that dies with frames queued: the one on the air goes, the rest are dropped
    // (counted with a full queue's), and nothing stays on the air.
    let mut w = world(&[[0.0; 3], [10.0, 0.0, 0.0]]);
    let mut r = Router::new(params(plain()), 1, vec![1, 2], None);
    let frames: Vec<(Destination, Vec<u8>)> = (0..4)
        .map(|_| (Destination::Uav(2), vec![1u8; 100]))
        .collect();
    let mut ups = vec![uplink(0, 0, &frames)];
    step(&mut r, 1, &w, &mut ups);
    w.alive[0] = false;
    for now in 2..40 {
        step(&mut r, now, &w, &mut []);
    }
    let c = r.counters()[0];
    assert_eq!(
        (c.sent, c.delivered, c.lost_queue_overflow),
        (4, 1, 3),
        "{c:?}"
    );
    assert_eq!(r.next_due_tick(), u64::MAX);
}

#[test]
fn near_links_decided_without_their_power_give_the_same_deliveries() {
    // Unlimited channels (decided at routing): 40 UAVs over 120 m, many links near enough
    // to be sure, many not; with shadowing, a fixed loss and a noise floor that makes the
    // far ones fade. The shortcut must change nothing.
    let phy = ChannelPhy {
        bit_rate_bps: None,
        noise_floor_dbm: -96.0,
        ..ChannelPhy::short_range()
    };
    let radio = RadioParams {
        short_loss: 0.1,
        max_frames_per_tick: 8,
        propagation: PropagationModel::LogDistance(LogDistanceParams {
            short: phy,
            long: ChannelPhy {
                bit_rate_bps: None,
                ..ChannelPhy::long_range()
            },
            line_of_sight: false,
        }),
        ..RadioParams::default()
    };
    let mut rng = Rng::for_stream(8, 8);
    let positions: Vec<[f64; 3]> = (0..40)
        .map(|_| [rng.uniform_in(0.0, 120.0), rng.uniform_in(0.0, 120.0), 10.0])
        .collect();
    let w = world(&positions);
    let run = |shortcut: bool| {
        let ids: Vec<u32> = (1..=40).collect();
        let mut r = Router::new(radio, 5, ids, Some((BASE, [60.0, 60.0, 0.0])));
        if !shortcut && let Some(phy) = r.phy.as_mut() {
            phy.without_shortcut();
        }
        let mut got = Vec::new();
        for now in 1..200u64 {
            let mut ups: Vec<Uplink> = (0..40u32)
                .map(|slot| {
                    let frames = vec![
                        (Destination::Broadcast, vec![1u8; 30]),
                        (Destination::BaseStation, vec![2u8; 20]),
                    ];
                    uplink(now - 1, slot, &frames)
                })
                .collect();
            got.extend(
                step(&mut r, now, &w, &mut ups)
                    .into_iter()
                    .map(|d| (now, d)),
            );
        }
        (got, r.stats().0.to_vec())
    };
    let (fast, fast_counters) = run(true);
    let (full, full_counters) = run(false);
    assert!(fast.len() > 10_000);
    assert_eq!(fast, full);
    assert_eq!(fast_counters, full_counters);
    let total: RadioCounters =
        fast_counters[..41]
            .iter()
            .fold(RadioCounters::default(), |mut a, c| {
                a.add(c);
                a
            });
    assert!(
        total.lost_faded > 0 && total.lost_below_sensitivity > 0 && total.lost_loss_draw > 0,
        "{total:?}"
    );
}
