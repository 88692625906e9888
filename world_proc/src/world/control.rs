//! The control channel's effect on the run: pause, resume, step, kill, pace, status,
//! describe, coverage and manual flight; and the waits that pausing and pacing need. Nothing here panics on a request:
//! a request that cannot be carried out gets a reply that says why.

use super::{PAUSE_SLICE, Step, World, WorldError};
use crate::results::{DeathCause, cause_name};
use protocol::control::{
    AgentStatusEntry, ControlReply, ControlRequest, ManualMode, RunStatus, parse_request,
};
use protocol::mission::AgentRole;
use protocol::wire::{AgentStatus, RunPhase};
use protocol::{TICK_S, signals, sim_time_s};
use std::time::{Duration, Instant};

/// How long the world holds a manual input without a new request (wall time).
pub(super) const MANUAL_HOLD: Duration = Duration::from_secs(1);

/// The longest a pacing wait lasts before it looks at requests again.
const PACE_SLICE: Duration = Duration::from_millis(20);

impl World<'_> {
    /// Answers every pending request; never blocks.
    pub(super) fn serve_control(&mut self, tick: u64) -> Result<(), WorldError> {
        // The server is taken out while requests change the world it belongs to.
        let Some(control) = self.control.take() else {
            return Ok(());
        };
        let served = control.serve(|bytes| self.handle_request(bytes, tick));
        self.control = Some(control);
        served?;
        Ok(())
    }

    fn status(&self, tick: u64) -> RunStatus {
        RunStatus {
            run: self.opts.run_name.clone(),
            tick,
            sim_time_s: sim_time_s(tick),
            duration_s: self.mission.duration_s,
            paused: self.clock.paused,
            pace: self.clock.pace,
            agents: self
                .slots
                .iter()
                .enumerate()
                .map(|(slot, s)| {
                    let alive = s.status == AgentStatus::Alive;
                    AgentStatusEntry {
                        id: s.id,
                        status: s.status.as_str().to_string(),
                        cause: s
                            .death
                            .as_ref()
                            .map(|d| format!("{}: {}", cause_name(d.cause), d.detail)),
                        base_station: s.role == AgentRole::BaseStation,
                        mode: s.last_command.filter(|_| alive).map(|c| c.0),
                        setpoint: s.last_command.filter(|_| alive).map(|c| c.1),
                        radio: self
                            .radio
                            .as_ref()
                            .and_then(|r| r.counters.get(slot).copied()),
                        manual: s.manual.is_some(),
                    }
                })
                .collect(),
        }
    }

    fn handle_request(&mut self, bytes: &[u8], tick: u64) -> ControlReply {
        let request = match parse_request(bytes) {
            Ok(r) => r,
            Err(why) => return ControlReply::error(why),
        };
        let mut mission = None;
        let mut coverage = None;
        let mut working_dir = None;
        match request {
            ControlRequest::Status => {}
            ControlRequest::Pause => {
                self.clock.paused = true;
                self.clock.step_budget = None;
            }
            ControlRequest::Resume => {
                self.clock.paused = false;
                self.clock.step_budget = None;
                self.clock.anchor = None;
            }
            ControlRequest::Step { ticks } => {
                self.clock.paused = false;
                self.clock.step_budget = Some(ticks);
                self.clock.anchor = None;
            }
            ControlRequest::Kill { agent } => {
                let Some(slot) = self.slots.iter().position(|s| s.id == agent) else {
                    let ids: Vec<String> = self.slots.iter().map(|s| s.id.to_string()).collect();
                    return ControlReply::error(format!(
                        "no agent with id {agent} (agents: {})",
                        ids.join(", ")
                    ));
                };
                if self.slots[slot].status != AgentStatus::Alive {
                    return ControlReply::error(format!(
                        "agent {agent} is already {}",
                        self.slots[slot].status.as_str()
                    ));
                }
                let detail = "killed on request (control channel)".to_string();
                self.mark_dead(
                    slot,
                    AgentStatus::Dead,
                    DeathCause::Manual,
                    detail,
                    tick,
                    None,
                );
            }
            ControlRequest::Pace { factor } => {
                self.clock.pace = factor;
                self.clock.anchor = None;
            }
            ControlRequest::Describe => {
                mission = Some(Box::new(self.mission.clone()));
                working_dir = std::env::current_dir()
                    .ok()
                    .map(|d| d.to_string_lossy().into_owned());
            }
            ControlRequest::Coverage => {
                coverage = self.scoring.as_ref().map(|(c, _)| c.snapshot());
            }
            ControlRequest::Manual { agent, mode, axes } => {
                let Some(slot) = self
                    .slots
                    .iter()
                    .position(|s| s.id == agent && s.role == AgentRole::Uav)
                else {
                    return ControlReply::error(format!("no UAV with id {agent}"));
                };
                let s = &mut self.slots[slot];
                if s.status != AgentStatus::Alive && mode != ManualMode::Release {
                    return ControlReply::error(format!("agent {agent} is {}", s.status.as_str()));
                }
                s.manual = match mode {
                    ManualMode::Release => None,
                    _ => Some((mode, axes, Instant::now())),
                };
            }
        }
        ControlReply {
            ok: true,
            error: None,
            status: Some(self.status(tick)),
            mission,
            coverage,
            working_dir,
        }
    }

    /// Paused before `tick`: publishes the state once as paused (late joiners see it), then
    /// blocks on the control channel; returns when a request changed something (or the run
    /// must stop).
    pub(super) fn pause(
        &mut self,
        tick: u64,
        paused_at: &mut Option<u64>,
    ) -> Result<Step, WorldError> {
        if *paused_at != Some(tick) {
            *paused_at = Some(tick);
            self.refresh_bodies();
            self.publish(tick, RunPhase::Paused)?;
        }
        if signals::termination_signal().is_some() {
            return Ok(Step::Interrupted);
        }
        let woken = match &self.control {
            Some(control) => control.wait(PAUSE_SLICE)?,
            None => false,
        };
        if !woken && let Some(why) = self.reap(tick, "") {
            return Ok(Step::Failed(why));
        }
        self.serve_control(tick)?;
        // A viewer that attached meanwhile gets the paused state.
        self.link.update_connections()?;
        Ok(Step::Complete)
    }

    /// After the step into `tick`: spends the step budget, and waits as long as the pace
    /// asks, answering requests meanwhile.
    pub(super) fn keep_pace(&mut self, tick: u64) -> Result<Step, WorldError> {
        if let Some(left) = self.clock.step_budget.as_mut() {
            *left -= 1;
            if *left == 0 {
                self.clock.step_budget = None;
                self.clock.paused = true;
            }
        }
        if self.clock.pace <= 0.0 || self.clock.paused {
            return Ok(Step::Complete);
        }
        let (start, start_tick) = *self.clock.anchor.get_or_insert((Instant::now(), tick));
        // A pace so slow that the wait does not fit the clock (`--pace 1e-300`: 1e297 s a
        // tick) has no deadline: the world waits until a request changes the pace.
        let wait_s = tick.saturating_sub(start_tick) as f64 * TICK_S / self.clock.pace;
        let due = Duration::try_from_secs_f64(wait_s)
            .ok()
            .and_then(|wait| start.checked_add(wait));
        loop {
            let now = Instant::now();
            if due.is_some_and(|due| now >= due) || signals::termination_signal().is_some() {
                return Ok(Step::Complete);
            }
            let slice = due.map_or(PACE_SLICE, |due| PACE_SLICE.min(due - now));
            let woken = match &self.control {
                Some(control) => control.wait(slice)?,
                None => false,
            };
            if woken {
                self.serve_control(tick)?;
                if self.clock.paused || self.clock.anchor.is_none() {
                    return Ok(Step::Complete);
                }
            } else if let Some(why) = self.reap(tick, "") {
                return Ok(Step::Failed(why));
            }
        }
    }
}
