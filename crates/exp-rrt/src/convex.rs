//! Exact intersection tests between convex parts placed in the plane (discs and convex
//! polygons) and against a disc swept along a segment (a capsule), in closed form.
//!
//! parry2d answers these with GJK, an iterative method built for any pair of support maps.
//! The planner asks them millions of times of the same few kinds of shapes (the map's boxes,
//! discs and polygons, the footprints' convex parts), so [`ConvexParts`] holds a shape as
//! its parts in world coordinates and answers by the separating-axis theorem (polygon
//! against polygon), by the distance from a point to a polygon (disc against polygon) and
//! by segment distances (capsule against either). As everywhere in [`crate::collision`],
//! touching counts as intersecting. A property test compares every answer with parry2d's
//! away from exact contact, where the two round differently.
//!
//! A shape that is not made of these parts (or of more than [`MAX_PARTS`] parts and
//! [`MAX_POINTS`] vertices) has no [`ConvexParts`]: the callers fall back to parry2d.

use exp_core::na::{Isometry2, Point2, Vector2};
use exp_core::parry2d::shape::Shape;

/// Most convex parts a [`ConvexParts`] holds.
pub const MAX_PARTS: usize = 8;
/// Most polygon vertices a [`ConvexParts`] holds, over all its parts.
pub const MAX_POINTS: usize = 32;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Part {
    Disc {
        center: Point2<f64>,
        radius: f64,
    },
    /// `points[start..start + len]`, counter-clockwise.
    Polygon {
        start: u8,
        len: u8,
    },
}

/// A shape as discs and convex polygons in world coordinates, held inline (no allocation),
/// for exact closed-form tests. See the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConvexParts {
    points: [Point2<f64>; MAX_POINTS],
    n_points: u8,
    parts: [Part; MAX_PARTS],
    n_parts: u8,
}

/// A shape's parts in their own frames, to be placed again and again: what
/// [`ConvexParts::of`] makes of the shape at any pose, bit for bit, without walking the
/// shape, checking its polygons' orientation and area, or asking parry2d's dynamic shape
/// queries each time. (`ConvexParts::of` refuses a polygon of next to no area relative to
/// its distance from the origin, so a sliver that it refuses far from the origin may have
/// a template, and the other way round; footprints are far from that.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartsTemplate {
    /// The parts, each in its own frame (a compound's child's, or the shape's).
    local: ConvexParts,
    /// The frame of each part within the shape: the compound child's isometry, `None` for
    /// a shape that is not a compound.
    frames: [Option<Isometry2<f64>>; MAX_PARTS],
}

impl PartsTemplate {
    /// The template of `shape`, if [`ConvexParts::of`] takes it and it is not a compound of
    /// compounds.
    #[must_use]
    pub fn of(shape: &dyn Shape) -> Option<Self> {
        let id = Isometry2::identity();
        let mut local = ConvexParts::of(shape, &id)?;
        let mut frames = [None; MAX_PARTS];
        if let Some(c) = shape.as_compound() {
            // Each child alone, in its own frame, in the order `ConvexParts::of` adds them.
            local.n_points = 0;
            local.n_parts = 0;
            for (k, (at, child)) in c.shapes().iter().enumerate() {
                if child.as_compound().is_some() {
                    return None;
                }
                local.add(child.as_ref(), &id)?;
                frames[k] = Some(*at);
            }
        }
        Some(Self { local, frames })
    }

    /// The parts placed at `iso`: equal to [`ConvexParts::of`] the shape at `iso`.
    #[must_use]
    pub fn place(&self, iso: &Isometry2<f64>) -> ConvexParts {
        let mut out = self.local;
        for (part, frame) in out.parts[..usize::from(out.n_parts)]
            .iter_mut()
            .zip(&self.frames)
        {
            // As `ConvexParts::add` composes a compound's child with the shape's pose.
            let m = frame.map_or(*iso, |f| iso * f);
            match part {
                Part::Disc { center, .. } => *center = m * *center,
                Part::Polygon { start, len } => {
                    let s = usize::from(*start);
                    for p in &mut out.points[s..s + usize::from(*len)] {
                        *p = m * *p;
                    }
                }
            }
        }
        out
    }
}

impl ConvexParts {
    /// `shape` placed at `iso`, if it is a ball, a cuboid, a triangle, a convex polygon or a
    /// compound of those within the limits.
    #[must_use]
    pub fn of(shape: &dyn Shape, iso: &Isometry2<f64>) -> Option<Self> {
        let mut out = Self {
            points: [Point2::origin(); MAX_POINTS],
            n_points: 0,
            parts: [Part::Disc {
                center: Point2::origin(),
                radius: 0.0,
            }; MAX_PARTS],
            n_parts: 0,
        };
        out.add(shape, iso)?;
        Some(out)
    }

