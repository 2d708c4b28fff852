//! # exp-core
//!
//! The leaf crate of the experience-based push-manipulation workspace: the vocabulary every
//! other crate speaks.
//!
//! - [`Se2<A, B>`]: rigid planar transforms typed by their frames ("A from B") over the
//!   paper's frames [`Global`] (phi_G), [`Robot`] (phi_R), [`Object`] (phi_O) and
//!   [`Stationary`] (phi_S, the object's pose when a push starts). Mixing frames does not
//!   compile.
//! - [`Action`], [`Sample`], [`Sequence`]: a push as the paper records it, (pR, a, pO), and
//!   its replay from any object pose.
//! - [`PoseGaussian`], [`Welford`]: the outcome distribution of a push, its 7 sigma points,
//!   and the angle-aware incremental statistics of Eq. 1 and 2.
//! - [`similarity`]: Eq. 3, the closeness measure of Exp-RRT.
//! - [`Map`], [`Footprint`]: the shared map format and footprints (parry2d shapes).
//! - [`Library`], [`Experience`]: what the robot knows about one object (exp-store keeps
//!   it on disk).
//! - [`World`]: what the robot's behaviours need from a simulator or a real robot.
//!
//! nalgebra is re-exported as [`na`] so downstream crates use the matching version.
//!
//! ```
//! use exp_core::{Action, Global, Object, Robot, Se2, Sequence, Welford};
//!
//! // A push recorded with the object starting at (2, 1), facing +y.
//! let start = Se2::<Global, Object>::new(2.0, 1.0, std::f64::consts::FRAC_PI_2)?;
//! let robot: Vec<Se2<Global, Robot>> =
//!     (0..3).map(|k| start * Se2::new_unchecked(-0.6 + 0.1 * k as f64, 0.0, 0.0)).collect();
//! let object: Vec<Se2<Global, Object>> =
//!     (0..3).map(|k| start * Se2::new_unchecked(0.1 * k as f64, 0.0, 0.0)).collect();
//! let push = Action::new(1.0, 0.0, 0.0)?;
//! let seq = Sequence::record(0.1, &robot, &[push; 3], &object)?;
//!
//! // Relative to the object, the push moved it 0.2 m straight ahead...
//! let fin = seq.final_object_in_stationary();
//! assert!((fin.x() - 0.2).abs() < 1e-12 && fin.y().abs() < 1e-12);
//! // ...and replayed at another pose it predicts the same relative motion there.
//! let elsewhere = Se2::<Global, Object>::new(-5.0, 3.0, 0.0)?;
//! let replay = seq.replay(&elsewhere);
//! assert!((replay.object_trajectory[2].x() - (-4.8)).abs() < 1e-12);
//!
//! // Replays fold into the outcome distribution.
//! let mut stats = Welford::new();
//! stats.push(&fin);
//! stats.push(&Se2::<exp_core::Stationary, Object>::new(0.22, 0.01, 0.02)?);
//! assert_eq!(stats.count(), 2);
//! # Ok::<(), exp_core::Error>(())
//! ```

pub use nalgebra as na;

mod action;
mod error;
mod frame;
mod geometry;
mod library;
mod map;
pub mod rng;
mod sequence;
mod similarity;
#[cfg(feature = "proptest")]
pub mod strategies;
mod uncertainty;
mod world;

pub use action::Action;
pub use error::{Error, ErrorChain, Result};
pub use frame::{Frame, Global, Object, Robot, Se2, Stationary, wrap_angle};
pub use geometry::{ConvexPart, Footprint, aabb_inside, placed_aabb, shapes_intersect};
pub use library::{Experience, Library, Provenance};
pub use map::{Bounds, Map, Obstacle};
pub use parry2d;
pub use sequence::{Coast, Replay, Sample, Sequence};
pub use similarity::{similarity, similarity_raw, unit_pose};
pub use uncertainty::{Ellipse, PoseGaussian, SigmaParams, SigmaPoint, Welford, pose_difference};
pub use world::{Observation, World};
