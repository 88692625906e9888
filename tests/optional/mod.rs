//! A small test runner for tests that need what a fresh machine may lack (a graphics adapter,
//! a virtual X server, the viewer's executable). A test names what it needs; where that is
//! missing it is skipped, and the run ends with one report of what was not tested and the
//! one command that installs it. With `UAVSIM_REQUIRE_ALL_TESTS=1` (as `.ci/run` sets it) a
//! missing need fails the test instead: CI must not pass on skipped tests.
//!
//! The output follows libtest's (`test NAME ... ok`, `test result: ...`), so that cargo's
//! summary and CI read it the same way; a positional argument filters by name and `--list`
//! lists, as with libtest.

// Each test binary that includes this runner uses some of its needs.
#![allow(dead_code)]

use std::panic::AssertUnwindSafe;
use std::sync::OnceLock;
use std::time::Instant;

/// Set to 1 to turn every skip into a failure.
pub const REQUIRE_ALL_ENV: &str = "UAVSIM_REQUIRE_ALL_TESTS";

/// Something a test needs that a machine with only a Rust toolchain may lack.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Need {
    /// `uavsim-viewer` built beside `uavsim`.
    ViewerExe,
    /// A graphics adapter that draws offscreen (a GPU, or Mesa's lavapipe).
    Adapter,
    /// `xvfb-run`, for a real window under a virtual X server.
    Xvfb,
    /// Mounting a small tmpfs (root, outside a container that forbids it): results on a
    /// full disk.
    Tmpfs,
    /// Node and Foxglove's WebSocket client from npm (`tests/foxglove_client`): the live
    /// Foxglove server tested by a client no one here wrote.
    NodeClient,
}

impl Need {
    /// What goes untested without it.
    fn covers(self) -> &'static str {
        match self {
            Need::ViewerExe => "the viewer's executable (screenshots, windows)",
            Need::Adapter => "offscreen drawing (screenshots of known states)",
            Need::Xvfb => "the viewer's window (opened under a virtual X server, then SIGKILLed)",
            Need::Tmpfs => "results on a full disk (a small tmpfs the test mounts)",
            Need::NodeClient => "the live Foxglove server against Foxglove's own client",
        }
    }

    /// How to get it, and the Debian packages it takes (for the one install command).
    fn remedy(self) -> (&'static str, &'static [&'static str]) {
        match self {
            Need::ViewerExe => ("cargo build --release -p viewer_proc", &[]),
            Need::Adapter => (
                "apt-get install mesa-vulkan-drivers libvulkan1",
                &["mesa-vulkan-drivers", "libvulkan1"],
            ),
            Need::Xvfb => ("apt-get install xvfb xauth", &["xvfb", "xauth"]),
            Need::Tmpfs => ("run the tests as root, where mount(2) is allowed", &[]),
            Need::NodeClient => (
                "apt-get install nodejs npm, then npm ci --prefix tests/foxglove_client",
                &["nodejs", "npm"],
            ),
        }
    }

    /// Why it is missing on this machine, or `None` when it is there (worked out once).
    pub fn missing(self) -> Option<String> {
        static VIEWER: OnceLock<Option<String>> = OnceLock::new();
        static ADAPTER: OnceLock<Option<String>> = OnceLock::new();
        static XVFB: OnceLock<Option<String>> = OnceLock::new();
        static TMPFS: OnceLock<Option<String>> = OnceLock::new();
        static NODE: OnceLock<Option<String>> = OnceLock::new();
        match self {
            Need::ViewerExe => VIEWER
                .get_or_init(|| {
                    let exe = viewer_exe();
                    (!exe.is_file()).then(|| format!("{} is not built", exe.display()))
                })
                .clone(),
            Need::Adapter => ADAPTER
                .get_or_init(|| {
                    viewer_proc::gpu::Gpu::headless()
                        .err()
                        .map(|e| e.to_string())
                })
                .clone(),
            Need::Xvfb => XVFB
                .get_or_init(|| (!on_path("xvfb-run")).then(|| "no xvfb-run on PATH".to_string()))
                .clone(),
            Need::Tmpfs => TMPFS.get_or_init(|| tmpfs_refused().err()).clone(),
            Need::NodeClient => NODE.get_or_init(node_client_missing).clone(),
        }
    }
}

