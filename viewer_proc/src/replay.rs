//! A finished run played back from its results folder (`uavsim view --replay RESULTS`):
//! the mission from `mission.json`, every UAV's state at every sample from
//! `trajectories.csv`, the deaths from `summary.json`. Read-only: what the window shows of
//! a live run, with a clock of its own to play, pause, speed up and scrub.
//!
//! A sample's states are what the CSV says: position, velocity, attitude (to its 0.01°),
//! battery. The rest of a live `BodyState` (motor thrusts, body rates, faults) is not in the
//! results and reads zero. A dead UAV lies where `summary.json` says it came to rest, from
//! the tick of its death. The coverage cells come from `run.mcap`'s grids (one a second)
//! when the run wrote one (`mcap=true`); without it the replay has no coverage overlay.

use crate::session::Snapshot;
use glam::{DQuat, EulerRot};
use model::mission::Mission;
use model::wire::{AgentStatus, BodyState, NO_BASE_STATION, RunPhase, StateHeader};
use protocol::control::{AgentStatusEntry, AreaCells, CoverageCells, RunStatus, bits_of};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Playback speeds offered, times real time.
pub const SPEEDS: [f64; 8] = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 64.0];

/// Why a results folder cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// A file of the folder could not be read.
    #[error("cannot read {path}: {detail}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        detail: String,
    },
    /// A line of trajectories.csv does not parse.
    #[error("{path} line {line}: {detail}")]
    Row {
        /// The CSV.
        path: PathBuf,
        /// Its line, from 1.
        line: usize,
        /// What is wrong.
        detail: String,
    },
    /// The CSV holds no row.
    #[error("{0}: no rows to replay")]
    NoRows(PathBuf),
}

/// How a UAV ended, from summary.json.
#[derive(Debug, Clone, PartialEq)]
struct Death {
    tick: u64,
    status: AgentStatus,
    cause: String,
    rest_m: [f64; 3],
}

/// One sample of the CSV: its tick, and each live UAV's slot, state and (with sensors)
/// estimated position.
#[derive(Debug, Clone, PartialEq)]
struct Sample {
    tick: u64,
    rows: Vec<(usize, BodyState, Option<[f64; 3]>)>,
}

/// The replay's clock: where it is, whether it plays, how fast.
#[derive(Debug, Clone, PartialEq)]
pub struct Clock {
    /// Simulated time shown, s.
    pub t_s: f64,
    /// Playing, or paused.
    pub playing: bool,
    /// Simulated seconds per wall second.
    pub speed: f64,
    last: Option<Instant>,
}

/// A finished run, loaded ([module docs](self)).
pub struct Replay {
    /// The run's name: its folder's.
    pub run: String,
    /// The resolved mission.
    pub mission: Mission,
    /// The clock.
    pub clock: Clock,
    samples: Vec<Sample>,
    /// By slot.
    deaths: Vec<Option<Death>>,
    base_station: Option<Death>,
    /// From run.mcap: the coverage at each grid's tick, in order.
    coverage: Vec<(u64, CoverageCells)>,
}

