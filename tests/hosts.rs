//! Agents on other hosts, on one machine: the world's run and each relay's under iceoryx2
//! prefixes of their own (they share no shared memory), linked only by Zenoh on 127.0.0.1
//! with multicast scouting off. A relay's agents must fly as they fly beside the world; a
//! relay or a world that dies must take nobody else down and leave nothing behind.

mod common;

use common::{
    Running, Sandbox, agent, assert_success, hover_mission, processes_with, signal, wait_output,
};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A port on 127.0.0.1 that was free a moment ago.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// `uavsim-host` must be built beside `uavsim` (`cargo test --workspace` builds it).
fn require_host_exe() {
    let exe = Path::new(env!("CARGO_BIN_EXE_uavsim")).with_file_name("uavsim-host");
    assert!(
        exe.is_file(),
        "{} is missing: these tests need it (cargo build --release -p uavsim-host, or run \
         cargo test --workspace)",
        exe.display()
    );
}

/// Another host: an iceoryx2 prefix of its own.
struct Host {
    prefix: String,
}

impl Host {
    fn new(sandbox: &Sandbox, name: &str) -> Self {
        Self {
            prefix: format!("{}{name}_", sandbox.prefix.trim_end_matches('_')),
        }
    }

    /// `uavsim host --connect ENDPOINT --name NAME ARGS` under this host's prefix.
    fn relay(&self, endpoint: &str, name: &str, extra: &[&str]) -> Running {
        let child = Command::new(env!("CARGO_BIN_EXE_uavsim"))
            .env(protocol::ipc::PREFIX_ENV, &self.prefix)
            .args(["host", "--connect", endpoint, "--name", name])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        Running::new(child)
    }

    fn leftovers(&self) -> Vec<PathBuf> {
        protocol::shm::shm_files(&self.prefix)
    }
}

