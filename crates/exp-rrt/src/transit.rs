//! Robot transits: straight-line holonomic motion of a disc robot among the map's obstacles
//! and the object, planned with the generic [`Rrt`] and the [`StraightLine`] extender, then
//! shortened by [`shortcut`].
//!
//! The robot is modelled by the disc of its footprint's bounding radius (exact for a round
//! robot, conservative otherwise), so a straight segment is a capsule and is checked exactly,
//! in one parry2d test per nearby obstacle: no spacing to choose. Along a transit the disc
//! keeps [`TransitConfig::object_clearance_m`] from the object (the robot's tracking error
//! must not bump it), except that a transit may start and end closer, in contact even (the
//! robot has just pushed the object and will push it next): within
//! [`TRANSIT_END_ZONE_M`] (0.5 m) of such an end it may stay as close as that end, never
//! closer, and beyond it keeps the whole clearance (see [`DiscSpace::for_transit`]; measured
//! in exp-lab's benchmark, letting a whole transit run at its nearer end's closeness made
//! the robot bump the object in 208 re-plans of 240 runs, this rule in 40). Against the map the
//! disc may keep a clearance too ([`DiscSpace::with_obstacle_clearance`]);
//! [`crate::ExpRrtPlanner`] applies [`TransitConfig::obstacle_clearance_m`] that way, and
//! moves a robot that starts closer than that straight out first. A [`DiscSpace`] built
//! by hand has the clearances it is given: [`plan_disc_path`] only searches it.
//!
//! A transit is the straight segment where that is free, else the shortest free
//! one-waypoint detour round the object, else an RRT. The RRT's samples are guided
//! ([`TransitConfig::guide`], [`crate::guide`]): half of them lie a little way along the
//! free-space route to the transit's end, so the tree, and the robot, take the short way
//! round the furniture (measured in `guided_transits_take_the_short_way_round` over 36
//! random pairs that need a tree: a mean path length 1.04 times the 8-connected grid route,
//! against 1.38 times with uniform samples).
//!
//! ```
//! use exp_core::na::Point2;
//! use exp_core::rng::rng_from_seed;
//! use exp_core::Map;
//! use exp_rrt::collision::MapChecker;
//! use exp_rrt::transit::{plan_disc_path, DiscSpace, TransitConfig};
//!
//! // A wall across the middle with a gap at the top.
//! let map = Map::from_toml_str(r#"
//! name = "wall"
//! [bounds]
//! min = [0.0, 0.0]
//! max = [10.0, 10.0]
//! [[obstacles]]
//! kind = "box"
//! center = [5.0, 4.0]
//! size = [0.2, 8.0]
//! "#)?;
//! let checker = MapChecker::new(&map);
//! let space = DiscSpace::new(&checker, 0.25, None).with_obstacle_clearance(0.03);
//! let (a, b) = (Point2::new(2.0, 2.0), Point2::new(8.0, 2.0));
//! let path = plan_disc_path(&space, a, b, &TransitConfig::default(), &mut rng_from_seed(3))
//!     .expect("around the top of the wall");
//! assert_eq!((path[0], *path.last().unwrap()), (a, b));
//! assert!(path.windows(2).all(|w| space.segment_free(&w[0], &w[1])));
//! # Ok::<(), exp_core::Error>(())
//! ```

use exp_core::na::{Isometry2, Point2};
use exp_core::parry2d::shape::{Capsule, Shape, SharedShape};
use exp_core::rng::DetRng;
use exp_core::{Global, Robot, Se2, shapes_intersect, wrap_angle};
use rand::RngExt as _;
use rand_distr::StandardNormal;

use crate::collision::{MapChecker, segment_depth_within, segment_signed_depth};
use crate::convex::ConvexParts;
use crate::guide::{Frontier, GuideConfig, GuideField};
use crate::rrt::{
    Extender, IterationLimit, LinearScan, NodeLimit, NodeRef, Rrt, StateSampler, StateValidity,
    ToleranceGoal, shortcut,
};

