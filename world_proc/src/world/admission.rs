//! Which commands the world hears: an agent is who it says it is, and sends what it says.
//!
//! Each slot is bound to the publisher that sent its `ready` command; a command in a slot's
//! name from any other publisher, or in the name of a slot the run does not have, is dropped
//! and counted (`foreign_commands` in `summary.json`). A command from the bound publisher
//! whose frames break the mission's limits or disagree with its header ends the agent:
//! killed, `crashed` with cause `protocol`. Either way the radio never sees the frames.

use super::{ReceivedCommand, World};
use model::mission::RadioParams;
use model::outcome::DeathCause;
use model::radio::{UplinkSpan, WireError, decode_uplink_into};
use model::wire::{AgentCommand, AgentStatus, CommandKind};

/// Whether a `ready` command may bind its slot to its publisher.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Binding {
    /// During start-up: the first `ready` of a slot binds it.
    Open,
    /// Once the ticks run: every slot that will ever answer is bound.
    Closed,
}

/// What admission keeps from drain to drain.
#[derive(Debug, Default)]
pub(super) struct Admission {
    /// Commands in the name of a slot the run does not have, dropped.
    pub(super) unclaimed: u64,
    /// The frames of the command being checked (kept for its memory).
    spans: Vec<UplinkSpan>,
}

impl World<'_> {
    /// Keeps, of the commands just drained, those the world hears; drops and counts the
    /// foreign ones, and ends the agents that sent a broken command at `tick`.
    pub(super) fn admit_commands(&mut self, tick: u64, binding: Binding) {
        let mut inbox = std::mem::take(&mut self.inbox);
        inbox.retain(|r| self.admit(r, tick, binding));
        self.inbox = inbox;
    }

    /// True when `r` is heard: its slot's own publisher sent it, the slot is alive, and its
    /// frames are sound.
    fn admit(&mut self, r: &ReceivedCommand, tick: u64, binding: Binding) -> bool {
        let c = &r.command;
        let slot = c.slot as usize;
        if slot >= self.slots.len() {
            if self.admission.unclaimed == 0 {
                log::info!(
                    "dropped a command in the name of slot {}, which the run does not have",
                    c.slot
                );
            }
            self.admission.unclaimed += 1;
            return false;
        }
        // One publisher speaks for one slot: a second `ready` of it claims another's.
        // A remote agent that dies before it is ready is reported by its host: the report
        // binds too (the gateway's publisher of that slot sends both).
        let binds = c.kind() == Ok(CommandKind::Ready)
            || (c.kind() == Ok(CommandKind::Left) && self.slots[slot].host.is_some());
        if binding == Binding::Open
            && binds
            && self.slots[slot].publisher.is_none()
            && !self.slots.iter().any(|s| s.publisher == Some(r.origin))
        {
            self.slots[slot].publisher = Some(r.origin);
        }
        let s = &mut self.slots[slot];
        if s.publisher != Some(r.origin) {
            if s.foreign_commands == 0 {
                log::info!(
                    "dropped a command in the name of agent {} from a publisher other than its own",
                    s.id
                );
            }
            s.foreign_commands += 1;
            return false;
        }
        if s.status != AgentStatus::Alive {
            return false;
        }
        let frames = &self.inbox_bytes[r.frames.clone()];
        if c.kind() == Ok(CommandKind::Left) {
            if s.host.is_some() {
                let payload = frames.to_vec();
                self.host_reported_left(slot, &payload, tick);
            } else {
                let detail = format!(
                    "sent a host's report (a Left command) in tick {tick}, which only the gateway of an agent on another host may"
                );
                self.kill_and_mark(
                    slot,
                    AgentStatus::Crashed,
                    DeathCause::Protocol,
                    detail,
                    tick,
                );
            }
            return false;
        }
        // The behaviour failed (a Python exception, say) and the agent is on its way out.
        if c.kind() == Ok(CommandKind::Failed) {
            let detail = failure_text(frames);
            self.kill_and_mark(
                slot,
                AgentStatus::Crashed,
                DeathCause::Software,
                detail,
                tick,
            );
            return false;
        }
        let Some(detail) = violation(
            c,
            frames,
            &self.mission.radio,
            &mut self.admission.spans,
            tick,
        ) else {
            return true;
        };
        self.kill_and_mark(
            slot,
            AgentStatus::Crashed,
            DeathCause::Protocol,
            detail,
            tick,
        );
        false
    }
}

/// A text another process sent for `cause_detail` (a failure report, a host's report):
/// UTF-8 (anything else replaced), at most `MAX_FAILURE_BYTES`, control characters but line
/// breaks replaced, trimmed.
pub(super) fn reported_text(payload: &[u8]) -> String {
    let payload = &payload[..payload.len().min(model::wire::MAX_FAILURE_BYTES)];
    let text: String = String::from_utf8_lossy(payload)
        .chars()
        .map(|c| if c.is_control() && c != '\n' { '?' } else { c })
        .collect();
    text.trim().to_string()
}

