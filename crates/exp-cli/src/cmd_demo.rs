//! `exp demo`: the whole method end to end with built-in defaults.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use clap::Args;
use exp_behave::explore::{ExploreConfig, planned_runs};
use exp_lab::demo;
use exp_lab::run::RunOptions;
use exp_sim::{ObjectSpec, SimConfig};

use crate::{cmd_run, progress};

/// Learn how the office chair moves, plan a transport across the built-in office map and
/// carry it out in the simulator, re-planning when the chair strays. Writes `demo.svg`
/// (and `demo.png`) and `demo.mcap` (open it in Foxglove) to the output directory.
///
/// Example: `exp demo` (or `cargo run --release -- demo` from the repository)
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Use this library instead of learning one.
    #[arg(long)]
    library: Option<PathBuf>,
    /// Seed of learning, the world and the planner.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Where to write demo.svg, demo.png and demo.mcap.
    #[arg(long, default_value = ".")]
    out_dir: PathBuf,
    /// Print JSON instead of the summary.
    #[arg(long)]
    json: bool,
}

/// The shipped library given with `--library`, or one learned with the default settings.
fn demo_library(
    a: &DemoArgs,
    spec: &ObjectSpec,
) -> anyhow::Result<(exp_core::Library, Option<exp_behave::explore::Exploration>)> {
    if let Some(path) = &a.library {
        let lib = exp_store::load_library(path).context("cannot read library")?;
        return Ok((lib, None));
    }
    let cfg = ExploreConfig::default();
    let pb = progress::bar(planned_runs(&cfg) as u64, "learning", a.json);
    let (lib, ex) = exp_lab::learn::learn(spec, &SimConfig::default(), &cfg, a.seed, &|n| {
        pb.inc(n as u64);
    })?;
    pb.finish_and_clear();
    Ok((lib, Some(ex)))
}

pub fn run(a: &DemoArgs) -> anyhow::Result<()> {
    let spec = ObjectSpec::resolve(demo::OBJECT)?;
    let map = demo::office_map()?;
    let (start, goal) = demo::start_goal();
    let t0 = Instant::now();
    let (mut library, learned) = demo_library(a, &spec)?;
    let learn_secs = t0.elapsed().as_secs_f64();
    let opts = RunOptions {
        seed: a.seed,
        ..RunOptions::default()
    };
    let t1 = Instant::now();
    let out = exp_lab::run::run(&spec, &mut library, &map, start, goal, &opts)?;
    let run_secs = t1.elapsed().as_secs_f64();

    std::fs::create_dir_all(&a.out_dir)
        .with_context(|| format!("cannot create {}", a.out_dir.display()))?;
    let svg = a.out_dir.join("demo.svg");
    let mcap = a.out_dir.join("demo.mcap");
    let mut notes = cmd_run::summary_lines(&out);
    notes.push(format!(
        "library: {} experiences",
        library.experiences.len()
    ));
    let title = format!("exp demo: {} across the {} map", spec.name, map.name);
    exp_lab::picture::write_run_picture(
        &svg,
        &map,
        &library,
        start,
        goal,
        opts.execute.goal_tolerance_m,
        &out,
        &title,
        &notes,
        true,
    )?;
    exp_lab::record::write_run_mcap(
        &mcap,
        &map,
        &spec.name,
        &library.object_footprint,
        &library.robot_footprint,
        &out,
    )?;

    if a.json {
        let mut v = cmd_run::report_json(&out, run_secs);
        v["experiences"] = library.experiences.len().into();
        v["learn_secs"] = learn_secs.into();
        v["svg"] = svg.display().to_string().into();
        v["mcap"] = mcap.display().to_string().into();
        outln!("{v}");
    } else {
        if let Some(ex) = learned {
            outln!(
                "learned {} experiences for the {} from {} pushes ({:.0} s simulated) in {:.1} s",
                library.experiences.len(),
                spec.name,
                ex.pushes_tried * (1 + ExploreConfig::default().replays),
                ex.world_secs,
                learn_secs
            );
        }
        outln!(
            "task: [{:.1}, {:.1}] -> [{:.1}, {:.1}] in the {} map ({:.1} m)",
            start.x(),
            start.y(),
            goal.x(),
            goal.y(),
            map.name,
            start.distance(&goal)
        );
        for line in cmd_run::summary_lines(&out) {
            outln!("{line}");
        }
        outln!(
            "executed in {run_secs:.1} s; wrote {}, {} and {}",
            svg.display(),
            svg.with_extension("png").display(),
            mcap.display()
        );
    }
    anyhow::ensure!(
        out.report.success,
        "the chair did not reach the goal: {}",
        out.report
            .failure
            .as_ref()
            .map_or_else(|| "unknown reason".to_owned(), ToString::to_string)
    );
    Ok(())
}
