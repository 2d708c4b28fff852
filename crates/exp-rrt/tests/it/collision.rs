//! The accelerated map checker answers exactly what `Map::collides` answers.

use exp_core::{Footprint, Global, Object, Se2};
use exp_rrt::collision::{MapChecker, PlacedShape};
use proptest::prelude::*;

use crate::common::shipped_maps;

fn footprints() -> Vec<Footprint> {
    vec![
        Footprint::rectangle(0.66, 0.66).unwrap(),
        Footprint::circle(0.25).unwrap(),
        // A compound: a seat and an offset disc (a chair's base).
        Footprint {
            parts: vec![
                exp_core::ConvexPart::Polygon {
                    points: vec![[-0.3, -0.25], [0.35, -0.25], [0.35, 0.25], [-0.3, 0.25]],
                },
                exp_core::ConvexPart::Circle {
                    center: [-0.2, 0.0],
                    radius: 0.3,
                },
            ],
        },
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn checker_equals_brute_force(
        map_index in 0usize..6,
        foot in 0usize..3,
        poses in proptest::collection::vec((-0.5..15.5f64, -0.5..15.5f64, exp_core::strategies::angle()), 200),
    ) {
        let maps = shipped_maps();
        let map = &maps[map_index % maps.len()];
        let fp = &footprints()[foot];
        let checker = MapChecker::new(map);
        let placed = PlacedShape::new(fp);
        let mut hits = 0;
        for (x, y, t) in poses {
            let pose = Se2::<Global, Object>::new_unchecked(x, y, t);
            let want = map.collides(fp, &pose);
            hits += usize::from(want);
            prop_assert_eq!(checker.collides(&placed, pose.isometry()), want, "{:?} in {}", pose, map.name);
        }
        // The shipped maps are cluttered: random poses hit something fairly often.
        prop_assert!(hits > 0);
    }
}

/// The benchmark's elongated footprints (the tray cart's, the shopping cart's tapered
/// basket, each also grown as the padded planners grow them) and this file's square and
/// compound (its disc has no cover).
fn covered_footprints() -> Vec<Footprint> {
    let tray = Footprint::rectangle(0.9, 0.55).unwrap();
    let basket = Footprint {
        parts: vec![exp_core::ConvexPart::Polygon {
            points: vec![[-0.5, -0.28], [0.5, -0.24], [0.5, 0.24], [-0.5, 0.28]],
        }],
    };
    let [square, _disc, compound]: [Footprint; 3] = footprints().try_into().unwrap();
    vec![
        tray.inflated(0.15),
        basket.inflated(0.03),
        tray,
        basket,
        square,
        compound,
    ]
}

/// The two discs of a cover hold every point of the shape, and each is smaller than the
/// bounding disc; a disc-like shape has none.
#[test]
fn a_cover_holds_its_shape() {
    use exp_core::na::Point2;
    let mut rng = exp_core::rng::rng_from_seed(3);
    for fp in covered_footprints() {
        let placed = PlacedShape::new(&fp);
        let cover = placed
            .cover()
            .unwrap_or_else(|| panic!("no cover for {fp:?}"));
        for (_, r) in cover {
            assert!(r < placed.radius, "{r} against {}", placed.radius);
        }
        let local = placed.shape.compute_local_aabb();
        let mut inside = 0;
        for _ in 0..20_000 {
            let p = Point2::new(
                rng.random_range(local.mins.x..=local.maxs.x),
                rng.random_range(local.mins.y..=local.maxs.y),
            );
            if !placed.shape.contains_local_point(&p) {
                continue;
            }
            inside += 1;
            assert!(
                cover.iter().any(|(c, r)| (p - c).norm() <= *r),
                "{p:?} of {fp:?} lies outside {cover:?}"
            );
        }
        assert!(inside > 5_000, "{inside}");
    }
    // The tray cart's: the halves of 0.9 m x 0.55 m.
    let tray = PlacedShape::new(&Footprint::rectangle(0.9, 0.55).unwrap());
    let [(a, ra), (b, rb)] = tray.cover().unwrap();
    assert!((a.x + 0.225).abs() < 1e-12 && (b.x - 0.225).abs() < 1e-12 && a.y == 0.0);
    assert!((ra - 0.225_f64.hypot(0.275)).abs() < 1e-12 && ra == rb);
    assert!(
        PlacedShape::new(&Footprint::circle(0.25).unwrap())
            .cover()
            .is_none()
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Where the field shows a cover clear, the exact test finds nothing: the placements
    /// it settles (furniture within the bounding disc) are free; and the checker, which
    /// asks the cover, answers what the map answers everywhere. Poses stay 1 m inside
    /// the bounds, which the cover does not test.
    #[test]
    fn a_clear_cover_means_a_free_placement(
        map_index in 0usize..6,
        foot in 0usize..6,
        poses in proptest::collection::vec((1.0..14.0f64, 1.0..14.0f64, exp_core::strategies::angle()), 400),
    ) {
        let maps = shipped_maps();
        let map = &maps[map_index % maps.len()];
        let fp = &covered_footprints()[foot];
        let checker = MapChecker::new(map);
        let placed = PlacedShape::new(fp);
        let mut settled = 0;
        for (x, y, t) in poses {
            let pose = Se2::<Global, Object>::new_unchecked(x, y, t);
            prop_assert_eq!(checker.collides(&placed, pose.isometry()), map.collides(fp, &pose));
            if !checker.cover_clear(&placed, pose.isometry()) {
                continue;
            }
            prop_assert!(!map.collides(fp, &pose), "{:?} in {}", pose, map.name);
            settled += usize::from(checker.clearance_lower_bound(x, y) <= placed.radius);
        }
        // Somewhere on the way the cover settles what the bounding disc does not.
        prop_assert!(settled > 0, "{}", map.name);
    }
}

#[test]
fn a_segment_hits_what_its_discs_hit() {
    use exp_core::na::Point2;
    let maps = shipped_maps();
    let disc = Footprint::circle(0.25).unwrap();
    let mut rng = exp_core::rng::rng_from_seed(9);
    for map in &maps {
        let checker = MapChecker::new(map);
        for _ in 0..300 {
            let a = Point2::new(rng.random_range(0.3..14.7), rng.random_range(0.3..14.7));
            let b = Point2::new(rng.random_range(0.3..14.7), rng.random_range(0.3..14.7));
            let sampled = (0..=200).any(|k| {
                let p = a + (b - a) * (f64::from(k) / 200.0);
                map.collides(&disc, &Se2::<Global, Object>::new_unchecked(p.x, p.y, 0.0))
            });
            if sampled {
                assert!(
                    checker.segment_collides(&a, &b, 0.25),
                    "{a:?}-{b:?} in {}",
                    map.name
                );
            }
        }
    }
}

/// The exact distance from a point to the map's obstacles (not its bounds), by parry2d.
fn obstacle_distance(map: &exp_core::Map, x: f64, y: f64) -> f64 {
    use exp_core::na::Point2;
    map.shapes()
        .iter()
        .map(|(iso, shape)| shape.distance_to_point(iso, &Point2::new(x, y), true))
        .fold(f64::INFINITY, f64::min)
}

/// The exact capsule test `segment_collides` accelerates: the swept disc's box leaves the
/// bounds, or the capsule touches an obstacle.
fn capsule_collides(
    map: &exp_core::Map,
    a: &exp_core::na::Point2<f64>,
    b: &exp_core::na::Point2<f64>,
    r: f64,
) -> bool {
    use exp_core::na::Isometry2;
    use exp_core::parry2d::shape::Capsule;
    let (lo, hi) = (map.bounds.min, map.bounds.max);
    if a.x.min(b.x) - r < lo[0]
        || a.y.min(b.y) - r < lo[1]
        || a.x.max(b.x) + r > hi[0]
        || a.y.max(b.y) + r > hi[1]
    {
        return true;
    }
    let capsule = Capsule::new(*a, *b, r);
    map.shapes().iter().any(|(iso, shape)| {
        exp_core::shapes_intersect(&Isometry2::identity(), &capsule, iso, shape.as_ref())
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// The clearance field only ever under-estimates: its bound at a point never exceeds
    /// the exact distance to the nearest obstacle. And it is informative: away from the
    /// furniture it is most of that distance.
    #[test]
    fn clearance_bound_never_exceeds_the_true_distance(
        map_index in 0usize..6,
        points in proptest::collection::vec((-0.5..15.5f64, -0.5..15.5f64), 300),
    ) {
        let maps = shipped_maps();
        let map = &maps[map_index % maps.len()];
        let checker = MapChecker::new(map);
        let mut informative = 0;
        for (x, y) in points {
            let bound = checker.clearance_lower_bound(x, y);
            let exact = obstacle_distance(map, x, y);
            prop_assert!(bound >= 0.0);
            prop_assert!(bound <= exact, "bound {} > distance {} at ({}, {}) in {}", bound, exact, x, y, map.name);
            // The slack: the half-diagonals of 4 cm cells, twice on each side (the query's
            // cell and the obstacle's, in the subtraction and in the transform itself).
            if exact > 0.2 && exact.is_finite() && x > 0.0 && y > 0.0 && x < 15.0 && y < 15.0 {
                let slack = 4.0 * 0.02 * std::f64::consts::SQRT_2;
                prop_assert!(bound >= exact - slack - 1e-9, "bound {} far below {} at ({}, {})", bound, exact, x, y);
                informative += 1;
            }
        }
        prop_assert!(informative > 0);
    }

    /// The swept-disc test answers what the exact capsule test answers, with the clearance
    /// field's shortcut taken wherever it applies.
    #[test]
    fn segment_check_equals_the_exact_capsule_test(
        map_index in 0usize..6,
        segments in proptest::collection::vec(
            (0.0..15.0f64, 0.0..15.0f64, -2.0..2.0f64, -2.0..2.0f64, 0.05..0.6f64), 200),
    ) {
        use exp_core::na::Point2;
        let maps = shipped_maps();
        let map = &maps[map_index % maps.len()];
        let checker = MapChecker::new(map);
        let (mut hits, mut free) = (0, 0);
        for (x, y, dx, dy, r) in segments {
            let (a, b) = (Point2::new(x, y), Point2::new(x + dx, y + dy));
            let want = capsule_collides(map, &a, &b, r);
            if want { hits += 1 } else { free += 1 }
            prop_assert_eq!(checker.segment_collides(&a, &b, r), want, "{:?}-{:?} r {} in {}", a, b, r, map.name);
            prop_assert_eq!(checker.segment_collides(&a, &a, r), capsule_collides(map, &a, &a, r));
        }
        prop_assert!(hits > 0 && free > 0);
    }

    /// The signed depth of a swept disc into a shape, computed from the distance of the
    /// disc's path where that stays outside, equals the capsule's contact depth.
    #[test]
    fn swept_disc_depth_equals_the_capsule_contact(
        foot in 0usize..3,
        (x, y) in (-1.5..1.5f64, -1.5..1.5f64),
        (dx, dy) in (-1.0..1.0f64, -1.0..1.0f64),
        point in any::<bool>(),
        r in 0.05..0.5f64,
        prediction in 0.0..0.3f64,
    ) {
        use exp_core::na::{Isometry2, Point2};
        use exp_core::parry2d::shape::Capsule;
        use exp_rrt::collision::segment_signed_depth;
        let fp = &footprints()[foot];
        let shape = fp.shape();
        let iso = Isometry2::identity();
        let a = Point2::new(x, y);
        let b = if point { a } else { Point2::new(x + dx, y + dy) };
        let got = segment_signed_depth(&a, &b, r, shape.as_ref(), &iso, prediction);
        let capsule = Capsule::new(a, b, r);
        let want = match exp_core::parry2d::query::contact(&Isometry2::identity(), &capsule, &iso, shape.as_ref(), prediction) {
            Ok(Some(c)) => (-c.dist).max(-prediction),
            Ok(None) => -prediction,
            Err(_) => f64::INFINITY,
        };
        // GJK and GJK-EPA agree to their tolerances (relative, ~5e-8 of the distances).
        prop_assert!((got - want).abs() <= 1e-6, "{} against {} for {:?}-{:?} r {}", got, want, a, b, r);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// A footprint's clearance is the exact distance to the nearest obstacle by parry2d, or
    /// the margin of its bounding box inside the bounds when that is less, capped; 0 exactly
    /// where the checker finds a collision.
    #[test]
    fn footprint_clearance_equals_brute_force(
        map_index in 0usize..6,
        foot in 0usize..3,
        poses in proptest::collection::vec((-0.5..15.5f64, -0.5..15.5f64, exp_core::strategies::angle()), 100),
    ) {
        let maps = shipped_maps();
        let map = &maps[map_index % maps.len()];
        let fp = &footprints()[foot];
        let shape = fp.shape();
        let checker = MapChecker::new(map);
        let placed = PlacedShape::new(fp);
        let cap = 0.5;
        for (x, y, t) in poses {
            let pose = Se2::<Global, Object>::new_unchecked(x, y, t);
            let iso = pose.isometry();
            let aabb = shape.compute_aabb(iso);
            let (lo, hi) = (map.bounds.min, map.bounds.max);
            let to_bounds = (aabb.mins.x - lo[0])
                .min(aabb.mins.y - lo[1])
                .min(hi[0] - aabb.maxs.x)
                .min(hi[1] - aabb.maxs.y);
            let to_obstacles = map
                .shapes()
                .iter()
                .map(|(o, s)| exp_core::parry2d::query::distance(iso, shape.as_ref(), o, s.as_ref()).unwrap())
                .fold(f64::INFINITY, f64::min);
            let want = to_bounds.min(to_obstacles).min(cap).max(0.0);
            let got = checker.clearance(&placed, iso, cap);
            prop_assert!((got - want).abs() < 1e-9, "{} vs {} at {:?} in {}", got, want, pose, map.name);
            if checker.collides(&placed, iso) {
                prop_assert_eq!(got, 0.0);
            }
        }
    }
}

proptest! {
    // Cheap cases (no map); enough of them that a disc path into the shape with an
    // allowance above the radius turns up.
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// The shortcut transits use (no penetration depth below the radius) answers what
    /// comparing the signed depth answers, with the shape's closed-form parts and without.
    #[test]
    fn depth_within_agrees_with_the_signed_depth(
        foot in 0usize..3,
        (x, y, theta) in (-1.5..1.5f64, -1.5..1.5f64, -3.2..3.2f64),
        (dx, dy) in (-1.0..1.0f64, -1.0..1.0f64),
        point in any::<bool>(),
        r in 0.05..0.5f64,
        prediction in 0.0..0.3f64,
        allowed in -0.3..1.2f64,
        with_parts in any::<bool>(),
    ) {
        use exp_core::na::{Isometry2, Point2};
        use exp_rrt::collision::{segment_depth_within, segment_signed_depth};
        use exp_rrt::convex::ConvexParts;
        let fp = &footprints()[foot];
        let shape = fp.shape();
        let iso = Isometry2::new(exp_core::na::Vector2::new(0.2, -0.1), theta);
        let a = Point2::new(x, y);
        let b = if point { a } else { Point2::new(x + dx, y + dy) };
        let parts = with_parts.then(|| ConvexParts::of(shape.as_ref(), &iso)).flatten();
        let depth = segment_signed_depth(&a, &b, r, shape.as_ref(), &iso, prediction);
        let got = segment_depth_within(&a, &b, r, shape.as_ref(), &iso, parts.as_ref(), prediction, allowed);
        // Away from a tie, where the closed form and GJK round differently.
        prop_assume!((depth - allowed).abs() > 1e-6);
        prop_assert_eq!(got, depth <= allowed, "depth {} allowed {} for {:?}-{:?} r {}", depth, allowed, a, b, r);
    }
}
