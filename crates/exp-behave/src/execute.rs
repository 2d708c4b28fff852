//! Executing an Exp-RRT plan with monitoring and re-planning (paper, section 3), and
//! learning while working (the paper's future work).
//!
//! For each step: choose the push (the planned one where the object is on its plan; with
//! plan tracking, a few centimetres off it, the collision-free experience that lands
//! nearest the plan's next pose, see [`ExecuteConfig::track`]), travel to its start (a
//! transit planned around the object where it actually is, to a staging pose
//! [`ExecuteConfig::approach_m`] behind the start, then a slow straight drive in, checked
//! along its length; where that line is blocked, a shorter one, and where all are, a
//! transit to the start itself, slowly within half a metre of it), replay the experience's
//! commands open loop, let the object settle, observe.
//! Tests follow every push. The push itself: is the observed pose inside the push's
//! learned outcome distribution, placed where the object really started (squared Mahalanobis
//! distance within a chi-square bound with 3 degrees of freedom)? And the plan: has the
//! object drifted farther from the plan's expected pose than a bound? (Each push is tested
//! from where it really started, so that small deviations, which add up along a plan, do
//! not count as a push gone wrong.) With tracking the drift test moves to the choice of the
//! next push: off the plan means no safe push is expected to land within the bound of the
//! plan's next pose. If a test fails, or the next transit is blocked, or no push (the
//! planned one without tracking) is collision-free from where the object really is, re-plan
//! from the observed pose: first back onto the plan being left, a short search to its
//! pose [`ExecuteConfig::rejoin_m`] farther along, whose pushes the plan's remaining steps
//! follow; a search toward the goal where that finds nothing. A transit that moves the
//! object is stopped at once, and the object re-planned for where it comes to rest. A push that brings the object or the robot
//! too close to the furniture, or that sends the object rolling toward it faster than it
//! can stop, is stopped at once too ([`ExecuteConfig::guard_m`],
//! [`ExecuteConfig::guard_lookahead_s`]). Stop at success (the paper's criterion: within
//! 0.2 m and pi/9 rad of the goal), or after a bounded number of re-plans or pushes.
//! With [`ExecuteConfig::escape`], an object hemmed in where no push passes the planners'
//! checks (the tree cannot grow from it, or the search runs out of its iteration or node
//! limit) is moved out by one push that looser checks pass, instead of the run ending
//! there.
//!
//! With learning while working, the outcome test and the choice of pushes use different
//! statistics: the test reads the library as it is updated, while the planners (and so the
//! tracking choice) keep the means they were built with until they are rebuilt.

use std::rc::Rc;
use std::time::Instant;

use exp_core::na::{Matrix3, Vector3};
use exp_core::rng::DetRng;
use exp_core::{
    Action, Global, Library, Object, PoseGaussian, Robot, Se2, Stationary, World, wrap_angle,
};
use exp_rrt::transit::TRANSIT_END_ZONE_M;
use exp_rrt::{ExpRrtPlanner, Plan};
use serde::{Deserialize, Serialize};

use crate::control::{
    DriveConfig, Followed, Observer, RestConfig, SlowZone, follow_path, follow_path_guarded,
    follow_path_leaving, settle, step, stop_robot,
};
use crate::error::{Error, Result};

/// Chi-square quantile with 3 degrees of freedom at 99%: a pose from the expected
/// distribution lands outside this bound once in a hundred pushes.
pub const CHI2_3DOF_99: f64 = 11.345;

/// A strict planner whose tree could not grow past this many nodes counts the object as
/// hemmed in, and an escape push is tried (see [`ExecuteConfig::escape`]): the start and at
/// most a few pushes from it, all boxed in.
const HEMMED_IN_NODES: usize = 5;

/// Whether a strict planner's search for the pushes alone found no way on from where the
/// object rests, so that an escape push is tried ([`ExecuteConfig::escape`]): its tree
/// could not grow past [`HEMMED_IN_NODES`] (every push from there is unsafe under the
/// strict checks), or it ran out of its iterations or nodes without reaching the goal,
/// however large its tree (a deadline is not counted: it says more about the machine).
/// The second is not checked to be local, but on the benchmark it is mostly an object
/// beside a wall or a table: the few pushes that pass lead
/// along the furniture to spots no push leaves, and the search spends its whole budget
/// there (measured on the benchmark's 240 pairs, seeds 1 and 2: 58 of 480 runs ended
/// at one of those limits; with an escape push after it, 5 more runs succeed and none
/// fewer, at the same collisions). A larger tree that cannot grow is left alone: it found room to move
/// and no way to the goal, and escaping from it changed no outcome on the same runs.
fn found_no_way_on(failure: Option<&exp_rrt::SearchFailure>) -> bool {
    use exp_rrt::SearchFailure as F;
    match failure {
        Some(F::Exhausted { nodes }) => *nodes <= HEMMED_IN_NODES,
        Some(F::IterationLimit { .. } | F::NodeLimit { .. }) => true,
        _ => false,
    }
}

/// Settings of execution with monitoring.
// Each switch is an independent part of the method that an ablation turns off.
#[allow(clippy::struct_excessive_bools)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExecuteConfig {
    /// Squared-Mahalanobis bound beyond which a push counts as strayed. Default
    /// [`CHI2_3DOF_99`].
    pub chi2_bound: f64,
    /// Standard deviations `(x m, y m, theta rad)` added to every expected distribution
    /// before the test: observation noise and what ten replays cannot see. Default
    /// (0.05 m, 0.05 m, 5 deg): the spread ten replays in a clean start underestimate once
    /// the robot's approach adds its own alignment error.
    pub floor_std: [f64; 3],
    /// The object counts as off its plan, and execution re-plans, when it rests farther than
    /// this from the plan's expected pose, metres; with tracking, when no safe push is
    /// expected to land within this (and [`ExecuteConfig::drift_rad`], an ellipse in pose
    /// space) of the plan's next pose. Default 0.4: more than the goal tolerance, so a plan
    /// still ends in or near the goal region; the remaining pushes are re-checked for safety
    /// from where the object really is before each one.
    ///
    /// Measured on the benchmark's 720 runs (seeds 1-3, with 91fde91's method;
    /// docs/results-history.md), 0.4 m and 25 deg against 0.3 m and 20 deg: 590 successes against
    /// 588 (34 won, 32 lost), 9.19 re-plans per run against 12.11, and one contact in
    /// both (seed 3, the same trial: an escape push's coast). The maze lost 10 of its 120
    /// runs (52 reached the goal against 62), the other maps gained 12. 0.5 m and 30 deg
    /// (seed 1): 189 of 240 against 0.3 m's 196 (0.4 m: 198), 8.50 re-plans, no contact.
    /// (Before the guard, at e38c04b, a looser bound cost collisions.)
    pub drift_m: f64,
    /// ... or turned farther than this from it, radians. Default 25 deg (see
    /// [`ExecuteConfig::drift_m`]).
    pub drift_rad: f64,
    /// Re-plans allowed before giving up. Default 90 (measured with `max_pushes`, see there).
    pub max_replans: usize,
    /// Pushes allowed before giving up. Default 300. The learned pushes move an object
    /// 0.1-0.3 m each, so a 12 m transport takes 50-100; one that is guarded, re-planned and
    /// escaped along a cluttered way takes up to three times that. Measured on the 240-pair
    /// benchmark against 200 pushes and 60 re-plans: of the 10 runs a limit ended, 6 now
    /// reach the goal (with 205-245 pushes) and the other 4 still fail, later (2 at the
    /// re-plan limit, 2 with no plan); no other run changes (docs/results-history.md).
    pub max_pushes: usize,
    /// Goal distance tolerance, metres (paper: 0.2).
    pub goal_tolerance_m: f64,
    /// Goal orientation tolerance, radians (paper: pi/9).
    pub goal_tolerance_rad: f64,
    /// The robot's pose controller.
    pub drive: DriveConfig,
    /// Rest detection after each push.
    pub rest: RestConfig,
    /// Fold each executed push's observed outcome into the library's statistics.
    pub learn: bool,
    /// How far the robot reverses after each push, once the object rests, metres (it
    /// retraces the push, which it just drove through). Default 0.15; it goes on, up to
    /// 0.3 m more, until its disc keeps the transit's object clearance, and never farther
    /// than the way behind is clear. 0 turns backing off off.
    pub backoff_m: f64,
    /// The robot's straight final approach to each push start, metres: its transit ends this
    /// far behind the start pose when the straight line from there to the start is free
    /// (every pose along it, 1 cm apart, passes the robot checks). Where it is not, the
    /// longest free one 2.5 cm, 5 cm, ... shorter whose start keeps the robot's bounding
    /// disc the transit's clearance from the object; where none is, the transit goes to the
    /// start itself. A transit that ends closer to the object than that clearance (there,
    /// or at a staging pose that close) drives at [`ExecuteConfig::approach_speed`] within
    /// [`exp_rrt::transit::TRANSIT_END_ZONE_M`] (0.5 m) of its end, where it may come as
    /// close to the object as its end ([`crate::control::DriveConfig::slow_zone`]).
    /// Default 0.25; 0 turns the drive-in off.
    pub approach_m: f64,
    /// Speed limit of that straight final approach (and of a transit near an end that
    /// close to the object), m/s; below about 0.035 m/s, a waypoint across that zone can
    /// take longer than the drive's timeout. Default 0.1: the pose controller lags the robot's
    /// acceleration limit, and arriving at 0.5 m/s overshoots the 3 cm gap to the object and
    /// sets a free-rolling cart moving before the push has begun.
    pub approach_speed: f64,
    /// The object counts as disturbed by a transit when it moved more than this, metres.
    /// Default 0.03. With monitoring on, a transit stops as soon as the object has been
    /// that far (or [`ExecuteConfig::disturbance_rad`]) from where it rested for three
    /// control ticks in a row; on a real robot set it well above the observation noise.
    pub disturbance_m: f64,
    /// ... or turned more than this, radians. Default 3 deg.
    pub disturbance_rad: f64,
    /// Monitor each push (outcome test and safety re-check before pushing). Off, the first
    /// plan is executed blind, as an ablation.
    pub monitor: bool,
    /// Track the plan (with monitoring on; default on): before each push, choose from where
    /// the object really is the collision-free experience whose mean outcome lands nearest
    /// the plan's next pose, instead of replaying the planned push from a pose the object
    /// is not at. On the plan that is the planned push; a few centimetres off it, a push
    /// that steers back, so that small deviations do not add up to a drift and the planned
    /// push being unsafe from the real pose does not call for a re-plan while another push
    /// is safe. Off: the paper's execution (replay the plan's pushes, re-plan when one is
    /// unsafe from the real pose). Every push is still tested against its own learned
    /// outcome distribution, and a stray still re-plans.
    #[serde(default = "default_true")]
    pub track: bool,
    /// With tracking, pushes made toward the goal pose itself once the plan is used up
    /// short of the goal region, before re-planning. Default 2.
    #[serde(default = "default_homing")]
    pub homing_pushes: usize,
    /// With tracking, how many of the best pushes are tried, in order, when no transit
    /// reaches the first one's start. Default 3.
    #[serde(default = "default_alternatives")]
    pub push_alternatives: usize,
    /// The last planner given to [`execute`] is an escape (default off): one with looser
    /// checks (say, sigma points nearer the mean), never used to plan. When the object is
    /// hemmed in (the tree of the strict planner before it, planning the pushes alone,
    /// could not grow past a handful of nodes: every push from where the object rests is
    /// unsafe under the strict checks; or it ran out of its iteration or node limit short
    /// of the goal, wherever its tree went), execution makes one escape push instead of giving up: of the pushes the
    /// escape planner's checks pass, preferably one after which some push passes the
    /// strict checks, the one whose mean outcome is farthest from the obstacles; then it
    /// plans again with the strict planners ([`ReplanReason::Escaped`]), unless the guard
    /// stopped the escape push ([`ExecuteConfig::end_after_guarded_escape`]).
    /// An object that strayed next to a wall is moved out of the corner instead of the run
    /// ending there. Needs monitoring on and at least two planners (with one, it plans as
    /// usual and no escape is made); the escape should check with the bare footprint.
    #[serde(default)]
    pub escape: bool,
    /// Guarded pushes (with monitoring on): a push stops at once, and execution goes on
    /// along the plan from where the object comes to rest, or re-plans from there
    /// ([`ReplanReason::Guarded`]; see [`ExecuteConfig::track_after_guard`] for which),
    /// when the object's or
    /// the robot's footprint comes closer than this to an obstacle or the map bounds,
    /// metres, and more than 5 mm closer than it was when the push began (so that a push
    /// planned to start beside a wall is not stopped for being there; one that starts
    /// within 5 mm is stopped at contact). The learned outcomes are checked before a push;
    /// this watches the push itself, for the push that runs outside them into the
    /// furniture. Default 0.015; 0 turns it off.
    ///
    /// Plan with the robot kept farther than this from the furniture along pushes
    /// ([`exp_rrt::ExpRrtConfig::push_robot_clearance_m`]; `exp_lab`'s runs use 2 cm), or
    /// the guard stops every push whose robot is planned to pass closer, however well the
    /// robot tracks it; [`execute`] logs a warning then. The object's sweep has no such
    /// margin with the bare-footprint planner, the last fallback: a push planned to pass
    /// within this of the furniture is stopped. The guard reads single observations: on a
    /// real robot, set it well above the observation noise.
    #[serde(default = "default_guard")]
    pub guard_m: f64,
    /// How far ahead the guard looks, seconds: besides where the object is, it checks the
    /// poses on its way to where it would be after this long at its present body twist
    /// (its velocity and yaw rate in its own frame, estimated over the last
    /// [`GUARD_VELOCITY_WINDOW_SECS`], once that much of the push has passed): an arc when
    /// the object turns, a line when it does not. Poses are checked where no point of the
    /// footprint moves more than 5 cm between them, and the push stops when any comes too
    /// close. A coasting caster object slows its speed and its turning together, so it
    /// rolls on along that arc. In six tray-cart coasts that ran into furniture, the arc
    /// from where the push ended passed 0-2 cm from where the cart came to rest in four,
    /// 6-8 cm in the two that a late kick started; a straight line passed 2-16 cm from it
    /// (9 cm in the median). An object that starts the push
    /// within the guard distance of the furniture is watched at its present pose only (see
    /// above).
    /// A robot that stops pushing does not stop the object: a caster object rolls on, a
    /// tray cart on easy wheels 30-40 cm from a quarter of a metre per second, and a guard
    /// that waits until the object itself is 1.5 cm from the furniture stops it too late.
    ///
    /// `None` (the default) learns it from the library: [`LOOKAHEAD_FACTOR`] times
    /// [`learned_lookahead_s`], how long the object went on at its speed in the
    /// experiences' own waits for rest, or [`DEFAULT_LOOKAHEAD_SECS`] for a library whose
    /// experiences record no coast. `Some(0.0)` watches the present pose only. The
    /// look-ahead is no model of the object: it extrapolates the observed motion, which
    /// over-estimates a coast that slows down. It also multiplies the velocity's noise: on a
    /// real robot, position noise of sigma becomes about sigma times 1.4 times the
    /// look-ahead over the window (10 sigma at 1.4 s) in the pose looked at.
    #[serde(default)]
    pub guard_lookahead_s: Option<f64>,
    /// After a guarded stop, go on along the plan (`true`, the default; with tracking on)
    /// instead of re-planning (`false`), if the object rests clear of the furniture: at
    /// least [`ExecuteConfig::guard_m`] plus 5 mm away, so that the next push's guard keeps
    /// the whole guard distance and looks ahead (if [`ExecuteConfig::guard_lookahead_s`] is
    /// not 0), instead of allowing its slack closer. The next push is then chosen as after
    /// any push, toward the plan's step the object is nearest. A re-plan follows as after
    /// any push, for instance when no safe push lands near the plan
    /// ([`ReplanReason::Drifted`], [`ReplanReason::PushUnsafe`]), and always when that push
    /// is stopped by the guard too ([`ReplanReason::Guarded`]). A push the guard cut short
    /// is not tested against its learned outcome (it did not end where the experience
    /// ended).
    ///
    /// Measured on the benchmark's 480 runs (seeds 1 and 2, at d9ae191, against 0a75450's
    /// runs of the same method re-planning after every stop; docs/results-history.md): 387
    /// successes against 379
    /// (18 won, 10 lost), no contact against 1, and 10.8 re-plans per run against 13.8.
    /// Going on trusts the library again right where it was just wrong, and a world can
    /// punish that: in a test world whose pushes all slide toward a wall unlike their
    /// learned outcomes, and whose object coasts farther than the 2 cm the stop leaves it
    /// from the wall, the push chosen after the stop slides the same way and coasts into
    /// the wall, where a re-plan from there chose other pushes. The benchmark's
    /// `replan-after-guard` variant measures it.
    #[serde(default = "default_true")]
    pub track_after_guard: bool,
    /// The guard also stops a push whose clearance along the way ahead is falling so fast
    /// that, at the rate it fell since the last observation, it would be under the guard
    /// distance at the next (`true`, the default; with a look-ahead). The guard acts on an
    /// observation a control period old, and a push stopped one period late can be one
    /// too many: in the benchmark (the shopping cart in the warehouse, trial 6, at c189e07;
    /// docs/results-history.md), a cart whose fixed wheels turned a push into a faster roll, and
    /// turned it, swung its way ahead from 13 cm to 6 cm from a shelf in one 50 ms step and
    /// into it in the next; the guard stopped it then, and it rolled on into the shelf.
    /// The clearance ahead is measured up to 10 cm beyond the guard distance for the
    /// trend, so the trend sees falls of up to 10 cm per observation. Like the look-ahead, it
    /// reads single observations: on a real robot, noise in the observed poses makes the
    /// way ahead jitter, and each jitter toward the furniture looks like a trend.
    #[serde(default = "default_true")]
    pub guard_trend: bool,
    /// End the run ([`Failure::EscapeGuarded`]) when the guard stops an escape push, for
    /// the object or for the robot (`true`, the default), instead of re-planning and
    /// escaping on. An escape is made where no push passes the strict checks, with checks
    /// relaxed to get the object out ([`ExecuteConfig::escape`]); the guard stopping one
    /// says that even those outcomes do not hold where the object is (or that the robot
    /// has no room to push there). An escape from beside a wall is watched at the object's
    /// present pose, with 5 mm of slack. Escaping on from there walked objects along a wall
    /// a few centimetres per push, each stopped by the guard, until one rolled into it: in
    /// a benchmark run, the tray cart in the warehouse (trial 4) made 7 guarded escape
    /// pushes in a row, its centre 26 cm nearer the wall, and the last one touched it.
    /// Measured on the benchmark's 240 runs (seed 1, d8fca06 against the same method
    /// with this off): 33 runs made a guarded escape push, and 1 of them reached the goal
    /// afterwards (docs/results-history.md).
    #[serde(default = "default_true")]
    pub end_after_guarded_escape: bool,
    /// An escape push does not use an experience the guard stopped since the object last
    /// made an unguarded push (`true`, the default): the guard stopping it says that from
    /// here its object, or its robot, heads into the furniture, and the object rests nearer
    /// that furniture now.
    /// In the benchmark (the tray cart in the maze, trial 1, at 0a75450, which re-planned
    /// after every guarded stop; docs/results-history.md) the escape push after a guarded push was
    /// the same experience from 20 cm farther along; the guard stopped it too, and the cart
    /// rolled on into the map's edge. With the rule that run ends without a contact. Where
    /// every push the escape checks pass is one of those stopped, no escape is made and
    /// the run ends as the strict planners left it ([`Failure::NoPlan`]). With
    /// [`ExecuteConfig::track_after_guard`] on as well, the rule changed none of the
    /// benchmark's 480 runs (seeds 1 and 2). The benchmark's `escape-repeats-guarded`
    /// variant turns it off.
    #[serde(default = "default_true")]
    pub escape_avoids_guarded: bool,
    /// An escape push prefers the experiences the guard would not stop if each went, from
    /// where the object rests, exactly as it was recorded (`true`, the default): the guard
    /// is run on each candidate's recorded replay, in the escape's order, and the first
    /// [`ExecuteConfig::push_alternatives`] it lets through are tried first, then, to make
    /// up that number in all, the best of those it would stop. The escape checks test where a push's outcomes come
    /// to rest and the footprints it sweeps; the guard also extrapolates the object's
    /// motion ahead while it is pushed (its look-ahead and trend), and an escape it stops
    /// ends the run ([`ExecuteConfig::end_after_guarded_escape`]). The recording is one
    /// outcome of the push, not its mean, so a push that passes may still be stopped.
    /// Measured on the benchmark's 720 runs (seeds 1-3, against the same method without
    /// it; docs/results-history.md): 588 successes against 586 (4 won, 2 lost), 75 runs ended at
    /// a guarded escape against 82, the same one contact (seed 3, an escape push's coast).
    /// It changed 13 of seed 1's runs: in one an escape now gets out and the run reaches
    /// the goal; 9 still end at a guarded escape, a few pushes sooner or later, and 3 with
    /// a tree that cannot grow.
    /// The benchmark's `escape-unscreened` variant turns it off.
    #[serde(default = "default_true")]
    pub escape_prefers_unstopped: bool,
    /// A re-plan first plans back onto the plan it leaves (plan repair), this far along
    /// it, metres: from the plan's pose nearest the object (at or after the step execution
    /// was at), the first pose at least this far along the plan's poses becomes a short
    /// search's goal (with the planner's goal tolerance and at most
    /// [`ExecuteConfig::rejoin_max_nodes`] nodes), and the plan's steps from there follow
    /// the pushes found. Where that search fails, or less than this is left of the plan,
    /// the re-plan searches toward the goal as without. 0 turns it off. Default 1.5.
    ///
    /// A re-plan usually happens a few centimetres to a few decimetres off a plan that is
    /// still good farther on, and a search back onto it is a few metres shorter than one
    /// to the goal. There is no rejoin after a re-plan for a guarded stop: the plan's
    /// pushes there are the ones the guard just stopped (in a world whose pushes slide
    /// toward a wall unlike their learned outcomes, the re-plan after the stop rejoined
    /// the plan along the wall and the object coasted into it).
    ///
    /// Measured on the benchmark (seed 1, 240 runs; docs/results-history.md has seed 2) against
    /// the same method re-planning from scratch (the `no-rejoin` variant): 80.0% success
    /// against 81.7%, 0 contacts both, but more re-plans per run (12.8 against 10.5),
    /// since the pushes after the junction go where the object already drifted off once.
    /// Side by side (with rejoins after guarded stops too), the median plan took a third
    /// of the time and the 95th percentile a sixth (9.1 ms against 27.2 ms and 121 ms
    /// against 697 ms on a busy machine). Rejoining only after a drift, a stray or a
    /// disturbance, with half the goal tolerance, or 3 m ahead were each measured no
    /// better.
    #[serde(default = "default_rejoin_m")]
    pub rejoin_m: f64,
    /// The largest tree of each search back onto the plan ([`ExecuteConfig::rejoin_m`]),
    /// nodes. Default 300. The planners are tried in order as for any plan, each with the
    /// robot's first transit and, where that fails, without: up to two searches per
    /// planner. The plan's remaining steps are then executed under the checks of the
    /// planner that found the way back, which may be narrower than theirs. Measured on
    /// the benchmark (seed 1, docs/results-history.md), rejoining with the plan's own planner
    /// only, with it and the narrower ones, or with it and the wider ones gave 77.5%,
    /// 80.0% and 77.5% success with 1, 1 and 2 contacts, against 80.8% and none.
    #[serde(default = "default_rejoin_max_nodes")]
    pub rejoin_max_nodes: usize,
}

