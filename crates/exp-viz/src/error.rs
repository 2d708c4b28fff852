//! The crate's error type.

use std::path::PathBuf;

/// Errors from drawing and writing pictures.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An SVG that could not be rendered.
    #[error("cannot render picture: {reason}")]
    Svg {
        /// The renderer's message.
        reason: String,
    },
    /// A file that could not be written.
    #[error("cannot write {path}")]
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
