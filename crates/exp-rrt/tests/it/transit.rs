//! Robot transits with the straight-line extender.

use exp_core::na::{Isometry2, Point2};
use exp_core::parry2d::shape::SharedShape;
use exp_core::rng::rng_from_seed;
use exp_core::{Global, Robot, Se2};
use exp_rrt::collision::MapChecker;
use exp_rrt::transit::{
    DiscSpace, TRANSIT_END_ZONE_M, TransitConfig, plan_disc_path, polyline_poses,
};

use crate::common::{shipped_maps, small_map};

#[test]
fn transits_avoid_obstacles_and_the_object() {
    let map = small_map();
    let checker = MapChecker::new(&map);
    let object = SharedShape::cuboid(0.33, 0.33);
    let object_iso = Isometry2::translation(2.0, 3.0);
    let (a, b) = (Point2::new(1.2, 3.0), Point2::new(2.8, 3.0));
    let space = DiscSpace::for_transit(&checker, 0.25, &object, object_iso, 0.02, &a, &b);
    assert!(!space.segment_free(&a, &b), "straight through the object");
    let path = plan_disc_path(
        &space,
        a,
        b,
        &TransitConfig::default(),
        &mut rng_from_seed(4),
    )
    .unwrap();
    assert!(path.len() >= 3);
    assert!(path.windows(2).all(|w| space.segment_free(&w[0], &w[1])));
    // Shortcutting leaves few waypoints.
    assert!(path.len() <= 6, "{path:?}");
}

#[test]
fn transits_through_the_shipped_maps() {
    use rand::RngExt as _;
    let mut rng = rng_from_seed(77);
    for map in shipped_maps() {
        let checker = MapChecker::new(&map);
        let space = DiscSpace::new(&checker, 0.25, None);
        let mut found = 0;
        let mut tried = 0;
        while tried < 10 {
            let mut free = || loop {
                let p = Point2::new(rng.random_range(0.3..14.7), rng.random_range(0.3..14.7));
                if space.point_free(&p) {
                    break p;
                }
            };
            let (a, b) = (free(), free());
            tried += 1;
            if let Some(path) = plan_disc_path(&space, a, b, &TransitConfig::default(), &mut rng) {
                found += 1;
                assert!(path.windows(2).all(|w| space.segment_free(&w[0], &w[1])));
            }
        }
        // A disc of 0.5 m goes almost anywhere in these maps (a few random points lie in
        // pockets, and the maze needs long paths for 1500 nodes).
        assert!(found >= 7, "{}: {found}/10", map.name);
    }
}

#[test]
fn polyline_poses_turn_smoothly_and_keep_the_ends() {
    let from = Se2::<Global, Robot>::new(0.0, 0.0, 3.0).unwrap();
    let to = Se2::<Global, Robot>::new(2.0, 0.0, -3.0).unwrap();
    let pts = [
        Point2::new(0.0, 0.0),
        Point2::new(1.0, 0.0),
        Point2::new(2.0, 0.0),
    ];
    let poses = polyline_poses(&pts, &from, &to);
    assert_eq!((poses[0], poses[2]), (from, to));
    // Halfway round the short way, through pi.
    assert!((poses[1].theta().abs() - std::f64::consts::PI).abs() < 1e-9);
}

#[test]
fn transits_keep_their_clearance_from_the_object_except_near_their_ends() {
    use exp_core::parry2d::query::distance;
    use exp_core::parry2d::shape::Ball;
    use rand::RngExt as _;
    let map = small_map();
    let checker = MapChecker::new(&map);
    let object = SharedShape::cuboid(0.33, 0.25);
    let mut rng = rng_from_seed(12);
    let clearance = 0.05;
    let mut planned = 0;
    for _ in 0..40 {
        let iso = Isometry2::new(
            exp_core::na::Vector2::new(rng.random_range(1.0..3.0), rng.random_range(1.0..3.5)),
            rng.random_range(-3.0..3.0),
        );
        let ball = Ball::new(0.25);
        let gap = |p: &Point2<f64>| {
            distance(
                &Isometry2::translation(p.x, p.y),
                &ball,
                &iso,
                object.as_ref(),
            )
            .unwrap()
        };
        // Ends all around the object, some touching it (gap 0), some farther than the
        // clearance.
        let end = |rng: &mut exp_core::rng::DetRng| {
            let a: f64 = rng.random_range(-3.2..3.2);
            let r = 0.45 + rng.random_range(0.0..0.4);
            let c = iso.translation.vector;
            Point2::new(c.x + r * a.cos(), c.y + r * a.sin())
        };
        let (a, b) = (end(&mut rng), end(&mut rng));
        let space = DiscSpace::for_transit(&checker, 0.25, &object, iso, clearance, &a, &b);
        if !space.point_free(&a) || !space.point_free(&b) {
            continue;
        }
        let Some(path) = plan_disc_path(&space, a, b, &TransitConfig::default(), &mut rng) else {
            continue;
        };
        planned += 1;
        // Sampled every 5 mm, independently of the capsule query the planner uses: never
        // closer to the object than the clearance, or, within the end zone of an end that
        // is closer, than that end.
        for w in path.windows(2) {
            let n = ((w[1] - w[0]).norm() / 0.005).ceil() as usize;
            for j in 0..=n {
                let p = w[0] + (w[1] - w[0]) * (j as f64 / n.max(1) as f64);
                let least = [a, b]
                    .iter()
                    .filter(|e| (p - **e).norm() <= TRANSIT_END_ZONE_M)
                    .fold(clearance, |l, e| l.min(gap(e)));
                assert!(gap(&p) >= least - 1e-6, "{} < {least} at {p:?}", gap(&p));
            }
        }
    }
    assert!(planned >= 20, "{planned}");
}

