//! The radio process: it sits in the lockstep between the world and the agents and carries
//! frames between UAVs (short range: broadcast or unicast within a range) and between UAVs and
//! the base station (long range, any distance), with each channel's latency and loss.
//!
//! - [`router`]: the channel model, deterministic and apart from any process;
//! - [`process`]: the radio's tick loop (`uavsim radio`).

pub mod process;
pub mod router;

pub use process::run;
