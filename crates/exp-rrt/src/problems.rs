//! Benchmark problems on a map, and a runner that plans them and summarises the results
//! (shared by the criterion benchmark, the tests and the evaluation).
//!
//! How pairs are drawn ([`draw_problems`]): positions uniform in the bounds, headings
//! uniform in (-pi, pi]; a pose is kept only if a disc of the object's bounding radius
//! plus [`ProblemSpec::clearance_m`] fits at its position (so the object fits at any
//! heading, with room for its uncertainty) and the footprint itself passes the planner's
//! collision test there, and a pair only if start and goal are at least
//! [`ProblemSpec::min_separation_m`] apart and in the same connected region of such
//! positions (a 5 cm grid, 8-connected). That region test is what "reachable in principle"
//! means here: the object's bounding disc can slide from one to the other. It does not prove
//! a push plan exists (the robot also needs room to push), so a planner failing on a pair is
//! worth a look, not automatically a bug.
//!
//! ```
//! use exp_core::Map;
//! use exp_rrt::problems::{draw_problems, ProblemSpec};
//! use exp_rrt::synthetic::{kinematic_library, KinematicSpec};
//!
//! let map = Map::from_toml_str("name = \"empty\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [15.0, 15.0]\n")?;
//! let lib = kinematic_library(&KinematicSpec::default());
//! let problems = draw_problems(&map, &lib.object_footprint, &ProblemSpec { count: 5, ..ProblemSpec::default() });
//! assert_eq!(problems.len(), 5);
//! assert!(problems.iter().all(|p| p.start.distance(&p.goal) >= 8.0));
//! # Ok::<(), exp_core::Error>(())
//! ```

use std::collections::VecDeque;
use std::f64::consts::PI;
use std::time::Duration;

use exp_core::na::Isometry2;
use exp_core::parry2d::shape::SharedShape;
use exp_core::rng::{rng_from_seed, substream_seed};
use exp_core::{Footprint, Global, Map, Object, Se2};
use rand::RngExt as _;

use crate::collision::{MapChecker, PlacedShape};
use crate::planner::ExpRrtPlanner;

/// One planning problem: move the object from `start` to `goal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Problem {
    /// The object's start pose.
    pub start: Se2<Global, Object>,
    /// The object's goal pose.
    pub goal: Se2<Global, Object>,
}

/// How to draw problems.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProblemSpec {
    /// How many (default 20).
    pub count: usize,
    /// Least start-goal distance, metres (default 8).
    pub min_separation_m: f64,
    /// Free margin around the object's bounding disc at start and goal, metres (default 0.1).
    pub clearance_m: f64,
    /// Seed (default 0).
    pub seed: u64,
}

impl Default for ProblemSpec {
    fn default() -> Self {
        Self {
            count: 20,
            min_separation_m: 8.0,
            clearance_m: 0.1,
            seed: 0,
        }
    }
}

const GRID_M: f64 = 0.05;

/// Where the object's bounding disc fits, on a grid, with connected-region labels.
struct Regions {
    origin: [f64; 2],
    nx: usize,
    ny: usize,
    label: Vec<u32>,
}

impl Regions {
    fn new(map: &Map, checker: &MapChecker, disc: &PlacedShape) -> Self {
        let origin = map.bounds.min;
        let nx = ((map.bounds.max[0] - origin[0]) / GRID_M).floor() as usize + 1;
        let ny = ((map.bounds.max[1] - origin[1]) / GRID_M).floor() as usize + 1;
        let free: Vec<bool> = (0..nx * ny)
            .map(|i| {
                let (x, y) = (i % nx, i / nx);
                let iso = Isometry2::translation(
                    origin[0] + x as f64 * GRID_M,
                    origin[1] + y as f64 * GRID_M,
                );
                !checker.collides(disc, &iso)
            })
            .collect();
        let mut label = vec![0u32; nx * ny];
        let mut next = 1;
        let mut queue = VecDeque::new();
        for seed in 0..nx * ny {
            if !free[seed] || label[seed] != 0 {
                continue;
            }
            label[seed] = next;
            queue.push_back(seed);
            while let Some(i) = queue.pop_front() {
                let (x, y) = ((i % nx).cast_signed(), (i / nx).cast_signed());
                for (dx, dy) in [
                    (-1, -1),
                    (0, -1),
                    (1, -1),
                    (-1, 0),
                    (1, 0),
                    (-1, 1),
                    (0, 1),
                    (1, 1),
                ] {
                    let (u, v) = (x + dx, y + dy);
                    if u < 0 || v < 0 || u >= nx.cast_signed() || v >= ny.cast_signed() {
                        continue;
                    }
                    let j = v as usize * nx + u as usize;
                    if free[j] && label[j] == 0 {
                        label[j] = next;
                        queue.push_back(j);
                    }
                }
            }
            next += 1;
        }
        Self {
            origin,
            nx,
            ny,
            label,
        }
    }

    /// The region label at the nearest grid point (0: the disc does not fit there).
    fn at(&self, x: f64, y: f64) -> u32 {
        let u = ((x - self.origin[0]) / GRID_M).round();
        let v = ((y - self.origin[1]) / GRID_M).round();
        if u < 0.0 || v < 0.0 || u as usize >= self.nx || v as usize >= self.ny {
            return 0;
        }
        self.label[v as usize * self.nx + u as usize]
    }
}

