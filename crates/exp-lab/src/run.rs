//! Planning and executing a transport task in the simulator.

use exp_behave::execute::{Event, ExecuteConfig, ExecutionReport, execute};
use exp_core::rng::rng_from_seed;
use exp_core::{Action, Global, Library, Map, Object, Observation, Robot, Se2, World as _};
use exp_rrt::{ExpRrtConfig, ExpRrtPlanner};
use exp_sim::{ObjectSpec, SimConfig, SimWorld};
use serde::Serialize;

use crate::error::{Error, Result};

/// Everything a run needs besides the object, library, map, start and goal.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// With the variance filter on, relax each of its thresholds so that at least this
    /// share of the library's experiences passes it (both together may pass fewer) (see [`exp_rrt::VarianceFilter::relaxed_for`]). Default 0.5; `None`
    /// keeps the planner's thresholds as they are.
    pub min_keep_fraction: Option<f64>,
    /// Clearance the planner keeps around the object, metres: it plans with the object's
    /// footprint inflated by this much (0 plans with the bare footprint). Default 0.03.
    pub clearance_m: f64,
    /// A wider clearance tried before `clearance_m`, metres (default 0.15; 0 skips it):
    /// plans that keep well away from walls and furniture leave room for the outcomes'
    /// spread and for the robot to get behind the object for the next push, where a plan
    /// hugging the furniture strands the object in spots no learned push leaves safely.
    pub wide_clearance_m: f64,
    /// Largest Exp-RRT tree with the wide clearance (default 2000): where it finds nothing
    /// quickly, the narrower clearance takes over.
    pub wide_max_nodes: usize,
    /// Sigma points of the escape checks, used only when the object is hemmed in (no push
    /// from where it rests passes the planners' checks, or their search runs out of its
    /// iteration or node limit; see [`ExecuteConfig::escape`]);
    /// `None`: no escapes, the run ends there. Default: the unscented transform's usual
    /// points (`kappa = 0`, at sqrt(3) standard deviations, not `planner.sigma`'s 3) of the
    /// learned outcome widened by the monitoring floor as in `planner`, with the bare
    /// footprint. An object that strayed next to a wall or a table is moved out by one
    /// push (an escape push the guard stops ends the run:
    /// [`exp_behave::execute::ExecuteConfig::end_after_guarded_escape`]): of those these
    /// checks pass, preferably one after which some push passes the
    /// planners' checks, then the one that ends farthest from the obstacles.
    /// Measured side by side on the 240-pair benchmark (its earlier, index-keyed draw; see
    /// docs/results-history.md): without the
    /// floor in the escape checks 75.0% success and 61 collisions, with it 74.6% and 56,
    /// against 70.4% and 41 without escapes (before the robot's own collisions were fixed).
    pub escape_sigma: Option<exp_core::SigmaParams>,
    /// The simulator.
    pub sim: SimConfig,
    /// The planner (the 240-pair figures below are from docs/results-history.md, measured on the
    /// benchmark's earlier, index-keyed draw of problems). Default: the paper's settings
    /// but at most 12,000 nodes per plan
    /// (not 33,750): execution re-plans from wherever the object is, often a dozen times
    /// per run, and measured on the benchmark the searches that need more nodes than that
    /// were mostly the ones that fail anyway, and took 80% of the planning time. And the 7
    /// sigma points at 3 standard deviations (`kappa = 6`, not the unscented transform's
    /// usual sqrt(3)): measured on the 240-pair benchmark side by side, that halved the
    /// collisions (129 -> 67) for 3 points of success (59.2% -> 56.2%). And no
    /// high-variance filter (`variance_filter: None`, where the planner's own default
    /// leaves out experiences with a position std over 0.1 m or a heading std over 0.15
    /// rad): measured on the same 240 pairs side by side, leaving them in raised success
    /// from 56.2% to 69.6% and lowered collisions from 67 to 57. The sigma-point checks
    /// already keep an uncertain push away from the furniture where its spread matters,
    /// while the filter took away whole push directions of the stool and the tray cart in
    /// the open as well. `bench eval --variants with-variance-filter` measures it on.
    /// And the sigma points of the outcome widened by execution's monitoring floor
    /// (`outcome_floor_std` = [`ExecuteConfig::floor_std`], 5 cm and 5 degrees), so that the
    /// 7 sigma points checked span the distribution monitoring tests against: executed
    /// pushes land 2-5 times their learned standard deviations from the learned means
    /// (each trial's world has its own friction; the robot's approach its own alignment
    /// error). Measured side by side on the 240 pairs: without it 73.3% success and 64
    /// collisions (37 of them the tray cart's), with (3 cm, 3 deg) 72.5% and 50, with the
    /// monitoring floor 69.6% and 37 (the tray cart's 5). `--variants no-outcome-floor`
    /// measures it off.
    /// And the robot's footprint kept 2 cm from the furniture along each push, its start
    /// included (`push_robot_clearance_m`): 5 mm more than the distance at which
    /// execution's guard stops a push ([`ExecuteConfig::guard_m`]), so that a push the
    /// planner accepts is not stopped for the robot's tracking error, and the robot
    /// arrives at no push start within a centimetre of a table. (The escape planner keeps
    /// it too; the guard watches escape pushes as well.) Measured on the 240 pairs with the
    /// guard: 77.9% success and 15 collisions (the robot's 1) against 77.1% and 19 (3);
    /// `--variants no-guard` turns off both.
    /// And the outcome checked at 20 more points of the sigma points' ellipsoid, between
    /// them (`sigma_surface`; the escape planner checks them too, at its own spread): the
    /// 7 sigma points see a push's outcome 3 standard deviations out along 6 directions
    /// only, and a cart that ends as far out in position and heading at once (2.1 sigma in
    /// each), as likely as a sigma point, was never checked. Measured side by side on the
    /// 240 pairs of the present draw (401fc13's), seeds 1 and 2 (480 runs; see
    /// docs/results-history.md): collisions 20 -> 12, runs with one 16 -> 11, success 374 -> 381
    /// runs, guarded stops 159 -> 94.
    /// `--variants seven-sigma` measures it off.
    pub planner: ExpRrtConfig,
    /// Execution and monitoring.
    pub execute: ExecuteConfig,
    /// Seed of the world (caster angles, friction, noise) and of the planner.
    pub seed: u64,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            clearance_m: 0.03,
            wide_clearance_m: 0.15,
            wide_max_nodes: 2000,
            min_keep_fraction: Some(0.5),
            escape_sigma: Some(exp_core::SigmaParams { kappa: 0.0 }),
            sim: SimConfig::default(),
            planner: ExpRrtConfig {
                max_nodes: 12_000,
                sigma: exp_core::SigmaParams { kappa: 6.0 },
                variance_filter: None,
                outcome_floor_std: ExecuteConfig::default().floor_std,
                push_robot_clearance_m: 0.02,
                sigma_surface: true,
                ..ExpRrtConfig::default()
            },
            execute: ExecuteConfig::default(),
            seed: 0,
        }
    }
}

