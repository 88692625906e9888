//! Helpers for tests that drive the real `uavsim` binary: a private iceoryx2 prefix and
//! folder per test, missions written on the fly, processes found through /proc, and a check
//! that nothing is left in /dev/shm.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

static COUNTER: AtomicU32 = AtomicU32::new(0);

/// One test's sandbox: its own iceoryx2 prefix (so parallel tests never meet) and folder.
pub struct Sandbox {
    pub prefix: String,
    pub dir: PathBuf,
}

impl Sandbox {
    pub fn new(name: &str) -> Self {
        let n = COUNTER.fetch_add(1, Ordering::SeqCst);
        let prefix = format!("ut{}x{n}_", std::process::id());
        let dir =
            std::env::temp_dir().join(format!("uavsim-test-{}-{n}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self { prefix, dir }
    }

    /// `uavsim` with this sandbox's prefix.
    pub fn uavsim(&self) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_uavsim"));
        c.env(protocol::ipc::PREFIX_ENV, &self.prefix);
        c
    }

    /// Writes a mission file into the sandbox.
    pub fn mission(&self, name: &str, text: &str) -> PathBuf {
        let path = self.dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    /// `uavsim run FILE --out DIR --name NAME --quiet`, waited for (at most `limit_s`).
    pub fn run(&self, mission: &Path, out: &str, name: &str, limit_s: u64) -> Output {
        wait_output(self.spawn_run(mission, out, name, &[]), limit_s)
    }

    /// `uavsim run FILE --out DIR --name NAME --quiet EXTRA...`, waited for (at most
    /// `limit_s`).
    pub fn run_with(
        &self,
        mission: &Path,
        out: &str,
        name: &str,
        extra: &[&str],
        limit_s: u64,
    ) -> Output {
        wait_output(self.spawn_run(mission, out, name, extra), limit_s)
    }

    /// Starts `uavsim run` without waiting.
    pub fn spawn_run(&self, mission: &Path, out: &str, name: &str, extra: &[&str]) -> Running {
        let child = self
            .uavsim()
            .arg("run")
            .arg(mission)
            .arg("--out")
            .arg(self.dir.join(out))
            .args(["--name", name, "--quiet"])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        Running::new(child)
    }

    pub fn out(&self, out: &str) -> PathBuf {
        self.dir.join(out)
    }

    /// The results folder's `summary.json`.
    pub fn summary(&self, out: &str) -> serde_json::Value {
        let text = std::fs::read_to_string(self.dir.join(out).join("summary.json")).unwrap();
        serde_json::from_str(&text).unwrap()
    }

    /// Files of this prefix left in /dev/shm (iceoryx2's one global_mgmt file aside).
    pub fn shm_leftovers(&self) -> Vec<PathBuf> {
        protocol::shm::shm_files(&self.prefix)
    }

    pub fn assert_nothing_left(&self) {
        let left = self.shm_leftovers();
        assert!(left.is_empty(), "left in /dev/shm: {left:?}");
    }
}

impl Drop for Sandbox {
    fn drop(&mut self) {
        // The one file iceoryx2 keeps per prefix for good: a test prefix is used once.
        if let Ok(entries) = std::fs::read_dir(protocol::shm::SHM_DIR) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if name.starts_with(&self.prefix) && name.ends_with("global_mgmt") {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// A running `uavsim run`; killed when dropped, so that a failing test leaves no run behind
/// (its agents follow the world).
pub struct Running(Option<Child>);

impl Running {
    /// Takes care of `child`, a `uavsim` process this test started.
    pub fn new(child: Child) -> Self {
        Self(Some(child))
    }
}

impl std::ops::Deref for Running {
    type Target = Child;
    fn deref(&self) -> &Child {
        self.0.as_ref().expect("running")
    }
}

impl std::ops::DerefMut for Running {
    fn deref_mut(&mut self) -> &mut Child {
        self.0.as_mut().expect("running")
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        if let Some(mut child) = self.0.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Waits for `run` at most `limit_s` seconds; kills it and fails the test after that.
pub fn wait_output(mut run: Running, limit_s: u64) -> Output {
    let mut child = run.0.take().expect("running");
    let deadline = Instant::now() + Duration::from_secs(limit_s);
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!(
                "uavsim did not finish within {limit_s} s\nstdout: {}\nstderr: {}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

pub fn assert_success(out: &Output) {
    assert!(
        out.status.success(),
        "uavsim failed: {}\nstdout: {}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Live (not zombie) processes whose command line contains every one of `needles`.
pub fn processes_with(needles: &[&str]) -> Vec<u32> {
    let mut found = Vec::new();
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return found;
    };
    for e in entries.flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(cmdline) = std::fs::read(format!("/proc/{pid}/cmdline")) else {
            continue;
        };
        let cmdline = String::from_utf8_lossy(&cmdline).replace('\0', " ");
        let zombie = std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .map(|s| {
                s.rsplit(')')
                    .next()
                    .unwrap_or("")
                    .trim_start()
                    .starts_with('Z')
            })
            .unwrap_or(true);
        if !zombie && needles.iter().all(|n| cmdline.contains(n)) {
            found.push(pid);
        }
    }
    found
}

/// Waits until a process matching `needles` exists; returns its pid.
pub fn wait_for_process(needles: &[&str], limit: Duration) -> u32 {
    let deadline = Instant::now() + limit;
    loop {
        if let Some(pid) = processes_with(needles).first() {
            return *pid;
        }
        assert!(Instant::now() < deadline, "no process with {needles:?}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

pub fn signal(pid: u32, signal: i32) {
    // SAFETY: kill(2) with a pid this test found.
    assert_eq!(unsafe { libc::kill(pid as i32, signal) }, 0, "kill {pid}");
}

/// The agent `id` of the run whose name is `run` (`uavsim agent` or a user's executable: both
/// get `--run NAME --id N`).
pub fn agent_pid(run: &str, id: u32) -> u32 {
    wait_for_process(
        &[&format!("--run {run} --id {id} ")],
        Duration::from_secs(10),
    )
}

/// The radio process of the run whose name is `run`.
pub fn radio_pid(run: &str) -> u32 {
    wait_for_process(
        &[&format!("uavsim radio --run {run} ")],
        Duration::from_secs(10),
    )
}

pub fn exit_code(status: ExitStatus) -> Option<i32> {
    status.code()
}

/// A hover mission of `n` Crazyflies 2 m apart at `altitude` for `duration` s.
pub fn hover_mission(n: usize, altitude: f64, duration: f64, extra_global: &str) -> String {
    let mut s = format!(
        "[Global]\nmissionType=uav/hover\nseed=3\nduration={duration}\n{extra_global}\n\
         [Behaviour]\naltitude={altitude}\n\n[UavAgents]\nsize={n}\n"
    );
    for i in 1..=n {
        s += &format!(
            "{i}\\agentId={i}\n{i}\\initialPos=@Point({} 0)\n",
            2 * (i - 1)
        );
    }
    s
}

/// Rows of `trajectories.csv` as (time, id, status, x, y, z).
pub fn trajectory(dir: &Path) -> Vec<(f64, u32, String, f64, f64, f64)> {
    let text = std::fs::read_to_string(dir.join("trajectories.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].parse().unwrap(),
                f[1].parse().unwrap(),
                f[2].to_string(),
                f[3].parse().unwrap(),
                f[4].parse().unwrap(),
                f[5].parse().unwrap(),
            )
        })
        .collect()
}

/// The names of the files in `dir`, sorted.
pub fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Every results file of `dir` but `timing.json` (wall-clock figures), sorted by name.
pub fn files_of(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .filter(|(name, _)| name != "timing.json")
        .collect();
    files.sort();
    files
}

/// Every results file of a run of a mission without areas to explore, but `timing.json`, in
/// name order: what two runs of the same mission and seed must give byte for byte.
pub const RUN_FILES: [&str; 5] = [
    "mission.json",
    "radio_traffic.csv",
    "summary.json",
    "trajectories.csv",
    "trajectories.png",
];

/// Asserts that the results folders `a` and `b` hold the files `names` (besides
/// `timing.json`) and that each has the same bytes in both.
pub fn assert_identical_results(a: &Path, b: &Path, names: &[&str]) {
    let (a, b) = (files_of(a), files_of(b));
    let listed: Vec<&str> = a.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(listed, names);
    assert_eq!(b.len(), a.len());
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(
            x == y,
            "{name} differs between two runs of the same mission and seed"
        );
    }
}

/// The entry of `summary.json`'s agents with mission id `id`.
pub fn agent(summary: &serde_json::Value, id: u64) -> &serde_json::Value {
    summary["agents"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["id"] == id)
        .unwrap_or_else(|| panic!("no agent {id} in {summary}"))
}

/// The `radio_probe` example agent beside this binary (`examples/radio_probe`: it sends on a
/// schedule and logs every frame it receives as a JSON line).
pub fn probe() -> PathBuf {
    let exe = Path::new(env!("CARGO_BIN_EXE_uavsim")).with_file_name("radio_probe");
    assert!(
        exe.exists(),
        "{} is missing: build the workspace (cargo test --workspace --release)",
        exe.display()
    );
    exe
}

/// `[UavAgents]` entries of probes: (id, x, y, extra keys `k=v;k=v`), each logging to
/// `log-<id>.jsonl` in the sandbox.
pub fn probes(sb: &Sandbox, entries: &[(u32, f64, f64, &str)]) -> String {
    let mut s = format!("[UavAgents]\nsize={}\n", entries.len());
    for (i, (id, x, y, extra)) in entries.iter().enumerate() {
        let n = i + 1;
        s += &format!(
            "{n}\\agentId={id}\n{n}\\initialPos=@Point({x} {y})\n{n}\\behaviour={}\n{n}\\log={}\n",
            probe().display(),
            sb.dir.join(format!("log-{id}.jsonl")).display()
        );
        for kv in extra.split(';').filter(|kv| !kv.is_empty()) {
            s += &format!("{n}\\{kv}\n");
        }
    }
    s
}
