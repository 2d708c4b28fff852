//! The crate's error types: building a planner ([`Error`]), a generic search that ended
//! without reaching its goal ([`SearchFailure`]), and an Exp-RRT plan that could not be made
//! ([`PlanError`]).

use std::time::Duration;

use exp_core::{Global, Object, Se2};

/// Errors building a planner from a library, a map and a configuration.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A configuration value that is out of range.
    #[error("invalid planner configuration: {field} {reason}")]
    InvalidConfig {
        /// The field, for example `goal_tolerance_m`.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The library or map failed its own validation.
    #[error("invalid input")]
    Core(#[from] exp_core::Error),
    /// Every experience of the library was left out (or the library is empty).
    #[error(
        "no usable experience: the library has {total} experiences and {filtered} exceed the variance filter"
    )]
    NoUsableExperience {
        /// Experiences in the library.
        total: usize,
        /// Experiences left out by the variance filter.
        filtered: usize,
    },
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Why a generic [`Rrt`](crate::rrt::Rrt) search ended without reaching its goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SearchFailure {
    /// The start state is not valid.
    #[error("the start state is not valid")]
    InvalidStart,
    /// The goal state is not valid.
    #[error("the goal state is not valid")]
    InvalidGoal,
    /// The tree reached its node limit.
    #[error("the tree reached its limit of {nodes} nodes")]
    NodeLimit {
        /// Nodes in the tree.
        nodes: usize,
    },
    /// The search ran its maximum number of iterations (samples drawn).
    #[error("the search ran {iterations} iterations without reaching the goal ({nodes} nodes)")]
    IterationLimit {
        /// Iterations run.
        iterations: u64,
        /// Nodes in the tree: few against many iterations means that nearly every
        /// extension tried was rejected (a start hemmed in by the furniture).
        nodes: usize,
    },
    /// The deadline passed.
    #[error("the deadline passed after {elapsed:?} ({nodes} nodes)")]
    Deadline {
        /// Time spent.
        elapsed: Duration,
        /// Nodes in the tree.
        nodes: usize,
    },
    /// The extender reported that no node can be extended any more (every edge tried).
    #[error("the tree cannot grow any further ({nodes} nodes, every extension tried)")]
    Exhausted {
        /// Nodes in the tree.
        nodes: usize,
    },
}

/// Which pose of a planning problem is at fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum PoseRole {
    /// The object's start pose.
    ObjectStart,
    /// The object's goal pose.
    ObjectGoal,
    /// The robot's start pose.
    RobotStart,
}

impl std::fmt::Display for PoseRole {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            PoseRole::ObjectStart => "object start",
            PoseRole::ObjectGoal => "object goal",
            PoseRole::RobotStart => "robot start",
        })
    }
}

/// What is wrong with a start or goal pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum PoseProblem {
    /// The pose's origin lies outside the map bounds.
    #[error("it lies outside the map bounds")]
    OutsideBounds,
    /// The footprint leaves the bounds or overlaps an obstacle.
    #[error("the footprint overlaps an obstacle or leaves the map bounds")]
    Collides,
    /// The robot's footprint overlaps the object's.
    #[error("the robot's footprint overlaps the object's")]
    OverlapsObject,
}

/// The best node of a failed search: the tree node nearest the goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Approach {
    /// The node's object pose.
    pub pose: Se2<Global, Object>,
    /// Its distance to the goal position, metres.
    pub distance_m: f64,
    /// Its orientation difference to the goal, radians.
    pub angle_rad: f64,
}

/// Why Exp-RRT returned no plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// A start or goal pose is invalid; no search was run.
    #[error("invalid {role} pose {pose:?}")]
    InvalidPose {
        /// Which pose.
        role: PoseRole,
        /// The pose as `[x, y, yaw]`.
        pose: [f64; 3],
        /// What is wrong.
        #[source]
        problem: PoseProblem,
    },
    /// The search ended without reaching the goal region.
    #[error("no plan found")]
    NotFound {
        /// Why the search stopped.
        #[source]
        failure: SearchFailure,
        /// Nodes in the tree when it stopped.
        nodes: usize,
        /// The node that came nearest the goal.
        best: Option<Approach>,
    },
    /// A transit of the robot between two pushes could not be planned. (Transits are checked
    /// during the search, so this is only reported when a path's transit fails to re-plan.)
    #[error("no collision-free robot transit before push {step}")]
    NoTransit {
        /// The index of the push the transit leads to.
        step: usize,
    },
}

impl PlanError {
    /// The search failure, if the error is one.
    #[must_use]
    pub fn search_failure(&self) -> Option<SearchFailure> {
        match self {
            PlanError::NotFound { failure, .. } => Some(*failure),
            _ => None,
        }
    }
}
