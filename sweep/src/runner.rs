//! Running a sweep: each run an ordinary `uavsim run` in a folder of its own, K at a time,
//! and only the runs whose results are missing.
//!
//! A run writes into `seed-N.partial-PID` and the folder is renamed to `seed-N` when the
//! world has written its `summary.json` (the run completed or failed): a folder without the
//! suffix is a finished run, so a sweep that is interrupted or killed and started again
//! runs exactly what is missing, and never touches a finished run. Runs get SIGTERM when
//! the sweep dies (PR_SET_PDEATHSIG), and a lock on the folder keeps two sweeps out of it.

use crate::plan::{Plan, PlannedRun};
use crate::progress::Progress;
use crate::table::Row;
use std::os::unix::process::CommandExt as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// How often the sweep looks at its runs, while it sleeps between.
const POLL: Duration = Duration::from_millis(20);

/// What the sweep passes to every run beside its seed and values.
#[derive(Debug, Clone)]
pub struct RunSettings {
    /// The `uavsim` executable.
    pub uavsim_exe: PathBuf,
    /// The mission file, as given.
    pub mission: PathBuf,
    /// `--duration`, when given.
    pub duration_s: Option<f64>,
    /// `--start`.
    pub start: bool,
}

/// A run in progress.
struct Running {
    index: usize,
    child: Child,
    partial: PathBuf,
    started: Instant,
}

/// What became of the runs this sweep started.
#[derive(Debug, Default)]
pub struct Ran {
    /// Runs that finished (completed or failed) and were kept.
    pub finished: usize,
    /// Rows of runs that left no results this time (not kept: run again next time).
    pub without_results: Vec<Row>,
    /// True when a termination signal stopped the sweep.
    pub interrupted: bool,
}

/// The folder of a finished run.
pub fn finished_dir(out: &Path, run: &PlannedRun) -> PathBuf {
    out.join(&run.dir)
}

/// True when `run` has finished in an earlier or this sweep.
pub fn is_finished(out: &Path, run: &PlannedRun) -> bool {
    finished_dir(out, run).join("summary.json").is_file()
}

/// Removes what interrupted runs of earlier sweeps left (`*.partial-*` folders); returns
/// how many. A folder that cannot be removed is named in a warning and left.
pub fn remove_partials(out: &Path) -> usize {
    let mut removed = 0;
    let mut stack = vec![out.join("runs")];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if !entry.file_type().is_ok_and(|t| t.is_dir()) {
                continue;
            }
            if entry.file_name().to_string_lossy().contains(".partial-") {
                match std::fs::remove_dir_all(&path) {
                    Ok(()) => removed += 1,
                    Err(e) => log::warn!("cannot remove {}: {e}", path.display()),
                }
            } else {
                stack.push(path);
            }
        }
    }
    removed
}

/// Runs every run of `todo` (indexes into `plan.runs`), `jobs` at a time.
pub fn run_all(
    out: &Path,
    plan: &Plan,
    todo: &[usize],
    jobs: usize,
    settings: &RunSettings,
    progress: &mut Progress,
) -> Ran {
    let mut ran = Ran::default();
    let mut queue = todo.iter().copied();
    let mut running: Vec<Running> = Vec::new();
    let sweep_pid = std::process::id();
    loop {
        if protocol::signals::termination_signal().is_some() && !ran.interrupted {
            ran.interrupted = true;
            // A run that has not had the signal yet (the sweep alone was signalled) gets
            // it now; one that had it from the terminal takes this as its second and stops
            // at once. Its results are discarded either way.
            for r in &running {
                // SAFETY: kill(2) with the pid of our own child, not yet reaped.
                unsafe { libc::kill(r.child.id() as libc::pid_t, libc::SIGTERM) };
            }
        }
        running.retain_mut(|r| match r.child.try_wait() {
            Ok(Some(status)) => {
                match finish(out, plan, r, status, ran.interrupted) {
                    Finished::Kept { completed } => {
                        ran.finished += 1;
                        progress.run_ended(plan, r.index, completed, r.started.elapsed());
                    }
                    Finished::WithoutResults(row) => {
                        progress.run_ended(plan, r.index, false, r.started.elapsed());
                        ran.without_results.push(row);
                    }
                    Finished::Dropped => {}
                }
                false
            }
            // Not ended yet; an error of waitpid leaves it to the next look.
            Ok(None) | Err(_) => true,
        });
        if !ran.interrupted {
            while running.len() < jobs {
                let Some(index) = queue.next() else { break };
                progress.run_started();
                match start(out, plan, index, settings, sweep_pid) {
                    Ok(r) => running.push(r),
                    Err(why) => {
                        progress.run_ended(plan, index, false, Duration::ZERO);
                        ran.without_results.push(Row::without_results(index, why));
                    }
                }
            }
        }
        if running.is_empty() && (ran.interrupted || queue.len() == 0) {
            return ran;
        }
        progress.tick();
        std::thread::sleep(POLL);
    }
}

