//! Python behaviours (`1\behaviour=behaviours/circle.py`): the interpreter that runs them,
//! and the check that `uavsim check` and `uavsim run` make of them before anything starts.
//!
//! A Python agent is `PYTHON -m uavsim._agent FILE --run NAME --id N` with its launch
//! description on standard input, as any agent executable: the `uavsim` package's extension
//! module runs the agent runtime (lockstep, flight controller, radio) and calls the
//! behaviour class the file defines.

use model::mission::{AgentRole, Mission};
use std::io::Read as _;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use supervisor::{PYTHON_ENV, interpreter_from};

/// How long the check of a mission's Python behaviours may take (it imports them).
const CHECK_TIMEOUT: Duration = Duration::from_secs(60);

/// Why a mission's Python behaviours cannot run.
#[derive(Debug, thiserror::Error)]
pub enum PythonError {
    /// The interpreter could not be started.
    #[error(
        "cannot start the Python interpreter '{interpreter}' for {file}: {source} (set [Global] python or {PYTHON_ENV}, or put python3 on PATH)"
    )]
    NoInterpreter {
        /// The interpreter.
        interpreter: String,
        /// A behaviour file that needs it.
        file: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The interpreter has no `uavsim` package.
    #[error(
        "the Python interpreter '{interpreter}' has no uavsim package: install it into that environment with `pip install ./python` (from the uavsim checkout){detail}"
    )]
    NoPackage {
        /// The interpreter.
        interpreter: String,
        /// What Python said, when it said more.
        detail: String,
    },
    /// A behaviour file does not load, or defines no behaviour class for its role.
    #[error("{file}: {detail}")]
    Behaviour {
        /// The behaviour file.
        file: String,
        /// What is wrong: the syntax error with its line, the exception, the missing class.
        detail: String,
    },
    /// The check did not end within its time.
    #[error(
        "checking the Python behaviours took over {} s (does a behaviour file loop at import?)",
        CHECK_TIMEOUT.as_secs()
    )]
    Timeout,
}

/// The interpreter of `mission`'s Python behaviours.
pub fn interpreter(mission: &Mission) -> PathBuf {
    interpreter_from(mission.python.as_deref())
}

/// Every Python behaviour of `mission` with its role, once each.
fn python_behaviours(mission: &Mission) -> Vec<(String, AgentRole)> {
    let uavs = mission.agents.iter().cloned().map(|a| (a, AgentRole::Uav));
    let base = mission
        .base_station
        .iter()
        .map(|b| (b.as_agent(), AgentRole::BaseStation));
    let mut out: Vec<(String, AgentRole)> = Vec::new();
    for (agent, role) in uavs.chain(base).filter(|(a, _)| a.is_python()) {
        if let Some(path) = agent.executable
            && !out.iter().any(|(p, r)| *p == path && *r == role)
        {
            out.push((path, role));
        }
    }
    out
}

/// Loads every Python behaviour of `mission` in its interpreter, as its agent would: a file
/// that does not compile or import, or defines no `uavsim.Behaviour` (a UAV's) or
/// `uavsim.Station` (the base station's) subclass, is refused, as is an interpreter without
/// the `uavsim` package. Nothing runs for a mission without Python behaviours.
pub fn check_behaviours(mission: &Mission) -> Result<(), PythonError> {
    let files = python_behaviours(mission);
    let Some((first, _)) = files.first() else {
        return Ok(());
    };
    let python = interpreter(mission);
    let mut command = Command::new(&python);
    command.args(["-m", "uavsim._check"]);
    for (path, role) in &files {
        let role = match role {
            AgentRole::Uav => "uav",
            AgentRole::BaseStation => "station",
        };
        command.arg(format!("{role}:{path}"));
    }
    let mut child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|source| PythonError::NoInterpreter {
            interpreter: python.display().to_string(),
            file: first.clone(),
            source,
        })?;
    let deadline = Instant::now() + CHECK_TIMEOUT;
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(10)),
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(PythonError::Timeout);
            }
        }
    };
    let mut stdout = String::new();
    let mut stderr = String::new();
    if let Some(mut out) = child.stdout.take() {
        let _ = out.read_to_string(&mut stdout);
    }
    if let Some(mut err) = child.stderr.take() {
        let _ = err.read_to_string(&mut stderr);
    }
    if status.success() {
        return Ok(());
    }
    // `_check` writes one line per refused file: FILE<TAB>what is wrong.
    if let Some((file, detail)) = stdout.lines().find_map(|l| l.split_once('\t')) {
        return Err(PythonError::Behaviour {
            file: file.to_string(),
            detail: detail.replace("\\n", "\n"),
        });
    }
    let said = stderr.trim().lines().last().unwrap_or("").to_string();
    Err(PythonError::NoPackage {
        interpreter: python.display().to_string(),
        detail: if said.is_empty() {
            String::new()
        } else {
            format!(" ({said})")
        },
    })
}
