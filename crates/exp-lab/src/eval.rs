//! The evaluation benchmark (paper, section 3, made rerunnable): for each object a library,
//! for each map start/goal pairs drawn from a seed, plan and execute with re-planning in
//! exp-sim, and summarise success, re-plans, pushes, planning time, nodes, collisions and
//! final errors, with ablations of the method's parts.
//!
//! Problems are drawn by [`exp_rrt::problems::draw_problems`]: start and goal poses where the object's
//! bounding disc plus a margin is clear of obstacles, at least 8 m apart, in the same
//! connected free region (so the goal is reachable in principle), deterministic in the
//! seed and the map's name. Every trial's world and planner seeds derive from `(seed,
//! object name, map name, trial)` ([`world_seed`]) and not from the order or thread it runs
//! in, so results do not depend on `--jobs`, and a run over fewer objects or maps
//! reproduces those trials of the full run.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use exp_behave::execute::Event;
use exp_core::rng::{name_index, substream_seed};
use exp_core::{Library, Map};
use exp_rrt::problems::{Problem, ProblemSpec, draw_problems};
use exp_sim::ObjectSpec;
use rayon::prelude::*;
use serde::{Deserialize, Deserializer, Serialize};

use crate::error::Result;
use crate::run::{RunOptions, run};

/// A configuration of the method, full or with a part switched off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// The method as [`RunOptions::default`] sets it: sigma-point checks (widened by the
    /// monitoring floor), monitoring, re-planning and plan tracking on; the high-variance
    /// filter off (measured to cost
    /// success in exp-sim, see [`RunOptions::planner`]).
    Full,
    /// Collision checks at the mean outcome only, not at the 7 sigma points.
    NoSigma,
    /// Execute the first plan blind: no outcome monitoring, no re-planning.
    NoReplan,
    /// High-variance experiences left out: the planner's default
    /// [`exp_rrt::VarianceFilter`], relaxed to keep at least half of the library
    /// ([`RunOptions::min_keep_fraction`]). (The journal paper's filter; off in the full
    /// method, so the ablation switches it on.)
    WithVarianceFilter,
    /// The paper's execution: the plan's pushes replayed as planned, no plan tracking
    /// (see [`exp_behave::execute::ExecuteConfig::track`]).
    NoTracking,
    /// Sigma points of the learned outcome as it is, not widened by the monitoring floor
    /// (see [`RunOptions::planner`]).
    NoOutcomeFloor,
    /// No escape pushes: a run whose object is hemmed in (no push passes the planners'
    /// checks from where it rests, or their search runs out of its iteration or node
    /// limit) ends there (see [`RunOptions::escape_sigma`]).
    NoEscape,
    /// The paper's uniform sampling: no guide along the free-space route to the goal, for
    /// the push trees or the robot's transit trees (see [`exp_rrt::ExpRrtConfig::guide`]
    /// and [`exp_rrt::TransitConfig::guide`]).
    NoGuide,
    /// Pushes not guarded: a push runs to its end even when the object or the robot comes
    /// within [`exp_behave::execute::ExecuteConfig::guard_m`] of an obstacle, and the
    /// planner checks the robot's sweep with its bare footprint
    /// ([`exp_rrt::ExpRrtConfig::push_robot_clearance_m`] 0, the margin that goes with the
    /// guard).
    NoGuard,
    /// The guard watches where the object is only, not where it is heading
    /// ([`exp_behave::execute::ExecuteConfig::guard_lookahead_s`] `Some(0.0)`; the
    /// trend of the way ahead goes with it, see [`Variant::NoTrend`]).
    NoLookahead,
    /// The guard stops a push when its clearance ahead is under the guard distance only,
    /// not already when it is falling fast enough to be there at the next observation
    /// ([`exp_behave::execute::ExecuteConfig::guard_trend`] off).
    NoTrend,
    /// The outcome checked at the paper's 7 sigma points only, not also at the 20 points
    /// of their ellipsoid between them ([`exp_rrt::ExpRrtConfig::sigma_surface`] off).
    SevenSigma,
    /// Re-plan after every guarded stop, instead of going on along the plan with tracking
    /// where the object rests clear of the furniture
    /// ([`exp_behave::execute::ExecuteConfig::track_after_guard`] off).
    ReplanAfterGuard,
    /// After an escape push that the guard stops, re-plan and escape on instead of ending
    /// the run ([`exp_behave::execute::ExecuteConfig::end_after_guarded_escape`] off).
    EscapeOnAfterGuard,
    /// An escape push may use an experience the guard just stopped
    /// ([`exp_behave::execute::ExecuteConfig::escape_avoids_guarded`] off).
    EscapeRepeatsGuarded,
    /// Every re-plan searches toward the goal from scratch, without first planning back
    /// onto the plan it leaves ([`exp_behave::execute::ExecuteConfig::rejoin_m`] 0).
    NoRejoin,
    /// Escape pushes in their ranking's order, without preferring those the guard would not
    /// stop on their recorded replays
    /// ([`exp_behave::execute::ExecuteConfig::escape_prefers_unstopped`] off).
    EscapeUnscreened,
}

