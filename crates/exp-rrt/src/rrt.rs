//! A generic RRT over any state type, assembled from small pluggable parts (after OMPL's
//! split into state sampler, nearest-neighbour structure, propagator, validity checker, goal
//! and termination condition).
//!
//! | part | trait | provided |
//! |---|---|---|
//! | random states | [`StateSampler`] | closures `FnMut(&mut DetRng) -> S` |
//! | the tree node to grow from | [`ClosestNode`] | [`LinearScan`] (any distance); Exp-RRT's Eq. 3 index in [`crate::index`] |
//! | growing one edge | [`Extender`] | closures `FnMut(&S, &S, &mut DetRng) -> Option<(S, P)>`; [`crate::transit::StraightLine`]; Exp-RRT's push extender |
//! | state validity not covered by the extender | [`StateValidity`] | closures `Fn(&S) -> bool`, [`AlwaysValid`] |
//! | the goal | [`GoalRegion`] | [`ToleranceGoal`] |
//! | when to give up | [`Termination`] | [`NodeLimit`], [`IterationLimit`], [`Deadline`], pairs `(A, B)`, closures |
//!
//! One iteration: draw the goal with probability `goal_bias`, otherwise a random state (the
//! paper's "a random pose with probability p, the goal with 1 - p": `p = 1 - goal_bias`);
//! find the closest node; extend it toward the sample; keep the new state if it is valid; stop
//! when it satisfies the goal. An extender may also offer a direct step into the goal region
//! from each node just added ([`Extender::connect_goal`]; none by default). Every random choice comes from the generator passed in, so one
//! seed gives one tree.
//!
//! ```
//! use exp_core::rng::{rng_from_seed, DetRng};
//! use exp_rrt::rrt::{LinearScan, NodeLimit, Rrt, ToleranceGoal};
//! use rand::RngExt as _;
//!
//! // A 1-D world: grow from 0 toward 10 in steps of at most 1.
//! let sampler = |rng: &mut DetRng| rng.random_range(0.0..12.0);
//! let closest = LinearScan::new(|a: &f64, b: &f64| (a - b).abs());
//! let extend = |from: &f64, to: &f64, _: &mut DetRng| Some((from + (to - from).clamp(-1.0, 1.0), ()));
//! let goal = ToleranceGoal::new(10.0, 0.5, |a: &f64, b: &f64| (a - b).abs());
//! let mut rrt = Rrt::new(sampler, closest, extend, goal)
//!     .with_goal_bias(0.3)
//!     .with_termination(NodeLimit(1000));
//! let search = rrt.solve(0.0, &mut rng_from_seed(7));
//! let path = search.path().expect("a straight line is always free");
//! assert!((path.states.last().unwrap() - 10.0).abs() <= 0.5);
//! assert_eq!(path.edges.len(), path.states.len() - 1);
//! ```

use std::time::{Duration, Instant};

use exp_core::rng::DetRng;
use rand::RngExt as _;

use crate::error::SearchFailure;

/// The index of a node in a [`Tree`]; the root is `NodeId(0)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);

impl NodeId {
    /// The root node.
    pub const ROOT: NodeId = NodeId(0);

    /// The node's position in the tree's arrays.
    #[must_use]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// The search tree: states, parent links and the payload of the edge into each node.
#[derive(Debug, Clone, PartialEq)]
pub struct Tree<S, P> {
    states: Vec<S>,
    parents: Vec<Option<NodeId>>,
    payloads: Vec<Option<P>>,
}

/// A view of one tree node, handed to an [`Extender`].
#[derive(Debug)]
pub struct NodeRef<'a, S, P> {
    /// The node's id.
    pub id: NodeId,
    /// Its state.
    pub state: &'a S,
    /// The payload of the edge that created it (`None` for the root).
    pub incoming: Option<&'a P>,
}

/// A path through the tree from the root: `edges[i]` leads from `states[i]` to `states[i + 1]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Path<S, P> {
    /// The states, root first.
    pub states: Vec<S>,
    /// The edge payloads, one fewer than the states.
    pub edges: Vec<P>,
}

