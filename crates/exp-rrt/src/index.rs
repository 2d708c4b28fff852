//! Exp-RRT's closest node: the tree node of maximum Eq. 3 similarity to a sample, found
//! exactly and in sub-linear time.
//!
//! Eq. 3 is `sim = d_max / dist * cos(dtheta)`, so `sim <= d_max * c / dist` for any bound
//! `c` on `cos(dtheta)`: a node farther than `d` from the sample cannot beat `d_max * c / d`.
//! [`SimilarityIndex`] keeps the nodes in a uniform grid; past [`BIN_FROM_NODES`] nodes it
//! sorts them into [`HEADING_BINS`] bins by heading, each its own grid. It searches the sample's own bin first (`c = 1`), then the others outward, each
//! with `c` the cosine from the sample's heading to the bin's nearer edge, skipping bins
//! where `c <= 0`. In a bin it visits the cells ring by ring, in order of increasing
//! distance from the sample, and stops as soon as the distance to the next ring makes
//! `d_max * c / dist` fall below the best similarity found; a bin whose nodes all lie too
//! far is skipped whole. Without the heading bins, a tree bunched in one spot (a search
//! that is stuck) and a sample far from it defeat the distance bound: every node is about as
//! far, and the search scanned the whole tree. If no node scores above 0 (every one faces
//! away from the sample), the facing-away bins are scanned node by node, the best bound
//! (their cosine bound over their farthest node's distance) first, until none can win.
//! Ties (equal similarity, including `+inf` at zero distance) go to the lowest node id,
//! exactly as [`brute_force_closest`] decides them; the two are compared by a property
//! test. Every candidate that can matter is scored with
//! [`exp_core::similarity_raw`] itself, so the answer is the brute-force answer bit for bit.
//!
//! Each bin's cell size adapts to its nodes: it halves (and the grid is rebuilt) whenever
//! the average cell holds more than a few nodes, and the rings are clipped to the bounding
//! box of the nodes and start at the first that meets it, so a small tree far from the
//! sample is not searched cell by empty cell.
//!
//! ```
//! use exp_core::{Global, Object, Se2};
//! use exp_core::Bounds;
//! use exp_rrt::index::{brute_force_closest, SimilarityIndex};
//!
//! let bounds = Bounds { min: [0.0, 0.0], max: [15.0, 15.0] };
//! let d_max = 15.0 * 2f64.sqrt();
//! let mut index = SimilarityIndex::<Global, Object>::new(&bounds, d_max);
//! let poses: Vec<Se2<Global, Object>> = (0..100)
//!     .map(|i| Se2::new_unchecked(0.15 * i as f64, 7.0 + (i % 7) as f64 * 0.3, 0.1 * i as f64))
//!     .collect();
//! for p in &poses {
//!     index.insert(p);
//! }
//! let sample = Se2::new_unchecked(4.0, 8.0, 1.0);
//! assert_eq!(index.closest(&sample), brute_force_closest(&poses, &sample, d_max));
//! ```

use std::marker::PhantomData;

use exp_core::{Bounds, Se2, similarity_raw, unit_pose};

use crate::rrt::{ClosestNode, NodeId};

/// Average nodes per cell above which the grid is refined.
const MAX_PER_CELL: usize = 3;
/// The grid never gets finer than this, metres.
const MIN_CELL_M: f64 = 0.02;
/// Relative slack on distance bounds, so rounding in the distance can never prune a node that
/// ties or beats the best.
const BOUND_SLACK: f64 = 1e-9;

/// The reference: the index and Eq. 3 similarity of the most similar pose, ties to the lowest
/// index. `None` for no poses.
#[must_use]
pub fn brute_force_closest<A, B>(
    poses: &[Se2<A, B>],
    sample: &Se2<A, B>,
    d_max: f64,
) -> Option<(NodeId, f64)> {
    let q = unit_pose(sample);
    let mut best: Option<(usize, f64)> = None;
    for (i, p) in poses.iter().enumerate() {
        let s = similarity_raw(unit_pose(p), q, d_max);
        if best.is_none_or(|(_, b)| s > b) {
            best = Some((i, s));
        }
    }
    best.map(|(i, s)| (NodeId(i as u32), s))
}