impl Variant {
    /// All variants, full first.
    pub const ALL: [Variant; 17] = [
        Variant::Full,
        Variant::NoSigma,
        Variant::NoReplan,
        Variant::WithVarianceFilter,
        Variant::NoTracking,
        Variant::NoOutcomeFloor,
        Variant::NoEscape,
        Variant::NoGuide,
        Variant::NoGuard,
        Variant::NoLookahead,
        Variant::NoTrend,
        Variant::SevenSigma,
        Variant::ReplanAfterGuard,
        Variant::EscapeOnAfterGuard,
        Variant::EscapeRepeatsGuarded,
        Variant::NoRejoin,
        Variant::EscapeUnscreened,
    ];

    /// The name used in reports.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Variant::Full => "full",
            Variant::NoSigma => "no-sigma",
            Variant::NoReplan => "no-replan",
            Variant::WithVarianceFilter => "with-variance-filter",
            Variant::NoTracking => "no-tracking",
            Variant::NoOutcomeFloor => "no-outcome-floor",
            Variant::NoEscape => "no-escape",
            Variant::NoGuide => "no-guide",
            Variant::NoGuard => "no-guard",
            Variant::NoLookahead => "no-lookahead",
            Variant::NoTrend => "no-trend",
            Variant::SevenSigma => "seven-sigma",
            Variant::ReplanAfterGuard => "replan-after-guard",
            Variant::EscapeOnAfterGuard => "escape-on-after-guard",
            Variant::EscapeRepeatsGuarded => "escape-repeats-guarded",
            Variant::NoRejoin => "no-rejoin",
            Variant::EscapeUnscreened => "escape-unscreened",
        }
    }

    /// Switches `opts` to this configuration, as the benchmark does for each of its runs
    /// (`exp run --variant` too): [`Variant::Full`] leaves them as they are.
    pub fn apply(self, opts: &mut RunOptions) {
        match self {
            Variant::Full => {}
            Variant::NoSigma => opts.planner.check_sigma_points = false,
            Variant::NoReplan => {
                opts.execute.monitor = false;
                opts.execute.max_replans = 0;
            }
            Variant::WithVarianceFilter => {
                opts.planner.variance_filter = Some(exp_rrt::VarianceFilter::default());
            }
            Variant::NoTracking => opts.execute.track = false,
            Variant::NoOutcomeFloor => opts.planner.outcome_floor_std = [0.0; 3],
            Variant::NoEscape => opts.escape_sigma = None,
            Variant::NoGuide => {
                opts.planner.guide = None;
                opts.planner.transit.guide = None;
            }
            Variant::NoGuard => {
                opts.execute.guard_m = 0.0;
                opts.planner.push_robot_clearance_m = 0.0;
            }
            Variant::NoLookahead => opts.execute.guard_lookahead_s = Some(0.0),
            Variant::NoTrend => opts.execute.guard_trend = false,
            Variant::SevenSigma => opts.planner.sigma_surface = false,
            Variant::ReplanAfterGuard => opts.execute.track_after_guard = false,
            Variant::EscapeOnAfterGuard => opts.execute.end_after_guarded_escape = false,
            Variant::EscapeRepeatsGuarded => opts.execute.escape_avoids_guarded = false,
            Variant::NoRejoin => opts.execute.rejoin_m = 0.0,
            Variant::EscapeUnscreened => opts.execute.escape_prefers_unstopped = false,
        }
    }
}

