//! `uavsim sweep`: one mission run over many seeds and values, each run an ordinary
//! `uavsim run` in a folder of its own, gathered into one table, statistics and plots.
//!
//! ```text
//! uavsim sweep configs/flocking.ini --seeds 1..10 \
//!     --set Global.longLoss=0,0.2,0.4 --set Behaviour.recovery=true,false --out results/s
//! ```
//!
//! The steps, in order: [`spec`] checks the arguments, [`plan`] lists every run and its
//! folder, every combination's mission is resolved (a refusal names the combination and
//! nothing runs), [`runner`] runs what is missing K at a time, [`table`] reads each run's
//! `summary.json` into `sweep.csv` and the statistics into `summary.csv` and
//! `summary.json`, and [`plot`] draws them.

pub mod plan;
pub mod plot;
pub mod progress;
pub mod runner;
pub mod spec;
pub mod stats;
pub mod table;

use mission::MissionError;
use model::mission::BehaviourCatalog;
use plan::Plan;
use std::os::fd::AsRawFd as _;
use std::path::{Path, PathBuf};

/// What a sweep is asked to do.
pub struct SweepOptions<'a> {
    /// The mission file, as given (runs get it as given, so `summary.json` names it so).
    pub mission: PathBuf,
    /// `--seeds`; `None`: the mission's own seed.
    pub seeds: Option<String>,
    /// Every `--set SECTION.KEY=V1,V2,...`.
    pub sets: Vec<String>,
    /// The sweep's folder.
    pub out: PathBuf,
    /// Runs at a time.
    pub jobs: usize,
    /// `--duration` for every run.
    pub duration_s: Option<f64>,
    /// `--start` for every run.
    pub start: bool,
    /// The `uavsim` executable the runs are.
    pub uavsim_exe: PathBuf,
    /// The behaviours the missions may name.
    pub catalog: &'a dyn BehaviourCatalog,
}

/// Why a sweep did not run, or could not write its tables.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A `--seeds`, `--set` or `--jobs` argument is refused.
    #[error(transparent)]
    Spec(#[from] spec::SpecError),
    /// `--set` sweeps the seed, which `--seeds` gives.
    #[error("--set {0}: the seed is swept with --seeds (for instance --seeds 1..10)")]
    SeedSwept(String),
    /// A combination makes the mission invalid.
    #[error("combination {combination}: {source}")]
    Mission {
        /// The combination, as `key=value, key=value`.
        combination: String,
        /// Why the mission is refused (boxed: it is large, and comes once).
        source: Box<MissionError>,
    },
    /// `--duration` outside its range.
    #[error("--duration: expected a positive number of seconds, found {found:?} (range: {range})")]
    Duration {
        /// As given.
        found: f64,
        /// The range.
        range: mission::bounds::Range,
    },
    /// The mission waits for a start request (`autoStart=false`) and nobody would send it.
    #[error(
        "{0}: the mission waits for a start request (autoStart=false); give --start to start each run at once"
    )]
    WaitsForStart(String),
    /// The folder holds a sweep of another mission or other run settings.
    #[error("{dir}: holds a sweep of {what}; give another --out, or remove the folder")]
    OtherSweep {
        /// The folder.
        dir: String,
        /// What differs.
        what: String,
    },
    /// Another sweep is writing into the folder.
    #[error("{0}: another uavsim sweep is writing into this folder")]
    Busy(String),
    /// A file of the sweep could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The plots could not be drawn.
    #[error("cannot draw the plots: {0}")]
    Plot(String),
}

impl SweepError {
    /// True for refusals of the arguments or the mission (exit code 2; nothing ran).
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, Self::Io { .. } | Self::Plot(_))
    }
}

