//! `uavsim bench`: hover missions of N UAVs beside three floors with the same process count,
//! each a real run of this binary, and a table of what they cost.
//!
//! The floors, from the kernel up: the bare futex barrier with no data (`crate::floor`), the
//! same barrier with the state and commands of every tick over iceoryx2 (the data floor),
//! and uavsim's own bare lockstep (`uavsim run --bare`: the run with no physics and no
//! control, every agent answering at once). The simulator's own cost is what it adds to the
//! last, and the lockstep's what it adds to the data floor.

mod hosts;
mod live;
mod mcap;
mod radio_model;
mod sensing;

use anyhow::{Context as _, bail};
use clap::Args;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Options of `uavsim bench`.
#[derive(Args, Clone)]
pub struct BenchArgs {
    /// Swarm sizes to measure, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,10,50,100")]
    pub agents: Vec<usize>,
    /// Swarm sizes of the radio table (every UAV broadcasting every tick), comma-separated;
    /// `none` leaves the table out.
    #[arg(long, default_value = "10,100", value_parser = swarm_sizes)]
    pub radio_agents: SwarmSizes,
    /// Swarm sizes of the sensors table (`ideal` sensors in calm air against `gps` sensors
    /// in a 5 m/s wind with moderate turbulence, UAVs 20 m apart hovering at 5 m),
    /// comma-separated; `none` (the default) leaves the table out.
    #[arg(long, default_value = "none", value_parser = swarm_sizes)]
    pub sensor_agents: SwarmSizes,
    /// Swarm sizes of the radio-model table (every UAV broadcasting every tick under
    /// `disk`, and under `logDistance` with the line of sight, unlimited and at its default
    /// bit rate), comma-separated; `none` (the default) leaves the table out.
    #[arg(long, default_value = "none", value_parser = swarm_sizes)]
    pub radio_model_agents: SwarmSizes,
    /// Sizes of the recording table: a hover without and with `run.mcap` (`mcap=true`).
    #[arg(long, default_value = "none", value_parser = swarm_sizes)]
    pub mcap_agents: SwarmSizes,
    /// Sizes of the live table: a hover without and with a Foxglove server and a client
    /// reading every channel (`--foxglove`).
    #[arg(long, default_value = "none", value_parser = swarm_sizes)]
    pub foxglove_agents: SwarmSizes,
    /// Simulated seconds of each run.
    #[arg(long, default_value_t = 5.0)]
    pub seconds: f64,
    /// Runs of each mission, taken in turns with the one it is compared with; the table shows
    /// the median (a run of a few UAVs on two cores varies by a tenth with where the
    /// scheduler puts them).
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Keep the generated missions and their results in this folder.
    #[arg(long)]
    pub keep: Option<PathBuf>,
    /// The missions' `controlRate`, Hz (400, 200, 100 or 50); the floors then take one
    /// barrier every 400/rate ticks, and every figure is per physics tick.
    #[arg(long, default_value_t = 400)]
    pub control_rate: u32,
    /// Instead of the tables above: N UAVs here against N/2 here and N/2 on a relay of
    /// another "host" (another iceoryx2 prefix, linked over Zenoh on 127.0.0.1); needs
    /// uavsim-host (cargo build --release -p uavsim-host).
    #[arg(long, value_name = "N")]
    pub hosts: Option<usize>,
}

/// Swarm sizes given on the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct SwarmSizes(pub Vec<usize>);

/// `10,100`, or `none` (or nothing) for no sizes.
fn swarm_sizes(text: &str) -> Result<SwarmSizes, String> {
    let text = text.trim();
    if text.is_empty() || text.eq_ignore_ascii_case("none") {
        return Ok(SwarmSizes(Vec::new()));
    }
    text.split(',')
        .map(|n| {
            n.trim()
                .parse::<usize>()
                .ok()
                .filter(|n| *n > 0)
                .ok_or_else(|| format!("expected swarm sizes such as 10,100 or none, found '{n}'"))
        })
        .collect::<Result<Vec<_>, _>>()
        .map(SwarmSizes)
}

