//! How agents leave the run: contacts judged after each step, faults injected before each
//! tick, and the bookkeeping of a death. A dead UAV's body falls: its motors hold the last
//! command for `failsafeDelay` (at once off after a contact death), physics carries it down,
//! and it leaves the world once it lies still on the ground.

use super::faults::Strike;
use super::{Death, World};
use crate::physics::Contact;

use model::mission::{AgentRole, FaultKind};
use model::outcome::DeathCause;
use model::ticks_in;
use model::wire::AgentStatus;
use protocol::ipc;

/// A fallen body lies still when it moves slower than this, m/s...
const REST_SPEED_M_S: f64 = 0.05;
/// ...turns slower than this, rad/s...
const REST_RATE_RAD_S: f64 = 0.5;
/// ...and has done so for this many ticks (0.1 s): a bounce's top is not rest.
const REST_TICKS: u32 = 40;

impl World<'_> {
    /// Kills the process of `slot` and marks it gone at `tick` with `status` and `cause`.
    /// Killed first: the cleanup that marking it does needs its node dead.
    pub(super) fn kill_and_mark(
        &mut self,
        slot: usize,
        status: AgentStatus,
        cause: DeathCause,
        detail: String,
        tick: u64,
    ) {
        self.kill_process_of(slot);
        self.mark_dead(slot, status, cause, detail, tick, None);
    }

    /// Marks `slot` as gone at `tick`: status, cause, where. A UAV's body starts its fall;
    /// an agent still running sees its status and exits.
    pub(super) fn mark_dead(
        &mut self,
        slot: usize,
        status: AgentStatus,
        cause: DeathCause,
        detail: String,
        tick: u64,
        other: Option<u32>,
    ) {
        if self.slots[slot].status != AgentStatus::Alive {
            return;
        }
        let position_m = self.death_position_m(slot);
        let s = &mut self.slots[slot];
        let what = match s.role {
            AgentRole::Uav => "agent",
            AgentRole::BaseStation => "base station",
        };
        log::info!(
            "{what} {} {} at tick {tick}: {detail}",
            s.id,
            status.as_str()
        );
        s.status = status;
        s.death = Some(Death {
            cause,
            detail,
            tick,
            position_m,
            other,
        });
        s.answered = true;
        if let (Some(log), Some(death)) = (self.recording.foxglove_mut(), &s.death) {
            let [x, y, z] = position_m;
            log.event(tick, foxglove_msgs::LogLevel::Error, || {
                format!(
                    "{what} {} {} at ({x:.1}, {y:.1}, {z:.1}) m: {}: {}",
                    s.id,
                    status.as_str(),
                    model::outcome::cause_name(cause),
                    death.detail
                )
            });
        }
        // It may have sent frames without living to say so in a command.
        if let Some(radio) = self.radio.as_mut() {
            radio.note_frames_may_wait();
        }
        if s.role == AgentRole::Uav {
            self.start_fall(slot, status, cause);
        }
        // A dead process's ports would otherwise stay registered until the run ends.
        if matches!(status, AgentStatus::Crashed | AgentStatus::Hung) {
            ipc::cleanup_dead_nodes(&self.config, ipc::NODE_NAME_PREFIX);
        }
    }

    /// Where the agent in `slot` is as it dies, m: a UAV's body (its last published place
    /// when physics has none), the base station's position.
    fn death_position_m(&self, slot: usize) -> [f64; 3] {
        match self.slots[slot].role {
            AgentRole::Uav => self
                .physics
                .uav_state(slot)
                .map_or(self.bodies[slot].position_m, |s| s.position_m.to_array()),
            AgentRole::BaseStation => self
                .mission
                .base_station
                .as_ref()
                .map_or([0.0; 3], |b| b.position_m),
        }
    }

    /// The dead UAV in `slot` starts to fall: a contact took its motors at once, a dead
    /// agent's last command holds for the failsafe delay. Its published body has `status`,
    /// and coverage stops counting on its camera.
    fn start_fall(&mut self, slot: usize, status: AgentStatus, cause: DeathCause) {
        let hold_ticks = match cause {
            // It hit something: the propellers stop at once.
            DeathCause::Collision
            | DeathCause::Terrain
            | DeathCause::Propeller
            | DeathCause::Battery => 0,
            // The flight controller died; the motors' own controllers hold what they had.
            DeathCause::Software
            | DeathCause::Crashed
            | DeathCause::Hung
            | DeathCause::Manual
            | DeathCause::Protocol
            | DeathCause::Host
            | DeathCause::Memory => ticks_in(self.mission.faults.failsafe_delay_s),
        };
        self.physics.kill_motors_after(slot, hold_ticks);
        self.slots[slot].rest_ticks = 0;
        self.bodies[slot].status = status.into();
        if let Some(scoring) = &mut self.scoring {
            let alive: Vec<bool> = self.slots[..self.uav_count]
                .iter()
                .map(|s| s.status == AgentStatus::Alive)
                .collect();
            scoring.on_death(slot, &alive);
        }
    }

    /// After a step: every fallen body that has lain still on the ground for
    /// [`REST_TICKS`] leaves the world; its published body keeps where it came to rest.
    fn settle_fallen(&mut self) {
        for slot in 0..self.uav_count {
            if self.slots[slot].status == AgentStatus::Alive
                || self.physics.uav_state(slot).is_none()
            {
                continue;
            }
            if !self
                .physics
                .at_rest_on_static(slot, REST_SPEED_M_S, REST_RATE_RAD_S)
            {
                self.slots[slot].rest_ticks = 0;
                continue;
            }
            self.slots[slot].rest_ticks += 1;
            if self.slots[slot].rest_ticks >= REST_TICKS {
                self.take_body_out(slot);
            }
        }
    }

    /// The fallen body in `slot` leaves physics; its published body keeps its last place,
    /// at rest.
    fn take_body_out(&mut self, slot: usize) {
        if let Some(state) = self.physics.uav_state(slot) {
            super::write_body(&mut self.bodies[slot], &state);
        }
        self.physics.remove_uav(slot);
        let body = &mut self.bodies[slot];
        body.vel_in_world_m_s = [0.0; 3];
        body.rate_in_body_rad_s = [0.0; 3];
        body.motor_thrust_n = [0.0; 4];
    }

    /// The cause of a UAV's fall: the fault that grounded it, or the terrain.
    fn fall_cause(&self, slot: usize) -> DeathCause {
        let faults = self.faults.injected(slot);
        if self.physics.disabled(slot) {
            let battery_empty = self
                .physics
                .uav_state(slot)
                .is_some_and(|s| s.faults & model::wire::fault_bits::BATTERY_EMPTY != 0);
            if battery_empty {
                return DeathCause::Battery;
            }
            if faults.iter().any(|f| f.kind == FaultKind::Propeller) {
                return DeathCause::Propeller;
            }
        }
        DeathCause::Terrain
    }

    /// After the step into `tick`: UAVs that touched die; so do those that hit the terrain
    /// or an obstacle too fast, lie on it too tilted, or touch it unable to fly.
    pub(super) fn judge_contacts(&mut self, tick: u64) {
        let contacts = self.physics.contacts().to_vec();
        for contact in contacts {
            self.judge_contact(contact, tick);
        }
        self.judge_grounded(tick);
        self.settle_fallen();
    }

    /// Two UAVs that touched both die, and a live one that a dead one fell on (or that flew
    /// into one) dies; one that hit the terrain or an obstacle faster than the crash speed
    /// dies.
    fn judge_contact(&mut self, contact: Contact, tick: u64) {
        let crash_speed = self.mission.world.crash_speed_m_s;
        match contact {
            Contact::Uavs { a, b } => {
                let (ida, idb) = (self.slots[a].id, self.slots[b].id);
                // Judged before either is marked: both alive means both die of it.
                let dead = |slot: usize| self.slots[slot].status != AgentStatus::Alive;
                let (a_dead, b_dead) = (dead(a), dead(b));
                for (me, other, other_dead) in [(a, idb, b_dead), (b, ida, a_dead)] {
                    let detail = if other_dead {
                        format!("collided with agent {other}, which had died")
                    } else {
                        format!("collided with agent {other}")
                    };
                    self.mark_dead(
                        me,
                        AgentStatus::Dead,
                        DeathCause::Collision,
                        detail,
                        tick,
                        Some(other),
                    );
                }
            }
            Contact::Static { slot, speed_m_s } if speed_m_s > crash_speed => {
                let cause = self.fall_cause(slot);
                let detail = format!(
                    "hit the terrain or an obstacle at {speed_m_s:.2} m/s (crash speed {crash_speed} m/s)"
                );
                self.mark_dead(slot, AgentStatus::Dead, cause, detail, tick, None);
            }
            Contact::Static { .. } => {}
        }
    }

    /// Live UAVs on the terrain or an obstacle die when they lie too tilted or cannot fly.
    fn judge_grounded(&mut self, tick: u64) {
        let crash_tilt = self.mission.world.crash_tilt_deg;
        for slot in 0..self.uav_count {
            if self.slots[slot].status != AgentStatus::Alive || !self.physics.touching_static(slot)
            {
                continue;
            }
            let Some(state) = self.physics.uav_state(slot) else {
                continue;
            };
            let tilt = state.tilt_deg();
            if tilt > crash_tilt {
                let cause = self.fall_cause(slot);
                let detail = format!(
                    "lies on the terrain or an obstacle tilted {tilt:.0}° (crash tilt {crash_tilt}°)"
                );
                self.mark_dead(slot, AgentStatus::Dead, cause, detail, tick, None);
            } else if self.physics.disabled(slot) {
                let cause = self.fall_cause(slot);
                let detail = match cause {
                    DeathCause::Battery => "on the ground with an empty battery".to_string(),
                    _ => "on the ground with a failed motor".to_string(),
                };
                self.mark_dead(slot, AgentStatus::Dead, cause, detail, tick, None);
            }
        }
    }

    /// Accounts flight time: alive and off the ground.
    pub(super) fn after_tick(&mut self, _tick: u64) {
        for slot in 0..self.uav_count {
            if self.slots[slot].status == AgentStatus::Alive && !self.physics.touching_static(slot)
            {
                self.faults.flew_a_tick(slot);
            }
        }
    }

    /// Before `tick` is published: every fault due, scheduled or drawn.
    pub(super) fn inject_faults(&mut self, tick: u64) {
        for slot in 0..self.uav_count {
            if self.slots[slot].status != AgentStatus::Alive {
                continue;
            }
            // A fault that kills (software) leaves the rest of the tick's undone.
            for due in self.faults.due_at(slot, tick) {
                if self.slots[slot].status != AgentStatus::Alive {
                    break;
                }
                let strike = self.faults.strike(slot, due, tick);
                self.inject(slot, strike, tick);
            }
        }
    }

    /// Carries out `strike` on the UAV in `slot` at `tick`.
    fn inject(&mut self, slot: usize, strike: Strike, tick: u64) {
        let Strike {
            kind,
            motor,
            origin,
        } = strike;
        // "fault propeller (motor 2)", for the log and for run.mcap's events.
        let fault = || {
            let motor = motor.map(|m| format!(" (motor {m})")).unwrap_or_default();
            format!("fault {}{motor}", kind.as_str())
        };
        let id = self.slots[slot].id;
        log::info!(
            "{} injected into agent {id} at tick {tick} ({origin})",
            fault()
        );
        self.log_event(tick, foxglove_msgs::LogLevel::Warning, || {
            format!("{} injected into UAV {id} ({origin})", fault())
        });
        match kind {
            FaultKind::Propeller => self.physics.fail_motor(slot, motor.unwrap_or(0) as usize),
            FaultKind::Battery => self
                .physics
                .set_drain_factor(slot, self.mission.faults.battery_drain_factor),
            FaultKind::Software => {
                let detail =
                    "software fault: the world killed the agent's process (SIGKILL)".to_string();
                self.mark_dead(
                    slot,
                    AgentStatus::Crashed,
                    DeathCause::Software,
                    detail,
                    tick,
                    None,
                );
                self.kill_process_of(slot);
                ipc::cleanup_dead_nodes(&self.config, ipc::NODE_NAME_PREFIX);
            }
        }
    }
}
