//! Accelerated collision checks against a [`Map`]: a clearance field that accepts a
//! footprint far from every obstacle in one lookup, a uniform broad-phase grid over the
//! obstacles' bounding boxes, then exact tests: in closed form for discs and convex polygons
//! ([`crate::convex`]), parry2d's for any other shape.
//!
//! [`MapChecker::collides`] answers what [`Map::collides_shape`] answers, but for exact
//! contact, where the two round differently (a property test compares them): a footprint
//! collides when its bounding box leaves the map bounds or
//! it intersects an obstacle (touching counts). Only the obstacles whose boxes overlap the
//! query's grid cells are tested, each at most once per query.
//!
//! The clearance field ([`MapChecker::clearance_lower_bound`]) holds, for every cell of a
//! 4 cm grid (coarser on maps over 80 m x 80 m), a lower bound on the distance from any point of the cell to the nearest
//! obstacle: the Euclidean distance transform of the cells an obstacle touches, less the
//! two half-diagonals that separate a point from its cell's centre and an obstacle from
//! its cell's centre. A footprint whose bounding disc lies inside that bound touches no
//! obstacle, so most placements in free space cost one lookup and no exact test. An
//! elongated footprint is also held by two smaller discs ([`PlacedShape::cover`]): where
//! furniture comes within the bounding disc but the field shows both of them clear, two
//! more lookups settle it (in the benchmark, 6 in 10 of the placements that passed the
//! exact tests). The bound is only ever used to answer "free"; property tests check it
//! against parry2d's distances, and the covers against the exact tests.

use exp_core::na::{Isometry2, Point2};
use exp_core::parry2d::bounding_volume::{Aabb, BoundingVolume};
use exp_core::parry2d::shape::{Capsule, Segment, Shape, SharedShape};
use exp_core::{Footprint, Map, shapes_intersect};

use crate::convex::{ConvexParts, PartsTemplate};

/// Broad-phase cell size, metres: about the size of the footprints queried.
const CELL_M: f64 = 0.5;
/// Clearance field cell size, metres (coarser on maps so large that the grid would hold
/// more than [`FIELD_MAX_CELLS`]).
const FIELD_CELL_M: f64 = 0.04;
/// What a clearance bound must exceed a radius by to count, metres: far above the
/// rounding of the bound and of parry2d's tests, so that touching still counts.
const FIELD_MARGIN_M: f64 = 1e-6;
/// Largest clearance field: 4 million cells (16 MB), a 80 m x 80 m map at 4 cm.
const FIELD_MAX_CELLS: f64 = 4.0e6;

/// A footprint ready for repeated queries: its parry2d shape and bounding radius.
#[derive(Clone)]
pub struct PlacedShape {
    /// The shape in the body frame.
    pub shape: SharedShape,
    /// The largest distance from the body origin to the shape.
    pub radius: f64,
    /// The largest distance from the body origin to a corner of the shape's local bounding
    /// box: parry2d bounds a compound by its rotated local box, so a disc of this radius
    /// holds the placed shape's box at any rotation.
    pub box_radius: f64,
    /// The shape's parts for the closed-form tests, ready to place.
    template: Option<PartsTemplate>,
    /// Two discs (body-frame centre, radius) that together hold the shape, each smaller
    /// than the bounding disc: see [`PlacedShape::cover`].
    cover: Option<Cover>,
}

/// Two discs, each a body-frame centre and a radius: [`PlacedShape::cover`].
pub type Cover = [(Point2<f64>, f64); 2];

impl std::fmt::Debug for PlacedShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PlacedShape")
            .field("radius", &self.radius)
            .finish_non_exhaustive()
    }
}

impl PlacedShape {
    /// The shape of a footprint.
    #[must_use]
    pub fn new(footprint: &Footprint) -> Self {
        Self::from_shape(footprint.shape(), footprint.bounding_radius())
    }

