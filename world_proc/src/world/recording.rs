//! The recording part of the world: what the results keep of each tick, in the order they
//! always had. It owns every results stream (the [`Recorder`]'s `trajectories.csv` and
//! `radio_traffic.csv`) and the tallies the summary reports (the closest approach, the
//! estimates against the truth, the wind met), and sees the tick only through what the
//! world hands it: the live UAVs' states, the bodies in the air, the estimates the commands
//! carried, the air met. The next result format is one more stream here.

use crate::physics::UavState;
use crate::results::{EstimationTally, FoxgloveStream, Recorder, ResultsError, WindTally};
use model::radio::RadioCounters;
use model::wire::AgentStatus;

/// The closest two live UAVs in the air came: the first tick it happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Closest {
    /// Between centres, m.
    pub(super) distance_m: f64,
    /// The tick.
    pub(super) tick: u64,
    /// The two UAVs' ids.
    pub(super) agents: [u32; 2],
}

/// With sensors: what each UAV believed at the tick it last answered, and how far that was
/// from the truth over the run.
struct Estimates {
    /// By UAV slot: the tick and the position of its latest estimate.
    latest: Vec<Option<(u64, [f64; 3])>>,
    tallies: Vec<EstimationTally>,
}

impl Estimates {
    fn new(uav_count: usize) -> Self {
        Self {
            latest: vec![None; uav_count],
            tallies: vec![EstimationTally::default(); uav_count],
        }
    }

    /// Keeps the estimate `slot` sent for `tick` and tallies it against `truth_m`, the
    /// position of `state(tick)`.
    fn note(&mut self, slot: usize, tick: u64, estimate_m: [f64; 3], truth_m: [f64; 3]) {
        if let (Some(latest), Some(tally)) = (self.latest.get_mut(slot), self.tallies.get_mut(slot))
        {
            *latest = Some((tick, estimate_m));
            tally.add(estimate_m, truth_m);
        }
    }

    /// The estimate `slot` sent for `tick`, if it sent one.
    fn of(&self, slot: usize, tick: u64) -> Option<[f64; 3]> {
        match self.latest.get(slot).copied().flatten() {
            Some((t, p)) if t == tick => Some(p),
            _ => None,
        }
    }
}

/// Trajectory rows of one tick that wait for the estimates of its commands: slot, id and
/// the body's state at the tick.
#[derive(Default)]
struct PendingRows {
    tick: Option<u64>,
    rows: Vec<(usize, u32, UavState)>,
}

/// The recording part ([module docs](self)).
pub(super) struct Recording {
    recorder: Recorder,
    /// The last tick whose rows were recorded.
    last_recorded: Option<u64>,
    /// The last tick [`Recording::observe`] took in.
    observed: Option<u64>,
    closest: Option<Closest>,
    /// Positions and ids of the UAVs in the air this tick (kept to reuse its allocation).
    flying: Vec<(glam::DVec3, u32)>,
    /// Their indexes sorted by x, for the closest pair (kept as `flying`).
    flying_by_x: Vec<usize>,
    /// In a mission where some UAV has sensors other than `ideal`.
    estimates: Option<Estimates>,
    /// With estimates: the rows of a tick taken in, waiting for the estimates that come with
    /// the tick's commands; written while the world waits in the next tick.
    pending_rows: PendingRows,
    /// In a mission with wind: the wind each UAV met, by slot.
    winds: Option<Vec<WindTally>>,
    /// The Foxglove stream (`run.mcap` with `mcap=true`, and the live feed), which gets
    /// every row the CSV gets.
    foxglove: Option<FoxgloveStream>,
}

impl Recording {
    /// The recording of `uav_count` UAVs, a row every `interval_ticks`; with estimates in
    /// every row when `with_estimates`, with wind tallies when `with_wind`.
    pub(super) fn new(
        uav_count: usize,
        interval_ticks: u64,
        with_estimates: bool,
        with_wind: bool,
    ) -> Self {
        let mut recorder = Recorder::new(uav_count, interval_ticks);
        if with_estimates {
            recorder = recorder.with_estimates();
        }
        Self {
            recorder,
            last_recorded: None,
            observed: None,
            closest: None,
            flying: Vec::with_capacity(uav_count),
            flying_by_x: Vec::with_capacity(uav_count),
            estimates: with_estimates.then(|| Estimates::new(uav_count)),
            pending_rows: PendingRows::default(),
            winds: with_wind.then(|| vec![WindTally::default(); uav_count]),
            foxglove: None,
        }
    }

