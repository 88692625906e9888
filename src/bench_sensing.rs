//! One UAV's sensors and estimator alone, timed a tick at a time with warm caches and with
//! caches flushed before every tick: in a swarm of a hundred agents on two cores each agent
//! wakes every tick after the others have run, so its sensors meet the second case. The
//! `--sensor-agents` table's added cost is to be read against these two figures.

use agent_proc::VehicleState;
use agent_proc::estimator::{Estimator, EstimatorParams};
use agent_proc::sensors::SensorSuite;
use glam::DVec3;
use protocol::rng::Rng;
use protocol::sensors::SensorSpec;
use std::time::{Duration, Instant};

/// Bytes written between two cold ticks: more than the last-level cache holds.
const FLUSH_BYTES: usize = 32 << 20;

/// Nanoseconds a tick of `gps` sensors and the estimator take, warm and cold.
pub struct SensingCost {
    pub warm_ns: f64,
    pub cold_ns: f64,
}

/// Times `ticks` warm ticks (after as many to warm up) and `ticks / 10` cold ones.
pub fn measure(ticks: u64) -> SensingCost {
    let spec = SensorSpec::gps();
    let gravity_m_s2 = 9.80665;
    let truth = VehicleState::at_rest(DVec3::new(0.0, 0.0, 5.0), 0.0);
    let mut suite = SensorSuite::new(&spec, gravity_m_s2, Rng::for_stream(1, 1));
    let mut estimator = Estimator::new(&spec, EstimatorParams::default(), gravity_m_s2, &truth);
    let mut tick = 0u64;
    let mut step = |suite: &mut SensorSuite, estimator: &mut Estimator| {
        let readings = suite.update(tick, &truth);
        let estimate = estimator.update(&readings, protocol::TICK_S, &truth);
        tick += 1;
        std::hint::black_box(estimate);
    };
    for _ in 0..ticks {
        step(&mut suite, &mut estimator);
    }
    let start = Instant::now();
    for _ in 0..ticks {
        step(&mut suite, &mut estimator);
    }
    let warm = start.elapsed();
    let mut junk = vec![0u8; FLUSH_BYTES];
    let cold_ticks = (ticks / 10).max(1);
    let mut cold = Duration::ZERO;
    for _ in 0..cold_ticks {
        for byte in junk.iter_mut().step_by(64) {
            *byte = byte.wrapping_add(1);
        }
        std::hint::black_box(&junk);
        let start = Instant::now();
        step(&mut suite, &mut estimator);
        cold += start.elapsed();
    }
    SensingCost {
        warm_ns: warm.as_nanos() as f64 / ticks as f64,
        cold_ns: cold.as_nanos() as f64 / cold_ticks as f64,
    }
}
