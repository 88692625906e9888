//! What gateway and relay say to each other over Zenoh.
//!
//! Joining is rare and travels as JSON ([`Join`], [`JoinReply`]). The ticks are binary: the
//! world's own `#[repr(C)]` samples copied byte for byte, so that the agents on a relay's
//! host read exactly what those beside the world read, and the world reads exactly what
//! they sent.
//!
//! - [`Down::State`] (gateway → relay, every state the world wakes agents for): the state
//!   header, the bodies, and the inbox of the tick when the radio filled one.
//! - [`Down::Expelled`]: the gateway gave up on the relay (it missed the watchdog).
//! - [`Up::Batch`] (relay → gateway): commands to publish in the world, each in its slot's
//!   name, and, when `tick` is set, the relay's answer to that tick: every live agent of its
//!   host is in it.
//! - [`Up::Bye`]: the relay's agents are gone and it leaves.

use model::mission::AgentLaunch;
use model::radio::InboxHeader;
use model::wire::{AgentCommand, BodyState, CommandKind, LeftCause, StateHeader};
use serde::{Deserialize, Serialize};

/// The version of this exchange; a relay of another version is refused.
pub const LINK_VERSION: u32 = 1;

/// A relay's request to join a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Join {
    /// [`LINK_VERSION`] of the relay.
    pub version: u32,
    /// The host's name, as the mission places agents on it.
    pub name: String,
    /// The run's key, when the relay was given one.
    pub key: Option<String>,
    /// The run the relay means to join (`--run`), if it says.
    pub run: Option<String>,
    /// The digest of the mission file the relay means to fly (`--mission`), if it says.
    pub mission_digest: Option<String>,
    /// True on a little-endian host: the samples travel as their bytes, so both ends must
    /// agree.
    pub little_endian: bool,
}

/// The gateway's answer to a [`Join`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum JoinReply {
    /// Welcome: what the relay starts.
    Accepted(Accepted),
    /// Refused, and why.
    Refused(String),
}

/// What a relay needs to fly its agents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Accepted {
    /// The run's name (its services have the same names on every host).
    pub run_name: String,
    /// Agents of the run, to size the services.
    pub agent_count: u32,
    /// UAVs of the run: entries of the state.
    pub uav_count: u32,
    /// `[Global] watchdog`, s: the relay's watchdog on its agents.
    pub watchdog_s: f64,
    /// `[Global] python`, as written.
    pub python: Option<String>,
    /// `[Global] agentMemoryLimit`, MB.
    #[serde(default = "model::mission::default_agent_memory_limit_mb")]
    pub agent_memory_limit_mb: u64,
    /// The launch description of each of its agents.
    pub agents: Vec<AgentLaunch>,
}

/// A `left` command (see [`CommandKind::Left`]): the agent in `slot` is gone at `tick`, for `cause`, as `text` says.
pub fn left(tick: u64, slot: u32, cause: LeftCause, text: &str) -> (AgentCommand, Vec<u8>) {
    let mut payload = vec![u8::from(cause)];
    payload.extend_from_slice(text.as_bytes());
    payload.truncate(model::wire::MAX_FAILURE_BYTES);
    (
        AgentCommand {
            tick,
            slot,
            kind: CommandKind::Left.into(),
            ..Default::default()
        },
        payload,
    )
}

/// Types whose bytes are their whole value: `#[repr(C)]`, made of integers and floats only,
/// with every byte a field's (no padding), so any bytes of the right length are a value.
///
/// # Safety
/// Implement only for such types.
unsafe trait Plain: Copy + Default {}
// SAFETY: all four are #[repr(C)] of integers and floats with explicit reserved fields;
// protocol's layout tests pin their sizes and offsets (no padding).
unsafe impl Plain for StateHeader {}
// SAFETY: as above.
unsafe impl Plain for BodyState {}
// SAFETY: as above.
unsafe impl Plain for AgentCommand {}
// SAFETY: as above.
unsafe impl Plain for InboxHeader {}

fn put<T: Plain>(out: &mut Vec<u8>, value: &T) {
    // SAFETY: T is Plain: every one of its size_of bytes is initialised.
    let bytes =
        unsafe { core::slice::from_raw_parts((value as *const T).cast::<u8>(), size_of::<T>()) };
    out.extend_from_slice(bytes);
}

fn put_u32(out: &mut Vec<u8>, value: u32) {
    out.extend_from_slice(&value.to_le_bytes());
}

/// Why a message could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// It ends before its last field.
    #[error("a message of {0} bytes ends early")]
    Short(usize),
    /// Its first byte names no message.
    #[error("unknown message tag {0}")]
    Tag(u8),
    /// Bytes follow its last field.
    #[error("{0} bytes follow the message")]
    Trailing(usize),
}

