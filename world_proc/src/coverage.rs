//! The paper's performance indexes, scored by the world from what the base station actually
//! received, never from what the UAVs believe or say.
//!
//! The camera is a sensor the world simulates: a UAV asks for a picture in its command, and
//! the world takes it from the UAV's true pose at that tick ([`Coverage::take_picture`]) and
//! issues its id. A picture counts once a report carrying its id ([`model::camera`])
//! reaches the base station from a UAV that held the id when it sent the report: the taker,
//! or a UAV a valid report carrying it had reached before ([`Coverage::observe_inbox`]
//! follows reports to every receiver). Any other id at the base station is *forged*: it
//! scores nothing and is counted. When a UAV dies, the cells it alone photographed (no live
//! UAV has them) and the base station does not hold are *lost*; those the base station
//! receives later, from a UAV sent back for them, are *recovered*.

use crate::files::{CsvStream, ResultsError, Spool};
use model::camera::{PictureId, decode_report, is_report};
use model::coverage::Area;
use model::coverage::{AreaGrid, CameraSpec, footprint};
use model::mission::Mission;
use model::radio::{InboxHeader, InboxRow};
use model::wire::{AgentStatus, BodyState};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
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
    /// Pictures the world took for the UAVs' cameras.
    pub pictures_taken: u64,
    /// Of those, the ones a valid report brought to the base station.
    pub pictures_delivered: u64,
    /// Distinct (sender, id) pairs of ids in reports at the base station that the sender did
    /// not hold: never issued, or issued to another UAV and never relayed to it.
    pub forged_pictures: u64,
    /// The same by sender, for the agents that sent any, by id.
    pub forged_pictures_by_agent: Vec<AgentForgeries>,
}

/// One sender's forged picture ids in `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentForgeries {
    /// The sender's agent id.
    pub id: u32,
    /// Distinct ids it reported without holding them.
    pub forged_pictures: u64,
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

/// A picture the world took: when, and from where (the true pose).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Taken {
    tick: u64,
    position_m: [f64; 3],
}

/// One UAV's camera as the world counts it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct CameraLog {
    taken: u32,
    last_tick: Option<u64>,
}

/// Scores coverage as the run goes.
pub struct Coverage {
    grids: Vec<AreaGrid>,
    camera: CameraSpec,
    /// Agent ids by slot: the UAVs, then the base station.
    ids: Vec<u32>,
    base_slot: u32,
    /// Per area, per cell: the first (taker's id, tick) of a picture of it at the base station.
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
    /// Every picture taken, by id.
    pictures: BTreeMap<PictureId, Taken>,
    /// Per UAV slot.
    cameras: Vec<CameraLog>,
    /// (id, agent) → the first tick a valid report carrying the id reached that agent.
    relayed: BTreeMap<(PictureId, u32), u64>,
    /// Pictures a valid report brought to the base station.
    delivered: BTreeSet<PictureId>,
    /// (sender, id) of every forged id that reached the base station.
    forged: BTreeSet<(u32, PictureId)>,
}

impl Coverage {
    /// The scorer of `mission`, when it has areas to explore and a base station on the radio.
    pub fn new(mission: &Mission) -> Option<Self> {
        let base = mission.base_station.as_ref()?;
        if mission.areas.is_empty() || !mission.radio.enabled {
            return None;
        }
        let mut ids: Vec<u32> = mission.agents.iter().map(|a| a.id).collect();
        ids.push(base.id);
        Some(Self::of(&mission.areas, mission.camera, ids))
    }

    /// The scorer of `areas` with `camera`, for the agents `ids` by slot, the last the base
    /// station.
    pub fn of(areas: &[Area], camera: CameraSpec, ids: Vec<u32>) -> Self {
        let grids: Vec<AreaGrid> = AreaGrid::all(areas, camera.cell_size_m);
        let empty = |grids: &[AreaGrid]| {
            grids
                .iter()
                .map(|g| vec![false; g.len()])
                .collect::<Vec<_>>()
        };
        let mut header = "time_s".to_string();
        for a in areas {
            let _ = write!(header, ",area_{}_fraction", a.id);
        }
        header.push_str(",total_fraction,lost_area_m2,recovered_area_m2\n");
        let uavs = ids.len().saturating_sub(1);
        Self {
            camera,
            base_slot: uavs as u32,
            ids,
            received: grids.iter().map(|g| vec![None; g.len()]).collect(),
            received_count: 0,
            total_cells: grids.iter().map(AreaGrid::len).sum(),
            photographed: (0..uavs).map(|_| empty(&grids)).collect(),
            lost: empty(&grids),
            recovered: empty(&grids),
            lost_cells: 0,
            recovered_cells: 0,
            reached: [None; 3],
            header,
            csv: None,
            samples: None,
            pictures: BTreeMap::new(),
            cameras: vec![CameraLog::default(); uavs],
            relayed: BTreeMap::new(),
            delivered: BTreeSet::new(),
            forged: BTreeSet::new(),
            grids,
        }
    }

