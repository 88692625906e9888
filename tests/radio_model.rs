//! The `logDistance` radio and the swarm metrics end to end, with real processes: counters by
//! cause and by channel that add up, latencies that grow with airtime and queueing, a wall
//! that blocks one link and not the one beside it, the metrics of a hand-checked formation,
//! and byte-identical reruns. Agents are `examples/radio_probe`.

mod common;

use common::*;
use serde_json::Value;
use std::path::Path;

/// The frames a probe received: (tick, sent tick, from).
fn received(sb: &Sandbox, id: u32) -> Vec<(u64, u64, u64)> {
    std::fs::read_to_string(sb.dir.join(format!("log-{id}.jsonl")))
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap())
        .filter(|l| l.get("sent_tick").is_some())
        .map(|l| {
            (
                l["tick"].as_u64().unwrap(),
                l["sent_tick"].as_u64().unwrap(),
                l["from"].as_u64().unwrap(),
            )
        })
        .collect()
}

/// The counters `summary.json` gives per receiver, by name.
const PER_RECEIVER: [&str; 11] = [
    "delivered",
    "lost_out_of_range",
    "lost_loss_draw",
    "lost_receiver_dead",
    "lost_below_sensitivity",
    "lost_blocked",
    "lost_faded",
    "lost_collided",
    "lost_queue_overflow",
    "lost_channel_access",
    "received",
];

/// A counter of `summary.json` (a zero cause is left out there).
fn n(counters: &Value, name: &str) -> u64 {
    counters[name].as_u64().unwrap_or(0)
}

#[test]
fn a_log_distance_run_counts_every_cause_by_channel_and_reruns_identically() {
    let sb = Sandbox::new("logdist");
    // A loaded short range (two probes broadcasting 60-byte frames every tick, a third
    // every other), one probe 200 m out (within the cutoff, mostly below the sensitivity),
    // uploads to the base station and the base station's replies.
    let text = format!(
        "[Global]\nduration=2\nseed=4\nmaxFramesPerTick=4\n{}\n\
         [BaseStation]\nagentId=9\nposition=@Point(0 10)\nbehaviour={}\nlog={}\nsend=to:2\neveryTicks=20\n\
         [Radio]\npropagation=logDistance\nlineOfSight=false\n",
        probes(
            &sb,
            &[
                (1, 0.0, 0.0, "send=broadcast;everyTicks=1;burst=2;size=60"),
                (2, 20.0, 0.0, "send=broadcast;everyTicks=1;size=60"),
                (3, 40.0, 0.0, "send=base;everyTicks=3;size=40"),
                (4, 200.0, 0.0, "send=broadcast;everyTicks=2;size=20"),
            ]
        ),
        probe().display(),
        sb.dir.join("log-9.jsonl").display()
    );
    let mission = sb.mission("ld.ini", &text);
    assert_success(&sb.run(&mission, "a", "lda", 120));
    let summary = sb.summary("a");
    let mut totals = std::collections::BTreeMap::new();
    let agents: Vec<&Value> = summary["agents"]
        .as_array()
        .unwrap()
        .iter()
        .chain(std::iter::once(&summary["base_station"]))
        .collect();
    for a in &agents {
        let (all, ch) = (&a["radio"], &a["radio_channels"]);
        for name in PER_RECEIVER {
            // Each channel's counters add up to the agent's.
            assert_eq!(
                n(&ch["short_range"], name) + n(&ch["long_range"], name),
                n(all, name),
                "agent {}: {name}",
                a["id"]
            );
            *totals.entry(name).or_insert(0) += n(all, name);
        }
        assert_eq!(
            n(&ch["short_range"], "sent") + n(&ch["long_range"], "sent"),
            n(all, "sent")
        );
    }
    let t = &summary["radio_totals"];
    for name in PER_RECEIVER {
        assert_eq!(totals[name], n(t, name), "{name}");
    }
    // The load shows every cause a busy short range has, and the far probe's sensitivity.
    for name in [
        "lost_below_sensitivity",
        "lost_collided",
        "lost_channel_access",
    ] {
        assert!(n(t, name) > 0, "no {name}: {t}");
    }
    assert!(n(t, "delivered") > 1000, "{t}");
    assert_eq!(n(t, "delivered"), n(t, "received"));
    // The traffic file carries the causes, and its last row is the totals.
    let traffic = std::fs::read_to_string(sb.out("a").join("radio_traffic.csv")).unwrap();
    let header: Vec<&str> = traffic.lines().next().unwrap().split(',').collect();
    assert_eq!(
        &header[11..],
        [
            "lost_below_sensitivity",
            "lost_blocked",
            "lost_faded",
            "lost_collided",
            "lost_queue_overflow",
            "lost_channel_access"
        ]
    );
    let last: Vec<&str> = traffic.lines().last().unwrap().split(',').collect();
    for (column, value) in header.iter().zip(&last).skip(1) {
        assert_eq!(value.parse::<u64>().unwrap(), n(t, column), "{column}");
    }
    // Latency: the fixed 4 ticks, plus backoff and airtime (a 77-byte frame at 250 kbit/s
    // takes 2.5 ms): never less, often more.
    let got = received(&sb, 2);
    assert!(
        got.iter().all(|(tick, sent, _)| tick - sent >= 5),
        "{got:?}"
    );
    assert!(got.iter().any(|(tick, sent, _)| tick - sent >= 6));
    // The same mission and seed: the same bytes.
    assert_success(&sb.run(&mission, "b", "ldb", 120));
    assert_identical_results(&sb.out("a"), &sb.out("b"), &RUN_FILES);
    sb.assert_nothing_left();
}

