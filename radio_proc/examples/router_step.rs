//! What routing costs, without processes or IPC: N UAVs on a 2 m grid, each broadcasting one
//! 25-byte frame every tick (the radio table of `uavsim bench`), under each propagation
//! model:
//!
//! - `disk`: all within range (1000 m);
//! - `logDistance`: the default link budget (all within reach on the grid), channels of
//!   unlimited bit rate, line of sight against a ridge beside the swarm;
//! - `logDistance+air`: the same with the default 250 kbit/s channel, CSMA-CA and collisions
//!   (the air saturates: most frames wait, are dropped, or collide);
//! - `logDistance-spread`: the unlimited channels on a grid of 20 m spacing, where each UAV
//!   reaches only its neighbourhood: the cost per tick grows with N log N plus the links,
//!   not N².
//!
//!     cargo run --release -p radio_proc --example router_step -- 10 100 1000
//!
//! Prints, for each model and N, the mean wall time of `Router::step` (routing and building
//! the inbox) over the ticks, and per delivery.

use mission::obj::{Geometry, Mesh, PlacedMesh};
use model::mission::{PropagationModel, RadioParams};
use model::phy::{ChannelPhy, LogDistanceParams};
use model::radio::{Destination, OutFrame, UplinkHeader, encode_uplink};
use radio_proc::router::{Router, Uplink, WorldView};
use radio_proc::sight::Sight;
use std::time::Instant;

/// Ticks measured for N UAVs: fewer for large swarms, about the same work each.
fn ticks_for(n: usize) -> u64 {
    (400_000 / n.max(1) as u64).clamp(100, 4000)
}

/// A ridge 30 m long and 12 m high along y at x = −20 (beside the grids).
fn ridge() -> Geometry {
    let (hy, top) = (15.0, 12.0);
    let vertices = vec![
        [-6.0, -hy, 0.0],
        [-6.0, hy, 0.0],
        [6.0, hy, 0.0],
        [6.0, -hy, 0.0],
        [0.0, -hy, top],
        [0.0, hy, top],
    ];
    let triangles = vec![
        [0, 1, 5],
        [0, 5, 4],
        [2, 3, 4],
        [2, 4, 5],
        [0, 4, 3],
        [1, 2, 5],
    ];
    Geometry {
        terrain: None,
        obstacles: vec![PlacedMesh {
            mesh: Mesh {
                vertices,
                triangles,
            },
            position_m: [-20.0, 0.0, 0.0],
            yaw_rad: 0.0,
            scale: 1.0,
        }],
    }
}

/// The models measured: name, radio settings, grid spacing (m), line of sight.
fn models() -> Vec<(&'static str, RadioParams, f64, bool)> {
    let unlimited = ChannelPhy {
        bit_rate_bps: None,
        ..ChannelPhy::short_range()
    };
    let log_distance = |short: ChannelPhy| RadioParams {
        propagation: PropagationModel::LogDistance(LogDistanceParams {
            short,
            ..LogDistanceParams::default()
        }),
        ..Default::default()
    };
    vec![
        (
            "disk",
            RadioParams {
                short_range_m: 1000.0,
                ..Default::default()
            },
            2.0,
            false,
        ),
        ("logDistance", log_distance(unlimited), 2.0, true),
        (
            "logDistance+air",
            log_distance(ChannelPhy::short_range()),
            2.0,
            true,
        ),
        ("logDistance-spread", log_distance(unlimited), 20.0, true),
    ]
}

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![10, 100]
    } else {
        sizes
    };
    println!(
        "{:>20} {:>6} {:>10} {:>17} {:>13}",
        "model", "N", "µs/tick", "deliveries/tick", "ns/delivery"
    );
    for (name, params, spacing_m, line_of_sight) in models() {
        for &n in &sizes {
            let (per_tick_us, per_tick) = measure(n, params, spacing_m, line_of_sight);
            println!(
                "{name:>20} {n:>6} {per_tick_us:>10.1} {per_tick:>17.0} {:>13.1}",
                per_tick_us * 1e3 / per_tick.max(1.0)
            );
        }
    }
}

/// Mean µs of a step and deliveries a tick, for `n` UAVs `spacing_m` apart.
fn measure(n: usize, params: RadioParams, spacing_m: f64, line_of_sight: bool) -> (f64, f64) {
    let ticks = ticks_for(n);
    let side = (n as f64).sqrt().ceil() as usize;
    let view = WorldView {
        positions_m: (0..n)
            .map(|i| {
                [
                    (i % side) as f64 * spacing_m,
                    (i / side) as f64 * spacing_m,
                    1.0,
                ]
            })
            .collect(),
        alive: vec![true; n],
        base_alive: false,
    };
    let mut router = Router::new(params, 1, (1..=n as u32).collect(), None);
    if line_of_sight {
        router.set_sight(Sight::new(&ridge()));
    }
    let frame = vec![7u8; 25];
    let mut uplinks = Vec::with_capacity(n);
    let mut deliveries = 0u64;
    let mut spent_s = 0.0;
    for now in 1..=ticks {
        uplinks.clear();
        for slot in 0..n as u32 {
            let out = [OutFrame {
                destination: Destination::Broadcast,
                seq: now as u32,
                bytes: frame.clone(),
            }];
            uplinks.push(Uplink {
                header: UplinkHeader {
                    tick: now - 1,
                    slot,
                    frame_count: 1,
                    ..Default::default()
                },
                payload: encode_uplink(&out),
            });
        }
        let started = Instant::now();
        if let Some((header, payload)) = router.step(now, &view, &mut uplinks) {
            deliveries += u64::from(header.delivery_count);
            std::hint::black_box(payload);
        }
        spent_s += started.elapsed().as_secs_f64();
    }
    (
        spent_s * 1e6 / ticks as f64,
        deliveries as f64 / ticks as f64,
    )
}
