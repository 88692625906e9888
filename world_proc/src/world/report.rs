//! The results of a run: the files it writes as it flies, then its summary and timing.

use super::{Flight, World};
use crate::results::{
    self, AgentRecord, ChannelCounters, ClosestApproach, Records, ResultsError, Summary, Timing,
};
use model::mission::AgentRole;
use model::radio::RadioCounters;
use model::sim_time_s;
use model::wire::AgentStatus;

/// Peak resident memory of this process, bytes.
fn peak_rss_bytes() -> u64 {
    // SAFETY: getrusage fills the zeroed struct it is given.
    let mut usage: libc::rusage = unsafe { core::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut usage) } == 0 {
        (usage.ru_maxrss.max(0) as u64) * 1024
    } else {
        0
    }
}

/// What a finished run leaves: `summary.json`, `timing.json`, and the recorders of the
/// other files.
pub(super) struct RunResults {
    pub(super) summary: Summary,
    pub(super) timing: Timing,
    pub(super) records: Records,
}

/// Warns when `dir`'s filesystem has less room than the results are estimated to take: the
/// run still goes (the estimate is rough), and ends at its first failed write.
fn warn_if_results_will_not_fit(dir: &std::path::Path, estimate_bytes: u64) {
    let Some(free_bytes) = crate::limits::free_bytes(dir) else {
        return;
    };
    if free_bytes < estimate_bytes {
        const MB: f64 = 1e6;
        log::warn!(
            "the results will take about {:.1} MB and {} has {:.1} MB free: the run stops at its first write that fails",
            estimate_bytes as f64 / MB,
            dir.display(),
            free_bytes as f64 / MB
        );
    }
}