/// What one run cost, from its `timing.json`.
#[derive(Debug, Clone, Copy)]
pub struct Cost {
    pub per_tick_us: f64,
    /// CPU time of every process of the run a tick, µs (of a pair's runs: their median).
    cpu_per_tick_us: f64,
    rtf: f64,
    world_rss: f64,
    agent_rss: f64,
    radio_rss: f64,
    physics_us: f64,
    barrier_us: f64,
    /// The world's wait for the radio a tick, µs (step 2).
    radio_us: f64,
    deliveries: f64,
    swarm_pss: f64,
}

/// Appends `n` UAVs to a mission's `[UavAgents]`, on a square grid of `spacing_m` from the
/// origin.
fn put_uav_grid(ini: &mut String, n: usize, spacing_m: f64) {
    let side = (n as f64).sqrt().ceil() as usize;
    for i in 0..n {
        let (x, y) = ((i % side) as f64 * spacing_m, (i / side) as f64 * spacing_m);
        let id = i + 1;
        let _ = writeln!(ini, "{id}\\agentId={id}\n{id}\\initialPos=@Point({x} {y})");
    }
}

/// A mission for `n` Crazyflies on a 2 m grid running `behaviour` at `control_rate` Hz.
pub fn mission(n: usize, seconds: f64, behaviour: &str, radio: bool, control_rate: u32) -> String {
    let period = if behaviour == "chatter" {
        "period=0.0025\n"
    } else {
        ""
    };
    let mut ini = format!(
        "; generated by uavsim bench\n[Global]\nmissionType=uav/{behaviour}\nseed=1\nduration={seconds}\n\
         startupTimeout=120\nwatchdog=10\nradio={radio}\ncontrolRate={control_rate}\n\n[Behaviour]\naltitude=1.0\n{period}\n[UavAgents]\nsize={n}\n"
    );
    put_uav_grid(&mut ini, n, 2.0);
    ini
}

/// A hover at 5 m of `n` Crazyflies 20 m apart (so that GPS errors cannot bring two
/// together): with `ideal` sensors in calm air, or, `realistic`, with `gps` sensors in a
/// 5 m/s west wind with moderate turbulence.
pub fn sensors_mission(n: usize, seconds: f64, realistic: bool, control_rate: u32) -> String {
    let mut ini = format!(
        "; generated by uavsim bench\n[Global]\nmissionType=uav/hover\nseed=1\nduration={seconds}\n\
         startupTimeout=120\nwatchdog=10\ncontrolRate={control_rate}\n\n[Behaviour]\naltitude=5\n\n\
         [UavAgents]\nsize={n}\n"
    );
    put_uav_grid(&mut ini, n, 20.0);
    if realistic {
        ini.push_str(
            "\n[Sensors]\npreset=gps\n\n[Wind]\nspeed=5\ndirection=270\nturbulence=moderate\n",
        );
    }
    ini
}

pub fn read_cost(dir: &Path) -> anyhow::Result<Cost> {
    let path = dir.join("timing.json");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let json: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{} is not JSON", path.display()))?;
    let number = |key: &str| {
        json[key]
            .as_f64()
            .with_context(|| format!("{}: no {key}", path.display()))
    };
    Ok(Cost {
        per_tick_us: number("per_tick_us")?,
        cpu_per_tick_us: json["cpu_per_tick_us"].as_f64().unwrap_or(0.0),
        rtf: number("real_time_factor")?,
        world_rss: number("world_peak_rss_bytes")?,
        agent_rss: number("agent_peak_rss_bytes")?,
        radio_rss: number("radio_peak_rss_bytes")?,
        swarm_pss: json["swarm_pss_bytes"].as_f64().unwrap_or(0.0),
        physics_us: json["per_tick_breakdown_us"]["physics_us"]
            .as_f64()
            .unwrap_or(0.0),
        barrier_us: json["per_tick_breakdown_us"]["barrier_us"]
            .as_f64()
            .unwrap_or(0.0),
        radio_us: json["per_tick_breakdown_us"]["radio_us"]
            .as_f64()
            .unwrap_or(0.0),
        deliveries: {
            let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap_or_default();
            let summary: serde_json::Value = serde_json::from_str(&summary).unwrap_or_default();
            let ticks = summary["ticks"].as_f64().unwrap_or(1.0).max(1.0);
            summary["radio_totals"]["delivered"].as_f64().unwrap_or(0.0) / ticks
        },
    })
}

