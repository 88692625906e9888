//! No panic from any input: agents' commands with any fields (frame counts up to
//! 4294967295, slots of no agent, ticks of any time), their payloads random or valid, go the
//! way the radio takes them (`AgentCommand::uplink_header`, the world's `put_uplink`, the
//! radio's `uplinks_in`, then `Router::step`), with world views that do not match the run.
//! The router never panics, never sizes anything by a count it was not given the bytes for,
//! and every inbox it publishes reads back.
//!
//! `PROPTEST_CASES` overrides the number of cases.

use model::mission::RadioParams;
use model::radio::{
    Destination, OutFrame, encode_uplink, inbox_frames_for, put_uplink, uplinks_in,
};
use model::wire::AgentCommand;
use proptest::prelude::*;
use radio_proc::router::{Router, Uplink, WorldView};

#[path = "../../protocol/tests/support/tracking_alloc.rs"]
mod tracking_alloc;

#[path = "../../protocol/tests/support/proptest_config.rs"]
mod proptest_config;
use proptest_config::config;
use tracking_alloc::largest_allocation;

fn count() -> impl Strategy<Value = u32> {
    prop_oneof![
        6 => 0u32..6,
        1 => Just(u32::MAX),
        1 => Just(1u32 << 31),
        1 => any::<u32>(),
    ]
}

fn f32_any() -> impl Strategy<Value = f32> {
    prop_oneof![any::<f32>(), Just(f32::NAN), -1.0f32..1.0]
}

fn f64_any() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -40.0f64..40.0,
        1 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(1e300),
    ]
}

fn destination(agents: u32) -> impl Strategy<Value = Destination> {
    prop_oneof![
        3 => (0..agents + 3).prop_map(Destination::Uav),
        1 => any::<u32>().prop_map(Destination::Uav),
        2 => Just(Destination::Broadcast),
        2 => Just(Destination::BaseStation),
        2 => Just(Destination::AllUavs),
    ]
}

/// An uplink payload: valid frames (sometimes more than the limit, sometimes larger than
/// the frame size), with a byte changed now and then, or random bytes.
fn payload(agents: u32) -> impl Strategy<Value = (Vec<u8>, u32)> {
    let frames = prop::collection::vec(
        (
            destination(agents),
            any::<u32>(),
            prop::collection::vec(any::<u8>(), 0..24),
        ),
        0..7,
    );
    prop_oneof![
        4 => (frames, prop::option::of((any::<prop::sample::Index>(), any::<u8>()))).prop_map(
            |(frames, edit)| {
                let out: Vec<OutFrame> = frames
                    .into_iter()
                    .map(|(destination, seq, bytes)| OutFrame { destination, seq, bytes })
                    .collect();
                let mut bytes = encode_uplink(&out);
                if let (Some((at, b)), false) = (edit, bytes.is_empty()) {
                    let i = at.index(bytes.len());
                    bytes[i] = b;
                }
                (bytes, out.len() as u32)
            }
        ),
        1 => prop::collection::vec(any::<u8>(), 0..120).prop_map(|b| (b, 0)),
    ]
}

/// One agent's command for a tick, as the world receives it.
fn command(agents: u32, now: u64) -> impl Strategy<Value = (AgentCommand, Vec<u8>)> {
    (
        prop_oneof![4 => Just(now - 1), 1 => Just(now), 1 => any::<u64>(), 1 => 0..now + 3],
        prop_oneof![6 => 0..agents + 1, 1 => any::<u32>()],
        prop_oneof![6 => Just(1u32), 1 => Just(0u32), 1 => any::<u32>()],
        [f32_any(), f32_any(), f32_any(), f32_any()],
        payload(agents),
        prop_oneof![4 => Just(None), 1 => count().prop_map(Some)],
        (count(), count(), count()),
    )
        .prop_map(
            move |(tick, slot, uplink, setpoint, (bytes, real), lie, counters)| {
                let command = AgentCommand {
                    tick,
                    slot,
                    kind: 2,
                    motors: setpoint,
                    mode: 1,
                    uplink,
                    setpoint,
                    frame_count: lie.unwrap_or(real),
                    refused_oversize: counters.0,
                    refused_rate: counters.1,
                    malformed: counters.2,
                    ..Default::default()
                };
                (command, bytes)
            },
        )
}

