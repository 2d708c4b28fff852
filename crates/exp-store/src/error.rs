//! The crate's error type.
//!
//! Every error that concerns a file names it (`path`), and says what is wrong with a
//! structured field rather than a free-form catch-all, so callers can match on it and users
//! read a sentence that points at the problem.

use std::fmt;
use std::path::PathBuf;

/// Errors from reading and writing libraries and from importing logs.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The operating system refused a file operation.
    #[error("{path}: cannot {op}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What was being done (`read`, `create a temporary file`, `rename`, ...).
        op: &'static str,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The file does not start with the MCAP magic bytes.
    #[error("{path}: not an MCAP file ({size} bytes, no MCAP magic at the start)")]
    NotMcap {
        /// The file.
        path: PathBuf,
        /// Its size in bytes.
        size: u64,
    },
    /// The file starts like an MCAP file but its end is missing.
    #[error(
        "{path}: truncated MCAP file ({size} bytes; the footer and closing magic are missing, \
         the writer was probably interrupted)"
    )]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Its size in bytes.
        size: u64,
    },
    /// The MCAP reader rejected the file's structure.
    #[error("{path}: corrupt MCAP file while reading {part}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// Which part was being read (`summary`, `chunk 3`, `metadata`, ...).
        part: String,
        /// The MCAP crate's error.
        #[source]
        source: Box<mcap::McapError>,
    },
    /// A section's CRC-32 does not match its bytes: the file was damaged after writing.
    #[error(
        "{path}: corrupt file: {section} CRC mismatch (stored {saved:08x}, computed {calculated:08x})"
    )]
    BadCrc {
        /// The file.
        path: PathBuf,
        /// `data section` or `summary section`.
        section: &'static str,
        /// The CRC the file stores.
        saved: u32,
        /// The CRC of the bytes found.
        calculated: u32,
    },
    /// An index points outside the file or at the wrong kind of record.
    #[error("{path}: corrupt file: {index} points outside the file or at the wrong record")]
    BadIndex {
        /// The file.
        path: PathBuf,
        /// Which index (`chunk index 2`, `metadata index "exp-library"`).
        index: String,
    },
    /// A chunk claims to decompress to more bytes than a sane file holds.
    #[error("{path}: corrupt file: chunk {chunk} claims {size} uncompressed bytes (limit {limit})")]
    ChunkTooLarge {
        /// The file.
        path: PathBuf,
        /// The chunk's position in the index.
        chunk: usize,
        /// The size it claims.
        size: u64,
        /// The limit.
        limit: u64,
    },
    /// A valid MCAP file that has no summary section (libraries always have one).
    #[error("{path}: MCAP file has no summary section, so it was not written by exp-store")]
    NoSummary {
        /// The file.
        path: PathBuf,
    },
    /// A valid MCAP file that is not an experience library (a robot log, say).
    #[error(
        "{path}: not an experience library (profile {profile:?}, no `exp-library` metadata); \
         its topics: {}",
        TopicList(topics)
    )]
    NotALibrary {
        /// The file.
        path: PathBuf,
        /// The MCAP header profile.
        profile: String,
        /// The topics the file has, with their schema names.
        topics: Vec<TopicInfo>,
    },
    /// A library file in a format other than this crate's.
    #[error("{path}: library format is {found:?}, expected {expected:?}")]
    WrongFormat {
        /// The file.
        path: PathBuf,
        /// The format name the file declares.
        found: String,
        /// The format this reader reads.
        expected: &'static str,
    },
    /// A library written by a newer, incompatible version of the format.
    #[error(
        "{path}: library format version {found} is not supported (this reader reads {supported}); \
         upgrade exp-store"
    )]
    UnsupportedVersion {
        /// The file.
        path: PathBuf,
        /// The version the file declares.
        found: String,
        /// The versions this reader reads, for example `1.x`.
        supported: &'static str,
    },
    /// A required header field is missing or malformed.
    #[error("{path}: library metadata field `{field}` {problem}")]
    BadMetadata {
        /// The file.
        path: PathBuf,
        /// The field name.
        field: &'static str,
        /// What is wrong, for example `is missing` or `is not a number: "x"`.
        problem: String,
    },
    /// The experience channel or its schema is missing or not the expected one.
    #[error("{path}: experience channel: {problem}")]
    BadChannel {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// An experience record does not decode.
    #[error("{path}: experience record {index} does not decode")]
    BadRecord {
        /// The file.
        path: PathBuf,
        /// The record's position in the file.
        index: usize,
        /// The decoder's error.
        #[source]
        source: bincode::error::DecodeError,
    },
    /// An experience record decodes but its content is invalid.
    #[error("{path}: experience record {index} (id {id}) is invalid")]
    BadExperience {
        /// The file.
        path: PathBuf,
        /// The record's position in the file.
        index: usize,
        /// The experience id it declares.
        id: u32,
        /// What exp-core rejected.
        #[source]
        source: Box<exp_core::Error>,
    },
    /// An experience record whose stored derived covariance disagrees with its M2.
    #[error(
        "{path}: experience {id}: stored covariance disagrees with M2 / (count - 1) by {difference:e}"
    )]
    CovarianceMismatch {
        /// The file.
        path: PathBuf,
        /// The experience id.
        id: u32,
        /// The largest absolute difference.
        difference: f64,
    },
    /// The number of experience records differs from what the header says.
    #[error("{path}: header says {expected} experiences, found {found}")]
    CountMismatch {
        /// The file.
        path: PathBuf,
        /// Count in the metadata.
        expected: u64,
        /// Records found.
        found: u64,
    },
    /// The library as a whole is invalid (duplicate ids, bad footprints).
    #[error("{path}: invalid library")]
    InvalidLibrary {
        /// The file.
        path: PathBuf,
        /// What exp-core rejected.
        #[source]
        source: Box<exp_core::Error>,
    },
    /// Writing MCAP failed (the bytes go to memory first, so this is not an OS error).
    #[error("{path}: cannot write MCAP")]
    McapWrite {
        /// The file being written.
        path: PathBuf,
        /// The MCAP crate's error.
        #[source]
        source: Box<mcap::McapError>,
    },
    /// An experience could not be encoded (a value bincode cannot represent).
    #[error("cannot encode experience {id}")]
    Encode {
        /// The experience id.
        id: u32,
        /// The encoder's error.
        #[source]
        source: bincode::error::EncodeError,
    },

    // ---- log import -----------------------------------------------------------------
    /// A topic the import needs is not in the log.
    #[error(
        "{path}: no topic {topic:?} for the {role}; the file's topics: {}",
        TopicList(available)
    )]
    TopicNotFound {
        /// The log file.
        path: PathBuf,
        /// The topic asked for.
        topic: String,
        /// What it was to provide (`robot pose`, `object pose`, `command`).
        role: &'static str,
        /// The topics the file has.
        available: Vec<TopicInfo>,
    },
    /// A topic exists but carries a type the import cannot use for its role.
    #[error(
        "{path}: topic {topic:?} has type {schema:?} ({encoding}), which cannot be the {role} \
         (supported: {supported}); the file's topics: {}",
        TopicList(available)
    )]
    UnsupportedTopicType {
        /// The log file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// What it was to provide.
        role: &'static str,
        /// The schema name found (empty when the channel has no schema).
        schema: String,
        /// Schema and message encodings found, `schema encoding / message encoding`.
        encoding: String,
        /// The types accepted for the role.
        supported: &'static str,
        /// The topics the file has.
        available: Vec<TopicInfo>,
    },
    /// A message on a topic does not decode as its declared type.
    #[error("{path}: message on {topic:?} at log time {log_time_ns} ns does not decode")]
    BadMessage {
        /// The log file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The message's log time.
        log_time_ns: u64,
        /// What is wrong with it.
        #[source]
        source: MessageError,
    },
    /// A topic the import needs has too few messages to resample.
    #[error("{path}: topic {topic:?} has {count} messages; at least 2 are needed")]
    TooFewMessages {
        /// The log file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// How many it has.
        count: usize,
    },
    /// The pose topics do not overlap in time.
    #[error("{path}: the robot and object pose topics do not overlap in time")]
    NoOverlap {
        /// The log file.
        path: PathBuf,
    },
    /// An import option is out of range.
    #[error("import option `{name}` = {value} is invalid: {reason}")]
    BadOption {
        /// The option's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The valid range.
        reason: &'static str,
    },
    /// Experiences imported for one object cannot join a library of another.
    #[error("cannot add experiences of object {requested:?} to the library of {existing:?}")]
    ObjectMismatch {
        /// The existing library's object.
        existing: String,
        /// The object of the import.
        requested: String,
    },
    /// The smoother's linear solve failed (a numerical breakdown; should not happen for a
    /// positive smoothing weight).
    #[error("pose smoothing failed on a block of {samples} samples")]
    Smoothing {
        /// The block length.
        samples: usize,
    },
    /// A value passed to a log writer is not valid (a non-finite number).
    #[error("{path}: cannot log {what}")]
    BadLogValue {
        /// The log file.
        path: PathBuf,
        /// What was being logged.
        what: &'static str,
        /// The problem.
        #[source]
        source: Box<exp_core::Error>,
    },
    /// A channel id passed to [`crate::log::FoxgloveLogWriter::json_message`] that the
    /// writer did not create.
    #[error("{path}: unknown channel id {channel}")]
    UnknownChannel {
        /// The log file.
        path: PathBuf,
        /// The channel id.
        channel: u16,
    },
}

