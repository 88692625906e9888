//! The plots of a run's results, drawn with plotters and the shipped font:
//! `trajectories.png`, `coverage.png`, `coverage_map.png` and `swarm.png`.

mod coverage;
mod swarm;
mod trajectories;

pub use coverage::{coverage_map, coverage_over_time};
pub use swarm::{SwarmPoint, swarm_over_time};
pub use trajectories::{TrackSource, trajectories};
