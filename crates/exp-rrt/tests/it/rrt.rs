//! The generic RRT with toy parts (closures), and the transit extender.

use std::time::Duration;

use exp_core::rng::{DetRng, rng_from_seed};
use exp_rrt::SearchFailure;
use exp_rrt::rrt::{
    Deadline, Extender, IterationLimit, LinearScan, NodeId, NodeLimit, NodeRef, Rrt, ToleranceGoal,
    shortcut,
};
use rand::RngExt as _;

type P2 = [f64; 2];

fn dist(a: &P2, b: &P2) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[allow(clippy::type_complexity)]
/// A 10 x 10 square (never left) with a wall at x = 5 for y < 8; steps of at most 0.5.
fn toy(
    goal: P2,
) -> Rrt<
    impl FnMut(&mut DetRng) -> P2,
    LinearScan<P2, fn(&P2, &P2) -> f64>,
    impl FnMut(&P2, &P2, &mut DetRng) -> Option<(P2, u32)>,
    ToleranceGoal<P2, fn(&P2, &P2) -> f64>,
> {
    let sampler = |rng: &mut DetRng| [rng.random_range(0.0..10.0), rng.random_range(0.0..10.0)];
    let extend = |from: &P2, to: &P2, _: &mut DetRng| {
        let d = dist(from, to);
        if d == 0.0 {
            return None;
        }
        let s = (0.5 / d).min(1.0);
        let next = [
            from[0] + (to[0] - from[0]) * s,
            from[1] + (to[1] - from[1]) * s,
        ];
        let crosses = (from[0] - 5.0) * (next[0] - 5.0) <= 0.0 && from[1].max(next[1]) < 8.0;
        let outside = !(0.0..=10.0).contains(&next[0]) || !(0.0..=10.0).contains(&next[1]);
        (!crosses && !outside).then_some((next, (s * 1000.0) as u32))
    };
    Rrt::new(
        sampler,
        LinearScan::new(dist as fn(&P2, &P2) -> f64),
        extend,
        ToleranceGoal::new(goal, 0.3, dist as fn(&P2, &P2) -> f64),
    )
}

#[test]
fn finds_a_path_around_the_wall() {
    let mut rrt = toy([8.0, 1.0]).with_goal_bias(0.2);
    let search = rrt.solve([1.0, 1.0], &mut rng_from_seed(1));
    let path = search.path().unwrap();
    assert!(dist(path.states.last().unwrap(), &[8.0, 1.0]) <= 0.3);
    assert_eq!(path.edges.len() + 1, path.states.len());
    assert!(
        path.states.iter().any(|s| s[1] >= 8.0),
        "it must pass above the wall"
    );
    // The export describes the same tree.
    let export = search.tree.export(|p| *p);
    assert_eq!(export.states.len(), search.tree.len());
    assert_eq!(export.parents[0], None);
    for (i, p) in export.parents.iter().enumerate().skip(1) {
        assert!(p.unwrap() < i as u32);
        assert!(export.payload_ids[i].is_some());
    }
    assert_eq!(search.best.unwrap().0, search.outcome.unwrap());
}

#[test]
fn same_seed_same_tree_different_seed_different_tree() {
    let grow = |seed| {
        let mut rrt = toy([8.0, 1.0]).with_goal_bias(0.1);
        rrt.solve([1.0, 1.0], &mut rng_from_seed(seed)).tree
    };
    assert_eq!(grow(5), grow(5));
    assert_ne!(grow(5), grow(6));
}

#[test]
fn termination_conditions_are_typed() {
    // Unreachable: the goal lies outside the square the extender never leaves.
    let mut rrt = toy([20.0, 20.0]).with_termination(NodeLimit(50));
    let s = rrt.solve([1.0, 1.0], &mut rng_from_seed(2));
    assert_eq!(s.outcome, Err(SearchFailure::NodeLimit { nodes: 50 }));
    assert_eq!(s.tree.len(), 50);
    let (best, d) = s.best.unwrap();
    assert!((dist(s.tree.state(best), &[20.0, 20.0]) - d).abs() < 1e-12);

    let mut rrt = toy([20.0, 20.0]).with_termination(IterationLimit(10));
    let s = rrt.solve([1.0, 1.0], &mut rng_from_seed(2));
    assert_eq!(
        s.outcome,
        Err(SearchFailure::IterationLimit {
            iterations: 10,
            nodes: s.tree.len()
        })
    );

    let mut rrt = toy([20.0, 20.0]).with_termination(Deadline(Duration::from_millis(5)));
    let s = rrt.solve([1.0, 1.0], &mut rng_from_seed(2));
    assert!(
        matches!(s.outcome, Err(SearchFailure::Deadline { nodes, .. }) if nodes == s.tree.len())
    );

    // A pair stops at whichever comes first.
    let mut rrt = toy([20.0, 20.0]).with_termination((NodeLimit(1_000_000), IterationLimit(7)));
    let s = rrt.solve([1.0, 1.0], &mut rng_from_seed(2));
    assert_eq!(
        s.outcome,
        Err(SearchFailure::IterationLimit {
            iterations: 7,
            nodes: s.tree.len()
        })
    );
}