/// Problems decoding one logged message.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MessageError {
    /// The CDR payload ended early.
    #[error("CDR payload ends at byte {len}, needed {need} bytes at offset {at}")]
    CdrEof {
        /// Bytes needed.
        need: usize,
        /// Offset (from the start of the payload) where they were needed.
        at: usize,
        /// Payload length.
        len: usize,
    },
    /// The 4-byte encapsulation header names a representation this decoder does not read.
    #[error(
        "unsupported CDR encapsulation {0:02x?} (expected 00 00 or 00 01: plain CDR, big or little endian)"
    )]
    CdrEncapsulation([u8; 2]),
    /// A CDR string is not NUL-terminated UTF-8.
    #[error("malformed CDR string at offset {at}")]
    CdrString {
        /// Offset of the string's length prefix.
        at: usize,
    },
    /// A JSON message that does not parse into the expected shape.
    #[error("invalid JSON")]
    Json(#[from] serde_json::Error),
    /// A number that is NaN or infinite, or a zero quaternion.
    #[error("{field} is not usable: {value}")]
    BadNumber {
        /// Which field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
}

/// A topic of an MCAP file, for error messages and `exp inspect`.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
pub struct TopicInfo {
    /// The topic name.
    pub topic: String,
    /// The schema name (empty without a schema).
    pub schema: String,
    /// The message encoding.
    pub message_encoding: String,
}

impl fmt::Display for TopicInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.schema.is_empty() {
            write!(f, "{} ({})", self.topic, self.message_encoding)
        } else {
            write!(
                f,
                "{} ({}, {})",
                self.topic, self.schema, self.message_encoding
            )
        }
    }
}

struct TopicList<'a>(&'a [TopicInfo]);

impl fmt::Display for TopicList<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str("(none)");
        }
        for (i, t) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{t}")?;
        }
        Ok(())
    }
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

pub(crate) fn io_err(
    path: &std::path::Path,
    op: &'static str,
) -> impl FnOnce(std::io::Error) -> Error {
    let path = path.to_path_buf();
    move |source| Error::Io { path, op, source }
}
