//! Files written by exp-store read cleanly in the official Python `mcap` reader:
//! `tools/check_mcap.py` scans every record with CRCs, reads the summary, does an indexed
//! read, compares counts, and decodes every message (CDR through `mcap_ros2`, JSON).
//!
//! The Python environment: `$EXP_MCAP_PYTHON` if set, else `target/mcap-venv/bin/python`
//! at the workspace root, which `.ci/run` creates with
//! `python3 -m venv target/mcap-venv && target/mcap-venv/bin/pip install mcap mcap-ros2-support`.
//! Without either, the test prints that it skipped (and fails under CI, where the venv must
//! exist).

use std::path::{Path, PathBuf};
use std::process::Command;

use exp_core::{Global, Object, Se2};
use exp_store::foxglove;
use exp_store::log::{FoxgloveLogWriter, LogTopics, pose_in_frame_json};
use serde_json::json;

use crate::common;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .unwrap()
        .to_path_buf()
}

fn python() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("EXP_MCAP_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let venv = workspace_root().join("target/mcap-venv/bin/python");
    if venv.exists() {
        return Some(venv);
    }
    let ci = std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "false");
    assert!(
        !ci,
        "CI is set but {} does not exist: .ci/run must create the venv",
        venv.display()
    );
    eprintln!(
        "SKIPPED python cross-check: no {} and no EXP_MCAP_PYTHON; create it with \
         `python3 -m venv target/mcap-venv && target/mcap-venv/bin/pip install mcap mcap-ros2-support`",
        venv.display()
    );
    None
}

/// Runs check_mcap.py on `path` and returns its JSON report.
fn check(py: &Path, path: &Path) -> serde_json::Value {
    let script = workspace_root().join("tools/check_mcap.py");
    let out = Command::new(py)
        .arg(&script)
        .arg(path)
        .args([
            "--decode",
            "--require-summary",
            "--require-chunk-indexes",
            "--json",
        ])
        .output()
        .unwrap();
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "check_mcap.py printed no JSON ({e}); stderr: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    assert!(
        out.status.success() && report["ok"] == true,
        "{}: {:#}",
        path.display(),
        report
    );
    report
}

fn count(report: &serde_json::Value, topic: &str) -> u64 {
    report["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["topic"] == topic)
        .unwrap_or_else(|| panic!("no {topic} in {report:#}"))["count_indexed"]
        .as_u64()
        .unwrap()
}

#[test]
fn official_python_reader_reads_libraries_and_logs() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();

    // A library big enough for several chunks.
    let lib_path = dir.path().join("lib.mcap");
    let lib = common::library(2500, 40, 4);
    exp_store::save_library(&lib_path, &lib).unwrap();
    let r = check(&py, &lib_path);
    assert_eq!(r["profile"], "exp-library");
    assert!(r["chunk_indexes"].as_u64().unwrap() > 1, "{r:#}");
    assert_eq!(r["chunks"]["zstd"], r["chunk_indexes"]);
    assert_eq!(r["metadata_indexes"], json!(["exp-library"]));
    assert_eq!(count(&r, "/experiences"), 2500);

    // A Foxglove log with a scene-update channel.
    let log_path = dir.path().join("run.mcap");
    let mut log = FoxgloveLogWriter::create(&log_path, &LogTopics::default()).unwrap();
    let scene = log
        .add_json_channel(
            "/scene",
            foxglove::SCENE_UPDATE_NAME,
            foxglove::SCENE_UPDATE,
        )
        .unwrap();
    let tf = log
        .add_json_channel(
            "/tf",
            foxglove::FRAME_TRANSFORM_NAME,
            foxglove::FRAME_TRANSFORM,
        )
        .unwrap();
    for k in 0..200u64 {
        let t = k * 20_000_000;
        let o = Se2::<Global, Object>::new(0.01 * k as f64, 0.0, 0.0).unwrap();
        log.object_pose(t, &o).unwrap();
        log.robot_pose(t, &(o * Se2::new(-0.6, 0.0, 0.0).unwrap()))
            .unwrap();
        log.command(t, &exp_core::Action::new(0.5, 0.0, 0.0).unwrap())
            .unwrap();
        let pose = pose_in_frame_json(t, "world", &o)["pose"].clone();
        log.json_message(
            scene,
            t,
            &json!({"deletions": [], "entities": [{
                "timestamp": exp_store::log::timestamp_json(t), "frame_id": "world",
                "id": "object", "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": false,
                "metadata": [], "arrows": [], "spheres": [], "cylinders": [], "triangles": [],
                "texts": [], "lines": [],
                "cubes": [{"pose": pose, "size": {"x": 0.8, "y": 0.5, "z": 0.4},
                           "color": {"r": 0.2, "g": 0.4, "b": 0.8, "a": 1.0}}],
            }]}),
        )
        .unwrap();
        log.json_message(
            tf,
            t,
            &json!({"timestamp": exp_store::log::timestamp_json(t), "parent_frame_id": "world",
                    "child_frame_id": "object", "translation": {"x": o.x(), "y": 0.0, "z": 0.0},
                    "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}),
        )
        .unwrap();
    }
    log.finish().unwrap();
    let r = check(&py, &log_path);
    for topic in ["/robot/pose", "/object/pose", "/cmd_vel", "/scene", "/tf"] {
        assert_eq!(count(&r, topic), 200, "{topic}");
    }

    // A rosbag2-style log from the tests' CDR encoder: mcap_ros2 decodes every message
    // with the schema texts, which checks the encoder (and so the decoder it mirrors).
    let bag = dir.path().join("bag.mcap");
    let scenario = common::Scenario::new(
        [0.0, 0.0, 0.0],
        vec![common::PushSpec {
            robot_in_object: [-0.6, 0.0, 0.0],
            v: 0.2,
            w: 0.1,
            secs: 1.0,
        }],
        1.0,
    );
    for spec in [
        common::LogSpec::default(),
        common::LogSpec {
            odometry_robot: false,
            covariance_object: true,
            stamped_command: true,
            ..common::LogSpec::default()
        },
    ] {
        common::write_ros2(&bag, &scenario, &spec, &LogTopics::default());
        let r = check(&py, &bag);
        assert_eq!(r["profile"], "ros2");
        assert!(count(&r, "/object/pose") > 250);
    }
}
