//! Proptest strategies shared by every crate's tests (feature `proptest`).

use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

use crate::action::Action;
use crate::frame::Se2;
use crate::sequence::{Sample, Sequence};

/// Angles in (-pi, pi], including values right at the wrap.
pub fn angle() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -std::f64::consts::PI..=std::f64::consts::PI,
        1 => Just(std::f64::consts::PI),
        1 => (-1e-9..1e-9f64).prop_map(|e| crate::wrap_angle(std::f64::consts::PI + e)),
    ]
}

/// Transforms with translations within `extent` metres and any angle.
pub fn se2_within<A, B>(extent: f64) -> impl Strategy<Value = Se2<A, B>> {
    (-extent..=extent, -extent..=extent, angle()).prop_map(|(x, y, t)| Se2::new_unchecked(x, y, t))
}

/// Transforms within a 20 m square.
pub fn se2<A, B>() -> impl Strategy<Value = Se2<A, B>> {
    se2_within(10.0)
}

/// Velocity commands within typical robot limits.
pub fn action() -> impl Strategy<Value = Action> {
    (-0.8..0.8f64, -0.8..0.8f64, -1.5..1.5f64).prop_map(|(vx, vy, vtheta)| Action {
        vx,
        vy,
        vtheta,
    })
}

/// Symmetric positive semi-definite 3x3 covariances `L L^T + eps I`, entries up to ~`scale^2`.
pub fn covariance(scale: f64) -> impl Strategy<Value = Matrix3<f64>> {
    (
        proptest::collection::vec(-scale..scale, 6),
        0.0..1e-3 * scale * scale,
    )
        .prop_map(|(l, eps)| {
            let m = Matrix3::new(l[0], 0.0, 0.0, l[1], l[2], 0.0, l[3], l[4], l[5]);
            m * m.transpose() + Matrix3::identity() * eps
        })
}

/// Pose vectors `(x, y, theta)` scattered around `center` within `spread` (metres and
/// radians, spread < pi/2 so the cloud fits in a half circle).
pub fn pose_cloud(
    center: Vector3<f64>,
    spread: f64,
    len: std::ops::Range<usize>,
) -> impl Strategy<Value = Vec<Vector3<f64>>> {
    proptest::collection::vec(
        (-spread..spread, -spread..spread, -spread..spread).prop_map(move |(a, b, c)| {
            Vector3::new(center.x + a, center.y + b, crate::wrap_angle(center.z + c))
        }),
        len,
    )
}

/// Push sequences of 1 to 40 samples with arbitrary (not necessarily physical) poses.
///
/// # Panics
/// Never: the generated timesteps and sample counts are valid.
pub fn sequence() -> impl Strategy<Value = Sequence> {
    (
        prop_oneof![Just(0.05), Just(0.1), 0.01..0.5f64],
        proptest::collection::vec((se2_within(1.5), action(), se2_within(3.0)), 1..40),
    )
        .prop_map(|(dt, s)| {
            let samples = s
                .into_iter()
                .map(|(robot_in_object, action, object_in_stationary)| Sample {
                    robot_in_object,
                    action,
                    object_in_stationary,
                })
                .collect();
            Sequence::new(dt, samples).expect("strategy builds valid sequences")
        })
}
