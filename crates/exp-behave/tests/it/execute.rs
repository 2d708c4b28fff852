//! Execution over the toy world: guarded pushes.

use exp_behave::execute::{Event, ExecuteConfig, ReplanReason, execute};
use exp_behave::explore::ExploreConfig;
use exp_core::rng::rng_from_seed;
use exp_core::{Footprint, Global, Library, Map, Object, Robot, Se2, World as _};
use exp_rrt::{ExpRrtConfig, ExpRrtPlanner};

use crate::toy::{OBJECT_R, ROBOT_R, Toy, explore_coasting_toy};

/// The toy worlds' exploration: 16 pushes (8 directions, 1 s and 2 s), `replays` each.
fn toy_explore(replays: usize) -> ExploreConfig {
    ExploreConfig {
        directions: 8,
        durations_secs: vec![1.0, 2.0],
        turns: vec![],
        replays,
        ..ExploreConfig::default()
    }
}

/// A library learned with [`toy_explore`] in a toy world without slip whose object rolls
/// on for `coast_secs` after the robot stops.
fn toy_library(replays: usize, coast_secs: f64) -> Library {
    let mut lib = Library::new(
        "toy",
        Footprint::circle(OBJECT_R).unwrap(),
        Footprint::circle(ROBOT_R).unwrap(),
    );
    lib.experiences = explore_coasting_toy(&toy_explore(replays), 5, 0.0, coast_secs).experiences;
    lib
}

/// A library learned in a toy world without slip: every push goes straight ahead.
fn straight_library() -> Library {
    toy_library(3, 0.0)
}

/// A library learned in a toy world whose object rolls on for `coast_secs`, one replay
/// per push.
fn coasting_library(coast_secs: f64) -> Library {
    toy_library(1, coast_secs)
}

/// The lowest clearance of the object and of the robot from the wall over a run in a toy
/// world whose object slips sideways toward the wall (which the toy object passes through,
/// so contact shows as zero clearance), the re-plans the guard made, how far the stopped
/// push that went farthest moved the object, and the guarded stops after which the run
/// went on along its plan.
fn run_beside_a_wall(
    guard_m: f64,
    lookahead_s: Option<f64>,
    coast_secs: f64,
    track_after_guard: bool,
) -> (f64, f64, usize, f64, usize) {
    let library = straight_library();
    // A wall 0.15 m beside the object (its centre line 0.45 m from the wall's face).
    let map = Map::from_toml_str(
        "name = \"wall\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [10.0, 4.0]\n\
         [[obstacles]]\nkind = \"polygon\"\npoints = [[0.5, 1.65], [9.5, 1.65], [9.5, 1.85], [0.5, 1.85]]\n",
    )
    .unwrap();
    // The robot kept farther from the wall along pushes than the guard distance, as the
    // guard's documentation asks.
    let planner_cfg = ExpRrtConfig {
        max_nodes: 3000,
        push_robot_clearance_m: 0.02,
        ..ExpRrtConfig::default()
    };
    let planner = ExpRrtPlanner::new(&library, &map, planner_cfg).unwrap();
    let start = Se2::<Global, Object>::new(2.0, 1.2, 0.0).unwrap();
    let robot = Se2::<Global, Robot>::new(1.2, 1.2, 0.0).unwrap();
    let goal = Se2::<Global, Object>::new(7.0, 1.2, 0.0).unwrap();
    let mut world = Toy::new(start, robot, 1, 0.0);
    // Pushed along +x, the object drifts 1.2 m toward the wall per metre.
    world.slip = 1.2;
    world.coast_secs = coast_secs;
    let cfg = ExecuteConfig {
        guard_m,
        guard_lookahead_s: lookahead_s,
        max_replans: 12,
        track_after_guard,
        ..ExecuteConfig::default()
    };
    let (mut object_min, mut robot_min) = (f64::INFINITY, f64::INFINITY);
    let mut observer = |o: &exp_core::Observation, _: &exp_core::Action| {
        object_min = object_min.min(planner.object_clearance(&o.object, 1.0));
        robot_min = robot_min.min(planner.robot_clearance(&o.robot, 1.0));
    };
    let mut lib = library.clone();
    let report = execute(
        &mut world,
        &[&planner],
        &mut lib,
        goal,
        &cfg,
        &mut rng_from_seed(3),
        &mut observer,
    )
    .unwrap();
    let guarded = report
        .events
        .iter()
        .filter(|e| {
            matches!(
                e,
                Event::Replan {
                    reason: ReplanReason::Guarded,
                    ..
                }
            )
        })
        .count();
    let (went_on, pushed_on) =
        went_on_after_guard(&report, &planner, cfg.guard_m, track_after_guard);
    let stopped: Vec<f64> = report
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Pushed {
                guarded: true,
                object_start,
                observed,
                ..
            } => Some((observed[0] - object_start[0]).hypot(observed[1] - object_start[1])),
            _ => None,
        })
        .collect();
    // Every stop is followed by a re-plan, by going on, or by the end of the run.
    assert!(
        stopped.len() >= guarded + went_on && stopped.len() <= guarded + went_on + 1,
        "{report:?}"
    );
    // The report counts the stopped pushes, one that ends the run included.
    assert_eq!(report.guarded_pushes, stopped.len(), "{report:?}");
    let farthest = stopped.iter().copied().fold(0.0, f64::max);
    (object_min, robot_min, guarded, farthest, pushed_on)
}

