//! The library file: lossless round trips, statistics, determinism, versions and bad files.

use std::path::Path;

use exp_core::na::{Matrix3, Vector3};
use exp_core::strategies::{pose_cloud, sequence};
use exp_core::{Experience, Footprint, Library, Provenance, Welford, wrap_angle};
use exp_store::format::{self, ExperienceRecord};
use exp_store::{Error, load_library, save_library};
use proptest::prelude::*;

use crate::common;

fn provenance() -> impl Strategy<Value = Provenance> {
    prop_oneof![
        (any::<u64>(), "[a-z-]{0,12}")
            .prop_map(|(seed, world)| Provenance::SelfExploration { seed, world }),
        ("\\PC{0,20}", any::<u64>(), any::<u64>()).prop_map(|(file, start_ns, end_ns)| {
            Provenance::Log {
                file,
                start_ns,
                end_ns,
            }
        }),
        "\\PC{0,30}".prop_map(|note| Provenance::Manual { note }),
    ]
}

fn welford() -> impl Strategy<Value = Welford> {
    prop_oneof![
        1 => Just(Welford::new()),
        // Observations equal up to rounding (deterministic replays from other start poses):
        // M2 is indefinite rounding noise (~1e-31), which exp-core's covariance check used to
        // reject on load although the library had been written without complaint.
        2 => (-10.0..10.0f64, -10.0..10.0f64, -3.2..3.2f64, proptest::collection::vec(-4i32..4, 2..30))
            .prop_map(|(x, y, t, ulps)| {
                let mut w = Welford::new();
                for (k, u) in ulps.iter().enumerate() {
                    let e = f64::from(*u) * f64::EPSILON;
                    let f = f64::from((*u + i32::from(k % 3 == 1)) % 3 - 1) * f64::EPSILON;
                    w.push_vector(&Vector3::new(x * (1.0 + e), y * (1.0 + f), wrap_angle(t) * (1.0 - e)));
                }
                w
            }),
        6 => (-3.0..3.0f64, -3.0..3.0f64, -3.2..3.2f64, 0.001..1.0f64)
            .prop_flat_map(|(x, y, t, s)| pose_cloud(Vector3::new(x, y, wrap_angle(t)), s, 1..12))
            .prop_map(|cloud| {
                let mut w = Welford::new();
                for p in &cloud {
                    w.push_vector(p);
                }
                w
            }),
    ]
}

fn footprint() -> impl Strategy<Value = Footprint> {
    prop_oneof![
        (0.05..2.0f64).prop_map(|r| Footprint::circle(r).unwrap()),
        (0.05..2.0f64, 0.05..2.0f64).prop_map(|(l, w)| Footprint::rectangle(l, w).unwrap()),
    ]
}

