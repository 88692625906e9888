//! The radio end to end, with real processes: latency, loss, range, unicast, broadcast, the
//! base station both ways, dead receivers, limits, malformed frames, a killed radio, and
//! deterministic results with traffic. Agents are `examples/radio_probe`, which logs every
//! frame it receives as a JSON line.

mod common;

use common::*;
use serde_json::Value;
use std::path::Path;
use std::time::Duration;

fn log_of(sb: &Sandbox, name: &str) -> Vec<Value> {
    std::fs::read_to_string(sb.dir.join(name))
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn received(log: &[Value]) -> Vec<&Value> {
    log.iter()
        .filter(|l| l.get("sent_tick").is_some())
        .collect()
}

fn counters(summary: &Value, index: usize) -> &Value {
    &summary["agents"][index]["radio"]
}

#[test]
fn latency_is_exact_to_the_tick() {
    let sb = Sandbox::new("latency");
    // 12.5 ms short range: 5 ticks. 25 ms long range: 10 ticks.
    let text = format!(
        "[Global]\nduration=3\nshortLatency=0.0125\nlongLatency=0.025\n{}\n[BaseStation]\nagentId=9\nposition=@Point(0 0)\n\
         behaviour={}\nlog={}\nsend=to:1\neveryTicks=37\n",
        probes(
            &sb,
            &[
                (1, 0.0, 0.0, "send=to:2;everyTicks=40"),
                (2, 3.0, 0.0, "send=base;everyTicks=50")
            ]
        ),
        probe().display(),
        sb.dir.join("log-9.jsonl").display()
    );
    let mission = sb.mission("l.ini", &text);
    assert_success(&sb.run(&mission, "r", "lat", 60));
    let short = log_of(&sb, "log-2.jsonl");
    let got = received(&short);
    assert_eq!(
        got.len(),
        30,
        "UAV 2 got {} of the 30 frames sent at ticks 0, 40, ..., 1160",
        got.len()
    );
    for m in &got {
        let (tick, sent) = (
            m["tick"].as_u64().unwrap(),
            m["sent_tick"].as_u64().unwrap(),
        );
        assert_eq!(tick, sent + 5, "{m}");
        assert_eq!(sent % 40, 0);
        assert_eq!(m["from"], 1);
        assert_eq!(m["long_range"], false);
    }
    // The base station hears UAV 2 ten ticks later; UAV 1 hears the base station ten later.
    for (log, from) in [("log-9.jsonl", 2), ("log-1.jsonl", 9)] {
        let log = log_of(&sb, log);
        let got = received(&log);
        assert!(!got.is_empty());
        for m in got {
            assert_eq!(
                m["tick"].as_u64().unwrap(),
                m["sent_tick"].as_u64().unwrap() + 10,
                "{m}"
            );
            assert_eq!(
                (
                    m["from"].as_u64().unwrap(),
                    m["long_range"].as_bool().unwrap()
                ),
                (from, true)
            );
        }
    }
    let summary = sb.summary("r");
    assert_eq!(counters(&summary, 0)["delivered"], 30);
    assert_eq!(
        summary["base_station"]["radio"]["received"],
        counters(&summary, 1)["delivered"]
    );
    sb.assert_nothing_left();
}

fn loss_run(sb: &Sandbox, name: &str, p: f64) -> (u64, u64, u64) {
    // 4 frames a tick for 2600 ticks: 10,400 frames.
    let text = format!(
        "[Global]\nduration=6.5\nshortLoss={p}\nseed=5\n{}",
        probes(
            sb,
            &[
                (1, 0.0, 0.0, "send=to:2;everyTicks=1;burst=4;size=1"),
                (2, 2.0, 0.0, "")
            ]
        )
    );
    let mission = sb.mission(
        &format!("{name}.ini"),
        &text.replace("log-", &format!("{name}-log-")),
    );
    assert_success(&sb.run(&mission, name, name, 120));
    let summary = sb.summary(name);
    let c = counters(&summary, 0);
    (
        c["sent"].as_u64().unwrap(),
        c["delivered"].as_u64().unwrap(),
        c["lost_loss_draw"].as_u64().unwrap(),
    )
}

#[test]
fn loss_follows_its_probability_over_ten_thousand_frames() {
    let sb = Sandbox::new("loss");
    let (sent, delivered, lost) = loss_run(&sb, "p30", 0.3);
    assert!(sent >= 10_000, "{sent}");
    // Frames sent in the last ticks are still in flight at the end.
    assert!(sent - delivered - lost <= 8, "{sent} {delivered} {lost}");
    let n = (delivered + lost) as f64;
    let fraction = delivered as f64 / n;
    let bound = 3.29 * (0.3 * 0.7 / n).sqrt();
    assert!(
        (fraction - 0.7).abs() <= bound,
        "delivered {fraction}, expected 0.7 ± {bound}"
    );
    let (_, delivered, lost) = loss_run(&sb, "p0", 0.0);
    assert_eq!(lost, 0);
    assert!(delivered >= 10_000);
    let (_, delivered, lost) = loss_run(&sb, "p1", 1.0);
    assert_eq!(delivered, 0);
    assert!(lost >= 10_000);
    sb.assert_nothing_left();
}

#[test]
fn range_decides_and_follows_the_uavs_as_they_move() {
    let sb = Sandbox::new("range");
    // Range 10 m. UAV 2 at 9.5 m hears UAV 1, UAV 3 at 10.5 m does not; UAV 4 flies away
    // from 2 m to 20 m and stops hearing it once beyond 10 m.
    let text = format!(
        "[Global]\nduration=16\nshortRange=10\n{}",
        probes(
            &sb,
            &[
                (1, 0.0, 0.0, "send=broadcast;everyTicks=20"),
                (2, 9.5, 0.0, ""),
                (3, 0.0, 10.5, ""),
                (4, -2.0, 0.0, "waypoints=-2 0 1, -20 0 1;speed=1.5"),
            ]
        )
    );
    let mission = sb.mission("r.ini", &text);
    assert_success(&sb.run(&mission, "r", "range", 60));
    assert_eq!(received(&log_of(&sb, "log-2.jsonl")).len(), 320);
    assert!(received(&log_of(&sb, "log-3.jsonl")).is_empty());
    let log4 = log_of(&sb, "log-4.jsonl");
    let got = received(&log4);
    assert!(got.len() > 20 && got.len() < 320, "{}", got.len());
    // Everything heard was heard within range (positions of the tick it was routed at are
    // a few centimetres from those at delivery).
    for m in &got {
        let x = m["position_m"][0].as_f64().unwrap();
        assert!(x > -10.2, "heard at {x} m");
    }
    let last = got.last().unwrap()["position_m"][0].as_f64().unwrap();
    assert!(
        last < -9.0,
        "stopped hearing at {last} m, well within range"
    );
    sb.assert_nothing_left();
}

#[test]
fn unicast_out_of_range_and_to_a_dead_receiver_are_lost_and_counted() {
    let sb = Sandbox::new("dead");
    let text = format!(
        "[Global]\nduration=120\nshortRange=10\n{}",
        probes(
            &sb,
            &[
                (1, 0.0, 0.0, "send=to:2;everyTicks=10"),
                (2, 3.0, 0.0, ""),
                (3, 20.0, 0.0, "send=to:1;everyTicks=10")
            ]
        )
    );
    let mission = sb.mission("d.ini", &text);
    let run = sb.spawn_run(&mission, "r", "dead", &[]);
    let victim = agent_pid("dead", 2);
    std::thread::sleep(Duration::from_millis(400));
    signal(victim, libc::SIGKILL);
    assert_success(&wait_output(run, 120));
    let summary = sb.summary("r");
    assert_eq!(summary["agents"][1]["status"], "crashed");
    let c1 = counters(&summary, 0);
    assert!(c1["delivered"].as_u64().unwrap() > 0);
    assert!(c1["lost_receiver_dead"].as_u64().unwrap() > 100, "{c1}");
    let c3 = counters(&summary, 2);
    assert_eq!(c3["delivered"], 0);
    assert_eq!(c3["lost_out_of_range"], c3["sent"]);
    sb.assert_nothing_left();
}

#[test]
fn oversize_and_overrate_frames_are_refused_at_the_sender_and_counted() {
    let sb = Sandbox::new("limits");
    let text = format!(
        "[Global]\nduration=1\nmaxFrameSize=64\nmaxFramesPerTick=3\n{}",
        probes(
            &sb,
            &[
                (1, 0.0, 0.0, "send=to:2;everyTicks=40;size=100"),
                (2, 2.0, 0.0, "send=to:1;everyTicks=40;burst=5")
            ]
        )
    );
    let mission = sb.mission("m.ini", &text);
    assert_success(&sb.run(&mission, "r", "limits", 60));
    let log1 = log_of(&sb, "log-1.jsonl");
    let errors: Vec<&str> = log1
        .iter()
        .filter_map(|l| l["send_error"].as_str())
        .collect();
    assert_eq!(errors.len(), 10);
    assert!(
        errors[0].contains("over the frame limit of 64 bytes"),
        "{}",
        errors[0]
    );
    let log2 = log_of(&sb, "log-2.jsonl");
    let rate_errors = log2
        .iter()
        .filter(|l| {
            l["send_error"]
                .as_str()
                .is_some_and(|e| e.contains("limit"))
        })
        .count();
    assert_eq!(rate_errors, 20);
    let summary = sb.summary("r");
    assert_eq!(counters(&summary, 0)["refused_over_size"], 10);
    assert_eq!(counters(&summary, 0)["sent"], 0);
    assert_eq!(counters(&summary, 1)["refused_over_rate"], 20);
    assert_eq!(counters(&summary, 1)["sent"], 30);
    assert_eq!(received(&log1).len(), 30);
    assert_eq!(summary["radio_totals"]["refused_over_rate"], 20);
    sb.assert_nothing_left();
}

#[test]
fn a_malformed_frame_is_counted_at_the_receiver_and_nothing_breaks() {
    let sb = Sandbox::new("malformed");
    let text = format!(
        "[Global]\nduration=2\n{}",
        probes(
            &sb,
            &[
                (1, 0.0, 0.0, "send=to:2;everyTicks=40;raw=true"),
                (2, 2.0, 0.0, "send=to:1;everyTicks=40")
            ]
        )
    );
    let mission = sb.mission("m.ini", &text);
    assert_success(&sb.run(&mission, "r", "malformed", 60));
    let log2 = log_of(&sb, "log-2.jsonl");
    let malformed = log2.iter().filter(|l| l.get("malformed").is_some()).count();
    assert_eq!(malformed, 20);
    let summary = sb.summary("r");
    assert_eq!(counters(&summary, 1)["received_malformed"], 20);
    assert_eq!(summary["agents"][1]["status"], "alive");
    // The well-formed traffic the other way is untouched.
    assert_eq!(received(&log_of(&sb, "log-1.jsonl")).len(), 20);
    sb.assert_nothing_left();
}

#[test]
fn a_killed_radio_stops_the_run_cleanly_with_results_and_an_error() {
    let sb = Sandbox::new("kill-radio");
    let text = format!(
        "[Global]\nduration=120\n{}",
        probes(
            &sb,
            &[
                (1, 0.0, 0.0, "send=broadcast;everyTicks=4"),
                (2, 2.0, 0.0, "")
            ]
        )
    );
    let mission = sb.mission("k.ini", &text);
    let run = sb.spawn_run(&mission, "r", "killradio", &[]);
    let radio = radio_pid("killradio");
    std::thread::sleep(Duration::from_millis(400));
    signal(radio, libc::SIGKILL);
    let out = wait_output(run, 30);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("the radio process stopped at tick"),
        "{stderr}"
    );
    let summary = sb.summary("r");
    assert_eq!(summary["end"], "failed");
    assert!(summary["failure"].as_str().unwrap().contains("SIGKILL"));
    let ticks = summary["ticks"].as_u64().unwrap();
    assert!(ticks > 0 && ticks < model::ticks_in(120.0));
    assert!(sb.out("r").join("trajectories.csv").exists());
    assert!(
        processes_with(&["killradio"]).is_empty(),
        "processes left behind"
    );
    sb.assert_nothing_left();
}

