//! The writer ([crate docs](crate)).

use crate::McapError;
use crate::records::{Fields, MAGIC, len_u32, op, push_record};
use std::io::Write;

/// How chunks are compressed: pinned by the caller, so that the bytes do not depend on a
/// default that may change.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// The LZ4 frame format (MCAP's `lz4`): fast enough to run beside a simulation's tick.
    #[default]
    Lz4,
    /// Chunks stored as they are.
    None,
}

impl Compression {
    /// The name MCAP gives it in a chunk.
    fn name(self) -> &'static str {
        match self {
            Self::Lz4 => "lz4",
            Self::None => "",
        }
    }
}

/// What the writer puts in the header, and how it chunks.
#[derive(Debug, Clone, PartialEq)]
pub struct WriterOptions {
    /// The header's profile (empty: no well-known profile; `ros2` and the like name theirs).
    pub profile: String,
    /// The header's library: who wrote the file.
    pub library: String,
    /// The chunks' compression. Default: [`Compression::Lz4`].
    pub compression: Compression,
    /// A chunk is closed once its records reach this many bytes (uncompressed) as well as
    /// whenever [`Writer::end_chunk`] is called. Default: 4 MiB.
    pub chunk_size_bytes: usize,
}

impl Default for WriterOptions {
    fn default() -> Self {
        Self {
            profile: String::new(),
            library: concat!("mcap_log ", env!("CARGO_PKG_VERSION")).to_string(),
            compression: Compression::Lz4,
            chunk_size_bytes: 4 << 20,
        }
    }
}

/// A registered schema, kept for the summary.
struct Schema {
    record: Vec<u8>,
}

/// A registered channel, kept for the summary.
struct Channel {
    record: Vec<u8>,
    /// Messages written on it.
    count: u64,
    /// The next message's sequence number.
    sequence: u32,
}

/// The chunk being filled.
#[derive(Default)]
struct OpenChunk {
    /// Its records, uncompressed.
    records: Vec<u8>,
    start_ns: u64,
    end_ns: u64,
    /// By channel id: (log time, offset in `records`) of each of its messages in the chunk
    /// (kept allocated from chunk to chunk).
    index: Vec<Vec<(u64, u64)>>,
}

/// A chunk written, for the summary's chunk index.
struct ChunkIndex {
    start_ns: u64,
    end_ns: u64,
    offset: u64,
    length: u64,
    message_index_offsets: Vec<(u16, u64)>,
    message_index_length: u64,
    compressed_size: u64,
    uncompressed_size: u64,
}

/// Writes an MCAP file to `W` ([crate docs](crate)). Nothing is buffered beyond the open
/// chunk: each closed chunk is handed to `W` whole and `W` is flushed.
pub struct Writer<W: Write> {
    out: W,
    options: WriterOptions,
    /// Bytes written to `out` so far.
    offset: u64,
    /// CRC of every byte of the data section written so far.
    data_crc: crc32fast::Hasher,
    schemas: Vec<Schema>,
    channels: Vec<Channel>,
    chunk: OpenChunk,
    chunks: Vec<ChunkIndex>,
    /// (offset, length, name) of each metadata record.
    metadata: Vec<(u64, u64, String)>,
    message_count: u64,
    /// Log times of the first and last messages (min and max).
    span_ns: Option<(u64, u64)>,
    /// True once a message is written: no more schemas or channels.
    started: bool,
    /// Scratch for a compressed chunk.
    compressed: Vec<u8>,
}

impl<W: Write> Writer<W> {
    /// Starts a file on `out`: the magic and the header.
    pub fn new(out: W, options: WriterOptions) -> Result<Self, McapError> {
        let mut w = Self {
            out,
            options,
            offset: 0,
            data_crc: crc32fast::Hasher::new(),
            schemas: Vec::new(),
            channels: Vec::new(),
            chunk: OpenChunk::default(),
            chunks: Vec::new(),
            metadata: Vec::new(),
            message_count: 0,
            span_ns: None,
            started: false,
            compressed: Vec::new(),
        };
        let mut header = Fields::default();
        header.str(&w.options.profile)?.str(&w.options.library)?;
        let mut bytes = MAGIC.to_vec();
        push_record(&mut bytes, op::HEADER, &header.0);
        w.emit(&bytes)?;
        Ok(w)
    }

