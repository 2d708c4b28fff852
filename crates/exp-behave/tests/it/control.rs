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
