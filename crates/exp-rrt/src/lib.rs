//! # exp-rrt
//!
//! Push planning for a robot without an arm: a generic RRT with pluggable parts, and
//! **Exp-RRT** (Meriçli, Veloso and Akın, section 2), whose edges are learned pushes from an
//! experience [`Library`](exp_core::Library) instead of straight lines, and whose collision
//! checks cover the pushes' outcome uncertainty.
//!
//! - [`rrt`]: the generic RRT, assembled from small traits after OMPL's split: sampling,
//!   closest node, extender (node toward sample: a new state and an edge payload, or
//!   nothing), validity, goal region, termination. Seeded, typed results, tree export.
//! - [`index`]: Exp-RRT's closest node, the maximum of Eq. 3, exact and sub-linear.
//! - [`collision`]: a clearance field (a distance transform that clears most placements in
//!   free space with one lookup) and a broad-phase grid over a [`Map`](exp_core::Map)'s
//!   obstacles with parry2d's exact tests, equal to `Map::collides`.
//! - [`guide`]: geodesic distances to the goal over the free space, which bias Exp-RRT's
//!   sampling along the way to the goal once a tree grows large (mazes).
//! - [`transit`]: the second extender, straight lines for a disc robot, which plans the
//!   robot's transits between pushes (around obstacles and the object).
//! - [`planner`]: [`ExpRrtPlanner`], the Exp-RRT push planner and its [`Plan`].
//! - [`verify`]: independent brute-force re-checking of plans.
//! - [`problems`], [`synthetic`]: benchmark problems and a synthetic push library, for tests,
//!   benchmarks and the evaluation until learned libraries exist.
//!
//! The planner knows an object only through its library (sequences, outcome distributions,
//! footprints); it does not depend on the simulator or on the library file format.
//!
//! ```
//! use exp_core::rng::rng_from_seed;
//! use exp_core::{Map, Se2};
//! use exp_rrt::synthetic::{kinematic_library, KinematicSpec};
//! use exp_rrt::{ExpRrtConfig, ExpRrtPlanner};
//!
//! // A 10 m x 10 m room with a table in the middle.
//! let map = Map::from_toml_str(r#"
//! name = "room"
//! [bounds]
//! min = [0.0, 0.0]
//! max = [10.0, 10.0]
//! [[obstacles]]
//! kind = "circle"
//! center = [5.0, 5.0]
//! radius = 1.0
//! "#)?;
//! let library = kinematic_library(&KinematicSpec::default());
//! let planner = ExpRrtPlanner::new(&library, &map, ExpRrtConfig::default()).unwrap();
//!
//! let start = Se2::new(2.0, 2.0, 0.0)?;
//! let goal = Se2::new(8.0, 8.0, 1.5)?;
//! let robot = Se2::new(1.0, 1.0, 0.0)?;
//! let plan = planner.plan(start, Some(robot), goal, &mut rng_from_seed(42)).unwrap();
//!
//! // Every push starts where the previous one is expected to end, and the robot has a
//! // transit to each push's start.
//! for pair in plan.steps.windows(2) {
//!     assert_eq!(pair[1].object_start, pair[0].expected.mean());
//!     assert_eq!(pair[1].transit.last(), pair[1].robot_path.first());
//! }
//! let end = plan.final_pose().unwrap();
//! assert!(end.distance(&goal) <= 0.2);
//! # Ok::<(), exp_core::Error>(())
//! ```
//!
//! ## Performance
//!
//! Figures, and the commands that measure them, are in the repository's
//! `crates/exp-rrt/BENCHMARKS.md`.

pub mod collision;
pub mod convex;
mod error;
pub mod guide;
pub mod index;
pub mod planner;
pub mod problems;
pub mod rrt;
pub mod synthetic;
pub mod transit;
pub mod verify;

pub use error::{Approach, Error, PlanError, PoseProblem, PoseRole, Result, SearchFailure};
pub use planner::{
    ExpRrtConfig, ExpRrtPlanner, Plan, PlanReport, PlanStats, PlanStep, PushEdge, PushVerdict,
    SearchTree, VarianceFilter,
};
pub use transit::TransitConfig;
