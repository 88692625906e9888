//! The child processes of a run (the world's agents, radio and gateway; a relay's agents):
//! starting them bounded, noticing and describing their deaths, killing, and reaping.

use std::io::Write;
use std::os::fd::{AsFd, AsRawFd as _};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// Errors of [`Supervisor::spawn`].
#[derive(Debug, thiserror::Error)]
pub enum SpawnError {
    /// The executable could not be started.
    #[error("cannot start {who} ({exe}): {source}")]
    Start {
        /// Which process: `agent 3`, `the radio`.
        who: String,
        /// The executable.
        exe: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The launch description could not be handed over.
    #[error("cannot hand {who} its launch description: {source}")]
    Handover {
        /// Which process.
        who: String,
        /// The reason.
        source: std::io::Error,
    },
    /// The file for its last words could not be made.
    #[error("cannot make the file for the last words of {who}: {source}")]
    LastWords {
        /// Which process.
        who: String,
        /// The reason.
        source: std::io::Error,
    },
}

/// One child process. It is reaped with wait4(2) rather than through `Child`, for its
/// resource usage; once reaped, its `Child` is never used again (the pid may be reused).
struct AgentProcess {
    child: Child,
    exit: Option<ExitStatus>,
    /// Peak resident memory, bytes.
    peak_rss_bytes: u64,
    /// True once `peak_rss_bytes` was read from the running process.
    sampled: bool,
    /// Its CPU time when the tick loop began ([`Supervisor::mark_cpu_start`]), ns.
    cpu_at_start_ns: Option<u64>,
    /// The file where it leaves the error it exits with ([`protocol::last_words`]).
    last_words: std::fs::File,
}

impl AgentProcess {
    fn sample_rss(&mut self) {
        if let Some(bytes) = vm_hwm_bytes(self.child.id()) {
            self.peak_rss_bytes = self.peak_rss_bytes.max(bytes);
            self.sampled = true;
        }
    }

