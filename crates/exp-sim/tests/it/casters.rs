//! Behaviours 1 and 2: caster alignment follows the tractrix.

use exp_core::na::Vector2;
use exp_sim::caster::{align, misalignment};

/// Travels `distance_m` in steps of `step_m` from misalignment `alpha0` and returns the
/// misalignment in degrees.
fn travel(alpha0: f64, distance_m: f64, step_m: f64, trail_m: f64) -> f64 {
    let u = Vector2::new(1.0, 0.0);
    let mut e = Vector2::new(alpha0.cos(), alpha0.sin());
    // Whole steps of (nearly) `step_m` that add up to `distance_m` exactly.
    let n = (distance_m / step_m).round().max(1.0);
    for _ in 0..n as usize {
        e = align(e, u, distance_m / n, trail_m);
    }
    misalignment(e, u).to_degrees()
}

#[test]
fn alignment_from_90_degrees_follows_the_tractrix() {
    // Behaviour 1: tan(alpha/2) = exp(-s/d) from 90 deg gives 40.4, 15.4, 5.7, 0.77 deg after
    // d, 2d, 3d, 5d. The update is exact for a constant mount direction, so any step length
    // gives the same answer up to rounding; the tolerance is the notes' rounding of the
    // expected values (half a unit in the last digit).
    let d = 0.035;
    for (k, expected, tol) in [
        (1.0, 40.4, 0.05),
        (2.0, 15.4, 0.05),
        (3.0, 5.7, 0.05),
        (5.0, 0.77, 0.005),
    ] {
        for step in [0.0003, 0.001, k * d] {
            let got = travel(std::f64::consts::FRAC_PI_2, k * d, step.min(k * d), d);
            assert!(
                (got - expected).abs() < tol,
                "after {k} d with step {step}: {got} deg, expected {expected}"
            );
        }
    }
}

#[test]
fn near_reversal_swings_through_90_after_d_ln_2_over_eps() {
    // Behaviour 2: from 180 deg - eps, 90 deg is reached after s = d ln(cot(eps/4))... in the
    // exact law tan(alpha/2) = cot(eps/2) exp(-s/d) = 1, i.e. s = d ln(cot(eps/2)) ~ d ln(2/eps).
    // Stepping 0.1 mm, the crossing is located to within one step.
    let d = 0.04;
    for eps in [1e-2, 1e-4, 1e-6] {
        let expected = d * (1.0 / (eps / 2.0f64).tan()).ln();
        let approx = d * (2.0 / eps).ln();
        assert!((expected - approx).abs() < 1e-3 * d);
        let u = Vector2::new(1.0, 0.0);
        let a0 = std::f64::consts::PI - eps;
        let mut e = Vector2::new(a0.cos(), a0.sin());
        let step = 1e-4;
        let mut s = 0.0;
        while misalignment(e, u).abs() > std::f64::consts::FRAC_PI_2 {
            e = align(e, u, step, d);
            s += step;
            assert!(s < 1.0, "never swung through");
        }
        assert!(
            (s - expected).abs() <= step + 1e-12,
            "eps {eps}: swung through after {s} m, expected {expected} m"
        );
    }
}

#[test]
fn exact_reversal_is_an_equilibrium() {
    let u = Vector2::new(1.0, 0.0);
    let e = align(Vector2::new(-1.0, 0.0), u, 10.0, 0.03);
    assert_eq!(e, Vector2::new(-1.0, 0.0));
}

#[test]
fn casters_align_in_the_world_too() {
    // The world applies the same law with each mount's velocity: a chair sliding along +x
    // (no friction variation) with all casters at 90 deg. After 5 trails (0.175 m) each
    // caster is within 2 deg of its mount's direction of travel (0.77 deg for an ideal
    // constant direction; the chair decelerates and yaws a little while they swing, which
    // the extra allows).
    let mut w = super::quiet_world("chair", 1);
    super::align_casters(&mut w, std::f64::consts::FRAC_PI_2);
    w.set_object_velocity([0.5, 0.0], 0.0).unwrap();
    while w.object_pose().x() < 5.0 * 0.035 {
        w.step_n(1);
    }
    let th = w.object_pose().theta();
    let (v, omega) = w.object_velocity();
    let spec = w.spec().clone();
    for (a, wheel) in w.caster_angles().iter().zip(&spec.wheels) {
        let (s, c) = th.sin_cos();
        let r = [wheel.mount[0] - spec.com[0], wheel.mount[1] - spec.com[1]];
        let rg = [c * r[0] - s * r[1], s * r[0] + c * r[1]];
        let psi = (v[1] + omega * rg[0]).atan2(v[0] - omega * rg[1]);
        let mis = exp_core::wrap_angle(a + th - psi).to_degrees();
        assert!(mis.abs() < 2.0, "caster still {mis} deg off");
    }
}