/// A grid index answering "which node maximises Eq. 3 for this sample" exactly.
/// See the [module docs](self).
#[derive(Debug, Clone)]
pub struct SimilarityIndex<A, B> {
    d_max: f64,
    origin: [f64; 2],
    extent: [f64; 2],
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// Each node's heading as (cos, sin).
    headings: Vec<[f64; 2]>,
    /// One grid per heading bin ([`HEADING_BINS`] bins of equal width from -pi), or one
    /// grid for all up to [`BIN_FROM_NODES`] nodes.
    bins: Vec<Grid>,
    /// `cos(k w)` and `sin(k w)` for the bin width `w`, `k = 0..=HEADING_BINS / 2`.
    cos_k: Vec<f64>,
    sin_k: Vec<f64>,
    _frames: PhantomData<fn(B) -> A>,
}

/// The bounding box of no nodes.
const EMPTY_BOX: [f64; 4] = [
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::INFINITY,
    f64::NEG_INFINITY,
];

/// How many heading bins [`SimilarityIndex`] keeps once it holds more than
/// [`BIN_FROM_NODES`] nodes.
pub const HEADING_BINS: usize = 16;

/// Up to this many nodes [`SimilarityIndex`] keeps them in one grid: a small tree is
/// searched fastest in one (each bin's search has a fixed cost).
pub const BIN_FROM_NODES: usize = 512;

/// Slack added to a heading bin's cosine bound, so that rounding (in a node's (cos, sin), in
/// which bin a heading right at an edge falls, in the bound itself) can never prune a node
/// that ties or beats the best.
const COS_SLACK: f64 = 1e-9;

/// The nodes of one heading bin in a uniform grid.
#[derive(Debug, Clone)]
struct Grid {
    cell_m: f64,
    nx: usize,
    ny: usize,
    cells: Vec<Vec<u32>>,
    /// The bin's nodes, in id order.
    ids: Vec<u32>,
    /// Inclusive cell range `[x0, x1, y0, y1]` that holds nodes.
    occupied: Option<[usize; 4]>,
    /// The nodes' bounding box, `[min x, max x, min y, max y]`.
    bbox: [f64; 4],
}

/// The node coordinates a [`Grid`] reads.
struct Nodes<'a> {
    xs: &'a [f64],
    ys: &'a [f64],
    headings: &'a [[f64; 2]],
    origin: [f64; 2],
    extent: [f64; 2],
}

impl<A, B> SimilarityIndex<A, B> {
    /// An empty index over `bounds` (nodes outside still work: the edge cells extend to
    /// infinity), scoring with `d_max`.
    #[must_use]
    pub fn new(bounds: &Bounds, d_max: f64) -> Self {
        let origin = bounds.min;
        let extent = [
            (bounds.max[0] - bounds.min[0]).max(MIN_CELL_M),
            (bounds.max[1] - bounds.min[1]).max(MIN_CELL_M),
        ];
        let coarse = extent[0].max(extent[1]) / 4.0;
        let w = std::f64::consts::TAU / HEADING_BINS as f64;
        let mut index = Self {
            d_max,
            origin,
            extent,
            xs: Vec::new(),
            ys: Vec::new(),
            headings: Vec::new(),
            bins: vec![Grid::empty()],
            cos_k: (0..=HEADING_BINS / 2)
                .map(|k| (k as f64 * w).cos())
                .collect(),
            sin_k: (0..=HEADING_BINS / 2)
                .map(|k| (k as f64 * w).sin())
                .collect(),
            _frames: PhantomData,
        };
        index.rebuild(0, coarse);
        index
    }

    /// Number of nodes.
    #[must_use]
    pub fn len(&self) -> usize {
        self.xs.len()
    }