/// Settings of the transit planner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransitConfig {
    /// Largest tree for one transit planned on request ([`crate::ExpRrtPlanner::plan_transit`])
    /// (default 1500).
    pub max_nodes: usize,
    /// Largest tree for a transit checked during the Exp-RRT search between two pushes,
    /// where a failed transit only rejects one candidate push (default 0: the straight
    /// segment and the one-waypoint detours around the object only). The robot has just
    /// pushed the object, so it stands next to it and a detour round it almost always does;
    /// measured on a learned chair library (`BENCHMARKS.md`), a 60-node tree here cost 40%
    /// of the median plan time and 2x at p95 without finding a single extra plan.
    pub search_max_nodes: usize,
    /// Largest tree for the transit from the robot's start to a first push (default 300):
    /// a re-plan starts the robot wherever execution left it, often not next to the object,
    /// and there are at most a few distinct first-push start poses to try (the transits are
    /// cached per node).
    pub first_max_nodes: usize,
    /// Probability of sampling the transit's goal (default 0.2).
    pub goal_bias: f64,
    /// Longest straight edge the extender adds, metres (default 3.0).
    pub range_m: f64,
    /// How far the robot's footprint may overlap the object at a pose it stands at (the
    /// start or end of a push), metres (default 0.02): pushing is contact, and footprints
    /// are approximations.
    pub contact_tolerance_m: f64,
    /// The distance the robot's disc keeps from the object along a transit, metres
    /// (default 0.05): the robot follows its path with a tracking error of a few
    /// centimetres, and a transit that grazes the object moves it (which execution then
    /// has to re-plan for). Where a transit starts or ends closer, it may stay as close as
    /// that end within [`TRANSIT_END_ZONE_M`] of it, no closer.
    pub object_clearance_m: f64,
    /// The distance the robot's disc keeps from the map's obstacles and bounds along a
    /// transit, metres (default 0.03): the robot tracks its path to within a few
    /// centimetres, and a transit planned to graze a table clips it. A robot standing closer
    /// than that (after a push next to the furniture) first moves straight, without
    /// turning, to where its disc has the clearance; a push start that close is approached
    /// the same way.
    pub obstacle_clearance_m: f64,
    /// Guided sampling for the transit trees ([`crate::guide`]; default on, see
    /// [`TransitConfig::default_guide`]): a share of the samples lies a little way along the
    /// free-space route to the transit's end from the tree's most advanced node, so the
    /// robot does not drive the long way round a row of tables because the first branch
    /// that got there did. Only trees pay for it (the straight segment and the one-waypoint
    /// detours come first). The guide is the map's free space for the disc grown by
    /// [`TransitConfig::obstacle_clearance_m`]: it does not see the object, which the tree
    /// goes round as before. The heading spread has no use for a disc and is ignored.
    /// `None` samples uniformly.
    pub guide: Option<GuideConfig>,
}

impl TransitConfig {
    /// The transit trees' guide: built at once (trees are only grown where the simpler
    /// ways failed) on 20 cm cells (a quarter of a millisecond), half the samples,
    /// 0.5-2.5 m ahead, 15 cm scatter, pausing after 100 nodes without progress.
    #[must_use]
    pub fn default_guide() -> GuideConfig {
        GuideConfig {
            bias: 0.5,
            after_nodes: 1,
            cell_m: 0.2,
            lookahead_m: [0.5, 2.5],
            spread_m: 0.15,
            yaw_spread_rad: 0.0,
            stall_nodes: 100,
        }
    }
}

impl Default for TransitConfig {
    fn default() -> Self {
        Self {
            max_nodes: 1500,
            search_max_nodes: 0,
            first_max_nodes: 300,
            goal_bias: 0.2,
            range_m: 3.0,
            contact_tolerance_m: 0.02,
            object_clearance_m: 0.05,
            obstacle_clearance_m: 0.03,
            guide: Some(Self::default_guide()),
        }
    }
}

/// The object as an obstacle for the robot, with the penetration allowed into it.
#[derive(Clone)]
pub struct ObjectObstacle<'a> {
    /// The object's shape in its body frame.
    pub shape: &'a SharedShape,
    /// Where it stands.
    pub iso: Isometry2<f64>,
    /// The deepest signed depth accepted, metres: positive is an overlap, negative a
    /// clearance that must be kept (see [`segment_signed_depth`]). A clearance is enforced
    /// exactly, so it should not exceed `prediction_m` (as [`DiscSpace::for_transit`]
    /// guarantees).
    pub allowed_penetration_m: f64,
    /// How far beyond contact the depth query looks, metres (at least the clearance).
    pub prediction_m: f64,
    /// A radius around the object's origin that holds the whole shape.
    pub reach: f64,
    /// Points (a transit's ends) within [`TRANSIT_END_ZONE_M`] of which a deeper signed
    /// depth is accepted, each with its own; empty for the one allowance everywhere.
    pub relaxed_ends: Vec<(Point2<f64>, f64)>,
}

/// How far from a transit's end the disc may stay as close to the object as that end is,
/// metres: farther along, it keeps the whole clearance (see [`DiscSpace::for_transit`]).
pub const TRANSIT_END_ZONE_M: f64 = 0.5;

/// The allowed signed depth at `p`: `strict`, or the allowance of a relaxed end within
/// [`TRANSIT_END_ZONE_M`] of `p` where that is deeper.
#[must_use]
pub fn transit_allowed_at(p: &Point2<f64>, strict: f64, ends: &[(Point2<f64>, f64)]) -> f64 {
    ends.iter()
        .filter(|(e, _)| (p - e).norm() <= TRANSIT_END_ZONE_M)
        .fold(strict, |acc, (_, a)| acc.max(*a))
}

