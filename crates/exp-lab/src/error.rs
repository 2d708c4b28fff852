//! The crate's error type.

/// Errors from the simulated laboratory.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The simulator refused a setup.
    #[error(transparent)]
    Sim(#[from] exp_sim::Error),
    /// A behaviour failed.
    #[error(transparent)]
    Behave(#[from] exp_behave::Error),
    /// The planner could not be built or refused a pose.
    #[error(transparent)]
    Plan(#[from] exp_rrt::Error),
    /// Writing a log or library failed (boxed: the store's error is large).
    #[error(transparent)]
    Store(Box<exp_store::Error>),
    /// A picture could not be drawn or written.
    #[error(transparent)]
    Viz(#[from] exp_viz::Error),
    /// A library learned for another object.
    #[error("the library is for `{library}`, not for `{object}`")]
    WrongObject {
        /// The library's object.
        library: String,
        /// The object asked for.
        object: String,
    },
    /// A start or goal pose the object cannot take.
    #[error("{role} pose [{x:.3}, {y:.3}, {yaw:.3}] is not usable: {reason}")]
    BadPose {
        /// `start` or `goal`.
        role: &'static str,
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
        /// yaw, radians.
        yaw: f64,
        /// What is wrong.
        reason: String,
    },
    /// No collision-free place for the robot next to the object's start.
    #[error("no collision-free place for the robot next to the object at [{x:.3}, {y:.3}]")]
    NoRobotStart {
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
    },
    /// A map that does not parse.
    #[error(transparent)]
    Core(#[from] exp_core::Error),
    /// A benchmark results file that cannot be read, or two that cannot be compared.
    #[error("{reason}")]
    Results {
        /// What is wrong.
        reason: String,
    },
    /// A configuration value that cannot work.
    #[error("invalid configuration: {reason}")]
    Config {
        /// What is wrong.
        reason: String,
    },
}

impl From<exp_store::Error> for Error {
    fn from(e: exp_store::Error) -> Self {
        Self::Store(Box::new(e))
    }
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
