//! The paper's case study with real processes: a small flock scouts an area and gets its
//! pictures to the base station; a member fails (recovery on and off), the leader fails, the
//! long-range link loses a third of its frames. Coverage is what the world scored from the
//! base station's inbox.

mod common;

use common::*;
use serde_json::Value;

/// Four UAVs, a 30 × 40 m area, a base station; `global` and `behaviour` add keys to
/// their sections, `faults` schedules faults by UAV id.
fn flock_mission(duration_s: f64, global: &str, behaviour: &str, faults: &[(u32, &str)]) -> String {
    let mut text = format!(
        "[Global]\nmissionType=uav/FullAgentWithBaseStation\nduration={duration_s}\nseed=11\n\
         shortRange=100\n{global}\n[Behaviour]\naltitude=8\nspeed=4\n{behaviour}\n\
         [UavAgents]\nsize=4\n"
    );
    for i in 1..=4u32 {
        text.push_str(&format!(
            "{i}\\agentId={i}\n{i}\\initialPos=@Point({} 0)\n",
            3 * (i - 1)
        ));
        for (id, fault) in faults {
            if *id == i {
                text.push_str(&format!("{i}\\faults={fault}\n"));
            }
        }
    }
    text.push_str(
        "\n[BaseStation]\nagentId=100\nposition=@Point(-5 -5)\n\n\
         [AreasToExplore]\nsize=1\n1\\areaId=1\n1\\rectCenter=@Point(20 40)\n\
         1\\rectSize=@Size(30 40)\n1\\rectHeading=20\n",
    );
    text
}

fn coverage(summary: &Value) -> &Value {
    &summary["coverage"]
}

fn fraction(summary: &Value) -> f64 {
    coverage(summary)["total_fraction"].as_f64().unwrap()
}

fn area_m2(summary: &Value, key: &str) -> f64 {
    coverage(summary)[key].as_f64().unwrap()
}

