//! The experience-library file format (version 1.0): what is in the file and how it is read.
//!
//! A library is one MCAP file:
//!
//! - Header: profile [`PROFILE`], library `exp-store/<crate version>`.
//! - One Metadata record named [`METADATA_NAME`] with string values:
//!   `format` = [`FORMAT_NAME`], `version` = `"MAJOR.MINOR"` ([`FORMAT_VERSION`]),
//!   `object` (the object's name), `object_footprint` and `robot_footprint` (JSON of
//!   [`exp_core::Footprint`], metres in the body frame), `experience_count`, and the
//!   human-readable conventions `units`, `frames`, `pose_encoding`.
//! - One schema [`SCHEMA_NAME`] (encoding [`ENCODING`]) whose data is a text description of
//!   the record layout starting with its version, and one channel [`TOPIC`] (message
//!   encoding [`ENCODING`], channel metadata `schema_version`).
//! - One message per experience, in library order: `sequence` = the experience id,
//!   `log_time` = `publish_time` = its position in the file. The payload is the
//!   [`ExperienceRecord`] layout encoded with bincode 2 (serde, standard configuration:
//!   little-endian, varint lengths and integers, IEEE 754 floats as 8 raw bytes).
//! - Chunked (1 MiB uncompressed), zstd, with message indexes, chunk indexes, metadata
//!   index, statistics and summary offsets, and CRCs of every chunk, the data section and
//!   the summary section.
//!
//! Poses are stored as `[x, y, cos(theta), sin(theta)]` so that a round trip is bit-exact
//! (an angle re-derived from its rotation can differ in the last bit).
//!
//! Versioning: a reader of major version 1 reads every 1.x file. Minor versions only append
//! fields at the end of a record, so a reader skips trailing bytes of a *newer* minor
//! version and requires an exact fit for its own. An unknown major version is
//! [`Error::UnsupportedVersion`].

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

use exp_core::na::{Complex, Isometry2, Matrix3, Translation2, Unit, Vector3};
use exp_core::{
    Action, Experience, Footprint, Library, Object, Provenance, Robot, Sample, Se2, Sequence,
    Stationary, Welford,
};
use mcap::records::{self, MetadataIndex};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, TopicInfo};
use crate::mcapio;

/// The MCAP header profile of a library file.
pub const PROFILE: &str = "exp-library";
/// The format name written in the metadata (`format`).
pub const FORMAT_NAME: &str = "exp-library";
/// The name of the metadata record that describes the library.
pub const METADATA_NAME: &str = "exp-library";
/// Major version of the format this crate writes and reads.
pub const VERSION_MAJOR: u32 = 1;
/// Minor version of the format this crate writes.
pub const VERSION_MINOR: u32 = 0;
/// `"MAJOR.MINOR"`.
pub const FORMAT_VERSION: &str = "1.0";
/// The versions this reader reads, for error messages.
pub const SUPPORTED_VERSIONS: &str = "1.x";
/// The channel carrying one message per experience.
pub const TOPIC: &str = "/experiences";
/// The schema name of an experience record.
pub const SCHEMA_NAME: &str = "exp.Experience";
/// Schema and message encoding of experience records.
pub const ENCODING: &str = "exp-bincode2";

