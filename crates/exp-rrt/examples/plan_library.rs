//! Plans benchmark problems on the shipped maps with a learned library (an MCAP file, as
//! `exp learn` writes it) and prints a summary per map, with the robot's transits.
//!
//! ```sh
//! cargo run --release -p exp-rrt --example plan_library -- LIBRARY.mcap [PROBLEMS_PER_MAP] [SEED] [--no-transits] [--no-robot] [--no-goal-connect] [--no-guide (both guides off)] [--no-transit-guide] [--search-transit-nodes=N]
//!     [--first-transit-nodes=N] [--why]
//! ```
//!
//! Each problem gives the robot a start 0.75 m behind the object (when that pose is free),
//! as a re-plan during execution has; `--no-robot` plans without one.

use std::path::{Path, PathBuf};

use exp_core::rng::rng_from_seed;
use exp_core::{Global, Map, Object, Robot, Se2};
use exp_rrt::problems::{ProblemSpec, draw_problems, quantile};
use exp_rrt::verify::{VerifyConfig, check_plan};
use exp_rrt::{ExpRrtConfig, ExpRrtPlanner};

#[derive(Default)]
struct Tally {
    runs: usize,
    found: usize,
    invalid: usize,
    total_ms: Vec<f64>,
    transit_ms: Vec<f64>,
    nodes: Vec<f64>,
    pushes: Vec<f64>,
    violations: usize,
}

impl Tally {
    fn print(&self, name: &str) {
        let q = |v: &[f64], p| quantile(v, p);
        println!(
            "{:<10} {:>4}  {:>6.1}%  {:>8.2} / {:>8.2}  {:>8.2}  {:>6.1}  {:>7.0}  {:>3}  {:>3}",
            name,
            self.runs,
            100.0 * self.found as f64 / self.runs.max(1) as f64,
            q(&self.total_ms, 0.5),
            q(&self.total_ms, 0.95),
            q(&self.transit_ms, 0.5),
            self.pushes.iter().sum::<f64>() / self.pushes.len().max(1) as f64,
            q(&self.nodes, 0.5),
            self.invalid,
            self.violations,
        );
    }

    fn add(&mut self, other: &Tally) {
        self.runs += other.runs;
        self.found += other.found;
        self.invalid += other.invalid;
        self.violations += other.violations;
        self.total_ms.extend(&other.total_ms);
        self.transit_ms.extend(&other.transit_ms);
        self.nodes.extend(&other.nodes);
        self.pushes.extend(&other.pushes);
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let flags: Vec<&String> = args.iter().filter(|a| a.starts_with("--")).collect();
    let positional: Vec<&String> = args.iter().filter(|a| !a.starts_with("--")).collect();
    let library_path = PathBuf::from(positional.first().ok_or("usage: LIBRARY.mcap [N] [SEED]")?);
    let per_map: usize = positional.get(1).map_or(Ok(10), |s| s.parse())?;
    let seed: u64 = positional.get(2).map_or(Ok(1), |s| s.parse())?;
    let transits = !flags.iter().any(|a| *a == "--no-transits");
    let with_robot = !flags.iter().any(|a| *a == "--no-robot");
    let library = exp_store::load_library(&library_path)?;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/maps");
    let paths = Map::files_in(&dir)?;
    let mut config = ExpRrtConfig {
        transits,
        ..ExpRrtConfig::default()
    };
    for f in &flags {
        if let Some(v) = f.strip_prefix("--search-transit-nodes=") {
            config.transit.search_max_nodes = v.parse()?;
        }
        if let Some(v) = f.strip_prefix("--first-transit-nodes=") {
            config.transit.first_max_nodes = v.parse()?;
        }
        if *f == "--no-goal-connect" {
            config.goal_connect = false;
        }
        if *f == "--no-guide" {
            config.guide = None;
            config.transit.guide = None;
        }
        if *f == "--no-transit-guide" {
            config.transit.guide = None;
        }
    }
    println!(
        "map        runs  success  total p50 / p95 ms  transit p50  pushes  nodes p50  inv  bad"
    );
    let mut all = Tally::default();
    for path in paths {
        let map = Map::load(&path)?;
        let planner = ExpRrtPlanner::new(&library, &map, config)?;
        let problems = draw_problems(
            &map,
            &library.object_footprint,
            &ProblemSpec {
                count: per_map,
                seed,
                ..ProblemSpec::default()
            },
        );
        let mut t = Tally::default();
        for (i, p) in problems.iter().enumerate() {
            let behind: Se2<Global, Robot> =
                (p.start * Se2::<Object, Object>::new_unchecked(-0.75, 0.0, 0.0)).retag();
            let robot = (with_robot && planner.check_robot_pose(&behind, &p.start).is_ok())
                .then_some(behind);
            let report =
                planner.plan_detailed(p.start, robot, p.goal, &mut rng_from_seed(seed + i as u64));
            t.runs += 1;
            t.total_ms.push(report.stats.total_time.as_secs_f64() * 1e3);
            t.transit_ms
                .push(report.stats.transit_time.as_secs_f64() * 1e3);
            t.nodes.push(report.stats.nodes as f64);
            match &report.result {
                Ok(plan) => {
                    t.found += 1;
                    t.pushes.push(plan.steps.len() as f64);
                    let verify = VerifyConfig::from(planner.config());
                    if !check_plan(
                        &map, &library, plan, &p.start, robot, &p.goal, transits, &verify,
                    )
                    .is_empty()
                    {
                        t.violations += 1;
                    }
                }
                Err(exp_rrt::PlanError::InvalidPose { .. }) => t.invalid += 1,
                Err(e) => {
                    if flags.iter().any(|a| *a == "--why") {
                        eprintln!(
                            "{} #{i}: {:?} -> {:?} robot {:?}: {}",
                            map.name,
                            p.start.to_array(),
                            p.goal.to_array(),
                            robot.map(|r| r.to_array()),
                            exp_core::ErrorChain(&e)
                        );
                    }
                }
            }
        }
        t.print(&map.name);
        all.add(&t);
    }
    all.print("all");
    Ok(())
}
