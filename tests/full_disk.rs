//! A results folder that fills up mid-run: warned of before the first tick, the first failed
//! write ends the run at once,
//! every file ends at its last complete row (the start of what a run with room writes), no
//! summary claims anything, the exit code is 1 and the cause is named once; nothing of the
//! run is left in /dev/shm or in the process table.
//!
//! The full disk is a small tmpfs the test mounts, which needs root: elsewhere the test is
//! skipped and named (tests/optional), and CI, which runs as root, makes it mandatory.

mod common;
mod optional;

use common::*;
use optional::{Need, Test, Tmpfs};
use std::time::Duration;
use world_proc::results::TRAJECTORY_HEADER;

/// Room for the results: well under what the mission writes (some 350 KB of rows).
const ROOM_BYTES: usize = 96 * 1024;

/// Four UAVs hovering for two minutes, one row each every sample.
const UAVS: usize = 4;
const DURATION_S: f64 = 120.0;

fn a_full_disk_ends_the_run_at_its_first_failed_write() {
    let sb = Sandbox::new("full-disk");
    let mission = sb.mission("h.ini", &hover_mission(UAVS, 1.0, DURATION_S, ""));
    // The same mission with room: what the full disk's files must be the start of.
    let room = sb.run(&mission, "room", "full-disk-room", 120);
    assert_success(&room);
    let warned = String::from_utf8_lossy(&room.stderr);
    assert!(!warned.contains("will take about"), "{warned}");
    let with_room = |name: &str| std::fs::read(sb.out("room").join(name)).unwrap();
    assert!(with_room("trajectories.csv").len() > 3 * ROOM_BYTES);

    let disk = Tmpfs::mount(&sb.out("full"), ROOM_BYTES).unwrap();
    let out = sb.run(&mission, "full", "full-disk", 120);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(exit_code(out.status), Some(1), "stderr: {stderr}");

    // Warned before the first tick, with the estimate and the room.
    assert!(
        stderr.contains("uavsim: warning: the results will take about"),
        "{stderr}"
    );
    // The cause, once, with the file and the tick the run stopped at.
    let cause = "No space left on device (os error 28)";
    assert_eq!(stderr.matches(cause).count(), 1, "stderr: {stderr}");
    let line = stderr
        .lines()
        .find(|l| l.contains(cause))
        .expect("the cause is printed");
    assert!(line.starts_with("uavsim: error: cannot write "), "{line}");
    assert!(line.contains(&disk.dir.display().to_string()), "{line}");
    let tick: u64 = line
        .split("the run stopped at tick ")
        .nth(1)
        .and_then(|rest| rest.split(',').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no tick in {line}"));
    // At once: long before the end (the files hold under a third of the run).
    assert!(
        tick < model::ticks_in(DURATION_S) / 2,
        "stopped at tick {tick}"
    );

    // Only the streamed files, each the start of the run with room, ending between rows.
    let names = names_in(&disk.dir);
    assert_eq!(names, ["radio_traffic.csv", "trajectories.csv"]);
    let stop_time = format!("{:.4},", model::sim_time_s(tick));
    for name in &names {
        let text = std::fs::read_to_string(disk.dir.join(name)).unwrap();
        assert!(text.ends_with('\n'), "{name} ends inside a row");
        // The rows of the aborted last state, at the tick the run stopped, may follow where
        // the file still took them (as an interrupted run's do).
        let lines: Vec<&str> = text.lines().collect();
        let before_stop = lines
            .iter()
            .take_while(|l| !l.starts_with(&stop_time))
            .count();
        assert!(
            lines[before_stop..]
                .iter()
                .all(|l| l.starts_with(&stop_time)),
            "{name}: rows after the stop: {:?}",
            &lines[before_stop..]
        );
        let prefix: String = lines[..before_stop]
            .iter()
            .map(|l| format!("{l}\n"))
            .collect();
        assert!(
            with_room(name).starts_with(prefix.as_bytes()),
            "{name} is not the start of the run with room"
        );
    }
    let rows = std::fs::read_to_string(disk.dir.join("trajectories.csv")).unwrap();
    assert!(rows.starts_with(TRAJECTORY_HEADER));
    assert!(rows.lines().count() > 1 + UAVS, "some rows were written");

    // Nothing of the run is left.
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    while !processes_with(&["--run full-disk "]).is_empty() {
        assert!(
            std::time::Instant::now() < deadline,
            "agents outlived the run"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    sb.assert_nothing_left();
    drop(disk);
}

fn main() {
    optional::main(&[Test {
        name: "a_full_disk_ends_the_run_at_its_first_failed_write",
        needs: &[Need::Tmpfs],
        run: a_full_disk_ends_the_run_at_its_first_failed_write,
    }])
}