fn params() -> impl Strategy<Value = RadioParams> {
    (
        prop_oneof![3 => 1.0f64..60.0, 1 => f64_any()],
        prop_oneof![3 => Just(0.0025f64), 3 => 0.0f64..0.015, 1 => f64_any(), 1 => Just(1e300)],
        prop_oneof![4 => Just(0.0f64), 2 => 0.0f64..1.0, 1 => Just(1.0f64), 1 => f64_any()],
        prop_oneof![3 => Just(0.0025f64), 3 => 0.0f64..0.015, 1 => f64_any()],
        prop_oneof![4 => Just(0.0f64), 2 => 0.0f64..1.0, 1 => f64_any()],
        prop_oneof![3 => 1u32..40, 1 => count()],
        prop_oneof![3 => 1u32..6, 1 => count()],
    )
        .prop_map(
            |(range, short_latency, short_loss, long_latency, long_loss, size, rate)| RadioParams {
                enabled: true,
                short_range_m: range,
                short_latency_s: short_latency,
                short_loss,
                long_latency_s: long_latency,
                long_loss,
                max_frame_bytes: size,
                max_frames_per_tick: rate,
                propagation: Default::default(),
            },
        )
}

/// The way a tick's commands reach the router: the world puts each command's uplink into
/// the batch of the tick, the radio reads the batch back into uplinks. Returns both.
fn uplinks_of(commands: &[(AgentCommand, Vec<u8>)]) -> (Vec<u8>, Vec<Uplink>) {
    let mut batch = Vec::new();
    for (command, payload) in commands {
        if let Some(header) = command.uplink_header() {
            put_uplink(&mut batch, &header, payload);
        }
    }
    let uplinks = uplinks_in(&batch)
        .map(|u| {
            let (header, payload) = u.expect("the world's batch reads back");
            Uplink {
                header,
                payload: payload.to_vec(),
            }
        })
        .collect();
    (batch, uplinks)
}

/// One tick: the world's view, and each agent's command with its payload.
type Tick = (WorldView, Vec<(AgentCommand, Vec<u8>)>);

/// A run: its radio, its UAVs, and ticks of commands with the world's view of each.
#[derive(Debug, Clone)]
struct Run {
    params: RadioParams,
    uav_ids: Vec<u32>,
    base: Option<(u32, [f64; 3])>,
    ticks: Vec<Tick>,
}

fn world(uavs: usize) -> impl Strategy<Value = WorldView> {
    // Mostly the run's UAVs; sometimes a view with more or fewer of them.
    let len = prop_oneof![6 => Just(uavs), 1 => 0..uavs + 3];
    (len.clone(), len, any::<bool>()).prop_flat_map(|(positions, alive, base_alive)| {
        (
            prop::collection::vec([f64_any(), f64_any(), f64_any()], positions),
            prop::collection::vec(prop::bool::weighted(0.85), alive),
            Just(base_alive),
        )
            .prop_map(|(positions_m, alive, base_alive)| WorldView {
                positions_m,
                alive,
                base_alive,
            })
    })
}

fn run() -> impl Strategy<Value = Run> {
    (
        params(),
        prop::collection::vec(prop_oneof![4 => 0u32..8, 1 => any::<u32>()], 0..6),
        prop::option::of((0u32..10, [f64_any(), f64_any(), f64_any()])),
    )
        .prop_flat_map(|(params, uav_ids, base)| {
            let agents = uav_ids.len() as u32 + u32::from(base.is_some());
            let ticks = (1..13u64)
                .map(|now| {
                    (
                        world(uav_ids.len()),
                        prop::collection::vec(command(agents, now), 0..5),
                    )
                })
                .collect::<Vec<_>>();
            (Just(params), Just(uav_ids), Just(base), ticks)
        })
        .prop_map(|(params, uav_ids, base, ticks)| Run {
            params,
            uav_ids,
            base,
            ticks,
        })
}