/// One control tick of a run: the observation and the command sent after it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tick {
    /// Time, seconds.
    pub time_secs: f64,
    /// Robot pose observed.
    pub robot: [f64; 3],
    /// Object pose observed.
    pub object: [f64; 3],
    /// Command sent.
    pub action: [f64; 3],
}

/// The result of a run.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// What execution reported (success, re-plans, pushes, errors, events, plans).
    pub report: ExecutionReport,
    /// Contacts of the object or robot with obstacles or bounds (the simulator's count).
    pub collisions: usize,
    /// The contacts counted in `collisions`, in time order.
    pub collision_events: Vec<exp_sim::CollisionEvent>,
    /// Simulated time, seconds.
    pub sim_secs: f64,
    /// Where the robot started.
    pub robot_start: Se2<Global, Robot>,
    /// Every control tick, in order.
    pub ticks: Vec<Tick>,
}

impl RunOutcome {
    /// The observed object trajectory.
    #[must_use]
    pub fn object_path(&self) -> Vec<Se2<Global, Object>> {
        self.ticks
            .iter()
            .map(|t| Se2::new_unchecked(t.object[0], t.object[1], t.object[2]))
            .collect()
    }

    /// The observed robot trajectory.
    #[must_use]
    pub fn robot_path(&self) -> Vec<Se2<Global, Robot>> {
        self.ticks
            .iter()
            .map(|t| Se2::new_unchecked(t.robot[0], t.robot[1], t.robot[2]))
            .collect()
    }

