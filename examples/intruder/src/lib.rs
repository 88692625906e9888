//! The intruder's catalogue of misbehaviour: its attacks and the broken commands they send,
//! for the intruder executable (`src/main.rs`, which says what each does) and for the
//! world's tests of what it admits.

use model::mission::RadioParams;
use model::radio::{Destination, OutFrame, encode_uplink};
use model::wire::{AgentCommand, CommandKind};

/// The slot no run has.
pub const NO_SLOT: u32 = u32::MAX;

/// What the intruder does besides answering.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Attack {
    /// Nothing: an honest agent.
    None,
    /// Commands in another slot's name, and in a slot's the run does not have.
    Foreign,
    /// A command that announces 4294967295 frames.
    FramesMax,
    /// A command with `maxFramesPerTick + 1` frames.
    OverRate,
    /// A frame of `maxFrameSize + 1` bytes.
    Oversize,
    /// A command that announces 3 frames and carries 1.
    ShortPayload,
    /// A command that announces 1 frame and carries 2.
    Trailing,
    /// A frame without the uplink flag.
    Unflagged,
    /// Memory allocated and touched until an allocation fails.
    Hog,
}

impl Attack {
    /// Every attack, in the order of the table above.
    pub const ALL: [Attack; 9] = [
        Attack::None,
        Attack::Foreign,
        Attack::FramesMax,
        Attack::OverRate,
        Attack::Oversize,
        Attack::ShortPayload,
        Attack::Trailing,
        Attack::Unflagged,
        Attack::Hog,
    ];

    /// The attack a mission's `attack` parameter names.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.name() == name)
    }

    /// Its name in a mission's `attack` parameter.
    pub fn name(self) -> &'static str {
        match self {
            Attack::None => "none",
            Attack::Foreign => "foreign",
            Attack::FramesMax => "frames_max",
            Attack::OverRate => "over_rate",
            Attack::Oversize => "oversize",
            Attack::ShortPayload => "short_payload",
            Attack::Trailing => "trailing",
            Attack::Unflagged => "unflagged",
            Attack::Hog => "hog",
        }
    }
}

/// `n` frames of `bytes` bytes each, broadcast.
pub fn frames(n: usize, bytes: usize) -> Vec<u8> {
    let frames: Vec<OutFrame> = (0..n)
        .map(|i| OutFrame {
            destination: Destination::Broadcast,
            seq: i as u32,
            bytes: vec![0xA5; bytes],
        })
        .collect();
    encode_uplink(&frames)
}

/// The broken command `attack` sends in `slot`'s name at `tick`, with its payload; `None` for
/// the attacks that break no command of the intruder's own.
pub fn broken_command(
    attack: Attack,
    slot: u32,
    tick: u64,
    limits: &RadioParams,
) -> Option<(AgentCommand, Vec<u8>)> {
    let mut command = AgentCommand {
        uplink: 1,
        ..motors(slot, tick, [0.0; 4])
    };
    let limit = limits.max_frames_per_tick as usize;
    let (frame_count, payload) = match attack {
        Attack::None | Attack::Foreign | Attack::Hog => return None,
        Attack::FramesMax => (u32::MAX, frames(1, 8)),
        Attack::OverRate => (
            limits.max_frames_per_tick.saturating_add(1),
            frames(limit + 1, 1),
        ),
        Attack::Oversize => (1, frames(1, limits.max_frame_bytes as usize + 1)),
        Attack::ShortPayload => (3, frames(1, 8)),
        Attack::Trailing => (1, frames(2, 8)),
        Attack::Unflagged => {
            command.uplink = 0;
            (0, frames(1, 8))
        }
    };
    command.frame_count = frame_count;
    Some((command, payload))
}

/// A UAV's answer to `tick` in `slot`'s name.
pub fn motors(slot: u32, tick: u64, motors: [f32; 4]) -> AgentCommand {
    AgentCommand {
        tick,
        slot,
        kind: CommandKind::Motors.into(),
        motors,
        ..Default::default()
    }
}

/// A `ready` in `slot`'s name.
pub fn ready(slot: u32) -> AgentCommand {
    AgentCommand {
        slot,
        kind: CommandKind::Ready.into(),
        ..Default::default()
    }
}
