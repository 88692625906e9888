//! The radio's wire format: what agents hand the radio (uplink) and what the radio hands
//! them (inbox), plus the counters it keeps.
//!
//! Both travel as byte slices with a `#[repr(C)]` user header. The bytes are written and read
//! field by field, little-endian, at fixed offsets (layout in `docs/protocol.md`), so a
//! malformed slice is an error, never undefined behaviour or a panic.

use iceoryx2::prelude::ZeroCopySend;

/// Which channel a frame travels on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// UAV to UAV, within range.
    ShortRange,
    /// UAV to and from the base station, any distance.
    LongRange,
}

/// Where a frame goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Destination {
    /// One UAV by agent id (short range).
    Uav(u32),
    /// Every live UAV within range (short range).
    Broadcast,
    /// The base station (long range).
    BaseStation,
    /// Every live UAV, from the base station (long range).
    AllUavs,
}

impl Destination {
    /// The channel a UAV's frame to this destination uses (the base station's frames always
    /// go long range).
    pub fn channel(self) -> Channel {
        match self {
            Self::Uav(_) | Self::Broadcast => Channel::ShortRange,
            Self::BaseStation | Self::AllUavs => Channel::LongRange,
        }
    }

    fn encode(self) -> (u8, u32) {
        match self {
            Self::Uav(id) => (0, id),
            Self::Broadcast => (1, 0),
            Self::BaseStation => (2, 0),
            Self::AllUavs => (3, 0),
        }
    }

    fn decode(kind: u8, id: u32) -> Option<Self> {
        match kind {
            0 => Some(Self::Uav(id)),
            1 => Some(Self::Broadcast),
            2 => Some(Self::BaseStation),
            3 => Some(Self::AllUavs),
            _ => None,
        }
    }
}

/// What an agent sent in one tick (frames, or only changed counters): it rides with the
/// agent's command, and the world hands every one of a tick to the radio in one batch
/// ([`put_uplink`], [`uplinks_in`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct UplinkHeader {
    /// The tick the frames were sent at.
    pub tick: u64,
    /// The sender's slot.
    pub slot: u32,
    /// Frames in the payload.
    pub frame_count: u32,
    /// Frames refused at the sender so far for exceeding the size limit.
    pub refused_oversize: u32,
    /// Frames refused at the sender so far for exceeding the per-tick limit.
    pub refused_rate: u32,
    /// Received frames so far that failed to decode at this agent.
    pub malformed: u32,
}

/// User header of the uplink batch the world hands the radio with `state(n)`: every uplink
/// of tick n. 16 bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("uavsim.UplinkBatchHeader.v1")]
#[repr(C)]
pub struct UplinkBatchHeader {
    /// The tick the uplinks were sent at.
    pub tick: u64,
    /// Uplinks in the payload.
    pub uplink_count: u32,
    /// Reserved, zero.
    pub reserved: u32,
}

/// Size of one uplink's head in a batch: tick u64, slot u32, frame count u32, the three
/// counters u32, payload length u32.
pub const UPLINK_RECORD_HEAD: usize = 32;

/// Appends one uplink (`payload`: its encoded frames) to a batch.
pub fn put_uplink(batch: &mut Vec<u8>, header: &UplinkHeader, payload: &[u8]) {
    batch.extend_from_slice(&header.tick.to_le_bytes());
    for v in [
        header.slot,
        header.frame_count,
        header.refused_oversize,
        header.refused_rate,
        header.malformed,
        payload.len() as u32,
    ] {
        batch.extend_from_slice(&v.to_le_bytes());
    }
    batch.extend_from_slice(payload);
}