#[test]
fn a_segment_grazing_the_object_is_refused_with_a_clearance() {
    let map = small_map();
    let checker = MapChecker::new(&map);
    let object = SharedShape::cuboid(0.3, 0.3);
    let iso = Isometry2::translation(2.0, 3.0);
    // A disc of 0.25 passing 3 cm above the object's top face (y = 3.3).
    let (a, b) = (Point2::new(1.0, 3.58), Point2::new(3.0, 3.58));
    let tight = DiscSpace::for_transit(&checker, 0.25, &object, iso, 0.0, &a, &b);
    let clear = DiscSpace::for_transit(&checker, 0.25, &object, iso, 0.05, &a, &b);
    assert!(tight.segment_free(&a, &b));
    assert!(!clear.segment_free(&a, &b));
    // Its ends are farther than 5 cm from the object; a path around exists.
    let path = plan_disc_path(
        &clear,
        a,
        b,
        &TransitConfig::default(),
        &mut rng_from_seed(2),
    );
    assert!(path.is_some_and(|p| p.len() >= 3));
}

/// Transits keep the obstacle clearance from the map: a robot (a 0.25 m disc) asked to
/// travel along a wall it stands 1 cm from first steps straight away from it, and no
/// point of the path comes closer than the clearance after that first step.
#[test]
fn transits_keep_the_obstacle_clearance_and_escape_a_wall_straight() {
    use exp_rrt::{ExpRrtConfig, ExpRrtPlanner};
    let map = small_map();
    let lib = crate::common::library();
    let cfg = ExpRrtConfig::default();
    let clearance = cfg.transit.obstacle_clearance_m;
    assert!(clearance > 0.0);
    let planner = ExpRrtPlanner::new(&lib, &map, cfg).unwrap();
    let checker = MapChecker::new(&map);
    // The wall's left face is at x = 3.85; the object is far away.
    let object = Se2::<Global, exp_core::Object>::new(1.0, 5.0, 0.0).unwrap();
    let x = 3.85 - 0.25 - 0.01;
    let from = Se2::<Global, Robot>::new(x, 0.8, 0.0).unwrap();
    let to = Se2::<Global, Robot>::new(x, 3.2, 1.0).unwrap();
    let path = planner
        .plan_transit(&from, &to, &object, &mut rng_from_seed(3))
        .unwrap();
    assert!(path.len() >= 4, "escape, travel, approach: {path:?}");
    // The escape and the approach hold the end's heading.
    assert_eq!(path[1].theta(), from.theta());
    assert_eq!(path[path.len() - 2].theta(), to.theta());
    let grown = 0.25 + clearance - 1e-6;
    for w in path[1..path.len() - 1].windows(2) {
        let (a, b) = (w[0].position(), w[1].position());
        assert!(
            !checker.segment_collides(&a, &b, grown),
            "segment {a:?}-{b:?} comes within {clearance} m of the wall"
        );
    }
    // Without the clearance the straight segment along the wall is taken as it is.
    let bare = ExpRrtConfig {
        transit: TransitConfig {
            obstacle_clearance_m: 0.0,
            ..TransitConfig::default()
        },
        ..ExpRrtConfig::default()
    };
    let planner = ExpRrtPlanner::new(&lib, &map, bare).unwrap();
    let path = planner
        .plan_transit(&from, &to, &object, &mut rng_from_seed(3))
        .unwrap();
    assert_eq!(path.len(), 2);
}

/// Guided transit trees ([`TransitConfig::guide`]) drive the robot along the short way
/// round: over random pairs in the shipped maps that need a tree, the guided paths are
/// within a fifth of the free-space route's length on average, and shorter than the
/// uniform trees' paths.
#[test]
fn guided_transits_take_the_short_way_round() {
    use exp_rrt::guide::GuideField;
    use rand::RngExt as _;
    let uniform_config = TransitConfig {
        guide: None,
        ..TransitConfig::default()
    };
    let length = |p: &[Point2<f64>]| p.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>();
    let mut rng = rng_from_seed(5);
    let (mut guided_ratio, mut uniform_ratio, mut n) = (0.0, 0.0, 0usize);
    for map in shipped_maps() {
        let checker = MapChecker::new(&map);
        let space = DiscSpace::new(&checker, 0.25, None).with_obstacle_clearance(0.03);
        let mut pairs = 0;
        while pairs < 6 {
            let mut free = || loop {
                let p = Point2::new(rng.random_range(0.3..14.7), rng.random_range(0.3..14.7));
                if space.point_free(&p) {
                    break p;
                }
            };
            let (a, b) = (free(), free());
            if space.segment_free(&a, &b) {
                continue;
            }
            let route = GuideField::new(&checker, b, 0.28, 0.1).cost(a);
            if !route.is_finite() {
                continue;
            }
            let guided = plan_disc_path(&space, a, b, &TransitConfig::default(), &mut rng);
            let uniform = plan_disc_path(&space, a, b, &uniform_config, &mut rng);
            let (Some(g), Some(u)) = (guided, uniform) else {
                continue;
            };
            assert!(g.windows(2).all(|w| space.segment_free(&w[0], &w[1])));
            guided_ratio += length(&g) / route;
            uniform_ratio += length(&u) / route;
            n += 1;
            pairs += 1;
        }
    }
    let (g, u) = (guided_ratio / n as f64, uniform_ratio / n as f64);
    eprintln!("mean length / route: guided {g:.3}, uniform {u:.3} over {n} pairs");
    assert!(g < 1.2, "guided {g}, uniform {u}");
    assert!(g < u, "guided {g}, uniform {u}");
}