/// A small tmpfs mounted at a folder of its own; unmounted (and the folder removed) when
/// dropped.
pub struct Tmpfs {
    /// Where it is mounted.
    pub dir: std::path::PathBuf,
}

impl Tmpfs {
    /// Mounts a tmpfs of `bytes` at `dir` (created).
    pub fn mount(dir: &std::path::Path, bytes: usize) -> Result<Self, String> {
        use std::ffi::CString;
        use std::os::unix::ffi::OsStrExt as _;
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        let target = CString::new(dir.as_os_str().as_bytes()).map_err(|e| e.to_string())?;
        let options = CString::new(format!("size={bytes},mode=0755")).map_err(|e| e.to_string())?;
        // SAFETY: every pointer is a NUL-terminated string that outlives the call.
        let rc = unsafe {
            libc::mount(
                c"tmpfs".as_ptr(),
                target.as_ptr(),
                c"tmpfs".as_ptr(),
                0,
                options.as_ptr().cast(),
            )
        };
        if rc != 0 {
            let _ = std::fs::remove_dir(dir);
            return Err(format!(
                "mount(2) of a tmpfs refused: {}",
                std::io::Error::last_os_error()
            ));
        }
        Ok(Self {
            dir: dir.to_path_buf(),
        })
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        use std::os::unix::ffi::OsStrExt as _;
        if let Ok(target) = std::ffi::CString::new(self.dir.as_os_str().as_bytes()) {
            // SAFETY: a NUL-terminated path that outlives the call.
            unsafe { libc::umount2(target.as_ptr(), libc::MNT_DETACH) };
        }
        let _ = std::fs::remove_dir(&self.dir);
    }
}

/// Whether this machine lets the tests mount a tmpfs: mounts and unmounts one.
fn tmpfs_refused() -> Result<(), String> {
    let dir = std::env::temp_dir().join(format!("uavsim-tmpfs-probe-{}", std::process::id()));
    Tmpfs::mount(&dir, 64 * 1024).map(drop)
}

/// The test client's folder: `client.mjs` and its `node_modules`.
pub fn node_client_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/foxglove_client")
}

fn node_client_missing() -> Option<String> {
    if !on_path("node") {
        return Some("no node on PATH".into());
    }
    let module = node_client_dir().join("node_modules/@foxglove/ws-protocol/package.json");
    (!module.is_file()).then(|| format!("{} is not installed", module.display()))
}

/// `uavsim-viewer`, where cargo builds it: beside `uavsim`.
pub fn viewer_exe() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_BIN_EXE_uavsim")).with_file_name("uavsim-viewer")
}

fn on_path(name: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|paths| std::env::split_paths(&paths).any(|dir| dir.join(name).is_file()))
}

/// One test: its name, what it needs, and its body (which panics to fail).
pub struct Test {
    /// The name printed and matched by a filter.
    pub name: &'static str,
    /// What it cannot run without.
    pub needs: &'static [Need],
    /// The test.
    pub run: fn(),
}

enum Outcome {
    Passed,
    Failed(String),
    Skipped(Vec<(Need, String)>),
}