#[test]
fn a_wall_blocks_the_link_through_it_and_not_the_one_past_its_end() {
    let sb = Sandbox::new("wall");
    let wall = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/wall.obj");
    // The wall lies along x from -10 to 10 at y = 0, 6 m tall. Probes on the ground: 4 at
    // (0.5, -10) sends to 2 at (0, 10), through it (20 m); 1 at (-0.5, -10) sends to 3 at
    // (30, 10), past its end (the link crosses y = 0 at x = 15; 36 m); every 10 ticks, 4 in
    // the first half of the run and 1 in the second, so that their frames never meet.
    let text = format!(
        "[Global]\nduration=1\n{}\n[Obstacles]\nsize=1\n1\\model={}\n1\\position=@Point(0 0)\n\
         [Radio]\npropagation=logDistance\nshortShadowing=0\nshortBlockedLoss=40\n",
        probes(
            &sb,
            &[
                (1, -0.5, -10.0, "send=to:3;everyTicks=10;startTick=200"),
                (2, 0.0, 10.0, ""),
                (3, 30.0, 10.0, ""),
                (4, 0.5, -10.0, "send=to:2;everyTicks=10;stopTick=200"),
            ]
        ),
        wall.display()
    );
    let mission = sb.mission("w.ini", &text);
    assert_success(&sb.run(&mission, "w", "wall", 60));
    let summary = sb.summary("w");
    // 200 ticks each, a frame every 10: 20 frames each.
    let through = &agent(&summary, 4)["radio"];
    let past = &agent(&summary, 1)["radio"];
    assert_eq!(
        (
            n(through, "sent"),
            n(through, "lost_blocked"),
            n(through, "delivered")
        ),
        (20, 20, 0),
        "{through}"
    );
    assert_eq!(
        (
            n(past, "sent"),
            n(past, "delivered"),
            n(past, "lost_blocked")
        ),
        (20, 20, 0),
        "{past}"
    );
    assert!(received(&sb, 2).is_empty());
    assert_eq!(received(&sb, 3).len(), 20);
    sb.assert_nothing_left();
}

#[test]
fn the_swarm_metrics_of_a_line_of_three_are_those_of_a_path() {
    let sb = Sandbox::new("swarm");
    // Three UAVs hover 2 m apart in a line (x = 0, 2, 4); the disk reaches 2.5 m: the
    // graph is the path 1 – 2 – 3, λ2 = 2(1 − cos(π/3)) = 1, two pairs within 3 m.
    let mission = sb.mission(
        "s.ini",
        &hover_mission(
            3,
            2.0,
            3.0,
            "swarmMetrics=true\nsafetyDistance=3\nshortRange=2.5",
        ),
    );
    assert_success(&sb.run(&mission, "a", "swa", 60));
    let dir = sb.out("a");
    let csv = std::fs::read_to_string(dir.join("swarm.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some(
            "time_s,uavs,order,min_distance_m,pairs_within_safety,largest_group,union,algebraic_connectivity,mean_neighbours"
        )
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // A row every sample (0.1 s) from 0 to 3 s.
    assert_eq!(rows.len(), 31);
    let last = rows.last().unwrap();
    assert_eq!(last[0], "3.0000");
    assert_eq!(&last[1..2], ["3"]);
    let min_distance: f64 = last[3].parse().unwrap();
    assert!((min_distance - 2.0).abs() < 0.05, "{last:?}");
    assert_eq!(&last[4..], ["2", "3", "1.000000", "1.000000", "1.333333"]);
    let s = &sad(&sb.summary("a"));
    assert_eq!(s["samples"], 31);
    assert_eq!(s["min_union"], 1.0);
    assert!((s["mean_algebraic_connectivity"].as_f64().unwrap() - 1.0).abs() < 1e-6);
    assert_eq!(s["max_pairs_within_safety"], 2);
    assert!(dir.join("swarm.png").is_file());
    // A disk mission's radio results are what they always were.
    let summary = sb.summary("a");
    assert!(summary["radio_channel_totals"].is_null());
    assert!(summary["agents"][0]["radio_channels"].is_null());
    let traffic = std::fs::read_to_string(dir.join("radio_traffic.csv")).unwrap();
    assert!(traffic.starts_with(
        "time_s,sent,delivered,lost_out_of_range,lost_loss_draw,lost_receiver_dead,refused_over_size,refused_over_rate,rejected_malformed_uplink,received,received_malformed\n"
    ));
    // Out of each other's reach: three groups of one, no links.
    let apart = sb.mission(
        "t.ini",
        &hover_mission(3, 2.0, 1.0, "swarmMetrics=true\nshortRange=1"),
    );
    assert_success(&sb.run(&apart, "b", "swb", 60));
    let s = sad(&sb.summary("b"));
    assert!(
        (s["mean_union"].as_f64().unwrap() - 1.0 / 3.0).abs() < 1e-6,
        "{s}"
    );
    assert_eq!(s["min_algebraic_connectivity"], 0.0);
    assert_eq!(s["mean_neighbours"], 0.0);
    // Reruns are byte-identical, the metrics' files too.
    assert_success(&sb.run(&mission, "c", "swc", 60));
    let mut files: Vec<&str> = RUN_FILES.to_vec();
    files.extend(["swarm.csv", "swarm.png"]);
    files.sort();
    assert_identical_results(&dir, &sb.out("c"), &files);
    sb.assert_nothing_left();
}

/// The `swarm` object of a summary.
fn sad(summary: &Value) -> Value {
    summary["swarm"].clone()
}