/// The window over which the guard estimates the object's velocity
/// ([`ExecuteConfig::guard_lookahead_s`]), seconds; [`learned_lookahead_s`] measures the
/// experiences' speeds the same way.
pub const GUARD_VELOCITY_WINDOW_SECS: f64 = 0.2;

/// The look-ahead when the library records no coast ([`learned_lookahead_s`]), seconds.
pub const DEFAULT_LOOKAHEAD_SECS: f64 = 1.0;

/// The guard looks ahead this many times the library's coast ([`learned_lookahead_s`]) by
/// default ([`ExecuteConfig::guard_lookahead_s`]). The coasts that reach the furniture are
/// the long ones: an experience keeps one of its replays' trajectories, and in the
/// benchmark's runs the tray cart's coasts into furniture took 1.45-1.65 s at their
/// speed against the library's 95th percentile of 1.38 s. Measured on the benchmark's
/// tray-cart runs (60 per seed; docs/results-history.md), factors 1, 1.5 and 2 gave 3, 2 and 0
/// collisions with seed 1 (31, 35 and 35 successes) and 3, 1 and 0 with seed 2 (31, 35
/// and 33); the straight look-ahead at factor 1 gave 4 and 5 (30 and 32).
pub const LOOKAHEAD_FACTOR: f64 = 2.0;

/// The guard's look-ahead learned from a library ([`ExecuteConfig::guard_lookahead_s`]):
/// for each experience whose sequence records the wait for rest after its last command
/// ([`exp_core::Sequence::coast`]) and whose object was still moving then (2 cm/s or
/// more), the distance it rolled on over its speed when the command ended; of those, the
/// 95th percentile. `None` when no experience has such a coast (a library imported from
/// logs cut at the last command).
#[must_use]
pub fn learned_lookahead_s(library: &Library) -> Option<f64> {
    let mut secs: Vec<f64> = library
        .experiences
        .iter()
        .filter_map(|e| e.sequence.coast(GUARD_VELOCITY_WINDOW_SECS))
        .filter(|c| c.speed_mps >= 0.02)
        .filter_map(|c| c.secs_at_speed())
        .collect();
    if secs.is_empty() {
        return None;
    }
    secs.sort_by(f64::total_cmp);
    let rank = (0.95 * (secs.len() - 1) as f64).round() as usize;
    Some(secs[rank])
}

fn default_guard() -> f64 {
    0.015
}

fn default_alternatives() -> usize {
    3
}

fn default_true() -> bool {
    true
}

fn default_homing() -> usize {
    2
}

fn default_rejoin_m() -> f64 {
    1.5
}

fn default_rejoin_max_nodes() -> usize {
    300
}

impl ExecuteConfig {
    /// Refuses settings execution cannot work with ([`Error::Config`], naming the field);
    /// [`execute`] checks them before anything moves.
    ///
    /// # Errors
    ///
    /// A distance, or the guard's look-ahead, that is negative or not finite; an approach
    /// speed that is not a finite positive speed; fewer than 2 nodes for a search back
    /// onto the plan while rejoining is on.
    pub fn validate(&self) -> Result<()> {
        fn non_negative(name: &str, value: f64, zero: &str) -> Result<()> {
            if value.is_finite() && value >= 0.0 {
                return Ok(());
            }
            Err(Error::Config {
                reason: format!("{name} must be a finite non-negative number{zero}, got {value}"),
            })
        }
        non_negative("guard_m", self.guard_m, "")?;
        non_negative("approach_m", self.approach_m, " (0 turns the drive-in off)")?;
        if !(self.approach_speed.is_finite() && self.approach_speed > 0.0) {
            return Err(Error::Config {
                reason: format!(
                    "approach_speed must be a finite positive speed, got {}",
                    self.approach_speed
                ),
            });
        }
        non_negative("rejoin_m", self.rejoin_m, " (0 turns rejoining off)")?;
        if self.rejoin_m > 0.0 && self.rejoin_max_nodes < 2 {
            return Err(Error::Config {
                reason: format!(
                    "rejoin_max_nodes must be at least 2 for a search back onto the plan, got {} \
                     (rejoin_m 0 turns rejoining off)",
                    self.rejoin_max_nodes
                ),
            });
        }
        if let Some(s) = self.guard_lookahead_s {
            non_negative("guard_lookahead_s", s, "")?;
        }
        Ok(())
    }
}

impl Default for ExecuteConfig {
    fn default() -> Self {
        Self {
            chi2_bound: CHI2_3DOF_99,
            floor_std: [0.05, 0.05, 5f64.to_radians()],
            drift_m: 0.4,
            drift_rad: 25f64.to_radians(),
            max_replans: 90,
            max_pushes: 300,
            goal_tolerance_m: 0.2,
            goal_tolerance_rad: std::f64::consts::PI / 9.0,
            drive: DriveConfig::default(),
            rest: RestConfig::default(),
            learn: false,
            monitor: true,
            backoff_m: 0.15,
            approach_m: 0.25,
            approach_speed: 0.1,
            disturbance_m: 0.03,
            disturbance_rad: 3f64.to_radians(),
            track: true,
            homing_pushes: 2,
            push_alternatives: 3,
            escape: false,
            guard_m: default_guard(),
            guard_lookahead_s: None,
            track_after_guard: true,
            guard_trend: true,
            end_after_guarded_escape: true,
            escape_avoids_guarded: true,
            escape_prefers_unstopped: true,
            rejoin_m: default_rejoin_m(),
            rejoin_max_nodes: default_rejoin_max_nodes(),
        }
    }
}

/// Why an execution stopped short of the goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Failure {
    /// The planner found no plan (from the start or after a re-plan).
    NoPlan {
        /// The planner's message.
        reason: String,
    },
    /// More re-plans were needed than allowed.
    ReplanLimit {
        /// The limit.
        limit: usize,
    },
    /// More pushes were needed than allowed.
    PushLimit {
        /// The limit.
        limit: usize,
    },
    /// An escape push was stopped by the guard
    /// ([`ExecuteConfig::end_after_guarded_escape`]).
    EscapeGuarded,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::NoPlan { reason } => write!(f, "no plan: {reason}"),
            Failure::ReplanLimit { limit } => write!(f, "re-plan limit ({limit}) reached"),
            Failure::PushLimit { limit } => write!(f, "push limit ({limit}) reached"),
            Failure::EscapeGuarded => write!(f, "an escape push was stopped by the guard"),
        }
    }
}

/// Why a re-plan happened.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReplanReason {
    /// The object ended outside the push's outcome distribution (placed where it started).
    Strayed,
    /// The object drifted farther from the plan's expected pose than the drift bound (with
    /// tracking: it is off the plan, and no safe push is expected to land within the bound
    /// of the plan's next pose).
    Drifted,
    /// No transit to the next push's start pose exists (with tracking: to any of the best
    /// pushes' starts), or the robot could not follow it.
    TransitBlocked,
    /// The plan ran out of steps without reaching the goal region (with tracking, also after
    /// the homing pushes toward the goal).
    PlanExhausted,
    /// The object moved while the robot travelled to the push start (it was bumped).
    Disturbed,
    /// The next push, replayed from where the object really is, would not be collision-free
    /// (sigma points or swept footprints): pushing anyway is unsafe. With tracking: no
    /// usable push from there is both collision-free and expected to land near the plan's
    /// next pose, while the object is still on the plan. Also when the robot's arrival
    /// nudged the object to where the chosen push is no longer collision-free.
    PushUnsafe,
    /// An escape push out of a spot where no push was safe by the strict checks is done
    /// (see [`ExecuteConfig::escape`]): plan again.
    Escaped,
    /// A push was stopped short because the object or the robot came too close to an
    /// obstacle (see [`ExecuteConfig::guard_m`]; [`ExecuteConfig::track_after_guard`] says
    /// when execution goes on along the plan instead, and
    /// [`ExecuteConfig::end_after_guarded_escape`] when an escape push stopped ends the
    /// run).
    Guarded,
}

/// Something that happened during execution, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    /// A plan was made from `object` ([x, y, yaw]).
    Planned {
        /// World time, seconds.
        time_secs: f64,
        /// Object pose the plan starts from.
        object: [f64; 3],
        /// Pushes in the plan.
        steps: usize,
        /// Planning time, milliseconds.
        plan_time_ms: f64,
        /// The plan rejoins the one being followed: its first pushes lead back onto that
        /// plan, whose remaining steps follow ([`ExecuteConfig::rejoin_m`]). At the
        /// junction the steps meet within the planner's goal tolerance, not exactly, and
        /// the first step after it has no transit (execution plans each transit anyway).
        #[serde(default)]
        rejoined: bool,
    },
    /// A push was carried out.
    Pushed {
        /// World time when the object came to rest, seconds.
        time_secs: f64,
        /// The experience replayed.
        experience: u32,
        /// Where the object started.
        object_start: [f64; 3],
        /// The mean of the push's learned outcome from where the object started.
        expected: [f64; 3],
        /// The pose the push aimed for: the plan's expected mean for this step (from where
        /// the plan expected the object to start); with tracking, past the plan's last step,
        /// the goal.
        planned: [f64; 3],
        /// Where the object came to rest.
        observed: [f64; 3],
        /// Squared Mahalanobis distance of the observation (floored covariance).
        mahalanobis_sq: f64,
        /// An escape push out of a spot where no push passed the strict checks (checked by
        /// the escape planner; see [`ExecuteConfig::escape`]).
        #[serde(default)]
        escape: bool,
        /// Stopped short by the guard (see [`ExecuteConfig::guard_m`]): `observed` is where
        /// the object came to rest after the stop.
        #[serde(default)]
        guarded: bool,
        /// Where the robot started the push, in the frame of the experience's start pose
        /// placed on the object at `object_start` (where it was when the commands began,
        /// after the transit): `[forward, left, turned]` (metres, radians). Learning starts
        /// each push exactly at that pose; execution stops within the drive's tolerances
        /// ([`DriveConfig::pos_tol_m`], [`DriveConfig::yaw_tol_rad`]) of it as placed on
        /// the object before the transit, so a nudge during the transit shows here too.
        /// `None` in reports written before it was recorded.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        robot_start_error: Option<[f64; 3]>,
        /// The robot arrived by the slow straight drive-in from the staging pose
        /// ([`ExecuteConfig::approach_m`]), not by a transit to the push start itself
        /// (where the line from the staging pose is blocked). False in reports written
        /// before it was recorded.
        #[serde(default)]
        drive_in: bool,
    },
    /// No planner found a plan from `object` ([x, y, yaw]). The run ends there
    /// ([`Failure::NoPlan`]) unless an escape push follows ([`ExecuteConfig::escape`]).
    PlanFailed {
        /// World time, seconds.
        time_secs: f64,
        /// Object pose the planners started from.
        object: [f64; 3],
        /// Time spent on every planner's attempts, milliseconds.
        plan_time_ms: f64,
        /// The last planner's error.
        reason: String,
    },
    /// A re-plan was triggered at `object`.
    Replan {
        /// World time, seconds.
        time_secs: f64,
        /// Why.
        reason: ReplanReason,
        /// Object pose at that moment.
        object: [f64; 3],
    },
}

/// The outcome of an execution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExecutionReport {
    /// Whether the object ended within the goal tolerances.
    pub success: bool,
    /// Re-plans made (the first plan is not counted).
    pub replans: usize,
    /// Pushes carried out.
    pub pushes: usize,
    /// Of those, pushes chosen by plan tracking instead of the plan's own
    /// ([`ExecuteConfig::track`]).
    #[serde(default)]
    pub tracking_pushes: usize,
    /// Of the re-plans, those that rejoined the plan being followed
    /// ([`ExecuteConfig::rejoin_m`]) instead of searching toward the goal.
    #[serde(default)]
    pub rejoins: usize,
    /// Of the pushes, those the guard stopped short ([`ExecuteConfig::guard_m`]), escape pushes
    /// included. Each is followed by a re-plan ([`ReplanReason::Guarded`]) unless the run
    /// ends there or [`ExecuteConfig::track_after_guard`] goes on along the plan.
    #[serde(default)]
    pub guarded_pushes: usize,
    /// Of the pushes, those the robot reached by a transit to the push start itself, with
    /// no drive-in ([`ExecuteConfig::approach_m`]: no straight line in was free, or no
    /// transit reached its staging pose), escape pushes included. 0 in reports written
    /// before it was counted.
    #[serde(default)]
    pub direct_arrivals: usize,
    /// The guard's look-ahead, seconds, as configured or learned from the library
    /// ([`ExecuteConfig::guard_lookahead_s`]); 0 when the guard is off.
    #[serde(default)]
    pub guard_lookahead_s: f64,
    /// The object's final observed pose.
    pub final_object: [f64; 3],
    /// Distance of the final pose to the goal, metres.
    pub final_dist_m: f64,
    /// Orientation error of the final pose, radians.
    pub final_yaw_rad: f64,
    /// Total planning time over all plans, milliseconds.
    pub plan_time_ms_total: f64,
    /// Why it failed, if it did.
    pub failure: Option<Failure>,
    /// What happened, in order.
    pub events: Vec<Event>,
    /// Every plan made (the first, then one per re-plan), for drawing. A plan that
    /// rejoined the one before it ([`Event::Planned`]'s `rejoined`) is that plan's
    /// remaining steps after pushes of its own, joined within the goal tolerance.
    #[serde(skip)]
    pub plans: Vec<Plan>,
}

