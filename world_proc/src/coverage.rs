//! The paper's performance indexes, scored by the world from what the base station actually
//! received (the pictures in its inbox), never from what the UAVs believe.
//!
//! Every UAV's camera photographs the ground under it on the mission's camera cadence; the
//! world computes the same pictures from the true state. When a UAV dies, the cells it alone
//! photographed (no live UAV has them) and the base station does not hold are *lost*; those
//! the base station receives later, from a UAV sent back for them, are *recovered*.

use crate::results::{CsvStream, ResultsError, Spool};
use protocol::coverage::{AreaGrid, CameraSpec, FlockMessage};
use protocol::mission::Mission;
use protocol::radio::InFrame;
use protocol::wire::{AgentStatus, BodyState};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// One area in `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AreaCoverage {
    /// `areaId`.
    pub id: u32,
    /// Cells in the area.
    pub cells: usize,
    /// Fraction the base station holds at the end.
    pub covered_fraction: f64,
    /// Area the base station holds, m².
    pub covered_area_m2: f64,
}

/// The coverage indexes of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CoverageSummary {
    /// Side of a cell, m.
    pub cell_size_m: f64,
    /// Every area.
    pub areas: Vec<AreaCoverage>,
    /// Fraction of all cells the base station holds at the end.
    pub total_fraction: f64,
    /// Simulated time at which the base station held 90 % of all cells, s.
    pub time_to_90_s: Option<f64>,
    /// … 99 %.
    pub time_to_99_s: Option<f64>,
    /// … every cell.
    pub time_to_100_s: Option<f64>,
    /// Ground whose only pictures died with a failed UAV, m².
    pub lost_area_m2: f64,
    /// Of that, what the base station received later, m².
    pub recovered_area_m2: f64,
}

/// Coverage at one sampled tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Simulated time, s.
    pub time_s: f64,
    /// Fraction of each area the base station holds.
    pub area_fractions: Vec<f64>,
    /// Fraction of all cells.
    pub total_fraction: f64,
    /// Lost so far, m².
    pub lost_area_m2: f64,
    /// Recovered so far, m².
    pub recovered_area_m2: f64,
}

impl Sample {
    /// Numbers in the spooled record of a sample with `areas` areas.
    fn width(areas: usize) -> usize {
        areas + 4
    }

    /// Time, area fractions, total, lost, recovered.
    fn to_record(&self) -> Vec<f64> {
        let mut r = Vec::with_capacity(Self::width(self.area_fractions.len()));
        r.push(self.time_s);
        r.extend_from_slice(&self.area_fractions);
        r.extend([
            self.total_fraction,
            self.lost_area_m2,
            self.recovered_area_m2,
        ]);
        r
    }

    /// The sample of a record of [`Sample::to_record`] (at least 4 numbers).
    fn from_record(r: &[f64]) -> Self {
        let n = r.len().saturating_sub(4);
        let at = |i: usize| r.get(i).copied().unwrap_or(0.0);
        Self {
            time_s: at(0),
            area_fractions: r.get(1..1 + n).unwrap_or_default().to_vec(),
            total_fraction: at(1 + n),
            lost_area_m2: at(2 + n),
            recovered_area_m2: at(3 + n),
        }
    }
}

/// Scores coverage as the run goes.
pub struct Coverage {
    grids: Vec<AreaGrid>,
    camera: CameraSpec,
    base_slot: u32,
    /// Per area, per cell: the first (UAV id, tick) of a picture of it at the base station.
    received: Vec<Vec<Option<(u32, u64)>>>,
    received_count: usize,
    total_cells: usize,
    /// Per UAV slot, per area, per cell: photographed.
    photographed: Vec<Vec<Vec<bool>>>,
    lost: Vec<Vec<bool>>,
    recovered: Vec<Vec<bool>>,
    lost_cells: usize,
    recovered_cells: usize,
    reached: [Option<u64>; 3],
    /// The header of `coverage.csv`.
    header: String,
    /// `coverage.csv`, once opened; `None` again once finished.
    csv: Option<CsvStream>,
    /// Every sample, exact, for the plot (one key, the numbers of a sample a record).
    samples: Option<Spool>,
    frames: Vec<InFrame>,
}

