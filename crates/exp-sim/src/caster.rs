//! The swivel caster's kinematics: the exact (tractrix) alignment update.
//!
//! A massless caster with trail d whose contact does not slip sideways obeys
//! d dphi/dt = |v_A| sin(psi - phi), psi the direction of its mount's velocity v_A. Over a step
//! in which v_A keeps its direction and the mount travels s = |v_A| h, the misalignment alpha
//! between the rolling direction and v_A follows tan(alpha/2) <- tan(alpha/2) exp(-s/d)
//! exactly (the contact traces a tractrix). The update is unconditionally stable, unlike
//! explicit Euler on phi, which needs |v_A| h / d < 2.
//!
//! Headings are unit vectors, not angles, so a step costs one `exp` and no trigonometry.

use exp_core::na::Vector2;

/// The rolling direction after the mount travelled `s_m` metres along the unit direction `u`,
/// starting from the unit rolling direction `e`, for trail `trail_m`.
///
/// Exactly reversed casters (`e = -u`) stay reversed: the unstable equilibrium of the law.
///
/// ```
/// use exp_sim::caster::align;
/// use exp_sim::exp_core::na::Vector2;
/// // A caster at 90 degrees to its motion, after travelling one trail length: 40.4 degrees.
/// let e = align(Vector2::new(0.0, 1.0), Vector2::new(1.0, 0.0), 0.04, 0.04);
/// let alpha = e.y.atan2(e.x).to_degrees();
/// assert!((alpha - 40.4).abs() < 0.05);
/// ```
#[must_use]
pub fn align(e: Vector2<f64>, u: Vector2<f64>, s_m: f64, trail_m: f64) -> Vector2<f64> {
    // alpha: angle from u to e.
    let cos_a = u.dot(&e);
    let sin_a = u.x * e.y - u.y * e.x;
    // tan(alpha/2) in the form that keeps full precision on either side of 90 degrees.
    let t = if cos_a >= 0.0 {
        sin_a / (1.0 + cos_a)
    } else if sin_a == 0.0 {
        return e; // exactly reversed
    } else {
        (1.0 - cos_a) / sin_a
    };
    let t = t * (-s_m / trail_m).exp();
    let t2 = t * t;
    let inv = 1.0 / (1.0 + t2);
    let (c, s) = ((1.0 - t2) * inv, 2.0 * t * inv);
    Vector2::new(u.x * c - u.y * s, u.x * s + u.y * c)
}

/// Signed misalignment of rolling direction `e` from the direction `u`, radians in (-pi, pi].
#[must_use]
pub fn misalignment(e: Vector2<f64>, u: Vector2<f64>) -> f64 {
    exp_core::wrap_angle((u.x * e.y - u.y * e.x).atan2(u.dot(&e)))
}
