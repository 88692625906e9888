//! The command line: `check` prints the resolved mission; bad input is refused with the file,
//! the line and what was expected, exit code 2, and nothing started; `bench` prints its table.

mod common;

use common::*;
use std::os::unix::fs::OpenOptionsExt as _;
use std::path::Path;

fn repo(path: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

#[test]
fn check_prints_the_resolved_mission_as_json() {
    let sb = Sandbox::new("check");
    let out = sb
        .uavsim()
        .arg("check")
        .arg(repo("configs/hover.ini"))
        .output()
        .unwrap();
    assert_success(&out);
    let m: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(m["mission_type"], "uav/hover");
    assert_eq!(m["seed"], 1);
    assert_eq!(m["duration_s"], 10.0);
    let agents = m["agents"].as_array().unwrap();
    assert_eq!(agents.len(), 4);
    assert_eq!(agents[1]["id"], 2);
    assert_eq!(
        agents[1]["initial_pos_m"],
        serde_json::json!([2.0, 0.0, 0.0])
    );
    assert_eq!(agents[1]["initial_heading_deg"], 90.0);
    assert_eq!(agents[1]["behaviour"], "hover");
    assert_eq!(agents[1]["model"], "crazyflie");
    assert_eq!(agents[2]["params"]["altitude"], 1.5);
    assert!(m["areas"].as_array().unwrap().is_empty());

    let out = sb
        .uavsim()
        .arg("check")
        .arg(repo("configs/waypoints.ini"))
        .output()
        .unwrap();
    assert_success(&out);
    let m: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(m["agents"][1]["model"], "iris");
    assert_eq!(m["agents"][1]["airframe"]["mass_kg"], 1.5);
}

#[test]
fn check_prints_areas_in_the_files_units() {
    let sb = Sandbox::new("areas");
    let text = format!(
        "{}\n[AreasToExplore]\nsize=2\n1\\areaId=4\n1\\rectCenter=@Point(50 50)\n1\\rectSize=@Size(80 100)\n\
         1\\rectHeading=60\n2\\areaId=5\n2\\rectCenter=@Point(-10 0)\n2\\rectSize=@Size(5 5)\n",
        hover_mission(1, 1.0, 1.0, "")
    );
    let mission = sb.mission("a.ini", &text);
    let out = sb.uavsim().arg("check").arg(&mission).output().unwrap();
    assert_success(&out);
    let m: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        m["areas"],
        serde_json::json!([
            {"id": 4, "center_m": [50.0, 50.0], "size_m": [80.0, 100.0], "heading_deg": 60.0},
            {"id": 5, "center_m": [-10.0, 0.0], "size_m": [5.0, 5.0], "heading_deg": 0.0}
        ])
    );
}

/// Refusals by the real binary, with the real behaviour catalog.
#[test]
fn bad_missions_are_refused_with_file_line_and_exit_code_2_and_nothing_is_started() {
    let sb = Sandbox::new("bad");
    let agents = "[UavAgents]\nsize=1\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n";
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "no-section.ini",
            "[Global]\nmissionType=uav/hover\n".into(),
            "missing section [UavAgents]",
        ),
        (
            "bad-point.ini",
            "[Global]\nmissionType=uav/hover\n[UavAgents]\nsize=1\n1\\agentId=1\n1\\initialPos=@Point(0;0)\n".to_string(),
            ":6: [UavAgents] 1\\initialPos: expected @Point(x y)",
        ),
        (
            "size.ini",
            "[Global]\nmissionType=uav/hover\n[UavAgents]\nsize=3\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n".to_string(),
            ":4: [UavAgents] size=3 but entries 2, 3 are missing",
        ),
        (
            "dup.ini",
            format!(
                "[Global]\nmissionType=uav/hover\n{agents}2\\agentId=1\n2\\initialPos=@Point(1 1)\n"
            )
            .replace("size=1", "size=2"),
            ":7: [UavAgents] 2\\agentId: id 1 is already used on line 5",
        ),
        (
            "nan.ini",
            format!("[Global]\nmissionType=uav/hover\nseed=twelve\n{agents}"),
            ":3: [Global] seed: expected a whole number",
        ),
        (
            "model.ini",
            format!("[Global]\nmissionType=uav/hover\nmodel=blimp\n{agents}"),
            ":3: [Global] model: unknown model 'blimp': expected one of crazyflie, iris",
        ),
        (
            "behaviour.ini",
            format!("[Global]\nbehaviour=dance\n{agents}"),
            ":2: [Global] behaviour: unknown behaviour 'dance': expected one of hover, waypoints",
        ),
        (
            "duration.ini",
            format!("[Global]\nmissionType=uav/hover\nduration=-5\n{agents}"),
            ":3: [Global] duration: expected a positive number of seconds, found '-5'",
        ),
        (
            "param.ini",
            format!("[Global]\nmissionType=uav/hover\n{agents}1\\altitude=high\n"),
            ":7: [UavAgents] 1\\altitude: expected a positive number, found 'high'",
        ),
    ];
    for (file, text, expected) in &cases {
        let mission = sb.mission(file, text);
        for command in ["check", "run"] {
            let out = sb
                .uavsim()
                .arg(command)
                .arg(&mission)
                .arg("--help")
                .output()
                .unwrap();
            assert!(out.status.success(), "{command} --help");
            let mut c = sb.uavsim();
            c.arg(command).arg(&mission);
            if command == "run" {
                c.arg("--out").arg(sb.out("never"));
            }
            let out = c.output().unwrap();
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{command} {file}: {stderr}");
            assert!(
                stderr.contains(&format!("{}", mission.display())),
                "{command} {file}: {stderr}"
            );
            assert!(
                stderr.contains(expected),
                "{command} {file}: expected '{expected}' in: {stderr}"
            );
            assert!(
                out.stdout.is_empty(),
                "{command} {file} printed: {}",
                String::from_utf8_lossy(&out.stdout)
            );
        }
    }
    // Nothing was started: no results, nothing in shared memory.
    assert!(!sb.out("never").exists());
    sb.assert_nothing_left();
    assert!(protocol::shm::shm_files(&sb.prefix).is_empty());
    let global_mgmt = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .any(|e| e.file_name().to_string_lossy().starts_with(&sb.prefix));
    assert!(!global_mgmt, "a refused run created iceoryx2 state");
}