/// Reads fields from the front of a message.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&end| end <= self.bytes.len())
            .ok_or(DecodeError::Short(self.bytes.len()))?;
        let out = &self.bytes[self.at..end];
        self.at = end;
        Ok(out)
    }

    fn u8(&mut self) -> Result<u8, DecodeError> {
        Ok(self.take(1)?[0])
    }

    fn u32(&mut self) -> Result<u32, DecodeError> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn u64(&mut self) -> Result<u64, DecodeError> {
        let b = self.take(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }

    fn plain<T: Plain>(&mut self) -> Result<T, DecodeError> {
        let bytes = self.take(size_of::<T>())?;
        let mut value = T::default();
        // SAFETY: T is Plain: any size_of::<T>() bytes are a value of it; the copy writes
        // exactly that many into it.
        unsafe {
            core::ptr::copy_nonoverlapping(
                bytes.as_ptr(),
                (&mut value as *mut T).cast::<u8>(),
                size_of::<T>(),
            );
        }
        Ok(value)
    }

    /// A length (u32) then that many bytes.
    fn block(&mut self) -> Result<&'a [u8], DecodeError> {
        let n = self.u32()? as usize;
        self.take(n)
    }

    fn finish(self) -> Result<(), DecodeError> {
        match self.bytes.len() - self.at {
            0 => Ok(()),
            n => Err(DecodeError::Trailing(n)),
        }
    }
}

/// Gateway → relay.
#[derive(Debug, Clone, PartialEq)]
pub enum Down {
    /// A state of the world, with the inbox of its tick when there is one.
    State {
        /// The state's header.
        header: StateHeader,
        /// Every UAV, by slot.
        bodies: Vec<BodyState>,
        /// The inbox the radio published for this tick.
        inbox: Option<(InboxHeader, Vec<u8>)>,
    },
    /// The gateway no longer hears this relay: why.
    Expelled(String),
}

const DOWN_STATE: u8 = 1;
const DOWN_EXPELLED: u8 = 2;

impl Down {
    /// Writes a [`Down::State`] from borrowed parts, without building the value.
    pub fn encode_state(
        header: &StateHeader,
        bodies: &[BodyState],
        inbox: Option<(&InboxHeader, &[u8])>,
        out: &mut Vec<u8>,
    ) {
        out.clear();
        out.push(DOWN_STATE);
        put(out, header);
        put_u32(out, bodies.len() as u32);
        for b in bodies {
            put(out, b);
        }
        match inbox {
            Some((h, payload)) => {
                out.push(1);
                put(out, h);
                put_u32(out, payload.len() as u32);
                out.extend_from_slice(payload);
            }
            None => out.push(0),
        }
    }

    /// The message's bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut out = Vec::new();
        match self {
            Down::State {
                header,
                bodies,
                inbox,
            } => Self::encode_state(
                header,
                bodies,
                inbox.as_ref().map(|(h, p)| (h, p.as_slice())),
                &mut out,
            ),
            Down::Expelled(why) => {
                out.push(DOWN_EXPELLED);
                out.extend_from_slice(why.as_bytes());
            }
        }
        out
    }

    /// Reads a message.
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        let mut r = Reader::new(bytes);
        match r.u8()? {
            DOWN_STATE => {
                let header = r.plain::<StateHeader>()?;
                let count = r.u32()? as usize;
                // Sized by what the bytes can hold, not by what they claim.
                let room = (bytes.len() / size_of::<BodyState>()).min(count);
                let mut bodies = Vec::with_capacity(room);
                for _ in 0..count {
                    bodies.push(r.plain::<BodyState>()?);
                }
                let inbox = match r.u8()? {
                    0 => None,
                    _ => {
                        let h = r.plain::<InboxHeader>()?;
                        Some((h, r.block()?.to_vec()))
                    }
                };
                r.finish()?;
                Ok(Down::State {
                    header,
                    bodies,
                    inbox,
                })
            }
            DOWN_EXPELLED => Ok(Down::Expelled(
                String::from_utf8_lossy(&bytes[1..]).into_owned(),
            )),
            tag => Err(DecodeError::Tag(tag)),
        }
    }
}

/// Relay → gateway.
#[derive(Debug, Clone, PartialEq)]
pub enum Up {
    /// Commands for the world, each with its payload; with `tick`, the relay's answer to it.
    Batch {
        /// The tick this batch answers, if it does.
        tick: Option<u64>,
        /// The commands, in the order the relay took them.
        commands: Vec<(AgentCommand, Vec<u8>)>,
    },
    /// The relay leaves: its agents are gone.
    Bye,
}

