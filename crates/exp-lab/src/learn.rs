//! Learning an experience library by self-exploration in the simulator.

use exp_behave::explore::{Exploration, ExploreConfig, Setup, explore};
use exp_core::Library;
use exp_sim::{ObjectSpec, SimConfig, SimWorld};

use crate::error::Result;

/// A fresh simulated world for one exploration run: the object at rest at the setup's
/// pose, the robot at its pose, caster angles and friction drawn from the setup's seed.
pub fn world_for(spec: &ObjectSpec, sim: &SimConfig, setup: &Setup) -> exp_sim::Result<SimWorld> {
    let mut w = SimWorld::new(spec, None, sim.clone(), setup.seed)?;
    w.set_object_pose(&setup.object)?;
    w.set_robot_pose(&setup.robot)?;
    Ok(w)
}

/// Self-explores `spec` in exp-sim and returns its library (robot footprint from `sim`).
/// `progress` is called once per finished world run (see
/// [`exp_behave::explore::planned_runs`] for the total).
pub fn learn(
    spec: &ObjectSpec,
    sim: &SimConfig,
    cfg: &ExploreConfig,
    seed: u64,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(Library, Exploration)> {
    let object = spec.footprint();
    let robot = sim.robot.footprint.clone();
    let ex = explore(
        |s| world_for(spec, sim, s),
        &object,
        &robot,
        cfg,
        seed,
        "exp-sim",
        progress,
    )?;
    let mut lib = Library::new(spec.name.clone(), object, robot);
    lib.experiences.clone_from(&ex.experiences);
    Ok((lib, ex))
}
