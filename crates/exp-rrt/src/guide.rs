//! A guide for Exp-RRT's sampling in maze-like maps: the free-space distance to the goal.
//!
//! A plain RRT grows into every corridor of a maze in proportion to its area (the Voronoi
//! bias), dead ends included. The guide is a grid of geodesic distances to the goal over the
//! cells where the object's centre may be: those at least the object's *origin radius* (the
//! distance from the body origin to the nearest point of the footprint's boundary) from every
//! obstacle and from the bounds, less the clearance field's own slack. That is a necessary
//! condition for the object to be there, whatever its heading, so a route the object can take
//! is never cut off; the guide may still lead along corridors the object cannot turn in, which
//! is why it only biases the sampling and never decides what a valid push is.
//!
//! [`GuideField`] is the grid (Dijkstra over 8-connected cells, one pass per goal, about a
//! millisecond on a 15 m x 15 m map at 10 cm; the planner keeps the last one, so re-plans
//! toward the same goal share it); [`GuideField::descend`] walks it downhill, toward the
//! goal.
//!
//! The planner's guided samples ([`crate::ExpRrtConfig::guide`], [`GuideConfig`]):
//!
//! - start once the tree has [`GuideConfig::after_nodes`] nodes, so small problems are
//!   planned exactly as without a guide;
//! - are a share [`GuideConfig::bias`] of the non-goal samples; the rest stay uniform;
//! - lie [`GuideConfig::lookahead_m`] downhill of the tree node with the least guide
//!   distance, scattered by [`GuideConfig::spread_m`], with that node's heading (the
//!   goal's, where the walk reaches the goal's cell), scattered by
//!   [`GuideConfig::yaw_spread_rad`];
//! - pause while the least guide distance has not fallen by a cell over the last
//!   [`GuideConfig::stall_nodes`] nodes, and resume when it does.
//!
//! Measured side by side with the synthetic library on the shipped maps
//! (`crates/exp-rrt/BENCHMARKS.md`): the maze's median search fell from 26 ms to 4 ms, and
//! the p95 over all maps from 31 ms to 5-6 ms, with the same pushes per plan.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use exp_core::na::Point2;
use exp_core::rng::DetRng;
use rand::RngExt as _;

use crate::collision::MapChecker;

/// Settings of guided sampling ([`crate::ExpRrtConfig::guide`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuideConfig {
    /// Probability that a non-goal sample is a guided one (default 0.5); the rest are
    /// uniform.
    pub bias: f64,
    /// The guide is built (and guided samples drawn) only once the tree has this many nodes
    /// (default 150): most problems in open maps are solved before, and never pay for it.
    pub after_nodes: usize,
    /// Grid cell size, metres (default 0.1; at least 0.01, and coarsened on maps too large
    /// for 4 million cells).
    pub cell_m: f64,
    /// A guided sample lies this far downhill of the most advanced node, metres: uniform in
    /// `[lookahead_m[0], lookahead_m[1]]` (default 0.3 to 1.5).
    pub lookahead_m: [f64; 2],
    /// Standard deviation of the sample's position about the downhill point, metres
    /// (default 0.25).
    pub spread_m: f64,
    /// Standard deviation of the sample's heading about the node's (or, where the walk
    /// downhill reaches the goal's cell, about the goal's), radians (default 0.5).
    pub yaw_spread_rad: f64,
    /// Guided sampling pauses while the tree's least guide distance has not fallen by a
    /// cell over the last this many nodes (default 800), and resumes when it does: near
    /// the goal, or behind a passage the object cannot take, the tree needs its uniform
    /// samples.
    pub stall_nodes: usize,
}

impl Default for GuideConfig {
    fn default() -> Self {
        Self {
            bias: 0.5,
            after_nodes: 150,
            cell_m: 0.1,
            lookahead_m: [0.3, 1.5],
            spread_m: 0.25,
            yaw_spread_rad: 0.5,
            stall_nodes: 800,
        }
    }
}

/// How much the clearance field may underestimate a distance, metres: its cells' two
/// half-diagonals at the finest resolution (4 cm), with a margin.
const FIELD_SLACK_M: f64 = 0.06;