#[test]
fn the_radio_demo_with_traffic_gives_byte_identical_results() {
    let sb = Sandbox::new("radio-det");
    let mission = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/radio_demo.ini");
    for out in ["a", "b"] {
        let o = sb
            .uavsim()
            .arg("run")
            .arg(&mission)
            .args([
                "--duration",
                "6",
                "--quiet",
                "--name",
                &format!("demo-{out}"),
            ])
            .arg("--out")
            .arg(sb.out(out))
            .output()
            .unwrap();
        assert_success(&o);
    }
    for file in [
        "summary.json",
        "trajectories.csv",
        "radio_traffic.csv",
        "mission.json",
        "trajectories.png",
    ] {
        let a = std::fs::read(sb.out("a").join(file)).unwrap();
        let b = std::fs::read(sb.out("b").join(file)).unwrap();
        assert!(a == b, "{file} differs between two runs with traffic");
    }
    let summary = sb.summary("a");
    let totals = &summary["radio_totals"];
    assert!(totals["delivered"].as_u64().unwrap() > 500, "{totals}");
    assert!(totals["lost_loss_draw"].as_u64().unwrap() > 0, "{totals}");
    assert!(
        summary["base_station"]["radio"]["received"]
            .as_u64()
            .unwrap()
            > 0
    );
    assert!(
        summary["base_station"]["radio"]["sent"].as_u64().unwrap() > 0,
        "the base station answers"
    );
    let traffic = std::fs::read_to_string(sb.out("a").join("radio_traffic.csv")).unwrap();
    assert!(traffic.starts_with("time_s,sent,delivered,"));
    assert_eq!(traffic.lines().count(), 1 + 61);
    sb.assert_nothing_left();
}