/// A drawable copy of a tree: states, parent indices and a payload id per node.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeExport<S> {
    /// Node states, in insertion order (the root first).
    pub states: Vec<S>,
    /// Each node's parent index (`None` for the root).
    pub parents: Vec<Option<u32>>,
    /// An id for each node's incoming edge payload (`None` for the root).
    pub payload_ids: Vec<Option<u32>>,
}

impl<S, P> Tree<S, P> {
    fn with_root(root: S) -> Self {
        Self {
            states: vec![root],
            parents: vec![None],
            payloads: vec![None],
        }
    }

    fn push(&mut self, state: S, parent: NodeId, payload: P) -> NodeId {
        let id = NodeId(u32::try_from(self.states.len()).unwrap_or(u32::MAX));
        self.states.push(state);
        self.parents.push(Some(parent));
        self.payloads.push(Some(payload));
        id
    }

    /// Number of nodes.
    #[must_use]
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Always false: a tree has its root.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// All states, in insertion order.
    #[must_use]
    pub fn states(&self) -> &[S] {
        &self.states
    }

    /// The state of a node.
    #[must_use]
    pub fn state(&self, id: NodeId) -> &S {
        &self.states[id.index()]
    }

    /// The parent of a node (`None` for the root).
    #[must_use]
    pub fn parent(&self, id: NodeId) -> Option<NodeId> {
        self.parents[id.index()]
    }

    /// The payload of the edge into a node (`None` for the root).
    #[must_use]
    pub fn payload(&self, id: NodeId) -> Option<&P> {
        self.payloads[id.index()].as_ref()
    }

    /// A view of one node.
    #[must_use]
    pub fn node(&self, id: NodeId) -> NodeRef<'_, S, P> {
        NodeRef {
            id,
            state: &self.states[id.index()],
            incoming: self.payloads[id.index()].as_ref(),
        }
    }

    /// The node ids from the root to `id`.
    #[must_use]
    pub fn lineage(&self, id: NodeId) -> Vec<NodeId> {
        let mut ids = vec![id];
        let mut at = id;
        while let Some(p) = self.parents[at.index()] {
            ids.push(p);
            at = p;
        }
        ids.reverse();
        ids
    }

    /// The path from the root to `id`.
    #[must_use]
    pub fn path_to(&self, id: NodeId) -> Path<S, P>
    where
        S: Clone,
        P: Clone,
    {
        let ids = self.lineage(id);
        Path {
            states: ids
                .iter()
                .map(|&i| self.states[i.index()].clone())
                .collect(),
            edges: ids
                .iter()
                .skip(1)
                .filter_map(|&i| self.payloads[i.index()].clone())
                .collect(),
        }
    }

    /// A drawable copy, naming each edge payload with `payload_id`.
    #[must_use]
    pub fn export(&self, mut payload_id: impl FnMut(&P) -> u32) -> TreeExport<S>
    where
        S: Clone,
    {
        TreeExport {
            states: self.states.clone(),
            parents: self.parents.iter().map(|p| p.map(|n| n.0)).collect(),
            payload_ids: self
                .payloads
                .iter()
                .map(|p| p.as_ref().map(&mut payload_id))
                .collect(),
        }
    }
}

/// Draws random states (the goal bias is applied by the [`Rrt`], not here).
///
/// ```
/// use exp_core::rng::{rng_from_seed, DetRng};
/// use exp_rrt::rrt::StateSampler;
/// use rand::RngExt as _;
///
/// /// Uniform points in the unit square.
/// struct Square;
/// impl StateSampler<[f64; 2]> for Square {
///     fn sample(&mut self, rng: &mut DetRng) -> [f64; 2] {
///         [rng.random::<f64>(), rng.random::<f64>()]
///     }
/// }
/// let p = Square.sample(&mut rng_from_seed(1));
/// assert!((0.0..1.0).contains(&p[0]));
/// ```
pub trait StateSampler<S> {
    /// One random state.
    fn sample(&mut self, rng: &mut DetRng) -> S;

