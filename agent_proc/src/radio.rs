//! The agent's radio: typed messages out, typed messages in.
//!
//! Messages are any serde type, encoded with postcard. Limits are enforced here, at the
//! sender: a message larger than `maxFrameSize` or beyond `maxFramesPerTick` in one tick is
//! refused with an error the behaviour sees, counted, and never reaches the radio process.
//!
//! Frames a behaviour sends at tick n leave with its command for tick n; the radio routes them
//! with the positions of tick n + 1 and delivers them at tick n + latency.
//!
//! A second encoding, JSON ([`Radio::broadcast_json`], [`Radio::inbox_json`]), is the one
//! Python behaviours speak: a frame is the message's JSON text, UTF-8, so that Rust and
//! Python agents of one mission understand each other (`docs/protocol.md`).
//!
//! Picture reports ([`model::camera`]) are frames of their own kind: sent with
//! [`Radio::report_to_base`] and its siblings, read with [`Radio::reports`], and never among
//! the messages [`Radio::inbox`] decodes.

use model::camera::{PictureId, PictureReport, decode_report, encode_report, is_report};
use model::mission::{AgentRole, RadioParams};
use model::radio::{Channel, Destination, InFrame, OutFrame, UplinkHeader, encode_uplink};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// Why a message was not sent.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SendError {
    /// The mission runs without a radio (`radio=false`).
    #[error("the mission runs without a radio (radio=false)")]
    Disabled,
    /// The mission has no `[BaseStation]`.
    #[error("the mission has no base station")]
    NoBaseStation,
    /// The base station has no short-range radio and cannot send to itself.
    #[error("the base station sends with send_to and broadcast (long range)")]
    NotFromBaseStation,
    /// The encoded message is over `maxFrameSize` (counted as over size).
    #[error("message of {size} bytes is over the frame limit of {limit} bytes")]
    OverSize {
        /// Encoded size, bytes.
        size: usize,
        /// The limit, bytes.
        limit: usize,
    },
    /// This tick already carries `maxFramesPerTick` frames (counted as over rate).
    #[error("{limit} frames already sent this tick, the limit")]
    OverRate {
        /// Frames per tick allowed.
        limit: u32,
    },
    /// The message could not be encoded.
    #[error("cannot encode the message: {0}")]
    Encode(String),
    /// The message's encoding starts with the picture report tag, which only reports may
    /// (`model::camera::REPORT_TAG`); send pictures with the report methods.
    #[error(
        "the message's encoding starts with the picture report tag; send reports with report_to_base"
    )]
    ReservedTag,
}

/// A received picture report: the ids, and the sender's note about them (for
/// [`Radio::reports`]; the world scores by the ids alone).
#[derive(Debug, Clone, PartialEq)]
pub struct Report<N> {
    /// The pictures' ids.
    pub ids: Vec<PictureId>,
    /// What the sender wrote after them.
    pub note: N,
}

/// A received message.
#[derive(Debug, Clone, PartialEq)]
pub struct Message<T> {
    /// The sender's agent id.
    pub from: u32,
    /// The channel it came on.
    pub channel: Channel,
    /// True when it was a broadcast.
    pub broadcast: bool,
    /// The tick it was sent at.
    pub sent_tick: u64,
    /// The message.
    pub body: T,
}

/// A received frame that is not a valid message of the type asked for; counted as malformed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("frame from agent {from} sent at tick {sent_tick} is not a valid {expected}: {detail}")]
pub struct DecodeError {
    /// The sender's agent id.
    pub from: u32,
    /// The tick it was sent at.
    pub sent_tick: u64,
    /// The channel it came on.
    pub channel: Channel,
    /// The type asked for.
    pub expected: &'static str,
    /// What the decoder said.
    pub detail: String,
}

/// The messages of one tick, decoded one by one ([`Radio::messages`]); picture reports are
/// left out.
pub struct Messages<'a, T> {
    frames: core::iter::Zip<core::slice::Iter<'a, InFrame>, core::slice::IterMut<'a, bool>>,
    malformed: &'a mut u32,
    _type: core::marker::PhantomData<fn() -> T>,
}