    /// Object poses where re-plans were triggered.
    #[must_use]
    pub fn replan_poses(&self) -> Vec<Se2<Global, Object>> {
        self.report
            .events
            .iter()
            .filter_map(|e| match e {
                Event::Replan { object, .. } => {
                    Some(Se2::new_unchecked(object[0], object[1], object[2]))
                }
                _ => None,
            })
            .collect()
    }
}

/// Checks that the library was learned for `spec`.
pub fn check_library(spec: &ObjectSpec, library: &Library) -> Result<()> {
    if library.object == spec.name {
        Ok(())
    } else {
        Err(Error::WrongObject {
            library: library.object.clone(),
            object: spec.name.clone(),
        })
    }
}

/// Checks a start or goal pose for the object with the planner's collision checker.
pub fn check_pose(
    planner: &ExpRrtPlanner,
    role: &'static str,
    pose: &Se2<Global, Object>,
) -> Result<()> {
    planner.check_object_pose(pose).map_err(|p| Error::BadPose {
        role,
        x: pose.x(),
        y: pose.y(),
        yaw: pose.theta(),
        reason: p.to_string(),
    })
}

/// How far [`robot_start_near`]'s robot disc keeps from the obstacles and the bounds, metres.
pub const ROBOT_START_MARGIN_M: f64 = 0.02;

/// A collision-free robot pose next to the object, facing it, on the side away from the
/// goal along the way there.
///
/// Candidates stand around the object at a clearance, every 15 degrees; each must be clear
/// for the robot's footprint, and its bounding disc (the transit planner's model of the
/// robot, or no transit could leave it) must clear the obstacles and the bounds by
/// [`ROBOT_START_MARGIN_M`] (a robot placed touching a wall starts in collision). Of those, the one farthest from the goal by the
/// robot's shortest way round the object and the obstacles is chosen (a [`GeodesicField`]):
/// behind the object as seen from the goal, which in a corridor is the only side from
/// which the object can be pushed toward it. Ties go to the candidate opposite the goal's
/// straight-line direction.
pub fn robot_start_near(
    planner: &ExpRrtPlanner,
    map: &Map,
    library: &Library,
    object: &Se2<Global, Object>,
    goal: &Se2<Global, Object>,
) -> Result<Se2<Global, Robot>> {
    let r = library.object_footprint.bounding_radius()
        + library.robot_footprint.bounding_radius()
        + 0.15;
    let toward_goal = (goal.y() - object.y()).atan2(goal.x() - object.x());
    let disc = exp_core::Footprint::circle(library.robot_footprint.bounding_radius())
        .map_err(Error::Core)?;
    let padded = exp_core::Footprint::circle(
        library.robot_footprint.bounding_radius() + ROBOT_START_MARGIN_M,
    )
    .map_err(Error::Core)?;
    let candidates: Vec<Se2<Global, Robot>> = (0..24)
        .map(|k| {
            // 0, +15, -15, +30, ... degrees away from "behind the object".
            let offset =
                f64::from((k + 1) / 2) * 15f64.to_radians() * if k % 2 == 0 { 1.0 } else { -1.0 };
            let a = toward_goal + std::f64::consts::PI + offset;
            let (s, c) = a.sin_cos();
            Se2::<Global, Robot>::new_unchecked(
                object.x() + r * c,
                object.y() + r * s,
                a + std::f64::consts::PI,
            )
        })
        .filter(|pose| {
            planner.check_robot_pose(pose, object).is_ok() && !map.collides(&padded, pose)
        })
        .collect();
    if candidates.len() > 1 {
        let field = GeodesicField::new(
            map,
            &disc,
            Some((&library.object_footprint, object)),
            [goal.x(), goal.y()],
            0.1,
        );
        let mut best = candidates[0];
        let mut best_d = field.distance(best.x(), best.y());
        for c in &candidates[1..] {
            let d = field.distance(c.x(), c.y());
            if d > best_d + 0.25 {
                best = *c;
                best_d = d;
            }
        }
        return Ok(best);
    }
    candidates.first().copied().ok_or(Error::NoRobotStart {
        x: object.x(),
        y: object.y(),
    })
}

