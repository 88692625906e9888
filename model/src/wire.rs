//! Shared-memory payloads. Every type is `#[repr(C)]` with explicit padding and a stable
//! type name, so that a program in another language can map it from `docs/protocol.md`.
//! Change a layout only together with its type name's version suffix.

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

use crate::wire_enum::{UnknownValue, wire_enum};

wire_enum! {
    /// Phase of a run, carried in every [`StateHeader`].
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum RunPhase: u32 {
        /// Ticks are being stepped; agents answer every tick.
        Running = 1,
        /// The mission reached its duration; agents must exit.
        Finished = 2,
        /// The world stops early (interrupted or failed); agents must exit.
        Aborted = 3,
        /// Paused before this tick: nothing is computed until a resume or step. Agents wait.
        Paused = 4,
    }
}

impl RunPhase {
    /// Whether the run is over (finished or aborted): agents exit.
    pub fn is_over(self) -> bool {
        matches!(self, Self::Finished | Self::Aborted)
    }
}

wire_enum! {
    /// Status of one UAV, as published by the world.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum AgentStatus: u8 {
        /// Flying (or standing) and answering every tick.
        Alive = 0,
        /// The agent process exited or was killed; it left the barrier.
        Crashed = 1,
        /// The agent missed the watchdog; the world killed it.
        Hung = 2,
        /// The UAV died in the world (collision, terrain, a fault, a manual kill); its body is
        /// gone and its process exits.
        Dead = 3,
    }
}

impl AgentStatus {
    /// The name used in results files.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Alive => "alive",
            Self::Crashed => "crashed",
            Self::Hung => "hung",
            Self::Dead => "dead",
        }
    }
}

/// [`StateHeader::base_station`] when the mission has no base station.
pub const NO_BASE_STATION: u32 = u32::MAX;

/// User header of every world state sample (service `state`). 32 bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("uavsim.StateHeader.v1")]
#[repr(C)]
pub struct StateHeader {
    /// Tick number n of this state; simulated time is n × 2.5 ms.
    pub tick: u64,
    /// Simulated time in seconds (tick × 0.0025), for readers that do not want to multiply.
    pub sim_time_s: f64,
    /// A [`RunPhase`] value.
    pub phase: u32,
    /// Number of [`BodyState`] entries in the payload (equals the number of UAVs).
    pub body_count: u32,
    /// The base station's [`AgentStatus`], or [`NO_BASE_STATION`].
    pub base_station: u32,
    /// [`state_flags`] bits (zero in uavsim before the flags were defined).
    pub flags: u32,
}

impl StateHeader {
    /// The run's phase, decoded.
    pub fn phase(&self) -> Result<RunPhase, UnknownValue> {
        RunPhase::try_from(self.phase)
    }

    /// The base station's status; `None` without a base station (or for a value this
    /// version does not know).
    pub fn base_station_status(&self) -> Option<AgentStatus> {
        u8::try_from(self.base_station)
            .ok()
            .and_then(|status| AgentStatus::try_from(status).ok())
    }

    /// Whether the radio fills inboxes this tick ([`state_flags::INBOX`]).
    pub fn has_inbox(&self) -> bool {
        self.flags & state_flags::INBOX != 0
    }
}

/// Bits of [`StateHeader::flags`].
pub mod state_flags {
    /// The radio fills the inboxes of this tick: an agent takes its frames from
    /// `radio/inbox`. Without it there is no inbox for the tick (the radio slept through it),
    /// and an agent spares itself the receive.
    pub const INBOX: u32 = 1;
}

/// Bits of [`BodyState::faults`].
pub mod fault_bits {
    /// A motor gives no thrust.
    pub const PROPELLER: u32 = 1;
    /// The battery drains faster than it should.
    pub const BATTERY_DRAIN: u32 = 2;
    /// The battery is empty; the motors are stopped.
    pub const BATTERY_EMPTY: u32 = 4;
}