/// What to evaluate.
#[derive(Debug, Clone)]
pub struct EvalConfig {
    /// Start/goal pairs per map.
    pub trials: usize,
    /// The seed every problem and world derives from.
    pub seed: u64,
    /// Configurations to compare (the full method and ablations).
    pub variants: Vec<Variant>,
    /// Base options of every run (simulator, planner, execution).
    pub base: RunOptions,
    /// Least start-goal distance, metres (paper setting: 8).
    pub min_distance_m: f64,
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self {
            trials: 10,
            seed: 1,
            variants: Variant::ALL.to_vec(),
            base: RunOptions::default(),
            min_distance_m: 8.0,
        }
    }
}

/// One object with its library.
#[derive(Debug, Clone)]
pub struct Subject {
    /// The simulated object.
    pub spec: ObjectSpec,
    /// Its experience library.
    pub library: Library,
}

/// JSON writes a NaN as `null`: read it back as NaN.
fn nan_from_null<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// One trial's result (`results.json`'s `runs`; [`crate::compare::load_runs`] reads them
/// back).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// Object name.
    pub object: String,
    /// Map name.
    pub map: String,
    /// Trial index within the map.
    pub trial: usize,
    /// Configuration.
    pub variant: Variant,
    /// Start `[x, y, yaw]`.
    pub start: [f64; 3],
    /// Goal `[x, y, yaw]`.
    pub goal: [f64; 3],
    /// The object ended within 0.2 m and pi/9 of the goal.
    pub success: bool,
    /// Re-plans.
    pub replans: usize,
    /// Pushes.
    pub pushes: usize,
    /// Of those, pushes plan tracking chose instead of the plan's own.
    pub tracking_pushes: usize,
    /// Of the re-plans, those that rejoined the plan being followed (0 in results
    /// written before rejoining).
    #[serde(default)]
    pub rejoins: usize,
    /// Of the pushes, those execution's guard stopped short.
    pub guarded_pushes: usize,
    /// Of the pushes, those the robot reached with no drive-in (0 in results written
    /// before they were counted; `exp_behave::execute::ExecutionReport::direct_arrivals`).
    #[serde(default)]
    pub direct_arrivals: usize,
    /// Object or robot contacts with obstacles or bounds.
    pub collisions: usize,
    /// Whether the run's first planning, from the start, found a plan. An escape push
    /// after one that found none can lead to plans later; they do not count here.
    pub first_plan_found: bool,
    /// Time of the run's first planning, from the start, found or not, milliseconds (NaN,
    /// `null` in JSON, for a trial that did not start).
    #[serde(deserialize_with = "nan_from_null")]
    pub first_plan_ms: f64,
    /// Every plan's time, milliseconds: the plans found, not the plannings that found none.
    pub plan_times_ms: Vec<f64>,
    /// Exp-RRT nodes of the first plan (0 when the first planning found none).
    pub first_plan_nodes: usize,
    /// Distance to the goal at the end, metres.
    #[serde(deserialize_with = "nan_from_null")]
    pub final_dist_m: f64,
    /// Orientation error at the end, radians.
    #[serde(deserialize_with = "nan_from_null")]
    pub final_yaw_rad: f64,
    /// Failure reason, if any.
    pub failure: Option<String>,
    /// Simulated seconds.
    #[serde(deserialize_with = "nan_from_null")]
    pub sim_secs: f64,
    /// The object's pose at the end `[x, y, yaw]`.
    pub final_object: [f64; 3],
    /// Re-plans by reason (`strayed`, `transit_blocked`, ...).
    pub replan_reasons: BTreeMap<String, usize>,
    /// The seed of this trial's world and planner: `exp run --seed <world_seed> --variant
    /// <variant>` with the same object, library, map, start and goal reruns the trial.
    pub world_seed: u64,
}

impl TrialResult {
    fn not_started(
        subject: &Subject,
        map: &Map,
        trial: usize,
        variant: Variant,
        p: &Problem,
        e: &crate::Error,
        world_seed: u64,
    ) -> Self {
        Self {
            object: subject.spec.name.clone(),
            map: map.name.clone(),
            trial,
            variant,
            start: p.start.to_array(),
            goal: p.goal.to_array(),
            success: false,
            replans: 0,
            pushes: 0,
            tracking_pushes: 0,
            rejoins: 0,
            guarded_pushes: 0,
            direct_arrivals: 0,
            collisions: 0,
            first_plan_found: false,
            first_plan_ms: f64::NAN,
            plan_times_ms: Vec::new(),
            first_plan_nodes: 0,
            final_dist_m: p.start.distance(&p.goal),
            final_yaw_rad: p.start.angle_to(&p.goal),
            failure: Some(format!("not started: {}", exp_core::ErrorChain(&e))),
            sim_secs: 0.0,
            final_object: p.start.to_array(),
            replan_reasons: BTreeMap::new(),
            world_seed,
        }
    }
}

