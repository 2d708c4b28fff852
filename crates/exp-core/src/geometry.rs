//! Footprints of objects and robots, and the planar shapes behind them (parry2d).

use nalgebra::{Isometry2, Point2, Vector2};
use parry2d::bounding_volume::{Aabb, BoundingVolume};
use parry2d::shape::{Shape, SharedShape};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// One convex piece of a footprint, in the body frame, metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum ConvexPart {
    /// A disc.
    Circle {
        /// Centre in the body frame.
        center: [f64; 2],
        /// Radius.
        radius: f64,
    },
    /// A convex polygon, counter-clockwise.
    Polygon {
        /// Vertices in the body frame.
        points: Vec<[f64; 2]>,
    },
}

/// A planar footprint: the union of convex parts in the body frame (object or robot).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Footprint {
    /// The convex parts.
    pub parts: Vec<ConvexPart>,
}

impl Footprint {
    /// A disc centred on the body origin.
    pub fn circle(radius: f64) -> Result<Self> {
        let f = Self {
            parts: vec![ConvexPart::Circle {
                center: [0.0, 0.0],
                radius,
            }],
        };
        f.validate("footprint")?;
        Ok(f)
    }

    /// An axis-aligned rectangle centred on the body origin, full sizes in metres.
    pub fn rectangle(length: f64, width: f64) -> Result<Self> {
        let (hx, hy) = (length / 2.0, width / 2.0);
        let f = Self {
            parts: vec![ConvexPart::Polygon {
                points: vec![[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]],
            }],
        };
        f.validate("footprint")?;
        Ok(f)
    }

    /// A single convex polygon (counter-clockwise).
    pub fn polygon(points: Vec<[f64; 2]>) -> Result<Self> {
        let f = Self {
            parts: vec![ConvexPart::Polygon { points }],
        };
        f.validate("footprint")?;
        Ok(f)
    }

    /// Checks every part: finite numbers, positive radii, convex counter-clockwise polygons
    /// with at least three vertices and non-zero area. `what` names the footprint in errors.
    pub fn validate(&self, what: &str) -> Result<()> {
        if self.parts.is_empty() {
            return Err(Error::Invalid {
                what: what.to_owned(),
                reason: "a footprint needs at least one part".into(),
            });
        }
        for (i, part) in self.parts.iter().enumerate() {
            let name = format!("{what} part {i}");
            match part {
                ConvexPart::Circle { center, radius } => {
                    check_finite(&name, center)?;
                    if !(radius.is_finite() && *radius > 0.0) {
                        return Err(Error::Invalid {
                            what: name,
                            reason: format!("radius must be positive, got {radius}"),
                        });
                    }
                }
                ConvexPart::Polygon { points } => check_convex_ccw(&name, points)?,
            }
        }
        Ok(())
    }

    /// The parry2d shape of the footprint (a compound for several parts).
    ///
    /// # Panics
    /// Never for a footprint that passed [`Footprint::validate`].
    #[must_use]
    pub fn shape(&self) -> SharedShape {
        let mut shapes: Vec<(Isometry2<f64>, SharedShape)> =
            self.parts.iter().map(ConvexPart::shape).collect();
        if shapes.len() == 1 {
            let (iso, s) = shapes.remove(0);
            if iso == Isometry2::identity() {
                return s;
            }
            return SharedShape::compound(vec![(iso, s)]);
        }
        SharedShape::compound(shapes)
    }

    /// The largest distance from the body origin to any point of the footprint.
    #[must_use]
    pub fn bounding_radius(&self) -> f64 {
        self.parts
            .iter()
            .map(|p| match p {
                ConvexPart::Circle { center, radius } => center[0].hypot(center[1]) + radius,
                ConvexPart::Polygon { points } => {
                    points.iter().map(|q| q[0].hypot(q[1])).fold(0.0, f64::max)
                }
            })
            .fold(0.0, f64::max)
    }

