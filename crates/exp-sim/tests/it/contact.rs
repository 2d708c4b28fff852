//! Behaviour 8 and no tunnelling: the robot's contact.

use exp_core::{Action, Global, Map, Robot, Se2, World as _};
use exp_sim::{ObjectSpec, PushSpec, SimConfig, SimWorld, run_push};

#[test]
fn contact_impulses_stay_in_the_friction_cone() {
    // |lambda_t| <= mu lambda_n for every contact point of every step, for off-centre and
    // oblique pushes of every object, robot-object (mu_c) and object-wall (mu_obstacle).
    // Slack: rounding only.
    let map =
        Map::from_toml_str("name = \"room\"\n[bounds]\nmin = [-1.2, -1.2]\nmax = [3.0, 1.2]\n")
            .unwrap();
    let cfg = SimConfig::default();
    let mut checked = 0;
    for (i, object) in ["chair", "tray-cart", "shopping-cart", "stool"]
        .iter()
        .enumerate()
    {
        let spec = ObjectSpec::resolve(object).unwrap();
        let mut w = SimWorld::new(&spec, Some(&map), cfg.clone(), i as u64).unwrap();
        let push = PushSpec {
            dir_rad: 0.4,
            offset_m: 0.12,
            speed_mps: 0.6,
            duration_secs: 2.5,
            ..PushSpec::default()
        };
        let start = exp_sim::push::start_pose(&w, &super::origin(), &push).unwrap();
        w.set_robot_pose(&start).unwrap();
        w.command(Action::new(0.6, 0.0, 0.3).unwrap());
        for _ in 0..2500 {
            w.step_n(1);
            for c in w.contacts() {
                let mu = if c.obstacle.is_some() {
                    cfg.contact.obstacle_friction
                } else {
                    cfg.contact.robot_object_friction
                };
                assert!(c.normal_impulse >= 0.0);
                assert!(
                    c.tangent_impulse.abs() <= mu * c.normal_impulse * (1.0 + 1e-12) + 1e-15,
                    "{object}: |{}| > {mu} * {}",
                    c.tangent_impulse,
                    c.normal_impulse
                );
                checked += usize::from(c.normal_impulse > 0.0);
            }
        }
    }
    assert!(
        checked > 1000,
        "only {checked} active contact points checked"
    );
}

/// Robot's sideways travel (along the face) during 1 s of pushing a locked tray cart's back
/// face at `gamma_deg` from its normal.
fn slide_along_locked_face(gamma_deg: f64) -> f64 {
    let spec = ObjectSpec::resolve("tray-cart").unwrap();
    let mut w = SimWorld::new(&spec, None, SimConfig::deterministic(), 1).unwrap();
    w.set_object_locked(true);
    // The back face is x = -0.45; the square robot's front is 0.25 ahead of its centre.
    w.set_robot_pose(&Se2::<Global, Robot>::new(-0.71, 0.0, 0.0).unwrap())
        .unwrap();
    let g = gamma_deg.to_radians();
    w.command(Action::new(0.3 * g.cos(), 0.3 * g.sin(), 0.0).unwrap());
    w.advance(1.0).unwrap(); // accelerate, hit the face, settle into stick or slip
    let y0 = w.robot_pose().y();
    w.advance(1.0).unwrap();
    assert!(w.robot_pose().x() < -0.69, "went through the face");
    w.robot_pose().y() - y0
}

#[test]
fn pushing_a_locked_object_slides_iff_tan_gamma_exceeds_mu() {
    // mu_c = 0.5: the critical angle is atan(0.5) = 26.57 deg. Below it the robot sticks to
    // the face (< 1 mm in 1 s: solver creep). Above it, it slips; its drive saturates and
    // pushes along its velocity error, which sits on the friction cone's edge, so the slip
    // speed is v (sin(gamma) - mu cos(gamma)): 23.4 mm/s at gamma = 30.57 deg, 0.3 m/s.
    // 10 % covers the solver's per-step residual.
    let mu = SimConfig::default().contact.robot_object_friction;
    let critical = mu.atan().to_degrees();
    for gamma in [critical - 10.0, critical - 4.0, critical - 1.0] {
        let stick = slide_along_locked_face(gamma);
        assert!(stick.abs() < 1e-3, "at {gamma} deg it slid {stick} m");
    }
    for gamma in [critical + 1.0, critical + 4.0, critical + 10.0] {
        let slip = slide_along_locked_face(gamma);
        let g = gamma.to_radians();
        let expected = 0.3 * (g.sin() - mu * g.cos());
        assert!(
            (slip - expected).abs() < 0.1 * expected,
            "at {gamma} deg it slid {slip} m/s, expected {expected}"
        );
    }
}