/// The text of a failure report, for `cause_detail` (see [`reported_text`]).
fn failure_text(payload: &[u8]) -> String {
    let text = reported_text(payload);
    if text.is_empty() {
        "the behaviour failed and said nothing".to_string()
    } else {
        format!("the behaviour failed: {text}")
    }
}

/// What is wrong with the frames of `command` (`frames`: its payload), seen at `tick`, in
/// words for the results; `None` when they agree with its header and keep to the mission's
/// `limits`. `spans` is scratch space.
fn violation(
    command: &AgentCommand,
    frames: &[u8],
    limits: &RadioParams,
    spans: &mut Vec<UplinkSpan>,
    tick: u64,
) -> Option<String> {
    let count = command.frame_count;
    if command.uplink == 0 {
        return if !frames.is_empty() {
            Some(format!(
                "sent {} bytes of frames in tick {tick} without the uplink flag",
                frames.len()
            ))
        } else if count != 0 {
            Some(format!(
                "announced {count} frames in tick {tick} without the uplink flag"
            ))
        } else {
            None
        };
    }
    // The count is checked against the limit and the payload before it sizes anything.
    if let Err(e) = decode_uplink_into(frames, count, limits.max_frames_per_tick, spans) {
        return Some(match e {
            WireError::FrameCountOverLimit { count, limit } => {
                format!("sent {count} frames in tick {tick}; the mission allows {limit} a tick")
            }
            WireError::FrameCountOverPayload { count, bytes, room } => format!(
                "announced {count} frames in tick {tick} in {bytes} bytes, which hold at most {room}"
            ),
            other => format!(
                "sent an uplink in tick {tick} whose {} bytes are not its {count} frames: {other}",
                frames.len()
            ),
        });
    }
    let max = limits.max_frame_bytes as usize;
    spans
        .iter()
        .map(|s| s.bytes.len())
        .find(|&len| len > max)
        .map(|len| {
            format!("sent a frame of {len} bytes in tick {tick}; the mission allows {max} a frame")
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::radio::{Destination, OutFrame, encode_uplink};

    fn uplink(frames: &[OutFrame]) -> (AgentCommand, Vec<u8>) {
        let command = AgentCommand {
            tick: 12,
            uplink: 1,
            frame_count: frames.len() as u32,
            ..Default::default()
        };
        (command, encode_uplink(frames))
    }

    fn frame(bytes: usize) -> OutFrame {
        OutFrame {
            destination: Destination::Broadcast,
            seq: 1,
            bytes: vec![7; bytes],
        }
    }

    fn check(command: &AgentCommand, frames: &[u8]) -> Option<String> {
        violation(
            command,
            frames,
            &RadioParams::default(),
            &mut Vec::new(),
            12,
        )
    }

    #[test]
    fn sound_commands_pass() {
        assert_eq!(check(&AgentCommand::default(), &[]), None);
        let (c, bytes) = uplink(&[frame(256), frame(0), frame(3), frame(1)]);
        assert_eq!(check(&c, &bytes), None);
        // Changed counters alone: an uplink without frames.
        let (c, bytes) = uplink(&[]);
        assert_eq!(check(&c, &bytes), None);
    }

    #[test]
    fn each_kind_of_broken_command_is_named() {
        let (mut c, bytes) = uplink(&[frame(8)]);
        c.frame_count = u32::MAX;
        assert_eq!(
            check(&c, &bytes).as_deref(),
            Some("sent 4294967295 frames in tick 12; the mission allows 4 a tick")
        );
        let (c, bytes) = uplink(&[frame(1), frame(1), frame(1), frame(1), frame(1)]);
        assert_eq!(
            check(&c, &bytes).as_deref(),
            Some("sent 5 frames in tick 12; the mission allows 4 a tick")
        );
        let (c, bytes) = uplink(&[frame(257)]);
        assert_eq!(
            check(&c, &bytes).as_deref(),
            Some("sent a frame of 257 bytes in tick 12; the mission allows 256 a frame")
        );
        let (mut c, bytes) = uplink(&[frame(8)]);
        c.frame_count = 3;
        assert_eq!(
            check(&c, &bytes).as_deref(),
            Some("announced 3 frames in tick 12 in 24 bytes, which hold at most 1")
        );
        let (mut c, bytes) = uplink(&[frame(8), frame(8)]);
        c.frame_count = 1;
        assert_eq!(
            check(&c, &bytes).as_deref(),
            Some(
                "sent an uplink in tick 12 whose 48 bytes are not its 1 frames: \
                 invalid trailing bytes after the last frame"
            )
        );
        let (mut c, bytes) = uplink(&[frame(8)]);
        c.uplink = 0;
        assert_eq!(
            check(&c, &bytes).as_deref(),
            Some("sent 24 bytes of frames in tick 12 without the uplink flag")
        );
        assert_eq!(
            check(&c, &[]).as_deref(),
            Some("announced 1 frames in tick 12 without the uplink flag")
        );
        let (mut c, _) = uplink(&[frame(8)]);
        c.frame_count = 2;
        assert_eq!(
            check(&c, &[]).as_deref(),
            Some("announced 2 frames in tick 12 in 0 bytes, which hold at most 0")
        );
    }
}