    /// Sees every node as it is added to the tree, the root first (default: ignored). A
    /// sampler that adapts to the tree, such as Exp-RRT's guided sampling, keeps what it
    /// needs here.
    fn node_added(&mut self, _state: &S) {}
}

impl<S, F: FnMut(&mut DetRng) -> S> StateSampler<S> for F {
    fn sample(&mut self, rng: &mut DetRng) -> S {
        self(rng)
    }
}

/// Finds the tree node to grow toward a sample. "Closest" is whatever the planner means by
/// it: a distance for straight-line RRTs, the maximum of Eq. 3 for Exp-RRT.
///
/// The structure sees every node as it is added (the root first, ids counting up from 0).
///
/// ```
/// use exp_rrt::rrt::{ClosestNode, NodeId};
///
/// /// The node with the largest value not above the sample (a toy "closeness").
/// #[derive(Default)]
/// struct Floor(Vec<i64>);
/// impl ClosestNode<i64> for Floor {
///     fn insert(&mut self, _id: NodeId, state: &i64) { self.0.push(*state); }
///     fn closest(&self, sample: &i64) -> Option<NodeId> {
///         (0..self.0.len())
///             .filter(|&i| self.0[i] <= *sample)
///             .max_by_key(|&i| self.0[i])
///             .map(|i| NodeId(i as u32))
///     }
/// }
/// let mut f = Floor::default();
/// f.insert(NodeId(0), &3);
/// f.insert(NodeId(1), &7);
/// assert_eq!(f.closest(&5), Some(NodeId(0)));
/// ```
pub trait ClosestNode<S> {
    /// Records a new node. Ids arrive in order: 0, 1, 2, ...
    fn insert(&mut self, id: NodeId, state: &S);
    /// The node to extend toward `sample`, or `None` when there are no nodes.
    fn closest(&self, sample: &S) -> Option<NodeId>;
}

/// Brute-force closest node under any distance (smaller is closer; ties go to the lower id).
/// Fine for small trees such as robot transits, and the reference for faster structures.
#[derive(Debug, Clone)]
pub struct LinearScan<S, D> {
    states: Vec<S>,
    distance: D,
}

impl<S, D: Fn(&S, &S) -> f64> LinearScan<S, D> {
    /// An empty scan with the distance `distance(node, sample)`.
    pub fn new(distance: D) -> Self {
        Self {
            states: Vec::new(),
            distance,
        }
    }
}

impl<S: Clone, D: Fn(&S, &S) -> f64> ClosestNode<S> for LinearScan<S, D> {
    fn insert(&mut self, _id: NodeId, state: &S) {
        self.states.push(state.clone());
    }

    fn closest(&self, sample: &S) -> Option<NodeId> {
        let mut best: Option<(usize, f64)> = None;
        for (i, s) in self.states.iter().enumerate() {
            let d = (self.distance)(s, sample);
            if best.is_none_or(|(_, b)| d < b) {
                best = Some((i, d));
            }
        }
        best.map(|(i, _)| NodeId(i as u32))
    }
}

/// Grows one edge: from a tree node toward a sample, a new state and the edge's payload, or
/// nothing when no acceptable edge exists.
///
/// The payload is whatever the edge needs to be carried out later (a push's experience id,
/// a robot transit); [`Tree::export`] names it for drawing.
///
/// ```
/// use exp_core::rng::{rng_from_seed, DetRng};
/// use exp_rrt::rrt::{Extender, NodeId, NodeRef};
///
/// /// Steps of at most 1.0 along the real line, refusing to enter (4, 5).
/// struct Step;
/// impl Extender<f64> for Step {
///     type Payload = f64; // the step taken
///     fn extend(&mut self, from: NodeRef<'_, f64, f64>, toward: &f64, _: &mut DetRng)
///         -> Option<(f64, f64)> {
///         let step = (toward - from.state).clamp(-1.0, 1.0);
///         let to = from.state + step;
///         (!(4.0 < to && to < 5.0)).then_some((to, step))
///     }
/// }
/// let from = NodeRef { id: NodeId(0), state: &3.5, incoming: None };
/// assert_eq!(Step.extend(from, &10.0, &mut rng_from_seed(0)), None);
/// ```
pub trait Extender<S> {
    /// What an edge carries.
    type Payload;

