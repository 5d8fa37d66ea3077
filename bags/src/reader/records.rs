//! The records of one MCAP file: chunks (decompressed and CRC-checked here),
//! schemas, channels and messages, read through a bounds-checked cursor.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use mcap::records::op;

use super::{ChannelInfo, MAX_RECORD, MessageRef};
use crate::error::BagError;

/// What reading one file has learnt so far.
pub(super) struct FileState<'p> {
    /// The file, for errors.
    path: &'p Path,
    /// Schemas by id: (name, encoding, text).
    schemas: HashMap<u16, (String, String, String)>,
    /// Channels by id.
    channels: HashMap<u16, Arc<ChannelInfo>>,
    /// Bytes read from the file so far, for errors.
    pub(super) offset: u64,
    /// Buffer for decompressed chunks.
    scratch: Vec<u8>,
}

impl<'p> FileState<'p> {
    /// Nothing read yet from the file at `path`.
    pub(super) fn new(path: &'p Path) -> Self {
        Self {
            path,
            schemas: HashMap::new(),
            channels: HashMap::new(),
            offset: 0,
            scratch: Vec::new(),
        }
    }

    /// The file is not a bag, for `problem`.
    fn not_a_bag(&self, problem: String) -> BagError {
        BagError::NotABag {
            path: self.path.into(),
            problem,
        }
    }

    fn malformed(&self, what: &str) -> BagError {
        self.not_a_bag(format!("{what} near byte {} is malformed", self.offset))
    }

    /// Opens a Chunk record: decompresses it (zstd or none), checks its CRC, and
    /// walks the records inside.
    pub(super) fn chunk(
        &mut self,
        data: &[u8],
        visit: &mut impl FnMut(&MessageRef) -> Result<(), BagError>,
        count: &mut u64,
    ) -> Result<(), BagError> {
        let mut c = Cursor { rest: data };
        let header = (|| {
            let _start = c.u64()?;
            let _end = c.u64()?;
            let size = c.u64()?;
            let crc = c.u32()?;
            let compression = c.string()?;
            let len = c.u64()?;
            let records = c.take(usize::try_from(len).ok()?)?;
            Some((size, crc, compression, records))
        })();
        let Some((size, crc, compression, records)) = header else {
            return Err(self.malformed("a chunk"));
        };
        let size = usize::try_from(size)
            .ok()
            .filter(|&s| s <= MAX_RECORD)
            .ok_or_else(|| self.malformed("a chunk's size"))?;
        let mut scratch = std::mem::take(&mut self.scratch);
        let body: &[u8] = match compression.as_str() {
            "" => records,
            "zstd" => {
                scratch.clear();
                scratch.resize(size, 0);
                let n = zstd::bulk::decompress_to_buffer(records, &mut scratch[..])
                    .map_err(|_| self.malformed("a zstd chunk"))?;
                scratch.truncate(n);
                &scratch
            }
            other => {
                return Err(self.not_a_bag(format!(
                    "a chunk near byte {} is compressed with `{other}`; swarmtwin reads zstd or uncompressed chunks (recompress with `mcap convert`)",
                    self.offset
                )));
            }
        };
        if body.len() != size {
            return Err(self.malformed("a chunk (its size field disagrees with its content)"));
        }
        if crc != 0 && crc32fast::hash(body) != crc {
            return Err(self.not_a_bag(format!(
                "a chunk near byte {} fails its CRC: the file is damaged",
                self.offset
            )));
        }
        let mut inner = Cursor { rest: body };
        let result = (|| {
            while !inner.rest.is_empty() {
                let (opcode, len) = match (inner.take(1), inner.u64()) {
                    (Some(op), Some(len)) => (op[0], len),
                    _ => return Err(self.malformed("a record inside a chunk")),
                };
                let Some(record) = usize::try_from(len).ok().and_then(|l| inner.take(l)) else {
                    return Err(self.malformed("a record inside a chunk"));
                };
                self.record(opcode, record, visit, count)?;
            }
            Ok(())
        })();
        self.scratch = scratch;
        result
    }