#[test]
fn full_speed_into_an_object_backed_by_a_wall_tunnels_through_neither() {
    // The chair 0.1 m in front of a wall, the robot driven at its full speed (1 m/s; the
    // command asks for 2) into it for 3 s. Soft contacts under the 300 N drive limit settle
    // at a few millimetres of overlap (F (1 + s_i) / (m_eff s_m w_b) ~ 3 mm per contact),
    // so 1 cm bounds it; tunnelling would be tens of centimetres.
    let map = Map::from_toml_str(
        "name = \"wall\"\n[bounds]\nmin = [-3.0, -3.0]\nmax = [3.0, 3.0]\n\
         [[obstacles]]\nkind = \"box\"\ncenter = [0.58, 0.0]\nsize = [0.3, 4.0]\n",
    )
    .unwrap();
    let wall_x = 0.43;
    for object in ["chair", "stool", "tray-cart"] {
        let spec = ObjectSpec::resolve(object).unwrap();
        let mut w = SimWorld::new(&spec, Some(&map), SimConfig::default(), 2).unwrap();
        let reach = spec.footprint.bounding_radius();
        w.set_object_pose(&Se2::new(wall_x - reach - 0.1, 0.0, 0.0).unwrap())
            .unwrap();
        let push = PushSpec::default();
        let start = exp_sim::push::start_pose(&w, &w.object_pose(), &push).unwrap();
        // 0.6 m of run-up: at 1 m/s^2 it reaches full speed after 0.5 m.
        let run_up = Se2::<Global, Robot>::new(start.x() - 0.6, start.y(), start.theta()).unwrap();
        w.set_robot_pose(&run_up).unwrap();
        w.command(Action::new(2.0, 0.0, 0.0).unwrap());
        let mut max_speed: f64 = 0.0;
        for _ in 0..3000 {
            w.step_n(1);
            max_speed = max_speed.max(w.robot_velocity().0[0]);
            for c in w.contacts() {
                assert!(c.distance_m > -0.01, "{object}: overlap {} m", c.distance_m);
            }
        }
        assert!(
            max_speed > 0.95,
            "{object}: never reached full speed ({max_speed})"
        );
        let o = w.object_pose();
        let far_x = spec
            .footprint
            .outlines()
            .iter()
            .flatten()
            .map(|p| o.transform_point(&exp_core::na::Point2::new(p[0], p[1])).x)
            .fold(f64::MIN, f64::max);
        assert!(
            far_x < wall_x + 0.01,
            "{object} went into the wall: front at {far_x}"
        );
        assert!(
            w.robot_pose().x() < o.x(),
            "{object}: the robot passed through it"
        );
        assert!(
            w.collision_count() >= 1,
            "{object}: the wall contact was not reported"
        );
    }
}

#[test]
fn collision_events_name_the_obstacle() {
    // A push into a disc obstacle: one event for the object touching obstacle 0, none for
    // the bounds, and a persisting contact counts once.
    let map = Map::from_toml_str(
        "name = \"disc\"\n[bounds]\nmin = [-3.0, -3.0]\nmax = [5.0, 3.0]\n\
         [[obstacles]]\nkind = \"circle\"\ncenter = [1.2, 0.0]\nradius = 0.2\n",
    )
    .unwrap();
    let spec = ObjectSpec::resolve("chair").unwrap();
    let mut w = SimWorld::new(&spec, Some(&map), SimConfig::default(), 4).unwrap();
    let out = run_push(&mut w, &PushSpec::default(), |_| {}).unwrap();
    assert!(!out.collisions.is_empty());
    assert!(
        out.collisions
            .iter()
            .all(|e| e.obstacle == exp_sim::ObstacleRef::Obstacle(0))
    );
    assert_eq!(out.collisions[0].body, exp_sim::BodyId::Object);
    assert!(
        out.collisions.len() <= 3,
        "chattering contact counted {} times",
        out.collisions.len()
    );
}
