//! End to end, with real processes: UAVs take off, hover, fly waypoints, a user's own agent
//! executable flies, results are deterministic, and two runs at once do not interfere.

mod common;

use common::*;
use std::path::Path;

#[test]
fn four_uavs_hover_for_ten_seconds_within_five_centimetres() {
    let sb = Sandbox::new("hover");
    let mut text = hover_mission(4, 1.0, 10.0, "");
    text += "3\\altitude=1.5\n";
    let mission = sb.mission("hover.ini", &text);
    let out = sb.run(&mission, "r", "hover-a", 60);
    assert_success(&out);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("run hover-a"), "{stdout}");

    let summary = sb.summary("r");
    assert_eq!(summary["end"], "completed");
    assert_eq!(summary["ticks"], 4000);
    assert_eq!(summary["sim_time_s"], 10.0);
    assert_eq!(summary["agents_alive"], 4);
    // Ideal sensors in calm air: the results of before sensors and wind existed.
    let header = estimate_columns(&sb.out("r"));
    assert!(header.is_none(), "{header:?}");
    for agent in summary["agents"].as_array().unwrap() {
        let id = agent["id"].as_u64().unwrap();
        assert_eq!(agent["status"], "alive", "{agent}");
        assert!(agent["cause"].is_null() && agent["death_tick"].is_null());
        assert!(agent.get("estimation_error").is_none() && agent.get("wind").is_none());
        let target = if id == 3 { 1.5 } else { 1.0 };
        let p = agent["final_position_m"].as_array().unwrap();
        let z = p[2].as_f64().unwrap();
        assert!(
            (z - target).abs() < 0.05,
            "agent {id} at z = {z}, target {target}"
        );
        let x = p[0].as_f64().unwrap();
        assert!(
            (x - 2.0 * (id - 1) as f64).abs() < 0.05,
            "agent {id} drifted to x = {x}"
        );
    }

    // Every agent every 0.1 s from 0 to 10 s: 101 rows each.
    let rows = trajectory(&sb.out("r"));
    assert_eq!(rows.len(), 4 * 101);
    assert_eq!(rows.iter().filter(|r| r.1 == 2).count(), 101);
    assert_eq!(rows.last().unwrap().0, 10.0);
    let png = std::fs::read(sb.out("r").join("trajectories.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let timing: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sb.out("r").join("timing.json")).unwrap())
            .unwrap();
    assert_eq!(timing["ticks"], 4000);
    assert!(timing["real_time_factor"].as_f64().unwrap() > 0.0);
    // The world and four agents work every tick; together no more than every core all the
    // time (with slack: the CPU samples bracket the timed loop).
    let cpu_us = timing["cpu_per_tick_us"].as_f64().unwrap();
    let wall_us = timing["per_tick_us"].as_f64().unwrap();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    assert!(
        cpu_us > 0.0 && cpu_us <= 1.5 * cores * wall_us,
        "{cpu_us} µs of CPU a tick against {wall_us} µs of wall time on {cores} cores"
    );

    // mission.json is what `uavsim check` prints.
    let check = sb.uavsim().arg("check").arg(&mission).output().unwrap();
    assert_success(&check);
    let checked: serde_json::Value = serde_json::from_slice(&check.stdout).unwrap();
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sb.out("r").join("mission.json")).unwrap())
            .unwrap();
    assert_eq!(checked, written);
    sb.assert_nothing_left();
}