    pub(super) fn record(
        &mut self,
        opcode: u8,
        data: &[u8],
        visit: &mut impl FnMut(&MessageRef) -> Result<(), BagError>,
        count: &mut u64,
    ) -> Result<(), BagError> {
        match opcode {
            op::MESSAGE => {
                let Some((channel_id, log, publish, payload)) = split_message(data) else {
                    return Err(self.malformed("a message record"));
                };
                let Some(channel) = self.channels.get(&channel_id) else {
                    return Err(self.not_a_bag(format!(
                        "a message near byte {} names channel {channel_id}, which was never declared",
                        self.offset
                    )));
                };
                *count += 1;
                visit(&MessageRef {
                    channel,
                    log_time_ns: log,
                    publish_time_ns: publish,
                    data: payload,
                    file: self.path,
                })
            }
            op::SCHEMA => {
                let (id, name, encoding, text) =
                    parse_schema(data).ok_or_else(|| self.malformed("a schema record"))?;
                self.schemas.insert(id, (name, encoding, text));
                Ok(())
            }
            op::CHANNEL => {
                let ch = parse_channel(data).ok_or_else(|| self.malformed("a channel record"))?;
                let (type_name, schema_encoding, schema) =
                    self.schemas.get(&ch.schema_id).cloned().unwrap_or_default();
                self.channels.insert(
                    ch.id,
                    Arc::new(ChannelInfo {
                        topic: ch.topic,
                        type_name,
                        encoding: ch.message_encoding,
                        schema_encoding,
                        offered_qos: ch.offered_qos,
                        schema,
                        type_hash: ch.type_hash,
                    }),
                );
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

/// A bounds-checked reader over a record's bytes: every length read from the
/// file is checked against what is there before anything is allocated.
struct Cursor<'a> {
    rest: &'a [u8],
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let (head, tail) = self.rest.split_at_checked(n)?;
        self.rest = tail;
        Some(head)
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
    fn string(&mut self) -> Option<String> {
        let len = self.u32()? as usize;
        String::from_utf8(self.take(len)?.to_vec()).ok()
    }
}

/// A Schema record's id, name and encoding (its data is not needed to read).
fn parse_schema(data: &[u8]) -> Option<(u16, String, String, String)> {
    let mut c = Cursor { rest: data };
    let (id, name, encoding) = (c.u16()?, c.string()?, c.string()?);
    let len = c.u32()? as usize;
    let text = String::from_utf8_lossy(c.take(len)?).into_owned();
    Some((id, name, encoding, text))
}

struct RawChannel {
    id: u16,
    schema_id: u16,
    topic: String,
    message_encoding: String,
    offered_qos: String,
    type_hash: String,
}

/// A Channel record, with its `offered_qos_profiles` metadata entry.
fn parse_channel(data: &[u8]) -> Option<RawChannel> {
    let mut c = Cursor { rest: data };
    let id = c.u16()?;
    let schema_id = c.u16()?;
    let topic = c.string()?;
    let message_encoding = c.string()?;
    let map_len = c.u32()? as usize;
    let mut map = Cursor {
        rest: c.take(map_len)?,
    };
    let mut offered_qos = String::new();
    let mut type_hash = String::new();
    while !map.rest.is_empty() {
        let key = map.string()?;
        let value = map.string()?;
        match key.as_str() {
            "offered_qos_profiles" => offered_qos = value,
            "topic_type_hash" => type_hash = value,
            _ => {}
        }
    }
    Some(RawChannel {
        id,
        schema_id,
        topic,
        message_encoding,
        offered_qos,
        type_hash,
    })
}

/// Splits a Message record into (channel id, log time, publish time, payload).
fn split_message(data: &[u8]) -> Option<(u16, u64, u64, &[u8])> {
    let (head, payload) = data.split_at_checked(2 + 4 + 8 + 8)?;
    let channel = u16::from_le_bytes([head[0], head[1]]);
    let log = u64::from_le_bytes(head[6..14].try_into().ok()?);
    let publish = u64::from_le_bytes(head[14..22].try_into().ok()?);
    Some((channel, log, publish, payload))
}
