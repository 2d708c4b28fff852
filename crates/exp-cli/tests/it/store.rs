//! End to end: `exp import`, `exp inspect`, `exp export` on a log the test records.

// Helpers unwrap like the tests do (clippy.toml allows it only inside `#[test]` functions).
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use exp_core::{Action, Footprint, Global, Object, Robot, Se2};
use exp_store::log::{FoxgloveLogWriter, LogTopics};
use predicates::prelude::*;
use serde_json::Value;

/// A fresh directory under the system temp dir (removed when dropped).
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let p = std::env::temp_dir().join(format!("exp-cli-store-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }
    fn join(&self, f: &str) -> PathBuf {
        self.0.join(f)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Records `pushes` (robot offset in the object frame, forward speed, yaw rate, seconds),
/// each `repeats` times, with 1.5 s rests, at 50 Hz.
fn record(path: &Path, pushes: &[([f64; 3], f64, f64, f64)], repeats: usize) {
    let mut log = FoxgloveLogWriter::create(path, &LogTopics::default()).unwrap();
    log.object_info(
        "chair",
        &Footprint::rectangle(0.6, 0.6).unwrap(),
        &Footprint::circle(0.25).unwrap(),
    )
    .unwrap();
    let dt = 0.02;
    let mut t = 0.0;
    let mut object = Se2::<Global, Object>::new(1.0, 1.0, 0.3).unwrap();
    let emit =
        |log: &mut FoxgloveLogWriter, t: f64, o: &Se2<Global, Object>, rio: [f64; 3], a: Action| {
            let t_ns = (t * 1e9) as u64;
            let r: Se2<Global, Robot> = *o * Se2::from_array(rio).unwrap();
            log.object_pose(t_ns, o).unwrap();
            log.robot_pose(t_ns, &r).unwrap();
            log.command(t_ns, &a).unwrap();
        };
    for &(rio, v, w, secs) in pushes {
        for _ in 0..repeats {
            for _ in 0..75 {
                emit(&mut log, t, &object, rio, Action::stop());
                t += dt;
            }
            let steps = (secs / dt) as usize;
            // Robot rigidly behind the object: its command is the object's twist seen from it.
            let (vx_o, vy_o) = (v - w * rio[1], w * rio[0]);
            let (s, c) = rio[2].sin_cos();
            let a = Action::new(c * vx_o + s * vy_o, -s * vx_o + c * vy_o, w).unwrap();
            for _ in 0..steps {
                object = object * Se2::<Object, Object>::new(v * dt, 0.0, w * dt).unwrap();
                emit(&mut log, t, &object, rio, a);
                t += dt;
            }
        }
    }
    for _ in 0..75 {
        emit(&mut log, t, &object, [-1.0, 0.0, 0.0], Action::stop());
        t += dt;
    }
    log.finish().unwrap();
}

fn exp() -> Command {
    Command::cargo_bin("exp").unwrap()
}

fn json_of(out: &[u8]) -> Value {
    serde_json::from_slice(out).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(out)))
}

const PUSHES: [([f64; 3], f64, f64, f64); 2] = [
    ([-0.55, 0.0, 0.0], 0.25, 0.1, 2.0),
    ([-0.55, 0.2, -0.3], 0.2, -0.3, 1.5),
];

#[test]
#[allow(clippy::too_many_lines)] // one story: import, inspect, export, import again
fn import_inspect_export_round_trip() {
    let dir = TempDir::new("roundtrip");
    let log = dir.join("run.mcap");
    let lib = dir.join("chair.mcap");
    record(&log, &PUSHES, 3);

    let out = exp()
        .arg("import")
        .arg(&log)
        .arg("--out")
        .arg(&lib)
        .arg("--json")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let r = json_of(&out);
    assert_eq!(r["pushes_found"], 6, "{r:#}");
    assert_eq!(r["experiences_written"], 2, "{r:#}");
    assert_eq!(r["skipped"].as_array().unwrap().len(), 0);
    assert_eq!(r["library_experiences"], 2);

    let out = exp()
        .arg("inspect")
        .arg(&lib)
        .arg("--json")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let i = json_of(&out);
    assert_eq!(i["object"], "chair");
    assert_eq!(i["format"], "exp-library");
    assert_eq!(i["experience_count"], 2);
    assert_eq!(i["observation_count"], 6);
    assert_eq!(i["experiences"][0]["count"], 3);

    exp()
        .arg("inspect")
        .arg(&lib)
        .assert()
        .success()
        .stdout(predicate::str::contains("2 experiences, 6 observations"));

    let out = exp()
        .arg("export")
        .arg(&lib)
        .arg("--json")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let e = json_of(&out);
    // The contract keys.
    assert_eq!(e["format"], "exp-library");
    assert_eq!(e["version"], "1.0");
    assert_eq!(e["object"]["name"], "chair");
    assert_eq!(e["object"]["footprint"].as_array().unwrap().len(), 4);
    let x = &e["experiences"][0];
    assert_eq!(x["count"], 3);
    assert!(x["id"].is_u64());
    assert_eq!(x["final_mean"].as_array().unwrap().len(), 3);
    assert_eq!(x["final_cov"].as_array().unwrap().len(), 3);
    assert_eq!(x["final_cov"][2].as_array().unwrap().len(), 3);
    assert_eq!(x["dt_secs"], 0.1);
    let s = &x["samples"][0];
    for key in ["robot_in_object", "action", "object_in_stationary"] {
        assert_eq!(s[key].as_array().unwrap().len(), 3, "{key}");
    }
    // The final mean is where the recorded push ends (v = 0.25 m/s, w = 0.1 rad/s, 2 s).
    let th: f64 = 0.2;
    let truth = [0.5 * th.sin() / th, 0.5 * (1.0 - th.cos()) / th, th];
    for k in 0..3 {
        let got = x["final_mean"][k].as_f64().unwrap();
        assert!((got - truth[k]).abs() < 0.01, "{k}: {got} vs {}", truth[k]);
    }

    // Importing again adds to the library: same experiences, twice the counts.
    let out = exp()
        .arg("import")
        .arg(&log)
        .arg("--out")
        .arg(&lib)
        .arg("--json")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let r = json_of(&out);
    assert_eq!(r["library_extended"], true);
    assert_eq!(r["experiences_new"], 0);
    exp()
        .arg("inspect")
        .arg(&lib)
        .assert()
        .success()
        .stdout(predicate::str::contains("2 experiences, 12 observations"));

    // Exported to a file, too.
    let json_path = dir.join("chair.json");
    exp()
        .arg("export")
        .arg(&lib)
        .arg("--json")
        .arg("--out")
        .arg(&json_path)
        .assert()
        .success();
    let e2: Value = serde_json::from_slice(&std::fs::read(&json_path).unwrap()).unwrap();
    assert_eq!(e2["experiences"][0]["count"], 6);
}

#[test]
fn bad_topics_and_bad_files_are_clear_errors() {
    let dir = TempDir::new("errors");
    let log = dir.join("run.mcap");
    let lib = dir.join("lib.mcap");
    record(&log, &PUSHES[..1], 1);

    exp()
        .arg("import")
        .arg(&log)
        .args(["--object-topic", "/cart/pose", "--out"])
        .arg(&lib)
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("no topic \"/cart/pose\" for the object pose")
                .and(predicate::str::contains(
                    "/object/pose (foxglove.PoseInFrame, json)",
                ))
                .and(predicate::str::contains("/cmd_vel (exp.Twist, json)")),
        );
    assert!(!lib.exists());

    exp()
        .arg("import")
        .arg(&log)
        .args(["--cmd-topic", "/robot/pose", "--out"])
        .arg(&lib)
        .assert()
        .failure()
        .stderr(predicate::str::contains("cannot be the command"));

    exp()
        .arg("import")
        .arg(&log)
        .args(["--object-footprint", "rect:1", "--out"])
        .arg(&lib)
        .assert()
        .failure()
        .stderr(predicate::str::contains("LENGTH,WIDTH"));

    // A log is not a library.
    exp()
        .arg("inspect")
        .arg(&log)
        .assert()
        .failure()
        .stderr(predicate::str::contains(
            "run.mcap: not an experience library",
        ));
    // Nor is a text file; and a cut library says it is truncated.
    let text = dir.join("notes.mcap");
    std::fs::write(&text, "hello").unwrap();
    exp()
        .arg("export")
        .arg(&text)
        .arg("--json")
        .assert()
        .failure()
        .stderr(predicate::str::contains("notes.mcap: not an MCAP file"));
    exp()
        .arg("import")
        .arg(&log)
        .arg("--out")
        .arg(&lib)
        .assert()
        .success();
    let bytes = std::fs::read(&lib).unwrap();
    std::fs::write(&lib, &bytes[..bytes.len() - 10]).unwrap();
    exp()
        .arg("inspect")
        .arg(&lib)
        .assert()
        .failure()
        .stderr(predicate::str::contains("lib.mcap: truncated MCAP file"));
    // Adding to a damaged library is refused, and says how to start afresh.
    exp()
        .arg("import")
        .arg(&log)
        .arg("--out")
        .arg(&lib)
        .assert()
        .failure()
        .stderr(predicate::str::contains("--replace"));
    exp()
        .arg("import")
        .arg(&log)
        .arg("--out")
        .arg(&lib)
        .arg("--replace")
        .assert()
        .success();

    exp()
        .arg("export")
        .arg(&lib)
        .assert()
        .failure()
        .stderr(predicate::str::contains("--json"));
}
