//! Collisions, terrain and obstacles, and injected faults, with real processes.

mod common;

use common::*;
use std::path::Path;

fn assets() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets")
        .display()
        .to_string()
}

#[test]
fn two_uavs_flown_into_each_other_both_die_naming_each_other() {
    let sb = Sandbox::new("collision");
    let text = "[Global]\nbehaviour=waypoints\nduration=12\n\n[UavAgents]\nsize=3\n\
        1\\agentId=1\n1\\initialPos=@Point(-5 0)\n1\\waypoints=-5 0 2, 5 0 2\n1\\speed=2\n\
        2\\agentId=2\n2\\initialPos=@Point(5 0)\n2\\waypoints=5 0 2, -5 0 2\n2\\speed=2\n\
        3\\agentId=3\n3\\initialPos=@Point(0 8)\n3\\waypoints=0 8 2\n";
    let mission = sb.mission("c.ini", text);
    assert_success(&sb.run(&mission, "r", "coll", 60));
    let s = sb.summary("r");
    for (me, other) in [(1, 2), (2, 1)] {
        let a = agent(&s, me);
        assert_eq!(
            (a["status"].as_str(), a["cause"].as_str()),
            (Some("dead"), Some("collision")),
            "{a}"
        );
        assert_eq!(a["collided_with"], other);
        let x = a["death_position_m"][0].as_f64().unwrap();
        assert!(x.abs() < 0.5, "they met in the middle, not at {x}");
    }
    assert_eq!(agent(&s, 1)["death_tick"], agent(&s, 2)["death_tick"]);
    assert_eq!(agent(&s, 3)["status"], "alive");
    sb.assert_nothing_left();
}

#[test]
fn a_uav_flown_into_an_obstacle_dies_of_terrain_and_a_gentle_landing_does_not() {
    let sb = Sandbox::new("obstacle");
    let text = format!(
        "[Global]\nbehaviour=waypoints\nduration=15\n\n[Obstacles]\nsize=1\n1\\model={}/tower.obj\n1\\position=@Point(10 0)\n\n\
         [UavAgents]\nsize=2\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n1\\waypoints=0 0 4, 20 0 4\n1\\speed=3\n\
         2\\agentId=2\n2\\initialPos=@Point(0 6)\n2\\waypoints=0 6 3, 2 6 3, 2 6 0.02\n2\\speed=1\n",
        assets()
    );
    let mission = sb.mission("o.ini", &text);
    assert_success(&sb.run(&mission, "r", "tower", 60));
    let s = sb.summary("r");
    let a = agent(&s, 1);
    assert_eq!(
        (a["status"].as_str(), a["cause"].as_str()),
        (Some("dead"), Some("terrain")),
        "{a}"
    );
    let x = a["death_position_m"][0].as_f64().unwrap();
    assert!(
        (7.5..8.5).contains(&x),
        "the tower's face is at x = 8, died at {x}"
    );
    let lander = agent(&s, 2);
    assert_eq!(lander["status"], "alive", "{lander}");
    assert!(
        lander["final_position_m"][2].as_f64().unwrap() < 0.05,
        "{lander}"
    );
    sb.assert_nothing_left();
}

#[test]
fn uavs_start_on_the_terrain_and_hover_over_it() {
    let sb = Sandbox::new("terrain");
    // At (80, 0) the shipped terrain is a few metres high.
    let text = format!(
        "[Global]\nmissionType=uav/hover\nduration=14\n\n[World]\nterrain={}/terrain.obj\n\n[UavAgents]\nsize=1\n\
         1\\agentId=1\n1\\initialPos=@Point(80 0)\n1\\altitude=12\n",
        assets()
    );
    let mission = sb.mission("t.ini", &text);
    assert_success(&sb.run(&mission, "r", "terr", 60));
    let rows = trajectory(&sb.out("r"));
    let start_z = rows[0].5;
    assert!(start_z > 1.0, "starts on the hill, at z = {start_z}");
    assert_eq!(agent(&sb.summary("r"), 1)["status"], "alive");
    assert!((rows.last().unwrap().5 - 12.0).abs() < 0.1);
    sb.assert_nothing_left();
}