/// The version of `results.json` that `exp bench eval` writes (its `results_format`;
/// [`crate::compare::load_results`] reads files without it as 1). 2 since d7b2bcc: a
/// run's `first_plan_found`, `first_plan_ms` and `first_plan_nodes` are its first
/// planning's, from the start, found or not; in 1, a plan found after escape pushes that
/// followed a failed first planning counted as the first plan.
pub const RESULTS_FORMAT: u32 = 2;

/// The run's first planning, from the start: whether it found a plan, its time in
/// milliseconds (NaN when the run never planned) and the plan's Exp-RRT nodes (0 when it
/// found none). An escape push may follow a planning that found none; the plans after it
/// are not plans from the start.
fn first_planning(report: &exp_behave::execute::ExecutionReport) -> (bool, f64, usize) {
    let first = report.events.iter().find_map(|e| match e {
        Event::Planned { plan_time_ms, .. } => Some((true, *plan_time_ms)),
        Event::PlanFailed { plan_time_ms, .. } => Some((false, *plan_time_ms)),
        _ => None,
    });
    match first {
        Some((true, ms)) => (true, ms, report.plans.first().map_or(0, |p| p.stats.nodes)),
        Some((false, ms)) => (false, ms, 0),
        None => (false, f64::NAN, 0),
    }
}

/// Draws the problems of one map for one object, from the seed and the map's name (not its
/// place in the list: a `--maps` directory holding fewer of the maps draws the same
/// problems for each). The streams are named (`problems <map>`, `world <object>`, and
/// `exp bench eval`'s `learn <object>`), so that a map and an object of the same name
/// draw unrelated ones. A map with fewer such pairs than `cfg.trials` gives fewer
/// problems, with a warning logged.
#[must_use]
pub fn problems(map: &Map, subject: &Subject, cfg: &EvalConfig) -> Vec<Problem> {
    let spec = ProblemSpec {
        count: cfg.trials,
        min_separation_m: cfg.min_distance_m,
        seed: substream_seed(cfg.seed, name_index(&format!("problems {}", map.name))),
        ..ProblemSpec::default()
    };
    let drawn = draw_problems(map, &subject.library.object_footprint, &spec);
    if drawn.len() < cfg.trials {
        tracing::warn!(
            object = %subject.spec.name,
            map = %map.name,
            drawn = drawn.len(),
            asked = cfg.trials,
            "the map has fewer start/goal pairs for the object than trials asked for"
        );
    }
    drawn
}

/// The seed of the world and planner of trial `trial` of `object` on `map`: from the names,
/// so that a run over fewer objects or maps gives each trial the world it has in the full
/// run (see [`problems`] for the streams' names).
#[must_use]
pub fn world_seed(seed: u64, object: &str, map: &str, trial: usize) -> u64 {
    let object = substream_seed(seed, name_index(&format!("world {object}")));
    substream_seed(substream_seed(object, name_index(map)), trial as u64)
}

/// The seed an object's library is learned with in the benchmark: from its name, so that
/// a run over fewer objects learns each the library it has in the full run.
#[must_use]
pub fn learn_seed(seed: u64, object: &str) -> u64 {
    substream_seed(seed, name_index(&format!("learn {object}")))
}

