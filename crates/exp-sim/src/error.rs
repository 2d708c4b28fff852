//! The crate's error type.

use std::path::PathBuf;

/// Errors from exp-sim: unknown or malformed object files, bad configuration values and
/// bad arguments to the world.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// `--object NAME` that is neither a built-in object nor an existing file.
    #[error("unknown object `{name}`: not a built-in object ({builtins}) nor an existing file")]
    UnknownObject {
        /// The name or path as given.
        name: String,
        /// The built-in names, comma-separated.
        builtins: String,
    },
    /// An object file that cannot be read.
    #[error("cannot read object file {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// An object file that is not valid TOML or does not match the format.
    #[error("object `{object}` is not a valid object file")]
    Toml {
        /// The object's name or file.
        object: String,
        /// The parser's message.
        #[source]
        source: toml::de::Error,
    },
    /// An object description with a bad value.
    #[error("object `{object}`: {field}: {reason}")]
    InvalidObject {
        /// The object's name or file.
        object: String,
        /// The field at fault, for example `wheels[2].trail_m`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A simulator configuration value out of range.
    #[error("simulator config: {field}: {reason}")]
    InvalidConfig {
        /// The field at fault, for example `dt_secs`.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// An argument that is not a finite number (a pose, a force, a duration).
    #[error("{what} is not a finite number ({value})")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A duration that is negative.
    #[error("{what} must be a non-negative number of seconds, got {secs}")]
    NegativeDuration {
        /// Which duration.
        what: &'static str,
        /// The offending value.
        secs: f64,
    },
    /// The number of caster angles given does not match the object's swivel casters.
    #[error("object has {expected} swivel casters, got {got} angles")]
    CasterCount {
        /// Swivel casters on the object.
        expected: usize,
        /// Angles given.
        got: usize,
    },
    /// An error from exp-core (footprint or map validation).
    #[error(transparent)]
    Core(#[from] exp_core::Error),
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
