//! Behaviour 5: straight pushes of a symmetric cart, steady push force.

use exp_core::World as _;
use exp_sim::{ObjectSpec, PushSpec, SimConfig, SimWorld, run_push};

fn tray_world(seed: u64) -> SimWorld {
    let spec = ObjectSpec::resolve("tray-cart").unwrap();
    let mut w = SimWorld::new(&spec, None, SimConfig::deterministic(), seed).unwrap();
    w.set_object_pose(&super::origin()).unwrap();
    w
}

const PUSH_2M: PushSpec = PushSpec {
    dir_rad: 0.0,
    offset_m: 0.0,
    speed_mps: 0.5,
    duration_secs: 4.6,
    gap_m: 0.01,
    sample_secs: 0.02,
    settle_cap_secs: 30.0,
};

#[test]
fn aligned_symmetric_cart_pushed_through_centre_goes_straight() {
    // Symmetric cart, loads and push: the only source of drift is rounding, far below the
    // 1 cm over 2 m of the notes.
    let mut w = tray_world(5);
    super::align_casters(&mut w, 0.0);
    let mut max_y: f64 = 0.0;
    let mut max_yaw: f64 = 0.0;
    let out = run_push(&mut w, &PUSH_2M, |s| {
        max_y = max_y.max(s.object.y().abs());
        max_yaw = max_yaw.max(s.object.theta().abs());
    })
    .unwrap();
    assert!(
        out.object_final.x() > 2.0,
        "pushed only {} m",
        out.object_final.x()
    );
    assert!(max_y < 0.01, "drifted {max_y} m sideways");
    // The two contact points are solved one after the other, which breaks the symmetry at
    // the 1e-3 level; the cart then rolls a fraction of a degree off (caster-wheeled objects
    // have no preferred heading). The notes' criterion is the drift above.
    assert!(max_yaw < 0.5f64.to_radians(), "yawed {max_yaw} rad");
}

#[test]
fn steady_push_force_is_rolling_resistance() {
    // At constant speed with aligned casters the robot supplies exactly the rolling
    // resistance c_rr m g (the rolling rows saturate); averaged over 1 s of steady pushing,
    // 1 % covers the solver's per-step residual.
    let mut w = tray_world(6);
    super::align_casters(&mut w, 0.0);
    let start = exp_sim::push::start_pose(&w, &super::origin(), &PUSH_2M).unwrap();
    w.set_robot_pose(&start).unwrap();
    w.command(exp_core::Action::new(0.4, 0.0, 0.0).unwrap());
    w.advance(2.0).unwrap(); // accelerate (0.4 s), make contact, settle
    let (mut fx, n) = (0.0, 1000);
    for _ in 0..n {
        w.step_n(1);
        fx += w.robot_push_force()[0];
    }
    fx /= f64::from(n);
    let spec = w.spec();
    let expected = spec.wheels[0].rolling_resistance * spec.mass_kg * 9.81;
    assert!(
        (fx - expected).abs() < 0.01 * expected,
        "push force {fx} N, expected {expected} N"
    );
}

#[test]
fn random_casters_give_a_transient_then_straight_motion() {
    // The chair (symmetric star base) pushed through its centre by the robot at 0.3 m/s from
    // random caster angles: while the casters swing round (the first few trails of travel)
    // their sideways forces yaw and drift it; after that the casters are aligned with their
    // mounts' motion and the chair runs nearly straight. Expected: a clear transient
    // (peak yaw rate > 0.01 rad/s in some run; aligned casters give ~1e-6), casters within 2 deg of their direction of
    // travel in the last second. (The yaw rate does not always die out: once the chair has
    // turned, the flat bumper pushes it off-centre and friction at the bumper keeps a slow
    // turn going; that is contact mechanics, not the casters.)
    let spec = ObjectSpec::resolve("chair").unwrap();
    let push = PushSpec::default();
    let mut peak_all: f64 = 0.0;
    for seed in 0..6 {
        let mut w = SimWorld::new(&spec, None, SimConfig::deterministic(), 200 + seed).unwrap();
        let start = exp_sim::push::start_pose(&w, &super::origin(), &push).unwrap();
        w.set_robot_pose(&start).unwrap();
        w.command(exp_core::Action::new(push.speed_mps, 0.0, 0.0).unwrap());
        let (mut peak, mut late): (f64, f64) = (0.0, 0.0);
        for k in 0..3000 {
            w.step_n(1);
            let omega = w.object_velocity().1.abs();
            if w.object_pose().x() < 5.0 * 0.035 {
                peak = peak.max(omega);
            }
            if k >= 2000 {
                late = late.max(omega);
            }
        }
        assert!(late < 0.2, "seed {seed}: spinning at {late} rad/s");
        let (v, omega) = w.object_velocity();
        let th = w.object_pose().theta();
        for (a, wheel) in w.caster_angles().iter().zip(&spec.wheels) {
            let (s, c) = th.sin_cos();
            let r = [wheel.mount[0], wheel.mount[1]];
            let rg = [c * r[0] - s * r[1], s * r[0] + c * r[1]];
            let psi = (v[1] + omega * rg[0]).atan2(v[0] - omega * rg[1]);
            let mis = exp_core::wrap_angle(a + th - psi).to_degrees();
            assert!(mis.abs() < 2.0, "seed {seed}: caster {mis} deg off");
        }
        peak_all = peak_all.max(peak);
    }
    assert!(
        peak_all > 0.01,
        "no transient: peak yaw rate {peak_all} rad/s"
    );
}