/// One run of the mission `text` (`bare` for the floor), labelled `label`.
pub fn measure(
    exe: &Path,
    dir: &Path,
    label: &str,
    text: &str,
    n: usize,
    bare: bool,
) -> anyhow::Result<Cost> {
    let mission = dir.join(format!("{label}-{n}.ini"));
    std::fs::write(&mission, text)
        .with_context(|| format!("cannot write {}", mission.display()))?;
    let out = dir.join(format!("{label}-{n}"));
    let name = format!("bench-{}-{label}-{n}", std::process::id());
    let mut command = Command::new(exe);
    command
        .arg("run")
        .arg(&mission)
        .arg("--out")
        .arg(&out)
        .args(["--quiet", "--name", &name]);
    if bare {
        command.arg("--bare");
    }
    let result = command
        .output()
        .with_context(|| format!("cannot start {}", exe.display()))?;
    if !result.status.success() {
        bail!(
            "the {label} run with {n} UAVs failed ({}):\n{}",
            result.status,
            String::from_utf8_lossy(&result.stderr)
        );
    }
    read_cost(&out)
}

/// One side of a comparison: label, mission text, floor or not.
type Side<'a> = (&'a str, &'a str, bool);

/// The median run of each side of `runs` by cost per tick.
fn medians(runs: (Vec<Cost>, Vec<Cost>)) -> (Cost, Cost) {
    (median_cost(runs.0), median_cost(runs.1))
}

/// `repeat` runs of `a` and of `b` in turns, every run: the i-th of each ran one after
/// the other.
fn measure_turns(
    exe: &Path,
    dir: &Path,
    n: usize,
    repeat: usize,
    a: Side<'_>,
    b: Side<'_>,
) -> anyhow::Result<(Vec<Cost>, Vec<Cost>)> {
    let mut runs = (Vec::with_capacity(repeat), Vec::with_capacity(repeat));
    for _ in 0..repeat {
        runs.0.push(measure(exe, dir, a.0, a.1, n, a.2)?);
        runs.1.push(measure(exe, dir, b.0, b.1, n, b.2)?);
    }
    Ok(runs)
}

/// The median run by wall time, with the median of the CPU times, which need not be the
/// same run's.
fn median_cost(mut costs: Vec<Cost>) -> Cost {
    let cpu = median_of(costs.iter().map(|c| c.cpu_per_tick_us).collect());
    costs.sort_by(|x, y| x.per_tick_us.total_cmp(&y.per_tick_us));
    Cost {
        cpu_per_tick_us: cpu,
        ..costs[costs.len() / 2]
    }
}

/// What `b` adds to `a`, %, from runs taken in pairs one after the other: the mean of the
/// pairs' shares and its 95 % interval (Student's t; none from one pair). A pair's two
/// runs meet the machine in much the same state, so their share varies less than the
/// runs do, and the interval says how far the machine's noise leaves the mean uncertain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedShare {
    /// Mean of the pairs' shares, %.
    pub mean_pct: f64,
    /// Half the width of its 95 % interval, %; `None` for a single pair.
    pub half_interval_pct: Option<f64>,
    /// Pairs.
    pub pairs: usize,
}

