//! `exp run`: plan and execute a transport task in the simulator.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use clap::Args;
use exp_core::{Global, Map, Object, Se2};
use exp_lab::run::{RunOptions, RunOutcome};
use exp_sim::ObjectSpec;

use crate::args::{parse_pose, parse_svg_path};

/// Plan with Exp-RRT and execute in the simulator, re-planning when the object strays.
///
/// Example: `exp run --object chair --library chair.mcap --map fixtures/maps/office.toml
/// --start 2,2,0 --goal 12,12,1.57 --svg run.svg --record run.mcap`
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Object: a built-in name (chair, tray-cart, shopping-cart, stool) or an object file.
    #[arg(long)]
    object: String,
    /// The object's experience library (from `exp learn` or `exp import`).
    #[arg(long)]
    library: PathBuf,
    /// The map (TOML).
    #[arg(long)]
    map: PathBuf,
    /// Object start pose `x,y,yaw` (metres, radians).
    #[arg(long, value_parser = parse_pose::<Global, Object>, allow_hyphen_values = true)]
    start: Se2<Global, Object>,
    /// Object goal pose `x,y,yaw`.
    #[arg(long, value_parser = parse_pose::<Global, Object>, allow_hyphen_values = true)]
    goal: Se2<Global, Object>,
    /// Seed of the world (caster angles, friction) and of the planner.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Draw the run (SVG, plus a PNG beside it).
    #[arg(long, value_parser = parse_svg_path)]
    svg: Option<PathBuf>,
    /// Record the run as an MCAP log for Foxglove and `exp import`.
    #[arg(long)]
    record: Option<PathBuf>,
    /// Fold each executed push's outcome into the library and save it (crash-safe).
    #[arg(long)]
    learn: bool,
    /// The method's configuration, by the name `exp bench eval --variants` reports it
    /// under: full, or a part switched off or on (no-sigma, replan-after-guard, ...). With
    /// a benchmark trial's `--start`, `--goal` and `--seed <world_seed>` it replays that
    /// trial of the variant.
    #[arg(long, default_value = "full")]
    variant: String,
}

pub fn run(a: &RunArgs) -> anyhow::Result<()> {
    let spec = ObjectSpec::resolve(&a.object)?;
    let mut library = exp_store::load_library(&a.library).context("cannot read library")?;
    let map = Map::load(&a.map).context("cannot load the map")?;
    let variant = crate::args::parse_variant(&a.variant)?;
    let mut opts = RunOptions {
        seed: a.seed,
        ..RunOptions::default()
    };
    variant.apply(&mut opts);
    opts.execute.learn = a.learn;
    let started = Instant::now();
    let out = exp_lab::run::run(&spec, &mut library, &map, a.start, a.goal, &opts)?;
    let wall = started.elapsed().as_secs_f64();
    if let Some(svg) = &a.svg {
        let title = format!("exp run: {} in {}", spec.name, map.name);
        exp_lab::picture::write_run_picture(
            svg,
            &map,
            &library,
            a.start,
            a.goal,
            opts.execute.goal_tolerance_m,
            &out,
            &title,
            &summary_lines(&out),
            true,
        )?;
    }
    if let Some(rec) = &a.record {
        exp_lab::record::write_run_mcap(
            rec,
            &map,
            &spec.name,
            &library.object_footprint,
            &library.robot_footprint,
            &out,
        )?;
    }
    if a.learn {
        exp_store::save_library(&a.library, &library)
            .with_context(|| format!("cannot save {}", a.library.display()))?;
    }
    if a.json {
        outln!("{}", report_json(&out, wall));
    } else {
        for line in summary_lines(&out) {
            outln!("{line}");
        }
    }
    anyhow::ensure!(
        out.report.success,
        "the object did not reach the goal: {}",
        out.report
            .failure
            .as_ref()
            .map_or_else(|| "unknown reason".to_owned(), ToString::to_string)
    );
    Ok(())
}

/// The JSON report of a run (the keys are a contract).
pub fn report_json(out: &RunOutcome, wall_secs: f64) -> serde_json::Value {
    let r = &out.report;
    serde_json::json!({
        "success": r.success, "replans": r.replans, "pushes": r.pushes, "collisions": out.collisions,
        "tracking_pushes": r.tracking_pushes, "guarded_pushes": r.guarded_pushes,
        "rejoins": r.rejoins, "direct_arrivals": r.direct_arrivals,
        "guard_lookahead_s": r.guard_lookahead_s,
        "final_error": {"dist_m": r.final_dist_m, "yaw_rad": r.final_yaw_rad},
        "final_object": r.final_object,
        "robot_start": out.robot_start.to_array(),
        "plan_time_ms_total": r.plan_time_ms_total,
        "failure": r.failure.as_ref().map(ToString::to_string),
        "sim_secs": out.sim_secs, "wall_secs": wall_secs,
        "collision_events": out.collision_events.iter().map(|c| serde_json::json!({
            "time_secs": c.time_secs, "body": format!("{:?}", c.body).to_lowercase(),
            "obstacle": match c.obstacle { exp_sim::ObstacleRef::Obstacle(i) => serde_json::json!(i), exp_sim::ObstacleRef::Bounds => serde_json::json!("bounds") },
            "point": c.point,
        })).collect::<Vec<_>>(),
        "events": r.events,
    })
}

/// A short human summary of a run.
pub fn summary_lines(out: &RunOutcome) -> Vec<String> {
    let r = &out.report;
    vec![
        format!(
            "{}: {} pushes, {} re-plan{}, {} collision{}",
            if r.success { "success" } else { "FAILED" },
            r.pushes,
            r.replans,
            if r.replans == 1 { "" } else { "s" },
            out.collisions,
            if out.collisions == 1 { "" } else { "s" }
        ),
        format!("{} of them chosen by plan tracking", r.tracking_pushes),
        format!("{} reached without a drive-in", r.direct_arrivals),
        format!("{} of the re-plans rejoined the plan they left", r.rejoins),
        format!(
            "stopped short by the guard: {} (looking {:.2} s ahead)",
            r.guarded_pushes, r.guard_lookahead_s
        ),
        format!(
            "final error {:.3} m, {:.1} deg",
            r.final_dist_m,
            r.final_yaw_rad.to_degrees()
        ),
        format!(
            "planning {:.1} ms in total, {:.0} s simulated",
            r.plan_time_ms_total, out.sim_secs
        ),
    ]
}
