//! # exp-lab
//!
//! The simulated laboratory: the whole method of the paper end to end, in exp-sim.
//!
//! - [`learn`]: self-exploration of an object in the simulator, giving its experience
//!   library (exp-behave's explorer over exp-sim worlds).
//! - [`run`]: plan with Exp-RRT and execute with monitoring and re-planning in a simulated
//!   world with the map's obstacles; every control tick is kept.
//! - [`record`]: a run as an MCAP log Foxglove opens (scene, transforms, poses, plan) and
//!   `exp import` reads back.
//! - [`eval`]: the evaluation benchmark over objects, maps and ablations.
//! - [`picture`]: a run or a plan drawn like the paper's Figure 4.
//!
//! The planner here still knows the object only through its library: the simulator is
//! just the world the robot acts in.

pub mod compare;
pub mod demo;
mod error;
pub mod eval;
pub mod learn;
pub mod picture;
pub mod record;
pub mod run;

pub use error::{Error, Result};
