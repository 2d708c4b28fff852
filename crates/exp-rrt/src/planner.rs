//! The Exp-RRT push planner (paper, section 2) over an experience [`Library`] and a [`Map`].
//!
//! The tree's states are object poses. Each iteration samples the goal with probability
//! [`ExpRrtConfig::goal_bias`] (the paper's `1 - p`) or a uniform pose in the map where the
//! object fits ([`ExpRrtConfig::free_samples`]; the paper's sampler also draws poses inside
//! the furniture); the closest node is the one of maximum Eq. 3 similarity ([`SimilarityIndex`]); the object is
//! imagined at that node, every experience's mean final pose is projected from there, and
//! the candidates are checked lazily in decreasing similarity to the sample: the first one
//! that is collision-free becomes the new node. Collision-free means, against the map's
//! obstacles and bounds:
//!
//! - the object's footprint at the 7 sigma points of the projected final-pose distribution
//!   ([`PoseGaussian::sigma_points`]), and with [`ExpRrtConfig::sigma_surface`] at 20 more
//!   points of their ellipsoid ([`PoseGaussian::surface_points`]);
//! - the object's and the robot's footprints along the whole recorded trajectory, at poses
//!   subdivided so that no point of a footprint moves more than
//!   [`ExpRrtConfig::collision_step_m`] (5 cm) between two checked poses: every obstacle at
//!   least 5 cm thick that the swept footprint reaches into is hit by a checked pose;
//! - with [`ExpRrtConfig::transits`], a robot transit from where the previous push left the
//!   robot (or from the robot's start) to the push's start pose, around the object
//!   ([`crate::transit`]).
//!
//! With [`ExpRrtConfig::goal_connect`] (default), every node added to the tree (and the
//! root) is also tried against the goal directly: the experiences whose projected mean lands
//! in the goal region, best goal distance first, each fully checked. Eq. 3 weighs the angle
//! only by its cosine against a distance term that grows without bound near the goal, so the
//! plain loop reaches the goal position at the wrong heading; this step does not change the
//! closest node (still the exact maximum of Eq. 3) or what a valid push is.
//!
//! With [`ExpRrtConfig::guide`] (default), once the tree has 150 nodes, half of the
//! non-goal samples are drawn a little way along the free-space route to the goal from the
//! tree's most advanced node ([`crate::guide`]); the other half stay uniform, and the
//! guided share pauses while the tree stops advancing. In the maze this cuts the median
//! tree from about 2,500 nodes to about 250; problems solved in fewer than 150 nodes are
//! planned exactly as without it.
//!
//! Each (node, experience) pair is tried at most once, so repeated goal samples do not add
//! duplicate nodes and a tree that can grow no further stops with
//! [`SearchFailure::Exhausted`](crate::SearchFailure::Exhausted).

use std::collections::BinaryHeap;
use std::f64::consts::PI;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use exp_core::na::{Isometry2, Matrix3, Point2, SymmetricEigen, Vector2};
use exp_core::parry2d::bounding_volume::Aabb;
use exp_core::rng::DetRng;
use exp_core::{
    Global, Library, Map, Object, PoseGaussian, Robot, Se2, SigmaParams, Stationary, unit_pose,
};
use rand::RngExt as _;
use rand_distr::StandardNormal;

use crate::collision::{MapChecker, PlacedShape};
use crate::error::{Approach, Error, PlanError, PoseProblem, PoseRole, Result};
use crate::guide::{Frontier, GuideConfig, GuideField};
use crate::index::SimilarityIndex;
use crate::rrt::{
    Deadline, Extender, GoalRegion, IterationLimit, NodeLimit, NodeRef, Rrt, StateSampler,
    TreeExport,
};
use crate::transit::{DiscSpace, TransitConfig, ViaLegs, detour_within, polyline_poses};

/// The clearance from the obstacles that the robot's footprint keeps (or does not lose, if
/// it starts with less) while it moves straight out of a spot where its grown disc touches
/// them, before a transit, metres.
const DISC_ESCAPE_MARGIN_M: f64 = 0.02;

/// Which experiences are too uncertain to plan with (the journal version of the paper
/// eliminates high-variance sequences "to improve plan safety and reliability").
///
/// An experience is left out when the standard deviation of its final position along its
/// major axis, or of its final heading, exceeds the threshold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VarianceFilter {
    /// Largest accepted position standard deviation, metres (default 0.10 m: the sigma
    /// points then lie within about 0.17 m of the mean, under the 0.2 m goal tolerance).
    pub max_position_std_m: f64,
    /// Largest accepted heading standard deviation, radians (default 0.15 rad, about 8.6
    /// degrees: sigma points within about 15 degrees, under the pi/9 goal tolerance).
    pub max_theta_std_rad: f64,
}

impl Default for VarianceFilter {
    fn default() -> Self {
        Self {
            max_position_std_m: 0.10,
            max_theta_std_rad: 0.15,
        }
    }
}

impl VarianceFilter {
    /// Whether a distribution passes.
    #[must_use]
    pub fn accepts<A, B>(&self, g: &PoseGaussian<A, B>) -> bool {
        g.position_std_max() <= self.max_position_std_m && g.theta_std() <= self.max_theta_std_rad
    }

    /// These thresholds, each relaxed to the library's `keep`-quantile of its spread
    /// (position, heading) where it is stricter than that (`keep` in 0..=1). Each threshold
    /// alone then passes at least that share of the experiences; both together may pass
    /// fewer where the two spreads are unrelated. Objects whose every push spreads (a 4-caster cart turning unpredictably, a
    /// round stool spinning) keep their most reliable pushes instead of none.
    #[must_use]
    pub fn relaxed_for(&self, library: &Library, keep: f64) -> Self {
        let quantile = |mut v: Vec<f64>| -> f64 {
            if v.is_empty() {
                return 0.0;
            }
            v.sort_by(f64::total_cmp);
            v[((v.len() - 1) as f64 * keep.clamp(0.0, 1.0)).round() as usize]
        };
        let gs: Vec<_> = library
            .experiences
            .iter()
            .map(exp_core::Experience::outcome_gaussian)
            .collect();
        let pos = quantile(gs.iter().map(PoseGaussian::position_std_max).collect());
        let theta = quantile(gs.iter().map(PoseGaussian::theta_std).collect());
        Self {
            max_position_std_m: self.max_position_std_m.max(pos),
            max_theta_std_rad: self.max_theta_std_rad.max(theta),
        }
    }
}

/// Exp-RRT's settings. [`Default`] gives the paper's values where the paper has one.
// Each switch is an independent part of the method that an ablation turns off.
#[allow(clippy::struct_excessive_bools)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpRrtConfig {
    /// Goal reached within this distance, metres (paper: 0.2).
    pub goal_tolerance_m: f64,
    /// ... and within this orientation difference, radians (paper: pi/9).
    pub goal_tolerance_rad: f64,
    /// Largest tree (paper: 33,750 nodes).
    pub max_nodes: usize,
    /// Most iterations (samples drawn, including those that add no node); `None` for
    /// 20 times `max_nodes`.
    pub max_iterations: Option<u64>,
    /// Give up after this long (none by default).
    pub deadline: Option<Duration>,
    /// d_max of Eq. 3; `None` for the map's diagonal (the paper's choice).
    pub d_max: Option<f64>,
    /// Probability that the sample is the goal: the paper samples "a random object pose with
    /// probability p or the goal with probability 1 - p", so `p = 1 - goal_bias`. Default
    /// 0.3 (measured on the shipped maps: pushes per plan and search time both improve from
    /// OMPL's 0.05 up to about 0.3; see the crate docs).
    pub goal_bias: f64,
    /// Leave out high-variance experiences; `None` keeps all.
    pub variance_filter: Option<VarianceFilter>,
    /// Sigma point spread (default kappa = 0: points at +-sqrt(3) sigma).
    pub sigma: SigmaParams,
    /// Standard deviations `(x m, y m, theta rad)` added (in quadrature) to every
    /// experience's learned outcome before its sigma points are checked; default 0 (the
    /// learned distribution as it is). Ten replays from one clean start underestimate
    /// how far pushes spread in use: measured in exp-sim's evaluation, executed pushes
    /// land 2-5 times farther from their learned means than the learned standard
    /// deviations, because each trial's world has its own friction and the robot's approach
    /// its own alignment error. Set it to what execution's monitoring assumes
    /// (`exp_behave::execute::ExecuteConfig::floor_std`) so that the sigma points checked
    /// span the distribution monitoring tests against. Added in the global frame, after the
    /// outcome is rotated onto the push's start (as monitoring adds it). The plan's steps
    /// keep the learned distribution.
    pub outcome_floor_std: [f64; 3],
    /// Check the object at the 7 sigma points (default); `false` checks the mean only
    /// (an ablation).
    pub check_sigma_points: bool,
    /// With `check_sigma_points`, also check the object at 20 more points of the ellipsoid
    /// the sigma points lie on ([`exp_core::PoseGaussian::surface_points`]: the edge and
    /// corner directions between the sigma points; default `false`, the paper's 7). The
    /// sigma points see the outcome at their distance along 6 directions only, so that a
    /// push ending as far out but in position and heading at once (at `kappa = 6`, 2.1
    /// sigma in each: a cart turned as it drifts toward a wall) passes unchecked; with
    /// these, no direction of the ellipsoid is more than 28 degrees (whitened) from a
    /// checked one. They cost a footprint test each, only
    /// where the broad phase finds furniture near.
    pub sigma_surface: bool,
    /// Largest motion of any footprint point between two checked poses of a swept
    /// trajectory, metres (default 0.05: no obstacle 5 cm thick can be skipped).
    pub collision_step_m: f64,
    /// Clearance the robot's footprint keeps from the obstacles and bounds along each push,
    /// metres, its start included (default 0: the paper checks the bare footprint). The
    /// robot reaches a push start to within a centimetre or so and pushes open loop; a push
    /// planned to graze a table with the robot's bumper clips it. Transits keep their own
    /// clearance ([`TransitConfig::obstacle_clearance_m`]); execution's straight drive-in
    /// from a transit's end to a push start keeps this one (exp-behave).
    pub push_robot_clearance_m: f64,
    /// Plan the robot's transits between pushes during the search (default). `false`
    /// plans pushes only (the steps' transits are then empty), as the OMPL peers do.
    pub transits: bool,
    /// Settings of the transit planner.
    pub transit: TransitConfig,
    /// From every node added to the tree (and from the root), try the experiences whose
    /// projected mean lands in the goal region, best first, before the next sample (default
    /// `true`). Eq. 3 is dominated by distance near the goal (a node 7 cm away and 0.36 rad
    /// off beats one 30 cm away and aligned), so without this step the tree keeps
    /// reaching the goal position at the wrong heading; with it, the goal is reached as soon
    /// as one learned push leads into the region. `false` is the paper's plain loop.
    pub goal_connect: bool,
    /// A start pose whose object footprint touches an obstacle, no deeper than this, metres,
    /// is accepted (default 0.03): an object that strayed against a wall or a table must
    /// still be pushed away from it. The pushes from such a start may not cut deeper into
    /// anything than the start does anywhere along the way, and must end clear (sigma
    /// points included), like every other push. 0 rejects every start in contact.
    pub start_contact_tolerance_m: f64,
    /// Draw random samples only where the object's footprint (at the sampled heading) is
    /// collision-free (default `true`), as a valid-state sampler does. Samples inside walls
    /// only pull the tree against them; in the maze this halves the search time.
    pub free_samples: bool,
    /// Guided sampling once the tree is large ([`crate::guide`]; default on): a share of
    /// the non-goal samples is drawn a little way along the free-space route to the goal
    /// from the tree's most advanced node, so that in a maze the tree stops filling dead
    /// ends. It changes only where samples are drawn, never the closest node or what a
    /// valid push is. Guided samples are targets, not states: like the goal sample, they
    /// are not redrawn where the object would not fit ([`ExpRrtConfig::free_samples`]).
    /// `None` samples as the paper does.
    pub guide: Option<GuideConfig>,
}