    /// A shape with its bounding radius.
    #[must_use]
    pub fn from_shape(shape: SharedShape, radius: f64) -> Self {
        let local = shape.compute_local_aabb();
        let box_radius = [local.mins, local.maxs]
            .iter()
            .flat_map(|a| [local.mins, local.maxs].map(move |b| a.x.hypot(b.y)))
            .fold(radius, f64::max);
        Self {
            template: PartsTemplate::of(shape.as_ref()),
            cover: two_disc_cover(&local, radius),
            shape,
            radius,
            box_radius,
        }
    }

    /// Two discs (centre in the body frame, radius) that together hold the shape: the two
    /// halves of its local bounding box, cut across its longer side, each in the disc
    /// through its corners. `None` where that disc is no smaller than the bounding one (a
    /// disc-like shape). A rectangle of 0.9 m x 0.55 m has a bounding radius of 0.53 m and
    /// a cover of two 0.36 m discs: where furniture comes within the first but not the
    /// second, [`MapChecker::collides`] settles the placement by two field lookups
    /// instead of exact tests.
    #[must_use]
    pub fn cover(&self) -> Option<Cover> {
        self.cover
    }

    /// The shape's parts placed at `iso` ([`ConvexParts::of`], from a template made once).
    #[must_use]
    pub fn parts_at(&self, iso: &Isometry2<f64>) -> Option<ConvexParts> {
        self.template.as_ref().map(|t| t.place(iso))
    }
}

struct ObstacleShape {
    iso: Isometry2<f64>,
    shape: SharedShape,
    aabb: Aabb,
    /// The shape's parts for the closed-form tests, if it has them.
    parts: Option<ConvexParts>,
}

/// A map prepared for fast collision queries. Immutable and `Sync`: one checker serves
/// many planning threads.
pub struct MapChecker {
    outer: Aabb,
    obstacles: Vec<ObstacleShape>,
    origin: [f64; 2],
    nx: usize,
    ny: usize,
    cells: Vec<Vec<u32>>,
    field: ClearanceField,
}

impl std::fmt::Debug for MapChecker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MapChecker")
            .field("obstacle_shapes", &self.obstacles.len())
            .field("grid", &(self.nx, self.ny))
            .finish_non_exhaustive()
    }
}