/// One UAV in the world state, in mission order (the slot). 152 bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("uavsim.BodyState.v2")]
#[repr(C)]
pub struct BodyState {
    /// The mission's agent id.
    pub agent_id: u32,
    /// An [`AgentStatus`] value.
    pub status: u8,
    /// A `protocol::control::ManualMode` value: non-zero while flown by hand.
    pub manual_mode: u8,
    /// Reserved, zero.
    pub reserved: [u8; 2],
    /// Position of the body origin (centre of mass) in the world frame (ENU), m.
    pub position_m: [f64; 3],
    /// Orientation `world_from_body` as a unit quaternion (x, y, z, w); body frame FLU.
    pub world_from_body_xyzw: [f64; 4],
    /// Linear velocity in the world frame, m/s.
    pub vel_in_world_m_s: [f64; 3],
    /// Angular velocity in the body frame (what a gyro measures), rad/s.
    pub rate_in_body_rad_s: [f64; 3],
    /// Thrust each motor produces now (after the motor lag), N, in airframe motor order.
    pub motor_thrust_n: [f32; 4],
    /// Battery charge left, 0..1.
    pub battery_fraction: f32,
    /// Active faults, [`fault_bits`].
    pub faults: u32,
    /// While flown by hand: roll, pitch, yaw -1..1 and throttle 0..1.
    pub manual_axes: [f32; 4],
}

impl BodyState {
    /// The decoded status; an unknown value reads as crashed (never as alive).
    pub fn status(&self) -> AgentStatus {
        AgentStatus::try_from(self.status).unwrap_or(AgentStatus::Crashed)
    }
}

wire_enum! {
    /// What an agent's [`AgentCommand`] is.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum CommandKind: u32 {
        /// The agent has opened every port and waits for tick 0.
        Ready = 1,
        /// Motor commands for the tick named in the sample.
        Motors = 2,
        /// The tick is done, without motors (the base station).
        Done = 3,
        /// The agent's behaviour failed (a Python exception, a behaviour's error) and the agent
        /// exits: the payload is what failed, UTF-8, at most [`MAX_FAILURE_BYTES`]. The world
        /// marks it `crashed` with cause `software` and the text as its detail.
        Failed = 4,
        /// The agent left the run on another host (see [`LeftCause`]): only a host gateway
        /// sends it, for a slot its host flies. The payload is the [`LeftCause`] byte, then what
        /// happened, UTF-8, at most [`MAX_FAILURE_BYTES`] in all; `uplink` is 0.
        Left = 5,
    }
}

wire_enum! {
    /// Why an agent on another host left the run: the first byte of a [`CommandKind::Left`]
    /// command's payload.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum LeftCause: u8 {
        /// Its process ended (the text says how): the world marks it `crashed`.
        Exited = 1,
        /// It missed the watchdog and its relay killed it: `hung`.
        Hung = 2,
        /// Its host failed (the relay died, hung or lost the link): `crashed`, cause `host`.
        Host = 3,
        /// It broke the protocol on its host (it sent a host's report itself) and its relay
        /// killed it: `crashed`, cause `protocol`.
        Protocol = 4,
        /// It could not allocate memory (over `[Global] agentMemoryLimit`): `crashed`, cause
        /// `memory`.
        Memory = 5,
    }
}

/// The longest failure text an agent sends with [`CommandKind::Failed`], bytes.
pub const MAX_FAILURE_BYTES: usize = 2048;

/// An agent's answer for one tick: the user header of its sample on `agents/commands/<g>`,
/// whose payload is the frames it sent this tick (empty when `uplink` is 0). 104 bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("uavsim.AgentCommand.v4")]
#[repr(C)]
pub struct AgentCommand {
    /// The tick this command answers.
    pub tick: u64,
    /// The agent's slot: its index in the mission's agent list.
    pub slot: u32,
    /// A [`CommandKind`] value.
    pub kind: u32,
    /// Normalised motor commands 0..1 in airframe motor order; the world clips them.
    pub motors: [f32; 4],
    /// The control mode of the setpoint behind these commands (`ControlMode` in agent_proc).
    pub mode: u32,
    /// 1 when this command carries an uplink (frames in the payload, or changed counters):
    /// the radio has work. 0 otherwise.
    pub uplink: u32,
    /// The setpoint's four values, for logging and the viewer (meaning depends on `mode`).
    pub setpoint: [f32; 4],
    /// With an uplink: frames in the payload.
    pub frame_count: u32,
    /// With an uplink: frames refused at the sender so far for exceeding the size limit.
    pub refused_oversize: u32,
    /// With an uplink: frames refused at the sender so far for exceeding the per-tick limit.
    pub refused_rate: u32,
    /// With an uplink: received frames so far that failed to decode at this agent.
    pub malformed: u32,
    /// With a UAV's motors: the running number of the picture its camera took at `tick`
    /// (1 for its first; see [`crate::camera`]), or 0 for none.
    pub picture: u32,
    /// 1 when `estimated_position_m` holds where the UAV believes it is at `tick` (every
    /// motor command of uavsim's own agents), 0 otherwise.
    pub estimated: u32,
    /// With `estimated`: the position the UAV's flight controller and behaviour saw at
    /// `tick` (its state estimate; the true position with ideal sensors), world frame, m. The
    /// world compares it with the truth for the results; nothing flies by it.
    pub estimated_position_m: [f64; 3],
}

