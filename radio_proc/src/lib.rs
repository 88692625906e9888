//! The radio process: it sits in the lockstep between the world and the agents and carries
//! frames between UAVs (short range: broadcast or unicast within a range) and between UAVs and
//! the base station (long range, any distance), with each channel's latency and loss.
//!
//! - [`router`]: the channel model, deterministic and apart from any process;
//! - [`propagation`]: who a frame can reach and its chance of loss, behind one trait the
//!   router asks at every pick;
//! - [`process`]: the radio's tick loop (`uavsim radio`).

pub mod air;
mod fast_hash;
pub mod process;
pub mod propagation;
pub mod router;
pub mod sight;

pub use process::run;