    /// Registers a schema: `encoding` is MCAP's (`jsonschema`, `protobuf`, ...), `data` the
    /// schema itself. Ids count from 1 in the order of registration.
    pub fn add_schema(
        &mut self,
        name: &str,
        encoding: &str,
        data: &[u8],
    ) -> Result<u16, McapError> {
        if self.started {
            return Err(McapError::RegisteredLate);
        }
        let id = u16::try_from(self.schemas.len() + 1).map_err(|_| McapError::TooManySchemas)?;
        let mut f = Fields::default();
        f.u16(id).str(name)?.str(encoding)?.bytes(data)?;
        let mut record = Vec::new();
        push_record(&mut record, op::SCHEMA, &f.0);
        self.emit(&record)?;
        self.schemas.push(Schema { record });
        Ok(id)
    }

    /// Registers a channel on `topic` whose messages are `message_encoding` (`json`, ...)
    /// and follow `schema` (0: none). Ids count from 0 in the order of registration.
    pub fn add_channel(
        &mut self,
        schema: u16,
        topic: &str,
        message_encoding: &str,
        metadata: &[(String, String)],
    ) -> Result<u16, McapError> {
        if self.started {
            return Err(McapError::RegisteredLate);
        }
        if schema as usize > self.schemas.len() {
            return Err(McapError::UnknownSchema(schema));
        }
        let id = u16::try_from(self.channels.len()).map_err(|_| McapError::TooManyChannels)?;
        let mut f = Fields::default();
        f.u16(id)
            .u16(schema)
            .str(topic)?
            .str(message_encoding)?
            .str_map(metadata)?;
        let mut record = Vec::new();
        push_record(&mut record, op::CHANNEL, &f.0);
        self.emit(&record)?;
        self.channels.push(Channel {
            record,
            count: 0,
            sequence: 0,
        });
        Ok(id)
    }

    /// Writes a message on `channel` at `log_time_ns` (also its publish time) into the open
    /// chunk; the chunk is closed once it is full.
    pub fn write(&mut self, channel: u16, log_time_ns: u64, data: &[u8]) -> Result<(), McapError> {
        let ch = self
            .channels
            .get_mut(channel as usize)
            .ok_or(McapError::UnknownChannel(channel))?;
        self.started = true;
        let sequence = ch.sequence;
        ch.sequence = ch.sequence.wrapping_add(1);
        ch.count += 1;
        let chunk = &mut self.chunk;
        if chunk.records.is_empty() {
            chunk.start_ns = log_time_ns;
            chunk.end_ns = log_time_ns;
        }
        chunk.start_ns = chunk.start_ns.min(log_time_ns);
        chunk.end_ns = chunk.end_ns.max(log_time_ns);
        let offset = chunk.records.len() as u64;
        if chunk.index.len() <= channel as usize {
            chunk.index.resize_with(channel as usize + 1, Vec::new);
        }
        chunk.index[channel as usize].push((log_time_ns, offset));
        // Message: channel, sequence, log time, publish time, then the data to the end.
        let records = &mut chunk.records;
        records.push(op::MESSAGE);
        records.extend_from_slice(&((2 + 4 + 8 + 8 + data.len()) as u64).to_le_bytes());
        records.extend_from_slice(&channel.to_le_bytes());
        records.extend_from_slice(&sequence.to_le_bytes());
        records.extend_from_slice(&log_time_ns.to_le_bytes());
        records.extend_from_slice(&log_time_ns.to_le_bytes());
        records.extend_from_slice(data);
        self.message_count += 1;
        self.span_ns = Some(match self.span_ns {
            None => (log_time_ns, log_time_ns),
            Some((a, b)) => (a.min(log_time_ns), b.max(log_time_ns)),
        });
        if self.chunk.records.len() >= self.options.chunk_size_bytes {
            self.end_chunk()?;
        }
        Ok(())
    }

