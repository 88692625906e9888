//! What every uavsim process must agree on.
//!
//! - [`wire`]: the `#[repr(C)]` payloads that travel through shared memory, and
//!   [`wire_enum`]: their enums' conversions from and to the integers that carry them;
//! - [`services`]: the run namespace and the name and size of every service;
//! - [`ipc`]: the iceoryx2 configuration (prefix) and dead-node cleanup;
//! - [`lockstep`]: the world's and the agents' ends of the tick barrier;
//! - [`radio`] and [`radio_link`]: the radio's wire format and the ports around it;
//! - [`mission`] and [`airframe`]: the resolved mission that the world hands to each agent;
//! - [`coverage`] and [`camera`]: the areas' grids, the camera the world simulates, and the
//!   picture report by which any behaviour's pictures are scored;
//! - [`attach`]: what every process that attaches to a run can fail at;
//! - [`logging`]: the one logger of every process, iceoryx2's log routed through it, and
//!   [`last_words`]: the error a child exits with, kept for the world to name;
//! - [`frames`], [`rng`], [`signals`]: conventions every process shares.
//!
//! The tick protocol itself is written down in `docs/protocol.md`.

pub mod airframe;
pub mod attach;
pub mod barrier;
pub mod camera;
pub mod control;
pub mod coverage;
pub mod frames;
pub mod gateway_link;
pub mod hosts;
pub mod ipc;
pub mod last_words;
pub mod lockstep;
pub mod logging;
pub mod mission;
pub mod radio;
pub mod radio_link;
pub mod rng;
pub mod sensors;
pub mod services;
pub mod signals;
pub mod wind;
pub mod wire;
pub mod wire_enum;

/// The fixed physics and control period: 2.5 ms, the sampling time of multirotor flight
/// controllers (the paper's footnote 2).
pub const TICK_S: f64 = 0.0025;

/// Ticks in a simulated second.
pub const TICKS_PER_S: f64 = 400.0;

/// Simulated time of a tick, in seconds: the double nearest to `tick / 400`, so that results
/// print as 75.1 rather than 75.10000000000001.
pub fn sim_time_s(tick: u64) -> f64 {
    tick as f64 / TICKS_PER_S
}

/// The number of whole ticks in `seconds`, rounded to the nearest tick.
pub fn ticks_in(seconds: f64) -> u64 {
    (seconds / TICK_S).round().max(0.0) as u64
}
