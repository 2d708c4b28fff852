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
