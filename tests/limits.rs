//! A run that the machine's limits cannot hold is refused before anything starts: exit 2 in
//! well under a second, one line with what it needs, the limit and how to raise it, and
//! nothing in /dev/shm; the need is tight: at the need the run flies, one below it is
//! refused, and `--ignore-limits` starts it anyway with a warning.

mod common;

use common::*;
use std::os::unix::process::CommandExt as _;
use std::process::Output;
use std::time::{Duration, Instant};

/// `uavsim run` of `mission` with an open-file limit of `hard` (soft and hard).
fn run_with_open_files(
    sb: &Sandbox,
    mission: &std::path::Path,
    out: &str,
    hard: u64,
    extra: &[&str],
) -> Output {
    let mut command = sb.uavsim();
    command
        .arg("run")
        .arg(mission)
        .arg("--out")
        .arg(sb.out(out))
        .args(["--name", &format!("limits-{out}"), "--quiet"])
        .args(extra);
    // SAFETY: setrlimit is async-signal-safe; nothing else runs between fork and exec.
    unsafe {
        command.pre_exec(move || {
            let limit = libc::rlimit {
                rlim_cur: hard,
                rlim_max: hard,
            };
            if libc::setrlimit(libc::RLIMIT_NOFILE, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    command.output().unwrap()
}

/// The world's need of open files that a refusal names.
fn need_in(stderr: &str) -> u64 {
    let at = stderr
        .find("the run needs ")
        .unwrap_or_else(|| panic!("no need named: {stderr}"));
    stderr[at + "the run needs ".len()..]
        .split(' ')
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no number: {stderr}"))
}

#[test]
fn a_run_the_open_file_limit_cannot_hold_is_refused_before_it_starts() {
    let sb = Sandbox::new("limits");
    let mission = sb.mission("h.ini", &hover_mission(3, 1.0, 0.5, ""));

    let started = Instant::now();
    let out = run_with_open_files(&sb, &mission, "low", 48, &[]);
    let took = started.elapsed();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(exit_code(out.status), Some(2), "{stderr}");
    assert!(took < Duration::from_secs(1), "refused after {took:?}");
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
    for part in [
        "open files in its radio process",
        "3 agents",
        "the hard limit is 48",
        "--nofile=",
        "--ignore-limits",
    ] {
        assert!(stderr.contains(part), "{part:?} in {stderr}");
    }
    assert!(!sb.out("low").exists(), "a results folder was made");
    sb.assert_nothing_left();

    // At the need it flies; one below, refused; forced, it flies and says so.
    let need = need_in(&stderr);
    let at_need = run_with_open_files(&sb, &mission, "at", need, &[]);
    assert_success(&at_need);
    assert_eq!(sb.summary("at")["end"], "completed");
    let below = run_with_open_files(&sb, &mission, "below", need - 1, &[]);
    assert_eq!(exit_code(below.status), Some(2));
    assert_eq!(need_in(&String::from_utf8_lossy(&below.stderr)), need);
    let forced = run_with_open_files(&sb, &mission, "forced", need - 1, &["--ignore-limits"]);
    assert_success(&forced);
    let warned = String::from_utf8_lossy(&forced.stderr);
    assert!(
        warned.contains("uavsim: warning: the run needs"),
        "{warned}"
    );
    assert!(warned.contains("(ignored: --ignore-limits)"), "{warned}");
    sb.assert_nothing_left();
}

/// Forced past the check, a run that runs out of descriptors while it starts ends failed with
/// the cause named, every child stopped and nothing of it in /dev/shm: the world cleans once
/// its own ports are closed (before, 40 files were left). Short by more or less, it fails at
/// another stage (an agent or the radio cannot be started, the radio cannot open a port, it
/// never connects, it never answers): each time the error says that descriptors ran out.
#[test]
fn a_forced_start_short_of_descriptors_fails_names_why_and_leaves_nothing() {
    let sb = Sandbox::new("limits-forced");
    let mission = sb.mission(
        "h.ini",
        &hover_mission(12, 1.0, 1.0, "startupTimeout=3\nwatchdog=2"),
    );
    for hard in [64, 72, 80, 88, 96] {
        let name = format!("short{hard}");
        let out = run_with_open_files(&sb, &mission, &name, hard, &["--ignore-limits"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(exit_code(out.status), Some(1), "{hard}: {stderr}");
        let error = stderr
            .lines()
            .find(|l| l.starts_with("uavsim: error: "))
            .unwrap_or_else(|| panic!("{hard}: no error: {stderr}"));
        assert!(
            error.contains("Too many open files")
                || error.contains(&format!("files open of its limit of {hard}")),
            "{hard}: the cause is named: {error}"
        );
        assert!(processes_with(&[&format!("--run limits-{name} ")]).is_empty());
        sb.assert_nothing_left();
    }
}

/// Under memory pressure the kernel kills an agent first: every agent's `oom_score_adj` is
/// the highest, the radio's is the world's. A SIGKILL that uavsim did not send is named as such.
#[test]
fn agents_go_first_under_memory_pressure_and_an_outside_sigkill_is_named() {
    let sb = Sandbox::new("limits-oom");
    let mission = sb.mission("h.ini", &hover_mission(2, 1.0, 30.0, ""));
    let run = sb.spawn_run(&mission, "out", "limits-oom", &["--pace", "1"]);
    let score = |pid: u32| {
        std::fs::read_to_string(format!("/proc/{pid}/oom_score_adj"))
            .unwrap()
            .trim()
            .to_string()
    };
    let (first, radio) = (agent_pid("limits-oom", 1), radio_pid("limits-oom"));
    assert_eq!(score(first), "1000");
    assert_eq!(score(agent_pid("limits-oom", 2)), "1000");
    assert_eq!(score(radio), score(run.id()));
    signal(first, libc::SIGKILL);
    std::thread::sleep(Duration::from_millis(500));
    signal(run.id(), libc::SIGINT);
    let out = wait_output(run, 30);
    assert_eq!(exit_code(out.status), Some(130));
    let summary = sb.summary("out");
    let a = agent(&summary, 1);
    assert_eq!(a["status"], "crashed", "{a}");
    let detail = a["cause_detail"].as_str().unwrap();
    assert!(
        detail.contains("SIGKILL (9), which uavsim did not send"),
        "{detail}"
    );
    assert_eq!(agent(&summary, 2)["status"], "alive");
    sb.assert_nothing_left();
}
