//! The radio's wire format: what agents hand the radio (uplink) and what the radio hands
//! them (inbox), plus the counters it keeps.
//!
//! Both travel as byte slices with a `#[repr(C)]` user header. The bytes are written and read
//! field by field, little-endian, at fixed offsets (layout in `docs/protocol.md`), so a
//! malformed slice is an error, never undefined behaviour or a panic.

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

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
    batch.extend_from_slice(&uplink_record_head(header, payload.len()));
    batch.extend_from_slice(payload);
}

/// The head of one uplink's record in a batch, for a payload of `payload_bytes`; the payload
/// follows it.
pub fn uplink_record_head(header: &UplinkHeader, payload_bytes: usize) -> [u8; UPLINK_RECORD_HEAD] {
    let mut head = [0u8; UPLINK_RECORD_HEAD];
    head[..8].copy_from_slice(&header.tick.to_le_bytes());
    let fields = [
        header.slot,
        header.frame_count,
        header.refused_oversize,
        header.refused_rate,
        header.malformed,
        payload_bytes as u32,
    ];
    for (k, v) in fields.into_iter().enumerate() {
        head[8 + 4 * k..12 + 4 * k].copy_from_slice(&v.to_le_bytes());
    }
    head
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
            let end = start
                .checked_add(len)
                .ok_or(WireError::Truncated("uplink payload"))?;
            let payload = batch
                .get(start..end)
                .ok_or(WireError::Truncated("uplink payload"))?;
            Ok((header, payload, end))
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
#[type_name("uavsim.InboxHeader.v2")]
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
    /// u64 words in each receiver's row of the delivery bitmap (at least
    /// `frame_count / 64` rounded up).
    pub row_words: u32,
}

/// What the radio counts for one agent, as a sender (every delivery of its frames, or the
/// one cause it was lost to) and as a receiver. 128 bytes.
///
/// The causes after `received_malformed` come only from the `logDistance` model; `disk` never
/// counts them, and results leave a zero cause out, so that a `disk` mission's files keep the
/// bytes they had before those causes existed.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
#[type_name("uavsim.RadioCounters.v2")]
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
    /// Deliveries whose signal arrived below the receiver's sensitivity, in line of sight.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub lost_below_sensitivity: u64,
    /// Deliveries whose signal arrived below the sensitivity with its line of sight blocked.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub lost_blocked: u64,
    /// Deliveries lost to bit errors: the error curve's draw at the link's SINR.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub lost_faded: u64,
    /// Deliveries lost to other frames on the air at the receiver at the same time (below the
    /// capture threshold).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub lost_collided: u64,
    /// Deliveries of frames dropped because the sender's queue for the air was full.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub lost_queue_overflow: u64,
    /// Deliveries of frames dropped because the sender found the channel busy at every try.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub lost_channel_access: u64,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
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
        self.lost_below_sensitivity += other.lost_below_sensitivity;
        self.lost_blocked += other.lost_blocked;
        self.lost_faded += other.lost_faded;
        self.lost_collided += other.lost_collided;
        self.lost_queue_overflow += other.lost_queue_overflow;
        self.lost_channel_access += other.lost_channel_access;
    }

    /// Deliveries of this agent's frames lost, to any cause the radio counts per receiver.
    pub fn lost(&self) -> u64 {
        self.lost_out_of_range
            + self.lost_loss_draw
            + self.lost_receiver_dead
            + self.lost_below_sensitivity
            + self.lost_blocked
            + self.lost_faded
            + self.lost_collided
            + self.lost_queue_overflow
            + self.lost_channel_access
    }
}

/// User header of a stats sample: the radio's counters as of a tick. 24 bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("uavsim.RadioStatsHeader.v2")]
#[repr(C)]
pub struct RadioStatsHeader {
    /// The tick the counters are complete for (routing and delivery of that tick done).
    pub tick: u64,
    /// The next tick at which a routed frame is due; `u64::MAX` when none is.
    pub next_due_tick: u64,
    /// Entries of the totals (UAV slots, then the base station).
    pub agent_count: u32,
    /// Channels counted apart after the totals: 0, or 2 under `logDistance` (then the
    /// payload holds `agent_count` totals, `agent_count` short-range and `agent_count`
    /// long-range entries).
    pub channel_count: u32,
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
    /// An uplink announces more frames than its payload can hold (every frame takes at least
    /// its [`UPLINK_FRAME_HEAD`]-byte head): refused before the count sizes anything.
    #[error("{count} frames announced in an uplink of {bytes} bytes, which holds at most {room}")]
    FrameCountOverPayload {
        /// The frame count announced.
        count: u32,
        /// The payload's length, bytes.
        bytes: usize,
        /// The most frames that many bytes can hold.
        room: usize,
    },
    /// An uplink announces more frames than the reader's limit (`maxFramesPerTick`: a sender
    /// never sends more in one tick).
    #[error("{count} frames announced in an uplink, over the limit of {limit}")]
    FrameCountOverLimit {
        /// The frame count announced.
        count: u32,
        /// The most frames one uplink may carry.
        limit: u32,
    },
}