impl<T: DeserializeOwned> Iterator for Messages<'_, T> {
    type Item = Result<Message<T>, DecodeError>;

    // Inlined into the behaviour's loop, the message is built where it is matched: as a call,
    // the move of the decoded value into the result stalled on store forwarding, the
    // largest cost of reading a busy inbox.
    #[inline(always)]
    fn next(&mut self) -> Option<Self::Item> {
        let (frame, seen_malformed) = self.frames.find(|(f, _)| !is_report(&f.bytes))?;
        Some(match postcard::from_bytes::<T>(&frame.bytes) {
            Ok(body) => Ok(Message {
                from: frame.from,
                channel: frame.channel,
                broadcast: frame.broadcast,
                sent_tick: frame.sent_tick,
                body,
            }),
            Err(e) => Err(malformed::<T>(frame, seen_malformed, self.malformed, e)),
        })
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        (0, self.frames.size_hint().1)
    }
}

/// The error of a frame that did not decode as `T`, counted once per frame.
#[cold]
#[inline(never)]
fn malformed<T>(
    frame: &InFrame,
    seen_malformed: &mut bool,
    malformed: &mut u32,
    e: impl core::fmt::Display,
) -> DecodeError {
    if !*seen_malformed {
        *seen_malformed = true;
        *malformed = malformed.saturating_add(1);
    }
    DecodeError {
        from: frame.from,
        sent_tick: frame.sent_tick,
        channel: frame.channel,
        expected: core::any::type_name::<T>(),
        detail: e.to_string(),
    }
}

/// A message's JSON text as a frame.
fn json_frame<T: Serialize>(message: &T) -> Result<Vec<u8>, SendError> {
    // JSON text never starts with the report tag's first byte (0xFF is not UTF-8).
    serde_json::to_vec(message).map_err(|e| SendError::Encode(e.to_string()))
}

/// One agent's radio.
#[derive(Debug, Clone)]
pub struct Radio {
    params: RadioParams,
    role: AgentRole,
    base_station_id: Option<u32>,
    outbox: Vec<OutFrame>,
    seq: u32,
    inbox: Vec<InFrame>,
    malformed_in_inbox: Vec<bool>,
    refused_over_size: u32,
    refused_over_rate: u32,
    malformed: u32,
    reported: (u32, u32, u32),
}

impl Radio {
    /// A radio with `params`, for an agent of `role`, in a mission whose base station (if
    /// any) has id `base_station_id`.
    pub fn new(params: RadioParams, role: AgentRole, base_station_id: Option<u32>) -> Self {
        Self {
            params,
            role,
            base_station_id,
            outbox: Vec::new(),
            seq: 0,
            inbox: Vec::new(),
            malformed_in_inbox: Vec::new(),
            refused_over_size: 0,
            refused_over_rate: 0,
            malformed: 0,
            reported: (0, 0, 0),
        }
    }

    /// The mission's radio parameters (ranges, latencies, limits).
    pub fn params(&self) -> &RadioParams {
        &self.params
    }

    /// Frames this agent may still send in this tick (`maxFramesPerTick` less those sent).
    pub fn frames_left(&self) -> usize {
        (self.params.max_frames_per_tick as usize).saturating_sub(self.outbox.len())
    }

    /// True when the mission has a base station.
    pub fn has_base_station(&self) -> bool {
        self.base_station_id.is_some()
    }

    /// Where a frame to agent `id` goes from this agent: a UAV over short range (lost if out
    /// of range), the base station over long range; from the base station, a UAV over long
    /// range.
    pub fn destination_of(&self, id: u32) -> Destination {
        match self.role {
            AgentRole::Uav if Some(id) == self.base_station_id => Destination::BaseStation,
            _ => Destination::Uav(id),
        }
    }

    /// Where a broadcast goes from this agent: every live UAV within range (short range);
    /// from the base station, every live UAV (long range).
    pub fn broadcast_destination(&self) -> Destination {
        match self.role {
            AgentRole::Uav => Destination::Broadcast,
            AgentRole::BaseStation => Destination::AllUavs,
        }
    }

    /// The base station as a UAV's destination; refused from the base station itself and
    /// without one.
    pub fn base_destination(&self) -> Result<Destination, SendError> {
        if self.role == AgentRole::BaseStation {
            return Err(SendError::NotFromBaseStation);
        }
        if self.base_station_id.is_none() {
            return Err(SendError::NoBaseStation);
        }
        Ok(Destination::BaseStation)
    }

