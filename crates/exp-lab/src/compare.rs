//! Comparing two benchmark runs trial by trial (`exp bench compare`).
//!
//! The benchmark is deterministic per seed, and every trial is keyed by its object, map
//! and trial index (see [`crate::eval::world_seed`]), so two configurations run on the
//! same seed solve the same problems in the same worlds. Success rates alone hide how
//! much moved: on 240 pairs, nearby configurations move success by a few runs either way
//! while outcomes turn both ways underneath. [`compare`] pairs the trials and counts the
//! runs won, lost and changed, and the runs with contacts gained and gone.
//!
//! Where a change is meant to leave every run as it was and only be faster, the runs that
//! did not change make the same plans in the same order, and their times pair up plan by
//! plan ([`PlanTimeRatio`]). On a shared machine the ratio's median, measured with both
//! builds run at the same time, is steadier than the two runs' medians measured apart.
//!
//! A run's first plan is the one its first planning found from the start since d7b2bcc;
//! before, a plan found after escape pushes that followed a failed first planning counted
//! too. Comparing a results.json written before that commit with one written after lists
//! such runs as changed (their `first_plan_found` and `first_plan_nodes` differ) though
//! they went push for push the same (2 of the benchmark's 240 runs on seed 1). Files
//! record their version as `results_format` ([`crate::eval::RESULTS_FORMAT`]; files without
//! it read as 1), and `exp bench compare` warns when two files' versions differ.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::eval::{Summary, TrialResult, Variant, quantile, summarize};

/// A trial's key: object, map, trial index.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct TrialKey {
    /// Object name.
    pub object: String,
    /// Map name.
    pub map: String,
    /// Trial index within the map.
    pub trial: usize,
}

impl TrialKey {
    fn of(r: &TrialResult) -> Self {
        Self {
            object: r.object.clone(),
            map: r.map.clone(),
            trial: r.trial,
        }
    }
}

impl std::fmt::Display for TrialKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} in {}, trial {}", self.object, self.map, self.trial)
    }
}

/// Two runs' trials, paired.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The configuration compared on the base side.
    pub base_variant: Variant,
    /// The configuration compared on the new side.
    pub new_variant: Variant,
    /// Trials found on both sides (the summaries and counts below are over these).
    pub paired: usize,
    /// Trials of the base's configuration with no partner in the new run.
    pub only_in_base: Vec<TrialKey>,
    /// Trials of the new run's configuration with no partner in the base.
    pub only_in_new: Vec<TrialKey>,
    /// The base over the paired trials.
    pub base: Summary,
    /// The new run over the paired trials.
    pub new: Summary,
    /// Trials that succeed in the new run and not in the base.
    pub won: Vec<TrialKey>,
    /// Trials that succeed in the base and not in the new run.
    pub lost: Vec<TrialKey>,
    /// Trials whose runs differ in anything but time: success, pushes (tracking and
    /// guarded ones too), re-plans and their reasons, plans made, the first plan's nodes
    /// (or its absence), contacts, the failure, or the object's final pose.
    pub changed: Vec<TrialKey>,
    /// Trials with contacts in the new run and none in the base.
    pub collided: Vec<TrialKey>,
    /// Trials with contacts in the base and none in the new run.
    pub collision_free: Vec<TrialKey>,
    /// The new run's plan times over the base's, plan by plan, over the runs that did not
    /// change (`None` when they made no plan with a time on both sides).
    pub plan_time_ratio: Option<PlanTimeRatio>,
}

/// Each plan's time in the new run over the same plan's in the base, over the runs that
/// did not change (the same plans, in the same order): quantiles interpolated as the
/// summaries' are. Plans timed at 0 or not finite on either side are left out.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlanTimeRatio {
    /// Plans paired.
    pub plans: usize,
    /// The unchanged runs they come from.
    pub runs: usize,
    /// 10th percentile of the ratios.
    pub p10: f64,
    /// Median ratio.
    pub p50: f64,
    /// 90th percentile of the ratios.
    pub p90: f64,
}

impl PlanTimeRatio {
    /// The ratios over the pairs of runs `pairs` (base, new), which made the same plans.
    fn of<'a>(pairs: impl Iterator<Item = (&'a TrialResult, &'a TrialResult)>) -> Option<Self> {
        let mut runs = 0;
        let mut ratios = Vec::new();
        for (b, n) in pairs {
            runs += 1;
            ratios.extend(
                b.plan_times_ms
                    .iter()
                    .zip(&n.plan_times_ms)
                    .filter(|(b, n)| **b > 0.0 && b.is_finite() && n.is_finite())
                    .map(|(b, n)| n / b),
            );
        }
        (!ratios.is_empty()).then(|| Self {
            plans: ratios.len(),
            runs,
            p10: quantile(ratios.clone(), 0.1),
            p50: quantile(ratios.clone(), 0.5),
            p90: quantile(ratios, 0.9),
        })
    }
}

