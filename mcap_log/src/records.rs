//! MCAP's records as bytes (spec: <https://mcap.dev/spec>): an opcode, the content's length
//! as a u64, the content. Integers are little-endian; a string or byte array is prefixed by
//! its length as a u32, a map by its byte length as a u32.

use crate::McapError;

/// The file's first and last eight bytes.
pub(crate) const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// Record opcodes.
pub(crate) mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const STATISTICS: u8 = 0x0B;
    pub const METADATA: u8 = 0x0C;
    pub const METADATA_INDEX: u8 = 0x0D;
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    pub const DATA_END: u8 = 0x0F;
}

/// A record's content, built field by field.
#[derive(Default)]
pub(crate) struct Fields(pub(crate) Vec<u8>);

impl Fields {
    pub(crate) fn u8(&mut self, v: u8) -> &mut Self {
        self.0.push(v);
        self
    }
    pub(crate) fn u16(&mut self, v: u16) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub(crate) fn u32(&mut self, v: u32) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub(crate) fn u64(&mut self, v: u64) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// A u32 length, then the bytes.
    pub(crate) fn bytes(&mut self, v: &[u8]) -> Result<&mut Self, McapError> {
        self.u32(len_u32(v.len())?);
        self.0.extend_from_slice(v);
        Ok(self)
    }
    pub(crate) fn str(&mut self, v: &str) -> Result<&mut Self, McapError> {
        self.bytes(v.as_bytes())
    }
    /// A map of strings, in the order given: its byte length as a u32, then each key and
    /// value as strings.
    pub(crate) fn str_map(&mut self, pairs: &[(String, String)]) -> Result<&mut Self, McapError> {
        let mut inner = Fields::default();
        for (k, v) in pairs {
            inner.str(k)?.str(v)?;
        }
        self.bytes(&inner.0)
    }
    /// A map of u16 to u64 (channel ids to offsets or counts), in the order given.
    pub(crate) fn id_map(&mut self, pairs: &[(u16, u64)]) -> Result<&mut Self, McapError> {
        let mut inner = Fields::default();
        for &(k, v) in pairs {
            inner.u16(k).u64(v);
        }
        self.bytes(&inner.0)
    }
}

/// `len` as a u32 length prefix.
pub(crate) fn len_u32(len: usize) -> Result<u32, McapError> {
    u32::try_from(len).map_err(|_| McapError::FieldTooLong(len))
}

/// Appends the record `opcode` with `content` to `out`.
pub(crate) fn push_record(out: &mut Vec<u8>, opcode: u8, content: &[u8]) {
    out.push(opcode);
    out.extend_from_slice(&(content.len() as u64).to_le_bytes());
    out.extend_from_slice(content);
}
