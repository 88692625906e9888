use super::*;
use model::radio::{OutFrame, encode_uplink, inbox_frames_for};

const BASE: u32 = 100;

fn params() -> RadioParams {
    RadioParams {
        short_range_m: 10.0,
        short_latency_s: 0.01, // 4 ticks
        long_latency_s: 0.0025,
        ..Default::default()
    }
}

/// A view of live UAVs at `positions` and a live base station.
pub(in crate::router) fn world(positions: &[[f64; 3]]) -> WorldView {
    WorldView {
        positions_m: positions.to_vec(),
        alive: vec![true; positions.len()],
        base_alive: true,
    }
}

/// An uplink of `slot` at `tick` with `frames`, their sequence numbers 0, 1, …
pub(in crate::router) fn uplink(tick: u64, slot: u32, frames: &[(Destination, &[u8])]) -> Uplink {
    let out: Vec<OutFrame> = frames
        .iter()
        .enumerate()
        .map(|(i, (d, b))| OutFrame {
            destination: *d,
            seq: i as u32,
            bytes: b.to_vec(),
        })
        .collect();
    Uplink {
        header: UplinkHeader {
            tick,
            slot,
            frame_count: out.len() as u32,
            ..Default::default()
        },
        payload: encode_uplink(&out),
    }
}

/// Runs ticks `from..to` with `sends` injected at their tick; returns (tick, receiver, from, bytes).
fn run(
    router: &mut Router,
    w: &WorldView,
    from: u64,
    to: u64,
    mut sends: Vec<Uplink>,
) -> Vec<(u64, u32, u32, Vec<u8>)> {
    let mut got = Vec::new();
    for now in from..to {
        let mut due: Vec<Uplink> = Vec::new();
        sends.retain(|u| {
            if u.header.tick + 1 == now {
                due.push(u.clone());
                false
            } else {
                true
            }
        });
        if let Some((header, payload)) = router.step(now, w, &mut due) {
            for r in 0..header.receiver_count {
                for f in inbox_frames_for(&header, payload, r).unwrap() {
                    got.push((now, r, f.from, f.bytes));
                }
            }
        }
    }
    got
}

#[test]
fn latency_is_exact_in_whole_ticks() {
    let w = world(&[[0.0; 3], [1.0, 0.0, 0.0]]);
    let mut r = Router::new(params(), 1, vec![1, 2], None);
    let got = run(
        &mut r,
        &w,
        1,
        30,
        vec![uplink(10, 0, &[(Destination::Uav(2), b"x")])],
    );
    assert_eq!(got, vec![(14, 1, 1, b"x".to_vec())]);
    // A latency below one tick still takes one.
    let mut p = params();
    p.short_latency_s = 0.0;
    let mut r = Router::new(p, 1, vec![1, 2], None);
    let got = run(
        &mut r,
        &w,
        1,
        30,
        vec![uplink(10, 0, &[(Destination::Uav(2), b"x")])],
    );
    assert_eq!(got.iter().map(|g| g.0).collect::<Vec<_>>(), [11]);
}

#[test]
fn range_decides_short_range_delivery() {
    // Receiver 1 just inside 10 m, receiver 2 just outside.
    let w = world(&[[0.0; 3], [9.999, 0.0, 0.0], [0.0, 0.0, 10.001]]);
    let mut r = Router::new(params(), 1, vec![1, 2, 3], None);
    let got = run(
        &mut r,
        &w,
        1,
        20,
        vec![uplink(
            1,
            0,
            &[(Destination::Broadcast, b"b"), (Destination::Uav(3), b"u")],
        )],
    );
    assert_eq!(got, vec![(5, 1, 1, b"b".to_vec())]);
    let c = r.counters()[0];
    assert_eq!((c.sent, c.delivered, c.lost_out_of_range), (2, 1, 1));
    assert_eq!(r.counters()[1].received, 1);
    assert_eq!(r.counters()[2].received, 0);
}

#[test]
fn base_station_both_ways_over_any_distance() {
    let w = world(&[[0.0; 3], [5000.0, 0.0, 0.0]]);
    let mut r = Router::new(params(), 1, vec![1, 2], Some((BASE, [0.0; 3])));
    let got = run(
        &mut r,
        &w,
        1,
        10,
        vec![
            uplink(2, 1, &[(Destination::BaseStation, b"up")]),
            uplink(
                3,
                2,
                &[
                    (Destination::Uav(2), b"down"),
                    (Destination::AllUavs, b"all"),
                ],
            ),
        ],
    );
    // Long range latency: one tick. The base station's slot is 2.
    assert_eq!(
        got,
        vec![
            (3, 2, 2, b"up".to_vec()),
            (4, 0, BASE, b"all".to_vec()),
            (4, 1, BASE, b"down".to_vec()),
            (4, 1, BASE, b"all".to_vec()),
        ]
    );
    assert_eq!(r.counters()[2].sent, 2);
    assert_eq!(r.counters()[2].delivered, 3);
    assert_eq!(r.counters()[2].received, 1);
}

