//! The swarm metrics part of the world (`[Global] swarmMetrics=true`): at every sample, the
//! live UAVs' order, safety, union and connectivity ([`swarm::metrics`]) as `swarm.csv`, and
//! their means and extremes for the summary.
//!
//! The communication graph is the radio model's, computed here in the world, where the
//! positions are at the sample and the model can be built from the mission: two UAVs are
//! linked when a short-range frame between them can arrive. Under `disk` that is the disk's
//! range; under `logDistance` the received power, with the link's shadowing at that time and
//! the line of sight through the same meshes, at or above the sensitivity. Fading and
//! collisions are left out: the graph says who can hear whom, not what one tick delivered.

use crate::files::CsvStream;
use crate::results::{ResultsError, fixed, micro};
use mission::obj::Geometry;
use model::mission::{Mission, PropagationModel, SwarmMetricsSpec};
use radio_proc::propagation::{LinkBudget, ShadowMemo};
use radio_proc::sight::Sight;
use serde::Serialize;
use std::fmt::Write as _;

/// Header of `swarm.csv`.
pub const SWARM_HEADER: &str = "time_s,uavs,order,min_distance_m,pairs_within_safety,largest_group,union,algebraic_connectivity,mean_neighbours\n";

/// Who can hear whom on the short-range channel.
// One per run.
#[allow(clippy::large_enum_variant)]
enum Links {
    /// No radio: no links.
    None,
    /// Within this 3D distance, m.
    Disk { range_m: f64 },
    /// A power at or above the sensitivity.
    LogDistance {
        budget: LinkBudget,
        range_m: f64,
        sight: Option<Sight>,
        /// The links' shadowing values, kept between samples of one coherence time.
        memo: Box<ShadowMemo>,
    },
}

/// The metrics' means and extremes over the samples, for the summary.
#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    samples: u64,
    /// Samples with two live UAVs or more.
    pair_samples: u64,
    order_sum: f64,
    order_samples: u64,
    min_distance_m: f64,
    max_pairs: u32,
    union_sum: f64,
    min_union: f64,
    connectivity_sum: f64,
    min_connectivity: f64,
    neighbours_sum: f64,
}

/// The swarm metrics of `summary.json`: means over the samples with two or more live UAVs,
/// and the extremes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SwarmSummary {
    /// Samples taken.
    pub samples: u64,
    /// Mean order (velocity alignment, −1..1) over the samples where two UAVs moved.
    pub mean_order: Option<f64>,
    /// Closest approach of two live UAVs at a sample, m.
    pub min_distance_m: Option<f64>,
    /// Most pairs closer than the safety distance at one sample.
    pub max_pairs_within_safety: u32,
    /// Mean fraction of the live UAVs in the largest connected group.
    pub mean_union: Option<f64>,
    /// Its smallest value.
    pub min_union: Option<f64>,
    /// Mean algebraic connectivity (λ2 of the graph's Laplacian).
    pub mean_algebraic_connectivity: Option<f64>,
    /// Its smallest value.
    pub min_algebraic_connectivity: Option<f64>,
    /// Mean number of neighbours a live UAV can hear.
    pub mean_neighbours: Option<f64>,
}

/// The recorder.
pub struct SwarmRecorder {
    params: swarm::Params,
    links: Links,
    csv: Option<CsvStream>,
    tally: Tally,
    /// Every sample's order, union and connectivity, for `swarm.png`.
    points: Vec<crate::plot::SwarmPoint>,
    /// Scratch of one sample: positions, velocities, who counts, the pairs in range.
    positions_m: Vec<[f64; 3]>,
    velocities_m_s: Vec<[f64; 3]>,
    counted: Vec<bool>,
    by_x: Vec<u32>,
    edges: Vec<(u32, u32)>,
}

