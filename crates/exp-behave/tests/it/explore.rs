use exp_behave::explore::{
    CommandProfile, ExploreConfig, PushSpec, commands, push_specs, start_pose,
};
use exp_core::{ConvexPart, Footprint, Se2};

use crate::toy::{OBJECT_R, ROBOT_R, explore_toy};

fn small_cfg() -> ExploreConfig {
    ExploreConfig {
        directions: 4,
        durations_secs: vec![1.0, 2.0],
        turns: vec![],
        replays: 5,
        ..ExploreConfig::default()
    }
}

fn footprints() -> (Footprint, Footprint) {
    (
        Footprint::circle(OBJECT_R).unwrap(),
        Footprint::circle(ROBOT_R).unwrap(),
    )
}

#[test]
fn start_pose_is_a_gap_away_on_the_far_side() {
    let (obj, rob) = footprints();
    for k in 0..8 {
        let dir = f64::from(k) * 0.8 - 3.0;
        let spec = PushSpec {
            direction_rad: dir,
            offset_m: 0.0,
            duration_secs: 1.0,
            profile: CommandProfile::Straight,
        };
        let p = start_pose(&spec, &obj, &rob, 0.03).unwrap();
        let d = p.x().hypot(p.y());
        assert!(
            (d - (OBJECT_R + ROBOT_R + 0.03)).abs() < 1e-9,
            "distance {d}"
        );
        // Behind the object relative to the push direction, and facing along it.
        assert!(
            (p.y().atan2(p.x()) - exp_core::wrap_angle(dir + std::f64::consts::PI)).abs() < 1e-9
                || (exp_core::wrap_angle(p.y().atan2(p.x()) - dir - std::f64::consts::PI)).abs()
                    < 1e-9
        );
        assert!(exp_core::wrap_angle(p.theta() - dir).abs() < 1e-12);
    }
    let miss = PushSpec {
        direction_rad: 0.0,
        offset_m: 1.0,
        duration_secs: 1.0,
        profile: CommandProfile::Straight,
    };
    assert!(start_pose(&miss, &obj, &rob, 0.03).is_err());
}

fn rectangle(half_x: f64, half_y: f64) -> Footprint {
    Footprint {
        parts: vec![ConvexPart::Polygon {
            points: vec![
                [-half_x, -half_y],
                [half_x, -half_y],
                [half_x, half_y],
                [-half_x, half_y],
            ],
        }],
    }
}

#[test]
fn start_pose_keeps_the_whole_bumper_clear_of_oblique_faces() {
    // A tray-cart-sized box and the default square robot: pushed at 45 degrees through the
    // centre, the bumper's corner would reach into the box if only the centre line were
    // kept clear.
    let (obj, rob) = (rectangle(0.45, 0.275), rectangle(0.25, 0.25));
    let (obj_shape, rob_shape) = (obj.shape(), rob.shape());
    for k in 0..16 {
        let dir = exp_core::wrap_angle(f64::from(k) * std::f64::consts::TAU / 16.0);
        for offset_m in [0.0, 0.15] {
            let spec = PushSpec {
                direction_rad: dir,
                offset_m,
                duration_secs: 1.0,
                profile: CommandProfile::Straight,
            };
            let p = start_pose(&spec, &obj, &rob, 0.03).unwrap();
            let d = exp_core::parry2d::query::distance(
                p.isometry(),
                rob_shape.as_ref(),
                &exp_core::na::Isometry2::identity(),
                obj_shape.as_ref(),
            )
            .unwrap();
            assert!((d - 0.03).abs() < 1e-6, "dir {dir}: footprints {d} m apart");
            // On the push line, facing along it.
            let lateral = -p.x() * dir.sin() + p.y() * dir.cos();
            assert!((lateral - offset_m).abs() < 1e-9, "lateral {lateral}");
            assert!(exp_core::wrap_angle(p.theta() - dir).abs() < 1e-12);
        }
    }
}

