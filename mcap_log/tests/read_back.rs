//! The writer's files read back by a reader written from the spec here (the official Python
//! reader checks the simulator's files in python/tests/test_mcap.py).

use mcap_log::{Compression, McapError, Writer, WriterOptions};
use std::io::Read;

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// A record: opcode and content.
type Record = (u8, Vec<u8>);

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes(b[at..at + 2].try_into().unwrap())
}
fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}
fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}

/// The records of `bytes` from `at` while whole ones remain: (offset, opcode, content).
fn records(bytes: &[u8], mut at: usize) -> Vec<(usize, Record)> {
    let mut out = Vec::new();
    while at + 9 <= bytes.len() {
        let len = u64_at(bytes, at + 1) as usize;
        if at + 9 + len > bytes.len() {
            break;
        }
        out.push((at, (bytes[at], bytes[at + 9..at + 9 + len].to_vec())));
        at += 9 + len;
    }
    out
}

/// The messages (channel, sequence, log time, data) of a chunk's content.
fn chunk_messages(content: &[u8]) -> Vec<(u16, u32, u64, Vec<u8>)> {
    let uncompressed_size = u64_at(content, 16) as usize;
    let crc = u32_at(content, 24);
    let name_len = u32_at(content, 28) as usize;
    let compression = std::str::from_utf8(&content[32..32 + name_len]).unwrap();
    let body_len = u64_at(content, 32 + name_len) as usize;
    let body = &content[40 + name_len..40 + name_len + body_len];
    let records_bytes = match compression {
        "" => body.to_vec(),
        "lz4" => {
            let mut out = Vec::new();
            lz4_flex::frame::FrameDecoder::new(body)
                .read_to_end(&mut out)
                .unwrap();
            out
        }
        other => panic!("compression {other}"),
    };
    assert_eq!(records_bytes.len(), uncompressed_size);
    assert_eq!(crc32fast::hash(&records_bytes), crc);
    records(&records_bytes, 0)
        .into_iter()
        .map(|(_, (opcode, c))| {
            assert_eq!(opcode, 0x05);
            (
                u16_at(&c, 0),
                u32_at(&c, 2),
                u64_at(&c, 6),
                c[22..].to_vec(),
            )
        })
        .collect()
}

/// Every message of every chunk in the data section, in file order.
fn all_messages(bytes: &[u8]) -> Vec<(u16, u32, u64, Vec<u8>)> {
    records(bytes, 8)
        .into_iter()
        .filter(|(_, (opcode, _))| *opcode == 0x06)
        .flat_map(|(_, (_, c))| chunk_messages(&c))
        .collect()
}

fn demo(options: WriterOptions, messages: u64) -> Vec<u8> {
    let mut w = Writer::new(Vec::new(), options).unwrap();
    let schema = w.add_schema("demo.Tick", "jsonschema", b"{}").unwrap();
    let a = w.add_channel(schema, "/a", "json", &[]).unwrap();
    let b = w
        .add_channel(schema, "/b", "json", &[("k".into(), "v".into())])
        .unwrap();
    for i in 0..messages {
        let channel = if i.is_multiple_of(3) { b } else { a };
        w.write(channel, i * 2_500_000, format!("{{\"i\":{i}}}").as_bytes())
            .unwrap();
        if i % 10 == 9 {
            w.end_chunk().unwrap();
        }
    }
    w.write_metadata("summary", &[("end".into(), "completed".into())])
        .unwrap();
    w.finish().unwrap()
}