/// A report of nothing done yet: no pushes, no events, no failure, and the goal
/// infinitely far.
impl Default for ExecutionReport {
    fn default() -> Self {
        Self::empty()
    }
}

impl ExecutionReport {
    fn empty() -> Self {
        Self {
            success: false,
            replans: 0,
            pushes: 0,
            tracking_pushes: 0,
            rejoins: 0,
            guarded_pushes: 0,
            direct_arrivals: 0,
            guard_lookahead_s: 0.0,
            final_object: [0.0; 3],
            final_dist_m: f64::INFINITY,
            final_yaw_rad: f64::INFINITY,
            plan_time_ms_total: 0.0,
            failure: None,
            events: Vec::new(),
            plans: Vec::new(),
        }
    }

    fn finish(&mut self, fin: Se2<Global, Object>, goal: &Se2<Global, Object>, at_goal: bool) {
        self.final_object = fin.to_array();
        self.final_dist_m = fin.distance(goal);
        self.final_yaw_rad = wrap_angle(fin.theta() - goal.theta()).abs();
        self.success = self.success || at_goal;
        if self.success {
            self.failure = None;
        }
    }
}

fn floor_matrix(std: &[f64; 3]) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(
        std[0] * std[0],
        std[1] * std[1],
        std[2] * std[2],
    ))
}

/// Carries out pushes from the world's current state until the object reaches `goal`.
///
/// `planners` are tried in order for every (re-)plan; the one whose plan is being executed
/// also checks its pushes and plans its transits. (A planner with a padded object
/// footprint first, the bare footprint as fallback, keeps a clearance where there is room
/// and still plans out of tight spots.) With [`ExecuteConfig::escape`] the last of them only
/// checks escape pushes for an object hemmed in. `library` must be the library they were built from; with `cfg.learn` every
/// executed push's outcome (relative to where the object actually started) is folded into
/// its experience's statistics. Every control tick is reported to `observer`.
// One loop over plans and their steps, with labelled `continue`s for the re-plans; the tests
// and motions it calls are functions of their own, and splitting the loop would scatter its
// control flow.
#[allow(clippy::too_many_lines)]
pub fn execute<W: World, O: Observer + ?Sized>(
    world: &mut W,
    planners: &[&ExpRrtPlanner],
    library: &mut Library,
    goal: Se2<Global, Object>,
    cfg: &ExecuteConfig,
    rng: &mut DetRng,
    observer: &mut O,
) -> Result<ExecutionReport> {
    cfg.validate()?;
    let lookahead_s = cfg.guard_lookahead_s.unwrap_or_else(|| {
        learned_lookahead_s(library).map_or_else(
            || {
                tracing::info!(
                    secs = DEFAULT_LOOKAHEAD_SECS,
                    "no experience records the object's coast: the guard looks ahead by default"
                );
                DEFAULT_LOOKAHEAD_SECS
            },
            |secs| LOOKAHEAD_FACTOR * secs,
        )
    });
    tracing::debug!(lookahead_s, "the guard's look-ahead");
    let cfg = &ExecuteConfig {
        guard_lookahead_s: Some(lookahead_s),
        ..cfg.clone()
    };
    if cfg.monitor
        && cfg.guard_m > 0.0
        && planners
            .iter()
            .any(|p| p.config().push_robot_clearance_m < cfg.guard_m)
    {
        tracing::warn!(
            guard_m = cfg.guard_m,
            "a planner keeps the robot closer than the guard distance to the furniture along \
             pushes (ExpRrtConfig::push_robot_clearance_m): the guard will stop those pushes"
        );
    }
    let floor = floor_matrix(&cfg.floor_std);
    let mut report = ExecutionReport::empty();
    if cfg.monitor && cfg.guard_m > 0.0 {
        report.guard_lookahead_s = lookahead_s;
    }
    let at_goal = |p: &Se2<Global, Object>| {
        p.distance(&goal) <= cfg.goal_tolerance_m && p.angle_to(&goal) <= cfg.goal_tolerance_rad
    };

    // Set when a plan made without the robot's first transit (the robot stood where no
    // transit could be planned from) found that transit blocked: the next plan from the same
    // spot must include it, or it would be the same plan again.
    let mut transit_required = false;
    // The experiences the guard stopped since the object's last unguarded push (see
    // [`ExecuteConfig::escape_avoids_guarded`]).
    let mut guarded_here: Vec<u32> = Vec::new();
    // The plan being followed, for the next re-plan to rejoin.
    let mut following: Option<FollowedPlan> = None;
    'replan: loop {
        let obs = world.observe();
        if at_goal(&obs.object) {
            report.success = true;
            break;
        }
        step_clear_if_stuck(world, planners, cfg, observer)?;
        // Plans (and their first transits) start from where the robot stands still: after
        // a transit stopped short (the object moved, or a waypoint timed out) it may still
        // be rolling.
        let radius = planners.first().map_or(0.0, |p| p.robot_radius());
        stop_robot(world, radius, cfg.drive.dt_secs, observer).map_err(Error::world)?;
        let obs = world.observe();
        let (strict, escape) = match planners.split_last() {
            Some((last, rest)) if cfg.escape && !rest.is_empty() => (rest, Some(*last)),
            _ => (planners, None),
        };
        let mut no_way_on = false;
        // Not after a guarded stop that re-planned: the plan's pushes there are what the
        // guard just stopped (as with going on after a guarded stop, the world can punish
        // trusting them again).
        let after_guard = matches!(
            report.events.last(),
            Some(Event::Replan {
                reason: ReplanReason::Guarded,
                ..
            })
        );
        let rejoin = following
            .as_ref()
            .filter(|_| cfg.rejoin_m > 0.0 && !after_guard)
            .and_then(|f| Some((f, rejoin_node(f, &obs.object, cfg)?, cfg.rejoin_max_nodes)));
        let Some((plan, planner_index, with_transit)) = timed_plan(
            strict,
            &obs,
            &goal,
            rejoin,
            transit_required,
            rng,
            &mut report,
            &mut no_way_on,
        ) else {
            let Some(escape) = escape.filter(|_| no_way_on && cfg.monitor) else {
                break;
            };
            // The escape moves the object off wherever the last plan went.
            following = None;
            if report.pushes >= cfg.max_pushes {
                report.failure = Some(Failure::PushLimit {
                    limit: cfg.max_pushes,
                });
                break;
            }
            let strict_last = strict.last().copied().unwrap_or(escape);
            let avoid: &[u32] = if cfg.escape_avoids_guarded {
                &guarded_here
            } else {
                &[]
            };
            let found = escape_push(
                world,
                (escape, strict_last),
                library,
                &goal,
                avoid,
                cfg,
                rng,
                observer,
            )?;
            let reason = match found {
                None => break,
                Some((chosen, PushOutcome::Pushed(pushed))) => {
                    report.pushes += 1;
                    transit_required = false;
                    note_guarded(&mut guarded_here, chosen, pushed.guarded);
                    record_push(&mut report, library, chosen, &pushed, None, &floor, cfg)?;
                    if at_goal(&pushed.after.object) {
                        report.failure = None;
                        report.success = true;
                        break;
                    }
                    if pushed.guarded && cfg.end_after_guarded_escape {
                        report.failure = Some(Failure::EscapeGuarded);
                        break;
                    }
                    if pushed.guarded {
                        ReplanReason::Guarded
                    } else {
                        ReplanReason::Escaped
                    }
                }
                Some((_, PushOutcome::Disturbed)) => ReplanReason::Disturbed,
                Some((_, PushOutcome::Unsafe)) => ReplanReason::PushUnsafe,
                Some((_, PushOutcome::TransitFailed | PushOutcome::NoTransit)) => {
                    ReplanReason::TransitBlocked
                }
            };
            report.failure = None;
            if !note_replan(&mut report, reason, &world.observe(), cfg) {
                break;
            }
            continue 'replan;
        };
        let planner = strict[planner_index];

        // The plan's object poses: where each step starts, then where the last one ends.
        let nodes: Rc<Vec<Se2<Global, Object>>> = Rc::new(
            plan.steps
                .first()
                .map(|s| s.object_start)
                .into_iter()
                .chain(plan.steps.iter().map(|s| s.expected.mean()))
                .collect(),
        );
        let plan = Rc::new(plan);
        let tracking = cfg.monitor && cfg.track;
        // The next step of the plan, and the pushes made toward the goal past its end.
        let mut k = 0;
        let mut homing = 0;
        let mut pushes_this_plan = 0_usize;
        // The last push of this plan was stopped by the guard.
        let mut guarded_last = false;
        loop {
            if report.pushes >= cfg.max_pushes {
                report.failure = Some(Failure::PushLimit {
                    limit: cfg.max_pushes,
                });
                break 'replan;
            }
            let here = world.observe();
            if tracking {
                k = along_plan(&nodes, k, &here.object, cfg);
            }
            following = Some(FollowedPlan {
                nodes: Rc::clone(&nodes),
                plan: Rc::clone(&plan),
                k,
            });
            // The pose this push aims for, and the plan's push for it.
            let (planned, target) = if let Some(s) = plan.steps.get(k) {
                (Some(s.experience), s.expected.mean())
            } else if tracking && homing < cfg.homing_pushes {
                homing += 1;
                (None, goal)
            } else {
                break;
            };
            // The plan checked its push from the planned pose; the object is where it is.
            let candidates = choose_pushes(planner, planned, &here.object, &target, cfg);
            if candidates.is_empty() {
                // With tracking, no safe push lands near the plan's next pose: off the plan
                // (drifted) or hemmed in where it is.
                let off = tracking
                    && nodes
                        .get(k)
                        .is_some_and(|n| drift_cost(cfg, &here.object, n) > 1.0);
                let reason = if planned.is_none() {
                    // Homing past the plan's end found no push toward the goal.
                    ReplanReason::PlanExhausted
                } else if off {
                    ReplanReason::Drifted
                } else {
                    ReplanReason::PushUnsafe
                };
                if !note_replan(&mut report, reason, &here, cfg) {
                    break 'replan;
                }
                continue 'replan;
            }
            // The last planner has the bare footprint: backing off is measured against the
            // real object, not a padded planner's grown one.
            let bare = strict.last().copied().unwrap_or(planner);
            // The candidate tried last, and what came of it.
            let mut chosen = candidates[0];
            let mut outcome = PushOutcome::NoTransit;
            for &candidate in &candidates {
                let Some(experience) = library.get(candidate) else {
                    return Err(Error::Config {
                        reason: format!(
                            "the plan uses experience {candidate} which the library lacks"
                        ),
                    });
                };
                let sequence = experience.sequence.clone();
                chosen = candidate;
                outcome = push_once(
                    world, planner, bare, candidate, &sequence, cfg, rng, observer,
                )?;
                // No transit to this push's start (nothing moved): the next candidate.
                if !matches!(outcome, PushOutcome::NoTransit) {
                    break;
                }
            }
            let pushed = match outcome {
                PushOutcome::Pushed(pushed) => pushed,
                other => {
                    let reason = if matches!(other, PushOutcome::Disturbed) {
                        ReplanReason::Disturbed
                    } else if matches!(other, PushOutcome::Unsafe) {
                        ReplanReason::PushUnsafe
                    } else {
                        transit_required = pushes_this_plan == 0 && !with_transit;
                        ReplanReason::TransitBlocked
                    };
                    if !note_replan(&mut report, reason, &world.observe(), cfg) {
                        break 'replan;
                    }
                    continue 'replan;
                }
            };
            report.pushes += 1;
            pushes_this_plan += 1;
            note_guarded(&mut guarded_here, chosen, pushed.guarded);
            if Some(chosen) != planned {
                report.tracking_pushes += 1;
            }
            transit_required = false;

            let d2 = record_push(
                &mut report,
                library,
                chosen,
                &pushed,
                Some(&target),
                &floor,
                cfg,
            )?;
            let after = pushed.after;
            if at_goal(&after.object) {
                report.success = true;
                break 'replan;
            }
            if pushed.guarded {
                // From near the furniture, the next push's guard would watch the present
                // pose only and allow its slack closer: going on from there would walk the
                // object in toward the furniture a little with every push.
                let clear = PushGuard::looks_ahead_from(bare, &after.object, cfg.guard_m);
                if !tracking || !cfg.track_after_guard || guarded_last || !clear {
                    if !note_replan(&mut report, ReplanReason::Guarded, &after, cfg) {
                        break 'replan;
                    }
                    continue 'replan;
                }
                // Cut short, the push did not do its step: the next push aims along the
                // plan from where the object rests (`along_plan` moves on if it did).
                guarded_last = true;
                continue;
            }
            guarded_last = false;
            // With tracking, the next push steers back toward the plan; drifting is judged
            // when it is chosen.
            let drift_from = (!tracking).then_some(&target);
            if let Some(reason) = monitor_verdict(cfg, d2, &after.object, drift_from) {
                if !note_replan(&mut report, reason, &after, cfg) {
                    break 'replan;
                }
                continue 'replan;
            }
            // The next step follows (with tracking, `along_plan` skips any the push already
            // did). Measured on the 240-pair benchmark (its earlier draw) against staying on the step after a
            // push that fell short (and pushing toward the same pose again): 70.8% success
            // and 60 collisions against 68.3% and 64, for 8.2 re-plans per run against 6.3.
            k = (k + 1).min(plan.steps.len());
        }
        // The plan is used up but the goal region was not reached.
        if !note_replan(
            &mut report,
            ReplanReason::PlanExhausted,
            &world.observe(),
            cfg,
        ) {
            break;
        }
    }

    report.finish(
        world.observe().object,
        &goal,
        at_goal(&world.observe().object),
    );
    Ok(report)
}

/// Travels to the push start around the object where it is, replays the sequence's
/// commands open loop and waits for rest.
#[allow(clippy::too_many_arguments)]
fn push_once<W: World, O: Observer + ?Sized>(
    world: &mut W,
    planner: &ExpRrtPlanner,
    bare: &ExpRrtPlanner,
    experience: u32,
    sequence: &exp_core::Sequence,
    cfg: &ExecuteConfig,
    rng: &mut DetRng,
    observer: &mut O,
) -> Result<PushOutcome> {
    let now = world.observe();
    let push_start: Se2<Global, Robot> = now.object * sequence.start_robot_in_object();
    // Travel to a staging pose behind the push start, then drive straight in along the
    // push's own line where that line is clear: a transit that ends in contact range may
    // come that close to the object within half a metre of its end.
    let Some(legs) = transit_legs(planner, bare, &now, &push_start, cfg, rng) else {
        tracing::info!("no transit to the push start");
        return Ok(PushOutcome::NoTransit);
    };
    // A transit and the drive-in, or a transit to the push start itself.
    let drive_in = legs.len() == 2;
    for (i, Leg { path: leg, drive }) in legs.iter().enumerate() {
        tracing::debug!(
            leg = i,
            time_secs = world.observe().time_secs,
            waypoints = ?leg.iter().map(Se2::to_array).collect::<Vec<_>>(),
            "transit leg"
        );
        // With monitoring, a transit that moves the object (three ticks in a row beyond the
        // bound: not one noisy observation) stops at once, before it shoves it anywhere.
        let mut beyond = 0_u32;
        let moved = |o: &exp_core::Observation| {
            let off = o.object.distance(&now.object) > cfg.disturbance_m
                || o.object.angle_to(&now.object) > cfg.disturbance_rad;
            beyond = if off { beyond + 1 } else { 0 };
            cfg.monitor && beyond >= 3
        };
        let planners = (planner, bare);
        let followed = follow_leg(world, leg, drive, planners, i > 0, &now, observer, moved);
        let followed = followed.map_err(Error::world)?;
        tracing::debug!(
            leg = i,
            waypoints = leg.len(),
            moved_m = world.observe().object.distance(&now.object),
            "transit leg done"
        );
        if followed == Followed::Stopped {
            tracing::info!(
                leg = i,
                moved_m = world.observe().object.distance(&now.object),
                "the transit moved the object: stopped"
            );
            // Re-plan from where the object comes to rest.
            settle(world, cfg.drive.dt_secs, &cfg.rest, observer).map_err(Error::world)?;
            return Ok(PushOutcome::Disturbed);
        }
        if followed != Followed::Reached {
            tracing::info!(
                waypoints = leg.len(),
                "the robot could not follow its transit"
            );
            return Ok(PushOutcome::TransitFailed);
        }
    }
    let arrived = world.observe();
    let start = arrived.object;
    // Where the robot stands against where the push starts, placed on the object where it
    // is now: forward, left, turned.
    let robot_start_error =
        ((start * sequence.start_robot_in_object()).inverse() * arrived.robot).to_array();
    tracing::debug!(?robot_start_error, "arrived at the push start");
    if cfg.monitor
        && (start.distance(&now.object) > cfg.disturbance_m
            || start.angle_to(&now.object) > cfg.disturbance_rad)
    {
        tracing::info!(
            moved_m = start.distance(&now.object),
            turned_rad = start.angle_to(&now.object),
            drive_in,
            "the object moved during the transit"
        );
        return Ok(PushOutcome::Disturbed);
    }
    // The push was checked from where the object rested before the transit; the transit may
    // have nudged it (less than the disturbance bound): check again from where it is now.
    if cfg.monitor && planner.check_push(experience, &start) != Some(true) {
        tracing::info!("the push is no longer safe from where the object is after the transit");
        return Ok(PushOutcome::Unsafe);
    }
    let (after, guarded) = replay_push(world, bare, sequence, cfg, observer)?;
    Ok(PushOutcome::Pushed(Pushed {
        start,
        after,
        guarded,
        robot_start_error,
        drive_in,
    }))
}

/// One leg of the robot's way to a push start.
struct Leg {
    /// The poses to pass through, from where the robot stands.
    path: Vec<Se2<Global, Robot>>,
    /// How to drive it.
    drive: DriveConfig,
}