    /// Closes the open chunk (if it holds a message): compresses it, writes it and its
    /// message indexes, and flushes `W`. Everything written so far then survives a kill.
    pub fn end_chunk(&mut self) -> Result<(), McapError> {
        let chunk = &mut self.chunk;
        if chunk.records.is_empty() {
            return Ok(());
        }
        let uncompressed_crc = crc32fast::hash(&chunk.records);
        let compression = self.options.compression;
        let body: &[u8] = match compression {
            Compression::None => &chunk.records,
            Compression::Lz4 => {
                self.compressed.clear();
                let mut encoder = lz4_flex::frame::FrameEncoder::new(&mut self.compressed);
                encoder.write_all(&chunk.records)?;
                encoder.finish().map_err(std::io::Error::other)?;
                &self.compressed
            }
        };
        let mut f = Fields::default();
        f.u64(chunk.start_ns)
            .u64(chunk.end_ns)
            .u64(chunk.records.len() as u64)
            .u32(uncompressed_crc)
            .str(compression.name())?
            .u64(body.len() as u64);
        f.0.extend_from_slice(body);
        let compressed_size = body.len() as u64;
        let mut bytes = Vec::with_capacity(f.0.len() + 9);
        push_record(&mut bytes, op::CHUNK, &f.0);
        let chunk_offset = self.offset;
        let chunk_length = bytes.len() as u64;
        // Its message indexes follow it, by channel id; the chunk's buffers are emptied for
        // the next one, their allocations kept.
        let mut message_index_offsets = Vec::new();
        for (channel, entries) in chunk.index.iter_mut().enumerate() {
            if entries.is_empty() {
                continue;
            }
            let channel = channel as u16;
            message_index_offsets.push((channel, chunk_offset + bytes.len() as u64));
            let mut f = Fields::default();
            f.u16(channel).u32(len_u32(entries.len() * 16)?);
            for &(t, o) in entries.iter() {
                f.u64(t).u64(o);
            }
            push_record(&mut bytes, op::MESSAGE_INDEX, &f.0);
            entries.clear();
        }
        let index = ChunkIndex {
            start_ns: chunk.start_ns,
            end_ns: chunk.end_ns,
            offset: chunk_offset,
            length: chunk_length,
            message_index_length: bytes.len() as u64 - chunk_length,
            message_index_offsets,
            compressed_size,
            uncompressed_size: chunk.records.len() as u64,
        };
        chunk.records.clear();
        self.emit(&bytes)?;
        self.out.flush()?;
        self.chunks.push(index);
        Ok(())
    }

    /// Writes a metadata record `name` holding `pairs` (closing the open chunk first, so
    /// that the record stands in time order between chunks).
    pub fn write_metadata(
        &mut self,
        name: &str,
        pairs: &[(String, String)],
    ) -> Result<(), McapError> {
        self.end_chunk()?;
        let mut f = Fields::default();
        f.str(name)?.str_map(pairs)?;
        let mut bytes = Vec::new();
        push_record(&mut bytes, op::METADATA, &f.0);
        self.metadata
            .push((self.offset, bytes.len() as u64, name.to_string()));
        self.emit(&bytes)?;
        self.out.flush()?;
        Ok(())
    }

    /// Closes the open chunk, writes the data end, the summary and the footer, and gives
    /// `W` back.
    pub fn finish(mut self) -> Result<W, McapError> {
        self.end_chunk()?;
        let mut data_end = Fields::default();
        data_end.u32(self.data_crc.clone().finalize());
        let mut bytes = Vec::new();
        push_record(&mut bytes, op::DATA_END, &data_end.0);
        self.emit(&bytes)?;
        let summary_start = self.offset;
        let summary = self.summary(summary_start)?;
        let summary_offset_start = summary_start + summary.groups_len;
        let mut tail = summary.bytes;
        // Footer: where the summary and its offsets start, then the CRC of the summary up
        // to and including those two fields.
        tail.push(op::FOOTER);
        tail.extend_from_slice(&(8u64 + 8 + 4).to_le_bytes());
        tail.extend_from_slice(&summary_start.to_le_bytes());
        tail.extend_from_slice(&summary_offset_start.to_le_bytes());
        let crc = crc32fast::hash(&tail);
        tail.extend_from_slice(&crc.to_le_bytes());
        tail.extend_from_slice(MAGIC);
        self.out.write_all(&tail)?;
        self.out.flush()?;
        Ok(self.out)
    }

