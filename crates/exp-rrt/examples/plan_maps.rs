//! Plans benchmark problems on the shipped maps with the synthetic library and prints a
//! summary per map: the planning benchmark of issue 5, reusable by the evaluation.
//!
//! ```sh
//! cargo run --release -p exp-rrt --example plan_maps -- [PROBLEMS_PER_MAP] [SEED] [--no-transits] [--no-guide]
//! ```

use std::path::Path;

use exp_core::Map;
use exp_rrt::problems::{ProblemSpec, draw_problems, run_problems, summarize};
use exp_rrt::synthetic::{KinematicSpec, kinematic_library};
use exp_rrt::{ExpRrtConfig, ExpRrtPlanner};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let numbers: Vec<&String> = args.iter().filter(|a| !a.starts_with("--")).collect();
    let per_map: usize = numbers.first().map_or(Ok(20), |s| s.parse())?;
    let seed: u64 = numbers.get(1).map_or(Ok(1), |s| s.parse())?;
    let transits = !args.iter().any(|a| a == "--no-transits");
    let guide = !args.iter().any(|a| a == "--no-guide");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/maps");
    let paths = Map::files_in(&dir)?;
    let library = kinematic_library(&KinematicSpec::default());
    let mut config = ExpRrtConfig {
        transits,
        ..ExpRrtConfig::default()
    };
    if !guide {
        config.guide = None;
        config.transit.guide = None;
    }
    let mut all = Vec::new();
    println!(
        "map        runs  success  search p50/p95 ms  total p50/p95 ms  pushes  nodes p50  checks p50"
    );
    for path in paths {
        let map = Map::load(&path)?;
        let planner = ExpRrtPlanner::new(&library, &map, config)?;
        let problems = draw_problems(
            &map,
            &library.object_footprint,
            &ProblemSpec {
                count: per_map,
                seed,
                ..ProblemSpec::default()
            },
        );
        let runs = run_problems(&planner, &problems, seed);
        let s = summarize(&runs);
        println!(
            "{:<10} {:>4}  {:>6.1}%  {:>7.2} / {:>7.2}   {:>7.2} / {:>7.2}  {:>6.1}  {:>9.0}  {:>10.0}",
            map.name,
            s.runs,
            100.0 * s.success_rate,
            s.search_ms_p50,
            s.search_ms_p95,
            s.total_ms_p50,
            s.total_ms_p95,
            s.pushes_mean,
            s.nodes_p50,
            s.collision_checks_p50
        );
        all.extend(runs);
    }
    let s = summarize(&all);
    println!(
        "{:<10} {:>4}  {:>6.1}%  {:>7.2} / {:>7.2}   {:>7.2} / {:>7.2}  {:>6.1}  {:>9.0}  {:>10.0}",
        "all",
        s.runs,
        100.0 * s.success_rate,
        s.search_ms_p50,
        s.search_ms_p95,
        s.total_ms_p50,
        s.total_ms_p95,
        s.pushes_mean,
        s.nodes_p50,
        s.collision_checks_p50
    );
    Ok(())
}