/// Runs `tests` (in parallel threads, as libtest does) and exits with libtest's codes.
pub fn main(tests: &[Test]) -> ! {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let filter = args.iter().find(|a| !a.starts_with('-')).cloned();
    let chosen: Vec<&Test> = tests
        .iter()
        .filter(|t| filter.as_deref().is_none_or(|f| t.name.contains(f)))
        .collect();
    if args.iter().any(|a| a == "--list") {
        for t in &chosen {
            println!("{}: test", t.name);
        }
        std::process::exit(0);
    }
    let require_all = std::env::var(REQUIRE_ALL_ENV).is_ok_and(|v| v == "1");
    let started = Instant::now();
    println!("\nrunning {} tests", chosen.len());
    let outcomes: Vec<Outcome> = std::thread::scope(|scope| {
        let handles: Vec<_> = chosen
            .iter()
            .map(|t| scope.spawn(move || run_one(t, require_all)))
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Outcome::Failed("runner panicked".into()))
            })
            .collect()
    });
    let mut failed = Vec::new();
    let mut skipped: Vec<(Need, String)> = Vec::new();
    let (mut passed, mut ignored) = (0, 0);
    for (t, outcome) in chosen.iter().zip(outcomes) {
        match outcome {
            Outcome::Passed => {
                passed += 1;
                println!("test {} ... ok", t.name);
            }
            Outcome::Failed(why) => {
                println!("test {} ... FAILED", t.name);
                failed.push((t.name, why));
            }
            Outcome::Skipped(missing) => {
                ignored += 1;
                let names: Vec<String> = missing.iter().map(|(n, _)| format!("{n:?}")).collect();
                println!("test {} ... ignored, needs {}", t.name, names.join(", "));
                skipped.extend(missing);
            }
        }
    }
    for (name, why) in &failed {
        println!("\n---- {name} ----\n{why}");
    }
    report_not_tested(&mut skipped, ignored);
    println!(
        "\ntest result: {}. {passed} passed; {} failed; {ignored} ignored; 0 measured; {} filtered out; finished in {:.2}s\n",
        if failed.is_empty() { "ok" } else { "FAILED" },
        failed.len(),
        tests.len() - chosen.len(),
        started.elapsed().as_secs_f64()
    );
    std::process::exit(if failed.is_empty() { 0 } else { 101 });
}

fn run_one(t: &Test, require_all: bool) -> Outcome {
    let missing: Vec<(Need, String)> = t
        .needs
        .iter()
        .filter_map(|n| n.missing().map(|why| (*n, why)))
        .collect();
    if !missing.is_empty() {
        if !require_all {
            return Outcome::Skipped(missing);
        }
        let list: Vec<String> = missing
            .iter()
            .map(|(n, why)| format!("{why} (install: {})", n.remedy().0))
            .collect();
        return Outcome::Failed(format!(
            "{REQUIRE_ALL_ENV}=1 and this machine lacks what the test needs: {}",
            list.join("; ")
        ));
    }
    match std::panic::catch_unwind(AssertUnwindSafe(t.run)) {
        Ok(()) => Outcome::Passed,
        Err(payload) => Outcome::Failed(
            payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "panicked".into()),
        ),
    }
}

/// One block naming what was not tested, why, and how to install it.
fn report_not_tested(skipped: &mut Vec<(Need, String)>, ignored: usize) {
    if skipped.is_empty() {
        return;
    }
    skipped.sort_by_key(|(n, _)| *n);
    skipped.dedup_by_key(|(n, _)| *n);
    println!("\nNOT TESTED on this machine ({ignored} test(s) skipped):");
    let mut packages: Vec<&str> = Vec::new();
    for (need, why) in skipped.iter() {
        let (remedy, debs) = need.remedy();
        println!("  - {}: {why}; {remedy}", need.covers());
        packages.extend(debs);
    }
    if !packages.is_empty() {
        println!(
            "  To test everything on Debian or Ubuntu: apt-get install {}",
            packages.join(" ")
        );
    }
    if skipped.iter().any(|(n, _)| *n == Need::ViewerExe) {
        println!("  and build the viewer: cargo build --release -p viewer_proc");
    }
    println!("  (CI sets {REQUIRE_ALL_ENV}=1, which makes these failures instead of skips.)");
}