/// The log of a run's output: `logs/<run folder>.log`, beside (not in) its results.
pub fn log_path(out: &Path, run: &PlannedRun) -> PathBuf {
    let mut log = out.join("logs").join(&run.dir);
    log.set_extension("log");
    log
}

/// Starts run `index` as `uavsim run`, its output in its log.
fn start(
    out: &Path,
    plan: &Plan,
    index: usize,
    settings: &RunSettings,
    sweep_pid: u32,
) -> Result<Running, String> {
    let run = &plan.runs[index];
    let final_dir = finished_dir(out, run);
    let partial = final_dir.with_file_name(format!("seed-{}.partial-{sweep_pid}", run.seed));
    let log = log_path(out, run);
    for dir in [final_dir.parent(), log.parent()].into_iter().flatten() {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let log_file =
        std::fs::File::create(&log).map_err(|e| format!("cannot create {}: {e}", log.display()))?;
    let log_err = log_file
        .try_clone()
        .map_err(|e| format!("cannot open {} twice: {e}", log.display()))?;
    let mut command = Command::new(&settings.uavsim_exe);
    command
        .arg("run")
        .arg(&settings.mission)
        .arg("--seed")
        .arg(run.seed.to_string());
    for o in plan.overrides(run.combination) {
        command.arg("--set").arg(o.to_string());
    }
    if let Some(d) = settings.duration_s {
        command.arg("--duration").arg(d.to_string());
    }
    if settings.start {
        command.arg("--start");
    }
    command
        .arg("--out")
        .arg(&partial)
        .args(["--name", &format!("sweep-{sweep_pid}-{index}"), "--quiet"])
        .stdin(Stdio::null())
        .stdout(log_file)
        .stderr(log_err);
    // SAFETY: between fork and exec only prctl(2) and getppid(2), both async-signal-safe.
    unsafe {
        command.pre_exec(
            move || match protocol::signals::terminate_with_parent(sweep_pid) {
                Ok(true) => Ok(()),
                Ok(false) => Err(std::io::Error::other("the sweep is gone")),
                Err(e) => Err(e),
            },
        );
    }
    let child = command
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", settings.uavsim_exe.display()))?;
    Ok(Running {
        index,
        child,
        partial,
        started: Instant::now(),
    })
}

/// What became of a run that ended.
enum Finished {
    /// It wrote its summary and its folder is kept; `completed` unless it failed.
    Kept {
        /// The world said `completed`.
        completed: bool,
    },
    /// It left no results (or was interrupted on its own): a row for this sweep's table,
    /// and it runs again next time.
    WithoutResults(Row),
    /// The sweep is stopping: what it left is removed, and it is simply missing.
    Dropped,
}

/// Keeps a run that wrote its summary (its folder renamed from `.partial-PID`); removes
/// what any other left.
fn finish(
    out: &Path,
    plan: &Plan,
    r: &Running,
    status: std::process::ExitStatus,
    sweep_interrupted: bool,
) -> Finished {
    let run = &plan.runs[r.index];
    let end = std::fs::read_to_string(r.partial.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|s| s["end"].as_str().map(str::to_string));
    let log = log_path(out, run);
    if let Some(end @ ("completed" | "failed")) = end.as_deref() {
        return match std::fs::rename(&r.partial, finished_dir(out, run)) {
            Ok(()) => Finished::Kept {
                completed: end == "completed",
            },
            Err(e) => Finished::WithoutResults(Row::without_results(
                r.index,
                format!("cannot keep its results: {e}"),
            )),
        };
    }
    let _ = std::fs::remove_dir_all(&r.partial);
    if sweep_interrupted {
        return Finished::Dropped;
    }
    let why = match (end, status.code()) {
        (Some(end), _) => format!("the run ended '{end}' (a signal?); it runs again next time"),
        (None, Some(code)) => format!(
            "uavsim run exited with status {code} without results; its output: {}",
            log.display()
        ),
        (None, None) => format!(
            "uavsim run was killed by a signal without results; its output: {}",
            log.display()
        ),
    };
    Finished::WithoutResults(Row::without_results(r.index, why))
}