/// Checks what follows each guarded stop in `report`: a re-plan (but for one that ends the
/// run); with `track_after_guard` only after the second stop in a row or with the object
/// resting nearer the wall than the guard distance and its slack. Returns the stops after
/// which the run went on without a re-plan, and those of them after which it pushed again.
fn went_on_after_guard(
    report: &exp_behave::execute::ExecutionReport,
    planner: &ExpRrtPlanner,
    guard_m: f64,
    track_after_guard: bool,
) -> (usize, usize) {
    let (mut went_on, mut pushed_on) = (0, 0);
    for (i, e) in report.events.iter().enumerate() {
        let Event::Pushed {
            guarded: true,
            observed,
            ..
        } = e
        else {
            continue;
        };
        let rest = Se2::<Global, Object>::new(observed[0], observed[1], observed[2]).unwrap();
        let near = planner.object_clearance(&rest, 1.0) < guard_m + 0.005;
        let second = report.events[..i]
            .iter()
            .rev()
            .find(|e| !matches!(e, Event::Planned { .. }))
            .is_some_and(|e| matches!(e, Event::Pushed { guarded: true, .. }));
        match report.events.get(i + 1) {
            None => {}
            Some(Event::Replan {
                reason: ReplanReason::Guarded,
                ..
            }) => assert!(
                !track_after_guard || second || near,
                "a first guarded stop re-planned: {report:?}"
            ),
            // Went on: pushed again, or found no safe push toward the plan.
            Some(next) => {
                assert!(
                    track_after_guard && !second && !near,
                    "went on after the guard: {report:?}"
                );
                went_on += 1;
                pushed_on += usize::from(matches!(next, Event::Pushed { .. }));
            }
        }
    }
    (went_on, pushed_on)
}

/// The planner trusts pushes that go straight; in this world they slide into the wall.
/// Unguarded, execution pushes the object into it; guarded, every push stops short.
#[test]
fn a_guarded_push_stops_short_of_the_wall_an_unguarded_one_runs_into() {
    let (object_min, _, guarded, _, _) = run_beside_a_wall(0.0, Some(0.0), 0.0, false);
    assert_eq!(guarded, 0);
    assert!(
        object_min <= 0.0,
        "unguarded: the object kept {object_min} m"
    );

    // The toy object stops with the robot, so the guard watches where it is only (the
    // look-ahead has a test of its own, with an object that coasts). It moves with the
    // robot and stops with it: it ends at most one control tick past the guard (the push
    // speed, 0.15 m/s, for 0.05 s, and the slip's 1.2 times that sideways: under 1 cm).
    assert_guarded_short_of_the_wall(Some(0.0), 0.0, false);
}

/// Runs [`run_beside_a_wall`] with the default guard distance and checks that the guard
/// stopped some push, that some stopped push still moved the object (a guard that stopped
/// every push at once would pass the rest), that the object kept within a control tick
/// of the guard distance from the wall, and that the robot never touched it.
fn assert_guarded_short_of_the_wall(
    lookahead_s: Option<f64>,
    coast_secs: f64,
    track_after_guard: bool,
) -> usize {
    let guard = ExecuteConfig::default().guard_m;
    let (object_min, robot_min, guarded, farthest, went_on) =
        run_beside_a_wall(guard, lookahead_s, coast_secs, track_after_guard);
    let run = format!(
        "look-ahead {lookahead_s:?}, coast {coast_secs} s, going on after the guard: \
         {track_after_guard}"
    );
    assert!(guarded > 0, "{run}: the guard never stopped a push");
    assert!(
        farthest > 0.05,
        "{run}: no stopped push moved the object ({farthest} m)"
    );
    assert!(
        object_min > guard - 0.01,
        "{run}: the object came to {object_min} m of the wall, the guard is {guard} m"
    );
    assert!(
        robot_min > 0.0,
        "{run}: the robot touched the wall ({robot_min} m)"
    );
    went_on
}

