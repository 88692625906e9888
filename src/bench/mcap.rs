//! The recording table of `uavsim bench` (`--mcap-agents`): a hover of N UAVs with the radio
//! on, rows every 0.1 s (10 Hz), without and with `mcap=true`, in turns: what writing
//! `run.mcap` adds to a tick, and how large the log grows. Beside it, the log's own work
//! timed in this process: whole runs of a large swarm vary by more than the log costs.

use super::{Cost, measure_turns, medians, mission};
use anyhow::Context as _;
use glam::{DQuat, DVec3};
use model::radio::RadioCounters;
use model::wire::AgentStatus;
use std::path::Path;
use std::time::Instant;
use world_proc::physics::UavState;
use world_proc::results::{FoxgloveStream, SampleExtras};

/// Samples of the in-process timing.
const TIMED_SAMPLES: u64 = 300;

/// What one sample of `n` UAVs costs the log, µs: every UAV's row, the sample's transforms,
/// the statuses and the radio's counters, the chunks compressed and written as they fill
/// and every 5 s simulated (into `dir`).
fn log_us_per_sample(dir: &Path, n: usize) -> anyhow::Result<f64> {
    let out = dir.join(format!("timed-{n}"));
    std::fs::create_dir_all(&out)?;
    time_samples(dir, n, Some(&out), None, || {})
}

/// What one sample of `n` UAVs costs the Foxglove stream, µs, writing `run.mcap` into
/// `mcap_dir` and to `live`, with `after_sample` (untimed work of a reader) run after each.
pub(super) fn time_samples(
    dir: &Path,
    n: usize,
    mcap_dir: Option<&Path>,
    live: Option<protocol::live_feed::LiveFeedPublisher>,
    mut after_sample: impl FnMut(),
) -> anyhow::Result<f64> {
    let text =
        mission(n, 60.0, "hover", true, 400).replacen("[Global]\n", "[Global]\nmcap=true\n", 1);
    let file = dir.join(format!("timed-{n}.ini"));
    let mission = mission::parse(
        &text,
        &file.display().to_string(),
        dir,
        &agent_proc::behaviours::Catalog,
    )
    .context("the timed mission")?;
    let geometry = mission::obj::Geometry::load(&mission.world).context("its world")?;
    let mut log = FoxgloveStream::create(mcap_dir, live, &mission, &geometry, false)?;
    let counters = vec![RadioCounters::default(); n];
    let mut states: Vec<UavState> = mission
        .agents
        .iter()
        .map(|a| UavState {
            position_m: DVec3::from_array(a.initial_pos_m),
            world_from_body: DQuat::IDENTITY,
            vel_in_world_m_s: DVec3::ZERO,
            rate_in_body_rad_s: DVec3::ZERO,
            thrust_n: [0.0; 4],
            battery_fraction: 1.0,
            faults: 0,
        })
        .collect();
    let mut timed = std::time::Duration::ZERO;
    for k in 0..TIMED_SAMPLES {
        let started = Instant::now();
        let tick = k * 40;
        // Moving UAVs: numbers of every length, as in flight.
        for (slot, s) in states.iter_mut().enumerate() {
            let phase = (k as f64) * 0.01 + slot as f64;
            s.position_m += DVec3::new(phase.sin(), phase.cos(), 0.01) * 0.1;
            s.vel_in_world_m_s = DVec3::new(phase.cos(), -phase.sin(), 0.1);
            s.world_from_body = DQuat::from_rotation_z(phase);
            s.battery_fraction -= 1e-5;
            log.uav_row(tick, slot, s, None);
        }
        log.rows_done(tick);
        let mut statuses = (0..n).map(|slot| (slot, AgentStatus::Alive, None));
        log.sample(
            tick,
            SampleExtras {
                statuses: &mut statuses,
                winds: None,
                radio: Some(&counters),
                links: None,
                coverage: None,
            },
        );
        timed += started.elapsed();
        after_sample();
    }
    let started = Instant::now();
    log.finish(None)?;
    timed += started.elapsed();
    Ok(timed.as_secs_f64() * 1e6 / TIMED_SAMPLES as f64)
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
        "\nrecording: a hover with the radio on and rows at 10 Hz, without and with run.mcap (mcap=true), in turns\n"
    );
    println!(
        "{:>5} {:>12} {:>12} {:>9} {:>14} {:>14} {:>12} {:>11}",
        "N",
        "off µs/t",
        "mcap µs/t",
        "+mcap",
        "MB/sim minute",
        "log µs/sample",
        "log µs/t",
        "log share"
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
        let per_sample_us = log_us_per_sample(dir, n)?;
        // Rows at 10 Hz: a sample every 40 ticks.
        let per_tick_us = per_sample_us / 40.0;
        println!(
            "{n:>5} {:>12.1} {:>12.1} {:>8.1}% {:>14.1} {:>14.0} {:>12.1} {:>10.1}%",
            without.per_tick_us,
            with.per_tick_us,
            100.0 * (with.per_tick_us - without.per_tick_us) / without.per_tick_us,
            bytes as f64 / 1e6 * 60.0 / seconds,
            per_sample_us,
            per_tick_us,
            100.0 * per_tick_us / without.per_tick_us,
        );
    }
    Ok(())
}
