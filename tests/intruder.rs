//! An agent is who it says it is: commands in another slot's name, or in the name of a slot
//! the run does not have, are dropped and counted; an agent whose command breaks the
//! mission's frame limits or disagrees with its own header is killed (`crashed`, cause
//! `protocol`) and the radio never sees its frames. The misbehaving agent is
//! `examples/intruder`, a user executable on protocol's raw types.

mod common;

use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn intruder() -> PathBuf {
    let exe = Path::new(env!("CARGO_BIN_EXE_uavsim")).with_file_name("intruder");
    assert!(
        exe.exists(),
        "{} is missing: build the workspace (cargo test --workspace --release)",
        exe.display()
    );
    exe
}

/// Three hovering UAVs (ids 1 to 3, slots 0 to 2) and one intruder per entry of `attacks`
/// (ids 11, 12, ..., on the ground 10 m away and 3 m apart), for 1 s.
fn mission(sb: &Sandbox, attacks: &[&str]) -> String {
    let mut text = hover_mission(3, 1.0, 1.0, "");
    text = text.replace("size=3", &format!("size={}", 3 + attacks.len()));
    for (k, keys) in attacks.iter().enumerate() {
        let n = 4 + k;
        let id = 11 + k;
        text += &format!(
            "{n}\\agentId={id}\n{n}\\initialPos=@Point({} 10)\n{n}\\behaviour={}\n{n}\\log={}\n",
            3 * k,
            intruder().display(),
            sb.dir.join(format!("intruder-{id}.jsonl")).display()
        );
        for kv in keys.split(';').filter(|kv| !kv.is_empty()) {
            text += &format!("{n}\\{kv}\n");
        }
    }
    text
}

/// The rows of `trajectories.csv` of the agents `ids`.
fn rows_of(dir: &Path, ids: &[u32]) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("trajectories.csv")).unwrap();
    text.lines()
        .skip(1)
        .filter(|l| {
            let id: u32 = l.split(',').nth(1).unwrap().parse().unwrap();
            ids.contains(&id)
        })
        .map(str::to_string)
        .collect()
}

/// `summary` without the foreign counts and the mission file's name.
fn without_foreign_counts(mut summary: Value) -> Value {
    let top = summary.as_object_mut().unwrap();
    top.remove("foreign_commands");
    top.remove("mission");
    for a in summary["agents"].as_array_mut().unwrap() {
        a.as_object_mut().unwrap().remove("foreign_commands");
    }
    summary
}

#[test]
fn commands_in_another_slots_name_are_dropped_and_counted() {
    let sb = Sandbox::new("foreign");
    let honest = sb.mission("honest.ini", &mission(&sb, &["attack=none"]));
    // Ticks 20 to 219: 200 commands claiming slot 0 with full throttle, 200 claiming slot
    // 4294967295, and one more `ready` for slot 0 at start-up.
    let foreign = sb.mission(
        "foreign.ini",
        &mission(&sb, &["attack=foreign;victim=0;fromTick=20;toTick=220"]),
    );
    assert_success(&sb.run(&honest, "honest", "honest", 60));
    assert_success(&sb.run(&foreign, "foreign", "foreign", 60));
    sb.assert_nothing_left();

    let (a, b) = (sb.out("honest"), sb.out("foreign"));
    let hovering = rows_of(&a, &[1, 2, 3]);
    assert_eq!(hovering.len(), 3 * 11, "a row every 0.1 s for 1 s");
    assert_eq!(rows_of(&b, &[1, 2, 3]), hovering);
    // The intruder's own commands are the same in both runs: so is everything it flew.
    assert_eq!(
        std::fs::read(a.join("trajectories.csv")).unwrap(),
        std::fs::read(b.join("trajectories.csv")).unwrap()
    );

    let (plain, attacked) = (sb.summary("honest"), sb.summary("foreign"));
    assert_eq!(attacked["end"], "completed");
    assert_eq!(attacked["agents_alive"], 4);
    assert_eq!(agent(&attacked, 1)["foreign_commands"], 201);
    assert_eq!(
        attacked["foreign_commands"], 401,
        "the victim's and slot 4294967295's"
    );
    for id in [2, 3, 11] {
        assert!(agent(&attacked, id).get("foreign_commands").is_none());
    }
    // A run without foreign commands writes no count at all.
    assert!(plain.get("foreign_commands").is_none());
    assert!(agent(&plain, 1).get("foreign_commands").is_none());
    assert_eq!(
        without_foreign_counts(attacked),
        without_foreign_counts(plain)
    );

    // Every agent of the group holds its publisher: there is no place for another.
    let log = std::fs::read_to_string(sb.dir.join("intruder-11.jsonl")).unwrap();
    let line: Value = serde_json::from_str(log.lines().next().unwrap()).unwrap();
    assert_eq!(line["second_publisher"], "refused", "{line}");
}