proptest! {
    #![proptest_config(config(3_000))]

    #[test]
    fn the_router_takes_any_command_and_view(run in run()) {
        let mut router = Router::new(run.params, 7, run.uav_ids.clone(), run.base);
        let receivers = run.uav_ids.len() + usize::from(run.base.is_some());
        for (now, (view, commands)) in (1u64..).zip(&run.ticks) {
            let (batch, mut uplinks) = uplinks_of(commands);
            let (inbox, largest) = largest_allocation(|| {
                router
                    .step(now, view, &mut uplinks)
                    .map(|(header, payload)| (header, payload.to_vec()))
            });
            // Rows of the inbox are sized by the frames the payloads hold, never by a count.
            let frames_held = batch.len() / 16 + 64;
            let bound = (1 << 16) + 64 * batch.len() + 8 * (receivers + 1) * frames_held;
            prop_assert!(largest <= bound, "{largest} bytes at tick {now} for a batch of {}", batch.len());
            if let Some((header, payload)) = inbox {
                prop_assert_eq!(header.receiver_count as usize, receivers);
                for r in 0..header.receiver_count {
                    prop_assert!(inbox_frames_for(&header, &payload, r).is_ok());
                }
            }
            let counters = router.counters();
            prop_assert_eq!(counters.len(), receivers);
            prop_assert!(router.next_due_tick() > now);
        }
    }
}

/// The inbox of the tick is sized by frames that exist: a frame count of 4294967295 in an
/// uplink of a few bytes used to ask for rows of 67 million words per receiver.
#[test]
fn a_lying_frame_count_sizes_nothing_and_is_counted_malformed() {
    let mut router = Router::new(RadioParams::default(), 1, vec![1, 2], None);
    let view = WorldView {
        positions_m: vec![[0.0; 3], [1.0, 0.0, 0.0]],
        alive: vec![true, true],
        base_alive: false,
    };
    let payload = encode_uplink(&[OutFrame {
        destination: Destination::Broadcast,
        seq: 1,
        bytes: b"hi".to_vec(),
    }]);
    for lie in [u32::MAX, 5, 2] {
        let mut uplinks = vec![Uplink {
            header: model::radio::UplinkHeader {
                tick: 1,
                slot: 0,
                frame_count: lie,
                ..Default::default()
            },
            payload: payload.clone(),
        }];
        let (_, largest) = largest_allocation(|| router.step(2, &view, &mut uplinks).is_some());
        assert!(largest < 4096, "{largest} bytes for a count of {lie}");
    }
    let c = router.counters()[0];
    assert_eq!(c.rejected_malformed_uplink, u64::from(u32::MAX) + 5 + 2);
    assert_eq!(c.sent, 0);
}

/// A view that lacks some of the run's UAVs (a world that disagrees with the radio's launch)
/// used to index past its end on a broadcast; a latency beyond the clock (`1e300` s) used to
/// overflow the due tick. Neither receives nor panics now.
#[test]
fn a_short_view_and_an_endless_latency_deliver_nothing() {
    let broadcast = || Uplink {
        header: model::radio::UplinkHeader {
            tick: 1,
            slot: 0,
            frame_count: 1,
            ..Default::default()
        },
        payload: encode_uplink(&[OutFrame {
            destination: Destination::Broadcast,
            seq: 1,
            bytes: b"hi".to_vec(),
        }]),
    };
    let mut router = Router::new(RadioParams::default(), 1, vec![1, 2, 3], None);
    let short = WorldView {
        positions_m: vec![[0.0; 3]],
        alive: vec![true],
        base_alive: false,
    };
    assert!(router.step(2, &short, &mut [broadcast()]).is_none());
    assert_eq!(router.counters()[0].sent, 1);
    let endless = RadioParams {
        short_latency_s: 1e300,
        ..Default::default()
    };
    let mut router = Router::new(endless, 1, vec![1, 2], None);
    let view = WorldView {
        positions_m: vec![[0.0; 3]; 2],
        alive: vec![true; 2],
        base_alive: false,
    };
    for now in 2..10 {
        let mut uplinks = if now == 2 {
            vec![broadcast()]
        } else {
            Vec::new()
        };
        assert!(router.step(now, &view, &mut uplinks).is_none());
    }
    assert_eq!(router.next_due_tick(), u64::MAX);
}

