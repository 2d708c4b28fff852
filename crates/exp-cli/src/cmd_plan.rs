//! `exp plan`: plan pushes for one object in one map with Exp-RRT.

use std::path::PathBuf;

use anyhow::{Context as _, bail};
use clap::Args;
use exp_core::rng::rng_from_seed;
use exp_core::{Global, Map, Object, Robot, Se2};
use exp_rrt::{ExpRrtConfig, ExpRrtPlanner, PlanError, PlanReport};
use serde_json::{Value, json};

use crate::args::{parse_pose, parse_svg_path};

/// Plan a push sequence that takes the object from `--start` into the goal region.
///
/// Example: `exp plan --library chair.mcap --map fixtures/maps/office.toml --start 2,2,0 --goal 12,12,1.57 --json --svg plan.svg`
///
/// It plans with the planner's own defaults (the paper's settings); `exp run` plans with
/// the evaluation's settings, which also widen the checked outcome spread by the monitoring
/// floor, so its plans can differ from these.
///
/// A start or goal outside the map or in collision is an error (exit code 1) and no search is
/// run. A search that ends without a plan is not an error: it prints `found: false` with the
/// reason and the nearest node.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The experience library (MCAP, as written by `exp learn`).
    #[arg(long)]
    library: PathBuf,
    /// The map (TOML, `fixtures/maps/*.toml`).
    #[arg(long)]
    map: PathBuf,
    /// The object's start pose `x,y,yaw` (metres, radians, global frame).
    #[arg(long, value_parser = parse_pose::<Global, Object>, allow_hyphen_values = true)]
    start: Se2<Global, Object>,
    /// The object's goal pose `x,y,yaw`.
    #[arg(long, value_parser = parse_pose::<Global, Object>, allow_hyphen_values = true)]
    goal: Se2<Global, Object>,
    /// The robot's start pose `x,y,yaw`: the first push is then preceded by a transit.
    #[arg(long, value_parser = parse_pose::<Global, Robot>, allow_hyphen_values = true)]
    robot: Option<Se2<Global, Robot>>,
    /// Seed of the planner's random generator.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Largest Exp-RRT tree (default: the paper's 33,750).
    #[arg(long)]
    max_nodes: Option<usize>,
    /// Plan pushes only, without the robot's transits between them.
    #[arg(long)]
    no_transits: bool,
    /// Sample as the paper does, without the guides along the free-space route to the goal
    /// that large push trees and the robot's transit trees use by default (see
    /// `exp_rrt::guide`).
    #[arg(long)]
    no_guide: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Draw the map, the search tree and the plan (ghost footprints, 2-sigma outcome
    /// ellipses, the robot's pushes and transits) to this SVG file, and a PNG beside it.
    #[arg(long, value_name = "OUT", value_parser = parse_svg_path)]
    svg: Option<PathBuf>,
}

