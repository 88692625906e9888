//! No panic from any input: an agent's radio takes inboxes of any bytes (the way the runtime
//! reads them, `inbox_frames_into` into `Radio::inbox_buffer`) and frames of any bytes
//! decoded as messages of many types (postcard), and whatever a behaviour sends leaves in an
//! uplink the radio accepts: never more frames than `maxFramesPerTick`, never a frame over
//! `maxFrameSize`.
//!
//! `PROPTEST_CASES` overrides the number of cases.

use agent_proc::radio::{Radio, SendError};
use model::mission::{AgentRole, RadioParams};
use model::radio::{
    Channel, Destination, InFrame, InboxBuilder, InboxHeader, decode_uplink_into, inbox_frames_into,
};
use proptest::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[path = "../../protocol/tests/support/tracking_alloc.rs"]
mod tracking_alloc;

#[path = "../../protocol/tests/support/proptest_config.rs"]
mod proptest_config;
use proptest_config::config;
use tracking_alloc::largest_allocation;

/// serde preallocates at most 1 MiB for a sequence whose length it is told; anything
/// larger for a frame of a few bytes would be sized by the length the frame claims.
const SERDE_PREALLOCATION: usize = 1 << 20;

fn count() -> impl Strategy<Value = u32> {
    prop_oneof![
        6 => 0u32..6,
        1 => Just(u32::MAX),
        1 => any::<u32>(),
    ]
}

/// A message type such as a behaviour defines: nested, with enums, strings and lists.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum Note {
    Here { id: u32, at: [f64; 3] },
    Plan(Vec<[f64; 3]>),
    Text(String),
    Nothing,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Report {
    from: u32,
    tick: u64,
    notes: Vec<Note>,
    cells: BTreeMap<u32, Vec<u8>>,
    leader: Option<u32>,
    heading: f32,
}

/// Frame bytes: random, a valid message of some type cut or changed, or a sequence whose
/// length prefix claims far more than follows.
fn frame_bytes() -> impl Strategy<Value = Vec<u8>> {
    let report = (
        any::<u32>(),
        any::<u64>(),
        prop::collection::vec(
            prop_oneof![
                (any::<u32>(), [any::<f64>(), any::<f64>(), any::<f64>()])
                    .prop_map(|(id, at)| Note::Here { id, at }),
                prop::collection::vec([any::<f64>(), any::<f64>(), any::<f64>()], 0..3)
                    .prop_map(Note::Plan),
                "[ -~]{0,6}".prop_map(Note::Text),
                Just(Note::Nothing),
            ],
            0..4,
        ),
        prop::collection::btree_map(any::<u32>(), prop::collection::vec(any::<u8>(), 0..4), 0..3),
        any::<Option<u32>>(),
        any::<f32>(),
    )
        .prop_map(|(from, tick, notes, cells, leader, heading)| {
            postcard::to_allocvec(&Report {
                from,
                tick,
                notes,
                cells,
                leader,
                heading,
            })
            .unwrap()
        });
    prop_oneof![
        2 => prop::collection::vec(any::<u8>(), 0..48),
        3 => (report, any::<prop::sample::Index>(), prop::option::of((any::<prop::sample::Index>(), any::<u8>())))
            .prop_map(|(bytes, cut, edit)| {
                let mut bytes = bytes[..cut.index(bytes.len() + 1)].to_vec();
                if let (Some((at, b)), false) = (edit, bytes.is_empty()) {
                    let i = at.index(bytes.len());
                    bytes[i] = b;
                }
                bytes
            }),
        // A varint length of about 2^63, then a few bytes.
        1 => prop::collection::vec(any::<u8>(), 0..8).prop_map(|tail| {
            let mut bytes = vec![0xff; 9];
            bytes.push(0x7f);
            bytes.extend(tail);
            bytes
        }),
    ]
}

fn in_frame() -> impl Strategy<Value = InFrame> {
    (
        any::<u32>(),
        any::<bool>(),
        any::<bool>(),
        any::<u64>(),
        any::<u32>(),
        frame_bytes(),
    )
        .prop_map(|(from, long, broadcast, sent_tick, seq, bytes)| InFrame {
            from,
            channel: if long {
                Channel::LongRange
            } else {
                Channel::ShortRange
            },
            broadcast,
            sent_tick,
            seq,
            bytes,
        })
}

/// Decodes every message of the tick as `T`, twice (a frame is counted malformed once);
/// returns the frames that failed.
fn read_as<T: serde::de::DeserializeOwned>(radio: &mut Radio) -> usize {
    let (failed, largest) = largest_allocation(|| {
        let failed = radio.inbox::<T>().iter().filter(|m| m.is_err()).count();
        let again = radio.messages::<T>().filter(|m| m.is_err()).count();
        assert_eq!(failed, again);
        failed
    });
    assert!(largest <= SERDE_PREALLOCATION + 4096, "{largest} bytes");
    failed
}

fn params() -> impl Strategy<Value = RadioParams> {
    (
        prop_oneof![3 => 1u32..64, 1 => count()],
        prop_oneof![3 => 1u32..6, 1 => count()],
    )
        .prop_map(|(size, rate)| RadioParams {
            max_frame_bytes: size,
            max_frames_per_tick: rate,
            ..Default::default()
        })
}

