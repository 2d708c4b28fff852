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
    #[error("{path} is not valid TOML")]
    Toml {
        /// The file (or `<string>`).
        path: PathBuf,
        /// The parser's message.
        #[source]
        source: toml::de::Error,
    },
    /// A file that cannot be read.
    #[error("cannot read {path}")]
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

/// Displays an error followed by its [`source`](std::error::Error::source) chain,
/// `: `-separated, for a one-line message.
///
/// The workspace's errors follow the Rust API guidelines: a message never repeats its source,
/// which `source()` returns instead. Printing only `{e}` therefore drops the cause; print
/// `ErrorChain(&e)` (or use `anyhow`'s `{:#}`) for the whole story. A source whose text the
/// message so far already ends with (a third-party error that does both) is not repeated.
///
/// ```
/// use exp_core::{ErrorChain, Map};
/// let e = Map::load("/no/such/map.toml").unwrap_err();
/// assert_eq!(e.to_string(), "cannot read /no/such/map.toml");
/// let text = ErrorChain(&e).to_string();
/// assert!(text.starts_with("cannot read /no/such/map.toml: "), "{text}");
/// ```
#[derive(Clone, Copy)]
pub struct ErrorChain<'a>(pub &'a (dyn std::error::Error + 'a));

impl std::fmt::Display for ErrorChain<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut text = self.0.to_string();
        let mut source = self.0.source();
        while let Some(inner) = source {
            let next = inner.to_string();
            if !text.ends_with(&next) {
                text.push_str(": ");
                text.push_str(&next);
            }
            source = inner.source();
        }
        f.write_str(&text)
    }
}

impl std::fmt::Debug for ErrorChain<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(self, f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_message_does_not_repeat_its_source_and_the_chain_names_it_once() {
        let e = Error::Io {
            path: PathBuf::from("/x.toml"),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "gone"),
        };
        assert_eq!(e.to_string(), "cannot read /x.toml");
        assert_eq!(ErrorChain(&e).to_string(), "cannot read /x.toml: gone");
    }

    #[test]
    fn a_source_already_in_the_message_is_not_repeated() {
        #[derive(Debug)]
        struct Both(std::io::Error);
        impl std::fmt::Display for Both {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "outer: {}", self.0)
            }
        }
        impl std::error::Error for Both {
            fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
                Some(&self.0)
            }
        }
        let e = Both(std::io::Error::other("inner"));
        assert_eq!(ErrorChain(&e).to_string(), "outer: inner");
    }
}
