//! exp-sim integration tests: one binary, one module per behaviour family. Each test states
//! the physical law it checks, its expected value and why the tolerance is what it is
//! (behaviour numbers refer to the "Behaviours a correct simulator shows" list of the notes).

#![allow(
    clippy::unwrap_used,
    clippy::missing_panics_doc,
    clippy::must_use_candidate
)] // test helpers: a failed setup should panic
mod casters;
mod coast;
mod contact;
mod determinism;
mod shopping;
mod spec;
mod straight;

use exp_core::{Global, Object, Robot, Se2};
use exp_sim::{ObjectSpec, SimConfig, SimWorld};

/// A world with `object` at the origin, the robot parked far away, no random variation.
pub fn quiet_world(object: &str, seed: u64) -> SimWorld {
    let spec = ObjectSpec::resolve(object).unwrap();
    let mut w = SimWorld::new(&spec, None, SimConfig::deterministic(), seed).unwrap();
    park_robot(&mut w);
    w
}

/// Puts the robot 50 m away so it cannot touch anything.
pub fn park_robot(w: &mut SimWorld) {
    w.set_robot_pose(&Se2::<Global, Robot>::new(-50.0, 0.0, 0.0).unwrap())
        .unwrap();
}

/// All swivel casters at `angle` (object frame).
pub fn align_casters(w: &mut SimWorld, angle: f64) {
    let n = w.spec().swivel_count();
    w.set_caster_angles(&vec![angle; n]).unwrap();
}

/// Object pose at the origin.
pub fn origin() -> Se2<Global, Object> {
    Se2::identity()
}
