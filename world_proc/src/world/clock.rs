//! The run's clock as the control channel sets it: paused or running, a step budget, and
//! the pace against wall time. It decides only when the next tick is due; the world waits.

use model::TICK_S;
use std::time::Instant;

/// The wall time and tick the pace counts from.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PaceAnchor {
    since: Instant,
    tick: u64,
}

/// Pause, step budget and pacing, all set through the control channel.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Clock {
    paused: bool,
    /// Ticks left before pausing again, after a `step` request.
    step_budget: Option<u64>,
    /// Simulated seconds per wall second; 0 as fast as possible.
    pace: f64,
    /// Reset on every change of pace, pause or step.
    anchor: Option<PaceAnchor>,
}

impl Clock {
    /// A clock that starts `paused` (or not) at `pace`.
    pub(super) fn new(paused: bool, pace: f64) -> Self {
        Self {
            paused,
            step_budget: None,
            pace,
            anchor: None,
        }
    }

    /// True while paused.
    pub(super) fn paused(&self) -> bool {
        self.paused
    }

    /// The pace: simulated seconds per wall second, 0 as fast as possible.
    pub(super) fn pace(&self) -> f64 {
        self.pace
    }

    /// `pause`: no tick until `resume` or `step`.
    pub(super) fn pause(&mut self) {
        self.paused = true;
        self.step_budget = None;
    }

    /// `resume`: ticks again, the pace counted from now.
    pub(super) fn resume(&mut self) {
        self.paused = false;
        self.step_budget = None;
        self.anchor = None;
    }

    /// `step`: `ticks` more ticks, then paused again.
    pub(super) fn step(&mut self, ticks: u64) {
        self.paused = false;
        self.step_budget = Some(ticks);
        self.anchor = None;
    }

    /// `pace`: a new pace, counted from now.
    pub(super) fn set_pace(&mut self, pace: f64) {
        self.pace = pace;
        self.anchor = None;
    }

    /// True when the pace counts from an anchor (nothing reset it since [`Clock::due`]).
    pub(super) fn anchored(&self) -> bool {
        self.anchor.is_some()
    }

    /// After the step into `tick`: spends one tick of a step budget (the last pauses the
    /// clock) and says when, by the pace, the next tick is due; `None` when it is due at once
    /// (as fast as possible, or paused). `deadline_after` turns a wait in seconds into an
    /// instant.
    pub(super) fn after_step(
        &mut self,
        tick: u64,
        deadline_after: impl Fn(Instant, f64) -> Instant,
    ) -> Option<Instant> {
        if let Some(left) = self.step_budget.as_mut() {
            *left -= 1;
            if *left == 0 {
                self.step_budget = None;
                self.paused = true;
            }
        }
        if self.pace <= 0.0 || self.paused {
            return None;
        }
        let anchor = *self.anchor.get_or_insert(PaceAnchor {
            since: Instant::now(),
            tick,
        });
        Some(deadline_after(
            anchor.since,
            (tick - anchor.tick) as f64 * TICK_S / self.pace,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn plus(since: Instant, seconds: f64) -> Instant {
        since + Duration::from_secs_f64(seconds)
    }

    #[test]
    fn a_step_budget_runs_out_into_a_pause() {
        let mut clock = Clock::new(true, 0.0);
        clock.step(2);
        assert!(!clock.paused());
        assert_eq!(clock.after_step(1, plus), None);
        assert!(!clock.paused());
        assert_eq!(clock.after_step(2, plus), None);
        assert!(clock.paused());
        clock.resume();
        assert!(!clock.paused());
    }

    #[test]
    fn the_pace_counts_from_its_anchor_and_a_change_resets_it() {
        let mut clock = Clock::new(false, 2.0);
        let first = clock.after_step(10, plus).unwrap();
        assert!(clock.anchored());
        // 400 ticks later at twice real time: half a second after the anchor.
        let later = clock.after_step(410, plus).unwrap();
        let gap = later.duration_since(first).as_secs_f64();
        assert!((gap - 0.5).abs() < 1e-9, "{gap}");
        clock.set_pace(1.0);
        assert!(!clock.anchored());
        clock.pause();
        assert_eq!(clock.after_step(411, plus), None);
    }
}