/// The largest guide grid: 4 million cells (a 200 m x 200 m map at 10 cm); finer cells on
/// a larger map are coarsened to fit.
const MAX_CELLS: f64 = 4.0e6;

/// The smallest accepted [`GuideConfig::cell_m`], metres.
const MIN_CELL_M: f64 = 0.01;

impl GuideConfig {
    /// Checks every setting, naming the first bad one.
    ///
    /// # Errors
    ///
    /// [`crate::Error::InvalidConfig`] naming the field.
    pub fn validate(&self) -> crate::Result<()> {
        self.validate_in(false)
    }

    /// [`GuideConfig::validate`], naming fields under `transit.` for the transit planner's
    /// guide.
    pub(crate) fn validate_in(&self, transit: bool) -> crate::Result<()> {
        let name = |plain: &'static str, nested: &'static str| if transit { nested } else { plain };
        let bad = |field: &'static str, reason: String| {
            Err(crate::Error::InvalidConfig { field, reason })
        };
        if !(0.0..=1.0).contains(&self.bias) {
            return bad(
                name("guide.bias", "transit.guide.bias"),
                format!("must be a probability in [0, 1], got {}", self.bias),
            );
        }
        if !(self.cell_m.is_finite() && self.cell_m >= MIN_CELL_M) {
            return bad(
                name("guide.cell_m", "transit.guide.cell_m"),
                format!(
                    "must be a finite number of at least {MIN_CELL_M} m, got {}",
                    self.cell_m
                ),
            );
        }
        if self.stall_nodes == 0 {
            return bad(
                name("guide.stall_nodes", "transit.guide.stall_nodes"),
                "must be at least 1 (0 would never guide; use `None` for no guide)".into(),
            );
        }
        let [lo, hi] = self.lookahead_m;
        if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi) {
            return bad(
                name("guide.lookahead_m", "transit.guide.lookahead_m"),
                format!("must be finite with 0 <= min <= max, got {lo}, {hi}"),
            );
        }
        for (field, v) in [
            (
                name("guide.spread_m", "transit.guide.spread_m"),
                self.spread_m,
            ),
            (
                name("guide.yaw_spread_rad", "transit.guide.yaw_spread_rad"),
                self.yaw_spread_rad,
            ),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(
                    field,
                    format!("must be a non-negative finite number, got {v}"),
                );
            }
        }
        Ok(())
    }
}

/// Geodesic distances to a goal over the cells where an object's centre may be (see the
/// [module docs](self)).
#[derive(Debug, Clone)]
pub struct GuideField {
    origin: [f64; 2],
    cell_m: f64,
    nx: usize,
    ny: usize,
    /// Metres to the goal along 8-connected free cells; infinite where unreachable.
    cost: Vec<f32>,
}