/// The robot's way to `push_start` from where `now` has it (see [`push_once`] and
/// [`staging_pose`]): a transit and the drive-in, or a transit to the push start itself;
/// `None` where no transit is found. A transit that ends closer to the object than the transit clearance (at the push
/// start itself, where there is no drive-in, or at a full-length staging pose that close;
/// a shortened one keeps the clearance) may come that close within
/// [`TRANSIT_END_ZONE_M`] of its end: it drives through that zone at
/// [`ExecuteConfig::approach_speed`] ([`DriveConfig::slow_zone`]). At the transit's speed
/// it once brushed a tray cart there, and the cart rolled 15 cm into a table (benchmark,
/// seed 2).
fn transit_legs(
    planner: &ExpRrtPlanner,
    bare: &ExpRrtPlanner,
    now: &exp_core::Observation,
    push_start: &Se2<Global, Robot>,
    cfg: &ExecuteConfig,
    rng: &mut DetRng,
) -> Option<Vec<Leg>> {
    let approach_speed = cfg.approach_speed.min(cfg.drive.max_speed);
    let transit = |path: Vec<Se2<Global, Robot>>| {
        let end = *path.last()?;
        let slow_zone = (!bare.robot_clear_of_object(&end, &now.object)).then_some(SlowZone {
            center: [end.x(), end.y()],
            radius_m: TRANSIT_END_ZONE_M,
            max_speed: approach_speed,
        });
        Some(Leg {
            path,
            drive: DriveConfig {
                slow_zone,
                ..cfg.drive
            },
        })
    };
    let staging = staging_pose(bare, push_start, &now.object, cfg.approach_m);
    tracing::debug!(
        drive_in_m = staging.map(|s| s.distance(push_start)),
        "the drive-in to the push start"
    );
    // The transit ends at the staging pose, stopped and aligned; then a straight drive in,
    // slowly.
    if let Some(staging) = staging
        && let Some(leg) = planner
            .plan_transit(&now.robot, &staging, &now.object, rng)
            .and_then(transit)
    {
        let drive_in = Leg {
            path: vec![staging, *push_start],
            drive: DriveConfig {
                max_speed: approach_speed,
                ..cfg.drive
            },
        };
        return Some(vec![leg, drive_in]);
    }
    let leg = planner
        .plan_transit(&now.robot, push_start, &now.object, rng)
        .and_then(transit)?;
    Some(vec![leg])
}

/// How much shorter each drive-in tried after a blocked one is, metres (see
/// [`staging_pose`]).
const DRIVE_IN_SHORTEN_M: f64 = 0.025;

/// The staging pose of the drive-in to `push_start` with the object at `object`:
/// `approach_m` behind the start where the straight line in from there is clear
/// ([`drive_in_clear`]); where it is not, the longest clear one of those
/// [`DRIVE_IN_SHORTEN_M`], twice that, ... shorter (at most 10 m shorter) whose pose keeps
/// the robot's bounding disc the transit's clearance from the object
/// ([`ExpRrtPlanner::robot_clear_of_object`]). `None` where there is none, or `approach_m`
/// is not positive. Both are checked with `bare`, the bare footprints' planner: a
/// padded planner's object, grown by up to 15 cm, would block every drive-in to a start
/// 3 cm from the real one, and the clearance is the real object's.
///
/// Without a drive-in the transit goes to the push start itself, and may come as close to
/// the object as the start within [`TRANSIT_END_ZONE_M`] of it (which [`transit_legs`]
/// drives through slowly); a chair 1.4 cm inside the clearance behind the full staging
/// pose was enough for that in a benchmark run (seed 2), where the robot brushed a tray
/// cart, at the transit's speed then, and the cart rolled 15 cm into a table. A shorter
/// staging pose keeps the transit's clearance, so that the transit to it does not come
/// closer: for the default square robot, whose bounding disc reaches 0.1 m past its front,
/// that is a staging pose at least about 0.12 m behind a push start 3 cm from a flat face.
fn staging_pose(
    bare: &ExpRrtPlanner,
    push_start: &Se2<Global, Robot>,
    object: &Se2<Global, Object>,
    approach_m: f64,
) -> Option<Se2<Global, Robot>> {
    if !(approach_m.is_finite() && approach_m > 0.0) {
        return None;
    }
    let behind = |d: f64| *push_start * Se2::<Robot, Robot>::new_unchecked(-d, 0.0, 0.0);
    let full = behind(approach_m);
    if drive_in_clear(bare, &full, push_start, object) {
        return Some(full);
    }
    // Tried longest first; approaches are a few decimetres.
    let tries = (approach_m / DRIVE_IN_SHORTEN_M).ceil().min(400.0) as u32;
    (1..tries)
        .map(|j| approach_m - DRIVE_IN_SHORTEN_M * f64::from(j))
        .filter(|&d| d > 1e-9)
        .map(behind)
        .filter(|staging| bare.robot_clear_of_object(staging, object))
        .find(|staging| drive_in_clear(bare, staging, push_start, object))
}

/// How far apart the drive-in's poses are checked, metres (see [`drive_in_clear`]).
const DRIVE_IN_STEP_M: f64 = 0.01;

/// Whether the robot may drive straight from `staging` in to `push_start` with the object
/// at `object`: every pose along the line, [`DRIVE_IN_STEP_M`] apart, passes `planner`'s
/// robot checks (bounds, obstacles, `planner`'s object footprint overlapped by no more
/// than the contact tolerance; execution passes the bare-footprint planner), and keeps the
/// robot's footprint [`exp_rrt::ExpRrtConfig::push_robot_clearance_m`] from the furniture
/// and the bounds, as the push itself does. The push start itself is left out: the push
/// check's robot sweep checks it, with that clearance. A post or a table corner beside the
/// line, which neither end touches, is found. Without the clearance a staging pose 0.2 mm
/// from a table passed, and the robot touched the table on its way there (a benchmark
/// run; the transit's last straight approach keeps the footprint as far from the
/// furniture as it is at the end).
fn drive_in_clear(
    planner: &ExpRrtPlanner,
    staging: &Se2<Global, Robot>,
    push_start: &Se2<Global, Robot>,
    object: &Se2<Global, Object>,
) -> bool {
    let keep = planner.config().push_robot_clearance_m;
    let n = (staging.distance(push_start) / DRIVE_IN_STEP_M)
        .ceil()
        .max(1.0) as usize;
    (0..n).all(|j| {
        let at = staging.interpolate(push_start, j as f64 / n as f64);
        planner.check_robot_pose(&at, object).is_ok()
            && (keep <= 0.0 || planner.robot_clearance(&at, keep) >= keep)
    })
}

/// Replays the push's commands open loop (stopping early if the guard trips, see
/// [`ExecuteConfig::guard_m`]), waits for rest and backs off. Returns the observation at
/// rest and whether the guard stopped the push.
fn replay_push<W: World, O: Observer + ?Sized>(
    world: &mut W,
    bare: &ExpRrtPlanner,
    sequence: &exp_core::Sequence,
    cfg: &ExecuteConfig,
    observer: &mut O,
) -> Result<(exp_core::Observation, bool)> {
    tracing::debug!(time_secs = world.observe().time_secs, "pushing");
    let mut guard = PushGuard::new(bare, &world.observe(), cfg);
    let mut guarded = false;
    // The guard watches the push's commands, not the recorded wait for rest after them:
    // stopping there would change nothing.
    let pushing = sequence.commands_end().unwrap_or(0);
    for (i, a) in sequence.actions().enumerate() {
        step(world, a, sequence.dt_secs(), observer).map_err(Error::world)?;
        if i < pushing && guard.as_mut().is_some_and(|g| g.tripped(&world.observe())) {
            guarded = true;
            break;
        }
    }
    tracing::debug!(
        time_secs = world.observe().time_secs,
        guarded,
        "push commands done, settling"
    );
    let (after, _settled) =
        settle(world, sequence.dt_secs(), &cfg.rest, observer).map_err(Error::world)?;
    tracing::debug!(time_secs = after.time_secs, "settled");
    back_off(world, bare, cfg, observer)?;
    Ok((after, guarded))
}

/// Watches a push for the object or the robot coming too close to the obstacles (see
/// [`ExecuteConfig::guard_m`]).
struct PushGuard<'p> {
    planner: &'p ExpRrtPlanner,
    guard_m: f64,
    /// The object's and the robot's clearance bounds: the guard, or less where the push
    /// began closer than that (0: stop at contact); `None` for a body that began in
    /// contact, which is not watched.
    object_floor: Option<f64>,
    robot_floor: Option<f64>,
    /// [`ExecuteConfig::guard_lookahead_s`].
    lookahead_s: f64,
    /// The object's recent observed poses, oldest first, over the velocity window.
    recent: std::collections::VecDeque<(f64, Se2<Global, Object>)>,
    /// [`ExecuteConfig::guard_trend`].
    trend: bool,
    /// The clearance along the way ahead at the last observation (measured up to the
    /// guard distance plus [`Self::TREND_CAP_M`]).
    last_ahead: Option<f64>,
}

impl<'p> PushGuard<'p> {
    /// How much closer than at the start a body may come before the guard trips, metres.
    const SLACK_M: f64 = 0.005;
    /// The spacing of the poses checked along the look-ahead, metres: how far any point of
    /// the footprint moves from one to the next (at most 200 poses, 10 m).
    const AHEAD_STEP_M: f64 = 0.05;
    /// How far beyond the guard distance the way ahead's clearance is measured, for its
    /// trend ([`ExecuteConfig::guard_trend`]), metres.
    const TREND_CAP_M: f64 = 0.1;

    /// `None` when guarding is off (no monitoring, or `guard_m` 0).
    fn new(
        planner: &'p ExpRrtPlanner,
        at: &exp_core::Observation,
        cfg: &ExecuteConfig,
    ) -> Option<Self> {
        let guard = Self::new_quiet(planner, at, cfg)?;
        tracing::debug!(
            object_floor_m = ?guard.object_floor,
            robot_floor_m = ?guard.robot_floor,
            lookahead_s = guard.lookahead_s,
            "guarding the push"
        );
        Some(guard)
    }

    /// [`Self::new`] without the log.
    fn new_quiet(
        planner: &'p ExpRrtPlanner,
        at: &exp_core::Observation,
        cfg: &ExecuteConfig,
    ) -> Option<Self> {
        if !cfg.monitor || cfg.guard_m <= 0.0 {
            return None;
        }
        let g = cfg.guard_m;
        let look = g + Self::SLACK_M;
        let object_clearance = planner.object_clearance(&at.object, look);
        let object_floor = Self::floor(g, object_clearance);
        // An object that starts within the guard distance (plus the slack) of the furniture
        // was planned to pass beside it: its floor is where it starts, less the slack, and
        // only its present pose is watched, or every slide along a wall would trip.
        let clear_start = Self::clear_start(object_clearance, g);
        let robot_floor = Self::floor(g, planner.robot_clearance(&at.robot, look));
        // `execute` has resolved a learned look-ahead into a number by now.
        let lookahead_s = if clear_start {
            cfg.guard_lookahead_s.unwrap_or(DEFAULT_LOOKAHEAD_SECS)
        } else {
            0.0
        };
        Some(Self {
            planner,
            guard_m: g,
            object_floor,
            robot_floor,
            lookahead_s,
            recent: std::iter::once((at.time_secs, at.object)).collect(),
            trend: cfg.guard_trend,
            last_ahead: None,
        })
    }

    /// Whether an object `clearance` from the furniture (measured up to `guard_m` plus the
    /// slack) starts clear of it: then the guard looks ahead along its way, and otherwise
    /// watches its present pose only. Decided on the clearance itself, which is exactly
    /// its cap when nothing is near: the floor, the clearance less the slack, can round
    /// to just under `guard_m` (for a `guard_m` of 0.01 or 0.03, say).
    fn clear_start(clearance: f64, guard_m: f64) -> bool {
        clearance >= guard_m + Self::SLACK_M
    }

    /// Whether a push from `object` would be guarded with the look-ahead (see
    /// [`Self::new`]).
    fn looks_ahead_from(
        planner: &ExpRrtPlanner,
        object: &Se2<Global, Object>,
        guard_m: f64,
    ) -> bool {
        let clearance = planner.object_clearance(object, guard_m + Self::SLACK_M);
        Self::clear_start(clearance, guard_m)
    }

    fn floor(guard_m: f64, start_clearance: f64) -> Option<f64> {
        (start_clearance > 0.0).then(|| guard_m.min(start_clearance - Self::SLACK_M).max(0.0))
    }

    /// Whether a body at `clearance` is past its `floor`: under it, or in contact.
    fn past(clearance: f64, floor: Option<f64>) -> bool {
        floor.is_some_and(|f| clearance < f || clearance <= 0.0)
    }

    /// The object's pose at the start of the velocity window and the window's length,
    /// seconds, once the window is full (`None` before, or with no look-ahead): the motion
    /// from there to the present pose, repeated, is where the object is heading.
    fn window(&mut self, obs: &exp_core::Observation) -> Option<(Se2<Global, Object>, f64)> {
        self.recent.push_back((obs.time_secs, obs.object));
        while self.recent.len() > 2
            && obs.time_secs - self.recent[1].0 >= GUARD_VELOCITY_WINDOW_SECS - 1e-9
        {
            self.recent.pop_front();
        }
        let (t0, p0) = *self.recent.front()?;
        let dt = obs.time_secs - t0;
        (self.lookahead_s > 0.0 && dt >= GUARD_VELOCITY_WINDOW_SECS - 1e-9).then_some((p0, dt))
    }

