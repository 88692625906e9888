//! Results are written as the run flies: a world SIGKILLed mid-run leaves `trajectories.csv`
//! and `radio_traffic.csv` with every row up to its last flush, whole and the same as a
//! finished run's, and its agents still leave nothing in /dev/shm.

mod common;

use common::*;
use std::time::{Duration, Instant};
use world_proc::results::{FLUSH_INTERVAL_S, TRAJECTORY_HEADER};

/// Rows of `text` after the header, as (time, id); panics on a row that is not whole.
fn whole_rows(text: &str) -> Vec<(f64, u32)> {
    let header = TRAJECTORY_HEADER.trim_end();
    let columns = header.split(',').count();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(header));
    lines
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            assert_eq!(f.len(), columns, "a cut row: {line:?}");
            for (i, v) in f.iter().enumerate() {
                // Every column but the status is a number.
                if i != 2 {
                    assert!(v.parse::<f64>().is_ok(), "column {i} of {line:?}");
                }
            }
            assert_eq!(f[2], "alive", "{line:?}");
            (f[0].parse().unwrap(), f[1].parse().unwrap())
        })
        .collect()
}

/// The time of the last row of `path` when it ends with a whole row.
fn last_row_time(path: &std::path::Path) -> Option<f64> {
    let text = std::fs::read_to_string(path).ok()?;
    let last = text.strip_suffix('\n')?.lines().last()?;
    last.split(',').next()?.parse().ok()
}

#[test]
fn a_killed_world_leaves_every_row_up_to_its_last_flush() {
    let sb = Sandbox::new("stream-kill");
    let uavs = 3;
    let mission = sb.mission("h.ini", &hover_mission(uavs, 1.0, 30.0, ""));
    // The same mission flown to its end: the killed run's file must be the start of its file.
    assert_success(&sb.run(&mission, "full", "stream-full", 120));
    let finished = |name: &str| std::fs::read_to_string(sb.out("full").join(name)).unwrap();

    let mut run = sb.spawn_run(&mission, "killed", "stream-kill", &["--pace", "1"]);
    let csv = sb.out("killed").join("trajectories.csv");
    // Paced at real time, the first flush comes after FLUSH_INTERVAL_S of wall time or so.
    let deadline = Instant::now() + Duration::from_secs(60);
    while last_row_time(&csv).is_none_or(|t| t < FLUSH_INTERVAL_S) {
        assert!(Instant::now() < deadline, "no flush within 60 s");
        assert!(run.try_wait().unwrap().is_none(), "the run ended early");
        std::thread::sleep(Duration::from_millis(50));
    }
    // `uavsim run` became the world: its pid is the world's.
    signal(run.id(), libc::SIGKILL);
    run.wait().unwrap();

    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.ends_with('\n'), "the file ends in the middle of a row");
    let rows = whole_rows(&text);
    let last = rows.last().unwrap().0;
    assert!(
        last >= FLUSH_INTERVAL_S,
        "rows up to the first flush: {last} s"
    );
    assert!(last < 30.0, "the run was killed before its end");
    // Times never go back, and every time written has the row of every UAV: flushes fall
    // between ticks.
    assert!(rows.windows(2).all(|w| w[0].0 <= w[1].0));
    for chunk in rows.chunks(uavs) {
        let ids: Vec<u32> = chunk.iter().map(|r| r.1).collect();
        assert_eq!(ids, (1..=uavs as u32).collect::<Vec<_>>());
        assert!(chunk.iter().all(|r| r.0 == chunk[0].0));
    }
    assert!(
        finished("trajectories.csv").starts_with(&text),
        "the killed run's trajectory rows differ from the finished run's"
    );
    // The radio's file is flushed on its own rows: whole rows, the finished run's.
    let traffic = std::fs::read_to_string(sb.out("killed").join("radio_traffic.csv")).unwrap();
    assert!(traffic.ends_with('\n'));
    assert!(finished("radio_traffic.csv").starts_with(&traffic));
    // Nothing but the streamed files: no summary (the world never finished), no spool.
    assert_eq!(
        names_in(&sb.out("killed")),
        ["radio_traffic.csv", "trajectories.csv"]
    );

    // The orphaned agents remove what the dead world left, then exit.
    let killed = Instant::now();
    while !(sb.shm_leftovers().is_empty() && processes_with(&["--run stream-kill "]).is_empty()) {
        assert!(
            killed.elapsed() < Duration::from_secs(10),
            "agents or shared memory outlived the world by 10 s: {:?}",
            sb.shm_leftovers()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    sb.assert_nothing_left();
}