fn u32_at(bytes: &[u8], at: usize, what: &'static str) -> Result<u32, WireError> {
    at.checked_add(4)
        .and_then(|end| bytes.get(at..end))
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .ok_or(WireError::Truncated(what))
}

fn u64_at(bytes: &[u8], at: usize, what: &'static str) -> Result<u64, WireError> {
    let lo = u32_at(bytes, at, what)?;
    let hi = u32_at(bytes, at.saturating_add(4), what)?;
    Ok(u64::from(lo) | (u64::from(hi) << 32))
}

/// Checks an uplink's announced frame `count` against its payload of `payload_len` bytes and
/// against `limit` (`maxFramesPerTick`), before anything is sized by it; returns the count.
/// A count that passes bounds the frames the payload can really hold, so what it sizes is
/// proportional to bytes that exist.
pub fn check_frame_count(count: u32, payload_len: usize, limit: u32) -> Result<usize, WireError> {
    if count > limit {
        return Err(WireError::FrameCountOverLimit { count, limit });
    }
    let room = payload_len / UPLINK_FRAME_HEAD;
    let wanted = count as usize;
    if wanted > room {
        return Err(WireError::FrameCountOverPayload {
            count,
            bytes: payload_len,
            room,
        });
    }
    Ok(wanted)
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

/// Where a frame of an uplink payload sits: [`UplinkFrame`] with its bytes as a range of the
/// payload, so that a list of them can be kept from uplink to uplink.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UplinkSpan {
    /// Where it goes.
    pub destination: Destination,
    /// The sender's running number.
    pub seq: u32,
    /// Its encoded message: this range of the payload.
    pub bytes: core::ops::Range<usize>,
}

/// Reads `count` frames from an uplink payload; refuses trailing or missing bytes, and a
/// count the payload cannot hold ([`check_frame_count`], without a limit of its own).
pub fn decode_uplink(bytes: &[u8], count: u32) -> Result<Vec<UplinkFrame<'_>>, WireError> {
    let mut spans = Vec::with_capacity(check_frame_count(count, bytes.len(), u32::MAX)?);
    decode_uplink_into(bytes, count, u32::MAX, &mut spans)?;
    Ok(spans
        .into_iter()
        .map(|s| UplinkFrame {
            destination: s.destination,
            seq: s.seq,
            bytes: &bytes[s.bytes],
        })
        .collect())
}

/// [`decode_uplink`] into `spans` (emptied first; empty again on an error), whose memory a
/// radio keeps from uplink to uplink; `count` is first checked against the payload and
/// against `limit` (the mission's `maxFramesPerTick`), see [`check_frame_count`].
pub fn decode_uplink_into(
    bytes: &[u8],
    count: u32,
    limit: u32,
    spans: &mut Vec<UplinkSpan>,
) -> Result<(), WireError> {
    spans.clear();
    let result = (|| {
        check_frame_count(count, bytes.len(), limit)?;
        let mut at = 0;
        for _ in 0..count {
            let kind = *bytes.get(at).ok_or(WireError::Truncated("frame head"))?;
            let id = u32_at(bytes, at + 4, "frame destination")?;
            let seq = u32_at(bytes, at + 8, "frame sequence")?;
            let len = u32_at(bytes, at + 12, "frame length")? as usize;
            let destination =
                Destination::decode(kind, id).ok_or(WireError::Invalid("destination kind"))?;
            let start = at + UPLINK_FRAME_HEAD;
            let end = start
                .checked_add(len)
                .filter(|end| *end <= bytes.len())
                .ok_or(WireError::Truncated("frame bytes"))?;
            spans.push(UplinkSpan {
                destination,
                seq,
                bytes: start..end,
            });
            at = end;
        }
        if at != bytes.len() {
            return Err(WireError::Invalid("trailing bytes after the last frame"));
        }
        Ok(())
    })();
    if result.is_err() {
        spans.clear();
    }
    result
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

/// A frame as delivered, read where it lies in an inbox payload ([`InboxRow::frames`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameRef<'a> {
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
    pub bytes: &'a [u8],
}

