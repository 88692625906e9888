//! `uavsim sweep` end to end with real runs: the table against each run's own results, a
//! run against the same `uavsim run`, a sweep killed mid-way and started again, refused
//! arguments and combinations, and a run that fails.

mod common;

use common::*;
use std::os::unix::fs::MetadataExt as _;
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

/// `uavsim sweep FILE ARGS --out DIR` in the sandbox.
fn sweep(sb: &Sandbox, mission: &Path, out: &str, args: &[&str]) -> Running {
    let child = sb
        .uavsim()
        .arg("sweep")
        .arg(mission)
        .args(args)
        .arg("--out")
        .arg(sb.out(out))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    Running::new(child)
}

fn csv(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

fn column(table: &[Vec<String>], name: &str) -> usize {
    table[0]
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", table[0]))
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The finished run folders of a sweep.
fn finished_runs(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let Ok(combinations) = std::fs::read_dir(dir.join("runs")) else {
        return found;
    };
    for c in combinations.flatten() {
        for run in std::fs::read_dir(c.path()).unwrap().flatten() {
            let name = run.file_name().to_string_lossy().into_owned();
            if !name.contains(".partial-") && run.path().join("summary.json").is_file() {
                found.push(run.path());
            }
        }
    }
    found.sort();
    found
}

#[test]
fn a_sweep_runs_every_combination_and_seed_and_its_table_matches_each_run() {
    let sb = Sandbox::new("sweep");
    let mission = sb.mission("hover.ini", &hover_mission(2, 1.0, 6.0, ""));
    let out = wait_output(
        sweep(
            &sb,
            &mission,
            "s",
            &["--seeds", "1..2", "--set", "Behaviour.altitude=1,2"],
        ),
        120,
    );
    assert_success(&out);
    let dir = sb.out("s");
    let table = csv(&dir.join("sweep.csv"));
    assert_eq!(table.len(), 1 + 4, "{table:?}");
    assert_eq!(&table[0][..4], ["altitude", "seed", "end", "failure"]);
    assert_eq!(table[0].last().map(String::as_str), Some("wall_s"));
    let expected = [("1", "1"), ("1", "2"), ("2", "1"), ("2", "2")];
    let (alive, sim_time, closest) = (
        column(&table, "alive"),
        column(&table, "sim_time_s"),
        column(&table, "closest_approach_m"),
    );
    for (row, (altitude, seed)) in table[1..].iter().zip(expected) {
        assert_eq!((row[0].as_str(), row[1].as_str()), (altitude, seed));
        assert_eq!(row[2], "completed");
        let run = dir.join(format!("runs/altitude={altitude}/seed-{seed}"));
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["seed"].to_string(), seed);
        assert_eq!(row[alive], summary["agents_alive"].to_string());
        assert_eq!(row[sim_time], summary["sim_time_s"].to_string());
        assert_eq!(
            row[closest],
            summary["closest_approach"]["distance_m"].to_string()
        );
        // The run hovered at its combination's altitude.
        let last = trajectory(&run).last().cloned().unwrap();
        assert!(
            (last.5 - altitude.parse::<f64>().unwrap()).abs() < 0.05,
            "{last:?}"
        );
    }
    // The statistics of a combination: two completed runs each.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let first = &summary["combinations"][0];
    assert_eq!(first["values"]["Behaviour.altitude"], "1");
    assert_eq!(
        (first["runs"].as_u64(), first["completed"].as_u64()),
        (Some(2), Some(2))
    );
    let stats = csv(&dir.join("summary.csv"));
    assert!(
        stats
            .iter()
            .any(|r| r[..6] == ["2", "2", "2", "0", "alive", "2"]),
        "{stats:?}"
    );
    assert!(dir.join("plots/altitude.png").is_file());
    assert!(dir.join("plots/boxplot.png").is_file());

    // A run of the sweep is the same as the same `uavsim run`.
    let alone = sb
        .uavsim()
        .arg("run")
        .arg(&mission)
        .args(["--set", "Behaviour.altitude=2", "--seed", "2", "--quiet"])
        .arg("--out")
        .arg(sb.out("alone"))
        .output()
        .unwrap();
    assert_success(&alone);
    assert_identical_results(
        &dir.join("runs/altitude=2/seed-2"),
        &sb.out("alone"),
        &RUN_FILES,
    );
    sb.assert_nothing_left();
}

#[test]
fn a_killed_sweep_started_again_runs_only_what_is_missing() {
    let sb = Sandbox::new("sweep-resume");
    // Runs of a second or so each, one at a time.
    let mission = sb.mission("hover.ini", &hover_mission(2, 1.0, 40.0, ""));
    let args = ["--seeds", "1..3", "--set", "Behaviour.altitude=1"];
    let mut first = sweep(&sb, &mission, "s", &args);
    let dir = sb.out("s");
    let deadline = Instant::now() + Duration::from_secs(60);
    while finished_runs(&dir).is_empty() {
        assert!(Instant::now() < deadline, "no run finished");
        assert!(first.try_wait().unwrap().is_none(), "the sweep ended early");
        std::thread::sleep(Duration::from_millis(10));
    }
    let sweep_pid = first.id();
    signal(sweep_pid, libc::SIGKILL);
    let _ = first.wait();
    // Its run in flight follows it (SIGTERM from the kernel) within 2 s.
    let name = format!("sweep-{sweep_pid}-");
    let deadline = Instant::now() + Duration::from_secs(2);
    while !processes_with(&[&name]).is_empty() {
        assert!(
            Instant::now() < deadline,
            "runs left behind: {:?}",
            processes_with(&[&name])
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    sb.assert_nothing_left();
    let kept = finished_runs(&dir);
    assert!(!kept.is_empty() && kept.len() < 3, "{kept:?}");
    let before: Vec<(u64, i64, i64)> = kept
        .iter()
        .map(|run| {
            let m = std::fs::metadata(run.join("summary.json")).unwrap();
            (m.ino(), m.mtime(), m.mtime_nsec())
        })
        .collect();

    let again = wait_output(sweep(&sb, &mission, "s", &args), 120);
    assert_success(&again);
    assert!(
        stderr(&again).contains(&format!(
            "{} done before, {} to run",
            kept.len(),
            3 - kept.len()
        )),
        "{}",
        stderr(&again)
    );
    for (run, was) in kept.iter().zip(before) {
        let m = std::fs::metadata(run.join("summary.json")).unwrap();
        assert_eq!(
            (m.ino(), m.mtime(), m.mtime_nsec()),
            was,
            "{} was touched",
            run.display()
        );
    }
    assert_eq!(finished_runs(&dir).len(), 3);
    assert_eq!(csv(&dir.join("sweep.csv")).len(), 1 + 3);
    // No leftovers of the killed run.
    let partials: Vec<_> = std::fs::read_dir(dir.join("runs/altitude=1"))
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".partial-"))
        .collect();
    assert!(partials.is_empty(), "{partials:?}");
    // And once more: nothing to run.
    let third = wait_output(sweep(&sb, &mission, "s", &args), 60);
    assert_success(&third);
    assert!(
        stderr(&third).contains("3 done before, 0 to run"),
        "{}",
        stderr(&third)
    );
    sb.assert_nothing_left();
}

#[test]
fn bad_arguments_and_invalid_combinations_are_refused_before_anything_runs() {
    let sb = Sandbox::new("sweep-bad");
    let mission = sb.mission("hover.ini", &hover_mission(2, 1.0, 2.0, ""));
    let waits = sb.mission("waits.ini", &hover_mission(1, 1.0, 2.0, "autoStart=false"));
    let cases: [(&Path, &[&str], &str); 10] = [
        (
            &mission,
            &["--set", "Global.longLoss"],
            "expected SECTION.KEY=VALUE (no '=')",
        ),
        (&mission, &["--set", "longLoss=0.1"], "no '.'"),
        (
            &mission,
            &["--set", "Global.longLoss=0,,1"],
            "the value is empty",
        ),
        (
            &mission,
            &["--set", "Global.longLoss=0,0"],
            "the value '0' is given twice",
        ),
        (
            &mission,
            &["--set", "Global.longLoss=0,0.5,2"],
            "combination longLoss=2: ",
        ),
        (
            &mission,
            &["--set", "Global.longLoss=0", "--set", "Global.shortLos=1"],
            "combination longLoss=0, shortLos=1: ",
        ),
        (
            &mission,
            &["--seeds", "5..1"],
            "--seeds '5..1': 5 is above 1",
        ),
        (
            &mission,
            &["--jobs", "0"],
            "--jobs 0: expected from 1 to 64",
        ),
        (
            &mission,
            &["--set", "Global.seed=1,2"],
            "the seed is swept with --seeds",
        ),
        (&waits, &[], "autoStart=false"),
    ];
    for (i, (file, args, message)) in cases.iter().enumerate() {
        let out_name = format!("bad{i}");
        let out = wait_output(sweep(&sb, file, &out_name, args), 30);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(message), "{args:?}: {}", stderr(&out));
        assert!(!sb.out(&out_name).exists(), "{args:?} created its folder");
    }
    // A folder holding a sweep of another mission is not mixed into.
    let out = wait_output(sweep(&sb, &mission, "s", &["--duration", "0.5"]), 60);
    assert_success(&out);
    let other = wait_output(sweep(&sb, &mission, "s", &["--duration", "1"]), 60);
    assert_eq!(other.status.code(), Some(2), "{}", stderr(&other));
    assert!(
        stderr(&other).contains("holds a sweep of another --duration"),
        "{}",
        stderr(&other)
    );
    sb.assert_nothing_left();
}

