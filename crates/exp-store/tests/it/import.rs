//! `import_log` on logs written by the tests, in both layouts, with known ground truth and
//! the warts of real recordings.

use exp_core::{Footprint, wrap_angle};
use exp_store::log::LogTopics;
use exp_store::{Error, ImportOptions, import_log, import_log_into};

use crate::common::{LogSpec, PushSpec, Scenario, repeated_pushes, write_foxglove, write_ros2};

fn opts() -> ImportOptions {
    let mut o = ImportOptions::new();
    o.object = Some("tray-cart".into());
    o.object_footprint = Some(Footprint::rectangle(0.8, 0.5).unwrap());
    o.robot_footprint = Some(Footprint::circle(0.25).unwrap());
    o
}

fn distinct_pushes() -> Vec<PushSpec> {
    vec![
        PushSpec {
            robot_in_object: [-0.6, 0.0, 0.0],
            v: 0.25,
            w: 0.15,
            secs: 2.0,
        },
        PushSpec {
            robot_in_object: [-0.6, 0.15, -0.2],
            v: 0.2,
            w: -0.3,
            secs: 3.0,
        },
        PushSpec {
            robot_in_object: [-0.5, -0.2, 0.4],
            v: 0.3,
            w: 0.0,
            secs: 1.5,
        },
    ]
}

/// Largest error of imported final poses against the truth: (metres, radians).
fn final_errors(report: &exp_store::ImportReport, truth: &[[f64; 3]]) -> (f64, f64) {
    assert_eq!(report.pushes.len(), truth.len(), "{report:#?}");
    let mut worst = (0.0f64, 0.0f64);
    for (p, t) in report.pushes.iter().zip(truth) {
        let f = p.final_in_stationary;
        worst.0 = worst.0.max((f[0] - t[0]).hypot(f[1] - t[1]));
        worst.1 = worst.1.max(wrap_angle(f[2] - t[2]).abs());
    }
    worst
}

#[test]
fn ros2_log_with_warts_gives_the_true_final_poses() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bag.mcap");
    let pushes = distinct_pushes();
    let scenario = Scenario::new([1.0, 2.0, 2.5], pushes.clone(), 2.0);
    // Different rates, 20 % jitter, sign-flipped quaternions, noise, receive latency.
    let spec = LogSpec::default();
    write_ros2(&path, &scenario, &spec, &LogTopics::default());
    let imported = import_log(&path, &opts()).unwrap();
    let r = &imported.report;
    assert_eq!(r.pushes_found, 3, "{r:#?}");
    assert!(r.skipped.is_empty(), "{r:#?}");
    assert_eq!(r.experiences_written, 3);
    assert_eq!(imported.library.experiences.len(), 3);
    let truth: Vec<_> = pushes.iter().map(PushSpec::truth).collect();
    let (em, er) = final_errors(r, &truth);
    // Noise 2 mm / 0.004 rad per sample: the smoothed final pose is well inside it.
    assert!(em < 0.004 && er < 0.008, "errors {em} m, {er} rad");
    // The start pose of the robot relative to the object and the commands are recovered.
    for (e, p) in imported.library.experiences.iter().zip(&pushes) {
        let s = e.sequence.start_robot_in_object();
        assert!((s.x() - p.robot_in_object[0]).abs() < 0.01, "{s:?}");
        assert!((s.y() - p.robot_in_object[1]).abs() < 0.01, "{s:?}");
        let mid = e.sequence.samples()[e.sequence.len() / 2].action;
        assert!(mid.max_abs_diff(&p.command()) < 1e-9, "{mid:?}");
        assert_eq!(e.outcome.count(), 1);
        // Duration: the push plus a few samples of rest on each side (the smoothed speed
        // crosses the rest threshold a little before and after the true motion).
        let d = e.sequence.duration_secs();
        assert!(d >= p.secs - 0.1 && d < p.secs + 0.8, "{d} vs {}", p.secs);
    }
}

