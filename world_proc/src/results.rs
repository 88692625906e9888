//! Results of a run: what the summary and timing say, what is recorded while it flies (its
//! CSV files flushed at least every [`FLUSH_INTERVAL_S`] simulated, through
//! [`crate::files`]), and the records handed over at its end, when [`crate::output`] writes
//! the JSON files and the plots.
//!
//! Every file but `timing.json` depends only on the mission and its seed, so two runs give
//! the same bytes. Wall-clock figures live in `timing.json` alone.

mod foxglove;
mod sensing;

pub(crate) use crate::files::{CsvStream, Spool};
pub use crate::files::{FLUSH_INTERVAL_S, ResultsError};
pub use foxglove::{FoxgloveStream, MCAP_FILE, SampleExtras};
pub use sensing::{EstimationError, EstimationTally, WindMet, WindTally};

use crate::coverage::{Coverage, CoverageSummary};
use crate::physics::UavState;
use glam::DVec3;
use model::frames::heading_deg_from_yaw;
use model::mission::Mission;
use model::outcome::DeathCause;
use model::radio::RadioCounters;
use model::wire::AgentStatus;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// Radio counters on each channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChannelCounters {
    /// On the short-range channel between UAVs.
    pub short_range: RadioCounters,
    /// On the long-range channel to and from the base station.
    pub long_range: RadioCounters,
}

/// What became of one UAV (or of the base station, which has no body).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentRecord {
    /// Mission id.
    pub id: u32,
    /// Final status.
    pub status: AgentStatus,
    /// Why it left the run: `collision`, `terrain`, `propeller`, `battery`, `software`,
    /// `crashed`, `hung`, `manual` or `protocol`; `None` while alive.
    pub cause: Option<DeathCause>,
    /// The same in words.
    pub cause_detail: Option<String>,
    /// For a collision: the other UAV's id.
    pub collided_with: Option<u32>,
    /// Tick at which it left the run.
    pub death_tick: Option<u64>,
    /// Simulated time at which it left the run, s.
    pub death_time_s: Option<f64>,
    /// Where it was then, m.
    pub death_position_m: Option<[f64; 3]>,
    /// Faults injected into it, in order.
    pub faults: Vec<FaultRecord>,
    /// Last known position of its centre, m.
    pub final_position_m: [f64; 3],
    /// Path length flown while alive, m.
    pub distance_flown_m: f64,
    /// Energy drawn from its battery while alive, Wh.
    pub energy_used_wh: f64,
    /// Its radio counters; `None` when the mission runs without a radio.
    pub radio: Option<RadioCounters>,
    /// Its counters on each channel, under the `logDistance` model only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radio_channels: Option<ChannelCounters>,
    /// Commands in its name from another process's publisher, dropped; written only when
    /// some came.
    #[serde(skip_serializing_if = "is_zero")]
    pub foreign_commands: u64,
    /// How far its state estimate was from the truth; written only for a UAV of a mission
    /// in which some UAV has sensors other than `ideal`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimation_error: Option<EstimationError>,
    /// The wind it met; written only for a UAV of a mission with `[Wind]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wind: Option<WindMet>,
}

/// A fault injected into an agent.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultRecord {
    /// What failed.
    pub kind: model::mission::FaultKind,
    /// When.
    pub tick: u64,
    /// When, s.
    pub time_s: f64,
    /// For a propeller: which motor.
    pub motor: Option<u8>,
    /// `scheduled` (mission file) or `random` (a rate).
    pub origin: &'static str,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RunEnd {
    /// It reached the mission's duration.
    Completed,
    /// It was interrupted (SIGINT or SIGTERM); results cover the ticks up to then.
    Interrupted,
    /// A process the run cannot go on without failed (the radio); see `failure`.
    Failed,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The mission file.
    pub mission: String,
    /// `missionType`.
    pub mission_type: String,
    /// The seed.
    pub seed: u64,
    /// How the run ended.
    pub end: RunEnd,
    /// Ticks stepped.
    pub ticks: u64,
    /// Simulated time reached, s.
    pub sim_time_s: f64,
    /// Why the run failed, when it did.
    pub failure: Option<String>,
    /// UAVs alive at the end.
    pub agents_alive: usize,
    /// Every UAV, in mission order.
    pub agents: Vec<AgentRecord>,
    /// The base station, when the mission has one.
    pub base_station: Option<AgentRecord>,
    /// The radio's counters summed over every agent; `None` without a radio.
    pub radio_totals: Option<RadioCounters>,
    /// The swarm metrics' means and extremes, with `swarmMetrics=true` only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub swarm: Option<crate::world::SwarmSummary>,
    /// Those on each channel, under the `logDistance` model only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radio_channel_totals: Option<ChannelCounters>,
    /// The closest two live UAVs in the air came; `None` when two never flew at once.
    pub closest_approach: Option<ClosestApproach>,
    /// The coverage indexes, scored from what the base station received; `None` for a
    /// mission without areas, base station or radio.
    pub coverage: Option<CoverageSummary>,
    /// Commands dropped for not coming from the publisher of the slot they name, or for
    /// naming a slot the run does not have (the agents' counts, plus those); written only
    /// when some came.
    #[serde(skip_serializing_if = "is_zero")]
    pub foreign_commands: u64,
}

