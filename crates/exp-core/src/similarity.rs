//! The pose similarity of Exp-RRT (paper, Eq. 3).

use crate::frame::Se2;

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
    similarity_raw(unit_pose(p1), unit_pose(p2), d_max)
}

/// A pose as `[x, y, cos theta, sin theta]`, the form [`similarity_raw`] scores: no
/// trigonometry is needed to compare two of them.
#[must_use]
#[inline]
pub fn unit_pose<A, B>(p: &Se2<A, B>) -> [f64; 4] {
    let iso = p.isometry();
    [
        iso.translation.x,
        iso.translation.y,
        iso.rotation.re,
        iso.rotation.im,
    ]
}

/// [`similarity`] on poses in the [`unit_pose`] form `[x, y, cos theta, sin theta]`, for
/// hot loops over stored node arrays: `cos(theta1 - theta2)` is
/// `cos1 * cos2 + sin1 * sin2` (clamped to [-1, 1] against rounding), so no angle is
/// wrapped and no trigonometric function is called.
#[must_use]
#[inline]
pub fn similarity_raw(p1: [f64; 4], p2: [f64; 4], d_max: f64) -> f64 {
    let (dx, dy) = (p1[0] - p2[0], p1[1] - p2[1]);
    let dist = (dx * dx + dy * dy).sqrt();
    let c = (p1[2] * p2[2] + p1[3] * p2[3]).clamp(-1.0, 1.0);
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
