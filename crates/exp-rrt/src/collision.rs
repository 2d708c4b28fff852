//! Accelerated collision checks against a [`Map`]: a uniform broad-phase grid over the
//! obstacles' bounding boxes, then parry2d's exact tests.
//!
//! [`MapChecker::collides`] answers exactly what [`Map::collides_shape`] answers (a property
//! test compares them): a footprint collides when its bounding box leaves the map bounds or
//! it intersects an obstacle (touching counts). Only the obstacles whose boxes overlap the
//! query's grid cells are tested, each at most once per query.

use exp_core::na::{Isometry2, Point2};
use exp_core::parry2d::bounding_volume::{Aabb, BoundingVolume};
use exp_core::parry2d::shape::{Capsule, Shape, SharedShape};
use exp_core::{Footprint, Map, shapes_intersect};

/// Broad-phase cell size, metres: about the size of the footprints queried.
const CELL_M: f64 = 0.5;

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
}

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
            shape,
            radius,
            box_radius,
        }
    }
}

struct ObstacleShape {
    iso: Isometry2<f64>,
    shape: SharedShape,
    aabb: Aabb,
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
    /// [`Map::collides_shape`].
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
        self.any_overlapping(&disc, |o| {
            shapes_intersect(iso, placed.shape.as_ref(), &o.iso, o.shape.as_ref())
        })
    }

    /// How deep `placed` at `iso` cuts into the obstacles or out of the bounds, metres: 0
    /// when it is clear ([`MapChecker::collides`] is false), otherwise the largest
    /// penetration depth over the obstacles it overlaps and its box's overhang beyond the
    /// bounds.
    #[must_use]
    pub fn penetration(&self, placed: &PlacedShape, iso: &Isometry2<f64>) -> f64 {
        let exact = placed.shape.compute_aabb(iso);
        let mut depth = [
            self.outer.mins.x - exact.mins.x,
            self.outer.mins.y - exact.mins.y,
            exact.maxs.x - self.outer.maxs.x,
            exact.maxs.y - self.outer.maxs.y,
        ]
        .into_iter()
        .fold(0.0_f64, f64::max);
        let t = iso.translation.vector;
        let r = placed.radius;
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
        let capsule = Capsule::new(*a, *b, radius);
        let id = Isometry2::identity();
        self.any_overlapping(&aabb, |o| {
            shapes_intersect(&id, &capsule as &dyn Shape, &o.iso, o.shape.as_ref())
        })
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
    let capsule = Capsule::new(*a, *b, radius);
    let prediction_m = prediction_m.max(0.0);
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