/// For counts that `summary.json` leaves out while zero.
fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// The closest two live UAVs in the air came during the run (centre to centre).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClosestApproach {
    /// Distance, m.
    pub distance_m: f64,
    /// When it first happened, s.
    pub time_s: f64,
    /// The two UAVs' ids.
    pub agents: [u32; 2],
}

/// `timing.json`: the only wall-clock figures of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Timing {
    /// Wall time from start to the first tick (spawning, connecting), s.
    pub startup_s: f64,
    /// Wall time of the tick loop, s.
    pub wall_s: f64,
    /// Ticks stepped.
    pub ticks: u64,
    /// Mean wall time per tick, µs.
    pub per_tick_us: f64,
    /// Mean CPU time per tick of the world and every child still running at the end
    /// (agents, radio), all cores together, µs: what a tick costs the machine, which idle
    /// cores and other load disturb less than the wall time (0 when the loop broke off).
    pub cpu_per_tick_us: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// Where a tick's time goes, µs per tick on average.
    pub per_tick_breakdown_us: TickCost,
    /// Peak resident memory of the world process, bytes.
    pub world_peak_rss_bytes: u64,
    /// Peak resident memory of the largest agent process, bytes.
    pub agent_peak_rss_bytes: u64,
    /// Peak resident memory of the radio process, bytes (0 without a radio).
    pub radio_peak_rss_bytes: u64,
    /// The memory the run's processes use together at its end: the sum of their
    /// proportional set sizes (`Pss`, shared pages divided among those that share them),
    /// world, agents and radio, bytes.
    pub swarm_pss_bytes: u64,
    /// Ticks at which the radio was woken.
    pub radio_ticks_woken: u64,
    /// Ticks at which the radio had nothing to route or deliver and was left asleep.
    pub radio_ticks_asleep: u64,
}

/// Wall time of the parts of a tick, µs (totals while running, per tick in `timing.json`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct TickCost {
    /// Step 1: copying and publishing the state.
    pub state_us: f64,
    /// Step 2: the radio routing and delivering (zero on ticks it sleeps through).
    pub radio_us: f64,
    /// Step 3: waiting for every agent's command (the agents' own work happens here).
    pub barrier_us: f64,
    /// Step 4: motors and rapier.
    pub physics_us: f64,
}

impl TickCost {
    /// Totals divided by `ticks`.
    pub fn per_tick(&self, ticks: u64) -> Self {
        let n = ticks.max(1) as f64;
        Self {
            state_us: self.state_us / n,
            radio_us: self.radio_us / n,
            barrier_us: self.barrier_us / n,
            physics_us: self.physics_us / n,
        }
    }
}

/// Rounds to micrometres (or micro-units) so files read well; the value is deterministic
/// either way.
pub fn micro(x: f64) -> f64 {
    // Adding zero turns a rounded -0.0 into 0.0.
    (x * 1e6).round() / 1e6 + 0.0
}

/// Roll, pitch and compass heading of `s`, degrees, as a trajectory row prints them (the
/// heading in [0, 360) even once rounded to two decimals).
pub(crate) fn attitude_deg(s: &UavState) -> [f64; 3] {
    let (yaw, pitch, roll) = s.world_from_body.to_euler(glam::EulerRot::ZYX);
    [
        roll.to_degrees(),
        pitch.to_degrees(),
        heading_2dp(heading_deg_from_yaw(yaw)),
    ]
}