/// The trials of `variant` in `runs` by key.
fn index<'a>(
    runs: &'a [TrialResult],
    variant: Variant,
    side: &str,
) -> Result<BTreeMap<TrialKey, &'a TrialResult>> {
    let mut m = BTreeMap::new();
    for r in runs.iter().filter(|r| r.variant == variant) {
        if m.insert(TrialKey::of(r), r).is_some() {
            return Err(Error::Results {
                reason: format!(
                    "the {side} run holds {} twice for `{}`",
                    TrialKey::of(r),
                    variant.name()
                ),
            });
        }
    }
    Ok(m)
}

/// Whether two runs of one trial differ in their outcome (not in their times). Not by
/// `direct_arrivals`: results written before it was counted read 0 there.
fn differs(a: &TrialResult, b: &TrialResult) -> bool {
    a.success != b.success
        || a.pushes != b.pushes
        || a.tracking_pushes != b.tracking_pushes
        || a.rejoins != b.rejoins
        || a.guarded_pushes != b.guarded_pushes
        || a.replans != b.replans
        || a.replan_reasons != b.replan_reasons
        || a.plan_times_ms.len() != b.plan_times_ms.len()
        || a.first_plan_found != b.first_plan_found
        || a.first_plan_nodes != b.first_plan_nodes
        || a.collisions != b.collisions
        || a.failure != b.failure
        || a.final_object != b.final_object
}

/// Pairs the trials of `base_variant` in `base` with those of `new_variant` in `new` by
/// object, map and trial index, and counts what changed.
///
/// # Errors
///
/// [`Error::Results`] when a paired trial's problem differs between the two (its start,
/// goal or world seed: the runs used other seeds or another draw of problems, and
/// comparing them trial by trial means nothing), when a side holds the same trial twice,
/// or when no trial pairs up.
pub fn compare(
    base: &[TrialResult],
    base_variant: Variant,
    new: &[TrialResult],
    new_variant: Variant,
) -> Result<Comparison> {
    let b = index(base, base_variant, "base")?;
    let n = index(new, new_variant, "new")?;
    let mut pairs = Vec::new();
    for (k, rb) in &b {
        let Some(rn) = n.get(k) else { continue };
        if rb.start != rn.start || rb.goal != rn.goal || rb.world_seed != rn.world_seed {
            return Err(Error::Results {
                reason: format!(
                    "{k} is not the same problem in the two runs (its start, goal or world \
                     seed differs): were they run with the same --seed and the same maps?"
                ),
            });
        }
        pairs.push((k, *rb, *rn));
    }
    if pairs.is_empty() {
        return Err(Error::Results {
            reason: format!(
                "no trial of `{}` in the base pairs with one of `{}` in the new run ({} and {} \
                 trials)",
                base_variant.name(),
                new_variant.name(),
                b.len(),
                n.len()
            ),
        });
    }
    let keys = |f: &dyn Fn(&TrialResult, &TrialResult) -> bool| -> Vec<TrialKey> {
        pairs
            .iter()
            .filter(|(_, rb, rn)| f(rb, rn))
            .map(|(k, _, _)| (*k).clone())
            .collect()
    };
    Ok(Comparison {
        base_variant,
        new_variant,
        paired: pairs.len(),
        only_in_base: b.keys().filter(|k| !n.contains_key(*k)).cloned().collect(),
        only_in_new: n.keys().filter(|k| !b.contains_key(*k)).cloned().collect(),
        base: summarize(pairs.iter().map(|(_, rb, _)| *rb)),
        new: summarize(pairs.iter().map(|(_, _, rn)| *rn)),
        won: keys(&|rb, rn| rn.success && !rb.success),
        lost: keys(&|rb, rn| rb.success && !rn.success),
        changed: keys(&differs),
        collided: keys(&|rb, rn| rn.collisions > 0 && rb.collisions == 0),
        collision_free: keys(&|rb, rn| rb.collisions > 0 && rn.collisions == 0),
        plan_time_ratio: PlanTimeRatio::of(
            pairs
                .iter()
                .filter(|(_, rb, rn)| !differs(rb, rn))
                .map(|(_, rb, rn)| (*rb, *rn)),
        ),
    })
}

