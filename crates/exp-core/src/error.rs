//! The crate's error type.

use std::path::PathBuf;

/// Errors from exp-core: invalid numbers at a boundary, malformed sequences and maps.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A number from outside was NaN or infinite.
    #[error("{what} is not a finite number ({value})")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A timestep that is not a positive finite number of seconds.
    #[error("timestep must be a positive finite number of seconds, got {dt_secs}")]
    BadTimestep {
        /// The offending timestep.
        dt_secs: f64,
    },
    /// A sequence with no samples.
    #[error("a push sequence needs at least one sample")]
    EmptySequence,
    /// Recorded series of different lengths.
    #[error(
        "recorded series differ in length: {robot} robot poses, {actions} actions, {object} object poses"
    )]
    LengthMismatch {
        /// Robot poses given.
        robot: usize,
        /// Actions given.
        actions: usize,
        /// Object poses given.
        object: usize,
    },
    /// Serialised poses named frames other than the ones expected.
    #[error("{field} is stored as `{found}`, expected `{expected}`")]
    FrameMismatch {
        /// Which field.
        field: &'static str,
        /// The frame name the data declares.
        found: String,
        /// The frame name this reader requires.
        expected: String,
    },
    /// A covariance matrix that is not symmetric positive semi-definite.
    #[error("covariance is not symmetric positive semi-definite: {reason}")]
    BadCovariance {
        /// What is wrong.
        reason: String,
    },
    /// A map or object description that is malformed.
    #[error("{what}: {reason}")]
    Invalid {
        /// The item at fault, for example `obstacle 3 (polygon)`.
        what: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A TOML document that does not parse.
    #[error("{path}: {source}")]
    Toml {
        /// The file (or `<string>`).
        path: PathBuf,
        /// The parser's message.
        #[source]
        source: toml::de::Error,
    },
    /// A file that cannot be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
