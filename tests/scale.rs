//! A large swarm with real processes: 200 UAVs, each its own process, start, fly a second
//! in lockstep and leave nothing behind. (A thousand is the benchmark's: `uavsim bench
//! --agents 1000`.)

mod common;

use common::*;

#[test]
fn two_hundred_uavs_fly_in_lockstep_and_leave_nothing_behind() {
    let sb = Sandbox::new("scale");
    let n = 200;
    let mut text = format!(
        "[Global]\nmissionType=uav/hover\nduration=1\nstartupTimeout=120\nwatchdog=30\n\
         [Behaviour]\naltitude=1\n\n[UavAgents]\nsize={n}\n"
    );
    for i in 0..n {
        text += &format!(
            "{}\\agentId={}\n{}\\initialPos=@Point({} {})\n",
            i + 1,
            i + 1,
            i + 1,
            (i % 15) * 2,
            (i / 15) * 2
        );
    }
    let mission = sb.mission("s.ini", &text);
    let out = sb.run(&mission, "r", "scale", 300);
    assert_success(&out);
    let summary = sb.summary("r");
    assert_eq!(summary["ticks"], 400);
    assert_eq!(summary["agents_alive"], n);
    // On a 2 m grid the nearest two are 2 m apart (they climb straight up).
    let closest = summary["closest_approach"]["distance_m"].as_f64().unwrap();
    assert!((closest - 2.0).abs() < 0.05, "{closest}");
    let rows = trajectory(&sb.out("r"));
    assert_eq!(rows.iter().filter(|r| r.0 == 1.0).count(), n);
    sb.assert_nothing_left();
}