    /// The summary section starting at `start`: its groups (schemas, channels, statistics,
    /// chunk indexes, metadata indexes), then one summary offset per group.
    fn summary(&self, start: u64) -> Result<Summary, McapError> {
        let mut bytes = Vec::new();
        let mut groups: Vec<(u8, u64, u64)> = Vec::new();
        let mut group = |bytes: &mut Vec<u8>,
                         opcode: u8,
                         records: &mut dyn FnMut(&mut Vec<u8>) -> Result<(), McapError>|
         -> Result<(), McapError> {
            let from = bytes.len();
            records(bytes)?;
            if bytes.len() > from {
                groups.push((opcode, start + from as u64, (bytes.len() - from) as u64));
            }
            Ok(())
        };
        group(&mut bytes, op::SCHEMA, &mut |b| {
            self.schemas
                .iter()
                .for_each(|s| b.extend_from_slice(&s.record));
            Ok(())
        })?;
        group(&mut bytes, op::CHANNEL, &mut |b| {
            self.channels
                .iter()
                .for_each(|c| b.extend_from_slice(&c.record));
            Ok(())
        })?;
        group(&mut bytes, op::STATISTICS, &mut |b| {
            let (first, last) = self.span_ns.unwrap_or((0, 0));
            let counts: Vec<(u16, u64)> = self
                .channels
                .iter()
                .enumerate()
                .filter(|(_, c)| c.count > 0)
                .map(|(id, c)| (id as u16, c.count))
                .collect();
            let mut f = Fields::default();
            f.u64(self.message_count)
                .u16(self.schemas.len() as u16)
                .u32(self.channels.len() as u32)
                .u32(0)
                .u32(len_u32(self.metadata.len())?)
                .u32(len_u32(self.chunks.len())?)
                .u64(first)
                .u64(last)
                .id_map(&counts)?;
            push_record(b, op::STATISTICS, &f.0);
            Ok(())
        })?;
        group(&mut bytes, op::CHUNK_INDEX, &mut |b| {
            for c in &self.chunks {
                let mut f = Fields::default();
                f.u64(c.start_ns)
                    .u64(c.end_ns)
                    .u64(c.offset)
                    .u64(c.length)
                    .id_map(&c.message_index_offsets)?
                    .u64(c.message_index_length)
                    .str(self.options.compression.name())?
                    .u64(c.compressed_size)
                    .u64(c.uncompressed_size);
                push_record(b, op::CHUNK_INDEX, &f.0);
            }
            Ok(())
        })?;
        group(&mut bytes, op::METADATA_INDEX, &mut |b| {
            for (offset, length, name) in &self.metadata {
                let mut f = Fields::default();
                f.u64(*offset).u64(*length).str(name)?;
                push_record(b, op::METADATA_INDEX, &f.0);
            }
            Ok(())
        })?;
        let groups_len = bytes.len() as u64;
        for (opcode, group_start, group_length) in groups {
            let mut f = Fields::default();
            f.u8(opcode).u64(group_start).u64(group_length);
            push_record(&mut bytes, op::SUMMARY_OFFSET, &f.0);
        }
        Ok(Summary { bytes, groups_len })
    }

    /// Writes `bytes` of the data section.
    fn emit(&mut self, bytes: &[u8]) -> Result<(), McapError> {
        self.out.write_all(bytes)?;
        self.data_crc.update(bytes);
        self.offset += bytes.len() as u64;
        Ok(())
    }
}

/// The summary section's bytes, and how many of them are groups (before the offsets).
struct Summary {
    bytes: Vec<u8>,
    groups_len: u64,
}
