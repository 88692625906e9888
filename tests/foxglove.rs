//! The live Foxglove server (`uavsim foxglove`, `uavsim run --foxglove`) against a client no
//! one here wrote: Foxglove's `@foxglove/ws-protocol` from npm, on Node
//! (`tests/foxglove_client/client.mjs`). It advertises the run's channels, streams what the
//! run did (every state message equals its `trajectories.csv` row), hands a client that
//! joins late the scene, never lets a client that stops reading slow the run, and changes
//! nothing in the results. Bad flags are refused before anything starts.
//!
//! The tests that need Node are skipped and named where it is missing (tests/optional); CI
//! installs it and makes them mandatory.

mod common;
mod optional;

use common::*;
use optional::{Need, Test};
use std::io::{BufRead as _, BufReader, Read as _, Write as _};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

/// A process whose stdout lines arrive on a channel; killed when dropped.
struct Lines {
    child: Child,
    lines: Receiver<String>,
    seen: Vec<String>,
}

impl Lines {
    fn spawn(mut command: Command) -> Self {
        let mut child = command
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let stdout = child.stdout.take().unwrap();
        let (tx, lines) = channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Self {
            child,
            lines,
            seen: Vec::new(),
        }
    }

    /// Waits up to `limit` for a line that `pick` accepts.
    fn wait_for(&mut self, limit: Duration, pick: impl Fn(&str) -> bool) -> String {
        let deadline = Instant::now() + limit;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    self.seen.push(line.clone());
                    if pick(&line) {
                        return line;
                    }
                }
                Err(_) => panic!("no such line within {limit:?}; seen: {:?}", self.seen),
            }
        }
    }

    /// Waits for the process to end (at most `limit`), then returns every line and its
    /// standard error.
    fn finish(mut self, limit: Duration) -> (Vec<String>, String) {
        let deadline = Instant::now() + limit;
        while self.child.try_wait().unwrap().is_none() {
            assert!(
                Instant::now() < deadline,
                "did not end within {limit:?}; seen: {:?}",
                self.seen
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        let mut lines = std::mem::take(&mut self.seen);
        lines.extend(self.lines.try_iter());
        let mut stderr = String::new();
        if let Some(mut e) = self.child.stderr.take() {
            let _ = e.read_to_string(&mut stderr);
        }
        (lines, stderr)
    }
}

impl Drop for Lines {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// `uavsim foxglove RUN` on a port of the system's choosing; its URL.
fn relay(sb: &Sandbox, run: &str, extra: &[&str]) -> (Lines, String) {
    let mut command = sb.uavsim();
    command
        .args(["foxglove", run, "--listen", "127.0.0.1:0", "--wait", "20"])
        .args(extra);
    let mut relay = Lines::spawn(command);
    let line = relay.wait_for(Duration::from_secs(30), |l| l.contains("serving run"));
    let url = line.rsplit(' ').next().unwrap().to_string();
    assert!(url.starts_with("ws://127.0.0.1:"), "{line}");
    (relay, url)
}

/// Foxglove's client on `url`, subscribing to the topics starting with `prefixes`.
fn client(url: &str, limit_s: u64, prefixes: &[&str], extra: &[&str]) -> Lines {
    let dir = optional::node_client_dir();
    let mut command = Command::new("node");
    command
        .current_dir(&dir)
        .arg(dir.join("client.mjs"))
        .arg(url)
        .arg(limit_s.to_string())
        .args(prefixes)
        .args(extra);
    Lines::spawn(command)
}

fn json(line: &str) -> serde_json::Value {
    serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"))
}

fn of_type<'a>(lines: &'a [serde_json::Value], kind: &str) -> Vec<&'a serde_json::Value> {
    lines.iter().filter(|l| l["type"] == kind).collect()
}

fn messages<'a>(lines: &'a [serde_json::Value], topic: &str) -> Vec<&'a serde_json::Value> {
    lines
        .iter()
        .filter(|l| l["type"] == "message" && l["topic"] == topic)
        .collect()
}

/// Three UAVs hovering for 2 s, paused at the start so that clients can attach first.
fn paused_mission(sb: &Sandbox) -> std::path::PathBuf {
    sb.mission(
        "h.ini",
        &hover_mission(3, 1.5, 2.0, "autoStart=false\nradio=false"),
    )
}

