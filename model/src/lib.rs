//! uavsim's data model: what every process must agree on, without the transport that carries
//! it (`protocol` holds the iceoryx2 services, the barrier and the control channel).
//!
//! - [`wire`]: the `#[repr(C)]` payloads that travel through shared memory, and
//!   [`wire_enum`]: their enums' conversions from and to the integers that carry them;
//! - [`radio`]: the radio's wire format and counters, and [`phy`]: its physical layer's
//!   settings under the `logDistance` model;
//! - [`mission`] and [`airframe`]: the resolved mission that the world hands to each agent,
//!   with its [`sensors`], [`wind`] and [`hosts`] settings;
//! - [`coverage`] and [`camera`]: the areas' grids, the camera the world simulates, and the
//!   picture report by which any behaviour's pictures are scored;
//! - [`outcome`]: why an agent left the run, as results name it;
//! - [`frames`], [`rng`]: conventions every process shares; and the tick's length below.

pub mod airframe;
pub mod camera;
pub mod coverage;
pub mod frames;
pub mod hosts;
pub mod mission;
pub mod outcome;
pub mod phy;
pub mod radio;
pub mod rng;
pub mod sensors;
pub mod wind;
pub mod wire;
pub mod wire_enum;

/// The fixed physics and control period: 2.5 ms, the sampling time of multirotor flight
/// controllers (the paper's footnote 2).
pub const TICK_S: f64 = 0.0025;

/// Ticks in a simulated second.
pub const TICKS_PER_S: f64 = 400.0;

/// Standard gravity, m/s² (the mission's default `gravity`).
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

/// Simulated time of a tick, in seconds: the double nearest to `tick / 400`, so that results
/// print as 75.1 rather than 75.10000000000001.
pub fn sim_time_s(tick: u64) -> f64 {
    tick as f64 / TICKS_PER_S
}

/// Simulated time at the start of `tick`, ns (exact: a tick is 2 500 000 ns).
pub fn sim_time_ns(tick: u64) -> u64 {
    tick.saturating_mul(2_500_000)
}

/// The number of whole ticks in `seconds`, rounded to the nearest tick.
pub fn ticks_in(seconds: f64) -> u64 {
    (seconds / TICK_S).round().max(0.0) as u64
}
