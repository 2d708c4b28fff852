//! Exp-RRT's closest node: the tree node of maximum Eq. 3 similarity to a sample, found
//! exactly and in sub-linear time.
//!
//! Eq. 3 is `sim = d_max / dist * cos(dtheta)`, so `sim <= d_max / dist`: a node farther
//! than `d` from the sample cannot beat `d_max / d`. [`SimilarityIndex`] keeps the nodes in a
//! uniform grid and visits the cells ring by ring, in order of increasing distance from the
//! sample; it stops as soon as the distance to the next ring makes `d_max / dist` fall below
//! the best similarity found. Ties (equal similarity, including `+inf` at zero distance) go
//! to the lowest node id, exactly as [`brute_force_closest`] decides them; the two are
//! compared by a property test. Every candidate that can matter is scored with
//! [`exp_core::similarity_raw`] itself, so the answer is the brute-force answer bit for bit.
//!
//! The cell size adapts to the tree: it halves (and the grid is rebuilt) whenever the
//! average cell holds more than a few nodes, and the rings are clipped to the bounding box
//! of the nodes so a small tree far from the sample is not searched cell by empty cell.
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
    cell_m: f64,
    nx: usize,
    ny: usize,
    cells: Vec<Vec<u32>>,
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// Each node's heading as (cos, sin).
    headings: Vec<[f64; 2]>,
    /// Inclusive cell range `[x0, x1, y0, y1]` that holds nodes.
    occupied: Option<[usize; 4]>,
    _frames: PhantomData<fn(B) -> A>,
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
        let cell_m = extent[0].max(extent[1]) / 4.0;
        let mut index = Self {
            d_max,
            origin,
            extent,
            cell_m,
            nx: 1,
            ny: 1,
            cells: Vec::new(),
            xs: Vec::new(),
            ys: Vec::new(),
            headings: Vec::new(),
            occupied: None,
            _frames: PhantomData,
        };
        index.rebuild(cell_m);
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

    /// The current cell size, metres.
    #[must_use]
    pub fn cell_m(&self) -> f64 {
        self.cell_m
    }

    /// Adds a node; its id is the number of nodes before it.
    pub fn insert(&mut self, pose: &Se2<A, B>) -> NodeId {
        let id = self.xs.len() as u32;
        self.xs.push(pose.x());
        self.ys.push(pose.y());
        let [_, _, c, sn] = unit_pose(pose);
        self.headings.push([c, sn]);
        if self.xs.len() > MAX_PER_CELL * self.cells.len() && self.cell_m > MIN_CELL_M {
            self.rebuild((self.cell_m / 2.0).max(MIN_CELL_M));
        } else {
            self.place(id);
        }
        NodeId(id)
    }

    /// Removes every node, keeping the allocation.
    pub fn clear(&mut self) {
        self.xs.clear();
        self.ys.clear();
        self.headings.clear();
        let coarse = self.extent[0].max(self.extent[1]) / 4.0;
        self.rebuild(coarse);
    }

    fn rebuild(&mut self, cell_m: f64) {
        self.cell_m = cell_m;
        self.nx = ((self.extent[0] / cell_m).ceil() as usize).max(1);
        self.ny = ((self.extent[1] / cell_m).ceil() as usize).max(1);
        self.cells.iter_mut().for_each(Vec::clear);
        self.cells.resize_with(self.nx * self.ny, Vec::new);
        self.occupied = None;
        for id in 0..self.xs.len() as u32 {
            self.place(id);
        }
    }

    fn place(&mut self, id: u32) {
        let i = id as usize;
        let (cx, cy) = self.cell_of(self.xs[i], self.ys[i]);
        self.cells[cy * self.nx + cx].push(id);
        self.occupied = Some(match self.occupied {
            None => [cx, cx, cy, cy],
            Some([x0, x1, y0, y1]) => [x0.min(cx), x1.max(cx), y0.min(cy), y1.max(cy)],
        });
    }

    fn cell_of(&self, x: f64, y: f64) -> (usize, usize) {
        let clamp = |v: f64, n: usize| {
            if v.is_nan() || v < 0.0 {
                0
            } else {
                (v as usize).min(n - 1)
            }
        };
        (
            clamp((x - self.origin[0]) / self.cell_m, self.nx),
            clamp((y - self.origin[1]) / self.cell_m, self.ny),
        )
    }

    /// The most similar node and its similarity (Eq. 3), ties to the lowest id.
    #[must_use]
    pub fn closest(&self, sample: &Se2<A, B>) -> Option<(NodeId, f64)> {
        let [ox0, ox1, oy0, oy1] = self.occupied?;
        let q = unit_pose(sample);
        let (sx, sy) = (q[0], q[1]);
        let (cx, cy) = self.cell_of(sx, sy);
        let h = self.cell_m;
        // Distances from the sample to its own cell's sides; a side beyond which no
        // occupied cell lies is infinitely far.
        let x_lo = self.origin[0] + cx as f64 * h;
        let y_lo = self.origin[1] + cy as f64 * h;
        let (fl, fr) = (sx - x_lo, x_lo + h - sx);
        let (fb, ft) = (sy - y_lo, y_lo + h - sy);
        let mut best: Option<(u32, f64)> = None;
        let d_max = self.d_max;
        let score = |id: u32, best: &mut Option<(u32, f64)>| {
            let i = id as usize;
            let node = |i: usize| {
                [
                    self.xs[i],
                    self.ys[i],
                    self.headings[i][0],
                    self.headings[i][1],
                ]
            };
            let (dx, dy) = (self.xs[i] - sx, self.ys[i] - sy);
            if let Some((bid, b)) = *best {
                // Cheap pre-test with squared distances: d_max / dist < b cannot win.
                let d2 = dx * dx + dy * dy;
                if b > 0.0 && d_max * d_max < b * b * d2 * (1.0 - BOUND_SLACK) {
                    return;
                }
                let s = similarity_raw(node(i), q, d_max);
                if s > b || (s == b && id < bid) {
                    *best = Some((id, s));
                }
            } else {
                let s = similarity_raw(node(i), q, d_max);
                *best = Some((id, s));
            }
        };
        let mut r = 0usize;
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
                let mut f = |id: u32| score(id, &mut best);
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
            if let Some((_, b)) = best
                && dmin > 0.0
                && d_max / (dmin * (1.0 - BOUND_SLACK)) < b
            {
                break;
            }
            r += 1;
        }
        best.map(|(id, s)| (NodeId(id), s))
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