const UNITS: &str = "length m; angle rad, normalised to (-pi, pi]; time s (dt_secs), \
log times ns; linear velocity m/s; angular velocity rad/s; covariance m^2, m rad, rad^2";
const FRAMES: &str = "sample.robot_in_object = object_from_robot: the robot's pose in the \
object's current body frame phi_O; sample.action: the command (vx, vy, vtheta) in the robot's \
frame; sample.object_in_stationary = stationary_from_object: the object's pose in phi_S, its \
last rest pose before the push; outcome (count, mean, M2, covariance) = stationary_from_object, \
mean and covariance over (x, y, theta) with angle differences wrapped";
const POSE_ENCODING: &str = "[x, y, cos(theta), sin(theta)]";
const SCHEMA_TEXT: &str = "exp.Experience 1.0\n\
encoding: bincode 2 standard configuration (serde), little-endian, varint integers and lengths\n\
struct ExperienceRecord {\n\
  id: u32,\n\
  robot_frame: string = \"object_from_robot\",\n\
  object_frame: string = \"stationary_from_object\",\n\
  dt_secs: f64,\n\
  samples: [ { robot_in_object: [f64; 4], action: [f64; 3], object_in_stationary: [f64; 4] } ],\n\
  outcome_frame: string = \"stationary_from_object\",\n\
  count: u64,\n\
  mean: [f64; 3],            // x, y, theta\n\
  m2: [[f64; 3]; 3],         // sum of outer products of deviations, row-major\n\
  covariance: [[f64; 3]; 3], // derived: m2 / (count - 1), zero for count < 2\n\
  provenance: enum { SelfExploration { seed: u64, world: string } = 0,\n\
                     Log { file: string, start_ns: u64, end_ns: u64 } = 1,\n\
                     Manual { note: string } = 2 },\n\
}\n\
poses: [x, y, cos(theta), sin(theta)]\n";

const ROBOT_FRAME: &str = "object_from_robot";
const OBJECT_FRAME: &str = "stationary_from_object";
/// Records larger than this are corrupt (a 64 MiB push would be hours of samples).
const RECORD_LIMIT: usize = 64 << 20;
const CHUNK_SIZE: u64 = 1 << 20;
/// Chunks of a library never decompress to more than this (records are at most
/// [`RECORD_LIMIT`]); a larger claim is damage.
const MAX_CHUNK_BYTES: u64 = 4 * RECORD_LIMIT as u64;
const FOOTER_RECORD_LEN: usize = 1 + 8 + 8 + 8 + 4;
const DATA_END_RECORD_LEN: usize = 1 + 8 + 4;

fn bincode_config() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<RECORD_LIMIT>()
}

/// One experience as stored (format 1.0). Public so that the layout is documented in one
/// place; use [`crate::load_library`] and [`crate::save_library`] rather than this.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExperienceRecord {
    /// Experience id.
    pub id: u32,
    /// Frame name of `samples[].robot_in_object`: `object_from_robot`.
    pub robot_frame: String,
    /// Frame name of `samples[].object_in_stationary`: `stationary_from_object`.
    pub object_frame: String,
    /// Timestep, seconds.
    pub dt_secs: f64,
    /// The samples.
    pub samples: Vec<SampleRecord>,
    /// Frame name of the outcome statistics: `stationary_from_object`.
    pub outcome_frame: String,
    /// Welford count.
    pub count: u64,
    /// Welford mean `(x, y, theta)`.
    pub mean: [f64; 3],
    /// Welford M2, row-major.
    pub m2: [[f64; 3]; 3],
    /// Derived covariance `M2 / (count - 1)`, row-major (redundant, checked on read).
    pub covariance: [[f64; 3]; 3],
    /// Where the experience came from.
    pub provenance: ProvenanceRecord,
}

/// One stored sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SampleRecord {
    /// `[x, y, cos, sin]` of "object from robot".
    pub robot_in_object: [f64; 4],
    /// `[vx, vy, vtheta]`.
    pub action: [f64; 3],
    /// `[x, y, cos, sin]` of "stationary from object".
    pub object_in_stationary: [f64; 4],
}

/// Stored provenance (externally tagged, so bincode can encode it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ProvenanceRecord {
    /// Learned by self-exploration.
    SelfExploration {
        /// The exploration seed.
        seed: u64,
        /// The world.
        world: String,
    },
    /// Imported from a log.
    Log {
        /// The log file name.
        file: String,
        /// Push start, log clock, ns.
        start_ns: u64,
        /// Push end, log clock, ns.
        end_ns: u64,
    },
    /// Written by hand or a tool.
    Manual {
        /// Free text.
        note: String,
    },
}