    /// The slot of the base station.
    pub fn base_slot(&self) -> u32 {
        self.base_slot
    }

    /// The UAV in `slot`, whose true state at `tick` is `body`, asked for its picture number
    /// `seq`: the world takes it when the camera allows ([`model::camera::check`], the
    /// rule the agent applied) and `seq` is the next number, and returns its id.
    pub fn take_picture(
        &mut self,
        slot: usize,
        tick: u64,
        seq: u32,
        body: &BodyState,
    ) -> Option<PictureId> {
        let agent = *self.ids.get(slot)?;
        let log = self.cameras.get_mut(slot)?;
        if body.status() != AgentStatus::Alive
            || Some(seq) != log.taken.checked_add(1)
            || model::camera::check(&self.camera, tick, body.position_m[2], log.last_tick).is_err()
        {
            return None;
        }
        log.taken = seq;
        log.last_tick = Some(tick);
        let id = PictureId { agent, seq };
        self.pictures.insert(
            id,
            Taken {
                tick,
                position_m: body.position_m,
            },
        );
        for (grid, cells) in self.grids.iter().zip(self.photographed[slot].iter_mut()) {
            footprint(grid, &self.camera, body.position_m, |c| cells[c] = true);
        }
        Some(id)
    }

    /// True when `agent` held picture `id` at `tick`: it took it by then, or a valid report
    /// carrying it had reached it.
    fn held(&self, id: PictureId, agent: u32, tick: u64) -> bool {
        self.pictures.get(&id).is_some_and(|p| {
            p.tick <= tick
                && (id.agent == agent || self.relayed.get(&(id, agent)).is_some_and(|t| *t <= tick))
        })
    }

    /// The inbox of `tick` (every receiver's row): each picture report, to whoever it
    /// reached. At the base station (unless it is dead: it never reads it) an id the sender
    /// held when it sent the report scores its picture's true footprint, any other is
    /// forged; at a UAV the ids the sender held are relayed to it.
    pub fn observe_inbox(
        &mut self,
        tick: u64,
        header: &InboxHeader,
        payload: &[u8],
        base_alive: bool,
    ) {
        for receiver in 0..header.receiver_count {
            let to_base = receiver == self.base_slot;
            let Some(&to) = self.ids.get(receiver as usize) else {
                break;
            };
            if to_base && !base_alive {
                continue;
            }
            // A broken inbox is the radio's fault; the agents count it, nothing scores.
            let Ok(row) = InboxRow::new(header, payload, receiver) else {
                return;
            };
            for frame in row.frames().map_while(Result::ok) {
                if !is_report(frame.bytes) {
                    continue;
                }
                let Ok((report, _note)) = decode_report(frame.bytes) else {
                    continue;
                };
                for id in report.ids {
                    let held = self.held(id, frame.from, frame.sent_tick);
                    if to_base && held {
                        self.score(id, tick);
                    } else if to_base {
                        self.forged.insert((frame.from, id));
                    } else if held {
                        self.relayed.entry((id, to)).or_insert(tick);
                    }
                }
            }
        }
    }

