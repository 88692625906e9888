//! What routing costs, without processes or IPC: N UAVs on a 2 m grid, all within range, each
//! broadcasting one 25-byte frame every tick (the radio table of `uavsim bench`).
//!
//!     cargo run --release -p radio_proc --example router_step -- 10 100
//!
//! Prints, for each N, the mean wall time of `Router::step` (routing and building the inbox)
//! over 4000 ticks, and per delivery.

use model::mission::RadioParams;
use model::radio::{Destination, OutFrame, UplinkHeader, encode_uplink};
use radio_proc::router::{Router, Uplink, WorldView};
use std::time::Instant;

const TICKS: u64 = 4000;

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
    println!("    N   µs/tick   deliveries/tick   ns/delivery");
    for n in sizes {
        let side = (n as f64).sqrt().ceil() as usize;
        let view = WorldView {
            positions_m: (0..n)
                .map(|i| [(i % side) as f64 * 2.0, (i / side) as f64 * 2.0, 1.0])
                .collect(),
            alive: vec![true; n],
            base_alive: false,
        };
        let params = RadioParams {
            short_range_m: 1000.0,
            ..Default::default()
        };
        let mut router = Router::new(params, 1, (1..=n as u32).collect(), None);
        let frame = vec![7u8; 25];
        let mut uplinks = Vec::with_capacity(n);
        let mut deliveries = 0u64;
        let mut spent_s = 0.0;
        for now in 1..=TICKS {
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
        let per_tick_us = spent_s * 1e6 / TICKS as f64;
        let per_tick = deliveries as f64 / TICKS as f64;
        println!(
            "{n:>5} {per_tick_us:>9.1} {per_tick:>17.0} {:>13.1}",
            per_tick_us * 1e3 / per_tick.max(1.0)
        );
    }
}