#[test]
fn a_missing_file_and_bad_flags_are_refused() {
    let sb = Sandbox::new("flags");
    let out = sb
        .uavsim()
        .args(["check", "/no/such.ini"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("/no/such.ini: cannot read the mission file: No such file"),
        "{stderr}"
    );

    let mission = sb.mission("h.ini", &hover_mission(1, 1.0, 1.0, ""));
    for (flags, expected) in [
        (
            vec!["--duration", "-1"],
            "--duration: expected a positive number of seconds",
        ),
        (
            vec!["--name", "bad/name"],
            "--name: invalid run name 'bad/name'",
        ),
        (vec!["--seed", "x"], "invalid value 'x' for '--seed"),
    ] {
        let out = sb
            .uavsim()
            .arg("run")
            .arg(&mission)
            .args(&flags)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{flags:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(expected), "{flags:?}: {stderr}");
    }
    sb.assert_nothing_left();
}

#[test]
fn overrides_change_duration_and_seed() {
    let sb = Sandbox::new("overrides");
    let mission = sb.mission("h.ini", &hover_mission(1, 1.0, 30.0, ""));
    let out = sb
        .uavsim()
        .arg("run")
        .arg(&mission)
        .args([
            "--duration",
            "0.5",
            "--seed",
            "77",
            "--quiet",
            "--name",
            "ovr",
        ])
        .arg("--out")
        .arg(sb.out("r"))
        .output()
        .unwrap();
    assert_success(&out);
    let s = sb.summary("r");
    assert_eq!(
        (s["ticks"].as_u64(), s["seed"].as_u64()),
        (Some(200), Some(77))
    );
    sb.assert_nothing_left();
}

/// `uavsim run` reads its mission file once: from a named pipe, which gives its bytes to
/// one reader only, the run flies with `--duration` and `--seed` applied, and the mission it
/// wrote is the one the pipe held.
#[test]
fn run_reads_its_mission_file_once() {
    let sb = Sandbox::new("read-once");
    let text = hover_mission(1, 1.0, 30.0, "");
    let fifo = sb.dir.join("once.ini");
    let path = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a NUL-terminated path that outlives the call.
    assert_eq!(unsafe { libc::mkfifo(path.as_ptr(), 0o600) }, 0);
    // One writer, once: opening blocks until uavsim opens the pipe to read it.
    let writer = {
        let (fifo, text) = (fifo.clone(), text.clone());
        std::thread::spawn(move || std::fs::write(&fifo, text).unwrap())
    };
    let run = sb.spawn_run(
        &fifo,
        "r",
        "read-once",
        &["--duration", "0.5", "--seed", "5"],
    );
    // A second read would wait for a second writer for ever.
    let out = wait_output(run, 60);
    // Had uavsim never opened the pipe, this open (which never blocks) frees the writer.
    let _unblock = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(&fifo);
    writer.join().unwrap();
    assert_success(&out);
    let s = sb.summary("r");
    assert_eq!(
        (s["ticks"].as_u64(), s["seed"].as_u64()),
        (Some(200), Some(5))
    );
    let written = std::fs::read_to_string(sb.out("r").join("mission.json")).unwrap();
    let mission: serde_json::Value = serde_json::from_str(&written).unwrap();
    assert_eq!(mission["agents"].as_array().map(Vec::len), Some(1));
    sb.assert_nothing_left();
}

#[test]
fn set_gives_mission_values_as_if_the_file_said_so() {
    let sb = Sandbox::new("set");
    let mission = sb.mission("h.ini", &hover_mission(1, 1.0, 30.0, ""));
    let out = sb
        .uavsim()
        .arg("run")
        .arg(&mission)
        .args([
            "--set",
            "Global.duration=0.25",
            "--set",
            "behaviour.ALTITUDE=3",
        ])
        .args(["--set", "Global.shortLoss=0.5", "--quiet", "--name", "setv"])
        .arg("--out")
        .arg(sb.out("r"))
        .output()
        .unwrap();
    assert_success(&out);
    assert_eq!(sb.summary("r")["ticks"], 100);
    let resolved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sb.out("r").join("mission.json")).unwrap())
            .unwrap();
    assert_eq!(
        resolved["agents"][0]["params"]["altitude"], 3.0,
        "{resolved}"
    );
    // Refused values name the file, the key's line and the --set that gave them.
    for (set, expected) in [
        (
            "Behaviour.altitude=-1",
            ":7: [Behaviour] altitude: expected",
        ),
        ("Global.nope=1", "[Global] unknown key 'nope'"),
        ("Global.duration", "expected SECTION.KEY=VALUE (no '=')"),
    ] {
        for command in ["run", "check"] {
            let out = sb
                .uavsim()
                .arg(command)
                .arg(&mission)
                .args(["--set", set])
                .output()
                .unwrap();
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(
                out.status.code(),
                Some(2),
                "{command} --set {set}: {stderr}"
            );
            assert!(stderr.contains(expected), "{command} --set {set}: {stderr}");
        }
    }
    sb.assert_nothing_left();
}