/// Builds an inbox payload: frames stored once, and for every receiver a bitmap of the frames
/// it gets. A broadcast to 99 UAVs is one record and 99 bits, and a receiver reads its row
/// (a bit per frame of the tick) instead of a list of indices.
#[derive(Debug, Default)]
pub struct InboxBuilder {
    frames: Vec<u8>,
    bytes: Vec<u8>,
    frame_count: u32,
    receivers: u32,
    /// u64 words per receiver row; rows are receiver-major in `bits`.
    row_words: usize,
    bits: Vec<u64>,
    delivery_count: u32,
    /// The payload of [`InboxBuilder::finish`], kept from tick to tick.
    out: Vec<u8>,
}

/// u64 words of a bitmap row of `frames` bits.
fn words_for(frames: usize) -> usize {
    frames.div_ceil(64)
}

impl InboxBuilder {
    /// Starts an inbox for `receivers` receivers and about `frames` frames (more are
    /// accepted, at the cost of a re-layout), keeping the builder's memory.
    pub fn begin(&mut self, receivers: u32, frames: usize) {
        self.frames.clear();
        self.bytes.clear();
        self.frame_count = 0;
        self.receivers = receivers;
        self.row_words = words_for(frames).max(1);
        self.bits.clear();
        self.bits.resize(receivers as usize * self.row_words, 0);
        self.delivery_count = 0;
    }

    /// Widens every row to `row_words` words.
    fn widen(&mut self, row_words: usize) {
        let old = self.row_words;
        let mut bits = vec![0; self.receivers as usize * row_words];
        for (to, from) in bits
            .chunks_exact_mut(row_words)
            .zip(self.bits.chunks_exact(old))
        {
            to[..old].copy_from_slice(from);
        }
        self.bits = bits;
        self.row_words = row_words;
    }

    /// Stores a frame; returns its index for [`InboxBuilder::deliver`]. Receivers get their
    /// frames in the order they were stored.
    pub fn add_frame(
        &mut self,
        from: u32,
        channel: Channel,
        broadcast: bool,
        sent_tick: u64,
        seq: u32,
        bytes: &[u8],
    ) -> u32 {
        if self.frame_count as usize >= 64 * self.row_words {
            self.widen(2 * self.row_words);
        }
        let offset = self.bytes.len() as u32;
        self.bytes.extend_from_slice(bytes);
        let mut record = [0u8; INBOX_FRAME_RECORD];
        record[0..4].copy_from_slice(&from.to_le_bytes());
        record[4] = match channel {
            Channel::ShortRange => 0,
            Channel::LongRange => 1,
        };
        record[5] = u8::from(broadcast);
        record[8..16].copy_from_slice(&sent_tick.to_le_bytes());
        record[16..20].copy_from_slice(&seq.to_le_bytes());
        record[20..24].copy_from_slice(&offset.to_le_bytes());
        record[24..28].copy_from_slice(&(bytes.len() as u32).to_le_bytes());
        self.frames.extend_from_slice(&record);
        self.frame_count += 1;
        self.frame_count - 1
    }

    /// Delivers frame `frame` to `receiver`; a receiver outside the inbox, a frame not
    /// stored, or a second delivery of the same pair changes nothing.
    pub fn deliver(&mut self, receiver: u32, frame: u32) {
        self.deliver_to(frame, &[receiver]);
    }

    /// Delivers frame `frame` to each of `receivers`, as [`InboxBuilder::deliver`] does one.
    pub fn deliver_to(&mut self, frame: u32, receivers: &[u32]) {
        if frame >= self.frame_count {
            return;
        }
        let (word, bit) = (frame as usize / 64, 1u64 << (frame % 64));
        let mut added = 0;
        for &to in receivers {
            if to >= self.receivers {
                continue;
            }
            if let Some(w) = self.bits.get_mut(to as usize * self.row_words + word) {
                // Branch-free: a broadcast to every UAV is a run of these.
                added += u32::from(*w & bit == 0);
                *w |= bit;
            }
        }
        self.delivery_count += added;
    }