    /// The footprint grown by `margin_m` on every side: circles get a larger radius, convex
    /// polygons have every edge moved out by the margin (a mitred offset, which contains the
    /// exact rounded offset). Planning with an inflated footprint keeps a clearance.
    ///
    /// ```
    /// let square = exp_core::Footprint::rectangle(1.0, 1.0)?;
    /// let grown = square.inflated(0.1);
    /// assert!((grown.bounding_radius() - 0.6 * 2f64.sqrt()).abs() < 1e-12);
    /// # Ok::<(), exp_core::Error>(())
    /// ```
    #[must_use]
    pub fn inflated(&self, margin_m: f64) -> Self {
        let parts = self
            .parts
            .iter()
            .map(|p| match p {
                ConvexPart::Circle { center, radius } => ConvexPart::Circle {
                    center: *center,
                    radius: radius + margin_m,
                },
                ConvexPart::Polygon { points } => {
                    let n = points.len();
                    let normal = |a: [f64; 2], b: [f64; 2]| {
                        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                        let l = dx.hypot(dy).max(f64::MIN_POSITIVE);
                        // Outward for a counter-clockwise polygon.
                        [dy / l, -dx / l]
                    };
                    let points = (0..n)
                        .map(|i| {
                            let prev = points[(i + n - 1) % n];
                            let cur = points[i];
                            let next = points[(i + 1) % n];
                            let n1 = normal(prev, cur);
                            let n2 = normal(cur, next);
                            let k = margin_m / (1.0 + n1[0] * n2[0] + n1[1] * n2[1]).max(1e-9);
                            [cur[0] + k * (n1[0] + n2[0]), cur[1] + k * (n1[1] + n2[1])]
                        })
                        .collect();
                    ConvexPart::Polygon { points }
                }
            })
            .collect();
        Self { parts }
    }

    /// The outline of each part as a closed polygon (circles as 24-gons), in the body frame,
    /// for drawing.
    #[must_use]
    pub fn outlines(&self) -> Vec<Vec<[f64; 2]>> {
        self.parts
            .iter()
            .map(|p| match p {
                ConvexPart::Circle { center, radius } => (0..24)
                    .map(|k| {
                        let a = f64::from(k) * std::f64::consts::TAU / 24.0;
                        [center[0] + radius * a.cos(), center[1] + radius * a.sin()]
                    })
                    .collect(),
                ConvexPart::Polygon { points } => points.clone(),
            })
            .collect()
    }
}

impl ConvexPart {
    fn shape(&self) -> (Isometry2<f64>, SharedShape) {
        match self {
            ConvexPart::Circle { center, radius } => (
                Isometry2::translation(center[0], center[1]),
                SharedShape::ball(*radius),
            ),
            ConvexPart::Polygon { points } => {
                let pts: Vec<Point2<f64>> =
                    points.iter().map(|p| Point2::new(p[0], p[1])).collect();
                let shape = SharedShape::convex_polyline(pts.clone())
                    .or_else(|| SharedShape::convex_hull(&pts))
                    .unwrap_or_else(|| SharedShape::ball(1e-6));
                (Isometry2::identity(), shape)
            }
        }
    }
}

pub(crate) fn check_finite(what: &str, p: &[f64; 2]) -> Result<()> {
    if p.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::Invalid {
            what: what.to_owned(),
            reason: format!("coordinates must be finite, got [{}, {}]", p[0], p[1]),
        })
    }
}

/// Twice the signed area (positive for counter-clockwise).
pub(crate) fn signed_area2(points: &[[f64; 2]]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let (a, b) = (points[i], points[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum()
}

fn check_convex_ccw(what: &str, points: &[[f64; 2]]) -> Result<()> {
    if points.len() < 3 {
        return Err(Error::Invalid {
            what: what.to_owned(),
            reason: format!("a polygon needs at least 3 points, got {}", points.len()),
        });
    }
    for p in points {
        check_finite(what, p)?;
    }
    let area2 = signed_area2(points);
    if area2 <= 0.0 {
        return Err(Error::Invalid {
            what: what.to_owned(),
            reason: "polygon must be counter-clockwise with non-zero area".into(),
        });
    }
    let n = points.len();
    for i in 0..n {
        let (a, b, c) = (points[i], points[(i + 1) % n], points[(i + 2) % n]);
        let cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
        if cross < -1e-12 * area2.abs() {
            return Err(Error::Invalid {
                what: what.to_owned(),
                reason: format!("polygon is not convex at vertex {}", (i + 1) % n),
            });
        }
    }
    Ok(())
}

/// Whether two placed shapes overlap (touching counts as overlap).
#[must_use]
pub fn shapes_intersect(
    iso1: &Isometry2<f64>,
    s1: &dyn Shape,
    iso2: &Isometry2<f64>,
    s2: &dyn Shape,
) -> bool {
    parry2d::query::intersection_test(iso1, s1, iso2, s2).unwrap_or(true)
}

/// The axis-aligned box of a placed shape.
#[must_use]
pub fn placed_aabb(iso: &Isometry2<f64>, s: &dyn Shape) -> Aabb {
    s.compute_aabb(iso)
}

/// Whether the axis-aligned box lies inside `[min, max]`.
#[must_use]
pub fn aabb_inside(aabb: &Aabb, min: &Vector2<f64>, max: &Vector2<f64>) -> bool {
    let outer = Aabb::new(Point2::from(*min), Point2::from(*max));
    outer.contains(aabb)
}