impl Default for ExpRrtConfig {
    fn default() -> Self {
        Self {
            goal_tolerance_m: 0.2,
            goal_tolerance_rad: PI / 9.0,
            max_nodes: 33_750,
            max_iterations: None,
            deadline: None,
            d_max: None,
            goal_bias: 0.3,
            variance_filter: Some(VarianceFilter::default()),
            sigma: SigmaParams::default(),
            outcome_floor_std: [0.0; 3],
            check_sigma_points: true,
            sigma_surface: false,
            collision_step_m: 0.05,
            push_robot_clearance_m: 0.0,
            transits: true,
            transit: TransitConfig::default(),
            goal_connect: true,
            start_contact_tolerance_m: 0.03,
            free_samples: true,
            guide: Some(GuideConfig::default()),
        }
    }
}

impl ExpRrtConfig {
    fn validate(&self) -> Result<()> {
        let positive = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::InvalidConfig {
                    field,
                    reason: format!("must be a positive finite number, got {v}"),
                })
            }
        };
        positive("goal_tolerance_m", self.goal_tolerance_m)?;
        positive("goal_tolerance_rad", self.goal_tolerance_rad)?;
        positive("collision_step_m", self.collision_step_m)?;
        if !self
            .outcome_floor_std
            .iter()
            .all(|v| v.is_finite() && *v >= 0.0)
        {
            return Err(Error::InvalidConfig {
                field: "outcome_floor_std",
                reason: format!(
                    "must be three finite non-negative numbers, got {:?}",
                    self.outcome_floor_std
                ),
            });
        }
        positive("transit.range_m", self.transit.range_m)?;
        if let Some(d) = self.d_max {
            positive("d_max", d)?;
        }
        for (field, v) in [
            (
                "transit.contact_tolerance_m",
                self.transit.contact_tolerance_m,
            ),
            ("start_contact_tolerance_m", self.start_contact_tolerance_m),
            (
                "transit.object_clearance_m",
                self.transit.object_clearance_m,
            ),
            (
                "transit.obstacle_clearance_m",
                self.transit.obstacle_clearance_m,
            ),
            ("push_robot_clearance_m", self.push_robot_clearance_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidConfig {
                    field,
                    reason: format!("must be a non-negative finite number, got {v}"),
                });
            }
        }
        for (field, p) in [
            ("goal_bias", self.goal_bias),
            ("transit.goal_bias", self.transit.goal_bias),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return Err(Error::InvalidConfig {
                    field,
                    reason: format!("must be a probability in [0, 1], got {p}"),
                });
            }
        }
        if self.max_nodes == 0 {
            return Err(Error::InvalidConfig {
                field: "max_nodes",
                reason: "must be at least 1".into(),
            });
        }
        if !(self.sigma.kappa.is_finite() && self.sigma.kappa > -3.0) {
            return Err(Error::InvalidConfig {
                field: "sigma.kappa",
                reason: format!("must exceed -3, got {}", self.sigma.kappa),
            });
        }
        if let Some(f) = self.variance_filter {
            positive("variance_filter.max_position_std_m", f.max_position_std_m)?;
            positive("variance_filter.max_theta_std_rad", f.max_theta_std_rad)?;
        }
        self.guide.map_or(Ok(()), |g| g.validate_in(false))?;
        self.transit.guide.map_or(Ok(()), |g| g.validate_in(true))?;
        Ok(())
    }
}

/// One push of a plan, everything in the global frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanStep {
    /// The experience to replay.
    pub experience: u32,
    /// The object's pose when the push starts (the previous step's expected mean).
    pub object_start: Se2<Global, Object>,
    /// The expected final pose distribution of the object.
    pub expected: PoseGaussian<Global, Object>,
    /// The object's expected poses along the push, one per sequence sample.
    pub object_path: Vec<Se2<Global, Object>>,
    /// The robot's poses along the push, one per sequence sample (`robot_path[0]` is where
    /// the robot must stand before the first command).
    pub robot_path: Vec<Se2<Global, Robot>>,
    /// The robot's transit before this push: from where the previous push left it (or from
    /// the robot's start) to `robot_path[0]`, as straight segments between these poses.
    /// Empty for the first step without a robot start, and when transits are not planned.
    pub transit: Vec<Se2<Global, Robot>>,
}

/// Counters and timings of one planning call.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanStats {
    /// Nodes in the Exp-RRT tree.
    pub nodes: usize,
    /// Iterations (samples) of the search.
    pub iterations: u64,
    /// Full candidate checks (sigma points and swept footprints of one experience from one
    /// node): the unit the OMPL peers count.
    pub collision_checks: u64,
    /// Candidate checks settled by the broad phase alone (nothing near the whole push).
    pub broad_phase_clear: u64,
    /// Single footprint placements tested against the map (not those cleared in bulk).
    pub shape_checks: u64,
    /// Sets of placements cleared at once by one clearance-field lookup (a push's 26
    /// outcome points, or a run of 8 placements of a swept footprint), none of whose
    /// placements is then tested on its own.
    pub bulk_clears: u64,
    /// Candidates rejected because no robot transit to them was found: after their push
    /// check passed, or before it where the search already knows the transit fails (the
    /// same push start from the same node).
    pub transit_rejections: u64,
    /// Transit RRT searches run (a transit whose straight segment is free needs none).
    pub transit_searches: u64,
    /// Time in the tree search (including the transit checks made during it).
    pub search_time: Duration,
    /// Time spent planning transits (part of `search_time`).
    pub transit_time: Duration,
    /// The whole call.
    pub total_time: Duration,
}

/// A push plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The pushes, in order.
    pub steps: Vec<PlanStep>,
    /// How it was found.
    pub stats: PlanStats,
}

impl Plan {
    /// The object's expected final pose (the start for an empty plan is not known here, so
    /// `None` then).
    #[must_use]
    pub fn final_pose(&self) -> Option<Se2<Global, Object>> {
        self.steps.last().map(|s| s.expected.mean())
    }
}

/// The Exp-RRT tree for drawing: object poses, parent indices and, per node, the id of the
/// experience whose push created it.
pub type SearchTree = TreeExport<Se2<Global, Object>>;

/// A plan or the reason there is none, with the tree and the statistics either way.
#[derive(Debug, Clone)]
pub struct PlanReport {
    /// The plan.
    pub result: std::result::Result<Plan, PlanError>,
    /// The search tree (empty when a pose was invalid).
    pub tree: SearchTree,
    /// Statistics (also inside a successful plan).
    pub stats: PlanStats,
}

/// An experience prepared for planning: its poses in the push's stationary frame.
#[derive(Debug, Clone)]
struct Primitive {
    id: u32,
    mean: Se2<Stationary, Object>,
    outcome: PoseGaussian<Stationary, Object>,
    object_path: Vec<Se2<Stationary, Object>>,
    robot_path: Vec<Se2<Stationary, Robot>>,
    object_sweep: Vec<Isometry2<f64>>,
    robot_sweep: Vec<Isometry2<f64>>,
    /// `[min x, max x, min y, max y]` covering every footprint the check places.
    local_box: [f64; 4],
    /// With [`ExpRrtConfig::sigma_surface`] and a floor equal in x and y: the widened
    /// outcome's [`PoseGaussian::sigma_root`] in the stationary frame, turned into each
    /// check's frame instead of decomposing the covariance there.
    root: Option<Matrix3<f64>>,
    /// With `root`: how far from the mean position any of the 26 surface points lies, in
    /// any frame (the root's largest singular value: the points are the mean plus the root
    /// times unit vectors, and turning the frame keeps the singular values; the position
    /// rows' alone would be tighter, but cleared no more on the benchmark's plans).
    surface_spread: Option<f64>,
    /// Per run of [`SWEEP_CHUNK`] placements of `object_sweep`: their origins' centre in
    /// the stationary frame and the farthest origin's distance from it.
    object_chunks: Vec<RunDisc>,
    /// The same for `robot_sweep`.
    robot_chunks: Vec<RunDisc>,
}

/// Poses in the [`unit_pose`] form `[x, y, cos, sin]`, each component in its own array, so
/// that [`UnitMeans::score`]'s loop can be vectorised.
#[derive(Debug, Clone, Default)]
struct UnitMeans {
    x: Vec<f64>,
    y: Vec<f64>,
    c: Vec<f64>,
    s: Vec<f64>,
}

impl UnitMeans {
    fn new(poses: impl IntoIterator<Item = [f64; 4]>) -> Self {
        let mut m = Self::default();
        for [x, y, c, s] in poses {
            m.x.push(x);
            m.y.push(y);
            m.c.push(c);
            m.s.push(s);
        }
        m
    }

    /// Eq. 3's similarity of each pose composed onto `node` (both in the unit-pose form)
    /// to `target`, into `sims` (one per pose): the value of
    /// [`exp_core::similarity_raw`]`(node * pose, target, d_max)` bit for bit, for a
    /// positive `d_max` and composed poses with finite coordinates (the planner's), from
    /// the same operations in the same order. `similarity_raw`'s branches at zero distance
    /// are a select here, which lets the loop be vectorised.
    fn score(&self, sims: &mut [f64], node: [f64; 4], target: [f64; 4], d_max: f64) {
        debug_assert!(d_max > 0.0, "d_max must be positive, got {d_max}");
        assert_eq!(sims.len(), self.x.len(), "one similarity per pose");
        let n = sims.len();
        let (xs, ys, cs, ss) = (&self.x[..n], &self.y[..n], &self.c[..n], &self.s[..n]);
        let [ox, oy, c, s] = node;
        let [tx, ty, tc, ts] = target;
        for i in 0..n {
            let (mx, my, mc, ms) = (xs[i], ys[i], cs[i], ss[i]);
            let (px, py) = (ox + c * mx - s * my, oy + s * mx + c * my);
            let (pc, ps) = (c * mc - s * ms, s * mc + c * ms);
            let (dx, dy) = (px - tx, py - ty);
            let dist = (dx * dx + dy * dy).sqrt();
            let cos = (pc * tc + ps * ts).clamp(-1.0, 1.0);
            // `dist` is a square root, never -0. At zero distance the positive d_max / 0 is
            // +inf, and its product with the cosine the signed infinity `similarity_raw`
            // gives, or NaN for a zero (or NaN) cosine, where it gives 0. At a positive
            // distance the product is `similarity_raw`'s value, NaN included (a NaN
            // cosine), hence the distance in the test.
            let v = d_max / dist * cos;
            sims[i] = if dist > 0.0 || !v.is_nan() { v } else { 0.0 };
        }
    }
}