const UP_BATCH: u8 = 1;
const UP_BYE: u8 = 2;

impl Up {
    /// The message's bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut out = Vec::new();
        match self {
            Up::Batch { tick, commands } => {
                out.push(UP_BATCH);
                match tick {
                    Some(t) => {
                        out.push(1);
                        out.extend_from_slice(&t.to_le_bytes());
                    }
                    None => out.push(0),
                }
                put_u32(&mut out, commands.len() as u32);
                for (c, payload) in commands {
                    put(&mut out, c);
                    put_u32(&mut out, payload.len() as u32);
                    out.extend_from_slice(payload);
                }
            }
            Up::Bye => out.push(UP_BYE),
        }
        out
    }

    /// Reads a message.
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        let mut r = Reader::new(bytes);
        match r.u8()? {
            UP_BATCH => {
                let tick = match r.u8()? {
                    0 => None,
                    _ => Some(r.u64()?),
                };
                let count = r.u32()? as usize;
                let mut commands = Vec::with_capacity(count.min(bytes.len() / 108));
                for _ in 0..count {
                    let c = r.plain::<AgentCommand>()?;
                    commands.push((c, r.block()?.to_vec()));
                }
                r.finish()?;
                Ok(Up::Batch { tick, commands })
            }
            UP_BYE => {
                r.finish()?;
                Ok(Up::Bye)
            }
            tag => Err(DecodeError::Tag(tag)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body(i: u32) -> BodyState {
        BodyState {
            agent_id: i,
            status: 1,
            position_m: [1.5, -2.0, f64::from(i)],
            motor_thrust_n: [0.1, 0.2, 0.3, 0.4],
            ..Default::default()
        }
    }

    #[test]
    fn a_state_with_its_inbox_comes_back_byte_for_byte() {
        let down = Down::State {
            header: StateHeader {
                tick: 42,
                sim_time_s: 0.105,
                phase: 1,
                body_count: 3,
                base_station: 0,
                flags: 1,
            },
            bodies: (0..3).map(body).collect(),
            inbox: Some((
                InboxHeader {
                    tick: 42,
                    receiver_count: 4,
                    ..Default::default()
                },
                vec![1, 2, 3, 4, 5],
            )),
        };
        let bytes = down.encode();
        assert_eq!(Down::decode(&bytes), Ok(down.clone()));
        assert_eq!(Down::decode(&bytes).unwrap().encode(), bytes);
        let quiet = Down::State {
            header: StateHeader::default(),
            bodies: Vec::new(),
            inbox: None,
        };
        assert_eq!(Down::decode(&quiet.encode()), Ok(quiet));
        let out = Down::Expelled("missed tick 9".into());
        assert_eq!(Down::decode(&out.encode()), Ok(out));
    }

    #[test]
    fn a_batch_keeps_its_commands_in_order_with_their_frames() {
        let up = Up::Batch {
            tick: Some(7),
            commands: vec![
                (
                    AgentCommand {
                        tick: 7,
                        slot: 3,
                        kind: 2,
                        motors: [0.5; 4],
                        estimated_position_m: [1.0, 2.0, 3.0],
                        ..Default::default()
                    },
                    vec![9; 40],
                ),
                (
                    AgentCommand {
                        slot: 4,
                        kind: 5,
                        ..Default::default()
                    },
                    b"\x01exited".to_vec(),
                ),
            ],
        };
        assert_eq!(Up::decode(&up.encode()), Ok(up));
        let ready = Up::Batch {
            tick: None,
            commands: Vec::new(),
        };
        assert_eq!(Up::decode(&ready.encode()), Ok(ready));
        assert_eq!(Up::decode(&Up::Bye.encode()), Ok(Up::Bye));
    }

    #[test]
    fn torn_or_foreign_bytes_are_errors_not_panics() {
        let bytes = Down::State {
            header: StateHeader::default(),
            bodies: (0..2).map(body).collect(),
            inbox: None,
        }
        .encode();
        for cut in 0..bytes.len() {
            assert!(Down::decode(&bytes[..cut]).is_err(), "cut at {cut}");
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert_eq!(Down::decode(&longer), Err(DecodeError::Trailing(1)));
        assert_eq!(Up::decode(&[9]), Err(DecodeError::Tag(9)));
        // A count far beyond the bytes is refused without allocating for it.
        let mut huge = vec![UP_BATCH, 0];
        huge.extend_from_slice(&u32::MAX.to_le_bytes());
        assert!(Up::decode(&huge).is_err());
    }
}