/// The uplinks of a batch, in batch order; an error ends it.
pub fn uplinks_in(batch: &[u8]) -> impl Iterator<Item = Result<(UplinkHeader, &[u8]), WireError>> {
    let mut at = 0;
    core::iter::from_fn(move || {
        if at >= batch.len() {
            return None;
        }
        let record = (|| {
            let field = |k: usize| u32_at(batch, at + 8 + 4 * k, "uplink head");
            let header = UplinkHeader {
                tick: u64_at(batch, at, "uplink head")?,
                slot: field(0)?,
                frame_count: field(1)?,
                refused_oversize: field(2)?,
                refused_rate: field(3)?,
                malformed: field(4)?,
            };
            let len = field(5)? as usize;
            let start = at + UPLINK_RECORD_HEAD;
            let payload = batch
                .get(start..start + len)
                .ok_or(WireError::Truncated("uplink payload"))?;
            Ok((header, payload, start + len))
        })();
        Some(match record {
            Ok((header, payload, next)) => {
                at = next;
                Ok((header, payload))
            }
            Err(e) => {
                at = batch.len();
                Err(e)
            }
        })
    })
}

/// User header of an inbox sample: every frame due at one tick, for every receiver. 24 bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("uavsim.InboxHeader.v1")]
#[repr(C)]
pub struct InboxHeader {
    /// The tick the frames are delivered at.
    pub tick: u64,
    /// Receivers (UAV slots, then the base station).
    pub receiver_count: u32,
    /// Distinct frames.
    pub frame_count: u32,
    /// Frame-receiver pairs.
    pub delivery_count: u32,
    /// Reserved, zero.
    pub reserved: u32,
}

/// What the radio counts for one agent. 80 bytes.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
#[type_name("uavsim.RadioCounters.v1")]
#[repr(C)]
pub struct RadioCounters {
    /// Frames this agent sent that reached the radio.
    pub sent: u64,
    /// Deliveries of its frames (a broadcast counts once per receiver).
    pub delivered: u64,
    /// Unicast frames whose receiver was out of range.
    pub lost_out_of_range: u64,
    /// Deliveries lost to the channel's loss draw.
    pub lost_loss_draw: u64,
    /// Deliveries whose receiver was dead, or unknown, when routed or due.
    pub lost_receiver_dead: u64,
    /// Frames refused at the sender: larger than the size limit.
    pub refused_over_size: u64,
    /// Frames refused at the sender: over the per-tick limit.
    pub refused_over_rate: u64,
    /// Uplink frames the radio could not read (a broken sender).
    pub rejected_malformed_uplink: u64,
    /// Frames delivered to this agent.
    pub received: u64,
    /// Frames delivered to this agent that failed to decode there.
    pub received_malformed: u64,
}

impl RadioCounters {
    /// Adds `other` field by field.
    pub fn add(&mut self, other: &Self) {
        self.sent += other.sent;
        self.delivered += other.delivered;
        self.lost_out_of_range += other.lost_out_of_range;
        self.lost_loss_draw += other.lost_loss_draw;
        self.lost_receiver_dead += other.lost_receiver_dead;
        self.refused_over_size += other.refused_over_size;
        self.refused_over_rate += other.refused_over_rate;
        self.rejected_malformed_uplink += other.rejected_malformed_uplink;
        self.received += other.received;
        self.received_malformed += other.received_malformed;
    }
}

/// User header of a stats sample: the radio's counters as of a tick. 24 bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("uavsim.RadioStatsHeader.v1")]
#[repr(C)]
pub struct RadioStatsHeader {
    /// The tick the counters are complete for (routing and delivery of that tick done).
    pub tick: u64,
    /// The next tick at which a routed frame is due; `u64::MAX` when none is.
    pub next_due_tick: u64,
    /// Entries (UAV slots, then the base station).
    pub agent_count: u32,
    /// Reserved, zero.
    pub reserved: u32,
}