#[test]
fn invalid_start_and_goal() {
    let mut rrt = toy([8.0, 1.0]).with_validity(|s: &P2| s[0] < 9.0);
    let s = rrt.solve([9.5, 1.0], &mut rng_from_seed(0));
    assert_eq!(s.outcome, Err(SearchFailure::InvalidStart));
    let mut rrt = toy([9.5, 1.0]).with_validity(|s: &P2| s[0] < 9.0);
    let s = rrt.solve([1.0, 1.0], &mut rng_from_seed(0));
    assert_eq!(s.outcome, Err(SearchFailure::InvalidGoal));
}

/// An extender that remembers what it tried and says when it has nothing left.
struct Twice {
    calls: u32,
}

impl Extender<f64> for Twice {
    type Payload = ();
    fn extend(&mut self, from: NodeRef<'_, f64, ()>, _: &f64, _: &mut DetRng) -> Option<(f64, ())> {
        self.calls += 1;
        (self.calls <= 2).then_some((from.state + 1.0, ()))
    }
    fn is_exhausted(&self) -> bool {
        self.calls >= 2
    }
}

#[test]
fn an_exhausted_extender_stops_the_search() {
    let mut rrt = Rrt::new(
        |_: &mut DetRng| 0.0,
        LinearScan::new(|a: &f64, b: &f64| (a - b).abs()),
        Twice { calls: 0 },
        ToleranceGoal::new(100.0, 0.1, |a: &f64, b: &f64| (a - b).abs()),
    );
    let s = rrt.solve(0.0, &mut rng_from_seed(0));
    assert_eq!(s.outcome, Err(SearchFailure::Exhausted { nodes: 3 }));
    assert_eq!(s.tree.parent(NodeId(2)), Some(NodeId(0)));
}

#[test]
fn start_in_the_goal_is_a_zero_length_path() {
    let mut rrt = toy([1.1, 1.0]);
    let path = rrt.solve([1.0, 1.0], &mut rng_from_seed(0)).path().unwrap();
    assert_eq!(path.states.len(), 1);
    assert!(path.edges.is_empty());
}

#[test]
fn shortcut_keeps_ends_and_validity() {
    let states: Vec<P2> = (0..20)
        .map(|i| [f64::from(i) * 0.5, if i % 2 == 0 { 0.0 } else { 1.0 }])
        .collect();
    let valid = |a: &P2, b: &P2| dist(a, b) < 3.0;
    let short = shortcut(&states, valid);
    assert_eq!(short.first(), states.first());
    assert_eq!(short.last(), states.last());
    assert!(short.len() < states.len());
    assert!(short.windows(2).all(|w| valid(&w[0], &w[1])));
    assert!(shortcut::<P2>(&[], valid).is_empty());
}

/// 1-D steps of at most 1 toward the sample; `connect_goal` jumps straight to the goal when
/// it is within `jump` (and counts its calls).
struct Jumper {
    jump: f64,
    connects: usize,
}

impl Extender<f64> for Jumper {
    type Payload = ();

    fn extend(
        &mut self,
        from: NodeRef<'_, f64, ()>,
        toward: &f64,
        _: &mut DetRng,
    ) -> Option<(f64, ())> {
        Some((from.state + (toward - from.state).clamp(-1.0, 1.0), ()))
    }

    fn connect_goal(
        &mut self,
        from: NodeRef<'_, f64, ()>,
        goal: &f64,
        _: &mut DetRng,
    ) -> Option<(f64, ())> {
        self.connects += 1;
        ((goal - from.state).abs() <= self.jump).then_some((*goal, ()))
    }
}

#[test]
fn connect_goal_is_tried_from_the_root_and_every_new_node() {
    let distance = |a: &f64, b: &f64| (a - b).abs();
    let solve = |jump: f64| {
        let mut rrt = Rrt::new(
            |rng: &mut DetRng| rng.random_range(-20.0..20.0),
            LinearScan::new(distance),
            Jumper { jump, connects: 0 },
            ToleranceGoal::new(10.0, 1e-9, distance),
        )
        .with_goal_bias(0.0)
        .with_termination(NodeLimit(100_000));
        let search = rrt.solve(0.0, &mut rng_from_seed(5));
        (search, rrt.extender.connects)
    };
    // Within reach of the root: found at once, in one step, with no sample drawn.
    let (search, connects) = solve(10.0);
    let path = search.path().unwrap();
    assert_eq!(
        (path.states.clone(), search.iterations, connects),
        (vec![0.0, 10.0], 0, 1)
    );
    // A tolerance of 1e-9 is never hit by steps toward random samples: only the connection
    // can reach it, from the first node within 3 of the goal; it was asked once per node.
    let (search, connects) = solve(3.0);
    let path = search.path().unwrap();
    let last = path.states.len() - 1;
    assert_eq!(path.states[last], 10.0);
    assert!((path.states[last - 1] - 10.0).abs() <= 3.0);
    assert_eq!(connects, search.tree.len() - 1);
}