    /// Number of frame-receiver pairs so far.
    pub fn delivery_count(&self) -> usize {
        self.delivery_count as usize
    }

    /// Number of frames delivered to `receiver` so far.
    pub fn received_by(&self, receiver: u32) -> u32 {
        let at = receiver as usize * self.row_words;
        self.bits
            .get(at..at + self.row_words)
            .map_or(0, |row| row.iter().map(|w| w.count_ones()).sum())
    }

    /// The header and payload of the inbox of `tick`; the payload is the builder's, valid
    /// until it is next used.
    pub fn finish(&mut self, tick: u64) -> (InboxHeader, &[u8]) {
        // Rows as narrow as the frames stored need.
        let row_words = words_for(self.frame_count as usize).max(1);
        let out = &mut self.out;
        out.clear();
        out.reserve(8 * self.receivers as usize * row_words + self.frames.len() + self.bytes.len());
        for row in self.bits.chunks_exact(self.row_words) {
            for word in &row[..row_words] {
                out.extend_from_slice(&word.to_le_bytes());
            }
        }
        out.extend_from_slice(&self.frames);
        out.extend_from_slice(&self.bytes);
        let header = InboxHeader {
            tick,
            receiver_count: self.receivers,
            frame_count: self.frame_count,
            delivery_count: self.delivery_count,
            row_words: row_words as u32,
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

/// One receiver's frames in an inbox payload, read in place: its row of the delivery bitmap,
/// and the records and bytes the row points into. Making one checks the layout (O(1));
/// [`InboxRow::frames`] checks each frame as it reads it.
#[derive(Debug, Clone, Copy)]
pub struct InboxRow<'a> {
    row: &'a [u8],
    records: &'a [u8],
    message_bytes: &'a [u8],
}

impl<'a> InboxRow<'a> {
    /// The row of `receiver` (an empty row for a receiver the inbox does not have).
    pub fn new(header: &InboxHeader, payload: &'a [u8], receiver: u32) -> Result<Self, WireError> {
        let row_words = header.row_words as usize;
        if words_for(header.frame_count as usize) > row_words {
            return Err(WireError::Invalid("inbox row words"));
        }
        let row_bytes = row_words
            .checked_mul(8)
            .ok_or(WireError::Invalid("inbox size"))?;
        let records_at = row_bytes
            .checked_mul(header.receiver_count as usize)
            .ok_or(WireError::Invalid("inbox size"))?;
        let bytes_at = (header.frame_count as usize)
            .checked_mul(INBOX_FRAME_RECORD)
            .and_then(|r| r.checked_add(records_at))
            .ok_or(WireError::Invalid("inbox size"))?;
        if payload.len() < bytes_at {
            return Err(WireError::Truncated("inbox tables"));
        }
        let row = if receiver < header.receiver_count {
            let at = row_bytes * receiver as usize;
            &payload[at..at + row_bytes]
        } else {
            &[]
        };
        Ok(Self {
            row,
            records: &payload[records_at..bytes_at],
            message_bytes: &payload[bytes_at..],
        })
    }

    /// The sender's agent id of every frame of the inbox, by frame index: what a reader of
    /// every receiver's deliveries needs once, not once a receiver.
    pub fn senders(&self) -> impl Iterator<Item = u32> + 'a {
        self.records
            .chunks_exact(INBOX_FRAME_RECORD)
            .map(|r| u32::from_le_bytes([r[0], r[1], r[2], r[3]]))
    }

    /// The receiver's row of the delivery bitmap, word by word: bit i of word w set when it
    /// gets frame 64 w + i (without reading the frames).
    pub fn bitmap_words(&self) -> impl Iterator<Item = u64> + 'a {
        self.row
            .chunks_exact(8)
            .map(|w| u64::from_le_bytes(w.try_into().unwrap_or([0; 8])))
    }

    /// The receiver's frames in delivery order; an error in place of a broken frame ends it.
    pub fn frames(&self) -> RowFrames<'a> {
        RowFrames {
            row: *self,
            word: 0,
            bits: 0,
            done: false,
        }
    }
}

/// The frames of an [`InboxRow`].
#[derive(Debug, Clone)]
pub struct RowFrames<'a> {
    row: InboxRow<'a>,
    /// The next word of the row to load, and what is left of the loaded one.
    word: usize,
    bits: u64,
    done: bool,
}

