//! Behaviours 3, 4 and 6: coast-down, energy without input, stiction.

use exp_sim::{ObjectSpec, SimConfig, SimWorld};

/// A symmetric 20 kg cart on four swivel casters with c_rr = 0.01, the notes' example.
pub fn test_cart() -> ObjectSpec {
    ObjectSpec::from_toml_str(
        r#"
name = "test-cart"
mass_kg = 20.0
yaw_inertia_kgm2 = 1.0
[footprint]
parts = [{ kind = "polygon", points = [[-0.4, -0.25], [0.4, -0.25], [0.4, 0.25], [-0.4, 0.25]] }]
[wheel_defaults]
kind = "swivel"
trail_m = 0.04
radius_m = 0.05
rolling_resistance = 0.01
lateral_friction = 0.7
swivel_friction_nm = 0.05
scrub_radius_m = 0.003
[[wheels]]
mount = [0.3, 0.2]
[[wheels]]
mount = [-0.3, 0.2]
[[wheels]]
mount = [-0.3, -0.2]
[[wheels]]
mount = [0.3, -0.2]
"#,
        "test-cart",
    )
    .unwrap()
}

fn cart_world() -> SimWorld {
    let mut w = SimWorld::new(&test_cart(), None, SimConfig::deterministic(), 3).unwrap();
    super::park_robot(&mut w);
    super::align_casters(&mut w, 0.0);
    w
}

#[test]
fn coast_down_distance_and_time() {
    // Behaviour 3: v(t) = v0 - c_rr g t, stopping distance v0^2 / (2 c_rr g) = 1.2742 m after
    // v0 / (c_rr g) = 5.097 s for v0 = 0.5 m/s. Semi-implicit Euler at h = 1 ms is short by
    // v0 h / 2 = 0.25 mm; 2 mm allows that plus the final partial step. The stop time is
    // exact to within 5 steps (the solver stops iterating below 1e-6 N s, which can leave a
    // residual < 5e-8 m/s that the next steps remove). Symmetric loading: no yaw, no
    // sideways drift beyond rounding.
    let mut w = cart_world();
    let (v0, g) = (0.5, 9.81);
    w.set_object_velocity([v0, 0.0], 0.0).unwrap();
    let mut t_stop = None;
    for _ in 0..8000 {
        w.step_n(1);
        let (v, omega) = w.object_velocity();
        assert!(omega.abs() < 1e-9, "yaw rate {omega}");
        assert!(v[1].abs() < 1e-9, "sideways velocity {}", v[1]);
        if t_stop.is_none() && v[0].abs() < 1e-12 {
            t_stop = Some(w.time_secs());
        }
    }
    let d = w.object_pose().x();
    let expected = v0 * v0 / (2.0 * 0.01 * g);
    assert!(
        (d - expected).abs() < 2e-3,
        "coasted {d} m, expected {expected} m"
    );
    let t = t_stop.expect("the cart stopped");
    let t_expected = v0 / (0.01 * g);
    assert!(
        (t - t_expected).abs() <= 5e-3,
        "stopped after {t} s, expected {t_expected} s"
    );
    assert!(w.object_pose().y().abs() < 1e-9 && w.object_pose().theta().abs() < 1e-12);
}

#[test]
fn kinetic_energy_never_increases_without_input() {
    // Behaviour 4: with no robot, no obstacles and no external force, every solver row is a
    // dissipative projection, so kinetic energy is non-increasing at every step. Checked for
    // several objects from a sliding, spinning start with random caster angles; the only
    // slack is floating-point rounding (1e-12 relative).
    for (object, seed) in [
        ("chair", 1),
        ("tray-cart", 2),
        ("shopping-cart", 3),
        ("stool", 4),
    ] {
        let spec = ObjectSpec::resolve(object).unwrap();
        let mut w = SimWorld::new(&spec, None, SimConfig::default(), seed).unwrap();
        super::park_robot(&mut w);
        w.set_object_velocity([0.6, -0.3], 1.5).unwrap();
        let mut ke = w.object_kinetic_energy();
        let ke0 = ke;
        for k in 0..12_000 {
            w.step_n(1);
            let now = w.object_kinetic_energy();
            assert!(
                now <= ke * (1.0 + 1e-12) + 1e-300,
                "{object}: energy rose from {ke} to {now} at step {k}"
            );
            ke = now;
        }
        assert!(ke < 1e-3 * ke0, "{object}: still moving with {ke} J");
    }
}

#[test]
fn stiction_below_breakaway_and_motion_above() {
    // Behaviour 6: a steady push below the breakaway force c_rr m g (aligned casters, force
    // through the centre of mass along them) moves nothing at all; 20 % above it, the cart
    // accelerates at (F - c_rr m g) / m. Over 2 s the distance is a t^2 / 2 = 2.0 cm; 2 %
    // allows the O(h) Euler error (h / t = 0.05 % per step count) and the first step.
    let spec = test_cart();
    let breakaway = 0.01 * spec.mass_kg * 9.81;
    for (factor, seed) in [(0.5, 1), (0.95, 2)] {
        let mut w = cart_world();
        let _ = seed;
        w.set_external_force([factor * breakaway, 0.0], [0.0, 0.0])
            .unwrap();
        w.step_n(2000);
        let p = w.object_pose();
        assert!(
            p.x().abs() < 1e-9 && p.y().abs() < 1e-9,
            "{factor} x breakaway moved the cart to {p:?}"
        );
    }
    let mut w = cart_world();
    let f = 1.2 * breakaway;
    w.set_external_force([f, 0.0], [0.0, 0.0]).unwrap();
    w.step_n(2000);
    let a = (f - breakaway) / spec.mass_kg;
    let expected = 0.5 * a * 2.0 * 2.0;
    let x = w.object_pose().x();
    assert!(
        (x - expected).abs() < 0.02 * expected,
        "moved {x} m, expected {expected} m"
    );
}