proptest! {
    #![proptest_config(config(20_000))]

    #[test]
    fn messages_of_any_bytes_decode_or_are_counted_malformed(
        frames in prop::collection::vec(in_frame(), 0..6),
    ) {
        let mut radio = Radio::new(RadioParams::default(), AgentRole::Uav, Some(9));
        *radio.inbox_buffer() = frames;
        radio.begin_tick();
        // Each frame is counted malformed once, whatever type it was read as, and however
        // often: the most failures of one type is a lower bound of the count.
        let failed = [
            read_as::<Report>(&mut radio),
            read_as::<Note>(&mut radio),
            read_as::<Vec<u8>>(&mut radio),
            read_as::<String>(&mut radio),
            read_as::<Vec<Vec<f64>>>(&mut radio),
            read_as::<(u8, u64, Option<i32>)>(&mut radio),
            read_as::<BTreeMap<String, bool>>(&mut radio),
            read_as::<f64>(&mut radio),
        ];
        let (header, _) = radio.end_tick(1, 0).unwrap_or_default();
        prop_assert!(header.malformed as usize >= *failed.iter().max().unwrap());
        prop_assert!(header.malformed as usize <= radio.frames().len());
    }

    #[test]
    fn inboxes_of_any_bytes_reach_the_radio_or_are_counted(
        header in (any::<u64>(), count(), count(), count(), count()).prop_map(
            |(tick, receiver_count, frame_count, delivery_count, row_words)| InboxHeader {
                tick, receiver_count, frame_count, delivery_count, row_words,
            }),
        valid in prop::option::of((0u32..4, prop::collection::vec(frame_bytes(), 0..8))),
        payload in prop::collection::vec(any::<u8>(), 0..300),
        edit in prop::option::of((any::<prop::sample::Index>(), any::<u8>())),
        slot in 0u32..5,
    ) {
        // A valid inbox (every receiver gets every frame), or random bytes; then maybe a
        // byte changed.
        let (header, mut payload) = match valid {
            Some((receivers, frames)) => {
                let mut b = InboxBuilder::default();
                b.begin(receivers, frames.len());
                for (i, bytes) in frames.iter().enumerate() {
                    let f = b.add_frame(i as u32, Channel::ShortRange, true, 1, i as u32, bytes);
                    b.deliver_to(f, &(0..receivers).collect::<Vec<_>>());
                }
                let (h, p) = b.finish(2);
                (h, p.to_vec())
            }
            None => (header, payload),
        };
        if let (Some((at, b)), false) = (edit, payload.is_empty()) {
            let i = at.index(payload.len());
            payload[i] = b;
        }
        let mut radio = Radio::new(RadioParams::default(), AgentRole::Uav, None);
        // As the runtime does each tick: the frames into the radio's buffer, a broken inbox
        // counted, the tick started, the messages read.
        let (read, largest) = largest_allocation(|| {
            inbox_frames_into(&header, &payload, slot, radio.inbox_buffer())
        });
        prop_assert!(largest <= 4096 + 64 * payload.len());
        if read.is_err() {
            radio.count_malformed();
            prop_assert!(radio.inbox_buffer().is_empty());
        }
        radio.begin_tick();
        read_as::<Report>(&mut radio);
        read_as::<Vec<u8>>(&mut radio);
    }

    #[test]
    fn what_an_agent_sends_the_radio_accepts(
        params in params(),
        role in prop_oneof![Just(AgentRole::Uav), Just(AgentRole::BaseStation)],
        base in prop::option::of(0u32..4),
        sends in prop::collection::vec(
            (0u8..4, 0u32..6, prop::collection::vec(any::<u8>(), 0..80)),
            0..12,
        ),
    ) {
        let mut radio = Radio::new(params, role, base);
        let mut refused = (0u32, 0u32);
        for (how, to, bytes) in sends {
            let sent = match how {
                0 => radio.send_to(to, &bytes),
                1 => radio.broadcast(&bytes),
                2 => radio.send_to_base(&bytes),
                _ => {
                    let destination = [
                        Destination::Uav(to),
                        Destination::Broadcast,
                        Destination::BaseStation,
                        Destination::AllUavs,
                    ][to as usize % 4];
                    radio.send_bytes(destination, bytes)
                }
            };
            match sent {
                Err(SendError::OverSize { .. }) => refused.0 += 1,
                Err(SendError::OverRate { .. }) => refused.1 += 1,
                _ => {}
            }
        }
        let limit = params.max_frames_per_tick;
        if let Some((header, payload)) = radio.end_tick(3, 1) {
            prop_assert!(header.frame_count <= limit);
            prop_assert_eq!((header.refused_oversize, header.refused_rate), refused);
            // The radio's own check, with the mission's limit: every frame within it.
            let mut spans = Vec::new();
            prop_assert_eq!(
                decode_uplink_into(&payload, header.frame_count, limit, &mut spans),
                Ok(())
            );
            for span in &spans {
                prop_assert!(span.bytes.len() <= params.max_frame_bytes as usize);
            }
        } else {
            prop_assert_eq!(refused, (0, 0));
        }
    }
}
