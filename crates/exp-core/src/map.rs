//! The map format: bounds and static obstacles, metres and radians, global frame.
//!
//! A contract shared by the simulator, the planner and tools outside the repository:
//!
//! ```
//! let map = exp_core::Map::from_toml_str(r#"
//! name = "tiny"
//! [bounds]
//! min = [0.0, 0.0]
//! max = [15.0, 15.0]
//!
//! [[obstacles]]
//! kind = "box"          # centre, full size, yaw
//! center = [3.0, 4.5]
//! size = [1.6, 0.8]
//! yaw = 0.3
//!
//! [[obstacles]]
//! kind = "circle"
//! center = [7.0, 7.0]
//! radius = 0.4
//!
//! [[obstacles]]
//! kind = "polygon"      # simple polygon, counter-clockwise
//! points = [[10.0, 1.0], [12.0, 1.0], [11.0, 2.5]]
//! "#)?;
//! assert_eq!(map.obstacles.len(), 3);
//! assert!((map.diagonal() - 15.0 * 2f64.sqrt()).abs() < 1e-12);
//! # Ok::<(), exp_core::Error>(())
//! ```

use std::path::{Path, PathBuf};

use nalgebra::{Isometry2, Point2, Vector2};
use parry2d::bounding_volume::{Aabb, BoundingVolume};
use parry2d::shape::SharedShape;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::frame::{Global, Se2};
use crate::geometry::{Footprint, check_finite, shapes_intersect, signed_area2};

/// The rectangle the world is confined to.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    /// Lower-left corner.
    pub min: [f64; 2],
    /// Upper-right corner.
    pub max: [f64; 2],
}

/// A static obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Obstacle {
    /// An oriented box: centre, full size, yaw.
    Box {
        /// Centre.
        center: [f64; 2],
        /// Full length along its x axis and width along its y axis.
        size: [f64; 2],
        /// Rotation, radians.
        #[serde(default)]
        yaw: f64,
    },
    /// A disc.
    Circle {
        /// Centre.
        center: [f64; 2],
        /// Radius.
        radius: f64,
    },
    /// A simple (non-self-intersecting) polygon, counter-clockwise; it may be non-convex.
    Polygon {
        /// Vertices.
        points: Vec<[f64; 2]>,
    },
}

/// A map: a name, bounds and obstacles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Map {
    /// A short name, for reports.
    pub name: String,
    /// The world rectangle; leaving it counts as a collision.
    pub bounds: Bounds,
    /// Static obstacles.
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
}

