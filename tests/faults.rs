//! Faults, with real processes: an agent SIGKILLed or SIGSTOPped mid-run, the world
//! SIGKILLed, Ctrl-C, and a run name already taken. In every case the rest goes on, nothing
//! hangs, and nothing is left in /dev/shm.

mod common;

use common::*;
use std::time::{Duration, Instant};

/// Long enough in simulated time that a fault lands mid-run on any machine.
const LONG_S: f64 = 120.0;

#[test]
fn a_killed_agent_is_crashed_and_the_run_completes() {
    let sb = Sandbox::new("kill-agent");
    let mission = sb.mission("k.ini", &hover_mission(4, 1.0, LONG_S, ""));
    let run = sb.spawn_run(&mission, "r", "kill-a", &[]);
    let victim = agent_pid("kill-a", 2);
    std::thread::sleep(Duration::from_millis(300));
    signal(victim, libc::SIGKILL);
    let out = wait_output(run, 120);
    assert_success(&out);
    let summary = sb.summary("r");
    assert_eq!(summary["end"], "completed");
    for agent in summary["agents"].as_array().unwrap() {
        if agent["id"] == 2 {
            assert_eq!(agent["status"], "crashed", "{agent}");
            assert_eq!(agent["cause"], "crashed", "{agent}");
            assert!(
                agent["cause_detail"].as_str().unwrap().contains("SIGKILL"),
                "{agent}"
            );
            let tick = agent["death_tick"].as_u64().unwrap();
            assert!(
                tick > 0 && tick < summary["ticks"].as_u64().unwrap(),
                "{agent}"
            );
        } else {
            assert_eq!(agent["status"], "alive", "{agent}");
        }
    }
    // The dead UAV's trajectory stops; the others' go on to the end.
    let rows = trajectory(&sb.out("r"));
    let last = |id| {
        rows.iter()
            .filter(|r| r.1 == id)
            .map(|r| r.0)
            .fold(0.0, f64::max)
    };
    assert!(
        last(2) < LONG_S && last(1) == LONG_S,
        "{} {}",
        last(2),
        last(1)
    );
    sb.assert_nothing_left();
}

#[test]
fn a_stopped_agent_is_hung_after_the_watchdog_and_the_run_completes() {
    let sb = Sandbox::new("stop-agent");
    let mission = sb.mission("s.ini", &hover_mission(3, 1.0, LONG_S, "watchdog=0.5"));
    let run = sb.spawn_run(&mission, "r", "stop-a", &[]);
    let victim = agent_pid("stop-a", 3);
    std::thread::sleep(Duration::from_millis(300));
    signal(victim, libc::SIGSTOP);
    let out = wait_output(run, 120);
    assert_success(&out);
    let summary = sb.summary("r");
    let agents = summary["agents"].as_array().unwrap();
    assert_eq!(agents[2]["status"], "hung", "{}", agents[2]);
    assert_eq!(agents[2]["cause"], "hung");
    assert!(
        agents[2]["cause_detail"]
            .as_str()
            .unwrap()
            .contains("watchdog of 0.5 s")
    );
    assert_eq!(agents[0]["status"], "alive");
    assert_eq!(agents[1]["status"], "alive");
    assert!(
        processes_with(&["stop-a"]).is_empty(),
        "the stopped agent was not killed"
    );
    sb.assert_nothing_left();
}

