//! The world process: it owns the mission, steps rapier physics of every quadrotor at the
//! fixed 2.5 ms tick, runs the lockstep barrier with the agent processes, supervises them,
//! and writes the results.
//!
//! - [`physics`], [`quadrotor`] and [`wind`]: the plant and the air it flies in;
//! - [`limits`]: what a run needs of the machine (its child processes are the `supervisor`
//!   crate's);
//! - [`world`]: the tick loop, in the step order of `docs/protocol.md`;
//! - [`results`] and [`plot`]: what a run leaves behind;
//! - [`progress`]: what a person sees while it runs.

pub mod coverage;
pub mod files;
pub mod limits;
pub mod output;
pub mod physics;
pub mod plot;
pub mod progress;
pub mod python;
pub mod quadrotor;
pub mod results;
pub mod wind;
pub mod world;

pub use progress::ProgressMode;
pub use world::{HostsOptions, RunReport, WorldError, WorldOptions, run};