    /// True if there are no nodes.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.xs.is_empty()
    }

    /// The finest cell size over the heading bins' grids, metres.
    #[must_use]
    pub fn cell_m(&self) -> f64 {
        self.bins
            .iter()
            .map(|g| g.cell_m)
            .fold(f64::INFINITY, f64::min)
    }

    /// Adds a node; its id is the number of nodes before it.
    pub fn insert(&mut self, pose: &Se2<A, B>) -> NodeId {
        let id = self.xs.len() as u32;
        self.xs.push(pose.x());
        self.ys.push(pose.y());
        let [_, _, c, sn] = unit_pose(pose);
        self.headings.push([c, sn]);
        if self.bins.len() == 1 && self.xs.len() > BIN_FROM_NODES {
            self.split_into_bins();
            return NodeId(id);
        }
        let b = heading_bin(c, sn, self.bins.len());
        let grid = &mut self.bins[b];
        grid.ids.push(id);
        if grid.ids.len() > MAX_PER_CELL * grid.cells.len() && grid.cell_m > MIN_CELL_M {
            let finer = (grid.cell_m / 2.0).max(MIN_CELL_M);
            self.rebuild(b, finer);
        } else {
            let (x, y) = (self.xs[id as usize], self.ys[id as usize]);
            let nodes = self.nodes();
            let (cx, cy) = self.bins[b].cell_of(&nodes, x, y);
            self.bins[b].place(id, cx, cy, x, y);
        }
        NodeId(id)
    }

    /// Removes every node, keeping the allocation.
    pub fn clear(&mut self) {
        self.xs.clear();
        self.ys.clear();
        self.headings.clear();
        let coarse = self.extent[0].max(self.extent[1]) / 4.0;
        self.bins.truncate(1);
        self.bins[0].ids.clear();
        self.rebuild(0, coarse);
    }

    /// From one grid to [`HEADING_BINS`]: every node into its heading's bin, each bin's
    /// grid refined until its average cell holds at most a few nodes.
    fn split_into_bins(&mut self) {
        let mut bins = vec![Grid::empty(); HEADING_BINS];
        for (id, h) in self.headings.iter().enumerate() {
            bins[heading_bin(h[0], h[1], HEADING_BINS)]
                .ids
                .push(id as u32);
        }
        self.bins = bins;
        let coarse = self.extent[0].max(self.extent[1]) / 4.0;
        for b in 0..HEADING_BINS {
            let mut cell_m = coarse;
            loop {
                let nx = (self.extent[0] / cell_m).ceil().max(1.0);
                let ny = (self.extent[1] / cell_m).ceil().max(1.0);
                let count = self.bins[b].ids.len() as f64;
                if count <= MAX_PER_CELL as f64 * nx * ny || cell_m <= MIN_CELL_M {
                    break;
                }
                cell_m = (cell_m / 2.0).max(MIN_CELL_M);
            }
            self.rebuild(b, cell_m);
        }
    }

    fn nodes(&self) -> Nodes<'_> {
        Nodes {
            xs: &self.xs,
            ys: &self.ys,
            headings: &self.headings,
            origin: self.origin,
            extent: self.extent,
        }
    }

    fn rebuild(&mut self, b: usize, cell_m: f64) {
        let nodes = Nodes {
            xs: &self.xs,
            ys: &self.ys,
            headings: &self.headings,
            origin: self.origin,
            extent: self.extent,
        };
        self.bins[b].rebuild(&nodes, cell_m);
    }

    /// The most similar node and its similarity (Eq. 3), ties to the lowest id.
    #[must_use]
    pub fn closest(&self, sample: &Se2<A, B>) -> Option<(NodeId, f64)> {
        if self.xs.is_empty() {
            return None;
        }
        let q = unit_pose(sample);
        let nodes = self.nodes();
        if !q.iter().all(|v| v.is_finite()) {
            return brute_force_ids(&nodes, 0..self.xs.len() as u32, q, self.d_max)
                .map(|(id, s)| (NodeId(id), s));
        }
        if self.bins.len() == 1 {
            // One grid: every heading in it (the bound on cos(dtheta) is 1).
            let mut best = None;
            self.bins[0].search(&nodes, q, self.d_max, 1.0, &mut best);
            return best.map(|(id, s)| (NodeId(id), s));
        }
        // The sample's heading bin, and where in it the heading lies.
        let w = std::f64::consts::TAU / HEADING_BINS as f64;
        let phi = q[3].atan2(q[2]);
        let own = angle_bin(phi, HEADING_BINS);
        let f = (phi - (-std::f64::consts::PI + own as f64 * w)).clamp(0.0, w);
        let (sf, cf) = f.sin_cos();
        let mut best: Option<(u32, f64)> = None;
        // Each bin's bound on cos(dtheta), for the fall-back below.
        let mut cos_bounds = [1.0; HEADING_BINS];
        self.bins[own].search(&nodes, q, self.d_max, 1.0, &mut best);
        // Then the bins outward on both sides, each with its bound on cos(dtheta): the
        // cosine of the angle from the sample's heading to the bin's nearer edge.
        let n = HEADING_BINS;
        for k in 1..=n / 2 {
            // Counter-clockwise bin `own + k` is `k w - f` away, clockwise bin `own - k`
            // `(k - 1) w + f`; at `k = n / 2` they are the same bin.
            let ccw = self.cos_k[k] * cf + self.sin_k[k] * sf;
            let cw = self.cos_k[k - 1] * cf - self.sin_k[k - 1] * sf;
            let sides = if k == n / 2 {
                [((own + k) % n, ccw.max(cw)), (usize::MAX, 0.0)]
            } else {
                [((own + k) % n, ccw), ((own + n - k) % n, cw)]
            };
            for (bin, cos) in sides {
                let bound = (cos + COS_SLACK).min(1.0);
                if bin != usize::MAX {
                    cos_bounds[bin] = bound;
                }
                if bin == usize::MAX || bound <= 0.0 {
                    // Nothing there scores above 0: it can only matter if nothing does.
                    continue;
                }
                self.bins[bin].search(&nodes, q, self.d_max, bound, &mut best);
            }
        }
        if best.is_none_or(|(_, s)| s <= 0.0) {
            // No node scores above 0: every one faces away from the sample, and the bins
            // searched above were searched whole. The best is then the least negative,
            // `d_max * c / dist` with `c <= 0`: the other bins, by their bound on it (their
            // cosine bound over their farthest node's distance), best first, each scanned.
            let mut order: Vec<(f64, usize)> = (0..HEADING_BINS)
                .filter(|&b| cos_bounds[b] <= 0.0 && !self.bins[b].ids.is_empty())
                .map(|b| {
                    let far = self.bins[b].farthest(q[0], q[1]);
                    let bound = if far > 0.0 {
                        self.d_max * cos_bounds[b] / far * (1.0 - BOUND_SLACK)
                    } else if cos_bounds[b] < 0.0 {
                        f64::NEG_INFINITY
                    } else {
                        0.0
                    };
                    (bound, b)
                })
                .collect();
            order.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
            for (bound, b) in order {
                if best.is_some_and(|(_, s)| bound < s) {
                    break;
                }
                let found =
                    brute_force_ids(&nodes, self.bins[b].ids.iter().copied(), q, self.d_max);
                if let Some((id, s)) = found
                    && best.is_none_or(|(bid, bs)| s > bs || (s == bs && id < bid))
                {
                    best = Some((id, s));
                }
            }
        }
        best.map(|(id, s)| (NodeId(id), s))
    }
}