/// Why a byte slice is not a valid uplink or inbox.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    /// The slice ends inside a field or frame.
    #[error("truncated: {0}")]
    Truncated(&'static str),
    /// A field holds a value outside its range.
    #[error("invalid {0}")]
    Invalid(&'static str),
}

fn u32_at(bytes: &[u8], at: usize, what: &'static str) -> Result<u32, WireError> {
    bytes
        .get(at..at + 4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .ok_or(WireError::Truncated(what))
}

fn u64_at(bytes: &[u8], at: usize, what: &'static str) -> Result<u64, WireError> {
    let lo = u32_at(bytes, at, what)?;
    let hi = u32_at(bytes, at + 4, what)?;
    Ok(u64::from(lo) | (u64::from(hi) << 32))
}

/// Size of one frame's head in an uplink: kind u8, 3 reserved, id u32, seq u32, len u32.
pub const UPLINK_FRAME_HEAD: usize = 16;

/// One frame an agent sends.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutFrame {
    /// Where it goes.
    pub destination: Destination,
    /// The sender's running number for the frame.
    pub seq: u32,
    /// The encoded message.
    pub bytes: Vec<u8>,
}

/// The uplink payload of `frames`.
pub fn encode_uplink(frames: &[OutFrame]) -> Vec<u8> {
    let len: usize = frames
        .iter()
        .map(|f| UPLINK_FRAME_HEAD + f.bytes.len())
        .sum();
    let mut out = Vec::with_capacity(len);
    for f in frames {
        let (kind, id) = f.destination.encode();
        out.extend_from_slice(&[kind, 0, 0, 0]);
        out.extend_from_slice(&id.to_le_bytes());
        out.extend_from_slice(&f.seq.to_le_bytes());
        out.extend_from_slice(&(f.bytes.len() as u32).to_le_bytes());
        out.extend_from_slice(&f.bytes);
    }
    out
}

/// A frame read from an uplink payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UplinkFrame<'a> {
    /// Where it goes.
    pub destination: Destination,
    /// The sender's running number.
    pub seq: u32,
    /// The encoded message.
    pub bytes: &'a [u8],
}

/// Reads `count` frames from an uplink payload; refuses trailing or missing bytes.
pub fn decode_uplink(bytes: &[u8], count: u32) -> Result<Vec<UplinkFrame<'_>>, WireError> {
    let mut frames = Vec::with_capacity(count as usize);
    let mut at = 0;
    for _ in 0..count {
        let kind = *bytes.get(at).ok_or(WireError::Truncated("frame head"))?;
        let id = u32_at(bytes, at + 4, "frame destination")?;
        let seq = u32_at(bytes, at + 8, "frame sequence")?;
        let len = u32_at(bytes, at + 12, "frame length")? as usize;
        let destination =
            Destination::decode(kind, id).ok_or(WireError::Invalid("destination kind"))?;
        let start = at + UPLINK_FRAME_HEAD;
        let body = bytes
            .get(start..start + len)
            .ok_or(WireError::Truncated("frame bytes"))?;
        frames.push(UplinkFrame {
            destination,
            seq,
            bytes: body,
        });
        at = start + len;
    }
    if at != bytes.len() {
        return Err(WireError::Invalid("trailing bytes after the last frame"));
    }
    Ok(frames)
}

/// Size of one frame record in an inbox: sender u32, channel u8, broadcast u8, 2 reserved,
/// sent tick u64, seq u32, offset u32, len u32.
pub const INBOX_FRAME_RECORD: usize = 28;

/// A frame as delivered.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InFrame {
    /// The sender's agent id.
    pub from: u32,
    /// The channel it came on.
    pub channel: Channel,
    /// True when it was a broadcast.
    pub broadcast: bool,
    /// The tick it was sent at.
    pub sent_tick: u64,
    /// The sender's running number.
    pub seq: u32,
    /// The encoded message.
    pub bytes: Vec<u8>,
}

/// Builds an inbox payload: frames stored once, and for every receiver the list of frames
/// it gets (compressed rows).
#[derive(Debug, Default)]
pub struct InboxBuilder {
    frames: Vec<u8>,
    bytes: Vec<u8>,
    frame_count: u32,
    /// (receiver, frame index) pairs in routing order.
    deliveries: Vec<(u32, u32)>,
    /// Scratch of [`InboxBuilder::finish`], kept from tick to tick: row starts, the next free
    /// place of each row, the rows, and the payload.
    starts: Vec<u32>,
    next: Vec<u32>,
    rows: Vec<u32>,
    out: Vec<u8>,
}