/// What a sweep did.
#[derive(Debug)]
pub struct SweepReport {
    /// Runs planned.
    pub planned: usize,
    /// Of those, finished by earlier sweeps into the same folder.
    pub already_done: usize,
    /// Rows in `sweep.csv`.
    pub rows: usize,
    /// Of those, failed.
    pub failed: usize,
    /// A termination signal stopped the sweep before every run was made.
    pub interrupted: bool,
    /// Runs without kept results: what the same command runs next time.
    pub missing: usize,
    /// `sweep.csv`, `summary.csv`, `summary.json` and the plots.
    pub files: Vec<PathBuf>,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> SweepError + '_ {
    move |source| SweepError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Runs the sweep `options` describes.
pub fn run(options: &SweepOptions<'_>) -> Result<SweepReport, SweepError> {
    let (plan, seeds) = plan(options)?;
    let out = &options.out;
    std::fs::create_dir_all(out).map_err(io(out))?;
    let _lock = lock(out)?;
    check_manifest(out, options)?;
    runner::remove_partials(out);
    let todo: Vec<usize> = (0..plan.runs.len())
        .filter(|&i| !runner::is_finished(out, &plan.runs[i]))
        .collect();
    let already_done = plan.runs.len() - todo.len();
    log::info!(
        "{} run(s) ({} combination(s) × {} seed(s)), {already_done} done before, {} to run, {} at a time; results in {}",
        plan.runs.len(),
        plan.combinations.len(),
        seeds.len(),
        todo.len(),
        options.jobs,
        out.display()
    );
    protocol::signals::install_termination_handlers().map_err(io(out))?;
    let settings = runner::RunSettings {
        uavsim_exe: options.uavsim_exe.clone(),
        mission: options.mission.clone(),
        duration_s: options.duration_s,
        start: options.start,
    };
    let mut progress = progress::Progress::new(plan.runs.len(), already_done, options.jobs);
    let ran = runner::run_all(out, &plan, &todo, options.jobs, &settings, &mut progress);
    progress.finish();
    let rows = gather(out, &plan, ran.without_results);
    let files = write_tables(out, &plan, &rows, &options.mission, &seeds)?;
    Ok(SweepReport {
        planned: plan.runs.len(),
        already_done,
        failed: rows.iter().filter(|r| r.outcome.end != "completed").count(),
        rows: rows.len(),
        interrupted: ran.interrupted,
        missing: plan
            .runs
            .iter()
            .filter(|r| !runner::is_finished(out, r))
            .count(),
        files,
    })
}

/// Checks the arguments and every combination's mission, and plans the runs.
fn plan(options: &SweepOptions<'_>) -> Result<(Plan, Vec<u64>), SweepError> {
    spec::check_jobs(options.jobs)?;
    let keys = spec::parse_sets(&options.sets)?;
    if let Some(k) = keys
        .iter()
        .find(|k| k.section.eq_ignore_ascii_case("Global") && k.key.eq_ignore_ascii_case("seed"))
    {
        return Err(SweepError::SeedSwept(k.path()));
    }
    if let Some(d) = options.duration_s {
        let range = mission::bounds::DURATION_S;
        if !range.contains(d) {
            return Err(SweepError::Duration { found: d, range });
        }
    }
    let given_seeds = options
        .seeds
        .as_deref()
        .map(spec::parse_seeds)
        .transpose()?;
    // The size is checked before the missions are read, so a huge sweep is refused at once.
    spec::check_size(&keys, given_seeds.as_ref().map_or(1, Vec::len))?;
    let mut plan = Plan::new(keys, &[]);
    let mut mission_seed = None;
    for c in 0..plan.combinations.len() {
        let m = mission::load_with(&options.mission, options.catalog, &plan.overrides(c)).map_err(
            |source| SweepError::Mission {
                combination: plan.describe(c),
                source: Box::new(source),
            },
        )?;
        if !m.auto_start && !options.start {
            return Err(SweepError::WaitsForStart(
                options.mission.display().to_string(),
            ));
        }
        mission_seed.get_or_insert(m.seed);
    }
    let seeds = given_seeds.unwrap_or_else(|| mission_seed.into_iter().collect());
    plan = Plan::new(plan.keys, &seeds);
    Ok((plan, seeds))
}

/// Holds an exclusive lock on `DIR/.lock` while the sweep runs.
fn lock(out: &Path) -> Result<std::fs::File, SweepError> {
    let path = out.join(".lock");
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(io(&path))?;
    // SAFETY: flock(2) on a descriptor this function owns.
    let locked = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0;
    if !locked {
        return Err(SweepError::Busy(out.display().to_string()));
    }
    Ok(file)
}

/// FNV-1a, 64 bits: a stable fingerprint of the mission text (not a defence).
fn fingerprint(bytes: &[u8]) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{hash:016x}")
}