/// The disc holding the origins of a run of swept placements: centre (stationary frame)
/// and radius.
type RunDisc = (Point2<f64>, f64);

/// Placements of a swept footprint that [`ExpRrtPlanner::push_verdict`] first tries to
/// clear at once, by one clearance-field lookup for the disc holding them all.
const SWEEP_CHUNK: usize = 8;

/// Each run of [`SWEEP_CHUNK`] placements' centre and spread (see
/// [`Primitive::object_chunks`]).
fn sweep_chunks(sweep: &[Isometry2<f64>]) -> Vec<RunDisc> {
    sweep
        .chunks(SWEEP_CHUNK)
        .map(|run| {
            let sum: Vector2<f64> = run.iter().map(|i| i.translation.vector).sum();
            let center = Point2::from(sum / run.len() as f64);
            let spread = run
                .iter()
                .map(|i| (i.translation.vector - center.coords).norm())
                .fold(0.0, f64::max);
            // Above the rounding of turning the placements into the check's frame.
            (center, spread * (1.0 + 1e-9) + 1e-9)
        })
        .collect()
}

/// The outcome of one push's collision checks (see [`ExpRrtPlanner::explain_push`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PushVerdict {
    /// Every check passed.
    Free,
    /// The object at the final mean pose collides.
    MeanCollides,
    /// The object at this sigma point (1-6; 0 is the mean) collides.
    SigmaPointCollides(usize),
    /// The object at this point of the sigma ellipsoid collides (6-25 of
    /// [`exp_core::PoseGaussian::surface_points`]; the first 6 are the sigma points), with
    /// [`ExpRrtConfig::sigma_surface`].
    SurfacePointCollides(usize),
    /// The object's swept footprint collides at this sample along the push (or, from a
    /// start in contact, cuts deeper than the start).
    ObjectSweepCollides(usize),
    /// The robot's swept footprint collides at this sample along the push.
    RobotSweepCollides(usize),
}

/// The edge of the Exp-RRT tree: which experience, where it leaves the robot, and the
/// transit that leads to it.
#[derive(Debug, Clone, PartialEq)]
pub struct PushEdge {
    /// The experience id.
    pub experience: u32,
    primitive: usize,
    /// The robot's pose at the end of the push.
    pub robot_end: Se2<Global, Robot>,
    /// The transit's waypoints before the push (empty when none is needed or planned).
    pub transit: Vec<Point2<f64>>,
}

/// The Exp-RRT planner for one object (library) in one map. Build once, plan many times,
/// from many threads: it is immutable and `Sync`.
///
/// ```
/// use exp_core::rng::rng_from_seed;
/// use exp_core::{Map, Se2};
/// use exp_rrt::synthetic::{kinematic_library, KinematicSpec};
/// use exp_rrt::{ExpRrtConfig, ExpRrtPlanner};
///
/// let map = Map::from_toml_str(r#"
/// name = "two-boxes"
/// [bounds]
/// min = [0.0, 0.0]
/// max = [8.0, 8.0]
/// [[obstacles]]
/// kind = "box"
/// center = [4.0, 2.5]
/// size = [1.0, 5.0]
/// "#)?;
/// let library = kinematic_library(&KinematicSpec::default());
/// let planner = ExpRrtPlanner::new(&library, &map, ExpRrtConfig::default()).unwrap();
/// let start = Se2::new(1.5, 1.5, 0.0)?;
/// let goal = Se2::new(6.5, 1.5, 0.0)?;
/// let plan = planner.plan(start, None, goal, &mut rng_from_seed(1)).unwrap();
/// let end = plan.final_pose().unwrap();
/// assert!(end.distance(&goal) <= 0.2 && end.angle_to(&goal) <= std::f64::consts::PI / 9.0);
/// # Ok::<(), exp_core::Error>(())
/// ```
#[derive(Debug)]
pub struct ExpRrtPlanner {
    config: ExpRrtConfig,
    bounds: exp_core::Bounds,
    d_max: f64,
    checker: MapChecker,
    object: PlacedShape,
    robot: PlacedShape,
    /// The robot's footprint grown by [`ExpRrtConfig::push_robot_clearance_m`], checked
    /// along pushes.
    robot_pushing: PlacedShape,
    primitives: Vec<Primitive>,
    /// The primitives' means in the [`unit_pose`] form, in their order: the extender
    /// scores all of them against every sample ([`UnitMeans::score`]).
    unit_means: UnitMeans,
    filtered_out: Vec<u32>,
    /// The farthest any usable experience moves the object's mean, metres.
    reach_m: f64,
    /// The distance from the object's origin to its footprint's boundary, metres: the
    /// guide's clearance ([`crate::guide`]).
    origin_radius: f64,
    /// The last guides built, by goal: re-plans toward one goal share one.
    guide_cache: Mutex<Vec<([u64; 2], Arc<GuideField>)>>,
}