fn ms(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

pub fn run(args: &PlanArgs) -> anyhow::Result<()> {
    let map = Map::load(&args.map).context("cannot load the map")?;
    let library = exp_store::load_library(&args.library).context("cannot read library")?;
    let mut config = ExpRrtConfig {
        transits: !args.no_transits,
        ..ExpRrtConfig::default()
    };
    if let Some(n) = args.max_nodes {
        config.max_nodes = n;
    }
    if args.no_guide {
        config.guide = None;
        config.transit.guide = None;
    }
    let planner = ExpRrtPlanner::new(&library, &map, config)
        .with_context(|| format!("cannot plan with library {}", args.library.display()))?;
    let report = planner.plan_detailed(
        args.start,
        args.robot,
        args.goal,
        &mut rng_from_seed(args.seed),
    );
    if let Err(e @ PlanError::InvalidPose { .. }) = &report.result {
        bail!("{} (map {})", exp_core::ErrorChain(e), args.map.display());
    }
    if let Some(path) = &args.svg {
        let fig = exp_viz::draw::Figure {
            map: &map,
            object: &library.object_footprint,
            robot: &library.robot_footprint,
            start: args.start,
            goal: args.goal,
            goal_tolerance_m: config.goal_tolerance_m,
        };
        let title = format!("exp plan: {} in {}", library.object, map.name);
        let mut scene = exp_viz::draw::plan_scene(
            &fig,
            report.result.as_ref().ok(),
            Some(&report.tree),
            &title,
        );
        if let Err(e) = &report.result {
            scene.note(exp_core::ErrorChain(e).to_string());
        }
        exp_viz::write_svg(path, &scene.to_svg(), true)
            .with_context(|| format!("cannot write the picture {}", path.display()))?;
    }
    if args.json {
        outln!("{}", to_json(&report, &map, &library.object, args.seed));
    } else {
        print_text(&report);
        if let Some(path) = &args.svg {
            outln!(
                "picture: {} and {}",
                path.display(),
                path.with_extension("png").display()
            );
        }
    }
    Ok(())
}

fn to_json(report: &PlanReport, map: &Map, object: &str, seed: u64) -> Value {
    let s = &report.stats;
    let (steps, failure, best) = match &report.result {
        Ok(plan) => {
            let steps: Vec<Value> = plan
                .steps
                .iter()
                .map(|st| {
                    json!({
                        "experience": st.experience,
                        "object_start": st.object_start.to_array(),
                        "object_end": st.expected.mean().to_array(),
                        "object_end_std": [
                            st.expected.covariance()[(0, 0)].max(0.0).sqrt(),
                            st.expected.covariance()[(1, 1)].max(0.0).sqrt(),
                            st.expected.theta_std(),
                        ],
                        "robot_start": st.robot_path.first().map(Se2::to_array),
                        "robot_end": st.robot_path.last().map(Se2::to_array),
                        "samples": st.object_path.len(),
                        "transit": st.transit.iter().map(Se2::to_array).collect::<Vec<_>>(),
                    })
                })
                .collect();
            (steps, Value::Null, Value::Null)
        }
        Err(e) => {
            let best = match e {
                PlanError::NotFound { best: Some(b), .. } => json!({
                    "pose": b.pose.to_array(),
                    "distance_m": b.distance_m,
                    "angle_rad": b.angle_rad,
                }),
                _ => Value::Null,
            };
            (
                Vec::new(),
                Value::String(exp_core::ErrorChain(e).to_string()),
                best,
            )
        }
    };
    json!({
        "found": report.result.is_ok(),
        "map": map.name,
        "object": object,
        "seed": seed,
        "pushes": steps.len(),
        "nodes": s.nodes,
        "iterations": s.iterations,
        "plan_time_ms": ms(s.total_time),
        "search_time_ms": ms(s.search_time),
        "transit_time_ms": ms(s.transit_time),
        "collision_checks": s.collision_checks,
        "shape_checks": s.shape_checks,
        "bulk_clears": s.bulk_clears,
        "failure": failure,
        "best": best,
        "steps": steps,
    })
}

fn print_text(report: &PlanReport) {
    let s = &report.stats;
    match &report.result {
        Ok(plan) => {
            outln!(
                "plan: {} pushes, {} nodes, {} collision checks, {:.2} ms ({:.2} ms search)",
                plan.steps.len(),
                s.nodes,
                s.collision_checks,
                ms(s.total_time),
                ms(s.search_time)
            );
            for (k, st) in plan.steps.iter().enumerate() {
                let [x0, y0, t0] = st.object_start.to_array();
                let [x1, y1, t1] = st.expected.mean().to_array();
                outln!(
                    "  {k:>3}: experience {:>4}  ({x0:.2}, {y0:.2}, {t0:.2}) -> ({x1:.2}, {y1:.2}, {t1:.2}), transit {} waypoints",
                    st.experience,
                    st.transit.len()
                );
            }
        }
        Err(e) => {
            outln!(
                "{}; {} nodes, {:.2} ms",
                exp_core::ErrorChain(e),
                s.nodes,
                ms(s.total_time)
            );
            if let PlanError::NotFound { best: Some(b), .. } = e {
                let [x, y, t] = b.pose.to_array();
                outln!(
                    "  nearest node ({x:.2}, {y:.2}, {t:.2}): {:.2} m and {:.2} rad from the goal",
                    b.distance_m,
                    b.angle_rad
                );
            }
        }
    }
}
