//! `behaviourRate` with real processes: the flight controller flies the last setpoint every
//! tick between the behaviour's steps, and frames delivered between steps reach the next.

mod common;

use common::*;

/// Three chatter UAVs broadcasting every 0.1 s without loss, behaviours at `rate` Hz.
fn chatter(rate: &str) -> String {
    format!(
        "[Global]\nmissionType=uav/chatter\nduration=4\nshortRange=50\nshortLoss=0\n\
         behaviourRate={rate}\n[Behaviour]\nperiod=0.1\naltitude=1.5\n\n[UavAgents]\nsize=3\n\
         1\\agentId=1\n1\\initialPos=@Point(0 0)\n2\\agentId=2\n2\\initialPos=@Point(2 0)\n\
         3\\agentId=3\n3\\initialPos=@Point(4 0)\n"
    )
}

/// What each chatter UAV said it heard, from its closing line ("heard 2: 39, 3: 39").
fn heard(stderr: &str) -> Vec<String> {
    let mut lines: Vec<String> = stderr
        .lines()
        .filter(|l| l.starts_with("uavsim chatter ") && l.contains("heard"))
        .map(|l| l.split("heard ").nth(1).unwrap_or("").to_string())
        .collect();
    lines.sort();
    lines
}

#[test]
fn frames_between_steps_wait_for_the_next_step_and_the_uavs_still_hover() {
    let sb = Sandbox::new("rate");
    let every_tick = sb.mission("a.ini", &chatter("400"));
    let slower = sb.mission("b.ini", &chatter("50"));
    let a = sb.run(&every_tick, "a", "rate400", 60);
    let b = sb.run(&slower, "b", "rate50", 60);
    assert_success(&a);
    assert_success(&b);
    let (heard_a, heard_b) = (
        heard(&String::from_utf8_lossy(&a.stderr)),
        heard(&String::from_utf8_lossy(&b.stderr)),
    );
    assert_eq!(heard_a.len(), 3, "{heard_a:?}");
    // Broadcasts leave at ticks that are multiples of 40, which 8 divides: the same frames,
    // and every one of them read, at 50 Hz as at 400 Hz.
    assert_eq!(heard_a, heard_b);
    let summary = sb.summary("b");
    assert_eq!(summary["radio_totals"]["received_malformed"], 0);
    // Between steps the controller holds the last setpoint: the UAVs hover as well.
    for row in trajectory(&sb.out("b")).iter().filter(|r| r.0 >= 3.0) {
        assert!((row.5 - 1.5).abs() < 0.05, "{row:?}");
    }
    sb.assert_nothing_left();
}

#[test]
fn at_a_lower_control_rate_the_radio_delivers_at_the_next_barrier_and_the_uavs_hover() {
    let sb = Sandbox::new("control-rate");
    let every_tick = sb.mission("a.ini", &chatter("400"));
    // Barriers every 8 ticks; latencies stay in physics ticks (0.05 s short range: 20 ticks,
    // not a multiple of 8), so frames wait for the barrier at or after they are due.
    let slower = sb.mission(
        "b.ini",
        &chatter("50").replace(
            "shortLoss=0\n",
            "shortLoss=0\nshortLatency=0.05\ncontrolRate=50\n",
        ),
    );
    let a = sb.run(&every_tick, "a", "cr400", 60);
    let b = sb.run(&slower, "b", "cr50", 60);
    assert_success(&a);
    assert_success(&b);
    let (heard_a, heard_b) = (
        heard(&String::from_utf8_lossy(&a.stderr)),
        heard(&String::from_utf8_lossy(&b.stderr)),
    );
    assert_eq!(heard_a.len(), 3, "{heard_a:?}");
    // The same broadcasts, every one delivered (the last few may still be in the air).
    let total = |lines: &[String]| -> u64 {
        lines
            .iter()
            .flat_map(|l| l.split(", "))
            .filter_map(|p| p.split(": ").nth(1)?.parse::<u64>().ok())
            .sum()
    };
    let (ta, tb) = (total(&heard_a), total(&heard_b));
    assert!(
        ta > 200 && tb + 6 >= ta && tb <= ta,
        "{heard_a:?} {heard_b:?}"
    );
    let summary = sb.summary("b");
    assert_eq!(summary["radio_totals"]["received_malformed"], 0);
    assert_eq!(
        summary["radio_totals"]["delivered"],
        summary["radio_totals"]["received"]
    );
    for row in trajectory(&sb.out("b")).iter().filter(|r| r.0 >= 3.0) {
        assert!((row.5 - 1.5).abs() < 0.05, "{row:?}");
    }
    sb.assert_nothing_left();
}