impl Obstacle {
    fn kind(&self) -> &'static str {
        match self {
            Obstacle::Box { .. } => "box",
            Obstacle::Circle { .. } => "circle",
            Obstacle::Polygon { .. } => "polygon",
        }
    }

    /// The obstacle as parry2d shapes with their placements (a non-convex polygon becomes
    /// one triangle per ear).
    #[must_use]
    pub fn shapes(&self) -> Vec<(Isometry2<f64>, SharedShape)> {
        match self {
            Obstacle::Box { center, size, yaw } => vec![(
                Isometry2::new(Vector2::new(center[0], center[1]), *yaw),
                SharedShape::cuboid(size[0] / 2.0, size[1] / 2.0),
            )],
            Obstacle::Circle { center, radius } => vec![(
                Isometry2::translation(center[0], center[1]),
                SharedShape::ball(*radius),
            )],
            Obstacle::Polygon { points } => {
                let pts: Vec<Point2<f64>> =
                    points.iter().map(|p| Point2::new(p[0], p[1])).collect();
                if let Some(convex) = is_convex(points)
                    .then(|| SharedShape::convex_polyline(pts.clone()))
                    .flatten()
                {
                    return vec![(Isometry2::identity(), convex)];
                }
                ear_clip(points)
                    .into_iter()
                    .map(|[a, b, c]| {
                        (
                            Isometry2::identity(),
                            SharedShape::triangle(pts[a], pts[b], pts[c]),
                        )
                    })
                    .collect()
            }
        }
    }

    fn validate(&self, index: usize, bounds: &Bounds) -> Result<()> {
        let what = format!("obstacle {index} ({})", self.kind());
        let bad = |reason: String| Error::Invalid {
            what: what.clone(),
            reason,
        };
        match self {
            Obstacle::Box { center, size, yaw } => {
                check_finite(&what, center)?;
                check_finite(&what, size)?;
                if !yaw.is_finite() {
                    return Err(bad(format!("yaw must be finite, got {yaw}")));
                }
                if size[0] <= 0.0 || size[1] <= 0.0 {
                    return Err(bad(format!(
                        "size must be positive, got [{}, {}]",
                        size[0], size[1]
                    )));
                }
            }
            Obstacle::Circle { center, radius } => {
                check_finite(&what, center)?;
                if !(radius.is_finite() && *radius > 0.0) {
                    return Err(bad(format!("radius must be positive, got {radius}")));
                }
            }
            Obstacle::Polygon { points } => {
                if points.len() < 3 {
                    return Err(bad(format!(
                        "a polygon needs at least 3 points, got {}",
                        points.len()
                    )));
                }
                for p in points {
                    check_finite(&what, p)?;
                }
                if signed_area2(points) <= 0.0 {
                    return Err(bad(
                        "polygon must be counter-clockwise with non-zero area".into()
                    ));
                }
                if let Some((i, j)) = self_intersection(points) {
                    return Err(bad(format!("polygon edges {i} and {j} cross")));
                }
            }
        }
        let outer = Aabb::new(Point2::from(bounds.min), Point2::from(bounds.max));
        for (iso, s) in self.shapes() {
            if !outer.contains(&s.compute_aabb(&iso)) {
                return Err(bad(format!(
                    "lies (partly) outside the bounds [{}, {}]..[{}, {}]",
                    bounds.min[0], bounds.min[1], bounds.max[0], bounds.max[1]
                )));
            }
        }
        Ok(())
    }
}

impl Map {
    /// Parses and validates a map from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        Self::parse(text, Path::new("<string>"))
    }

    /// The map files (`*.toml`) in `dir`, sorted by name, as `fixtures/maps` holds them.
    /// Errors name the directory.
    pub fn files_in(dir: impl AsRef<Path>) -> Result<Vec<PathBuf>> {
        let dir = dir.as_ref();
        let entries = std::fs::read_dir(dir).map_err(|source| Error::Io {
            path: dir.to_owned(),
            source,
        })?;
        let mut paths: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        paths.sort();
        Ok(paths)
    }

    /// Reads, parses and validates a map file. Errors name the file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, path).map_err(|e| match e {
            Error::Invalid { what, reason } => Error::Invalid {
                what: format!("{}: {what}", path.display()),
                reason,
            },
            other => other,
        })
    }

    fn parse(text: &str, path: &Path) -> Result<Self> {
        let map: Map = toml::from_str(text).map_err(|source| Error::Toml {
            path: PathBuf::from(path),
            source,
        })?;
        map.validate()?;
        Ok(map)
    }

    /// Checks the bounds and every obstacle; errors name the obstacle by index and kind.
    pub fn validate(&self) -> Result<()> {
        let b = &self.bounds;
        check_finite("bounds.min", &b.min)?;
        check_finite("bounds.max", &b.max)?;
        if b.max[0] <= b.min[0] || b.max[1] <= b.min[1] {
            return Err(Error::Invalid {
                what: "bounds".into(),
                reason: "max must exceed min on both axes".into(),
            });
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate(i, b)?;
        }
        Ok(())
    }

    /// The map's diagonal: the largest distance possible inside it (d_max of Eq. 3).
    #[must_use]
    pub fn diagonal(&self) -> f64 {
        (self.bounds.max[0] - self.bounds.min[0]).hypot(self.bounds.max[1] - self.bounds.min[1])
    }

    /// Every obstacle shape with its placement, flattened.
    #[must_use]
    pub fn shapes(&self) -> Vec<(Isometry2<f64>, SharedShape)> {
        self.obstacles.iter().flat_map(Obstacle::shapes).collect()
    }

    /// Whether a footprint placed at `pose` overlaps an obstacle or leaves the bounds.
    ///
    /// A straightforward check over every obstacle (with a bounding-box pre-test): the
    /// reference the planner's accelerated checker is tested against.
    #[must_use]
    pub fn collides<B>(&self, footprint: &Footprint, pose: &Se2<Global, B>) -> bool {
        let shape = footprint.shape();
        self.collides_shape(&shape, pose.isometry())
    }

    /// [`Map::collides`] for an already-built shape.
    #[must_use]
    pub fn collides_shape(&self, shape: &SharedShape, iso: &Isometry2<f64>) -> bool {
        let aabb = shape.compute_aabb(iso);
        let outer = Aabb::new(Point2::from(self.bounds.min), Point2::from(self.bounds.max));
        if !outer.contains(&aabb) {
            return true;
        }
        self.obstacles
            .iter()
            .flat_map(Obstacle::shapes)
            .any(|(oiso, os)| {
                os.compute_aabb(&oiso).intersects(&aabb)
                    && shapes_intersect(iso, shape.as_ref(), &oiso, os.as_ref())
            })
    }

    /// Whether a point lies inside the bounds.
    #[must_use]
    pub fn in_bounds(&self, x: f64, y: f64) -> bool {
        x >= self.bounds.min[0]
            && x <= self.bounds.max[0]
            && y >= self.bounds.min[1]
            && y <= self.bounds.max[1]
    }
}

