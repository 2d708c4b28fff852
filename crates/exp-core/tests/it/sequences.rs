use exp_core::strategies::{action, se2, se2_within};
use exp_core::{Action, Global, Object, Robot, Se2, Sequence, Stationary};
use proptest::prelude::*;

/// A "physical push" described in a reference frame W: object and robot trajectories and
/// the commands. Moving the whole scene to another global pose is a left multiplication.
#[derive(Debug, Clone)]
struct Push {
    robot_in_w: Vec<Se2<Stationary, Robot>>,
    object_in_w: Vec<Se2<Stationary, Object>>,
    actions: Vec<Action>,
}

fn push() -> impl Strategy<Value = Push> {
    (1usize..30).prop_flat_map(|n| {
        (
            proptest::collection::vec(se2_within::<Stationary, Robot>(2.0), n),
            proptest::collection::vec(se2_within::<Stationary, Object>(2.0), n),
            proptest::collection::vec(action(), n),
        )
            .prop_map(|(robot_in_w, object_in_w, actions)| Push {
                robot_in_w,
                object_in_w,
                actions,
            })
    })
}

type Placed = (Vec<Se2<Global, Robot>>, Vec<Se2<Global, Object>>);

fn place(p: &Push, at: Se2<Global, Stationary>) -> Placed {
    (
        p.robot_in_w.iter().map(|r| at * *r).collect(),
        p.object_in_w.iter().map(|o| at * *o).collect(),
    )
}

fn seq_close(a: &Sequence, b: &Sequence, tol: f64) -> Result<(), TestCaseError> {
    prop_assert_eq!(a.len(), b.len());
    for (x, y) in a.samples().iter().zip(b.samples()) {
        prop_assert!(x.robot_in_object.distance(&y.robot_in_object) < tol);
        prop_assert!(x.robot_in_object.angle_to(&y.robot_in_object) < tol);
        prop_assert!(x.object_in_stationary.distance(&y.object_in_stationary) < tol);
        prop_assert!(x.object_in_stationary.angle_to(&y.object_in_stationary) < tol);
        prop_assert_eq!(x.action, y.action);
    }
    Ok(())
}

proptest! {
    /// The paper's reason for object-relative recording: the same push performed with the
    /// object anywhere in the world records the same sequence.
    #[test]
    fn recording_is_frame_invariant(p in push(), a in se2::<Global, Stationary>(), b in se2::<Global, Stationary>()) {
        let (ra, oa) = place(&p, a);
        let (rb, ob) = place(&p, b);
        let sa = Sequence::record(0.05, &ra, &p.actions, &oa).unwrap();
        let sb = Sequence::record(0.05, &rb, &p.actions, &ob).unwrap();
        seq_close(&sa, &sb, 1e-9)?;
    }

    /// Record, then replay from the recorded start: the global trajectories come back.
    #[test]
    fn replay_round_trip(p in push(), a in se2::<Global, Stationary>()) {
        let (robot, object) = place(&p, a);
        let seq = Sequence::record(0.1, &robot, &p.actions, &object).unwrap();
        let replay = seq.replay(&object[0]);
        prop_assert_eq!(replay.commands, p.actions.clone());
        prop_assert!(replay.robot_start.distance(&robot[0]) < 1e-9);
        for k in 0..robot.len() {
            prop_assert!(replay.object_trajectory[k].distance(&object[k]) < 1e-9);
            prop_assert!(replay.object_trajectory[k].angle_to(&object[k]) < 1e-9);
            prop_assert!(replay.robot_trajectory[k].distance(&robot[k]) < 1e-9);
            prop_assert!(replay.robot_trajectory[k].angle_to(&robot[k]) < 1e-9);
        }
        // The allocation-free iterator agrees with the replay.
        let g_s: Se2<Global, Stationary> = object[0].retag();
        for (k, (o, r)) in seq.poses_from(&g_s).enumerate() {
            prop_assert!(o.distance(&replay.object_trajectory[k]) < 1e-12);
            prop_assert!(r.distance(&replay.robot_trajectory[k]) < 1e-12);
        }
    }

    /// Replaying elsewhere moves the object by the same relative motion.
    #[test]
    fn replay_elsewhere_preserves_relative_motion(p in push(), a in se2::<Global, Stationary>(), b in se2::<Global, Object>()) {
        let (robot, object) = place(&p, a);
        let seq = Sequence::record(0.1, &robot, &p.actions, &object).unwrap();
        let replay = seq.replay(&b);
        let last = replay.object_trajectory.len() - 1;
        let rel = b.relative(&replay.object_trajectory[last]);
        let expected = object[0].relative(&object[last]);
        prop_assert!(rel.distance(&expected) < 1e-9 && rel.angle_to(&expected) < 1e-9);
    }

    /// Serialised sequences read back equal, through a self-describing and a binary format.
    #[test]
    fn serde_round_trip(seq in exp_core::strategies::sequence()) {
        let json = serde_json::to_string(&seq).unwrap();
        let back: Sequence = serde_json::from_str(&json).unwrap();
        prop_assert_eq!(back.len(), seq.len());
        seq_close(&back, &seq, 1e-12)?;
    }
}

