//! Which commands the world hears: an agent is who it says it is, and sends what it says.
//!
//! Each slot is bound to the publisher that sent its `ready` command; a command in a slot's
//! name from any other publisher, or in the name of a slot the run does not have, is dropped
//! and counted (`foreign_commands` in `summary.json`). A command from the bound publisher
//! whose frames break the mission's limits or disagree with its header ends the agent:
//! killed, `crashed` with cause `protocol`. Either way the radio never sees the frames.

//! The command inbox: the commands the agents sent, drained from their services and decoded
//! once, and admission, which judges each and returns a [`Verdict`] for the world to act on.
//!
//! Which commands the world hears: an agent is who it says it is, and sends what it says.
//! Each slot is bound to the publisher that sent its `ready` command; a command in a slot's
//! name from any other publisher, or in the name of a slot the run does not have, is dropped
//! and counted (`foreign_commands` in `summary.json`). A command from the bound publisher
//! whose frames break the mission's limits or disagree with its header ends the agent:
//! killed, `crashed` with cause `protocol`. Either way the radio never sees the frames.

use model::mission::RadioParams;
use model::outcome::DeathCause;
use model::radio::{UplinkSpan, WireError, decode_uplink_into};
use model::wire::{AgentCommand, CommandKind};
use protocol::lockstep::CommandOrigin;

/// Whether a `ready` command may bind its slot to its publisher.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Binding {
    /// During start-up: the first `ready` of a slot binds it.
    Open,
    /// Once the ticks run: every slot that will ever answer is bound.
    Closed,
}

/// What the world does with one command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) enum Verdict {
    /// Heard: it takes part in the tick.
    Admit,
    /// Not heard (and counted where [`Dropped`] says).
    Drop(Dropped),
    /// A host's report that its agent left the run: the gateway's publisher of a slot on
    /// another host sent it, its payload says how ([`Inbox::frames`]).
    HostReport,
    /// The agent is over: the world kills it and marks it `crashed` with `cause`.
    End {
        /// Why.
        cause: DeathCause,
        /// The same in words, for `cause_detail`.
        detail: String,
    },
}

/// Why a command was not heard.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Dropped {
    /// In the name of a slot the run does not have (counted in the run's `foreign_commands`).
    NoSuchSlot,
    /// From a publisher other than the one bound to its slot (counted in the slot's).
    ForeignPublisher,
    /// Its agent already left the run.
    NotAlive,
}

/// What admission needs to know of a command's slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct SlotView {
    /// Its agent's mission id, for the log.
    pub(super) agent_id: u32,
    /// Its agent is still in the run.
    pub(super) alive: bool,
    /// Its agent flies on another host (the gateway speaks for it).
    pub(super) remote: bool,
}

/// One command as drained, its frames a range of [`Inbox`]'s bytes.
#[derive(Debug, Clone)]
struct Received<O> {
    origin: O,
    command: AgentCommand,
    frames: core::ops::Range<usize>,
}

/// The commands of the latest look at the agents' services, and what admission keeps from
/// look to look: which publisher speaks for each slot, and what was dropped. `O` is the
/// publisher's id (a [`CommandOrigin`]; a number in tests). The frames of the commands
/// admitted in a tick stay until the next tick begins, so that the radio's batch is copied
/// from here once ([`Inbox::bytes`]); those of the others go with their look, so that a flood
/// of foreign commands during a long wait holds no more than one look's worth.
#[derive(Debug)]
pub(super) struct Inbox<O = CommandOrigin> {
    received: Vec<Received<O>>,
    /// The frames of the admitted commands of this tick's earlier looks, then those of every
    /// command of `received`, one after another.
    bytes: Vec<u8>,
    /// The end of the last admitted command's frames in `bytes`: what the next look keeps.
    kept_bytes: usize,
    /// By `received` index: judged `Admit`.
    admitted: Vec<bool>,
    /// By slot: the publisher of its `ready` command, the only one heard in its name.
    publishers: Vec<Option<O>>,
    /// By slot: commands in its name from any other publisher, dropped.
    foreign: Vec<u64>,
    /// Commands in the name of a slot the run does not have, dropped.
    unclaimed: u64,
    /// The frames of the command being checked (kept for its memory).
    spans: Vec<UplinkSpan>,
}

impl<O: Copy + Eq> Inbox<O> {
    /// An empty inbox for a run of `slots` agents.
    pub(super) fn new(slots: usize) -> Self {
        Self {
            received: Vec::with_capacity(slots * 2),
            bytes: Vec::new(),
            kept_bytes: 0,
            admitted: Vec::new(),
            publishers: vec![None; slots],
            foreign: vec![0; slots],
            unclaimed: 0,
            spans: Vec::new(),
        }
    }