/// Appends `values` to `out` as little-endian u32s.
fn put_u32s(out: &mut Vec<u8>, values: &[u32]) {
    let at = out.len();
    out.resize(at + 4 * values.len(), 0);
    for (chunk, v) in out[at..].chunks_exact_mut(4).zip(values) {
        chunk.copy_from_slice(&v.to_le_bytes());
    }
}

impl InboxBuilder {
    /// Clears the builder for the next tick, keeping its memory.
    pub fn clear(&mut self) {
        self.frames.clear();
        self.bytes.clear();
        self.frame_count = 0;
        self.deliveries.clear();
    }

    /// Stores a frame; returns its index for [`InboxBuilder::deliver`].
    pub fn add_frame(
        &mut self,
        from: u32,
        channel: Channel,
        broadcast: bool,
        sent_tick: u64,
        seq: u32,
        bytes: &[u8],
    ) -> u32 {
        let offset = self.bytes.len() as u32;
        self.bytes.extend_from_slice(bytes);
        self.frames.extend_from_slice(&from.to_le_bytes());
        self.frames.push(match channel {
            Channel::ShortRange => 0,
            Channel::LongRange => 1,
        });
        self.frames.push(u8::from(broadcast));
        self.frames.extend_from_slice(&[0, 0]);
        self.frames.extend_from_slice(&sent_tick.to_le_bytes());
        self.frames.extend_from_slice(&seq.to_le_bytes());
        self.frames.extend_from_slice(&offset.to_le_bytes());
        self.frames
            .extend_from_slice(&(bytes.len() as u32).to_le_bytes());
        self.frame_count += 1;
        self.frame_count - 1
    }

    /// Delivers frame `frame` to `receiver` (below the receiver count given to `finish`).
    #[inline]
    pub fn deliver(&mut self, receiver: u32, frame: u32) {
        self.deliveries.push((receiver, frame));
    }

    /// Number of frame-receiver pairs so far.
    pub fn delivery_count(&self) -> usize {
        self.deliveries.len()
    }

    /// The header and payload for `receivers` receivers at `tick`; the payload is the
    /// builder's, valid until it is next used.
    pub fn finish(&mut self, tick: u64, receivers: u32) -> (InboxHeader, &[u8]) {
        // Rows by counting: each receiver gets its frames in routing order, in O(n).
        let starts = &mut self.starts;
        starts.clear();
        starts.resize(receivers as usize + 1, 0);
        for (r, _) in &self.deliveries {
            if let Some(count) = starts.get_mut(*r as usize + 1) {
                *count += 1;
            }
        }
        for r in 0..receivers as usize {
            starts[r + 1] += starts[r];
        }
        let placed = starts[receivers as usize] as usize;
        self.rows.clear();
        self.rows.resize(placed, 0);
        self.next.clear();
        self.next.extend_from_slice(starts);
        for (r, frame) in &self.deliveries {
            if let Some(at) = self.next.get_mut(*r as usize) {
                self.rows[*at as usize] = *frame;
                *at += 1;
            }
        }
        let out = &mut self.out;
        out.clear();
        out.reserve(4 * starts.len() + 4 * placed + self.frames.len() + self.bytes.len());
        put_u32s(out, starts);
        put_u32s(out, &self.rows);
        out.extend_from_slice(&self.frames);
        out.extend_from_slice(&self.bytes);
        let header = InboxHeader {
            tick,
            receiver_count: receivers,
            frame_count: self.frame_count,
            delivery_count: placed as u32,
            reserved: 0,
        };
        (header, &self.out)
    }
}

/// The frames of an inbox payload for `receiver`, copied out.
pub fn inbox_frames_for(
    header: &InboxHeader,
    payload: &[u8],
    receiver: u32,
) -> Result<Vec<InFrame>, WireError> {
    let mut frames = Vec::new();
    inbox_frames_into(header, payload, receiver, &mut frames)?;
    Ok(frames)
}

