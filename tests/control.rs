//! The control channel, with real processes: pause, step, resume, kill, pace, status,
//! describe, `uavsim list`, a paused start, requests the world must refuse, and clients that
//! hold the channel, die on it or vanish before their reply.

mod common;

use common::*;
use iceoryx2::prelude::{AllocationStrategy, Node, ipc};
use protocol::control::{
    ControlClient, ControlReply, ControlRequest, MAX_CLIENTS, MAX_REQUEST_BYTES, RequestError,
};
use protocol::services::RunNamespace;
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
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

// ---- Clients that stay, die, or send what the world must refuse ----

/// Set in a child process of this test binary (see [`control_client_process`]): the run
/// whose control channel it opens.
const CLIENT_RUN_ENV: &str = "UAVSIM_TEST_CONTROL_CLIENT_RUN";
/// What that child does: `idle` holds the channel open; `send-and-die` sends a request (the
/// bytes in [`CLIENT_REQUEST_ENV`]) and SIGKILLs itself before the reply.
const CLIENT_MODE_ENV: &str = "UAVSIM_TEST_CONTROL_CLIENT_MODE";
const CLIENT_REQUEST_ENV: &str = "UAVSIM_TEST_CONTROL_CLIENT_REQUEST";

/// A foreign tool's client, raw iceoryx2: any request size, and no waiting for the reply.
struct RawClient {
    client: iceoryx2::port::client::Client<ipc::Service, [u8], (), [u8], ()>,
    wake: iceoryx2::port::notifier::Notifier<ipc::Service>,
}

impl RawClient {
    fn open(node: &Node<ipc::Service>, run: &str, max_len: usize) -> Self {
        let ns = RunNamespace::new(run).unwrap();
        let service = node
            .service_builder(&ns.control().unwrap())
            .request_response::<[u8], [u8]>()
            .open()
            .unwrap();
        let wake = node
            .service_builder(&ns.control_wake().unwrap())
            .event()
            .open()
            .unwrap();
        Self {
            client: service
                .client_builder()
                .initial_max_slice_len(max_len)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .unwrap(),
            wake: wake.notifier_builder().create().unwrap(),
        }
    }

    fn send(
        &self,
        bytes: &[u8],
    ) -> iceoryx2::pending_response::PendingResponse<ipc::Service, [u8], (), [u8], ()> {
        self.client
            .loan_slice_uninit(bytes.len())
            .unwrap()
            .write_from_slice(bytes)
            .send()
            .unwrap()
    }

    /// Sends `bytes`, wakes the world and waits for the reply.
    fn request(&self, bytes: &[u8]) -> ControlReply {
        let pending = self.send(bytes);
        self.wake.notify().unwrap();
        let deadline = Instant::now() + Duration::from_secs(5);
        loop {
            if let Some(response) = pending.receive().unwrap() {
                return serde_json::from_slice(response.payload()).unwrap();
            }
            assert!(Instant::now() < deadline, "no reply");
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

/// Not a test of its own: in a child process started by [`ClientProcess::start`] it is that
/// client; run by the harness it does nothing.
#[test]
fn control_client_process() {
    let Ok(run) = std::env::var(CLIENT_RUN_ENV) else {
        return;
    };
    // SAFETY: prctl with constant arguments. The client goes with the test thread that
    // started it, even when that test fails.
    unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) };
    let prefix = std::env::var(protocol::ipc::PREFIX_ENV).unwrap();
    let config = protocol::ipc::config(&prefix).unwrap();
    // Not a `uavsim-` name: the world's own end-of-run cleanup does not look at it.
    let node = protocol::ipc::create_node(&config, "test-control-client").unwrap();
    match std::env::var(CLIENT_MODE_ENV).unwrap().as_str() {
        "idle" => match ControlClient::open(&node, &RunNamespace::new(&run).unwrap()) {
            Ok(_client) => {
                println!("client: ready");
                loop {
                    std::thread::sleep(Duration::from_secs(1));
                }
            }
            Err(e) => println!("client: refused: {e}"),
        },
        "send-and-die" => {
            let raw = RawClient::open(&node, &run, MAX_REQUEST_BYTES);
            let request = std::env::var(CLIENT_REQUEST_ENV).unwrap();
            let _pending = raw.send(request.as_bytes());
            // Dead before the world can reply: a paused world looks within 100 ms unwoken.
            // SAFETY: kill(2) on this process.
            unsafe { libc::kill(libc::getpid(), libc::SIGKILL) };
        }
        other => panic!("unknown mode {other}"),
    }
}

/// A client in a process of its own (this test binary again), SIGKILLed when dropped.
struct ClientProcess(Child);

impl ClientProcess {
    /// Starts one in `mode`; returns it and its first line (`client: ready` or
    /// `client: refused: ...`), or `None` for a process that said nothing.
    fn start(sb: &Sandbox, run: &str, mode: &str, request: &str) -> (Self, Option<String>) {
        let mut child = Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "control_client_process", "--nocapture"])
            .args(["--test-threads=1", "--quiet"])
            .env(protocol::ipc::PREFIX_ENV, &sb.prefix)
            .env(CLIENT_RUN_ENV, run)
            .env(CLIENT_MODE_ENV, mode)
            .env(CLIENT_REQUEST_ENV, request)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let stdout = BufReader::new(child.stdout.take().unwrap());
        let line = stdout
            .lines()
            .map_while(Result::ok)
            .find(|l| l.starts_with("client: "));
        (Self(child), line)
    }

    /// An idle client that got its place.
    fn idle(sb: &Sandbox, run: &str) -> Self {
        let (client, line) = Self::start(sb, run, "idle", "");
        assert_eq!(line.as_deref(), Some("client: ready"));
        client
    }

    fn kill(mut self) {
        self.0.kill().unwrap();
        self.0.wait().unwrap();
    }
}