#[test]
fn ros2_alternative_types_import_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bag.mcap");
    let pushes = distinct_pushes();
    let scenario = Scenario::new([0.0, 0.0, -3.0], pushes.clone(), 2.0);
    let spec = LogSpec {
        odometry_robot: false,
        covariance_object: true,
        stamped_command: true,
        ..LogSpec::default()
    };
    let topics = LogTopics {
        robot: "/mocap/robot".into(),
        object: "/mocap/cart".into(),
        command: "/cmd_vel_stamped".into(),
    };
    write_ros2(&path, &scenario, &spec, &topics);
    let mut o = opts();
    o.topics = topics;
    let imported = import_log(&path, &o).unwrap();
    let truth: Vec<_> = pushes.iter().map(PushSpec::truth).collect();
    let (em, er) = final_errors(&imported.report, &truth);
    assert!(em < 0.004 && er < 0.008, "errors {em} m, {er} rad");
    let schemas: Vec<&str> = imported
        .report
        .topics
        .iter()
        .map(|t| t.schema.as_str())
        .collect();
    assert_eq!(
        schemas,
        [
            "geometry_msgs/msg/PoseStamped",
            "geometry_msgs/msg/PoseWithCovarianceStamped",
            "geometry_msgs/msg/TwistStamped"
        ]
    );
}

#[test]
fn foxglove_log_round_trips_through_import() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let pushes = distinct_pushes();
    let scenario = Scenario::new([-2.0, 1.0, 0.3], pushes.clone(), 1.5);
    let spec = LogSpec {
        robot_hz: 30.0,
        object_hz: 60.0,
        command_hz: 10.0,
        ..LogSpec::default()
    };
    write_foxglove(&path, &scenario, &spec, &LogTopics::default());
    // Object name and footprints come from the log's metadata.
    let imported = import_log(&path, &ImportOptions::new()).unwrap();
    assert_eq!(imported.library.object, "tray-cart");
    assert_eq!(
        imported.library.object_footprint,
        Footprint::rectangle(0.8, 0.5).unwrap()
    );
    let truth: Vec<_> = pushes.iter().map(PushSpec::truth).collect();
    let (em, er) = final_errors(&imported.report, &truth);
    assert!(em < 0.004 && er < 0.008, "errors {em} m, {er} rad");
    assert_eq!(imported.report.topics[0].schema, "foxglove.PoseInFrame");
}

#[test]
fn noiseless_log_is_recovered_almost_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("clean.mcap");
    let pushes = distinct_pushes();
    let scenario = Scenario::new([3.0, -1.0, 1.0], pushes.clone(), 2.0);
    let spec = LogSpec {
        noise_m: 0.0,
        noise_rad: 0.0,
        jitter: 0.0,
        ..LogSpec::default()
    };
    write_ros2(&path, &scenario, &spec, &LogTopics::default());
    let imported = import_log(&path, &opts()).unwrap();
    let truth: Vec<_> = pushes.iter().map(PushSpec::truth).collect();
    let (em, er) = final_errors(&imported.report, &truth);
    assert!(em < 1e-3 && er < 1e-3, "errors {em} m, {er} rad");
}

#[test]
fn repeated_pushes_merge_into_one_experience_per_sequence() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("repeats.mcap");
    let pushes = repeated_pushes(4, 11);
    let scenario = Scenario::new([0.0, 0.0, 0.0], pushes.clone(), 1.5);
    write_ros2(&path, &scenario, &LogSpec::default(), &LogTopics::default());
    let imported = import_log(&path, &opts()).unwrap();
    let r = &imported.report;
    assert_eq!(r.pushes_found, 12, "{r:#?}");
    assert_eq!(r.experiences_written, 3, "{r:#?}");
    let lib = &imported.library;
    assert_eq!(lib.experiences.len(), 3);
    for (k, e) in lib.experiences.iter().enumerate() {
        assert_eq!(e.outcome.count(), 4, "experience {k}: {r:#?}");
        // The Welford mean is the mean of the four true outcomes, within the noise.
        let group = &pushes[4 * k..4 * k + 4];
        let mean_x = group.iter().map(|p| p.truth()[0]).sum::<f64>() / 4.0;
        let mean_t = group.iter().map(|p| p.truth()[2]).sum::<f64>() / 4.0;
        assert!((e.outcome.mean().x - mean_x).abs() < 0.004, "{k}");
        assert!(wrap_angle(e.outcome.mean().z - mean_t).abs() < 0.008, "{k}");
        assert!(e.outcome.covariance()[(2, 2)] > 0.0);
    }
    // Without merging, every push is its own experience with one count.
    let mut o = opts();
    o.merge_repeats = false;
    let separate = import_log(&path, &o).unwrap();
    assert_eq!(separate.library.experiences.len(), 12);
    assert!(
        separate
            .library
            .experiences
            .iter()
            .all(|e| e.outcome.count() == 1)
    );
    // Importing the same log again into the merged library folds in four more each.
    let again = import_log_into(&path, &opts(), Some(imported.library.clone())).unwrap();
    assert_eq!(again.report.experiences_new, 0);
    assert!(
        again
            .library
            .experiences
            .iter()
            .all(|e| e.outcome.count() == 8)
    );
}