/// A heading in [0, 360) that stays below 360 once printed with two decimals.
fn heading_2dp(heading_deg: f64) -> f64 {
    if heading_deg >= 359.995 {
        0.0
    } else {
        heading_deg
    }
}

/// `x` with `decimals` digits, never as "-0.00": written where it is formatted, without a
/// `String` of its own.
pub(crate) fn fixed(x: f64, decimals: usize) -> Fixed {
    Fixed { x, decimals }
}

/// A number as [`fixed`] prints it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fixed {
    x: f64,
    decimals: usize,
}

/// Below this the rounded integer's digits are exactly what `{:.*}` prints of the rounded
/// value: the value is the double nearest `n / 10^decimals`, less than half a last decimal
/// away (its ulp stays under 10^-decimals up to 2^52 · 10^-decimals).
const FIXED_EXACT_BELOW: f64 = 1e15;

impl std::fmt::Display for Fixed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let decimals = self.decimals;
        let scale = 10f64.powi(decimals as i32);
        let n = (self.x * scale).round();
        // The integer's digits: Rust's exact float formatting (Grisu, else Dragon) costs a
        // microsecond a field, and trajectories.csv has a dozen fields a row. NaN fails the
        // comparison and goes the general way, as do huge values.
        if n.abs() < FIXED_EXACT_BELOW && decimals <= 18 {
            let digits = n.abs() as u64;
            // A rounded -0 prints as 0 (the `+ 0.0` below).
            let sign = if n < 0.0 { "-" } else { "" };
            if decimals == 0 {
                return write!(f, "{sign}{digits}");
            }
            let unit = 10u64.pow(decimals as u32);
            return write!(f, "{sign}{}.{:0decimals$}", digits / unit, digits % unit);
        }
        write!(f, "{:.*}", decimals, n / scale + 0.0)
    }
}

/// Records the trajectory rows, the radio's totals and per-agent distances while the run
/// flies; the rows go to their files as they come (once [`Recorder::open`]ed).
pub struct Recorder {
    interval_ticks: u64,
    last_position: Vec<Option<DVec3>>,
    distance_m: Vec<f64>,
    /// `trajectories.csv`; `None` for a run that writes no results, and once finished.
    csv: Option<CsvStream>,
    /// The exact (x, y) of every row, per slot, for the plot.
    tracks: Option<Spool>,
    /// `radio_traffic.csv`, with a radio.
    traffic: Option<TrafficRecorder>,
    /// Rows carry the UAV's estimated position beside the true one.
    estimates: bool,
}

/// Header of `trajectories.csv`.
pub const TRAJECTORY_HEADER: &str = "time_s,agent_id,status,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,roll_deg,pitch_deg,heading_deg,battery\n";

/// Header of `trajectories.csv` in a mission with sensors: the estimated position follows
/// the true one.
pub const TRAJECTORY_HEADER_WITH_ESTIMATES: &str = "time_s,agent_id,status,x_m,y_m,z_m,est_x_m,est_y_m,est_z_m,vx_m_s,vy_m_s,vz_m_s,roll_deg,pitch_deg,heading_deg,battery\n";

impl Recorder {
    /// A recorder for `agents` UAVs writing a row every `interval_ticks`; it writes no file
    /// until opened.
    pub fn new(agents: usize, interval_ticks: u64) -> Self {
        Self {
            interval_ticks: interval_ticks.max(1),
            last_position: vec![None; agents],
            distance_m: vec![0.0; agents],
            csv: None,
            tracks: None,
            traffic: None,
            estimates: false,
        }
    }

    /// Rows from now on carry the estimated position (call before [`Recorder::open`]).
    pub fn with_estimates(mut self) -> Self {
        self.estimates = true;
        self
    }

    /// True when rows carry the estimated position.
    pub fn has_estimates(&self) -> bool {
        self.estimates
    }

