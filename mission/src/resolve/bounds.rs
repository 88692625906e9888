//! Every number's range, as the "range" columns of docs/mission-files.md list them. The upper
//! bounds are far beyond any real mission; they are there so that nothing downstream can
//! overflow, panic or allocate without limit: tick counts (`seconds / 0.0025`) fit `u64`
//! many times over, `Duration::from_secs_f64` never sees a huge value, and buffers and grids
//! sized from the file stay small.

use std::fmt;
use std::ops::RangeInclusive;

/// Where a number must lie: from `min` to `max`, either end excluded when marked so.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// The lowest value.
    pub min: f64,
    /// The highest value.
    pub max: f64,
    /// `min` itself is refused (a positive number: above 0).
    pub above_min: bool,
    /// `max` itself is refused (a field of view: below 180).
    pub below_max: bool,
}

impl Range {
    /// `min` to `max`, both included.
    pub const fn closed(min: f64, max: f64) -> Self {
        Self {
            min,
            max,
            above_min: false,
            below_max: false,
        }
    }

    /// Above `min`, up to `max` included.
    pub const fn above(min: f64, max: f64) -> Self {
        Self {
            above_min: true,
            ..Self::closed(min, max)
        }
    }

    /// Above `min` and below `max`.
    pub const fn open(min: f64, max: f64) -> Self {
        Self {
            above_min: true,
            below_max: true,
            ..Self::closed(min, max)
        }
    }

    /// True when `x` lies in the range (never for NaN).
    pub fn contains(&self, x: f64) -> bool {
        let low = if self.above_min {
            x > self.min
        } else {
            x >= self.min
        };
        let high = if self.below_max {
            x < self.max
        } else {
            x <= self.max
        };
        low && high
    }
}

impl fmt::Display for Range {
    /// As the documentation writes it: `from 0 to 1`, `above 0, up to 3600`, `above 0, below 180`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (min, max) = (self.min, self.max);
        match (self.above_min, self.below_max) {
            (false, false) => write!(f, "from {min} to {max}"),
            (true, false) => write!(f, "above {min}, up to {max}"),
            (false, true) => write!(f, "from {min}, below {max}"),
            (true, true) => write!(f, "above {min}, below {max}"),
        }
    }
}

/// A whole-number range, written as the documentation writes it: `from 1 to 1024`.
pub fn whole(range: &RangeInclusive<u64>) -> String {
    format!("from {} to {}", range.start(), range.end())
}

