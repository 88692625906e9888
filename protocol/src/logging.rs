//! Diagnostics of every uavsim process over the `log` facade: libraries call `log::warn!` and
//! the like, and each executable installs this logger once ([`init`]).
//!
//! - A record is one line on standard error, `PROGRAM: LEVEL: message`: `uavsim: warning:
//!   ...`, `uavsim agent 3: error: ...`; information goes without a level.
//! - What is shown: the command line's verbosity (`-q` warnings and errors, by default
//!   information too, `-v` debug, `-vv` trace) for uavsim's own crates ([`OURS`]), a step
//!   less for the libraries beneath (rapier, zenoh: their warnings by default), and over it
//!   `RUST_LOG` when set (`warn`, `debug`, `iceoryx2=warn,info`: a level for every target, or
//!   for a target and the modules below it).
//! - iceoryx2's own log comes through under the target [`ICEORYX2_TARGET`], its message only
//!   (it names its origin with a dump of its internals) on one line: its errors by default,
//!   its warnings from `-v`, so that a failure's real cause still reaches the user.
//! - A world hands its filter to its children ([`spec`], as their `RUST_LOG`), so that an
//!   agent says as much as its world.

use log::{Level, LevelFilter, Log, Metadata, Record};
use std::sync::{OnceLock, RwLock};

/// The target of the records that come from iceoryx2.
pub const ICEORYX2_TARGET: &str = "iceoryx2";

/// uavsim's own crates and executables, whose records the verbosity is about.
pub const OURS: [&str; 13] = [
    "uavsim",
    "protocol",
    "mission",
    "sweep",
    "world_proc",
    "agent_proc",
    "radio_proc",
    "viewer_proc",
    "radio_probe",
    "uavsim_host",
    "_uavsim",
    "intruder",
    "spiral_agent",
];

/// A `RUST_LOG` directive that is not `[TARGET=]LEVEL`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "RUST_LOG: {0:?} is not LEVEL or TARGET=LEVEL (LEVEL one of off, error, warn, info, debug, trace)"
)]
pub struct FilterError(pub String);

/// Which records are shown: a level for every target, and levels for targets by name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Filter {
    /// For every target no directive names.
    pub default: LevelFilter,
    /// Per target name (a record's target equal to it or below it, `name::...`); the
    /// longest match wins.
    pub targets: Vec<(String, LevelFilter)>,
}

impl Filter {
    /// The filter of a command line's verbosity: -1 (`-q`), 0, 1 (`-v`), 2 (`-vv`) or more.
    pub fn of_verbosity(verbosity: i8) -> Self {
        let (ours, others, iceoryx2) = match verbosity {
            i8::MIN..=-1 => (LevelFilter::Warn, LevelFilter::Error, LevelFilter::Error),
            0 => (LevelFilter::Info, LevelFilter::Warn, LevelFilter::Error),
            1 => (LevelFilter::Debug, LevelFilter::Info, LevelFilter::Warn),
            _ => (LevelFilter::Trace, LevelFilter::Debug, LevelFilter::Info),
        };
        let mut targets: Vec<(String, LevelFilter)> =
            OURS.iter().map(|t| (t.to_string(), ours)).collect();
        targets.push((ICEORYX2_TARGET.to_string(), iceoryx2));
        Self {
            default: others,
            targets,
        }
    }

    /// Reads `RUST_LOG`-style directives, comma-separated, over `base`: a directive without
    /// a target sets every target's level but iceoryx2's, which keeps its own unless a
    /// directive names it.
    pub fn parse(spec: &str, base: Filter) -> Result<Self, FilterError> {
        let mut filter = base;
        for directive in spec.split(',').map(str::trim).filter(|d| !d.is_empty()) {
            let (target, level) = match directive.split_once('=') {
                Some((target, level)) => (Some(target.trim()), level.trim()),
                None => (None, directive),
            };
            let level: LevelFilter = level
                .parse()
                .map_err(|_| FilterError(directive.to_string()))?;
            match target {
                None => {
                    filter.default = level;
                    filter.targets.retain(|(t, _)| t == ICEORYX2_TARGET);
                }
                Some("") => return Err(FilterError(directive.to_string())),
                Some(target) => {
                    filter.targets.retain(|(t, _)| t != target);
                    filter.targets.push((target.to_string(), level));
                }
            }
        }
        Ok(filter)
    }

