//! The recording table of `uavsim bench` (`--mcap-agents`): a hover of N UAVs with the radio
//! on, rows every 0.1 s (10 Hz), without and with `mcap=true`, in turns: what writing
//! `run.mcap` adds to a tick, and how large the log grows.

use super::{Cost, measure_turns, medians, mission};
use std::path::Path;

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
        "\nrecording: a hover with the radio on and rows at 10 Hz, without and with run.mcap (mcap=true), in turns\n"
    );
    println!(
        "{:>5} {:>12} {:>12} {:>9} {:>14}",
        "N", "off µs/t", "mcap µs/t", "+mcap", "MB/sim minute"
    );
    for &n in sizes {
        let off = mission(n, seconds, "hover", true, control_rate);
        let on = off.replacen("[Global]\n", "[Global]\nmcap=true\n", 1);
        let (without, with): (Cost, Cost) = measure_turns(
            exe,
            dir,
            n,
            repeat,
            ("off", &off, false),
            ("mcap", &on, false),
        )
        .map(medians)?;
        // The last run with the log kept its folder.
        let bytes = std::fs::metadata(dir.join(format!("mcap-{n}")).join("run.mcap"))
            .map_or(0, |m| m.len());
        println!(
            "{n:>5} {:>12.1} {:>12.1} {:>8.1}% {:>14.1}",
            without.per_tick_us,
            with.per_tick_us,
            100.0 * (with.per_tick_us - without.per_tick_us) / without.per_tick_us,
            bytes as f64 / 1e6 * 60.0 / seconds,
        );
    }
    Ok(())
}
