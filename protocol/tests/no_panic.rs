//! No panic from any input: control requests, uplinks, uplink batches, inboxes and agent
//! commands, random and built from their shapes, are refused with an error or accepted, and
//! nothing is sized by an untrusted count before it is checked against the bytes that exist.
//!
//! `PROPTEST_CASES` overrides the number of cases of every property (for a quick run, or a
//! long one).

use model::radio::{
    Channel, Destination, INBOX_FRAME_RECORD, InboxBuilder, InboxHeader, InboxRow, OutFrame,
    UPLINK_FRAME_HEAD, UPLINK_RECORD_HEAD, UplinkHeader, WireError, check_frame_count,
    decode_uplink, decode_uplink_into, encode_uplink, inbox_frames_for, inbox_frames_into,
    put_uplink, uplinks_in,
};
use model::wire::{AgentCommand, AgentStatus, BodyState, RunPhase};
use proptest::prelude::*;
use protocol::control::{ControlRequest, MAX_PACE, MIN_PACE, ManualMode, parse_request};
use serde_json::{Value, json};

#[path = "support/tracking_alloc.rs"]
mod tracking_alloc;

#[path = "support/proptest_config.rs"]
mod proptest_config;
use proptest_config::config;
use tracking_alloc::largest_allocation;

/// The most one decode may allocate at once for `bytes` of input: a small multiple of the
/// input, never anything proportional to a count it announces.
fn allowed(bytes: usize) -> usize {
    4096 + 64 * bytes
}

/// A count as an attacker would pick it: small, at the edges, or anything.
fn count() -> impl Strategy<Value = u32> {
    prop_oneof![
        4 => 0u32..8,
        1 => Just(u32::MAX),
        1 => Just(u32::MAX - 1),
        1 => Just(1u32 << 31),
        1 => (0u32..=16).prop_map(|s| 1u32 << s),
        2 => any::<u32>(),
    ]
}

fn bytes(max: usize) -> impl Strategy<Value = Vec<u8>> {
    prop::collection::vec(any::<u8>(), 0..max)
}

// ---------------------------------------------------------------------------------------
// Control requests
// ---------------------------------------------------------------------------------------

/// A JSON number or a value of another type, as a field of a request might hold.
fn json_value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<i64>().prop_map(|v| json!(v)),
        any::<u64>().prop_map(|v| json!(v)),
        (-10i64..50).prop_map(|v| json!(v)),
        // Finite floats only: JSON has no NaN or infinity (serde_json writes them as null).
        any::<f64>().prop_map(|v| json!(v)),
        prop::sample::select(vec![
            1e-300,
            1e300,
            -1e-300,
            5e-324,
            1e-7,
            1e-6,
            0.999e-6,
            0.0,
            -0.0,
            1.0,
            4.0,
            f64::MAX,
            f64::MIN_POSITIVE,
            3.4e38,
            3.5e38,
            -3.5e38,
        ])
        .prop_map(|v| json!(v)),
        prop::sample::select(vec![
            "NaN", "nan", "inf", "-inf", "Infinity", "1e-300", "1e300", "", "0", "status",
            "manual", "attitude", "release", "Manual",
        ])
        .prop_map(|s| json!(s)),
        "[ -~]{0,8}".prop_map(Value::String),
    ];
    leaf.prop_recursive(2, 12, 5, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::btree_map("[a-z]{1,6}", inner, 0..4)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

/// A request built from the request shapes: a command (known or not), some of its fields
/// (with right or wrong types and values), maybe some others.
fn request_json() -> impl Strategy<Value = Value> {
    let command = prop_oneof![
        8 => prop::sample::select(vec![
            "status", "pause", "resume", "step", "kill", "pace", "describe", "coverage",
            "manual",
        ])
        .prop_map(|c| json!(c)),
        1 => json_value(),
    ];
    let field = |name: &'static str, good: BoxedStrategy<Value>| {
        prop::option::weighted(0.7, prop_oneof![3 => good, 1 => json_value()])
            .prop_map(move |v| v.map(|v| (name.to_string(), v)))
    };
    let axes = prop::collection::vec(
        prop_oneof![
            (-1.5f64..1.5).prop_map(|v| json!(v)),
            Just(json!(3.5e38)),
            Just(json!(1e300)),
            json_value(),
        ],
        0..6,
    )
    .prop_map(Value::Array)
    .boxed();
    (
        prop::option::weighted(0.95, command),
        field("ticks", any::<u64>().prop_map(|v| json!(v)).boxed()),
        field("agent", any::<u32>().prop_map(|v| json!(v)).boxed()),
        field(
            "factor",
            prop_oneof![any::<f64>(), 0.0f64..10.0, 0.0f64..1e-5]
                .prop_map(|v| json!(v))
                .boxed(),
        ),
        field(
            "mode",
            prop::sample::select(vec!["manual", "attitude", "release"])
                .prop_map(|m| json!(m))
                .boxed(),
        ),
        field("axes", axes),
        prop::collection::btree_map("[a-z]{1,6}", json_value(), 0..2),
    )
        .prop_map(|(command, ticks, agent, factor, mode, axes, extra)| {
            let mut object = serde_json::Map::new();
            if let Some(c) = command {
                object.insert("command".into(), c);
            }
            for (k, v) in [ticks, agent, factor, mode, axes].into_iter().flatten() {
                object.insert(k, v);
            }
            for (k, v) in extra {
                object.insert(k, v);
            }
            Value::Object(object)
        })
}