impl SwarmRecorder {
    /// The recorder of `mission`'s swarm metrics; `geometry` is the world's, for the line of
    /// sight.
    pub(super) fn new(mission: &Mission, spec: SwarmMetricsSpec, geometry: &Geometry) -> Self {
        let radio = &mission.radio;
        let links = match (radio.enabled, radio.propagation) {
            (false, _) => Links::None,
            (true, PropagationModel::Disk) => Links::Disk {
                range_m: radio.short_range_m,
            },
            (true, PropagationModel::LogDistance(phy)) => {
                let budget = LinkBudget::new(phy.short, mission.seed, 0);
                let sight = phy.line_of_sight.then(|| Sight::new(geometry));
                Links::LogDistance {
                    range_m: budget.max_range_m(),
                    budget,
                    sight: sight.filter(|s| !s.is_empty()),
                    memo: Box::new(ShadowMemo::for_agents(mission.agents.len())),
                }
            }
        };
        Self {
            params: swarm::Params {
                safety_distance_m: spec.safety_distance_m,
            },
            links,
            csv: None,
            tally: Tally {
                min_distance_m: f64::INFINITY,
                min_union: f64::INFINITY,
                min_connectivity: f64::INFINITY,
                ..Tally::default()
            },
            points: Vec::new(),
            positions_m: Vec::new(),
            velocities_m_s: Vec::new(),
            counted: Vec::new(),
            by_x: Vec::new(),
            edges: Vec::new(),
        }
    }

    /// Every sample's (time s, order, union, algebraic connectivity).
    pub fn points(&self) -> &[crate::plot::SwarmPoint] {
        &self.points
    }

    /// Starts `swarm.csv` in the results folder `dir`.
    pub(super) fn open(&mut self, dir: &std::path::Path) -> Result<(), ResultsError> {
        self.csv = Some(CsvStream::create(dir, "swarm.csv", SWARM_HEADER)?);
        Ok(())
    }

    /// The first write that failed, once.
    pub fn take_error(&mut self) -> Option<ResultsError> {
        self.csv.as_mut().and_then(CsvStream::take_error)
    }

    /// Flushes and closes `swarm.csv`.
    pub fn finish(&mut self) -> Result<(), ResultsError> {
        self.csv.take().map_or(Ok(()), CsvStream::finish)
    }

    /// The sample of `tick`: `uavs` gives every UAV by slot (agent id, position m, velocity
    /// m/s, alive).
    pub(super) fn sample(
        &mut self,
        tick: u64,
        uavs: impl Iterator<Item = (u32, [f64; 3], [f64; 3], bool)>,
    ) {
        self.positions_m.clear();
        self.velocities_m_s.clear();
        self.counted.clear();
        let mut ids = Vec::new();
        for (id, position_m, velocity_m_s, alive) in uavs {
            ids.push(id);
            self.positions_m.push(position_m);
            self.velocities_m_s.push(velocity_m_s);
            self.counted.push(alive);
        }
        self.find_links(tick, &ids);
        let graph = swarm::Graph::from_edges(self.positions_m.len(), &self.edges);
        let m = swarm::metrics(
            &self.positions_m,
            &self.velocities_m_s,
            &self.counted,
            &graph,
            &self.params,
        );
        self.add_to_tally(&m);
        let connectivity = if m.count >= 2 {
            m.algebraic_connectivity
        } else {
            f64::NAN
        };
        self.points
            .push((model::sim_time_s(tick), m.order, m.union, connectivity));
        let Some(csv) = self.csv.as_mut() else {
            return;
        };
        csv.row(|line| {
            let opt = |x: f64| {
                if x.is_finite() {
                    fixed(x, 6).to_string()
                } else {
                    String::new()
                }
            };
            let _ = writeln!(
                line,
                "{},{},{},{},{},{},{},{},{}",
                fixed(model::sim_time_s(tick), 4),
                m.count,
                opt(m.order),
                opt(m.min_distance_m),
                m.pairs_within_safety,
                m.largest_group,
                opt(m.union),
                opt(m.algebraic_connectivity),
                opt(m.mean_neighbours),
            );
        });
        csv.tick_done(tick);
    }

