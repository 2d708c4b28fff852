//! Guarded reading of MCAP chunks and records.
//!
//! The `mcap` crate's chunk reader trusts the record lengths inside a decompressed chunk
//! (it reserves whatever a length field claims before checking the chunk CRC), so a damaged
//! file could make it attempt an allocation of exabytes. Here a chunk is decompressed into a
//! buffer bounded by its declared size (itself bounded), its CRC is checked, and only then
//! are its records parsed, with every length bounded by the buffer.

use std::borrow::Cow;
use std::sync::Arc;

use mcap::read::ChannelAccumulator;
use mcap::records::{ChunkHeader, ChunkIndex, Record};
use mcap::{McapError, Message};

/// Why a chunk could not be read.
#[derive(Debug)]
pub(crate) enum ChunkError {
    /// The index points outside the file or not at a chunk record.
    BadIndex,
    /// The chunk claims an uncompressed size above the limit.
    TooLarge(u64),
    /// The MCAP layer's error (bad compression, CRC, malformed record).
    Mcap(McapError),
}

impl ChunkError {
    /// The crate error for chunk `chunk` of `path`.
    pub(crate) fn into_error(
        self,
        path: &std::path::Path,
        chunk: usize,
        limit: u64,
    ) -> crate::Error {
        let path = path.to_path_buf();
        match self {
            Self::BadIndex => crate::Error::BadIndex {
                path,
                index: format!("chunk index {chunk}"),
            },
            Self::TooLarge(size) => crate::Error::ChunkTooLarge {
                path,
                chunk,
                size,
                limit,
            },
            Self::Mcap(source) => crate::Error::Mcap {
                path,
                part: format!("chunk {chunk}"),
                source: Box::new(source),
            },
        }
    }
}

impl From<McapError> for ChunkError {
    fn from(e: McapError) -> Self {
        Self::Mcap(e)
    }
}

/// The chunk record a chunk index points at, inside `bytes[..limit_end]`.
pub(crate) fn indexed_chunk<'a>(
    bytes: &'a [u8],
    index: &ChunkIndex,
    limit_end: usize,
) -> Result<(ChunkHeader, &'a [u8]), ChunkError> {
    let start = usize::try_from(index.chunk_start_offset).map_err(|_| ChunkError::BadIndex)?;
    let len = usize::try_from(index.chunk_length).map_err(|_| ChunkError::BadIndex)?;
    let end = start.checked_add(len).ok_or(ChunkError::BadIndex)?;
    if end > limit_end || len < 9 || bytes[start] != 0x06 {
        return Err(ChunkError::BadIndex);
    }
    match mcap::parse_record(0x06, &bytes[start + 9..end])? {
        Record::Chunk {
            header,
            data: Cow::Borrowed(data),
        } => Ok((header, data)),
        _ => Err(ChunkError::BadIndex),
    }
}

/// Decompresses chunks into one reused buffer (a log has thousands of chunks; a fresh
/// allocation per chunk costs page faults).
pub(crate) struct ChunkDecoder {
    dctx: Option<zstd::bulk::Decompressor<'static>>,
    buf: Vec<u8>,
}

impl ChunkDecoder {
    pub(crate) fn new() -> Self {
        Self {
            dctx: None,
            buf: Vec::new(),
        }
    }

    /// Decompresses a chunk's records (at most `max_uncompressed` bytes) and checks its
    /// CRC (unless `verify_crc` is false: fuzzing only).
    pub(crate) fn decompress<'a>(
        &'a mut self,
        header: &ChunkHeader,
        data: &'a [u8],
        max_uncompressed: u64,
        verify_crc: bool,
    ) -> Result<&'a [u8], ChunkError> {
        if header.uncompressed_size > max_uncompressed {
            return Err(ChunkError::TooLarge(header.uncompressed_size));
        }
        let size = usize::try_from(header.uncompressed_size)
            .map_err(|_| ChunkError::TooLarge(header.uncompressed_size))?;
        let out: &[u8] = match header.compression.as_str() {
            "" => data,
            "zstd" => {
                let dctx = match &mut self.dctx {
                    Some(d) => d,
                    slot @ None => slot.insert(
                        zstd::bulk::Decompressor::new()
                            .map_err(|e| McapError::DecompressionError(e.to_string()))?,
                    ),
                };
                self.buf.clear();
                self.buf.reserve_exact(size);
                dctx.decompress_to_buffer(data, &mut self.buf)
                    .map_err(|e| McapError::DecompressionError(e.to_string()))?;
                &self.buf
            }
            other => return Err(McapError::UnsupportedCompression(other.to_owned()).into()),
        };
        if out.len() != size {
            return Err(McapError::DecompressionError(format!(
                "chunk decompressed to {} bytes, its header says {size}",
                out.len()
            ))
            .into());
        }
        if verify_crc && header.uncompressed_crc != 0 {
            let calculated = crc32fast::hash(out);
            if calculated != header.uncompressed_crc {
                return Err(McapError::BadChunkCrc {
                    saved: header.uncompressed_crc,
                    calculated,
                }
                .into());
            }
        }
        Ok(out)
    }
}

/// Opcodes of the records exp-store parses.
pub(crate) mod op {
    pub(crate) const HEADER: u8 = 0x01;
    pub(crate) const FOOTER: u8 = 0x02;
    pub(crate) const SCHEMA: u8 = 0x03;
    pub(crate) const CHANNEL: u8 = 0x04;
    pub(crate) const MESSAGE: u8 = 0x05;
    pub(crate) const CHUNK: u8 = 0x06;
    pub(crate) const ATTACHMENT: u8 = 0x09;
    pub(crate) const METADATA: u8 = 0x0C;
    pub(crate) const DATA_END: u8 = 0x0F;
}