impl Replay {
    /// Loads the results folder `dir`.
    pub fn load(dir: &Path) -> Result<Self, ReplayError> {
        let read = |name: &str| {
            let path = dir.join(name);
            std::fs::read_to_string(&path).map_err(|e| ReplayError::Read {
                path,
                detail: e.to_string(),
            })
        };
        let bad_json = |name: &str, e: serde_json::Error| ReplayError::Read {
            path: dir.join(name),
            detail: e.to_string(),
        };
        let mission: Mission = serde_json::from_str(&read("mission.json")?)
            .map_err(|e| bad_json("mission.json", e))?;
        let summary: serde_json::Value = serde_json::from_str(&read("summary.json")?)
            .map_err(|e| bad_json("summary.json", e))?;
        let csv_path = dir.join("trajectories.csv");
        let samples = parse_samples(&csv_path, &read("trajectories.csv")?, &mission)?;
        let (deaths, base_station) = parse_deaths(&summary, &mission);
        // The overlay is a bonus: a log that cannot be read leaves the replay without it.
        let coverage = match std::fs::read(dir.join("run.mcap")) {
            Ok(bytes) => coverage_of_log(&bytes).unwrap_or_else(|detail| {
                eprintln!(
                    "uavsim: warning: {}: {detail}; the replay shows no coverage",
                    dir.join("run.mcap").display()
                );
                Vec::new()
            }),
            Err(_) => Vec::new(),
        };
        let run = dir.file_name().map_or_else(
            || dir.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        Ok(Self {
            run,
            mission,
            clock: Clock {
                t_s: 0.0,
                playing: true,
                speed: 1.0,
                last: None,
            },
            samples,
            deaths,
            base_station,
            coverage,
        })
    }

    /// The coverage at `t_s` (the last grid at or before it), when the run logged one.
    pub fn coverage_at(&self, t_s: f64) -> Option<&CoverageCells> {
        let tick = model::ticks_in(t_s.max(0.0));
        let i = self.coverage.partition_point(|(t, _)| *t <= tick);
        self.coverage.get(i.checked_sub(1)?).map(|(_, c)| c)
    }

    /// Simulated time of the last sample, s.
    pub fn end_s(&self) -> f64 {
        self.samples
            .last()
            .map_or(0.0, |s| model::sim_time_s(s.tick))
    }

    /// Moves the clock on by the wall time since the last call, while playing; it stops at
    /// the end.
    pub fn advance(&mut self, now: Instant) {
        if let (true, Some(last)) = (self.clock.playing, self.clock.last) {
            let dt = (now - last).as_secs_f64() * self.clock.speed;
            self.clock.t_s = (self.clock.t_s + dt).min(self.end_s());
            if self.clock.t_s >= self.end_s() {
                self.clock.playing = false;
            }
        }
        self.clock.last = Some(now);
    }

    /// Sets the time shown, within the run.
    pub fn seek(&mut self, t_s: f64) {
        self.clock.t_s = t_s.clamp(0.0, self.end_s());
    }

    /// The state at the last sample at or before `t_s`: every UAV, in slot order.
    pub fn snapshot_at(&self, t_s: f64) -> Snapshot {
        let tick = model::ticks_in(t_s.max(0.0));
        let i = self
            .samples
            .partition_point(|s| s.tick <= tick)
            .saturating_sub(1);
        let sample = &self.samples[i];
        let mut bodies: Vec<BodyState> = self
            .mission
            .agents
            .iter()
            .enumerate()
            .map(|(slot, a)| match &self.deaths[slot] {
                Some(d) if d.tick <= sample.tick => BodyState {
                    agent_id: a.id,
                    status: d.status as u8,
                    position_m: d.rest_m,
                    world_from_body_xyzw: [0.0, 0.0, 0.0, 1.0],
                    ..BodyState::default()
                },
                _ => BodyState {
                    agent_id: a.id,
                    status: AgentStatus::Alive as u8,
                    position_m: a.initial_pos_m,
                    world_from_body_xyzw: [0.0, 0.0, 0.0, 1.0],
                    battery_fraction: 1.0,
                    ..BodyState::default()
                },
            })
            .collect();
        for (slot, b, _) in &sample.rows {
            if let Some(body) = bodies.get_mut(*slot) {
                *body = *b;
            }
        }
        let last = i + 1 == self.samples.len();
        let base_station = match (&self.mission.base_station, &self.base_station) {
            (None, _) => NO_BASE_STATION,
            (Some(_), Some(d)) if d.tick <= sample.tick => u32::from(d.status as u8),
            (Some(_), _) => u32::from(AgentStatus::Alive as u8),
        };
        Snapshot {
            header: StateHeader {
                tick: sample.tick,
                sim_time_s: model::sim_time_s(sample.tick),
                phase: if last {
                    RunPhase::Finished
                } else {
                    RunPhase::Paused
                } as u32,
                body_count: bodies.len() as u32,
                base_station,
                flags: 0,
            },
            bodies,
        }
    }

    /// The status panels show at `snapshot`: every agent's status and cause, and with
    /// sensors its estimate.
    pub fn status_at(&self, snapshot: &Snapshot) -> RunStatus {
        let tick = snapshot.header.tick;
        let i = self
            .samples
            .partition_point(|s| s.tick <= tick)
            .saturating_sub(1);
        let mut estimates = vec![None; self.mission.agents.len()];
        for (slot, _, e) in &self.samples[i].rows {
            if let Some(x) = estimates.get_mut(*slot) {
                *x = *e;
            }
        }
        let estimate = |slot: usize| estimates.get(slot).copied().flatten();
        let entry = |id: u32, death: Option<&Death>, base_station: bool, estimate_m| {
            let dead = death.filter(|d| d.tick <= tick);
            AgentStatusEntry {
                id,
                status: dead
                    .map_or(AgentStatus::Alive, |d| d.status)
                    .as_str()
                    .to_string(),
                cause: dead.map(|d| d.cause.clone()),
                base_station,
                mode: None,
                setpoint: None,
                radio: None,
                manual: false,
                estimate_m: if dead.is_some() { None } else { estimate_m },
            }
        };
        let mut agents: Vec<AgentStatusEntry> = self
            .mission
            .agents
            .iter()
            .zip(&self.deaths)
            .enumerate()
            .map(|(slot, (a, d))| entry(a.id, d.as_ref(), false, estimate(slot)))
            .collect();
        if let Some(b) = &self.mission.base_station {
            agents.push(entry(b.id, self.base_station.as_ref(), true, None));
        }
        RunStatus {
            run: self.run.clone(),
            tick,
            sim_time_s: snapshot.header.sim_time_s,
            duration_s: self.mission.duration_s,
            paused: !self.clock.playing,
            pace: self.clock.speed,
            agents,
        }
    }
}

/// The samples of trajectories.csv (`text`, read from `path`).
fn parse_samples(path: &Path, text: &str, mission: &Mission) -> Result<Vec<Sample>, ReplayError> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|c| *c == name)
            .ok_or_else(|| ReplayError::Row {
                path: path.to_path_buf(),
                line: 1,
                detail: format!("no column '{name}'"),
            })
    };
    let names = [
        "time_s",
        "agent_id",
        "x_m",
        "y_m",
        "z_m",
        "vx_m_s",
        "vy_m_s",
        "vz_m_s",
        "roll_deg",
        "pitch_deg",
        "heading_deg",
        "battery",
    ];
    let at: Vec<usize> = names.iter().map(|n| column(n)).collect::<Result<_, _>>()?;
    // With sensors: the estimate, empty where the UAV sent none.
    let est: Option<[usize; 3]> = match ["est_x_m", "est_y_m", "est_z_m"].map(&column) {
        [Ok(x), Ok(y), Ok(z)] => Some([x, y, z]),
        _ => None,
    };
    let slot_of: std::collections::HashMap<u32, usize> = mission
        .agents
        .iter()
        .enumerate()
        .map(|(slot, a)| (a.id, slot))
        .collect();
    let mut samples: Vec<Sample> = Vec::new();
    for (i, line) in lines.enumerate() {
        let row_error = |detail: String| ReplayError::Row {
            path: path.to_path_buf(),
            line: i + 2,
            detail,
        };
        let fields: Vec<&str> = line.split(',').collect();
        let number = |k: usize| -> Result<f64, ReplayError> {
            let text = fields.get(at[k]).copied().unwrap_or_default();
            text.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| row_error(format!("{} '{text}' is not a number", names[k])))
        };
        let tick = model::ticks_in(number(0)?);
        let id_text = fields.get(at[1]).copied().unwrap_or_default();
        let slot = id_text
            .parse::<u32>()
            .ok()
            .and_then(|id| slot_of.get(&id).copied())
            .ok_or_else(|| row_error(format!("agent_id '{id_text}' is no UAV of the mission")))?;
        let [roll, pitch, heading] = [number(8)?, number(9)?, number(10)?];
        let yaw = (90.0 - heading).to_radians();
        let q = DQuat::from_euler(EulerRot::ZYX, yaw, pitch.to_radians(), roll.to_radians());
        let body = BodyState {
            agent_id: mission.agents[slot].id,
            status: AgentStatus::Alive as u8,
            position_m: [number(2)?, number(3)?, number(4)?],
            world_from_body_xyzw: [q.x, q.y, q.z, q.w],
            vel_in_world_m_s: [number(5)?, number(6)?, number(7)?],
            battery_fraction: number(11)? as f32,
            ..BodyState::default()
        };
        let estimate = est.and_then(|cols| {
            let v = cols.map(|c| fields.get(c).and_then(|t| t.parse::<f64>().ok()));
            Some([v[0]?, v[1]?, v[2]?])
        });
        match samples.last_mut() {
            Some(s) if s.tick == tick => s.rows.push((slot, body, estimate)),
            Some(s) if s.tick > tick => {
                return Err(row_error(format!(
                    "time goes back from tick {} to {tick}",
                    s.tick
                )));
            }
            _ => samples.push(Sample {
                tick,
                rows: vec![(slot, body, estimate)],
            }),
        }
    }
    if samples.is_empty() {
        return Err(ReplayError::NoRows(path.to_path_buf()));
    }
    Ok(samples)
}

