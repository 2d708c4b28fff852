//! exp-lab end-to-end tests: learn, plan and execute in the simulator.
#![allow(clippy::unwrap_used, missing_docs)]

use exp_core::{Footprint, Global, Map, Object, Se2};
use exp_lab::run::{GeodesicField, robot_start_near};

fn map(obstacles: &str) -> Map {
    Map::from_toml_str(&format!(
        "name = \"t\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [10.0, 6.0]\n{obstacles}"
    ))
    .unwrap()
}

#[test]
fn geodesic_distances_bound_the_straight_line_and_respect_walls() {
    let disc = Footprint::circle(0.3).unwrap();
    let open = map("");
    let cell = 0.1;
    let f = GeodesicField::new(&open, &disc, None, [1.0, 1.0], cell);
    // On an 8-connected grid the distance is at least the straight line (less the cell
    // offsets) and at most 8.3 % longer (octile versus Euclidean), plus the cells.
    for (x, y) in [(9.0, 1.0), (9.0, 5.0), (1.0, 5.0), (5.0, 3.3), (1.05, 1.05)] {
        let e = ((x - 1.0f64).powi(2) + (y - 1.0f64).powi(2)).sqrt();
        let d = f.distance(x, y);
        assert!(
            d >= e - 3.0 * cell && d <= 1.083 * e + 3.0 * cell,
            "({x}, {y}): {d} vs {e}"
        );
    }
    // A wall across the map with a gap at the top: the far side is reached round it; with
    // no gap it is unreachable. Outside the map is infinitely far.
    let gap = map("[[obstacles]]\nkind = \"box\"\ncenter = [5.0, 2.25]\nsize = [0.2, 4.5]\n");
    let wall = map("[[obstacles]]\nkind = \"box\"\ncenter = [5.0, 3.0]\nsize = [0.2, 6.0]\n");
    let g = GeodesicField::new(&gap, &disc, None, [1.0, 1.0], cell);
    let round = f.distance(9.0, 1.0);
    assert!(
        g.distance(9.0, 1.0) > round + 2.5,
        "{}",
        g.distance(9.0, 1.0)
    );
    assert!(g.distance(9.0, 1.0).is_finite());
    let w = GeodesicField::new(&wall, &disc, None, [1.0, 1.0], cell);
    assert!(w.distance(9.0, 1.0).is_infinite());
    assert!(w.distance(4.0, 1.0).is_finite());
    assert!(f.distance(-1.0, 1.0).is_infinite());
    // The object as an extra obstacle closes a corridor.
    let corridor = map(
        "[[obstacles]]\nkind = \"box\"\ncenter = [5.0, 4.0]\nsize = [10.0, 3.0]\n\
         [[obstacles]]\nkind = \"box\"\ncenter = [5.0, 0.4]\nsize = [10.0, 0.8]\n",
    );
    let cart = Footprint::rectangle(0.6, 1.5).unwrap();
    let at: Se2<Global, Object> = Se2::new(5.0, 1.65, 0.0).unwrap();
    let blocked = GeodesicField::new(&corridor, &disc, Some((&cart, &at)), [1.0, 1.6], cell);
    assert!(blocked.distance(4.0, 1.6).is_finite());
    assert!(blocked.distance(6.0, 1.6).is_infinite());
}

#[test]
fn the_robot_starts_behind_the_object_as_seen_along_the_way_to_the_goal() {
    use exp_rrt::synthetic::{KinematicSpec, kinematic_library};
    let lib = kinematic_library(&KinematicSpec::default());
    // A U-shaped corridor: along the bottom, up the right end, back along the top. The
    // goal is straight above the start as the crow flies, but the way there runs right.
    let u = map("[[obstacles]]\nkind = \"box\"\ncenter = [4.5, 3.0]\nsize = [9.0, 0.4]\n");
    let planner = exp_rrt::ExpRrtPlanner::new(&lib, &u, exp_rrt::ExpRrtConfig::default()).unwrap();
    let start: Se2<Global, Object> = Se2::new(3.0, 1.4, 0.0).unwrap();
    let goal: Se2<Global, Object> = Se2::new(3.0, 4.6, 0.0).unwrap();
    let robot = robot_start_near(&planner, &u, &lib, &start, &goal).unwrap();
    // Behind the object along the way (to its left), not "below" it as the straight line
    // to the goal would suggest.
    assert!(robot.x() < start.x() - 0.5, "{robot:?}");
    assert!(planner.check_robot_pose(&robot, &start).is_ok());
}

/// Every push an execution makes, the plan's own or one chosen by plan tracking, is
/// collision-free by the planner's checks from where the object really was when it started
/// (the bare footprint's checks, which every padded planner of the run implies); without
/// tracking every push is the plan's.
#[test]
fn every_executed_push_is_safe_from_where_the_object_really_was() {
    use exp_behave::execute::Event;
    use exp_behave::explore::ExploreConfig;
    use exp_lab::run::{RunOptions, run};
    let spec = exp_sim::ObjectSpec::builtin("chair").unwrap();
    let explore = ExploreConfig {
        directions: 8,
        replays: 4,
        ..ExploreConfig::default()
    };
    let (library, _) =
        exp_lab::learn::learn(&spec, &exp_sim::SimConfig::default(), &explore, 4, &|_| {}).unwrap();
    // A corridor 1.1 m wide: the chair (0.66 m) has 22 cm either side, and pushes that
    // would graze a wall are common.
    let room = map(
        "[[obstacles]]\nkind = \"box\"\ncenter = [5.0, 1.225]\nsize = [10.0, 2.45]\n\
         [[obstacles]]\nkind = \"box\"\ncenter = [5.0, 4.775]\nsize = [10.0, 2.45]\n",
    );
    let start: Se2<Global, Object> = Se2::new(1.5, 3.0, 0.0).unwrap();
    let goal: Se2<Global, Object> = Se2::new(8.5, 3.0, 0.0).unwrap();
    for track in [true, false] {
        let mut opts = RunOptions {
            seed: 7,
            ..RunOptions::default()
        };
        opts.execute.track = track;
        let mut lib = library.clone();
        let out = run(&spec, &mut lib, &room, start, goal, &opts).unwrap();
        let report = &out.report;
        assert!(report.pushes > 5, "track {track}: {report:?}");
        let mut cfg = opts.planner;
        cfg.goal_tolerance_m = opts.execute.goal_tolerance_m;
        cfg.goal_tolerance_rad = opts.execute.goal_tolerance_rad;
        let bare = exp_rrt::ExpRrtPlanner::new(&library, &room, cfg).unwrap();
        let mut pushes = 0;
        for e in &report.events {
            if let Event::Pushed {
                experience,
                object_start,
                ..
            } = e
            {
                pushes += 1;
                let from = Se2::new_unchecked(object_start[0], object_start[1], object_start[2]);
                assert_eq!(
                    bare.check_push(*experience, &from),
                    Some(true),
                    "track {track}: push {pushes} ({experience}) from {object_start:?}"
                );
            }
        }
        assert_eq!(pushes, report.pushes);
        if track {
            // This run does exercise tracking (a fixed seed: deterministic).
            assert!(report.tracking_pushes > 0, "{report:?}");
        } else {
            assert_eq!(report.tracking_pushes, 0);
        }
    }
}