fn ctl(sb: &Sandbox, run: &str, action: &str) {
    let out = sb.uavsim().args(["ctl", run, action]).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Waits until the run named `run` is listed (its world is up).
fn wait_until_running(sb: &Sandbox, run: &str) {
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let out = sb.uavsim().arg("list").output().unwrap();
        if String::from_utf8_lossy(&out.stdout).contains(run) {
            return;
        }
        assert!(Instant::now() < deadline, "{run} never came up");
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn a_foxglove_client_receives_the_run_and_changes_nothing() {
    let sb = Sandbox::new("fx-live");
    let mission = paused_mission(&sb);
    let run = "fx-live";
    // Paced, so that a client can join while it flies.
    let world = sb.spawn_run(&mission, "live", run, &["--pace", "1"]);
    wait_until_running(&sb, run);
    let (relay, url) = relay(&sb, run, &[]);
    let mut early = client(&url, 60, &["/tf", "/uav/", "/scene/", "/events"], &[]);
    early.wait_for(Duration::from_secs(20), |l| l.contains("\"advertise\""));
    // Subscriptions go out at once on the advertisement; give them a moment to land.
    std::thread::sleep(Duration::from_millis(500));
    ctl(&sb, run, "resume");
    // One that joins mid-run, and leaves after ten messages.
    std::thread::sleep(Duration::from_millis(300));
    let late = client(&url, 60, &["/scene/"], &["--leave-after", "2"]);
    let out = wait_output(world, 120);
    assert_success(&out);
    let (lines, _) = early.finish(Duration::from_secs(20));
    let (relay_lines, relay_err) = relay.finish(Duration::from_secs(20));
    let (late_lines, _) = late.finish(Duration::from_secs(20));
    let lines: Vec<serde_json::Value> = lines.iter().map(|l| json(l)).collect();
    let late_lines: Vec<serde_json::Value> = late_lines.iter().map(|l| json(l)).collect();
    assert!(
        relay_err.contains("RunEnded"),
        "{relay_lines:?} {relay_err}"
    );
    assert!(relay_err.contains(" 0 dropped"), "{relay_err}");

    // The handshake and the server's description.
    assert_eq!(
        of_type(&lines, "open")[0]["protocol"],
        "foxglove.websocket.v1"
    );
    let info = &of_type(&lines, "serverInfo")[0]["info"];
    assert_eq!(info["metadata"]["run"], run);
    assert!(
        info["capabilities"]
            .as_array()
            .unwrap()
            .contains(&"time".into())
    );
    // Every channel of run.mcap, in its order, with its schema.
    let advertised = &of_type(&lines, "advertise")[0]["channels"];
    let topics: Vec<&str> = advertised
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["topic"].as_str().unwrap())
        .collect();
    assert_eq!(
        topics,
        [
            "/tf",
            "/scene/world",
            "/scene/uavs",
            "/events",
            "/uav/1/state",
            "/uav/2/state",
            "/uav/3/state"
        ]
    );
    for c in advertised.as_array().unwrap() {
        assert_eq!(c["encoding"], "json");
        assert_eq!(c["schemaEncoding"], "jsonschema");
        assert!(c["schemaBytes"].as_u64().unwrap() > 100, "{c}");
    }
    assert_eq!(advertised[0]["schemaName"], "foxglove.FrameTransforms");
    assert_eq!(advertised[4]["schemaName"], "uavsim.UavState");

    // Every row of trajectories.csv came as its state message, at its time, with its
    // numbers; and every sample's transforms.
    let rows = trajectory(&sb.out("live"));
    assert_eq!(rows.len(), 3 * 21, "rows at 0.0, 0.1, .., 2.0 s");
    let mut states = Vec::new();
    for id in 1..=3 {
        states.extend(messages(&lines, &format!("/uav/{id}/state")));
    }
    assert_eq!(states.len(), rows.len());
    for (t, id, status, x, y, z) in &rows {
        let m = states
            .iter()
            .find(|m| m["data"]["agent_id"] == *id && m["data"]["time_s"].as_f64() == Some(*t))
            .unwrap_or_else(|| panic!("no state of UAV {id} at {t} s"));
        let ns: u64 = m["timestamp"].as_str().unwrap().parse().unwrap();
        assert_eq!(ns, (t * 1e9).round() as u64);
        assert_eq!(m["data"]["status"], status.as_str());
        let p = &m["data"]["position_m"];
        assert_eq!(
            [p["x"].as_f64(), p["y"].as_f64(), p["z"].as_f64()],
            [Some(*x), Some(*y), Some(*z)]
        );
    }
    let tf = messages(&lines, "/tf");
    assert_eq!(tf.len(), 21);
    for m in &tf {
        let t = m["timestamp"].as_str().unwrap().parse::<u64>().unwrap() as f64 / 1e9;
        for f in m["data"]["transforms"].as_array().unwrap() {
            let id: u32 = f["child_frame_id"].as_str().unwrap()["uav_".len()..]
                .parse()
                .unwrap();
            let row = rows
                .iter()
                .find(|r| r.1 == id && (r.0 - t).abs() < 1e-9)
                .unwrap();
            let tr = &f["translation"];
            for (got, want) in [(&tr["x"], row.3), (&tr["y"], row.4), (&tr["z"], row.5)] {
                assert!(
                    (got.as_f64().unwrap() - want).abs() <= 5e-5,
                    "{f} against {row:?}"
                );
            }
        }
    }
    // The scene came, and time frames follow the simulated clock upward.
    assert_eq!(messages(&lines, "/scene/world").len(), 1);
    assert!(!messages(&lines, "/scene/uavs").is_empty());
    let times: Vec<u64> = of_type(&lines, "time")
        .iter()
        .map(|t| t["timestamp"].as_str().unwrap().parse().unwrap())
        .collect();
    assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
    assert_eq!(times.last(), Some(&2_000_000_000));
    // The server closed the connection at the end.
    assert_eq!(of_type(&lines, "close").len(), 1);
    // The client that joined late still got the scene, sent once at the start.
    let late_scene = messages(&late_lines, "/scene/world");
    assert_eq!(late_scene.len(), 1, "{late_lines:?}");
    assert_eq!(
        late_scene[0]["data"],
        messages(&lines, "/scene/world")[0]["data"]
    );

    // The same mission with nothing attached gives the same results.
    let alone = sb.spawn_run(&mission, "alone", "fx-alone", &["--pace", "1"]);
    wait_until_running(&sb, "fx-alone");
    // Resumed once it serves its control channel.
    let deadline = Instant::now() + Duration::from_secs(30);
    while !sb
        .uavsim()
        .args(["ctl", "fx-alone", "resume"])
        .output()
        .unwrap()
        .status
        .success()
    {
        assert!(Instant::now() < deadline, "fx-alone never answered");
        std::thread::sleep(Duration::from_millis(100));
    }
    assert_success(&wait_output(alone, 120));
    assert_identical_results(
        &sb.out("live"),
        &sb.out("alone"),
        &[
            "mission.json",
            "summary.json",
            "trajectories.csv",
            "trajectories.png",
        ],
    );
    sb.assert_nothing_left();
}

fn a_client_that_stops_reading_never_slows_the_run() {
    let sb = Sandbox::new("fx-stall");
    // Ten UAVs for 60 s, as fast as the machine goes: some 3 MB of messages, more than a
    // client's socket buffers hold.
    let mission = sb.mission(
        "h.ini",
        &hover_mission(10, 1.0, 60.0, "autoStart=false\nradio=false"),
    );
    let run = "fx-stall";
    let world = sb.spawn_run(&mission, "stall", run, &[]);
    wait_until_running(&sb, run);
    // A relay with small queues serves a client that stops reading and one that reads;
    // a second relay, with the default queues, one that reads.
    let (small, small_url) = relay(&sb, run, &["--queue", "64"]);
    let (full, full_url) = relay(&sb, run, &[]);
    let mut stalled = client(&small_url, 120, &["/"], &["--stall-after", "5"]);
    let mut beside = client(&small_url, 120, &["/tf"], &[]);
    let mut reader = client(&full_url, 120, &["/tf"], &[]);
    for c in [&mut stalled, &mut beside, &mut reader] {
        c.wait_for(Duration::from_secs(20), |l| l.contains("\"advertise\""));
    }
    std::thread::sleep(Duration::from_millis(500));
    ctl(&sb, run, "resume");
    let out = wait_output(world, 120);
    assert_success(&out);
    let (_, small_err) = small.finish(Duration::from_secs(30));
    let (_, full_err) = full.finish(Duration::from_secs(30));
    let (beside_lines, _) = beside.finish(Duration::from_secs(30));
    let (reader_lines, _) = reader.finish(Duration::from_secs(30));
    drop(stalled);
    for err in [&small_err, &full_err] {
        assert!(err.contains("RunEnded"), "{err}");
    }
    let dropped = |err: &str| -> u64 {
        err.split(", ")
            .find_map(|p| p.strip_suffix(" dropped"))
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("{err}"))
    };
    assert!(
        dropped(&small_err) > 0,
        "the stalled client's queue never overflowed: {small_err}"
    );
    assert_eq!(dropped(&full_err), 0, "{full_err}");
    // Every sample's transforms reached the reader of the other relay, and the stalled
    // client's neighbour kept receiving until the end.
    let tf_times = |lines: &[String]| -> Vec<u64> {
        let lines: Vec<serde_json::Value> = lines.iter().map(|l| json(l)).collect();
        messages(&lines, "/tf")
            .iter()
            .map(|m| m["timestamp"].as_str().unwrap().parse().unwrap())
            .collect()
    };
    assert_eq!(tf_times(&reader_lines).len(), 601, "samples 0.0 .. 60.0 s");
    let beside_times = tf_times(&beside_lines);
    assert!(
        beside_times.last().is_some_and(|&t| t >= 45_000_000_000),
        "{beside_times:?}"
    );
    sb.assert_nothing_left();
}