impl World<'_> {
    /// Starts the files written as the run flies in the results folder, when there is one,
    /// and the Foxglove stream (its file with `mcap=true`, the live feed always).
    pub(super) fn open_results(
        &mut self,
        geometry: &mission::obj::Geometry,
        live: Option<protocol::live_feed::LiveFeedPublisher>,
    ) -> Result<(), ResultsError> {
        if let Some(dir) = &self.opts.out_dir {
            self.recording
                .open(dir, crate::results::Traffic::of(&self.mission.radio))?;
        }
        // After the CSV streams, which make the folder.
        let mcap_dir = self.opts.out_dir.as_deref().filter(|_| self.mission.mcap);
        let with_coverage = self.scoring.is_some();
        self.recording
            .open_foxglove(mcap_dir, live, self.mission, geometry, with_coverage)?;
        let Some(dir) = &self.opts.out_dir else {
            return Ok(());
        };
        if let Some(scoring) = &mut self.scoring {
            scoring.open_results(dir)?;
        }
        if let Some(swarm) = &mut self.swarm {
            swarm.open(dir)?;
        }
        warn_if_results_will_not_fit(dir, results::estimated_bytes(self.mission));
        Ok(())
    }

    /// The first write of the results that failed (a full disk), once: the run ends at once.
    pub(super) fn results_error(&mut self) -> Option<ResultsError> {
        let trajectories = self.recording.take_error();
        trajectories
            .or_else(|| self.scoring.as_mut().and_then(|s| s.take_error()))
            .or_else(|| self.swarm.as_mut().and_then(|s| s.take_error()))
    }

    /// Builds the results of the run; the recorders are handed over for writing.
    pub(super) fn report(&mut self, flight: Flight) -> RunResults {
        let summary = self.summary(&flight);
        let timing = self.timing(&flight);
        let records = Records {
            recorder: self.recording.take_recorder(),
            coverage: self.scoring.take().map(|s| s.into_coverage()),
            swarm: self.swarm.take(),
            mcap: self.recording.take_foxglove(),
        };
        RunResults {
            summary,
            timing,
            records,
        }
    }

    /// `summary.json`: how the run ended and what became of every agent.
    fn summary(&self, flight: &Flight) -> Summary {
        let mission = self.mission;
        let counters = self.radio.as_ref().map(|r| r.counters());
        let agents: Vec<AgentRecord> = (0..self.uav_count)
            .map(|slot| self.agent_record(slot, counters))
            .collect();
        let base_station = (self.uav_count < self.slots.len())
            .then(|| self.agent_record(self.uav_count, counters));
        Summary {
            mission: mission.source.clone(),
            mission_type: mission.mission_type.clone(),
            seed: mission.seed,
            end: flight.end,
            ticks: flight.ticks,
            sim_time_s: sim_time_s(flight.ticks),
            failure: flight.failure.clone(),
            agents_alive: agents
                .iter()
                .filter(|a| a.status == AgentStatus::Alive)
                .count(),
            agents,
            base_station,
            radio_totals: counters.map(results::totals),
            radio_channel_totals: self.radio.as_ref().and_then(|r| {
                let (short, long) = r.channel_counters()?;
                Some(ChannelCounters {
                    short_range: results::totals(short),
                    long_range: results::totals(long),
                })
            }),
            closest_approach: self.recording.closest().map(|c| ClosestApproach {
                distance_m: results::micro(c.distance_m),
                time_s: sim_time_s(c.tick),
                agents: c.agents,
            }),
            coverage: self.scoring.as_ref().map(|s| s.summary()),
            swarm: self.swarm.as_ref().map(|s| s.summary()),
            foreign_commands: self.inbox.dropped_in_all(),
        }
    }

    /// The record of the agent in `slot`, with its radio counters when the run had a radio.
    fn agent_record(&self, slot: usize, counters: Option<&[RadioCounters]>) -> AgentRecord {
        let mission = self.mission;
        let s = &self.slots[slot];
        AgentRecord {
            id: s.id,
            status: s.status,
            cause: s.death.as_ref().map(|d| d.cause),
            cause_detail: s.death.as_ref().map(|d| d.detail.clone()),
            collided_with: s.death.as_ref().and_then(|d| d.other),
            death_tick: s.death.as_ref().map(|d| d.tick),
            death_time_s: s.death.as_ref().map(|d| sim_time_s(d.tick)),
            death_position_m: s
                .death
                .as_ref()
                .map(|d| results::rounded(glam::DVec3::from_array(d.position_m))),
            faults: self.faults.injected(slot).to_vec(),
            final_position_m: match s.role {
                AgentRole::Uav => {
                    results::rounded(glam::DVec3::from_array(self.bodies[slot].position_m))
                }
                AgentRole::BaseStation => mission
                    .base_station
                    .as_ref()
                    .map_or([0.0; 3], |b| b.position_m),
            },
            distance_flown_m: if s.role == AgentRole::Uav {
                self.recording.distance_m(slot)
            } else {
                0.0
            },
            energy_used_wh: match (s.role, mission.agents.get(slot)) {
                (AgentRole::Uav, Some(agent)) => results::micro(
                    agent.airframe.battery_capacity_wh
                        * (1.0 - f64::from(self.bodies[slot].battery_fraction)),
                ),
                _ => 0.0,
            },
            radio: counters.and_then(|c| c.get(slot).copied()),
            radio_channels: self.radio.as_ref().and_then(|r| {
                let (short, long) = r.channel_counters()?;
                Some(ChannelCounters {
                    short_range: short.get(slot).copied().unwrap_or_default(),
                    long_range: long.get(slot).copied().unwrap_or_default(),
                })
            }),
            foreign_commands: self.inbox.foreign_commands(slot),
            estimation_error: self.recording.estimation_tally(slot).map(|t| t.summary()),
            wind: self.recording.wind_tally(slot).map(|t| t.summary()),
        }
    }

    /// `timing.json`: wall times, the cost of a tick by part, peak memory, radio wakes.
    fn timing(&self, flight: &Flight) -> Timing {
        let Flight {
            ticks,
            startup_s,
            wall_s,
            cpu_s,
            ..
        } = *flight;
        let agent_rss = self
            .slots
            .iter()
            .filter_map(|s| s.proc)
            .map(|p| self.supervisor.peak_rss_bytes(p))
            .max()
            .unwrap_or(0);
        let radio_rss = self
            .radio
            .as_ref()
            .map_or(0, |r| self.supervisor.peak_rss_bytes(r.proc()));
        let wakes = self.radio.as_ref().map(|r| r.wakes()).unwrap_or_default();
        let per_tick_us = |s: f64| {
            if ticks > 0 {
                s * 1e6 / ticks as f64
            } else {
                0.0
            }
        };
        Timing {
            startup_s,
            wall_s,
            ticks,
            per_tick_us: per_tick_us(wall_s),
            cpu_per_tick_us: per_tick_us(cpu_s),
            real_time_factor: if wall_s > 0.0 {
                sim_time_s(ticks) / wall_s
            } else {
                0.0
            },
            per_tick_breakdown_us: self.cost.per_tick(ticks),
            world_peak_rss_bytes: peak_rss_bytes(),
            agent_peak_rss_bytes: agent_rss,
            radio_peak_rss_bytes: radio_rss,
            swarm_pss_bytes: self.supervisor.children_pss_bytes()
                + supervisor::pss_bytes(std::process::id()).unwrap_or(0),
            radio_ticks_woken: wakes.ticks_woken,
            radio_ticks_asleep: wakes.ticks_asleep,
        }
    }
}
