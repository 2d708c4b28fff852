//! The Eq. 3 closest-node index equals brute force, ties included.

use exp_core::{Bounds, Global, Object, Se2};
use exp_rrt::index::{SimilarityIndex, brute_force_closest};
use proptest::prelude::*;

const BOUNDS: Bounds = Bounds {
    min: [0.0, 0.0],
    max: [15.0, 15.0],
};

/// Poses that tie often: positions on a 0.25 m lattice and eight headings, mixed with
/// arbitrary ones, some outside the bounds.
fn pose() -> impl Strategy<Value = Se2<Global, Object>> {
    let lattice = (0i32..60, 0i32..60, 0i32..8).prop_map(|(i, j, k)| {
        Se2::new_unchecked(
            f64::from(i) * 0.25,
            f64::from(j) * 0.25,
            f64::from(k) * std::f64::consts::FRAC_PI_4 - std::f64::consts::PI,
        )
    });
    let anywhere = (-1.0..16.0f64, -1.0..16.0f64, exp_core::strategies::angle())
        .prop_map(|(x, y, t)| Se2::new_unchecked(x, y, t));
    prop_oneof![3 => lattice, 2 => anywhere]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn index_equals_brute_force(
        nodes in proptest::collection::vec(pose(), 1..1200),
        dups in proptest::collection::vec(any::<prop::sample::Index>(), 0..20),
        samples in proptest::collection::vec(pose(), 1..30),
        sample_at_node in proptest::collection::vec(any::<prop::sample::Index>(), 0..5),
    ) {
        let d_max = 15.0 * 2f64.sqrt();
        // Exact duplicates make exact ties; samples on nodes make +inf (and -inf) ties.
        let mut poses = nodes.clone();
        for d in &dups {
            poses.push(nodes[d.index(nodes.len())]);
        }
        let mut queries = samples.clone();
        for s in &sample_at_node {
            queries.push(poses[s.index(poses.len())]);
        }
        let mut index = SimilarityIndex::<Global, Object>::new(&BOUNDS, d_max);
        // Query while growing, across the grids' rebuilds and the split into heading bins
        // (past 512 nodes).
        for (n, p) in poses.iter().enumerate() {
            index.insert(p);
            if n % 37 == 0 || n + 1 == poses.len() {
                for q in &queries {
                    let got = index.closest(q);
                    let want = brute_force_closest(&poses[..=n], q, d_max);
                    prop_assert_eq!(got.map(|g| g.0), want.map(|w| w.0), "sample {:?}, {} nodes", q, n + 1);
                    prop_assert_eq!(got.map(|g| g.1.to_bits()), want.map(|w| w.1.to_bits()));
                }
            }
        }
    }

    /// A tree bunched in one spot and samples all over (the planner's trees when it is
    /// stuck): distance hardly tells nodes apart, the heading bins must.
    #[test]
    fn clustered_tree_equals_brute_force(
        raw in proptest::collection::vec((5.0..5.6f64, 5.0..5.6f64, -1.0..1.0f64), 1..1500),
        heading in exp_core::strategies::angle(),
        // All headings, or a narrow fan of them (a tree pushed one way): then many samples
        // face away from every node, and no node scores above 0.
        spread in prop_oneof![Just(std::f64::consts::PI), 0.05..0.6f64],
        samples in proptest::collection::vec(pose(), 1..40),
    ) {
        let nodes: Vec<Se2<Global, Object>> = raw
            .iter()
            .map(|&(x, y, u)| Se2::new_unchecked(x, y, heading + u * spread))
            .collect();
        let d_max = 15.0 * 2f64.sqrt();
        let mut index = SimilarityIndex::<Global, Object>::new(&BOUNDS, d_max);
        for p in &nodes {
            index.insert(p);
        }
        for q in &samples {
            let got = index.closest(q);
            let want = brute_force_closest(&nodes, q, d_max);
            prop_assert_eq!(got.map(|g| g.0), want.map(|w| w.0), "sample {:?}", q);
            prop_assert_eq!(got.map(|g| g.1.to_bits()), want.map(|w| w.1.to_bits()));
        }
    }
}

#[test]
fn empty_index_has_no_closest_node() {
    let index = SimilarityIndex::<Global, Object>::new(&BOUNDS, 20.0);
    assert_eq!(index.closest(&Se2::identity()), None);
}

#[test]
fn a_tie_at_zero_distance_goes_to_the_lowest_id() {
    let mut index = SimilarityIndex::<Global, Object>::new(&BOUNDS, 20.0);
    let p = Se2::new_unchecked(3.0, 3.0, 0.5);
    index.insert(&Se2::new_unchecked(9.0, 9.0, 0.0));
    index.insert(&p);
    index.insert(&p);
    let (id, sim) = index.closest(&p).unwrap();
    assert_eq!((id.0, sim), (1, f64::INFINITY));
}
