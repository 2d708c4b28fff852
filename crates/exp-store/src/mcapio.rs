//! Guarded reading of MCAP chunks and records.
//!
//! The `mcap` crate's chunk reader trusts the record lengths inside a decompressed chunk
//! (it reserves whatever a length field claims before checking the chunk CRC), so a damaged
//! file could make it attempt an allocation of exabytes. Here a chunk is decompressed into a
//! buffer bounded by its declared size (itself bounded), its CRC is checked, and only then
//! are its records parsed, with every length bounded by the buffer.

use std::borrow::Cow;
use std::sync::Arc;

use mcap::read::{ChannelAccumulator, LinearReader};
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

/// The records inside a decompressed chunk.
pub(crate) fn chunk_records(buf: &[u8]) -> LinearReader<'_> {
    // `sans_magic` bounds every record length by the buffer.
    LinearReader::sans_magic(buf)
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
    let reader = if ignore_end_magic {
        LinearReader::new_with_options(bytes, mcap::read::Options::IgnoreEndMagic.into())?
    } else {
        LinearReader::new(bytes)?
    };
    for rec in reader {
        match rec? {
            Record::Chunk { header, data } => {
                let buf = decoder.decompress(&header, &data, max_uncompressed, true)?;
                for inner in chunk_records(buf) {
                    if let Some(e) = handle(inner?, &mut channels)? {
                        return Ok(Err(e));
                    }
                }
            }
            other => {
                if let Some(e) = handle(other, &mut channels)? {
                    return Ok(Err(e));
                }
            }
        }
    }
    Ok(Ok(()))
}