/// Shortest-path distances over a grid, from one point, for a disc moving among a map's
/// obstacles (and optionally one more footprint, the object): 8-connected Dijkstra over the
/// cells where the disc fits. Cells the disc cannot reach from the source are infinitely far.
#[derive(Debug, Clone)]
pub struct GeodesicField {
    origin: [f64; 2],
    cell: f64,
    nx: usize,
    ny: usize,
    dist: Vec<f64>,
}

impl GeodesicField {
    /// Distances from `source` for a disc of `disc`'s footprint, on a grid of `cell`
    /// metres, with `blocker` as an extra obstacle.
    #[must_use]
    pub fn new(
        map: &Map,
        disc: &exp_core::Footprint,
        blocker: Option<(&exp_core::Footprint, &Se2<Global, Object>)>,
        source: [f64; 2],
        cell: f64,
    ) -> Self {
        use std::cmp::Reverse;
        use std::collections::BinaryHeap;
        let origin = map.bounds.min;
        let nx = ((map.bounds.max[0] - origin[0]) / cell).ceil().max(1.0) as usize;
        let ny = ((map.bounds.max[1] - origin[1]) / cell).ceil().max(1.0) as usize;
        let shape = disc.shape();
        let blocker = blocker.map(|(f, p)| (f.shape(), *p.isometry()));
        let centre = |i: usize, j: usize| {
            [
                origin[0] + (i as f64 + 0.5) * cell,
                origin[1] + (j as f64 + 0.5) * cell,
            ]
        };
        let free: Vec<bool> = (0..nx * ny)
            .map(|k| {
                let c = centre(k % nx, k / nx);
                let iso = exp_core::na::Isometry2::translation(c[0], c[1]);
                !map.collides_shape(&shape, &iso)
                    && blocker.as_ref().is_none_or(|(s, b)| {
                        exp_core::parry2d::query::distance(&iso, shape.as_ref(), b, s.as_ref())
                            .is_ok_and(|d| d > 0.0)
                    })
            })
            .collect();
        let mut dist = vec![f64::INFINITY; nx * ny];
        let to_cell = |x: f64, y: f64| -> Option<usize> {
            let i = ((x - origin[0]) / cell).floor();
            let j = ((y - origin[1]) / cell).floor();
            (i >= 0.0 && j >= 0.0 && (i as usize) < nx && (j as usize) < ny)
                .then(|| j as usize * nx + i as usize)
        };
        let mut heap = BinaryHeap::new();
        if let Some(k) = to_cell(source[0], source[1]) {
            dist[k] = 0.0;
            heap.push((Reverse(OrdF64(0.0)), k));
        }
        let diag = cell * std::f64::consts::SQRT_2;
        while let Some((Reverse(OrdF64(d)), k)) = heap.pop() {
            if d > dist[k] {
                continue;
            }
            let (i, j) = ((k % nx).cast_signed(), (k / nx).cast_signed());
            for (di, dj, w) in [
                (1, 0, cell),
                (-1, 0, cell),
                (0, 1, cell),
                (0, -1, cell),
                (1, 1, diag),
                (1, -1, diag),
                (-1, 1, diag),
                (-1, -1, diag),
            ] {
                let (a, b) = (i + di, j + dj);
                if a < 0 || b < 0 || a as usize >= nx || b as usize >= ny {
                    continue;
                }
                let n = b as usize * nx + a as usize;
                if !free[n] {
                    continue;
                }
                let nd = d + w;
                if nd < dist[n] {
                    dist[n] = nd;
                    heap.push((Reverse(OrdF64(nd)), n));
                }
            }
        }
        Self {
            origin,
            cell,
            nx,
            ny,
            dist,
        }
    }

    /// The distance at `(x, y)`: the least over the cell holding it and its eight
    /// neighbours (a point next to an obstacle may lie in a cell whose centre the disc does
    /// not fit), infinite outside the grid or where none of them is reachable.
    #[must_use]
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        let i = ((x - self.origin[0]) / self.cell).floor();
        let j = ((y - self.origin[1]) / self.cell).floor();
        if i < 0.0 || j < 0.0 || i as usize >= self.nx || j as usize >= self.ny {
            return f64::INFINITY;
        }
        let (i, j) = (i as usize, j as usize);
        let mut best = f64::INFINITY;
        for b in j.saturating_sub(1)..=(j + 1).min(self.ny - 1) {
            for a in i.saturating_sub(1)..=(i + 1).min(self.nx - 1) {
                best = best.min(self.dist[b * self.nx + a]);
            }
        }
        best
    }
}