#[test]
fn every_message_comes_back_in_order_with_its_channel_sequence_and_time() {
    for compression in [Compression::Lz4, Compression::None] {
        let bytes = demo(
            WriterOptions {
                compression,
                ..WriterOptions::default()
            },
            25,
        );
        assert_eq!(&bytes[..8], MAGIC);
        assert_eq!(&bytes[bytes.len() - 8..], MAGIC);
        let messages = all_messages(&bytes);
        assert_eq!(messages.len(), 25);
        let (mut seq_a, mut seq_b) = (0, 0);
        for (i, (channel, sequence, time, data)) in messages.into_iter().enumerate() {
            let i = i as u64;
            assert_eq!(channel, if i.is_multiple_of(3) { 1 } else { 0 });
            let seq = if channel == 1 { &mut seq_b } else { &mut seq_a };
            assert_eq!(sequence, *seq);
            *seq += 1;
            assert_eq!(time, i * 2_500_000);
            assert_eq!(data, format!("{{\"i\":{i}}}").into_bytes());
        }
    }
}

#[test]
fn the_footer_and_the_summary_point_at_the_records_they_index() {
    let bytes = demo(WriterOptions::default(), 25);
    let footer_at = bytes.len() - 8 - 29;
    assert_eq!(bytes[footer_at], 0x02);
    let summary_start = u64_at(&bytes, footer_at + 9) as usize;
    let offsets_start = u64_at(&bytes, footer_at + 17) as usize;
    let crc = u32_at(&bytes, footer_at + 25);
    assert_eq!(crc32fast::hash(&bytes[summary_start..footer_at + 25]), crc);
    // The data end's CRC covers everything before it.
    assert_eq!(bytes[summary_start - 13], 0x0F);
    assert_eq!(
        u32_at(&bytes, summary_start - 4),
        crc32fast::hash(&bytes[..summary_start - 13])
    );
    let summary = records(&bytes[..footer_at], summary_start);
    let offsets: Vec<_> = summary
        .iter()
        .filter(|(at, _)| *at >= offsets_start)
        .collect();
    // One offset per group, each spanning only records of its opcode.
    let groups: Vec<u8> = offsets.iter().map(|(_, (_, c))| c[0]).collect();
    assert_eq!(groups, [0x03, 0x04, 0x0B, 0x08, 0x0D]);
    for (_, (opcode, c)) in &offsets {
        assert_eq!(*opcode, 0x0E);
        let (start, len) = (u64_at(c, 1) as usize, u64_at(c, 9) as usize);
        for (_, (op, _)) in records(&bytes[..start + len], start) {
            assert_eq!(op, c[0]);
        }
    }
    // Statistics: 25 messages, 1 schema, 2 channels, 1 metadata, 3 chunks, 0..24 ticks.
    let (_, (_, stats)) = summary.iter().find(|(_, (op, _))| *op == 0x0B).unwrap();
    assert_eq!(u64_at(stats, 0), 25);
    assert_eq!(u16_at(stats, 8), 1);
    assert_eq!(u32_at(stats, 10), 2);
    assert_eq!(u32_at(stats, 18), 1);
    assert_eq!(u32_at(stats, 22), 3);
    assert_eq!((u64_at(stats, 26), u64_at(stats, 34)), (0, 24 * 2_500_000));
    // Each chunk index names a chunk, and its message indexes give each message's time and
    // place in the chunk.
    let chunk_indexes: Vec<_> = summary.iter().filter(|(_, (op, _))| *op == 0x08).collect();
    assert_eq!(chunk_indexes.len(), 3);
    let mut indexed = 0;
    for (_, (_, c)) in chunk_indexes {
        let at = u64_at(c, 16) as usize;
        assert_eq!(bytes[at], 0x06);
        let chunk = &records(&bytes, at)[0].1.1;
        assert_eq!(9 + chunk.len() as u64, u64_at(c, 24));
        let messages = chunk_messages(chunk);
        let map_len = u32_at(c, 32) as usize;
        for e in c[36..36 + map_len].chunks(10) {
            let channel = u16_at(e, 0);
            let index_at = u64_at(e, 2) as usize;
            let (op, index) = &records(&bytes, index_at)[0].1;
            assert_eq!((*op, u16_at(index, 0)), (0x07, channel));
            let n = u32_at(index, 2) as usize / 16;
            for k in 0..n {
                let time = u64_at(index, 6 + 16 * k);
                assert!(
                    messages
                        .iter()
                        .any(|(ch, _, t, _)| *ch == channel && *t == time)
                );
                indexed += 1;
            }
        }
    }
    assert_eq!(indexed, 25);
}