/// What every accepted request holds to: the checks `parse_request` promises.
fn check_accepted(request: &ControlRequest) {
    match request {
        ControlRequest::Pace { factor } => {
            assert!(*factor == 0.0 || (MIN_PACE..=MAX_PACE).contains(factor));
        }
        ControlRequest::Step { ticks } => assert!(*ticks >= 1),
        ControlRequest::Manual { axes, mode, .. } => {
            assert!(axes.iter().all(|a| a.is_finite()));
            assert_eq!(ManualMode::from_wire(u8::from(*mode)), *mode);
        }
        _ => {}
    }
    // An accepted request says the same once written and read again.
    let again = serde_json::to_vec(request).unwrap();
    assert_eq!(parse_request(&again).as_ref(), Ok(request));
}

proptest! {
    #![proptest_config(config(20_000))]

    #[test]
    fn control_requests_of_random_bytes_are_refused_or_accepted(bytes in bytes(96)) {
        match parse_request(&bytes) {
            Ok(request) => check_accepted(&request),
            Err(why) => prop_assert!(!why.to_string().is_empty()),
        }
    }
}

proptest! {
    #![proptest_config(config(10_000))]

    #[test]
    fn control_requests_of_every_shape_are_refused_or_accepted(request in request_json()) {
        let text = serde_json::to_vec(&request).unwrap();
        match parse_request(&text) {
            Ok(request) => check_accepted(&request),
            Err(why) => prop_assert!(!String::from(why).is_empty()),
        }
    }

    #[test]
    fn control_requests_cut_and_spliced_are_refused_or_accepted(
        request in request_json(),
        cut in any::<prop::sample::Index>(),
        insert in "[ -~]{0,4}",
    ) {
        let text = serde_json::to_string(&request).unwrap();
        let at = cut.index(text.len() + 1);
        let mut bytes = text.as_bytes()[..at].to_vec();
        bytes.extend_from_slice(insert.as_bytes());
        bytes.extend_from_slice(&text.as_bytes()[at..]);
        if let Ok(request) = parse_request(&bytes) {
            check_accepted(&request);
        }
    }
}