    /// The kernel's figure at exit, for a process never sampled.
    fn keep_rss(&mut self, rusage_bytes: u64) {
        if !self.sampled {
            self.peak_rss_bytes = rusage_bytes;
        }
    }
}

/// Waits for `pid` (blocking or not): its status and peak resident memory once it exited.
fn wait4(pid: u32, block: bool) -> Option<(ExitStatus, u64)> {
    let mut status: libc::c_int = 0;
    // SAFETY: wait4 fills the status and the zeroed rusage it is given.
    let mut usage: libc::rusage = unsafe { core::mem::zeroed() };
    let flags = if block { 0 } else { libc::WNOHANG };
    let reaped = unsafe { libc::wait4(pid as libc::pid_t, &mut status, flags, &mut usage) };
    (reaped == pid as libc::pid_t).then(|| {
        (
            ExitStatus::from_raw(status),
            usage.ru_maxrss.max(0) as u64 * 1024,
        )
    })
}

/// The peak resident memory of the live process `pid` so far (`VmHWM`), bytes.
///
/// The kernel's `ru_maxrss` of a child is no measure of it: exec keeps the high-water mark of
/// the memory it replaces, and a spawned child starts in the spawner's (the world's, 20 MB at
/// 100 agents), so every agent would report at least the world's size.
fn vm_hwm_bytes(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Proportional set size of `pid` (`Pss` in `/proc/PID/smaps_rollup`), bytes: its private
/// pages, and each page it shares with others divided among them, so that the figures of
/// processes that share one binary add up to the memory they use together.
pub fn pss_bytes(pid: u32) -> Option<u64> {
    let rollup = std::fs::read_to_string(format!("/proc/{pid}/smaps_rollup")).ok()?;
    let line = rollup.lines().find(|l| l.starts_with("Pss:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// The CPU time the live process `pid` has had so far, every thread of it, ns: the first
/// field of each `/proc/PID/task/TID/schedstat`, the scheduler's own count of time on a
/// CPU (the clock ticks of `/proc/PID/stat` are 4 to 10 ms coarse).
pub fn cpu_ns(pid: u32) -> Option<u64> {
    let tasks = std::fs::read_dir(format!("/proc/{pid}/task")).ok()?;
    let mut total = 0u64;
    for task in tasks.flatten() {
        // A thread that ended since the listing counts nothing more.
        let Ok(stat) = std::fs::read_to_string(task.path().join("schedstat")) else {
            continue;
        };
        total += stat
            .split_whitespace()
            .next()
            .and_then(|ns| ns.parse::<u64>().ok())
            .unwrap_or(0);
    }
    Some(total)
}

/// Raises this process's soft limit of open files to its hard limit: the world holds
/// descriptors for every agent's connections and pipes, and a thousand agents pass the
/// common soft default of 1024. Returns the limit now in force.
pub fn raise_open_file_limit() -> std::io::Result<u64> {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit/setrlimit with a valid rlimit struct.
    unsafe {
        if libc::getrlimit(libc::RLIMIT_NOFILE, &mut limit) != 0 {
            return Err(std::io::Error::last_os_error());
        }
        if limit.rlim_cur < limit.rlim_max {
            limit.rlim_cur = limit.rlim_max;
            if libc::setrlimit(libc::RLIMIT_NOFILE, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
        }
    }
    Ok(limit.rlim_cur)
}

/// Every agent process of a run, by slot.
pub struct Supervisor {
    procs: Vec<AgentProcess>,
    /// This process's CPU time at [`Supervisor::mark_cpu_start`], ns.
    own_cpu_at_start_ns: Option<u64>,
    /// The sum of every live child's PSS when last sampled, bytes.
    children_pss_bytes: u64,
}

/// How an agent process ended, in words for the results.
///
/// Every status described here is one uavsim did not cause (a process it kills it waits for
/// itself): a SIGKILL is said to come from elsewhere, and from the kernel's out-of-memory
/// killer when this cgroup's `memory.events` has counted one.
pub fn describe_exit(status: ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("process exited with code {code}"),
        (None, Some(libc::SIGKILL)) => {
            let oom = match oom_kills_in_this_cgroup() {
                Some(n) if n > 0 => format!(
                    "; this cgroup's memory.events counts {n} kill(s) by the kernel's out-of-memory killer"
                ),
                _ => String::new(),
            };
            format!("process killed by signal SIGKILL (9), which uavsim did not send{oom}")
        }
        (None, Some(signal)) => format!(
            "process killed by signal {} ({signal})",
            signal_name(signal)
        ),
        _ => "process ended".to_string(),
    }
}

/// True for the exit of an agent that could not allocate memory
/// ([`protocol::attach::EXIT_OUT_OF_MEMORY`]).
pub fn out_of_memory(status: ExitStatus) -> bool {
    status.code() == Some(i32::from(protocol::attach::EXIT_OUT_OF_MEMORY))
}

/// The `oom_kill` count of this process's cgroup (cgroup v2), if it can be read.
fn oom_kills_in_this_cgroup() -> Option<u64> {
    let cgroup = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let path = cgroup.lines().find_map(|l| l.strip_prefix("0::"))?;
    let events =
        std::fs::read_to_string(format!("/sys/fs/cgroup{}/memory.events", path.trim())).ok()?;
    events
        .lines()
        .find_map(|l| l.strip_prefix("oom_kill "))
        .and_then(|n| n.trim().parse().ok())
}

/// How an agent process is bounded: what it may allocate, and first to go under memory
/// pressure ([`AGENT_OOM_SCORE_ADJ`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AgentBounds {
    /// Its RLIMIT_DATA: private virtual memory (`VmData`), bytes.
    pub memory_limit_bytes: u64,
}

impl AgentBounds {
    /// The bounds of `[Global] agentMemoryLimit` = `mb` (MiB).
    pub fn of_limit_mb(mb: u64) -> Self {
        Self {
            memory_limit_bytes: mb.saturating_mul(1 << 20),
        }
    }
}

/// What an agent process's `oom_score_adj` is set to: under memory pressure the kernel kills
/// an agent (which loses one UAV) before the world or the radio (which would lose the run).
pub const AGENT_OOM_SCORE_ADJ: &[u8] = b"1000";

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
        Self {
            procs: Vec::new(),
            own_cpu_at_start_ns: None,
            children_pss_bytes: 0,
        }
    }

    /// Starts one child (`who` names it in errors): `exe` with `args`, `launch` as JSON on its
    /// standard input, in its own process group (a Ctrl-C in the terminal reaches the world,
    /// which stops the run). An agent gets its [`AgentBounds`]. Returns its index.
    pub fn spawn(
        &mut self,
        who: &str,
        exe: &Path,
        args: &[String],
        launch: &impl serde::Serialize,
        agent: Option<AgentBounds>,
    ) -> Result<usize, SpawnError> {
        let handover = launch_file(launch).map_err(|source| SpawnError::Handover {
            who: who.to_string(),
            source,
        })?;
        let last_words =
            protocol::last_words::create().map_err(|source| SpawnError::LastWords {
                who: who.to_string(),
                source,
            })?;
        let mut command = Command::new(exe);
        command
            .args(args)
            .stdin(Stdio::from(handover))
            .process_group(0)
            .env(
                protocol::last_words::ENV,
                protocol::last_words::FD.to_string(),
            );
        let last_words_fd = last_words.as_raw_fd();
        let identity = protocol::last_words::identity(&last_words).map_err(|source| {
            SpawnError::LastWords {
                who: who.to_string(),
                source,
            }
        })?;
        // SAFETY: give_to_child calls only fstat, dup2 and fcntl, between fork and exec.
        unsafe {
            command.pre_exec(move || protocol::last_words::give_to_child(last_words_fd, identity));
        }
        if let Some(bounds) = agent {
            // SAFETY: setrlimit, open, write and close are async-signal-safe; the path and
            // the value are static. Raising one's own score needs no privilege; a failure
            // leaves it. Lowering a limit needs none either.
            unsafe {
                command.pre_exec(move || {
                    // Never above a hard limit the world was given (ulimit -d).
                    let mut data = libc::rlimit {
                        rlim_cur: 0,
                        rlim_max: 0,
                    };
                    if libc::getrlimit(libc::RLIMIT_DATA, &mut data) != 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                    data.rlim_max = data.rlim_max.min(bounds.memory_limit_bytes);
                    data.rlim_cur = data.rlim_max;
                    if libc::setrlimit(libc::RLIMIT_DATA, &data) != 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                    let fd = libc::open(c"/proc/self/oom_score_adj".as_ptr(), libc::O_WRONLY);
                    if fd >= 0 {
                        let _ = libc::write(
                            fd,
                            AGENT_OOM_SCORE_ADJ.as_ptr().cast(),
                            AGENT_OOM_SCORE_ADJ.len(),
                        );
                        libc::close(fd);
                    }
                    Ok(())
                });
            }
        }
        // A child says as much as its parent.
        if let Some(spec) = protocol::logging::spec() {
            command.env("RUST_LOG", spec);
        }
        // A behaviour's println! lands on the world's stderr, not in its stdout.
        if let Ok(stderr) = std::io::stderr().as_fd().try_clone_to_owned() {
            command.stdout(Stdio::from(stderr));
        }
        let child = command.spawn().map_err(|source| SpawnError::Start {
            who: who.to_string(),
            exe: exe.display().to_string(),
            source,
        })?;
        let slot = self.procs.len();
        self.procs.push(AgentProcess {
            child,
            exit: None,
            peak_rss_bytes: 0,
            sampled: false,
            cpu_at_start_ns: None,
            last_words,
        });
        Ok(slot)
    }

    /// Agents that exited since the last call, with how.
    pub fn reap(&mut self) -> Vec<(usize, ExitStatus)> {
        let mut exited = Vec::new();
        for (slot, p) in self.procs.iter_mut().enumerate() {
            if p.exit.is_none()
                && let Some((status, rss)) = wait4(p.child.id(), false)
            {
                p.exit = Some(status);
                p.keep_rss(rss);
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
            p.sample_rss();
            let _ = p.child.kill();
            if let Some((status, rss)) = wait4(p.child.id(), true) {
                p.exit = Some(status);
                p.keep_rss(rss);
            }
        }
    }

    /// How the child `slot` ended ([`describe_exit`]), with the error it said it exits with
    /// when it exited with a failing code and said one ([`protocol::last_words`]).
    pub fn describe_end(&self, slot: usize, status: ExitStatus) -> String {
        let how = describe_exit(status);
        let words = self
            .procs
            .get(slot)
            .filter(|_| status.code().is_some_and(|code| code != 0))
            .and_then(|p| protocol::last_words::read(&p.last_words));
        match words {
            Some(words) => format!("{how}: {words}"),
            None => how,
        }
    }

    /// The process id of the agent in `slot`.
    pub fn pid(&self, slot: usize) -> Option<u32> {
        self.procs.get(slot).map(|p| p.child.id())
    }

    /// Samples the peak resident memory of every live child; the world calls it before it
    /// ends the run, while they are all still there.
    pub fn sample_peak_rss(&mut self) {
        let mut pss = 0;
        for p in self.procs.iter_mut().filter(|p| p.exit.is_none()) {
            p.sample_rss();
            pss += pss_bytes(p.child.id()).unwrap_or(0);
        }
        self.children_pss_bytes = pss;
    }

    /// Notes the CPU time so far of this process and of every live child:
    /// [`Supervisor::cpu_since_start_ns`] counts from here.
    pub fn mark_cpu_start(&mut self) {
        self.own_cpu_at_start_ns = cpu_ns(std::process::id());
        for p in self.procs.iter_mut().filter(|p| p.exit.is_none()) {
            p.cpu_at_start_ns = cpu_ns(p.child.id());
        }
    }

    /// The CPU time this process and the children still running have had since
    /// [`Supervisor::mark_cpu_start`], ns; a child that has exited is not counted (its time
    /// is gone with it).
    pub fn cpu_since_start_ns(&self) -> u64 {
        let since = |pid: u32, start: Option<u64>| Some(cpu_ns(pid)?.saturating_sub(start?));
        let children: u64 = self
            .procs
            .iter()
            .filter(|p| p.exit.is_none())
            .filter_map(|p| since(p.child.id(), p.cpu_at_start_ns))
            .sum();
        children + since(std::process::id(), self.own_cpu_at_start_ns).unwrap_or(0)
    }

    /// The sum of the live children's proportional set sizes at the last
    /// [`Supervisor::sample_peak_rss`], bytes.
    pub fn children_pss_bytes(&self) -> u64 {
        self.children_pss_bytes
    }

    /// Peak resident memory of the child `slot`, bytes (0 until it has been reaped): as last
    /// sampled while it ran, else the kernel's figure at its exit, which counts the world's
    /// memory too (see `vm_hwm_bytes`).
    pub fn peak_rss_bytes(&self, slot: usize) -> u64 {
        self.procs.get(slot).map_or(0, |p| p.peak_rss_bytes)
    }

    /// Waits up to `grace` for every agent to exit on its own, then kills the rest.
    pub fn stop_all(&mut self, grace: Duration) {
        let deadline = Instant::now() + grace;
        // A second Ctrl-C cuts the grace short.
        while self.procs.iter().any(|p| p.exit.is_none())
            && Instant::now() < deadline
            && !protocol::signals::stop_at_once()
        {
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

/// The launch description as an in-memory file to be the child's standard input. A pipe
/// would block the world once full if the child never read it (a user's executable may
/// not); a file is read at the child's leisure, and `startupTimeout` deals with a child that
/// never connects.
fn launch_file(launch: &impl serde::Serialize) -> std::io::Result<std::fs::File> {
    use std::io::{Seek, SeekFrom};
    use std::os::fd::FromRawFd;
    let json = serde_json::to_vec(launch).map_err(std::io::Error::other)?;
    // SAFETY: memfd_create takes a NUL-terminated name and flags and returns a new fd or -1.
    let fd = unsafe { libc::memfd_create(c"uavsim-launch".as_ptr(), libc::MFD_CLOEXEC) };
    if fd < 0 {
        return Err(std::io::Error::last_os_error());
    }
    // SAFETY: fd is a fresh descriptor that nothing else owns.
    let mut file = unsafe { std::fs::File::from_raw_fd(fd) };
    file.write_all(&json)?;
    file.seek(SeekFrom::Start(0))?;
    Ok(file)
}

/// Names the interpreter when the mission's `[Global] python` does not.
pub const PYTHON_ENV: &str = "UAVSIM_PYTHON";
/// The interpreter when neither says: `python3` on `PATH` (an active virtual
/// environment's).
pub const DEFAULT_PYTHON: &str = "python3";
/// The interpreter named by a mission's `[Global] python` (as written), else by
/// `UAVSIM_PYTHON`, else `python3`: a relay on another host finds its own so.
pub fn interpreter_from(python: Option<&str>) -> PathBuf {
    python
        .map(str::to_string)
        .or_else(|| std::env::var(PYTHON_ENV).ok().filter(|p| !p.is_empty()))
        .unwrap_or_else(|| DEFAULT_PYTHON.to_string())
        .into()
}

/// Where the agent of a mission entry comes from: the user's executable, a Python behaviour
/// file run by `python` with the `uavsim` package, or `uavsim agent`.
pub fn agent_command(
    uavsim_exe: &Path,
    executable: Option<&str>,
    python: &Path,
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
        Some(path) if model::mission::is_python_path(path) => (
            python.to_path_buf(),
            ["-m", "uavsim._agent", path]
                .into_iter()
                .map(String::from)
                .chain(tag)
                .collect(),
        ),
        Some(path) => (PathBuf::from(path), tag),
        None => (
            uavsim_exe.to_path_buf(),
            std::iter::once("agent".to_string()).chain(tag).collect(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_time_grows_with_work_and_a_process_that_is_not_has_none() {
        let me = std::process::id();
        let start = cpu_ns(me).expect("this process has a CPU time");
        // Work until the scheduler counts 20 ms more (a loaded machine gives less CPU per
        // second of wall time, never none for long).
        let deadline = Instant::now() + Duration::from_secs(20);
        let mut x = 1u64;
        let mut now = start;
        while now < start + 20_000_000 && Instant::now() < deadline {
            for _ in 0..100_000 {
                x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
            }
            now = cpu_ns(me).expect("this process has a CPU time");
        }
        assert!(now >= start + 20_000_000, "{start} ns then {now} ns");
        // Pids above the kernel's pid_max (4 194 304 at most) never exist.
        assert_eq!(cpu_ns(u32::MAX), None);
    }
}