/// The coverage cells of a run's log: its `/coverage/area_<id>` grids (0 open, 1 lost,
/// 2 held, 3 held again after a loss), by tick, every area of a tick together.
fn coverage_of_log(bytes: &[u8]) -> Result<Vec<(u64, CoverageCells)>, String> {
    let grids = mcap_log::reader::messages(bytes, |t| t.starts_with("/coverage/area_"))
        .map_err(|e| e.to_string())?;
    let mut out: Vec<(u64, CoverageCells)> = Vec::new();
    for m in grids {
        let id: u32 = m.topic["/coverage/area_".len()..]
            .parse()
            .map_err(|_| format!("topic {} names no area", m.topic))?;
        let grid: serde_json::Value =
            serde_json::from_slice(&m.data).map_err(|e| format!("{}: {e}", m.topic))?;
        let cells = grid["data"]
            .as_str()
            .and_then(foxglove_msgs::base64_decode)
            .ok_or_else(|| format!("{}: no cells", m.topic))?;
        let cell_size_m = grid["cell_size"]["x"].as_f64().unwrap_or(0.0);
        let area = AreaCells {
            id,
            held: bits_of(cells.iter().map(|&v| v >= 2)),
            lost: bits_of(cells.iter().map(|&v| v == 1 || v == 3)),
        };
        // Log times are whole ticks (model::sim_time_ns).
        let tick = m.log_time_ns / model::sim_time_ns(1);
        match out.last_mut() {
            Some((t, c)) if *t == tick => c.areas.push(area),
            _ => out.push((
                tick,
                CoverageCells {
                    cell_size_m,
                    areas: vec![area],
                },
            )),
        }
    }
    Ok(out)
}

