//! The agent processes: spawning, noticing deaths, killing, and reaping.

use protocol::mission::AgentLaunch;
use std::io::Write;
use std::os::fd::AsFd;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// Errors of [`Supervisor::spawn`].
#[derive(Debug, thiserror::Error)]
pub enum SpawnError {
    /// The executable could not be started.
    #[error("cannot start agent {id} ({exe}): {source}")]
    Start {
        /// The agent's id.
        id: u32,
        /// The executable.
        exe: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The launch description could not be handed over.
    #[error("cannot hand agent {id} its launch description: {source}")]
    Handover {
        /// The agent's id.
        id: u32,
        /// The reason.
        source: std::io::Error,
    },
}

/// One agent process.
struct AgentProcess {
    child: Child,
    exit: Option<ExitStatus>,
}

/// Every agent process of a run, by slot.
pub struct Supervisor {
    procs: Vec<AgentProcess>,
}

/// How an agent process ended, in words for the results.
pub fn describe_exit(status: ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("process exited with code {code}"),
        (None, Some(signal)) => format!(
            "process killed by signal {} ({signal})",
            signal_name(signal)
        ),
        _ => "process ended".to_string(),
    }
}

fn signal_name(signal: i32) -> &'static str {
    match signal {
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGINT => "SIGINT",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        libc::SIGFPE => "SIGFPE",
        libc::SIGILL => "SIGILL",
        _ => "signal",
    }
}

impl Supervisor {
    /// An empty supervisor.
    pub fn new() -> Self {
        Self { procs: Vec::new() }
    }

    /// Starts one agent: `exe` with `args`, its launch description on standard input, in its
    /// own process group (a Ctrl-C in the terminal reaches the world, which stops the run).
    /// Returns its slot.
    pub fn spawn(
        &mut self,
        exe: &Path,
        args: &[String],
        launch: &AgentLaunch,
    ) -> Result<usize, SpawnError> {
        let id = launch.agent.id;
        let mut command = Command::new(exe);
        command.args(args).stdin(Stdio::piped()).process_group(0);
        // A behaviour's println! lands on the world's stderr, not in its stdout.
        if let Ok(stderr) = std::io::stderr().as_fd().try_clone_to_owned() {
            command.stdout(Stdio::from(stderr));
        }
        let mut child = command.spawn().map_err(|source| SpawnError::Start {
            id,
            exe: exe.display().to_string(),
            source,
        })?;
        let handover = serde_json::to_vec(launch)
            .map_err(std::io::Error::other)
            .and_then(|json| match child.stdin.take() {
                Some(mut stdin) => stdin.write_all(&json),
                None => Err(std::io::Error::other("no standard input")),
            });
        let slot = self.procs.len();
        self.procs.push(AgentProcess { child, exit: None });
        handover.map_err(|source| SpawnError::Handover { id, source })?;
        Ok(slot)
    }

    /// Agents that exited since the last call, with how.
    pub fn reap(&mut self) -> Vec<(usize, ExitStatus)> {
        let mut exited = Vec::new();
        for (slot, p) in self.procs.iter_mut().enumerate() {
            if p.exit.is_none()
                && let Ok(Some(status)) = p.child.try_wait()
            {
                p.exit = Some(status);
                exited.push((slot, status));
            }
        }
        exited
    }

    /// Kills the agent in `slot` (SIGKILL) and waits for it.
    pub fn kill(&mut self, slot: usize) {
        if let Some(p) = self.procs.get_mut(slot)
            && p.exit.is_none()
        {
            let _ = p.child.kill();
            p.exit = p.child.wait().ok();
        }
    }

    /// The process id of the agent in `slot`.
    pub fn pid(&self, slot: usize) -> Option<u32> {
        self.procs.get(slot).map(|p| p.child.id())
    }

    /// Waits up to `grace` for every agent to exit on its own, then kills the rest.
    pub fn stop_all(&mut self, grace: Duration) {
        let deadline = Instant::now() + grace;
        while self.procs.iter().any(|p| p.exit.is_none()) && Instant::now() < deadline {
            self.reap();
            std::thread::sleep(Duration::from_millis(2));
        }
        for slot in 0..self.procs.len() {
            self.kill(slot);
        }
    }
}

impl Default for Supervisor {
    fn default() -> Self {
        Self::new()
    }
}

impl Drop for Supervisor {
    /// No agent outlives its supervisor.
    fn drop(&mut self) {
        for slot in 0..self.procs.len() {
            self.kill(slot);
        }
    }
}

/// Where the agent of a mission entry comes from: the user's executable, or `uavsim agent`.
pub fn agent_command(
    uavsim_exe: &Path,
    executable: Option<&str>,
    run_name: &str,
    id: u32,
) -> (PathBuf, Vec<String>) {
    // The arguments only tell `ps` who is who; the launch description is on stdin.
    let tag = vec![
        "--run".to_string(),
        run_name.to_string(),
        "--id".to_string(),
        id.to_string(),
    ];
    match executable {
        Some(path) => (PathBuf::from(path), tag),
        None => (
            uavsim_exe.to_path_buf(),
            std::iter::once("agent".to_string()).chain(tag).collect(),
        ),
    }
}
