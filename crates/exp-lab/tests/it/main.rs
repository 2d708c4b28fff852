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

/// A chair library learned quickly (8 directions, 4 replays).
fn small_chair_library() -> (exp_sim::ObjectSpec, exp_core::Library) {
    let spec = exp_sim::ObjectSpec::builtin("chair").unwrap();
    let explore = exp_behave::explore::ExploreConfig {
        directions: 8,
        replays: 4,
        ..exp_behave::explore::ExploreConfig::default()
    };
    let (library, _) =
        exp_lab::learn::learn(&spec, &exp_sim::SimConfig::default(), &explore, 4, &|_| {}).unwrap();
    (spec, library)
}

/// The checks a run with `opts` makes its pushes under: the bare footprint's strict
/// planner, and the escape planner (`opts.escape_sigma`, the floor kept), as `run` builds
/// them.
fn run_checkers(
    library: &exp_core::Library,
    room: &Map,
    opts: &exp_lab::run::RunOptions,
) -> (exp_rrt::ExpRrtPlanner, exp_rrt::ExpRrtPlanner) {
    let mut cfg = opts.planner;
    cfg.goal_tolerance_m = opts.execute.goal_tolerance_m;
    cfg.goal_tolerance_rad = opts.execute.goal_tolerance_rad;
    let strict = exp_rrt::ExpRrtPlanner::new(library, room, cfg).unwrap();
    let escape = exp_rrt::ExpRrtPlanner::new(
        library,
        room,
        exp_rrt::ExpRrtConfig {
            sigma: opts.escape_sigma.unwrap_or_default(),
            ..cfg
        },
    )
    .unwrap();
    (strict, escape)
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

/// A robot start keeps its margin from the walls: with the object placed so that the
/// candidate straight behind it would have its disc 1 mm inside the bounds, another is
/// chosen, and every start leaves the disc clear by the margin.
#[test]
fn the_robot_does_not_start_touching_a_wall() {
    use exp_lab::run::ROBOT_START_MARGIN_M;
    use exp_rrt::synthetic::{KinematicSpec, kinematic_library};
    let lib = kinematic_library(&KinematicSpec::default());
    let room = map("");
    let planner =
        exp_rrt::ExpRrtPlanner::new(&lib, &room, exp_rrt::ExpRrtConfig::default()).unwrap();
    let rr = lib.robot_footprint.bounding_radius();
    let behind = lib.object_footprint.bounding_radius() + rr + 0.15;
    let goal: Se2<Global, Object> = Se2::new(8.5, 3.0, 0.0).unwrap();
    for gap in [0.001, 0.01, 0.05] {
        let start: Se2<Global, Object> = Se2::new(behind + rr + gap, 3.0, 0.0).unwrap();
        let robot = robot_start_near(&planner, &room, &lib, &start, &goal).unwrap();
        let wider = Footprint::circle(rr + ROBOT_START_MARGIN_M - 1e-9).unwrap();
        assert!(!room.collides(&wider, &robot), "gap {gap}: {robot:?}");
        assert!(planner.check_robot_pose(&robot, &start).is_ok());
    }
}

/// A corridor 1.1 m wide, with the chair's start and goal 7 m apart along it: the chair
/// (0.66 m) has 22 cm either side, and pushes that would graze a wall are common.
fn corridor() -> (Map, Se2<Global, Object>, Se2<Global, Object>) {
    let room = map(
        "[[obstacles]]\nkind = \"box\"\ncenter = [5.0, 1.225]\nsize = [10.0, 2.45]\n\
         [[obstacles]]\nkind = \"box\"\ncenter = [5.0, 4.775]\nsize = [10.0, 2.45]\n",
    );
    let start = Se2::new(1.5, 3.0, 0.0).unwrap();
    let goal = Se2::new(8.5, 3.0, 0.0).unwrap();
    (room, start, goal)
}

/// Every push an execution makes, the plan's own or one chosen by plan tracking, is
/// collision-free by the planner's checks from where the object really was when it started
/// (the bare footprint's checks, which every padded planner of the run implies); without
/// tracking every push is the plan's.
#[test]
fn every_executed_push_is_safe_from_where_the_object_really_was() {
    use exp_behave::execute::Event;
    use exp_lab::run::{RunOptions, run};
    let (spec, library) = small_chair_library();
    let (room, start, goal) = corridor();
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
        let (bare, escape) = run_checkers(&library, &room, &opts);
        let mut pushes = 0;
        for e in &report.events {
            if let Event::Pushed {
                experience,
                object_start,
                escape: escaped,
                ..
            } = e
            {
                pushes += 1;
                let from = Se2::new_unchecked(object_start[0], object_start[1], object_start[2]);
                // An escape push passes the escape checks; every other push the strict ones.
                let checker = if *escaped { &escape } else { &bare };
                assert_eq!(
                    checker.check_push(*experience, &from),
                    Some(true),
                    "track {track}: push {pushes} ({experience}, escape {escaped}) from {object_start:?}"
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

/// A passage 0.9 m wide and 2 m long that opens into the room, 10 cm from the map's edge,
/// with the chair's start in it and its goal in the room.
fn passage() -> (Map, Se2<Global, Object>, Se2<Global, Object>) {
    let half = 0.45;
    let room = map(&format!(
        "[[obstacles]]\nkind = \"box\"\ncenter = [1.1, {lo}]\nsize = [2.0, {h}]\n\
         [[obstacles]]\nkind = \"box\"\ncenter = [1.1, {hi}]\nsize = [2.0, {h}]\n",
        lo = (3.0 - half) / 2.0,
        hi = 6.0 - (3.0 - half) / 2.0,
        h = 3.0 - half,
    ));
    let start = Se2::new(1.3, 3.0, 0.0).unwrap();
    let goal = Se2::new(7.1, 3.0, 0.0).unwrap();
    (room, start, goal)
}

#[test]
fn an_object_hemmed_in_a_narrow_passage_is_moved_on_by_escape_pushes() {
    use exp_behave::execute::{Event, Failure, ReplanReason};
    use exp_lab::run::{RunOptions, run};
    let (spec, library) = small_chair_library();
    // The chair (0.66 m wide) in a passage 0.9 m wide and 2 m long that opens into the
    // room: no push passes the strict checks there (sigma points at 3 standard deviations
    // of the outcome widened by 5 cm and 5 deg), while pushes along it pass the escape
    // checks (at sqrt(3) standard deviations): the run goes on instead of ending.
    // The passage begins 10 cm from the map's edge, so that the robot has room to start
    // behind the chair (its disc keeps 2 cm from the bounds).
    let (room, start, goal) = passage();
    let mut strict_only = RunOptions {
        seed: 3,
        escape_sigma: None,
        ..RunOptions::default()
    };
    strict_only.execute.max_replans = 10;
    let mut lib = library.clone();
    let out = run(&spec, &mut lib, &room, start, goal, &strict_only).unwrap();
    assert_eq!(out.report.pushes, 0, "{:?}", out.report);
    assert!(
        matches!(&out.report.failure, Some(Failure::NoPlan { reason }) if reason.contains("cannot grow")),
        "{:?}",
        out.report.failure
    );
    // The failed planning is an event of its own, with its time and the same reason.
    match (out.report.events.as_slice(), &out.report.failure) {
        (
            [
                Event::PlanFailed {
                    plan_time_ms,
                    reason,
                    object,
                    ..
                },
            ],
            Some(Failure::NoPlan { reason: why }),
        ) => {
            assert!(plan_time_ms.is_finite() && *plan_time_ms > 0.0);
            assert_eq!(reason, why);
            assert_eq!(*object, start.to_array());
        }
        other => panic!("{other:?}"),
    }

    let with_escape = RunOptions {
        escape_sigma: RunOptions::default().escape_sigma,
        ..strict_only
    };
    let mut lib = library.clone();
    let out = run(&spec, &mut lib, &room, start, goal, &with_escape).unwrap();
    let report = &out.report;
    let escapes: Vec<[f64; 3]> = report
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Pushed {
                observed,
                escape: true,
                ..
            } => Some(*observed),
            _ => None,
        })
        .collect();
    assert!(!escapes.is_empty(), "{report:?}");
    // The run began with a planning that found nothing, before the first escape push.
    assert!(
        matches!(report.events.first(), Some(Event::PlanFailed { .. })),
        "{report:?}"
    );
    assert!(
        report.events.iter().any(|e| matches!(
            e,
            Event::Replan {
                reason: ReplanReason::Escaped,
                ..
            }
        )),
        "{report:?}"
    );
    // Each escape push passed the escape checks from where it began, and the first one
    // moved the chair along the passage toward the room; no wall was touched.
    let (_, checker) = run_checkers(&library, &room, &with_escape);
    for e in &report.events {
        if let Event::Pushed {
            experience,
            object_start,
            escape: true,
            ..
        } = e
        {
            let from = Se2::new_unchecked(object_start[0], object_start[1], object_start[2]);
            assert_eq!(checker.check_push(*experience, &from), Some(true), "{e:?}");
        }
    }
    assert!(escapes[0][0] > start.x() + 0.05, "{:?}", escapes[0]);
    assert_eq!(out.collisions, 0, "{:?}", out.collision_events);
}

/// The options of the escape tests in the [`passage`] with a guard distance (30 cm) wider
/// than the passage's room either side of the chair (12 cm), and at most 10 re-plans.
fn wide_guard_options(seed: u64) -> exp_lab::run::RunOptions {
    let mut opts = exp_lab::run::RunOptions {
        seed,
        ..exp_lab::run::RunOptions::default()
    };
    opts.execute.max_replans = 10;
    opts.execute.guard_m = 0.3;
    opts
}

/// An escape push that the guard stops ends the run (`end_after_guarded_escape`, the
/// default), where without it the run re-plans and escapes on: the chair in the passage of
/// the test above, with a guard distance (30 cm) that the passage (12 cm either side) is
/// narrower than, so an escape push is watched at its present pose and stopped once the
/// chair comes 5 mm closer to a wall.
#[test]
fn an_escape_push_the_guard_stops_ends_the_run() {
    use exp_behave::execute::{Event, Failure, ReplanReason};
    use exp_lab::run::run;
    let (spec, library) = small_chair_library();
    let (room, start, goal) = passage();
    let mut opts = wide_guard_options(3);
    let guarded_escape = |e: &Event| {
        matches!(
            e,
            Event::Pushed {
                escape: true,
                guarded: true,
                ..
            }
        )
    };
    let mut lib = library.clone();
    let out = run(&spec, &mut lib, &room, start, goal, &opts).unwrap();
    let report = &out.report;
    assert_eq!(report.failure, Some(Failure::EscapeGuarded), "{report:?}");
    let last = report.events.last().unwrap();
    assert!(guarded_escape(last), "{last:?}");
    assert_eq!(
        report.events.iter().filter(|e| guarded_escape(e)).count(),
        1,
        "{report:?}"
    );
    assert_eq!(out.collisions, 0, "{:?}", out.collision_events);

    opts.execute.end_after_guarded_escape = false;
    let mut lib = library.clone();
    let out = run(&spec, &mut lib, &room, start, goal, &opts).unwrap();
    let events = &out.report.events;
    let at = events.iter().position(guarded_escape).unwrap();
    assert!(
        matches!(
            events.get(at + 1),
            Some(Event::Replan {
                reason: ReplanReason::Guarded,
                ..
            })
        ),
        "{:?}",
        &events[at..]
    );
}

/// No escape push uses an experience the guard stopped since the object's last unguarded
/// push (`escape_avoids_guarded`, the default): the chair in the passage with the 30 cm
/// guard of the test above, escaping on after guarded escapes
/// (`end_after_guarded_escape` off). Without the rule an escape push repeats the
/// experience just stopped. (Here the repeats crawl the chair out of the passage and the
/// run without the rule reaches the goal: a guard wider than the passage stops pushes
/// that head along it.)
#[test]
fn an_escape_push_does_not_repeat_an_experience_the_guard_just_stopped() {
    use exp_behave::execute::Event;
    use exp_lab::run::run;
    let (spec, library) = small_chair_library();
    let (room, start, goal) = passage();
    let mut opts = wide_guard_options(5);
    opts.execute.end_after_guarded_escape = false;
    // The escape pushes that used an experience stopped since the last unguarded push, how
    // many escape pushes were made, and whether the run reached the goal.
    let repeats = |avoid: bool| {
        let mut opts = opts.clone();
        opts.execute.escape_avoids_guarded = avoid;
        let mut lib = library.clone();
        let out = run(&spec, &mut lib, &room, start, goal, &opts).unwrap();
        assert_eq!(out.collisions, 0, "{:?}", out.collision_events);
        let mut stopped: Vec<u32> = Vec::new();
        let (mut repeated, mut escapes) = (0, 0);
        for e in &out.report.events {
            if let Event::Pushed {
                experience,
                escape,
                guarded,
                ..
            } = e
            {
                escapes += usize::from(*escape);
                repeated += usize::from(*escape && stopped.contains(experience));
                if *guarded {
                    stopped.push(*experience);
                } else {
                    stopped.clear();
                }
            }
        }
        (repeated, escapes, out.report.success)
    };
    let (repeated, escapes, _) = repeats(true);
    assert!(escapes >= 2, "{escapes} escape pushes");
    assert_eq!(repeated, 0, "of {escapes} escape pushes");
    let (repeated, escapes, success) = repeats(false);
    // What the rule costs here: the repeats crawl the chair out, to the goal.
    assert!(success, "without the rule");
    assert!(
        repeated > 0,
        "none of {escapes} escape pushes without the rule"
    );
}

#[test]
fn a_search_out_of_budget_where_the_object_rests_is_followed_by_an_escape_push() {
    use exp_behave::execute::{Event, Failure};
    use exp_lab::run::{RunOptions, run};
    let (spec, library) = small_chair_library();
    // The chair in the open, 1.5 m from a wall ahead; every search is cut off after one
    // sample, before it can reach the goal or try every push from the start. A search that
    // runs out of its budget from where the object rests found no way on, as one whose
    // tree cannot grow: an escape push moves the object instead of the run ending.
    let room = map("[[obstacles]]\nkind = \"box\"\ncenter = [4.0, 3.0]\nsize = [0.2, 4.0]\n");
    let start: Se2<Global, Object> = Se2::new(2.0, 3.0, 0.0).unwrap();
    let goal: Se2<Global, Object> = Se2::new(7.0, 3.0, 0.0).unwrap();
    let mut opts = RunOptions {
        seed: 5,
        escape_sigma: None,
        ..RunOptions::default()
    };
    opts.planner.max_iterations = Some(1);
    opts.execute.max_replans = 3;
    let mut lib = library.clone();
    let out = run(&spec, &mut lib, &room, start, goal, &opts).unwrap();
    assert_eq!(out.report.pushes, 0, "{:?}", out.report);
    assert!(
        matches!(&out.report.failure, Some(Failure::NoPlan { reason }) if reason.contains("1 iterations")),
        "{:?}",
        out.report.failure
    );

    let with_escape = RunOptions {
        escape_sigma: RunOptions::default().escape_sigma,
        ..opts
    };
    let mut lib = library.clone();
    let out = run(&spec, &mut lib, &room, start, goal, &with_escape).unwrap();
    let escapes = out
        .report
        .events
        .iter()
        .filter(|e| matches!(e, Event::Pushed { escape: true, .. }))
        .count();
    assert!(escapes >= 1, "{:?}", out.report);
    assert_eq!(out.collisions, 0, "{:?}", out.collision_events);
    // Every escape is followed by a re-plan, and the re-plan limit still ends the run.
    assert!(out.report.replans <= 3 + 1, "{:?}", out.report);
    assert!(
        !out.report.success && out.report.failure.is_some(),
        "{:?}",
        out.report
    );
}

/// The simulated robot (its velocity servo lags and limits acceleration in its own frame)
/// follows a straight transit segment that turns it through 1 rad: turning on the spot
/// first, it stays within a centimetre of the segment; turning while it drives, its
/// velocity swings several centimetres off it, more than the transit's 3 cm clearance
/// from the furniture.
/// How far the robot at `p` is from the segment between `a` and `b`, metres.
fn off_segment<R>(p: &Se2<Global, R>, a: &Se2<Global, R>, b: &Se2<Global, R>) -> f64 {
    let (p, pa, pb) = (p.position(), a.position(), b.position());
    let ab = pb - pa;
    let t = ((p - pa).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (p - (pa + ab * t)).norm()
}

#[test]
fn the_robot_drives_transit_segments_straight_when_it_turns_first() {
    use exp_behave::control::{DriveConfig, follow_path};
    use exp_core::Robot;
    let spec = exp_sim::ObjectSpec::builtin("chair").unwrap();
    let deviation = |cfg: &DriveConfig| {
        let mut world =
            exp_sim::SimWorld::new(&spec, None, exp_sim::SimConfig::default(), 1).unwrap();
        world
            .set_object_pose(&Se2::<Global, Object>::new(8.0, 8.0, 0.0).unwrap())
            .unwrap();
        let a = Se2::<Global, Robot>::new(1.0, 1.0, 1.91).unwrap();
        let b = Se2::<Global, Robot>::new(3.93, 1.64, 0.87).unwrap();
        world.set_robot_pose(&a).unwrap();
        let mut worst = 0.0_f64;
        let mut observer = |obs: &exp_core::Observation, _: &exp_core::Action| {
            worst = worst.max(off_segment(&obs.robot, &a, &b));
        };
        assert!(follow_path(&mut world, &[a, b], cfg, &mut observer).unwrap());
        worst
    };
    let straight = deviation(&DriveConfig::default());
    let swinging = deviation(&DriveConfig {
        turn_in_place_rad: std::f64::consts::PI,
        ..DriveConfig::default()
    });
    eprintln!("off the segment: {straight} m turning first, {swinging} m turning while driving");
    assert!(
        straight < 0.01,
        "turning first: {straight} m off the segment"
    );
    assert!(
        swinging > 0.015 && swinging > 3.0 * straight,
        "turning while driving: {swinging} m off the segment"
    );
}

/// A robot standing beside the object (too close to turn on the spot) leaves along its
/// first segment without turning, turns where its disc is clear, and keeps to the segment:
/// it neither touches the object nor swings off the way as it does turning while it drives.
#[test]
fn a_robot_beside_the_object_leaves_straight_and_turns_once_clear() {
    use exp_behave::control::{DriveConfig, follow_path_guarded, follow_path_leaving};
    use exp_core::{Robot, World as _};
    let spec = exp_sim::ObjectSpec::builtin("tray-cart").unwrap();
    let sim = exp_sim::SimConfig::default();
    let (r_object, r_robot) = (
        spec.footprint().bounding_radius(),
        sim.robot.footprint.bounding_radius(),
    );
    let object = Se2::<Global, Object>::new(5.0, 5.0, 0.0).unwrap();
    // Behind the cart's short side, 3 cm from it, facing it; the way out runs back and
    // off to the side, 3.7 m, turning through 1 rad.
    let a = Se2::<Global, Robot>::new(5.0 - 0.45 - 0.25 - 0.03, 5.0, 0.0).unwrap();
    let b = Se2::<Global, Robot>::new(a.x() - 1.2, a.y() + 3.5, 1.0).unwrap();
    let clear = |p: &Se2<Global, Robot>| {
        (p.position() - object.position()).norm() > r_object + r_robot + 0.05
    };
    assert!(!clear(&a));
    // Some(fits): leaving, the footprint fitting everywhere or nowhere; None: the old way.
    let run = |leave: Option<bool>| {
        let mut world = exp_sim::SimWorld::new(&spec, None, sim.clone(), 3).unwrap();
        world.set_object_pose(&object).unwrap();
        world.set_robot_pose(&a).unwrap();
        let mut worst = 0.0_f64;
        let mut observer = |obs: &exp_core::Observation, _: &exp_core::Action| {
            worst = worst.max(off_segment(&obs.robot, &a, &b));
        };
        let drive = DriveConfig::default();
        let followed = if let Some(fit) = leave {
            let fits = |_: &Se2<Global, Robot>| fit;
            follow_path_leaving(
                &mut world,
                &[a, b],
                &drive,
                clear,
                fits,
                &mut observer,
                |_| false,
            )
        } else {
            // The old way: turning while it drives the first segment.
            let away = DriveConfig {
                turn_in_place_rad: std::f64::consts::PI,
                ..drive
            };
            follow_path_guarded(&mut world, &[a, b], &away, &mut observer, |_| false)
        }
        .unwrap();
        assert_eq!(followed, exp_behave::control::Followed::Reached);
        let moved = world.observe().object.distance(&object);
        (worst, moved)
    };
    let (worst, moved) = run(Some(true));
    assert!(worst < 0.01, "{worst} m off the segment");
    assert!(moved < 1e-6, "the object moved {moved} m");
    // Where leaving straight would not fit, it leaves the old way, turning as it drives
    // (and here its corner brushes the cart: 1.8 mm).
    let (swing, brushed) = run(None);
    assert_eq!(run(Some(false)), (swing, brushed));
    assert!(
        swing > 0.015 && swing > 3.0 * worst,
        "turning while driving: {swing} m off, leaving {worst} m"
    );
}

/// The benchmark's problems and worlds are keyed by the object's and the map's names: a run
/// over fewer objects and maps gives each of its trials the problem, world and result it
/// has in the full run.
#[test]
fn a_run_over_fewer_objects_and_maps_reproduces_those_trials_of_the_full_run() {
    use exp_lab::eval::{EvalConfig, Subject, TrialResult, Variant, evaluate};
    let (spec, library) = small_chair_library();
    let mut second = spec.clone();
    second.name = "chair-b".to_owned();
    let mut second_library = library.clone();
    second_library.object.clone_from(&second.name);
    let subjects = [
        Subject { spec, library },
        Subject {
            spec: second,
            library: second_library,
        },
    ];
    let mut open = map("");
    open.name = "open".to_owned();
    let mut posts = map(
        "[[obstacles]]\nkind = \"circle\"\ncenter = [5.0, 3.0]\nradius = 0.5\n\
         [[obstacles]]\nkind = \"box\"\ncenter = [2.5, 1.5]\nsize = [0.6, 0.6]\n",
    );
    posts.name = "posts".to_owned();
    let cfg = EvalConfig {
        trials: 2,
        min_distance_m: 3.0,
        variants: vec![Variant::Full],
        ..EvalConfig::default()
    };
    // What a trial is and how it went; not its planning times.
    let key = |r: &TrialResult| {
        (
            r.object.clone(),
            r.map.clone(),
            r.trial,
            r.world_seed,
            r.start,
            r.goal,
            r.success,
            r.pushes,
            r.replans,
            r.final_object,
        )
    };
    let full = evaluate(&subjects, &[open, posts.clone()], &cfg, &|| {}).unwrap();
    assert_eq!(full.len(), 8);
    let expected: Vec<_> = full
        .iter()
        .filter(|r| r.object == "chair-b" && r.map == "posts")
        .map(key)
        .collect();
    assert_eq!(expected.len(), 2);
    assert!(full.iter().all(|r| r.pushes > 0), "{full:?}");
    let part = evaluate(&subjects[1..], &[posts], &cfg, &|| {}).unwrap();
    assert_eq!(part.iter().map(key).collect::<Vec<_>>(), expected);
    // Different objects on one map face different worlds.
    assert_ne!(full[4].world_seed, full[0].world_seed);
}

/// Every push reports where the robot started it against where its experience starts,
/// placed on the object: within the drive's tolerances (1 cm, 0.02 rad, plus the last
/// control tick's coasting), and not all exactly there (the figures are measured, not
/// copied from the plan). In open space the robot arrives by the straight drive-in.
#[test]
fn every_push_reports_where_the_robot_started_it() {
    use exp_behave::execute::Event;
    use exp_lab::run::{RunOptions, run};
    let (spec, library) = small_chair_library();
    let room =
        map("[[obstacles]]\nkind = \"box\"\ncenter = [5.0, 3.0]\nsize = [1.0, 1.0]\nyaw = 0.6\n");
    let start: Se2<Global, Object> = Se2::new(1.5, 1.5, 0.0).unwrap();
    let goal: Se2<Global, Object> = Se2::new(8.5, 4.5, 1.0).unwrap();
    let opts = RunOptions {
        seed: 5,
        ..RunOptions::default()
    };
    let drive = opts.execute.drive;
    let mut lib = library.clone();
    let out = run(&spec, &mut lib, &room, start, goal, &opts).unwrap();
    assert!(out.report.pushes > 5, "{:?}", out.report);
    let pushed: Vec<(Option<[f64; 3]>, bool)> = out
        .report
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Pushed {
                robot_start_error,
                drive_in,
                ..
            } => Some((*robot_start_error, *drive_in)),
            _ => None,
        })
        .collect();
    assert_eq!(pushed.len(), out.report.pushes);
    let errors: Vec<[f64; 3]> = pushed.iter().filter_map(|p| p.0).collect();
    assert_eq!(errors.len(), pushed.len());
    // In this open room nearly every push is approached by the slow straight drive-in,
    // whichever planner (the padded ones included) made the plan.
    let drive_ins = pushed.iter().filter(|p| p.1).count();
    assert!(
        drive_ins * 10 >= pushed.len() * 9,
        "{drive_ins} of {} pushes approached by the drive-in",
        pushed.len()
    );
    // The report counts the others.
    assert_eq!(out.report.direct_arrivals, pushed.len() - drive_ins);
    for [forward, left, turned] in &errors {
        assert!(
            forward.hypot(*left) <= drive.pos_tol_m + 0.002,
            "{forward} {left}"
        );
        assert!(turned.abs() <= drive.yaw_tol_rad + 0.005, "{turned}");
    }
    assert!(errors.iter().any(|e| e[0].hypot(e[1]) > 1e-4), "{errors:?}");
}

/// A re-plan plans back onto the plan it leaves ([`ExecuteConfig::rejoin_m`]): some plan
/// of the run ends with the steps of the plan before it from some step on, after pushes
/// of its own; with rejoining off, every re-plan is a fresh search whose steps are its
/// own.
///
/// [`ExecuteConfig::rejoin_m`]: exp_behave::execute::ExecuteConfig::rejoin_m
#[test]
fn a_replan_rejoins_the_plan_it_leaves_unless_turned_off() {
    use exp_lab::run::{RunOptions, run};
    let (spec, library) = small_chair_library();
    let (room, start, goal) = corridor();
    // The plans of a run that end with a later part of the plan before them.
    let rejoined = |rejoin_m: f64| {
        let mut opts = RunOptions {
            seed: 7,
            ..RunOptions::default()
        };
        opts.execute.rejoin_m = rejoin_m;
        let mut lib = library.clone();
        let out = run(&spec, &mut lib, &room, start, goal, &opts).unwrap();
        let plans = &out.report.plans;
        assert!(plans.len() > 1, "rejoin {rejoin_m}: no re-plan to look at");
        let tol_m = opts.execute.goal_tolerance_m;
        let tol_rad = opts.execute.goal_tolerance_rad;
        let found = plans
            .windows(2)
            .filter(|w| {
                let (before, after) = (&w[0].steps, &w[1].steps);
                (1..before.len()).any(|j| {
                    let tail = &before[j..];
                    let Some(prefix) = after.len().checked_sub(tail.len()) else {
                        return false;
                    };
                    let joined = &after[prefix..];
                    // The steps of the plan before from step j on (the first without its
                    // transit, which came from where that plan's previous push left the
                    // robot), after pushes of its own, if any, that end within the goal
                    // tolerance of where step j starts.
                    joined[0].experience == tail[0].experience
                        && joined[0].object_start == tail[0].object_start
                        && joined[0].robot_path == tail[0].robot_path
                        && joined[0].transit.is_empty()
                        && joined[1..] == tail[1..]
                        && after[..prefix].last().is_none_or(|s| {
                            let end = s.expected.mean();
                            end.distance(&tail[0].object_start) <= tol_m + 1e-9
                                && end.angle_to(&tail[0].object_start) <= tol_rad + 1e-9
                        })
                })
            })
            .count();
        // The report counts them as they are made.
        assert_eq!(found, out.report.rejoins, "rejoin {rejoin_m}");
        found
    };
    assert!(rejoined(1.0) > 0);
    assert_eq!(rejoined(0.0), 0);
}