/// Simulated time (`duration`): 1e6 s is 4e8 ticks.
pub const DURATION_S: Range = Range::above(0.0, 1e6);
/// Simulated intervals (`sampleInterval`, `pictureInterval`): one tick to the longest run.
pub const INTERVAL_S: Range = Range::closed(model::TICK_S, 1e6);
/// The time of a scheduled fault: within the longest run.
pub const FAULT_AT_S: Range = Range::closed(0.0, 1e6);
/// `agentMemoryLimit`, MB: from what the smallest agent needs to start (a Rust agent
/// allocates 1.6 MB, a Python one 10.8 MB) to a terabyte.
pub const AGENT_MEMORY_MB: std::ops::RangeInclusive<u64> = 16..=1_048_576;
/// Wall-clock limits (`watchdog`, `startupTimeout`): an hour; the world makes a `Duration`
/// of them.
pub const WALL_CLOCK_S: Range = Range::above(0.0, 3600.0);
/// Radio latencies: an hour (1.44e6 ticks), so that `sent_tick + latency` cannot overflow.
pub const LATENCY_S: Range = Range::closed(0.0, 3600.0);
/// `controlRate`, Hz: the rates whose period is a whole number of ticks the flight controller
/// is tested at.
pub const CONTROL_RATES_HZ: [u32; 4] = [400, 200, 100, 50];
/// `behaviourRate`, Hz: 400 (every tick) down to once every 4000 ticks (0.1 Hz); it must
/// divide 400 by a whole number.
pub const BEHAVIOUR_RATE_HZ: Range = Range::closed(0.1, 400.0);
/// Loss probabilities.
pub const PROBABILITY: Range = Range::closed(0.0, 1.0);
/// Gravity, m/s²: 0 (none) to ten times Jupiter's.
pub const GRAVITY_M_S2: Range = Range::closed(0.0, 100.0);
/// A coordinate of a position, m (x, y of a point; elevation; a waypoint's x, y, z).
pub const COORDINATE_M: Range = Range::closed(-1e6, 1e6);
/// A height above the ground, m (a UAV's start, the base station, `pictureMinAltitude`).
pub const HEIGHT_M: Range = Range::closed(0.0, 1e6);
/// A length that must not be zero, m (`shortRange`, an area's sides).
pub const LENGTH_M: Range = Range::above(0.0, 1e6);
/// A heading, degrees clockwise from north: one turn either way.
pub const HEADING_DEG: Range = Range::closed(-360.0, 360.0);
/// The camera's full field of view, degrees: the footprint is 2·h·tan(fov/2).
pub const FOV_DEG: Range = Range::open(0.0, 180.0);
/// The tilt beyond which a UAV touching the ground dies, degrees.
pub const CRASH_TILT_DEG: Range = Range::above(0.0, 180.0);
/// The touch-down speed above which a UAV dies, m/s (1000: never, in effect).
pub const CRASH_SPEED_M_S: Range = Range::above(0.0, 1000.0);
/// Random fault rates, per hour of flight (1e6 is more than one a tick).
pub const FAULT_RATE_PER_H: Range = Range::closed(0.0, 1e6);
/// `[Wind] speed` and a gust's amplitude, m/s (100: beyond any hurricane).
pub const WIND_SPEED_M_S: Range = Range::closed(0.0, 100.0);
/// `[Wind] shearExponent` of the power law (1/7 over open ground, 0.4 over cities).
pub const SHEAR_EXPONENT: Range = Range::closed(0.0, 1.0);
/// `[Wind] shearGradient`, (m/s) per m.
pub const SHEAR_GRADIENT_PER_S: Range = Range::closed(-10.0, 10.0);
/// `[Wind] turbulence` as a number: σ of each component, m/s.
pub const TURBULENCE_SIGMA_M_S: Range = Range::closed(0.0, 20.0);
/// A noise density or random walk of `[Sensors]` (rad/s/√Hz, m/s²/√Hz, m/√s): from exact
/// to far beyond any sensor.
pub const NOISE_DENSITY: Range = Range::closed(0.0, 10.0);
/// `[Sensors] gyroBias`, σ in rad/s.
pub const GYRO_RAD_S: Range = Range::closed(0.0, 10.0);
/// `[Sensors] gyroRange`, rad/s (up to about 20000 °/s).
pub const GYRO_RANGE_RAD_S: Range = Range::above(0.0, 350.0);
/// `[Sensors] accelBias`, σ in m/s².
pub const ACCEL_M_S2: Range = Range::closed(0.0, 100.0);
/// `[Sensors] accelRange`, m/s² (up to about 100 g).
pub const ACCEL_RANGE_M_S2: Range = Range::above(0.0, 1000.0);
/// `[Sensors] positionRate`, Hz: at most one fix a tick.
pub const SENSOR_RATE_HZ: Range = Range::above(0.0, model::TICKS_PER_S);
/// `[Sensors] baroRate`, `headingRate`, Hz; 0 turns the sensor off.
pub const SENSOR_RATE_OR_OFF_HZ: Range = Range::closed(0.0, model::TICKS_PER_S);
/// `[Sensors] positionLatency`, s (a ring of that many ticks is kept).
pub const SENSOR_LATENCY_S: Range = Range::closed(0.0, 1.0);
/// A σ of `[Sensors]`, m or m/s.
pub const SENSOR_NOISE_M: Range = Range::closed(0.0, 1000.0);
/// `[Sensors] positionCorrelationTime`, s (0: white).
pub const CORRELATION_TIME_S: Range = Range::closed(0.0, 1e6);
/// `[Sensors] headingNoise`, degrees.
pub const HEADING_NOISE_DEG: Range = Range::closed(0.0, 180.0);
/// `[Global] failsafeDelay`, s: a dead agent's motors hold its last command this long.
pub const FAILSAFE_DELAY_S: Range = Range::closed(0.0, 3600.0);
/// How many times faster a battery with a drain fault empties.
pub const DRAIN_FACTOR: Range = Range::closed(1.0, 1e6);
/// Side of a coverage cell, m; the grids' cell count is bounded too ([`MAX_AREA_CELLS`]).
pub const CELL_SIZE_M: Range = Range::closed(0.01, 1e6);
/// An obstacle model's scale.
pub const SCALE: Range = Range::above(0.0, 1e4);
/// A built-in behaviour's number parameter.
pub const PARAM_NUMBER: Range = Range::closed(-1e6, 1e6);
/// A built-in behaviour's positive number parameter.
pub const PARAM_POSITIVE: Range = Range::above(0.0, 1e6);