impl Drop for Host {
    fn drop(&mut self) {
        for file in protocol::shm::shm_files(&self.prefix) {
            let _ = std::fs::remove_file(file);
        }
        if let Ok(entries) = std::fs::read_dir(protocol::shm::SHM_DIR) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if name.starts_with(&self.prefix) && name.ends_with("global_mgmt") {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
    }
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Waits until no process of run `run` is left (world, gateway, agents on every host; the
/// tests wait for their relays themselves), at most `limit`; fails with those still there.
fn assert_all_gone(run: &str, limit: Duration) {
    let deadline = Instant::now() + limit;
    loop {
        let left = processes_with(&[&format!("--run {run}")]);
        if left.is_empty() {
            return;
        }
        assert!(
            Instant::now() < deadline,
            "still running after {limit:?}: {left:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_mission_spread_over_two_hosts_gives_the_bytes_of_one_host() {
    require_host_exe();
    let sandbox = Sandbox::new("hosts-same");
    let flocking = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/flocking.ini");
    let short = ["--duration", "8"];
    assert_success(&wait_output(
        sandbox.spawn_run(&flocking, "one", "one-host", &short),
        120,
    ));
    let b = Host::new(&sandbox, "b");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let mut extra = vec!["--set", "Global.hosts=world,b", "--listen", &endpoint];
    extra.extend(short);
    let world = sandbox.spawn_run(&flocking, "two", "two-hosts", &extra);
    let relay = b.relay(&endpoint, "b", &[]);
    let world = wait_output(world, 120);
    assert_success(&world);
    let relay = wait_output(relay, 30);
    assert!(relay.status.success(), "relay: {}", stderr(&relay));
    assert!(
        stderr(&world).contains("host b joined"),
        "{}",
        stderr(&world)
    );
    // Five UAVs flew on host b; every result but the wall clock is the same.
    let (one, two) = (
        common::files_of(&sandbox.out("one")),
        common::files_of(&sandbox.out("two")),
    );
    assert!(
        one.len() >= 5,
        "{:?}",
        one.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    assert_eq!(
        one.iter().map(|f| &f.0).collect::<Vec<_>>(),
        two.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for ((name, x), (_, y)) in one.iter().zip(&two) {
        assert!(x == y, "{name} differs between one host and two");
    }
    // At 100 Hz and real time the world takes its time between barriers (more than the
    // gateway's 10 ms look): states and inboxes must still go out together.
    let slow = ["--duration", "3", "--set", "Global.controlRate=100"];
    assert_success(&wait_output(
        sandbox.spawn_run(&flocking, "one-slow", "one-slow", &slow),
        120,
    ));
    let mut extra = vec![
        "--set",
        "Global.hosts=world,b",
        "--listen",
        &endpoint,
        "--pace",
        "1",
    ];
    extra.extend(slow);
    let world = sandbox.spawn_run(&flocking, "two-slow", "two-slow", &extra);
    let relay = b.relay(&endpoint, "b", &[]);
    let world = wait_output(world, 120);
    assert_success(&world);
    let relay = wait_output(relay, 30);
    assert!(
        relay.status.success(),
        "relay: {}\nworld: {}",
        stderr(&relay),
        stderr(&world)
    );
    let (one, two) = (
        common::files_of(&sandbox.out("one-slow")),
        common::files_of(&sandbox.out("two-slow")),
    );
    assert_eq!(one.len(), two.len());
    for ((name, x), (_, y)) in one.iter().zip(&two) {
        assert!(
            x == y,
            "{name} differs between one host and two at 100 Hz, real time"
        );
    }
    sandbox.assert_nothing_left();
    assert!(b.leftovers().is_empty(), "{:?}", b.leftovers());
}

#[test]
fn a_killed_relay_leaves_its_agents_crashed_with_cause_host_and_the_run_goes_on() {
    require_host_exe();
    let sandbox = Sandbox::new("hosts-relay-killed");
    let mission = sandbox.mission(
        "m.ini",
        &hover_mission(4, 1.0, 6.0, "hosts=world,b\nwatchdog=2"),
    );
    let b = Host::new(&sandbox, "b");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let world = sandbox.spawn_run(
        &mission,
        "out",
        "relay-killed",
        &["--listen", &endpoint, "--pace", "2"],
    );
    let relay = b.relay(&endpoint, "b", &[]);
    // Its agents fly: then the relay dies at once.
    let relay_agent =
        common::wait_for_process(&["--run relay-killed --id 4 "], Duration::from_secs(20));
    std::thread::sleep(Duration::from_millis(800));
    signal(relay.id(), libc::SIGKILL);
    let killed_at = Instant::now();
    // Its agents follow within two seconds (their parent is gone) and clean up after it.
    while processes_with(&["--run relay-killed --id 3 "]).len()
        + processes_with(&["--run relay-killed --id 4 "]).len()
        > 0
    {
        assert!(
            killed_at.elapsed() < Duration::from_secs(2),
            "the relay's agents outlived it"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = relay_agent;
    let out = wait_output(world, 60);
    assert_success(&out);
    let summary = sandbox.summary("out");
    assert_eq!(summary["end"], "completed");
    for id in [1, 2] {
        assert_eq!(agent(&summary, id)["status"], "alive", "{summary}");
    }
    for id in [3, 4] {
        let a = agent(&summary, id);
        assert_eq!(
            (a["status"].as_str(), a["cause"].as_str()),
            (Some("crashed"), Some("host")),
            "{a}"
        );
        let detail = a["cause_detail"].as_str().unwrap();
        assert!(detail.contains("on host b"), "{detail}");
        // Killed mid-run: it died between its first tick and the end.
        let t = a["death_time_s"].as_f64().unwrap();
        assert!(t > 0.0 && t < 6.0, "{a}");
    }
    drop(relay);
    assert_all_gone("relay-killed", Duration::from_secs(2));
    sandbox.assert_nothing_left();
    assert!(b.leftovers().is_empty(), "{:?}", b.leftovers());
}

#[test]
fn a_killed_world_ends_every_relay_and_agent_within_two_seconds() {
    require_host_exe();
    let sandbox = Sandbox::new("hosts-world-killed");
    let mission = sandbox.mission("m.ini", &hover_mission(4, 1.0, 30.0, "hosts=world,b"));
    let b = Host::new(&sandbox, "b");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let world = sandbox.spawn_run(
        &mission,
        "out",
        "world-killed",
        &["--listen", &endpoint, "--pace", "1"],
    );
    let relay = b.relay(&endpoint, "b", &[]);
    common::wait_for_process(&["--run world-killed --id 4 "], Duration::from_secs(20));
    std::thread::sleep(Duration::from_millis(800));
    signal(world.id(), libc::SIGKILL);
    let relay = wait_output(relay, 5);
    assert!(!relay.status.success());
    assert!(
        stderr(&relay).contains("went away"),
        "relay: {}",
        stderr(&relay)
    );
    drop(world);
    assert_all_gone("world-killed", Duration::from_secs(2));
    sandbox.assert_nothing_left();
    assert!(b.leftovers().is_empty(), "{:?}", b.leftovers());
}

#[test]
fn relays_the_run_was_not_given_are_refused_with_a_reason() {
    require_host_exe();
    let sandbox = Sandbox::new("hosts-refused");
    let mission = sandbox.mission("m.ini", &hover_mission(2, 1.0, 3.0, "hosts=b"));
    let other = sandbox.mission("other.ini", &hover_mission(2, 1.0, 4.0, "hosts=b"));
    let key = sandbox.mission("run.key", "s3cret\n");
    let wrong_key = sandbox.mission("wrong.key", "guess\n");
    let b = Host::new(&sandbox, "b");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let key_arg = key.display().to_string();
    let wrong_arg = wrong_key.display().to_string();
    let other_arg = other.display().to_string();
    let world = sandbox.spawn_run(
        &mission,
        "out",
        "refusals",
        &["--listen", &endpoint, "--key-file", &key_arg],
    );
    let refused = |name: &str, extra: &[&str], why: &str| {
        let out = wait_output(b.relay(&endpoint, name, extra), 30);
        assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
        assert!(stderr(&out).contains(why), "{}", stderr(&out));
    };
    refused("b", &[], "did not present this run's key");
    refused(
        "b",
        &["--key-file", &wrong_arg],
        "did not present this run's key",
    );
    refused(
        "c",
        &["--key-file", &key_arg],
        "has no host named 'c' (its hosts: b)",
    );
    refused(
        "b",
        &["--key-file", &key_arg, "--run", "another-run"],
        "asked for run another-run, but this is run refusals",
    );
    refused(
        "b",
        &["--key-file", &key_arg, "--mission", &other_arg],
        "brought a mission other than this run's",
    );
    let relay = b.relay(
        &endpoint,
        "b",
        &["--key-file", &key_arg, "--run", "refusals"],
    );
    // Once b has joined (its agents run), a second relay of that name is refused.
    common::wait_for_process(&["--run refusals --id 2 "], Duration::from_secs(20));
    let out = wait_output(b.relay(&endpoint, "b", &["--key-file", &key_arg]), 30);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("a relay named 'b' has joined run refusals already"),
        "{}",
        stderr(&out)
    );
    let out = wait_output(world, 60);
    assert_success(&out);
    assert!(wait_output(relay, 30).status.success());
    let summary = sandbox.summary("out");
    for id in [1, 2] {
        assert_eq!(agent(&summary, id)["status"], "alive", "{summary}");
    }
    sandbox.assert_nothing_left();
    assert!(b.leftovers().is_empty(), "{:?}", b.leftovers());
}

#[test]
fn bad_host_flags_are_refused_before_anything_starts() {
    require_host_exe();
    let sandbox = Sandbox::new("hosts-flags");
    let placed = sandbox.mission("placed.ini", &hover_mission(2, 1.0, 2.0, "hosts=b"));
    let local = sandbox.mission("local.ini", &hover_mission(2, 1.0, 2.0, ""));
    let empty_key = sandbox.mission("empty.key", "\n");
    let run = |args: &[&str]| {
        let out = sandbox.uavsim().args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        stderr(&out)
    };
    let placed = placed.display().to_string();
    let local = local.display().to_string();
    let key = empty_key.display().to_string();
    assert!(run(&["run", &placed]).contains("places agents on other hosts (b)"));
    assert!(run(&["run", &local, "--listen", "tcp/127.0.0.1:7447"]).contains("--listen: "));
    assert!(
        run(&["run", &placed, "--listen", "udp/127.0.0.1:7447"])
            .contains("expected tcp/ADDRESS:PORT or tls/ADDRESS:PORT (port 1 to 65535)")
    );
    assert!(run(&["run", &placed, "--listen", "tcp/127.0.0.1:0"]).contains("port 1 to 65535"));
    assert!(
        run(&[
            "run",
            &placed,
            "--listen",
            "tcp/127.0.0.1:7447",
            "--key-file",
            &key
        ])
        .contains("expected 1 to 1024")
    );
    assert!(
        run(&["run", &local, "--key-file", &key]).contains("--key-file is for a run with --listen")
    );
    assert!(run(&["host", "--connect", "127.0.0.1:7447", "--name", "b"]).contains("--connect: "));
    assert!(
        run(&["host", "--connect", "tcp/127.0.0.1:7447", "--name", "world"])
            .contains("'world' is the world's own host")
    );
    assert!(
        run(&["host", "--connect", "tcp/127.0.0.1:7447", "--name", "a.b"])
            .contains("--name: expected 1 to 32")
    );
    // Nothing was started: no results, nothing in shared memory.
    assert!(!sandbox.dir.join("results").exists());
    sandbox.assert_nothing_left();
}

#[test]
fn a_hung_relay_is_given_up_and_its_agents_crashed_with_cause_host() {
    require_host_exe();
    let sandbox = Sandbox::new("hosts-relay-hung");
    let mission = sandbox.mission(
        "m.ini",
        &hover_mission(2, 1.0, 4.0, "hosts=world,b\nwatchdog=0.5"),
    );
    let b = Host::new(&sandbox, "b");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let world = sandbox.spawn_run(
        &mission,
        "out",
        "relay-hung",
        &["--listen", &endpoint, "--pace", "2"],
    );
    let relay = b.relay(&endpoint, "b", &[]);
    common::wait_for_process(&["--run relay-hung --id 2 "], Duration::from_secs(20));
    std::thread::sleep(Duration::from_millis(500));
    signal(relay.id(), libc::SIGSTOP);
    let out = wait_output(world, 60);
    assert_success(&out);
    let a = agent(&sandbox.summary("out"), 2).clone();
    assert_eq!(
        (a["status"].as_str(), a["cause"].as_str()),
        (Some("crashed"), Some("host")),
        "{a}"
    );
    let detail = a["cause_detail"].as_str().unwrap();
    assert!(detail.contains("did not answer tick"), "{detail}");
    assert_eq!(agent(&sandbox.summary("out"), 1)["status"], "alive");
    // Woken again, the relay learns it was given up, ends its agents and leaves.
    signal(relay.id(), libc::SIGCONT);
    let relay = wait_output(relay, 10);
    assert!(!relay.status.success());
    assert_all_gone("relay-hung", Duration::from_secs(2));
    sandbox.assert_nothing_left();
    assert!(b.leftovers().is_empty(), "{:?}", b.leftovers());
}

#[test]
fn a_relay_stopped_with_sigterm_ends_its_agents_and_the_run_goes_on() {
    require_host_exe();
    let sandbox = Sandbox::new("hosts-relay-term");
    let mission = sandbox.mission("m.ini", &hover_mission(2, 1.0, 4.0, "hosts=world,b"));
    let b = Host::new(&sandbox, "b");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let world = sandbox.spawn_run(
        &mission,
        "out",
        "relay-term",
        &["--listen", &endpoint, "--pace", "2"],
    );
    let relay = b.relay(&endpoint, "b", &[]);
    common::wait_for_process(&["--run relay-term --id 2 "], Duration::from_secs(20));
    std::thread::sleep(Duration::from_millis(500));
    signal(relay.id(), libc::SIGTERM);
    let relay = wait_output(relay, 10);
    assert!(relay.status.success(), "relay: {}", stderr(&relay));
    assert_success(&wait_output(world, 60));
    let summary = sandbox.summary("out");
    let a = agent(&summary, 2);
    assert_eq!(
        (a["status"].as_str(), a["cause"].as_str()),
        (Some("crashed"), Some("host")),
        "{a}"
    );
    let detail = a["cause_detail"].as_str().unwrap();
    assert!(detail.contains("stopped before the run ended"), "{detail}");
    assert_eq!(agent(&summary, 1)["status"], "alive");
    assert_all_gone("relay-term", Duration::from_secs(2));
    sandbox.assert_nothing_left();
    assert!(b.leftovers().is_empty(), "{:?}", b.leftovers());
}

#[test]
fn an_agent_that_dies_before_it_is_ready_on_a_relay_is_crashed_at_once() {
    require_host_exe();
    let sandbox = Sandbox::new("hosts-early-exit");
    // A start-up timeout longer than the test would wait: `hung` would come only after it.
    let text = hover_mission(2, 1.0, 2.0, "hosts=world,b\nstartupTimeout=300")
        + "2\\behaviour=/bin/false\n";
    let mission = sandbox.mission("m.ini", &text);
    let b = Host::new(&sandbox, "b");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let world = sandbox.spawn_run(&mission, "out", "early-exit", &["--listen", &endpoint]);
    let relay = b.relay(&endpoint, "b", &[]);
    assert_success(&wait_output(world, 60));
    assert!(wait_output(relay, 30).status.success());
    let summary = sandbox.summary("out");
    let a = agent(&summary, 2);
    assert_eq!(
        (a["status"].as_str(), a["cause"].as_str()),
        (Some("crashed"), Some("crashed")),
        "{a}"
    );
    let detail = a["cause_detail"].as_str().unwrap();
    assert!(
        detail.contains("on host b: process exited with code 1"),
        "{detail}"
    );
    // Its host's report bound its slot: nothing was dropped as foreign.
    assert_eq!(
        summary["foreign_commands"].as_u64().unwrap_or(0),
        0,
        "{summary}"
    );
    assert_eq!(agent(&summary, 1)["status"], "alive");
    sandbox.assert_nothing_left();
    assert!(b.leftovers().is_empty(), "{:?}", b.leftovers());
}