    /// Opens the streams in the results folder `dir` (`radio_traffic.csv` only with a radio).
    pub(super) fn open(
        &mut self,
        dir: &std::path::Path,
        radio: crate::results::Traffic,
    ) -> Result<(), ResultsError> {
        self.recorder.open(dir, radio)
    }

    /// Starts the Foxglove stream: `run.mcap` in `mcap_dir` when given, the live feed.
    pub(super) fn open_foxglove(
        &mut self,
        mcap_dir: Option<&std::path::Path>,
        live: Option<protocol::live_feed::LiveFeedPublisher>,
        mission: &model::mission::Mission,
        geometry: &mission::obj::Geometry,
        with_coverage: bool,
    ) -> Result<(), ResultsError> {
        let stream = FoxgloveStream::create(mcap_dir, live, mission, geometry, with_coverage)?;
        self.foxglove = Some(stream);
        Ok(())
    }

    /// The Foxglove stream, while it is written.
    pub(super) fn foxglove_mut(&mut self) -> Option<&mut FoxgloveStream> {
        self.foxglove.as_mut()
    }

    /// The Foxglove stream, handed over to be finished (none is left here).
    pub(super) fn take_foxglove(&mut self) -> Option<FoxgloveStream> {
        self.foxglove.take()
    }

    /// The first write that failed, once.
    pub(super) fn take_error(&mut self) -> Option<ResultsError> {
        let csv = self.recorder.take_error();
        csv.or_else(|| self.foxglove.as_mut().and_then(FoxgloveStream::take_error))
    }

    /// The streams, handed over to be finished and written (none are left here).
    pub(super) fn take_recorder(&mut self) -> Recorder {
        std::mem::replace(&mut self.recorder, Recorder::new(0, 1))
    }

    /// True when `tick` is one whose rows are recorded (`sampleInterval`).
    pub(super) fn due(&self, tick: u64) -> bool {
        self.recorder.due(tick)
    }

    /// Adds a live UAV's position at the tick just published to the distance it flew.
    pub(super) fn track(&mut self, slot: usize, position_m: glam::DVec3) {
        self.recorder.track(slot, position_m);
    }

    /// A row of `radio_traffic.csv` at `tick`.
    pub(super) fn traffic_row(&mut self, tick: u64, counters: &[RadioCounters]) {
        self.recorder.traffic_row(tick, counters);
    }

    /// A row of `radio_traffic.csv` at `tick`, when `tick` is one whose rows are recorded.
    pub(super) fn traffic_row_when_due(&mut self, tick: u64, counters: &[RadioCounters]) {
        if self.due(tick) {
            self.traffic_row(tick, counters);
        }
    }

    /// The estimate `slot` sent with its command for `tick`, against `truth_m`, the position
    /// of `state(tick)`.
    pub(super) fn note_estimate(
        &mut self,
        slot: usize,
        tick: u64,
        estimate_m: [f64; 3],
        truth_m: [f64; 3],
    ) {
        if let Some(estimates) = &mut self.estimates {
            estimates.note(slot, tick, estimate_m, truth_m);
        }
    }

    /// The position `slot` last estimated itself at, if its commands carry estimates.
    pub(super) fn latest_estimate_m(&self, slot: usize) -> Option<[f64; 3]> {
        let latest = self.estimates.as_ref()?.latest.get(slot).copied().flatten();
        latest.map(|(_, position_m)| position_m)
    }

    /// With wind: the air the UAV in `slot` met in the step just taken, m/s, and its speed
    /// through it (without wind there is no tally, and nothing to note).
    pub(super) fn note_wind(&mut self, slot: usize, wind_m_s: f64, airspeed_m_s: f64) {
        if let Some(tally) = self.winds.as_mut().and_then(|w| w.get_mut(slot)) {
            tally.add(wind_m_s, airspeed_m_s);
        }
    }