impl GuideField {
    /// The field toward `goal` for a centre that must keep `radius` from obstacles and
    /// bounds (lowered by the clearance field's slack), over cells of `cell_m`.
    ///
    /// The goal's own cell is always free, so a goal next to a wall still has a field.
    #[must_use]
    pub fn new(checker: &MapChecker, goal: Point2<f64>, radius: f64, cell_m: f64) -> Self {
        let b = checker.bounds();
        let origin = [b.mins.x, b.mins.y];
        let area = (b.maxs.x - b.mins.x) * (b.maxs.y - b.mins.y);
        let cell_m = cell_m.max((area / MAX_CELLS).sqrt());
        let nx = (((b.maxs.x - b.mins.x) / cell_m).ceil() as usize).max(1);
        let ny = (((b.maxs.y - b.mins.y) / cell_m).ceil() as usize).max(1);
        // A positive need even for a point, so that no cell inside an obstacle (where the
        // bound is 0) counts as free.
        let need = (radius - FIELD_SLACK_M).max(f64::MIN_POSITIVE);
        let free: Vec<bool> = (0..nx * ny)
            .map(|k| {
                let x = origin[0] + ((k % nx) as f64 + 0.5) * cell_m;
                let y = origin[1] + ((k / nx) as f64 + 0.5) * cell_m;
                let to_bounds = (x - b.mins.x)
                    .min(b.maxs.x - x)
                    .min(y - b.mins.y)
                    .min(b.maxs.y - y);
                to_bounds >= need && checker.clearance_lower_bound(x, y) >= need
            })
            .collect();
        let mut field = Self {
            origin,
            cell_m,
            nx,
            ny,
            cost: vec![f32::INFINITY; nx * ny],
        };
        let Some(g) = field.cell(goal) else {
            return field;
        };
        // Dijkstra in integer millimetres (exact ordering, no float keys).
        let straight = (cell_m * 1000.0).round().max(1.0) as u32;
        let diagonal = (cell_m * std::f64::consts::SQRT_2 * 1000.0).round() as u32;
        let mut dist = vec![u32::MAX; nx * ny];
        let mut heap = BinaryHeap::new();
        dist[g] = 0;
        heap.push(Reverse((0u32, g)));
        while let Some(Reverse((d, k))) = heap.pop() {
            if d > dist[k] {
                continue;
            }
            let (x, y) = (k % nx, k / nx);
            for (dx, dy) in NEIGHBOURS {
                let Some((ax, ay)) = neighbour(x, y, dx, dy, nx, ny) else {
                    continue;
                };
                let a = ay * nx + ax;
                if !free[a] {
                    continue;
                }
                let step = if dx != 0 && dy != 0 {
                    // No corner cutting between two blocked cells.
                    if !free[y * nx + ax] || !free[ay * nx + x] {
                        continue;
                    }
                    diagonal
                } else {
                    straight
                };
                let nd = d + step;
                if nd < dist[a] {
                    dist[a] = nd;
                    heap.push(Reverse((nd, a)));
                }
            }
        }
        for (c, d) in field.cost.iter_mut().zip(&dist) {
            if *d != u32::MAX {
                *c = *d as f32 / 1000.0;
            }
        }
        field
    }

    /// The cell size, metres (the configured one, or coarser on a very large map).
    #[must_use]
    pub fn cell_m(&self) -> f64 {
        self.cell_m
    }

    /// The cell holding `p`, if inside the grid.
    fn cell(&self, p: Point2<f64>) -> Option<usize> {
        let cx = ((p.x - self.origin[0]) / self.cell_m).floor();
        let cy = ((p.y - self.origin[1]) / self.cell_m).floor();
        if cx >= 0.0 && cy >= 0.0 && (cx as usize) < self.nx && (cy as usize) < self.ny {
            Some(cy as usize * self.nx + cx as usize)
        } else {
            None
        }
    }

    fn centre(&self, k: usize) -> Point2<f64> {
        Point2::new(
            self.origin[0] + ((k % self.nx) as f64 + 0.5) * self.cell_m,
            self.origin[1] + ((k / self.nx) as f64 + 0.5) * self.cell_m,
        )
    }

    /// The geodesic distance from `p`'s cell to the goal, metres: infinite where the goal
    /// cannot be reached (or `p` is outside the grid).
    #[must_use]
    pub fn cost(&self, p: Point2<f64>) -> f64 {
        self.cell(p)
            .map_or(f64::INFINITY, |k| f64::from(self.cost[k]))
    }

    /// Walks downhill from `p` for about `distance` metres (or until the goal's cell), each
    /// step to the neighbouring cell of least cost; the centre of the cell reached. `None`
    /// when `p` cannot reach the goal.
    #[must_use]
    pub fn descend(&self, p: Point2<f64>, distance: f64) -> Option<Point2<f64>> {
        let mut k = self.cell(p)?;
        if !self.cost[k].is_finite() {
            return None;
        }
        let mut walked = 0.0;
        while walked < distance && self.cost[k] > 0.0 {
            let (x, y) = (k % self.nx, k / self.nx);
            let mut next = k;
            for (dx, dy) in NEIGHBOURS {
                let Some((ax, ay)) = neighbour(x, y, dx, dy, self.nx, self.ny) else {
                    continue;
                };
                let a = ay * self.nx + ax;
                // Never between two cells the goal cannot be reached from, as the field
                // itself was built.
                if dx != 0
                    && dy != 0
                    && !(self.cost[y * self.nx + ax].is_finite()
                        && self.cost[ay * self.nx + x].is_finite())
                {
                    continue;
                }
                if self.cost[a] < self.cost[next] {
                    next = a;
                }
            }
            if next == k {
                break;
            }
            walked += f64::from(self.cost[k] - self.cost[next]);
            k = next;
        }
        Some(self.centre(k))
    }
}