impl Coverage {
    /// The scorer of `mission`, when it has areas to explore and a base station on the radio.
    pub fn new(mission: &Mission) -> Option<Self> {
        if mission.areas.is_empty() || mission.base_station.is_none() || !mission.radio.enabled {
            return None;
        }
        let grids: Vec<AreaGrid> = AreaGrid::all(&mission.areas, mission.camera.cell_size_m);
        let empty = |grids: &[AreaGrid]| {
            grids
                .iter()
                .map(|g| vec![false; g.len()])
                .collect::<Vec<_>>()
        };
        let mut header = "time_s".to_string();
        for a in &mission.areas {
            let _ = write!(header, ",area_{}_fraction", a.id);
        }
        header.push_str(",total_fraction,lost_area_m2,recovered_area_m2\n");
        Some(Self {
            camera: mission.camera,
            base_slot: mission.agents.len() as u32,
            received: grids.iter().map(|g| vec![None; g.len()]).collect(),
            received_count: 0,
            total_cells: grids.iter().map(AreaGrid::len).sum(),
            photographed: (0..mission.agents.len()).map(|_| empty(&grids)).collect(),
            lost: empty(&grids),
            recovered: empty(&grids),
            lost_cells: 0,
            recovered_cells: 0,
            reached: [None; 3],
            header,
            csv: None,
            samples: None,
            frames: Vec::new(),
            grids,
        })
    }

    /// Starts `coverage.csv` in `dir` (which exists); until then samples are scored and
    /// not written.
    pub fn open(&mut self, dir: &Path) -> Result<(), ResultsError> {
        self.csv = Some(CsvStream::create(dir, "coverage.csv", &self.header)?);
        self.samples = Some(Spool::create(
            dir,
            "coverage",
            1,
            Sample::width(self.grids.len()),
        )?);
        Ok(())
    }

    /// The slot whose inbox the world reads.
    pub fn base_slot(&self) -> u32 {
        self.base_slot
    }

    /// The buffer the inbox of the base station is read into.
    pub fn frames_buffer(&mut self) -> &mut Vec<InFrame> {
        &mut self.frames
    }

    /// Every live UAV photographs the ground under it on the camera's cadence.
    pub fn observe_state(&mut self, tick: u64, bodies: &[BodyState]) {
        for (slot, body) in bodies.iter().enumerate() {
            let [x, y, z] = body.position_m;
            if body.status() != AgentStatus::Alive || !self.camera.takes_picture(tick, z) {
                continue;
            }
            let half = self.camera.half_footprint_m(z);
            for (grid, cells) in self.grids.iter().zip(self.photographed[slot].iter_mut()) {
                grid.cells_under(x, y, half, |c| cells[c] = true);
            }
        }
    }

    /// The frames the base station received at `tick` (in the frames buffer): its pictures.
    pub fn observe_base_frames(&mut self, tick: u64) {
        let frames = std::mem::take(&mut self.frames);
        for frame in &frames {
            let Ok(FlockMessage::Pictures { pictures }) =
                postcard::from_bytes::<FlockMessage>(&frame.bytes)
            else {
                continue;
            };
            for p in pictures {
                let [x, y, z] = p.position_m.map(f64::from);
                let half = self.camera.half_footprint_m(z);
                for a in 0..self.grids.len() {
                    let mut cells = Vec::new();
                    self.grids[a].cells_under(x, y, half, |c| cells.push(c));
                    for c in cells {
                        if self.received[a][c].is_none() {
                            self.received[a][c] = Some((frame.from, tick));
                            self.received_count += 1;
                            if self.lost[a][c] && !self.recovered[a][c] {
                                self.recovered[a][c] = true;
                                self.recovered_cells += 1;
                            }
                        }
                    }
                }
            }
        }
        self.frames = frames;
    }

    /// The UAV in `slot` died: what only it had photographed, and the base station does not
    /// hold, is lost.
    pub fn on_death(&mut self, slot: usize, alive: &[bool]) {
        for a in 0..self.grids.len() {
            for c in 0..self.grids[a].len() {
                if !self.photographed[slot][a][c]
                    || self.received[a][c].is_some()
                    || self.lost[a][c]
                {
                    continue;
                }
                let elsewhere = (0..self.photographed.len())
                    .any(|o| o != slot && alive[o] && self.photographed[o][a][c]);
                if !elsewhere {
                    self.lost[a][c] = true;
                    self.lost_cells += 1;
                }
            }
        }
    }

    fn fraction(&self) -> f64 {
        self.received_count as f64 / self.total_cells.max(1) as f64
    }

    fn cell_area(&self) -> f64 {
        self.grids.first().map_or(0.0, AreaGrid::cell_area_m2)
    }