/// The entries of one array (`[UavAgents]`, `[Obstacles]`, `[AreasToExplore]`).
pub const ARRAY_SIZE: RangeInclusive<u64> = 1..=10_000;
/// `maxFrameSize`, bytes.
pub const FRAME_BYTES: RangeInclusive<u64> = 1..=65_536;
/// `maxFramesPerTick`.
pub const FRAMES_PER_TICK: RangeInclusive<u64> = 1..=1024;
/// The most `maxFrameSize × maxFramesPerTick` may be, bytes: an agent's uplink buffer per
/// tick is sized from it.
pub const MAX_TICK_PAYLOAD_BYTES: u64 = 1 << 20;
/// The most cells the coverage grids of all areas may hold together: the world keeps a
/// grid for every UAV, and every agent one for every area.
pub const MAX_AREA_CELLS: u64 = 4_000_000;
/// A refusal for entries missing from an array lists at most this many.
pub const MISSING_LISTED: usize = 10;

/// A power (transmit, sensitivity, noise floor), dBm: from a nanowatt's millionth to a
/// megawatt.
pub const POWER_DBM: Range = Range::closed(-200.0, 90.0);
/// A path loss or an extra loss, dB.
pub const LOSS_DB: Range = Range::closed(0.0, 300.0);
/// The distance of the reference loss, m.
pub const REFERENCE_DISTANCE_M: Range = Range::above(0.0, 1e4);
/// A path-loss exponent: 1.5 (corridors) to 6 (dense obstruction) in measurements; 1 to 10
/// accepted.
pub const PATH_LOSS_EXPONENT: Range = Range::closed(1.0, 10.0);
/// The shadowing's standard deviation, dB.
pub const SHADOWING_DB: Range = Range::closed(0.0, 30.0);
/// The shadowing's coherence time, s: at least a tick.
pub const SHADOWING_TIME_S: Range = Range::closed(model::TICK_S, 1e6);
/// A channel's bit rate, bit/s.
pub const BIT_RATE_BPS: Range = Range::closed(100.0, 1e10);
/// Bytes a frame carries on the air beyond its message.
pub const OVERHEAD_BYTES: std::ops::RangeInclusive<u64> = 0..=1024;
/// Frames a transmitter may hold waiting for the air.
pub const QUEUE_FRAMES: std::ops::RangeInclusive<u64> = 0..=4096;
/// A backoff slot, s.
pub const BACKOFF_SLOT_S: Range = Range::closed(0.0, 1.0);
/// A backoff exponent: up to 2^16 − 1 slots.
pub const BACKOFF_EXPONENT: std::ops::RangeInclusive<u64> = 0..=16;
/// A capture threshold, dB.
pub const CAPTURE_DB: Range = Range::closed(-30.0, 60.0);
/// A receiver's noise bandwidth, Hz.
pub const BANDWIDTH_HZ: Range = Range::above(0.0, 1e10);
/// How late in its tick a frame reaches its radio, s: within the tick.
pub const READY_JITTER_S: Range = Range::closed(0.0, model::TICK_S);
/// Times a frame may find the channel busy.
pub const BACKOFFS: std::ops::RangeInclusive<u64> = 0..=64;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_read_as_the_documentation_writes_them() {
        assert_eq!(PROBABILITY.to_string(), "from 0 to 1");
        assert_eq!(DURATION_S.to_string(), "above 0, up to 1000000");
        assert_eq!(FOV_DEG.to_string(), "above 0, below 180");
        assert_eq!(INTERVAL_S.to_string(), "from 0.0025 to 1000000");
        assert_eq!(whole(&FRAMES_PER_TICK), "from 1 to 1024");
    }

    #[test]
    fn ends_are_in_or_out_as_marked() {
        assert!(DURATION_S.contains(1e6) && !DURATION_S.contains(0.0));
        assert!(FOV_DEG.contains(179.9) && !FOV_DEG.contains(180.0));
        assert!(PROBABILITY.contains(0.0) && PROBABILITY.contains(1.0));
        assert!(!PROBABILITY.contains(f64::NAN));
    }
}