/// A guided sampler's view of its tree: the node of least guide distance, and whether the
/// tree still advances (see [`GuideConfig::stall_nodes`]).
#[derive(Debug, Clone)]
pub(crate) struct Frontier<S> {
    /// Its guide distance, its position, the node.
    best: Option<(f64, Point2<f64>, S)>,
    nodes: usize,
    /// The guide distance last bettered by a cell, and the node count then.
    progress: f64,
    progressed_at: usize,
}

impl<S: Copy> Frontier<S> {
    pub(crate) fn new() -> Self {
        Self {
            best: None,
            nodes: 0,
            progress: f64::INFINITY,
            progressed_at: 0,
        }
    }

    /// Counts a new node `s`, at `p`.
    pub(crate) fn observe(&mut self, field: &GuideField, p: Point2<f64>, s: S) {
        self.nodes += 1;
        let c = field.cost(p);
        if c.is_finite() && self.best.as_ref().is_none_or(|(b, _, _)| c < *b) {
            self.best = Some((c, p, s));
        }
        if c < self.progress - field.cell_m {
            self.progress = c;
            self.progressed_at = self.nodes;
        }
    }

    /// Starts the stall count afresh (when the guide is built after some nodes).
    pub(crate) fn restart_stall(&mut self) {
        self.progressed_at = self.nodes;
    }

    /// With probability [`GuideConfig::bias`], unless the tree has stalled: the point
    /// [`GuideConfig::lookahead_m`] downhill of the most advanced node, and that node.
    pub(crate) fn target(
        &self,
        field: &GuideField,
        g: &GuideConfig,
        rng: &mut DetRng,
    ) -> Option<(Point2<f64>, S)> {
        let (_, from, node) = self.best?;
        if self.nodes - self.progressed_at >= g.stall_nodes || rng.random::<f64>() >= g.bias {
            return None;
        }
        let [lo, hi] = g.lookahead_m;
        let ahead = lo + (hi - lo) * rng.random::<f64>();
        field.descend(from, ahead).map(|p| (p, node))
    }
}

/// The cell `(x + dx, y + dy)`, if inside an `nx` x `ny` grid.
fn neighbour(
    x: usize,
    y: usize,
    dx: isize,
    dy: isize,
    nx: usize,
    ny: usize,
) -> Option<(usize, usize)> {
    let ax = x.checked_add_signed(dx).filter(|&v| v < nx)?;
    let ay = y.checked_add_signed(dy).filter(|&v| v < ny)?;
    Some((ax, ay))
}

const NEIGHBOURS: [(isize, isize); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];

#[cfg(test)]
mod tests {
    use exp_core::Map;

    use super::*;

    fn map(extra: &str) -> MapChecker {
        let m = Map::from_toml_str(&format!(
            "name = \"t\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [10.0, 10.0]\n{extra}"
        ))
        .unwrap();
        MapChecker::new(&m)
    }

    #[test]
    fn in_an_empty_room_the_cost_is_close_to_the_straight_distance() {
        let c = map("");
        let goal = Point2::new(8.0, 8.0);
        let f = GuideField::new(&c, goal, 0.3, 0.1);
        for p in [[1.0, 1.0], [1.0, 8.0], [5.0, 2.0], [8.0, 8.0]] {
            let p = Point2::new(p[0], p[1]);
            let straight = (p - goal).norm();
            // 8-connected paths are at most 8.3% longer than straight lines, plus a cell.
            let cost = f.cost(p);
            assert!(
                cost >= straight - 0.15 && cost <= straight * 1.083 + 0.15,
                "{p:?}: {cost} vs {straight}"
            );
        }
        // Too near the bounds for the radius: unreachable.
        assert!(f.cost(Point2::new(0.05, 5.0)).is_infinite());
    }

