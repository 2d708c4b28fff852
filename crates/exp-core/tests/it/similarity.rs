use exp_core::strategies::se2;
use exp_core::{Global, Object, Se2, similarity};
use proptest::prelude::*;

proptest! {
    #[test]
    fn similarity_is_symmetric_and_bounded_by_distance(a in se2::<Global, Object>(), b in se2::<Global, Object>()) {
        let d_max = 30.0;
        let s_ab = similarity(&a, &b, d_max);
        let s_ba = similarity(&b, &a, d_max);
        prop_assert!((s_ab - s_ba).abs() <= 1e-9 * s_ab.abs().max(1.0));
        let dist = a.distance(&b);
        prop_assert!(s_ab <= d_max / dist + 1e-9);
        // Eq. 3 literally.
        let eq3 = d_max / dist * (a.theta() - b.theta()).cos();
        prop_assert!((s_ab - eq3).abs() <= 1e-9 * eq3.abs().max(1.0));
    }

    #[test]
    fn closer_and_better_aligned_is_more_similar(a in se2::<Global, Object>(), d in 0.1..5.0f64, k in 1.1..4.0f64) {
        let near = a * Se2::<Object, Object>::new(d, 0.0, 0.0).unwrap();
        let far = a * Se2::<Object, Object>::new(d * k, 0.0, 0.0).unwrap();
        prop_assert!(similarity(&a, &near, 20.0) > similarity(&a, &far, 20.0));
        let turned = a * Se2::<Object, Object>::new(d, 0.0, 0.8).unwrap();
        prop_assert!(similarity(&a, &near, 20.0) > similarity(&a, &turned, 20.0));
    }
}

#[test]
fn zero_distance_is_defined() {
    let a = Se2::<Global, Object>::new(1.0, 1.0, 0.0).unwrap();
    let back = Se2::<Global, Object>::new(1.0, 1.0, std::f64::consts::PI).unwrap();
    assert_eq!(similarity(&a, &a, 10.0), f64::INFINITY);
    assert_eq!(similarity(&a, &back, 10.0), f64::NEG_INFINITY);
}