#[test]
fn a_gap_inside_a_push_drops_it_with_a_warning_that_says_when() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("gap.mcap");
    let pushes = distinct_pushes();
    let scenario = Scenario::new([0.0, 0.0, 0.0], pushes.clone(), 2.0);
    let (s, e) = scenario.push_window(1);
    let spec = LogSpec {
        // 0.8 s without object poses in the middle of the second push, and a harmless one
        // during the first rest.
        object_gaps: vec![(s.midpoint(e) - 0.4, s.midpoint(e) + 0.4), (0.5, 1.0)],
        ..LogSpec::default()
    };
    write_ros2(&path, &scenario, &spec, &LogTopics::default());
    let imported = import_log(&path, &opts()).unwrap();
    let r = &imported.report;
    assert_eq!(r.pushes_found, 3, "{r:#?}");
    assert_eq!(r.skipped.len(), 1, "{r:#?}");
    let reason = &r.skipped[0].reason;
    assert!(
        reason.contains("gap of 0.8") && reason.contains("/object/pose"),
        "{reason}"
    );
    let mid = s.midpoint(e);
    let from: f64 = reason
        .split("from ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap();
    assert!(
        (from - (mid - 0.4)).abs() < 0.05,
        "{reason} (gap from {})",
        mid - 0.4
    );
    assert_eq!(imported.library.experiences.len(), 2);
    let truth = [pushes[0].truth(), pushes[2].truth()];
    let (em, _) = final_errors(r, &truth);
    assert!(em < 0.004);
}

#[test]
fn motion_at_the_ends_of_the_log_is_skipped_with_reasons() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cut.mcap");
    let pushes = distinct_pushes();
    let scenario = Scenario::new([0.0, 0.0, 0.0], pushes, 2.0);
    let full = crate::common::sample(&scenario, &LogSpec::default());
    // Cut the log inside the first push and inside the last.
    let (s0, e0) = scenario.push_window(0);
    let (s2, e2) = scenario.push_window(2);
    let t0 = LogSpec::default().t0_ns;
    let lo = t0 + (s0.midpoint(e0) * 1e9) as u64;
    let hi = t0 + (s2.midpoint(e2) * 1e9) as u64;
    let kept: Vec<_> = full
        .into_iter()
        .filter(|m| {
            let t = match m {
                crate::common::Msg::Robot(t, ..)
                | crate::common::Msg::Object(t, ..)
                | crate::common::Msg::Command(t, _) => *t,
            };
            t >= lo && t <= hi
        })
        .collect();
    crate::common::write_ros2_msgs(
        &path,
        &kept,
        &LogSpec::default(),
        &LogTopics::default(),
        &[],
    );
    let r = import_log(&path, &opts()).unwrap().report;
    assert_eq!(r.pushes_found, 3, "{r:#?}");
    assert_eq!(r.pushes.len(), 1);
    let reasons: Vec<&str> = r.skipped.iter().map(|s| s.reason.as_str()).collect();
    assert!(
        reasons[0].contains("starts while the object moves"),
        "{reasons:?}"
    );
    assert!(
        reasons[1].contains("ends while the object moves"),
        "{reasons:?}"
    );
}

#[test]
fn wrong_topics_and_types_are_clear_errors_listing_the_topics() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bag.mcap");
    let scenario = Scenario::new([0.0, 0.0, 0.0], distinct_pushes(), 1.0);
    let msgs = crate::common::sample(&scenario, &LogSpec::default());
    crate::common::write_ros2_msgs(
        &path,
        &msgs,
        &LogSpec::default(),
        &LogTopics::default(),
        &[("/camera/pose", "geometry_msgs/msg/PoseStamped")],
    );
    let mut o = opts();
    o.topics.object = "/cart/pose".into();
    let err = import_log(&path, &o).unwrap_err();
    assert!(matches!(err, Error::TopicNotFound { .. }), "{err:?}");
    let msg = err.to_string();
    for want in [
        "bag.mcap",
        "no topic \"/cart/pose\" for the object pose",
        "/robot/pose (nav_msgs/msg/Odometry, cdr)",
        "/object/pose (geometry_msgs/msg/PoseStamped, cdr)",
        "/cmd_vel (geometry_msgs/msg/Twist, cdr)",
        "/camera/pose",
    ] {
        assert!(msg.contains(want), "missing {want:?} in: {msg}");
    }

    let mut o = opts();
    o.topics.command = "/object/pose".into();
    let err = import_log(&path, &o).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, Error::UnsupportedTopicType { .. }), "{err:?}");
    assert!(
        msg.contains("\"/object/pose\" has type \"geometry_msgs/msg/PoseStamped\"")
            && msg.contains("cannot be the command")
            && msg.contains("geometry_msgs/msg/Twist"),
        "{msg}"
    );

    let mut o = opts();
    o.topics.robot = "/cmd_vel".into();
    let msg = import_log(&path, &o).unwrap_err().to_string();
    assert!(msg.contains("cannot be the robot pose"), "{msg}");
}