impl MapChecker {
    /// Prepares a (validated) map.
    #[must_use]
    pub fn new(map: &Map) -> Self {
        let outer = Aabb::new(Point2::from(map.bounds.min), Point2::from(map.bounds.max));
        let obstacles: Vec<ObstacleShape> = map
            .shapes()
            .into_iter()
            .map(|(iso, shape)| ObstacleShape {
                aabb: shape.compute_aabb(&iso),
                parts: ConvexParts::of(shape.as_ref(), &iso),
                iso,
                shape,
            })
            .collect();
        let origin = map.bounds.min;
        let nx = (((map.bounds.max[0] - origin[0]) / CELL_M).ceil() as usize).max(1);
        let ny = (((map.bounds.max[1] - origin[1]) / CELL_M).ceil() as usize).max(1);
        let mut checker = Self {
            outer,
            obstacles: Vec::new(),
            origin,
            nx,
            ny,
            cells: vec![Vec::new(); nx * ny],
            field: ClearanceField::new(map.bounds.min, map.bounds.max, &obstacles),
        };
        for (i, o) in obstacles.iter().enumerate() {
            let [x0, x1, y0, y1] = checker.cell_range(&o.aabb);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    checker.cells[y * nx + x].push(i as u32);
                }
            }
        }
        checker.obstacles = obstacles;
        checker
    }

    /// The map bounds as a box.
    #[must_use]
    pub fn bounds(&self) -> &Aabb {
        &self.outer
    }

    fn cell_range(&self, aabb: &Aabb) -> [usize; 4] {
        [
            cell_index(aabb.mins.x, self.origin[0], self.nx),
            cell_index(aabb.maxs.x, self.origin[0], self.nx),
            cell_index(aabb.mins.y, self.origin[1], self.ny),
            cell_index(aabb.maxs.y, self.origin[1], self.ny),
        ]
    }

    /// Calls `f` once for every obstacle whose box overlaps `aabb`; stops at the first
    /// `true` and returns it.
    fn any_overlapping(&self, aabb: &Aabb, mut f: impl FnMut(&ObstacleShape) -> bool) -> bool {
        let [x0, x1, y0, y1] = self.cell_range(aabb);
        for y in y0..=y1 {
            for x in x0..=x1 {
                for &i in &self.cells[y * self.nx + x] {
                    let o = &self.obstacles[i as usize];
                    if !o.aabb.intersects(aabb) {
                        continue;
                    }
                    // Test each obstacle in one cell only: the cell holding the lower corner
                    // of the overlap of the two boxes.
                    let cx = cell_index(o.aabb.mins.x.max(aabb.mins.x), self.origin[0], self.nx);
                    let cy = cell_index(o.aabb.mins.y.max(aabb.mins.y), self.origin[1], self.ny);
                    if (cx, cy) != (x, y) {
                        continue;
                    }
                    if f(o) {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// Whether a box lies inside the bounds and overlaps no obstacle's box: then anything
    /// inside it is collision-free.
    #[must_use]
    pub fn region_clear(&self, aabb: &Aabb) -> bool {
        self.outer.contains(aabb) && !self.any_overlapping(aabb, |_| true)
    }

    /// Whether `shape` placed at `iso` leaves the bounds or overlaps an obstacle; `radius`
    /// bounds the shape around its origin ([`PlacedShape::radius`]). Same answer as
    /// [`Map::collides_shape`], except at exact contact, where the closed-form tests of
    /// [`crate::convex`] and parry2d's GJK may round differently.
    #[must_use]
    pub fn collides(&self, placed: &PlacedShape, iso: &Isometry2<f64>) -> bool {
        let t = iso.translation.vector;
        let r = placed.radius;
        let disc = Aabb::new(Point2::new(t.x - r, t.y - r), Point2::new(t.x + r, t.y + r));
        let rb = placed.box_radius;
        let outer_disc = Aabb::new(
            Point2::new(t.x - rb, t.y - rb),
            Point2::new(t.x + rb, t.y + rb),
        );
        if !self.outer.contains(&outer_disc) {
            let exact = placed.shape.compute_aabb(iso);
            if !self.outer.contains(&exact) {
                return true;
            }
        }
        if self.field.lower_bound(t.x, t.y) > r + FIELD_MARGIN_M || self.cover_clear(placed, iso) {
            return false;
        }
        // The shape's placed parts, made at the first obstacle near enough to test.
        let mut parts: Option<Option<ConvexParts>> = None;
        self.any_overlapping(&disc, |o| {
            let mine = parts.get_or_insert_with(|| placed.parts_at(iso));
            match (mine, &o.parts) {
                (Some(p), Some(q)) => p.touches(q),
                _ => shapes_intersect(iso, placed.shape.as_ref(), &o.iso, o.shape.as_ref()),
            }
        })
    }

    /// Whether the clearance field shows both discs of the shape's cover
    /// ([`PlacedShape::cover`]) at `iso` clear of every obstacle: then the shape is clear
    /// of them too (the bounds are not tested here). False says nothing; always false
    /// without a cover.
    #[must_use]
    pub fn cover_clear(&self, placed: &PlacedShape, iso: &Isometry2<f64>) -> bool {
        placed.cover.is_some_and(|discs| {
            discs.iter().all(|(centre, radius)| {
                let c = iso * centre;
                self.field.lower_bound(c.x, c.y) > radius + FIELD_MARGIN_M
            })
        })
    }

    /// Whether the clearance field alone shows the disc swept along `a`-`b` clear of every
    /// obstacle: marching from `a`, each point's bound less the radius is a stretch of the
    /// segment the disc sweeps without touching anything. Gives up (false) where the bound
    /// leaves less than a centimetre, or after 64 steps.
    fn segment_clear_by_field(&self, a: &Point2<f64>, b: &Point2<f64>, radius: f64) -> bool {
        const MIN_STEP_M: f64 = 0.01;
        let ab = b - a;
        let len = ab.norm();
        let mut s = 0.0;
        for _ in 0..64 {
            let p = if len > 0.0 { a + ab * (s / len) } else { *a };
            // Every point within `step` of `p` is farther than `radius` from obstacles.
            let step = self.field.lower_bound(p.x, p.y) - radius - FIELD_MARGIN_M;
            if step < MIN_STEP_M {
                return false;
            }
            s += step;
            if s >= len {
                return true;
            }
        }
        false
    }

    /// A lower bound on the distance from `(x, y)` to the nearest obstacle, metres (the map
    /// bounds are not obstacles here): 0 on and near obstacles and outside the field's grid
    /// (which covers the bounds and may reach one cell beyond). See the
    /// [module docs](self).
    #[must_use]
    pub fn clearance_lower_bound(&self, x: f64, y: f64) -> f64 {
        self.field.lower_bound(x, y)
    }

    /// Whether every footprint of `placed` whose origin lies within `spread` of `center`,
    /// at any rotation, is clear ([`MapChecker::collides`] false for each): the disc that
    /// holds them all is inside the bounds and the clearance field shows it clear of
    /// every obstacle. False says nothing (the footprints are then tested one by one).
    #[must_use]
    pub fn all_clear_within(
        &self,
        placed: &PlacedShape,
        center: &Point2<f64>,
        spread: f64,
    ) -> bool {
        let rb = placed.box_radius + spread;
        self.outer.contains(&Aabb::new(
            Point2::new(center.x - rb, center.y - rb),
            Point2::new(center.x + rb, center.y + rb),
        )) && self.field.lower_bound(center.x, center.y) > placed.radius + spread + FIELD_MARGIN_M
    }

    /// How far `aabb` lies inside the bounds, metres: the least of its four margins,
    /// negative where it sticks out.
    fn bounds_margin(&self, aabb: &Aabb) -> f64 {
        (aabb.mins.x - self.outer.mins.x)
            .min(aabb.mins.y - self.outer.mins.y)
            .min(self.outer.maxs.x - aabb.maxs.x)
            .min(self.outer.maxs.y - aabb.maxs.y)
    }

    /// The distance from `placed` at `iso` to the nearest obstacle or to the bounds, metres,
    /// capped at `max`: 0 when it collides ([`MapChecker::collides`]), `max` when nothing is
    /// within `max` of it. The distance to the bounds is measured from the shape's bounding
    /// box, so it can be less than the exact one for a rotated shape.
    #[must_use]
    pub fn clearance(&self, placed: &PlacedShape, iso: &Isometry2<f64>, max: f64) -> f64 {
        let mut best = self.bounds_margin(&placed.shape.compute_aabb(iso)).min(max);
        if best <= 0.0 {
            return 0.0;
        }
        let t = iso.translation.vector;
        let r = placed.radius + best;
        let disc = Aabb::new(Point2::new(t.x - r, t.y - r), Point2::new(t.x + r, t.y + r));
        self.any_overlapping(&disc, |o| {
            match exp_core::parry2d::query::distance(
                iso,
                placed.shape.as_ref(),
                &o.iso,
                o.shape.as_ref(),
            ) {
                Ok(d) => best = best.min(d),
                Err(_) => best = 0.0,
            }
            best <= 0.0
        });
        best.max(0.0)
    }

    /// How deep `placed` at `iso` cuts into the obstacles or out of the bounds, metres: 0
    /// when it is clear ([`MapChecker::collides`] is false), otherwise the largest
    /// penetration depth over the obstacles it overlaps and its box's overhang beyond the
    /// bounds.
    #[must_use]
    pub fn penetration(&self, placed: &PlacedShape, iso: &Isometry2<f64>) -> f64 {
        let mut depth = (-self.bounds_margin(&placed.shape.compute_aabb(iso))).max(0.0);
        let t = iso.translation.vector;
        let r = placed.radius;
        if self.field.lower_bound(t.x, t.y) > r + FIELD_MARGIN_M {
            return depth;
        }
        let disc = Aabb::new(Point2::new(t.x - r, t.y - r), Point2::new(t.x + r, t.y + r));
        self.any_overlapping(&disc, |o| {
            match exp_core::parry2d::query::contact(
                iso,
                placed.shape.as_ref(),
                &o.iso,
                o.shape.as_ref(),
                0.0,
            ) {
                Ok(Some(c)) => depth = depth.max(-c.dist),
                Ok(None) => {}
                Err(_) => depth = f64::INFINITY,
            }
            false
        });
        depth
    }

    /// Whether a disc of `radius` swept along the segment `a`-`b` leaves the bounds or
    /// touches an obstacle (one exact capsule test per nearby obstacle).
    #[must_use]
    pub fn segment_collides(&self, a: &Point2<f64>, b: &Point2<f64>, radius: f64) -> bool {
        let aabb = Aabb::new(
            Point2::new(a.x.min(b.x) - radius, a.y.min(b.y) - radius),
            Point2::new(a.x.max(b.x) + radius, a.y.max(b.y) + radius),
        );
        if !self.outer.contains(&aabb) {
            return true;
        }
        if self.segment_clear_by_field(a, b, radius) {
            return false;
        }
        let capsule = Capsule::new(*a, *b, radius);
        let id = Isometry2::identity();
        self.any_overlapping(&aabb, |o| match &o.parts {
            Some(q) => q.capsule_touches(a, b, radius),
            None => shapes_intersect(&id, &capsule as &dyn Shape, &o.iso, o.shape.as_ref()),
        })
    }
}

/// [`PlacedShape::cover`] of a shape whose local bounding box is `local` and bounding
/// radius `radius`.
fn two_disc_cover(local: &Aabb, radius: f64) -> Option<Cover> {
    let (lo, hi) = (local.mins, local.maxs);
    let (w, h) = (hi.x - lo.x, hi.y - lo.y);
    if !(w.is_finite() && h.is_finite()) {
        return None;
    }
    let mid = exp_core::na::center(&lo, &hi);
    // The halves' centres, and the half-diagonal of a half.
    let (a, b, r) = if w >= h {
        let q = w / 4.0;
        (
            Point2::new(mid.x - q, mid.y),
            Point2::new(mid.x + q, mid.y),
            q.hypot(h / 2.0),
        )
    } else {
        let q = h / 4.0;
        (
            Point2::new(mid.x, mid.y - q),
            Point2::new(mid.x, mid.y + q),
            (w / 2.0).hypot(q),
        )
    };
    (r < radius).then_some([(a, r), (b, r)])
}

/// Lower bounds on the distance to the nearest obstacle over a grid (see the
/// [module docs](self)).
struct ClearanceField {
    origin: [f64; 2],
    cell_m: f64,
    nx: usize,
    ny: usize,
    /// Per cell, metres, rounded down.
    lower: Vec<f32>,
}

impl ClearanceField {
    fn new(min: [f64; 2], max: [f64; 2], obstacles: &[ObstacleShape]) -> Self {
        let area = (max[0] - min[0]) * (max[1] - min[1]);
        let h = FIELD_CELL_M.max((area / FIELD_MAX_CELLS).sqrt());
        let nx = (((max[0] - min[0]) / h).ceil() as usize).max(1);
        let ny = (((max[1] - min[1]) / h).ceil() as usize).max(1);
        // Cells any obstacle touches (a closed cell box overlapping the shape).
        let mut occupied = vec![false; nx * ny];
        let cell =
            exp_core::parry2d::shape::Cuboid::new(exp_core::na::Vector2::new(h / 2.0, h / 2.0));
        let index = |v: f64, o: f64, n: usize| {
            let c = ((v - o) / h).floor();
            if c < 0.0 { 0 } else { (c as usize).min(n - 1) }
        };
        for o in obstacles {
            let (x0, x1) = (
                index(o.aabb.mins.x, min[0], nx),
                index(o.aabb.maxs.x, min[0], nx),
            );
            let (y0, y1) = (
                index(o.aabb.mins.y, min[1], ny),
                index(o.aabb.maxs.y, min[1], ny),
            );
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let k = y * nx + x;
                    if occupied[k] {
                        continue;
                    }
                    let centre = Isometry2::translation(
                        min[0] + (x as f64 + 0.5) * h,
                        min[1] + (y as f64 + 0.5) * h,
                    );
                    occupied[k] = shapes_intersect(&centre, &cell, &o.iso, o.shape.as_ref());
                }
            }
        }
        let d2 = squared_distance_transform(&occupied, nx, ny);
        // From any point of a cell to any obstacle point: at least the centre distance less
        // the two half-diagonals.
        let slack = h * std::f64::consts::SQRT_2;
        let lower = d2
            .iter()
            .map(|&d| {
                let v = (d.sqrt() * h - slack).max(0.0);
                // Round down: the f32 stored never exceeds the f64 bound.
                let f = v as f32;
                if f64::from(f) > v {
                    f.next_down().max(0.0)
                } else {
                    f
                }
            })
            .collect();
        Self {
            origin: min,
            cell_m: h,
            nx,
            ny,
            lower,
        }
    }

    fn lower_bound(&self, x: f64, y: f64) -> f64 {
        let cx = (x - self.origin[0]) / self.cell_m;
        let cy = (y - self.origin[1]) / self.cell_m;
        // Outside the grid (or NaN): no bound.
        if !(cx >= 0.0 && cy >= 0.0) {
            return 0.0;
        }
        let (ix, iy) = (cx as usize, cy as usize);
        if ix >= self.nx || iy >= self.ny {
            return 0.0;
        }
        f64::from(self.lower[iy * self.nx + ix])
    }
}

/// The squared Euclidean distance, in cells, from every cell's centre to the nearest
/// `occupied` cell's centre (`f64::INFINITY` when none is): Felzenszwalb and Huttenlocher's
/// exact transform, one lower-envelope-of-parabolas pass per column, then per row.
fn squared_distance_transform(occupied: &[bool], nx: usize, ny: usize) -> Vec<f64> {
    let mut grid: Vec<f64> = occupied
        .iter()
        .map(|&o| if o { 0.0 } else { f64::INFINITY })
        .collect();
    let n = nx.max(ny);
    let mut f = vec![0.0; n];
    let mut out = vec![0.0; n];
    let mut v = vec![0usize; n];
    let mut z = vec![0.0; n + 1];
    for x in 0..nx {
        for y in 0..ny {
            f[y] = grid[y * nx + x];
        }
        distance_transform_1d(&f[..ny], &mut out[..ny], &mut v, &mut z);
        for y in 0..ny {
            grid[y * nx + x] = out[y];
        }
    }
    for y in 0..ny {
        f[..nx].copy_from_slice(&grid[y * nx..(y + 1) * nx]);
        distance_transform_1d(&f[..nx], &mut out[..nx], &mut v, &mut z);
        grid[y * nx..(y + 1) * nx].copy_from_slice(&out[..nx]);
    }
    grid
}

/// `out[q] = min_p (q - p)^2 + f[p]`, exactly, in linear time. Infinite `f[p]` never wins.
fn distance_transform_1d(f: &[f64], out: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    // Parabolas of the lower envelope: roots v[..=k], boundaries z[..=k + 1].
    let mut k: Option<usize> = None;
    for q in 0..n {
        if f[q].is_infinite() {
            continue;
        }
        loop {
            match k {
                None => {
                    k = Some(0);
                    v[0] = q;
                    z[0] = f64::NEG_INFINITY;
                    z[1] = f64::INFINITY;
                    break;
                }
                Some(j) => {
                    let p = v[j];
                    let (qf, pf) = (q as f64, p as f64);
                    let s = ((f[q] + qf * qf) - (f[p] + pf * pf)) / (2.0 * (qf - pf));
                    if s <= z[j] {
                        k = j.checked_sub(1);
                        if k.is_none() {
                            // The new parabola is lowest everywhere.
                            k = Some(0);
                            v[0] = q;
                            z[0] = f64::NEG_INFINITY;
                            z[1] = f64::INFINITY;
                            break;
                        }
                    } else {
                        v[j + 1] = q;
                        z[j + 1] = s;
                        z[j + 2] = f64::INFINITY;
                        k = Some(j + 1);
                        break;
                    }
                }
            }
        }
    }
    let Some(_) = k else {
        out.fill(f64::INFINITY);
        return;
    };
    let mut j = 0;
    for (q, o) in out.iter_mut().enumerate() {
        let qf = q as f64;
        while z[j + 1] < qf {
            j += 1;
        }
        let p = v[j] as f64;
        *o = (qf - p) * (qf - p) + f[v[j]];
    }
}

fn cell_index(v: f64, origin: f64, n: usize) -> usize {
    let c = (v - origin) / CELL_M;
    if c.is_nan() || c < 0.0 {
        0
    } else {
        (c as usize).min(n - 1)
    }
}

/// The signed depth of a disc swept along `a`-`b` into a placed shape, metres: the
/// penetration depth when they overlap, minus the distance between them when they do not,
/// and `-prediction_m` when they are at least `prediction_m` apart (the query looks no
/// farther).
#[must_use]
pub fn segment_signed_depth(
    a: &Point2<f64>,
    b: &Point2<f64>,
    radius: f64,
    shape: &dyn Shape,
    iso: &Isometry2<f64>,
    prediction_m: f64,
) -> f64 {
    let prediction_m = prediction_m.max(0.0);
    // Where the disc's centre stays outside the shape, the depth is the radius less the
    // distance from the centre's path to the shape (one GJK distance, or a point
    // projection; in closed form for the shapes `ConvexParts` holds); only a path into
    // the shape needs the capsule's penetration (EPA).
    let core_distance = core_distance(a, b, shape, iso, ConvexParts::of(shape, iso).as_ref());
    if core_distance > 0.0 {
        return (radius - core_distance).max(-prediction_m);
    }
    capsule_depth(a, b, radius, shape, iso, prediction_m)
}

/// Whether [`segment_signed_depth`] is at most `allowed`, with `parts` the shape's parts at
/// `iso` if it has them ([`ConvexParts::of`], built once by a caller that asks many times).
///
/// The same answer, at less cost: a disc whose centre's path touches or enters the shape
/// cuts at least its radius deep (it holds a disc of that radius around a point of the
/// shape), so below the radius no penetration depth (EPA) is computed. The allowance is
/// compared with 99.9% of the radius, which leaves EPA's rounding (relative, about 1e-7)
/// no say.
#[must_use]
#[allow(clippy::too_many_arguments)] // segment_signed_depth's arguments and the two it needs
pub fn segment_depth_within(
    a: &Point2<f64>,
    b: &Point2<f64>,
    radius: f64,
    shape: &dyn Shape,
    iso: &Isometry2<f64>,
    parts: Option<&ConvexParts>,
    prediction_m: f64,
    allowed: f64,
) -> bool {
    let prediction_m = prediction_m.max(0.0);
    let core_distance = core_distance(a, b, shape, iso, parts);
    if core_distance > 0.0 {
        return (radius - core_distance).max(-prediction_m) <= allowed;
    }
    if allowed < radius * 0.999 {
        return false;
    }
    capsule_depth(a, b, radius, shape, iso, prediction_m) <= allowed
}

/// The distance from the segment `a`-`b` to `shape` at `iso` (0 where it touches or enters
/// it): in closed form with the shape's `parts`, otherwise by parry2d.
fn core_distance(
    a: &Point2<f64>,
    b: &Point2<f64>,
    shape: &dyn Shape,
    iso: &Isometry2<f64>,
    parts: Option<&ConvexParts>,
) -> f64 {
    if let Some(parts) = parts {
        parts.segment_distance(a, b)
    } else if a == b {
        shape.distance_to_point(iso, a, true)
    } else {
        exp_core::parry2d::query::distance(
            &Isometry2::identity(),
            &Segment::new(*a, *b),
            iso,
            shape,
        )
        .unwrap_or(0.0)
    }
}

/// The capsule's signed depth into `shape` by parry2d's contact query (EPA when they
/// overlap), clamped at `-prediction_m`.
fn capsule_depth(
    a: &Point2<f64>,
    b: &Point2<f64>,
    radius: f64,
    shape: &dyn Shape,
    iso: &Isometry2<f64>,
    prediction_m: f64,
) -> f64 {
    let capsule = Capsule::new(*a, *b, radius);
    match exp_core::parry2d::query::contact(
        &Isometry2::identity(),
        &capsule,
        iso,
        shape,
        prediction_m,
    ) {
        Ok(Some(c)) => (-c.dist).max(-prediction_m),
        Ok(None) => -prediction_m,
        Err(_) => f64::INFINITY,
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::{FIELD_MAX_CELLS, MapChecker, squared_distance_transform};

    /// A 2 km map gets a coarser field, not 2.5 billion cells, and its bound stays below
    /// the true distance.
    #[test]
    fn a_huge_map_gets_a_coarser_field() {
        let map = exp_core::Map::from_toml_str(
            "name = \"huge\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [2000.0, 2000.0]\n\
             [[obstacles]]\nkind = \"circle\"\ncenter = [1000.0, 1000.0]\nradius = 1.0\n",
        )
        .unwrap();
        let checker = MapChecker::new(&map);
        let f = &checker.field;
        assert!(
            (f.nx * f.ny) as f64 <= FIELD_MAX_CELLS * 1.01,
            "{} x {}",
            f.nx,
            f.ny
        );
        for (x, y) in [
            (1003.0, 1000.0),
            (1000.0, 1010.0),
            (10.0, 10.0),
            (1001.5, 1001.5),
        ] {
            let exact = ((x - 1000.0_f64).hypot(y - 1000.0) - 1.0).max(0.0);
            let bound = checker.clearance_lower_bound(x, y);
            assert!(
                bound <= exact && bound >= exact - 4.0 * f.cell_m,
                "{bound} vs {exact}"
            );
        }
    }

    proptest! {
        /// The linear-time transform equals the brute-force minimum over occupied cells.
        #[test]
        fn distance_transform_equals_brute_force(
            (nx, ny, occupied) in (1usize..24, 1usize..24).prop_flat_map(|(nx, ny)| {
                (Just(nx), Just(ny), proptest::collection::vec(prop::bool::weighted(0.08), nx * ny))
            }),
        ) {
            let got = squared_distance_transform(&occupied, nx, ny);
            for y in 0..ny {
                for x in 0..nx {
                    let mut want = f64::INFINITY;
                    for oy in 0..ny {
                        for ox in 0..nx {
                            if occupied[oy * nx + ox] {
                                let (dx, dy) = (x as f64 - ox as f64, y as f64 - oy as f64);
                                want = want.min(dx * dx + dy * dy);
                            }
                        }
                    }
                    prop_assert_eq!(got[y * nx + x], want, "cell ({}, {})", x, y);
                }
            }
        }
    }
}
