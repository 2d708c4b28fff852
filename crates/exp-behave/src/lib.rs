//! # exp-behave
//!
//! The robot's behaviours, written against [`exp_core::World`] only, so they drive the
//! simulator and a real robot alike:
//!
//! - [`explore`]: self-exploration (paper, section 2). Push the object from many directions,
//!   record each push as a sequence, replay it K times and fold the final poses into
//!   Welford statistics. Parallel and deterministic per seed.
//! - [`control`]: driving the robot to poses and along paths, waiting for the object to rest.
//! - [`execute`]: carrying out an Exp-RRT plan with monitoring and re-planning.

pub mod control;
mod error;
pub mod execute;
pub mod explore;

pub use error::{Error, Result};