    #[test]
    fn a_wall_makes_the_way_round_it_the_cost() {
        // A wall at x = 5 from y = 0 to y = 8; the gap is above it.
        let c = map(
            "[[obstacles]]\nkind = \"box\"\ncenter = [5.0, 4.0]\nsize = [0.2, 8.0]\nyaw = 0.0\n",
        );
        let goal = Point2::new(8.0, 1.0);
        let f = GuideField::new(&c, goal, 0.3, 0.1);
        let p = Point2::new(2.0, 1.0);
        // Up to the gap's corner (about (5, 8.4)) and down again: about 7.9 + 7.9 m.
        let round = (Point2::new(5.0, 8.45) - p).norm() + (Point2::new(5.0, 8.45) - goal).norm();
        let cost = f.cost(p);
        assert!(
            cost >= round - 0.2 && cost <= round * 1.083 + 0.2,
            "{cost} vs {round}"
        );
        // Inside the wall: unreachable.
        assert!(f.cost(Point2::new(5.0, 4.0)).is_infinite());
    }

    #[test]
    fn descending_never_climbs_and_ends_at_the_goal() {
        let c = map(
            "[[obstacles]]\nkind = \"box\"\ncenter = [5.0, 4.0]\nsize = [0.2, 8.0]\nyaw = 0.0\n",
        );
        let goal = Point2::new(8.0, 1.0);
        let f = GuideField::new(&c, goal, 0.3, 0.1);
        let mut p = Point2::new(2.0, 1.0);
        let mut cost = f.cost(p);
        for _ in 0..100 {
            let q = f.descend(p, 0.5).unwrap();
            let c = f.cost(q);
            assert!(c <= cost, "climbed from {cost} to {c}");
            // It walks the distance asked for (a step is at most one diagonal).
            if c > 0.0 {
                assert!(
                    cost - c >= 0.5 - 1e-4 && cost - c <= 0.5 + 0.15,
                    "{cost} -> {c}"
                );
            }
            cost = c;
            p = q;
        }
        assert!(f.cost(p).abs() < 1e-9);
        assert!((p - goal).norm() < 0.1);
        // Where the goal cannot be reached, there is no way down.
        assert_eq!(f.descend(Point2::new(5.0, 4.0), 1.0), None);
    }

    #[test]
    fn even_for_a_point_the_inside_of_an_obstacle_is_closed() {
        let c = map(
            "[[obstacles]]\nkind = \"box\"\ncenter = [5.0, 5.0]\nsize = [2.0, 2.0]\nyaw = 0.0\n",
        );
        let f = GuideField::new(&c, Point2::new(1.0, 1.0), 0.0, 0.1);
        assert!(f.cost(Point2::new(5.0, 5.0)).is_infinite());
        assert!(f.cost(Point2::new(8.0, 8.0)).is_finite());
    }

    #[test]
    fn a_gap_narrower_than_the_object_is_closed() {
        // Two walls leave a 0.4 m gap at y in [4.8, 5.2]: a 0.3 m origin radius cannot pass.
        let walls = "[[obstacles]]\nkind = \"box\"\ncenter = [5.0, 2.4]\nsize = [0.2, 4.8]\nyaw = 0.0\n\
                     [[obstacles]]\nkind = \"box\"\ncenter = [5.0, 7.6]\nsize = [0.2, 4.8]\nyaw = 0.0\n";
        let c = map(walls);
        let goal = Point2::new(8.0, 5.0);
        assert!(
            GuideField::new(&c, goal, 0.3, 0.1)
                .cost(Point2::new(2.0, 5.0))
                .is_infinite()
        );
        // A 0.15 m radius passes.
        assert!(
            GuideField::new(&c, goal, 0.15, 0.1)
                .cost(Point2::new(2.0, 5.0))
                .is_finite()
        );
    }
}