    fn add(&mut self, shape: &dyn Shape, iso: &Isometry2<f64>) -> Option<()> {
        if let Some(c) = shape.as_compound() {
            for (local, s) in c.shapes() {
                self.add(s.as_ref(), &(iso * local))?;
            }
            return Some(());
        }
        if let Some(b) = shape.as_ball() {
            return self.add_part(Part::Disc {
                center: iso * Point2::origin(),
                radius: b.radius,
            });
        }
        if let Some(c) = shape.as_cuboid() {
            let h = c.half_extents;
            let pts = [
                Point2::new(-h.x, -h.y),
                Point2::new(h.x, -h.y),
                Point2::new(h.x, h.y),
                Point2::new(-h.x, h.y),
            ];
            return self.add_polygon(&pts, iso);
        }
        if let Some(t) = shape.as_triangle() {
            return self.add_polygon(&[t.a, t.b, t.c], iso);
        }
        if let Some(p) = shape.as_convex_polygon() {
            return self.add_polygon(p.points(), iso);
        }
        None
    }

    fn add_part(&mut self, part: Part) -> Option<()> {
        let slot = self.parts.get_mut(usize::from(self.n_parts))?;
        *slot = part;
        self.n_parts += 1;
        Some(())
    }

    fn add_polygon(&mut self, local: &[Point2<f64>], iso: &Isometry2<f64>) -> Option<()> {
        let start = usize::from(self.n_points);
        let end = start + local.len();
        if local.is_empty() || end > MAX_POINTS || usize::from(self.n_parts) >= MAX_PARTS {
            return None;
        }
        for (dst, p) in self.points[start..end].iter_mut().zip(local) {
            *dst = iso * p;
        }
        // Counter-clockwise, whatever order the shape keeps its vertices in.
        let pts = &mut self.points[start..end];
        let area2: f64 = (0..pts.len())
            .map(|i| cross(&pts[i].coords, &pts[(i + 1) % pts.len()].coords))
            .sum();
        // A polygon with (next to) no area: left to parry2d, which handles degenerate shapes.
        let scale = pts
            .iter()
            .map(|p| p.coords.norm_squared())
            .fold(0.0, f64::max)
            .max(1.0);
        if area2.is_nan() || area2.abs() <= 1e-12 * scale {
            return None;
        }
        if area2 < 0.0 {
            pts.reverse();
        }
        self.n_points = end as u8;
        self.add_part(Part::Polygon {
            start: start as u8,
            len: local.len() as u8,
        })
    }

    fn parts(&self) -> &[Part] {
        &self.parts[..usize::from(self.n_parts)]
    }

    fn polygon(&self, start: u8, len: u8) -> &[Point2<f64>] {
        let s = usize::from(start);
        &self.points[s..s + usize::from(len)]
    }

    /// Whether a disc of `radius` swept from `a` to `b` touches any part.
    #[must_use]
    pub fn capsule_touches(&self, a: &Point2<f64>, b: &Point2<f64>, radius: f64) -> bool {
        self.parts().iter().any(|part| match *part {
            Part::Disc { center, radius: r } => {
                let reach = radius + r;
                point_segment_distance_squared(&center, a, b) <= reach * reach
            }
            Part::Polygon { start, len } => {
                segment_polygon_distance_squared(a, b, self.polygon(start, len)) <= radius * radius
            }
        })
    }

