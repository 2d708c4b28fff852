//! The pose similarity of Exp-RRT (paper, Eq. 3).

use crate::frame::{Se2, wrap_angle};

/// Eq. 3: `sim(p1, p2) = d_max / dist(p1, p2) * cos(theta1 - theta2)`.
///
/// `d_max` is the largest distance possible in the environment (the map diagonal), so
/// `d_max / dist >= 1` inside the map. The closer two poses and the smaller their angular
/// difference, the larger the value.
///
/// At zero distance the ratio is unbounded; the result is then `+inf` when the orientations
/// are within 90 degrees (cos > 0), `-inf` beyond, and `0` at exactly 90 degrees: the limit
/// of Eq. 3 as the distance goes to zero. Consequently `sim <= d_max / dist` always holds,
/// which is what lets an index prune by distance.
///
/// ```
/// use exp_core::{similarity, Global, Object, Se2};
/// let a = Se2::<Global, Object>::new(0.0, 0.0, 0.0)?;
/// let b = Se2::<Global, Object>::new(2.0, 0.0, 0.0)?;
/// assert_eq!(similarity(&a, &b, 20.0), 10.0);
/// assert_eq!(similarity(&a, &a, 20.0), f64::INFINITY);
/// # Ok::<(), exp_core::Error>(())
/// ```
#[must_use]
pub fn similarity<A, B>(p1: &Se2<A, B>, p2: &Se2<A, B>, d_max: f64) -> f64 {
    similarity_raw(
        p1.x(),
        p1.y(),
        p1.theta(),
        p2.x(),
        p2.y(),
        p2.theta(),
        d_max,
    )
}

/// [`similarity`] on raw coordinates, for hot loops over stored node arrays.
#[must_use]
#[inline]
pub fn similarity_raw(x1: f64, y1: f64, t1: f64, x2: f64, y2: f64, t2: f64, d_max: f64) -> f64 {
    let dist = (x1 - x2).hypot(y1 - y2);
    let c = wrap_angle(t1 - t2).cos();
    if dist > 0.0 {
        d_max / dist * c
    } else if c > 0.0 {
        f64::INFINITY
    } else if c < 0.0 {
        f64::NEG_INFINITY
    } else {
        0.0
    }
}