    /// Extends `from` toward `toward`.
    fn extend(
        &mut self,
        from: NodeRef<'_, S, Self::Payload>,
        toward: &S,
        rng: &mut DetRng,
    ) -> Option<(S, Self::Payload)>;

    /// A direct step from a node just added to the tree (and from the root) into the goal
    /// region, tried before the next sample is drawn: `goal` is the region's
    /// [`GoalRegion::sample_goal`]. The search keeps the step only if its state is valid and
    /// satisfies the goal. Default: none (plain RRT, where only goal samples reach the goal).
    fn connect_goal(
        &mut self,
        from: NodeRef<'_, S, Self::Payload>,
        goal: &S,
        rng: &mut DetRng,
    ) -> Option<(S, Self::Payload)> {
        let _ = (from, goal, rng);
        None
    }

    /// Whether no node can ever be extended again (for extenders that remember what they
    /// tried). The search then stops with [`SearchFailure::Exhausted`].
    fn is_exhausted(&self) -> bool {
        false
    }
}

impl<S, P, F> Extender<S> for F
where
    F: FnMut(&S, &S, &mut DetRng) -> Option<(S, P)>,
{
    type Payload = P;

    fn extend(&mut self, from: NodeRef<'_, S, P>, toward: &S, rng: &mut DetRng) -> Option<(S, P)> {
        self(from.state, toward, rng)
    }
}

/// Whether a state is valid, for what the extender does not already check. The start and
/// the goal are checked with it before the search.
///
/// ```
/// use exp_rrt::rrt::StateValidity;
///
/// struct Positive;
/// impl StateValidity<f64> for Positive {
///     fn is_valid(&self, s: &f64) -> bool { *s > 0.0 }
/// }
/// assert!(Positive.is_valid(&1.0));
/// assert!(!(|s: &f64| *s < 0.0).is_valid(&1.0)); // closures work too
/// ```
pub trait StateValidity<S> {
    /// True if `state` is acceptable.
    fn is_valid(&self, state: &S) -> bool;
}

impl<S, F: Fn(&S) -> bool> StateValidity<S> for F {
    fn is_valid(&self, state: &S) -> bool {
        self(state)
    }
}

/// Every state is valid (the extender checks everything).
#[derive(Debug, Clone, Copy, Default)]
pub struct AlwaysValid;

impl<S> StateValidity<S> for AlwaysValid {
    fn is_valid(&self, _: &S) -> bool {
        true
    }
}

/// The goal: when a state has reached it, how far a state is from it (to report the best
/// approximate node), and a goal state to use as the biased sample.
///
/// ```
/// use exp_core::rng::{rng_from_seed, DetRng};
/// use exp_rrt::rrt::GoalRegion;
///
/// /// Anything at or above 10.
/// struct AtLeast10;
/// impl GoalRegion<f64> for AtLeast10 {
///     fn is_satisfied(&self, s: &f64) -> bool { *s >= 10.0 }
///     fn distance(&self, s: &f64) -> f64 { (10.0 - s).max(0.0) }
///     fn sample_goal(&self, _: &mut DetRng) -> f64 { 10.0 }
/// }
/// assert_eq!(AtLeast10.distance(&7.0), 3.0);
/// assert!(AtLeast10.is_satisfied(&AtLeast10.sample_goal(&mut rng_from_seed(0))));
/// ```
pub trait GoalRegion<S> {
    /// True if `state` lies in the goal region.
    fn is_satisfied(&self, state: &S) -> bool;
    /// How far `state` is from the region (0 inside); any consistent unit.
    fn distance(&self, state: &S) -> f64;
    /// A state of the region, used as the sample with probability `goal_bias`. The search
    /// draws one before it starts and fails with [`SearchFailure::InvalidGoal`] if that one
    /// is not valid.
    fn sample_goal(&self, rng: &mut DetRng) -> S;
}