/// Draws problems as the [module docs](self) describe. Deterministic in `spec.seed`. Returns
/// fewer than `spec.count` only if the map has no such pairs (after 10,000 tries each).
#[must_use]
pub fn draw_problems(map: &Map, object: &Footprint, spec: &ProblemSpec) -> Vec<Problem> {
    let radius = object.bounding_radius() + spec.clearance_m;
    let checker = MapChecker::new(map);
    let disc = PlacedShape::from_shape(SharedShape::ball(radius), radius);
    let regions = Regions::new(map, &checker, &disc);
    let body = PlacedShape::new(object);
    let mut rng = rng_from_seed(spec.seed);
    let b = map.bounds;
    // The region label comes from the nearest grid point; the pose itself is checked
    // exactly, the disc and the footprint with the planner's own test (whose bounds test
    // bounds a footprint of several parts by its rotated box, which can reach past the
    // bounding disc).
    let draw = |rng: &mut exp_core::rng::DetRng| {
        let x = rng.random_range(b.min[0]..=b.max[0]);
        let y = rng.random_range(b.min[1]..=b.max[1]);
        let t = rng.random_range(-PI..=PI);
        let pose = Se2::<Global, Object>::new_unchecked(x, y, t);
        let fits = !checker.collides(&disc, &Isometry2::translation(x, y))
            && !checker.collides(&body, pose.isometry());
        (pose, if fits { regions.at(x, y) } else { 0 })
    };
    let mut out = Vec::with_capacity(spec.count);
    'problems: for _ in 0..spec.count {
        for _ in 0..10_000 {
            let (start, ls) = draw(&mut rng);
            if ls == 0 {
                continue;
            }
            for _ in 0..50 {
                let (goal, lg) = draw(&mut rng);
                if lg == ls && start.distance(&goal) >= spec.min_separation_m {
                    out.push(Problem { start, goal });
                    continue 'problems;
                }
            }
        }
        break;
    }
    out
}

/// The outcome of planning one problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunResult {
    /// A plan was found.
    pub found: bool,
    /// Pushes in the plan (0 when none).
    pub pushes: usize,
    /// Exp-RRT nodes.
    pub nodes: usize,
    /// Full candidate checks.
    pub collision_checks: u64,
    /// Time in the tree search.
    pub search_time: Duration,
    /// The whole call.
    pub total_time: Duration,
}

/// Plans every problem once, problem `i` with the generator `rng_from_seed(substream_seed(seed, i))`,
/// so results do not depend on the order or thread they run in. No robot start is given.
#[must_use]
pub fn run_problems(planner: &ExpRrtPlanner, problems: &[Problem], seed: u64) -> Vec<RunResult> {
    problems
        .iter()
        .enumerate()
        .map(|(i, p)| run_one(planner, p, substream_seed(seed, i as u64)))
        .collect()
}

/// Plans one problem with `rng_from_seed(seed)`.
#[must_use]
pub fn run_one(planner: &ExpRrtPlanner, problem: &Problem, seed: u64) -> RunResult {
    let report = planner.plan_detailed(problem.start, None, problem.goal, &mut rng_from_seed(seed));
    RunResult {
        found: report.result.is_ok(),
        pushes: report.result.as_ref().map_or(0, |p| p.steps.len()),
        nodes: report.stats.nodes,
        collision_checks: report.stats.collision_checks,
        search_time: report.stats.search_time,
        total_time: report.stats.total_time,
    }
}

/// Medians and 95th percentiles of a batch of runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Runs.
    pub runs: usize,
    /// Fraction that found a plan.
    pub success_rate: f64,
    /// Median search time over all runs, milliseconds.
    pub search_ms_p50: f64,
    /// 95th percentile search time, milliseconds.
    pub search_ms_p95: f64,
    /// Median whole-call time, milliseconds.
    pub total_ms_p50: f64,
    /// 95th percentile whole-call time, milliseconds.
    pub total_ms_p95: f64,
    /// Mean pushes per found plan.
    pub pushes_mean: f64,
    /// Median nodes.
    pub nodes_p50: f64,
    /// Median full collision checks.
    pub collision_checks_p50: f64,
}

/// The `q`-quantile (0..=1) of `values` by the nearest-rank method; NaN when empty.
#[must_use]
pub fn quantile(values: &[f64], q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

/// Summarises runs.
#[must_use]
pub fn summarize(runs: &[RunResult]) -> Summary {
    let ms = |f: fn(&RunResult) -> Duration| -> Vec<f64> {
        runs.iter().map(|r| f(r).as_secs_f64() * 1e3).collect()
    };
    let search = ms(|r| r.search_time);
    let total = ms(|r| r.total_time);
    let found: Vec<&RunResult> = runs.iter().filter(|r| r.found).collect();
    let nodes: Vec<f64> = runs.iter().map(|r| r.nodes as f64).collect();
    let checks: Vec<f64> = runs.iter().map(|r| r.collision_checks as f64).collect();
    Summary {
        runs: runs.len(),
        success_rate: found.len() as f64 / runs.len().max(1) as f64,
        search_ms_p50: quantile(&search, 0.5),
        search_ms_p95: quantile(&search, 0.95),
        total_ms_p50: quantile(&total, 0.5),
        total_ms_p95: quantile(&total, 0.95),
        pushes_mean: found.iter().map(|r| r.pushes as f64).sum::<f64>() / found.len().max(1) as f64,
        nodes_p50: quantile(&nodes, 0.5),
        collision_checks_p50: quantile(&checks, 0.5),
    }
}