/// What a library file says about itself, beyond the [`Library`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FileInfo {
    /// Format name (`exp-library`).
    pub format: String,
    /// Format version, `MAJOR.MINOR`.
    pub version: String,
    /// The MCAP header's library field (the writer).
    pub writer: String,
    /// File size in bytes.
    pub size_bytes: u64,
    /// Number of chunks.
    pub chunks: usize,
    /// Chunk compressions used (`zstd`, or `none`), sorted.
    pub compressions: Vec<String>,
    /// Unit conventions, as stored.
    pub units: String,
    /// Frame conventions, as stored.
    pub frames: String,
}

fn pose_to_record<A, B>(p: &Se2<A, B>) -> [f64; 4] {
    let iso = p.isometry();
    [
        iso.translation.x,
        iso.translation.y,
        iso.rotation.re,
        iso.rotation.im,
    ]
}

fn pose_from_record<A, B>(v: [f64; 4], what: &'static str) -> exp_core::Result<Se2<A, B>> {
    for x in v {
        if !x.is_finite() {
            return Err(exp_core::Error::NonFinite { what, value: x });
        }
    }
    let norm = v[2].hypot(v[3]);
    if (norm - 1.0).abs() > 1e-9 {
        return Err(exp_core::Error::Invalid {
            what: what.to_owned(),
            reason: format!(
                "rotation (cos, sin) = ({}, {}) is not a unit vector",
                v[2], v[3]
            ),
        });
    }
    let rot = Unit::new_unchecked(Complex::new(v[2], v[3]));
    Ok(Se2::from_isometry(Isometry2::from_parts(
        Translation2::new(v[0], v[1]),
        rot,
    )))
}

fn mat_to_rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

fn rows_to_mat(r: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    )
}

impl ExperienceRecord {
    /// The stored form of an experience.
    #[must_use]
    pub fn from_experience(e: &Experience) -> Self {
        let samples = e
            .sequence
            .samples()
            .iter()
            .map(|s| SampleRecord {
                robot_in_object: pose_to_record(&s.robot_in_object),
                action: s.action.to_array(),
                object_in_stationary: pose_to_record(&s.object_in_stationary),
            })
            .collect();
        let m = e.outcome.mean();
        Self {
            id: e.id,
            robot_frame: ROBOT_FRAME.to_owned(),
            object_frame: OBJECT_FRAME.to_owned(),
            dt_secs: e.sequence.dt_secs(),
            samples,
            outcome_frame: OBJECT_FRAME.to_owned(),
            count: e.outcome.count(),
            mean: [m.x, m.y, m.z],
            m2: mat_to_rows(&e.outcome.m2()),
            covariance: mat_to_rows(&e.outcome.covariance()),
            provenance: match &e.provenance {
                Provenance::SelfExploration { seed, world } => ProvenanceRecord::SelfExploration {
                    seed: *seed,
                    world: world.clone(),
                },
                Provenance::Log {
                    file,
                    start_ns,
                    end_ns,
                } => ProvenanceRecord::Log {
                    file: file.clone(),
                    start_ns: *start_ns,
                    end_ns: *end_ns,
                },
                Provenance::Manual { note } => ProvenanceRecord::Manual { note: note.clone() },
            },
        }
    }