    /// Picture `id` is at the base station at `tick`: the cells under it are received.
    fn score(&mut self, id: PictureId, tick: u64) {
        let Some(p) = self.pictures.get(&id).copied() else {
            return;
        };
        if !self.delivered.insert(id) {
            return;
        }
        for a in 0..self.grids.len() {
            let mut cells = Vec::new();
            footprint(&self.grids[a], &self.camera, p.position_m, |c| {
                cells.push(c)
            });
            for c in cells {
                if self.received[a][c].is_none() {
                    self.received[a][c] = Some((id.agent, tick));
                    self.received_count += 1;
                    if self.lost[a][c] && !self.recovered[a][c] {
                        self.recovered[a][c] = true;
                        self.recovered_cells += 1;
                    }
                }
            }
        }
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
            time_s: model::sim_time_s(tick),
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

    /// The first write of the run that failed, once.
    pub fn take_error(&mut self) -> Option<ResultsError> {
        let csv = self.csv.as_mut().and_then(CsvStream::take_error);
        csv.or_else(|| self.samples.as_mut().and_then(Spool::take_error))
    }

    /// Flushes and closes `coverage.csv`; the first error of the run not yet taken, if any.
    pub(crate) fn finish_files(&mut self) -> Result<(), ResultsError> {
        let csv = self.csv.take().map_or(Ok(()), CsvStream::finish);
        let samples = self.samples.as_mut().and_then(Spool::take_error);
        csv.and(samples.map_or(Ok(()), Err))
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
            time_to_90_s: self.reached[0].map(model::sim_time_s),
            time_to_99_s: self.reached[1].map(model::sim_time_s),
            time_to_100_s: self.reached[2].map(model::sim_time_s),
            lost_area_m2: micro(self.lost_cells as f64 * cell),
            recovered_area_m2: micro(self.recovered_cells as f64 * cell),
            pictures_taken: self.pictures.len() as u64,
            pictures_delivered: self.delivered.len() as u64,
            forged_pictures: self.forged.len() as u64,
            forged_pictures_by_agent: self.forged_by_agent(),
        }
    }