impl<'a> RowFrames<'a> {
    fn frame(&self, index: usize) -> Result<FrameRef<'a>, WireError> {
        let at = INBOX_FRAME_RECORD * index;
        let record: &[u8; INBOX_FRAME_RECORD] = self
            .row
            .records
            .get(at..at + INBOX_FRAME_RECORD)
            .and_then(|r| r.try_into().ok())
            .ok_or(WireError::Invalid("delivery frame index"))?;
        let u32_of = |at: usize| {
            u32::from_le_bytes([record[at], record[at + 1], record[at + 2], record[at + 3]])
        };
        let channel = match record[4] {
            0 => Channel::ShortRange,
            1 => Channel::LongRange,
            _ => return Err(WireError::Invalid("frame channel")),
        };
        let offset = u32_of(20) as usize;
        let len = u32_of(24) as usize;
        let bytes = self
            .row
            .message_bytes
            .get(offset..offset.saturating_add(len))
            .ok_or(WireError::Truncated("frame bytes"))?;
        Ok(FrameRef {
            from: u32_of(0),
            channel,
            broadcast: record[5] != 0,
            sent_tick: u64::from(u32_of(8)) | (u64::from(u32_of(12)) << 32),
            seq: u32_of(16),
            bytes,
        })
    }
}

impl<'a> Iterator for RowFrames<'a> {
    type Item = Result<FrameRef<'a>, WireError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        while self.bits == 0 {
            let word = self.row.row.get(8 * self.word..8 * self.word + 8)?;
            self.bits = u64::from_le_bytes(word.try_into().unwrap_or([0; 8]));
            self.word += 1;
        }
        let index = 64 * (self.word - 1) + self.bits.trailing_zeros() as usize;
        self.bits &= self.bits - 1;
        let frame = self.frame(index);
        self.done = frame.is_err();
        Some(frame)
    }
}

