//! Path following over the toy world.

use exp_behave::control::{DriveConfig, Followed, NoObserver, follow_path, follow_path_guarded};
use exp_core::{Global, Object, Robot, Se2, World as _};

use crate::toy::Toy;

/// A path straight through the object: unguarded, the robot shoves it along; guarded by
/// "the object moved more than 3 cm", it stops within a tick of the object moving.
#[test]
fn a_guarded_path_stops_as_soon_as_the_object_moves() {
    let object = Se2::<Global, Object>::new(1.2, 0.0, 0.0).unwrap();
    let robot = Se2::<Global, Robot>::new(0.0, 0.0, 0.0).unwrap();
    let path = [robot, Se2::new(2.5, 0.0, 0.0).unwrap()];
    let cfg = DriveConfig::default();

    let mut world = Toy::new(object, robot, 1, 0.0);
    assert!(follow_path(&mut world, &path, &cfg, &mut NoObserver).unwrap());
    assert!(world.observe().object.distance(&object) > 0.9);

    let mut world = Toy::new(object, robot, 1, 0.0);
    let guard = |o: &exp_core::Observation| o.object.distance(&object) > 0.03;
    let how = follow_path_guarded(&mut world, &path, &cfg, &mut NoObserver, guard).unwrap();
    assert_eq!(how, Followed::Stopped);
    let moved = world.observe().object.distance(&object);
    // One control tick at full speed moves it at most max_speed * dt beyond the bound.
    assert!(
        moved > 0.03 && moved <= 0.03 + cfg.max_speed * cfg.dt_secs + 1e-9,
        "{moved}"
    );

    // A guard that never fires changes nothing.
    let mut world = Toy::new(object, robot, 1, 0.0);
    let how = follow_path_guarded(&mut world, &path, &cfg, &mut NoObserver, |_| false).unwrap();
    assert_eq!(how, Followed::Reached);
}

proptest::proptest! {
    /// The speed limit with a slow zone: the zone's inside it, rising by the gain times
    /// the distance outside, never above the drive's own limit; without a zone, the
    /// drive's. The commands obey it.
    #[test]
    fn a_slow_zone_limits_the_speed_inside_it_and_ramps_up_outside(
        x in -3.0f64..3.0, y in -3.0f64..3.0, theta in -3.0f64..3.0,
        tx in -3.0f64..3.0, ty in -3.0f64..3.0,
        radius in 0.0f64..1.0, zone_speed in 0.0f64..0.5, gain in 0.1f64..5.0,
    ) {
        use exp_behave::control::{SlowZone, pose_command};
        let robot = Se2::<Global, Robot>::new(x, y, theta).unwrap();
        let target = Se2::<Global, Robot>::new(tx, ty, 0.0).unwrap();
        let free = DriveConfig { gain, ..DriveConfig::default() };
        proptest::prop_assert_eq!(free.speed_limit_at(&robot), free.max_speed);
        let zoned = DriveConfig {
            slow_zone: Some(SlowZone {
                center: [0.5, -0.5],
                radius_m: radius,
                max_speed: zone_speed,
            }),
            ..free
        };
        let outside = ((x - 0.5).hypot(y + 0.5) - radius).max(0.0);
        let expected = free.max_speed.min(zone_speed + gain * outside);
        let limit = zoned.speed_limit_at(&robot);
        proptest::prop_assert!((limit - expected).abs() < 1e-12, "{} against {}", limit, expected);
        if outside == 0.0 {
            proptest::prop_assert!(limit <= zone_speed + 1e-12);
        }
        let cmd = pose_command(&robot, &target, &zoned);
        proptest::prop_assert!(cmd.vx.hypot(cmd.vy) <= limit + 1e-12);
        // Halfway to the zone's centre, the limit is no higher.
        let (hx, hy) = (f64::midpoint(x, 0.5), f64::midpoint(y, -0.5));
        let nearer = Se2::<Global, Robot>::new(hx, hy, theta).unwrap();
        proptest::prop_assert!(zoned.speed_limit_at(&nearer) <= limit + 1e-12);
    }
}