fn a_killed_relay_or_world_costs_nothing_else() {
    let sb = Sandbox::new("fx-kill");
    let mission = sb.mission("h.ini", &hover_mission(3, 1.0, 4.0, ""));
    let run = "fx-kill";
    // The relay started by the run itself, on a port of the system's choosing.
    let world = sb.spawn_run(
        &mission,
        "k",
        run,
        &["--pace", "2", "--foxglove", "127.0.0.1:0"],
    );
    let pid = wait_for_process(&["foxglove", run, "--listen-fd"], Duration::from_secs(30));
    std::thread::sleep(Duration::from_millis(500));
    signal(pid, libc::SIGKILL);
    let out = wait_output(world, 120);
    assert_success(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("uavsim: Foxglove: ws://127.0.0.1:"),
        "{stderr}"
    );
    assert_eq!(trajectory(&sb.out("k")).len(), 3 * 41);

    // Four relays fill the feed's places; a fifth is refused. One killed with SIGKILL leaves
    // its port behind, which the world sweeps out: then another one attaches.
    let run = "fx-kill-places";
    let places = sb.mission("p.ini", &hover_mission(1, 1.0, 60.0, ""));
    let world = sb.spawn_run(&places, "kp", run, &["--pace", "1"]);
    wait_until_running(&sb, run);
    let mut relays: Vec<Lines> = (0..4).map(|_| relay(&sb, run, &[]).0).collect();
    let fifth = sb
        .uavsim()
        .args(["foxglove", run, "--listen", "127.0.0.1:0"])
        .output()
        .unwrap();
    assert_eq!(fifth.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&fifth.stderr).contains("at most 4 relays"),
        "{fifth:?}"
    );
    signal(relays[0].child.id(), libc::SIGKILL);
    let _ = relays[0].child.wait();
    let deadline = Instant::now() + Duration::from_secs(20);
    let again = loop {
        let mut command = sb.uavsim();
        command.args(["foxglove", run, "--listen", "127.0.0.1:0"]);
        let another = Lines::spawn(command);
        let attached = another.lines.recv_timeout(Duration::from_secs(10));
        if attached.as_deref().is_ok_and(|l| l.contains("serving run")) {
            break another;
        }
        assert!(
            Instant::now() < deadline,
            "no relay could take the dead one's place"
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    relays.push(again);
    drop(relays);
    drop(world);

    // A world killed under a relay: the relay sees it gone and ends.
    let run = "fx-kill-world";
    let world = sb.spawn_run(&mission, "kw", run, &["--pace", "1"]);
    wait_until_running(&sb, run);
    let (relay, _url) = relay(&sb, run, &[]);
    signal(world.id(), libc::SIGKILL);
    let (_, relay_err) = relay.finish(Duration::from_secs(20));
    assert!(relay_err.contains("WorldGone"), "{relay_err}");
    drop(world);
    // The agents follow their world and clean up after it.
    let deadline = Instant::now() + Duration::from_secs(20);
    while !sb.shm_leftovers().is_empty() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(100));
    }
    sb.assert_nothing_left();
}