    /// Creates `dir` and starts `trajectories.csv` and, with a radio, `radio_traffic.csv`
    /// in it.
    pub fn open(&mut self, dir: &Path, radio: Traffic) -> Result<(), ResultsError> {
        std::fs::create_dir_all(dir).map_err(|source| ResultsError::Write {
            path: dir.to_path_buf(),
            source,
        })?;
        let header = if self.estimates {
            TRAJECTORY_HEADER_WITH_ESTIMATES
        } else {
            TRAJECTORY_HEADER
        };
        self.csv = Some(CsvStream::create(dir, "trajectories.csv", header)?);
        self.tracks = Some(Spool::create(dir, "tracks", self.distance_m.len(), 2)?);
        let header = match radio {
            Traffic::None => None,
            Traffic::Counters => Some(TRAFFIC_HEADER.to_string()),
            Traffic::WithCauses => Some(format!("{},{CAUSES_HEADER}\n", TRAFFIC_HEADER.trim_end())),
        };
        if let Some(header) = header {
            self.traffic = Some(TrafficRecorder {
                csv: CsvStream::create(dir, "radio_traffic.csv", &header)?,
                last: None,
                causes: radio == Traffic::WithCauses,
            });
        }
        Ok(())
    }

    /// Accumulates the distance flown by the live UAV in `slot`.
    pub fn track(&mut self, slot: usize, position_m: DVec3) {
        if let Some(last) = self.last_position[slot] {
            self.distance_m[slot] += (position_m - last).length();
        }
        self.last_position[slot] = Some(position_m);
    }

    /// True when `tick` gets a row.
    pub fn due(&self, tick: u64) -> bool {
        tick.is_multiple_of(self.interval_ticks)
    }

    /// Writes the row of the live UAV in `slot` at `tick`; with estimates, `estimate_m` is
    /// what it believed at `tick` (empty fields when it sent none for that tick).
    pub fn row(
        &mut self,
        tick: u64,
        slot: usize,
        id: u32,
        status: AgentStatus,
        s: &UavState,
        estimate_m: Option<[f64; 3]>,
    ) {
        let Some(csv) = self.csv.as_mut() else {
            return;
        };
        let [roll_deg, pitch_deg, heading_deg] = attitude_deg(s);
        let p = s.position_m;
        let v = s.vel_in_world_m_s;
        let with_estimates = self.estimates;
        csv.row(|line| {
            // Writing to a String cannot fail.
            let _ = write!(
                line,
                "{},{id},{},{},{},{},",
                fixed(model::sim_time_s(tick), 4),
                status.as_str(),
                fixed(p.x, 4),
                fixed(p.y, 4),
                fixed(p.z, 4),
            );
            match (with_estimates, estimate_m) {
                (false, _) => {}
                (true, Some([x, y, z])) => {
                    let _ = write!(line, "{},{},{},", fixed(x, 4), fixed(y, 4), fixed(z, 4));
                }
                (true, None) => line.push_str(",,,"),
            }
            let _ = writeln!(
                line,
                "{},{},{},{},{},{},{}",
                fixed(v.x, 4),
                fixed(v.y, 4),
                fixed(v.z, 4),
                fixed(roll_deg, 2),
                fixed(pitch_deg, 2),
                fixed(heading_deg, 2),
                fixed(s.battery_fraction, 4),
            );
        });
        if let Some(tracks) = self.tracks.as_mut() {
            tracks.push(slot, &[p.x, p.y]);
        }
    }

    /// Every row of `tick` is written: the file is flushed when a flush is due.
    pub fn rows_done(&mut self, tick: u64) {
        if let Some(csv) = self.csv.as_mut() {
            csv.tick_done(tick);
        }
    }

    /// Writes the row of `radio_traffic.csv` of `tick` from every agent's `counters`, once
    /// per tick.
    pub fn traffic_row(&mut self, tick: u64, counters: &[RadioCounters]) {
        if let Some(traffic) = self.traffic.as_mut() {
            traffic.row_once(tick, counters);
        }
    }

    /// Path length flown by `slot` so far, m.
    pub fn distance_m(&self, slot: usize) -> f64 {
        micro(self.distance_m[slot])
    }

    /// The recorded (x, y) track of `slot`, exact, for the plot.
    pub fn track_of(&self, slot: usize) -> Result<Vec<(f64, f64)>, ResultsError> {
        let Some(tracks) = &self.tracks else {
            return Ok(Vec::new());
        };
        let xy = tracks.read(slot)?;
        Ok(xy.chunks_exact(2).map(|p| (p[0], p[1])).collect())
    }

    /// The first write of the run that failed, once: the world ends the run at once.
    pub fn take_error(&mut self) -> Option<ResultsError> {
        let csv = self.csv.as_mut().and_then(CsvStream::take_error);
        csv.or_else(|| self.traffic.as_mut().and_then(|t| t.csv.take_error()))
            .or_else(|| self.tracks.as_mut().and_then(Spool::take_error))
    }

