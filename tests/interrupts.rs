//! Start-up and interrupts with real processes: a user's agent that never reads its standard
//! input cannot block the world, Ctrl-C during start-up ends the run at once, and a second
//! Ctrl-C ends a run at once whatever its children do.

mod common;

use common::*;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// An agent executable that never reads its standard input and never connects.
fn deaf_agent(sb: &Sandbox) -> PathBuf {
    let path = sb.dir.join("deaf.sh");
    std::fs::write(&path, "#!/bin/sh\nwhile :; do sleep 0.2; done\n").unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path
}

/// The process `pid` is gone (or a zombie its parent has not reaped yet).
fn assert_gone(pid: u32) {
    assert!(
        !Path::new(&format!("/proc/{pid}")).exists()
            || std::fs::read_to_string(format!("/proc/{pid}/stat"))
                .is_ok_and(|s| s.contains(") Z")),
        "process {pid} was not killed"
    );
}

/// UAV 1 hovers; UAV 2 runs `agent` with `params` keys of its own (they reach it in its
/// launch description).
fn mission_with(agent: &Path, params: usize, global: &str) -> String {
    let mut text = format!(
        "[Global]\nbehaviour=hover\nduration=2\n{global}\n[Behaviour]\naltitude=1\n\n\
         [UavAgents]\nsize=2\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n\
         2\\agentId=2\n2\\initialPos=@Point(3 0)\n2\\behaviour={}\n",
        agent.display()
    );
    for k in 0..params {
        text += &format!("2\\note{k}={}\n", "x".repeat(60));
    }
    text
}

#[test]
fn an_agent_that_never_reads_its_launch_cannot_block_the_world() {
    let sb = Sandbox::new("deaf");
    let deaf_exe = deaf_agent(&sb);
    // About 150 KB of launch description: more than a pipe holds (64 KiB).
    let mission = sb.mission("d.ini", &mission_with(&deaf_exe, 2000, "startupTimeout=2"));
    let started = Instant::now();
    let out = sb.run(&mission, "r", "deaf", 60);
    assert_success(&out);
    assert!(started.elapsed() < Duration::from_secs(30));
    let summary = sb.summary("r");
    assert_eq!(agent(&summary, 1)["status"], "alive");
    let deaf = agent(&summary, 2);
    assert_eq!(deaf["status"], "hung", "{deaf}");
    assert!(
        deaf["cause_detail"]
            .as_str()
            .unwrap()
            .contains("start-up timeout of 2 s"),
        "{deaf}"
    );
    assert!(processes_with(&["deaf.sh", "--run deaf "]).is_empty());
    sb.assert_nothing_left();
}

#[test]
fn an_interrupt_during_start_up_ends_the_run_at_once_with_its_results() {
    let sb = Sandbox::new("startup-int");
    let deaf_exe = deaf_agent(&sb);
    // The world waits for the deaf agent to connect (up to 30 s) when Ctrl-C comes: it
    // kills what never connected at once instead of giving it the 2 s exit grace.
    let mission = sb.mission("t.ini", &mission_with(&deaf_exe, 0, "startupTimeout=30"));
    let run = sb.spawn_run(&mission, "r", "startint", &[]);
    let deaf = wait_for_process(&["deaf.sh", "--run startint "], Duration::from_secs(10));
    std::thread::sleep(Duration::from_millis(300));
    let first = Instant::now();
    signal(run.id(), libc::SIGINT);
    let out = wait_output(run, 30);
    let stopped_after = first.elapsed();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(exit_code(out.status), Some(130), "{stderr}");
    assert!(
        stopped_after < Duration::from_millis(1000),
        "{stopped_after:?}"
    );
    assert_eq!(sb.summary("r")["end"], "interrupted");
    assert_gone(deaf);
    sb.assert_nothing_left();
}

#[test]
fn a_second_interrupt_ends_the_run_at_once() {
    let sb = Sandbox::new("twice");
    // UAV 2 is stopped (SIGSTOP) mid-run when the first Ctrl-C comes: the world gives its
    // children 2 s to leave, and the second Ctrl-C cuts that short.
    let mission = sb.mission("t.ini", &hover_mission(2, 1.0, 600.0, ""));
    let run = sb.spawn_run(&mission, "r", "twice", &["--pace", "1"]);
    let stopped = agent_pid("twice", 2);
    std::thread::sleep(Duration::from_millis(300));
    signal(stopped, libc::SIGSTOP);
    let first = Instant::now();
    signal(run.id(), libc::SIGINT);
    std::thread::sleep(Duration::from_millis(200));
    signal(run.id(), libc::SIGINT);
    let out = wait_output(run, 30);
    let stopped_after = first.elapsed();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(exit_code(out.status), Some(130), "{stderr}");
    assert!(
        stderr.contains("the results in") && stderr.contains("are incomplete"),
        "{stderr}"
    );
    // Sooner than the 2 s the world would otherwise have waited for its children.
    assert!(
        stopped_after < Duration::from_millis(1800),
        "{stopped_after:?}"
    );
    assert_gone(stopped);
    sb.assert_nothing_left();
}