fn bad_flags_are_refused_before_anything_starts() {
    let sb = Sandbox::new("fx-flags");
    let mission = sb.mission("h.ini", &hover_mission(1, 1.0, 1.0, ""));
    for (args, says) in [
        (
            vec!["foxglove", "--listen", "nowhere"],
            "--listen: expected ADDRESS:PORT",
        ),
        (
            vec!["foxglove", "--listen", "127.0.0.1:99999"],
            "--listen: expected ADDRESS:PORT",
        ),
        (
            vec!["foxglove", "--wait", "-1"],
            "--wait: expected seconds from 0 to 3600",
        ),
        (
            vec!["foxglove", "--wait", "4000"],
            "--wait: expected seconds from 0 to 3600",
        ),
        (
            vec!["foxglove", "--queue", "0"],
            "--queue: expected messages from 1 to 1000000",
        ),
        (
            vec!["foxglove", "--max-clients", "0"],
            "--max-clients: expected clients from 1 to 1000",
        ),
        (
            vec!["foxglove", "--listen-fd", "1"],
            "--listen-fd: 1 is not an open socket",
        ),
    ] {
        let out = sb.uavsim().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(says),
            "{args:?}: {out:?}"
        );
    }
    // A run that is not there.
    let out = sb
        .uavsim()
        .args(["foxglove", "nosuchrun", "--listen", "127.0.0.1:0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no simulation named 'nosuchrun'"));
    // The port taken: `uavsim run --foxglove` stops before the run starts.
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let address = taken.local_addr().unwrap().to_string();
    for (flag, says) in [
        (address.as_str(), "--foxglove: cannot listen on"),
        ("localhost", "--foxglove: expected ADDRESS:PORT"),
    ] {
        let out = sb.run_with(&mission, "never", "fx-never", &["--foxglove", flag], 60);
        assert_eq!(out.status.code(), Some(2), "{flag}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(says),
            "{out:?}"
        );
        assert!(!sb.out("never").exists());
    }
    sb.assert_nothing_left();
}