/// A benchmark run's `results.json` as [`load_results`] reads it.
#[derive(Debug, Clone, PartialEq)]
pub struct ResultsFile {
    /// The file's `results_format` ([`crate::eval::RESULTS_FORMAT`] for a file this version
    /// writes; 1 for one written before the key was).
    pub format: u32,
    /// The objects the run was given, in its order (`objects`), where recorded.
    pub objects: Option<Vec<String>>,
    /// The maps it took, in its order (`maps`), where recorded.
    pub maps: Option<Vec<String>>,
    /// Its trials (`runs`), those of configurations this build does not know left out.
    pub runs: Vec<TrialResult>,
}

/// The trials of a benchmark run's `results.json` (its `runs`), from the file or from the
/// directory holding it: [`load_results`]'s `runs`.
///
/// # Errors
///
/// As [`load_results`].
pub fn load_runs(path: &Path) -> Result<Vec<TrialResult>> {
    Ok(load_results(path)?.runs)
}

/// A benchmark run's `results.json`, from the file or from the directory holding it. Runs
/// of a configuration this build does not know (a file written by another version, with
/// variants since added or renamed) are left out, with a warning.
///
/// # Errors
///
/// [`Error::Results`] when the file cannot be read or holds no `runs` of the benchmark's
/// shape (a file from a version whose runs lack a field this one has is refused too).
pub fn load_results(path: &Path) -> Result<ResultsFile> {
    #[derive(Deserialize)]
    struct File {
        #[serde(default = "first_format")]
        results_format: u32,
        #[serde(default)]
        objects: Option<Vec<String>>,
        #[serde(default)]
        maps: Option<Vec<String>>,
        runs: Vec<serde_json::Value>,
    }
    fn first_format() -> u32 {
        1
    }
    let file = if path.is_dir() {
        path.join("results.json")
    } else {
        path.to_owned()
    };
    let text = std::fs::read_to_string(&file).map_err(|e| Error::Results {
        reason: format!("cannot read {}: {e}", file.display()),
    })?;
    let results: File = serde_json::from_str(&text).map_err(|e| Error::Results {
        reason: format!(
            "{} is not an `exp bench eval` results.json: {e}",
            file.display()
        ),
    })?;
    let known = |run: &serde_json::Value| {
        run.get("variant")
            .and_then(serde_json::Value::as_str)
            .is_none_or(|name| Variant::ALL.iter().any(|v| v.name() == name))
    };
    let all = results.runs.len();
    let runs: Vec<TrialResult> = results
        .runs
        .into_iter()
        .filter(known)
        .map(serde_json::from_value)
        .collect::<std::result::Result<_, _>>()
        .map_err(|e| Error::Results {
            reason: format!(
                "{} is not an `exp bench eval` results.json of this version: {e}",
                file.display()
            ),
        })?;
    if runs.len() < all {
        tracing::warn!(
            file = %file.display(),
            left_out = all - runs.len(),
            "runs of configurations this build does not know are left out"
        );
    }
    Ok(ResultsFile {
        format: results.results_format,
        objects: results.objects,
        maps: results.maps,
        runs,
    })
}