impl Drop for ClientProcess {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn ctl_answers_while_other_clients_hold_the_channel_and_after_they_were_killed() {
    let sb = Sandbox::new("clients");
    let mission = sb.mission("c.ini", &hover_mission(1, 1.0, 3.0, "autoStart=false"));
    let run = sb.spawn_run(&mission, "r", "clients", &[]);
    wait_for_control(&sb, "clients");
    // All places but one held by idle tools: `uavsim ctl` and `uavsim list` still get in.
    let mut idle: Vec<ClientProcess> = (1..MAX_CLIENTS)
        .map(|_| ClientProcess::idle(&sb, "clients"))
        .collect();
    let (code, status, err) = ctl(&sb, "clients", &["status"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(status["paused"], true);
    let list = sb.uavsim().arg("list").output().unwrap();
    assert!(String::from_utf8_lossy(&list.stdout).contains("paused"));
    // The last place: the channel is full, and a client waits for a place, then gives up.
    idle.push(ClientProcess::idle(&sb, "clients"));
    let (_, line) = ClientProcess::start(&sb, "clients", "idle", "");
    assert!(
        line.as_deref().unwrap().contains("ExceedsMaxSupported"),
        "{line:?}"
    );
    // Killed while connected: the world frees their places, and a waiting client gets one.
    for client in idle {
        client.kill();
    }
    let (code, status, err) = ctl(&sb, "clients", &["status"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(tick_of(&status), 0);
    // Every place, not just one.
    let again: Vec<ClientProcess> = (1..MAX_CLIENTS)
        .map(|_| ClientProcess::idle(&sb, "clients"))
        .collect();
    assert_eq!(ctl(&sb, "clients", &["status"]).0, Some(0));
    // Killed just before the end: the world removes them as it goes.
    for client in again {
        client.kill();
    }
    assert_eq!(ctl(&sb, "clients", &["resume"]).0, Some(0));
    let out = wait_output(run, 60);
    assert_success(&out);
    assert_eq!(sb.summary("r")["end"], "completed");
    sb.assert_nothing_left();
}

#[test]
fn an_oversize_request_is_refused_unread_and_the_run_goes_on() {
    let sb = Sandbox::new("oversize");
    let mission = sb.mission("o.ini", &hover_mission(1, 1.0, 3.0, "autoStart=false"));
    let run = sb.spawn_run(&mission, "r", "oversize", &[]);
    wait_for_control(&sb, "oversize");
    let config = protocol::ipc::config(&sb.prefix).unwrap();
    let node = protocol::ipc::create_node(&config, "uavsim-test-client").unwrap();
    let raw = RawClient::open(&node, "oversize", 4096);
    // At the limit a request is read (JSON allows the padding) ...
    let mut request = br#"{"command":"step","ticks":3}"#.to_vec();
    request.resize(MAX_REQUEST_BYTES, b' ');
    let reply = raw.request(&request);
    assert!(reply.ok, "{:?}", reply.error);
    // ... one byte over, or a megabyte over, it is refused, naming the limit, and not carried
    // out (the step would have moved the tick).
    for len in [MAX_REQUEST_BYTES + 1, 1 << 20] {
        request.resize(len, b' ');
        let reply = raw.request(&request);
        assert!(!reply.ok);
        assert_eq!(
            reply.error.as_deref(),
            Some(format!("request of {len} bytes refused: the limit is 4096 bytes").as_str())
        );
    }
    // uavsim's own client does not send it at all.
    let client = ControlClient::open(&node, &RunNamespace::new("oversize").unwrap()).unwrap();
    let e = client
        .request_bytes(&request, Duration::from_secs(5))
        .unwrap_err();
    assert!(
        matches!(e, RequestError::TooLarge(n) if n == 1 << 20),
        "{e}"
    );
    let reply = client
        .request(&ControlRequest::Status, Duration::from_secs(5))
        .unwrap();
    let status = reply.status.unwrap();
    assert!(status.paused && status.tick == 3, "{status:?}");
    drop((client, raw, node));
    assert_eq!(ctl(&sb, "oversize", &["resume"]).0, Some(0));
    let out = wait_output(run, 60);
    assert_success(&out);
    assert_eq!(sb.summary("r")["end"], "completed");
    sb.assert_nothing_left();
}

#[test]
fn a_client_gone_before_its_reply_costs_nothing_but_the_reply() {
    let sb = Sandbox::new("gone");
    let mission = sb.mission("g.ini", &hover_mission(1, 1.0, 3.0, "autoStart=false"));
    let run = sb.spawn_run(&mission, "r", "gone", &[]);
    wait_for_control(&sb, "gone");
    let wait_for_tick = |tick: u64| {
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            let (_, s, _) = ctl(&sb, "gone", &["status"]);
            if s["paused"] == true && tick_of(&s) == tick {
                return;
            }
            assert!(
                Instant::now() < deadline,
                "never paused at tick {tick}: {s}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    };
    // A client that lets go of its request at once: carried out, not answered.
    let config = protocol::ipc::config(&sb.prefix).unwrap();
    let node = protocol::ipc::create_node(&config, "uavsim-test-client").unwrap();
    let raw = RawClient::open(&node, "gone", MAX_REQUEST_BYTES);
    drop(raw.send(br#"{"command":"step","ticks":5}"#));
    raw.wake.notify().unwrap();
    wait_for_tick(5);
    // A client process killed right after sending: carried out, the reply goes nowhere.
    let (dead, _) = ClientProcess::start(
        &sb,
        "gone",
        "send-and-die",
        r#"{"command":"step","ticks":7}"#,
    );
    drop(dead);
    wait_for_tick(12);
    drop((raw, node));
    assert_eq!(ctl(&sb, "gone", &["resume"]).0, Some(0));
    let out = wait_output(run, 60);
    assert_success(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !stderr.contains("warning") && !stderr.contains("error"),
        "{stderr}"
    );
    assert_eq!(sb.summary("r")["end"], "completed");
    sb.assert_nothing_left();
}

#[test]
fn the_status_carries_each_uavs_estimate_when_its_sensors_are_not_ideal() {
    let sb = Sandbox::new("estimate-status");
    let sensed = format!(
        "{}\n[Sensors]\npreset=mocap\n",
        hover_mission(2, 1.0, 5.0, "autoStart=false")
    );
    for (file, text, run, sensors) in [
        (
            "ideal.ini",
            hover_mission(2, 1.0, 5.0, "autoStart=false"),
            "est-ideal",
            false,
        ),
        ("mocap.ini", sensed, "est-mocap", true),
    ] {
        let mission = sb.mission(file, &text);
        let proc = sb.spawn_run(&mission, run, run, &[]);
        wait_for_control(&sb, run);
        assert_eq!(ctl(&sb, run, &["step", "400"]).0, Some(0));
        let deadline = Instant::now() + Duration::from_secs(20);
        let status = loop {
            let (_, s, _) = ctl(&sb, run, &["status"]);
            if s["paused"] == true && tick_of(&s) == 400 {
                break s;
            }
            assert!(Instant::now() < deadline, "{s}");
            std::thread::sleep(Duration::from_millis(20));
        };
        for (slot, a) in status["agents"].as_array().unwrap().iter().enumerate() {
            match (sensors, a.get("estimate_m")) {
                (false, None) => {}
                (true, Some(e)) => {
                    // One second after take-off with mocap: near its start, climbing to 1 m.
                    let e: Vec<f64> = e
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|v| v.as_f64().unwrap())
                        .collect();
                    assert!(
                        (e[0] - 2.0 * slot as f64).abs() < 0.2 && e[1].abs() < 0.2,
                        "{a}"
                    );
                    assert!(e[2] > 0.1 && e[2] < 1.5, "{a}");
                }
                other => panic!("{run}: estimate {other:?} in {a}"),
            }
        }
        assert_eq!(ctl(&sb, run, &["resume"]).0, Some(0));
        assert_success(&wait_output(proc, 60));
    }
    sb.assert_nothing_left();
}
