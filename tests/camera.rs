//! The camera as the world's sensor, end to end: the world takes each picture from the UAV's
//! true pose and scores it by id once a report carrying it reaches the base station,
//! whatever the report's note claims; an id never issued, or issued to another UAV and never
//! relayed to the sender, scores nothing and is counted as forged; an id relayed by a UAV
//! that received it scores. Agents are `examples/radio_probe`.

mod common;

use common::*;
use model::coverage::Area;
use model::coverage::{AreaGrid, CameraSpec, footprint};
use serde_json::Value;
use std::collections::BTreeSet;

fn log_of(sb: &Sandbox, id: u32) -> Vec<Value> {
    std::fs::read_to_string(sb.dir.join(format!("log-{id}.jsonl")))
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// A probe UAV's `[UavAgents]` entry `n`: id, start (x, y), extra keys.
fn entry(sb: &Sandbox, n: usize, id: u32, x: f64, y: f64, extra: &str) -> String {
    let mut s = format!(
        "{n}\\agentId={id}\n{n}\\initialPos=@Point({x} {y})\n{n}\\behaviour={}\n{n}\\log={}\n",
        probe().display(),
        sb.dir.join(format!("log-{id}.jsonl")).display()
    );
    for kv in extra.split(';').filter(|kv| !kv.is_empty()) {
        s += &format!("{n}\\{kv}\n");
    }
    s
}

#[test]
fn pictures_score_from_the_true_pose_by_id_and_forged_ids_are_counted() {
    let sb = Sandbox::new("camera");
    // 1 photographs from 6 m and reports to the base station, claiming 1000 m (which would
    // cover the whole area); 4 photographs and reports to 3, which relays to the base
    // station; 2 reports ids it never held: its own never taken, an agent's that does not
    // exist, and 1's and 4's, which nobody relayed to it.
    let uavs = [
        (
            1,
            -10.0,
            0.0,
            "pictures=true;altitude=6;report=base;everyTicks=40;claimAltitude=1000",
        ),
        (
            2,
            10.0,
            10.0,
            "report=forge;forge=2:5 99:1 1:1 4:1;everyTicks=40",
        ),
        (3, 0.0, 10.0, "report=relay"),
        (
            4,
            10.0,
            -10.0,
            "pictures=true;altitude=6;report=to:3;everyTicks=40",
        ),
    ];
    let mut text = format!(
        "[Global]\nduration=10\n\n[UavAgents]\nsize={}\n",
        uavs.len()
    );
    for (n, (id, x, y, extra)) in uavs.iter().enumerate() {
        text += &entry(&sb, n + 1, *id, *x, *y, extra);
    }
    text += &format!(
        "\n[BaseStation]\nagentId=100\nposition=@Point(0 -30)\nbehaviour={}\nlog={}\n\n\
         [AreasToExplore]\nsize=1\n1\\areaId=1\n1\\rectCenter=@Point(0 0)\n\
         1\\rectSize=@Size(40 40)\n1\\rectHeading=0\n",
        probe().display(),
        sb.dir.join("log-100.jsonl").display()
    );
    let mission = sb.mission("c.ini", &text);
    assert_success(&sb.run(&mission, "r", "camera", 60));
    let summary = sb.summary("r");
    let coverage = &summary["coverage"];

    // What the world should hold: the true footprints of every picture 1 and 4 took (each
    // logs its id and the position its state gave, which is the world's).
    let grid = AreaGrid::new(
        &Area {
            id: 1,
            center_m: [0.0, 0.0],
            size_m: [40.0, 40.0],
            heading_deg: 0.0,
        },
        2.0,
    );
    let mut expected = BTreeSet::new();
    let mut taken = 0;
    for id in [1, 4] {
        let pictures: Vec<Value> = log_of(&sb, id)
            .into_iter()
            .filter(|l| l.get("picture").is_some())
            .collect();
        assert!(pictures.len() >= 5, "UAV {id} took {}", pictures.len());
        for (k, p) in pictures.iter().enumerate() {
            // The ids the agent knew are (its id, 1, 2, ...): the world's numbering.
            assert_eq!(p["picture"], serde_json::json!([id, k + 1]), "{p}");
            let at: Vec<f64> = p["position_m"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            footprint(&grid, &CameraSpec::default(), [at[0], at[1], at[2]], |c| {
                expected.insert(c);
            });
        }
        taken += pictures.len();
    }
    // Two footprints of 4 × 4 cells at 6 m, apart.
    assert_eq!(expected.len(), 32, "{coverage}");
    assert_eq!(
        coverage["areas"][0]["covered_area_m2"].as_f64().unwrap(),
        4.0 * expected.len() as f64,
        "{coverage}"
    );
    assert_eq!(coverage["pictures_taken"], taken, "{coverage}");
    assert_eq!(coverage["pictures_delivered"], taken, "{coverage}");
    assert_eq!(coverage["forged_pictures"], 4, "{coverage}");
    assert_eq!(
        coverage["forged_pictures_by_agent"],
        serde_json::json!([{"id": 2, "forged_pictures": 4}])
    );
    // The base station heard 1, 2 and 3; 4's pictures reached it only through 3.
    let senders: BTreeSet<u64> = log_of(&sb, 100)
        .iter()
        .filter(|l| l.get("report").is_some())
        .map(|l| l["from"].as_u64().unwrap())
        .collect();
    assert_eq!(senders, BTreeSet::from([1, 2, 3]));
    sb.assert_nothing_left();
}