impl std::fmt::Debug for ObjectObstacle<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ObjectObstacle")
            .field("iso", &self.iso)
            .field("allowed_penetration_m", &self.allowed_penetration_m)
            .finish_non_exhaustive()
    }
}

/// The robot's free space: a disc among the map's obstacles and, optionally, the object.
#[derive(Debug, Clone)]
pub struct DiscSpace<'a> {
    checker: &'a MapChecker,
    radius: f64,
    /// The radius checked against the map: `radius` plus the obstacle clearance.
    map_radius: f64,
    object: Option<ObjectObstacle<'a>>,
    /// The object's parts where it stands, for the closed-form capsule test.
    object_parts: Option<ConvexParts>,
}

impl<'a> DiscSpace<'a> {
    /// A disc of `radius` among `checker`'s obstacles and, if given, the object.
    #[must_use]
    pub fn new(checker: &'a MapChecker, radius: f64, object: Option<ObjectObstacle<'a>>) -> Self {
        Self {
            checker,
            radius,
            map_radius: radius,
            object_parts: object
                .as_ref()
                .and_then(|o| ConvexParts::of(o.shape.as_ref(), &o.iso)),
            object,
        }
    }

    /// This space with the disc keeping `clearance_m` from the map's obstacles and bounds
    /// (not from the object, which has its own clearance).
    #[must_use]
    pub fn with_obstacle_clearance(mut self, clearance_m: f64) -> Self {
        self.map_radius = self.radius + clearance_m.max(0.0);
        self
    }

    /// The space for a transit from `from` to `to` around the object at `object_iso`: the
    /// disc keeps `clearance_m` from the object, except within [`TRANSIT_END_ZONE_M`] of
    /// an end that is closer (touching or overlapping it even), where it may come as close
    /// as that end: a transit may start and end at the object, but it moves away before it
    /// goes anywhere, and never cuts deeper into it, or comes closer to it, than its ends
    /// do.
    #[must_use]
    pub fn for_transit(
        checker: &'a MapChecker,
        radius: f64,
        object_shape: &'a SharedShape,
        object_iso: Isometry2<f64>,
        clearance_m: f64,
        from: &Point2<f64>,
        to: &Point2<f64>,
    ) -> Self {
        let (strict, relaxed_ends) = transit_allowances(
            radius,
            object_shape.as_ref(),
            &object_iso,
            clearance_m,
            from,
            to,
        );
        Self::new(
            checker,
            radius,
            Some(ObjectObstacle {
                shape: object_shape,
                iso: object_iso,
                allowed_penetration_m: strict,
                relaxed_ends,
                prediction_m: clearance_m.max(0.0),
                reach: object_shape
                    .compute_local_aabb()
                    .mins
                    .coords
                    .norm()
                    .max(object_shape.compute_local_aabb().maxs.coords.norm())
                    + object_shape.compute_local_aabb().extents().norm(),
            }),
        )
    }

    /// The disc's radius.
    #[must_use]
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Whether the disc can move straight from `a` to `b`.
    #[must_use]
    pub fn segment_free(&self, a: &Point2<f64>, b: &Point2<f64>) -> bool {
        // The object first: its closed-form test is the cheaper one.
        self.object_segment_free(a, b) && !self.checker.segment_collides(a, b, self.map_radius)
    }