#[test]
fn bad_logs_and_options_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let not_mcap = dir.path().join("notes.txt");
    std::fs::write(&not_mcap, "hello").unwrap();
    let msg = import_log(&not_mcap, &opts()).unwrap_err().to_string();
    assert!(msg.contains("notes.txt: not an MCAP file"), "{msg}");

    let missing = dir.path().join("missing.mcap");
    let msg = import_log(&missing, &opts()).unwrap_err().to_string();
    assert!(msg.contains("missing.mcap: cannot read"), "{msg}");

    let mut o = opts();
    o.dt_secs = 0.0;
    let msg = import_log(&not_mcap, &o).unwrap_err().to_string();
    assert!(msg.contains("dt_secs"), "{msg}");

    // A foxglove log without exp-log metadata needs the object named.
    let path = dir.path().join("anon.mcap");
    let scenario = Scenario::new([0.0, 0.0, 0.0], distinct_pushes(), 1.0);
    write_ros2(&path, &scenario, &LogSpec::default(), &LogTopics::default());
    let msg = import_log(&path, &ImportOptions::new())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("`object`") && msg.contains("--object"),
        "{msg}"
    );
}

#[test]
fn a_truncated_recording_imports_what_was_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("crash.mcap");
    let pushes = distinct_pushes();
    let scenario = Scenario::new([0.0, 0.0, 0.0], pushes, 2.0);
    write_ros2(&path, &scenario, &LogSpec::default(), &LogTopics::default());
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() * 3 / 4]).unwrap();
    match import_log(&path, &opts()) {
        Ok(imported) => {
            assert!(!imported.report.warnings.is_empty());
            assert!(imported.report.pushes.len() <= 3);
        }
        // A cut inside the only chunk leaves nothing readable; that must be an error that
        // names the file, not a panic.
        Err(e) => assert!(e.to_string().contains("crash.mcap"), "{e}"),
    }
}

#[test]
fn smoothing_reduces_injected_noise() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("noisy.mcap");
    let pushes = distinct_pushes();
    let scenario = Scenario::new([0.5, 0.5, 0.0], pushes.clone(), 2.0);
    let spec = LogSpec {
        noise_m: 0.004,
        noise_rad: 0.01,
        ..LogSpec::default()
    };
    write_ros2(&path, &scenario, &spec, &LogTopics::default());
    // RMS error of the object trajectories in phi_S against the truth at the same times.
    let rms = |smoothing: f64| {
        let mut o = opts();
        o.smoothing = smoothing;
        // Rest detection must not depend on smoothing here: loosen it for the raw run.
        o.rest_speed_mps = 0.08;
        o.rest_yaw_rate = 0.2;
        let imported = import_log(&path, &o).unwrap();
        let mut sum = 0.0;
        let mut n = 0;
        for (e, p) in imported.library.experiences.iter().zip(&pushes) {
            let (start, _) = (e.sequence.dt_secs(), 0);
            let _ = start;
            let k = e.sequence.len();
            // Compare the middle third, away from where the cut may differ.
            for i in k / 3..2 * k / 3 {
                let s = e.sequence.samples()[i].object_in_stationary;
                // Truth: along the same twist; find the nearest point of the true path.
                let best = (0..=200)
                    .map(|j| {
                        let t =
                            crate::common::twist_motion(p.v, p.w, p.secs * f64::from(j) / 200.0);
                        (s.x() - t[0]).hypot(s.y() - t[1])
                    })
                    .fold(f64::INFINITY, f64::min);
                sum += best * best;
                n += 1;
            }
        }
        (sum / f64::from(n)).sqrt()
    };
    let raw = rms(0.0);
    let smoothed = rms(ImportOptions::new().smoothing);
    assert!(smoothed < 0.7 * raw, "raw {raw}, smoothed {smoothed}");
}
