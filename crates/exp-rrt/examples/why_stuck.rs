//! Explains, for one object pose, why each learned push is or is not collision-free: the
//! first failing check (final mean, a sigma point, the object's sweep, the robot's sweep),
//! counted over the library. For diagnosing "the tree cannot grow any further".
//!
//! ```sh
//! cargo run --release -p exp-rrt --example why_stuck -- LIBRARY.mcap MAP.toml x,y,yaw [--all]
//!     [--keep=F] [--clearance=M] [--run [--kappa=K]]
//! ```
//!
//! `--keep` relaxes the variance filter to keep that share of the library, as `exp run`
//! does (default 0.5); `--clearance` inflates the object's footprint (default 0, the bare
//! footprint; `exp run` tries 0.15 and 0.03 first). `--run` checks with the settings `exp
//! run` plans with instead of the planner's defaults: no variance filter, sigma points at
//! 3 standard deviations (`kappa = 6`) and the 20 points of their ellipsoid between them,
//! the outcome widened by (5 cm, 5 cm, 5 deg), the robot kept 2 cm from the furniture along
//! pushes.
//! `--run --kappa=0` gives its escape checks.

use std::collections::BTreeMap;

use exp_core::{Global, Map, Object, Se2};
use exp_rrt::{ExpRrtConfig, ExpRrtPlanner, PushVerdict};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [lib, map, pose, ..] = args.as_slice() else {
        return Err(
            "usage: LIBRARY.mcap MAP.toml x,y,yaw [--all] [--keep=F] [--clearance=M] [--run [--kappa=K]]"
                .into(),
        );
    };
    let v: Vec<f64> = pose.split(',').map(str::parse).collect::<Result<_, _>>()?;
    let [x, y, yaw] = v.as_slice() else {
        return Err("the pose is x,y,yaw".into());
    };
    let pose = Se2::<Global, Object>::new(*x, *y, *yaw)?;
    let flag = |name: &str, default: f64| -> Result<f64, std::num::ParseFloatError> {
        args.iter()
            .find_map(|a| a.strip_prefix(name))
            .map_or(Ok(default), str::parse)
    };
    let keep = flag("--keep=", 0.5)?;
    let clearance = flag("--clearance=", 0.0)?;
    let mut library = exp_store::load_library(std::path::Path::new(lib))?;
    let map = Map::load(map)?;
    let mut config = ExpRrtConfig::default();
    config.variance_filter = config
        .variance_filter
        .map(|f| f.relaxed_for(&library, keep));
    if args.iter().any(|a| a == "--run") {
        config.variance_filter = None;
        config.sigma = exp_core::SigmaParams {
            kappa: flag("--kappa=", 6.0)?,
        };
        config.outcome_floor_std = [0.05, 0.05, 5f64.to_radians()];
        config.push_robot_clearance_m = 0.02;
        config.sigma_surface = true;
    }
    if clearance > 0.0 {
        library.object_footprint = library.object_footprint.inflated(clearance);
    }
    let planner = ExpRrtPlanner::new(&library, &map, config)?;
    println!(
        "object penetration at the pose: {:.4} m (start tolerance {} m)",
        planner.object_penetration(&pose),
        planner.config().start_contact_tolerance_m
    );
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for id in planner.usable_experiences() {
        let verdict = planner
            .explain_push(id, &pose)
            .ok_or("unknown experience")?;
        let key = match verdict {
            PushVerdict::Free => "free".to_owned(),
            PushVerdict::MeanCollides => "mean collides".to_owned(),
            PushVerdict::SigmaPointCollides(_) => "a sigma point collides".to_owned(),
            PushVerdict::SurfacePointCollides(_) => {
                "a point between the sigma points collides".to_owned()
            }
            PushVerdict::ObjectSweepCollides(_) => "object sweep collides".to_owned(),
            PushVerdict::RobotSweepCollides(_) => "robot sweep collides".to_owned(),
        };
        if args.iter().any(|a| a == "--all") {
            let e = library
                .experiences
                .iter()
                .find(|e| e.id == id)
                .ok_or("unknown experience")?;
            let g = e.outcome_gaussian();
            let r = e.sequence.samples().first().map(|s| s.robot_in_object);
            let at = r.map_or(f64::NAN, |r| r.y().atan2(r.x()).to_degrees());
            let m = g.mean();
            println!(
                "experience {id:>4}: robot at {at:>6.1} deg, moves ({:>6.3}, {:>6.3}, {:>6.1} deg): {verdict:?}",
                m.x(),
                m.y(),
                m.theta().to_degrees()
            );
        }
        *counts.entry(key).or_default() += 1;
    }
    for (k, n) in counts {
        println!("{n:>4}  {k}");
    }
    Ok(())
}
