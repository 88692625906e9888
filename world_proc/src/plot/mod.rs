//! The plots of a run's results, drawn with plotters and the shipped font:
//! `trajectories.png`, `coverage.png` and `coverage_map.png`.

mod coverage;
mod trajectories;

pub use coverage::{coverage_map, coverage_over_time};
pub use trajectories::{TrackSource, trajectories};