#[test]
fn pace_factors_out_of_their_range_are_refused() {
    for factor in [
        "1e-300",
        "5e-324",
        "1e-7",
        "0.000999",
        "-1",
        "-0.0000001",
        "1000001",
        "1e300",
    ] {
        let request = format!(r#"{{"command":"pace","factor":{factor}}}"#);
        assert!(parse_request(request.as_bytes()).is_err(), "{factor}");
    }
    for factor in ["0", "0.001", "1", "1000000"] {
        let request = format!(r#"{{"command":"pace","factor":{factor}}}"#);
        assert!(parse_request(request.as_bytes()).is_ok(), "{factor}");
    }
    // Out of range for a double, and not numbers: malformed.
    for factor in ["1e400", "\"NaN\"", "\"inf\"", "NaN", "Infinity"] {
        let request = format!(r#"{{"command":"pace","factor":{factor}}}"#);
        assert!(
            parse_request(request.as_bytes())
                .unwrap_err()
                .to_string()
                .starts_with("malformed request"),
            "{factor}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Uplinks
// ---------------------------------------------------------------------------------------

fn destination() -> impl Strategy<Value = Destination> {
    prop_oneof![
        any::<u32>().prop_map(Destination::Uav),
        Just(Destination::Broadcast),
        Just(Destination::BaseStation),
        Just(Destination::AllUavs),
    ]
}

fn out_frames() -> impl Strategy<Value = Vec<OutFrame>> {
    prop::collection::vec(
        (destination(), any::<u32>(), bytes(40)).prop_map(|(destination, seq, bytes)| OutFrame {
            destination,
            seq,
            bytes,
        }),
        0..8,
    )
}

/// Uplink payloads: random bytes, or a valid payload with a few bytes changed.
fn uplink_payload() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        bytes(200),
        (
            out_frames(),
            prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..4)
        )
            .prop_map(|(frames, edits)| {
                let mut bytes = encode_uplink(&frames);
                for (at, b) in edits {
                    if !bytes.is_empty() {
                        let i = at.index(bytes.len());
                        bytes[i] = b;
                    }
                }
                bytes
            }),
    ]
}

proptest! {
    #![proptest_config(config(20_000))]

    #[test]
    fn uplinks_of_any_bytes_and_count_decode_or_are_refused(
        payload in uplink_payload(),
        count in count(),
        limit in count(),
    ) {
        let (decoded, largest) = largest_allocation(|| decode_uplink(&payload, count));
        prop_assert!(largest <= allowed(payload.len()), "{largest} bytes for {count} frames");
        if let Ok(frames) = &decoded {
            prop_assert_eq!(frames.len(), count as usize);
            let held: usize = frames.iter().map(|f| UPLINK_FRAME_HEAD + f.bytes.len()).sum();
            prop_assert_eq!(held, payload.len());
        }
        let mut spans = Vec::new();
        let (into, largest) =
            largest_allocation(|| decode_uplink_into(&payload, count, limit, &mut spans));
        prop_assert!(largest <= allowed(payload.len()), "{largest} bytes for {count} frames");
        match into {
            Ok(()) => {
                prop_assert!(count <= limit);
                prop_assert_eq!(spans.len(), count as usize);
                prop_assert!(decoded.is_ok());
                for span in &spans {
                    prop_assert!(span.bytes.end <= payload.len());
                }
            }
            Err(e) => {
                prop_assert!(spans.is_empty());
                prop_assert!(!e.to_string().is_empty());
            }
        }
        match check_frame_count(count, payload.len(), limit) {
            Ok(n) => prop_assert!(n == count as usize && n * UPLINK_FRAME_HEAD <= payload.len()),
            Err(WireError::FrameCountOverLimit { .. }) => prop_assert!(count > limit),
            Err(WireError::FrameCountOverPayload { room, .. }) => {
                prop_assert!(count as usize > room)
            }
            Err(e) => prop_assert!(false, "unexpected {e}"),
        }
    }

    #[test]
    fn uplinks_give_back_the_frames_encoded(frames in out_frames()) {
        let bytes = encode_uplink(&frames);
        let count = frames.len() as u32;
        let back = decode_uplink(&bytes, count).unwrap();
        prop_assert_eq!(back.len(), frames.len());
        for (a, b) in frames.iter().zip(&back) {
            prop_assert_eq!((a.destination, a.seq, a.bytes.as_slice()), (b.destination, b.seq, b.bytes));
        }
        prop_assert!(decode_uplink(&bytes, count + 1).is_err());
        if count > 0 {
            prop_assert!(decode_uplink(&bytes, count - 1).is_err());
            let mut spans = Vec::new();
            prop_assert_eq!(
                decode_uplink_into(&bytes, count, count - 1, &mut spans),
                Err(WireError::FrameCountOverLimit { count, limit: count - 1 })
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// Agent commands and the world's uplink batch
// ---------------------------------------------------------------------------------------

fn f32_any() -> impl Strategy<Value = f32> {
    prop_oneof![
        any::<f32>(),
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        -1.0f32..1.0,
    ]
}

fn command() -> impl Strategy<Value = AgentCommand> {
    (
        (
            any::<u64>(),
            count(),
            count(),
            [f32_any(), f32_any(), f32_any(), f32_any()],
        ),
        (count(), prop_oneof![Just(0u32), Just(1u32), any::<u32>()]),
        [f32_any(), f32_any(), f32_any(), f32_any()],
        (count(), count(), count(), count()),
    )
        .prop_map(
            |((tick, slot, kind, motors), (mode, uplink), setpoint, counts)| AgentCommand {
                tick,
                slot,
                kind,
                motors,
                mode,
                uplink,
                setpoint,
                frame_count: counts.0,
                refused_oversize: counts.1,
                refused_rate: counts.2,
                malformed: counts.3,
                ..Default::default()
            },
        )
}

proptest! {
    #![proptest_config(config(10_000))]

    #[test]
    fn commands_put_in_a_batch_come_back_and_never_size_anything(
        uplinks in prop::collection::vec((command(), uplink_payload()), 0..6),
        cut in any::<prop::sample::Index>(),
        limit in count(),
    ) {
        let mut batch = Vec::new();
        let mut sent = Vec::new();
        for (command, payload) in &uplinks {
            let header = command.uplink_header();
            prop_assert_eq!(header.is_some(), command.uplink != 0);
            if let Some(h) = header {
                prop_assert_eq!(
                    (h.tick, h.slot, h.frame_count, h.refused_oversize, h.refused_rate, h.malformed),
                    (command.tick, command.slot, command.frame_count, command.refused_oversize,
                     command.refused_rate, command.malformed)
                );
                put_uplink(&mut batch, &h, payload);
                sent.push((h, payload.clone()));
            }
        }
        let got: Vec<(UplinkHeader, Vec<u8>)> = uplinks_in(&batch)
            .map(|u| u.map(|(h, p)| (h, p.to_vec())))
            .collect::<Result<_, _>>()
            .unwrap();
        prop_assert_eq!(&got, &sent);
        // Every uplink's count is read against its own bytes: nothing is sized by a lie.
        for (h, payload) in &got {
            let mut spans = Vec::new();
            let (_, largest) = largest_allocation(|| {
                decode_uplink_into(payload, h.frame_count, limit, &mut spans)
            });
            prop_assert!(largest <= allowed(payload.len()));
        }
        // A torn batch gives back what it holds up to the tear, then one error.
        let torn = &batch[..cut.index(batch.len() + 1)];
        let mut ended = false;
        let mut held = 0;
        for u in uplinks_in(torn) {
            prop_assert!(!ended, "nothing after an error");
            match u {
                Ok((_, p)) => held += UPLINK_RECORD_HEAD + p.len(),
                Err(_) => ended = true,
            }
        }
        prop_assert!(held <= torn.len());
    }

    #[test]
    fn batches_of_random_bytes_end_without_a_panic(batch in bytes(300)) {
        let mut held = 0;
        for (h, p) in uplinks_in(&batch).flatten() {
            held += UPLINK_RECORD_HEAD + p.len();
            let _ = decode_uplink(p, h.frame_count);
        }
        prop_assert!(held <= batch.len());
    }

    #[test]
    fn wire_values_of_any_kind_decode(
        phase in any::<u32>(),
        status in any::<u8>(),
        mode in any::<u8>(),
    ) {
        let _ = RunPhase::try_from(phase);
        let body = BodyState { status, manual_mode: mode, ..Default::default() };
        // An unknown status never reads as alive.
        prop_assert_eq!(body.status() == AgentStatus::Alive, status == 0);
        let _ = ManualMode::from_wire(mode);
    }
}

// ---------------------------------------------------------------------------------------
// Inboxes
// ---------------------------------------------------------------------------------------

fn header_field() -> impl Strategy<Value = u32> {
    prop_oneof![4 => 0u32..6, 1 => count()]
}

fn inbox_header() -> impl Strategy<Value = InboxHeader> {
    (
        any::<u64>(),
        header_field(),
        header_field(),
        header_field(),
        header_field(),
    )
        .prop_map(
            |(tick, receiver_count, frame_count, delivery_count, row_words)| InboxHeader {
                tick,
                receiver_count,
                frame_count,
                delivery_count,
                row_words,
            },
        )
}

/// An inbox as the radio builds it: frames and who gets them.
#[derive(Debug, Clone)]
struct Built {
    receivers: u32,
    frames: Vec<(u32, bool, bool, u64, u32, Vec<u8>)>,
    deliveries: Vec<(u32, u32)>,
}

fn built() -> impl Strategy<Value = Built> {
    (
        0u32..6,
        prop::collection::vec(
            (
                any::<u32>(),
                any::<bool>(),
                any::<bool>(),
                any::<u64>(),
                any::<u32>(),
                bytes(12),
            ),
            0..80,
        ),
    )
        .prop_flat_map(|(receivers, frames)| {
            let n = frames.len() as u32;
            let deliveries =
                prop::collection::vec((0..receivers + 2, 0..n + 2), 0..(3 * frames.len() + 1));
            (Just(receivers), Just(frames), deliveries)
        })
        .prop_map(|(receivers, frames, deliveries)| Built {
            receivers,
            frames,
            deliveries,
        })
}

impl Built {
    fn build(&self, hint: usize) -> (InboxHeader, Vec<u8>) {
        let mut b = InboxBuilder::default();
        b.begin(self.receivers, hint);
        for (from, long, broadcast, sent, seq, bytes) in &self.frames {
            let channel = if *long {
                Channel::LongRange
            } else {
                Channel::ShortRange
            };
            b.add_frame(*from, channel, *broadcast, *sent, *seq, bytes);
        }
        for (to, frame) in &self.deliveries {
            b.deliver(*to, *frame);
        }
        let (header, payload) = b.finish(9);
        (header, payload.to_vec())
    }

    /// The frames of `receiver`, in order: (from, seq, bytes).
    fn expected(&self, receiver: u32) -> Vec<(u32, u32, Vec<u8>)> {
        (0..self.frames.len() as u32)
            .filter(|f| self.deliveries.contains(&(receiver, *f)) && receiver < self.receivers)
            .map(|f| {
                let (from, _, _, _, seq, bytes) = &self.frames[f as usize];
                (*from, *seq, bytes.clone())
            })
            .collect()
    }
}

proptest! {
    #![proptest_config(config(10_000))]

    #[test]
    fn inboxes_of_any_header_and_bytes_read_or_are_refused(
        header in inbox_header(),
        payload in bytes(400),
        receiver in header_field(),
    ) {
        let (row, largest) = largest_allocation(|| {
            InboxRow::new(&header, &payload, receiver)
                .map(|row| row.frames().filter(Result::is_ok).count())
        });
        prop_assert!(largest <= allowed(payload.len()));
        if let Ok(n) = row {
            prop_assert!(n <= header.frame_count as usize);
        }
        let mut frames = Vec::new();
        let (read, largest) =
            largest_allocation(|| inbox_frames_into(&header, &payload, receiver, &mut frames));
        prop_assert!(largest <= allowed(payload.len()));
        match read {
            Ok(()) => {
                let copied: usize = frames.iter().map(|f| f.bytes.len()).sum();
                prop_assert!(copied <= payload.len());
            }
            Err(e) => {
                prop_assert!(frames.is_empty());
                prop_assert!(!e.to_string().is_empty());
            }
        }
    }

    #[test]
    fn inboxes_built_read_back_and_survive_any_damage(
        inbox in built(),
        hint in prop_oneof![0usize..200, Just(0usize)],
        damage in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..6),
        header_damage in prop::option::of((0usize..4, count())),
    ) {
        let (header, payload) = inbox.build(hint);
        prop_assert_eq!(header.frame_count as usize, inbox.frames.len());
        prop_assert!(payload.len() >= header.receiver_count as usize * 8 * header.row_words as usize
            + INBOX_FRAME_RECORD * inbox.frames.len());
        for r in 0..inbox.receivers + 2 {
            let got: Vec<(u32, u32, Vec<u8>)> = inbox_frames_for(&header, &payload, r)
                .unwrap()
                .into_iter()
                .map(|f| (f.from, f.seq, f.bytes))
                .collect();
            prop_assert_eq!(got, inbox.expected(r));
        }
        // The same inbox, hurt: every read ends in frames or an error.
        let mut hurt = payload.clone();
        for (at, b) in damage {
            if !hurt.is_empty() {
                let i = at.index(hurt.len());
                hurt[i] = b;
            }
        }
        let mut h = header;
        if let Some((field, v)) = header_damage {
            match field {
                0 => h.receiver_count = v,
                1 => h.frame_count = v,
                2 => h.delivery_count = v,
                _ => h.row_words = v,
            }
        }
        let mut reused = Vec::new();
        for r in 0..inbox.receivers + 2 {
            let (_, largest) =
                largest_allocation(|| inbox_frames_into(&h, &hurt, r, &mut reused));
            prop_assert!(largest <= allowed(hurt.len()));
        }
    }
}

/// Records that all point at the whole of the message bytes: copied out, they would cost
/// the payload many times over; they are refused.
#[test]
fn inbox_records_pointing_into_each_other_are_refused() {
    let frames = 64u32;
    let message = vec![7u8; 4096];
    let mut payload = Vec::new();
    payload.extend_from_slice(&u64::MAX.to_le_bytes()); // receiver 0 gets all 64 frames
    for _ in 0..frames {
        let mut record = [0u8; INBOX_FRAME_RECORD];
        record[24..28].copy_from_slice(&(message.len() as u32).to_le_bytes());
        payload.extend_from_slice(&record);
    }
    payload.extend_from_slice(&message);
    let header = InboxHeader {
        tick: 1,
        receiver_count: 1,
        frame_count: frames,
        delivery_count: frames,
        row_words: 1,
    };
    // Read in place, each frame is the whole message, which costs nothing.
    let row = InboxRow::new(&header, &payload, 0).unwrap();
    assert_eq!(row.frames().count(), 64);
    assert_eq!(
        inbox_frames_for(&header, &payload, 0),
        Err(WireError::Invalid("overlapping frame bytes"))
    );
}