    /// A row of `coverage.csv` at `tick`; also notes the first time 90, 99 and 100 % held.
    pub fn sample(&mut self, tick: u64) {
        let total = self.fraction();
        for (k, level) in [0.9, 0.99, 1.0].iter().enumerate() {
            if self.reached[k].is_none() && total >= *level - 1e-12 {
                self.reached[k] = Some(tick);
            }
        }
        let cell = self.cell_area();
        let sample = Sample {
            time_s: protocol::sim_time_s(tick),
            area_fractions: self
                .received
                .iter()
                .map(|r| r.iter().filter(|c| c.is_some()).count() as f64 / r.len().max(1) as f64)
                .collect(),
            total_fraction: total,
            lost_area_m2: self.lost_cells as f64 * cell,
            recovered_area_m2: self.recovered_cells as f64 * cell,
        };
        if let Some(csv) = self.csv.as_mut() {
            csv.row(|line| {
                let _ = write!(line, "{:.4}", sample.time_s);
                for f in &sample.area_fractions {
                    let _ = write!(line, ",{f:.6}");
                }
                let _ = writeln!(
                    line,
                    ",{total:.6},{:.1},{:.1}",
                    sample.lost_area_m2, sample.recovered_area_m2
                );
            });
            csv.tick_done(tick);
        }
        if let Some(samples) = self.samples.as_mut() {
            samples.push(0, &sample.to_record());
        }
    }

    /// Every sample written, in time order, read back exact for the plot.
    pub fn samples(&self) -> Result<Vec<Sample>, ResultsError> {
        let Some(samples) = &self.samples else {
            return Ok(Vec::new());
        };
        let width = Sample::width(self.grids.len());
        Ok(samples
            .read(0)?
            .chunks_exact(width)
            .map(Sample::from_record)
            .collect())
    }

    /// Flushes and closes `coverage.csv`; the first error of the run, if any.
    pub(crate) fn finish_files(&mut self) -> Result<(), ResultsError> {
        if let Some(csv) = self.csv.take() {
            csv.finish()?;
        }
        match self.samples.as_mut() {
            Some(samples) => samples.check(),
            None => Ok(()),
        }
    }

    /// The indexes.
    pub fn summary(&self) -> CoverageSummary {
        let cell = self.cell_area();
        let micro = |x: f64| (x * 1e6).round() / 1e6;
        CoverageSummary {
            cell_size_m: self.camera.cell_size_m,
            areas: self
                .grids
                .iter()
                .zip(&self.received)
                .map(|(g, r)| {
                    let n = r.iter().filter(|c| c.is_some()).count();
                    AreaCoverage {
                        id: g.area.id,
                        cells: g.len(),
                        covered_fraction: micro(n as f64 / g.len().max(1) as f64),
                        covered_area_m2: micro(n as f64 * cell),
                    }
                })
                .collect(),
            total_fraction: micro(self.fraction()),
            time_to_90_s: self.reached[0].map(protocol::sim_time_s),
            time_to_99_s: self.reached[1].map(protocol::sim_time_s),
            time_to_100_s: self.reached[2].map(protocol::sim_time_s),
            lost_area_m2: micro(self.lost_cells as f64 * cell),
            recovered_area_m2: micro(self.recovered_cells as f64 * cell),
        }
    }

    /// The cells held and lost, for the control channel.
    pub fn snapshot(&self) -> protocol::control::CoverageCells {
        use protocol::control::{AreaCells, bits_of};
        protocol::control::CoverageCells {
            cell_size_m: self.camera.cell_size_m,
            areas: self
                .grids
                .iter()
                .enumerate()
                .map(|(a, g)| AreaCells {
                    id: g.area.id,
                    held: bits_of(self.received[a].iter().map(Option::is_some)),
                    lost: bits_of(self.lost[a].iter().copied()),
                })
                .collect(),
        }
    }

    /// For the map: per area, per cell, who covered it and when, and whether it was lost or
    /// recovered.
    pub fn cells(
        &self,
    ) -> impl Iterator<Item = (&AreaGrid, usize, Option<(u32, u64)>, bool, bool)> {
        self.grids.iter().enumerate().flat_map(move |(a, g)| {
            (0..g.len()).map(move |c| {
                (
                    g,
                    c,
                    self.received[a][c],
                    self.lost[a][c],
                    self.recovered[a][c],
                )
            })
        })
    }
}
