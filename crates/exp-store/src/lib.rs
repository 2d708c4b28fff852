//! # exp-store
//!
//! The robot's experience library on disk, and the conversion of recorded robot logs into
//! libraries.
//!
//! - [`save_library`] / [`load_library`]: one MCAP file per object library (chunked, zstd,
//!   indexed, with a summary), written crash-safely and read with one indexed pass. Bad
//!   files get an [`Error`] that names the file and the problem. The layout is documented
//!   in [`format`](mod@format); stock MCAP tools (the official Python `mcap` reader, the `mcap` CLI)
//!   read every record.
//! - [`import_log`]: a ROS 2 bag (rosbag2 MCAP, CDR) or a Foxglove JSON MCAP log of a
//!   person or a simulator pushing an object becomes a library: poses resampled to a fixed
//!   timestep and smoothed, the log cut into pushes (rest, moving, rest), repeats of the
//!   same push merged into one experience with Welford statistics.
//! - [`log::FoxgloveLogWriter`]: writes a run in the Foxglove JSON layout that
//!   [`import_log`] reads back (and Foxglove opens); [`foxglove`] has the JSON Schemas.
//!
//! Performance, measured with `cargo bench -p exp-store --bench store` (criterion medians,
//! shared 2-core machine): opening a library of 10,000 experiences of 40 samples (35 MB)
//! takes about 120 ms, linear in size (11 ms for 1,000, 33 ms for 3,000); importing a
//! generated 315 MB ROS 2 bag runs at about 120 MiB/s on one core.
//!
//! ```
//! use exp_core::{Action, Experience, Footprint, Global, Library, Object, Provenance, Robot,
//!                Se2, Sequence, Welford};
//!
//! let robot: Vec<Se2<Global, Robot>> =
//!     (0..3).map(|k| Se2::new_unchecked(-0.6 + 0.1 * k as f64, 0.0, 0.0)).collect();
//! let object: Vec<Se2<Global, Object>> =
//!     (0..3).map(|k| Se2::new_unchecked(0.1 * k as f64, 0.0, 0.0)).collect();
//! let sequence = Sequence::record(0.1, &robot, &[Action::new(1.0, 0.0, 0.0)?; 3], &object)?;
//! let mut outcome = Welford::new();
//! outcome.push(&sequence.final_object_in_stationary());
//!
//! let mut lib = Library::new("chair", Footprint::rectangle(0.5, 0.5)?, Footprint::circle(0.25)?);
//! lib.experiences.push(Experience {
//!     id: 0, sequence, outcome,
//!     provenance: Provenance::Manual { note: "doc example".into() },
//! });
//!
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("chair.mcap");
//! exp_store::save_library(&path, &lib)?;
//! assert_eq!(exp_store::load_library(&path)?, lib);
//!
//! // Anything else is a clear error that names the file.
//! std::fs::write(&path, b"not a library")?;
//! let err = exp_store::load_library(&path).unwrap_err();
//! assert!(err.to_string().contains("chair.mcap: not an MCAP file"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

// Errors carry the file, the topic and the file's topic list so that the message is useful;
// they are returned on cold paths next to file I/O, where a 170-byte `Result` costs nothing.
#![allow(clippy::result_large_err)]

mod atomic;
mod error;
pub mod format;
pub mod foxglove;
mod import;
pub mod log;
mod mcapio;
pub mod ros2;
mod smooth;

use std::path::Path;

use exp_core::Library;

pub use error::{Error, MessageError, Result, TopicInfo};
pub use format::FileInfo;
pub use import::{
    ImportOptions, ImportReport, Imported, PushReport, SkippedPush, TopicReport, import_log,
    import_log_into,
};

/// Reads a library file: one read of the file, then the summary, the metadata record and
/// the chunks through their indexes, with every CRC checked.
pub fn load_library(path: &Path) -> Result<Library> {
    load_library_with_info(path).map(|(lib, _)| lib)
}

/// [`load_library`], also returning what the file says about itself (format version,
/// writer, chunks, conventions).
pub fn load_library_with_info(path: &Path) -> Result<(Library, FileInfo)> {
    let bytes = std::fs::read(path).map_err(error::io_err(path, "read"))?;
    format::decode_library(path, &bytes)
}

/// Writes a library file crash-safely: the bytes go to a temporary file in the same
/// directory, which is fsynced and atomically renamed over `path`, and the directory is
/// fsynced. At any crash point `path` holds the old library or the new one. The output is
/// deterministic: the same library gives the same bytes.
pub fn save_library(path: &Path, lib: &Library) -> Result<()> {
    let bytes = format::encode_library(path, lib)?;
    atomic::write_atomic(path, &bytes, &mut atomic::NoFaults)
}

#[cfg(test)]
mod crash_tests;
