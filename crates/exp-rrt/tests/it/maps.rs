//! The shipped maps: six cluttered 15 m x 15 m environments, and planning on each.

use exp_core::rng::substream_seed;
use exp_rrt::problems::{ProblemSpec, draw_problems};
use exp_rrt::verify::{VerifyConfig, check_plan};
use exp_rrt::{ExpRrtConfig, ExpRrtPlanner};

use crate::common::{library, shipped_maps};

#[test]
fn six_cluttered_maps_of_fifteen_metres() {
    let maps = shipped_maps();
    let names: Vec<&str> = maps.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(
        names,
        ["cafeteria", "hall", "maze", "office", "rooms", "warehouse"]
    );
    for m in &maps {
        assert_eq!(m.bounds.min, [0.0, 0.0]);
        assert_eq!(m.bounds.max, [15.0, 15.0]);
        assert!(m.obstacles.len() >= 20, "{}: {}", m.name, m.obstacles.len());
    }
}

#[test]
fn problems_exist_on_every_map_and_plans_recheck_clean() {
    let lib = library();
    for map in shipped_maps() {
        // Transits make the search several times slower; the office run keeps them on, the
        // others check the pushes (transits have their own tests).
        let config = ExpRrtConfig {
            transits: map.name == "office",
            ..ExpRrtConfig::default()
        };
        let spec = ProblemSpec {
            count: if map.name == "maze" { 1 } else { 2 },
            seed: 5,
            ..ProblemSpec::default()
        };
        let problems = draw_problems(&map, &lib.object_footprint, &spec);
        assert_eq!(
            problems.len(),
            spec.count,
            "{}: the free space is too fragmented",
            map.name
        );
        let planner = ExpRrtPlanner::new(&lib, &map, config).unwrap();
        for (i, p) in problems.iter().enumerate() {
            assert!(p.start.distance(&p.goal) >= 8.0);
            let seed = substream_seed(5, i as u64);
            let plan = planner
                .plan(
                    p.start,
                    None,
                    p.goal,
                    &mut exp_core::rng::rng_from_seed(seed),
                )
                .unwrap();
            let v = check_plan(
                &map,
                &lib,
                &plan,
                &p.start,
                None,
                &p.goal,
                config.transits,
                &VerifyConfig::from(&config),
            );
            assert!(v.is_empty(), "{} problem {i}: {v:?}", map.name);
        }
    }
}
