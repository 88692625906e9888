//! uavsim's transport: how the processes of a run reach each other. The data they exchange
//! is the `model` crate's; this crate carries it.
//!
//! - [`services`]: the run namespace and the name and size of every service;
//! - [`ipc`]: the iceoryx2 configuration (prefix), the running simulations, and dead-node
//!   cleanup; [`shm`]: the files of a prefix in `/dev/shm`;
//! - [`barrier`] and [`lockstep`]: the tick barrier, and the world's and the agents' ends of
//!   the lockstep;
//! - [`radio_link`] and [`gateway_link`]: the ports around the radio and a host's gateway;
//! - [`control`]: the control channel (`uavsim ctl`, the viewer, the Python observer);
//! - [`live_feed`]: the run's Foxglove channels, live, for `uavsim foxglove`;
//! - [`attach`]: what every process that attaches to a run can fail at;
//! - [`logging`]: the one logger of every process, iceoryx2's log routed through it, and
//!   [`last_words`]: the error a child exits with, kept for the world to name;
//! - [`signals`]: SIGINT, SIGTERM and the parent's death.
//!
//! The tick protocol itself is written down in `docs/protocol.md`.

pub mod attach;
pub mod barrier;
pub mod control;
pub mod gateway_link;
pub mod ipc;
pub mod last_words;
pub mod live_feed;
pub mod lockstep;
pub mod logging;
pub mod radio_link;
pub mod services;
pub mod shm;
pub mod signals;
