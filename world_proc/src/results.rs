//! Results of a run: what is recorded while it flies and the files written at the end.
//!
//! Every file but `timing.json` depends only on the mission and its seed, so two runs give
//! the same bytes. Wall-clock figures live in `timing.json` alone.

use crate::physics::UavState;
use glam::DVec3;
use protocol::frames::heading_deg_from_yaw;
use protocol::mission::Mission;
use protocol::wire::AgentStatus;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Errors of [`write_all`].
#[derive(Debug, thiserror::Error)]
pub enum ResultsError {
    /// A file or folder could not be written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The path.
        path: PathBuf,
        /// The reason.
        source: std::io::Error,
    },
    /// The plot could not be drawn.
    #[error("cannot draw {path}: {detail}")]
    Plot {
        /// The path.
        path: PathBuf,
        /// What the plotting library reported.
        detail: String,
    },
}

/// What became of one UAV.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentRecord {
    /// Mission id.
    pub id: u32,
    /// Final status.
    pub status: AgentStatus,
    /// Why it left the run, in words; `None` while alive.
    pub cause: Option<String>,
    /// Tick at which it left the run.
    pub death_tick: Option<u64>,
    /// Simulated time at which it left the run, s.
    pub death_time_s: Option<f64>,
    /// Last known position of its centre, m.
    pub final_position_m: [f64; 3],
    /// Path length flown while alive, m.
    pub distance_flown_m: f64,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RunEnd {
    /// It reached the mission's duration.
    Completed,
    /// It was interrupted (SIGINT or SIGTERM); results cover the ticks up to then.
    Interrupted,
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
    /// UAVs alive at the end.
    pub agents_alive: usize,
    /// Every UAV, in mission order.
    pub agents: Vec<AgentRecord>,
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
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// Peak resident memory of the world process, bytes.
    pub world_peak_rss_bytes: u64,
    /// Peak resident memory of the largest agent process, bytes.
    pub agent_peak_rss_bytes: u64,
}

/// Rounds to micrometres (or micro-units) so files read well; the value is deterministic
/// either way.
fn micro(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// Records the trajectory rows and per-agent distances while the run flies.
pub struct Recorder {
    interval_ticks: u64,
    csv: String,
    last_position: Vec<Option<DVec3>>,
    distance_m: Vec<f64>,
    /// Positions per agent for the plot: (x, y).
    tracks: Vec<Vec<(f64, f64)>>,
}

/// Header of `trajectories.csv`.
pub const TRAJECTORY_HEADER: &str =
    "time_s,agent_id,status,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,roll_deg,pitch_deg,heading_deg\n";

impl Recorder {
    /// A recorder for `agents` UAVs writing a row every `interval_ticks`.
    pub fn new(agents: usize, interval_ticks: u64) -> Self {
        Self {
            interval_ticks: interval_ticks.max(1),
            csv: TRAJECTORY_HEADER.to_string(),
            last_position: vec![None; agents],
            distance_m: vec![0.0; agents],
            tracks: vec![Vec::new(); agents],
        }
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

    /// Writes the row of the live UAV in `slot` at `tick`.
    pub fn row(&mut self, tick: u64, slot: usize, id: u32, status: AgentStatus, s: &UavState) {
        let (yaw, pitch, roll) = s.world_from_body.to_euler(glam::EulerRot::ZYX);
        let p = s.position_m;
        let v = s.vel_in_world_m_s;
        // Writing to a String cannot fail.
        let _ = writeln!(
            self.csv,
            "{:.4},{id},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.2},{:.2},{:.2}",
            protocol::sim_time_s(tick),
            status.as_str(),
            p.x,
            p.y,
            p.z,
            v.x,
            v.y,
            v.z,
            roll.to_degrees(),
            pitch.to_degrees(),
            heading_deg_from_yaw(yaw),
        );
        self.tracks[slot].push((p.x, p.y));
    }

    /// Path length flown by `slot` so far, m.
    pub fn distance_m(&self, slot: usize) -> f64 {
        micro(self.distance_m[slot])
    }

    /// The recorded (x, y) track of every slot.
    pub fn tracks(&self) -> &[Vec<(f64, f64)>] {
        &self.tracks
    }
}

/// Rounds a position for the summary.
pub fn rounded(p: DVec3) -> [f64; 3] {
    [micro(p.x), micro(p.y), micro(p.z)]
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), ResultsError> {
    std::fs::write(path, bytes).map_err(|source| ResultsError::Write {
        path: path.to_path_buf(),
        source,
    })
}

fn json(value: &impl Serialize) -> Vec<u8> {
    // Serialising plain data structs to JSON cannot fail.
    let mut bytes = serde_json::to_vec_pretty(value).unwrap_or_default();
    bytes.push(b'\n');
    bytes
}

/// Writes `mission.json`, `summary.json`, `trajectories.csv`, `trajectories.png` and
/// `timing.json` into `dir`, creating it.
pub fn write_all(
    dir: &Path,
    mission: &Mission,
    summary: &Summary,
    recorder: &Recorder,
    timing: &Timing,
) -> Result<(), ResultsError> {
    std::fs::create_dir_all(dir).map_err(|source| ResultsError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    write(&dir.join("mission.json"), &json(mission))?;
    write(&dir.join("summary.json"), &json(summary))?;
    write(&dir.join("trajectories.csv"), recorder.csv.as_bytes())?;
    write(&dir.join("timing.json"), &json(timing))?;
    let png = dir.join("trajectories.png");
    crate::plot::trajectories(&png, mission, summary, recorder.tracks()).map_err(|detail| {
        ResultsError::Plot {
            path: png.clone(),
            detail,
        }
    })?;
    Ok(())
}