#[test]
fn the_same_messages_give_the_same_bytes() {
    assert_eq!(
        demo(WriterOptions::default(), 40),
        demo(WriterOptions::default(), 40)
    );
}

#[test]
fn a_file_cut_short_keeps_every_chunk_closed_before_the_cut() {
    let bytes = demo(WriterOptions::default(), 25);
    // A writer killed after its second chunk: everything after it is gone or half written.
    let chunks: Vec<usize> = records(&bytes, 8)
        .into_iter()
        .filter(|(_, (op, _))| *op == 0x06)
        .map(|(at, _)| at)
        .collect();
    let cut = &bytes[..chunks[2] + 20];
    assert_eq!(all_messages(cut).len(), 20);
}

#[test]
fn a_full_chunk_closes_by_itself() {
    let bytes = demo(
        WriterOptions {
            chunk_size_bytes: 100,
            ..WriterOptions::default()
        },
        9,
    );
    let chunks = records(&bytes, 8)
        .into_iter()
        .filter(|(_, (op, _))| *op == 0x06)
        .count();
    assert!(chunks >= 3, "{chunks} chunks");
    assert_eq!(all_messages(&bytes).len(), 9);
}

#[test]
fn registering_late_or_naming_an_unknown_id_is_an_error() {
    let mut w = Writer::new(Vec::new(), WriterOptions::default()).unwrap();
    assert!(matches!(
        w.add_channel(3, "/x", "json", &[]),
        Err(McapError::UnknownSchema(3))
    ));
    let c = w.add_channel(0, "/x", "json", &[]).unwrap();
    assert!(matches!(
        w.write(7, 0, b"{}"),
        Err(McapError::UnknownChannel(7))
    ));
    w.write(c, 0, b"{}").unwrap();
    assert!(matches!(
        w.add_schema("s", "jsonschema", b"{}"),
        Err(McapError::RegisteredLate)
    ));
    assert!(matches!(
        w.add_channel(0, "/y", "json", &[]),
        Err(McapError::RegisteredLate)
    ));
}

#[test]
fn the_library_reader_gives_back_the_messages_of_the_topics_asked_for() {
    let mut w = Writer::new(Vec::new(), WriterOptions::default()).unwrap();
    let schema = w.add_schema("s", "jsonschema", b"{}").unwrap();
    let a = w.add_channel(schema, "/a", "json", &[]).unwrap();
    let b = w.add_channel(schema, "/b", "json", &[]).unwrap();
    for t in 0..300u64 {
        w.write(
            if t % 3 == 0 { a } else { b },
            t * 10,
            format!("{t}").as_bytes(),
        )
        .unwrap();
        if t % 100 == 99 {
            w.end_chunk().unwrap();
        }
    }
    let bytes = w.finish().unwrap();
    let got = mcap_log::reader::messages(&bytes, |t| t == "/a").unwrap();
    assert_eq!(got.len(), 100);
    assert!(got.iter().all(|m| m.topic == "/a"));
    assert_eq!(got[5].log_time_ns, 150);
    assert_eq!(got[5].data, b"15");
    // Cut short after the second chunk: its messages, none of the third's.
    let cut = &bytes[..bytes.len() * 2 / 3];
    let partial = mcap_log::reader::messages(cut, |_| true).unwrap();
    assert!(
        partial.len() >= 100 && partial.len() < 300,
        "{}",
        partial.len()
    );
    assert_eq!(
        mcap_log::reader::messages(b"not mcap", |_| true),
        Err(mcap_log::reader::ReadError::NoMagic)
    );
}
