//! # exp-sim
//!
//! A planar caster-dynamics simulator of passive mobile objects (an office chair, a food-tray
//! cart, a shopping cart, a stool) pushed by an omnidirectional robot: the stand-in world in
//! which the robot learns its experience library. It implements [`exp_core::World`], so the
//! robot's behaviours drive it exactly as they would drive a real robot.
//!
//! What makes pushes uncertain is what the simulator models: each swivel caster has its angle
//! as state and follows its mount through the exact tractrix law; wheels resist rolling
//! (c_rr N) and sideways motion (kingpin friction over the trail, or skid friction for fixed
//! wheels) through bounded impulses, which gives real stiction; the robot pushes only through
//! parry2d contacts with a friction cone. Initial caster angles are unknown (uniform from the
//! seed), friction parameters vary a little per run, observed poses may carry noise. No
//! physics engine; f64 throughout; the same seed gives a bit-identical run.
//!
//! - [`ObjectSpec`]: object files (`fixtures/objects/*.toml`, format in [`spec`]) and the
//!   built-in objects `chair`, `tray-cart`, `shopping-cart`, `stool`;
//!   [`ObjectSpec::resolve`] is what `--object` accepts.
//! - [`SimWorld`]: the world; [`SimConfig`] its parameters (dynamics step, solver, contact,
//!   noise, friction variation, [`RobotConfig`]).
//! - [`push`]: the standard straight push of `exp sim push`, and [`push_many`] /
//!   [`par_map_seeds`] for independent runs in parallel (rayon), deterministic per seed
//!   whatever the thread count.
//! - [`bench`](mod@bench): the benchmark scenario of `exp sim bench`.
//! - [`caster`]: the exact caster alignment update.
//!
//! ```
//! use exp_core::{Action, Global, Object, Se2, World};
//! use exp_sim::{ObjectSpec, SimConfig, SimWorld};
//!
//! let chair = ObjectSpec::resolve("chair")?;
//! let mut world = SimWorld::new(&chair, None, SimConfig::default(), 7)?;
//! world.set_object_pose(&Se2::<Global, Object>::new(0.0, 0.0, 0.0)?)?;
//! // The robot starts 0.5 m behind the chair, facing it: drive into it for 3 s.
//! world.command(Action::new(0.3, 0.0, 0.0)?);
//! for _ in 0..150 {
//!     world.advance(0.02)?; // the behaviour's timestep; dynamics run at 1 ms
//! }
//! let settled = world.run_until_rest(30.0)?;
//! let obs = world.observe();
//! assert!(settled && obs.object.x() > 0.2, "the chair was pushed along +x");
//! assert_eq!(world.collision_count(), 0); // no map, nothing to hit
//! # Ok::<(), exp_sim::Error>(())
//! ```
//!
//! # Measured figures
//!
//! On the project machine (2 cores; the first figures were taken while it was shared with
//! other builds, load average 2-5, so they are medians of 5 runs and noisy; the 2026-12-14
//! figures on a quiet machine, load average 1.0):
//!
//! - **Speed**, one world (chair + robot in contact 99.5 % of the time + 30 obstacles, 10 of
//!   them on the broad-phase candidate list, 1 ms step), one thread:
//!   `cargo run --release -p exp-cli -- sim bench --object chair --json` gives a median of
//!   ~1.45e6 steps/s, i.e. **~1450x real time** (runs ranged 0.9e6-1.47e6 on the loaded
//!   machine; MuJoCo is quoted at ~70x for an equivalent model). The shopping cart (polygon
//!   vs polygon contact at two wheel kinds) runs at ~4.6e5 steps/s (460x). The criterion
//!   bench is `cargo bench -p exp-sim`; on the quiet machine it gives 564 us per 1000
//!   steps for the chair (1.77e6 steps/s) and 521 us for the shopping cart, and `sim bench`
//!   gives 2.0e6-2.1e6 steps/s. What makes it fast: parry's coherent manifold update
//!   for the persistent robot-object contact, a cached obstacle candidate list, no allocation
//!   per step in the solver, and Gauss-Seidel passes that stop once no impulse changes by
//!   more than 1e-6 N s.
//! - **Spread** of a 3 s, 0.3 m/s push through the chair's centre from random caster angles
//!   (default config: 10 % per-wheel friction variation, flat 0.5 m bumper), 200 seeds:
//!   `cargo run --release -p exp-sim --example spread -- stats 200` gives an advance of
//!   1.23 m (std 1.9 cm), lateral std **3.1 cm**, yaw std **1.8 deg** (MuJoCo reference:
//!   ~1.2 m, 2.5 cm, 2.7 deg). With a round bumper ([`RobotConfig::round`]) the spread is an
//!   order of magnitude larger: the chair pivots about the single contact point.
//! - **Parallel** replays: `cargo run --release -p exp-sim --example spread -- speedup 400`
//!   on the quiet machine (load average 1.0, 2026-12-14): 400 pushes take 1.023 s on one
//!   thread and 0.529 s on two (medians of 5, side by side in one run), a **1.93x** speed-up
//!   on 2 cores. (A first attempt under load average 4.7 measured 1.00x: no spare core.)
//!   Results are identical for any thread count (tested).
//! - The picture `docs/sim-spread.svg` comes from
//!   `cargo run --release -p exp-sim --example spread -- draw docs/sim-spread.svg 12`.

pub use exp_core;

pub mod bench;
pub mod caster;
mod config;
mod error;
pub mod push;
pub mod spec;
mod world;

pub use config::{ContactConfig, ObservationNoise, RestThresholds, RobotConfig, SimConfig};
pub use error::{Error, Result};
pub use push::{PushOutcome, PushSample, PushSpec, par_map_seeds, push_many, push_once, run_push};
pub use spec::{ObjectSpec, WheelKind, WheelSpec};
pub use world::{BodyId, CollisionEvent, ContactReport, ObstacleRef, SimWorld};