    /// Sends `message` to agent `id` ([`Radio::destination_of`]).
    pub fn send_to<T: Serialize>(&mut self, id: u32, message: &T) -> Result<(), SendError> {
        self.send(self.destination_of(id), message)
    }

    /// Sends `message` to every live UAV within range (short range); from the base station,
    /// to every live UAV (long range).
    pub fn broadcast<T: Serialize>(&mut self, message: &T) -> Result<(), SendError> {
        self.send(self.broadcast_destination(), message)
    }

    /// Sends `message` to the base station over the long-range link.
    pub fn send_to_base<T: Serialize>(&mut self, message: &T) -> Result<(), SendError> {
        let destination = self.base_destination()?;
        self.send(destination, message)
    }

    fn send<T: Serialize>(
        &mut self,
        destination: Destination,
        message: &T,
    ) -> Result<(), SendError> {
        let bytes = postcard::to_allocvec(message).map_err(|e| SendError::Encode(e.to_string()))?;
        // Else the world would read the message as a report, and likely a forged one.
        if is_report(&bytes) {
            return Err(SendError::ReservedTag);
        }
        self.send_bytes(destination, bytes)
    }

    /// [`Radio::send_to`] in JSON: `message`'s JSON text is the frame.
    pub fn send_to_json<T: Serialize>(&mut self, id: u32, message: &T) -> Result<(), SendError> {
        self.send_bytes(self.destination_of(id), json_frame(message)?)
    }

    /// [`Radio::broadcast`] in JSON.
    pub fn broadcast_json<T: Serialize>(&mut self, message: &T) -> Result<(), SendError> {
        self.send_bytes(self.broadcast_destination(), json_frame(message)?)
    }

    /// [`Radio::send_to_base`] in JSON.
    pub fn send_to_base_json<T: Serialize>(&mut self, message: &T) -> Result<(), SendError> {
        let destination = self.base_destination()?;
        self.send_bytes(destination, json_frame(message)?)
    }

    /// The messages delivered this tick, decoded from JSON as `T`, in delivery order;
    /// picture reports are not among them. A frame that is not JSON of `T` is an error in
    /// its place, counted as malformed (once per frame).
    pub fn inbox_json<T: DeserializeOwned>(&mut self) -> Vec<Result<Message<T>, DecodeError>> {
        self.decode_frames(false, |bytes| serde_json::from_slice::<T>(bytes))
    }

    /// Every frame of this tick that is a report (`reports`) or not, decoded by `decode`, in
    /// delivery order; a frame that does not decode is an error in its place, counted as
    /// malformed (once per frame).
    fn decode_frames<B, E: core::fmt::Display>(
        &mut self,
        reports: bool,
        decode: impl Fn(&[u8]) -> Result<B, E>,
    ) -> Vec<Result<Message<B>, DecodeError>> {
        let mut out = Vec::new();
        for (frame, seen_malformed) in self.inbox.iter().zip(self.malformed_in_inbox.iter_mut()) {
            if is_report(&frame.bytes) != reports {
                continue;
            }
            out.push(match decode(&frame.bytes) {
                Ok(body) => Ok(Message {
                    from: frame.from,
                    channel: frame.channel,
                    broadcast: frame.broadcast,
                    sent_tick: frame.sent_tick,
                    body,
                }),
                Err(e) => Err(malformed::<B>(
                    frame,
                    seen_malformed,
                    &mut self.malformed,
                    e,
                )),
            });
        }
        out
    }

    /// Sends a picture report to the base station over the long-range link: `report`'s ids
    /// are what the world scores, once they arrive; `note` (any serde value, `&()` for none)
    /// travels after them for the receiver, and the world never reads it. Limits as for
    /// messages.
    pub fn report_to_base<N: Serialize>(
        &mut self,
        report: &PictureReport,
        note: &N,
    ) -> Result<(), SendError> {
        let destination = self.base_destination()?;
        self.send_report(destination, report, note)
    }

    /// Sends a picture report to agent `id`, as [`Radio::send_to`] sends a message: a UAV it
    /// reaches may relay the ids to the base station (`docs/protocol.md` has the rule).
    pub fn report_to<N: Serialize>(
        &mut self,
        id: u32,
        report: &PictureReport,
        note: &N,
    ) -> Result<(), SendError> {
        self.send_report(self.destination_of(id), report, note)
    }