    /// Flushes and closes every CSV file (each one, whatever another's fate); the first
    /// error of the run not yet taken, if any.
    pub(crate) fn finish_files(&mut self) -> Result<(), ResultsError> {
        let csv = self.csv.take().map_or(Ok(()), CsvStream::finish);
        let traffic = self.traffic.take().map_or(Ok(()), |t| t.csv.finish());
        let tracks = self.tracks.as_mut().and_then(Spool::take_error);
        csv.and(traffic).and(tracks.map_or(Ok(()), Err))
    }
}

/// Header of `radio_traffic.csv`: counters summed over every agent, cumulative.
pub const TRAFFIC_HEADER: &str = "time_s,sent,delivered,lost_out_of_range,lost_loss_draw,lost_receiver_dead,\
refused_over_size,refused_over_rate,rejected_malformed_uplink,received,received_malformed\n";

/// The columns `radio_traffic.csv` adds under the `logDistance` model: its causes of loss.
pub const CAUSES_HEADER: &str = "lost_below_sensitivity,lost_blocked,lost_faded,lost_collided,lost_queue_overflow,lost_channel_access";

/// Which `radio_traffic.csv` a run writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Traffic {
    /// None: the mission has no radio.
    None,
    /// Today's counters.
    Counters,
    /// With the `logDistance` model's causes of loss after them.
    WithCauses,
}

impl Traffic {
    /// The file of a mission's radio.
    pub fn of(radio: &model::mission::RadioParams) -> Self {
        match (radio.enabled, radio.propagation.phy()) {
            (false, _) => Self::None,
            (true, None) => Self::Counters,
            (true, Some(_)) => Self::WithCauses,
        }
    }
}

/// Writes the radio's totals over time.
struct TrafficRecorder {
    csv: CsvStream,
    last: Option<u64>,
    /// The row ends with the causes of [`CAUSES_HEADER`].
    causes: bool,
}

impl TrafficRecorder {
    /// Writes the row of `tick` from every agent's `counters`, once per tick.
    fn row_once(&mut self, tick: u64, counters: &[RadioCounters]) {
        if self.last == Some(tick) {
            return;
        }
        self.last = Some(tick);
        let t = totals(counters);
        let causes = self.causes;
        self.csv.row(|line| {
            let _ = write!(
                line,
                "{},{},{},{},{},{},{},{},{},{},{}",
                fixed(model::sim_time_s(tick), 4),
                t.sent,
                t.delivered,
                t.lost_out_of_range,
                t.lost_loss_draw,
                t.lost_receiver_dead,
                t.refused_over_size,
                t.refused_over_rate,
                t.rejected_malformed_uplink,
                t.received,
                t.received_malformed,
            );
            if causes {
                let _ = write!(
                    line,
                    ",{},{},{},{},{},{}",
                    t.lost_below_sensitivity,
                    t.lost_blocked,
                    t.lost_faded,
                    t.lost_collided,
                    t.lost_queue_overflow,
                    t.lost_channel_access
                );
            }
            line.push('\n');
        });
        self.csv.tick_done(tick);
    }
}

/// Counters summed over every agent.
pub fn totals(counters: &[RadioCounters]) -> RadioCounters {
    let mut total = RadioCounters::default();
    for c in counters {
        total.add(c);
    }
    total
}

/// Rounds a position for the summary.
pub fn rounded(p: DVec3) -> [f64; 3] {
    [micro(p.x), micro(p.y), micro(p.z)]
}

/// Bytes a run of `mission` writes in its results, roughly: the rows of `trajectories.csv`
/// (about 100 bytes, 130 with estimates), of `radio_traffic.csv` and `coverage.csv`, and the
/// plots and JSON files. For a warning before the first tick, not a bound.
pub fn estimated_bytes(mission: &Mission) -> u64 {
    let samples = (mission.duration_s / mission.sample_interval_s.max(model::TICK_S)).ceil();
    let samples = if samples.is_finite() {
        samples as u64 + 1
    } else {
        u64::MAX
    };
    let estimates = mission.agents.iter().any(|a| a.sensors.is_some());
    let row_bytes = if estimates { 130 } else { 100 };
    let trajectories = samples.saturating_mul(mission.agents.len() as u64 * row_bytes);
    let traffic = if mission.radio.enabled {
        samples.saturating_mul(60)
    } else {
        0
    };
    let coverage = if mission.areas.is_empty() {
        0
    } else {
        samples.saturating_mul(80)
    };
    let plots_and_json = 1_000_000;
    trajectories
        .saturating_add(traffic)
        .saturating_add(coverage)
        .saturating_add(plots_and_json)
}

