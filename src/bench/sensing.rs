//! One UAV's sensors and estimator alone, timed a tick at a time with warm caches and after
//! 32 MiB of other writes before every tick: in a swarm of a hundred agents on two cores
//! each agent wakes every tick after the others have run, and meets its sensors' code and
//! data much as in the second case. The `--sensor-agents` table's added cost is to be read
//! against these two figures.

use agent_proc::VehicleState;
use agent_proc::control::Truth;
use agent_proc::estimator::{Estimator, EstimatorParams};
use agent_proc::sensors::SensorSuite;
use glam::DVec3;
use model::STANDARD_GRAVITY_M_S2;
use model::rng::Rng;
use model::sensors::SensorSpec;
use std::time::{Duration, Instant};

/// Bytes written between two cold ticks: more than the first two cache levels hold (a
/// large last-level cache may keep part of the sensors' lines, so the cold figure is a
/// bound from below of a fully cold tick).
const FLUSH_BYTES: usize = 32 << 20;

/// What a tick of `gps` sensors and the estimator costs.
pub struct SensingCost {
    /// With every line it touches in the caches, ns.
    pub warm_ns: f64,
    /// After `FLUSH_BYTES` of other writes, ns (each tick timed alone: a clock read more).
    pub cold_ns: f64,
}

/// One UAV hovering at 5 m with `gps` sensors: its sensors, its estimator and the tick.
struct Hover {
    truth: Truth,
    suite: SensorSuite,
    estimator: Estimator,
    tick: u64,
}

impl Hover {
    fn new() -> Self {
        let spec = SensorSpec::gps();
        let start = VehicleState::at_rest(DVec3::new(0.0, 0.0, 5.0), 0.0);
        let truth = Truth::from(&start);
        Self {
            suite: SensorSuite::new(&spec, STANDARD_GRAVITY_M_S2, Rng::for_stream(1, 1)),
            estimator: Estimator::new(
                &spec,
                EstimatorParams::default(),
                STANDARD_GRAVITY_M_S2,
                &start,
            ),
            truth,
            tick: 0,
        }
    }

    /// One tick: readings from the truth, then the estimate.
    fn step(&mut self) {
        let readings = self.suite.update(self.tick, &self.truth);
        let estimate = self.estimator.update(&readings, model::TICK_S, &self.truth);
        self.tick += 1;
        std::hint::black_box(estimate);
    }
}

/// `ticks` ticks in a row (after as many to warm up), ns a tick.
fn warm_ns(hover: &mut Hover, ticks: u64) -> f64 {
    for _ in 0..ticks {
        hover.step();
    }
    let start = Instant::now();
    for _ in 0..ticks {
        hover.step();
    }
    start.elapsed().as_nanos() as f64 / ticks as f64
}

/// `ticks` ticks each after `FLUSH_BYTES` of writes, ns a tick.
fn cold_ns(hover: &mut Hover, ticks: u64) -> f64 {
    let mut junk = vec![0u8; FLUSH_BYTES];
    let mut total = Duration::ZERO;
    for _ in 0..ticks {
        for byte in junk.iter_mut().step_by(64) {
            *byte = byte.wrapping_add(1);
        }
        std::hint::black_box(&junk);
        let start = Instant::now();
        hover.step();
        total += start.elapsed();
    }
    total.as_nanos() as f64 / ticks.max(1) as f64
}

/// 20 000 warm ticks and 300 cold ones (a second or two).
pub fn measure() -> SensingCost {
    let mut hover = Hover::new();
    SensingCost {
        warm_ns: warm_ns(&mut hover, 20_000),
        cold_ns: cold_ns(&mut hover, 300),
    }
}