    /// Forgets the commands and frames of the tick before (not the bindings or the counts).
    pub(super) fn begin_tick(&mut self) {
        self.received.clear();
        self.admitted.clear();
        self.bytes.clear();
        self.kept_bytes = 0;
    }

    /// A new look at the agents' services: the commands pushed from now on are judged and
    /// taken; those of the look before are forgotten, the frames of the admitted ones kept.
    pub(super) fn begin_look(&mut self) {
        self.received.clear();
        self.admitted.clear();
        self.bytes.truncate(self.kept_bytes);
    }

    /// Takes in one command as received from `origin`, with its frames.
    pub(super) fn push(&mut self, origin: O, command: &AgentCommand, frames: &[u8]) {
        let at = self.bytes.len();
        self.bytes.extend_from_slice(frames);
        self.received.push(Received {
            origin,
            command: *command,
            frames: at..self.bytes.len(),
        });
        self.admitted.push(false);
    }

    /// The indexes of the commands of the latest look.
    pub(super) fn this_look(&self) -> core::ops::Range<usize> {
        0..self.received.len()
    }

    /// The command at `index`.
    pub(super) fn command(&self, index: usize) -> &AgentCommand {
        &self.received[index].command
    }

    /// The frames (or a report's payload) of the command at `index`.
    pub(super) fn frames(&self, index: usize) -> &[u8] {
        &self.bytes[self.received[index].frames.clone()]
    }

    /// The admitted commands of the latest look, in the order they came, with where their
    /// frames lie in [`Inbox::bytes`].
    pub(super) fn admitted(
        &self,
    ) -> impl Iterator<Item = (&AgentCommand, core::ops::Range<usize>)> {
        self.received
            .iter()
            .zip(&self.admitted)
            .filter(|(_, admitted)| **admitted)
            .map(|(r, _)| (&r.command, r.frames.clone()))
    }

    /// The frames of this tick's admitted commands (earlier looks'), then those of every
    /// command of the latest look: where [`Inbox::admitted`]'s ranges point.
    pub(super) fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// Commands in the name of `slot` from other publishers, dropped so far.
    pub(super) fn foreign_commands(&self, slot: usize) -> u64 {
        self.foreign.get(slot).copied().unwrap_or(0)
    }

    /// Commands dropped so far in anyone's name: foreign ones and those for no slot.
    pub(super) fn dropped_in_all(&self) -> u64 {
        self.unclaimed + self.foreign.iter().sum::<u64>()
    }

    /// Takes the command at `index` into the tick ([`Inbox::admitted`]): what the world does
    /// on [`Verdict::Admit`].
    pub(super) fn admit(&mut self, index: usize) {
        self.admitted[index] = true;
        self.kept_bytes = self.kept_bytes.max(self.received[index].frames.end);
    }

