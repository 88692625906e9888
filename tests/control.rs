//! The control channel, with real processes: pause, step, resume, kill, pace, status,
//! describe, `uavsim list`, a paused start, and requests the world must refuse.

mod common;

use common::*;
use protocol::control::{ControlClient, ControlRequest};
use protocol::services::RunNamespace;
use serde_json::Value;
use std::time::{Duration, Instant};

fn ctl(sb: &Sandbox, run: &str, args: &[&str]) -> (Option<i32>, Value, String) {
    let out = sb.uavsim().arg("ctl").arg(run).args(args).output().unwrap();
    let json = serde_json::from_slice(&out.stdout).unwrap_or(Value::Null);
    (
        out.status.code(),
        json,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Waits until the run answers its control channel.
fn wait_for_control(sb: &Sandbox, run: &str) -> Value {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let (code, status, _) = ctl(sb, run, &["status"]);
        if code == Some(0) {
            return status;
        }
        assert!(Instant::now() < deadline, "{run} never answered");
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn tick_of(v: &Value) -> u64 {
    v["tick"].as_u64().unwrap()
}

#[test]
fn a_paused_start_waits_and_step_advances_exactly_k_ticks() {
    let sb = Sandbox::new("pause");
    let mission = sb.mission("p.ini", &hover_mission(2, 1.0, 5.0, "autoStart=false"));
    let run = sb.spawn_run(&mission, "r", "paused", &[]);
    let first = wait_for_control(&sb, "paused");
    assert_eq!(first["paused"], true);
    assert_eq!(tick_of(&first), 0);
    std::thread::sleep(Duration::from_millis(300));
    let (_, still, _) = ctl(&sb, "paused", &["status"]);
    assert_eq!(tick_of(&still), 0, "the tick count moved while paused");

    let (code, _, _) = ctl(&sb, "paused", &["step", "40"]);
    assert_eq!(code, Some(0));
    let deadline = Instant::now() + Duration::from_secs(10);
    let stepped = loop {
        let (_, s, _) = ctl(&sb, "paused", &["status"]);
        if s["paused"] == true && tick_of(&s) > 0 {
            break s;
        }
        assert!(Instant::now() < deadline);
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(tick_of(&stepped), 40, "step 40 from tick 0");
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(tick_of(&ctl(&sb, "paused", &["status"]).1), 40);
    let (code, _, _) = ctl(&sb, "paused", &["step", "7"]);
    assert_eq!(code, Some(0));
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(tick_of(&ctl(&sb, "paused", &["status"]).1), 47);

    let (code, resumed, _) = ctl(&sb, "paused", &["resume"]);
    assert_eq!((code, resumed["paused"].as_bool()), (Some(0), Some(false)));
    assert_success(&wait_output(run, 60));
    assert_eq!(sb.summary("r")["ticks"], 2000);
    sb.assert_nothing_left();
}

#[test]
fn pause_stops_a_running_simulation_and_kill_marks_manual() {
    let sb = Sandbox::new("kill");
    let mission = sb.mission("k.ini", &hover_mission(3, 1.0, 60.0, ""));
    let run = sb.spawn_run(&mission, "r", "killctl", &["--pace", "1"]);
    wait_for_control(&sb, "killctl");
    let (code, paused, _) = ctl(&sb, "killctl", &["pause"]);
    assert_eq!((code, paused["paused"].as_bool()), (Some(0), Some(true)));
    let t0 = tick_of(&ctl(&sb, "killctl", &["status"]).1);
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(tick_of(&ctl(&sb, "killctl", &["status"]).1), t0);

    let (code, killed, _) = ctl(&sb, "killctl", &["kill", "2"]);
    assert_eq!(code, Some(0));
    let two = killed["agents"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["id"] == 2)
        .unwrap()
        .clone();
    assert_eq!(two["status"], "dead");
    let (code, _, err) = ctl(&sb, "killctl", &["kill", "2"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("agent 2 is already dead"), "{err}");
    let (code, _, err) = ctl(&sb, "killctl", &["kill", "42"]);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("no agent with id 42 (agents: 1, 2, 3)"),
        "{err}"
    );

    // The listing shows it; describe gives the mission.
    let list = sb.uavsim().arg("list").output().unwrap();
    let listed = String::from_utf8_lossy(&list.stdout);
    assert!(
        listed.contains("killctl") && listed.contains("paused") && listed.contains("2/3 alive"),
        "{listed}"
    );
    let (code, mission_json, _) = ctl(&sb, "killctl", &["describe"]);
    assert_eq!(code, Some(0));
    assert_eq!(mission_json["agents"].as_array().unwrap().len(), 3);

    assert_eq!(ctl(&sb, "killctl", &["pace", "0"]).0, Some(0));
    assert_eq!(ctl(&sb, "killctl", &["resume"]).0, Some(0));
    assert_success(&wait_output(run, 60));
    let s = sb.summary("r");
    let two = s["agents"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["id"] == 2)
        .unwrap();
    assert_eq!(
        (two["status"].as_str(), two["cause"].as_str()),
        (Some("dead"), Some("manual"))
    );
    assert_eq!(two["death_tick"].as_u64().unwrap(), t0);
    assert_eq!(s["agents_alive"], 2);
    sb.assert_nothing_left();
}

#[test]
fn pace_changes_wall_time_but_not_the_results() {
    let sb = Sandbox::new("pace");
    let mission = sb.mission("p.ini", &hover_mission(2, 1.0, 2.0, ""));
    let fast = sb.spawn_run(&mission, "fast", "fast", &[]);
    assert_success(&wait_output(fast, 60));
    let paced = sb.spawn_run(&mission, "paced", "paced", &["--pace", "2"]);
    assert_success(&wait_output(paced, 60));
    for file in [
        "summary.json",
        "trajectories.csv",
        "mission.json",
        "trajectories.png",
        "radio_traffic.csv",
    ] {
        let a = std::fs::read(sb.out("fast").join(file)).unwrap();
        let b = std::fs::read(sb.out("paced").join(file)).unwrap();
        assert!(a == b, "{file} differs with pacing");
    }
    let wall = |out: &str| -> f64 {
        let t: Value = serde_json::from_str(
            &std::fs::read_to_string(sb.out(out).join("timing.json")).unwrap(),
        )
        .unwrap();
        t["wall_s"].as_f64().unwrap()
    };
    // Twice real time: 2 s simulated take at least a second.
    assert!(wall("paced") >= 0.95, "{}", wall("paced"));
    sb.assert_nothing_left();
}

#[test]
fn garbage_on_the_control_channel_gets_an_error_reply_and_the_run_goes_on() {
    let sb = Sandbox::new("garbage");
    let mission = sb.mission("g.ini", &hover_mission(1, 1.0, 60.0, "autoStart=false"));
    let run = sb.spawn_run(&mission, "r", "garbage", &[]);
    wait_for_control(&sb, "garbage");
    let config = protocol::ipc::config(&sb.prefix).unwrap();
    let node = protocol::ipc::create_node(&config, "uavsim-test-client").unwrap();
    let client = ControlClient::open(&node, &RunNamespace::new("garbage").unwrap()).unwrap();
    for garbage in [
        &b"\x00\xff\x13"[..],
        b"{",
        b"{\"command\":\"selfdestruct\"}",
        b"{\"command\":\"step\",\"ticks\":-3}",
        b"[]",
        b"",
    ] {
        let reply = client
            .request_bytes(garbage, Duration::from_secs(5))
            .unwrap();
        assert!(!reply.ok, "{garbage:?}");
        assert!(reply.error.unwrap().starts_with("malformed request"));
    }
    let reply = client
        .request(
            &ControlRequest::Pace { factor: f64::NAN },
            Duration::from_secs(5),
        )
        .unwrap();
    assert!(!reply.ok);
    let reply = client
        .request(&ControlRequest::Step { ticks: 0 }, Duration::from_secs(5))
        .unwrap();
    assert_eq!(
        reply.error.as_deref(),
        Some("step: expected at least 1 tick")
    );
    let reply = client
        .request(&ControlRequest::Status, Duration::from_secs(5))
        .unwrap();
    assert!(reply.ok && reply.status.unwrap().paused);
    drop(client);
    drop(node);
    let out = sb
        .uavsim()
        .args(["run"])
        .arg(&mission)
        .args(["--pace", "-1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("--pace: expected 0 (as fast as possible) or a factor from 0.001")
    );
    let (code, _, err) = ctl(&sb, "nosuchrun", &["status"]);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("no simulation named 'nosuchrun' is running; running: garbage"),
        "{err}"
    );
    ctl(&sb, "garbage", &["pace", "0"]);
    ctl(&sb, "garbage", &["resume"]);
    assert_success(&wait_output(run, 60));
    assert_eq!(sb.summary("r")["end"], "completed");
    sb.assert_nothing_left();
}

#[test]
fn a_pace_out_of_its_range_is_refused_and_the_run_goes_on() {
    let sb = Sandbox::new("pacerange");
    let mission = sb.mission("p.ini", &hover_mission(1, 1.0, 3.0, ""));
    // On the command line: exit 2, naming the flag and its range, nothing started.
    for bad in ["1e-300", "0.0005", "2e6", "-1", "NaN", "inf"] {
        let out = sb
            .uavsim()
            .args(["run"])
            .arg(&mission)
            .args(["--quiet", "--pace", bad, "--out"])
            .arg(sb.out("never"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "--pace {bad}: {stderr}");
        assert!(
            stderr.contains("--pace") && stderr.contains("from 0.001 to 1000000"),
            "{stderr}"
        );
    }
    assert!(!sb.out("never").exists());
    // Over the control channel: an error reply, and the run goes on.
    let run = sb.spawn_run(&mission, "r", "pacerange", &["--pace", "1"]);
    wait_for_control(&sb, "pacerange");
    for bad in ["1e-300", "1e300"] {
        let (code, _, stderr) = ctl(&sb, "pacerange", &["pace", bad]);
        assert_eq!(code, Some(2), "pace {bad}: {stderr}");
        assert!(stderr.contains("from 0.001 to 1000000"), "{stderr}");
    }
    let (code, _, _) = ctl(&sb, "pacerange", &["pace", "0.001"]);
    assert_eq!(code, Some(0), "the lower bound is a pace");
    let (code, status, _) = ctl(&sb, "pacerange", &["pace", "0"]);
    assert_eq!(code, Some(0));
    assert_eq!(status["paused"], false);
    let out = wait_output(run, 60);
    assert_success(&out);
    assert_eq!(sb.summary("r")["end"], "completed");
    sb.assert_nothing_left();
}