fn a_client_without_the_foxglove_subprotocol_is_refused() {
    let sb = Sandbox::new("fx-proto");
    let mission = sb.mission("h.ini", &hover_mission(1, 1.0, 2.0, "autoStart=false"));
    let run = "fx-proto";
    let world = sb.spawn_run(&mission, "p", run, &[]);
    wait_until_running(&sb, run);
    let (relay, url) = relay(&sb, run, &[]);
    let address = url.trim_start_matches("ws://");
    let mut tcp = std::net::TcpStream::connect(address).unwrap();
    write!(
        tcp,
        "GET / HTTP/1.1\r\nHost: {address}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n"
    )
    .unwrap();
    let mut reply = String::new();
    let _ = tcp.read_to_string(&mut reply);
    assert!(reply.starts_with("HTTP/1.1 400"), "{reply}");
    assert!(reply.contains("foxglove.websocket.v1"), "{reply}");
    ctl(&sb, run, "resume");
    assert_success(&wait_output(world, 60));
    let (_, relay_err) = relay.finish(Duration::from_secs(20));
    assert!(relay_err.contains("RunEnded"), "{relay_err}");
    sb.assert_nothing_left();
}

fn main() {
    optional::main(&[
        Test {
            name: "a_foxglove_client_receives_the_run_and_changes_nothing",
            needs: &[Need::NodeClient],
            run: a_foxglove_client_receives_the_run_and_changes_nothing,
        },
        Test {
            name: "a_client_that_stops_reading_never_slows_the_run",
            needs: &[Need::NodeClient],
            run: a_client_that_stops_reading_never_slows_the_run,
        },
        Test {
            name: "a_killed_relay_or_world_costs_nothing_else",
            needs: &[],
            run: a_killed_relay_or_world_costs_nothing_else,
        },
        Test {
            name: "bad_flags_are_refused_before_anything_starts",
            needs: &[],
            run: bad_flags_are_refused_before_anything_starts,
        },
        Test {
            name: "a_client_without_the_foxglove_subprotocol_is_refused",
            needs: &[],
            run: a_client_without_the_foxglove_subprotocol_is_refused,
        },
    ]);
}