/// With `track_after_guard` (the default), execution goes on along its plan after a
/// guarded stop where the object rests clear of the wall, and re-plans when the next push
/// is stopped too ([`run_beside_a_wall`] checks that law for every stop); where the object
/// rests nearer the wall, and with it off, every stop re-plans. (In this world, whose
/// pushes slide unlike their learned outcomes, going on walks the object into the wall, as
/// the option's documentation says; so the guard's bounds are held with it off, by
/// [`a_guard_that_looks_ahead_stops_a_coasting_object_short_of_the_wall`].)
#[test]
fn after_a_guarded_stop_the_run_goes_on_along_its_plan_where_the_object_rests_clear() {
    assert!(ExecuteConfig::default().track_after_guard);
    let guard = ExecuteConfig::default().guard_m;
    let (_, _, guarded, _, pushed_on) = run_beside_a_wall(guard, Some(1.0), 0.4, true);
    assert!(guarded > 0, "the guard never re-planned");
    assert!(pushed_on > 0, "no guarded stop was followed by a push");
    // An object the guard stops only at its distance rests nearer the wall: re-plans.
    assert_eq!(run_beside_a_wall(guard, Some(0.0), 0.0, true).4, 0);
}

/// An object that rolls on after the robot stops: a guard that watches only where the
/// object is stops the push 1.5 cm from the wall, and the object coasts into it; one that
/// also looks where the object is heading stops it in time.
#[test]
fn a_guard_that_looks_ahead_stops_a_coasting_object_short_of_the_wall() {
    let guard = ExecuteConfig::default().guard_m;
    // The toy object is pushed at about 0.23 m/s (0.15 along, 0.18 toward the wall) and
    // rolls on about 0.4 s times that: some 7 cm toward the wall.
    let coast = 0.4;
    let (blind, _, _, _, _) = run_beside_a_wall(guard, Some(0.0), coast, false);
    assert!(blind <= 0.0, "the object coasted to {blind} m of the wall");
    // Not every push stops at once: looking 1 s ahead at 0.18 m/s toward the wall, a push
    // that starts 15 cm from it still runs a while. (The library of this test was learned
    // without a coast, so the look-ahead is set, not learned.)
    assert_guarded_short_of_the_wall(Some(1.0), coast, false);
}

/// The learned look-ahead is how long the object keeps its speed in the experiences'
/// waits for rest: the toy's coast time constant (its coast is speed times the constant,
/// less the tail the rest test cuts off), 0 for an object that stops with the robot, and
/// nothing for sequences that end at their last command.
#[test]
fn the_guard_learns_how_long_the_object_rolls_on() {
    use exp_behave::execute::learned_lookahead_s;
    let library = coasting_library;
    // The toy moves before its speed decays, so its coast is speed times the constant
    // plus half a step.
    let dt = toy_explore(1).dt_secs;
    for coast_secs in [0.3, 0.6] {
        let learned = learned_lookahead_s(&library(coast_secs)).unwrap();
        assert!(
            learned > 0.85 * coast_secs && learned <= coast_secs + dt / 2.0 + 1e-9,
            "coast {coast_secs} s: learned {learned} s"
        );
    }
    let still = learned_lookahead_s(&library(0.0)).unwrap();
    assert!(still.abs() < 1e-9, "no coast: learned {still} s");
    // A library whose sequences stop at their last command records no coast.
    let mut cut = library(0.3);
    for e in &mut cut.experiences {
        let end = e.sequence.commands_end().unwrap();
        e.sequence =
            exp_core::Sequence::new(e.sequence.dt_secs(), e.sequence.samples()[..end].to_vec())
                .unwrap();
    }
    assert_eq!(learned_lookahead_s(&cut), None);
}