impl ExpRrtPlanner {
    /// Prepares a planner: validates the library, the map and the configuration, filters
    /// out high-variance experiences, and precomputes every experience's swept poses.
    pub fn new(library: &Library, map: &Map, config: ExpRrtConfig) -> Result<Self> {
        config.validate()?;
        library.validate()?;
        map.validate()?;
        let object = PlacedShape::new(&library.object_footprint);
        let robot = PlacedShape::new(&library.robot_footprint);
        let robot_pushing = if config.push_robot_clearance_m > 0.0 {
            PlacedShape::new(
                &library
                    .robot_footprint
                    .inflated(config.push_robot_clearance_m),
            )
        } else {
            robot.clone()
        };
        let mut primitives = Vec::new();
        let mut filtered_out = Vec::new();
        for e in &library.experiences {
            let outcome = e.outcome_gaussian();
            if config.variance_filter.is_some_and(|f| !f.accepts(&outcome)) {
                filtered_out.push(e.id);
                continue;
            }
            primitives.push(Primitive::new(e, outcome, &object, &robot_pushing, &config));
        }
        if primitives.is_empty() {
            return Err(Error::NoUsableExperience {
                total: library.experiences.len(),
                filtered: filtered_out.len(),
            });
        }
        let origin_radius = origin_radius(&object);
        Ok(Self {
            d_max: config.d_max.unwrap_or_else(|| map.diagonal()),
            bounds: map.bounds,
            checker: MapChecker::new(map),
            object,
            robot,
            robot_pushing,
            reach_m: primitives
                .iter()
                .map(|p| p.mean.position().coords.norm())
                .fold(0.0, f64::max),
            origin_radius,
            guide_cache: Mutex::new(Vec::new()),
            unit_means: UnitMeans::new(primitives.iter().map(|p| unit_pose(&p.mean))),
            primitives,
            filtered_out,
            config,
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &ExpRrtConfig {
        &self.config
    }

    /// d_max of Eq. 3 in use.
    #[must_use]
    pub fn d_max(&self) -> f64 {
        self.d_max
    }

    /// The accelerated map checker.
    #[must_use]
    pub fn checker(&self) -> &MapChecker {
        &self.checker
    }

    /// Ids of the experiences the planner uses, in library order.
    #[must_use]
    pub fn usable_experiences(&self) -> Vec<u32> {
        self.primitives.iter().map(|p| p.id).collect()
    }

    /// Where each usable experience would leave the object's mean, pushed from `from`: `(id,
    /// projected mean)` in library order. With [`Self::check_push`] this lets execution
    /// choose, from where the object really is, the push that lands nearest its plan's next
    /// pose (plan tracking) instead of the planned push from the planned pose.
    #[must_use]
    pub fn projected_means(&self, from: &Se2<Global, Object>) -> Vec<(u32, Se2<Global, Object>)> {
        let g_s: Se2<Global, Stationary> = from.retag();
        self.primitives
            .iter()
            .map(|p| (p.id, g_s * p.mean))
            .collect()
    }

    /// Ids of the experiences the variance filter left out.
    #[must_use]
    pub fn filtered_out(&self) -> &[u32] {
        &self.filtered_out
    }

    /// Whether the object may rest at `pose`: inside the bounds, clear of obstacles.
    pub fn check_object_pose(&self, pose: &Se2<Global, Object>) -> Result<(), PoseProblem> {
        let b = &self.bounds;
        if !(pose.x() >= b.min[0]
            && pose.x() <= b.max[0]
            && pose.y() >= b.min[1]
            && pose.y() <= b.max[1])
        {
            return Err(PoseProblem::OutsideBounds);
        }
        if self.checker.collides(&self.object, pose.isometry()) {
            return Err(PoseProblem::Collides);
        }
        Ok(())
    }

    /// Whether the robot may stand at `pose` with the object at `object`: inside the bounds,
    /// clear of obstacles, overlapping the object by no more than the contact tolerance.
    pub fn check_robot_pose(
        &self,
        pose: &Se2<Global, Robot>,
        object: &Se2<Global, Object>,
    ) -> Result<(), PoseProblem> {
        let b = &self.bounds;
        if !(pose.x() >= b.min[0]
            && pose.x() <= b.max[0]
            && pose.y() >= b.min[1]
            && pose.y() <= b.max[1])
        {
            return Err(PoseProblem::OutsideBounds);
        }
        if self.checker.collides(&self.robot, pose.isometry()) {
            return Err(PoseProblem::Collides);
        }
        let depth = match exp_core::parry2d::query::contact(
            pose.isometry(),
            self.robot.shape.as_ref(),
            object.isometry(),
            self.object.shape.as_ref(),
            0.0,
        ) {
            Ok(Some(c)) => -c.dist,
            Ok(None) => 0.0,
            Err(_) => f64::INFINITY,
        };
        if depth > self.config.transit.contact_tolerance_m {
            return Err(PoseProblem::OverlapsObject);
        }
        Ok(())
    }

    /// Whether pushing with `experience` from `object_start` is collision-free (sigma points
    /// and swept footprints; not the transit). `None` if the planner does not use that
    /// experience. Execution uses it to re-check the rest of a plan.
    #[must_use]
    pub fn check_push(&self, experience: u32, object_start: &Se2<Global, Object>) -> Option<bool> {
        self.explain_push(experience, object_start)
            .map(|v| v == PushVerdict::Free)
    }

    /// Why pushing with `experience` from `object_start` is or is not collision-free: the
    /// first of the planner's checks that fails, in this order: final mean, sigma points
    /// (and the surface points), the object's sweep, the robot's sweep. (The search itself
    /// tests the robot's start first, with the same free or not free.) `None` if the
    /// planner does not use that experience. For diagnosing a start from which "the tree
    /// cannot grow".
    #[must_use]
    pub fn explain_push(
        &self,
        experience: u32,
        object_start: &Se2<Global, Object>,
    ) -> Option<PushVerdict> {
        let i = self.primitives.iter().position(|p| p.id == experience)?;
        let mut counters = Counters::default();
        let depth = self.start_contact(object_start);
        Some(self.push_verdict(i, &object_start.retag(), depth, &mut counters, false))
    }

    /// One random sample of the search: a uniform pose in the map bounds, redrawn (up to
    /// 1,000 times) while the object's footprint there collides when
    /// [`ExpRrtConfig::free_samples`] is set.
    pub fn sample_object_pose(&self, rng: &mut DetRng) -> Se2<Global, Object> {
        let b = &self.bounds;
        let mut draw = || {
            Se2::<Global, Object>::new_unchecked(
                rng.random_range(b.min[0]..=b.max[0]),
                rng.random_range(b.min[1]..=b.max[1]),
                rng.random_range(-PI..=PI),
            )
        };
        let mut s = draw();
        if self.config.free_samples {
            for _ in 0..1000 {
                if !self.checker.collides(&self.object, s.isometry()) {
                    break;
                }
                s = draw();
            }
        }
        s
    }

    /// Whether the robot's bounding disc at `robot` keeps the transit's object clearance
    /// ([`TransitConfig::object_clearance_m`]) from the object at `object`. A transit from
    /// a closer start may come as close as its start within
    /// [`crate::transit::TRANSIT_END_ZONE_M`] of it (see [`DiscSpace::for_transit`]), so
    /// execution backs the robot off after a push until this holds, where the way behind
    /// is clear.
    #[must_use]
    pub fn robot_clear_of_object(
        &self,
        robot: &Se2<Global, Robot>,
        object: &Se2<Global, Object>,
    ) -> bool {
        let clearance = self.config.transit.object_clearance_m.max(0.0);
        let p = robot.position();
        crate::collision::segment_signed_depth(
            &p,
            &p,
            self.robot.radius,
            self.object.shape.as_ref(),
            object.isometry(),
            clearance + 0.01,
        ) <= -clearance + 1e-9
    }

    /// The distance from the robot's footprint at `pose` to the nearest obstacle or the
    /// bounds, metres, capped at `max` (0 in contact; see [`MapChecker::clearance`]).
    #[must_use]
    pub fn robot_clearance(&self, pose: &Se2<Global, Robot>, max: f64) -> f64 {
        self.checker.clearance(&self.robot, pose.isometry(), max)
    }

    /// The distance between the robot's footprint at `robot` and the object's at
    /// `object`, metres (0 when they touch or overlap, or if parry2d cannot compute it for
    /// the two shapes).
    #[must_use]
    pub fn robot_object_gap(
        &self,
        robot: &Se2<Global, Robot>,
        object: &Se2<Global, Object>,
    ) -> f64 {
        exp_core::parry2d::query::distance(
            robot.isometry(),
            self.robot.shape.as_ref(),
            object.isometry(),
            self.object.shape.as_ref(),
        )
        .unwrap_or(0.0)
    }

    /// The largest distance from the object's origin to its footprint, metres.
    #[must_use]
    pub fn object_radius(&self) -> f64 {
        self.object.radius
    }

    /// The robot footprint's bounding radius about its origin, metres (the transits' disc).
    #[must_use]
    pub fn robot_radius(&self) -> f64 {
        self.robot.radius
    }

    /// The distance from the object footprint at `pose` to the nearest obstacle or the
    /// bounds, metres, capped at `max` (0 in contact; see [`MapChecker::clearance`]).
    #[must_use]
    pub fn object_clearance(&self, pose: &Se2<Global, Object>, max: f64) -> f64 {
        self.checker.clearance(&self.object, pose.isometry(), max)
    }

    /// The penetration depth of the object footprint at `pose` into the obstacles and
    /// bounds, metres (0 when clear).
    #[must_use]
    pub fn object_penetration(&self, pose: &Se2<Global, Object>) -> f64 {
        self.checker.penetration(&self.object, pose.isometry())
    }

    /// A collision-free robot transit from `from` to `to` with the object resting at
    /// `object` (straight segments between the returned poses, `from` first, `to` last),
    /// or `None` if none was found within the transit node budget. Execution uses it to
    /// find that "the next transit is blocked".
    #[must_use]
    pub fn plan_transit(
        &self,
        from: &Se2<Global, Robot>,
        to: &Se2<Global, Robot>,
        object: &Se2<Global, Object>,
        rng: &mut DetRng,
    ) -> Option<Vec<Se2<Global, Robot>>> {
        let mut counters = Counters::default();
        self.transit_points(
            from,
            to,
            object,
            self.config.transit.max_nodes,
            rng,
            (&mut counters, None),
        )
        .map(|pts| self.transit_poses(&pts, from, to))
    }

    /// The poses of a transit's points: the headings of `from` and `to` held along an
    /// escape or approach segment (see [`ExpRrtPlanner::transit_points`]), turned gradually
    /// in between.
    fn transit_poses(
        &self,
        points: &[Point2<f64>],
        from: &Se2<Global, Robot>,
        to: &Se2<Global, Robot>,
    ) -> Vec<Se2<Global, Robot>> {
        let mut poses = polyline_poses(points, from, to);
        let n = poses.len();
        if n >= 3 && self.disc_hits_map(&from.position()) {
            poses[1] = Se2::new_unchecked(poses[1].x(), poses[1].y(), from.theta());
        }
        if n >= 3 && self.disc_hits_map(&to.position()) {
            poses[n - 2] = Se2::new_unchecked(poses[n - 2].x(), poses[n - 2].y(), to.theta());
        }
        poses
    }

    /// Whether the robot's bounding disc at `p`, grown by the transit's obstacle clearance,
    /// touches an obstacle or leaves the bounds.
    fn disc_hits_map(&self, p: &Point2<f64>) -> bool {
        self.checker.segment_collides(
            p,
            p,
            self.robot.radius + self.config.transit.obstacle_clearance_m.max(0.0),
        )
    }

    /// Where the robot standing at `pose` (its footprint clear, its bounding disc grown by
    /// the obstacle clearance not) can move straight, without turning, to a spot where the
    /// disc is clear: of 16 directions, at the least distance of 5-40 cm that any of them
    /// reaches, the one whose way keeps the robot's own footprint farthest from the
    /// obstacles (clearance counted up to [`DISC_ESCAPE_MARGIN_M`], ties to the first
    /// direction counter-clockwise from +x; checked every 2 cm). Along the way the
    /// footprint keeps that margin, or what it has at the start if that is less: an escape
    /// that grazes a table with no margin is one the robot's tracking error turns into a
    /// collision. Where no way keeps it there is no escape (and no transit): measured on
    /// the 240-pair benchmark, falling back to the clearest merely collision-free way cost
    /// 5 points of success (70.8% against 75.8%) for 36 collisions either way.
    fn disc_escape(
        &self,
        pose: &Se2<Global, Robot>,
        object: &Se2<Global, Object>,
        space: &DiscSpace<'_>,
    ) -> Option<Point2<f64>> {
        if self.check_robot_pose(pose, object).is_err() {
            return None;
        }
        let clearance = |q: &Point2<f64>| {
            self.checker.clearance(
                &self.robot,
                Se2::<Global, Robot>::new_unchecked(q.x, q.y, pose.theta()).isometry(),
                DISC_ESCAPE_MARGIN_M,
            )
        };
        let keep = clearance(&pose.position()) - 1e-9;
        self.disc_escape_keeping(pose, object, space, keep, &clearance)
    }

    /// [`Self::disc_escape`] with the footprint's clearance never below `needed` along the
    /// way.
    fn disc_escape_keeping(
        &self,
        pose: &Se2<Global, Robot>,
        object: &Se2<Global, Object>,
        space: &DiscSpace<'_>,
        needed: f64,
        clearance: &dyn Fn(&Point2<f64>) -> f64,
    ) -> Option<Point2<f64>> {
        for d in [0.05, 0.1, 0.15, 0.2, 0.3, 0.4] {
            let mut best: Option<(f64, Point2<f64>)> = None;
            for k in 0..16 {
                let a = f64::from(k) * std::f64::consts::TAU / 16.0;
                let p = pose.position() + Vector2::new(a.cos(), a.sin()) * d;
                if !space.point_free(&p) || !space.object_segment_free(&pose.position(), &p) {
                    continue;
                }
                let n = (d / 0.02).ceil() as usize;
                let mut least = f64::INFINITY;
                for j in 1..=n {
                    let q = pose.position() + (p - pose.position()) * (j as f64 / n as f64);
                    if self
                        .check_robot_pose(&Se2::new_unchecked(q.x, q.y, pose.theta()), object)
                        .is_err()
                    {
                        least = f64::NEG_INFINITY;
                        break;
                    }
                    least = least.min(clearance(&q));
                    if least < needed {
                        break;
                    }
                }
                if least >= needed && best.is_none_or(|(b, _)| least > b) {
                    best = Some((least, p));
                }
            }
            if let Some((_, p)) = best {
                return Some(p);
            }
        }
        None
    }

    /// The transit's points. The transit planner models the robot by its bounding disc,
    /// grown by [`TransitConfig::obstacle_clearance_m`] against the map; a robot whose own
    /// footprint stands clear but whose grown disc overlaps an obstacle (a square robot
    /// backed into a corner, or parked next to a table) first escapes straight, without
    /// turning, to where the grown disc is clear ([`ExpRrtPlanner::disc_escape`]); a push start like that is approached
    /// the same way, in reverse. With `legs`, the detours' first legs are kept for the
    /// transits that follow from the same start ([`ViaLegs`]).
    fn transit_points(
        &self,
        from: &Se2<Global, Robot>,
        to: &Se2<Global, Robot>,
        object: &Se2<Global, Object>,
        max_nodes: usize,
        rng: &mut DetRng,
        (counters, legs): (&mut Counters, Option<&mut ViaLegs>),
    ) -> Option<Vec<Point2<f64>>> {
        let started = Instant::now();
        let (a, b) = (from.position(), to.position());
        let space = DiscSpace::for_transit(
            &self.checker,
            self.robot.radius,
            &self.object.shape,
            *object.isometry(),
            self.config.transit.object_clearance_m,
            &a,
            &b,
        )
        .with_obstacle_clearance(self.config.transit.obstacle_clearance_m);
        let escape = |pose: &Se2<Global, Robot>| {
            let p = pose.position();
            if self.disc_hits_map(&p) {
                self.disc_escape(pose, object, &space)
            } else {
                Some(p)
            }
        };
        // The push start's escape only where the robot's has one: a transit needs both.
        let result = escape(from)
            .and_then(|a2| Some((a2, escape(to)?)))
            .and_then(|(a2, b2)| {
                let core = if space.segment_free(&a2, &b2) {
                    Some(vec![a2, b2])
                } else {
                    counters.transit_searches += 1;
                    detour_within(&space, a2, b2, &self.config.transit, max_nodes, rng, legs)
                }?;
                let mut pts = Vec::with_capacity(core.len() + 2);
                if a2 != a {
                    pts.push(a);
                }
                pts.extend(core);
                if b2 != b {
                    pts.push(b);
                }
                Some(pts)
            });
        counters.transit_time += started.elapsed();
        result
    }

    /// Plans pushes taking the object from `object_start` into the goal region around
    /// `goal`. With `robot_start`, the first push is preceded by a transit from there.
    pub fn plan(
        &self,
        object_start: Se2<Global, Object>,
        robot_start: Option<Se2<Global, Robot>>,
        goal: Se2<Global, Object>,
        rng: &mut DetRng,
    ) -> std::result::Result<Plan, PlanError> {
        self.plan_detailed(object_start, robot_start, goal, rng)
            .result
    }

    /// [`ExpRrtPlanner::plan`], also returning the search tree and the statistics when no
    /// plan is found.
    pub fn plan_detailed(
        &self,
        object_start: Se2<Global, Object>,
        robot_start: Option<Se2<Global, Robot>>,
        goal: Se2<Global, Object>,
        rng: &mut DetRng,
    ) -> PlanReport {
        self.plan_searching(object_start, robot_start, goal, rng, true, None)
    }

    /// [`ExpRrtPlanner::plan`] with a smaller tree: at most `max_nodes` nodes (and 20
    /// iterations per node), or the configuration's limits where those are lower (a
    /// larger `max_nodes` plans as [`ExpRrtPlanner::plan`] does). For a
    /// search expected to be short that should give up quickly when it is not, such as
    /// the way back onto a plan being followed.
    pub fn plan_within(
        &self,
        object_start: Se2<Global, Object>,
        robot_start: Option<Se2<Global, Robot>>,
        goal: Se2<Global, Object>,
        max_nodes: usize,
        rng: &mut DetRng,
    ) -> std::result::Result<Plan, PlanError> {
        self.plan_searching(object_start, robot_start, goal, rng, true, Some(max_nodes))
            .result
    }

    /// [`ExpRrtPlanner::plan_detailed`]; with `transit_precheck` false, every candidate's
    /// push is checked before a transit known to fail rejects it (the tests compare the
    /// two); with `node_limit`, at most that many nodes (see
    /// [`ExpRrtPlanner::plan_within`]).
    // One linear story: validate, search, assemble the steps; splitting it would only move
    // the shared locals into a struct.
    #[allow(clippy::too_many_lines)]
    fn plan_searching(
        &self,
        object_start: Se2<Global, Object>,
        robot_start: Option<Se2<Global, Robot>>,
        goal: Se2<Global, Object>,
        rng: &mut DetRng,
        transit_precheck: bool,
        node_limit: Option<usize>,
    ) -> PlanReport {
        let started = Instant::now();
        let empty_tree = || SearchTree {
            states: Vec::new(),
            parents: Vec::new(),
            payload_ids: Vec::new(),
        };
        let invalid = |role, pose: [f64; 3], problem| PlanReport {
            result: Err(PlanError::InvalidPose {
                role,
                pose,
                problem,
            }),
            tree: empty_tree(),
            stats: PlanStats::default(),
        };
        // A start touching an obstacle within the tolerance is planned from in contact mode.
        let start_depth = self.start_contact(&object_start);
        if start_depth.is_none()
            && let Err(p) = self.check_object_pose(&object_start)
        {
            return invalid(PoseRole::ObjectStart, object_start.to_array(), p);
        }
        if let Err(p) = self.check_object_pose(&goal) {
            return invalid(PoseRole::ObjectGoal, goal.to_array(), p);
        }
        if let Some(r) = &robot_start
            && let Err(p) = self.check_robot_pose(r, &object_start)
        {
            return invalid(PoseRole::RobotStart, r.to_array(), p);
        }

        let goal_region = PoseGoal {
            goal,
            tol_m: self.config.goal_tolerance_m,
            tol_rad: self.config.goal_tolerance_rad,
        };
        let sampler = GuidedSampler {
            planner: self,
            goal,
            field: None,
            seen: Vec::new(),
            frontier: Frontier::new(),
        };
        let extender = PushExtender {
            planner: self,
            robot_start,
            tried: Vec::new(),
            words: self.primitives.len().div_ceil(64),
            untried: self.primitives.len() as u64,
            sims: vec![0.0; self.primitives.len()],
            goal: goal_region,
            transit_cache: Vec::new(),
            transit_precheck,
            via_legs: ViaLegs::default(),
            counters: Counters::default(),
            start_depth,
        };
        let max_nodes = node_limit.map_or(self.config.max_nodes, |n| n.min(self.config.max_nodes));
        let max_iterations = self
            .config
            .max_iterations
            .unwrap_or(self.config.max_nodes as u64 * 20);
        // A tighter node limit brings its own iteration limit (20 per node); a looser one
        // leaves the configuration's.
        let max_iterations = if max_nodes < self.config.max_nodes {
            max_iterations.min(max_nodes as u64 * 20)
        } else {
            max_iterations
        };
        let object = &self.object;
        let checker = &self.checker;
        let validity = move |p: &Se2<Global, Object>| {
            !checker.collides(object, p.isometry())
                || (start_depth.is_some() && p.to_array() == object_start.to_array())
        };
        let mut rrt = Rrt::new(
            sampler,
            SimilarityIndex::<Global, Object>::new(&self.bounds, self.d_max),
            extender,
            goal_region,
        )
        .with_validity(validity)
        .with_goal_bias(self.config.goal_bias)
        .with_termination((
            NodeLimit(max_nodes),
            (
                IterationLimit(max_iterations),
                self.config.deadline.map(Deadline),
            ),
        ));
        let search = rrt.solve(object_start, rng);
        let counters = rrt.extender.counters;
        let mut stats = PlanStats {
            nodes: search.tree.len(),
            iterations: search.iterations,
            collision_checks: counters.full_checks,
            broad_phase_clear: counters.broad_phase_clear,
            shape_checks: counters.shape_checks,
            bulk_clears: counters.bulk_clears.iter().sum(),
            transit_rejections: counters.transit_rejections,
            transit_searches: counters.transit_searches,
            search_time: search.elapsed,
            transit_time: counters.transit_time,
            total_time: Duration::ZERO,
        };
        let tree = search.tree.export(|e: &PushEdge| e.experience);
        let result = match search.path() {
            Ok(path) => {
                let mut steps = Vec::with_capacity(path.edges.len());
                let mut robot_before = robot_start;
                for (k, edge) in path.edges.iter().enumerate() {
                    let prim = &self.primitives[edge.primitive];
                    let g_s: Se2<Global, Stationary> = path.states[k].retag();
                    let robot_path: Vec<Se2<Global, Robot>> =
                        prim.robot_path.iter().map(|p| g_s * *p).collect();
                    let transit = match robot_before {
                        Some(from) if !edge.transit.is_empty() => {
                            self.transit_poses(&edge.transit, &from, &robot_path[0])
                        }
                        _ => Vec::new(),
                    };
                    robot_before = Some(edge.robot_end);
                    steps.push(PlanStep {
                        experience: edge.experience,
                        object_start: path.states[k],
                        expected: prim.outcome.transformed(&g_s),
                        object_path: prim.object_path.iter().map(|p| g_s * *p).collect(),
                        robot_path,
                        transit,
                    });
                }
                stats.total_time = started.elapsed();
                Ok(Plan { steps, stats })
            }
            Err(failure) => {
                stats.total_time = started.elapsed();
                Err(PlanError::NotFound {
                    failure,
                    nodes: search.tree.len(),
                    best: search.best.map(|(id, _)| {
                        let pose = *search.tree.state(id);
                        Approach {
                            pose,
                            distance_m: pose.distance(&goal),
                            angle_rad: pose.angle_to(&goal),
                        }
                    }),
                })
            }
        };
        PlanReport {
            result,
            tree,
            stats,
        }
    }

    /// The full collision check of primitive `i` pushed from `g_s`: true if free. With
    /// `start_depth` (a start in contact that deep, see [`ExpRrtPlanner::start_contact`]) the
    /// object's swept footprint may touch what the start touches but never cut deeper; the
    /// outcome (mean and sigma points) and the robot's sweep must be clear as always.
    fn push_free(
        &self,
        i: usize,
        g_s: &Se2<Global, Stationary>,
        start_depth: Option<f64>,
        c: &mut Counters,
    ) -> bool {
        self.push_verdict(i, g_s, start_depth, c, true) == PushVerdict::Free
    }

    /// [`ExpRrtPlanner::push_free`] with the first check that failed. With
    /// `robot_start_first`, the robot where the push begins is tested before the outcome:
    /// the same verdict whether free or not, but not always the same first failure. In
    /// the benchmark's searches, 1 push check in 5 that passes the broad phase fails
    /// there, where the robot would stand between the object and the furniture, and all
    /// but 0.3% of the pushes whose robot sweep collides collide at its start (4
    /// objects, 3 maps, 2 trials each, at a212a8c); tested after the outcome's 27
    /// placements, it was found last.
    fn push_verdict(
        &self,
        i: usize,
        g_s: &Se2<Global, Stationary>,
        start_depth: Option<f64>,
        c: &mut Counters,
        robot_start_first: bool,
    ) -> PushVerdict {
        c.full_checks += 1;
        let prim = &self.primitives[i];
        let iso = g_s.isometry();
        if self.broad_phase_clear(prim, iso) {
            c.broad_phase_clear += 1;
            return PushVerdict::Free;
        }
        // Whether `shape` at `at` collides or, with `allowed`, cuts deeper than that.
        let mut hits = |shape: &PlacedShape, at: &Isometry2<f64>| {
            c.shape_checks += 1;
            self.checker.collides(shape, at)
        };
        // The placement the robot sweep's test would make first, to the same bits.
        if robot_start_first
            && let Some(start) = prim.robot_sweep.first()
            && hits(&self.robot_pushing, &(iso * start))
        {
            return PushVerdict::RobotSweepCollides(0);
        }
        // Then the final mean: the likeliest to collide of the outcome's placements.
        let mean = *g_s * prim.mean;
        if hits(&self.object, mean.isometry()) {
            return PushVerdict::MeanCollides;
        }
        if self.config.check_sigma_points {
            // Widened in the global frame, as verify and execution's monitoring widen it.
            let expected = || {
                outcome_floored(
                    &prim.outcome.transformed(g_s),
                    &self.config.outcome_floor_std,
                )
            };
            // The sigma points, then (with `sigma_surface`) the 20 more points of their
            // ellipsoid: `surface_points` begins with the 6 sigma points, in their order,
            // so one square root of the covariance serves both.
            if self.config.sigma_surface {
                // All 26 clear at once where the field shows the disc holding them clear.
                let all_clear = prim.surface_spread.is_some_and(|spread| {
                    self.checker
                        .all_clear_within(&self.object, &mean.position(), spread)
                });
                if all_clear {
                    c.bulk_clears[0] += 1;
                } else {
                    // With the root, made one at a time: the test stops at the first
                    // that collides.
                    let points = prim.root.as_ref().map(|root| {
                        // The stationary frame's root turned into the global frame: the same
                        // points as the widened global distribution's (to rounding), with no
                        // eigen-decomposition.
                        let (c, s) = (iso.rotation.re, iso.rotation.im);
                        let j = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
                        PoseGaussian::surface_points_iter(&mean, &(j * root * j.transpose()))
                    });
                    let fallback = points
                        .is_none()
                        .then(|| expected().surface_points(self.config.sigma));
                    let points = points
                        .into_iter()
                        .flatten()
                        .chain(fallback.into_iter().flatten());
                    for (k, pose) in points.enumerate() {
                        if hits(&self.object, pose.isometry()) {
                            return if k < 6 {
                                PushVerdict::SigmaPointCollides(k + 1)
                            } else {
                                PushVerdict::SurfacePointCollides(k)
                            };
                        }
                    }
                }
            } else {
                for (k, sp) in expected().sigma_points(self.config.sigma)[1..]
                    .iter()
                    .enumerate()
                {
                    if hits(&self.object, sp.pose.isometry()) {
                        return PushVerdict::SigmaPointCollides(k + 1);
                    }
                }
            }
        }
        let sweep_allowed = start_depth.map(|d0| d0 + 1e-4);
        if let Some(k) = self.sweep_hit(
            &self.object,
            iso,
            (&prim.object_sweep, &prim.object_chunks),
            sweep_allowed,
            1,
            c,
        ) {
            return PushVerdict::ObjectSweepCollides(k);
        }
        if let Some(k) = self.sweep_hit(
            &self.robot_pushing,
            iso,
            (&prim.robot_sweep, &prim.robot_chunks),
            None,
            2,
            c,
        ) {
            return PushVerdict::RobotSweepCollides(k);
        }
        PushVerdict::Free
    }

    /// The broad phase of [`ExpRrtPlanner::push_verdict`]: whether the box around
    /// everything its checks would place, `prim` placed by `iso`, is clear of obstacles.
    fn broad_phase_clear(&self, prim: &Primitive, iso: &Isometry2<f64>) -> bool {
        let [x0, x1, y0, y1] = prim.local_box;
        let corners = [(x0, y0), (x1, y0), (x0, y1), (x1, y1)]
            .map(|(x, y)| iso.transform_point(&Point2::new(x, y)));
        let (mut lo, mut hi) = (corners[0], corners[0]);
        for p in &corners[1..] {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        self.checker.region_clear(&Aabb::new(lo, hi))
    }

    /// The first of `placements` (in the stationary frame, placed by `iso`; `chunks` their
    /// runs' discs, [`sweep_chunks`]) at which `shape` collides or, with `allowed`, cuts
    /// deeper than that. Each run of
    /// [`SWEEP_CHUNK`] placements is first cleared at once where the clearance field shows
    /// the disc holding it clear (not with `allowed`: a start in contact), and tested one
    /// by one otherwise. `kind` indexes [`Counters::bulk_clears`].
    fn sweep_hit(
        &self,
        shape: &PlacedShape,
        iso: &Isometry2<f64>,
        (placements, chunks): (&[Isometry2<f64>], &[RunDisc]),
        allowed: Option<f64>,
        kind: usize,
        c: &mut Counters,
    ) -> Option<usize> {
        debug_assert_eq!(chunks.len(), placements.len().div_ceil(SWEEP_CHUNK));
        for (run, (run_placements, (center, spread))) in
            placements.chunks(SWEEP_CHUNK).zip(chunks).enumerate()
        {
            if allowed.is_none()
                && self
                    .checker
                    .all_clear_within(shape, &(iso * center), *spread)
            {
                c.bulk_clears[kind] += 1;
                continue;
            }
            for (j, local) in run_placements.iter().enumerate() {
                c.shape_checks += 1;
                let at = iso * local;
                let hit = match allowed {
                    None => self.checker.collides(shape, &at),
                    Some(d) => self.checker.penetration(shape, &at) > d,
                };
                if hit {
                    return Some(run * SWEEP_CHUNK + j);
                }
            }
        }
        None
    }

    /// The penetration depth of the object at `pose` when it is inside the bounds and
    /// touches obstacles no deeper than [`ExpRrtConfig::start_contact_tolerance_m`]: a start
    /// to plan from in contact. `None` when the pose is clear, or too deep, or outside.
    fn start_contact(&self, pose: &Se2<Global, Object>) -> Option<f64> {
        let tol = self.config.start_contact_tolerance_m;
        if tol <= 0.0 || !self.checker.collides(&self.object, pose.isometry()) {
            return None;
        }
        let b = &self.bounds;
        if !(pose.x() >= b.min[0]
            && pose.x() <= b.max[0]
            && pose.y() >= b.min[1]
            && pose.y() <= b.max[1])
        {
            return None;
        }
        let d = self.checker.penetration(&self.object, pose.isometry());
        (d <= tol).then_some(d)
    }
}

impl Primitive {
    fn new(
        e: &exp_core::Experience,
        outcome: PoseGaussian<Stationary, Object>,
        object: &PlacedShape,
        robot: &PlacedShape,
        config: &ExpRrtConfig,
    ) -> Self {
        let seq = &e.sequence;
        let origin: Se2<Global, Stationary> = Se2::identity();
        let (object_path, robot_path): LocalPaths = seq
            .poses_from(&origin)
            .map(|(o, r)| (o.retag(), r.retag()))
            .unzip();
        let object_sweep = subdivide(&object_path, object.radius, config.collision_step_m);
        let robot_sweep = subdivide(&robot_path, robot.radius, config.collision_step_m);
        let mut bx = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut cover = |p: &exp_core::na::Vector2<f64>, r: f64| {
            bx[0] = bx[0].min(p.x - r);
            bx[1] = bx[1].max(p.x + r);
            bx[2] = bx[2].min(p.y - r);
            bx[3] = bx[3].max(p.y + r);
        };
        for iso in &object_sweep {
            cover(&iso.translation.vector, object.radius);
        }
        for iso in &robot_sweep {
            cover(&iso.translation.vector, robot.radius);
        }
        // The sigma points of the projected distribution lie within c = sqrt((3 + kappa)
        // lambda_max) of the mean in position and in angle, whatever the frame, so their
        // footprints lie within radius + c (1 + radius) of the mean position.
        // The widened covariance's largest eigenvalue, which no rotation changes.
        let checked = outcome_floored(&outcome, &config.outcome_floor_std);
        let lambda_max = SymmetricEigen::new(*checked.covariance())
            .eigenvalues
            .max()
            .max(0.0);
        let c = ((3.0 + config.sigma.kappa) * lambda_max).sqrt();
        let mean = outcome.mean();
        cover(
            &mean.position().coords,
            object.radius + c * (1.0 + object.radius) + 1e-9,
        );
        let floor = &config.outcome_floor_std;
        let root = (config.check_sigma_points && config.sigma_surface && floor[0] == floor[1])
            .then(|| checked.sigma_root(config.sigma));
        let surface_spread = root.map(|r| {
            let largest = SymmetricEigen::new(r.transpose() * r)
                .eigenvalues
                .max()
                .max(0.0)
                .sqrt();
            largest * (1.0 + 1e-9) + 1e-9
        });
        let object_chunks = sweep_chunks(&object_sweep);
        let robot_chunks = sweep_chunks(&robot_sweep);
        Self {
            id: e.id,
            mean,
            outcome,
            object_path,
            robot_path,
            object_sweep,
            robot_sweep,
            local_box: bx,
            root,
            surface_spread,
            object_chunks,
            robot_chunks,
        }
    }
}

/// `outcome` with independent standard deviations `floor_std` added in quadrature (the
/// covariance plus `diag(floor_std^2)`); `outcome` itself when they are all 0.
/// (`floor_std` is validated finite and non-negative with the configuration.)
#[must_use]
pub(crate) fn outcome_floored<A, B>(
    outcome: &PoseGaussian<A, B>,
    floor_std: &[f64; 3],
) -> PoseGaussian<A, B> {
    if floor_std.iter().all(|v| *v == 0.0) {
        return *outcome;
    }
    outcome.with_added_std(floor_std).unwrap_or(*outcome)
}

/// A push's object and robot poses in its stationary frame.
type LocalPaths = (Vec<Se2<Stationary, Object>>, Vec<Se2<Stationary, Robot>>);

/// The poses of a trajectory with intermediate ones inserted (along the SE(2) geodesic) so
/// that no point within `radius` of the body origin moves more than `step` between two
/// consecutive poses.
#[must_use]
pub fn subdivide<A, B>(path: &[Se2<A, B>], radius: f64, step: f64) -> Vec<Isometry2<f64>> {
    let mut out = Vec::with_capacity(path.len() * 2);
    let Some(first) = path.first() else {
        return out;
    };
    out.push(*first.isometry());
    for w in path.windows(2) {
        let n = motion_bound(&w[0], &w[1], radius) / step;
        let n = (n.ceil() as usize).max(1);
        for k in 1..=n {
            out.push(*w[0].interpolate(&w[1], k as f64 / n as f64).isometry());
        }
    }
    out
}

/// An upper bound on how far any point within `radius` of the body origin moves between
/// two poses along the SE(2) geodesic: the arc length of the origin's path plus
/// `radius * |dtheta|`. For the geodesic (a circular arc) the origin's arc is at most
/// `chord * (dtheta / 2) / sin(dtheta / 2)`.
#[must_use]
pub fn motion_bound<A, B>(a: &Se2<A, B>, b: &Se2<A, B>, radius: f64) -> f64 {
    let chord = a.distance(b);
    let dtheta = a.angle_to(b);
    let half = dtheta / 2.0;
    let arc = if half > 1e-9 {
        chord * half / half.sin()
    } else {
        chord
    };
    arc + radius * dtheta
}

#[derive(Debug, Clone, Copy, Default)]
struct Counters {
    full_checks: u64,
    broad_phase_clear: u64,
    shape_checks: u64,
    /// Bulk clears of a push's outcome points, of runs of its object sweep and of its
    /// robot sweep.
    bulk_clears: [u64; 3],
    transit_rejections: u64,
    transit_searches: u64,
    transit_cache_hits: u64,
    transit_time: Duration,
}

/// The distance from a footprint's origin to its boundary, metres (0 when the origin lies
/// outside it).
fn origin_radius(object: &PlacedShape) -> f64 {
    let origin = Point2::origin();
    let proj = object.shape.project_local_point(&origin, false);
    if proj.is_inside {
        (proj.point - origin).norm()
    } else {
        0.0
    }
}

impl ExpRrtPlanner {
    /// The guide toward `goal` ([`crate::guide`]), built once per goal cell and kept for the
    /// re-plans that follow.
    fn guide_field(&self, goal: Point2<f64>, cell_m: f64) -> Arc<GuideField> {
        // Keyed by the exact goal: re-plans toward one goal ask with the same bits.
        let key = [goal.x.to_bits(), goal.y.to_bits()];
        let lock = || {
            self.guide_cache
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
        };
        if let Some((_, f)) = lock().iter().find(|(k, _)| *k == key) {
            return Arc::clone(f);
        }
        // Built outside the lock: threads planning toward other goals do not wait.
        let field = Arc::new(GuideField::new(
            &self.checker,
            goal,
            self.origin_radius,
            cell_m,
        ));
        let mut cache = lock();
        if cache.len() >= GUIDE_CACHE {
            cache.remove(0);
        }
        cache.push((key, Arc::clone(&field)));
        field
    }
}

/// How many guides (by goal) a planner keeps.
const GUIDE_CACHE: usize = 4;

/// Exp-RRT's sampler: uniform poses where the object fits, and with
/// [`ExpRrtConfig::guide`], once the tree is large, a share of guided ones (see
/// [`crate::guide`]).
struct GuidedSampler<'p> {
    planner: &'p ExpRrtPlanner,
    goal: Se2<Global, Object>,
    field: Option<Arc<GuideField>>,
    /// The nodes seen before the guide is built.
    seen: Vec<Se2<Global, Object>>,
    frontier: Frontier<Se2<Global, Object>>,
}

impl StateSampler<Se2<Global, Object>> for GuidedSampler<'_> {
    fn node_added(&mut self, s: &Se2<Global, Object>) {
        let Some(g) = self.planner.config.guide else {
            return;
        };
        if let Some(f) = &self.field {
            self.frontier.observe(f, s.position(), *s);
            return;
        }
        self.seen.push(*s);
        if self.seen.len() >= g.after_nodes.max(1) {
            let f = self.planner.guide_field(self.goal.position(), g.cell_m);
            for n in std::mem::take(&mut self.seen) {
                self.frontier.observe(&f, n.position(), n);
            }
            // The stall count starts with the guide.
            self.frontier.restart_stall();
            self.field = Some(f);
        }
    }

    fn sample(&mut self, rng: &mut DetRng) -> Se2<Global, Object> {
        if let (Some(g), Some(f)) = (self.planner.config.guide, &self.field)
            && let Some((p, node)) = self.frontier.target(f, &g, rng)
        {
            let n: [f64; 3] = std::array::from_fn(|_| rng.sample(StandardNormal));
            // At the goal's cell, the heading that matters is the goal's.
            let yaw = if f.cost(p) <= 0.0 {
                self.goal.theta()
            } else {
                node.theta()
            };
            return Se2::new_unchecked(
                p.x + g.spread_m * n[0],
                p.y + g.spread_m * n[1],
                exp_core::wrap_angle(yaw + g.yaw_spread_rad * n[2]),
            );
        }
        self.planner.sample_object_pose(rng)
    }
}

/// The goal region: within `tol_m` and `tol_rad` of the goal pose. Its distance is
/// `max(dist / tol_m, angle / tol_rad)`, so 1 is the region's edge.
#[derive(Debug, Clone, Copy)]
struct PoseGoal {
    goal: Se2<Global, Object>,
    tol_m: f64,
    tol_rad: f64,
}

impl GoalRegion<Se2<Global, Object>> for PoseGoal {
    fn is_satisfied(&self, s: &Se2<Global, Object>) -> bool {
        s.distance(&self.goal) <= self.tol_m && s.angle_to(&self.goal) <= self.tol_rad
    }
    fn distance(&self, s: &Se2<Global, Object>) -> f64 {
        (s.distance(&self.goal) / self.tol_m).max(s.angle_to(&self.goal) / self.tol_rad)
    }
    fn sample_goal(&self, _: &mut DetRng) -> Se2<Global, Object> {
        self.goal
    }
}

/// Exp-RRT's extender (see the [module docs](self)).
struct PushExtender<'p> {
    planner: &'p ExpRrtPlanner,
    robot_start: Option<Se2<Global, Robot>>,
    /// One bit per (node, primitive) pair already tried.
    tried: Vec<u64>,
    words: usize,
    untried: u64,
    sims: Vec<f64>,
    goal: PoseGoal,
    /// Recent transits: (node index, push start position) and what was found.
    transit_cache: Vec<TransitKey>,
    /// Whether a transit the cache knows to fail rejects a candidate before its push is
    /// checked (the same rejection, sooner).
    transit_precheck: bool,
    /// The detours' first legs from the push tree's recent nodes ([`ViaLegs`]).
    via_legs: ViaLegs,
    counters: Counters,
    /// The start's penetration depth when it is planned from in contact.
    start_depth: Option<f64>,
}

/// An extension candidate in [`PushExtender`]'s heap: the greater similarity first, ties to
/// the lower index, as the scan for the first candidate orders them (0 and -0 equal).
#[derive(Debug, Clone, Copy)]
struct Candidate {
    sim: f64,
    index: usize,
}

impl Candidate {
    fn new(sim: f64, index: usize) -> Self {
        Self {
            sim: if sim == 0.0 { 0.0 } else { sim },
            index,
        }
    }
}

impl PartialEq for Candidate {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == std::cmp::Ordering::Equal
    }
}