impl AgentCommand {
    /// What this command is, decoded.
    pub fn kind(&self) -> Result<CommandKind, UnknownValue> {
        CommandKind::try_from(self.kind)
    }

    /// Whether it carries an uplink (frames, or changed counters) for the radio.
    pub fn has_uplink(&self) -> bool {
        self.uplink != 0
    }

    /// The estimated position this command carries, when it does and it is finite (a
    /// user's executable may send anything).
    pub fn estimate_m(&self) -> Option<[f64; 3]> {
        let p = self.estimated_position_m;
        (self.estimated == 1 && p.iter().all(|v| v.is_finite())).then_some(p)
    }

    /// The uplink this command carries, when it does.
    pub fn uplink_header(&self) -> Option<crate::radio::UplinkHeader> {
        self.has_uplink().then_some(crate::radio::UplinkHeader {
            tick: self.tick,
            slot: self.slot,
            frame_count: self.frame_count,
            refused_oversize: self.refused_oversize,
            refused_rate: self.refused_rate,
            malformed: self.malformed,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_match_the_protocol_document() {
        assert_eq!(core::mem::size_of::<StateHeader>(), 32);
        assert_eq!(core::mem::align_of::<StateHeader>(), 8);
        assert_eq!(core::mem::size_of::<BodyState>(), 152);
        assert_eq!(core::mem::offset_of!(BodyState, manual_mode), 5);
        assert_eq!(core::mem::offset_of!(BodyState, manual_axes), 136);
        assert_eq!(core::mem::offset_of!(BodyState, battery_fraction), 128);
        assert_eq!(core::mem::align_of::<BodyState>(), 8);
        assert_eq!(core::mem::size_of::<AgentCommand>(), 104);
        assert_eq!(core::mem::align_of::<AgentCommand>(), 8);
        assert_eq!(core::mem::offset_of!(AgentCommand, frame_count), 56);
        assert_eq!(core::mem::offset_of!(AgentCommand, malformed), 68);
        assert_eq!(core::mem::offset_of!(AgentCommand, picture), 72);
        assert_eq!(core::mem::offset_of!(AgentCommand, estimated), 76);
        assert_eq!(
            core::mem::offset_of!(AgentCommand, estimated_position_m),
            80
        );
        assert_eq!(core::mem::offset_of!(BodyState, position_m), 8);
        assert_eq!(core::mem::offset_of!(BodyState, world_from_body_xyzw), 32);
        assert_eq!(core::mem::offset_of!(BodyState, vel_in_world_m_s), 64);
        assert_eq!(core::mem::offset_of!(BodyState, rate_in_body_rad_s), 88);
        assert_eq!(core::mem::offset_of!(BodyState, motor_thrust_n), 112);
        assert_eq!(core::mem::offset_of!(AgentCommand, motors), 16);
        assert_eq!(core::mem::offset_of!(AgentCommand, mode), 32);
        assert_eq!(core::mem::offset_of!(AgentCommand, setpoint), 40);
    }

    #[test]
    fn an_estimate_counts_only_when_flagged_and_finite() {
        let mut c = AgentCommand {
            estimated_position_m: [1.0, 2.0, 3.0],
            ..Default::default()
        };
        assert_eq!(c.estimate_m(), None);
        c.estimated = 1;
        assert_eq!(c.estimate_m(), Some([1.0, 2.0, 3.0]));
        c.estimated_position_m[2] = f64::NAN;
        assert_eq!(c.estimate_m(), None);
        c.estimated_position_m[2] = 3.0;
        c.estimated = 7;
        assert_eq!(c.estimate_m(), None);
    }

    #[test]
    fn unknown_status_never_reads_as_alive() {
        let body = BodyState {
            status: 200,
            ..Default::default()
        };
        assert_eq!(body.status(), AgentStatus::Crashed);
    }
}
