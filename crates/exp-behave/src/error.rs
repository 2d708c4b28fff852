//! The crate's error type.

/// Errors from the behaviours.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The world (simulator or robot driver) reported a fault.
    #[error("the world failed")]
    World(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// A push whose line of motion does not meet the object's footprint.
    #[error("a push toward {direction_rad:.3} rad with offset {offset_m:.3} m misses the object")]
    PushMissesObject {
        /// Push direction in the object frame.
        direction_rad: f64,
        /// Lateral offset.
        offset_m: f64,
    },
    /// A configuration value that cannot work.
    #[error("invalid configuration: {reason}")]
    Config {
        /// What is wrong.
        reason: String,
    },
    /// A core-type error (a malformed sequence, pose or covariance).
    #[error(transparent)]
    Core(#[from] exp_core::Error),
}

impl Error {
    /// Wraps a world's error.
    pub fn world<E: std::error::Error + Send + Sync + 'static>(e: E) -> Self {
        Self::World(Box::new(e))
    }
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