    /// The level shown for records of `target`.
    pub fn level_of(&self, target: &str) -> LevelFilter {
        self.targets
            .iter()
            .filter(|(name, _)| {
                target == name
                    || target
                        .strip_prefix(name.as_str())
                        .is_some_and(|rest| rest.starts_with("::"))
            })
            .max_by_key(|(name, _)| name.len())
            .map_or(self.default, |(_, level)| *level)
    }

    /// The most verbose level of any target.
    fn max(&self) -> LevelFilter {
        self.targets
            .iter()
            .map(|(_, level)| *level)
            .fold(self.default, std::cmp::Ord::max)
    }

    /// As `RUST_LOG` directives: what [`Filter::parse`] reads back as this filter.
    pub fn to_spec(&self) -> String {
        let mut directives = vec![self.default.to_string().to_lowercase()];
        directives.extend(
            self.targets
                .iter()
                .map(|(t, l)| format!("{t}={}", l.to_string().to_lowercase())),
        );
        directives.join(",")
    }
}

/// The logger of this process.
struct Logger {
    program: RwLock<String>,
    filter: Filter,
}

impl Log for Logger {
    fn enabled(&self, metadata: &Metadata) -> bool {
        metadata.level() <= self.filter.level_of(metadata.target())
    }

    fn log(&self, record: &Record) {
        // The process's own errors, shown or not, are its last words for the world; iceoryx2's
        // come back inside ours as their causes.
        if record.level() == Level::Error && record.target() != ICEORYX2_TARGET {
            crate::last_words::say(&record.args().to_string());
        }
        if !self.enabled(record.metadata()) {
            return;
        }
        let level = match record.level() {
            Level::Error => "error: ",
            Level::Warn => "warning: ",
            Level::Info => "",
            Level::Debug => "debug: ",
            Level::Trace => "trace: ",
        };
        let program = self.program.read().map(|p| p.clone()).unwrap_or_default();
        // One write a line, so that the lines of processes sharing the terminal never
        // interleave; a closed standard error loses the line, never panics.
        let line = format!("{program}: {level}{}\n", record.args());
        let _ = std::io::Write::write_all(&mut std::io::stderr().lock(), line.as_bytes());
    }

    fn flush(&self) {}
}

static LOGGER: OnceLock<Logger> = OnceLock::new();

/// Forwards iceoryx2's records to the `log` facade.
struct FromIceoryx2;

impl iceoryx2_log::Log for FromIceoryx2 {
    fn log(
        &self,
        level: iceoryx2_log::LogLevel,
        _origin: core::fmt::Arguments,
        message: core::fmt::Arguments,
    ) {
        use iceoryx2_log::LogLevel as L;
        let level = match level {
            L::Trace => Level::Trace,
            L::Debug => Level::Debug,
            L::Info => Level::Info,
            L::Warn => Level::Warn,
            L::Error | L::Fatal => Level::Error,
        };
        if log::log_enabled!(target: ICEORYX2_TARGET, level) {
            let text = message.to_string();
            let line = text.split_whitespace().collect::<Vec<_>>().join(" ");
            log::log!(target: ICEORYX2_TARGET, level, "iceoryx2: {line}");
        }
    }
}

static FROM_ICEORYX2: FromIceoryx2 = FromIceoryx2;

/// The level below which iceoryx2 need not even format its records.
fn iceoryx2_level(filter: LevelFilter) -> iceoryx2_log::LogLevel {
    use iceoryx2_log::LogLevel as L;
    match filter {
        LevelFilter::Off | LevelFilter::Error => L::Error,
        LevelFilter::Warn => L::Warn,
        LevelFilter::Info => L::Info,
        LevelFilter::Debug => L::Debug,
        LevelFilter::Trace => L::Trace,
    }
}

/// Installs the logger of this process, named `program` in every line (`uavsim`, `uavsim
/// radio`), and routes iceoryx2's log through it: the filter from `RUST_LOG` when set, else
/// from `verbosity` (-1 quiet, 0, 1, 2 verbose). A `RUST_LOG` that cannot be read is said
/// once, as a warning, and the verbosity's filter used. A second call changes nothing.
pub fn init(program: &str, verbosity: i8) {
    let base = Filter::of_verbosity(verbosity);
    let (filter, refused) = match std::env::var("RUST_LOG") {
        Ok(spec) => match Filter::parse(&spec, base.clone()) {
            Ok(filter) => (filter, None),
            Err(e) => (base, Some(e)),
        },
        Err(_) => (base, None),
    };
    let max = filter.max();
    let iceoryx2 = filter.level_of(ICEORYX2_TARGET);
    let logger = LOGGER.get_or_init(|| Logger {
        program: RwLock::new(program.to_string()),
        filter,
    });
    if log::set_logger(logger).is_ok() {
        log::set_max_level(max);
        iceoryx2_log::set_logger(&FROM_ICEORYX2);
        iceoryx2_log::set_log_level(iceoryx2_level(iceoryx2));
    }
    if let Some(e) = refused {
        log::warn!("{e}; the default levels apply");
    }
}

