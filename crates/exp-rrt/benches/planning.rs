//! Exp-RRT on the shipped maps with the synthetic 56-push library: the search alone (no
//! transits, as the OMPL peers) and the whole plan with transits; and building the guide
//! field ([`exp_rrt::guide`]) on the maze. Problems: start and goal
//! at least 8 m apart, drawn by `exp_rrt::problems::draw_problems` (seed 1), paper
//! tolerances. Each iteration plans one problem, cycling through them.
//!
//! `cargo bench -p exp-rrt --bench planning`; the per-map medians and p95 come from
//! `cargo run --release -p exp-rrt --example plan_maps`.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use exp_core::Map;
use exp_core::na::Point2;
use exp_core::rng::rng_from_seed;
use exp_rrt::guide::{GuideConfig, GuideField};
use exp_rrt::problems::{ProblemSpec, draw_problems};
use exp_rrt::synthetic::{KinematicSpec, kinematic_library};
use exp_rrt::{ExpRrtConfig, ExpRrtPlanner};

fn bench(c: &mut Criterion) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/maps");
    let library = kinematic_library(&KinematicSpec::default());
    let mut group = c.benchmark_group("exp_rrt");
    group.sample_size(20);
    for name in ["office", "hall", "maze"] {
        let map = Map::load(dir.join(format!("{name}.toml"))).expect("shipped map");
        let problems = draw_problems(
            &map,
            &library.object_footprint,
            &ProblemSpec {
                count: 20,
                seed: 1,
                ..ProblemSpec::default()
            },
        );
        for transits in [false, true] {
            let config = ExpRrtConfig {
                transits,
                ..ExpRrtConfig::default()
            };
            let planner = ExpRrtPlanner::new(&library, &map, config).expect("planner");
            let mut k = 0usize;
            let label = if transits {
                "plan_with_transits"
            } else {
                "search"
            };
            group.bench_function(format!("{name}/{label}"), |b| {
                b.iter(|| {
                    k += 1;
                    let p = &problems[k % problems.len()];
                    planner
                        .plan(p.start, None, p.goal, &mut rng_from_seed(k as u64))
                        .is_ok()
                });
            });
        }
    }
    let maze = Map::load(dir.join("maze.toml")).expect("shipped map");
    let planner = ExpRrtPlanner::new(&library, &maze, ExpRrtConfig::default()).expect("planner");
    group.bench_function("maze/guide_field", |b| {
        b.iter(|| {
            GuideField::new(
                planner.checker(),
                Point2::new(1.0, 1.0),
                0.25,
                GuideConfig::default().cell_m,
            )
        });
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