#[test]
fn waypoints_are_reached_in_order() {
    let sb = Sandbox::new("waypoints");
    let waypoints = [
        [0.0, 0.0, 1.5],
        [3.0, 0.0, 1.5],
        [3.0, 3.0, 2.0],
        [0.0, 3.0, 1.0],
    ];
    let list: Vec<String> = waypoints
        .iter()
        .map(|w| format!("{} {} {}", w[0], w[1], w[2]))
        .collect();
    let text = format!(
        "[Global]\nbehaviour=waypoints\nduration=25\n\n[UavAgents]\nsize=2\n\
         1\\agentId=1\n1\\initialPos=@Point(0 0)\n1\\waypoints={}\n1\\speed=1.5\n\
         2\\agentId=2\n2\\initialPos=@Point(0 -3)\n2\\model=iris\n2\\waypoints=0 -3 2, 4 -3 2\n",
        list.join(", ")
    );
    let mission = sb.mission("wp.ini", &text);
    let out = sb.run(&mission, "r", "wp-a", 60);
    assert_success(&out);
    let rows = trajectory(&sb.out("r"));
    // Agent 1 passes within 0.3 m of each waypoint, in order, and ends at the last one.
    let mut next = 0;
    for (_, id, _, x, y, z) in rows.iter().filter(|r| r.1 == 1) {
        let w = waypoints[next];
        if ((x - w[0]).powi(2) + (y - w[1]).powi(2) + (z - w[2]).powi(2)).sqrt() < 0.3 {
            next += 1;
            if next == waypoints.len() {
                break;
            }
        }
        assert_eq!(*id, 1);
    }
    assert_eq!(next, waypoints.len(), "reached only {next} waypoints");
    let summary = sb.summary("r");
    let end = summary["agents"][0]["final_position_m"].as_array().unwrap();
    let d: f64 = end
        .iter()
        .zip(waypoints[3])
        .map(|(a, b)| (a.as_f64().unwrap() - b).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(d < 0.2, "agent 1 ended {d} m from its last waypoint");
    let iris = summary["agents"][1]["final_position_m"].as_array().unwrap();
    assert!(
        (iris[0].as_f64().unwrap() - 4.0).abs() < 0.2
            && (iris[2].as_f64().unwrap() - 2.0).abs() < 0.1,
        "{iris:?}"
    );
    sb.assert_nothing_left();
}

#[test]
fn same_mission_and_seed_give_byte_identical_results() {
    let sb = Sandbox::new("determinism");
    let text = "[Global]\nbehaviour=waypoints\nduration=6\nseed=42\n\n[UavAgents]\nsize=3\n\
        1\\agentId=1\n1\\initialPos=@Point(0 0)\n1\\waypoints=0 0 1, 2 1 1.5\n\
        2\\agentId=7\n2\\initialPos=@Point(3 0)\n2\\initialHeading=30\n2\\waypoints=3 0 2, 0 3 1\n\
        3\\agentId=9\n3\\initialPos=@Point(0 3)\n3\\model=iris\n3\\waypoints=0 3 1, 3 3 1\n";
    let mission = sb.mission("det.ini", text);
    assert_success(&sb.run(&mission, "a", "det-a", 60));
    assert_success(&sb.run(&mission, "b", "det-b", 60));
    assert_identical_results(&sb.out("a"), &sb.out("b"), &RUN_FILES);
    sb.assert_nothing_left();
}

#[test]
fn two_runs_at_the_same_time_do_not_interfere() {
    let sb = Sandbox::new("parallel");
    let mission = sb.mission("h.ini", &hover_mission(3, 1.2, 8.0, ""));
    let other = sb.mission(
        "w.ini",
        "[Global]\nbehaviour=waypoints\nduration=8\n\n[UavAgents]\nsize=2\n\
        1\\agentId=1\n1\\initialPos=@Point(0 0)\n1\\waypoints=0 0 2, 3 0 2\n\
        2\\agentId=2\n2\\initialPos=@Point(2 0)\n2\\waypoints=2 0 1, 2 3 1\n",
    );
    // Alone first, then both at once under the same prefix: the same bytes.
    assert_success(&sb.run(&mission, "solo", "solo", 60));
    let a = sb.spawn_run(&mission, "a", "par-a", &[]);
    let b = sb.spawn_run(&other, "b", "par-b", &[]);
    assert_success(&wait_output(a, 60));
    assert_success(&wait_output(b, 60));
    for (file, x) in files_of(&sb.out("solo")) {
        if file == "mission.json" || file == "summary.json" || file == "trajectories.csv" {
            let y = std::fs::read(sb.out("a").join(&file)).unwrap();
            assert!(
                x == y,
                "{file} of a run beside another differs from the run alone"
            );
        }
    }
    assert_eq!(sb.summary("b")["agents_alive"], 2);
    sb.assert_nothing_left();
}

#[test]
fn a_users_own_agent_executable_flies() {
    let sb = Sandbox::new("user-agent");
    let exe = Path::new(env!("CARGO_BIN_EXE_uavsim")).with_file_name("spiral_agent");
    assert!(
        exe.exists(),
        "{} is missing: the example is built by `cargo test --workspace --release` (or `cargo build -p spiral_agent --release`)",
        exe.display()
    );
    let text = format!(
        "[Global]\nmissionType=spiral\nduration=12\n\n[UavAgents]\nsize=2\n\
         1\\agentId=1\n1\\initialPos=@Point(0 0)\n1\\behaviour={exe}\n1\\speed=1.0\n1\\turnRate=60\n\
         2\\agentId=2\n2\\initialPos=@Point(5 0)\n2\\behaviour=hover\n2\\altitude=1.0\n",
        exe = exe.display()
    );
    let mission = sb.mission("spiral.ini", &text);
    let check = sb.uavsim().arg("check").arg(&mission).output().unwrap();
    assert_success(&check);
    let checked: serde_json::Value = serde_json::from_slice(&check.stdout).unwrap();
    assert_eq!(
        checked["agents"][0]["executable"],
        exe.display().to_string()
    );
    assert_eq!(checked["agents"][0]["params"]["turnRate"], 60.0);

    assert_success(&sb.run(&mission, "r", "spiral-a", 60));
    let summary = sb.summary("r");
    let spiral = &summary["agents"][0];
    assert_eq!(spiral["status"], "alive");
    // Climbing at 0.2 m/s up to 3 m while circling: high up, near the start, far flown.
    let p = spiral["final_position_m"].as_array().unwrap();
    assert!(p[2].as_f64().unwrap() > 2.5, "{p:?}");
    assert!(
        p[0].as_f64().unwrap().hypot(p[1].as_f64().unwrap()) < 2.5,
        "{p:?}"
    );
    assert!(
        spiral["distance_flown_m"].as_f64().unwrap() > 8.0,
        "{spiral}"
    );
    assert_eq!(summary["agents"][1]["status"], "alive");
    sb.assert_nothing_left();
}

/// The largest horizontal distance from `(x0, y0)` and altitude error from `z0` of UAV `id`
/// over the rows after `from_s`.
fn hold_errors(
    rows: &[(f64, u32, String, f64, f64, f64)],
    id: u32,
    from_s: f64,
    target: [f64; 3],
) -> (f64, f64) {
    rows.iter()
        .filter(|r| r.1 == id && r.0 >= from_s)
        .fold((0.0, 0.0), |(h, v), r| {
            (
                f64::max(h, (r.3 - target[0]).hypot(r.4 - target[1])),
                f64::max(v, (r.5 - target[2]).abs()),
            )
        })
}

#[test]
fn four_uavs_with_mocap_sensors_hover_within_five_centimetres() {
    let sb = Sandbox::new("hover-mocap");
    let text = hover_mission(4, 1.0, 20.0, "") + "\n[Sensors]\npreset=mocap\n";
    let mission = sb.mission("m.ini", &text);
    assert_success(&sb.run(&mission, "r", "hover-mocap", 60));
    let summary = sb.summary("r");
    assert_eq!(summary["agents_alive"], 4, "{summary}");
    let rows = trajectory(&sb.out("r"));
    for id in 1..=4u32 {
        // The true position, from 8 s to the end. Until then the hover still carries the
        // climb's transient: the accelerometer's turn-on bias (0.02 g) tilts the estimate by
        // about a degree, and the UAV, levelling the estimate, drifts until the position
        // loop's integral takes the bias up (as a Crazyflie without a level calibration
        // does). Over twelve seeds: up to 7.1 cm off at 5 s, at most 2.6 cm from 8 s.
        let target = [2.0 * (id - 1) as f64, 0.0, 1.0];
        let (h, v) = hold_errors(&rows, id, 8.0, target);
        assert!(
            h < 0.05 && v < 0.05,
            "agent {id}: {h} m off horizontally, {v} m vertically"
        );
        // The transient itself stays within twice the hover's bound from 5 s.
        let (h, _) = hold_errors(&rows, id, 5.0, target);
        assert!(h < 0.1, "agent {id}: {h} m off horizontally from 5 s");
    }
    // The estimate's error is in the results; calm air leaves the wind out.
    for agent in summary["agents"].as_array().unwrap() {
        let e = &agent["estimation_error"];
        assert!(e["max_m"].as_f64().unwrap() < 0.05, "{agent}");
        assert_eq!(e["ticks"], 8000, "{agent}");
        assert!(agent.get("wind").is_none(), "{agent}");
    }
    sb.assert_nothing_left();
}

/// A row of `trajectories.csv` with estimates: agent id, true and estimated position.
type EstimateRow = (u32, [f64; 3], [f64; 3]);

/// With estimates in `trajectories.csv` (a mission with sensors): each row's true and
/// estimated position, by agent id; `None` when the file has no such columns.
fn estimate_columns(dir: &Path) -> Option<Vec<EstimateRow>> {
    let text = std::fs::read_to_string(dir.join("trajectories.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    if header[6..9] != ["est_x_m", "est_y_m", "est_z_m"] {
        return None;
    }
    let rows = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        // The last state's rows have no estimate (nobody answers it).
        .filter(|f| !f[6].is_empty())
        .map(|f| {
            let num = |i: usize| f[i].parse::<f64>().unwrap();
            (
                f[1].parse().unwrap(),
                [num(3), num(4), num(5)],
                [num(6), num(7), num(8)],
            )
        })
        .collect();
    Some(rows)
}

/// With `gps` sensors and moderate turbulence in a 5 m/s wind, UAVs hold their take-off
/// point within a bound derived from the figures: the estimate's horizontal error is the
/// receiver's correlated error (σ = 2.12 m an axis, so its length is Rayleigh: beyond
/// 3.5 σ = 7.4 m with probability e^(−3.5²/2) = 0.2 % at any instant), plus what the wind
/// and the estimator's lag cost the position loop (under 1 m in the hover of a Crazyflie
/// in moderate turbulence with exact state, 0.7 m measured): 8.5 m. Vertically the
/// barometer (σ 0.1 m, drifting 1 cm/√s) holds the estimate within decimetres; with the
/// turbulence's vertical gusts, 1.5 m. They start 25 m apart so that their errors cannot
/// bring them together.
#[test]
fn uavs_with_gps_sensors_in_moderate_wind_hold_their_place_and_none_crashes() {
    let sb = Sandbox::new("hover-gps");
    let mut text = "[Global]\nmissionType=uav/hover\nseed=5\nduration=40\n\n[Behaviour]\naltitude=5\n\n[UavAgents]\nsize=4\n".to_string();
    for i in 1..=4 {
        text += &format!(
            "{i}\\agentId={i}\n{i}\\initialPos=@Point({} 0)\n",
            25 * (i - 1)
        );
    }
    text += "\n[Sensors]\npreset=gps\n\n[Wind]\nspeed=5\ndirection=270\nturbulence=moderate\ngusts=20 3 4\n";
    let mission = sb.mission("g.ini", &text);
    assert_success(&sb.run(&mission, "r", "hover-gps", 60));
    let summary = sb.summary("r");
    assert_eq!(summary["agents_alive"], 4, "{summary}");
    let rows = trajectory(&sb.out("r"));
    // The bound is the receiver's error and what moderate turbulence does to a UAV that
    // can hold against it (1.3 to 7.2 m over seeds 1 to 12). Turbulence can do more: with
    // other draws one UAV met a mean wind of 10 m/s over its 40 s and, at its tilt limit,
    // was carried 16.8 m downwind (docs/design.md).
    for id in 1..=4u32 {
        let target = [25.0 * (id - 1) as f64, 0.0, 5.0];
        let (h, v) = hold_errors(&rows, id, 10.0, target);
        assert!(
            h < 8.5 && v < 1.5,
            "agent {id}: {h} m off horizontally, {v} m vertically"
        );
    }
    // The results say how far each estimate was from the truth, and agree with the rows
    // (every 0.1 s of the ticks the summary counts): the receiver's error, σ 2.12 m an axis,
    // is what is left of it horizontally (an RMS length of about 3 m; 7.4 m is 3.5 σ).
    let rows = estimate_columns(&sb.out("r")).expect("estimate columns");
    // Every row has its tick's estimate but those of the last state, which nobody answers.
    let csv = std::fs::read_to_string(sb.out("r").join("trajectories.csv")).unwrap();
    let without: Vec<&str> = csv.lines().filter(|l| l.contains(",,,")).collect();
    assert_eq!(without.len(), 4, "{without:?}");
    assert!(
        without.iter().all(|l| l.starts_with("40.0000,")),
        "{without:?}"
    );
    for agent in summary["agents"].as_array().unwrap() {
        let id = agent["id"].as_u64().unwrap() as u32;
        let e = &agent["estimation_error"];
        let (rms_h, max) = (
            e["horizontal_rms_m"].as_f64().unwrap(),
            e["max_m"].as_f64().unwrap(),
        );
        assert!(rms_h > 0.1 && rms_h < 7.4 && max >= rms_h, "{agent}");
        assert!(e["vertical_rms_m"].as_f64().unwrap() < 1.5, "{agent}");
        let largest_row = rows
            .iter()
            .filter(|(i, _, _)| *i == id)
            .map(|(_, t, est)| (0..3).map(|k| (t[k] - est[k]).powi(2)).sum::<f64>().sqrt())
            .fold(0.0, f64::max);
        assert!(
            largest_row <= max + 1e-3 && largest_row > 0.5 * max,
            "{largest_row} {agent}"
        );
        // A 5 m/s mean wind with moderate turbulence: σ_u about 3 m/s at 5 m, correlated over
        // L_u / V, some 7 s, so 40 s average about six stretches and the mean speed wanders
        // by σ ≈ 1.3 m/s around 5 m/s (more with the across and vertical parts): 3.5 σ.
        let w = &agent["wind"];
        let mean = w["mean_speed_m_s"].as_f64().unwrap();
        assert!(mean > 0.5 && mean < 9.5, "{agent}");
        assert!(w["max_speed_m_s"].as_f64().unwrap() > mean, "{agent}");
        assert!(w["mean_airspeed_m_s"].as_f64().unwrap() > 1.0, "{agent}");
    }
    // Two runs give the same bytes.
    assert_success(&sb.run(&mission, "r2", "hover-gps2", 60));
    assert_identical_results(&sb.out("r"), &sb.out("r2"), &RUN_FILES);
    sb.assert_nothing_left();
}

/// The estimator steps with the barriers: below 400 Hz it still holds a `mocap` hover
/// within 5 cm, and `gps` in moderate wind within the bounds of the 400 Hz test.
#[test]
fn sensors_and_the_estimator_fly_at_every_control_rate() {
    let sb = Sandbox::new("sensors-rates");
    for rate in [200, 100, 50] {
        let text = hover_mission(2, 1.0, 15.0, &format!("controlRate={rate}"))
            + "\n[Sensors]\npreset=mocap\n";
        let mission = sb.mission(&format!("m{rate}.ini"), &text);
        let out = format!("mocap{rate}");
        assert_success(&sb.run(&mission, &out, &format!("mocap-{rate}"), 60));
        let rows = trajectory(&sb.out(&out));
        for id in 1..=2u32 {
            // From 8 s, after the climb's transient (see the 400 Hz test).
            let target = [2.0 * (id - 1) as f64, 0.0, 1.0];
            let (h, v) = hold_errors(&rows, id, 8.0, target);
            assert!(
                h < 0.05 && v < 0.05,
                "{rate} Hz, agent {id}: {h} m, {v} m off"
            );
            let (h, _) = hold_errors(&rows, id, 5.0, target);
            assert!(h < 0.1, "{rate} Hz, agent {id}: {h} m off from 5 s");
        }
        for agent in sb.summary(&out)["agents"].as_array().unwrap() {
            let max = agent["estimation_error"]["max_m"].as_f64().unwrap();
            assert!(max < 0.05, "{rate} Hz: {agent}");
        }
    }
    let mut text = "[Global]\nmissionType=uav/hover\nseed=5\nduration=30\ncontrolRate=50\n\n\
                    [Behaviour]\naltitude=5\n\n[UavAgents]\nsize=2\n"
        .to_string();
    for i in 1..=2 {
        text += &format!(
            "{i}\\agentId={i}\n{i}\\initialPos=@Point({} 0)\n",
            25 * (i - 1)
        );
    }
    text += "\n[Sensors]\npreset=gps\n\n[Wind]\nspeed=5\ndirection=270\nturbulence=moderate\n";
    let mission = sb.mission("g50.ini", &text);
    assert_success(&sb.run(&mission, "gps50", "gps-50", 60));
    assert_eq!(sb.summary("gps50")["agents_alive"], 2);
    let rows = trajectory(&sb.out("gps50"));
    for id in 1..=2u32 {
        let (h, v) = hold_errors(&rows, id, 10.0, [25.0 * (id - 1) as f64, 0.0, 5.0]);
        assert!(
            h < 8.5 && v < 1.5,
            "50 Hz gps, agent {id}: {h} m, {v} m off"
        );
    }
    sb.assert_nothing_left();
}