/// `DIR/sweep.json` says which mission and run settings the finished runs in `DIR` were
/// made with; a sweep with others is refused rather than mixed in.
fn check_manifest(out: &Path, options: &SweepOptions<'_>) -> Result<(), SweepError> {
    let text = std::fs::read(&options.mission).map_err(io(&options.mission))?;
    let manifest = serde_json::json!({
        "mission": options.mission.display().to_string(),
        "mission_fingerprint": fingerprint(&text),
        "duration_s": options.duration_s,
        "start": options.start,
    });
    let path = out.join("sweep.json");
    if let Ok(old) = std::fs::read_to_string(&path) {
        let old: serde_json::Value = serde_json::from_str(&old).unwrap_or_default();
        let what = if old["mission"] != manifest["mission"] {
            Some(format!("another mission ({})", old["mission"]))
        } else if old["mission_fingerprint"] != manifest["mission_fingerprint"] {
            Some("this mission as it was before it was edited".to_string())
        } else if old["duration_s"] != manifest["duration_s"] {
            Some(format!("another --duration ({})", old["duration_s"]))
        } else if old["start"] != manifest["start"] {
            Some(format!("--start {}", old["start"]))
        } else {
            None
        };
        if let Some(what) = what {
            return Err(SweepError::OtherSweep {
                dir: out.display().to_string(),
                what,
            });
        }
        return Ok(());
    }
    write_file(&path, format!("{manifest:#}\n").as_bytes())
}

/// Every planned run's row, in plan order: finished runs from their files, runs that
/// left no results this time from `without_results`; runs not made are left out.
fn gather(out: &Path, plan: &Plan, without_results: Vec<table::Row>) -> Vec<table::Row> {
    let mut rows = Vec::new();
    for (i, run) in plan.runs.iter().enumerate() {
        if runner::is_finished(out, run) {
            let dir = runner::finished_dir(out, run);
            rows.push(
                table::Row::read(i, &dir).unwrap_or_else(|why| table::Row::without_results(i, why)),
            );
        } else if let Some(row) = without_results.iter().find(|r| r.run == i) {
            rows.push(row.clone());
        }
    }
    rows
}

/// Writes `path` whole or not at all (a temporary file renamed over it).
fn write_file(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))
}

fn write_tables(
    out: &Path,
    plan: &Plan,
    rows: &[table::Row],
    mission: &Path,
    seeds: &[u64],
) -> Result<Vec<PathBuf>, SweepError> {
    let summary = table::summarise(plan, rows, &mission.display().to_string(), seeds);
    let json = serde_json::to_string_pretty(&summary).map_err(|e| SweepError::Io {
        path: out.join("summary.json").display().to_string(),
        source: e.into(),
    })?;
    let files = [
        ("sweep.csv", table::sweep_csv(plan, rows)),
        ("summary.csv", table::summary_csv(plan, &summary)),
        ("summary.json", json + "\n"),
    ];
    let mut written = Vec::new();
    for (name, text) in files {
        let path = out.join(name);
        write_file(&path, text.as_bytes())?;
        written.push(path);
    }
    // Plots of an earlier sweep with other keys would mislead: they are drawn anew.
    let plots = out.join("plots");
    let _ = std::fs::remove_dir_all(&plots);
    std::fs::create_dir_all(&plots).map_err(io(&plots))?;
    written.extend(plot::draw_all(&plots, plan, &summary, rows).map_err(SweepError::Plot)?);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::fingerprint;

    #[test]
    fn the_fingerprint_is_fnv1a() {
        assert_eq!(fingerprint(b""), "cbf29ce484222325");
        assert_eq!(fingerprint(b"a"), "af63dc4c8601ec8c");
    }
}