fn fill_frames(
    header: &InboxHeader,
    payload: &[u8],
    receiver: u32,
    frames: &mut Vec<InFrame>,
    used: &mut usize,
) -> Result<(), WireError> {
    let row = InboxRow::new(header, payload, receiver)?;
    // The frames of one receiver lie apart in the message bytes (the builder appends each
    // once): more bytes than there are would be records pointing into each other, and
    // copying them out would cost a multiple of the payload.
    let mut copied = 0usize;
    for frame in row.frames() {
        let frame = frame?;
        copied = copied.saturating_add(frame.bytes.len());
        if copied > row.message_bytes.len() {
            return Err(WireError::Invalid("overlapping frame bytes"));
        }
        if *used == frames.len() {
            frames.push(InFrame {
                from: frame.from,
                channel: frame.channel,
                broadcast: frame.broadcast,
                sent_tick: frame.sent_tick,
                seq: frame.seq,
                bytes: frame.bytes.to_vec(),
            });
        } else {
            let f = &mut frames[*used];
            (f.from, f.channel, f.broadcast, f.sent_tick, f.seq) = (
                frame.from,
                frame.channel,
                frame.broadcast,
                frame.sent_tick,
                frame.seq,
            );
            f.bytes.clear();
            f.bytes.extend_from_slice(frame.bytes);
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
        assert_eq!(core::mem::size_of::<RadioCounters>(), 128);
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
        let mut spans = Vec::new();
        decode_uplink_into(&bytes, 3, 3, &mut spans).unwrap();
        assert_eq!(spans[2].bytes.len(), 300);
        assert_eq!(&bytes[spans[0].bytes.clone()], &[1, 2, 3]);
        assert!(decode_uplink_into(&bytes, 4, u32::MAX, &mut spans).is_err());
        assert!(spans.is_empty(), "nothing half-read is left");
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
        b.begin(4, 2);
        let f0 = b.add_frame(7, Channel::ShortRange, true, 10, 1, b"hello");
        let f1 = b.add_frame(8, Channel::LongRange, false, 11, 5, b"base");
        b.deliver(2, f0);
        b.deliver(0, f0);
        b.deliver(2, f1);
        b.deliver(2, f1);
        b.deliver(4, f1);
        b.deliver(1, 9);
        let (header, payload) = b.finish(12);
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
        b.begin(4, 0);
        let (h, p) = b.finish(13);
        assert_eq!(h.delivery_count, 0);
        assert!(inbox_frames_for(&h, p, 0).unwrap().is_empty());
    }

    #[test]
    fn a_row_gives_its_senders_and_frame_indexes_without_reading_frames() {
        let mut b = InboxBuilder::default();
        b.begin(3, 70);
        // 70 frames: the rows take two words.
        for k in 0..70 {
            b.add_frame(100 + k, Channel::ShortRange, true, 1, k, b"x");
        }
        for (receiver, frame) in [(0, 0), (0, 69), (2, 5), (2, 64), (2, 63)] {
            b.deliver(receiver, frame);
        }
        let (header, payload) = b.finish(2);
        let row = |r| InboxRow::new(&header, payload, r).unwrap();
        let senders: Vec<u32> = row(0).senders().collect();
        assert_eq!(senders, (100..170).collect::<Vec<_>>());
        let indexes = |r| -> Vec<usize> {
            row(r)
                .bitmap_words()
                .enumerate()
                .flat_map(|(w, word)| {
                    (0..64)
                        .filter(move |i| word >> i & 1 == 1)
                        .map(move |i| 64 * w + i)
                })
                .collect()
        };
        assert_eq!(indexes(0), [0, 69]);
        assert!(indexes(1).is_empty());
        assert_eq!(indexes(2), [5, 63, 64]);
        // The same as the frames read one by one.
        let froms: Vec<u32> = row(2).frames().map(|f| f.unwrap().from).collect();
        assert_eq!(froms, [105, 163, 164]);
    }

    #[test]
    fn inbox_rows_widen_past_the_frames_announced() {
        let mut b = InboxBuilder::default();
        b.begin(3, 1);
        for i in 0..150u32 {
            let f = b.add_frame(i, Channel::ShortRange, false, 1, i, &i.to_le_bytes());
            if i % 7 == 0 {
                b.deliver(1, f);
            }
            b.deliver(2, f);
        }
        let (header, payload) = b.finish(2);
        assert_eq!(header.row_words, 3);
        assert_eq!(header.delivery_count, 22 + 150);
        let r1 = inbox_frames_for(&header, payload, 1).unwrap();
        let from: Vec<u32> = r1.iter().map(|f| f.from).collect();
        assert_eq!(from, (0..150).step_by(7).collect::<Vec<_>>());
        assert_eq!(r1[3].bytes, 21u32.to_le_bytes());
        assert_eq!(inbox_frames_for(&header, payload, 2).unwrap().len(), 150);
        assert!(inbox_frames_for(&header, payload, 0).unwrap().is_empty());
    }

    #[test]
    fn a_broken_inbox_is_an_error_never_a_panic() {
        let mut b = InboxBuilder::default();
        b.begin(2, 70);
        for i in 0..70 {
            let f = b.add_frame(i, Channel::LongRange, true, 3, i, b"abc");
            b.deliver(i % 2, f);
        }
        let (header, payload) = b.finish(4);
        assert_eq!(header.row_words, 2);
        let payload = payload.to_vec();
        assert_eq!(inbox_frames_for(&header, &payload, 1).unwrap().len(), 35);
        let narrow = InboxHeader {
            row_words: 1,
            ..header
        };
        assert_eq!(
            inbox_frames_for(&narrow, &payload, 0),
            Err(WireError::Invalid("inbox row words"))
        );
        let huge = InboxHeader {
            receiver_count: u32::MAX,
            row_words: u32::MAX,
            ..header
        };
        assert!(inbox_frames_for(&huge, &payload, 0).is_err());
        // Bits past the last frame point at no record.
        let mut stray = payload.clone();
        stray[15] = 0x80;
        assert_eq!(
            inbox_frames_for(&header, &stray, 0),
            Err(WireError::Invalid("delivery frame index"))
        );
        for cut in 0..payload.len() {
            let _ = inbox_frames_for(&header, &payload[..cut], 0);
        }
        for n in 0..64u8 {
            let junk: Vec<u8> = (0..n).map(|i| i.wrapping_mul(91).wrapping_add(n)).collect();
            let h = InboxHeader {
                receiver_count: u32::from(n % 4),
                frame_count: u32::from(n % 9),
                row_words: u32::from(n % 3),
                ..header
            };
            let _ = inbox_frames_for(&h, &junk, u32::from(n % 5));
        }
    }
}