/// A total order on finite distances for the heap.
#[derive(Debug, Clone, Copy)]
struct OrdF64(f64);
impl PartialEq for OrdF64 {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == std::cmp::Ordering::Equal
    }
}
impl Eq for OrdF64 {}
impl PartialOrd for OrdF64 {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for OrdF64 {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// Plans and executes moving the object from `start` to `goal` in a simulated world with
/// the map's obstacles. With `opts.execute.learn`, `library` is updated with the outcomes.
pub fn run(
    spec: &ObjectSpec,
    library: &mut Library,
    map: &Map,
    start: Se2<Global, Object>,
    goal: Se2<Global, Object>,
    opts: &RunOptions,
) -> Result<RunOutcome> {
    check_library(spec, library)?;
    let mut planner_cfg = opts.planner;
    if let (Some(base), Some(keep)) = (planner_cfg.variance_filter, opts.min_keep_fraction) {
        planner_cfg.variance_filter = Some(base.relaxed_for(library, keep));
    }
    planner_cfg.goal_tolerance_m = opts.execute.goal_tolerance_m;
    planner_cfg.goal_tolerance_rad = opts.execute.goal_tolerance_rad;
    // The bare footprint checks start and goal and is the last fallback; the padded ones
    // (wide clearance, then the narrow one) are tried first.
    let planner = ExpRrtPlanner::new(library, map, planner_cfg)?;
    let padded = if opts.clearance_m > 0.0 {
        let mut lib = library.clone();
        lib.object_footprint = library.object_footprint.inflated(opts.clearance_m);
        Some(ExpRrtPlanner::new(&lib, map, planner_cfg)?)
    } else {
        None
    };
    let wide = if opts.wide_clearance_m > opts.clearance_m {
        let mut lib = library.clone();
        lib.object_footprint = library.object_footprint.inflated(opts.wide_clearance_m);
        let cfg = ExpRrtConfig {
            max_nodes: opts.wide_max_nodes.min(planner_cfg.max_nodes),
            ..planner_cfg
        };
        Some(ExpRrtPlanner::new(&lib, map, cfg)?)
    } else {
        None
    };
    let escape = opts
        .escape_sigma
        .map(|sigma| {
            let cfg = ExpRrtConfig {
                sigma,
                ..planner_cfg
            };
            ExpRrtPlanner::new(library, map, cfg)
        })
        .transpose()?;
    let planners: Vec<&ExpRrtPlanner> = wide
        .iter()
        .chain(padded.iter())
        .chain(std::iter::once(&planner))
        .chain(escape.iter())
        .collect();
    let mut execute_cfg = opts.execute.clone();
    execute_cfg.escape = escape.is_some();
    check_pose(&planner, "start", &start)?;
    check_pose(&planner, "goal", &goal)?;
    let robot_start = robot_start_near(&planner, map, library, &start, &goal)?;

    let mut world = SimWorld::new(spec, Some(map), opts.sim.clone(), opts.seed)?;
    world.set_object_pose(&start)?;
    world.set_robot_pose(&robot_start)?;
    let mut ticks = Vec::new();
    let mut observer = |obs: &Observation, a: &Action| {
        ticks.push(Tick {
            time_secs: obs.time_secs,
            robot: obs.robot.to_array(),
            object: obs.object.to_array(),
            action: a.to_array(),
        });
    };
    let mut rng = rng_from_seed(exp_core::rng::substream_seed(opts.seed, 1));
    let report = execute(
        &mut world,
        &planners,
        library,
        goal,
        &execute_cfg,
        &mut rng,
        &mut observer,
    )?;
    let last = world.observe();
    ticks.push(Tick {
        time_secs: last.time_secs,
        robot: last.robot.to_array(),
        object: last.object.to_array(),
        action: [0.0; 3],
    });
    Ok(RunOutcome {
        report,
        collisions: world.collision_count(),
        collision_events: world.collisions().to_vec(),
        sim_secs: world.time_secs(),
        robot_start,
        ticks,
    })
}