    /// The distance from the segment `a`-`b` to the nearest part, metres: 0 where the
    /// segment touches or enters one.
    #[must_use]
    pub fn segment_distance(&self, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
        self.parts()
            .iter()
            .map(|part| match *part {
                Part::Disc { center, radius } => {
                    (point_segment_distance_squared(&center, a, b).sqrt() - radius).max(0.0)
                }
                Part::Polygon { start, len } => {
                    segment_polygon_distance_squared(a, b, self.polygon(start, len)).sqrt()
                }
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether any part of `self` touches any part of `other`.
    #[must_use]
    pub fn touches(&self, other: &ConvexParts) -> bool {
        self.parts().iter().any(|p| {
            other.parts().iter().any(|q| match (*p, *q) {
                (
                    Part::Disc {
                        center: c1,
                        radius: r1,
                    },
                    Part::Disc {
                        center: c2,
                        radius: r2,
                    },
                ) => (c1 - c2).norm_squared() <= (r1 + r2) * (r1 + r2),
                (Part::Disc { center, radius }, Part::Polygon { start, len }) => {
                    point_polygon_distance_squared(&center, other.polygon(start, len))
                        <= radius * radius
                }
                (Part::Polygon { start, len }, Part::Disc { center, radius }) => {
                    point_polygon_distance_squared(&center, self.polygon(start, len))
                        <= radius * radius
                }
                (Part::Polygon { start: s1, len: l1 }, Part::Polygon { start: s2, len: l2 }) => {
                    polygons_touch(self.polygon(s1, l1), other.polygon(s2, l2))
                }
            })
        })
    }
}

fn cross(u: &Vector2<f64>, v: &Vector2<f64>) -> f64 {
    u.x * v.y - u.y * v.x
}

/// Squared distance from `p` to the segment `a`-`b` (a point when they coincide).
pub(crate) fn point_segment_distance_squared(
    p: &Point2<f64>,
    a: &Point2<f64>,
    b: &Point2<f64>,
) -> f64 {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t - p).norm_squared()
}

/// Whether `p` lies inside or on the counter-clockwise convex polygon.
fn inside(p: &Point2<f64>, poly: &[Point2<f64>]) -> bool {
    (0..poly.len()).all(|i| {
        let (u, v) = (&poly[i], &poly[(i + 1) % poly.len()]);
        cross(&(v - u), &(p - u)) >= 0.0
    })
}

/// Squared distance from `p` to the counter-clockwise convex polygon (0 inside).
fn point_polygon_distance_squared(p: &Point2<f64>, poly: &[Point2<f64>]) -> f64 {
    if inside(p, poly) {
        return 0.0;
    }
    (0..poly.len())
        .map(|i| point_segment_distance_squared(p, &poly[i], &poly[(i + 1) % poly.len()]))
        .fold(f64::INFINITY, f64::min)
}

/// Whether the segment `a`-`b` meets the counter-clockwise convex polygon (touching
/// counts): the segment clipped by each edge's inner half-plane (Cyrus-Beck) keeps a piece.
/// Clipping decides a path through the interior robustly, also one that enters and leaves
/// exactly through vertices.
fn segment_meets_polygon(a: &Point2<f64>, b: &Point2<f64>, poly: &[Point2<f64>]) -> bool {
    let ab = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for i in 0..poly.len() {
        let (u, v) = (&poly[i], &poly[(i + 1) % poly.len()]);
        let e = v - u;
        // Outward normal: inside is n . (p - u) <= 0.
        let n = Vector2::new(e.y, -e.x);
        let num = n.dot(&(a - u));
        let den = n.dot(&ab);
        if den == 0.0 {
            if num > 0.0 {
                return false;
            }
        } else {
            let t = -num / den;
            if den < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// Squared distance from the segment `a`-`b` to the counter-clockwise convex polygon (0
/// where they meet).
fn segment_polygon_distance_squared(a: &Point2<f64>, b: &Point2<f64>, poly: &[Point2<f64>]) -> f64 {
    if segment_meets_polygon(a, b, poly) {
        return 0.0;
    }
    // Apart, the nearest points include an end of the segment or a vertex.
    let mut best = f64::INFINITY;
    for i in 0..poly.len() {
        let (c, d) = (&poly[i], &poly[(i + 1) % poly.len()]);
        best = best
            .min(point_segment_distance_squared(a, c, d))
            .min(point_segment_distance_squared(b, c, d))
            .min(point_segment_distance_squared(c, a, b));
    }
    best
}

/// The separating-axis test for two convex polygons: they touch unless an edge normal of
/// one separates their projections strictly.
fn polygons_touch(p: &[Point2<f64>], q: &[Point2<f64>]) -> bool {
    fn separates(edges_of: &[Point2<f64>], other: &[Point2<f64>]) -> bool {
        (0..edges_of.len()).any(|i| {
            let (u, v) = (&edges_of[i], &edges_of[(i + 1) % edges_of.len()]);
            // Outward normal of a counter-clockwise polygon's edge.
            let e = v - u;
            let n = Vector2::new(e.y, -e.x);
            let own = edges_of
                .iter()
                .map(|w| n.dot(&w.coords))
                .fold(f64::NEG_INFINITY, f64::max);
            other.iter().all(|w| n.dot(&w.coords) > own)
        })
    }
    !(separates(p, q) || separates(q, p))
}

#[cfg(test)]
mod tests {
    use exp_core::na::{Isometry2, Point2, Vector2};
    use exp_core::parry2d;
    use exp_core::parry2d::shape::{Capsule, SharedShape};
    use proptest::prelude::*;

    use super::{ConvexParts, PartsTemplate};

    /// A random shape of the kinds maps and footprints use, in its body frame.
    fn shape() -> impl Strategy<Value = SharedShape> {
        let polygon = (3usize..7, 0.05f64..0.8, any::<u64>()).prop_map(|(n, r, seed)| {
            // A convex polygon: points on a circle at sorted random angles.
            let mut angles: Vec<f64> = (0..n)
                .map(|k| {
                    let h = seed.rotate_left(k as u32 * 9) % 10_000;
                    h as f64 / 10_000.0 * std::f64::consts::TAU
                })
                .collect();
            angles.sort_by(f64::total_cmp);
            angles.dedup_by(|a, b| (*a - *b).abs() < 0.2);
            if angles.len() < 3 {
                angles = vec![0.0, 2.1, 4.2];
            }
            let pts: Vec<Point2<f64>> = angles
                .iter()
                .map(|a| Point2::new(r * a.cos(), 0.7 * r * a.sin()))
                .collect();
            SharedShape::convex_polyline(pts).expect("convex")
        });
        // Triangles in either orientation (parry2d keeps their order).
        let triangle =
            proptest::array::uniform6(-0.6f64..0.6).prop_filter_map("a triangle with area", |v| {
                let (a, b, c) = (
                    Point2::new(v[0], v[1]),
                    Point2::new(v[2], v[3]),
                    Point2::new(v[4], v[5]),
                );
                ((b - a).perp(&(c - a)).abs() > 1e-3).then(|| SharedShape::triangle(a, b, c))
            });
        prop_oneof![
            (0.02f64..0.6).prop_map(SharedShape::ball),
            triangle.clone(),
            (triangle, -0.5f64..0.5, 0.0f64..3.0).prop_map(|(t, x, a)| {
                // A part turned and moved inside a compound (parry2d allows no nesting).
                SharedShape::compound(vec![(Isometry2::new(Vector2::new(x, 0.0), a), t)])
            }),
            (0.02f64..0.8, 0.02f64..0.8).prop_map(|(a, b)| SharedShape::cuboid(a, b)),
            polygon.clone(),
            (polygon, 0.05f64..0.3, -0.5f64..0.5, -0.5f64..0.5).prop_map(|(p, r, x, y)| {
                SharedShape::compound(vec![
                    (Isometry2::identity(), p),
                    (Isometry2::translation(x, y), SharedShape::ball(r)),
                ])
            }),
        ]
    }

    fn iso() -> impl Strategy<Value = Isometry2<f64>> {
        (-1.5f64..1.5, -1.5f64..1.5, -4.0f64..4.0)
            .prop_map(|(x, y, a)| Isometry2::new(Vector2::new(x, y), a))
    }

    /// parry2d's signed distance: negative when the shapes overlap.
    fn signed(
        i1: &Isometry2<f64>,
        s1: &dyn parry2d::shape::Shape,
        i2: &Isometry2<f64>,
        s2: &dyn parry2d::shape::Shape,
    ) -> f64 {
        parry2d::query::contact(i1, s1, i2, s2, 10.0)
            .expect("supported")
            .map_or(f64::INFINITY, |c| c.dist)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        #[test]
        fn capsule_test_equals_parry(
            s in shape(),
            at in iso(),
            a in (-2.0f64..2.0, -2.0f64..2.0),
            b in (-2.0f64..2.0, -2.0f64..2.0),
            r in 0.0f64..0.5,
            point in any::<bool>(),
        ) {
            let a = Point2::new(a.0, a.1);
            let b = if point { a } else { Point2::new(b.0, b.1) };
            let parts = ConvexParts::of(s.as_ref(), &at).expect("supported shape");
            let capsule = Capsule::new(a, b, r);
            let id = Isometry2::identity();
            let d = signed(&id, &capsule, &at, s.as_ref());
            // Away from exact contact, where rounding decides.
            prop_assume!(d.abs() > 1e-7);
            prop_assert_eq!(parts.capsule_touches(&a, &b, r), d <= 0.0, "signed distance {}", d);
        }

        #[test]
        fn segment_distance_equals_parry(
            s in shape(),
            at in iso(),
            a in (-2.0f64..2.0, -2.0f64..2.0),
            b in (-2.0f64..2.0, -2.0f64..2.0),
        ) {
            let (a, b) = (Point2::new(a.0, a.1), Point2::new(b.0, b.1));
            let parts = ConvexParts::of(s.as_ref(), &at).expect("supported shape");
            let seg = parry2d::shape::Segment::new(a, b);
            let d = parry2d::query::distance(&Isometry2::identity(), &seg, &at, s.as_ref())
                .expect("supported");
            prop_assert!((parts.segment_distance(&a, &b) - d).abs() < 1e-9, "{} against {}", parts.segment_distance(&a, &b), d);
        }

        /// A template placed anywhere on a map holds the same parts as the shape's parts
        /// made there, bit for bit (so the planner's answers do not change with it).
        #[test]
        fn a_template_places_the_parts_bit_for_bit(
            s in shape(),
            (x, y, a) in (-1.0f64..16.0, -1.0f64..16.0, -7.0f64..7.0),
        ) {
            let at = Isometry2::new(Vector2::new(x, y), a);
            let template = PartsTemplate::of(s.as_ref()).expect("supported shape");
            let want = ConvexParts::of(s.as_ref(), &at).expect("supported shape");
            prop_assert_eq!(template.place(&at), want);
        }

        #[test]
        fn shape_test_equals_parry(s1 in shape(), i1 in iso(), s2 in shape(), i2 in iso()) {
            let p1 = ConvexParts::of(s1.as_ref(), &i1).expect("supported shape");
            let p2 = ConvexParts::of(s2.as_ref(), &i2).expect("supported shape");
            let d = signed(&i1, s1.as_ref(), &i2, s2.as_ref());
            prop_assume!(d.abs() > 1e-7);
            prop_assert_eq!(p1.touches(&p2), d <= 0.0, "signed distance {}", d);
            prop_assert_eq!(p2.touches(&p1), d <= 0.0);
        }
    }

    #[test]
    fn touching_counts() {
        let square = SharedShape::cuboid(0.5, 0.5);
        let parts = ConvexParts::of(square.as_ref(), &Isometry2::identity()).expect("cuboid");
        // A disc swept along x = 1 with radius 0.5 grazes the side x = 0.5.
        assert!(parts.capsule_touches(&Point2::new(1.0, -2.0), &Point2::new(1.0, 2.0), 0.5));
        assert!(!parts.capsule_touches(&Point2::new(1.0, -2.0), &Point2::new(1.0, 2.0), 0.49));
        let other =
            ConvexParts::of(square.as_ref(), &Isometry2::translation(1.0, 0.3)).expect("cuboid");
        assert!(parts.touches(&other));
        let apart =
            ConvexParts::of(square.as_ref(), &Isometry2::translation(1.001, 0.3)).expect("cuboid");
        assert!(!parts.touches(&apart));
    }

    #[test]
    fn a_path_through_the_interior_is_inside() {
        // Each path crosses the interior, whatever the rounding puts the points on the
        // boundary just inside or just outside: the distance is 0, not a hair.
        let rectangle = SharedShape::cuboid(0.5, 0.3);
        for k in 0..360 {
            let at = Isometry2::new(Vector2::new(0.3, -0.2), f64::from(k).to_radians());
            let parts = ConvexParts::of(rectangle.as_ref(), &at).expect("cuboid");
            // Edge to edge; vertex to vertex; and through two vertices from beyond them.
            let paths = [
                ((-0.5, 0.1), (0.5, -0.2)),
                ((-0.5, -0.3), (0.5, 0.3)),
                ((-1.0, -0.6), (1.5, 0.9)),
            ];
            for (p, q) in paths {
                let (a, b) = (at * Point2::new(p.0, p.1), at * Point2::new(q.0, q.1));
                assert_eq!(parts.segment_distance(&a, &b), 0.0, "at {k} degrees");
                assert_eq!(parts.segment_distance(&b, &a), 0.0, "at {k} degrees");
            }
        }
    }

    #[test]
    fn unsupported_or_too_large_shapes_have_no_parts() {
        // A polygon with no area is left to parry2d.
        let flat = SharedShape::convex_polyline(vec![
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(2.0, 0.0),
        ]);
        if let Some(flat) = flat {
            assert!(ConvexParts::of(flat.as_ref(), &Isometry2::identity()).is_none());
        }
        let segment = SharedShape::segment(Point2::origin(), Point2::new(1.0, 0.0));
        assert!(ConvexParts::of(segment.as_ref(), &Isometry2::identity()).is_none());
        let many = SharedShape::compound(
            (0..9)
                .map(|k| {
                    (
                        Isometry2::translation(f64::from(k), 0.0),
                        SharedShape::ball(0.1),
                    )
                })
                .collect(),
        );
        assert!(ConvexParts::of(many.as_ref(), &Isometry2::identity()).is_none());
    }
}