impl Eq for Candidate {}

impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.sim
            .total_cmp(&other.sim)
            .then(other.index.cmp(&self.index))
    }
}

/// A cached transit: (node index, push start position) and the waypoints found, if any.
type TransitKey = ((usize, Point2<f64>), Option<Vec<Point2<f64>>>);

/// How many recent transits [`PushExtender`] remembers.
const TRANSIT_CACHE: usize = 64;

impl PushExtender<'_> {
    fn is_tried(&self, base: usize, i: usize) -> bool {
        self.tried[base + i / 64] & (1 << (i % 64)) != 0
    }

    /// Marks candidate `i` from the node as tried and checks it fully: the push (sigma
    /// points, swept footprints) and the robot's transit to its start. The new node and its
    /// edge if it passes.
    fn try_candidate(
        &mut self,
        i: usize,
        base: usize,
        from: &NodeRef<'_, Se2<Global, Object>, PushEdge>,
        robot_before: Option<Se2<Global, Robot>>,
        rng: &mut DetRng,
    ) -> Option<(Se2<Global, Object>, PushEdge)> {
        let planner = self.planner;
        let n = planner.primitives.len();
        self.tried[base + i / 64] |= 1 << (i % 64);
        self.untried -= 1;
        let g_s: Se2<Global, Stationary> = from.state.retag();
        let prim = &planner.primitives[i];
        let robot_first = g_s * prim.robot_path[0];
        // Experiences pushing from the same side share their first robot pose, so the same
        // transit is asked for again and again from one node.
        let key = (from.id.index(), robot_first.position());
        let transit_needed = robot_before.is_some() && planner.config.transits;
        let cached = transit_needed
            .then(|| {
                self.transit_cache
                    .iter()
                    .position(|(k, _)| k.0 == key.0 && (k.1 - key.1).norm_squared() < 1e-18)
            })
            .flatten();
        // A transit known to fail rejects the candidate before its push is checked: the
        // same rejection the check and then the cache would give, and the push check,
        // which places everything when it passes, is the dearer of the two. Nothing
        // between here and the cache's use below changes the cache.
        if self.transit_precheck && cached.is_some_and(|k| self.transit_cache[k].1.is_none()) {
            self.counters.transit_cache_hits += 1;
            self.counters.transit_rejections += 1;
            return None;
        }
        let depth = self.start_depth.filter(|_| from.incoming.is_none());
        if !planner.push_free(i, &g_s, depth, &mut self.counters) {
            return None;
        }
        let transit = match robot_before {
            Some(from_robot) if planner.config.transits => {
                let cached = cached.map(|k| self.transit_cache[k].1.clone());
                let found = if let Some(t) = cached {
                    self.counters.transit_cache_hits += 1;
                    t
                } else {
                    let t = planner.transit_points(
                        &from_robot,
                        &robot_first,
                        from.state,
                        if from.incoming.is_none() {
                            planner.config.transit.first_max_nodes
                        } else {
                            planner.config.transit.search_max_nodes
                        },
                        rng,
                        (&mut self.counters, Some(&mut self.via_legs)),
                    );
                    if self.transit_cache.len() >= TRANSIT_CACHE {
                        self.transit_cache.remove(0);
                    }
                    self.transit_cache.push((key, t.clone()));
                    t
                };
                let Some(t) = found else {
                    self.counters.transit_rejections += 1;
                    return None;
                };
                t
            }
            _ => Vec::new(),
        };
        let robot_end = g_s * prim.robot_path[prim.robot_path.len() - 1];
        self.untried += n as u64;
        // Rebuilt from (x, y, theta) so the node equals the step's `expected.mean()` bit for
        // bit.
        let end = g_s * prim.mean;
        Some((
            Se2::new_unchecked(end.x(), end.y(), end.theta()),
            PushEdge {
                experience: prim.id,
                primitive: i,
                robot_end,
                transit,
            },
        ))
    }
}