    /// Writes the rows of the tick before `tick`, now that its commands brought their
    /// estimates (not those of `tick`, taken in by the radio's wait: its commands are still
    /// to come).
    pub(super) fn write_rows_before(&mut self, tick: u64) {
        if self.pending_rows.tick.is_some_and(|t| t < tick) {
            self.write_pending_rows();
        }
    }

    /// What the results take from `state(tick)` once (an interrupted tick comes round
    /// again): the closest approach of `flying`, the positions and ids of the live UAVs in
    /// the air.
    pub(super) fn observe(&mut self, tick: u64, flying: impl Iterator<Item = (glam::DVec3, u32)>) {
        if self.observed == Some(tick) {
            return;
        }
        self.observed = Some(tick);
        self.note_closest_approach(tick, flying);
    }

    /// Keeps the smallest distance between two live UAVs in the air (the first tick it
    /// happened); UAVs parked side by side on the ground do not count.
    fn note_closest_approach(
        &mut self,
        tick: u64,
        flying: impl Iterator<Item = (glam::DVec3, u32)>,
    ) {
        // Squared distances over the UAVs in the air, gathered once: N² compares, N lookups.
        self.flying.clear();
        self.flying.extend(flying);
        let best = self
            .closest
            .map_or(f64::INFINITY, |c| c.distance_m * c.distance_m);
        if let Some((d2, [i, j])) = closest_pair_below(&self.flying, best, &mut self.flying_by_x) {
            self.closest = Some(Closest {
                distance_m: d2.sqrt(),
                tick,
                agents: [self.flying[i].1, self.flying[j].1],
            });
        }
    }

    /// Records the rows of `tick` once: `uavs` are the live UAVs (slot, id, state). With
    /// estimates the rows wait for the tick's commands, which carry them: they are kept and
    /// written when the next tick is taken in, while the world waits anyway. False when
    /// `tick` was recorded already.
    pub(super) fn record(
        &mut self,
        tick: u64,
        uavs: impl Iterator<Item = (usize, u32, UavState)>,
    ) -> bool {
        if self.last_recorded == Some(tick) {
            return false;
        }
        self.last_recorded = Some(tick);
        // Never two ticks' rows in waiting (the last state follows its tick at once).
        self.write_pending_rows();
        if self.estimates.is_some() {
            self.pending_rows.rows.extend(uavs);
            self.pending_rows.tick = Some(tick);
        } else {
            for (slot, id, state) in uavs {
                self.row(tick, slot, id, &state, None);
            }
            self.rows_done(tick);
        }
        true
    }

    /// Writes the rows kept by [`Recording::record`], each with the estimate its UAV sent
    /// for their tick (none when it did not answer it).
    pub(super) fn write_pending_rows(&mut self) {
        let Some(tick) = self.pending_rows.tick.take() else {
            return;
        };
        // Taken out while the rows go to the streams, and put back for its allocation.
        let mut rows = std::mem::take(&mut self.pending_rows.rows);
        for (slot, id, state) in rows.drain(..) {
            let estimate = self.estimates.as_ref().and_then(|e| e.of(slot, tick));
            self.row(tick, slot, id, &state, estimate);
        }
        self.pending_rows.rows = rows;
        self.rows_done(tick);
    }

    /// The row of the live UAV in `slot` at `tick`, to each stream.
    fn row(
        &mut self,
        tick: u64,
        slot: usize,
        id: u32,
        state: &UavState,
        estimate_m: Option<[f64; 3]>,
    ) {
        self.recorder
            .row(tick, slot, id, AgentStatus::Alive, state, estimate_m);
        if let Some(log) = &mut self.foxglove {
            log.uav_row(tick, slot, state, estimate_m);
        }
    }

    /// Every row of `tick` is written, to each stream.
    fn rows_done(&mut self, tick: u64) {
        self.recorder.rows_done(tick);
        if let Some(log) = &mut self.foxglove {
            log.rows_done(tick);
        }
    }

    /// The closest two live UAVs in the air came, if two ever flew.
    pub(super) fn closest(&self) -> Option<Closest> {
        self.closest
    }

    /// Path length the UAV in `slot` flew while alive, m.
    pub(super) fn distance_m(&self, slot: usize) -> f64 {
        self.recorder.distance_m(slot)
    }