/// Runs `text` and returns its summary and stderr.
fn fly(sb: &Sandbox, name: &str, text: &str) -> (Value, String) {
    let mission = sb.mission(&format!("{name}.ini"), text);
    let out = sb.run(&mission, name, &format!("fl-{name}"), 120);
    assert_success(&out);
    (
        sb.summary(name),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_small_flock_covers_its_area_without_collisions() {
    let sb = Sandbox::new("flock");
    let (summary, _) = fly(&sb, "ok", &flock_mission(90.0, "", "", &[]));
    assert_eq!(summary["end"], "completed");
    assert!(fraction(&summary) >= 0.99, "{}", coverage(&summary));
    let t99 = coverage(&summary)["time_to_99_s"].as_f64().unwrap();
    assert!(t99 < 80.0, "99 % reached at {t99} s");
    for a in summary["agents"].as_array().unwrap() {
        assert_eq!(a["status"], "alive", "{a}");
        assert!(a["distance_flown_m"].as_f64().unwrap() > 50.0, "{a}");
        let wh = a["energy_used_wh"].as_f64().unwrap();
        assert!(wh > 0.01 && wh < 0.925, "{a}");
    }
    let closest = summary["closest_approach"]["distance_m"].as_f64().unwrap();
    assert!(closest > 1.0, "UAVs came within {closest} m");
    assert_eq!(area_m2(&summary, "lost_area_m2"), 0.0);
    // Every row of coverage.csv is a time and fractions that never go down.
    let csv = std::fs::read_to_string(sb.out("ok").join("coverage.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time_s,area_1_fraction,total_fraction,lost_area_m2,recovered_area_m2"
    );
    let totals: Vec<f64> = lines
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    assert!(totals.len() > 800, "{} rows", totals.len());
    assert!(totals.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(*totals.last().unwrap(), fraction(&summary));
    for png in ["coverage.png", "coverage_map.png", "trajectories.png"] {
        let bytes = std::fs::read(sb.out("ok").join(png)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
    }
    sb.assert_nothing_left();
}

/// A slow long-range link (a picture every 3 s per UAV) leaves pictures on board to die
/// with a UAV whose software fails 30 s into its flight.
const SLOW_LINK: &str = "uploadInterval=3\n";

#[test]
fn a_failed_members_lost_ground_is_recovered_and_without_recovery_stays_lost() {
    let sb = Sandbox::new("recover");
    let faults = [(3, "software@30")];
    let (on, _) = fly(&sb, "on", &flock_mission(120.0, "", SLOW_LINK, &faults));
    assert_eq!(agent(&on, 3)["cause"], "software", "{}", agent(&on, 3));
    let lost = area_m2(&on, "lost_area_m2");
    assert!(lost > 0.0, "{}", coverage(&on));
    assert!(area_m2(&on, "recovered_area_m2") > 0.0, "{}", coverage(&on));
    assert!(fraction(&on) >= 0.99, "{}", coverage(&on));

    let (off, _) = fly(
        &sb,
        "off",
        &flock_mission(120.0, "", &format!("{SLOW_LINK}recovery=false\n"), &faults),
    );
    let lost_off = area_m2(&off, "lost_area_m2");
    let recovered_off = area_m2(&off, "recovered_area_m2");
    assert!(lost_off > 0.0, "{}", coverage(&off));
    assert!(
        fraction(&off) < fraction(&on),
        "{} vs {}",
        coverage(&off),
        coverage(&on)
    );
    // What is missing is what was lost (less what the flock happened to fly over again).
    let total_m2 = 30.0 * 40.0;
    let missing = total_m2
        - coverage(&off)["areas"][0]["covered_area_m2"]
            .as_f64()
            .unwrap();
    let unrecovered = lost_off - recovered_off;
    assert!(
        (missing - unrecovered).abs() <= 0.02 * total_m2,
        "missing {missing} m², lost and not recovered {unrecovered} m²: {}",
        coverage(&off)
    );
    sb.assert_nothing_left();
}

/// The README's case study: with recovery the flock gets back all the ground that died with
/// UAV 9; without, the part no later lane happened to fly over stays missing. (With the
/// fault on a member in the middle of the formation both runs flew the same lanes.)
#[test]
fn the_case_study_recovers_what_recovery_false_leaves_lost() {
    let sb = Sandbox::new("case-study");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/flocking.ini");
    let text = std::fs::read_to_string(path).unwrap();
    let (on, _) = fly(&sb, "on", &text);
    let without = text.replace("[Behaviour]\n", "[Behaviour]\nrecovery=false\n");
    assert_ne!(without, text);
    let (off, _) = fly(&sb, "off", &without);
    let lost = area_m2(&on, "lost_area_m2");
    assert!(lost > 0.0, "{}", coverage(&on));
    assert_eq!(area_m2(&on, "recovered_area_m2"), lost, "{}", coverage(&on));
    assert_eq!(fraction(&on), 1.0, "{}", coverage(&on));
    assert!(
        area_m2(&off, "recovered_area_m2") < area_m2(&off, "lost_area_m2"),
        "{}",
        coverage(&off)
    );
    assert!(fraction(&off) < 0.99, "{}", coverage(&off));
    sb.assert_nothing_left();
}

/// The case study outdoors (`configs/flocking_wind.ini`: gps sensors, a moderate wind across
/// the lanes, the flock's figures tuned for the receiver's error): it still covers at least
/// 99 % of its area, whatever UAV 9 took with it comes back, nobody collides, every UAV's
/// estimate is the receiver's few metres off, and two runs give the same bytes.
#[test]
fn the_case_study_in_wind_with_gps_covers_its_area_and_recovers_the_lost_ground() {
    let sb = Sandbox::new("case-wind");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/flocking_wind.ini");
    let text = std::fs::read_to_string(path).unwrap();
    // One mission file for both runs: its name is in the results.
    let mission = sb.mission("w.ini", &text);
    assert_success(&sb.run(&mission, "a", "fw-a", 120));
    let summary = sb.summary("a");
    assert!(fraction(&summary) >= 0.99, "{}", coverage(&summary));
    let lost = area_m2(&summary, "lost_area_m2");
    assert_eq!(
        area_m2(&summary, "recovered_area_m2"),
        lost,
        "{}",
        coverage(&summary)
    );
    assert_eq!(summary["agents_alive"], 9, "{summary}");
    for agent in summary["agents"].as_array().unwrap() {
        assert_ne!(agent["cause"], "collision", "{agent}");
        let rms = agent["estimation_error"]["horizontal_rms_m"]
            .as_f64()
            .unwrap();
        assert!(rms > 0.3 && rms < 7.4, "{agent}");
        assert!(
            agent["wind"]["mean_speed_m_s"].as_f64().unwrap() > 1.0,
            "{agent}"
        );
    }
    assert_success(&sb.run(&mission, "b", "fw-b", 120));
    assert_identical_results(
        &sb.out("a"),
        &sb.out("b"),
        &[
            "coverage.csv",
            "coverage.png",
            "coverage_map.png",
            "mission.json",
            "radio_traffic.csv",
            "summary.json",
            "trajectories.csv",
            "trajectories.png",
        ],
    );
    sb.assert_nothing_left();
}

#[test]
fn when_the_leader_fails_the_next_takes_over_and_the_sweep_goes_on() {
    let sb = Sandbox::new("leader");
    let (summary, stderr) = fly(
        &sb,
        "l",
        &flock_mission(120.0, "", "", &[(1, "software@25")]),
    );
    assert_eq!(agent(&summary, 1)["cause"], "software");
    assert!(fraction(&summary) >= 0.99, "{}", coverage(&summary));
    let line = |id: u32| {
        stderr
            .lines()
            .find(|l| l.starts_with(&format!("uavsim flock {id}:")))
            .unwrap_or_else(|| panic!("no report of UAV {id} in {stderr}"))
            .to_string()
    };
    // UAV 1 died without a report; UAV 2 (the lowest live id) led, 3 and 4 never did.
    assert!(line(2).contains("led from"), "{}", line(2));
    let led_from: f64 = line(2)
        .rsplit("led from ")
        .next()
        .unwrap()
        .trim_end_matches(" s")
        .parse()
        .unwrap();
    assert!(led_from > 25.0, "UAV 2 led from {led_from} s");
    assert!(!line(3).contains("led from") && !line(4).contains("led from"));
    assert!(line(2).contains("failed members seen: {1}"), "{}", line(2));
    sb.assert_nothing_left();
}

#[test]
fn a_lossy_long_range_link_still_completes_thanks_to_retries() {
    let sb = Sandbox::new("lossy");
    let (summary, _) = fly(&sb, "x", &flock_mission(120.0, "longLoss=0.3\n", "", &[]));
    assert!(fraction(&summary) >= 0.99, "{}", coverage(&summary));
    let radio = &summary["radio_totals"];
    assert!(radio["lost_loss_draw"].as_u64().unwrap() > 50, "{radio}");
    sb.assert_nothing_left();
}

#[test]
fn the_same_flock_and_seed_give_byte_identical_results() {
    let sb = Sandbox::new("flock-det");
    let text = flock_mission(40.0, "longLoss=0.2\n", SLOW_LINK, &[(2, "software@20")]);
    let mission = sb.mission("d.ini", &text);
    assert_success(&sb.run(&mission, "a", "fd-a", 120));
    assert_success(&sb.run(&mission, "b", "fd-b", 120));
    assert_identical_results(
        &sb.out("a"),
        &sb.out("b"),
        &[
            "coverage.csv",
            "coverage.png",
            "coverage_map.png",
            "mission.json",
            "radio_traffic.csv",
            "summary.json",
            "trajectories.csv",
            "trajectories.png",
        ],
    );
    sb.assert_nothing_left();
}

#[test]
fn the_papers_listing_1_flies_as_printed_with_a_base_station_of_its_own() {
    let sb = Sandbox::new("listing1");
    let mission =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper_listing1.ini");
    // autoStart=false: --start starts it; 25 s is enough for the flock to be sweeping.
    let run = sb.spawn_run(&mission, "p", "listing1", &["--start", "--duration", "25"]);
    let out = wait_output(run, 120);
    assert_success(&out);
    let summary = sb.summary("p");
    assert_eq!(summary["agents_alive"], 10);
    assert_eq!(summary["base_station"]["id"], 0);
    assert_eq!(summary["base_station"]["status"], "alive");
    let f = fraction(&summary);
    assert!(f > 0.02 && f < 1.0, "{}", coverage(&summary));
    sb.assert_nothing_left();
}
