//! Progress on stderr: a bar on a terminal, plain periodic lines otherwise (CI logs).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProgressMode {
    /// A bar when stderr is a terminal, else a line every few seconds.
    Auto,
    /// Nothing.
    Quiet,
}

/// Shows how far a run is.
pub struct Progress {
    bar: Option<ProgressBar>,
    lines: bool,
    total_ticks: u64,
    started: Instant,
    last_update: Instant,
    last_line: Instant,
}

const UPDATE_EVERY: Duration = Duration::from_millis(100);
const LINE_EVERY: Duration = Duration::from_secs(5);

impl Progress {
    /// Progress of a run of `total_ticks`.
    pub fn new(mode: ProgressMode, total_ticks: u64) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = (mode == ProgressMode::Auto && terminal).then(|| {
            let bar =
                ProgressBar::with_draw_target(Some(total_ticks), ProgressDrawTarget::stderr());
            let style = ProgressStyle::with_template("{bar:40.cyan/blue} {percent:>3}% {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar());
            bar.set_style(style);
            bar
        });
        let now = Instant::now();
        Self {
            bar,
            lines: mode == ProgressMode::Auto && !terminal,
            total_ticks,
            started: now,
            last_update: now,
            last_line: now,
        }
    }

    /// Reports tick `tick` with `alive` of `agents` UAVs alive. Cheap when called every tick.
    pub fn update(&mut self, tick: u64, alive: usize, agents: usize) {
        if self.bar.is_none() && !self.lines {
            return;
        }
        let now = Instant::now();
        if now - self.last_update < UPDATE_EVERY {
            return;
        }
        self.last_update = now;
        let sim = model::sim_time_s(tick);
        let wall = (now - self.started).as_secs_f64().max(1e-9);
        let message = format!(
            "sim {sim:.1}/{:.1} s, RTF {:.1}, {alive}/{agents} alive",
            model::sim_time_s(self.total_ticks),
            sim / wall
        );
        if let Some(bar) = &self.bar {
            bar.set_position(tick);
            bar.set_message(message);
        } else if now - self.last_line >= LINE_EVERY {
            self.last_line = now;
            log::info!("{message}");
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