/// The paired share of the costs `b` over `a` (the i-th of each a pair).
pub fn paired_share(a: &[f64], b: &[f64]) -> PairedShare {
    let shares: Vec<f64> = a
        .iter()
        .zip(b)
        .map(|(a, b)| 100.0 * (b / a - 1.0))
        .collect();
    let n = shares.len();
    let mean_pct = shares.iter().sum::<f64>() / n.max(1) as f64;
    let half_interval_pct = (n >= 2).then(|| {
        let var = shares.iter().map(|s| (s - mean_pct).powi(2)).sum::<f64>() / (n - 1) as f64;
        sweep::stats::t_975(n - 1) * (var / n as f64).sqrt()
    });
    PairedShare {
        mean_pct,
        half_interval_pct,
        pairs: n,
    }
}

impl std::fmt::Display for PairedShare {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.half_interval_pct {
            Some(h) => write!(
                f,
                "{:+.1} % (95 % interval {:+.1} to {:+.1} %)",
                self.mean_pct,
                self.mean_pct - h,
                self.mean_pct + h
            ),
            None => write!(f, "{:+.1} % (one pair: no interval)", self.mean_pct),
        }
    }
}

/// The median of `values` (not empty).
pub fn median_of(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// Runs the benchmark and prints its table.
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        bail!(
            "--seconds: expected a positive number, found {}",
            args.seconds
        );
    }
    if args.agents.contains(&0) {
        bail!("--agents: every size must be at least 1");
    }
    if args.repeat == 0 {
        bail!("--repeat: expected at least 1 run");
    }
    if ![400, 200, 100, 50].contains(&args.control_rate) {
        bail!(
            "--control-rate: expected 400, 200, 100 or 50 Hz, found {}",
            args.control_rate
        );
    }
    let control = args.control_rate;
    let period = u64::from(400 / control);
    let repeat = args.repeat;
    let exe = std::env::current_exe().context("cannot find the uavsim executable")?;
    let dir = match &args.keep {
        Some(dir) => dir.clone(),
        None => std::env::temp_dir().join(format!("uavsim-bench-{}", std::process::id())),
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    if let Some(n) = args.hosts {
        let outcome = hosts::run(&exe, &dir, n, args.seconds, repeat, control);
        if args.keep.is_none() {
            let _ = std::fs::remove_dir_all(&dir);
        }
        return outcome;
    }
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    println!(
        "uavsim bench: hover missions, {} s simulated each (tick 2.5 ms, controlRate {control} Hz), {cores} cores; median of {repeat} run(s)\n",
        args.seconds
    );
    println!(
        "futex: the bare futex barrier; data: it with the state and commands over iceoryx2;\n\
         floor: uavsim's bare lockstep (no physics, no control); sim: the hover mission\n"
    );
    println!(
        "{:>5} {:>9} {:>9} {:>10} {:>10} {:>8} {:>10} {:>10} {:>10} {:>9} {:>9} {:>10}",
        "N",
        "futex µs",
        "data µs",
        "floor µs/t",
        "sim µs/t",
        "sim RTF",
        "floor/data",
        "floor/sim",
        "physics µs",
        "world MB",
        "agent MB",
        "swarm MB"
    );
    let mut outcome = Ok(());
    let seconds = args.seconds;
    for &n in &args.agents {
        let hover = mission(n, seconds, "hover", true, control);
        // The floors take a barrier per control period; their figures per physics tick.
        let barriers = (model::ticks_in(seconds) / period).max(1);
        let floors = (|| {
            let mut futex = Vec::with_capacity(repeat);
            let mut data = Vec::with_capacity(repeat);
            for _ in 0..repeat {
                let per = |kind| {
                    crate::floor::measure(&exe, kind, n, barriers).map(|us| us / period as f64)
                };
                futex.push(per(crate::floor::FloorKind::Futex)?);
                data.push(per(crate::floor::FloorKind::Data)?);
            }
            Ok::<_, anyhow::Error>((median_of(futex), median_of(data)))
        })();
        let result = floors.and_then(|floors| {
            measure_turns(
                &exe,
                &dir,
                n,
                repeat,
                ("floor", &hover, true),
                ("sim", &hover, false),
            )
            .map(|runs| (floors, medians(runs)))
        });
        match result {
            Ok(((futex, data), (floor, sim))) => println!(
                "{n:>5} {futex:>9.1} {data:>9.1} {:>10.1} {:>10.1} {:>8.2} {:>10.2} {:>10.2} {:>10.1} {:>9.1} {:>9.1} {:>10.1}",
                floor.per_tick_us,
                sim.per_tick_us,
                sim.rtf,
                floor.per_tick_us / data,
                floor.per_tick_us / sim.per_tick_us,
                sim.physics_us,
                sim.world_rss / 1e6,
                sim.agent_rss / 1e6,
                sim.swarm_pss / 1e6,
            ),
            Err(e) => {
                outcome = Err(e);
                break;
            }
        }
    }
    if outcome.is_ok() && !args.radio_agents.0.is_empty() {
        println!(
            "\nradio: every UAV broadcasts its position every tick (chatter), all within range; the same mission with radio=false beside it\n"
        );
        println!(
            "{:>5} {:>14} {:>12} {:>12} {:>9} {:>16} {:>10}",
            "N", "no radio µs/t", "radio µs/t", "radio share", "RTF", "deliveries/tick", "radio MB"
        );
        for &n in &args.radio_agents.0 {
            let result = measure_turns(
                &exe,
                &dir,
                n,
                repeat,
                (
                    "quiet",
                    &mission(n, seconds, "chatter", false, control),
                    false,
                ),
                (
                    "radio",
                    &mission(n, seconds, "chatter", true, control),
                    false,
                ),
            )
            .map(medians);
            match result {
                Ok((off, on)) => println!(
                    "{n:>5} {:>14.1} {:>12.1} {:>11.0}% {:>9.2} {:>16.0} {:>10.1}",
                    off.per_tick_us,
                    on.per_tick_us,
                    100.0 * (on.per_tick_us - off.per_tick_us) / on.per_tick_us,
                    on.rtf,
                    on.deliveries,
                    on.radio_rss / 1e6,
                ),
                Err(e) => {
                    outcome = Err(e);
                    break;
                }
            }
        }
    }
    if outcome.is_ok() && !args.sensor_agents.0.is_empty() {
        outcome = sensors_table(&exe, &dir, &args.sensor_agents.0, seconds, repeat, control);
    }
    if outcome.is_ok() && !args.radio_model_agents.0.is_empty() {
        let sizes = &args.radio_model_agents.0;
        outcome = radio_model::table(&exe, &dir, sizes, seconds, repeat, control);
    }
    if outcome.is_ok() && !args.mcap_agents.0.is_empty() {
        outcome = mcap::table(&exe, &dir, &args.mcap_agents.0, seconds, repeat, control);
    }
    if outcome.is_ok() && !args.foxglove_agents.0.is_empty() {
        let sizes = &args.foxglove_agents.0;
        outcome = live::table(&exe, &dir, sizes, seconds, repeat, control);
    }
    if args.keep.is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    outcome
}