impl Extender<Se2<Global, Object>> for PushExtender<'_> {
    type Payload = PushEdge;

    fn extend(
        &mut self,
        from: NodeRef<'_, Se2<Global, Object>, PushEdge>,
        toward: &Se2<Global, Object>,
        rng: &mut DetRng,
    ) -> Option<(Se2<Global, Object>, PushEdge)> {
        let planner = self.planner;
        let n = planner.primitives.len();
        let base = from.id.index() * self.words;
        if self.tried.len() < base + self.words {
            self.tried.resize(base + self.words, 0);
        }
        planner.unit_means.score(
            &mut self.sims,
            unit_pose(from.state),
            unit_pose(toward),
            planner.d_max,
        );
        let robot_before = from.incoming.map(|e| e.robot_end).or(self.robot_start);
        // The most similar untried candidate (ties to the lower index): one scan finds the
        // first, which usually passes.
        let mut pick: Option<usize> = None;
        for i in 0..n {
            if self.is_tried(base, i) {
                continue;
            }
            if pick.is_none_or(|j| self.sims[i] > self.sims[j]) {
                pick = Some(i);
            }
        }
        let first = pick?;
        if let Some(step) = self.try_candidate(first, base, &from, robot_before, rng) {
            return Some(step);
        }
        // Where it fails, often many do: the rest in the same order from a heap, not one
        // scan per candidate.
        let mut rest: BinaryHeap<Candidate> = (0..n)
            .filter(|&i| !self.is_tried(base, i))
            .map(|i| Candidate::new(self.sims[i], i))
            .collect();
        while let Some(c) = rest.pop() {
            if let Some(step) = self.try_candidate(c.index, base, &from, robot_before, rng) {
                return Some(step);
            }
        }
        None
    }

    /// Every untried experience whose projected mean lands in the goal region, best goal
    /// distance first, fully checked (pushes and transit) until one passes.
    fn connect_goal(
        &mut self,
        from: NodeRef<'_, Se2<Global, Object>, PushEdge>,
        _goal: &Se2<Global, Object>,
        rng: &mut DetRng,
    ) -> Option<(Se2<Global, Object>, PushEdge)> {
        let planner = self.planner;
        if !planner.config.goal_connect {
            return None;
        }
        let base = from.id.index() * self.words;
        if self.tried.len() < base + self.words {
            self.tried.resize(base + self.words, 0);
        }
        let g_s: Se2<Global, Stationary> = from.state.retag();
        // A cheap reach test first: no experience moves the object farther than `reach`.
        if from.state.distance(&self.goal.goal) > planner.reach_m + self.goal.tol_m {
            return None;
        }
        let mut landing: Vec<(f64, usize)> = Vec::new();
        for (i, p) in planner.primitives.iter().enumerate() {
            if self.is_tried(base, i) {
                continue;
            }
            let end = g_s * p.mean;
            let end: Se2<Global, Object> = end.retag();
            if self.goal.is_satisfied(&end) {
                landing.push((self.goal.distance(&end), i));
            }
        }
        landing.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let robot_before = from.incoming.map(|e| e.robot_end).or(self.robot_start);
        landing
            .into_iter()
            .find_map(|(_, i)| self.try_candidate(i, base, &from, robot_before, rng))
    }

    fn is_exhausted(&self) -> bool {
        self.untried == 0
    }
}