/// Each UAV's death (by slot) and the base station's, from summary.json.
fn parse_deaths(
    summary: &serde_json::Value,
    mission: &Mission,
) -> (Vec<Option<Death>>, Option<Death>) {
    let of = |a: &serde_json::Value| -> Option<Death> {
        let status = match a["status"].as_str()? {
            "dead" => AgentStatus::Dead,
            "crashed" => AgentStatus::Crashed,
            "hung" => AgentStatus::Hung,
            _ => return None,
        };
        let tick = a["death_tick"].as_u64()?;
        let at = |v: &serde_json::Value| -> Option<[f64; 3]> {
            let v = v.as_array()?;
            Some([
                v.first()?.as_f64()?,
                v.get(1)?.as_f64()?,
                v.get(2)?.as_f64()?,
            ])
        };
        // The base station has no body: where it rests is never drawn.
        let rest_m = at(&a["final_position_m"])
            .or_else(|| at(&a["death_position_m"]))
            .unwrap_or_default();
        let cause = match (a["cause"].as_str(), a["cause_detail"].as_str()) {
            (Some(c), Some(d)) => format!("{c}: {d}"),
            (Some(c), None) => c.to_string(),
            _ => String::new(),
        };
        Some(Death {
            tick,
            status,
            cause,
            rest_m,
        })
    };
    let entry = |id: u32| {
        summary["agents"]
            .as_array()?
            .iter()
            .find(|a| a["id"].as_u64() == Some(u64::from(id)))
    };
    let uavs = mission
        .agents
        .iter()
        .map(|a| entry(a.id).and_then(of))
        .collect();
    // summary.json keeps the base station apart from the UAVs.
    let base = mission
        .base_station
        .as_ref()
        .and_then(|_| of(&summary["base_station"]));
    (uavs, base)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_csv_attitude_turns_back_into_the_orientation_it_was_printed_from() {
        // The CSV's convention: ZYX Euler angles, heading = 90° − yaw (compass).
        let q = DQuat::from_euler(EulerRot::ZYX, 0.7, -0.2, 0.1);
        let (yaw, pitch, roll) = q.to_euler(EulerRot::ZYX);
        let heading = model::frames::heading_deg_from_yaw(yaw);
        let back = DQuat::from_euler(EulerRot::ZYX, (90.0 - heading).to_radians(), pitch, roll);
        assert!(q.dot(back).abs() > 1.0 - 1e-12, "{q:?} {back:?}");
    }
}
