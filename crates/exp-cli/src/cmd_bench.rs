//! `exp bench eval`: the evaluation benchmark over objects, maps and ablations.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context as _;
use clap::{Args, Subcommand};
use exp_behave::explore::{ExploreConfig, planned_runs};
use exp_core::Map;
use exp_lab::eval::{EvalConfig, Subject, Variant};
use exp_sim::{ObjectSpec, SimConfig};

use crate::args::parse_variant;
use crate::progress;

/// Benchmarks.
#[derive(Debug, Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    command: BenchCommand,
}

#[derive(Debug, Subcommand)]
enum BenchCommand {
    /// The paper's evaluation: learn each object, then plan and execute start/goal pairs on
    /// every map with re-planning, with ablations; write JSON, Markdown, PNG plots and OMPL
    /// benchmark logs.
    ///
    /// Example (the full benchmark, 240 runs, about 3 minutes on 2 cores):
    /// `exp bench eval --trials 10 --jobs 2 --variants full --out bench-out`; the
    /// ablations, every configuration on the first 3 pairs of each object and map (about
    /// 16 minutes): `exp bench eval --trials 3 --jobs 2 --out ablations`
    Eval(EvalArgs),
    /// Compare two `bench eval` runs trial by trial: both sides' figures over the trials
    /// they share, and the runs won, lost and changed (the runs must share the seed, so
    /// that each trial is the same problem in the same world); over the runs that did not
    /// change, each plan's time against the same plan's in the base (its p10, median and
    /// p90: how much faster a build that plans the same is, best measured with the two
    /// runs made side by side).
    ///
    /// Example: `exp bench compare before/ after/`, or two configurations of one run:
    /// `exp bench compare out/ out/ --base-variant full --variant no-escape`
    Compare(CompareArgs),
    /// Redraw a `bench eval` run's plots and results.md from its results.json (after a
    /// change to the charts, or for a results.json copied without them). The figures are
    /// recomputed from the runs, as `bench eval` computes them.
    ///
    /// Example: `exp bench plot bench-out/` (writes beside it), or `--out pictures/`
    Plot(PlotArgs),
}

#[derive(Debug, Args)]
struct PlotArgs {
    /// The run: its results.json, or the `--out` directory holding it.
    results: PathBuf,
    /// Where to write the plots and results.md (default: the results' directory).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct CompareArgs {
    /// The base run: its results.json, or the `--out` directory holding it.
    base: PathBuf,
    /// The run compared with it.
    new: PathBuf,
    /// The configuration compared in the new run.
    #[arg(long, default_value = "full")]
    variant: String,
    /// The configuration compared in the base run (default: `--variant`).
    #[arg(long)]
    base_variant: Option<String>,
    /// Print the comparison as JSON on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
struct EvalArgs {
    /// Objects, comma-separated (built-in names or object files).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "chair,tray-cart,shopping-cart,stool"
    )]
    objects: Vec<String>,
    /// Directory of map files (`*.toml`), taken in name order.
    #[arg(long, default_value = "fixtures/maps")]
    maps: PathBuf,
    /// Start/goal pairs per object and map.
    #[arg(long, default_value_t = 10)]
    trials: usize,
    /// Seed of learning, problems and worlds. Each object's library, each map's problems
    /// and each trial's world come from this seed and the object's and map's names, so
    /// fewer `--objects` or a `--maps` directory with fewer maps reruns those trials of the
    /// full run exactly.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Configurations, comma-separated (default: all of them): full, no-sigma, no-replan,
    /// with-variance-filter, no-tracking, no-outcome-floor, no-escape, no-guide, no-guard,
    /// no-lookahead, no-trend, seven-sigma, replan-after-guard, escape-on-after-guard,
    /// escape-repeats-guarded, no-rejoin, escape-unscreened.
    #[arg(long, value_delimiter = ',')]
    variants: Option<Vec<String>>,
    /// Replays per sequence when learning.
    #[arg(long, default_value_t = 10)]
    replays: usize,
    /// Use `DIR/<object>.mcap` libraries instead of learning (missing ones are learned and
    /// saved there). A library is used as found: one learned with another seed, or before
    /// the libraries were keyed by name, gives other results than learning afresh.
    #[arg(long)]
    libraries: Option<PathBuf>,
    /// Print the report as JSON on stdout: at the top level the headline configuration's
    /// figures (`full`, or without it the one run that comes first in `--variants`' list of
    /// names): `trials`,
    /// `success_rate`, `mean_replans`, `collisions`, `plan_time_ms_p50`, `plan_time_ms_p95`,
    /// `overall`, `by_object`, `by_map`, `by_object_map`; every configuration's summary in
    /// `by_variant`.
    #[arg(long)]
    json: bool,
    /// Write results.json, results.md, plots and OMPL logs here.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The current UTC time as `YYYY-MM-DD HH:MM:SS` (for the OMPL log header).
fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Howard Hinnant's civil_from_days.
    let z = i64::try_from(days).unwrap_or(0) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

fn load_maps(dir: &Path) -> anyhow::Result<Vec<Map>> {
    let paths = Map::files_in(dir).context("cannot list the maps")?;
    anyhow::ensure!(!paths.is_empty(), "no *.toml maps in {}", dir.display());
    paths
        .iter()
        .map(|p| Map::load(p).context("cannot load the map"))
        .collect()
}

pub fn run(a: BenchArgs) -> anyhow::Result<()> {
    match a.command {
        BenchCommand::Eval(e) => eval(&e),
        BenchCommand::Compare(c) => compare(&c),
        BenchCommand::Plot(p) => plot(&p),
    }
}

fn plot(a: &PlotArgs) -> anyhow::Result<()> {
    let file = if a.results.is_dir() {
        a.results.join("results.json")
    } else {
        a.results.clone()
    };
    let loaded = exp_lab::compare::load_results(&file)?;
    let results = loaded.runs;
    anyhow::ensure!(!results.is_empty(), "{} holds no runs", file.display());
    // The objects and maps in the order the run took them (its `objects` and `maps`), or,
    // in a file without them, in the order of their first runs.
    let names = |listed: Option<Vec<String>>,
                 of_run: fn(&exp_lab::eval::TrialResult) -> &str|
     -> Vec<String> {
        let mut seen: Vec<String> = Vec::new();
        for r in &results {
            if !seen.iter().any(|n| n == of_run(r)) {
                seen.push(of_run(r).to_owned());
            }
        }
        // The run's own list where it names every object (map) of the runs, as `bench
        // eval` drew them (with any that had no runs); `objects` may name an object by its
        // file, which the runs know by the object's name: then the order of the runs,
        // which `bench eval` keeps object by object and map by map.
        listed
            .filter(|l| seen.iter().all(|n| l.contains(n)))
            .unwrap_or(seen)
    };
    let objects = names(loaded.objects, |r| &r.object);
    let maps = names(loaded.maps, |r| &r.map);
    let report = exp_lab::eval::report(&results);
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| file.parent().unwrap_or(Path::new(".")).to_owned());
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    std::fs::write(out.join("results.md"), exp_lab::eval::markdown(&report))
        .with_context(|| format!("cannot write {}", out.join("results.md").display()))?;
    write_plots(&out, &report, &results, &objects, &maps)?;
    outln!(
        "{} runs of {} configuration(s): results.md and the plots written to {}",
        results.len(),
        report.by_variant.len(),
        out.display()
    );
    Ok(())
}

fn compare(a: &CompareArgs) -> anyhow::Result<()> {
    let new_variant = parse_variant(&a.variant)?;
    let base_variant = a
        .base_variant
        .as_deref()
        .map_or(Ok(new_variant), parse_variant)?;
    let base = exp_lab::compare::load_results(&a.base)?;
    let new = exp_lab::compare::load_results(&a.new)?;
    if base.format != new.format {
        tracing::warn!(
            base = base.format,
            new = new.format,
            "the two results.json were written by versions that record a run's first plan \
             differently (results_format 1 counted a plan found after escape pushes): runs \
             whose first planning found nothing may be listed as changed though they went \
             push for push the same"
        );
    }
    let c = exp_lab::compare::compare(&base.runs, base_variant, &new.runs, new_variant)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&c)?);
    } else {
        print!("{}", exp_lab::compare::markdown(&c));
    }
    Ok(())
}

/// The first name that comes again in `names`.
fn first_repeat<'a>(names: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let mut seen = std::collections::BTreeSet::new();
    names.into_iter().find(|n| !seen.insert(*n))
}

/// The configurations `--variants` names, or every one of [`Variant::ALL`] without it;
/// refuses none, a name given twice, and no trials.
fn eval_variants(a: &EvalArgs) -> anyhow::Result<Vec<Variant>> {
    let variants = match &a.variants {
        None => Variant::ALL.to_vec(),
        Some(names) => names
            .iter()
            .map(|s| parse_variant(s))
            .collect::<anyhow::Result<_>>()?,
    };
    anyhow::ensure!(!variants.is_empty(), "--variants is empty");
    if let Some(v) = first_repeat(variants.iter().map(|v| v.name())) {
        anyhow::bail!("--variants names `{v}` twice: each trial would run twice");
    }
    anyhow::ensure!(
        a.trials >= 1,
        "--trials must be at least 1 (start/goal pairs per object and map)"
    );
    Ok(variants)
}