/// The heading bin, of `n`, of a heading given as (cos, sin).
fn heading_bin(c: f64, s: f64, n: usize) -> usize {
    angle_bin(s.atan2(c), n)
}

/// The heading bin, of `n` of equal width from -pi, of an angle in [-pi, pi].
fn angle_bin(a: f64, n: usize) -> usize {
    let w = std::f64::consts::TAU / n as f64;
    let k = ((a + std::f64::consts::PI) / w).floor();
    if k.is_nan() || k < 0.0 {
        0
    } else {
        (k as usize).min(n - 1)
    }
}

/// The best of `ids` by Eq. 3, ties to the lowest id.
fn brute_force_ids(
    nodes: &Nodes<'_>,
    ids: impl Iterator<Item = u32>,
    q: [f64; 4],
    d_max: f64,
) -> Option<(u32, f64)> {
    let mut best: Option<(u32, f64)> = None;
    for id in ids {
        let s = similarity_raw(nodes.node(id), q, d_max);
        if best.is_none_or(|(bid, b)| s > b || (s == b && id < bid)) {
            best = Some((id, s));
        }
    }
    best
}

impl Nodes<'_> {
    fn node(&self, id: u32) -> [f64; 4] {
        let i = id as usize;
        [
            self.xs[i],
            self.ys[i],
            self.headings[i][0],
            self.headings[i][1],
        ]
    }
}

impl Grid {
    fn empty() -> Self {
        Self {
            cell_m: 1.0,
            nx: 1,
            ny: 1,
            cells: Vec::new(),
            ids: Vec::new(),
            occupied: None,
            bbox: EMPTY_BOX,
        }
    }

    /// The distance from `(x, y)` to the farthest corner of the nodes' bounding box: no node
    /// is farther.
    fn farthest(&self, x: f64, y: f64) -> f64 {
        let [x0, x1, y0, y1] = self.bbox;
        (x - x0)
            .abs()
            .max((x - x1).abs())
            .hypot((y - y0).abs().max((y - y1).abs()))
    }