#[test]
fn a_run_that_fails_is_a_row_with_its_failure_and_the_sweep_goes_on() {
    let sb = Sandbox::new("sweep-fail");
    let mission = sb.mission("hover.ini", &hover_mission(2, 1.0, 1.0, ""));
    // A start-up timeout of 0.1 ms: the radio cannot connect in it, and the run fails.
    let out = wait_output(
        sweep(
            &sb,
            &mission,
            "s",
            &["--set", "Global.startupTimeout=0.0001,30"],
        ),
        120,
    );
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let table = csv(&sb.out("s").join("sweep.csv"));
    assert_eq!(table.len(), 3, "{table:?}");
    let (end, failure) = (column(&table, "end"), column(&table, "failure"));
    assert_eq!(table[1][0], "0.0001");
    assert_eq!(table[1][end], "failed");
    assert!(
        table[1][failure].contains("start-up timeout"),
        "{:?}",
        table[1]
    );
    assert_eq!(table[2][end], "completed");
    assert_eq!(table[2][failure], "");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sb.out("s").join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["combinations"][0]["failed"], 1);
    assert_eq!(summary["combinations"][1]["completed"], 1);
    sb.assert_nothing_left();
}

#[test]
fn an_interrupted_sweep_stops_its_run_and_writes_the_table_of_what_is_done() {
    let sb = Sandbox::new("sweep-int");
    let mission = sb.mission("hover.ini", &hover_mission(2, 1.0, 40.0, ""));
    let run = sweep(&sb, &mission, "s", &["--seeds", "1..4"]);
    let dir = sb.out("s");
    let deadline = Instant::now() + Duration::from_secs(60);
    while finished_runs(&dir).is_empty() {
        assert!(Instant::now() < deadline, "no run finished");
        std::thread::sleep(Duration::from_millis(10));
    }
    let sweep_pid = run.id();
    signal(sweep_pid, libc::SIGINT);
    let started = Instant::now();
    let out = wait_output(run, 10);
    assert!(
        started.elapsed() < Duration::from_secs(3),
        "{:?}",
        started.elapsed()
    );
    assert_eq!(out.status.code(), Some(130), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("interrupted; the same command runs the"),
        "{}",
        stderr(&out)
    );
    let done = finished_runs(&dir).len();
    assert!(done < 4);
    // The table holds the finished runs only; the interrupted one left nothing.
    assert_eq!(csv(&dir.join("sweep.csv")).len(), 1 + done);
    assert!(processes_with(&[&format!("sweep-{sweep_pid}-")]).is_empty());
    sb.assert_nothing_left();
}