/// The frames of an inbox payload for `receiver`, copied into `frames`, whose buffers are
/// reused (an agent takes its inbox every tick).
pub fn inbox_frames_into(
    header: &InboxHeader,
    payload: &[u8],
    receiver: u32,
    frames: &mut Vec<InFrame>,
) -> Result<(), WireError> {
    let mut used = 0;
    let result = fill_frames(header, payload, receiver, frames, &mut used);
    frames.truncate(if result.is_ok() { used } else { 0 });
    result
}

fn fill_frames(
    header: &InboxHeader,
    payload: &[u8],
    receiver: u32,
    frames: &mut Vec<InFrame>,
    used: &mut usize,
) -> Result<(), WireError> {
    if receiver >= header.receiver_count {
        return Ok(());
    }
    let rows = 4 * (header.receiver_count as usize + 1);
    let deliveries_at = rows;
    let frames_at = deliveries_at + 4 * header.delivery_count as usize;
    let bytes_at = frames_at + INBOX_FRAME_RECORD * header.frame_count as usize;
    if payload.len() < bytes_at {
        return Err(WireError::Truncated("inbox tables"));
    }
    let first = u32_at(payload, 4 * receiver as usize, "inbox row")? as usize;
    let last = u32_at(payload, 4 * (receiver as usize + 1), "inbox row")? as usize;
    if first > last || last > header.delivery_count as usize {
        return Err(WireError::Invalid("inbox row"));
    }
    for d in first..last {
        let index = u32_at(payload, deliveries_at + 4 * d, "delivery")?;
        if index >= header.frame_count {
            return Err(WireError::Invalid("delivery frame index"));
        }
        let at = frames_at + INBOX_FRAME_RECORD * index as usize;
        let from = u32_at(payload, at, "frame sender")?;
        let channel = match payload.get(at + 4) {
            Some(0) => Channel::ShortRange,
            Some(1) => Channel::LongRange,
            _ => return Err(WireError::Invalid("frame channel")),
        };
        let broadcast = payload
            .get(at + 5)
            .copied()
            .ok_or(WireError::Truncated("frame flags"))?
            != 0;
        let sent_tick = u64_at(payload, at + 8, "frame tick")?;
        let seq = u32_at(payload, at + 16, "frame sequence")?;
        let offset = u32_at(payload, at + 20, "frame offset")? as usize;
        let len = u32_at(payload, at + 24, "frame length")? as usize;
        let bytes = payload
            .get(bytes_at + offset..bytes_at + offset + len)
            .ok_or(WireError::Truncated("frame bytes"))?;
        if *used == frames.len() {
            frames.push(InFrame {
                from,
                channel,
                broadcast,
                sent_tick,
                seq,
                bytes: bytes.to_vec(),
            });
        } else {
            let f = &mut frames[*used];
            (f.from, f.channel, f.broadcast, f.sent_tick, f.seq) =
                (from, channel, broadcast, sent_tick, seq);
            f.bytes.clear();
            f.bytes.extend_from_slice(bytes);
        }
        *used += 1;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_match_the_protocol_document() {
        assert_eq!(core::mem::size_of::<UplinkBatchHeader>(), 16);
        assert_eq!(core::mem::size_of::<InboxHeader>(), 24);
        assert_eq!(core::mem::size_of::<RadioCounters>(), 80);
        assert_eq!(core::mem::size_of::<RadioStatsHeader>(), 24);
    }

    #[test]
    fn a_batch_gives_back_every_uplink_and_stops_at_a_torn_one() {
        let a = UplinkHeader {
            tick: 7,
            slot: 3,
            frame_count: 1,
            refused_oversize: 4,
            refused_rate: 5,
            malformed: 6,
        };
        let b = UplinkHeader {
            slot: 11,
            frame_count: 0,
            ..a
        };
        let mut batch = Vec::new();
        put_uplink(&mut batch, &a, &[1, 2, 3]);
        put_uplink(&mut batch, &b, &[]);
        let got: Vec<_> = uplinks_in(&batch).collect();
        assert_eq!(got, vec![Ok((a, &[1u8, 2, 3][..])), Ok((b, &[][..]))]);
        assert_eq!(batch.len(), 2 * UPLINK_RECORD_HEAD + 3);
        assert_eq!(uplinks_in(&[]).count(), 0);
        let torn: Vec<_> = uplinks_in(&batch[..UPLINK_RECORD_HEAD + 2]).collect();
        assert_eq!(torn, vec![Err(WireError::Truncated("uplink payload"))]);
    }

    #[test]
    fn uplink_round_trip_and_refusals() {
        let frames = vec![
            OutFrame {
                destination: Destination::Broadcast,
                seq: 1,
                bytes: vec![1, 2, 3],
            },
            OutFrame {
                destination: Destination::Uav(42),
                seq: 2,
                bytes: vec![],
            },
            OutFrame {
                destination: Destination::BaseStation,
                seq: 3,
                bytes: vec![9; 300],
            },
        ];
        let bytes = encode_uplink(&frames);
        let back = decode_uplink(&bytes, 3).unwrap();
        assert_eq!(back.len(), 3);
        assert_eq!(
            (back[1].destination, back[1].seq, back[1].bytes),
            (Destination::Uav(42), 2, &[][..])
        );
        assert_eq!(back[2].bytes.len(), 300);
        assert_eq!(
            decode_uplink(&bytes, 4),
            Err(WireError::Truncated("frame head"))
        );
        assert!(decode_uplink(&bytes, 2).is_err(), "trailing frame");
        assert!(decode_uplink(&bytes[..bytes.len() - 1], 3).is_err());
        let mut bad = bytes.clone();
        bad[0] = 9;
        assert_eq!(
            decode_uplink(&bad, 3),
            Err(WireError::Invalid("destination kind"))
        );
        // Garbage never panics.
        for n in 0..64u8 {
            let junk: Vec<u8> = (0..n).map(|i| i.wrapping_mul(37).wrapping_add(n)).collect();
            let _ = decode_uplink(&junk, u32::from(n % 5));
        }
    }

    #[test]
    fn inbox_rows_give_each_receiver_its_frames_in_order() {
        let mut b = InboxBuilder::default();
        let f0 = b.add_frame(7, Channel::ShortRange, true, 10, 1, b"hello");
        let f1 = b.add_frame(8, Channel::LongRange, false, 11, 5, b"base");
        b.deliver(2, f0);
        b.deliver(0, f0);
        b.deliver(2, f1);
        let (header, payload) = b.finish(12, 4);
        assert_eq!(
            (header.tick, header.delivery_count, header.frame_count),
            (12, 3, 2)
        );
        let r2 = inbox_frames_for(&header, payload, 2).unwrap();
        assert_eq!(r2.len(), 2);
        assert_eq!(
            (r2[0].from, r2[0].broadcast, r2[0].bytes.as_slice()),
            (7, true, &b"hello"[..])
        );
        assert_eq!(
            (r2[1].channel, r2[1].sent_tick, r2[1].seq),
            (Channel::LongRange, 11, 5)
        );
        assert_eq!(inbox_frames_for(&header, payload, 0).unwrap().len(), 1);
        assert!(inbox_frames_for(&header, payload, 1).unwrap().is_empty());
        assert!(inbox_frames_for(&header, payload, 3).unwrap().is_empty());
        assert!(inbox_frames_for(&header, payload, 9).unwrap().is_empty());
        assert!(inbox_frames_for(&header, &payload[..10], 2).is_err());
        b.clear();
        let (h, p) = b.finish(13, 4);
        assert_eq!(h.delivery_count, 0);
        assert!(inbox_frames_for(&h, p, 0).unwrap().is_empty());
    }
}