/// The sensors table: for each size, `ideal` sensors in calm air against `gps` sensors in
/// moderate wind, in turns, and what the second adds to a tick, to physics (the wind), to
/// the barrier (the agents' sensors and estimators) and to the CPU time of every process
/// (which the idle gaps of two cores waking a hundred processes disturb less).
fn sensors_table(
    exe: &Path,
    dir: &Path,
    sizes: &[usize],
    seconds: f64,
    repeat: usize,
    control: u32,
) -> anyhow::Result<()> {
    println!(
        "\nsensors: a hover at 5 m, UAVs 20 m apart; ideal sensors in calm air against gps sensors in a 5 m/s wind with moderate turbulence\n"
    );
    println!(
        "{:>5} {:>10} {:>14} {:>7} {:>13} {:>17} {:>13} {:>17} {:>10} {:>14} {:>7}",
        "N",
        "ideal µs/t",
        "realistic µs/t",
        "+ a tick",
        "ideal physics",
        "realistic physics",
        "ideal barrier",
        "realistic barrier",
        "ideal CPU",
        "realistic CPU",
        "+ CPU"
    );
    for &n in sizes {
        let (ideal_runs, real_runs) = measure_turns(
            exe,
            dir,
            n,
            repeat,
            ("ideal", &sensors_mission(n, seconds, false, control), false),
            (
                "realistic",
                &sensors_mission(n, seconds, true, control),
                false,
            ),
        )?;
        let share = |value: fn(&Cost) -> f64| {
            let of = |runs: &[Cost]| runs.iter().map(value).collect::<Vec<f64>>();
            paired_share(&of(&ideal_runs), &of(&real_runs))
        };
        let (wall, cpu) = (share(|c| c.per_tick_us), share(|c| c.cpu_per_tick_us));
        let (ideal, real) = (median_cost(ideal_runs), median_cost(real_runs));
        println!(
            "{n:>5} {:>10.1} {:>14.1} {:>6.1}% {:>13.1} {:>17.1} {:>13.1} {:>17.1} {:>10.1} {:>14.1} {:>6.1}%",
            ideal.per_tick_us,
            real.per_tick_us,
            100.0 * (real.per_tick_us / ideal.per_tick_us - 1.0),
            ideal.physics_us,
            real.physics_us,
            ideal.barrier_us,
            real.barrier_us,
            ideal.cpu_per_tick_us,
            real.cpu_per_tick_us,
            100.0 * (real.cpu_per_tick_us / ideal.cpu_per_tick_us - 1.0),
        );
        println!(
            "{:>5} the share by pairs of runs ({} pairs): a tick {wall}, CPU {cpu}",
            "", wall.pairs
        );
    }
    let alone = sensing::measure();
    println!(
        "\none UAV's gps sensors and estimator alone, a tick: {:.0} ns with warm caches, {:.0} ns after 32 MiB of other writes (as an agent woken among many meets them)",
        alone.warm_ns, alone.cold_ns
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_realistic_sensors_mission_differs_from_the_ideal_one_only_in_sensors_and_wind() {
        let ideal = sensors_mission(4, 2.0, false, 400);
        let realistic = sensors_mission(4, 2.0, true, 400);
        assert!(
            !ideal.contains("[Sensors]") && !ideal.contains("[Wind]"),
            "{ideal}"
        );
        assert!(
            realistic.contains("\n[Sensors]\npreset=gps\n"),
            "{realistic}"
        );
        assert!(realistic.contains("\n[Wind]\nspeed=5\n"), "{realistic}");
        assert!(realistic.starts_with(&ideal), "{realistic}");
        // Four UAVs on a grid 20 m apart.
        assert!(ideal.contains("4\\initialPos=@Point(20 20)"), "{ideal}");
    }

    #[test]
    fn a_paired_share_is_the_mean_of_the_pairs_with_its_t_interval() {
        // Shares of 1, 2 and 3 %: mean 2, standard deviation 1, t(2) = 4.303.
        let share = paired_share(&[100.0, 200.0, 400.0], &[101.0, 204.0, 412.0]);
        assert!((share.mean_pct - 2.0).abs() < 1e-9, "{share:?}");
        let half = share.half_interval_pct.unwrap();
        assert!((half - 4.3027 / 3f64.sqrt()).abs() < 1e-9, "{share:?}");
        assert_eq!(share.pairs, 3);
        assert_eq!(share.to_string(), "+2.0 % (95 % interval -0.5 to +4.5 %)");
        // The same share in every pair: no uncertainty.
        let same = paired_share(&[10.0, 20.0], &[11.0, 22.0]);
        assert!(same.half_interval_pct.unwrap() < 1e-9, "{same:?}");
        // One pair gives a share and says it has no interval.
        let one = paired_share(&[10.0], &[9.0]);
        assert_eq!(one.half_interval_pct, None);
        assert_eq!(one.to_string(), "-10.0 % (one pair: no interval)");
    }
}