/// A goal state with a tolerance under a distance function.
#[derive(Debug, Clone)]
pub struct ToleranceGoal<S, D> {
    /// The goal state.
    pub goal: S,
    /// States within this distance satisfy the goal.
    pub tolerance: f64,
    distance: D,
}

impl<S, D: Fn(&S, &S) -> f64> ToleranceGoal<S, D> {
    /// A goal `goal` reached within `tolerance` under `distance(state, goal)`.
    pub fn new(goal: S, tolerance: f64, distance: D) -> Self {
        Self {
            goal,
            tolerance,
            distance,
        }
    }
}

impl<S: Clone, D: Fn(&S, &S) -> f64> GoalRegion<S> for ToleranceGoal<S, D> {
    fn is_satisfied(&self, state: &S) -> bool {
        (self.distance)(state, &self.goal) <= self.tolerance
    }
    fn distance(&self, state: &S) -> f64 {
        (self.distance)(state, &self.goal)
    }
    fn sample_goal(&self, _: &mut DetRng) -> S {
        self.goal.clone()
    }
}

/// How far a search has come, for [`Termination`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Nodes in the tree.
    pub nodes: usize,
    /// Iterations (samples) so far.
    pub iterations: u64,
    /// Time since the search started.
    pub elapsed: Duration,
}

/// When to give up. Checked before every iteration; the search also stops, successfully,
/// as soon as a node reaches the goal.
///
/// ```
/// use std::time::Duration;
/// use exp_rrt::rrt::{NodeLimit, Progress, Termination};
/// use exp_rrt::SearchFailure;
///
/// /// Stop after 3 iterations whatever happens.
/// struct Three;
/// impl Termination for Three {
///     fn should_stop(&mut self, p: &Progress) -> Option<SearchFailure> {
///         (p.iterations >= 3).then_some(SearchFailure::IterationLimit {
///             iterations: p.iterations,
///             nodes: p.nodes,
///         })
///     }
/// }
/// let p = Progress { nodes: 5, iterations: 3, elapsed: Duration::ZERO };
/// assert!(Three.should_stop(&p).is_some());
/// assert!((Three, NodeLimit(10)).should_stop(&p).is_some()); // either stops a pair
/// ```
pub trait Termination {
    /// `Some(reason)` to stop the search.
    fn should_stop(&mut self, progress: &Progress) -> Option<SearchFailure>;
}

/// Stop when the tree holds this many nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeLimit(pub usize);

impl Termination for NodeLimit {
    fn should_stop(&mut self, p: &Progress) -> Option<SearchFailure> {
        (p.nodes >= self.0).then_some(SearchFailure::NodeLimit { nodes: p.nodes })
    }
}

/// Stop after this many iterations (samples drawn), whether or not they added nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IterationLimit(pub u64);

impl Termination for IterationLimit {
    fn should_stop(&mut self, p: &Progress) -> Option<SearchFailure> {
        (p.iterations >= self.0).then_some(SearchFailure::IterationLimit {
            iterations: p.iterations,
            nodes: p.nodes,
        })
    }
}

/// Stop once this much time has passed since the search started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Deadline(pub Duration);

impl Termination for Deadline {
    fn should_stop(&mut self, p: &Progress) -> Option<SearchFailure> {
        (p.elapsed >= self.0).then_some(SearchFailure::Deadline {
            elapsed: p.elapsed,
            nodes: p.nodes,
        })
    }
}

impl<A: Termination, B: Termination> Termination for (A, B) {
    fn should_stop(&mut self, p: &Progress) -> Option<SearchFailure> {
        self.0.should_stop(p).or_else(|| self.1.should_stop(p))
    }
}

impl<T: Termination> Termination for Option<T> {
    fn should_stop(&mut self, p: &Progress) -> Option<SearchFailure> {
        self.as_mut().and_then(|t| t.should_stop(p))
    }
}

impl<F: FnMut(&Progress) -> Option<SearchFailure>> Termination for F {
    fn should_stop(&mut self, p: &Progress) -> Option<SearchFailure> {
        self(p)
    }
}