/// Runs every (object, map, trial, variant) combination in parallel on the current rayon
/// pool. `progress` is called once per finished trial. Results come back in a fixed order.
pub fn evaluate(
    subjects: &[Subject],
    maps: &[Map],
    cfg: &EvalConfig,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<TrialResult>> {
    let mut jobs = Vec::new();
    for (si, subject) in subjects.iter().enumerate() {
        for (mi, map) in maps.iter().enumerate() {
            for (ti, p) in problems(map, subject, cfg).into_iter().enumerate() {
                for &variant in &cfg.variants {
                    jobs.push((si, mi, ti, p, variant));
                }
            }
        }
    }
    jobs.par_iter()
        .map(|&(si, mi, ti, p, variant)| {
            let subject = &subjects[si];
            let map = &maps[mi];
            let mut opts = cfg.base.clone();
            // Same world for every variant of a trial: the ablations face the same casters.
            opts.seed = world_seed(cfg.seed, &subject.spec.name, &map.name, ti);
            variant.apply(&mut opts);
            let mut library = subject.library.clone();
            let out = match run(&subject.spec, &mut library, map, p.start, p.goal, &opts) {
                Ok(out) => out,
                // A trial that cannot even start (no usable experience, no place for the
                // robot) is a failed trial, not the end of the benchmark.
                Err(e) => {
                    progress();
                    return Ok(TrialResult::not_started(
                        subject, map, ti, variant, &p, &e, opts.seed,
                    ));
                }
            };
            progress();
            let plan_times_ms: Vec<f64> = out
                .report
                .events
                .iter()
                .filter_map(|e| match e {
                    Event::Planned { plan_time_ms, .. } => Some(*plan_time_ms),
                    _ => None,
                })
                .collect();
            let (first_plan_found, first_plan_ms, first_plan_nodes) = first_planning(&out.report);
            let mut replan_reasons = BTreeMap::new();
            for e in &out.report.events {
                if let Event::Replan { reason, .. } = e {
                    let name = serde_json::to_value(reason)
                        .ok()
                        .and_then(|v| v.as_str().map(str::to_owned))
                        .unwrap_or_else(|| format!("{reason:?}"));
                    *replan_reasons.entry(name).or_insert(0) += 1;
                }
            }
            Ok(TrialResult {
                object: subject.spec.name.clone(),
                map: map.name.clone(),
                trial: ti,
                variant,
                start: p.start.to_array(),
                goal: p.goal.to_array(),
                success: out.report.success,
                replans: out.report.replans,
                pushes: out.report.pushes,
                tracking_pushes: out.report.tracking_pushes,
                rejoins: out.report.rejoins,
                guarded_pushes: out.report.guarded_pushes,
                direct_arrivals: out.report.direct_arrivals,
                collisions: out.collisions,
                first_plan_found,
                first_plan_ms,
                first_plan_nodes,
                plan_times_ms,
                final_dist_m: out.report.final_dist_m,
                final_yaw_rad: out.report.final_yaw_rad,
                failure: out.report.failure.as_ref().map(ToString::to_string),
                sim_secs: out.sim_secs,
                final_object: out.report.final_object,
                replan_reasons,
                world_seed: opts.seed,
            })
        })
        .collect()
}

/// Aggregates over a set of trials.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Trials.
    pub trials: usize,
    /// Fraction that succeeded.
    pub success_rate: f64,
    /// Mean re-plans per trial.
    pub mean_replans: f64,
    /// Median re-plans per trial.
    pub median_replans: f64,
    /// Mean pushes per trial.
    pub mean_pushes: f64,
    /// Total collisions.
    pub collisions: usize,
    /// Total pushes the guard stopped short.
    pub guarded_pushes: usize,
    /// Median planning time over every plan made, milliseconds.
    pub plan_time_ms_p50: f64,
    /// 95th percentile of planning time, milliseconds.
    pub plan_time_ms_p95: f64,
    /// Median nodes of the first plans, over the runs whose first planning found one.
    pub nodes_p50: f64,
    /// Median final distance to the goal, metres.
    pub final_dist_m_p50: f64,
    /// 95th percentile of the final distance, metres.
    pub final_dist_m_p95: f64,
    /// Median final orientation error, radians.
    pub final_yaw_rad_p50: f64,
    /// Failure reasons and their counts (the reason's first words).
    pub failures: BTreeMap<String, usize>,
}

/// The `q` quantile of the finite values of `v`, interpolated between ranks (NaN when
/// none is finite).
pub(crate) fn quantile(mut v: Vec<f64>, q: f64) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let pos = q * (v.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
}

/// The failure's kind: its text up to the first colon.
fn failure_kind(f: &str) -> String {
    f.split(':').next().unwrap_or(f).trim().to_owned()
}