#[test]
fn bench_prints_a_row_per_swarm_size() {
    let sb = Sandbox::new("bench");
    let out = sb
        .uavsim()
        .args([
            "bench",
            "--agents",
            "1,2",
            "--radio-agents",
            "2",
            "--sensor-agents",
            "2",
            "--seconds",
            "0.5",
            "--repeat",
            "2",
        ])
        .output()
        .unwrap();
    assert_success(&out);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let header = stdout
        .lines()
        .find(|l| l.contains("floor/sim"))
        .expect(&stdout);
    for column in [
        "N",
        "futex µs",
        "data µs",
        "floor µs/t",
        "sim µs/t",
        "sim RTF",
        "floor/data",
        "physics µs",
        "world MB",
        "agent MB",
        "swarm MB",
    ] {
        assert!(header.contains(column), "{header}");
    }
    let rows: Vec<Vec<f64>> = stdout
        .lines()
        .filter_map(|l| {
            l.split_whitespace()
                .map(|w| w.parse::<f64>().ok())
                .collect::<Option<Vec<_>>>()
        })
        .filter(|r| r.len() == 12)
        .collect();
    assert_eq!(
        rows.iter().map(|r| r[0]).collect::<Vec<_>>(),
        [1.0, 2.0],
        "{stdout}"
    );
    for r in &rows {
        assert!(r[1..].iter().all(|x| *x > 0.0), "{stdout}");
    }
    assert!(stdout.contains("cores") && stdout.contains("median of 2 run(s)"));
    assert!(stdout.contains("radio share"), "{stdout}");
    // The sensors table: one row for 2 UAVs, ideal and realistic costs in wall time (then
    // physics and barrier) and in CPU time, each with the share added.
    let sensors = stdout
        .split("sensors:")
        .nth(1)
        .expect("a sensors table")
        .to_string();
    let row: Vec<f64> = sensors
        .lines()
        .find(|l| l.trim_start().starts_with("2 "))
        .expect(&sensors)
        .split_whitespace()
        .map(|w| w.trim_end_matches('%').parse::<f64>().unwrap())
        .collect();
    assert_eq!(row.len(), 11, "{sensors}");
    assert!(
        row[1..3].iter().chain(&row[4..10]).all(|x| *x > 0.0),
        "{sensors}"
    );
    // Each share from its printed costs, within what their rounding to 0.1 µs allows.
    for (ideal, realistic, share) in [(1, 2, 3), (8, 9, 10)] {
        let (ideal, realistic) = (row[ideal], row[realistic]);
        let added = 100.0 * (realistic / ideal - 1.0);
        let rounding = 100.0 * (0.05 / ideal + 0.05 * realistic / (ideal * ideal)) + 0.05;
        assert!((added - row[share]).abs() <= rounding + 1e-9, "{sensors}");
    }
    // Below it, the share by pairs of runs in turns: its mean and 95 % interval, wall time
    // and CPU time, from the two pairs of the two runs of each.
    let paired = sensors
        .lines()
        .find(|l| l.contains("the share by pairs of runs"))
        .expect(&sensors);
    assert!(paired.contains("(2 pairs)"), "{paired}");
    // Signed: mean, low and high for the tick, then for the CPU.
    let percents: Vec<f64> = paired
        .split_whitespace()
        .filter(|w| w.starts_with(['+', '-']))
        .map(|w| w.parse::<f64>().unwrap())
        .collect();
    assert_eq!(percents.len(), 6, "{paired}");
    for s in [&percents[0..3], &percents[3..6]] {
        assert!(s[1] <= s[0] && s[0] <= s[2], "{paired}");
    }
    // And one UAV's sensors and estimator alone: warm, and after 32 MiB of other writes.
    let words: Vec<&str> = sensors
        .lines()
        .find(|l| l.contains("alone, a tick"))
        .expect(&sensors)
        .split_whitespace()
        .collect();
    let alone: Vec<f64> = words
        .windows(2)
        .filter(|w| w[1] == "ns")
        .map(|w| w[0].parse::<f64>().unwrap())
        .collect();
    assert!(
        alone.len() == 2 && alone.iter().all(|ns| *ns > 0.0),
        "{sensors}"
    );
    let bad = sb
        .uavsim()
        .args(["bench", "--agents", "1", "--repeat", "0"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--repeat"));
    sb.assert_nothing_left();
}

#[test]
fn view_without_a_built_viewer_says_how_to_build_it_and_starts_nothing() {
    let sb = Sandbox::new("noviewer");
    // A copy of uavsim alone in a folder: no uavsim-viewer beside it, none on PATH.
    let lonely = sb.dir.join("bin");
    std::fs::create_dir_all(&lonely).unwrap();
    let exe = lonely.join("uavsim");
    std::fs::copy(env!("CARGO_BIN_EXE_uavsim"), &exe).unwrap();
    let mission = sb.mission("h.ini", &hover_mission(1, 1.0, 1.0, ""));
    for args in [
        vec!["view".to_string(), "some-run".to_string()],
        vec![
            "run".to_string(),
            mission.display().to_string(),
            "--viewer".to_string(),
            "--name".to_string(),
            "nv".to_string(),
            "--out".to_string(),
            sb.dir.join("nv").display().to_string(),
        ],
    ] {
        let out = std::process::Command::new(&exe)
            .args(&args)
            .env(protocol::ipc::PREFIX_ENV, &sb.prefix)
            .env("PATH", "")
            .env_remove("UAVSIM_VIEWER")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(exit_code(out.status), Some(1), "{args:?}: {stderr}");
        assert!(
            stderr.contains("cargo build --release -p viewer_proc"),
            "{args:?}: {stderr}"
        );
    }
    assert!(!sb.dir.join("nv").exists(), "nothing was started");
    let out = std::process::Command::new(&exe)
        .args(["view", "x"])
        .env("UAVSIM_VIEWER", sb.dir.join("nothing-here"))
        .output()
        .unwrap();
    assert_eq!(exit_code(out.status), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("UAVSIM_VIEWER"));
    sb.assert_nothing_left();
}

#[test]
fn clean_removes_the_barriers_of_dead_runs_only() {
    let sb = Sandbox::new("clean");
    let mission = sb.mission("l.ini", &hover_mission(1, 1.0, 600.0, ""));
    let live = sb.spawn_run(&mission, "r", "alive", &["--pace", "1"]);
    agent_pid("alive", 1);
    // After the run started: a starting world removes such leftovers too.
    let ghost = protocol::barrier::path(&sb.prefix, "ghost");
    std::fs::write(&ghost, vec![0u8; 4096]).unwrap();
    let live_barrier = protocol::barrier::path(&sb.prefix, "alive");
    assert!(live_barrier.exists());
    let out = sb.uavsim().arg("clean").output().unwrap();
    assert_success(&out);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("the tick barrier of ghost"), "{stdout}");
    assert!(!ghost.exists(), "the dead run's barrier is gone");
    assert!(live_barrier.exists(), "a live run's barrier stays");
    signal(live.id(), libc::SIGINT);
    let out = wait_output(live, 30);
    assert_eq!(out.status.code(), Some(130));
    assert!(
        !live_barrier.exists(),
        "the world removes its barrier at its end"
    );
    sb.assert_nothing_left();
}