/// Compile-time check that the planner can be shared between threads.
const _: fn() = || {
    fn sync<T: Sync + Send>() {}
    sync::<ExpRrtPlanner>();
};

#[cfg(test)]
mod tests {
    use std::path::Path;

    use exp_core::Map;
    use exp_core::rng::rng_from_seed;
    use rand::RngExt as _;

    use super::*;
    use crate::synthetic::{KinematicSpec, kinematic_library};

    /// [`UnitMeans::score`] gives [`exp_core::similarity_raw`]'s value bit for bit: for
    /// random means and targets, and for targets a mean lands the node on exactly (zero
    /// distance, where the similarity is `+inf`, `-inf` facing back, or 0 facing across).
    #[test]
    fn scoring_all_means_at_once_gives_the_similarities_bit_for_bit() {
        let compose = |[ox, oy, c, s]: [f64; 4], [mx, my, mc, ms]: [f64; 4]| {
            [
                ox + c * mx - s * my,
                oy + s * mx + c * my,
                c * mc - s * ms,
                s * mc + c * ms,
            ]
        };
        let mut rng = rng_from_seed(31);
        let mut pose = || {
            unit_pose(&Se2::<Global, Object>::new_unchecked(
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
                rng.random_range(-4.0..4.0),
            ))
        };
        // Finite, +inf, -inf and 0 similarities compared.
        let mut compared = [0usize; 4];
        for _ in 0..2_000 {
            let node = pose();
            let means: Vec<[f64; 4]> = (0..8).map(|_| pose()).collect();
            let [px, py, pc, ps] = compose(node, means[0]);
            let targets = [
                pose(),
                [px, py, pc, ps],
                [px, py, -pc, -ps],
                [px, py, -ps, pc],
            ];
            let unit = UnitMeans::new(means.iter().copied());
            for (t, target) in targets.into_iter().enumerate() {
                let mut sims = vec![f64::NAN; means.len()];
                unit.score(&mut sims, node, target, 21.2);
                for (m, got) in means.iter().zip(&sims) {
                    let want = exp_core::similarity_raw(compose(node, *m), target, 21.2);
                    assert_eq!(got.to_bits(), want.to_bits(), "{got} against {want}");
                    let kind = [f64::INFINITY, f64::NEG_INFINITY, 0.0]
                        .iter()
                        .position(|&k| want == k)
                        .map_or(0, |k| k + 1);
                    compared[kind] += 1;
                }
                // The first mean lands the node on targets 1 to 3: facing the same way,
                // back, and across.
                if t > 0 {
                    assert_eq!(sims[0], [f64::INFINITY, f64::NEG_INFINITY, 0.0][t - 1]);
                }
            }
        }
        assert!(compared.iter().all(|&n| n >= 2_000), "{compared:?}");
    }