    /// Broadcasts a picture report, as [`Radio::broadcast`] does a message.
    pub fn broadcast_report<N: Serialize>(
        &mut self,
        report: &PictureReport,
        note: &N,
    ) -> Result<(), SendError> {
        self.send_report(self.broadcast_destination(), report, note)
    }

    fn send_report<N: Serialize>(
        &mut self,
        destination: Destination,
        report: &PictureReport,
        note: &N,
    ) -> Result<(), SendError> {
        let bytes = encode_report(report, note).map_err(|e| SendError::Encode(e.to_string()))?;
        self.send_bytes(destination, bytes)
    }

    /// Sends raw bytes: for tools and tests that speak another encoding, or none.
    pub fn send_bytes(
        &mut self,
        destination: Destination,
        bytes: Vec<u8>,
    ) -> Result<(), SendError> {
        if !self.params.enabled {
            return Err(SendError::Disabled);
        }
        if destination == Destination::BaseStation && self.base_station_id.is_none() {
            return Err(SendError::NoBaseStation);
        }
        let limit = self.params.max_frame_bytes as usize;
        if bytes.len() > limit {
            self.refused_over_size = self.refused_over_size.saturating_add(1);
            return Err(SendError::OverSize {
                size: bytes.len(),
                limit,
            });
        }
        if self.outbox.len() >= self.params.max_frames_per_tick as usize {
            self.refused_over_rate = self.refused_over_rate.saturating_add(1);
            return Err(SendError::OverRate {
                limit: self.params.max_frames_per_tick,
            });
        }
        self.seq = self.seq.wrapping_add(1);
        self.outbox.push(OutFrame {
            destination,
            seq: self.seq,
            bytes,
        });
        Ok(())
    }

    /// The messages delivered this tick, decoded as `T`, in delivery order; picture reports
    /// are not among them ([`Radio::reports`]). A frame that does not decode as `T` is an
    /// error in its place, and counted as malformed (once per frame).
    pub fn inbox<T: DeserializeOwned>(&mut self) -> Vec<Result<Message<T>, DecodeError>> {
        self.messages().collect()
    }

    /// The picture reports delivered this tick, their notes decoded as `N`, in delivery
    /// order. A report that does not decode is an error in its place, counted as malformed.
    pub fn reports<N: DeserializeOwned>(&mut self) -> Vec<Result<Message<Report<N>>, DecodeError>> {
        self.decode_frames(true, |bytes| {
            decode_report(bytes).and_then(|(report, note)| {
                postcard::from_bytes::<N>(note)
                    .map(|note| Report {
                        ids: report.ids,
                        note,
                    })
                    .map_err(|e| model::camera::ReportError::Malformed(e.to_string()))
            })
        })
    }