#[test]
fn commands_hold_the_push_then_ramp_down_linearly() {
    let spec = PushSpec {
        direction_rad: 0.0,
        offset_m: 0.0,
        duration_secs: 1.0,
        profile: CommandProfile::Turn { yaw_rate: 0.4 },
    };
    assert_eq!(commands(&spec, 0.2, 0.0, 0.05).len(), 20);
    let acts = commands(&spec, 0.2, 0.5, 0.05);
    assert_eq!(acts.len(), 30);
    assert!(acts[..20].iter().all(|a| a.vx == 0.2 && a.vtheta == 0.4));
    for w in acts[19..].windows(2) {
        assert!(w[1].vx < w[0].vx && w[1].vx > 0.0);
        // The same curvature all the way down.
        assert!((w[1].vtheta / w[1].vx - 2.0).abs() < 1e-12);
    }
    assert!((acts[29].vx - 0.2 / 11.0).abs() < 1e-12);
}

#[test]
fn exploration_learns_where_pushes_go() {
    let cfg = small_cfg();
    let ex = explore_toy(&cfg, 3, 0.0);
    assert_eq!(ex.pushes_tried, push_specs(&cfg).len());
    assert_eq!(ex.experiences.len(), 8);
    for e in &ex.experiences {
        assert_eq!(e.outcome.count(), cfg.replays as u64);
        // A deterministic world: every replay ends where the recording ended.
        let rec = e.sequence.final_object_in_stationary();
        let m = e.outcome.mean();
        assert!(
            (m.x - rec.x()).abs() < 1e-9 && (m.y - rec.y()).abs() < 1e-9,
            "{m} vs {rec:?}"
        );
        assert!(e.outcome.covariance().abs().max() < 1e-12);
        // The object moved along the push direction by roughly speed * duration - gap.
        let dir = e.sequence.start_robot_in_object().theta();
        let along = rec.x() * dir.cos() + rec.y() * dir.sin();
        let dur = e
            .sequence
            .samples()
            .iter()
            .filter(|s| s.action.vx > 0.0)
            .count() as f64
            * cfg.dt_secs;
        assert!(
            (along - (cfg.speed * dur - cfg.start_gap_m)).abs() < 0.02,
            "moved {along} in {dur} s"
        );
    }
}

#[test]
fn replays_capture_spread_and_are_deterministic_across_thread_counts() {
    let cfg = small_cfg();
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| explore_toy(&cfg, 11, 0.2))
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one, two, "results depend on the thread count");
    // Random slip gives a non-zero lateral spread.
    assert!(
        one.experiences
            .iter()
            .all(|e| e.outcome.covariance().abs().max() > 1e-8)
    );
    // Another seed, another result.
    let other = explore_toy(&cfg, 12, 0.2);
    assert_ne!(one.experiences[0].outcome, other.experiences[0].outcome);
    let _ = Se2::<exp_core::Global, exp_core::Object>::identity();
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(200))]

    /// A square bumper before a rectangular cart, from any direction and offset that hits
    /// it: the whole robot footprint stands exactly the gap away from the cart (the nearest
    /// points, not the centre line), facing along the push.
    #[test]
    fn a_wide_bumper_starts_a_gap_from_the_nearest_point(
        dir in -std::f64::consts::PI..std::f64::consts::PI,
        offset in -0.2f64..0.2,
        gap in 0.0f64..0.06,
    ) {
        use exp_core::parry2d::query::distance;
        let cart = Footprint::rectangle(0.9, 0.55).unwrap();
        let bumper = Footprint::rectangle(0.5, 0.5).unwrap();
        let spec = PushSpec {
            direction_rad: dir,
            offset_m: offset,
            duration_secs: 1.0,
            profile: CommandProfile::Straight,
        };
        let p = start_pose(&spec, &cart, &bumper, gap).unwrap();
        let d = distance(
            p.isometry(),
            bumper.shape().as_ref(),
            &exp_core::na::Isometry2::identity(),
            cart.shape().as_ref(),
        )
        .unwrap();
        proptest::prop_assert!((d - gap).abs() < 1e-6, "distance {d}, gap {gap}");
        proptest::prop_assert!((exp_core::wrap_angle(p.theta() - dir)).abs() < 1e-12);
        // On the line `offset` beside the centre, behind the object.
        let (s, c) = dir.sin_cos();
        proptest::prop_assert!((-s * p.x() + c * p.y() - offset).abs() < 1e-9);
        proptest::prop_assert!(c * p.x() + s * p.y() < 0.0);
    }
}