fn eval(a: &EvalArgs) -> anyhow::Result<()> {
    let variants = eval_variants(a)?;
    let maps = load_maps(&a.maps)?;
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, std::num::NonZero::get));
    anyhow::ensure!(jobs >= 1, "--jobs must be at least 1");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("cannot start worker threads")?;
    let started = Instant::now();
    let sim = SimConfig::default();
    let explore = ExploreConfig {
        replays: a.replays,
        ..ExploreConfig::default()
    };

    let specs = a
        .objects
        .iter()
        .map(|name| ObjectSpec::resolve(name))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(name) = first_repeat(specs.iter().map(|s| s.name.as_str())) {
        anyhow::bail!("--objects names `{name}` twice: each of its trials would run twice");
    }
    let mut subjects = Vec::new();
    for spec in specs {
        let cached = a
            .libraries
            .as_ref()
            .map(|d| d.join(format!("{}.mcap", spec.name)));
        let library = match &cached {
            Some(p) if p.exists() => {
                exp_store::load_library(p).context("cannot read the library")?
            }
            _ => {
                let pb = progress::bar(
                    planned_runs(&explore) as u64,
                    &format!("learn {}", spec.name),
                    a.json,
                );
                let seed = exp_lab::eval::learn_seed(a.seed, &spec.name);
                let (lib, _) = pool.install(|| {
                    exp_lab::learn::learn(&spec, &sim, &explore, seed, &|n| pb.inc(n as u64))
                })?;
                pb.finish_and_clear();
                if let Some(p) = &cached {
                    std::fs::create_dir_all(p.parent().unwrap_or(Path::new("."))).ok();
                    exp_store::save_library(p, &lib)
                        .with_context(|| format!("cannot save {}", p.display()))?;
                }
                lib
            }
        };
        exp_lab::run::check_library(&spec, &library).with_context(|| match &cached {
            Some(p) => format!("cannot use the library {}", p.display()),
            None => "cannot use the learned library".to_owned(),
        })?;
        subjects.push(Subject { spec, library });
    }
    let learn_secs = started.elapsed().as_secs_f64();

    let cfg = EvalConfig {
        trials: a.trials,
        seed: a.seed,
        variants: variants.clone(),
        ..EvalConfig::default()
    };
    let total = subjects.len() * maps.len() * a.trials * variants.len();
    let pb = progress::bar(total as u64, "trials", a.json);
    let results =
        pool.install(|| exp_lab::eval::evaluate(&subjects, &maps, &cfg, &|| pb.inc(1)))?;
    pb.finish_and_clear();
    let eval_secs = started.elapsed().as_secs_f64() - learn_secs;
    let report = exp_lab::eval::report(&results);

    let mut top = serde_json::to_value(&report)?;
    top["results_format"] = exp_lab::eval::RESULTS_FORMAT.into();
    top["seed"] = a.seed.into();
    top["jobs"] = jobs.into();
    top["learn_secs"] = learn_secs.into();
    top["eval_secs"] = eval_secs.into();
    top["objects"] = serde_json::to_value(&a.objects)?;
    top["maps"] = serde_json::to_value(maps.iter().map(|m| m.name.clone()).collect::<Vec<_>>())?;

    if let Some(out) = &a.out {
        write_outputs(out, &top, &report, &results, &subjects, &maps, a.seed)?;
    }
    if a.json {
        outln!("{top}");
    } else {
        outln!("{}", exp_lab::eval::markdown(&report));
        outln!(
            "{} trials on {jobs} threads: learning {learn_secs:.1} s, evaluation {eval_secs:.1} s",
            results.len()
        );
    }
    Ok(())
}

fn write_outputs(
    out: &Path,
    top: &serde_json::Value,
    report: &exp_lab::eval::Report,
    results: &[exp_lab::eval::TrialResult],
    subjects: &[Subject],
    maps: &[Map],
    seed: u64,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(out.join("ompl"))
        .with_context(|| format!("cannot create {}", out.display()))?;
    let write = |name: &str, text: &str| {
        std::fs::write(out.join(name), text)
            .with_context(|| format!("cannot write {}", out.join(name).display()))
    };
    let mut full = top.clone();
    full["runs"] = serde_json::to_value(results)?;
    write("results.json", &serde_json::to_string_pretty(&full)?)?;
    write("results.md", &exp_lab::eval::markdown(report))?;
    let host = std::fs::read_to_string("/etc/hostname")
        .map_or_else(|_| "localhost".to_owned(), |h| h.trim().to_owned());
    let date = utc_now();
    for (name, text) in exp_lab::eval::ompl_logs(results, seed, &host, &date) {
        write(&format!("ompl/{name}"), &text)?;
    }
    let objects: Vec<String> = subjects.iter().map(|s| s.spec.name.clone()).collect();
    let map_names: Vec<String> = maps.iter().map(|m| m.name.clone()).collect();
    write_plots(out, report, results, &objects, &map_names)
}