/// Summarises trials.
#[must_use]
pub fn summarize<'a>(results: impl IntoIterator<Item = &'a TrialResult>) -> Summary {
    let rs: Vec<&TrialResult> = results.into_iter().collect();
    let n = rs.len().max(1) as f64;
    let mut failures = BTreeMap::new();
    for r in &rs {
        if let Some(f) = &r.failure {
            *failures.entry(failure_kind(f)).or_insert(0) += 1;
        }
    }
    Summary {
        trials: rs.len(),
        success_rate: rs.iter().filter(|r| r.success).count() as f64 / n,
        mean_replans: rs.iter().map(|r| r.replans as f64).sum::<f64>() / n,
        median_replans: quantile(rs.iter().map(|r| r.replans as f64).collect(), 0.5),
        mean_pushes: rs.iter().map(|r| r.pushes as f64).sum::<f64>() / n,
        collisions: rs.iter().map(|r| r.collisions).sum(),
        guarded_pushes: rs.iter().map(|r| r.guarded_pushes).sum(),
        plan_time_ms_p50: quantile(
            rs.iter()
                .flat_map(|r| r.plan_times_ms.iter().copied())
                .collect(),
            0.5,
        ),
        plan_time_ms_p95: quantile(
            rs.iter()
                .flat_map(|r| r.plan_times_ms.iter().copied())
                .collect(),
            0.95,
        ),
        nodes_p50: quantile(
            rs.iter()
                .filter(|r| r.first_plan_found)
                .map(|r| r.first_plan_nodes as f64)
                .collect(),
            0.5,
        ),
        final_dist_m_p50: quantile(rs.iter().map(|r| r.final_dist_m).collect(), 0.5),
        final_dist_m_p95: quantile(rs.iter().map(|r| r.final_dist_m).collect(), 0.95),
        final_yaw_rad_p50: quantile(rs.iter().map(|r| r.final_yaw_rad).collect(), 0.5),
        failures,
    }
}

/// The benchmark report: the full method overall, by object and by map, and each variant.
/// (When the full method was not among the variants run, the headline figures are those
/// of the variant run that comes first in [`Variant::ALL`], named in `variant`.)
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The configuration of the headline figures (all the "full method" fields below):
    /// `full`, or without it the variant run that comes first in [`Variant::ALL`].
    pub variant: Variant,
    /// Trials of the full method.
    pub trials: usize,
    /// Success rate of the full method.
    pub success_rate: f64,
    /// Mean re-plans of the full method.
    pub mean_replans: f64,
    /// Collisions of the full method.
    pub collisions: usize,
    /// Median plan time of the full method, milliseconds.
    pub plan_time_ms_p50: f64,
    /// 95th percentile plan time of the full method, milliseconds.
    pub plan_time_ms_p95: f64,
    /// The full method's summary.
    pub overall: Summary,
    /// The full method by object.
    pub by_object: BTreeMap<String, Summary>,
    /// The full method by map.
    pub by_map: BTreeMap<String, Summary>,
    /// The full method by object and map (`object/map`).
    pub by_object_map: BTreeMap<String, Summary>,
    /// Every variant over all trials (ablations).
    pub by_variant: BTreeMap<String, Summary>,
}

/// Builds the report from all trials.
#[must_use]
pub fn report(results: &[TrialResult]) -> Report {
    let headline = if results.iter().any(|r| r.variant == Variant::Full) {
        Variant::Full
    } else {
        results
            .iter()
            .map(|r| r.variant)
            .min()
            .unwrap_or(Variant::Full)
    };
    let full: Vec<&TrialResult> = results.iter().filter(|r| r.variant == headline).collect();
    let group = |key: &dyn Fn(&TrialResult) -> String, rs: &[&TrialResult]| {
        let mut m: BTreeMap<String, Vec<&TrialResult>> = BTreeMap::new();
        for r in rs {
            m.entry(key(r)).or_default().push(r);
        }
        m.into_iter()
            .map(|(k, v)| (k, summarize(v)))
            .collect::<BTreeMap<_, _>>()
    };
    let all: Vec<&TrialResult> = results.iter().collect();
    let overall = summarize(full.iter().copied());
    Report {
        variant: headline,
        trials: overall.trials,
        success_rate: overall.success_rate,
        mean_replans: overall.mean_replans,
        collisions: overall.collisions,
        plan_time_ms_p50: overall.plan_time_ms_p50,
        plan_time_ms_p95: overall.plan_time_ms_p95,
        by_object: group(&|r| r.object.clone(), &full),
        by_map: group(&|r| r.map.clone(), &full),
        by_object_map: group(&|r| format!("{}/{}", r.object, r.map), &full),
        by_variant: group(&|r| r.variant.name().to_owned(), &all),
        overall,
    }
}