    /// [`Radio::inbox`] without the list: each message is decoded as the iterator reaches
    /// it, which spares an allocation per tick when a behaviour only reads them.
    pub fn messages<T: DeserializeOwned>(&mut self) -> Messages<'_, T> {
        Messages {
            frames: self.inbox.iter().zip(self.malformed_in_inbox.iter_mut()),
            malformed: &mut self.malformed,
            _type: core::marker::PhantomData,
        }
    }

    /// The frames delivered this tick, undecoded, reports too: for behaviours that count or
    /// forward them.
    pub fn frames(&self) -> &[InFrame] {
        &self.inbox
    }

    /// Starts a tick with the frames delivered at it, which the runtime has placed in
    /// [`Radio::inbox_buffer`].
    pub fn begin_tick(&mut self) {
        self.malformed_in_inbox.clear();
        self.malformed_in_inbox.resize(self.inbox.len(), false);
        self.outbox.clear();
    }

    /// Where the runtime puts this tick's frames (its buffers are reused from tick to tick).
    pub fn inbox_buffer(&mut self) -> &mut Vec<InFrame> {
        &mut self.inbox
    }

    /// Counts a delivered frame the runtime could not read at all.
    pub fn count_malformed(&mut self) {
        self.malformed = self.malformed.saturating_add(1);
    }

    /// Ends a tick: the uplink to send for tick `tick` from `slot`, when there are frames or
    /// counters the radio has not seen.
    pub fn end_tick(&mut self, tick: u64, slot: u32) -> Option<(UplinkHeader, Vec<u8>)> {
        let counters = (
            self.refused_over_size,
            self.refused_over_rate,
            self.malformed,
        );
        if self.outbox.is_empty() && counters == self.reported {
            return None;
        }
        self.reported = counters;
        let header = UplinkHeader {
            tick,
            slot,
            frame_count: self.outbox.len() as u32,
            refused_oversize: self.refused_over_size,
            refused_rate: self.refused_over_rate,
            malformed: self.malformed,
        };
        let payload = encode_uplink(&self.outbox);
        self.outbox.clear();
        Some((header, payload))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::radio::decode_uplink;

    fn radio(role: AgentRole, base: Option<u32>) -> Radio {
        Radio::new(
            RadioParams {
                max_frame_bytes: 16,
                max_frames_per_tick: 2,
                ..Default::default()
            },
            role,
            base,
        )
    }

    #[test]
    fn destinations_follow_the_role() {
        let mut uav = radio(AgentRole::Uav, Some(100));
        uav.send_to(3, &1u8).unwrap();
        uav.send_to(100, &2u8).unwrap();
        let (h, p) = uav.end_tick(5, 0).unwrap();
        let frames = decode_uplink(&p, h.frame_count).unwrap();
        assert_eq!(frames[0].destination, Destination::Uav(3));
        assert_eq!(frames[1].destination, Destination::BaseStation);
        let mut base = radio(AgentRole::BaseStation, Some(100));
        base.broadcast(&1u8).unwrap();
        base.send_to(3, &1u8).unwrap();
        assert_eq!(base.send_to_base(&1u8), Err(SendError::NotFromBaseStation));
        let (h, p) = base.end_tick(5, 4).unwrap();
        let frames = decode_uplink(&p, h.frame_count).unwrap();
        assert_eq!(frames[0].destination, Destination::AllUavs);
    }

    #[test]
    fn limits_refuse_and_count_at_the_sender() {
        let mut r = radio(AgentRole::Uav, None);
        assert_eq!(r.send_to_base(&1u8), Err(SendError::NoBaseStation));
        assert!(matches!(
            r.broadcast(&vec![0u8; 40]),
            Err(SendError::OverSize { limit: 16, .. })
        ));
        r.broadcast(&1u8).unwrap();
        r.broadcast(&2u8).unwrap();
        assert_eq!(r.frames_left(), 0);
        assert_eq!(r.broadcast(&3u8), Err(SendError::OverRate { limit: 2 }));
        let (h, _) = r.end_tick(1, 0).unwrap();
        assert_eq!(
            (h.frame_count, h.refused_oversize, h.refused_rate),
            (2, 1, 1)
        );
        // Nothing new: nothing to send.
        assert!(r.end_tick(2, 0).is_none());
        // A new tick has room again.
        r.broadcast(&4u8).unwrap();
        assert_eq!(r.end_tick(3, 0).unwrap().0.frame_count, 1);
        let mut off = Radio::new(
            RadioParams {
                enabled: false,
                ..Default::default()
            },
            AgentRole::Uav,
            None,
        );
        assert_eq!(off.broadcast(&1u8), Err(SendError::Disabled));
    }

    #[test]
    fn inbox_decodes_typed_and_counts_malformed_once() {
        #[derive(serde::Serialize, serde::Deserialize, Debug, PartialEq)]
        struct Pos {
            x: f64,
            y: f64,
        }
        let mut r = radio(AgentRole::Uav, None);
        let good = postcard::to_allocvec(&Pos { x: 1.0, y: 2.0 }).unwrap();
        *r.inbox_buffer() = vec![
            InFrame {
                from: 7,
                channel: Channel::ShortRange,
                broadcast: true,
                sent_tick: 3,
                seq: 1,
                bytes: good,
            },
            InFrame {
                from: 8,
                channel: Channel::ShortRange,
                broadcast: false,
                sent_tick: 3,
                seq: 1,
                bytes: vec![1, 2],
            },
        ];
        r.begin_tick();
        let got = r.inbox::<Pos>();
        assert_eq!(got[0].as_ref().unwrap().body, Pos { x: 1.0, y: 2.0 });
        assert_eq!(got[0].as_ref().unwrap().from, 7);
        let err = got[1].as_ref().unwrap_err();
        assert_eq!((err.from, err.sent_tick), (8, 3));
        r.inbox::<Pos>();
        // The iterator decodes the same, and counts nothing twice either.
        let decoded: Vec<bool> = r.messages::<Pos>().map(|m| m.is_ok()).collect();
        assert_eq!(decoded, vec![true, false]);
        let (h, _) = r.end_tick(4, 0).unwrap();
        assert_eq!(h.malformed, 1);
    }

    #[test]
    fn reports_are_frames_of_their_own_kind() {
        let mut r = Radio::new(RadioParams::default(), AgentRole::Uav, Some(100));
        let report = PictureReport {
            ids: vec![PictureId { agent: 4, seq: 2 }],
        };
        r.report_to_base(&report, &[1.0f32, 2.0, 3.0]).unwrap();
        // No message may pass for a report.
        let tagged = (255u8, b'P', b'R', 1u8, 7u8);
        assert_eq!(r.send_to_base(&tagged), Err(SendError::ReservedTag));
        let (h, p) = r.end_tick(1, 0).unwrap();
        let sent = decode_uplink(&p, h.frame_count).unwrap();
        assert_eq!(sent.len(), 1);
        assert_eq!(sent[0].destination, Destination::BaseStation);
        let frame = |bytes: Vec<u8>| InFrame {
            from: 4,
            channel: Channel::LongRange,
            broadcast: false,
            sent_tick: 1,
            seq: 1,
            bytes,
        };
        let mut base = Radio::new(RadioParams::default(), AgentRole::BaseStation, Some(100));
        *base.inbox_buffer() = vec![
            frame(sent[0].bytes.to_vec()),
            frame(postcard::to_allocvec(&9u8).unwrap()),
            frame(vec![0xFF, b'P', b'R', 1, 9]),
        ];
        base.begin_tick();
        // Messages skip the reports; reports skip the messages.
        let messages = base.inbox::<u8>();
        assert_eq!(messages.len(), 1);
        assert_eq!(messages[0].as_ref().unwrap().body, 9);
        let reports = base.reports::<[f32; 3]>();
        assert_eq!(reports.len(), 2);
        let got = reports[0].as_ref().unwrap();
        assert_eq!((got.from, &got.body.ids), (4, &report.ids));
        assert_eq!(got.body.note, [1.0, 2.0, 3.0]);
        assert!(
            reports[1].is_err(),
            "a broken report is an error in its place"
        );
        assert_eq!(base.end_tick(2, 1).unwrap().0.malformed, 1);
    }

    #[test]
    fn json_messages_are_their_text_and_read_back_as_any_type() {
        #[derive(Debug, PartialEq, Serialize, serde::Deserialize)]
        struct Hello {
            n: u32,
        }
        let mut uav = Radio::new(RadioParams::default(), AgentRole::Uav, Some(100));
        uav.broadcast_json(&Hello { n: 7 }).unwrap();
        uav.send_to_base_json(&serde_json::json!({"id": [1, 2]}))
            .unwrap();
        let (h, p) = uav.end_tick(3, 0).unwrap();
        let sent = decode_uplink(&p, h.frame_count).unwrap();
        assert_eq!(sent[0].bytes, br#"{"n":7}"#);
        assert_eq!(sent[0].destination, Destination::Broadcast);
        assert_eq!(sent[1].bytes, br#"{"id":[1,2]}"#);
        assert_eq!(sent[1].destination, Destination::BaseStation);
        let frame = |bytes: &[u8]| InFrame {
            from: 4,
            channel: Channel::ShortRange,
            broadcast: true,
            sent_tick: 2,
            seq: 1,
            bytes: bytes.to_vec(),
        };
        // A Python agent's frame, a frame that is not JSON, and a report (skipped).
        *uav.inbox_buffer() = vec![
            frame(br#"{"n": 9}"#),
            frame(b"\x01\x02"),
            frame(&[0xFF, b'P', b'R', 1, 0]),
        ];
        uav.begin_tick();
        let got = uav.inbox_json::<Hello>();
        assert_eq!(got.len(), 2);
        let first = got[0].as_ref().unwrap();
        assert_eq!(
            (first.from, first.sent_tick, &first.body),
            (4, 2, &Hello { n: 9 })
        );
        assert!(got[1].is_err(), "not JSON: an error in its place");
        assert_eq!(uav.end_tick(3, 0).unwrap().0.malformed, 1);
    }
}