    fn rebuild(&mut self, nodes: &Nodes<'_>, cell_m: f64) {
        self.cell_m = cell_m;
        self.nx = ((nodes.extent[0] / cell_m).ceil() as usize).max(1);
        self.ny = ((nodes.extent[1] / cell_m).ceil() as usize).max(1);
        self.cells.iter_mut().for_each(Vec::clear);
        self.cells.resize_with(self.nx * self.ny, Vec::new);
        self.occupied = None;
        self.bbox = EMPTY_BOX;
        for k in 0..self.ids.len() {
            let id = self.ids[k];
            let (x, y) = (nodes.xs[id as usize], nodes.ys[id as usize]);
            let (cx, cy) = self.cell_of(nodes, x, y);
            self.place(id, cx, cy, x, y);
        }
    }

    fn place(&mut self, id: u32, cx: usize, cy: usize, x: f64, y: f64) {
        self.cells[cy * self.nx + cx].push(id);
        let b = &mut self.bbox;
        *b = [b[0].min(x), b[1].max(x), b[2].min(y), b[3].max(y)];
        self.occupied = Some(match self.occupied {
            None => [cx, cx, cy, cy],
            Some([x0, x1, y0, y1]) => [x0.min(cx), x1.max(cx), y0.min(cy), y1.max(cy)],
        });
    }

    fn cell_of(&self, nodes: &Nodes<'_>, x: f64, y: f64) -> (usize, usize) {
        let clamp = |v: f64, n: usize| {
            if v.is_nan() || v < 0.0 {
                0
            } else {
                (v as usize).min(n - 1)
            }
        };
        (
            clamp((x - nodes.origin[0]) / self.cell_m, self.nx),
            clamp((y - nodes.origin[1]) / self.cell_m, self.ny),
        )
    }

    /// The distance from a sample in cell `(cx, cy)` (`f`: its distances to that cell's
    /// left, right, bottom and top sides) to the block of cells `occupied`: 0 inside.
    fn gap_to_block(occupied: [usize; 4], cx: usize, cy: usize, h: f64, f: [f64; 4]) -> f64 {
        let [ox0, ox1, oy0, oy1] = occupied;
        let gap = |lo: usize, hi: usize, c: usize, f_lo: f64, f_hi: f64| {
            if c < lo {
                f_hi + (lo - c - 1) as f64 * h
            } else if c > hi {
                f_lo + (c - hi - 1) as f64 * h
            } else {
                0.0
            }
        };
        gap(ox0, ox1, cx, f[0], f[1]).hypot(gap(oy0, oy1, cy, f[2], f[3]))
    }

