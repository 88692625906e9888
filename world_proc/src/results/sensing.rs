//! What the sensors and the air did to each UAV, for `summary.json`: how far its state
//! estimate was from the truth, and the wind it met. Both are tallied as the run flies
//! (no history kept) and written only for missions that have sensors or wind, so that the
//! summaries of every other mission keep their bytes.

use super::micro;
use serde::Serialize;

/// A UAV's estimation error over the run: its estimate of each tick against the true
/// position of the same tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EstimationError {
    /// Root mean square of the 3D distance, m.
    pub rms_m: f64,
    /// Root mean square of the horizontal distance, m.
    pub horizontal_rms_m: f64,
    /// Root mean square of the vertical distance, m.
    pub vertical_rms_m: f64,
    /// The largest 3D distance, m.
    pub max_m: f64,
    /// Ticks compared (those its agent sent an estimate for while alive).
    pub ticks: u64,
}

/// The running sums behind an [`EstimationError`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EstimationTally {
    horizontal_sq_m2: f64,
    vertical_sq_m2: f64,
    max_m: f64,
    ticks: u64,
}

impl EstimationTally {
    /// Adds one tick: the `estimate_m` a UAV sent against its `truth_m`.
    pub fn add(&mut self, estimate_m: [f64; 3], truth_m: [f64; 3]) {
        let [dx, dy, dz] = [0, 1, 2].map(|i| estimate_m[i] - truth_m[i]);
        let horizontal_sq = dx * dx + dy * dy;
        let vertical_sq = dz * dz;
        self.horizontal_sq_m2 += horizontal_sq;
        self.vertical_sq_m2 += vertical_sq;
        self.max_m = self.max_m.max((horizontal_sq + vertical_sq).sqrt());
        self.ticks += 1;
    }

    /// The figures, rounded for reading; zeros before the first tick.
    pub fn summary(&self) -> EstimationError {
        let n = self.ticks.max(1) as f64;
        EstimationError {
            rms_m: micro(((self.horizontal_sq_m2 + self.vertical_sq_m2) / n).sqrt()),
            horizontal_rms_m: micro((self.horizontal_sq_m2 / n).sqrt()),
            vertical_rms_m: micro((self.vertical_sq_m2 / n).sqrt()),
            max_m: micro(self.max_m),
            ticks: self.ticks,
        }
    }
}

/// The wind a UAV met over its flight: the speed of the air at its place (mean wind,
/// turbulence and gusts) and its own speed relative to that air, every physics step
/// while it was alive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindMet {
    /// Mean speed of the air at the UAV, m/s.
    pub mean_speed_m_s: f64,
    /// The largest, m/s.
    pub max_speed_m_s: f64,
    /// Mean speed of the UAV relative to the air (what drag acts on), m/s.
    pub mean_airspeed_m_s: f64,
    /// The largest, m/s.
    pub max_airspeed_m_s: f64,
}

/// The running sums behind a [`WindMet`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WindTally {
    speed_sum_m_s: f64,
    max_speed_m_s: f64,
    airspeed_sum_m_s: f64,
    max_airspeed_m_s: f64,
    steps: u64,
}

impl WindTally {
    /// Adds one physics step: the air's `speed_m_s` at the UAV and its `airspeed_m_s`.
    pub fn add(&mut self, speed_m_s: f64, airspeed_m_s: f64) {
        self.speed_sum_m_s += speed_m_s;
        self.max_speed_m_s = self.max_speed_m_s.max(speed_m_s);
        self.airspeed_sum_m_s += airspeed_m_s;
        self.max_airspeed_m_s = self.max_airspeed_m_s.max(airspeed_m_s);
        self.steps += 1;
    }

    /// The figures, rounded for reading; zeros before the first step.
    pub fn summary(&self) -> WindMet {
        let n = self.steps.max(1) as f64;
        WindMet {
            mean_speed_m_s: micro(self.speed_sum_m_s / n),
            max_speed_m_s: micro(self.max_speed_m_s),
            mean_airspeed_m_s: micro(self.airspeed_sum_m_s / n),
            max_airspeed_m_s: micro(self.max_airspeed_m_s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimation_error_is_the_rms_and_max_of_the_distances() {
        let mut t = EstimationTally::default();
        assert_eq!(t.summary().rms_m, 0.0);
        t.add([3.0, 4.0, 0.0], [0.0, 0.0, 0.0]);
        t.add([0.0, 0.0, 1.0], [0.0, 0.0, 0.0]);
        let s = t.summary();
        assert_eq!(s.ticks, 2);
        assert!((s.rms_m - (26.0f64 / 2.0).sqrt()).abs() < 1e-6, "{s:?}");
        assert!((s.horizontal_rms_m - (25.0f64 / 2.0).sqrt()).abs() < 1e-6);
        assert!((s.vertical_rms_m - 0.5f64.sqrt()).abs() < 1e-6);
        assert_eq!(s.max_m, 5.0);
    }

    #[test]
    fn the_wind_met_is_the_mean_and_max_of_each_step() {
        let mut t = WindTally::default();
        t.add(2.0, 1.0);
        t.add(4.0, 5.0);
        let s = t.summary();
        assert_eq!((s.mean_speed_m_s, s.max_speed_m_s), (3.0, 4.0));
        assert_eq!((s.mean_airspeed_m_s, s.max_airspeed_m_s), (3.0, 5.0));
    }
}