/// The result of [`Rrt::solve`]: the whole tree, how it ended, and the best node.
#[derive(Debug, Clone)]
pub struct Search<S, P> {
    /// The tree as grown.
    pub tree: Tree<S, P>,
    /// The node that reached the goal, or why the search stopped.
    pub outcome: Result<NodeId, SearchFailure>,
    /// The node nearest the goal under [`GoalRegion::distance`], with that distance
    /// (`None` only when the start was invalid).
    pub best: Option<(NodeId, f64)>,
    /// Iterations run.
    pub iterations: u64,
    /// Time spent.
    pub elapsed: Duration,
}

impl<S: Clone, P: Clone> Search<S, P> {
    /// The path to the goal, or why there is none.
    pub fn path(&self) -> Result<Path<S, P>, SearchFailure> {
        self.outcome.map(|id| self.tree.path_to(id))
    }
}

/// A generic RRT assembled from its parts; see the [module docs](self).
#[derive(Debug, Clone)]
pub struct Rrt<Sm, Cn, Ex, Go, Va = AlwaysValid, Te = NodeLimit> {
    /// Random states.
    pub sampler: Sm,
    /// The closest-node structure (filled during a search; give a fresh one per search).
    pub closest: Cn,
    /// The extender.
    pub extender: Ex,
    /// The goal.
    pub goal: Go,
    /// Validity of states beyond what the extender checks.
    pub validity: Va,
    /// When to give up.
    pub termination: Te,
    /// Probability of sampling the goal instead of a random state (the paper's `1 - p`).
    pub goal_bias: f64,
}

/// The default goal bias of [`Rrt::new`], OMPL's default for its RRT.
pub const DEFAULT_GOAL_BIAS: f64 = 0.05;

impl<Sm, Cn, Ex, Go> Rrt<Sm, Cn, Ex, Go> {
    /// An RRT with every state valid, a limit of 10,000 nodes and a goal bias of
    /// [`DEFAULT_GOAL_BIAS`].
    pub fn new(sampler: Sm, closest: Cn, extender: Ex, goal: Go) -> Self {
        Self {
            sampler,
            closest,
            extender,
            goal,
            validity: AlwaysValid,
            termination: NodeLimit(10_000),
            goal_bias: DEFAULT_GOAL_BIAS,
        }
    }
}

impl<Sm, Cn, Ex, Go, Va, Te> Rrt<Sm, Cn, Ex, Go, Va, Te> {
    /// Replaces the validity check.
    pub fn with_validity<V>(self, validity: V) -> Rrt<Sm, Cn, Ex, Go, V, Te> {
        Rrt {
            sampler: self.sampler,
            closest: self.closest,
            extender: self.extender,
            goal: self.goal,
            validity,
            termination: self.termination,
            goal_bias: self.goal_bias,
        }
    }

    /// Replaces the termination condition.
    pub fn with_termination<T>(self, termination: T) -> Rrt<Sm, Cn, Ex, Go, Va, T> {
        Rrt {
            sampler: self.sampler,
            closest: self.closest,
            extender: self.extender,
            goal: self.goal,
            validity: self.validity,
            termination,
            goal_bias: self.goal_bias,
        }
    }

    /// Sets the probability of sampling the goal (clamped to [0, 1]; NaN counts as 0).
    #[must_use]
    pub fn with_goal_bias(mut self, goal_bias: f64) -> Self {
        self.goal_bias = if goal_bias.is_nan() {
            0.0
        } else {
            goal_bias.clamp(0.0, 1.0)
        };
        self
    }