#[test]
fn each_fault_kind_at_a_fixed_time_does_what_it_says() {
    let sb = Sandbox::new("faults");
    let text = "[Global]\nbehaviour=hover\nduration=20\nbatteryDrainFactor=200\n\n[Behaviour]\naltitude=3\n\n[UavAgents]\nsize=4\n\
        1\\agentId=1\n1\\initialPos=@Point(0 0)\n1\\faults=propeller:1@4\n\
        2\\agentId=2\n2\\initialPos=@Point(4 0)\n2\\faults=battery@3\n\
        3\\agentId=3\n3\\initialPos=@Point(8 0)\n3\\faults=software@5\n\
        4\\agentId=4\n4\\initialPos=@Point(12 0)\n";
    let mission = sb.mission("f.ini", text);
    let out = sb.run(&mission, "r", "faults", 60);
    assert_success(&out);
    let s = sb.summary("r");
    let prop = agent(&s, 1);
    assert_eq!(prop["faults"][0]["kind"], "propeller");
    assert_eq!(prop["faults"][0]["motor"], 1);
    assert_eq!(prop["faults"][0]["tick"], 1600);
    assert_eq!(
        (prop["status"].as_str(), prop["cause"].as_str()),
        (Some("dead"), Some("propeller")),
        "{prop}"
    );
    assert!(prop["death_tick"].as_u64().unwrap() > 1600);
    let battery = agent(&s, 2);
    assert_eq!(battery["faults"][0]["tick"], 1200);
    assert_eq!(
        (battery["status"].as_str(), battery["cause"].as_str()),
        (Some("dead"), Some("battery")),
        "{battery}"
    );
    // Its charge falls far faster once the fault is in, and it died once empty.
    let rows: Vec<Vec<String>> = std::fs::read_to_string(sb.out("r").join("trajectories.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let charge = |id: &str, t: &str| {
        rows.iter()
            .find(|r| r[1] == id && r[0] == t)
            .map(|r| r[12].parse::<f64>().unwrap())
    };
    let before = 1.0 - charge("2", "3.0000").unwrap();
    let after = charge("2", "3.0000").unwrap() - charge("2", "3.5000").unwrap();
    assert!(
        after > 50.0 * before / 6.0,
        "drain before {before} over 3 s, after {after} over 0.5 s"
    );
    let software = agent(&s, 3);
    assert_eq!(
        (software["status"].as_str(), software["cause"].as_str()),
        (Some("crashed"), Some("software"))
    );
    assert_eq!(software["death_tick"], 2000);
    assert_eq!(agent(&s, 4)["status"], "alive");
    assert_eq!(agent(&s, 4)["faults"], serde_json::json!([]));
    assert!(processes_with(&["faults"]).is_empty());
    sb.assert_nothing_left();
}

fn rate_run(sb: &Sandbox, out: &str, seed: u64) -> Vec<(u64, String, Option<u64>)> {
    // 3600 propeller failures per hour of flight: one a second on average.
    let text = format!(
        "[Global]\nmissionType=uav/hover\nduration=8\nseed={seed}\nfaultPropeller=3600\n\n[Behaviour]\naltitude=2\n\n\
         [UavAgents]\nsize=4\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n2\\agentId=2\n2\\initialPos=@Point(3 0)\n\
         3\\agentId=3\n3\\initialPos=@Point(6 0)\n4\\agentId=4\n4\\initialPos=@Point(9 0)\n4\\faultPropeller=0\n"
    );
    let mission = sb.mission(&format!("seed{seed}.ini"), &text);
    assert_success(&sb.run(&mission, out, out, 60));
    let s = sb.summary(out);
    s["agents"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| {
            (
                a["faults"]
                    .as_array()
                    .map_or(0, |f| f.first().map_or(0, |f| f["tick"].as_u64().unwrap())),
                a["status"].as_str().unwrap().to_string(),
                a["death_tick"].as_u64(),
            )
        })
        .collect()
}

#[test]
fn fault_rates_give_the_same_deaths_with_a_seed_and_others_with_another() {
    let sb = Sandbox::new("rates");
    let a = rate_run(&sb, "a", 21);
    let b = rate_run(&sb, "b", 21);
    let c = rate_run(&sb, "c", 22);
    assert_eq!(a, b);
    assert_ne!(a, c);
    // The per-agent override of zero holds.
    assert_eq!((a[3].0, a[3].1.as_str()), (0, "alive"));
    assert!(
        a[..3].iter().filter(|x| x.1 == "dead").count() >= 2,
        "{a:?}"
    );
    let faults_a = std::fs::read(sb.out("a").join("summary.json")).unwrap();
    let faults_b = std::fs::read(sb.out("b").join("summary.json")).unwrap();
    assert!(faults_a == faults_b);
    sb.assert_nothing_left();
}

#[test]
fn a_uav_killed_mid_air_falls_to_the_ground_and_kills_the_one_below() {
    let sb = Sandbox::new("fall");
    // UAV 2 hovers 3 m over UAV 1 and loses its software at 8 s; UAV 3 dies alone at 5 m.
    let text = "[Global]\nbehaviour=waypoints\nduration=14\n\n[UavAgents]\nsize=3\n\
        1\\agentId=1\n1\\initialPos=@Point(0 0)\n1\\waypoints=0 0 1\n\
        2\\agentId=2\n2\\initialPos=@Point(2 0)\n2\\waypoints=2 0 4, 0 0 4\n2\\speed=1\n2\\acceptRadius=0.01\n2\\faults=software@8\n\
        3\\agentId=3\n3\\initialPos=@Point(8 0)\n3\\waypoints=8 0 5\n3\\faults=software@6\n";
    let mission = sb.mission("f.ini", text);
    assert_success(&sb.run(&mission, "r", "fall", 60));
    let s = sb.summary("r");
    // On the ground, flat or on its side: the Crazyflie's frame is 0.11 × 0.11 × 0.03 m.
    let on_ground = 0.055 + 0.01;
    for id in [2, 3] {
        let a = agent(&s, id);
        assert_eq!(a["cause"], "software", "{a}");
        let died_z = a["death_position_m"][2].as_f64().unwrap();
        let rest_z = a["final_position_m"][2].as_f64().unwrap();
        assert!(died_z > 3.5, "died in the air: {a}");
        assert!(rest_z < on_ground, "came to rest on the ground: {a}");
    }
    let below = agent(&s, 1);
    assert_eq!(
        (below["status"].as_str(), below["cause"].as_str()),
        (Some("dead"), Some("collision")),
        "{below}"
    );
    assert_eq!(below["collided_with"], 2, "{below}");
    assert!(
        below["death_tick"].as_u64().unwrap() > agent(&s, 2)["death_tick"].as_u64().unwrap(),
        "{below}"
    );
    assert!(below["final_position_m"][2].as_f64().unwrap() < on_ground);
    sb.assert_nothing_left();
}