/// By default the guard looks [`LOOKAHEAD_FACTOR`] times the learned coast ahead, and
/// the report says how far; with the guard off, it reports 0.
#[test]
fn the_guard_looks_ahead_twice_the_learned_coast_by_default() {
    use exp_behave::execute::{LOOKAHEAD_FACTOR, learned_lookahead_s};
    let coast = 0.3;
    let library = coasting_library(coast);
    let learned = learned_lookahead_s(&library).unwrap();
    assert!(learned > 0.2, "learned {learned} s");
    let map = Map::from_toml_str("name = \"open\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [6.0, 4.0]\n")
        .unwrap();
    let planner = ExpRrtPlanner::new(&library, &map, ExpRrtConfig::default()).unwrap();
    let start = Se2::<Global, Object>::new(2.0, 2.0, 0.0).unwrap();
    let robot = Se2::<Global, Robot>::new(1.2, 2.0, 0.0).unwrap();
    let goal = Se2::<Global, Object>::new(3.0, 2.0, 0.0).unwrap();
    let run = |guard_m: f64| {
        let mut world = Toy::new(start, robot, 1, 0.0);
        world.coast_secs = coast;
        let cfg = ExecuteConfig {
            guard_m,
            max_replans: 2,
            ..ExecuteConfig::default()
        };
        execute(
            &mut world,
            &[&planner],
            &mut library.clone(),
            goal,
            &cfg,
            &mut rng_from_seed(3),
            &mut |_: &exp_core::Observation, _: &exp_core::Action| {},
        )
        .unwrap()
        .guard_lookahead_s
    };
    let reported = run(ExecuteConfig::default().guard_m);
    assert!(
        (reported - LOOKAHEAD_FACTOR * learned).abs() < 1e-12,
        "reported {reported} s, learned {learned} s"
    );
    assert_eq!(run(0.0), 0.0);
}

/// Settings execution cannot work with are refused before anything moves.
#[test]
fn bad_guard_approach_and_rejoin_settings_are_refused() {
    let library = straight_library();
    let map =
        Map::from_toml_str("name = \"open\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [10.0, 4.0]\n")
            .unwrap();
    let planner = ExpRrtPlanner::new(&library, &map, ExpRrtConfig::default()).unwrap();
    let start = Se2::<Global, Object>::new(2.0, 2.0, 0.0).unwrap();
    let robot = Se2::<Global, Robot>::new(1.2, 2.0, 0.0).unwrap();
    let goal = Se2::<Global, Object>::new(7.0, 2.0, 0.0).unwrap();
    let bad = [
        (
            ExecuteConfig {
                guard_m: f64::NAN,
                ..ExecuteConfig::default()
            },
            "guard_m",
        ),
        (
            ExecuteConfig {
                guard_m: -0.01,
                ..ExecuteConfig::default()
            },
            "guard_m",
        ),
        (
            ExecuteConfig {
                guard_lookahead_s: Some(f64::INFINITY),
                ..ExecuteConfig::default()
            },
            "guard_lookahead_s",
        ),
        (
            ExecuteConfig {
                guard_lookahead_s: Some(-1.0),
                ..ExecuteConfig::default()
            },
            "guard_lookahead_s",
        ),
        (
            ExecuteConfig {
                approach_m: -0.25,
                ..ExecuteConfig::default()
            },
            "approach_m",
        ),
        (
            ExecuteConfig {
                approach_speed: 0.0,
                ..ExecuteConfig::default()
            },
            "approach_speed",
        ),
        (
            ExecuteConfig {
                approach_speed: f64::NAN,
                ..ExecuteConfig::default()
            },
            "approach_speed",
        ),
        (
            ExecuteConfig {
                rejoin_m: f64::NAN,
                ..ExecuteConfig::default()
            },
            "rejoin_m",
        ),
        (
            ExecuteConfig {
                rejoin_max_nodes: 1,
                ..ExecuteConfig::default()
            },
            "rejoin_max_nodes",
        ),
    ];
    for (cfg, field) in bad {
        let mut world = Toy::new(start, robot, 1, 0.0);
        let mut lib = library.clone();
        let err = execute(
            &mut world,
            &[&planner],
            &mut lib,
            goal,
            &cfg,
            &mut rng_from_seed(1),
            &mut |_: &exp_core::Observation, _: &exp_core::Action| {},
        )
        .unwrap_err();
        let text = err.to_string();
        assert!(text.contains(field), "{text}");
        assert_eq!(world.observe().object, start, "{text}");
    }
}
