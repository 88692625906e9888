//! Reading back what [`crate::Writer`] writes: every message of the channels asked for, in
//! file order, from the data section alone (a file cut short, without its summary, reads up
//! to its last whole chunk). Chunks are checked against their CRC; compression `""` and
//! `lz4` are read.

use std::collections::HashMap;
use std::io::Read as _;

const MAGIC: &[u8] = b"\x89MCAP0\r\n";
const OP_CHANNEL: u8 = 0x04;
const OP_MESSAGE: u8 = 0x05;
const OP_CHUNK: u8 = 0x06;
const OP_DATA_END: u8 = 0x0F;

/// A message read back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message {
    /// Its channel's topic.
    pub topic: String,
    /// Its log time, ns.
    pub log_time_ns: u64,
    /// Its data.
    pub data: Vec<u8>,
}

/// Why a file could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReadError {
    /// It does not start with MCAP's magic.
    #[error("not an MCAP file (no magic)")]
    NoMagic,
    /// A record's content is shorter than its fields.
    #[error("a record of opcode {opcode:#04x} at byte {at} is cut short")]
    Truncated {
        /// Its opcode.
        opcode: u8,
        /// Where it starts.
        at: usize,
    },
    /// A chunk is compressed in a way this reader does not know.
    #[error("a chunk at byte {at} is compressed with '{compression}', not lz4 or none")]
    Compression {
        /// Where it starts.
        at: usize,
        /// Its compression.
        compression: String,
    },
    /// A chunk's records do not match its size or CRC.
    #[error("the chunk at byte {0} does not match its size or CRC")]
    BadChunk(usize),
    /// A message names a channel no record before it declared.
    #[error("a message names channel {0}, which no record declared before it")]
    UnknownChannel(u16),
}

/// Little-endian fields of a record's content, each checked.
struct Fields<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Fields<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let out = self.bytes.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(out)
    }
    fn u16(&mut self) -> Option<u16> {
        Some(u16::from_le_bytes(self.take(2)?.try_into().ok()?))
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    fn string(&mut self) -> Option<&'a str> {
        let n = self.u32()? as usize;
        std::str::from_utf8(self.take(n)?).ok()
    }
    fn rest(&mut self) -> &'a [u8] {
        let out = self.bytes.get(self.at..).unwrap_or_default();
        self.at = self.bytes.len();
        out
    }
}

/// The whole records of `bytes` from `at`: (offset, opcode, content); a record cut short
/// ends them.
fn records(bytes: &[u8], mut at: usize) -> impl Iterator<Item = (usize, u8, &[u8])> {
    std::iter::from_fn(move || {
        let opcode = *bytes.get(at)?;
        let len = u64::from_le_bytes(bytes.get(at + 1..at + 9)?.try_into().ok()?);
        let start = at + 9;
        let content = bytes.get(start..start.checked_add(usize::try_from(len).ok()?)?)?;
        let record = (at, opcode, content);
        at = start + content.len();
        Some(record)
    })
}

/// Every message on a channel whose topic `want` accepts, in file order.
pub fn messages(bytes: &[u8], want: impl Fn(&str) -> bool) -> Result<Vec<Message>, ReadError> {
    if !bytes.starts_with(MAGIC) {
        return Err(ReadError::NoMagic);
    }
    let mut topics: HashMap<u16, (String, bool)> = HashMap::new();
    let mut out = Vec::new();
    for (at, opcode, content) in records(bytes, MAGIC.len()) {
        match opcode {
            OP_CHANNEL => {
                let mut f = Fields {
                    bytes: content,
                    at: 0,
                };
                let parsed = (|| {
                    let id = f.u16()?;
                    let _schema = f.u16()?;
                    Some((id, f.string()?.to_string()))
                })();
                let (id, topic) = parsed.ok_or(ReadError::Truncated { opcode, at })?;
                let wanted = want(&topic);
                topics.insert(id, (topic, wanted));
            }
            OP_CHUNK => {
                let inner = chunk_records(content, at)?;
                for (inner_at, opcode, record) in records(&inner, 0) {
                    if opcode == OP_MESSAGE {
                        take_message(record, inner_at, &topics, &mut out)?;
                    }
                }
            }
            OP_MESSAGE => take_message(content, at, &topics, &mut out)?,
            OP_DATA_END => break,
            _ => {}
        }
    }
    Ok(out)
}

/// The records of a chunk, decompressed and checked.
fn chunk_records(content: &[u8], at: usize) -> Result<Vec<u8>, ReadError> {
    let truncated = ReadError::Truncated {
        opcode: OP_CHUNK,
        at,
    };
    let mut f = Fields {
        bytes: content,
        at: 0,
    };
    let (_start, _end) = (
        f.u64().ok_or(truncated.clone())?,
        f.u64().ok_or(truncated.clone())?,
    );
    let size = f.u64().ok_or(truncated.clone())?;
    let crc = f.u32().ok_or(truncated.clone())?;
    let compression = f.string().ok_or(truncated.clone())?.to_string();
    let len = f.u64().ok_or(truncated.clone())?;
    let body = f
        .take(usize::try_from(len).map_err(|_| truncated.clone())?)
        .ok_or(truncated)?;
    let records = match compression.as_str() {
        "" => body.to_vec(),
        "lz4" => {
            // At most the size the chunk gives (and one byte more, to tell a lie): a broken
            // chunk cannot make the reader take all memory.
            let mut out = Vec::new();
            lz4_flex::frame::FrameDecoder::new(body)
                .take(size.saturating_add(1))
                .read_to_end(&mut out)
                .map_err(|_| ReadError::BadChunk(at))?;
            out
        }
        _ => return Err(ReadError::Compression { at, compression }),
    };
    if records.len() as u64 != size || (crc != 0 && crc32fast::hash(&records) != crc) {
        return Err(ReadError::BadChunk(at));
    }
    Ok(records)
}

fn take_message(
    content: &[u8],
    at: usize,
    topics: &HashMap<u16, (String, bool)>,
    out: &mut Vec<Message>,
) -> Result<(), ReadError> {
    let mut f = Fields {
        bytes: content,
        at: 0,
    };
    let truncated = ReadError::Truncated {
        opcode: OP_MESSAGE,
        at,
    };
    let channel = f.u16().ok_or(truncated.clone())?;
    let _sequence = f.u32().ok_or(truncated.clone())?;
    let log_time_ns = f.u64().ok_or(truncated.clone())?;
    let _publish_time = f.u64().ok_or(truncated)?;
    let (topic, wanted) = topics
        .get(&channel)
        .ok_or(ReadError::UnknownChannel(channel))?;
    if *wanted {
        out.push(Message {
            topic: topic.clone(),
            log_time_ns,
            data: f.rest().to_vec(),
        });
    }
    Ok(())
}
