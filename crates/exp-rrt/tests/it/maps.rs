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

/// The drawn poses themselves pass the planner's pose check and keep the disc margin, not
/// only the 5 cm grid point nearest them. A small empty room puts most draws near the
/// walls, and a stool's tripod-and-seat footprint is bounded by its rotated box (0.33 m)
/// rather than its bounding disc (0.25 m), so both tests bite.
#[test]
fn drawn_poses_are_checked_where_they_are_drawn() {
    use exp_core::{ConvexPart, Footprint, Map};

    let mut lib = library();
    lib.object_footprint = Footprint {
        parts: vec![
            ConvexPart::Polygon {
                points: vec![[0.25, 0.0], [-0.125, 0.2165], [-0.125, -0.2165]],
            },
            ConvexPart::Circle {
                center: [0.0, 0.0],
                radius: 0.18,
            },
        ],
    };
    let r = lib.object_footprint.bounding_radius();
    let map = Map::from_toml_str("name = \"box\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [1.2, 1.2]\n")
        .unwrap();
    let planner = ExpRrtPlanner::new(&lib, &map, ExpRrtConfig::default()).unwrap();
    for clearance_m in [0.0, 0.1] {
        let spec = ProblemSpec {
            count: 200,
            min_separation_m: 0.0,
            clearance_m,
            seed: 3,
        };
        let problems = draw_problems(&map, &lib.object_footprint, &spec);
        assert_eq!(problems.len(), spec.count);
        for p in &problems {
            for pose in [p.start, p.goal] {
                assert_eq!(planner.check_object_pose(&pose), Ok(()), "{pose:?}");
                let margin = [pose.x(), pose.y(), 1.2 - pose.x(), 1.2 - pose.y()]
                    .into_iter()
                    .fold(f64::INFINITY, f64::min);
                assert!(margin >= r + clearance_m - 1e-9, "{pose:?}: {margin}");
            }
        }
    }
}
