//! The sweep's one progress display: a bar on a terminal (runs done, running, failed, time
//! left), else a plain line each time a run ends. The runs' own bars are hidden.

use crate::plan::Plan;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal as _;
use std::time::Duration;

/// Progress of a sweep.
pub struct Progress {
    total: usize,
    done: usize,
    running: usize,
    failed: usize,
    jobs: usize,
    /// Wall time of the runs that ended in this sweep, for the time left.
    spent: Duration,
    ended_here: u32,
    bar: Option<ProgressBar>,
}

impl Progress {
    /// `total` runs, of which `done` finished in earlier sweeps.
    pub fn new(total: usize, done: usize, jobs: usize) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::with_draw_target(
                Some(total as u64),
                ProgressDrawTarget::stderr_with_hz(4),
            );
            let style = ProgressStyle::with_template("{bar:32.cyan/blue} {pos}/{len} runs  {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar());
            bar.set_style(style);
            bar.set_position(done as u64);
            bar
        });
        Self {
            total,
            done,
            running: 0,
            failed: 0,
            jobs: jobs.max(1),
            spent: Duration::ZERO,
            ended_here: 0,
            bar,
        }
    }

    /// A run is starting.
    pub fn run_started(&mut self) {
        self.running += 1;
        self.redraw();
    }

    /// Run `index` ended after `took`; `ok` when it completed.
    pub fn run_ended(&mut self, plan: &Plan, index: usize, ok: bool, took: Duration) {
        self.running = self.running.saturating_sub(1);
        self.done += 1;
        self.failed += usize::from(!ok);
        self.spent += took;
        self.ended_here += 1;
        match &self.bar {
            Some(bar) => {
                bar.set_position(self.done as u64);
                self.redraw();
            }
            None => {
                let run = &plan.runs[index];
                log::info!(
                    "{}/{} done ({}, seed {}: {}), {}",
                    self.done,
                    self.total,
                    plan.describe(run.combination),
                    run.seed,
                    if ok { "completed" } else { "failed" },
                    self.status()
                );
            }
        }
    }

    /// Lets the bar's clock move.
    pub fn tick(&self) {
        if let Some(bar) = &self.bar {
            bar.tick();
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }

    fn redraw(&self) {
        if let Some(bar) = &self.bar {
            bar.set_message(self.status());
        }
    }

    /// "2 running, 1 failed, about 3 min left".
    fn status(&self) -> String {
        let mut text = format!("{} running, {} failed", self.running, self.failed);
        let left = self.total.saturating_sub(self.done);
        if self.ended_here > 0 && left > 0 {
            let per_run = self.spent / self.ended_here;
            let parallel = self.jobs.min(left) as u32;
            let eta = per_run * left as u32 / parallel.max(1);
            text.push_str(&format!(", about {} left", human(eta)));
        }
        text
    }
}

/// "40 s", "3 min", "2 h 5 min".
fn human(d: Duration) -> String {
    let s = d.as_secs();
    if s < 90 {
        format!("{s} s")
    } else if s < 5400 {
        format!("{} min", (s + 30) / 60)
    } else {
        format!("{} h {} min", s / 3600, (s % 3600) / 60)
    }
}

#[cfg(test)]
mod tests {
    use super::human;
    use std::time::Duration;

    #[test]
    fn times_read_easily() {
        assert_eq!(human(Duration::from_secs(40)), "40 s");
        assert_eq!(human(Duration::from_secs(200)), "3 min");
        assert_eq!(human(Duration::from_secs(7500)), "2 h 5 min");
    }
}