    /// Forged ids by sender, in id order.
    fn forged_by_agent(&self) -> Vec<AgentForgeries> {
        let mut by: BTreeMap<u32, u64> = BTreeMap::new();
        for (sender, _) in &self.forged {
            *by.entry(*sender).or_default() += 1;
        }
        by.into_iter()
            .map(|(id, forged_pictures)| AgentForgeries {
                id,
                forged_pictures,
            })
            .collect()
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

#[cfg(test)]
mod tests {
    use super::*;
    use model::camera::{PictureReport, encode_report};
    use model::radio::{Channel, InboxBuilder};

    /// UAVs 1, 2 and 3 (slots 0 to 2) and the base station 100 (slot 3) over a 40 m square.
    fn coverage() -> Coverage {
        let area = Area {
            id: 1,
            center_m: [0.0, 0.0],
            size_m: [40.0, 40.0],
            heading_deg: 0.0,
        };
        Coverage::of(&[area], CameraSpec::default(), vec![1, 2, 3, 100])
    }

    fn body(position_m: [f64; 3]) -> BodyState {
        BodyState {
            position_m,
            ..BodyState::default()
        }
    }

    fn id(agent: u32, seq: u32) -> PictureId {
        PictureId { agent, seq }
    }

    /// The inbox of one tick: (sender id, sent tick, ids, receiver slots), a report each.
    fn deliver(c: &mut Coverage, tick: u64, frames: &[(u32, u64, &[PictureId], &[u32])]) {
        let mut inbox = InboxBuilder::default();
        inbox.begin(4, frames.len());
        for (k, (from, sent, ids, to)) in frames.iter().enumerate() {
            let report = PictureReport { ids: ids.to_vec() };
            // The note claims a picture from 1 km up: it must not matter.
            let note = vec![[0.0f32, 0.0, 1000.0]; ids.len()];
            let bytes = encode_report(&report, &note).unwrap();
            let f = inbox.add_frame(*from, Channel::LongRange, false, *sent, k as u32, &bytes);
            inbox.deliver_to(f, to);
        }
        let (header, payload) = inbox.finish(tick);
        let payload = payload.to_vec();
        c.observe_inbox(tick, &header, &payload, true);
    }

    fn received(c: &Coverage) -> usize {
        c.received_count
    }

    /// The cells a picture from `p` shows.
    fn cells_of(c: &Coverage, p: [f64; 3]) -> usize {
        let mut n = 0;
        footprint(&c.grids[0], &c.camera, p, |_| n += 1);
        n
    }

    #[test]
    fn the_camera_takes_pictures_by_its_rules_and_numbers_them() {
        let mut c = coverage();
        let high = body([-10.0, 0.0, 6.0]);
        assert_eq!(c.take_picture(0, 0, 1, &high), Some(id(1, 1)));
        // Too soon, a number out of turn, too low, or dead: refused, nothing counted.
        assert_eq!(c.take_picture(0, 1, 2, &high), None);
        assert_eq!(c.take_picture(0, 400, 3, &high), None);
        assert_eq!(c.take_picture(0, 400, 2, &body([0.0, 0.0, 1.0])), None);
        let dead = BodyState {
            status: AgentStatus::Dead.into(),
            ..high
        };
        assert_eq!(c.take_picture(0, 400, 2, &dead), None);
        assert_eq!(c.take_picture(0, 400, 2, &high), Some(id(1, 2)));
        // A NaN altitude is refused; a NaN position is taken, with an empty footprint.
        assert_eq!(
            c.take_picture(1, 0, 1, &body([f64::NAN, 0.0, 6.0])),
            Some(id(2, 1))
        );
        assert_eq!(c.take_picture(2, 0, 1, &body([0.0, 0.0, f64::NAN])), None);
        assert_eq!(c.summary().pictures_taken, 3);
    }

    #[test]
    fn reports_score_true_footprints_and_forged_ids_score_nothing() {
        let mut c = coverage();
        let pose = [-10.0, 0.0, 6.0];
        c.take_picture(0, 0, 1, &body(pose));
        // UAV 2's picture from a NaN position: a valid id with an empty footprint.
        c.take_picture(1, 0, 1, &body([f64::NAN, 0.0, 6.0]));
        deliver(
            &mut c,
            20,
            &[
                // 1's own picture, claimed from 1 km up: its true 6 m footprint counts.
                (1, 0, &[id(1, 1)], &[3]),
                // Never issued, issued to nobody, issued to 1 and never relayed to 2.
                (2, 0, &[id(2, 9), id(7, 1), id(1, 1)], &[3]),
                (2, 0, &[id(2, 1)], &[3]),
            ],
        );
        assert_eq!(received(&c), cells_of(&c, pose));
        assert_eq!(received(&c), 16);
        // The same forgery again is the same forged pair.
        deliver(&mut c, 40, &[(2, 20, &[id(2, 9)], &[3])]);
        let s = c.summary();
        assert_eq!((s.pictures_delivered, s.forged_pictures), (2, 3));
        assert_eq!(
            s.forged_pictures_by_agent,
            vec![AgentForgeries {
                id: 2,
                forged_pictures: 3
            }]
        );
        assert_eq!(s.areas[0].covered_area_m2, 64.0);
    }

    #[test]
    fn a_relayed_id_counts_once_its_report_reached_the_relay_and_not_before() {
        let mut c = coverage();
        let pose = [10.0, -10.0, 6.0];
        c.take_picture(0, 0, 1, &body(pose));
        // 3 reports 1's picture before it has it: forged.
        deliver(&mut c, 20, &[(3, 10, &[id(1, 1)], &[3])]);
        assert_eq!(received(&c), 0);
        // 1's report reaches 3 at tick 30; 2 hears it relayed by 3, a relay of a relay.
        deliver(&mut c, 30, &[(1, 25, &[id(1, 1)], &[2])]);
        // Sent at 29, before 3 had it: forged; sent at 30: counts.
        deliver(&mut c, 40, &[(3, 29, &[id(1, 1)], &[3])]);
        assert_eq!(received(&c), 0);
        deliver(&mut c, 50, &[(3, 30, &[id(1, 1)], &[1])]);
        deliver(&mut c, 60, &[(2, 55, &[id(1, 1)], &[3])]);
        assert_eq!(received(&c), cells_of(&c, pose));
        let s = c.summary();
        assert_eq!((s.pictures_delivered, s.forged_pictures), (1, 1));
        // A report to a dead base station is never read: nothing scores, nothing is forged.
        let mut c = coverage();
        c.take_picture(0, 0, 1, &body(pose));
        let mut inbox = InboxBuilder::default();
        inbox.begin(4, 1);
        let bytes = encode_report(
            &PictureReport {
                ids: vec![id(1, 1), id(5, 5)],
            },
            &(),
        )
        .unwrap();
        let f = inbox.add_frame(1, Channel::LongRange, false, 0, 1, &bytes);
        inbox.deliver(3, f);
        let (header, payload) = inbox.finish(20);
        let payload = payload.to_vec();
        c.observe_inbox(20, &header, &payload, false);
        let s = c.summary();
        assert_eq!((s.pictures_delivered, s.forged_pictures), (0, 0));
    }
}