fn library() -> impl Strategy<Value = Library> {
    (
        "\\PC{0,16}",
        footprint(),
        footprint(),
        proptest::collection::vec((sequence(), welford(), provenance()), 0..12),
        any::<u32>(),
    )
        .prop_map(|(object, of, rf, exps, id0)| {
            let mut lib = Library::new(object, of, rf);
            for (i, (sequence, outcome, provenance)) in exps.into_iter().enumerate() {
                lib.experiences.push(Experience {
                    // Unique ids, not necessarily consecutive or small.
                    id: id0.wrapping_add(977 * i as u32),
                    sequence,
                    outcome,
                    provenance,
                });
            }
            lib
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// write -> read is lossless, bit for bit, and writing is deterministic.
    #[test]
    fn round_trip_is_lossless(lib in library()) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("lib.mcap");
        save_library(&path, &lib).unwrap();
        let back = load_library(&path).unwrap();
        prop_assert_eq!(&back, &lib);
        let again = format::encode_library(&path, &back).unwrap();
        prop_assert_eq!(std::fs::read(&path).unwrap(), again);
    }

    /// The statistics read back equal a fresh two-pass computation over the observations.
    #[test]
    fn persisted_stats_equal_two_pass(
        cloud in (-3.0..3.0f64, -3.0..3.0f64, prop_oneof![Just(std::f64::consts::PI), -3.2..3.2f64], 0.001..1.2f64)
            .prop_flat_map(|(x, y, t, s)| pose_cloud(Vector3::new(x, y, wrap_angle(t)), s, 1..40)),
    ) {
        let mut lib = common::library(1, 5, 3);
        let mut w = Welford::new();
        for p in &cloud {
            w.push_vector(p);
        }
        lib.experiences[0].outcome = w;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("lib.mcap");
        save_library(&path, &lib).unwrap();
        let got = load_library(&path).unwrap().experiences[0].outcome;
        let (mean, cov) = two_pass(&cloud);
        prop_assert_eq!(got.count(), cloud.len() as u64);
        let dm = got.mean() - mean;
        prop_assert!(dm.x.abs() < 1e-9 && dm.y.abs() < 1e-9 && wrap_angle(dm.z).abs() < 1e-9, "{dm}");
        prop_assert!((got.covariance() - cov).abs().max() < 1e-9 * (1.0 + cov.abs().max()));
    }
}

/// Unwrap angles next to the first sample (the cloud fits in a half circle), then the
/// textbook mean and unbiased covariance.
fn two_pass(xs: &[Vector3<f64>]) -> (Vector3<f64>, Matrix3<f64>) {
    let t0 = xs[0].z;
    let u: Vec<Vector3<f64>> = xs
        .iter()
        .map(|x| Vector3::new(x.x, x.y, t0 + wrap_angle(x.z - t0)))
        .collect();
    let n = xs.len() as f64;
    let mean = u.iter().sum::<Vector3<f64>>() / n;
    let mut cov = Matrix3::zeros();
    if xs.len() > 1 {
        for x in &u {
            let d = x - mean;
            cov += d * d.transpose();
        }
        cov /= n - 1.0;
    }
    (Vector3::new(mean.x, mean.y, wrap_angle(mean.z)), cov)
}

#[test]
fn same_library_same_bytes_and_a_summary_with_indexes() {
    let lib = common::library(300, 40, 1);
    let p = Path::new("x.mcap");
    let a = format::encode_library(p, &lib).unwrap();
    let b = format::encode_library(p, &lib.clone()).unwrap();
    assert_eq!(a, b);
    let summary = mcap::Summary::read(&a).unwrap().unwrap();
    assert!(!summary.chunk_indexes.is_empty());
    assert!(
        summary
            .chunk_indexes
            .iter()
            .all(|c| c.compression == "zstd")
    );
    let stats = summary.stats.unwrap();
    assert_eq!(stats.message_count, 300);
    assert_eq!(summary.metadata_indexes[0].name, "exp-library");
    let header = match mcap::read::LinearReader::new(&a).unwrap().next() {
        Some(Ok(mcap::records::Record::Header(h))) => h,
        other => panic!("{other:?}"),
    };
    assert_eq!(header.profile, "exp-library");
    let (_, info) = format::decode_library(p, &a).unwrap();
    assert_eq!(info.version, "1.0");
    assert!(info.frames.contains("object_from_robot"));
    assert!(info.units.contains("rad"));
}

// ---- rewriting files, for version and format tests ------------------------------------

fn decode_err(name: &str, bytes: &[u8]) -> Error {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    load_library(&path).unwrap_err()
}

fn bincode_cfg() -> impl bincode::config::Config {
    bincode::config::standard()
}

#[test]
fn versions_unknown_major_is_an_error_newer_minor_reads() {
    let lib = common::library(5, 8, 2);
    let bytes = format::encode_library(Path::new("v.mcap"), &lib).unwrap();
    // Copying without changes reads back the same library.
    let same = common::rewrite(&bytes, |_| {}, |r| r);
    assert_eq!(
        format::decode_library(Path::new("v.mcap"), &same)
            .unwrap()
            .0,
        lib
    );

    let v2 = common::rewrite(
        &bytes,
        |m| {
            m.insert("version".into(), "2.0".into());
        },
        |r| r,
    );
    let err = decode_err("v2.mcap", &v2);
    assert!(matches!(err, Error::UnsupportedVersion { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.contains("v2.mcap") && msg.contains("version 2.0") && msg.contains("1.x"),
        "{msg}"
    );

    // A newer minor version appends fields: this reader skips them.
    let v1_7 = common::rewrite(
        &bytes,
        |m| {
            m.insert("version".into(), "1.7".into());
        },
        |mut r| {
            r.extend_from_slice(&[1, 2, 3, 4]);
            r
        },
    );
    assert_eq!(
        format::decode_library(Path::new("v.mcap"), &v1_7)
            .unwrap()
            .0,
        lib
    );
    // ...but trailing bytes in a record of its own version are corruption.
    let extra = common::rewrite(
        &bytes,
        |_| {},
        |mut r| {
            r.push(0);
            r
        },
    );
    let msg = decode_err("extra.mcap", &extra).to_string();
    assert!(
        msg.contains("extra.mcap: experience record 0 does not decode"),
        "{msg}"
    );

    let garbage = common::rewrite(
        &bytes,
        |m| {
            m.insert("version".into(), "one".into());
        },
        |r| r,
    );
    let msg = decode_err("g.mcap", &garbage).to_string();
    assert!(msg.contains("`version` is not MAJOR.MINOR"), "{msg}");
}

#[test]
fn a_library_of_another_format_or_with_swapped_frames_is_rejected() {
    let lib = common::library(3, 4, 5);
    let bytes = format::encode_library(Path::new("l.mcap"), &lib).unwrap();
    let other = common::rewrite(
        &bytes,
        |m| {
            m.insert("format".into(), "someone-elses-library".into());
        },
        |r| r,
    );
    let err = decode_err("other.mcap", &other);
    assert!(matches!(err, Error::WrongFormat { .. }), "{err:?}");
    assert!(err.to_string().contains("\"someone-elses-library\""));

    let no_object = common::rewrite(
        &bytes,
        |m| {
            m.remove("object_footprint");
        },
        |r| r,
    );
    let msg = decode_err("nofp.mcap", &no_object).to_string();
    assert!(msg.contains("`object_footprint` is missing"), "{msg}");

    // A record that says its robot poses are robot_from_object.
    let swapped = common::rewrite(
        &bytes,
        |_| {},
        |r| {
            let (mut rec, _): (ExperienceRecord, usize) =
                bincode::serde::decode_from_slice(&r, bincode_cfg()).unwrap();
            rec.robot_frame = "robot_from_object".into();
            bincode::serde::encode_to_vec(&rec, bincode_cfg()).unwrap()
        },
    );
    let msg = exp_core::ErrorChain(&decode_err("swapped.mcap", &swapped)).to_string();
    assert!(
        msg.contains("swapped.mcap: experience record 0 (id 0) is invalid")
            && msg.contains("robot_from_object"),
        "{msg}"
    );

    // A record whose stored covariance disagrees with its M2.
    let cov = common::rewrite(
        &bytes,
        |_| {},
        |r| {
            let (mut rec, _): (ExperienceRecord, usize) =
                bincode::serde::decode_from_slice(&r, bincode_cfg()).unwrap();
            rec.covariance[0][0] += 1.0;
            bincode::serde::encode_to_vec(&rec, bincode_cfg()).unwrap()
        },
    );
    let msg = decode_err("cov.mcap", &cov).to_string();
    assert!(msg.contains("stored covariance disagrees"), "{msg}");
}

#[test]
fn bad_files_are_clear_errors_naming_the_file() {
    let lib = common::library(4, 6, 9);
    let bytes = format::encode_library(Path::new("lib.mcap"), &lib).unwrap();

    let msg = decode_err("empty.mcap", b"").to_string();
    assert!(
        msg.contains("empty.mcap: not an MCAP file (0 bytes"),
        "{msg}"
    );
    let msg = decode_err("text.mcap", b"{\"format\": \"json\"}").to_string();
    assert!(msg.contains("text.mcap: not an MCAP file"), "{msg}");

    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.mcap");
    let msg = load_library(&missing).unwrap_err().to_string();
    assert!(msg.contains("nope.mcap: cannot read"), "{msg}");

    // Truncated anywhere.
    for cut in 0..bytes.len() {
        let err = format::decode_library(Path::new("cut.mcap"), &bytes[..cut]).unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with("cut.mcap: "), "{msg}");
        if cut >= 8 {
            assert!(
                matches!(err, Error::Truncated { .. }),
                "cut at {cut}: {err:?}"
            );
        }
    }

    // Every single flipped byte is detected (CRCs cover the data and summary sections,
    // chunks have their own).
    for i in 0..bytes.len() {
        let mut b = bytes.clone();
        b[i] ^= 0x20;
        match format::decode_library(Path::new("flip.mcap"), &b) {
            Err(e) => assert!(e.to_string().starts_with("flip.mcap: "), "byte {i}: {e}"),
            Ok((got, _)) => panic!("flipped byte {i} went unnoticed (equal: {})", got == lib),
        }
    }

    // A ROS 2 bag is an MCAP of something else.
    let bag = dir.path().join("bag.mcap");
    let scenario = common::Scenario::new([0.0; 3], vec![], 1.0);
    common::write_ros2(
        &bag,
        &scenario,
        &common::LogSpec::default(),
        &exp_store::log::LogTopics::default(),
    );
    let err = load_library(&bag).unwrap_err();
    assert!(matches!(err, Error::NotALibrary { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.contains("bag.mcap: not an experience library (profile \"ros2\"")
            && msg.contains("/robot/pose (nav_msgs/msg/Odometry, cdr)"),
        "{msg}"
    );
}

#[test]
fn saving_an_invalid_library_is_refused_and_leaves_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lib.mcap");
    let lib = common::library(2, 3, 4);
    save_library(&path, &lib).unwrap();
    let mut bad = lib.clone();
    bad.experiences[1].id = bad.experiences[0].id;
    let err = save_library(&path, &bad).unwrap_err();
    let text = exp_core::ErrorChain(&err).to_string();
    assert!(text.contains("appears more than once"), "{text}");
    assert_eq!(load_library(&path).unwrap(), lib);
    let msg = save_library(&dir.path().join("no/such/dir/lib.mcap"), &lib)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("cannot create a temporary file"), "{msg}");
}