fn is_convex(points: &[[f64; 2]]) -> bool {
    let n = points.len();
    (0..n).all(|i| {
        let (a, b, c) = (points[i], points[(i + 1) % n], points[(i + 2) % n]);
        (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]) >= 0.0
    })
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// The first pair of non-adjacent edges that intersect, if any (O(n^2); maps are small).
fn self_intersection(points: &[[f64; 2]]) -> Option<(usize, usize)> {
    let n = points.len();
    let seg = |i: usize| (points[i], points[(i + 1) % n]);
    for i in 0..n {
        for j in i + 1..n {
            if j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            let ((p1, p2), (q1, q2)) = (seg(i), seg(j));
            let d1 = cross(q1, q2, p1);
            let d2 = cross(q1, q2, p2);
            let d3 = cross(p1, p2, q1);
            let d4 = cross(p1, p2, q2);
            if d1 * d2 <= 0.0 && d3 * d4 <= 0.0 {
                return Some((i, j));
            }
        }
    }
    None
}

/// Ear-clipping triangulation of a simple counter-clockwise polygon.
fn ear_clip(points: &[[f64; 2]]) -> Vec<[usize; 3]> {
    let mut idx: Vec<usize> = (0..points.len()).collect();
    let mut tris = Vec::with_capacity(points.len().saturating_sub(2));
    let mut guard = 0;
    while idx.len() > 3 && guard < 10_000 {
        guard += 1;
        let m = idx.len();
        let mut clipped = false;
        for k in 0..m {
            let (ia, ib, ic) = (idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]);
            let (a, b, c) = (points[ia], points[ib], points[ic]);
            if cross(a, b, c) <= 0.0 {
                continue; // reflex or degenerate
            }
            let inside = idx.iter().any(|&j| {
                j != ia
                    && j != ib
                    && j != ic
                    && cross(a, b, points[j]) >= 0.0
                    && cross(b, c, points[j]) >= 0.0
                    && cross(c, a, points[j]) >= 0.0
            });
            if !inside {
                tris.push([ia, ib, ic]);
                idx.remove(k);
                clipped = true;
                break;
            }
        }
        if !clipped {
            break;
        }
    }
    if idx.len() == 3 {
        tris.push([idx[0], idx[1], idx[2]]);
    }
    tris
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "name = \"t\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [10.0, 10.0]\n";

    fn err(body: &str) -> String {
        let e = Map::from_toml_str(&format!("{HEAD}{body}")).unwrap_err();
        crate::ErrorChain(&e).to_string()
    }

    #[test]
    fn files_in_lists_the_toml_maps_sorted_and_names_a_missing_directory() {
        let dir = std::env::temp_dir().join(format!("exp-core-maps-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for name in ["b.toml", "a.toml", "notes.txt"] {
            std::fs::write(dir.join(name), HEAD).unwrap();
        }
        let files = Map::files_in(&dir).unwrap();
        assert_eq!(files, vec![dir.join("a.toml"), dir.join("b.toml")]);
        std::fs::remove_dir_all(&dir).unwrap();
        let e = Map::files_in(&dir).unwrap_err().to_string();
        assert!(e.contains("exp-core-maps"), "{e}");
    }

    #[test]
    fn every_load_error_names_the_file() {
        let dir = std::env::temp_dir().join(format!("exp-core-load-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bodies = [
            ("toml", "name = "),
            (
                "nan",
                "[[obstacles]]\nkind = \"circle\"\ncenter = [nan, 1.0]\nradius = 0.5\n",
            ),
            ("blob", "[[obstacles]]\nkind = \"blob\"\n"),
        ];
        for (name, body) in bodies {
            let path = dir.join(format!("{name}.toml"));
            let text = if name == "toml" {
                body.to_owned()
            } else {
                format!("{HEAD}{body}")
            };
            std::fs::write(&path, text).unwrap();
            let e = Map::load(&path).unwrap_err();
            // The message alone (without its source) says which file.
            assert!(
                e.to_string().contains(&*path.to_string_lossy()),
                "{name}: {e}"
            );
        }
        let missing = dir.join("missing.toml");
        let e = Map::load(&missing).unwrap_err();
        assert_eq!(e.to_string(), format!("cannot read {}", missing.display()));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_maps_name_the_obstacle() {
        assert!(err("[[obstacles]]\nkind = \"blob\"\n").contains("blob"));
        let e = err("[[obstacles]]\nkind = \"polygon\"\npoints = [[1.0, 1.0], [2.0, 1.0]]\n");
        assert!(
            e.contains("obstacle 0 (polygon)") && e.contains("3 points"),
            "{e}"
        );
        let e = err(
            "[[obstacles]]\nkind = \"circle\"\ncenter = [1.0, 1.0]\nradius = 0.5\n[[obstacles]]\nkind = \"circle\"\ncenter = [9.9, 5.0]\nradius = 0.5\n",
        );
        assert!(
            e.contains("obstacle 1 (circle)") && e.contains("outside"),
            "{e}"
        );
        let e = err("[[obstacles]]\nkind = \"circle\"\ncenter = [nan, 1.0]\nradius = 0.5\n");
        assert!(e.contains("finite"), "{e}");
        let e = err(
            "[[obstacles]]\nkind = \"polygon\"\npoints = [[1.0, 1.0], [2.0, 2.0], [2.0, 1.0], [1.0, 2.0]]\n",
        );
        assert!(
            e.contains("cross") || e.contains("counter-clockwise"),
            "{e}"
        );
    }

    #[test]
    fn non_convex_polygon_collides_only_where_filled() {
        // An L shape: the notch at (3, 3) is free.
        let map = Map::from_toml_str(&format!(
            "{HEAD}[[obstacles]]\nkind = \"polygon\"\npoints = [[1.0, 1.0], [5.0, 1.0], [5.0, 2.0], [2.0, 2.0], [2.0, 5.0], [1.0, 5.0]]\n"
        ))
        .unwrap();
        let probe = Footprint::circle(0.2).unwrap();
        let at = |x, y| Se2::<Global, Global>::new(x, y, 0.0).unwrap();
        assert!(!map.collides(&probe, &at(3.5, 3.5)));
        assert!(map.collides(&probe, &at(1.5, 4.0)));
        assert!(map.collides(&probe, &at(4.0, 1.5)));
        assert!(
            map.collides(&probe, &at(0.1, 5.0)),
            "leaving the bounds collides"
        );
    }
}