/// The comparison as Markdown: both sides' figures over the paired trials, then the runs
/// that turned.
#[must_use]
pub fn markdown(c: &Comparison) -> String {
    let mut s = String::new();
    let pct = |x: f64| format!("{:.1}%", 100.0 * x);
    let _ = writeln!(
        s,
        "{} trials paired ({} only in the base, {} only in the new run)\n",
        c.paired,
        c.only_in_base.len(),
        c.only_in_new.len()
    );
    s.push_str("| | configuration | success | collisions | mean re-plans | pushes/run | guarded pushes | plan ms p50 | plan ms p95 |\n|---|---|---|---|---|---|---|---|---|\n");
    for (side, v, x) in [
        ("base", c.base_variant, &c.base),
        ("new", c.new_variant, &c.new),
    ] {
        let _ = writeln!(
            s,
            "| {side} | {} | {} | {} | {:.2} | {:.1} | {} | {:.2} | {:.1} |",
            v.name(),
            pct(x.success_rate),
            x.collisions,
            x.mean_replans,
            x.mean_pushes,
            x.guarded_pushes,
            x.plan_time_ms_p50,
            x.plan_time_ms_p95
        );
    }
    let _ = writeln!(
        s,
        "\nwon {}, lost {}, changed {} of {}; runs with contacts: {} new, {} gone",
        c.won.len(),
        c.lost.len(),
        c.changed.len(),
        c.paired,
        c.collided.len(),
        c.collision_free.len()
    );
    if let Some(r) = &c.plan_time_ratio {
        let _ = writeln!(
            s,
            "plan by plan ({} plans of the {} runs that did not change): new time / base time \
             p10 {:.3}, median {:.3}, p90 {:.3}",
            r.plans, r.runs, r.p10, r.p50, r.p90
        );
    }
    for (title, keys) in [
        ("won", &c.won),
        ("lost", &c.lost),
        ("contacts, new", &c.collided),
        ("contacts, gone", &c.collision_free),
    ] {
        if !keys.is_empty() {
            let _ = writeln!(s, "\n{title}:");
            for k in keys {
                let _ = writeln!(s, "- {k}");
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// A trial of `variant` with the outcome drawn from `bits`.
    fn trial(variant: Variant, object: &str, trial: usize, bits: u64) -> TrialResult {
        TrialResult {
            object: object.to_owned(),
            map: "hall".to_owned(),
            trial,
            variant,
            start: [1.0, 2.0, 0.0],
            goal: [9.0, 2.0, 0.0],
            success: bits & 1 == 1,
            replans: usize::try_from(bits >> 1 & 7).unwrap(),
            pushes: 40 + usize::try_from(bits >> 4 & 3).unwrap(),
            tracking_pushes: 0,
            rejoins: 0,
            guarded_pushes: 0,
            direct_arrivals: 0,
            collisions: usize::try_from(bits >> 6 & 1).unwrap(),
            first_plan_found: true,
            first_plan_ms: 10.0,
            plan_times_ms: vec![10.0, 20.0],
            first_plan_nodes: 100,
            final_dist_m: 0.1,
            final_yaw_rad: 0.1,
            failure: None,
            sim_secs: 100.0,
            final_object: [9.0, 2.0, 0.0],
            replan_reasons: BTreeMap::new(),
            world_seed: 7 + trial as u64,
        }
    }

    /// Two runs of 56 trials each, outcomes drawn from `seed`: trials 0-27 of each object
    /// in the first, 2-29 in the second.
    fn runs(seed: u64) -> (Vec<TrialResult>, Vec<TrialResult>) {
        let mut x = seed;
        let mut next = || {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            x >> 33
        };
        let mut a = Vec::new();
        let mut b = Vec::new();
        for object in ["chair", "stool"] {
            for t in 0..30 {
                if t < 28 {
                    a.push(trial(Variant::Full, object, t, next()));
                }
                if t > 1 {
                    b.push(trial(Variant::NoEscape, object, t, next()));
                }
            }
        }
        (a, b)
    }

    #[test]
    fn a_run_against_itself_changes_nothing() {
        let (a, _) = runs(1);
        let c = compare(&a, Variant::Full, &a, Variant::Full).unwrap();
        assert_eq!(c.paired, a.len());
        assert!(c.won.is_empty() && c.lost.is_empty() && c.changed.is_empty());
        assert!(c.collided.is_empty() && c.collision_free.is_empty());
        assert_eq!(c.base, c.new);
        let r = c.plan_time_ratio.unwrap();
        assert_eq!((r.plans, r.runs), (2 * a.len(), a.len()));
        assert_eq!((r.p10, r.p50, r.p90), (1.0, 1.0, 1.0));
    }

    /// The plan-by-plan ratio pairs the plans of the runs that did not change, and only
    /// those: a build twice as fast on the even-numbered runs' plans (56 of the 110 left)
    /// and as fast on the rest has a median of 0.5, and a changed run's plans, however
    /// slow, count for nothing.
    #[test]
    fn plan_times_pair_up_over_the_runs_that_did_not_change() {
        let (a, _) = runs(4);
        let mut b = a.clone();
        for (i, r) in b.iter_mut().enumerate() {
            if i % 2 == 0 {
                r.plan_times_ms = r.plan_times_ms.iter().map(|t| t / 2.0).collect();
            }
        }
        // One run changed (a re-plan more), with plans a thousand times slower.
        b[1].replans += 1;
        b[1].plan_times_ms = vec![1e4, 2e4];
        let c = compare(&a, Variant::Full, &b, Variant::Full).unwrap();
        assert_eq!(c.changed.len(), 1);
        let r = c.plan_time_ratio.unwrap();
        assert_eq!((r.plans, r.runs), (2 * (a.len() - 1), a.len() - 1));
        assert_eq!((r.p10, r.p50, r.p90), (0.5, 0.5, 1.0));
        assert!(markdown(&c).contains("plan by plan (110 plans of the 55 runs"));
        // A run whose plans carry no time on the base side pairs no plan.
        let mut z = a.clone();
        for r in &mut z {
            r.plan_times_ms = vec![0.0, 0.0];
        }
        let c = compare(&z, Variant::Full, &a, Variant::Full).unwrap();
        assert!(c.plan_time_ratio.is_none());
    }

    #[test]
    fn swapping_the_sides_swaps_won_and_lost_and_the_counts_add_up() {
        for seed in 0..50 {
            let (a, b) = runs(seed);
            let ab = compare(&a, Variant::Full, &b, Variant::NoEscape).unwrap();
            let ba = compare(&b, Variant::NoEscape, &a, Variant::Full).unwrap();
            assert_eq!((&ab.won, &ab.lost), (&ba.lost, &ba.won));
            assert_eq!(
                (&ab.collided, &ab.collision_free),
                (&ba.collision_free, &ba.collided)
            );
            assert_eq!(ab.changed, ba.changed);
            assert_eq!(
                (&ab.only_in_base, &ab.only_in_new),
                (&ba.only_in_new, &ba.only_in_base)
            );
            // Trials 0-1 are only in the base, 28-29 only in the new run, for each object.
            assert_eq!(
                (ab.paired, ab.only_in_base.len(), ab.only_in_new.len()),
                (52, 4, 4)
            );
            // Over the paired trials, the successes gained are the runs won less those
            // lost; every run that turned has changed.
            let gained = (ab.new.success_rate - ab.base.success_rate) * ab.paired as f64;
            let turned = ab.won.len() as f64 - ab.lost.len() as f64;
            assert!(
                (gained - turned).abs() < 1e-9,
                "seed {seed}: {gained} {turned}"
            );
            let turned = ab.won.iter().chain(&ab.lost);
            for k in turned.chain(&ab.collided).chain(&ab.collision_free) {
                assert!(ab.changed.contains(k), "seed {seed}: {k}");
            }
        }
    }

    #[test]
    fn another_problem_or_a_trial_twice_is_refused() {
        let (a, _) = runs(3);
        let mut other = a.clone();
        other[5].world_seed += 1;
        let e = compare(&a, Variant::Full, &other, Variant::Full).unwrap_err();
        assert!(e.to_string().contains("not the same problem"), "{e}");
        for moved in [0, 1] {
            let mut other = a.clone();
            if moved == 0 {
                other[7].start[0] += 0.5;
            } else {
                other[7].goal[2] += 0.1;
            }
            let e = compare(&a, Variant::Full, &other, Variant::Full).unwrap_err();
            assert!(e.to_string().contains("not the same problem"), "{e}");
        }
        let mut twice = a.clone();
        twice.push(a[0].clone());
        let e = compare(&twice, Variant::Full, &a, Variant::Full).unwrap_err();
        assert!(e.to_string().contains("twice"), "{e}");
        let e = compare(&a, Variant::NoGuard, &a, Variant::Full).unwrap_err();
        assert!(e.to_string().contains("no trial"), "{e}");
    }

    #[test]
    fn results_read_back_as_written_nan_included() {
        let (mut a, _) = runs(4);
        a[0].first_plan_ms = f64::NAN;
        let dir = tempfile::tempdir().unwrap();
        let json = serde_json::json!({ "trials": a.len(), "runs": a });
        std::fs::write(dir.path().join("results.json"), json.to_string()).unwrap();
        let back = load_runs(dir.path()).unwrap();
        assert!(back[0].first_plan_ms.is_nan());
        assert_eq!(back[1..], a[1..]);
        let mut unknown = serde_json::to_value(&a[0]).unwrap();
        unknown["variant"] = "from-a-later-version".into();
        let json = serde_json::json!({ "runs": [unknown, a[1]] });
        std::fs::write(dir.path().join("results.json"), json.to_string()).unwrap();
        assert_eq!(load_runs(dir.path()).unwrap(), vec![a[1].clone()]);
        let file = load_results(dir.path()).unwrap();
        assert_eq!((file.format, file.objects, file.maps), (1, None, None));
        let json = serde_json::json!({
            "results_format": crate::eval::RESULTS_FORMAT,
            "objects": ["stool", "chair"],
            "maps": ["hall"],
            "runs": [a[1]],
        });
        std::fs::write(dir.path().join("results.json"), json.to_string()).unwrap();
        let file = load_results(dir.path()).unwrap();
        assert_eq!(file.format, crate::eval::RESULTS_FORMAT);
        assert_eq!(file.objects.unwrap(), ["stool", "chair"]);
        assert_eq!(file.maps.unwrap(), ["hall"]);
        assert_eq!(file.runs, vec![a[1].clone()]);
        std::fs::write(dir.path().join("results.json"), "{\"runs\": 3}").unwrap();
        let e = load_runs(dir.path()).unwrap_err();
        assert!(
            e.to_string()
                .contains("is not an `exp bench eval` results.json"),
            "{e}"
        );
    }
}