    /// The pairs of live UAVs that can hear each other at `tick`, into `self.edges`: a sweep
    /// along x within the range (O(N log N) and the pairs within a slab of the range), each
    /// pair asked once.
    fn find_links(&mut self, tick: u64, ids: &[u32]) {
        self.edges.clear();
        let range_m = match &self.links {
            Links::None => return,
            Links::Disk { range_m } | Links::LogDistance { range_m, .. } => *range_m,
        };
        let placed = |p: &[f64; 3]| p.iter().all(|c| c.is_finite());
        self.by_x.clear();
        self.by_x.extend(
            (0..self.positions_m.len() as u32)
                .filter(|s| self.counted[*s as usize] && placed(&self.positions_m[*s as usize])),
        );
        let positions = &self.positions_m;
        self.by_x.sort_by(|a, b| {
            positions[*a as usize][0]
                .total_cmp(&positions[*b as usize][0])
                .then(a.cmp(b))
        });
        let time_s = model::sim_time_s(tick);
        for i in 0..self.by_x.len() {
            let a = self.by_x[i] as usize;
            for j in i + 1..self.by_x.len() {
                let b = self.by_x[j] as usize;
                let (pa, pb) = (self.positions_m[a], self.positions_m[b]);
                if pb[0] - pa[0] > range_m {
                    break;
                }
                let d2 = (0..3).map(|k| (pa[k] - pb[k]).powi(2)).sum::<f64>();
                if d2 > range_m * range_m {
                    continue;
                }
                let linked = match &mut self.links {
                    Links::None => false,
                    Links::Disk { .. } => true,
                    Links::LogDistance {
                        budget,
                        sight,
                        memo,
                        ..
                    } => {
                        let blocked = sight.as_mut().is_some_and(|s| s.blocked(pa, pb));
                        let power_dbm =
                            budget.received_dbm_memo(ids[a], ids[b], d2, time_s, blocked, memo);
                        power_dbm >= budget.phy.sensitivity_dbm
                    }
                };
                if linked {
                    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                    self.edges.push((lo as u32, hi as u32));
                }
            }
        }
    }

    fn add_to_tally(&mut self, m: &swarm::Metrics) {
        let t = &mut self.tally;
        t.samples += 1;
        if m.count < 2 {
            return;
        }
        t.pair_samples += 1;
        if m.order.is_finite() {
            t.order_sum += m.order;
            t.order_samples += 1;
        }
        t.min_distance_m = t.min_distance_m.min(m.min_distance_m);
        t.max_pairs = t.max_pairs.max(m.pairs_within_safety);
        t.union_sum += m.union;
        t.min_union = t.min_union.min(m.union);
        t.connectivity_sum += m.algebraic_connectivity;
        t.min_connectivity = t.min_connectivity.min(m.algebraic_connectivity);
        t.neighbours_sum += m.mean_neighbours;
    }

    /// The summary's metrics.
    pub(super) fn summary(&self) -> SwarmSummary {
        let t = &self.tally;
        let pairs = t.pair_samples;
        let mean = |sum: f64, n: u64| (n > 0).then(|| micro(sum / n as f64));
        let finite = |x: f64| x.is_finite().then(|| micro(x));
        SwarmSummary {
            samples: t.samples,
            mean_order: mean(t.order_sum, t.order_samples),
            min_distance_m: finite(t.min_distance_m),
            max_pairs_within_safety: t.max_pairs,
            mean_union: mean(t.union_sum, pairs),
            min_union: finite(t.min_union),
            mean_algebraic_connectivity: mean(t.connectivity_sum, pairs),
            min_algebraic_connectivity: finite(t.min_connectivity),
            mean_neighbours: mean(t.neighbours_sum, pairs),
        }
    }
}