#[test]
fn when_the_world_is_killed_every_agent_exits_within_two_seconds() {
    let sb = Sandbox::new("kill-world");
    let mission = sb.mission("w.ini", &hover_mission(3, 1.0, LONG_S, ""));
    let mut run = sb.spawn_run(&mission, "r", "killw-a", &[]);
    for id in 1..=3 {
        agent_pid("killw-a", id);
    }
    std::thread::sleep(Duration::from_millis(300));
    // `uavsim run` became the world: its pid is the world's.
    signal(run.id(), libc::SIGKILL);
    run.wait().unwrap();
    let killed = Instant::now();
    while !processes_with(&["killw-a"]).is_empty() {
        assert!(
            killed.elapsed() < Duration::from_secs(2),
            "agents outlived the world by 2 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // The orphaned agents remove what the dead world left, before they exit.
    sb.assert_nothing_left();
    // And the next run still starts cleanly under the same prefix.
    let next = sb.mission("n.ini", &hover_mission(1, 1.0, 1.0, ""));
    assert_success(&sb.run(&next, "n", "killw-b", 60));
    sb.assert_nothing_left();
}

#[test]
fn the_next_run_cleans_what_a_killed_world_left_and_says_so() {
    let sb = Sandbox::new("stale");
    let mission = sb.mission("w.ini", &hover_mission(2, 1.0, LONG_S, ""));
    let mut run = sb.spawn_run(&mission, "r", "stale-a", &[]);
    let mut agents: Vec<u32> = (1..=2).map(|id| agent_pid("stale-a", id)).collect();
    agents.push(radio_pid("stale-a"));
    std::thread::sleep(Duration::from_millis(300));
    // Stop the children first so they cannot clean up, then kill everything.
    for pid in &agents {
        signal(*pid, libc::SIGSTOP);
    }
    signal(run.id(), libc::SIGKILL);
    run.wait().unwrap();
    for pid in &agents {
        signal(*pid, libc::SIGKILL);
    }
    std::thread::sleep(Duration::from_millis(100));
    assert!(
        !sb.shm_leftovers().is_empty(),
        "expected stale shared memory"
    );
    let next = sb.mission("n.ini", &hover_mission(1, 1.0, 1.0, ""));
    let out = sb.run(&next, "n", "stale-b", 60);
    assert_success(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("dead process(es) of earlier runs"),
        "{stderr}"
    );
    assert!(stderr.contains("uavsim-world-stale-a"), "{stderr}");
    sb.assert_nothing_left();
}

#[test]
fn ctrl_c_ends_the_run_cleanly_with_results_and_exit_code_130() {
    let sb = Sandbox::new("sigint");
    let mission = sb.mission("i.ini", &hover_mission(3, 1.0, LONG_S, ""));
    let run = sb.spawn_run(&mission, "r", "int-a", &[]);
    agent_pid("int-a", 3);
    std::thread::sleep(Duration::from_millis(500));
    signal(run.id(), libc::SIGINT);
    let out = wait_output(run, 30);
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = sb.summary("r");
    assert_eq!(summary["end"], "interrupted");
    let ticks = summary["ticks"].as_u64().unwrap();
    assert!(ticks > 0 && ticks < model::ticks_in(LONG_S), "{ticks}");
    assert_eq!(summary["agents_alive"], 3);
    // The time series covers the run up to the interruption.
    let rows = trajectory(&sb.out("r"));
    let last = rows.iter().map(|r| r.0).fold(0.0, f64::max);
    assert!((last - model::sim_time_s(ticks)).abs() < 1e-9, "{last}");
    assert!(processes_with(&["int-a"]).is_empty());
    sb.assert_nothing_left();
}

#[test]
fn a_run_name_in_use_is_refused_and_the_first_run_is_untouched() {
    let sb = Sandbox::new("name-taken");
    let mission = sb.mission("h.ini", &hover_mission(2, 1.0, 60.0, ""));
    let first = sb.spawn_run(&mission, "a", "taken", &[]);
    agent_pid("taken", 2);
    let second = sb.run(&mission, "b", "taken", 30);
    assert_eq!(second.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert!(
        stderr.contains("a run named 'taken' is already running"),
        "{stderr}"
    );
    assert!(!sb.out("b").exists());
    assert_success(&wait_output(first, 60));
    assert_eq!(sb.summary("a")["agents_alive"], 2);
    sb.assert_nothing_left();
}

#[test]
fn a_panicking_world_still_ends_cleanly_with_results_up_to_its_last_tick() {
    let sb = Sandbox::new("panic");
    let mission = sb.mission("p.ini", &hover_mission(2, 1.0, 3.0, ""));
    // Only a test build knows this variable (world_proc's fault-injection feature).
    let out = sb
        .uavsim()
        .arg("run")
        .arg(&mission)
        .arg("--out")
        .arg(sb.out("r"))
        .args(["--name", "panic", "--quiet"])
        .env("UAVSIM_TEST_PANIC_AT_TICK", "400")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(exit_code(out.status), Some(1), "{stderr}");
    let summary = sb.summary("r");
    assert_eq!(summary["end"], "failed");
    let failure = summary["failure"].as_str().unwrap();
    assert!(
        failure.contains("panicked") && failure.contains("before tick 400"),
        "{failure}"
    );
    assert_eq!(summary["ticks"], 400);
    // Rows up to the last complete tick (every 0.1 s: the last at 1.0 s), none after.
    let rows = trajectory(&sb.out("r"));
    let last = rows.iter().map(|r| r.0).fold(0.0, f64::max);
    assert!((0.9..=1.0).contains(&last), "last row at {last} s");
    assert!(rows.iter().filter(|r| r.1 == 2).count() >= 9);
    assert!(
        processes_with(&["--run panic "]).is_empty(),
        "agents and radio are gone"
    );
    sb.assert_nothing_left();
}