    /// The experience, with frame names, poses, the action and the Welford state checked.
    pub fn to_experience(&self) -> exp_core::Result<Experience> {
        debug_assert_eq!(Se2::<Object, Robot>::frame_name(), ROBOT_FRAME);
        debug_assert_eq!(Se2::<Stationary, Object>::frame_name(), OBJECT_FRAME);
        for (field, found) in [
            ("robot_in_object", &self.robot_frame),
            ("object_in_stationary", &self.object_frame),
            ("outcome", &self.outcome_frame),
        ] {
            let expected = if field == "robot_in_object" {
                ROBOT_FRAME
            } else {
                OBJECT_FRAME
            };
            if found != expected {
                return Err(exp_core::Error::FrameMismatch {
                    field,
                    found: found.clone(),
                    expected: expected.to_owned(),
                });
            }
        }
        let mut samples = Vec::with_capacity(self.samples.len());
        for s in &self.samples {
            samples.push(Sample {
                robot_in_object: pose_from_record(s.robot_in_object, "robot_in_object")?,
                action: Action::new(s.action[0], s.action[1], s.action[2])?,
                object_in_stationary: pose_from_record(
                    s.object_in_stationary,
                    "object_in_stationary",
                )?,
            });
        }
        let sequence = Sequence::new(self.dt_secs, samples)?;
        let outcome = Welford::from_parts(
            self.count,
            Vector3::new(self.mean[0], self.mean[1], self.mean[2]),
            rows_to_mat(&self.m2),
        )?;
        let provenance = match &self.provenance {
            ProvenanceRecord::SelfExploration { seed, world } => Provenance::SelfExploration {
                seed: *seed,
                world: world.clone(),
            },
            ProvenanceRecord::Log {
                file,
                start_ns,
                end_ns,
            } => Provenance::Log {
                file: file.clone(),
                start_ns: *start_ns,
                end_ns: *end_ns,
            },
            ProvenanceRecord::Manual { note } => Provenance::Manual { note: note.clone() },
        };
        Ok(Experience {
            id: self.id,
            sequence,
            outcome,
            provenance,
        })
    }
}

/// Encodes a library into the bytes of a library file. Deterministic: the same library
/// gives the same bytes.
pub fn encode_library(path: &Path, lib: &Library) -> Result<Vec<u8>> {
    lib.validate().map_err(|source| Error::InvalidLibrary {
        path: path.to_path_buf(),
        source: Box::new(source),
    })?;
    let mcap_err = |source| Error::McapWrite {
        path: path.to_path_buf(),
        source: Box::new(source),
    };
    let options = mcap::WriteOptions::new()
        .profile(PROFILE)
        .library(concat!("exp-store/", env!("CARGO_PKG_VERSION")))
        .compression(Some(mcap::Compression::Zstd))
        // One thread: the same bytes whatever the machine, and no thread pool to start.
        .compression_threads(0)
        .chunk_size(Some(CHUNK_SIZE));
    let mut w = options.create(Cursor::new(Vec::new())).map_err(mcap_err)?;

    let json = |f: &Footprint| serde_json::to_string(f).unwrap_or_default();
    let meta: BTreeMap<String, String> = [
        ("format", FORMAT_NAME.to_owned()),
        ("version", FORMAT_VERSION.to_owned()),
        ("object", lib.object.clone()),
        ("object_footprint", json(&lib.object_footprint)),
        ("robot_footprint", json(&lib.robot_footprint)),
        ("experience_count", lib.experiences.len().to_string()),
        ("units", UNITS.to_owned()),
        ("frames", FRAMES.to_owned()),
        ("pose_encoding", POSE_ENCODING.to_owned()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_owned(), v))
    .collect();
    w.write_metadata(&records::Metadata {
        name: METADATA_NAME.to_owned(),
        metadata: meta,
    })
    .map_err(mcap_err)?;

    let schema = w
        .add_schema(SCHEMA_NAME, ENCODING, SCHEMA_TEXT.as_bytes())
        .map_err(mcap_err)?;
    let channel_meta: BTreeMap<String, String> =
        [("schema_version".to_owned(), FORMAT_VERSION.to_owned())].into();
    let channel = w
        .add_channel(schema, TOPIC, ENCODING, &channel_meta)
        .map_err(mcap_err)?;
    for (i, e) in lib.experiences.iter().enumerate() {
        let rec = ExperienceRecord::from_experience(e);
        let bytes = bincode::serde::encode_to_vec(&rec, bincode_config())
            .map_err(|source| Error::Encode { id: e.id, source })?;
        w.write_to_known_channel(
            &records::MessageHeader {
                channel_id: channel,
                sequence: e.id,
                log_time: i as u64,
                publish_time: i as u64,
            },
            &bytes,
        )
        .map_err(mcap_err)?;
    }
    w.finish().map_err(mcap_err)?;
    Ok(w.into_inner().into_inner())
}

/// Options of [`decode_library_with`]; the defaults are what [`crate::load_library`] uses.
#[derive(Debug, Clone, Copy)]
pub struct DecodeOptions {
    /// Check the CRC-32 of the data section, the summary section and every chunk. Turned
    /// off only by the fuzz tests, to reach the parsers behind the checksums.
    pub verify_crcs: bool,
}