/// The report as Markdown tables.
#[must_use]
pub fn markdown(rep: &Report) -> String {
    let mut s = String::new();
    let header = "| | trials | success | mean re-plans | median re-plans | pushes/run | collisions | plan ms p50 | plan ms p95 | nodes p50 | final dist p50 / p95 (m) | final yaw p50 (deg) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    let row = |s: &mut String, name: &str, x: &Summary| {
        let _ = writeln!(
            s,
            "| {name} | {} | {:.1}% | {:.2} | {:.1} | {:.1} | {} | {:.2} | {:.1} | {:.0} | {:.3} / {:.3} | {:.1} |",
            x.trials,
            100.0 * x.success_rate,
            x.mean_replans,
            x.median_replans,
            x.mean_pushes,
            x.collisions,
            x.plan_time_ms_p50,
            x.plan_time_ms_p95,
            x.nodes_p50,
            x.final_dist_m_p50,
            x.final_dist_m_p95,
            x.final_yaw_rad_p50.to_degrees()
        );
    };
    let name = if rep.variant == Variant::Full {
        "Full method".to_owned()
    } else {
        format!("Variant `{}`", rep.variant.name())
    };
    let _ = write!(s, "### {name}, by object\n\n");
    s.push_str(header);
    for (k, v) in &rep.by_object {
        row(&mut s, k, v);
    }
    row(&mut s, "**all**", &rep.overall);
    let _ = write!(s, "\n### {name}, by map\n\n");
    s.push_str(header);
    for (k, v) in &rep.by_map {
        row(&mut s, k, v);
    }
    s.push_str("\n### Ablations (all objects and maps)\n\n");
    s.push_str(header);
    for (k, v) in &rep.by_variant {
        row(&mut s, k, v);
    }
    let _ = write!(s, "\n### Failure reasons ({})\n\n", rep.variant.name());
    if rep.overall.failures.is_empty() {
        s.push_str("none\n");
    }
    for (k, v) in &rep.overall.failures {
        let _ = writeln!(s, "- {k}: {v}");
    }
    s
}

/// A REAL field of an OMPL benchmark log: empty, which its parser stores as NULL, when
/// there is no value (a trial that did not start has no planning time; `NaN` would be
/// stored as text), and 0 written for -0 (an empty sum), not "-0.000000".
fn ompl_real(x: f64) -> String {
    if x.is_finite() {
        format!("{:.6}", x + 0.0)
    } else {
        String::new()
    }
}

