//! The radio-model table of `uavsim bench` (`--radio-model-agents`): every UAV broadcasting
//! every tick (chatter, all within reach on a 2 m grid) under the paper's `disk`, under
//! `logDistance` with the line of sight through a ridge beside the swarm and channels of
//! unlimited bit rate (what the link budget, shadowing and line of sight cost), and under
//! `logDistance` with its default 250 kbit/s channel (CSMA-CA, queues, collisions: the air is
//! saturated, so most frames wait, are dropped or collide, and fewer are delivered).

use super::{Cost, measure_turns, medians, mission};
use std::path::Path;

/// The ridge of the shipped assets, placed 20 m west of the swarm.
fn ridge() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/ridge.obj");
    format!(
        "\n[Obstacles]\nsize=1\n1\\model={}\n1\\position=@Point(-20 0)\n1\\heading=90\n",
        path.display()
    )
}

/// The chatter mission of `n` UAVs with `[Radio]` lines `radio` (none: `disk`).
fn chatter(n: usize, seconds: f64, control_rate: u32, radio: &str) -> String {
    let mut text = mission(n, seconds, "chatter", true, control_rate);
    if !radio.is_empty() {
        text.push_str(&ridge());
        text.push_str("\n[Radio]\n");
        text.push_str(radio);
    }
    text
}

/// Prints the table for `sizes`.
pub fn table(
    exe: &Path,
    dir: &Path,
    sizes: &[usize],
    seconds: f64,
    repeat: usize,
    control_rate: u32,
) -> anyhow::Result<()> {
    println!(
        "\nradio models: every UAV broadcasts every tick (chatter) under disk, logDistance with the line of sight and an\n\
         unlimited bit rate (+budget), and logDistance with its 250 kbit/s CSMA-CA channel (+air); each beside disk, in turns\n"
    );
    println!(
        "{:>5} {:>11} {:>14} {:>9} {:>11} {:>10} {:>9} {:>14} {:>14}",
        "N",
        "disk µs/t",
        "+budget µs/t",
        "+budget",
        "+air µs/t",
        "+air",
        "radio µs",
        "deliveries/t",
        "air deliv./t"
    );
    let budget = "propagation=logDistance\nshortBitRate=unlimited\nlongBitRate=unlimited\n";
    let air = "propagation=logDistance\n";
    for &n in sizes {
        let disk = chatter(n, seconds, control_rate, "");
        let run = |label: &str, text: &str| -> anyhow::Result<(Cost, Cost)> {
            measure_turns(
                exe,
                dir,
                n,
                repeat,
                ("disk", &disk, false),
                (label, text, false),
            )
            .map(medians)
        };
        let (disk_a, with_budget) = run("budget", &chatter(n, seconds, control_rate, budget))?;
        let (disk_b, with_air) = run("air", &chatter(n, seconds, control_rate, air))?;
        let share = |on: f64, off: f64| 100.0 * (on - off) / off;
        println!(
            "{n:>5} {:>11.1} {:>14.1} {:>8.0}% {:>11.1} {:>9.0}% {:>9.1} {:>14.0} {:>14.0}",
            disk_a.per_tick_us,
            with_budget.per_tick_us,
            share(with_budget.per_tick_us, disk_a.per_tick_us),
            with_air.per_tick_us,
            share(with_air.per_tick_us, disk_b.per_tick_us),
            with_budget.radio_us,
            with_budget.deliveries,
            with_air.deliveries,
        );
    }
    Ok(())
}