    /// With estimates: how far `slot`'s estimates were from the truth.
    pub(super) fn estimation_tally(&self, slot: usize) -> Option<&EstimationTally> {
        self.estimates.as_ref().and_then(|e| e.tallies.get(slot))
    }

    /// With wind: the wind `slot` met.
    pub(super) fn wind_tally(&self, slot: usize) -> Option<&WindTally> {
        self.winds.as_ref().and_then(|w| w.get(slot))
    }
}

/// The closest pair of `points` nearer (squared) than `below`: its squared distance and its
/// indexes (i < j), the first in (i, j) order among equally close pairs — the pair a plain
/// double loop over i < j that keeps strict improvements finds, so results keep their bytes.
/// A sweep along x: O(N log N) for a swarm spread in x, instead of N²/2 compares (125 000 a
/// tick at 500 UAVs). `order` is kept from call to call: the order by x of the tick before,
/// when as many points come, is nearly the order of this one and sorts in about N compares
/// (the order is the same whatever it starts from: x, then the index, decides every place).
fn closest_pair_below(
    points: &[(glam::DVec3, u32)],
    below: f64,
    order: &mut Vec<usize>,
) -> Option<(f64, [usize; 2])> {
    if order.len() != points.len() {
        order.clear();
        order.extend(0..points.len());
    }
    order.sort_by(|&a, &b| points[a].0.x.total_cmp(&points[b].0.x).then(a.cmp(&b)));
    let mut found: Option<(f64, [usize; 2])> = None;
    let mut bound = below;
    for (k, &a) in order.iter().enumerate() {
        let pa = points[a].0;
        for &b in &order[k + 1..] {
            let pb = points[b].0;
            let dx = pb.x - pa.x;
            // Every later point is at least as far in x; a pair as close as the best so far
            // must still be looked at (ties go to the first pair in index order), one as far
            // as `below` never (it must be nearer).
            if dx * dx > bound || (found.is_none() && dx * dx >= below) {
                break;
            }
            let pair = if a < b { [a, b] } else { [b, a] };
            let d2 = points[pair[0]].0.distance_squared(points[pair[1]].0);
            let better = match found {
                None => d2 < below,
                Some((best, best_pair)) => d2 < best || (d2 == best && pair < best_pair),
            };
            if better {
                found = Some((d2, pair));
                bound = d2;
            }
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::closest_pair_below;
    use glam::DVec3;

    /// The double loop the sweep replaces.
    fn by_double_loop(points: &[(DVec3, u32)], below: f64) -> Option<(f64, [usize; 2])> {
        let mut best = below;
        let mut found = None;
        for i in 0..points.len() {
            for j in i + 1..points.len() {
                let d2 = points[i].0.distance_squared(points[j].0);
                if d2 < best {
                    best = d2;
                    found = Some((d2, [i, j]));
                }
            }
        }
        found
    }

    #[test]
    fn the_sweep_finds_what_the_double_loop_finds_ties_and_bounds_included() {
        let mut rng = model::rng::Rng::for_stream(5, 9);
        let mut order = Vec::new();
        for case in 0..400 {
            let n = 2 + case % 37;
            // A coarse grid makes ties and equal x common.
            let grid = if case % 3 == 0 { 1.0 } else { 0.01 };
            let points: Vec<(DVec3, u32)> = (0..n)
                .map(|i| {
                    let mut c = || (rng.uniform_in(0.0, 6.0) / grid).round() * grid;
                    (DVec3::new(c(), c(), c()), i as u32)
                })
                .collect();
            for below in [f64::INFINITY, 1.0, 0.25, 0.0] {
                assert_eq!(
                    closest_pair_below(&points, below, &mut order),
                    by_double_loop(&points, below),
                    "case {case}, below {below}"
                );
            }
            // The order kept from these points, for the same points moved (a tick later).
            let moved: Vec<(DVec3, u32)> = points
                .iter()
                .map(|&(p, id)| (p + DVec3::splat(rng.uniform_in(-0.5, 0.5)), id))
                .collect();
            assert_eq!(
                closest_pair_below(&moved, f64::INFINITY, &mut order),
                by_double_loop(&moved, f64::INFINITY),
                "case {case}, moved"
            );
        }
        assert_eq!(closest_pair_below(&[], 1.0, &mut order), None);
    }
}
