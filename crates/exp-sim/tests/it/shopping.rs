//! Behaviour 7: the shopping cart is a Chaplygin sleigh.

use exp_sim::{ObjectSpec, SimConfig, SimWorld};

fn cart() -> SimWorld {
    let spec = ObjectSpec::resolve("shopping-cart").unwrap();
    let mut w = SimWorld::new(&spec, None, SimConfig::deterministic(), 9).unwrap();
    super::park_robot(&mut w);
    super::align_casters(&mut w, 0.0);
    w
}

/// Lateral (object-frame y) velocity of the rear-axle midpoint.
fn rear_axle_lateral_velocity(w: &SimWorld) -> f64 {
    let spec = w.spec();
    let (v, omega) = w.object_velocity();
    let pose = w.object_pose();
    let th = pose.theta();
    // Rear axle midpoint relative to the centre of mass, object frame.
    let r = [-0.40 - spec.com[0], 0.0 - spec.com[1]];
    let (s, c) = th.sin_cos();
    let rg = [c * r[0] - s * r[1], s * r[0] + c * r[1]];
    let va = [v[0] - omega * rg[1], v[1] + omega * rg[0]];
    -s * va[0] + c * va[1]
}

#[test]
fn turning_about_a_point_on_the_rear_axle_line() {
    // A 12 N sideways push at the nose (more than the front casters hold, 2 x 3.8 N) makes
    // the cart turn; without skidding the rear
    // wheels' sideways velocity is zero, so the instantaneous centre of rotation lies on the
    // rear-axle line x = -0.40 (object frame). Checked at every step while it turns. The
    // fixed-wheel rows are solved by 8 Gauss-Seidel passes, which leave a residual sideways
    // velocity that grows with the centripetal load, to ~3e-4 of the speed at the end of the
    // run: 0.1 % of the speed bounds it; the ICR then lies within 1 cm of the axle line.
    let mut w = cart();
    w.set_object_velocity([0.3, 0.0], 0.0).unwrap();
    w.set_external_force([0.0, 12.0], [0.5, 0.0]).unwrap();
    let mut turning_steps = 0;
    for k in 0..600 {
        w.step_n(1);
        let (v, omega) = w.object_velocity();
        let lat = rear_axle_lateral_velocity(&w);
        let speed = v[0].hypot(v[1]);
        assert!(
            lat.abs() < 1e-3 * speed,
            "step {k}: rear axle slips sideways at {lat} m/s"
        );
        if omega.abs() > 0.02 {
            turning_steps += 1;
            let pose = w.object_pose();
            // ICR: the point with zero velocity, global, then in the object frame.
            let com =
                pose.transform_point(&exp_core::na::Point2::new(w.spec().com[0], w.spec().com[1]));
            let icr = exp_core::na::Point2::new(com.x - v[1] / omega, com.y + v[0] / omega);
            let icr_obj = pose.inverse().transform_point(&icr);
            assert!(
                (icr_obj.x + 0.40).abs() < 1e-2,
                "ICR at x = {} in the object frame",
                icr_obj.x
            );
        }
    }
    assert!(turning_steps > 200, "the cart hardly turned");
}

#[test]
fn rear_axle_skids_only_above_its_friction_limit() {
    // A sideways force at the rear-axle midpoint: below mu_lat N_rear (both rear wheels) the
    // fixed wheels hold it (no torque about the midpoint, so no turning either); at twice the
    // limit plus the front casters' share it skids.
    let w0 = cart();
    let spec = w0.spec().clone();
    let n_rear: f64 = w0.wheel_loads()[..2].iter().sum();
    let limit = spec.wheels[0].lateral_friction * n_rear;
    let mut w = cart();
    w.set_external_force([0.0, 0.8 * limit], [-0.40, 0.0])
        .unwrap();
    w.step_n(1000);
    assert!(
        w.object_pose().y().abs() < 1e-9,
        "held force moved it {}",
        w.object_pose().y()
    );
    let mut w = cart();
    w.set_external_force([0.0, 2.0 * limit], [-0.40, 0.0])
        .unwrap();
    w.step_n(1000);
    assert!(
        w.object_pose().y() > 0.05,
        "skid of only {}",
        w.object_pose().y()
    );
}