/// A `logDistance` channel anywhere in the ranges a mission may give (docs/mission-files.md),
/// its extremes included.
fn channel_phy() -> impl Strategy<Value = model::phy::ChannelPhy> {
    use model::phy::{ChannelPhy, Modulation};
    let db = |low: f64, high: f64| prop_oneof![3 => low..high, 1 => Just(low), 1 => Just(high)];
    (
        (
            db(-200.0, 90.0),
            db(-200.0, 90.0),
            db(-200.0, 90.0),
            db(0.0, 300.0),
        ),
        (
            prop_oneof![Just(1e-6f64), 0.1f64..10.0, Just(1e4)],
            db(1.0, 10.0),
            db(0.0, 30.0),
            prop_oneof![Just(0.0025f64), 0.0025f64..10.0, Just(1e6)],
        ),
        (
            prop_oneof![
                Just(Modulation::Oqpsk),
                Just(Modulation::Bpsk),
                Just(Modulation::Fsk)
            ],
            prop::option::of(prop_oneof![Just(100.0f64), 100.0f64..1e7, Just(1e10)]),
            prop_oneof![0u32..40, Just(1024)],
            prop_oneof![0u32..4, Just(4096)],
        ),
        (
            (
                0u32..=16,
                0u32..=16,
                prop_oneof![0u32..6, Just(64)],
                any::<bool>(),
            ),
            (db(0.0, 1.0), db(0.0, 0.0025), db(0.0, 1.0), db(-30.0, 60.0)),
            prop_oneof![Just(1e-3f64), 1e3f64..1e7, Just(1e10)],
        ),
    )
        .prop_map(
            |(
                (tx, sensitivity, noise, reference_loss),
                (reference_distance, exponent, sigma, coherence),
                (modulation, bit_rate, overhead, queue),
                (
                    (be, max_be, backoffs, carrier_sense),
                    (slot, jitter, turnaround, capture),
                    bandwidth,
                ),
            )| ChannelPhy {
                tx_power_dbm: tx,
                reference_distance_m: reference_distance,
                reference_loss_db: reference_loss,
                path_loss_exponent: exponent,
                shadowing_sigma_db: sigma,
                shadowing_coherence_s: coherence,
                sensitivity_dbm: sensitivity,
                noise_floor_dbm: noise,
                bandwidth_hz: bandwidth,
                modulation,
                bit_rate_bps: bit_rate,
                overhead_bytes: overhead,
                queue_frames: queue,
                backoff_slot_s: slot,
                backoff_exponent: be.min(max_be),
                max_backoff_exponent: max_be.max(be),
                max_backoffs: backoffs,
                carrier_sense,
                cca_threshold_dbm: sensitivity + 10.0,
                ready_jitter_s: jitter,
                turnaround_s: turnaround,
                capture_threshold_db: capture,
                blocked_loss_db: 20.0,
            },
        )
}

proptest! {
    #![proptest_config(config(300))]

    /// The `logDistance` router under any channel settings of a mission's ranges, any
    /// commands and any world views: no panic, every inbox reads back, the counters add up
    /// by channel, and it never says something is due before the next tick.
    #[test]
    fn the_log_distance_router_takes_any_command_view_and_channel(
        run in run(),
        short in channel_phy(),
        long in channel_phy(),
        line_of_sight in any::<bool>(),
    ) {
        let params = RadioParams {
            propagation: model::mission::PropagationModel::LogDistance(
                model::phy::LogDistanceParams { short, long, line_of_sight },
            ),
            ..run.params
        };
        let mut router = Router::new(params, 7, run.uav_ids.clone(), run.base);
        let receivers = run.uav_ids.len() + usize::from(run.base.is_some());
        for (now, (view, commands)) in (1u64..).zip(&run.ticks) {
            let (_, mut uplinks) = uplinks_of(commands);
            if let Some((header, payload)) = router.step(now, view, &mut uplinks) {
                prop_assert_eq!(header.receiver_count as usize, receivers);
                for r in 0..header.receiver_count {
                    prop_assert!(inbox_frames_for(&header, payload, r).is_ok());
                }
            }
            prop_assert!(router.next_due_tick() > now);
            let (counters, channels) = router.stats();
            prop_assert_eq!(channels, 2);
            prop_assert_eq!(counters.len(), 3 * receivers);
            for slot in 0..receivers {
                let (total, short, long) =
                    (counters[slot], counters[receivers + slot], counters[2 * receivers + slot]);
                prop_assert_eq!(short.sent + long.sent, total.sent);
                prop_assert_eq!(short.delivered + long.delivered, total.delivered);
                prop_assert_eq!(short.lost() + long.lost(), total.lost());
            }
        }
    }
}