    /// Folds into `best` every node of this grid that can beat or tie it, given that no
    /// node here has `cos(dtheta)` above `cos_bound` (> 0): rings of cells around the
    /// sample, in order of distance, until `d_max * cos_bound / dist` falls below the best.
    fn search(
        &self,
        nodes: &Nodes<'_>,
        q: [f64; 4],
        d_max: f64,
        cos_bound: f64,
        best: &mut Option<(u32, f64)>,
    ) {
        let Some([ox0, ox1, oy0, oy1]) = self.occupied else {
            return;
        };
        let (sx, sy) = (q[0], q[1]);
        let (cx, cy) = self.cell_of(nodes, sx, sy);
        let h = self.cell_m;
        let reach = d_max * cos_bound;
        // Distances from the sample to its own cell's sides.
        let x_lo = nodes.origin[0] + cx as f64 * h;
        let y_lo = nodes.origin[1] + cy as f64 * h;
        let (fl, fr) = (sx - x_lo, x_lo + h - sx);
        let (fb, ft) = (sy - y_lo, y_lo + h - sy);
        // No node of the occupied block can win: skip the bin.
        if let Some((_, b)) = *best {
            let dmin = Self::gap_to_block([ox0, ox1, oy0, oy1], cx, cy, h, [fl, fr, fb, ft]);
            if b > 0.0 && dmin > 0.0 && reach / (dmin * (1.0 - BOUND_SLACK)) < b {
                return;
            }
        }
        let score = |id: u32, best: &mut Option<(u32, f64)>| {
            let i = id as usize;
            let (dx, dy) = (nodes.xs[i] - sx, nodes.ys[i] - sy);
            if let Some((bid, b)) = *best {
                // Cheap pre-test with squared distances: reach / dist < b cannot win.
                let d2 = dx * dx + dy * dy;
                if b > 0.0 && reach * reach < b * b * d2 * (1.0 - BOUND_SLACK) {
                    return;
                }
                let s = similarity_raw(nodes.node(id), q, d_max);
                if s > b || (s == b && id < bid) {
                    *best = Some((id, s));
                }
            } else {
                *best = Some((id, similarity_raw(nodes.node(id), q, d_max)));
            }
        };
        // Rings nearer than the occupied block hold nothing: start at the first that meets it.
        let mut r = (ox0.saturating_sub(cx))
            .max(cx.saturating_sub(ox1))
            .max(oy0.saturating_sub(cy))
            .max(cy.saturating_sub(oy1));
        loop {
            // Cells of Chebyshev ring r around (cx, cy), clipped to the occupied box.
            let (xa, xb) = (cx.saturating_sub(r), cx + r);
            let (ya, yb) = (cy.saturating_sub(r), cy + r);
            let row = |y: usize, score: &mut dyn FnMut(u32)| {
                if y < oy0 || y > oy1 {
                    return;
                }
                for x in xa.max(ox0)..=xb.min(ox1) {
                    for &id in &self.cells[y * self.nx + x] {
                        score(id);
                    }
                }
            };
            let col = |x: usize, score: &mut dyn FnMut(u32)| {
                if x < ox0 || x > ox1 || r == 0 {
                    return;
                }
                let lo = (cy + 1).saturating_sub(r).max(oy0);
                let hi = (cy + r - 1).min(oy1);
                for y in lo..=hi {
                    for &id in &self.cells[y * self.nx + x] {
                        score(id);
                    }
                }
            };
            {
                let mut f = |id: u32| score(id, best);
                if r == 0 {
                    row(cy, &mut f);
                } else {
                    if cy >= r {
                        row(cy - r, &mut f);
                    }
                    row(cy + r, &mut f);
                    if cx >= r {
                        col(cx - r, &mut f);
                    }
                    col(cx + r, &mut f);
                }
            }
            // Every occupied cell visited?
            if xa <= ox0 && xb >= ox1 && ya <= oy0 && yb >= oy1 {
                break;
            }
            // Everything not yet visited lies outside the block of rings 0..=r, at least
            // this far away.
            let rf = r as f64 * h;
            let inf = f64::INFINITY;
            let left = if xa <= ox0 { inf } else { fl + rf };
            let right = if xb >= ox1 { inf } else { fr + rf };
            let down = if ya <= oy0 { inf } else { fb + rf };
            let up = if yb >= oy1 { inf } else { ft + rf };
            let dmin = left.min(right).min(down).min(up).max(0.0);
            if let Some((_, b)) = *best
                && dmin > 0.0
                && reach / (dmin * (1.0 - BOUND_SLACK)) < b
            {
                break;
            }
            r += 1;
        }
    }
}

impl<A, B> ClosestNode<Se2<A, B>> for SimilarityIndex<A, B> {
    fn insert(&mut self, id: NodeId, state: &Se2<A, B>) {
        debug_assert_eq!(id.index(), self.len(), "nodes arrive in id order");
        SimilarityIndex::insert(self, state);
    }

    fn closest(&self, sample: &Se2<A, B>) -> Option<NodeId> {
        SimilarityIndex::closest(self, sample).map(|(id, _)| id)
    }
}

/// Brute-force Eq. 3 closest node, the reference [`SimilarityIndex`] is tested against.
#[derive(Debug, Clone)]
pub struct BruteForceSimilarity<A, B> {
    d_max: f64,
    poses: Vec<Se2<A, B>>,
}

impl<A, B> BruteForceSimilarity<A, B> {
    /// An empty scan scoring with `d_max`.
    #[must_use]
    pub fn new(d_max: f64) -> Self {
        Self {
            d_max,
            poses: Vec::new(),
        }
    }
}

impl<A, B> ClosestNode<Se2<A, B>> for BruteForceSimilarity<A, B> {
    fn insert(&mut self, _id: NodeId, state: &Se2<A, B>) {
        self.poses.push(*state);
    }
    fn closest(&self, sample: &Se2<A, B>) -> Option<NodeId> {
        brute_force_closest(&self.poses, sample, self.d_max).map(|(id, _)| id)
    }
}