/// Renames the program in the lines from now on (an agent, once it knows its id).
pub fn set_program(program: &str) {
    if let Some(logger) = LOGGER.get()
        && let Ok(mut name) = logger.program.write()
    {
        *name = program.to_string();
    }
}

/// The filter in force, as `RUST_LOG` directives for a child process; `None` before
/// [`init`].
pub fn spec() -> Option<String> {
    LOGGER.get().map(|logger| logger.filter.to_spec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verbosity_sets_ours_and_iceoryx2s_levels() {
        let quiet = Filter::of_verbosity(-1);
        assert_eq!(quiet.level_of("world_proc::world"), LevelFilter::Warn);
        assert_eq!(quiet.level_of("iceoryx2"), LevelFilter::Error);
        let normal = Filter::of_verbosity(0);
        assert_eq!(normal.level_of("uavsim"), LevelFilter::Info);
        assert_eq!(
            normal.level_of("world_proc::world::deaths"),
            LevelFilter::Info
        );
        // The libraries beneath say their warnings.
        assert_eq!(normal.level_of("rapier3d::pipeline"), LevelFilter::Warn);
        assert_eq!(normal.level_of("zenoh::net"), LevelFilter::Warn);
        assert_eq!(normal.level_of("iceoryx2"), LevelFilter::Error);
        let verbose = Filter::of_verbosity(1);
        assert_eq!(verbose.level_of("uavsim_host::relay"), LevelFilter::Debug);
        assert_eq!(verbose.level_of("rapier3d"), LevelFilter::Info);
        assert_eq!(verbose.level_of("iceoryx2"), LevelFilter::Warn);
        assert_eq!(
            Filter::of_verbosity(5).level_of("sweep"),
            LevelFilter::Trace
        );
    }

    #[test]
    fn rust_log_directives_set_the_default_and_targets_longest_first() {
        let f = Filter::parse(
            "debug, world_proc=warn,world_proc::world=trace,iceoryx2=off",
            Filter::of_verbosity(0),
        )
        .unwrap();
        assert_eq!(f.level_of("agent_proc::runtime"), LevelFilter::Debug);
        assert_eq!(f.level_of("world_proc::results"), LevelFilter::Warn);
        assert_eq!(f.level_of("world_proc::world::control"), LevelFilter::Trace);
        // A name is matched as a whole path segment.
        assert_eq!(f.level_of("world_proc_extra"), LevelFilter::Debug);
        assert_eq!(f.level_of("iceoryx2"), LevelFilter::Off);
        // Read back from its spec, the same filter.
        assert_eq!(Filter::parse(&f.to_spec(), Filter::of_verbosity(0)), Ok(f));
        // A bare level sets every target but iceoryx2, ours included.
        let bare = Filter::parse("trace", Filter::of_verbosity(0)).unwrap();
        assert_eq!(bare.level_of("iceoryx2"), LevelFilter::Error);
        assert_eq!(bare.level_of("world_proc"), LevelFilter::Trace);
        assert_eq!(bare.level_of("rapier3d"), LevelFilter::Trace);
        let quiet_ours = Filter::parse("off", Filter::of_verbosity(1)).unwrap();
        assert_eq!(quiet_ours.level_of("agent_proc::runtime"), LevelFilter::Off);
        assert_eq!(
            Filter::parse("", Filter::of_verbosity(-1)),
            Ok(Filter::of_verbosity(-1))
        );
    }

    #[test]
    fn bad_directives_are_refused_by_name() {
        for bad in ["loud", "world_proc=loud", "=warn", "a=b=c"] {
            let e = Filter::parse(bad, Filter::of_verbosity(0)).unwrap_err();
            assert!(e.to_string().contains("RUST_LOG"), "{e}");
        }
    }
}