#[test]
fn dead_receivers_lose_frames_at_routing_and_at_delivery() {
    let mut w = world(&[[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]);
    w.alive[2] = false;
    let mut r = Router::new(params(), 1, vec![1, 2, 3], None);
    // To a dead UAV, to an unknown id: lost at routing.
    let mut ups = vec![uplink(
        1,
        0,
        &[
            (Destination::Uav(3), b"a"),
            (Destination::Uav(99), b"b"),
            (Destination::Uav(2), b"c"),
        ],
    )];
    r.step(2, &w, &mut ups);
    assert_eq!(r.counters()[0].lost_receiver_dead, 2);
    // The live receiver dies before its frame is due (tick 5).
    w.alive[1] = false;
    for now in 3..10 {
        assert!(r.step(now, &w, &mut Vec::new()).is_none());
    }
    let c = r.counters()[0];
    assert_eq!((c.sent, c.delivered, c.lost_receiver_dead), (3, 0, 3));
    // No base station: a frame for it finds nobody.
    let mut ups = vec![uplink(10, 0, &[(Destination::BaseStation, b"d")])];
    r.step(11, &w, &mut ups);
    assert_eq!(r.counters()[0].lost_receiver_dead, 4);
}

#[test]
fn frames_routed_before_a_death_are_checked_again_and_those_after_are_not_lost() {
    let p = RadioParams {
        long_latency_s: 0.01, // 4 ticks, filed like the short range
        ..params()
    };
    let mut w = world(&[[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]);
    let mut r = Router::new(p, 1, vec![1, 2, 3], Some((BASE, [0.0; 3])));
    let mut ups = vec![uplink(
        1,
        0,
        &[
            (Destination::Broadcast, b"a"),
            (Destination::BaseStation, b"b"),
        ],
    )];
    r.step(2, &w, &mut ups);
    // UAV 3 and the base station die; a broadcast routed after that goes to UAV 2 alone.
    w.alive[2] = false;
    w.base_alive = false;
    let mut ups = vec![uplink(2, 0, &[(Destination::Broadcast, b"c")])];
    r.step(3, &w, &mut ups);
    let mut got = Vec::new();
    for now in 4..8 {
        if let Some((header, payload)) = r.step(now, &w, &mut Vec::new()) {
            for receiver in 0..4 {
                for f in inbox_frames_for(&header, payload, receiver).unwrap() {
                    got.push((now, receiver, f.bytes));
                }
            }
        }
    }
    assert_eq!(got, vec![(5, 1, b"a".to_vec()), (6, 1, b"c".to_vec())]);
    let c = r.counters()[0];
    assert_eq!((c.sent, c.delivered, c.lost_receiver_dead), (3, 2, 2));
    assert_eq!(r.counters()[1].received, 2);
}

fn delivered_fraction(p: f64, n: u64, seed: u64) -> f64 {
    let mut params = params();
    params.short_loss = p;
    params.short_latency_s = 0.0;
    let w = world(&[[0.0; 3], [1.0, 0.0, 0.0]]);
    let mut r = Router::new(params, seed, vec![1, 2], None);
    for tick in 0..n / 4 {
        let mut ups = vec![uplink(
            tick,
            0,
            &[
                (Destination::Uav(2), b"1"),
                (Destination::Uav(2), b"2"),
                (Destination::Uav(2), b"3"),
                (Destination::Uav(2), b"4"),
            ],
        )];
        r.step(tick + 1, &w, &mut ups);
    }
    let c = r.counters()[0];
    assert_eq!(c.sent, n);
    assert_eq!(c.delivered + c.lost_loss_draw, n);
    c.delivered as f64 / n as f64
}

#[test]
fn loss_follows_the_probability_within_a_binomial_bound() {
    let n = 20_000;
    for p in [0.1, 0.3, 0.5, 0.9] {
        let fraction = delivered_fraction(p, n, 7);
        // 99.9 % two-sided: 3.29 standard deviations.
        let bound = 3.29 * (p * (1.0 - p) / n as f64).sqrt();
        assert!(
            (fraction - (1.0 - p)).abs() <= bound,
            "p = {p}: delivered {fraction}, bound ±{bound}"
        );
    }
    assert_eq!(delivered_fraction(0.0, 10_000, 7), 1.0);
    assert_eq!(delivered_fraction(1.0, 10_000, 7), 0.0);
}

#[test]
fn the_same_seed_draws_the_same_losses() {
    let once = |seed| {
        let mut p = params();
        p.short_loss = 0.5;
        let w = world(&[[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]);
        let mut r = Router::new(p, seed, vec![1, 2, 3], None);
        let sends = (0..50)
            .map(|t| uplink(t, (t % 3) as u32, &[(Destination::Broadcast, &[t as u8])]))
            .collect();
        run(&mut r, &w, 1, 70, sends)
    };
    assert_eq!(once(3), once(3));
    assert_ne!(once(3), once(4));
}

#[test]
fn frames_are_routed_in_tick_sender_sequence_order_whatever_the_arrival() {
    let w = world(&[[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]);
    let mut a = Router::new(params(), 1, vec![1, 2, 3], None);
    let mut b = Router::new(params(), 1, vec![1, 2, 3], None);
    let ups = vec![
        uplink(1, 2, &[(Destination::Uav(1), b"c")]),
        uplink(1, 0, &[(Destination::Uav(1), b"a")]),
        uplink(1, 1, &[(Destination::Uav(1), b"b")]),
    ];
    let mut reversed = ups.clone();
    reversed.reverse();
    let (mut x, mut y) = (ups, reversed);
    a.step(2, &w, &mut x);
    b.step(2, &w, &mut y);
    let ga = run(&mut a, &w, 3, 10, vec![]);
    let gb = run(&mut b, &w, 3, 10, vec![]);
    assert_eq!(ga, gb);
    assert_eq!(
        ga.iter().map(|g| g.3.clone()).collect::<Vec<_>>(),
        [b"a".to_vec(), b"b".to_vec(), b"c".to_vec()]
    );
}

#[test]
fn malformed_uplinks_are_counted_and_dropped() {
    let w = world(&[[0.0; 3], [1.0, 0.0, 0.0]]);
    let mut r = Router::new(params(), 1, vec![1, 2], None);
    let mut bad = uplink(1, 0, &[(Destination::Uav(2), b"ok")]);
    bad.payload.truncate(5);
    let mut wrong_role = uplink(1, 1, &[(Destination::AllUavs, b"x")]);
    let mut unknown_sender = uplink(1, 9, &[(Destination::Uav(1), b"y")]);
    let mut ups = vec![bad, wrong_role.clone(), unknown_sender.clone()];
    r.step(2, &w, &mut ups);
    assert_eq!(r.counters()[0].rejected_malformed_uplink, 1);
    assert_eq!(r.counters()[1].rejected_malformed_uplink, 1);
    assert_eq!(r.counters()[0].sent + r.counters()[1].sent, 0);
    // Oversized frames that slipped past a sender are refused too.
    let big = vec![0u8; params().max_frame_bytes as usize + 1];
    let mut ups = vec![uplink(3, 0, &[(Destination::Uav(2), &big)])];
    r.step(4, &w, &mut ups);
    assert_eq!(r.counters()[0].rejected_malformed_uplink, 2);
    // Garbage of every length never panics.
    for n in 0..200u32 {
        let mut u = Uplink {
            header: UplinkHeader {
                tick: 5,
                slot: n % 3,
                frame_count: n % 7,
                ..Default::default()
            },
            payload: (0..n).map(|i| (i * 31 + n) as u8).collect(),
        };
        wrong_role.header.tick = 5;
        unknown_sender.header.tick = 5;
        let mut ups = vec![u.clone(), wrong_role.clone()];
        r.step(6, &w, &mut ups);
        u.header.tick = 9;
        r.step(7, &w, &mut [u]);
    }
}

#[test]
fn senders_counters_from_the_uplink_are_kept() {
    let w = world(&[[0.0; 3]]);
    let mut r = Router::new(params(), 1, vec![1], None);
    let mut u = uplink(1, 0, &[]);
    u.header.refused_oversize = 3;
    u.header.refused_rate = 2;
    u.header.malformed = 1;
    r.step(2, &w, &mut [u]);
    let c = r.counters()[0];
    assert_eq!(
        (
            c.refused_over_size,
            c.refused_over_rate,
            c.received_malformed
        ),
        (3, 2, 1)
    );
}

/// A swarm large enough for the grid: 200 UAVs scattered over 300 m × 300 m, every one
/// broadcasting every tick with a 30 m range and a 30 % loss, through a router that narrows
/// each broadcast with its grid and through one that tests every slot. The grid may only
/// change the cost: the same receivers, the same loss draws, byte for byte.
#[test]
fn a_grid_delivers_what_a_scan_of_every_slot_delivers() {
    let mut rng = Rng::for_stream(7, 0);
    let positions: Vec<[f64; 3]> = (0..200)
        .map(|_| {
            [
                rng.uniform() * 300.0 - 150.0,
                rng.uniform() * 300.0 - 150.0,
                rng.uniform() * 10.0,
            ]
        })
        .collect();
    let mut w = world(&positions);
    w.alive[17] = false;
    let mut p = params();
    p.short_range_m = 30.0;
    p.short_loss = 0.3;
    let ids: Vec<u32> = (1..=200).collect();
    let sends: Vec<Uplink> = (1..6u64)
        .flat_map(|tick| {
            (0..200u32).map(move |slot| uplink(tick, slot, &[(Destination::Broadcast, b"hi")]))
        })
        .collect();
    let mut by_grid = Router::new(p, 3, ids.clone(), None);
    let mut by_scan = Router::new(p, 3, ids, None);
    by_scan.grid_from_uavs = usize::MAX;
    // Step 6 routes the last broadcasts (sent at 5); their deliveries are due at 9.
    let mut got = run(&mut by_grid, &w, 1, 7, sends.clone());
    assert_eq!(by_grid.grid_state, GridState::Built);
    got.extend(run(&mut by_grid, &w, 7, 12, Vec::new()));
    let mut want = run(&mut by_scan, &w, 1, 7, sends);
    assert_eq!(by_scan.grid_state, GridState::Unused);
    want.extend(run(&mut by_scan, &w, 7, 12, Vec::new()));
    assert!(got.len() > 1000, "{} deliveries", got.len());
    assert_eq!(got, want);
    assert_eq!(by_grid.counters(), by_scan.counters());
}

/// The grid is built for each step's view: UAVs that move, die and come back without a
/// finite position between steps reach, through the grid, the receivers a scan gives them.
#[test]
fn each_step_routes_with_a_grid_of_its_own_view() {
    let mut rng = Rng::for_stream(9, 0);
    let start: Vec<[f64; 3]> = (0..120)
        .map(|_| [rng.uniform() * 200.0, rng.uniform() * 200.0, 2.0])
        .collect();
    let view_at = |step: u64| {
        // Everyone drifts 3 m east a step; 5 dies at step 3, 6 has no position from step 4.
        let mut w = world(
            &start
                .iter()
                .map(|p| [p[0] + 3.0 * step as f64, p[1], p[2]])
                .collect::<Vec<_>>(),
        );
        if step >= 3 {
            w.alive[5] = false;
        }
        if step >= 4 {
            w.positions_m[6] = [f64::NAN, 0.0, 2.0];
        }
        w
    };
    let mut p = params();
    p.short_range_m = 25.0;
    p.short_latency_s = 0.0025;
    p.short_loss = 0.2;
    let ids: Vec<u32> = (1..=120).collect();
    let mut by_grid = Router::new(p, 4, ids.clone(), None);
    let mut by_scan = Router::new(p, 4, ids, None);
    by_scan.grid_from_uavs = usize::MAX;
    let mut got = Vec::new();
    let mut want = Vec::new();
    for now in 1..10u64 {
        let w = view_at(now - 1);
        let sends = || -> Vec<Uplink> {
            (0..120u32)
                .map(|slot| uplink(now - 1, slot, &[(Destination::Broadcast, b"at")]))
                .collect()
        };
        for (router, out) in [(&mut by_grid, &mut got), (&mut by_scan, &mut want)] {
            let mut due = sends();
            if let Some((header, payload)) = router.step(now, &w, &mut due) {
                for r in 0..header.receiver_count {
                    for f in inbox_frames_for(&header, payload, r).unwrap() {
                        out.push((now, r, f.from));
                    }
                }
            }
        }
        assert_eq!(by_grid.grid_state, GridState::Built, "step {now}");
    }
    assert!(got.len() > 2000, "{} deliveries", got.len());
    assert_eq!(got, want);
    assert_eq!(by_grid.counters(), by_scan.counters());
}
