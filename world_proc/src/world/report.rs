//! The summary and timing of a finished run.

use super::{Flight, World};
use crate::results::{self, AgentRecord, ClosestApproach, Records, Summary, Timing};
use protocol::mission::AgentRole;
use protocol::sim_time_s;
use protocol::wire::AgentStatus;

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

impl World<'_> {
    /// Builds the results of the run; the recorders are handed over for writing.
    pub(super) fn report(&mut self, flight: Flight) -> (Summary, Timing, Records) {
        let (end, failure, ticks, startup_s, wall_s) = flight;
        let mission = self.mission;
        let counters = self.radio.as_ref().map(|r| r.counters.clone());
        let record = |slot: usize| {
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
                faults: s.faults.clone(),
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
                    self.recorder.distance_m(slot)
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
                radio: counters.as_ref().and_then(|c| c.get(slot).copied()),
            }
        };
        let agents: Vec<AgentRecord> = (0..self.uav_count).map(record).collect();
        let base_station = (self.uav_count < self.slots.len()).then(|| record(self.uav_count));
        let summary = Summary {
            mission: mission.source.clone(),
            mission_type: mission.mission_type.clone(),
            seed: mission.seed,
            end,
            ticks,
            sim_time_s: sim_time_s(ticks),
            failure,
            agents_alive: agents
                .iter()
                .filter(|a| a.status == AgentStatus::Alive)
                .count(),
            agents,
            base_station,
            radio_totals: counters.as_ref().map(|c| results::totals(c)),
            closest_approach: self
                .closest
                .map(|(distance_m, tick, agents)| ClosestApproach {
                    distance_m: results::micro(distance_m),
                    time_s: sim_time_s(tick),
                    agents,
                }),
            coverage: self.scoring.as_ref().map(|(c, _)| c.summary()),
        };
        let agent_rss = (0..self.slots.len())
            .map(|s| self.supervisor.peak_rss_bytes(s))
            .max()
            .unwrap_or(0);
        let radio_rss = self
            .radio
            .as_ref()
            .map_or(0, |r| self.supervisor.peak_rss_bytes(r.proc));
        let radio_steps = self.radio.as_ref().map_or((0, 0), |r| r.steps);
        let timing = Timing {
            startup_s,
            wall_s,
            ticks,
            per_tick_us: if ticks > 0 {
                wall_s * 1e6 / ticks as f64
            } else {
                0.0
            },
            real_time_factor: if wall_s > 0.0 {
                sim_time_s(ticks) / wall_s
            } else {
                0.0
            },
            per_tick_breakdown_us: self.cost.per_tick(ticks),
            world_peak_rss_bytes: peak_rss_bytes(),
            agent_peak_rss_bytes: agent_rss,
            radio_peak_rss_bytes: radio_rss,
            radio_ticks_woken: radio_steps.0,
            radio_ticks_asleep: radio_steps.1,
        };
        let records = Records {
            recorder: std::mem::replace(&mut self.recorder, results::Recorder::new(0, 1)),
            traffic: self.radio.as_mut().map(|r| std::mem::take(&mut r.traffic)),
            coverage: self.scoring.take().map(|(c, _)| c),
        };
        (summary, timing, records)
    }
}