/// The raw records `(opcode, body)` of a buffer, every length checked against it.
///
/// `mcap::parse_record` panics on a malformed attachment record (it slices
/// `body[..len - 4]` unchecked; found by cargo fuzz), so readers here walk records with
/// this and hand `parse_record` only the opcodes they need, never an attachment.
pub(crate) struct RawRecords<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> RawRecords<'a> {
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }
}

impl<'a> Iterator for RawRecords<'a> {
    type Item = Result<(u8, &'a [u8]), McapError>;

    fn next(&mut self) -> Option<Self::Item> {
        let rest = &self.buf[self.pos..];
        if rest.is_empty() {
            return None;
        }
        if rest.len() < 9 {
            self.pos = self.buf.len();
            return Some(Err(McapError::UnexpectedEof));
        }
        let mut len = [0u8; 8];
        len.copy_from_slice(&rest[1..9]);
        let len = u64::from_le_bytes(len);
        let Some(end) = usize::try_from(len).ok().and_then(|l| l.checked_add(9)) else {
            self.pos = self.buf.len();
            return Some(Err(McapError::UnexpectedEof));
        };
        if end > rest.len() {
            self.pos = self.buf.len();
            return Some(Err(McapError::UnexpectedEof));
        }
        self.pos += end;
        Some(Ok((rest[0], &rest[9..end])))
    }
}

/// The schema, channel and message records inside a decompressed chunk (others skipped).
pub(crate) fn chunk_records(buf: &[u8]) -> impl Iterator<Item = Result<Record<'_>, McapError>> {
    RawRecords::new(buf).filter_map(|r| match r {
        Ok((opcode @ (op::SCHEMA | op::CHANNEL | op::MESSAGE), body)) => {
            Some(mcap::parse_record(opcode, body))
        }
        Ok(_) => None,
        Err(e) => Some(Err(e)),
    })
}

/// Parses the record at `at` if it has opcode `opcode` (never an attachment).
pub(crate) fn record_at(
    bytes: &[u8],
    at: usize,
    opcode: u8,
) -> Option<Result<Record<'_>, McapError>> {
    debug_assert_ne!(opcode, op::ATTACHMENT);
    let (found, body) = match RawRecords::new(bytes.get(at..)?).next()? {
        Ok(r) => r,
        Err(e) => return Some(Err(e)),
    };
    (found == opcode).then(|| mcap::parse_record(opcode, body))
}

/// Checks that the summary section `bytes[start..end]` holds no attachment record (which
/// belongs in the data section, and which the `mcap` summary reader would parse unsafely)
/// and that its records tile it exactly.
pub(crate) fn summary_is_safe(bytes: &[u8], start: usize, end: usize) -> bool {
    let Some(section) = bytes.get(start..end) else {
        return false;
    };
    RawRecords::new(section).all(|r| matches!(r, Ok((o, _)) if o != op::ATTACHMENT))
}

/// Calls `f` for every message of a file read linearly (schemas and channels linked as
/// they come, chunks decompressed through [`decompress_chunk`]). Stops at the first damaged
/// record and returns its error; `f`'s own errors are passed through as `Ok(Err(..))`.
pub(crate) fn for_each_linear_message<E>(
    bytes: &[u8],
    ignore_end_magic: bool,
    max_uncompressed: u64,
    mut f: impl FnMut(&Message<'_>) -> Result<(), E>,
) -> Result<Result<(), E>, ChunkError> {
    let mut channels = ChannelAccumulator::default();
    let mut decoder = ChunkDecoder::new();
    let mut handle = |rec: Record<'_>,
                      channels: &mut ChannelAccumulator<'static>|
     -> Result<Option<E>, McapError> {
        match rec {
            Record::Schema { header, data } => {
                channels.add_schema(header, Cow::Owned(data.into_owned()))?;
            }
            Record::Channel(c) => channels.add_channel(c)?,
            Record::Message { header, data } => {
                let channel: Arc<mcap::Channel<'static>> =
                    channels
                        .get(header.channel_id)
                        .ok_or(McapError::UnknownChannel(
                            header.sequence,
                            header.channel_id,
                        ))?;
                let m = Message {
                    channel,
                    sequence: header.sequence,
                    log_time: header.log_time,
                    publish_time: header.publish_time,
                    data,
                };
                if let Err(e) = f(&m) {
                    return Ok(Some(e));
                }
            }
            _ => {}
        }
        Ok(None)
    };
    let magic = mcap::MAGIC.len();
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(McapError::BadMagic.into());
    }
    if !ignore_end_magic && !bytes.ends_with(mcap::MAGIC) {
        return Err(McapError::BadMagic.into());
    }
    for rec in RawRecords::new(&bytes[magic..]) {
        let (opcode, body) = rec?;
        match opcode {
            op::FOOTER | op::DATA_END => break,
            op::CHUNK => {
                let Record::Chunk { header, data } = mcap::parse_record(op::CHUNK, body)? else {
                    continue;
                };
                let buf = decoder.decompress(&header, &data, max_uncompressed, true)?;
                for inner in chunk_records(buf) {
                    if let Some(e) = handle(inner?, &mut channels)? {
                        return Ok(Err(e));
                    }
                }
            }
            op::SCHEMA | op::CHANNEL | op::MESSAGE => {
                if let Some(e) = handle(mcap::parse_record(opcode, body)?, &mut channels)? {
                    return Ok(Err(e));
                }
            }
            _ => {}
        }
    }
    Ok(Ok(()))
}