/// What was recorded while the run flew, handed over for writing.
pub struct Records {
    /// Trajectories, radio totals and distances.
    pub recorder: Recorder,
    /// Coverage, for a mission with areas and a base station.
    pub coverage: Option<Coverage>,
    /// The swarm metrics, with `swarmMetrics=true`.
    pub swarm: Option<crate::world::SwarmRecorder>,
    /// `run.mcap`, with `mcap=true`: finished with the summary.
    pub mcap: Option<FoxgloveStream>,
}

impl Records {
    /// The first write of the run that failed, once ([`Recorder::take_error`], and coverage's).
    pub fn take_error(&mut self) -> Option<ResultsError> {
        self.recorder
            .take_error()
            .or_else(|| self.coverage.as_mut().and_then(Coverage::take_error))
            .or_else(|| self.swarm.as_mut().and_then(|s| s.take_error()))
            .or_else(|| self.mcap.as_mut().and_then(FoxgloveStream::take_error))
    }

    /// Closes the CSV files of a run whose writes failed: each ends at its last complete row.
    /// Errors are not reported: the first is, already.
    pub fn close_after_failure(mut self) {
        let _ = self.recorder.finish_files();
        if let Some(mcap) = self.mcap.take() {
            let _ = mcap.finish(None);
        }
        if let Some(swarm) = self.swarm.as_mut() {
            let _ = swarm.finish();
        }
        if let Some(coverage) = self.coverage.as_mut() {
            let _ = coverage.finish_files();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_never_print_as_negative_zero() {
        assert_eq!(fixed(-0.00001, 4).to_string(), "0.0000");
        assert_eq!(fixed(-0.5, 2).to_string(), "-0.50");
        assert_eq!(micro(-1e-9).to_string(), "0");
        assert_eq!(fixed(heading_2dp(359.999), 2).to_string(), "0.00");
    }

    /// What `fixed` printed when it went through Rust's float formatting every time.
    fn by_float_formatting(x: f64, decimals: usize) -> String {
        let scale = 10f64.powi(decimals as i32);
        format!("{:.*}", decimals, (x * scale).round() / scale + 0.0)
    }

    #[test]
    fn fixed_prints_what_float_formatting_prints() {
        let special = [
            0.0,
            -0.0,
            0.00005,
            -0.00005,
            0.000049999,
            0.005,
            -0.005,
            1.00005,
            2.675,
            1e-300,
            -1e-300,
            9.99995,
            99999.99995,
            1e10,
            -1e10,
            1e11 - 1e-4,
            1e11,
            1e13,
            4.5e15,
            1e20,
            -1e20,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            f64::EPSILON,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for decimals in [0, 1, 2, 4, 6] {
            for &x in &special {
                assert_eq!(
                    fixed(x, decimals).to_string(),
                    by_float_formatting(x, decimals),
                    "{x:e} with {decimals} decimals"
                );
            }
        }
        // Every magnitude a result meets, and each side of the fast path's bound.
        let mut rng = model::rng::Rng::for_stream(7, 1);
        for _ in 0..200_000 {
            let exponent = rng.uniform_in(-8.0, 17.0);
            let sign = if rng.chance(0.5) { -1.0 } else { 1.0 };
            let x = sign * 10f64.powf(exponent) * rng.uniform();
            for decimals in [2, 4] {
                assert_eq!(
                    fixed(x, decimals).to_string(),
                    by_float_formatting(x, decimals),
                    "{x:e} with {decimals} decimals"
                );
            }
        }
        // Halfway cases of the rounding itself.
        for k in -20_000i64..20_000 {
            let x = k as f64 / 1e4 + 0.00005;
            assert_eq!(fixed(x, 4).to_string(), by_float_formatting(x, 4), "{x:e}");
            let x = k as f64 / 100.0 + 0.005;
            assert_eq!(fixed(x, 2).to_string(), by_float_formatting(x, 2), "{x:e}");
        }
    }
}
