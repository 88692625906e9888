//! A start-up that fails at any stage ends the run with the cause named, every child stopped
//! and nothing of the run left in /dev/shm: an agent that exits before it is ready, a radio
//! killed while the agents start, an executable that cannot be started; an agent of uavsim's
//! runtime that fails is named with the error it exits with.

mod common;

use common::*;
use std::os::unix::fs::PermissionsExt as _;
use std::time::Duration;

/// An executable script `name` in the sandbox that says `text`.
fn script(sb: &Sandbox, name: &str, text: &str) -> std::path::PathBuf {
    let path = sb.dir.join(name);
    std::fs::write(&path, text).unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path
}

/// An agent executable that takes `delay_s` before it becomes uavsim's own agent.
fn slow_agent(sb: &Sandbox, delay_s: f64) -> std::path::PathBuf {
    let uavsim = env!("CARGO_BIN_EXE_uavsim");
    let text = format!("#!/bin/sh\nsleep {delay_s}\nexec {uavsim} agent \"$@\"\n");
    script(sb, "slow-agent.sh", &text)
}

/// Runs `text` as run `run`, whose agent 2 fails as it starts: the run completes without it,
/// nothing of it is left; agent 2's record.
fn agent_2_failed_at_start_up(sb: &Sandbox, text: &str, run: &str) -> serde_json::Value {
    let mission = sb.mission("m.ini", text);
    assert_success(&sb.run(&mission, "out", run, 60));
    let summary = sb.summary("out");
    let a = agent(&summary, 2).clone();
    assert_eq!(a["status"], "crashed", "{a}");
    assert_eq!(agent(&summary, 1)["status"], "alive");
    assert_children_gone(run);
    sb.assert_nothing_left();
    a
}

/// Waits until no process of run `run` is left.
fn assert_children_gone(run: &str) {
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    while !processes_with(&[&format!("--run {run} ")]).is_empty() {
        assert!(
            std::time::Instant::now() < deadline,
            "children of {run} outlived it"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn an_agent_that_exits_before_it_is_ready_leaves_nothing() {
    let sb = Sandbox::new("startup-early-exit");
    let text = hover_mission(3, 1.0, 1.0, "startupTimeout=20") + "2\\behaviour=/bin/false\n";
    agent_2_failed_at_start_up(&sb, &text, "startup-early-exit");
}

/// An agent of uavsim's own runtime that fails as it starts (here its launch description
/// never reaches it) is named in the results with the error it exited with, not only its
/// exit code.
#[test]
fn an_agent_that_fails_as_it_starts_is_named_with_its_error() {
    let sb = Sandbox::new("startup-last-words");
    let uavsim = env!("CARGO_BIN_EXE_uavsim");
    let text = format!("#!/bin/sh\nexec {uavsim} agent \"$@\" < /dev/null\n");
    let path = script(&sb, "no-launch.sh", &text);
    let text = hover_mission(2, 1.0, 0.5, "") + &format!("2\\behaviour={}\n", path.display());
    let a = agent_2_failed_at_start_up(&sb, &text, "startup-last-words");
    let detail = a["cause_detail"].as_str().unwrap();
    assert!(
        detail.starts_with(
            "during start-up: process exited with code 2: cannot read the launch description"
        ),
        "{detail}"
    );
}

#[test]
fn a_radio_killed_while_the_agents_start_ends_the_run_and_leaves_nothing() {
    let sb = Sandbox::new("startup-radio");
    let slow = slow_agent(&sb, 1.5);
    let text = hover_mission(
        2,
        1.0,
        1.0,
        &format!("startupTimeout=20\nbehaviour={}", slow.display()),
    );
    let mission = sb.mission("m.ini", &text);
    let run = sb.spawn_run(&mission, "out", "startup-radio", &[]);
    // The agents are still asleep in their script: nobody is ready yet.
    signal(radio_pid("startup-radio"), libc::SIGKILL);
    let out = wait_output(run, 60);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(exit_code(out.status), Some(1), "{stderr}");
    assert!(stderr.contains("uavsim: error: the radio"), "{stderr}");
    assert_children_gone("startup-radio");
    sb.assert_nothing_left();
}

#[test]
fn an_agent_executable_that_cannot_start_ends_the_run_and_leaves_nothing() {
    let sb = Sandbox::new("startup-noexec");
    // Executable, so the mission check lets it through; its interpreter does not exist, so
    // exec fails when the world starts it.
    let script = script(
        &sb,
        "no-interpreter.sh",
        "#!/nonexistent/interpreter\nexit 0\n",
    );
    // The first agent and the radio are started before the second fails to.
    let text = hover_mission(3, 1.0, 1.0, "") + &format!("2\\behaviour={}\n", script.display());
    let mission = sb.mission("m.ini", &text);
    let out = sb.run(&mission, "out", "startup-noexec", 60);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(exit_code(out.status), Some(1), "{stderr}");
    assert!(
        stderr.contains("no-interpreter.sh"),
        "the executable is named: {stderr}"
    );
    assert_children_gone("startup-noexec");
    sb.assert_nothing_left();
}