    /// [`ExpRrtPlanner::push_verdict`] without clearing placements in bulk: every
    /// placement tested one by one, in the same order (the broad phase kept).
    fn one_by_one(p: &ExpRrtPlanner, i: usize, g_s: &Se2<Global, Stationary>) -> PushVerdict {
        let prim = &p.primitives[i];
        let iso = g_s.isometry();
        if p.broad_phase_clear(prim, iso) {
            return PushVerdict::Free;
        }
        let mean = *g_s * prim.mean;
        if p.checker.collides(&p.object, mean.isometry()) {
            return PushVerdict::MeanCollides;
        }
        let root = prim.root.expect("the configuration has the root");
        let (c, s) = (iso.rotation.re, iso.rotation.im);
        let j = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let points = PoseGaussian::surface_points_at(&mean, &(j * root * j.transpose()));
        for (k, pose) in points.iter().enumerate() {
            if p.checker.collides(&p.object, pose.isometry()) {
                return if k < 6 {
                    PushVerdict::SigmaPointCollides(k + 1)
                } else {
                    PushVerdict::SurfacePointCollides(k)
                };
            }
        }
        for (k, local) in prim.object_sweep.iter().enumerate() {
            if p.checker.collides(&p.object, &(iso * local)) {
                return PushVerdict::ObjectSweepCollides(k);
            }
        }
        for (k, local) in prim.robot_sweep.iter().enumerate() {
            if p.checker.collides(&p.robot_pushing, &(iso * local)) {
                return PushVerdict::RobotSweepCollides(k);
            }
        }
        PushVerdict::Free
    }

    /// Rejecting a candidate whose transit the transit cache knows to fail before its
    /// push is checked changes no search: the benchmark's planner on three shipped maps,
    /// from a robot start behind the object, grows the same tree and plans the same steps
    /// and transits with the pre-check and without, drawing the same random numbers; and
    /// the pre-check does reject candidates, so that fewer placements are tested. (The
    /// rejections counted are those whose push check would have failed: the others are
    /// transit rejections both ways.)
    #[test]
    fn rejecting_known_failed_transits_first_changes_no_search() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/maps");
        let library = kinematic_library(&KinematicSpec::default());
        let config = ExpRrtConfig {
            sigma: exp_core::SigmaParams { kappa: 6.0 },
            variance_filter: None,
            outcome_floor_std: [0.05, 0.05, 5f64.to_radians()],
            push_robot_clearance_m: 0.02,
            sigma_surface: true,
            max_nodes: 1500,
            ..ExpRrtConfig::default()
        };
        let behind = library.object_footprint.bounding_radius()
            + library.robot_footprint.bounding_radius()
            + 0.05;
        let (mut planned, mut shape_checks, mut spared) = (0, [0u64; 2], 0);
        for name in ["office", "maze", "warehouse"] {
            let map = Map::load(dir.join(format!("{name}.toml"))).expect("shipped map");
            let planner = ExpRrtPlanner::new(&library, &map, config).expect("planner");
            let spec = crate::problems::ProblemSpec {
                count: 6,
                seed: 11,
                ..crate::problems::ProblemSpec::default()
            };
            for (k, p) in crate::problems::draw_problems(&map, &library.object_footprint, &spec)
                .iter()
                .enumerate()
            {
                let robot = p.start * Se2::<Object, Robot>::new_unchecked(-behind, 0.0, 0.0);
                let robot = planner
                    .check_robot_pose(&robot, &p.start)
                    .is_ok()
                    .then_some(robot);
                let [with, without] = [true, false].map(|precheck| {
                    let mut rng = rng_from_seed(k as u64);
                    let report =
                        planner.plan_searching(p.start, robot, p.goal, &mut rng, precheck, None);
                    (report, rng.random::<u64>())
                });
                let ((a, rng_a), (b, rng_b)) = (with, without);
                assert!(
                    a.tree == b.tree,
                    "{name} problem {k}: trees of {} and {} nodes",
                    a.tree.states.len(),
                    b.tree.states.len()
                );
                assert_eq!(rng_a, rng_b, "{name} problem {k}");
                match (&a.result, &b.result) {
                    (Ok(x), Ok(y)) => {
                        assert_eq!(x.steps, y.steps, "{name} problem {k}");
                        planned += 1;
                    }
                    (x, y) => assert_eq!(x.is_ok(), y.is_ok(), "{name} problem {k}"),
                }
                shape_checks[0] += a.stats.shape_checks;
                shape_checks[1] += b.stats.shape_checks;
                spared += a.stats.transit_rejections - b.stats.transit_rejections;
            }
        }
        assert!(planned >= 6, "{planned} plans");
        assert!(
            spared > 0 && shape_checks[0] < shape_checks[1],
            "{spared} {shape_checks:?}"
        );
    }

    /// Clearing a push's outcome points or a run of its swept placements by one
    /// clearance-field lookup never changes its verdict: random pushes on three shipped
    /// maps, compared with testing every placement; the bulk clearing is exercised for the
    /// outcome and for both sweeps, and every kind of verdict turns up.
    #[test]
    fn bulk_clearing_never_changes_a_verdict() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/maps");
        let library = kinematic_library(&KinematicSpec::default());
        let mut rng = rng_from_seed(7);
        let mut bulk = [0u64; 3];
        let mut kinds = std::collections::HashSet::new();
        // Verdicts the robot's start found first.
        let mut robot_first = 0;
        for name in ["office", "maze", "warehouse"] {
            let map = Map::load(dir.join(format!("{name}.toml"))).expect("shipped map");
            // The benchmark's planner (exp-lab's `RunOptions`): the 20 more points of the
            // sigma ellipsoid, the outcome floor, kappa 6.
            let config = ExpRrtConfig {
                sigma: exp_core::SigmaParams { kappa: 6.0 },
                variance_filter: None,
                outcome_floor_std: [0.05, 0.05, 5f64.to_radians()],
                push_robot_clearance_m: 0.02,
                sigma_surface: true,
                ..ExpRrtConfig::default()
            };
            let planner = ExpRrtPlanner::new(&library, &map, config).expect("planner");
            let b = planner.bounds;
            for _ in 0..300 {
                let g_s = Se2::<Global, Stationary>::new_unchecked(
                    rng.random_range(b.min[0]..=b.max[0]),
                    rng.random_range(b.min[1]..=b.max[1]),
                    rng.random_range(-PI..=PI),
                );
                for i in 0..planner.primitives.len() {
                    let want = one_by_one(&planner, i, &g_s);
                    let mut c = Counters::default();
                    let got = planner.push_verdict(i, &g_s, None, &mut c, false);
                    assert_eq!(got, want, "{name}: primitive {i} from {g_s:?}");
                    // The planner's order, the robot's start first: free exactly when
                    // the one-by-one test is, and only ever failing first at that start.
                    let quick = planner.push_verdict(i, &g_s, None, &mut Counters::default(), true);
                    assert_eq!(
                        quick == PushVerdict::Free,
                        want == PushVerdict::Free,
                        "{name}: primitive {i} from {g_s:?}"
                    );
                    if quick != want {
                        assert_eq!(quick, PushVerdict::RobotSweepCollides(0));
                        robot_first += 1;
                    }
                    kinds.insert(std::mem::discriminant(&got));
                    for (b, n) in bulk.iter_mut().zip(c.bulk_clears) {
                        *b += n;
                    }
                }
            }
        }
        // Counted where push_verdict took the bulk path: its outcome points, runs of the
        // object's sweep and of the robot's.
        assert!(bulk.iter().all(|&n| n > 500), "{bulk:?}");
        // Free, mean, sigma point, surface point, object sweep, robot sweep.
        assert_eq!(kinds.len(), 6, "{kinds:?}");
        assert!(robot_first > 100, "{robot_first}");
    }
}