    /// Judges the command at `index`, seen at `tick`: `slot` is what the world knows of its
    /// slot (`None`: the run has no such slot). A `ready` (or a host's report) binds a free
    /// slot to its publisher while `binding` is open. The world acts on the verdict before
    /// the next command is judged: a command after an `End` finds its slot no longer alive.
    pub(super) fn judge(
        &mut self,
        index: usize,
        slot: Option<SlotView>,
        binding: Binding,
        limits: &RadioParams,
        tick: u64,
    ) -> Verdict {
        let Received {
            origin,
            command: c,
            ref frames,
        } = self.received[index];
        let id = c.slot as usize;
        let Some(view) = slot.filter(|_| id < self.publishers.len()) else {
            if self.unclaimed == 0 {
                log::info!(
                    "dropped a command in the name of slot {}, which the run does not have",
                    c.slot
                );
            }
            self.unclaimed += 1;
            return Verdict::Drop(Dropped::NoSuchSlot);
        };
        // One publisher speaks for one slot: a second `ready` of it claims another's.
        // A remote agent that dies before it is ready is reported by its host: the report
        // binds too (the gateway's publisher of that slot sends both).
        let binds = c.kind() == Ok(CommandKind::Ready)
            || (c.kind() == Ok(CommandKind::Left) && view.remote);
        if binding == Binding::Open
            && binds
            && self.publishers[id].is_none()
            && !self.publishers.contains(&Some(origin))
        {
            self.publishers[id] = Some(origin);
        }
        if self.publishers[id] != Some(origin) {
            if self.foreign[id] == 0 {
                log::info!(
                    "dropped a command in the name of agent {} from a publisher other than its own",
                    view.agent_id
                );
            }
            self.foreign[id] += 1;
            return Verdict::Drop(Dropped::ForeignPublisher);
        }
        if !view.alive {
            return Verdict::Drop(Dropped::NotAlive);
        }
        let frames = &self.bytes[frames.clone()];
        match c.kind() {
            Ok(CommandKind::Left) if view.remote => Verdict::HostReport,
            Ok(CommandKind::Left) => Verdict::End {
                cause: DeathCause::Protocol,
                detail: format!(
                    "sent a host's report (a Left command) in tick {tick}, which only the gateway of an agent on another host may"
                ),
            },
            // The behaviour failed (a Python exception, say) and the agent is on its way out.
            Ok(CommandKind::Failed) => Verdict::End {
                cause: DeathCause::Software,
                detail: failure_text(frames),
            },
            _ => match violation(&c, frames, limits, &mut self.spans, tick) {
                None => Verdict::Admit,
                Some(detail) => Verdict::End {
                    cause: DeathCause::Protocol,
                    detail,
                },
            },
        }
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
    use intruder::{Attack, NO_SLOT, broken_command, motors, ready};
    use model::radio::{Destination, OutFrame, encode_uplink};

    /// A slot of an agent alive here.
    const HERE: SlotView = SlotView {
        agent_id: 1,
        alive: true,
        remote: false,
    };

    /// What the world knows of `slot` in a run of three agents here.
    fn view_of(slot: u32) -> Option<SlotView> {
        (slot < 3).then_some(HERE)
    }

    /// The inbox of a run of three agents whose `ready` bound slot `k` to publisher `k`.
    fn started() -> Inbox<u32> {
        let mut inbox = Inbox::new(3);
        for slot in 0..3 {
            inbox.push(slot, &ready(slot), &[]);
        }
        for k in 0..3 {
            let verdict = inbox.judge(k, Some(HERE), Binding::Open, &RadioParams::default(), 0);
            assert_eq!(verdict, Verdict::Admit);
        }
        inbox
    }

    /// The verdict on `command` (with `frames`) from publisher `origin`, alone in a drain.
    fn judge(
        inbox: &mut Inbox<u32>,
        origin: u32,
        command: &AgentCommand,
        frames: &[u8],
    ) -> Verdict {
        inbox.begin_tick();
        inbox.push(origin, command, frames);
        let verdict = inbox.judge(
            0,
            view_of(command.slot),
            Binding::Closed,
            &RadioParams::default(),
            command.tick,
        );
        // As the world does: only an admitted command takes part in the tick.
        if verdict == Verdict::Admit {
            inbox.admit(0);
        }
        assert_eq!(
            inbox.admitted().count(),
            usize::from(verdict == Verdict::Admit)
        );
        verdict
    }

    /// Every attack of the intruder (tests/intruder.rs flies each): a broken command of its
    /// own ends its agent with cause `protocol` and a detail naming what broke, a command in
    /// another's name or in no slot's is dropped and counted, the others are heard. A new
    /// attack does not compile here until its verdict is written down.
    #[test]
    fn every_attack_of_the_intruder_gets_its_verdict() {
        let limits = RadioParams::default();
        for attack in Attack::ALL {
            let mut inbox = started();
            let broken = broken_command(attack, 1, 10, &limits);
            let ended_with = |inbox: &mut Inbox<u32>, what: &str| {
                let (command, frames) = broken.clone().expect("a broken command");
                match judge(inbox, 1, &command, &frames) {
                    Verdict::End {
                        cause: DeathCause::Protocol,
                        detail,
                    } => assert!(detail.contains(what), "{attack:?}: {detail}"),
                    other => panic!("{attack:?}: {other:?}"),
                }
            };
            match attack {
                Attack::None | Attack::Hog => {
                    assert!(broken.is_none(), "{attack:?}");
                    let honest = motors(1, 10, [0.0; 4]);
                    assert_eq!(judge(&mut inbox, 1, &honest, &[]), Verdict::Admit);
                }
                Attack::Foreign => {
                    assert!(broken.is_none());
                    let dropped = Verdict::Drop(Dropped::ForeignPublisher);
                    assert_eq!(judge(&mut inbox, 1, &motors(0, 10, [1.0; 4]), &[]), dropped);
                    // A second `ready` claims no other slot, even while binding is open.
                    inbox.begin_tick();
                    inbox.push(1, &ready(0), &[]);
                    let verdict = inbox.judge(0, view_of(0), Binding::Open, &limits, 0);
                    assert_eq!(verdict, dropped);
                    let nobody = Verdict::Drop(Dropped::NoSuchSlot);
                    assert_eq!(
                        judge(&mut inbox, 1, &motors(NO_SLOT, 10, [1.0; 4]), &[]),
                        nobody
                    );
                    assert_eq!(inbox.foreign_commands(0), 2);
                    assert_eq!((inbox.foreign_commands(1), inbox.dropped_in_all()), (0, 3));
                    // Its own commands are still heard.
                    assert_eq!(
                        judge(&mut inbox, 1, &motors(1, 11, [0.0; 4]), &[]),
                        Verdict::Admit
                    );
                }
                Attack::FramesMax => ended_with(&mut inbox, "sent 4294967295 frames in tick 10"),
                Attack::OverRate => ended_with(&mut inbox, "sent 5 frames in tick 10"),
                Attack::Oversize => ended_with(&mut inbox, "a frame of 257 bytes"),
                Attack::ShortPayload => ended_with(&mut inbox, "announced 3 frames"),
                Attack::Trailing => ended_with(&mut inbox, "are not its 1 frames"),
                Attack::Unflagged => ended_with(&mut inbox, "without the uplink flag"),
            }
        }
    }

    /// A tick's admitted frames stay where they were taken from, look after look; those of the
    /// commands dropped go with their look.
    #[test]
    fn admitted_frames_last_the_tick_and_dropped_ones_their_look() {
        let mut inbox = started();
        inbox.begin_tick();
        inbox.begin_look();
        let (own, frames) = uplink(&[frame(40)]);
        inbox.push(1, &AgentCommand { slot: 1, ..own }, &frames);
        let verdict = inbox.judge(0, view_of(1), Binding::Closed, &RadioParams::default(), 12);
        assert_eq!(verdict, Verdict::Admit);
        inbox.admit(0);
        let (_, taken) = inbox.admitted().next().map(|(c, r)| (*c, r)).unwrap();
        for look in 0..3 {
            inbox.begin_look();
            let foreign = AgentCommand { slot: 0, ..own };
            inbox.push(2, &foreign, &[look; 500]);
            let verdict = inbox.judge(0, view_of(0), Binding::Closed, &RadioParams::default(), 12);
            assert_eq!(verdict, Verdict::Drop(Dropped::ForeignPublisher));
            assert_eq!(inbox.admitted().count(), 0, "only this look's are taken");
            assert_eq!(inbox.bytes().len(), frames.len() + 500, "one look's worth");
            assert_eq!(&inbox.bytes()[taken.clone()], frames.as_slice());
        }
        inbox.begin_tick();
        assert!(inbox.bytes().is_empty());
    }

    #[test]
    fn reports_failures_and_the_dead_get_their_verdicts() {
        let mut inbox = started();
        let left = AgentCommand {
            slot: 2,
            tick: 7,
            kind: CommandKind::Left.into(),
            ..Default::default()
        };
        // Only a host's gateway may report an agent gone.
        match judge(&mut inbox, 2, &left, &[1]) {
            Verdict::End {
                cause: DeathCause::Protocol,
                detail,
            } => assert!(detail.contains("a Left command"), "{detail}"),
            other => panic!("{other:?}"),
        }
        let failed = AgentCommand {
            kind: CommandKind::Failed.into(),
            ..left
        };
        assert_eq!(
            judge(&mut inbox, 2, &failed, b"ZeroDivisionError"),
            Verdict::End {
                cause: DeathCause::Software,
                detail: "the behaviour failed: ZeroDivisionError".into()
            }
        );
        // Its agent gone, a command of its own is dropped.
        inbox.begin_tick();
        inbox.push(2, &motors(2, 8, [0.0; 4]), &[]);
        let gone = SlotView {
            alive: false,
            ..HERE
        };
        let verdict = inbox.judge(0, Some(gone), Binding::Closed, &RadioParams::default(), 8);
        assert_eq!(verdict, Verdict::Drop(Dropped::NotAlive));
        // A remote slot's report binds it and is the host's word on its agent.
        let mut inbox = Inbox::<u32>::new(1);
        inbox.push(9, &AgentCommand { slot: 0, ..left }, &[1]);
        let remote = SlotView {
            remote: true,
            ..HERE
        };
        let verdict = inbox.judge(0, Some(remote), Binding::Open, &RadioParams::default(), 0);
        assert_eq!(verdict, Verdict::HostReport);
        assert_eq!(inbox.frames(0), &[1]);
    }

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