    /// Whether the disc can move straight from `a` to `b` as far as the object is
    /// concerned (the map's obstacles aside).
    #[must_use]
    pub fn object_segment_free(&self, a: &Point2<f64>, b: &Point2<f64>) -> bool {
        self.object.as_ref().is_none_or(|o| {
            // Cheap pre-test: a segment farther from the object's centre than the sum of
            // the radii cannot touch it.
            let c = Point2::from(o.iso.translation.vector);
            let ab = b - a;
            let t = if ab.norm_squared() > 0.0 {
                ((c - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            if (a + ab * t - c).norm() > o.reach + self.radius + o.prediction_m {
                return true;
            }
            all_end_zone_pieces(
                a,
                b,
                o.allowed_penetration_m,
                &o.relaxed_ends,
                |p, q, allowed| self.piece_free(o, p, q, allowed),
            )
        })
    }

    /// Whether the disc moving from `a` to `b` keeps the signed depth `allowed` from the
    /// object.
    fn piece_free(
        &self,
        o: &ObjectObstacle<'_>,
        a: &Point2<f64>,
        b: &Point2<f64>,
        allowed: f64,
    ) -> bool {
        let touches = |extra: f64| {
            if let Some(parts) = &self.object_parts {
                parts.capsule_touches(a, b, self.radius + extra)
            } else {
                let capsule = Capsule::new(*a, *b, self.radius + extra);
                shapes_intersect(&Isometry2::identity(), &capsule, &o.iso, o.shape.as_ref())
            }
        };
        if allowed < 0.0 {
            // A clearance to keep: one intersection test of the disc grown by it decides,
            // with no penetration depth (EPA) to compute.
            !touches(-allowed)
        } else {
            // Contact allowed to this depth: only an overlapping disc needs the depth.
            !touches(0.0)
                || segment_depth_within(
                    a,
                    b,
                    self.radius,
                    o.shape.as_ref(),
                    &o.iso,
                    self.object_parts.as_ref(),
                    o.prediction_m,
                    allowed,
                )
        }
    }

    /// Whether the disc may stand at `p`.
    #[must_use]
    pub fn point_free(&self, p: &Point2<f64>) -> bool {
        self.segment_free(p, p)
    }
}

/// The allowed signed depth rule of [`DiscSpace::for_transit`] (also used by
/// [`crate::verify`]), with depths signed as in [`segment_signed_depth`] (negative: the
/// distance between disc and object): `-clearance + 1e-9` everywhere (the strict
/// allowance, returned first), and, for each end deeper than that, the end's own depth
/// plus 1e-9 within [`TRANSIT_END_ZONE_M`] of it (see [`transit_allowed_at`]).
#[must_use]
pub fn transit_allowances(
    radius: f64,
    object_shape: &dyn Shape,
    object_iso: &Isometry2<f64>,
    clearance_m: f64,
    from: &Point2<f64>,
    to: &Point2<f64>,
) -> (f64, Vec<(Point2<f64>, f64)>) {
    let depth =
        |p: &Point2<f64>| segment_signed_depth(p, p, radius, object_shape, object_iso, clearance_m);
    let strict = -clearance_m.max(0.0) + 1e-9;
    let ends = [*from, *to]
        .into_iter()
        .map(|p| (p, depth(&p) + 1e-9))
        .filter(|(_, d)| *d > strict)
        .collect();
    (strict, ends)
}

/// Whether `f` holds for every piece of the segment `a`-`b` between the circles of
/// [`TRANSIT_END_ZONE_M`] round the relaxed ends, each with its allowed depth
/// ([`transit_allowed_at`] at its middle); asked in order along the segment, stopping at
/// the first that fails. Allocates nothing for up to three relaxed ends (a transit has
/// two).
fn all_end_zone_pieces(
    a: &Point2<f64>,
    b: &Point2<f64>,
    strict: f64,
    ends: &[(Point2<f64>, f64)],
    mut f: impl FnMut(&Point2<f64>, &Point2<f64>, f64) -> bool,
) -> bool {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if ends.is_empty() || len2 == 0.0 {
        return f(a, b, transit_allowed_at(a, strict, ends));
    }
    let mut inline = [0.0; 8];
    let mut spilled = Vec::new();
    let cuts: &mut [f64] = if 2 + 2 * ends.len() <= inline.len() {
        &mut inline
    } else {
        spilled.resize(2 + 2 * ends.len(), 0.0);
        &mut spilled
    };
    cuts[1] = 1.0;
    let mut n = 2;
    for (e, _) in ends {
        // |a + t ab - e| = zone: t^2 len2 + 2 t (ab . (a - e)) + |a - e|^2 - zone^2 = 0.
        let ae = a - e;
        let half_b = ab.dot(&ae);
        let c = ae.norm_squared() - TRANSIT_END_ZONE_M * TRANSIT_END_ZONE_M;
        let disc = half_b * half_b - len2 * c;
        if disc > 0.0 {
            let r = disc.sqrt();
            for t in [(-half_b - r) / len2, (-half_b + r) / len2] {
                if t > 0.0 && t < 1.0 {
                    cuts[n] = t;
                    n += 1;
                }
            }
        }
    }
    let cuts = &mut cuts[..n];
    cuts.sort_by(f64::total_cmp);
    cuts.windows(2).filter(|w| w[1] > w[0]).all(|w| {
        let (p, q) = (a + ab * w[0], a + ab * w[1]);
        let mid = a + ab * f64::midpoint(w[0], w[1]);
        f(&p, &q, transit_allowed_at(&mid, strict, ends))
    })
}

impl StateValidity<Point2<f64>> for DiscSpace<'_> {
    fn is_valid(&self, p: &Point2<f64>) -> bool {
        self.point_free(p)
    }
}

/// The straight-line extender: from a node toward the sample, at most `range_m`, kept only
/// if the whole segment is free. Counts the segment checks it makes.
#[derive(Debug)]
pub struct StraightLine<'s, 'a> {
    /// The free space.
    pub space: &'s DiscSpace<'a>,
    /// Longest edge, metres.
    pub range_m: f64,
    /// Segment checks made so far.
    pub checks: u64,
}

impl Extender<Point2<f64>> for StraightLine<'_, '_> {
    type Payload = ();

    fn extend(
        &mut self,
        from: NodeRef<'_, Point2<f64>, ()>,
        toward: &Point2<f64>,
        _rng: &mut DetRng,
    ) -> Option<(Point2<f64>, ())> {
        let d = toward - from.state;
        let len = d.norm();
        if len <= 0.0 {
            return None;
        }
        let to = if len <= self.range_m {
            *toward
        } else {
            from.state + d * (self.range_m / len)
        };
        self.checks += 1;
        self.space.segment_free(from.state, &to).then_some((to, ()))
    }
}

/// A collision-free polyline for the disc from `from` to `to`, or `None` if none was found
/// within `config.max_nodes` tree nodes. Tries the straight segment first, then grows an
/// RRT with the [`StraightLine`] extender and shortcuts its path. Both ends must be free.
#[must_use]
pub fn plan_disc_path(
    space: &DiscSpace<'_>,
    from: Point2<f64>,
    to: Point2<f64>,
    config: &TransitConfig,
    rng: &mut DetRng,
) -> Option<Vec<Point2<f64>>> {
    plan_disc_path_within(space, from, to, config, config.max_nodes, rng)
}

/// [`plan_disc_path`] with an explicit node budget. Between the straight segment and the
/// RRT it tries one-waypoint detours around the object (when the space has one), shortest
/// first: most transits between pushes only need to step round a corner.
#[must_use]
pub fn plan_disc_path_within(
    space: &DiscSpace<'_>,
    from: Point2<f64>,
    to: Point2<f64>,
    config: &TransitConfig,
    max_nodes: usize,
    rng: &mut DetRng,
) -> Option<Vec<Point2<f64>>> {
    if space.segment_free(&from, &to) {
        return Some(vec![from, to]);
    }
    detour_within(space, from, to, config, max_nodes, rng, None)
}

/// How many directions round the object [`detour_within`] puts waypoints in, each at two
/// margins: twice as many waypoints.
const VIA_DIRECTION_COUNT: usize = 12;

/// The directions of [`detour_within`]'s waypoints round the object, evenly spaced.
static VIA_DIRECTIONS: std::sync::LazyLock<[exp_core::na::Vector2<f64>; VIA_DIRECTION_COUNT]> =
    std::sync::LazyLock::new(|| {
        std::array::from_fn(|k| {
            let a = f64::from(k as u8) * std::f64::consts::TAU / VIA_DIRECTION_COUNT as f64;
            exp_core::na::Vector2::new(a.cos(), a.sin())
        })
    });

/// How many starts [`ViaLegs`] keeps the first legs of.
const VIA_LEG_STARTS: usize = 8;

/// What a leg's verdict depends on besides its two points, the object and the space's
/// fixed parameters ([`leg_context`]): the strict allowance's bits, whether the space has
/// relaxed ends at all, and the relaxed ends (point and allowance, in bits) whose zones
/// come within a millimetre of the leg.
type LegContext = (u64, bool, [Option<[u64; 3]>; 2]);

/// A start's first legs in [`ViaLegs`]: per waypoint, the verdict and its context.
type StartLegs = [Option<(LegContext, bool)>; 2 * VIA_DIRECTION_COUNT];

/// The first legs of [`detour_within`]'s detours, kept across transits that start at the
/// same point around the object at the same pose (the transits to the push starts from one
/// node of the push tree): for each start (its point's and the object pose's bits), each
/// waypoint's verdict with the [`LegContext`] it was found in.
///
/// A leg is tested in pieces cut where the zones ([`TRANSIT_END_ZONE_M`]) of the space's
/// relaxed ends cross it, each piece with the allowance of the zones it lies in. An end
/// whose zone stays a millimetre off the leg cuts nothing and allows nothing there, so a
/// verdict found in one context is the verdict in the same context, to the bit, whatever
/// the ends farther off. The transits from one node share the start's end; the push
/// start's end differs from transit to transit, and a leg its zone reaches is tested
/// afresh. The zones are the space's own ends ([`DiscSpace::for_transit`]'s `from` and
/// `to`), not the detour's ends, which differ from them after an escape.
///
/// One `ViaLegs` serves the spaces of one planner only: the disc's radius, the obstacle
/// and object clearances, the map and the object's shape are not in the key.
#[derive(Debug, Default)]
pub(crate) struct ViaLegs {
    starts: Vec<([u64; 6], StartLegs)>,
    /// Verdicts looked up instead of tested.
    hits: u64,
}

impl ViaLegs {
    /// The verdicts kept for `from` with the object at `iso`, made room for if new (the
    /// oldest start is dropped); the hit counter comes along.
    fn verdicts(&mut self, from: &Point2<f64>, iso: &Isometry2<f64>) -> (&mut StartLegs, &mut u64) {
        let key = [
            from.x,
            from.y,
            iso.translation.x,
            iso.translation.y,
            iso.rotation.re,
            iso.rotation.im,
        ]
        .map(f64::to_bits);
        let i = if let Some(i) = self.starts.iter().position(|(k, _)| *k == key) {
            i
        } else {
            if self.starts.len() >= VIA_LEG_STARTS {
                self.starts.remove(0);
            }
            self.starts.push((key, [None; 2 * VIA_DIRECTION_COUNT]));
            self.starts.len() - 1
        };
        (&mut self.starts[i].1, &mut self.hits)
    }
}

/// Whether the circle of [`TRANSIT_END_ZONE_M`] round `end`, grown by a millimetre, stays
/// off the segment `a`-`b`.
fn zone_misses(a: &Point2<f64>, b: &Point2<f64>, end: &Point2<f64>) -> bool {
    crate::convex::point_segment_distance_squared(end, a, b).sqrt() > TRANSIT_END_ZONE_M + 1e-3
}

/// The [`LegContext`] of the leg `a`-`b` against the object `o`; `None` for a space with
/// more than two relaxed ends (a transit has two).
fn leg_context(o: &ObjectObstacle<'_>, a: &Point2<f64>, b: &Point2<f64>) -> Option<LegContext> {
    if o.relaxed_ends.len() > 2 {
        return None;
    }
    let mut reaching = [None; 2];
    for (slot, (e, allowed)) in reaching.iter_mut().zip(&o.relaxed_ends) {
        if !zone_misses(a, b, e) {
            *slot = Some([e.x.to_bits(), e.y.to_bits(), allowed.to_bits()]);
        }
    }
    Some((
        o.allowed_penetration_m.to_bits(),
        o.relaxed_ends.is_empty(),
        reaching,
    ))
}

/// [`plan_disc_path_within`] for a transit whose straight segment is known to be blocked:
/// the one-waypoint detours (their first legs looked up in, and kept in, `legs`: see
/// [`ViaLegs`]), then the RRT.
pub(crate) fn detour_within(
    space: &DiscSpace<'_>,
    from: Point2<f64>,
    to: Point2<f64>,
    config: &TransitConfig,
    max_nodes: usize,
    rng: &mut DetRng,
    legs: Option<&mut ViaLegs>,
) -> Option<Vec<Point2<f64>>> {
    if !space.point_free(&from) || !space.point_free(&to) {
        return None;
    }
    if let Some(o) = &space.object {
        let c = Point2::from(o.iso.translation.vector);
        let reach = o.shape.compute_local_aabb().extents().norm() / 2.0 + space.radius;
        // Each direction at the near margin, then each at the far one; on the stack.
        let directions = &*VIA_DIRECTIONS;
        let mut vias: [(f64, usize, Point2<f64>); 2 * VIA_DIRECTION_COUNT] =
            std::array::from_fn(|k| {
                let margin = if k < VIA_DIRECTION_COUNT { 0.15 } else { 0.6 };
                let v = c + directions[k % VIA_DIRECTION_COUNT] * (reach + margin);
                ((v - from).norm() + (to - v).norm(), k, v)
            });
        // Shortest first, ties in the order made (as a stable sort leaves them).
        vias.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut kept = legs.map(|l| l.verdicts(&from, &o.iso));
        for (_, k, v) in vias {
            let context = kept.as_ref().and_then(|_| leg_context(o, &from, &v));
            let first = match (kept.as_mut(), context) {
                (Some((kept, hits)), Some(context)) => match kept[k] {
                    Some((found_in, verdict)) if found_in == context => {
                        **hits += 1;
                        verdict
                    }
                    _ => {
                        let verdict = space.segment_free(&from, &v);
                        kept[k] = Some((context, verdict));
                        verdict
                    }
                },
                _ => space.segment_free(&from, &v),
            };
            if first && space.segment_free(&v, &to) {
                return Some(vec![from, v, to]);
            }
        }
    }
    if max_nodes <= 1 {
        return None;
    }
    let b = space.checker.bounds();
    let sampler = RouteSampler {
        space,
        guide: config.guide,
        to,
        lo: b.mins,
        hi: b.maxs,
        field: None,
        seen: Vec::new(),
        frontier: Frontier::new(),
    };
    let distance = |a: &Point2<f64>, b: &Point2<f64>| (a - b).norm_squared();
    let mut rrt = Rrt::new(
        sampler,
        LinearScan::new(distance),
        StraightLine {
            space,
            range_m: config.range_m,
            checks: 0,
        },
        ToleranceGoal::new(to, 1e-12, distance),
    )
    .with_validity(space.clone())
    .with_goal_bias(config.goal_bias)
    .with_termination((NodeLimit(max_nodes), IterationLimit(max_nodes as u64 * 4)));
    let path = rrt.solve(from, rng).path().ok()?;
    let mut states = path.states;
    if let Some(last) = states.last_mut() {
        *last = to;
    }
    Some(shortcut(&states, |a, b| space.segment_free(a, b)))
}

/// The transit trees' sampler: uniform over the bounds, and with [`TransitConfig::guide`] a
/// share of the samples along the route to the transit's end ([`crate::guide`]).
struct RouteSampler<'s, 'a> {
    space: &'s DiscSpace<'a>,
    guide: Option<GuideConfig>,
    to: Point2<f64>,
    lo: Point2<f64>,
    hi: Point2<f64>,
    field: Option<GuideField>,
    /// The nodes seen before the guide is built.
    seen: Vec<Point2<f64>>,
    frontier: Frontier<Point2<f64>>,
}

impl StateSampler<Point2<f64>> for RouteSampler<'_, '_> {
    fn node_added(&mut self, p: &Point2<f64>) {
        let Some(g) = self.guide else {
            return;
        };
        if let Some(f) = &self.field {
            self.frontier.observe(f, *p, *p);
            return;
        }
        self.seen.push(*p);
        if self.seen.len() >= g.after_nodes.max(1) {
            let f = GuideField::new(self.space.checker, self.to, self.space.map_radius, g.cell_m);
            for n in std::mem::take(&mut self.seen) {
                self.frontier.observe(&f, n, n);
            }
            self.frontier.restart_stall();
            self.field = Some(f);
        }
    }

    fn sample(&mut self, rng: &mut DetRng) -> Point2<f64> {
        if let (Some(g), Some(f)) = (self.guide, &self.field)
            && let Some((p, _)) = self.frontier.target(f, &g, rng)
        {
            let n: [f64; 2] = std::array::from_fn(|_| rng.sample(StandardNormal));
            return Point2::new(p.x + g.spread_m * n[0], p.y + g.spread_m * n[1]);
        }
        Point2::new(
            rng.random_range(self.lo.x..=self.hi.x),
            rng.random_range(self.lo.y..=self.hi.y),
        )
    }
}

/// Robot poses along a polyline: positions from `points`, the heading turning from
/// `from.theta()` to `to.theta()` (the short way) in proportion to the distance travelled.
/// The first and last poses are `from` and `to` exactly.
#[must_use]
pub fn polyline_poses(
    points: &[Point2<f64>],
    from: &Se2<Global, Robot>,
    to: &Se2<Global, Robot>,
) -> Vec<Se2<Global, Robot>> {
    let n = points.len();
    if n == 0 {
        return Vec::new();
    }
    let lengths: Vec<f64> = points.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
    let total: f64 = lengths.iter().sum();
    let turn = wrap_angle(to.theta() - from.theta());
    let mut travelled = 0.0;
    let mut out = Vec::with_capacity(n);
    for (i, p) in points.iter().enumerate() {
        if i == 0 {
            out.push(*from);
            continue;
        }
        if i == n - 1 {
            out.push(*to);
            continue;
        }
        travelled += lengths[i - 1];
        let f = if total > 0.0 { travelled / total } else { 0.0 };
        out.push(Se2::new_unchecked(p.x, p.y, from.theta() + turn * f));
    }
    out
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;
    use std::path::Path;

    use exp_core::Map;
    use exp_core::na::{Isometry2, Point2, Vector2};
    use exp_core::parry2d::shape::SharedShape;
    use exp_core::rng::rng_from_seed;
    use rand::RngExt as _;

    use super::{DiscSpace, TransitConfig, ViaLegs, detour_within, leg_context};
    use crate::collision::MapChecker;

    /// The tests' robot disc, metres.
    const RADIUS: f64 = 0.3;

    /// The shipped office map's checker, and the tests' object: a 70 x 50 cm box.
    fn office() -> (MapChecker, SharedShape) {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/maps");
        let map = Map::load(dir.join("office.toml")).expect("shipped map");
        (MapChecker::new(&map), SharedShape::cuboid(0.35, 0.25))
    }

    /// A point round the box at `iso` where the disc is `gap` from its side (negative:
    /// into it).
    fn around(iso: &Isometry2<f64>, angle: f64, gap: f64) -> Point2<f64> {
        let u = Vector2::new(angle.cos(), angle.sin());
        // The box's support distance along u, plus the disc's radius.
        let reach = 0.35 * u.x.abs() + 0.25 * u.y.abs() + RADIUS + gap;
        iso * Point2::from(u * reach)
    }

    /// A point beside the object at `iso`, at a random angle and a random gap from
    /// -2 cm (the disc cutting into it) up to `max_gap` (drawn in that order).
    fn touching(
        iso: &Isometry2<f64>,
        max_gap: f64,
        rng: &mut exp_core::rng::DetRng,
    ) -> Point2<f64> {
        let angle = rng.random_range(-PI..PI);
        around(iso, angle, rng.random_range(-0.02..max_gap))
    }

    /// A random pose of the object on the map.
    fn object_pose(rng: &mut exp_core::rng::DetRng) -> Isometry2<f64> {
        Isometry2::new(
            Vector2::new(rng.random_range(1.0..14.0), rng.random_range(1.0..14.0)),
            rng.random_range(-PI..PI),
        )
    }

    /// The detours' first legs kept across transits from one start give every transit the
    /// detour it finds testing each leg: random object poses on a shipped map, a start and
    /// 12 ends around the object (touching it, overlapping it a little, or clear of it),
    /// each end planned with the legs kept and without. As after the planner's escapes, a
    /// detour may begin and end up to 40 cm from the space's own ends, whose zones decide.
    #[test]
    fn kept_first_legs_never_change_a_detour() {
        let (checker, shape) = office();
        let config = TransitConfig::default();
        let mut rng = rng_from_seed(11);
        let mut legs = ViaLegs::default();
        let (mut detours, mut compared) = (0, 0);
        // Half the time the detour's end is the space's end, else an escape from it.
        let escaped = |p: Point2<f64>, rng: &mut exp_core::rng::DetRng| {
            if rng.random_bool(0.5) {
                p
            } else {
                let a: f64 = rng.random_range(-PI..PI);
                p + Vector2::new(a.cos(), a.sin()) * rng.random_range(0.05..0.4)
            }
        };
        for _ in 0..400 {
            let iso = object_pose(&mut rng);
            let start = touching(&iso, 0.1, &mut rng);
            let from = escaped(start, &mut rng);
            for _ in 0..12 {
                // Mostly touching, as push starts are; sometimes clear of the object.
                let gap = if rng.random_bool(0.8) { 0.03 } else { 0.4 };
                let end = touching(&iso, gap, &mut rng);
                let to = escaped(end, &mut rng);
                let space = DiscSpace::for_transit(
                    &checker,
                    RADIUS,
                    &shape,
                    iso,
                    config.object_clearance_m,
                    &start,
                    &end,
                )
                .with_obstacle_clearance(config.obstacle_clearance_m);
                if space.segment_free(&from, &to) {
                    continue;
                }
                let mut r = rng_from_seed(1);
                let plain = detour_within(&space, from, to, &config, 0, &mut r, None);
                let kept = detour_within(&space, from, to, &config, 0, &mut r, Some(&mut legs));
                assert_eq!(kept, plain, "object at {iso:?}, from {from:?} to {to:?}");
                compared += 1;
                detours += usize::from(plain.is_some());
            }
        }
        // Both outcomes turn up, and first legs were looked up (4,234 with this seed).
        assert!(
            detours > 200 && compared - detours > 200,
            "{detours} of {compared}"
        );
        assert!(
            legs.hits > 2_000,
            "{} hits, {detours} of {compared}",
            legs.hits
        );
    }

    /// The law [`ViaLegs`] rests on: two transit spaces round the object at one pose, from
    /// one start, give a segment the same verdict wherever they give it the same
    /// [`super::LegContext`]. Segments close along the object, where the allowances
    /// decide, and ends touching it, mostly within a zone of the segment.
    #[test]
    fn a_leg_in_the_same_context_gets_the_same_verdict() {
        let (checker, shape) = office();
        let config = TransitConfig::default();
        let mut rng = rng_from_seed(12);
        let (mut same, mut differ) = (0, 0);
        for _ in 0..2000 {
            let iso = object_pose(&mut rng);
            let start = touching(&iso, 0.03, &mut rng);
            let space = |end: &Point2<f64>| {
                DiscSpace::for_transit(
                    &checker,
                    RADIUS,
                    &shape,
                    iso,
                    config.object_clearance_m,
                    &start,
                    end,
                )
            };
            let ends = [0, 1].map(|_| touching(&iso, 0.03, &mut rng));
            let (s1, s2) = (space(&ends[0]), space(&ends[1]));
            let (o1, o2) = (s1.object.as_ref().unwrap(), s2.object.as_ref().unwrap());
            let a0: f64 = rng.random_range(-PI..PI);
            let a = around(&iso, a0, rng.random_range(-0.03..0.08));
            let b = around(
                &iso,
                a0 + rng.random_range(-1.5..1.5),
                rng.random_range(-0.03..0.08),
            );
            if leg_context(o1, &a, &b) == leg_context(o2, &a, &b) {
                assert_eq!(
                    s1.segment_free(&a, &b),
                    s2.segment_free(&a, &b),
                    "object at {iso:?}, {a:?}-{b:?}, ends {ends:?}"
                );
                same += 1;
            } else {
                differ += usize::from(s1.segment_free(&a, &b) != s2.segment_free(&a, &b));
            }
        }
        // Contexts that match, and contexts that differ where the verdicts do (973 and 49
        // with this seed).
        assert!(
            same > 500 && differ > 20,
            "{same} same contexts, {differ} verdicts differ"
        );
    }
}