/// Per-run results in OMPL's benchmark log format (the optional version and CPU-info
/// lines left out, so that old and new versions of the parser read it) (the one `ompl_benchmark_statistics.py`
/// turns into a Planner Arena database): one experiment per object and map, one "planner"
/// per variant, one run per trial.
#[must_use]
pub fn ompl_logs(
    results: &[TrialResult],
    seed: u64,
    host: &str,
    date: &str,
) -> BTreeMap<String, String> {
    let mut by_exp: BTreeMap<(String, String), BTreeMap<Variant, Vec<&TrialResult>>> =
        BTreeMap::new();
    for r in results {
        by_exp
            .entry((r.object.clone(), r.map.clone()))
            .or_default()
            .entry(r.variant)
            .or_default()
            .push(r);
    }
    let mut out = BTreeMap::new();
    for ((object, map), variants) in by_exp {
        let runs = variants.values().map(Vec::len).max().unwrap_or(0);
        let total: f64 = variants
            .values()
            .flatten()
            .map(|r| r.plan_times_ms.iter().sum::<f64>() / 1e3)
            .sum();
        let mut s = String::new();
        let _ = writeln!(s, "Experiment exp-rrt_{object}_{map}");
        let _ = writeln!(s, "Running on {host}");
        let _ = writeln!(s, "Starting at {date}");
        let _ = writeln!(
            s,
            "<<<|\nExp-RRT push planning of the {object} in the {map} map, executed in exp-sim with re-planning\n|>>>"
        );
        let _ = writeln!(s, "{seed} is the random seed");
        let _ = writeln!(s, "0 seconds per run");
        let _ = writeln!(s, "0 MB per run");
        let _ = writeln!(s, "{runs} runs per planner");
        let _ = writeln!(s, "{} seconds spent to collect the data", ompl_real(total));
        let _ = writeln!(s, "0 enum types");
        let _ = writeln!(s, "{} planners", variants.len());
        for (variant, rs) in variants {
            let _ = writeln!(s, "exp-rrt_{}", variant.name());
            let _ = writeln!(s, "0 common properties");
            let props = [
                "collisions INTEGER",
                "final distance REAL",
                "graph states INTEGER",
                "plan time total REAL",
                "pushes INTEGER",
                "replans INTEGER",
                "solved BOOLEAN",
                "success BOOLEAN",
                "time REAL",
            ];
            let _ = writeln!(s, "{} properties for each run", props.len());
            for p in props {
                let _ = writeln!(s, "{p}");
            }
            let _ = writeln!(s, "{} runs", rs.len());
            for r in rs {
                let _ = writeln!(
                    s,
                    "{}; {}; {}; {}; {}; {}; {}; {}; {}; ",
                    r.collisions,
                    ompl_real(r.final_dist_m),
                    r.first_plan_nodes,
                    ompl_real(r.plan_times_ms.iter().sum::<f64>() / 1e3),
                    r.pushes,
                    r.replans,
                    u8::from(r.first_plan_found),
                    u8::from(r.success),
                    ompl_real(r.first_plan_ms / 1e3),
                );
            }
            s.push_str(".\n");
        }
        out.insert(format!("{object}_{map}.log"), s);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn planned(ms: f64) -> Event {
        Event::Planned {
            time_secs: 0.0,
            object: [0.0; 3],
            steps: 3,
            plan_time_ms: ms,
            rejoined: false,
        }
    }

    fn failed(ms: f64) -> Event {
        Event::PlanFailed {
            time_secs: 0.0,
            object: [0.0; 3],
            plan_time_ms: ms,
            reason: "the tree cannot grow".to_owned(),
        }
    }

    /// A plan found only after an escape push that followed a failed first planning is no
    /// first plan: its nodes are not the first plan's, and the failed planning's time is
    /// the first planning's time.
    #[test]
    fn the_first_planning_is_the_one_from_the_start_found_or_not() {
        let replan = Event::Replan {
            time_secs: 1.0,
            reason: exp_behave::execute::ReplanReason::Escaped,
            object: [0.0; 3],
        };
        let report = |events: Vec<Event>| {
            let plan = exp_rrt::Plan {
                steps: Vec::new(),
                stats: exp_rrt::PlanStats {
                    nodes: 42,
                    ..exp_rrt::PlanStats::default()
                },
            };
            let plans = if events.iter().any(|e| matches!(e, Event::Planned { .. })) {
                vec![plan]
            } else {
                Vec::new()
            };
            exp_behave::execute::ExecutionReport {
                events,
                plans,
                ..exp_behave::execute::ExecutionReport::default()
            }
        };
        let never = first_planning(&report(Vec::new()));
        assert!(!never.0 && never.1.is_nan() && never.2 == 0, "{never:?}");
        assert_eq!(
            first_planning(&report(vec![planned(4.0), failed(9.0)])),
            (true, 4.0, 42)
        );
        assert_eq!(
            first_planning(&report(vec![failed(9.0), replan, planned(4.0)])),
            (false, 9.0, 0)
        );
    }

    /// A trial without a planning time (it did not start) and without plans writes an
    /// empty `time` (NULL for OMPL's parser), not `NaN`, and a total of 0, not -0.
    #[test]
    fn an_ompl_log_writes_no_nan_and_no_negative_zero() {
        let footprint = exp_core::Footprint::circle(0.3).unwrap();
        let subject = Subject {
            spec: ObjectSpec::resolve("chair").unwrap(),
            library: Library::new("chair", footprint.clone(), footprint),
        };
        let hall =
            Map::from_toml_str("name = \"hall\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [10.0, 6.0]\n")
                .unwrap();
        let problem = Problem {
            start: exp_core::Se2::new(1.0, 2.0, 0.0).unwrap(),
            goal: exp_core::Se2::new(9.0, 2.0, 0.0).unwrap(),
        };
        let e = crate::Error::WrongObject {
            library: "stool".to_owned(),
            object: "chair".to_owned(),
        };
        let r = TrialResult::not_started(&subject, &hall, 0, Variant::Full, &problem, &e, 7);
        assert!(
            r.first_plan_ms.is_nan() && r.plan_times_ms.is_empty(),
            "{r:?}"
        );
        let logs = ompl_logs(&[r], 1, "host", "2026-12-18 00:00:00");
        let log = &logs["chair_hall.log"];
        assert!(!log.contains("NaN") && !log.contains("-0.0"), "{log}");
        let row = log
            .lines()
            .find(|l| l.starts_with("0; "))
            .expect("the run's row");
        assert_eq!(row, "0; 8.000000; 0; 0.000000; 0; 0; 0; 0; ; ", "{log}");
    }
}
