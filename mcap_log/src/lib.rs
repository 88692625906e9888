//! An [MCAP](https://mcap.dev/spec) writer for logs that must be the same bytes every time:
//! schemas and channels registered in the order the caller gives, every message's log time
//! given by the caller (never a clock), chunks compressed with a pinned codec, and a chunk
//! closed whenever the caller says so, so that a writer killed mid-run leaves a file that
//! readers recover up to its last closed chunk.
//!
//! The file holds, in order: the magic, a header, the schema and channel records (outside
//! chunks, as registered), chunks each followed by their message indexes, metadata records
//! as written, a data end, then the summary (schemas, channels, statistics, chunk and
//! metadata indexes, summary offsets), the footer and the magic again.
//!
//! [`reader::messages`] reads a file's messages back (the viewer's replay takes the coverage
//! grids of a run's log so).
//!
//! ```
//! use mcap_log::{Compression, Writer, WriterOptions};
//! let mut writer = Writer::new(Vec::new(), WriterOptions::default()).unwrap();
//! let schema = writer.add_schema("demo.Point", "jsonschema", br#"{"type":"object"}"#).unwrap();
//! let channel = writer.add_channel(schema, "/point", "json", &[]).unwrap();
//! writer.write(channel, 2_500_000, br#"{"x":1}"#).unwrap();
//! let bytes = writer.finish().unwrap();
//! assert_eq!(&bytes[..8], b"\x89MCAP0\r\n");
//! ```

pub mod reader;
mod records;
mod writer;

pub use writer::{Compression, Writer, WriterOptions};

/// What went wrong writing an MCAP file.
#[derive(Debug, thiserror::Error)]
pub enum McapError {
    /// The underlying file or stream refused a write.
    #[error("writing the MCAP stream: {0}")]
    Io(#[from] std::io::Error),
    /// More schemas than MCAP's 16-bit ids (id 0 means "no schema").
    #[error("more than 65535 schemas")]
    TooManySchemas,
    /// More channels than MCAP's 16-bit ids.
    #[error("more than 65536 channels")]
    TooManyChannels,
    /// A channel named a schema id that was never registered.
    #[error("schema {0} is not registered")]
    UnknownSchema(u16),
    /// A message named a channel id that was never registered.
    #[error("channel {0} is not registered")]
    UnknownChannel(u16),
    /// A schema or channel was registered after the first message: every one must come
    /// first, so that their records and ids are in a fixed order.
    #[error("schemas and channels must be registered before the first message")]
    RegisteredLate,
    /// A string or byte field longer than MCAP's 32-bit length prefix.
    #[error("a field of {0} bytes is longer than MCAP allows (4 GiB)")]
    FieldTooLong(usize),
}