/// The plots of a run: success by object and map, plan times and re-plans of the headline
/// configuration, and the ablations' success and collision-free runs.
fn write_plots(
    out: &Path,
    report: &exp_lab::eval::Report,
    results: &[exp_lab::eval::TrialResult],
    objects: &[String],
    map_names: &[String],
) -> anyhow::Result<()> {
    let headline = if report.variant == Variant::Full {
        "full method".to_owned()
    } else {
        format!("variant {}", report.variant.name())
    };
    let values: Vec<Vec<f64>> = objects
        .iter()
        .map(|o| {
            map_names
                .iter()
                .map(|m| {
                    report
                        .by_object_map
                        .get(&format!("{o}/{m}"))
                        .map_or(0.0, |s| s.success_rate)
                })
                .collect()
        })
        .collect();
    let svg = exp_viz::chart::bar_chart(
        &format!("Success rate by object and map ({headline})"),
        "success rate",
        map_names,
        objects,
        &values,
        Some(1.0),
    );
    exp_viz::write_svg(&out.join("success.svg"), &svg, true)?;
    let full: Vec<&exp_lab::eval::TrialResult> = results
        .iter()
        .filter(|r| r.variant == report.variant)
        .collect();
    let times: Vec<f64> = full
        .iter()
        .flat_map(|r| r.plan_times_ms.iter().copied())
        .collect();
    // Log bins: plan times run from a fraction of a millisecond to seconds, and equal bins
    // would put nearly every plan in the first.
    let svg = exp_viz::chart::histogram(
        &format!("Planning time per plan ({headline})"),
        "milliseconds",
        "plans",
        &times,
        exp_viz::chart::Bins::log_over(&times, 30),
    );
    exp_viz::write_svg(&out.join("plan_time.svg"), &svg, true)?;
    let replans: Vec<f64> = full.iter().map(|r| r.replans as f64).collect();
    // At least 0..=4 on the axis, so that it is labelled in whole re-plans.
    let hi = replans.iter().copied().fold(4.0, f64::max);
    let svg = exp_viz::chart::histogram(
        &format!("Re-plans per run ({headline})"),
        "re-plans",
        "runs",
        &replans,
        exp_viz::chart::Bins::Linear {
            lo: -0.5,
            hi: hi + 0.5,
            n: (hi as usize + 1).max(1),
        },
    );
    exp_viz::write_svg(&out.join("replans.svg"), &svg, true)?;
    write_ablation_plot(out, report, results)
}

/// The ablations' plot: success and collision-free runs per configuration.
fn write_ablation_plot(
    out: &Path,
    report: &exp_lab::eval::Report,
    results: &[exp_lab::eval::TrialResult],
) -> anyhow::Result<()> {
    let variants: Vec<String> = report.by_variant.keys().cloned().collect();
    // Success alone would rank the unsafe ablations first: each bar pair also shows the
    // share of runs without a single collision.
    let collision_free: Vec<f64> = variants
        .iter()
        .map(|v| {
            let runs: Vec<_> = results.iter().filter(|r| r.variant.name() == v).collect();
            runs.iter().filter(|r| r.collisions == 0).count() as f64 / runs.len().max(1) as f64
        })
        .collect();
    let rates = vec![
        report
            .by_variant
            .values()
            .map(|s| s.success_rate)
            .collect::<Vec<_>>(),
        collision_free,
    ];
    let svg = exp_viz::chart::bar_chart(
        "Success and collision-free runs by configuration (ablations)",
        "fraction of runs",
        &variants,
        &["success".to_owned(), "runs without a collision".to_owned()],
        &rates,
        Some(1.0),
    );
    exp_viz::write_svg(&out.join("ablations.svg"), &svg, true)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use clap::Parser as _;

    use super::*;

    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        eval: EvalArgs,
    }

    fn variants(args: &[&str]) -> anyhow::Result<Vec<Variant>> {
        let cli = Cli::try_parse_from(std::iter::once("t").chain(args.iter().copied()))?;
        eval_variants(&cli.eval)
    }

    /// Without `--variants` the evaluation runs every configuration there is; with it,
    /// those named, in order; an unknown name is refused.
    #[test]
    fn the_default_variants_are_all_of_them() {
        assert_eq!(variants(&[]).unwrap(), Variant::ALL.to_vec());
        assert_eq!(
            variants(&["--variants", "no-sigma,full"]).unwrap(),
            vec![Variant::NoSigma, Variant::Full]
        );
        let err = variants(&["--variants", "full,nope"])
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown variant `nope`"), "{err}");
    }
}