    /// Grows a tree from `start` until a node reaches the goal or the termination condition
    /// says stop.
    pub fn solve<S>(&mut self, start: S, rng: &mut DetRng) -> Search<S, Ex::Payload>
    where
        Sm: StateSampler<S>,
        Cn: ClosestNode<S>,
        Ex: Extender<S>,
        Go: GoalRegion<S>,
        Va: StateValidity<S>,
        Te: Termination,
    {
        let started = Instant::now();
        let mut tree = Tree::with_root(start);
        let finish = |tree, outcome, best, iterations| Search {
            tree,
            outcome,
            best,
            iterations,
            elapsed: started.elapsed(),
        };
        if !self.validity.is_valid(&tree.states[0]) {
            return finish(tree, Err(SearchFailure::InvalidStart), None, 0);
        }
        let goal_state = self.goal.sample_goal(rng);
        if !self.validity.is_valid(&goal_state) {
            return finish(tree, Err(SearchFailure::InvalidGoal), None, 0);
        }
        self.closest.insert(NodeId::ROOT, &tree.states[0]);
        self.sampler.node_added(&tree.states[0]);
        let mut best = (NodeId::ROOT, self.goal.distance(&tree.states[0]));
        if self.goal.is_satisfied(&tree.states[0]) {
            return finish(tree, Ok(NodeId::ROOT), Some(best), 0);
        }
        let mut iterations = 0u64;
        let mut fresh = Some(NodeId::ROOT);
        loop {
            let progress = Progress {
                nodes: tree.len(),
                iterations,
                elapsed: started.elapsed(),
            };
            if let Some(reason) = self.termination.should_stop(&progress) {
                return finish(tree, Err(reason), Some(best), iterations);
            }
            if self.extender.is_exhausted() {
                let nodes = tree.len();
                return finish(
                    tree,
                    Err(SearchFailure::Exhausted { nodes }),
                    Some(best),
                    iterations,
                );
            }
            if let Some(node) = fresh.take()
                && let Some((state, payload)) =
                    self.extender
                        .connect_goal(tree.node(node), &goal_state, rng)
                && self.validity.is_valid(&state)
                && self.goal.is_satisfied(&state)
            {
                let d = self.goal.distance(&state);
                let id = tree.push(state, node, payload);
                self.closest.insert(id, &tree.states[id.index()]);
                self.sampler.node_added(&tree.states[id.index()]);
                if d < best.1 {
                    best = (id, d);
                }
                return finish(tree, Ok(id), Some(best), iterations);
            }
            iterations += 1;
            let sample = if self.goal_bias > 0.0 && rng.random::<f64>() < self.goal_bias {
                self.goal.sample_goal(rng)
            } else {
                self.sampler.sample(rng)
            };
            let Some(near) = self.closest.closest(&sample) else {
                continue;
            };
            let Some((state, payload)) = self.extender.extend(tree.node(near), &sample, rng) else {
                continue;
            };
            if !self.validity.is_valid(&state) {
                continue;
            }
            let reached = self.goal.is_satisfied(&state);
            let d = self.goal.distance(&state);
            let id = tree.push(state, near, payload);
            self.closest.insert(id, &tree.states[id.index()]);
            self.sampler.node_added(&tree.states[id.index()]);
            if d < best.1 {
                best = (id, d);
            }
            if reached {
                return finish(tree, Ok(id), Some(best), iterations);
            }
            fresh = Some(id);
        }
    }
}

/// Greedy path shortcutting: from each kept state, jump to the farthest later state whose
/// direct segment is valid. Keeps the first and last states; never lengthens the path in
/// waypoints.
///
/// ```
/// // A segment is valid unless it crosses x = 5 above y = 1.
/// let ok = |a: &[f64; 2], b: &[f64; 2]| !(a[0].min(b[0]) < 5.0 && a[0].max(b[0]) > 5.0 && a[1].max(b[1]) > 1.0);
/// let path = [[0.0, 0.0], [1.0, 2.0], [2.0, 0.0], [6.0, 0.0], [7.0, 3.0]];
/// let short = exp_rrt::rrt::shortcut(&path, ok);
/// assert_eq!(short, vec![[0.0, 0.0], [6.0, 0.0], [7.0, 3.0]]);
/// ```
pub fn shortcut<S: Clone>(states: &[S], mut segment_valid: impl FnMut(&S, &S) -> bool) -> Vec<S> {
    let Some(first) = states.first() else {
        return Vec::new();
    };
    let mut out = vec![first.clone()];
    let mut i = 0;
    while i + 1 < states.len() {
        let mut j = states.len() - 1;
        while j > i + 1 && !segment_valid(&states[i], &states[j]) {
            j -= 1;
        }
        out.push(states[j].clone());
        i = j;
    }
    out
}