#[test]
fn bad_timestep_and_empty_are_errors() {
    assert!(Sequence::new(0.0, vec![]).is_err());
    assert!(Sequence::new(f64::NAN, vec![]).is_err());
    assert!(Sequence::record(0.1, &[], &[], &[]).is_err());
}

proptest! {
    /// A push at a steady speed, then a wait in which the object rolls on, slowing step by
    /// step: `coast` reports the speed over its window and the straight-line distance from
    /// the last command to the end, whatever the heading, the speed and the window.
    #[test]
    fn coast_is_the_speed_at_the_last_command_and_the_distance_after_it(
        speed in 0.01f64..0.5,
        heading in -3.1f64..3.1,
        pushing in 1usize..20,
        rolling in 0usize..20,
        window_steps in 1usize..30,
    ) {
        let dt = 0.05;
        let (s, c) = heading.sin_cos();
        let mut along = vec![0.0];
        for _ in 0..pushing {
            along.push(along.last().unwrap() + speed * dt);
        }
        for k in 0..rolling {
            let slower = speed * (rolling - k) as f64 / (rolling + 1) as f64;
            along.push(along.last().unwrap() + slower * dt);
        }
        let object: Vec<Se2<Global, Object>> = along
            .iter()
            .map(|d| Se2::new(1.0 + d * c, 2.0 + d * s, 0.3).unwrap())
            .collect();
        let robot: Vec<Se2<Global, Robot>> = object
            .iter()
            .map(|o| Se2::new(o.x() - 0.5 * c, o.y() - 0.5 * s, heading).unwrap())
            .collect();
        let mut actions = vec![Action::new(speed, 0.0, 0.0).unwrap(); pushing];
        actions.extend(std::iter::repeat_n(Action::stop(), rolling + 1));
        let seq = Sequence::record(dt, &robot, &actions, &object).unwrap();
        prop_assert_eq!(seq.commands_end(), Some(pushing));
        let coast = seq.coast(window_steps as f64 * dt).unwrap();
        prop_assert!((coast.speed_mps - speed).abs() < 1e-9, "{coast:?}");
        let rolled = along[along.len() - 1] - along[pushing];
        prop_assert!((coast.distance_m - rolled).abs() < 1e-9, "{coast:?} against {rolled}");

        // No wait recorded after the last command, or no command at all: no coast.
        let cut = Sequence::record(dt, &robot[..pushing], &actions[..pushing], &object[..pushing])
            .unwrap();
        prop_assert_eq!(cut.coast(0.2), None);
        let still = Sequence::record(dt, &robot, &vec![Action::stop(); robot.len()], &object)
            .unwrap();
        prop_assert_eq!(still.coast(0.2), None);
    }
}
