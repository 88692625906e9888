//! The control channel's effect on the run: pause, resume, step, kill, pace, status,
//! describe, coverage and manual flight; and the waits that pausing and pacing need. Nothing
//! here panics on a request: a request that cannot be carried out gets a reply that says why.

use super::{ManualInput, Next, PAUSE_SLICE, StopReason, World, WorldError};
use model::mission::AgentRole;
use model::outcome::{DeathCause, cause_name};
use model::sim_time_s;
use model::wire::{AgentStatus, RunPhase};
use protocol::control::{
    AgentStatusEntry, ControlReply, ControlRequest, ManualMode, RunStatus, parse_request,
};
use protocol::signals;
use std::time::{Duration, Instant};

/// How long the world holds a manual input without a new request (wall time).
pub(super) const MANUAL_HOLD: Duration = Duration::from_secs(1);

/// The longest a pacing wait lasts before it looks at requests again.
const PACE_SLICE: Duration = Duration::from_millis(20);

impl World<'_> {
    /// Answers every pending request; never blocks. A request whose reply is lost, or that
    /// cannot be received, costs a warning, not the run: the channel is for tools.
    pub(super) fn serve_control(&mut self, tick: u64) {
        // The server is taken out while requests change the world it belongs to.
        let Some(mut control) = self.control.take() else {
            return;
        };
        let served = control.serve(|bytes| self.handle_request(bytes, tick));
        self.control = Some(control);
        for e in served.errors {
            log::warn!("control channel at tick {tick}: {e}; the run goes on");
        }
    }

    fn status(&self, tick: u64) -> RunStatus {
        RunStatus {
            run: self.opts.run_name.clone(),
            tick,
            sim_time_s: sim_time_s(tick),
            duration_s: self.mission.duration_s,
            paused: self.clock.paused(),
            pace: self.clock.pace(),
            agents: (0..self.slots.len())
                .map(|slot| self.agent_status(slot))
                .collect(),
        }
    }

    /// The status entry of the agent in `slot`; a dead one has no mode or setpoint.
    fn agent_status(&self, slot: usize) -> AgentStatusEntry {
        let s = &self.slots[slot];
        let last_command = s.last_command.filter(|_| s.status == AgentStatus::Alive);
        AgentStatusEntry {
            id: s.id,
            status: s.status.as_str().to_string(),
            cause: s
                .death
                .as_ref()
                .map(|d| format!("{}: {}", cause_name(d.cause), d.detail)),
            base_station: s.role == AgentRole::BaseStation,
            mode: last_command.map(|c| c.mode),
            setpoint: last_command.map(|c| c.setpoint),
            radio: self
                .radio
                .as_ref()
                .and_then(|r| r.counters().get(slot).copied()),
            manual: s.manual.is_some(),
            estimate_m: (s.status == AgentStatus::Alive)
                .then(|| self.recording.latest_estimate_m(slot))
                .flatten(),
        }
    }

    /// Carries out one request and replies with the status after it, or says why not.
    fn handle_request(&mut self, bytes: &[u8], tick: u64) -> ControlReply {
        let request = match parse_request(bytes) {
            Ok(r) => r,
            Err(why) => return ControlReply::error(why),
        };
        let mut reply = ControlReply {
            ok: true,
            error: None,
            status: None,
            mission: None,
            coverage: None,
            working_dir: None,
        };
        match request {
            ControlRequest::Status => {}
            ControlRequest::Pause => self.clock.pause(),
            ControlRequest::Resume => self.clock.resume(),
            ControlRequest::Step { ticks } => self.clock.step(ticks),
            ControlRequest::Kill { agent } => {
                if let Err(why) = self.kill_on_request(agent, tick) {
                    return ControlReply::error(why);
                }
            }
            ControlRequest::Pace { factor } => self.clock.set_pace(factor),
            ControlRequest::Describe => {
                reply.mission = Some(Box::new(self.mission.clone()));
                reply.working_dir = std::env::current_dir()
                    .ok()
                    .map(|d| d.to_string_lossy().into_owned());
            }
            ControlRequest::Coverage => {
                reply.coverage = self.scoring.as_ref().map(|s| s.snapshot());
            }
            ControlRequest::Announce => {
                if let Some(stream) = self.recording.foxglove_mut() {
                    stream.announce(tick);
                }
            }
            ControlRequest::Manual { agent, mode, axes } => {
                let by_hand =
                    |w: &Self| w.slots.iter().any(|s| s.id == agent && s.manual.is_some());
                let before = by_hand(self);
                if let Err(why) = self.fly_by_hand(agent, mode, axes) {
                    return ControlReply::error(why);
                }
                if by_hand(self) != before {
                    self.log_event(tick, foxglove_msgs::LogLevel::Info, || match before {
                        false => {
                            format!("UAV {agent} flown by hand ({mode:?}) from the control channel")
                        }
                        true => format!("UAV {agent} handed back to its behaviour"),
                    });
                }
            }
        }
        reply.status = Some(self.status(tick));
        reply
    }

    /// `kill`: the agent with id `agent` dies at `tick` (cause: manual); refused for an
    /// unknown or already dead agent.
    fn kill_on_request(&mut self, agent: u32, tick: u64) -> Result<(), String> {
        let Some(slot) = self.slots.iter().position(|s| s.id == agent) else {
            let ids: Vec<String> = self.slots.iter().map(|s| s.id.to_string()).collect();
            return Err(format!(
                "no agent with id {agent} (agents: {})",
                ids.join(", ")
            ));
        };
        if self.slots[slot].status != AgentStatus::Alive {
            return Err(format!(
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
        Ok(())
    }

    /// `manual`: the UAV with id `agent` is flown by hand with `axes` in `mode`, or handed
    /// back to its behaviour on release; refused for an unknown UAV, and for a dead one
    /// unless it is a release.
    fn fly_by_hand(&mut self, agent: u32, mode: ManualMode, axes: [f32; 4]) -> Result<(), String> {
        let Some(s) = self
            .slots
            .iter_mut()
            .find(|s| s.id == agent && s.role == AgentRole::Uav)
        else {
            return Err(format!("no UAV with id {agent}"));
        };
        if s.status != AgentStatus::Alive && mode != ManualMode::Release {
            return Err(format!("agent {agent} is {}", s.status.as_str()));
        }
        s.manual = match mode {
            ManualMode::Release => None,
            _ => Some(ManualInput {
                mode,
                axes,
                received_at: Instant::now(),
            }),
        };
        Ok(())
    }

    /// Paused before `tick`: publishes the state once as paused (late joiners see it), then
    /// blocks on the control channel; returns when a request changed something (or the run
    /// must stop).
    pub(super) fn pause(
        &mut self,
        tick: u64,
        paused_state_published: &mut bool,
    ) -> Result<Next, WorldError> {
        if !*paused_state_published {
            *paused_state_published = true;
            self.refresh_bodies();
            self.publish(tick, RunPhase::Paused)?;
        }
        if signals::termination_signal().is_some() {
            return Ok(Next::Stop(StopReason::Interrupted));
        }
        let woken = match &self.control {
            Some(control) => control.wait(PAUSE_SLICE)?,
            None => false,
        };
        if !woken && let Some(why) = self.reap(tick, "") {
            return Ok(Next::Stop(StopReason::Failed(why)));
        }
        self.serve_control(tick);
        // A viewer that attached meanwhile gets the paused state.
        self.link.update_connections()?;
        Ok(Next::GoOn)
    }

    /// After the step into `tick`: spends the step budget, and waits as long as the pace
    /// asks, answering requests meanwhile. A termination signal ends the wait; the next wait
    /// of the tick stops the run.
    pub(super) fn keep_pace(&mut self, tick: u64) -> Result<Next, WorldError> {
        // The pace is checked (protocol::control::check_pace), so this is at most years away;
        // a wait that cannot be told is as good as a far one.
        let Some(due) = self.clock.after_step(tick, super::deadline_after) else {
            return Ok(Next::GoOn);
        };
        loop {
            let now = Instant::now();
            if now >= due || signals::termination_signal().is_some() {
                return Ok(Next::GoOn);
            }
            let slice = PACE_SLICE.min(due - now);
            let woken = match &self.control {
                Some(control) => control.wait(slice)?,
                None => false,
            };
            if woken {
                self.serve_control(tick);
                if self.clock.paused() || !self.clock.anchored() {
                    return Ok(Next::GoOn);
                }
            } else if let Some(why) = self.reap(tick, "") {
                return Ok(Next::Stop(StopReason::Failed(why)));
            }
        }
    }
}

/// A wait that cannot be told apart from forever (a pace or a deadline beyond what a
/// `Duration` holds): a day.
pub(super) const FAR_WAIT: Duration = Duration::from_secs(86_400);