    /// The least clearance of the object on its way over the look-ahead, at the body twist
    /// (velocity and yaw rate in its own frame) it had over the window: an arc, the path a
    /// coasting caster object follows while its speed and yaw rate die away together. The
    /// poses checked are at most [`Self::AHEAD_STEP_M`] apart for any point of the
    /// footprint, so that a thin obstacle is not looked past. Measured up to `cap`.
    fn clearance_ahead(
        &self,
        from: &Se2<Global, Object>,
        dt: f64,
        now: &Se2<Global, Object>,
        cap: f64,
    ) -> f64 {
        // The motion over the window is `k` times repeated over the look-ahead.
        let k = self.lookahead_s / dt;
        let sweep = k * (from.distance(now) + from.angle_to(now) * self.planner.object_radius());
        let n = (sweep / Self::AHEAD_STEP_M).ceil().clamp(1.0, 200.0) as usize;
        (1..=n)
            .map(|j| {
                let at = from.interpolate(now, 1.0 + k * j as f64 / n as f64);
                self.planner.object_clearance(&at, cap)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether the push must stop now (logged when it must).
    fn tripped(&mut self, obs: &exp_core::Observation) -> bool {
        let t = self.assess(obs);
        if t.tripped {
            tracing::info!(
                time_secs = obs.time_secs,
                object_clearance_m = t.object_now,
                object_clearance_ahead_m = t.object_ahead,
                object_clearance_next_m = t.object_next,
                robot_clearance_m = t.robot,
                "the push came too close to an obstacle: stopped"
            );
        }
        t.tripped
    }

    /// The guard's reading of one observation: [`Self::tripped`] without the log of the
    /// stop (the reading's own trace is logged).
    fn assess(&mut self, obs: &exp_core::Observation) -> GuardReading {
        let now = self.planner.object_clearance(&obs.object, self.guard_m);
        // The clearance along the way ahead, and where it is heading: at the rate it fell
        // since the last observation, where it will be at the next.
        let (object, next) = match self.window(obs) {
            Some((from, dt)) => {
                let cap = self.guard_m + if self.trend { Self::TREND_CAP_M } else { 0.0 };
                let ahead = self.clearance_ahead(&from, dt, &obs.object, cap);
                let next = self
                    .last_ahead
                    .filter(|&last| self.trend && ahead < last)
                    .map_or(f64::INFINITY, |last| 2.0 * ahead - last);
                self.last_ahead = Some(ahead);
                (now.min(ahead.min(self.guard_m)), next)
            }
            None => (now, f64::INFINITY),
        };
        let robot = self.planner.robot_clearance(&obs.robot, self.guard_m);
        let falling = Self::past(next, self.object_floor);
        let tripped =
            falling || Self::past(object, self.object_floor) || Self::past(robot, self.robot_floor);
        tracing::trace!(
            time_secs = obs.time_secs,
            object_clearance_m = now,
            object_clearance_ahead_m = object,
            object_clearance_next_m = next,
            robot_clearance_m = robot,
            "guard"
        );
        GuardReading {
            tripped,
            object_now: now,
            object_ahead: object,
            object_next: next,
            robot,
        }
    }

    /// Whether the guard would stop the push of `sequence` from `object`, if the push went
    /// exactly as it was recorded: the guard, set up as for a real push (but with the robot
    /// at the recorded start, where a real push starts wherever the robot arrived), watches
    /// the sequence's replay from there (its commands, not the wait for rest after them).
    /// The recording is one outcome of the push, not its mean, and a push that passes may
    /// still be stopped. A sequence recorded without a wait for rest after its commands
    /// (one imported from a log cut at the last command) has no pose for the observation
    /// after its last command, which the real guard reads; that one is not screened.
    fn trips_on_replay(
        planner: &ExpRrtPlanner,
        sequence: &exp_core::Sequence,
        object: &Se2<Global, Object>,
        cfg: &ExecuteConfig,
    ) -> bool {
        let replay = sequence.replay(object);
        let start = exp_core::Observation {
            time_secs: 0.0,
            robot: replay.robot_start,
            object: *object,
        };
        let Some(mut guard) = PushGuard::new_quiet(planner, &start, cfg) else {
            return false;
        };
        let pushing = sequence.commands_end().unwrap_or(0);
        let dt = sequence.dt_secs();
        // The observation after the i-th command is the replay's pose i + 1.
        (0..pushing).any(|i| {
            let (Some(object), Some(robot)) = (
                replay.object_trajectory.get(i + 1),
                replay.robot_trajectory.get(i + 1),
            ) else {
                return false;
            };
            guard
                .assess(&exp_core::Observation {
                    time_secs: (i + 1) as f64 * dt,
                    robot: *robot,
                    object: *object,
                })
                .tripped
        })
    }
}

/// What [`PushGuard::assess`] read from one observation.
#[derive(Debug, Clone, Copy)]
struct GuardReading {
    /// The guard must stop the push.
    tripped: bool,
    /// The object's clearance where it is (up to the guard distance).
    object_now: f64,
    /// The object's clearance where it is and along its way ahead.
    object_ahead: f64,
    /// Where the clearance ahead is heading ([`ExecuteConfig::guard_trend`]).
    object_next: f64,
    /// The robot's clearance.
    robot: f64,
}

/// The gap the robot's footprint keeps from the object's when it leaves a push start
/// without turning, metres (or the gap it starts with, if less), at poses
/// [`crate::control::LEAVE_STEP_M`] apart (see [`follow_path_leaving`]).
const LEAVE_GAP_M: f64 = 0.01;

/// Follows one transit leg, from where the robot stood at `now`: turning on the spot as
/// `drive` says for a later leg or a robot whose disc is clear of the object (as the
/// transit's planner, the first of `planners`, sees it), else (just after a push where
/// backing off stopped short of the furniture behind) leaving without turning first
/// where its footprint keeps [`LEAVE_GAP_M`] from the real object (the second of
/// `planners`, with the bare footprint; a padded planner's grown one overlaps a robot that
/// has just pushed) ([`follow_path_leaving`]).
#[allow(clippy::too_many_arguments)]
fn follow_leg<W: World, O: Observer + ?Sized>(
    world: &mut W,
    leg: &[Se2<Global, Robot>],
    drive: &DriveConfig,
    (planner, bare): (&ExpRrtPlanner, &ExpRrtPlanner),
    later_leg: bool,
    now: &exp_core::Observation,
    observer: &mut O,
    moved: impl FnMut(&exp_core::Observation) -> bool,
) -> std::result::Result<Followed, W::Error> {
    let object = &now.object;
    if later_leg || planner.robot_clear_of_object(&now.robot, object) {
        return follow_path_guarded(world, leg, drive, observer, moved);
    }
    let clear = |r: &Se2<Global, Robot>| planner.robot_clear_of_object(r, object);
    let gap = bare.robot_object_gap(&now.robot, object).min(LEAVE_GAP_M);
    // Touching (or nearly) at the start, a slide would scrape along the object.
    let fits = |r: &Se2<Global, Robot>| gap > 1e-3 && bare.robot_object_gap(r, object) >= gap;
    follow_path_leaving(world, leg, drive, clear, fits, observer, moved)
}

/// After a push the robot stands against the object: it backs off along the way it came
/// (see [`backoff_distance`]) so that planning and the next transit do not start (and
/// slide) in contact.
fn back_off<W: World, O: Observer + ?Sized>(
    world: &mut W,
    planner: &ExpRrtPlanner,
    cfg: &ExecuteConfig,
    observer: &mut O,
) -> Result<()> {
    let here = world.observe();
    let backoff_m = backoff_distance(planner, &here, cfg);
    if backoff_m > 0.0 {
        tracing::debug!(time_secs = here.time_secs, backoff_m, "backing off");
        let backoff_secs = backoff_m / cfg.drive.max_speed.min(0.25);
        let n = (backoff_secs / cfg.drive.dt_secs).ceil() as usize;
        let v = backoff_m / (n as f64 * cfg.drive.dt_secs);
        for _ in 0..n {
            step(
                world,
                Action {
                    vx: -v,
                    vy: 0.0,
                    vtheta: 0.0,
                },
                cfg.drive.dt_secs,
                observer,
            )
            .map_err(Error::world)?;
        }
        // The base's servo lags its commands: it rolls on a few centimetres (3 cm from
        // 0.24 m/s in exp-sim), and the next transit is planned from where it stops.
        stop_robot(world, planner.robot_radius(), cfg.drive.dt_secs, observer)
            .map_err(Error::world)?;
    }
    Ok(())
}

/// How far the robot backs off after a push: at least `cfg.backoff_m`, and on (up to 0.3 m
/// more) until its disc has the transit's clearance from the object, so that the next
/// transit keeps that clearance all the way instead of grazing the object, turning, from
/// where the push left it; but only as far as the way behind the robot is clear (2 cm
/// steps, keeping [`BACKOFF_MARGIN_M`] from the obstacles): reversing blindly into a wall
/// would be a collision.
fn backoff_distance(
    planner: &ExpRrtPlanner,
    here: &exp_core::Observation,
    cfg: &ExecuteConfig,
) -> f64 {
    if !(cfg.backoff_m.is_finite() && cfg.backoff_m > 0.0) {
        return 0.0;
    }
    let back = |d: f64| here.robot * Se2::<Robot, Robot>::new_unchecked(-d, 0.0, 0.0);
    let wanted = (0..=6)
        .map(|j| cfg.backoff_m + 0.05 * f64::from(j))
        .find(|&d| planner.robot_clear_of_object(&back(d), &here.object))
        .unwrap_or(cfg.backoff_m + 0.3);
    let n = (wanted / 0.02).ceil().max(1.0) as usize;
    // The robot rolls on after the last command (3 cm from 0.24 m/s in exp-sim; `back_off`
    // waits for it): it keeps a margin from the obstacles behind it, or what it has if that
    // is less.
    let margin = |d: f64| planner.robot_clearance(&back(d), BACKOFF_MARGIN_M);
    let needed = margin(0.0) - 1e-9;
    (1..=n)
        .map(|j| wanted * j as f64 / n as f64)
        .take_while(|&d| {
            planner.check_robot_pose(&back(d), &here.object).is_ok() && margin(d) >= needed
        })
        .last()
        .unwrap_or(0.0)
}

/// The clearance from the obstacles that the robot's footprint keeps when it backs off
/// after a push (or does not lose, if it has less), metres: the robot rolls on past its
/// last command (3 cm from the back-off's 0.24 m/s in exp-sim, and the margin is measured
/// at the distance commanded, which the lagging robot covers in all).
const BACKOFF_MARGIN_M: f64 = 0.03;

/// A push carried out, or stopped short by the guard.
#[derive(Debug)]
struct Pushed {
    /// The object's pose when the commands started.
    start: Se2<Global, Object>,
    /// The observation once the object came to rest.
    after: exp_core::Observation,
    /// Stopped short (see [`ExecuteConfig::guard_m`]).
    guarded: bool,
    /// See [`Event::Pushed::robot_start_error`].
    robot_start_error: [f64; 3],
    /// See [`Event::Pushed::drive_in`].
    drive_in: bool,
}

/// What [`push_once`] did.
#[derive(Debug)]
enum PushOutcome {
    /// The push was carried out, or stopped short by the guard.
    Pushed(Pushed),
    /// No transit to the push start was found; nothing moved.
    NoTransit,
    /// The robot could not follow its transit.
    TransitFailed,
    /// The push is not collision-free from where the object is once the robot arrived.
    Unsafe,
    /// The object moved during the transit.
    Disturbed,
}

/// The nearest pose, 5-30 cm away in one of 16 directions and at the same heading, where
/// the robot stands clear of the obstacles and the object (by `planner`'s checks), reached
/// by a straight line that is clear after its first 2 cm.
fn nearest_free_robot_pose(
    planner: &ExpRrtPlanner,
    obs: &exp_core::Observation,
) -> Option<Se2<Global, Robot>> {
    for d in [0.05_f64, 0.1, 0.15, 0.2, 0.3] {
        for k in 0..16 {
            let a = f64::from(k) * std::f64::consts::TAU / 16.0;
            let at = |t: f64| {
                Se2::<Global, Robot>::new_unchecked(
                    obs.robot.x() + t * a.cos(),
                    obs.robot.y() + t * a.sin(),
                    obs.robot.theta(),
                )
            };
            let n = (d / 0.01).ceil() as usize;
            let clear = (1..=n)
                .map(|j| d * j as f64 / n as f64)
                .filter(|&t| t >= 0.02)
                .all(|t| planner.check_robot_pose(&at(t), &obs.object).is_ok());
            if clear {
                return Some(at(d));
            }
        }
    }
    None
}

/// The normalised squared error of `pose` from `target`: 1 on the drift bound's ellipse.
fn drift_cost(
    cfg: &ExecuteConfig,
    pose: &Se2<Global, Object>,
    target: &Se2<Global, Object>,
) -> f64 {
    (pose.distance(target) / cfg.drift_m).powi(2) + (pose.angle_to(target) / cfg.drift_rad).powi(2)
}

/// How far along its plan the object is: of the plan's poses `nodes[k..=k + 3]` (where
/// the steps start, then where the last one ends), the index of the one nearest the object
/// (by [`drift_cost`]); a push that went farther than expected skips the steps it did.
/// Never goes back.
fn along_plan(
    nodes: &[Se2<Global, Object>],
    k: usize,
    object: &Se2<Global, Object>,
    cfg: &ExecuteConfig,
) -> usize {
    let last = nodes.len().saturating_sub(1);
    let mut best = k.min(last);
    let mut best_cost = f64::INFINITY;
    for (j, node) in nodes
        .iter()
        .enumerate()
        .take((k + 3).min(last) + 1)
        .skip(best)
    {
        let c = drift_cost(cfg, object, node);
        if c < best_cost {
            best = j;
            best_cost = c;
        }
    }
    best
}

/// The pushes to make from `from` toward the plan's next pose `target`, best first (the
/// next ones are tried when no transit reaches the first one's start).
///
/// Without tracking ([`ExecuteConfig::track`]) that is the plan's push, `planned`, if it is
/// collision-free from where the object really is (or unchecked with monitoring off).
/// With tracking they are the collision-free usable experiences whose mean outcomes from
/// `from` land nearest `target` by [`drift_cost`], within the drift bound, at most
/// [`ExecuteConfig::push_alternatives`] of them; the plan's push wins ties, and comes first
/// whenever the object is where the plan expected it. Empty: no safe push gets there, and
/// execution re-plans.
fn choose_pushes(
    planner: &ExpRrtPlanner,
    planned: Option<u32>,
    from: &Se2<Global, Object>,
    target: &Se2<Global, Object>,
    cfg: &ExecuteConfig,
) -> Vec<u32> {
    if !(cfg.monitor && cfg.track) {
        return planned
            .filter(|&e| !cfg.monitor || planner.check_push(e, from) == Some(true))
            .into_iter()
            .collect();
    }
    let mut candidates: Vec<(f64, bool, u32)> = planner
        .projected_means(from)
        .into_iter()
        .map(|(id, mean)| (drift_cost(cfg, &mean, target), Some(id) != planned, id))
        .filter(|(c, _, _)| *c <= 1.0)
        .collect();
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    candidates
        .into_iter()
        .map(|(_, _, id)| id)
        .filter(|&id| planner.check_push(id, from) == Some(true))
        .take(cfg.push_alternatives.max(1))
        .collect()
}

/// The experience `id`'s sequence, or an error naming the library's lack of it (the escape
/// planner's experiences are the library's).
fn sequence_of(library: &Library, id: u32) -> Result<&exp_core::Sequence> {
    library
        .get(id)
        .map(|e| &e.sequence)
        .ok_or_else(|| Error::Config {
            reason: format!("the escape planner uses experience {id} which the library lacks"),
        })
}

/// Of the pushes `ranked` (best first), the first `n` that `stops` says the guard would
/// not stop, in their order, then, to make up `n` in all, the best of those it would stop
/// ([`ExecuteConfig::escape_prefers_unstopped`]). `stops` is asked in `ranked`'s order,
/// until `n` pass.
fn prefer_unstopped<T: Copy>(
    ranked: impl IntoIterator<Item = T>,
    n: usize,
    mut stops: impl FnMut(T) -> Result<bool>,
) -> Result<Vec<T>> {
    let (mut clear, mut stopped) = (Vec::new(), Vec::new());
    for push in ranked {
        if clear.len() >= n {
            break;
        }
        if stops(push)? {
            stopped.push(push);
        } else {
            clear.push(push);
        }
    }
    clear.extend(stopped);
    clear.truncate(n);
    Ok(clear)
}

/// Keeps `guarded` (see [`ExecuteConfig::escape_avoids_guarded`]) up to date after a push
/// of `experience`: added to it when the guard stopped the push, and cleared when not.
fn note_guarded(guarded: &mut Vec<u32>, experience: u32, stopped: bool) {
    if !stopped {
        guarded.clear();
    } else if !guarded.contains(&experience) {
        guarded.push(experience);
    }
}

/// How far from the obstacles an escape push's mean outcome counts as clear, metres: among
/// pushes that get the object at least this far, the one ending nearest the goal wins.
const ESCAPE_CLEARANCE_M: f64 = 0.5;

/// One push out of a spot where no push passes the strict checks (see
/// [`ExecuteConfig::escape`]): of the pushes `escape`'s checks pass from where the object
/// rests, first those from whose mean outcome some push passes `strict`'s checks (the
/// object is out), then the rest; in each group, the one whose mean outcome is farthest
/// from the obstacles (up to [`ESCAPE_CLEARANCE_M`]; then nearest the goal) first; with
/// [`ExecuteConfig::escape_prefers_unstopped`], those the guard would let through on their
/// recorded replays come before the others. The next ([`ExecuteConfig::push_alternatives`]
/// in all) is tried when no transit reaches its start. The experiences in `avoid` are not used. `None`: no push passes, or no
/// transit reaches any of them, and nothing moved.
#[allow(clippy::too_many_arguments)]
fn escape_push<W: World, O: Observer + ?Sized>(
    world: &mut W,
    (escape, strict): (&ExpRrtPlanner, &ExpRrtPlanner),
    library: &Library,
    goal: &Se2<Global, Object>,
    avoid: &[u32],
    cfg: &ExecuteConfig,
    rng: &mut DetRng,
    observer: &mut O,
) -> Result<Option<(u32, PushOutcome)>> {
    let here = world.observe().object;
    let strict_pushes = strict.usable_experiences();
    let mut ranked: Vec<(bool, f64, f64, u32)> = escape
        .projected_means(&here)
        .into_iter()
        .filter(|(id, _)| !avoid.contains(id) && escape.check_push(*id, &here) == Some(true))
        .map(|(id, mean)| {
            let out = strict_pushes
                .iter()
                .any(|&e| strict.check_push(e, &mean) == Some(true));
            (
                out,
                escape.object_clearance(&mean, ESCAPE_CLEARANCE_M),
                mean.distance(goal),
                id,
            )
        })
        .collect();
    ranked.sort_by(|a, b| {
        b.0.cmp(&a.0)
            .then(b.1.total_cmp(&a.1))
            .then(a.2.total_cmp(&b.2))
            .then(a.3.cmp(&b.3))
    });
    let n = cfg.push_alternatives.max(1);
    let order = if cfg.escape_prefers_unstopped {
        prefer_unstopped(ranked.iter().copied(), n, |(_, _, _, id)| {
            let _screen = tracing::trace_span!("guard screen", experience = id).entered();
            let stops = PushGuard::trips_on_replay(escape, sequence_of(library, id)?, &here, cfg);
            if stops {
                tracing::debug!(
                    experience = id,
                    "the guard would stop this escape push on its recording"
                );
            }
            Ok(stops)
        })?
    } else {
        ranked.iter().copied().take(n).collect()
    };
    for (out, clearance, _, id) in order {
        let sequence = sequence_of(library, id)?.clone();
        tracing::info!(experience = id, clearance, out, "escape push");
        let outcome = push_once(world, escape, escape, id, &sequence, cfg, rng, observer)?;
        if !matches!(outcome, PushOutcome::NoTransit) {
            return Ok(Some((id, outcome)));
        }
    }
    Ok(None)
}

/// Tests an executed push against its own learned outcome (see [`push_test`]), folds it into
/// the library with learning while working, and records the event; returns the squared
/// Mahalanobis distance. `target` is the pose the push aimed for; `None` for an escape push
/// (it aims for its own expected mean).
fn record_push(
    report: &mut ExecutionReport,
    library: &mut Library,
    chosen: u32,
    pushed: &Pushed,
    target: Option<&Se2<Global, Object>>,
    floor: &Matrix3<f64>,
    cfg: &ExecuteConfig,
) -> Result<f64> {
    let Pushed {
        start,
        after,
        guarded,
        robot_start_error,
        drive_in,
    } = pushed;
    let guarded = *guarded;
    let (own, d2) = push_test(library, chosen, start, after, floor)?;
    // Learning while working, after the test (which must not see this outcome). A push
    // stopped short is not the experience's outcome.
    if cfg.learn && !guarded {
        learn_outcome(library, chosen, start, &after.object);
    }
    report.guarded_pushes += usize::from(guarded);
    report.direct_arrivals += usize::from(!*drive_in);
    report.events.push(Event::Pushed {
        time_secs: after.time_secs,
        experience: chosen,
        object_start: start.to_array(),
        expected: own.mean().to_array(),
        planned: target.copied().unwrap_or_else(|| own.mean()).to_array(),
        observed: after.object.to_array(),
        mahalanobis_sq: d2,
        escape: target.is_none(),
        guarded,
        robot_start_error: Some(*robot_start_error),
        drive_in: *drive_in,
    });
    Ok(d2)
}

/// Whether a push calls for a re-plan (with monitoring on): it strayed from its own outcome
/// distribution (`d2` beyond the chi-square bound), or the object drifted beyond the drift
/// bound from the plan's expected pose `planned` (`None`: not tested here; with tracking the
/// next push's choice judges that).
fn monitor_verdict(
    cfg: &ExecuteConfig,
    d2: f64,
    observed: &Se2<Global, Object>,
    planned: Option<&Se2<Global, Object>>,
) -> Option<ReplanReason> {
    if !cfg.monitor {
        None
    } else if d2 > cfg.chi2_bound {
        Some(ReplanReason::Strayed)
    } else if planned
        .is_some_and(|p| observed.distance(p) > cfg.drift_m || observed.angle_to(p) > cfg.drift_rad)
    {
        Some(ReplanReason::Drifted)
    } else {
        None
    }
}

/// The monitoring test of one push: the push's learned outcome distribution placed where the
/// object really started (its covariance floored), and the squared Mahalanobis distance of
/// the observed rest pose from it.
fn push_test(
    library: &Library,
    experience: u32,
    start: &Se2<Global, Object>,
    after: &exp_core::Observation,
    floor: &Matrix3<f64>,
) -> Result<(PoseGaussian<Global, Object>, f64)> {
    let start_s: Se2<Global, Stationary> = start.retag();
    // The planner only uses experiences of the library, so the id is known.
    let outcome = library.get(experience).map_or_else(
        || PoseGaussian::certain(Se2::identity()),
        exp_core::Experience::outcome_gaussian,
    );
    let own = outcome.transformed(&start_s).with_floor(floor)?;
    let d2 = own.mahalanobis_squared(&after.object);
    Ok((own, d2))
}

/// A robot left touching an obstacle or the object has no transit to start from: this steps
/// it clear, straight and slowly, to the nearest spot where it stands free (if there is one
/// within 30 cm; otherwise planning goes ahead and reports what it finds).
fn step_clear_if_stuck<W: World, O: Observer + ?Sized>(
    world: &mut W,
    planners: &[&ExpRrtPlanner],
    cfg: &ExecuteConfig,
    observer: &mut O,
) -> Result<()> {
    let obs = world.observe();
    if planners
        .iter()
        .all(|p| p.check_robot_pose(&obs.robot, &obs.object).is_err())
        && let Some(checker) = planners.last()
        && let Some(free) = nearest_free_robot_pose(checker, &obs)
    {
        let slow = DriveConfig {
            max_speed: cfg.approach_speed.min(cfg.drive.max_speed),
            ..cfg.drive
        };
        tracing::info!(
            x = free.x(),
            y = free.y(),
            "stepping the robot clear before planning"
        );
        follow_path(world, &[obs.robot, free], &slow, observer).map_err(Error::world)?;
    }
    Ok(())
}

/// Folds an executed push's outcome, relative to where the object really started, into the
/// experience's statistics (learning while working).
fn learn_outcome(
    library: &mut Library,
    experience: u32,
    start: &Se2<Global, Object>,
    end: &Se2<Global, Object>,
) {
    let start_s: Se2<Global, Stationary> = start.retag();
    if let Some(e) = library.get_mut(experience) {
        e.outcome.push(&(start_s.inverse() * *end));
    }
}

/// Where a re-plan may rejoin the plan being followed ([`ExecuteConfig::rejoin_m`]): the
/// plan's poses (where its steps start, then where the last one ends), its steps, and the
/// step execution was at.
struct FollowedPlan {
    nodes: Rc<Vec<Se2<Global, Object>>>,
    plan: Rc<Plan>,
    k: usize,
}

/// The node of the followed plan a re-plan from `object` plans back to: from the node
/// nearest the object (by [`drift_cost`]) at or after the step execution was at,
/// [`ExecuteConfig::rejoin_m`] farther along the plan. `None` where less than that is left
/// before the plan's last pose (the goal itself is then as near).
fn rejoin_node(
    f: &FollowedPlan,
    object: &Se2<Global, Object>,
    cfg: &ExecuteConfig,
) -> Option<usize> {
    let nodes = &f.nodes;
    let last = nodes.len().checked_sub(1)?;
    // The first of equally near poses (`min_by` keeps the first minimum).
    let near = (f.k.min(last)..=last).min_by(|&a, &b| {
        drift_cost(cfg, object, &nodes[a]).total_cmp(&drift_cost(cfg, object, &nodes[b]))
    })?;
    let mut along = 0.0;
    for j in near + 1..last {
        along += nodes[j].distance(&nodes[j - 1]);
        if along >= cfg.rejoin_m {
            return Some(j);
        }
    }
    None
}

/// Plans from the current observation, logging the time and the event; on failure sets
/// the report's failure and returns `None`, with `no_way_on` set when the last planner
/// (the bare footprint), planning the pushes alone, found no way on ([`found_no_way_on`]).
/// Returns the plan, the planner that made it and whether the plan includes the robot's
/// first transit. With `transit_required` a plan without the first transit is not
/// accepted.
///
/// With `rejoin` (the followed plan, the node to rejoin it at and the search's node
/// limit; [`ExecuteConfig::rejoin_m`]), a short search toward that node comes first, and
/// the followed plan's steps from there are appended to the pushes it finds; where it
/// finds none, the planners search toward the goal as without. The time logged runs from
/// the first attempt, the failed rejoin included.
#[allow(clippy::too_many_arguments)]
fn timed_plan(
    planners: &[&ExpRrtPlanner],
    obs: &exp_core::Observation,
    goal: &Se2<Global, Object>,
    rejoin: Option<(&FollowedPlan, usize, usize)>,
    transit_required: bool,
    rng: &mut DetRng,
    report: &mut ExecutionReport,
    no_way_on: &mut bool,
) -> Option<(Plan, usize, bool)> {
    let started = Instant::now();
    let rejoined = rejoin.and_then(|(f, j, max_nodes)| {
        let mut ignored = false;
        let tail = &f.plan.steps[j..];
        // Every planner in order, as for any plan: the wider clearance where it finds a
        // way back within the limit. (Only the plan's own planner, or only it and the
        // narrower ones, or only the wider ones, were each measured worse on the
        // benchmark: `ExecuteConfig::rejoin_max_nodes`.)
        let (mut plan, index, with_transit) = plan_with(
            planners,
            obs,
            &tail.first()?.object_start,
            Some(max_nodes),
            transit_required,
            rng,
            &mut ignored,
        )
        .ok()?;
        tracing::debug!(node = j, of = f.nodes.len(), "rejoined the plan");
        let junction = plan.steps.len();
        plan.steps.extend_from_slice(tail);
        // Its transit came from where the plan's own previous push left the robot.
        plan.steps[junction].transit.clear();
        Some((plan, index, with_transit, true))
    });
    let planned = match rejoined {
        Some(found) => Ok(found),
        None => plan_with(planners, obs, goal, None, transit_required, rng, no_way_on)
            .map(|(plan, index, with_transit)| (plan, index, with_transit, false)),
    };
    let ms = started.elapsed().as_secs_f64() * 1e3;
    report.plan_time_ms_total += ms;
    match planned {
        Ok((plan, index, with_transit, rejoined)) => {
            report.rejoins += usize::from(rejoined);
            report.events.push(Event::Planned {
                time_secs: obs.time_secs,
                object: obs.object.to_array(),
                steps: plan.steps.len(),
                plan_time_ms: ms,
                rejoined,
            });
            report.plans.push(plan.clone());
            Some((plan, index, with_transit))
        }
        Err(reason) => {
            report.events.push(Event::PlanFailed {
                time_secs: obs.time_secs,
                object: obs.object.to_array(),
                plan_time_ms: ms,
                reason: reason.clone(),
            });
            report.failure = Some(Failure::NoPlan { reason });
            None
        }
    }
}

/// The planners tried in order toward `goal` (with at most `max_nodes` nodes each, if
/// given): the first plan found, with its planner and whether it includes the robot's
/// first transit; or the last planner's error.
fn plan_with(
    planners: &[&ExpRrtPlanner],
    obs: &exp_core::Observation,
    goal: &Se2<Global, Object>,
    max_nodes: Option<usize>,
    transit_required: bool,
    rng: &mut DetRng,
    no_way_on: &mut bool,
) -> std::result::Result<(Plan, usize, bool), String> {
    let mut last_error = None;
    for (index, planner) in planners.iter().enumerate() {
        *no_way_on = false;
        let attempt = Instant::now();
        // A robot still touching the object is no valid transit start; execution plans
        // the first transit itself then.
        let robot = planner
            .check_robot_pose(&obs.robot, &obs.object)
            .is_ok()
            .then_some(obs.robot);
        if transit_required && robot.is_none() {
            last_error = Some(
                "the robot stands where no transit can start, and the push plans from there \
                 need one"
                    .to_owned(),
            );
            continue;
        }
        let plan = |robot, rng: &mut DetRng| match max_nodes {
            Some(n) => planner.plan_within(obs.object, robot, *goal, n, rng),
            None => planner.plan(obs.object, robot, *goal, rng),
        };
        let mut planned = plan(robot, rng);
        let mut with_transit = robot.is_some();
        if !transit_required
            && robot.is_some()
            && planned
                .as_ref()
                .is_err_and(|e| e.search_failure().is_some())
        {
            // No first transit out of where the robot stands (a tight spot): plan the pushes
            // alone; execution plans each transit when it gets there.
            planned = plan(None, rng);
            with_transit = false;
        }
        tracing::debug!(
            planner = index,
            with_transit,
            found = planned.is_ok(),
            rejoin = max_nodes.is_some(),
            ms = attempt.elapsed().as_secs_f64() * 1e3,
            error = planned
                .as_ref()
                .err()
                .map(|e| exp_core::ErrorChain(e).to_string()),
            "plan attempt"
        );
        match planned {
            Ok(plan) => return Ok((plan, index, with_transit)),
            Err(e) => {
                // Only a search without the robot's first transit: one blocked by that
                // transit alone is no reason to loosen the checks.
                *no_way_on = !with_transit && found_no_way_on(e.search_failure().as_ref());
                last_error = Some(exp_core::ErrorChain(&e).to_string());
            }
        }
    }
    Err(last_error.unwrap_or_else(|| "no planner given".to_owned()))
}

/// Records a re-plan; returns false (with the failure set) when the limit is exceeded.
fn note_replan(
    report: &mut ExecutionReport,
    reason: ReplanReason,
    at: &exp_core::Observation,
    cfg: &ExecuteConfig,
) -> bool {
    if report.replans >= cfg.max_replans {
        report.failure = Some(Failure::ReplanLimit {
            limit: cfg.max_replans,
        });
        return false;
    }
    report.events.push(Event::Replan {
        time_secs: at.time_secs,
        reason,
        object: at.object.to_array(),
    });
    report.replans += 1;
    true
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_failure_reason_names_its_cause_once() {
        let e = exp_rrt::PlanError::NotFound {
            failure: exp_rrt::SearchFailure::Exhausted { nodes: 1 },
            nodes: 1,
            best: None,
        };
        let text = exp_core::ErrorChain(&e).to_string();
        assert!(text.starts_with("no plan found: "), "{text}");
        assert_eq!(text.matches("cannot grow").count(), 1, "{text}");
    }

    fn pose(x: f64, y: f64, t: f64) -> Se2<Global, Object> {
        Se2::new_unchecked(x, y, t)
    }

    #[test]
    fn a_push_strays_by_its_own_distribution_and_drifts_by_the_plan() {
        let cfg = ExecuteConfig::default();
        let planned = pose(2.0, 1.0, 0.3);
        // Inside both bounds: carry on.
        assert_eq!(
            monitor_verdict(&cfg, 3.0, &pose(2.1, 1.1, 0.35), Some(&planned)),
            None
        );
        // Outside the push's own distribution: strayed, wherever the plan expected it.
        assert_eq!(
            monitor_verdict(&cfg, cfg.chi2_bound + 0.1, &planned, Some(&planned)),
            Some(ReplanReason::Strayed)
        );
        // A push that behaved as learned, but the object is off the plan by more than the
        // drift bound in position or in heading: drifted.
        let off = cfg.drift_m + 0.01;
        assert_eq!(
            monitor_verdict(&cfg, 1.0, &pose(2.0 + off, 1.0, 0.3), Some(&planned)),
            Some(ReplanReason::Drifted)
        );
        assert_eq!(
            monitor_verdict(
                &cfg,
                1.0,
                &pose(2.0, 1.0, 0.3 + cfg.drift_rad + 0.01),
                Some(&planned)
            ),
            Some(ReplanReason::Drifted)
        );
        // Drift not tested here (tracking tests it when choosing the next push).
        assert_eq!(
            monitor_verdict(&cfg, 1.0, &pose(2.0 + off, 1.0, 0.3), None),
            None
        );
        // Monitoring off (the ablation): never.
        let blind = ExecuteConfig {
            monitor: false,
            ..cfg
        };
        assert_eq!(
            monitor_verdict(&blind, 1e9, &pose(9.0, 9.0, 3.0), Some(&planned)),
            None
        );
    }

    #[test]
    fn the_push_test_places_the_learned_outcome_where_the_object_started() {
        use exp_core::{Footprint, Sample, Sequence, Welford};
        // A library with one experience whose outcome is 0.5 m ahead, std 1 cm.
        let mut lib = Library::new(
            "t",
            Footprint::circle(0.3).unwrap(),
            Footprint::circle(0.25).unwrap(),
        );
        let seq = Sequence::new(
            0.05,
            vec![
                Sample {
                    robot_in_object: Se2::new_unchecked(-0.6, 0.0, 0.0),
                    action: Action::stop(),
                    object_in_stationary: Se2::identity(),
                },
                Sample {
                    robot_in_object: Se2::new_unchecked(-0.1, 0.0, 0.0),
                    action: Action::stop(),
                    object_in_stationary: Se2::new_unchecked(0.5, 0.0, 0.0),
                },
            ],
        )
        .unwrap();
        let mut w = Welford::new();
        for (dx, dy, dt) in [(0.01, 0.0, 0.0), (-0.01, 0.01, 0.01), (0.0, -0.01, -0.01)] {
            w.push(&Se2::<Stationary, Object>::new_unchecked(0.5 + dx, dy, dt));
        }
        lib.experiences.push(exp_core::Experience {
            id: 0,
            sequence: seq,
            outcome: w,
            provenance: exp_core::Provenance::SelfExploration {
                seed: 0,
                world: "test".to_owned(),
            },
        });
        let floor = floor_matrix(&[0.001, 0.001, 0.001]);
        // Started at (3, 4) facing +y: the outcome is expected at (3, 4.5).
        let start = pose(3.0, 4.0, std::f64::consts::FRAC_PI_2);
        let obs = |o: Se2<Global, Object>| exp_core::Observation {
            time_secs: 0.0,
            robot: Se2::identity(),
            object: o,
        };
        let (own, d2) = push_test(
            &lib,
            0,
            &start,
            &obs(pose(3.0, 4.5, std::f64::consts::FRAC_PI_2)),
            &floor,
        )
        .unwrap();
        assert!(
            own.mean().distance(&pose(3.0, 4.5, 0.0)) < 0.01,
            "{:?}",
            own.mean()
        );
        assert!(d2 < 3.0, "{d2}");
        // 0.5 m ahead in the global +x instead is far outside it.
        let (_, far) = push_test(
            &lib,
            0,
            &start,
            &obs(pose(3.5, 4.0, std::f64::consts::FRAC_PI_2)),
            &floor,
        )
        .unwrap();
        assert!(far > 100.0, "{far}");
    }

    /// A planner over the synthetic library (a 0.66 m square object, a 0.25 m disc robot)
    /// in an 8 m x 6 m room with `obstacles` (TOML `[[obstacles]]` tables).
    fn kinematic_planner(obstacles: &str) -> ExpRrtPlanner {
        use exp_rrt::synthetic::{KinematicSpec, kinematic_library};
        let lib = kinematic_library(&KinematicSpec::default());
        let map = exp_core::Map::from_toml_str(&format!(
            "name = \"t\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [8.0, 6.0]\n{obstacles}"
        ))
        .unwrap();
        ExpRrtPlanner::new(&lib, &map, exp_rrt::ExpRrtConfig::default()).unwrap()
    }

    /// [`kinematic_planner`] with a wall 0.6 m in front of (4, 3) so that some pushes from
    /// there are unsafe.
    fn walled_planner() -> ExpRrtPlanner {
        kinematic_planner("[[obstacles]]\nkind = \"box\"\ncenter = [5.0, 3.0]\nsize = [0.2, 4.0]\n")
    }

    /// On the plan, tracking replays the plan's push: from the pose a push was planned
    /// from, toward the pose it was planned to reach, it is the choice.
    #[test]
    fn tracking_keeps_the_planned_push_where_the_object_is_on_the_plan() {
        let planner = walled_planner();
        let cfg = ExecuteConfig::default();
        let from = pose(4.0, 3.0, 0.2);
        let mut safe = 0;
        for (id, mean) in planner.projected_means(&from) {
            let ok = planner.check_push(id, &from) == Some(true);
            let chosen = choose_pushes(&planner, Some(id), &from, &mean, &cfg)
                .first()
                .copied();
            if ok {
                safe += 1;
                assert_eq!(chosen, Some(id));
            } else {
                // An unsafe planned push is never made: another that lands nearby, or none.
                assert_ne!(chosen, Some(id));
            }
        }
        assert!(safe > 10, "{safe}");
    }

    proptest::proptest! {
        /// Off the plan, tracking chooses exactly what a brute-force search over the whole
        /// library would: of the pushes collision-free from where the object is, one whose
        /// mean outcome lands nearest the target, within the drift bound, or none.
        #[test]
        fn tracking_chooses_the_nearest_safe_push_like_brute_force(
            dx in -0.3f64..0.3, dy in -0.3f64..0.3, dt in -0.4f64..0.4,
            planned in 0usize..40, track in proptest::bool::ANY,
        ) {
            let planner = walled_planner();
            let cfg = ExecuteConfig { track, ..ExecuteConfig::default() };
            let plan_from = pose(4.0, 3.0, 0.2);
            let ids = planner.usable_experiences();
            let planned = ids[planned % ids.len()];
            let target = planner
                .projected_means(&plan_from)
                .into_iter()
                .find(|(id, _)| *id == planned)
                .unwrap()
                .1;
            let from = pose(4.0 + dx, 3.0 + dy, 0.2 + dt);
            let chosen = choose_pushes(&planner, Some(planned), &from, &target, &cfg).first().copied();
            if track {
                let brute = planner
                    .projected_means(&from)
                    .into_iter()
                    .filter(|(id, _)| planner.check_push(*id, &from) == Some(true))
                    .map(|(_, m)| drift_cost(&cfg, &m, &target))
                    .filter(|c| *c <= 1.0)
                    .min_by(f64::total_cmp);
                match (chosen, brute) {
                    (Some(c), Some(best)) => {
                        proptest::prop_assert_eq!(planner.check_push(c, &from), Some(true));
                        let (_, m) = planner
                            .projected_means(&from)
                            .into_iter()
                            .find(|(id, _)| *id == c)
                            .unwrap();
                        proptest::prop_assert_eq!(drift_cost(&cfg, &m, &target), best);
                    }
                    (None, None) => {}
                    other => proptest::prop_assert!(false, "chosen vs brute force: {:?}", other),
                }
            } else {
                // The paper's execution: the planned push if it is safe from here, else none.
                let safe = planner.check_push(planned, &from) == Some(true);
                proptest::prop_assert_eq!(chosen, safe.then_some(planned));
            }
        }
    }

    /// The object's place along its plan: the nearest of the next few plan poses, never
    /// one behind.
    #[test]
    fn the_place_along_the_plan_moves_forward_to_the_nearest_pose() {
        let cfg = ExecuteConfig::default();
        let nodes: Vec<_> = (0..8).map(|i| pose(f64::from(i) * 0.2, 0.0, 0.0)).collect();
        // Where the plan expects it: that pose.
        assert_eq!(along_plan(&nodes, 2, &pose(0.4, 0.0, 0.0), &cfg), 2);
        // Pushed farther than planned: skips ahead, up to three steps.
        assert_eq!(along_plan(&nodes, 2, &pose(0.81, 0.02, 0.0), &cfg), 4);
        assert_eq!(along_plan(&nodes, 2, &pose(1.4, 0.0, 0.0), &cfg), 5);
        // Fallen behind: stays at the current step.
        assert_eq!(along_plan(&nodes, 4, &pose(0.0, 0.0, 0.0), &cfg), 4);
        // Past the last step: the end.
        assert_eq!(along_plan(&nodes, 7, &pose(1.4, 0.0, 0.0), &cfg), 7);
    }

    /// The re-plan's way back onto the plan aims `rejoin_m` along the plan from the pose
    /// nearest the object, never behind the step execution was at, and not at the plan's
    /// last pose (the goal is as near then).
    #[test]
    fn a_replan_rejoins_the_plan_its_rejoin_distance_past_the_nearest_pose() {
        let cfg = ExecuteConfig {
            rejoin_m: 1.0,
            ..ExecuteConfig::default()
        };
        // 21 poses 0.25 m apart along x, turning 2 degrees per step.
        let nodes: Vec<_> = (0..21)
            .map(|i| pose(f64::from(i) * 0.25, 0.0, f64::from(i) * 2f64.to_radians()))
            .collect();
        let followed = |k| FollowedPlan {
            nodes: Rc::new(nodes.clone()),
            plan: Rc::new(Plan {
                steps: Vec::new(),
                stats: exp_rrt::PlanStats::default(),
            }),
            k,
        };
        // Beside pose 4 (1.0 m): 1.0 m on is pose 8.
        let beside = pose(1.02, 0.2, 8f64.to_radians());
        assert_eq!(rejoin_node(&followed(2), &beside, &cfg), Some(8));
        // The nearest pose is looked for anywhere ahead of the step...
        assert_eq!(
            rejoin_node(&followed(0), &pose(3.0, 0.1, 0.4), &cfg),
            Some(16)
        );
        // ...but not behind it: from step 10, pose 10 is the nearest.
        assert_eq!(rejoin_node(&followed(10), &beside, &cfg), Some(14));
        // Less than 1 m left before the last pose (5.0 m): no rejoin.
        assert_eq!(
            rejoin_node(&followed(17), &pose(4.25, 0.0, 0.6), &cfg),
            None
        );
        assert_eq!(rejoin_node(&followed(0), &pose(4.3, 0.0, 0.6), &cfg), None);
        // 1.0 m before the last pose, 1.0 m on is the last pose itself: no rejoin either.
        assert_eq!(rejoin_node(&followed(0), &pose(4.0, 0.0, 0.56), &cfg), None);
        // 1.25 m before it, 1.0 m on is pose 19, short of the last: rejoined there.
        assert_eq!(
            rejoin_node(&followed(0), &pose(3.75, 0.0, 0.52), &cfg),
            Some(19)
        );
        // An empty plan has nothing to rejoin.
        let empty = FollowedPlan {
            nodes: Rc::new(Vec::new()),
            ..followed(0)
        };
        assert_eq!(rejoin_node(&empty, &beside, &cfg), None);
    }

    /// The straight drive-in from the staging pose to a push start is checked along its
    /// length: a post beside the line that neither end touches blocks it.
    #[test]
    fn the_drive_in_is_checked_between_its_ends() {
        // The robot (a 0.25 m disc) just behind the object (a 0.66 m square), facing it.
        let object = pose(3.0, 3.0, 0.0);
        let push_start = Se2::<Global, Robot>::new_unchecked(3.0 - 0.33 - 0.25 - 0.005, 3.0, 0.0);
        let staging = push_start * Se2::<Robot, Robot>::new_unchecked(-0.25, 0.0, 0.0);
        let planner = kinematic_planner;
        let open = planner("");
        assert!(drive_in_clear(&open, &staging, &push_start, &object));
        // A 1 cm post beside the middle of the line: 0.235 m from it, 0.266 m from both ends.
        let post = format!(
            "[[obstacles]]\nkind = \"circle\"\ncenter = [{}, 3.235]\nradius = 0.01\n",
            push_start.x() - 0.125
        );
        let posted = planner(&post);
        assert!(posted.check_robot_pose(&staging, &object).is_ok());
        assert!(posted.check_robot_pose(&push_start, &object).is_ok());
        assert!(!drive_in_clear(&posted, &staging, &push_start, &object));
    }

    /// Where a post stands behind the full staging pose, the drive-in starts from the
    /// longest shorter one that is clear, and that keeps the transit's clearance from the
    /// object; none where no such one is clear, nor with an approach of 0.
    #[test]
    fn a_blocked_drive_in_is_shortened_while_it_keeps_the_transit_clearance() {
        // The robot (a 0.25 m disc) just behind the object (a 0.66 m square), facing it.
        let object = pose(3.0, 3.0, 0.0);
        let push_start = Se2::<Global, Robot>::new_unchecked(3.0 - 0.33 - 0.25 - 0.005, 3.0, 0.0);
        // A 1 cm post on the push's line, its near edge `edge` behind the push start.
        let posted = |edge: f64| {
            kinematic_planner(&format!(
                "[[obstacles]]\nkind = \"circle\"\ncenter = [{}, 3.0]\nradius = 0.01\n",
                push_start.x() - edge - 0.01
            ))
        };
        // How far behind the push start the drive-in starts.
        let drive_in = |planner: &ExpRrtPlanner, approach_m: f64| {
            staging_pose(planner, &push_start, &object, approach_m).map(|s| push_start.x() - s.x())
        };
        let near = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() < 1e-9);
        let open = kinematic_planner("");
        assert!(near(drive_in(&open, 0.25), 0.25));
        // The robot's disc reaches 0.25 m behind where it stands: with a post 0.44 m
        // behind the push start, 0.19 m is left, and 0.175 m is the longest of the tries.
        assert!(near(drive_in(&posted(0.44), 0.25), 0.175));
        assert!(near(drive_in(&posted(0.37), 0.25), 0.1));
        // 0.04 m left: a drive-in of 0.025 m is clear of the post, but its start is 3 cm
        // from the object, closer than the transit's 5 cm.
        let cramped = posted(0.29);
        assert!(!cramped.robot_clear_of_object(
            &(push_start * Se2::<Robot, Robot>::new_unchecked(-0.025, 0.0, 0.0)),
            &object
        ));
        assert_eq!(drive_in(&cramped, 0.25), None);
        assert_eq!(drive_in(&open, 0.0), None);
    }

    /// Where no drive-in is clear, the robot travels to the push start itself, at the
    /// transit's speed until it comes near [`TRANSIT_END_ZONE_M`] of the start, and
    /// within it at the approach's speed, without stopping at its edge (44c0f6a stopped
    /// there); with a drive-in,
    /// the transit ends at the staging pose clear of the object, and only the drive-in is
    /// slow. (The speeds are the commanded ones.)
    #[test]
    fn a_transit_without_a_drive_in_goes_slowly_near_the_push_start() {
        let object = pose(3.0, 3.0, 0.0);
        let push_start = Se2::<Global, Robot>::new_unchecked(3.0 - 0.33 - 0.25 - 0.005, 3.0, 0.0);
        let cfg = ExecuteConfig::default();
        // The robot's commanded speed at each tick, with its distance from the push start,
        // and whether it arrived by the drive-in.
        let travel = |planner: &ExpRrtPlanner| {
            let mut world = Sliding::still(Se2::new_unchecked(1.0, 5.0, 0.0), object);
            let dt = cfg.drive.dt_secs;
            let pushing = vec![Action::new(0.01, 0.0, 0.0).unwrap(); 3];
            let seq =
                exp_core::Sequence::record(dt, &[push_start; 3], &pushing, &[object; 3]).unwrap();
            let mut ticks = Vec::new();
            let mut log = |o: &exp_core::Observation, a: &Action| {
                ticks.push((o.robot.distance(&push_start), a.vx.hypot(a.vy)));
            };
            let outcome = push_once(
                &mut world,
                planner,
                planner,
                0,
                &seq,
                &cfg,
                &mut exp_core::rng::rng_from_seed(5),
                &mut log,
            )
            .unwrap();
            let PushOutcome::Pushed(pushed) = outcome else {
                panic!("{outcome:?}");
            };
            let arrived = ticks.iter().position(|(d, _)| *d < 0.02).expect("arrived");
            ticks.truncate(arrived);
            (ticks, pushed.drive_in)
        };
        let slow = cfg.approach_speed + 1e-9;
        // A 1 cm post 0.29 m behind the push start: no drive-in keeps the clearance.
        let cramped = kinematic_planner(&format!(
            "[[obstacles]]\nkind = \"circle\"\ncenter = [{}, 3.0]\nradius = 0.01\n",
            push_start.x() - 0.3
        ));
        let (ticks, drive_in) = travel(&cramped);
        assert!(!drive_in);
        let inside: Vec<_> = ticks
            .iter()
            .filter(|(d, _)| *d < TRANSIT_END_ZONE_M)
            .collect();
        assert!(
            inside.len() > 10 && inside.iter().all(|(_, v)| *v <= slow),
            "{inside:?}"
        );
        assert!(ticks.iter().any(|(_, v)| *v > 2.0 * slow));
        // Never stopped at the zone's edge: from 1 m before the start (past the transit's
        // last corner, 1.15 m before it, into which the pose control slows the robot) until
        // the final 5 cm, it never goes slower than the approach's speed.
        let last_leg: Vec<_> = ticks
            .iter()
            .filter(|(d, _)| *d > 0.05 && *d < 1.0)
            .collect();
        assert!(
            last_leg.len() > 20
                && last_leg
                    .iter()
                    .all(|(_, v)| *v >= cfg.approach_speed - 1e-9),
            "{last_leg:?}"
        );
        // Without the post the transit ends 0.25 m behind the start, clear of the object,
        // and goes at its own speed until it slows into its end there.
        let (ticks, drive_in) = travel(&kinematic_planner(""));
        assert!(drive_in);
        assert!(
            ticks
                .iter()
                .any(|(d, v)| *d > 0.3 && *d < TRANSIT_END_ZONE_M && *v > 2.0 * slow),
            "{ticks:?}"
        );
    }

    /// The drive-in keeps the robot the pushes' clearance from the furniture: a post 1 cm
    /// beside the robot's way passes with no clearance asked, not with 2 cm; one 3 cm
    /// beside it passes both.
    #[test]
    fn the_drive_in_keeps_the_pushes_clearance() {
        use exp_rrt::synthetic::{KinematicSpec, kinematic_library};
        let object = pose(3.0, 3.0, 0.0);
        let push_start = Se2::<Global, Robot>::new_unchecked(3.0 - 0.33 - 0.25 - 0.005, 3.0, 0.0);
        let staging = push_start * Se2::<Robot, Robot>::new_unchecked(-0.25, 0.0, 0.0);
        let lib = kinematic_library(&KinematicSpec::default());
        let planner = |gap: f64, keep: f64| {
            // A 1 cm post `gap` beside the robot's 0.25 m disc, halfway along.
            let map = exp_core::Map::from_toml_str(&format!(
                "name = \"t\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [8.0, 6.0]\n[[obstacles]]\n\
                 kind = \"circle\"\ncenter = [{}, {}]\nradius = 0.01\n",
                push_start.x() - 0.125,
                3.0 + 0.25 + gap + 0.01
            ))
            .unwrap();
            let cfg = exp_rrt::ExpRrtConfig {
                push_robot_clearance_m: keep,
                ..exp_rrt::ExpRrtConfig::default()
            };
            ExpRrtPlanner::new(&lib, &map, cfg).unwrap()
        };
        for (gap, keep, clear) in [(0.01, 0.0, true), (0.01, 0.02, false), (0.03, 0.02, true)] {
            assert_eq!(
                drive_in_clear(&planner(gap, keep), &staging, &push_start, &object),
                clear,
                "a post {gap} m beside, {keep} m kept"
            );
        }
    }

    /// Whether the guard looks ahead is decided on the object's clearance, for any guard
    /// distance: an object in the open is always guarded with the look-ahead (its floor,
    /// the clearance less the slack, rounds to just under 0.01 m or 0.03 m), and one that
    /// starts nearer a wall than the guard distance plus the slack is not.
    #[test]
    fn an_object_in_the_open_is_guarded_with_the_look_ahead_for_any_guard_distance() {
        let open = kinematic_planner("");
        // A wall whose face is at x = 4.99; the object is a 0.66 m square.
        let wall = kinematic_planner(
            "[[obstacles]]\nkind = \"box\"\ncenter = [5.0, 3.0]\nsize = [0.02, 4.0]\n",
        );
        let robot = Se2::<Global, Robot>::new_unchecked(1.2, 3.0, 0.0);
        let at = |x: f64| exp_core::Observation {
            time_secs: 0.0,
            robot,
            object: pose(x, 3.0, 0.0),
        };
        for g in [0.01, 0.015, 0.02, 0.03, 0.07, 0.1, 0.123] {
            let cfg = ExecuteConfig {
                guard_m: g,
                guard_lookahead_s: Some(1.0),
                ..ExecuteConfig::default()
            };
            let free = at(3.0);
            let guard = PushGuard::new(&open, &free, &cfg).unwrap();
            assert_eq!(guard.lookahead_s, 1.0, "guard {g} m, in the open");
            assert!(
                PushGuard::looks_ahead_from(&open, &free.object, g),
                "guard {g} m"
            );
            let near = at(4.99 - 0.33 - (g + PushGuard::SLACK_M / 2.0));
            let guard = PushGuard::new(&wall, &near, &cfg).unwrap();
            assert_eq!(guard.lookahead_s, 0.0, "guard {g} m, beside the wall");
            assert!(
                !PushGuard::looks_ahead_from(&wall, &near.object, g),
                "guard {g} m"
            );
        }
    }

    /// The guard looks along the object's way, not only at where it would end: an object
    /// rolling at 0.5 m/s toward a 2 cm wall, 2 m ahead at 4 s, would end past the wall.
    /// It trips once the velocity is seen; not with no look-ahead, nor for an object that
    /// creeps toward the wall and would stop well short of it.
    #[test]
    fn the_guard_looks_along_the_way_not_past_a_thin_wall() {
        let planner = kinematic_planner(
            "[[obstacles]]\nkind = \"box\"\ncenter = [2.5, 3.0]\nsize = [0.02, 4.0]\n",
        );
        let robot = Se2::<Global, Robot>::new_unchecked(0.5, 3.0, 0.0);
        let at = |t: f64, x: f64| exp_core::Observation {
            time_secs: t,
            robot,
            object: pose(x, 3.0, 0.0),
        };
        let cfg = |lookahead: f64| ExecuteConfig {
            guard_lookahead_s: Some(lookahead),
            ..ExecuteConfig::default()
        };
        // The end of the look-ahead is clear: the wall is only in between.
        let end = pose(1.1 + 4.0 * 0.5, 3.0, 0.0);
        assert!(planner.object_clearance(&end, 1.0) > 0.05);
        for (lookahead, speed, trips) in [(4.0, 0.5, true), (0.0, 0.5, false), (4.0, 0.05, false)] {
            let mut guard = PushGuard::new(&planner, &at(0.0, 1.0), &cfg(lookahead)).unwrap();
            let x = 1.0 + speed * 0.2;
            assert_eq!(
                guard.tripped(&at(0.2, x)),
                trips,
                "{lookahead} s, {speed} m/s"
            );
        }
    }

    /// The guard follows a turning object along its arc: rolling at 0.3 m/s and turning at
    /// 0.5 rad/s, it heads for a post on the inside of its turn that the straight way (the
    /// window's velocity and yaw rate extrapolated as a line) passes 13 cm wide of. The guard
    /// trips for that post, and not for its mirror image outside the turn.
    #[test]
    fn the_guard_follows_a_turning_object_along_its_arc() {
        let (v, w, look) = (0.3, 0.5, 2.0);
        // The flow of the body twist (v, 0, w) from (2, 2, 0): a circle of radius v / w.
        let on_arc = |t: f64| {
            let r = v / w;
            pose(
                2.0 + r * (w * t).sin(),
                2.0 + r * (1.0 - (w * t).cos()),
                w * t,
            )
        };
        let post = |y: f64| {
            kinematic_planner(&format!(
                "[[obstacles]]\nkind = \"circle\"\ncenter = [2.5, {y}]\nradius = 0.03\n"
            ))
        };
        let robot = Se2::<Global, Robot>::new_unchecked(1.2, 2.0, 0.0);
        let at = |t: f64| exp_core::Observation {
            time_secs: t,
            robot,
            object: on_arc(t),
        };
        let cfg = ExecuteConfig {
            guard_lookahead_s: Some(look),
            ..ExecuteConfig::default()
        };
        let (start, seen) = (on_arc(0.0), on_arc(0.2));
        let straight = |f: f64| {
            let k = f * look / 0.2;
            pose(
                seen.x() + k * (seen.x() - start.x()),
                seen.y() + k * (seen.y() - start.y()),
                seen.theta() + k * (seen.theta() - start.theta()),
            )
        };
        for (y, inside) in [(2.7, true), (1.3, false)] {
            let planner = post(y);
            // The straight way misses the post either side; the arc ends on the inner one.
            let wide = (0..=100)
                .map(|j| planner.object_clearance(&straight(f64::from(j) / 100.0), 1.0))
                .fold(f64::INFINITY, f64::min);
            assert!(
                wide > 0.1,
                "the straight way passes {wide} m from the post at {y}"
            );
            let end = planner.object_clearance(&on_arc(0.2 + look), 1.0);
            assert_eq!(
                end == 0.0,
                inside,
                "the arc ends {end} m from the post at {y}"
            );
            let mut guard = PushGuard::new(&planner, &at(0.0), &cfg).unwrap();
            assert_eq!(guard.tripped(&at(0.2)), inside, "the post at {y}");
        }
    }

    /// The guard's trend stops a push closing in on the furniture one observation before
    /// the clearance ahead is under the guard distance: at any steady speed toward a wall,
    /// the trend trips exactly one observation before the guard without it. An object 4 cm
    /// from the wall (within the trend's reach) going away from it or along it does not
    /// trip it.
    #[test]
    fn the_guards_trend_stops_a_push_one_observation_early() {
        let planner = kinematic_planner(
            "[[obstacles]]\nkind = \"box\"\ncenter = [5.0, 3.0]\nsize = [0.02, 4.0]\n",
        );
        let robot = Se2::<Global, Robot>::new_unchecked(1.2, 3.0, 0.0);
        let dt = 0.05;
        // The first observation at which the guard trips, for an object starting at `x0`
        // and moving at `v` (x and y), if it does within `n` observations.
        let first_trip = |trend: bool, x0: f64, v: [f64; 2], n: usize| {
            let cfg = ExecuteConfig {
                guard_lookahead_s: Some(1.0),
                guard_trend: trend,
                ..ExecuteConfig::default()
            };
            let at = |i: usize| exp_core::Observation {
                time_secs: i as f64 * dt,
                robot,
                object: pose(x0 + v[0] * dt * i as f64, 3.0 + v[1] * dt * i as f64, 0.0),
            };
            let mut guard = PushGuard::new(&planner, &at(0), &cfg).unwrap();
            (1..n).find(|&i| guard.tripped(&at(i)))
        };
        // The wall's face is at x = 4.99; the object is a 0.66 m square.
        for v in [0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0] {
            // Its face starts 0.3 m farther than it looks ahead (1 s at `v`), and a part
            // of a step more, so that no observation lands on the guard distance itself.
            let x0 = 4.99 - 0.33 - 0.3 - v - 0.37 * v * dt;
            let plain = first_trip(false, x0, [v, 0.0], 400).unwrap();
            let trend = first_trip(true, x0, [v, 0.0], 400).unwrap();
            // The window is full at the fourth observation, the trend's first at the fifth.
            assert!(plain > 5, "{v} m/s: {plain}");
            assert_eq!(trend + 1, plain, "{v} m/s toward the wall");
        }
        // 4 cm from the wall, for 2 s: going away from it at 0.1 m/s (its clearance ahead
        // rising 5 mm per observation), or along it at 0.3 m/s.
        for v in [[-0.1, 0.0], [0.0, 0.3]] {
            assert_eq!(
                first_trip(true, 4.99 - 0.33 - 0.04, v, 40),
                None,
                "{v:?} m/s"
            );
        }
    }

    /// A world whose object slides at a set velocity until a set time, whatever the robot
    /// does, and whose robot moves exactly as commanded, or with `lag` its velocity (in its
    /// own frame, not turning) follows the command at most 1 m/s^2, like exp-sim's servo.
    struct Sliding {
        t: f64,
        robot: Se2<Global, Robot>,
        object: Se2<Global, Object>,
        cmd: Action,
        velocity: [f64; 2],
        until_secs: f64,
        /// With a lagging robot, its velocity.
        lag: Option<[f64; 2]>,
    }

    impl Sliding {
        /// At time 0, with an object that never moves and a robot that does not lag.
        fn still(robot: Se2<Global, Robot>, object: Se2<Global, Object>) -> Self {
            Self {
                t: 0.0,
                robot,
                object,
                cmd: Action::stop(),
                velocity: [0.0; 2],
                until_secs: 0.0,
                lag: None,
            }
        }
    }

    impl World for Sliding {
        type Error = std::convert::Infallible;
        fn observe(&self) -> exp_core::Observation {
            exp_core::Observation {
                time_secs: self.t,
                robot: self.robot,
                object: self.object,
            }
        }
        fn command(&mut self, action: Action) {
            self.cmd = action;
        }
        fn advance(&mut self, dt: f64) -> std::result::Result<(), Self::Error> {
            let c = self.cmd;
            if let Some(v) = &mut self.lag {
                let (ex, ey) = (c.vx - v[0], c.vy - v[1]);
                let e = ex.hypot(ey);
                let k = if e > 1.0 * dt { 1.0 * dt / e } else { 1.0 };
                *v = [v[0] + k * ex, v[1] + k * ey];
                self.robot = self.robot * Se2::new_unchecked(v[0] * dt, v[1] * dt, 0.0);
            } else {
                self.robot = self.robot * Se2::new_unchecked(c.vx * dt, c.vy * dt, c.vtheta * dt);
            }
            if self.t < self.until_secs - 1e-9 {
                let o = self.object;
                self.object = Se2::new_unchecked(
                    o.x() + self.velocity[0] * dt,
                    o.y() + self.velocity[1] * dt,
                    o.theta(),
                );
            }
            self.t += dt;
            Ok(())
        }
    }

    /// The guard watches a push's commands, not the recorded wait for rest after them,
    /// where stopping would change nothing: an object that slides 15 cm toward a wall and
    /// stops 25 cm short of it trips the look-ahead while the robot still pushes, and not
    /// once the commands have ended. An object that starts beside a wall is watched at its
    /// present pose only: creeping toward it at 5 mm/s along a slide does not trip the
    /// guard, which the look-ahead would.
    #[test]
    fn the_guard_watches_the_push_and_not_the_wait_after_it() {
        // The object is a 0.66 m square; the wall's face at x = 4.0.
        let planner = kinematic_planner(
            "[[obstacles]]\nkind = \"box\"\ncenter = [4.5, 3.0]\nsize = [1.0, 6.0]\n",
        );
        let cfg = ExecuteConfig {
            guard_lookahead_s: Some(1.0),
            ..ExecuteConfig::default()
        };
        let dt = 0.05;
        let replay = |object: Se2<Global, Object>, velocity: [f64; 2], pushing: usize| {
            let robot = Se2::<Global, Robot>::new_unchecked(object.x() - 0.6, object.y(), 0.0);
            let mut world = Sliding {
                t: 0.0,
                robot,
                object,
                cmd: Action::stop(),
                velocity,
                until_secs: 0.5,
                lag: None,
            };
            let mut actions = vec![Action::new(0.01, 0.0, 0.0).unwrap(); pushing];
            actions.extend(std::iter::repeat_n(Action::stop(), 14 - pushing));
            let seq = exp_core::Sequence::record(dt, &vec![robot; 14], &actions, &vec![object; 14])
                .unwrap();
            let (_, guarded) = replay_push(
                &mut world,
                &planner,
                &seq,
                &cfg,
                &mut crate::control::NoObserver,
            )
            .unwrap();
            guarded
        };
        // 0.3 m/s toward the wall for 0.5 s, from 40 cm to 25 cm of it: the look-ahead
        // (1 s, 30 cm) reaches the wall once its 0.2 s window is full.
        let clear = pose(4.0 - 0.33 - 0.4, 3.0, 0.0);
        assert!(replay(clear, [0.3, 0.0], 10), "pushing for 0.5 s");
        assert!(
            !replay(clear, [0.3, 0.0], 3),
            "pushing for 0.15 s, then the wait"
        );
        // 1 cm from the wall, sliding along it and creeping toward it at 5 mm/s: 2.5 mm
        // closer after 0.5 s, above its floor (5 mm under where it started).
        let beside = pose(4.0 - 0.33 - 0.01, 3.0, 0.0);
        assert!(!replay(beside, [0.005, 0.3], 10));
        // The same creep from 3 cm, clear of the guard distance: the look-ahead, 5 mm
        // closer in 1 s, is not past the guard; a creep of 2 cm/s is.
        let near = pose(4.0 - 0.33 - 0.03, 3.0, 0.0);
        assert!(!replay(near, [0.005, 0.3], 10));
        assert!(replay(near, [0.02, 0.3], 10));
    }

    proptest::proptest! {
        /// The screen of pushes the guard would stop ([`PushGuard::trips_on_replay`]) is
        /// the guard itself run on the recording: in a world that moves exactly as the
        /// push was recorded, it says "stopped" exactly when the real push is stopped,
        /// from anywhere in front of a wall, at any speed toward it or along it, with the
        /// robot beside a post and heading toward it or away, at any world time, for
        /// pushes of any length with a recorded wait after them, with and without the
        /// look-ahead and the trend.
        #[test]
        fn the_guard_screen_predicts_the_guard_on_a_push_that_goes_as_recorded(
            gap in 0.0f64..0.6, vx in -0.1f64..0.5, vy in -0.3f64..0.3,
            post_gap in 0.0f64..0.06, robot_vy in -0.1f64..0.1,
            pushing in 1usize..16, until in 0.05f64..0.8, t0 in 0.0f64..100.0,
            look in proptest::option::of(0.0f64..2.0), trend in proptest::bool::ANY,
        ) {
            // The object is a 0.66 m square, the robot a 0.25 m disc (the synthetic
            // library's); the wall's face at x = 4.0, and a post `post_gap` to the
            // robot's right, behind the object's back face.
            let (ox, rx) = (4.0 - 0.33 - gap, 4.0 - 0.33 - gap - 0.6);
            let planner = kinematic_planner(&format!(
                "[[obstacles]]\nkind = \"box\"\ncenter = [4.5, 3.0]\nsize = [1.0, 6.0]\n\
                 [[obstacles]]\nkind = \"box\"\ncenter = [{rx}, {}]\nsize = [0.3, 0.1]\n",
                3.0 - 0.25 - post_gap - 0.05,
            ));
            let cfg = ExecuteConfig {
                guard_lookahead_s: look,
                guard_trend: trend,
                ..ExecuteConfig::default()
            };
            let dt = 0.05;
            let object = pose(ox, 3.0, 0.0);
            let robot = Se2::<Global, Robot>::new_unchecked(rx, 3.0, 0.0);
            let world = || Sliding {
                t: t0,
                robot,
                object,
                cmd: Action::stop(),
                velocity: [vx, vy],
                until_secs: t0 + until,
                lag: None,
            };
            // Record the push as this world moves it: `pushing` steps of commands, then
            // the wait (16 steps in all).
            let mut actions = vec![Action::new(0.05, robot_vy, 0.0).unwrap(); pushing];
            actions.extend(std::iter::repeat_n(Action::stop(), 16 - pushing));
            let mut w = world();
            let (mut robots, mut objects) = (Vec::new(), Vec::new());
            for a in &actions {
                let o = w.observe();
                robots.push(o.robot);
                objects.push(o.object);
                step(&mut w, *a, dt, &mut crate::control::NoObserver).unwrap();
            }
            let seq = exp_core::Sequence::record(dt, &robots, &actions, &objects).unwrap();
            let screened = PushGuard::trips_on_replay(&planner, &seq, &object, &cfg);
            let (_, guarded) =
                replay_push(&mut world(), &planner, &seq, &cfg, &mut crate::control::NoObserver)
                    .unwrap();
            proptest::prop_assert_eq!(screened, guarded);
        }
    }

    proptest::proptest! {
        /// [`prefer_unstopped`] against brute force: of any ranking, whichever of its pushes
        /// the guard would stop, it gives the first `n` the guard lets through, in their
        /// order, then the first of those it would stop, `n` in all (or all there are);
        /// and it asks about no push after the `n`-th that passes.
        #[test]
        fn escape_pushes_the_guard_would_let_through_come_first_in_their_order(
            stopped in proptest::collection::vec(proptest::bool::ANY, 0..12),
            n in 1usize..6,
        ) {
            let ranked: Vec<usize> = (0..stopped.len()).collect();
            let mut asked = Vec::new();
            let got = prefer_unstopped(ranked.iter().copied(), n, |i| {
                asked.push(i);
                Ok(stopped[i])
            })
            .unwrap();
            let want: Vec<usize> = ranked
                .iter()
                .copied()
                .filter(|&i| !stopped[i])
                .chain(ranked.iter().copied().filter(|&i| stopped[i]))
                .take(n)
                .collect();
            proptest::prop_assert_eq!(&got, &want);
            let last_needed = ranked
                .iter()
                .copied()
                .filter(|&i| !stopped[i])
                .nth(n - 1)
                .map_or(ranked.len(), |i| i + 1);
            proptest::prop_assert_eq!(asked, ranked[..last_needed].to_vec());
        }
    }

    /// An escape push passes over the best-ranked pushes the guard would stop on their
    /// recordings for the first it would let through, and with
    /// [`ExecuteConfig::escape_prefers_unstopped`] off makes the best-ranked one: from
    /// 0.85 m before a wall, with the goal beyond it, the pushes toward the wall rank first
    /// (as far from the wall as those away from it, up to the escape's 0.5 m, and nearer the
    /// goal), and a 5 s look-ahead reaches the wall from them.
    #[test]
    fn an_escape_push_passes_over_those_the_guard_would_stop_on_their_recordings() {
        use exp_rrt::synthetic::{KinematicSpec, kinematic_library};
        let lib = kinematic_library(&KinematicSpec::default());
        let planner = kinematic_planner(
            "[[obstacles]]\nkind = \"box\"\ncenter = [6.5, 3.0]\nsize = [1.0, 6.0]\n",
        );
        let object = pose(6.0 - 0.33 - 0.85, 3.0, 0.0);
        let goal = pose(7.5, 3.0, 0.0);
        let escape = |screen: bool| {
            let cfg = ExecuteConfig {
                escape_prefers_unstopped: screen,
                guard_lookahead_s: Some(5.0),
                ..ExecuteConfig::default()
            };
            let mut world = Sliding::still(Se2::new_unchecked(1.0, 1.0, 0.0), object);
            let (id, outcome) = escape_push(
                &mut world,
                (&planner, &planner),
                &lib,
                &goal,
                &[],
                &cfg,
                &mut exp_core::rng::rng_from_seed(5),
                &mut crate::control::NoObserver,
            )
            .unwrap()
            .expect("an escape push");
            assert!(matches!(outcome, PushOutcome::Pushed(_)), "{outcome:?}");
            let stops =
                PushGuard::trips_on_replay(&planner, &lib.get(id).unwrap().sequence, &object, &cfg);
            (id, stops)
        };
        let (best, best_stops) = escape(false);
        assert!(
            best_stops,
            "the set-up: the best-ranked push {best} is one the guard stops"
        );
        let (screened, screened_stops) = escape(true);
        assert!(!screened_stops && screened != best, "{screened}");
    }

    /// After a push the robot backs off until its disc keeps the transit's object clearance,
    /// and never into a wall behind it.
    #[test]
    fn backing_off_clears_the_object_but_stops_short_of_a_wall() {
        let planner = |wall_x: f64| {
            kinematic_planner(&format!(
                "[[obstacles]]\nkind = \"box\"\ncenter = [{wall_x}, 3.0]\nsize = [0.2, 4.0]\n"
            ))
        };
        let cfg = ExecuteConfig::default();
        // The robot (a 0.25 m disc) right against the back face of the object (0.66 m square).
        let object = pose(4.0, 3.0, 0.0);
        let robot = Se2::<Global, Robot>::new_unchecked(4.0 - 0.33 - 0.25 - 0.005, 3.0, 0.0);
        let here = exp_core::Observation {
            time_secs: 0.0,
            robot,
            object,
        };
        let back = |d: f64| robot * Se2::<Robot, Robot>::new_unchecked(-d, 0.0, 0.0);
        // Open floor behind: it backs off at least `backoff_m` and until clear.
        let open = planner(7.5);
        let d = backoff_distance(&open, &here, &cfg);
        assert!(d >= cfg.backoff_m - 1e-9, "{d}");
        assert!(open.robot_clear_of_object(&back(d), &object), "{d}");
        // A short back-off goes on until the disc is clear.
        let short = ExecuteConfig {
            backoff_m: 0.02,
            ..cfg
        };
        let d = backoff_distance(&open, &here, &short);
        assert!(d > 0.02 && d < 0.1, "{d}");
        assert!(open.robot_clear_of_object(&back(d), &object), "{d}");
        // A robot right against the object is not clear of it to begin with.
        assert!(!open.robot_clear_of_object(&robot, &object));
        // A wall whose face is 0.1 m behind the robot's back (0.35 m behind its centre): it
        // stops short of it, its pose still free.
        let wall_x = robot.x() - 0.25 - 0.1 - 0.1;
        let walled = planner(wall_x);
        let d = backoff_distance(&walled, &here, &cfg);
        assert!(d > 0.0 && d < 0.1 + 1e-9, "{d}");
        assert!(walled.check_robot_pose(&back(d), &object).is_ok());
        // 0 turns it off.
        let off = ExecuteConfig {
            backoff_m: 0.0,
            ..cfg
        };
        assert_eq!(backoff_distance(&open, &here, &off), 0.0);
    }

    /// Backing off waits for a lagging robot to stop: where it stands when backing off
    /// returns is where it stays, so the next transit starts from there. Its last command
    /// leaves it rolling on 2-3 cm (0.24 m/s, 1 m/s^2), and all of that is in the
    /// distance it backed off.
    #[test]
    fn backing_off_waits_for_the_robot_to_stop() {
        let planner = kinematic_planner("");
        let cfg = ExecuteConfig::default();
        let object = pose(4.0, 3.0, 0.0);
        let robot = Se2::<Global, Robot>::new_unchecked(4.0 - 0.33 - 0.25 - 0.005, 3.0, 0.0);
        let mut world = Sliding {
            lag: Some([0.0; 2]),
            ..Sliding::still(robot, object)
        };
        let here = world.observe();
        let d = backoff_distance(&planner, &here, &cfg);
        assert!(d > 0.1, "{d}");
        back_off(&mut world, &planner, &cfg, &mut crate::control::NoObserver).unwrap();
        let stopped = world.observe().robot;
        assert!(
            (robot.x() - stopped.x() - d).abs() < 0.005,
            "backed off {} m of {d} m",
            robot.x() - stopped.x()
        );
        for _ in 0..40 {
            step(
                &mut world,
                Action::stop(),
                0.05,
                &mut crate::control::NoObserver,
            )
            .unwrap();
        }
        let rest = world.observe().robot;
        assert!(
            rest.distance(&stopped) < 1e-3,
            "the robot rolled on {} m after backing off",
            rest.distance(&stopped)
        );
    }

    /// A robot beside the object leaves without turning where its footprint keeps its gap
    /// to the real object, measured with the bare planner even when a padded one (whose
    /// grown object it overlaps) made the plan, and turns as it drives where a slide would
    /// close in on the object.
    #[test]
    fn leaving_measures_the_gap_against_the_real_object() {
        use exp_rrt::synthetic::{KinematicSpec, kinematic_library};
        let lib = kinematic_library(&KinematicSpec::default());
        let map = exp_core::Map::from_toml_str(
            "name = \"t\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [8.0, 6.0]\n",
        )
        .unwrap();
        let config = exp_rrt::ExpRrtConfig::default();
        let bare = ExpRrtPlanner::new(&lib, &map, config).unwrap();
        let mut grown = lib.clone();
        grown.object_footprint = lib.object_footprint.inflated(0.15);
        let padded = ExpRrtPlanner::new(&grown, &map, config).unwrap();
        // The 0.66 m square at (4, 3); the 0.25 m disc robot 3 cm left of it.
        let object = pose(4.0, 3.0, 0.0);
        let robot = Se2::<Global, Robot>::new_unchecked(4.0 - 0.33 - 0.25 - 0.03, 3.0, 0.0);
        assert!(!padded.robot_clear_of_object(&robot, &object));
        assert!(padded.robot_object_gap(&robot, &object) == 0.0);
        // Whether the robot turned before its disc was clear of the (padded) object.
        let leave = |to: Se2<Global, Robot>| {
            let mut world = Sliding::still(robot, object);
            let now = world.observe();
            let mut turned_close = false;
            let mut observer = |o: &exp_core::Observation, _: &Action| {
                turned_close |= !padded.robot_clear_of_object(&o.robot, &object)
                    && o.robot.angle_to(&robot) > 1e-9;
            };
            let drive = DriveConfig::default();
            let followed = follow_leg(
                &mut world,
                &[robot, to],
                &drive,
                (&padded, &bare),
                false,
                &now,
                &mut observer,
                |_| false,
            )
            .unwrap();
            assert_eq!(followed, Followed::Reached);
            assert!(world.robot.distance(&to) < 0.02, "{:?}", world.robot);
            turned_close
        };
        // Back and up, away from the object: out without turning.
        assert!(!leave(Se2::new_unchecked(2.5, 4.5, 1.0)));
        // Up and past the object's corner: a slide there would close to under 1 cm.
        assert!(leave(Se2::new_unchecked(4.3, 4.6, 1.0)));
    }
}