impl Default for DecodeOptions {
    fn default() -> Self {
        Self { verify_crcs: true }
    }
}

/// Decodes the bytes of a library file; `path` names it in errors.
pub fn decode_library(path: &Path, bytes: &[u8]) -> Result<(Library, FileInfo)> {
    decode_library_with(path, bytes, DecodeOptions::default())
}

fn read_u32(b: &[u8], at: usize) -> u32 {
    let mut a = [0u8; 4];
    a.copy_from_slice(&b[at..at + 4]);
    u32::from_le_bytes(a)
}

fn read_u64(b: &[u8], at: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(a)
}

/// Bounds of the record an index points at, checked against the file.
fn checked_range(offset: u64, length: u64, limit: usize) -> Option<(usize, usize)> {
    let start = usize::try_from(offset).ok()?;
    let end = start.checked_add(usize::try_from(length).ok()?)?;
    (end <= limit).then_some((start, end))
}

/// [`decode_library`] with options.
#[allow(clippy::too_many_lines)] // one linear sequence of checks, each with its error
pub fn decode_library_with(
    path: &Path,
    bytes: &[u8],
    opts: DecodeOptions,
) -> Result<(Library, FileInfo)> {
    let p = || path.to_path_buf();
    let size = bytes.len() as u64;
    let magic = mcap::MAGIC;
    if !bytes.starts_with(magic) {
        return Err(Error::NotMcap { path: p(), size });
    }
    let min_len = 2 * magic.len() + FOOTER_RECORD_LEN;
    if bytes.len() < min_len || !bytes.ends_with(magic) {
        return Err(Error::Truncated { path: p(), size });
    }
    let footer_at = bytes.len() - magic.len() - FOOTER_RECORD_LEN;
    if bytes[footer_at] != 0x02 || read_u64(bytes, footer_at + 1) != 20 {
        return Err(Error::Truncated { path: p(), size });
    }
    let summary_start = read_u64(bytes, footer_at + 9);
    let summary_crc = read_u32(bytes, footer_at + 25);
    if summary_start == 0 {
        return Err(Error::NoSummary { path: p() });
    }
    let summary_start = match usize::try_from(summary_start) {
        Ok(s) if s >= magic.len() + DATA_END_RECORD_LEN && s <= footer_at => s,
        _ => {
            return Err(Error::BadIndex {
                path: p(),
                index: "footer summary_start".into(),
            });
        }
    };
    if opts.verify_crcs {
        let data_end = summary_start - DATA_END_RECORD_LEN;
        if bytes[data_end] != 0x0F || read_u64(bytes, data_end + 1) != 4 {
            return Err(Error::BadIndex {
                path: p(),
                index: "data end record".into(),
            });
        }
        let saved = read_u32(bytes, data_end + 9);
        if saved != 0 {
            let calculated = crc32fast::hash(&bytes[..data_end]);
            if calculated != saved {
                return Err(Error::BadCrc {
                    path: p(),
                    section: "data section",
                    saved,
                    calculated,
                });
            }
        }
        if summary_crc != 0 {
            let calculated = crc32fast::hash(&bytes[summary_start..footer_at + 25]);
            if calculated != summary_crc {
                return Err(Error::BadCrc {
                    path: p(),
                    section: "summary section",
                    saved: summary_crc,
                    calculated,
                });
            }
        }
    }

    let mcap_err = |part: &str| {
        let part = part.to_owned();
        move |source| Error::Mcap {
            path: path.to_path_buf(),
            part,
            source: Box::new(source),
        }
    };
    let header = match mcapio::record_at(bytes, magic.len(), mcapio::op::HEADER) {
        Some(Ok(records::Record::Header(h))) => h,
        Some(Err(e)) => return Err(mcap_err("header")(e)),
        _ => {
            return Err(Error::BadIndex {
                path: p(),
                index: "header record".into(),
            });
        }
    };
    if !mcapio::summary_is_safe(bytes, summary_start, footer_at) {
        return Err(Error::BadIndex {
            path: p(),
            index: "summary section".into(),
        });
    }
    let summary = mcap::Summary::read(bytes)
        .map_err(mcap_err("summary"))?
        .ok_or_else(|| Error::NoSummary { path: p() })?;

    let topics = || summary_topics(&summary);
    let meta_index: &MetadataIndex = summary
        .metadata_indexes
        .iter()
        .find(|m| m.name == METADATA_NAME)
        .ok_or_else(|| Error::NotALibrary {
            path: p(),
            profile: header.profile.clone(),
            topics: topics(),
        })?;
    let bad_meta_index = || Error::BadIndex {
        path: p(),
        index: format!("metadata index {METADATA_NAME:?}"),
    };
    checked_range(meta_index.offset, meta_index.length, summary_start)
        .ok_or_else(bad_meta_index)?;
    let offset = usize::try_from(meta_index.offset).map_err(|_| bad_meta_index())?;
    let meta = match mcapio::record_at(&bytes[..summary_start], offset, mcapio::op::METADATA) {
        Some(Ok(records::Record::Metadata(m))) => m,
        Some(Err(e)) => return Err(mcap_err("metadata")(e)),
        _ => return Err(bad_meta_index()),
    };
    if meta.name != METADATA_NAME {
        return Err(bad_meta_index());
    }
    let field = |field: &'static str| -> Result<&str> {
        meta.metadata
            .get(field)
            .map(String::as_str)
            .ok_or_else(|| Error::BadMetadata {
                path: p(),
                field,
                problem: "is missing".into(),
            })
    };
    let format = field("format")?;
    if format != FORMAT_NAME {
        return Err(Error::WrongFormat {
            path: p(),
            found: format.to_owned(),
            expected: FORMAT_NAME,
        });
    }
    let version = field("version")?;
    let (major, minor) = parse_version(version).ok_or_else(|| Error::BadMetadata {
        path: p(),
        field: "version",
        problem: format!("is not MAJOR.MINOR: {version:?}"),
    })?;
    if major != VERSION_MAJOR {
        return Err(Error::UnsupportedVersion {
            path: p(),
            found: version.to_owned(),
            supported: SUPPORTED_VERSIONS,
        });
    }
    let object = field("object")?.to_owned();
    let footprint = |name: &'static str| -> Result<Footprint> {
        let text = field(name)?;
        let fp: Footprint = serde_json::from_str(text).map_err(|e| Error::BadMetadata {
            path: p(),
            field: name,
            problem: format!("is not a footprint: {e}"),
        })?;
        fp.validate(name).map_err(|e| Error::BadMetadata {
            path: p(),
            field: name,
            problem: e.to_string(),
        })?;
        Ok(fp)
    };
    let object_footprint = footprint("object_footprint")?;
    let robot_footprint = footprint("robot_footprint")?;
    let count_text = field("experience_count")?;
    let expected_count: u64 = count_text.parse().map_err(|_| Error::BadMetadata {
        path: p(),
        field: "experience_count",
        problem: format!("is not a count: {count_text:?}"),
    })?;

    let channel = summary
        .channels
        .values()
        .find(|c| c.topic == TOPIC)
        .ok_or_else(|| Error::BadChannel {
            path: p(),
            problem: format!("no channel {TOPIC:?}"),
        })?;
    let schema_ok = channel
        .schema
        .as_ref()
        .is_some_and(|s| s.name == SCHEMA_NAME && s.encoding == ENCODING);
    if !schema_ok || channel.message_encoding != ENCODING {
        return Err(Error::BadChannel {
            path: p(),
            problem: format!(
                "{TOPIC:?} has schema {:?} and encoding {:?}, expected {SCHEMA_NAME:?} and {ENCODING:?}",
                channel.schema.as_ref().map_or("", |s| s.name.as_str()),
                channel.message_encoding
            ),
        });
    }
    let channel_id = channel.id;
    // The record layout is fixed by the minor version: exact fit for ours and older ones,
    // trailing (appended) fields skipped for newer ones.
    let allow_trailing = minor > VERSION_MINOR;

    let mut chunk_indexes: Vec<&records::ChunkIndex> = summary.chunk_indexes.iter().collect();
    chunk_indexes.sort_by_key(|c| c.chunk_start_offset);
    let capacity = usize::try_from(expected_count.min(1 << 20)).unwrap_or(0);
    let mut experiences = Vec::with_capacity(capacity);
    let mut compressions = Vec::new();
    let mut decoder = mcapio::ChunkDecoder::new();
    for (ci, index) in chunk_indexes.iter().enumerate() {
        let chunk_err = |e: mcapio::ChunkError| e.into_error(path, ci, MAX_CHUNK_BYTES);
        let (chunk, data) =
            mcapio::indexed_chunk(bytes, index, summary_start).map_err(chunk_err)?;
        compressions.push(if chunk.compression.is_empty() {
            "none".to_owned()
        } else {
            chunk.compression.clone()
        });
        let buf = decoder
            .decompress(&chunk, data, MAX_CHUNK_BYTES, opts.verify_crcs)
            .map_err(chunk_err)?;
        for rec in mcapio::chunk_records(buf) {
            let rec = rec.map_err(|e| chunk_err(e.into()))?;
            let records::Record::Message { header, data } = rec else {
                continue;
            };
            if header.channel_id != channel_id {
                continue;
            }
            let index = experiences.len();
            let (rec, used): (ExperienceRecord, usize) =
                bincode::serde::decode_from_slice(&data, bincode_config()).map_err(|source| {
                    Error::BadRecord {
                        path: p(),
                        index,
                        source,
                    }
                })?;
            if used != data.len() && !allow_trailing {
                return Err(Error::BadRecord {
                    path: p(),
                    index,
                    source: bincode::error::DecodeError::OtherString(format!(
                        "{} bytes left over after the record",
                        data.len() - used
                    )),
                });
            }
            let e = rec.to_experience().map_err(|source| Error::BadExperience {
                path: p(),
                index,
                id: rec.id,
                source: Box::new(source),
            })?;
            let stored = rows_to_mat(&rec.covariance);
            let derived = e.outcome.covariance();
            let difference = (stored - derived).abs().max();
            let scale = derived.abs().max().max(1e-300);
            if difference.is_nan() || (difference > 1e-9 * scale && difference != 0.0) {
                return Err(Error::CovarianceMismatch {
                    path: p(),
                    id: e.id,
                    difference,
                });
            }
            experiences.push(e);
        }
    }
    if experiences.len() as u64 != expected_count {
        return Err(Error::CountMismatch {
            path: p(),
            expected: expected_count,
            found: experiences.len() as u64,
        });
    }
    compressions.sort();
    compressions.dedup();
    let lib = Library {
        object,
        object_footprint,
        robot_footprint,
        experiences,
    };
    lib.validate().map_err(|source| Error::InvalidLibrary {
        path: p(),
        source: Box::new(source),
    })?;
    let info = FileInfo {
        format: format.to_owned(),
        version: version.to_owned(),
        writer: header.library.clone(),
        size_bytes: size,
        chunks: chunk_indexes.len(),
        compressions,
        units: meta.metadata.get("units").cloned().unwrap_or_default(),
        frames: meta.metadata.get("frames").cloned().unwrap_or_default(),
    };
    Ok((lib, info))
}

fn parse_version(v: &str) -> Option<(u32, u32)> {
    let (a, b) = v.split_once('.')?;
    Some((a.parse().ok()?, b.parse().ok()?))
}

/// The topics of an MCAP file's summary, sorted (for error messages and tools).
#[must_use]
pub fn summary_topics(summary: &mcap::Summary) -> Vec<TopicInfo> {
    let mut t: Vec<TopicInfo> = summary
        .channels
        .values()
        .map(|c| TopicInfo {
            topic: c.topic.clone(),
            schema: c
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default(),
            message_encoding: c.message_encoding.clone(),
        })
        .collect();
    t.sort();
    t
}
