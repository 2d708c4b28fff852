//! The issue's "all-primitives RRT" peer, on exactly the problems `plan_maps` plans: a plain
//! RRT over object poses whose nearest node is the closest under OMPL's SE(2) distance
//! (position distance plus half the heading difference), which tries every learned push from
//! there and keeps the collision-free one ending closest to the sample. Same library, same
//! collision checks ([`ExpRrtPlanner::check_push`]: the 7 sigma points and the swept
//! footprints), same goal region (the planner's), no transits; uniform samples over the
//! bounds, goal bias 0.2 (as the issue's oc::RRT) unless `--goal-bias=P`. Each (node, push)
//! pair is checked once, as in Exp-RRT.
//!
//! It runs the generic [`exp_rrt::rrt::Rrt`] with a brute-force nearest node
//! ([`LinearScan`]), so its times are not comparable with Exp-RRT's indexed search; the
//! pushes per plan and the nodes are.
//!
//! ```sh
//! cargo run --release -p exp-rrt --example peer_rrt -- [PROBLEMS_PER_MAP] [SEED] [--goal-bias=P]
//! ```

use std::collections::HashSet;
use std::f64::consts::PI;
use std::path::Path;

use exp_core::rng::{DetRng, rng_from_seed, substream_seed};
use exp_core::{Global, Map, Object, Se2};
use exp_rrt::problems::{ProblemSpec, draw_problems, quantile};
use exp_rrt::rrt::{Extender, GoalRegion, IterationLimit, LinearScan, NodeLimit, NodeRef, Rrt};
use exp_rrt::synthetic::{KinematicSpec, kinematic_library};
use exp_rrt::{ExpRrtConfig, ExpRrtPlanner};
use rand::RngExt as _;

type Pose = Se2<Global, Object>;

/// OMPL's SE(2) distance: the position distance plus 0.5 times the heading difference.
fn se2(a: &Pose, b: &Pose) -> f64 {
    a.distance(b) + 0.5 * a.angle_to(b)
}

/// The planner's goal region (the paper's 0.2 m and pi/9 by default).
struct Goal {
    pose: Pose,
    tol_m: f64,
    tol_rad: f64,
}

impl GoalRegion<Pose> for Goal {
    fn is_satisfied(&self, s: &Pose) -> bool {
        s.distance(&self.pose) <= self.tol_m && s.angle_to(&self.pose) <= self.tol_rad
    }
    fn distance(&self, s: &Pose) -> f64 {
        (s.distance(&self.pose) / self.tol_m).max(s.angle_to(&self.pose) / self.tol_rad)
    }
    fn sample_goal(&self, _: &mut DetRng) -> Pose {
        self.pose
    }
}

/// Every push from the nearest node; the collision-free one ending closest to the sample
/// (checked in order of that distance, so the first free one is kept). Like Exp-RRT's
/// extender, each (node, push) pair is checked at most once, so a repeated sample does
/// not add a copy of a node.
struct AllPrimitives<'p> {
    planner: &'p ExpRrtPlanner,
    tried: HashSet<(u32, u32)>,
    checks: u64,
}

impl Extender<Pose> for AllPrimitives<'_> {
    type Payload = u32;

    fn extend(
        &mut self,
        from: NodeRef<'_, Pose, u32>,
        toward: &Pose,
        _: &mut DetRng,
    ) -> Option<(Pose, u32)> {
        let node = from.id.0;
        let mut ends: Vec<(f64, u32, Pose)> = self
            .planner
            .projected_means(from.state)
            .into_iter()
            .filter(|(id, _)| !self.tried.contains(&(node, *id)))
            .map(|(id, end)| (se2(&end, toward), id, end))
            .collect();
        ends.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (_, id, end) in ends {
            self.tried.insert((node, id));
            self.checks += 1;
            if self.planner.check_push(id, from.state) == Some(true) {
                return Some((end, id));
            }
        }
        None
    }
}

/// One line of the summary: runs, success, time p50 / p95, mean pushes per found plan,
/// nodes p50, push checks p50.
fn row(name: &str, found: usize, ms: &[f64], pushes: &[f64], nodes: &[f64], checks: &[f64]) {
    println!(
        "{:<10} {:>4}  {:>6.1}%  {:>6.2} / {:>7.2}  {:>6.1}  {:>9.0}  {:>10.0}",
        name,
        ms.len(),
        100.0 * found as f64 / ms.len() as f64,
        quantile(ms, 0.5),
        quantile(ms, 0.95),
        pushes.iter().sum::<f64>() / pushes.len().max(1) as f64,
        quantile(nodes, 0.5),
        quantile(checks, 0.5),
    );
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let numbers: Vec<&String> = args.iter().filter(|a| !a.starts_with("--")).collect();
    let per_map: usize = numbers.first().map_or(Ok(20), |s| s.parse())?;
    let seed: u64 = numbers.get(1).map_or(Ok(1), |s| s.parse())?;
    let goal_bias: f64 = args
        .iter()
        .find_map(|a| a.strip_prefix("--goal-bias="))
        .map_or(Ok(0.2), str::parse)?;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/maps");
    let paths = Map::files_in(&dir)?;
    let library = kinematic_library(&KinematicSpec::default());
    println!("map        runs  success  time p50/p95 ms  pushes  nodes p50  checks p50");
    let (mut all_ms, mut all_pushes, mut all_nodes, mut all_checks, mut all_found) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), 0usize);
    for path in paths {
        let map = Map::load(&path)?;
        let planner = ExpRrtPlanner::new(
            &library,
            &map,
            ExpRrtConfig {
                transits: false,
                ..ExpRrtConfig::default()
            },
        )?;
        let problems = draw_problems(
            &map,
            &library.object_footprint,
            &ProblemSpec {
                count: per_map,
                seed,
                ..ProblemSpec::default()
            },
        );
        let b = map.bounds;
        let (mut ms, mut pushes, mut nodes, mut checks, mut found) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), 0usize);
        for (i, p) in problems.iter().enumerate() {
            let sampler = |rng: &mut DetRng| {
                Pose::new_unchecked(
                    rng.random_range(b.min[0]..=b.max[0]),
                    rng.random_range(b.min[1]..=b.max[1]),
                    rng.random_range(-PI..=PI),
                )
            };
            let extender = AllPrimitives {
                planner: &planner,
                tried: HashSet::new(),
                checks: 0,
            };
            let goal = Goal {
                pose: p.goal,
                tol_m: planner.config().goal_tolerance_m,
                tol_rad: planner.config().goal_tolerance_rad,
            };
            let validity = |s: &Pose| planner.check_object_pose(s).is_ok();
            let mut rrt = Rrt::new(sampler, LinearScan::new(se2), extender, goal)
                .with_validity(validity)
                .with_goal_bias(goal_bias)
                .with_termination((NodeLimit(33_750), IterationLimit(33_750 * 20)));
            let search = rrt.solve(p.start, &mut rng_from_seed(substream_seed(seed, i as u64)));
            ms.push(search.elapsed.as_secs_f64() * 1e3);
            nodes.push(search.tree.len() as f64);
            checks.push(rrt.extender.checks as f64);
            if let Ok(path) = search.path() {
                found += 1;
                pushes.push(path.edges.len() as f64);
            }
        }
        row(&map.name, found, &ms, &pushes, &nodes, &checks);
        all_found += found;
        all_ms.extend(ms);
        all_pushes.extend(pushes);
        all_nodes.extend(nodes);
        all_checks.extend(checks);
    }
    row(
        "all",
        all_found,
        &all_ms,
        &all_pushes,
        &all_nodes,
        &all_checks,
    );
    Ok(())
}