#[test]
fn an_agent_that_breaks_the_protocol_is_killed_and_the_radio_never_sees_it() {
    let sb = Sandbox::new("protocol");
    // (attack, the detail the world gives); each strikes at its own tick.
    let cases = [
        (
            "frames_max",
            "sent 4294967295 frames in tick 10; the mission allows 4 a tick",
        ),
        (
            "over_rate",
            "sent 5 frames in tick 11; the mission allows 4 a tick",
        ),
        (
            "oversize",
            "sent a frame of 257 bytes in tick 12; the mission allows 256 a frame",
        ),
        (
            "short_payload",
            "announced 3 frames in tick 13 in 24 bytes, which hold at most 1",
        ),
        (
            "trailing",
            "sent an uplink in tick 14 whose 48 bytes are not its 1 frames: \
             invalid trailing bytes after the last frame",
        ),
        (
            "unflagged",
            "sent 24 bytes of frames in tick 15 without the uplink flag",
        ),
    ];
    let attacks: Vec<String> = cases
        .iter()
        .enumerate()
        .map(|(k, (attack, _))| format!("attack={attack};fromTick={}", 10 + k))
        .collect();
    let attacks: Vec<&str> = attacks.iter().map(String::as_str).collect();
    let path = sb.mission("broken.ini", &mission(&sb, &attacks));
    assert_success(&sb.run(&path, "r", "broken", 60));
    sb.assert_nothing_left();

    let summary = sb.summary("r");
    assert_eq!(summary["end"], "completed");
    assert_eq!(summary["agents_alive"], 3, "{summary}");
    for (k, (attack, detail)) in cases.iter().enumerate() {
        let a = agent(&summary, 11 + k as u64);
        assert_eq!(a["status"], "crashed", "{attack}: {a}");
        assert_eq!(a["cause"], "protocol", "{attack}: {a}");
        assert_eq!(a["cause_detail"], *detail, "{attack}");
        assert_eq!(a["death_tick"], 10 + k as u64, "{attack}");
        // Nothing it sent reached the radio, not even as a malformed uplink.
        assert_eq!(a["radio"]["sent"], 0, "{attack}");
        assert_eq!(a["radio"]["rejected_malformed_uplink"], 0, "{attack}");
    }
    for id in 1..=3 {
        assert_eq!(agent(&summary, id)["status"], "alive");
    }
    assert_eq!(summary["radio_totals"]["rejected_malformed_uplink"], 0);
    assert!(summary.get("foreign_commands").is_none());
}

/// An agent that allocates past `[Global] agentMemoryLimit` (RLIMIT_DATA) ends `crashed`
/// with cause `memory`, its detail naming the limit, soon after it starts to allocate; the
/// hovering UAVs fly on exactly as beside an agent that allocates nothing.
#[test]
fn an_agent_over_its_memory_limit_is_crashed_of_memory_and_the_others_fly_on() {
    let sb = Sandbox::new("intruder-memory");
    let limit = "agentMemoryLimit=64\n";
    let honest = sb.mission(
        "honest.ini",
        &mission(&sb, &[""]).replacen("[Behaviour]", &format!("{limit}[Behaviour]"), 1),
    );
    let hog = sb.mission(
        "hog.ini",
        &mission(&sb, &["attack=hog;fromTick=40"]).replacen(
            "[Behaviour]",
            &format!("{limit}[Behaviour]"),
            1,
        ),
    );
    assert_success(&sb.run(&honest, "honest", "mem-honest", 60));
    let out = sb.run(&hog, "hog", "mem-hog", 60);
    assert_success(&out);
    let summary = sb.summary("hog");
    let a = agent(&summary, 11);
    assert_eq!(
        (a["status"].as_str(), a["cause"].as_str()),
        (Some("crashed"), Some("memory")),
        "{a}"
    );
    let detail = a["cause_detail"].as_str().unwrap();
    assert!(
        detail.contains("memory limit of 64 MiB ([Global] agentMemoryLimit)"),
        "{detail}"
    );
    // 16 MiB a tick from tick 40: over 64 MiB within a few ticks.
    let tick = a["death_tick"].as_u64().unwrap();
    assert!((40..60).contains(&tick), "died at tick {tick}");
    for id in 1..=3 {
        assert_eq!(agent(&summary, id)["status"], "alive");
    }
    assert_eq!(
        rows_of(&sb.out("hog"), &[1, 2, 3]),
        rows_of(&sb.out("honest"), &[1, 2, 3])
    );
    sb.assert_nothing_left();
}
