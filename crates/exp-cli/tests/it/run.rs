//! `exp learn`, `exp run` and `exp bench eval` end to end, and their bad-input errors.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use assert_cmd::Command;
use predicates::prelude::*;

use crate::{assert_success, success_json};

fn exp() -> Command {
    Command::cargo_bin("exp").expect("the exp binary is built for the tests")
}

fn tmp() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("exp-cli-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// An open 10 m x 6 m room with one pillar, written once per test process.
fn room() -> PathBuf {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(|| {
        let p = tmp().join("room.toml");
        std::fs::write(
            &p,
            "name = \"room\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [10.0, 6.0]\n\n[[obstacles]]\nkind = \"circle\"\ncenter = [5.0, 4.8]\nradius = 0.4\n",
        )
        .expect("write map");
        p
    })
    .clone()
}

/// A small chair library learned by `exp learn` (8 directions, 4 replays), once per process.
fn chair_library() -> PathBuf {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(|| {
        let p = tmp().join("stool.mcap");
        let out = exp()
            .args([
                "learn",
                "--object",
                "chair",
                "--directions",
                "8",
                "--replays",
                "4",
                "--seed",
                "4",
                "--json",
                "--out",
            ])
            .arg(&p)
            .output()
            .expect("run exp learn");
        assert!(
            out.status.success(),
            "exp learn failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("learn prints JSON");
        assert_eq!(v["object"], "chair");
        assert!(v["experiences"].as_u64().unwrap_or(0) >= 16, "{v}");
        p
    })
    .clone()
}

/// `exp import` of a recorded chair run with the topics `exp run --record` writes.
fn import(log: &Path, out: &Path) -> Command {
    let mut c = exp();
    c.arg("import").arg(log);
    c.args([
        "--robot-topic",
        "/robot/pose",
        "--object-topic",
        "/object/pose",
        "--cmd-topic",
        "/cmd_vel",
    ]);
    c.args(["--object", "chair", "--json", "--out"]).arg(out);
    c
}

fn run_args(library: &Path, map: &Path, start: &str, goal: &str) -> Vec<String> {
    ["run", "--object", "chair", "--library"]
        .iter()
        .map(ToString::to_string)
        .chain([
            library.display().to_string(),
            "--map".into(),
            map.display().to_string(),
        ])
        .chain([
            "--start".into(),
            start.into(),
            "--goal".into(),
            goal.into(),
            "--seed".into(),
            "1".into(),
        ])
        .collect()
}

#[test]
fn learn_then_run_reaches_the_goal_safely_and_reports_json() {
    let lib = chair_library();
    let dir = tmp();
    let svg = dir.join("run.svg");
    let rec = dir.join("run.mcap");
    let out = exp()
        .args(run_args(&lib, &room(), "1.5,2,0", "7.5,2.5,0.3"))
        .args(["--json", "--svg"])
        .arg(&svg)
        .arg("--record")
        .arg(&rec)
        .output()
        .expect("run exp run");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("run prints JSON");
    for key in [
        "success",
        "replans",
        "pushes",
        "tracking_pushes",
        "guarded_pushes",
        "rejoins",
        "direct_arrivals",
        "guard_lookahead_s",
        "collisions",
        "final_error",
        "plan_time_ms_total",
        "failure",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert!(v["final_error"]["dist_m"].is_f64() && v["final_error"]["yaw_rad"].is_f64());
    assert_eq!(v["success"], true, "{v}");
    // Twice what is learned from the library's waits for rest: a chair rolls on for a
    // fraction of a second to a couple of seconds after the robot stops. (exp-behave's
    // tests hold the value to the learned coast exactly.)
    let lookahead = v["guard_lookahead_s"].as_f64().unwrap_or(-1.0);
    assert!(lookahead > 0.2 && lookahead < 6.0, "{v}");
    assert!(out.status.success());
    assert_eq!(v["collisions"], 0, "{v}");
    assert!(v["final_error"]["dist_m"].as_f64().unwrap_or(1.0) <= 0.2);
    assert!(v["pushes"].as_u64().unwrap_or(0) >= 1);
    let svg_text = std::fs::read_to_string(&svg).expect("svg written");
    assert!(svg_text.contains("executed object path"));
    assert!(svg.with_extension("png").exists());
    // The recording reads back through the importer: run -> log -> library.
    let imported = dir.join("from-run.mcap");
    import(&rec, &imported).assert().success();
    assert!(imported.exists());
}

/// A `--maps` directory `dir/name` holding the [`room`] map alone.
fn maps_dir(dir: &Path, name: &str) -> PathBuf {
    let maps = dir.join(name);
    std::fs::create_dir_all(&maps).expect("dir");
    std::fs::copy(room(), maps.join("room.toml")).expect("copy map");
    maps
}

/// A `--libraries` directory `dir/name` holding `library` as `<object>.mcap`.
fn libraries_dir(dir: &Path, name: &str, library: &Path, object: &str) -> PathBuf {
    let libs = dir.join(name);
    std::fs::create_dir_all(&libs).expect("dir");
    std::fs::copy(library, libs.join(format!("{object}.mcap"))).expect("copy lib");
    libs
}

#[test]
fn bad_inputs_get_one_clear_line_and_a_failure_code() {
    let lib = chair_library();
    let dir = tmp();
    let check = |args: Vec<String>, needle: &str| {
        let out = exp().args(&args).output().expect("run exp");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(
            err.contains(needle),
            "{args:?}: expected `{needle}` in: {err}"
        );
        assert!(
            !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
            "{err}"
        );
    };
    // Missing library file.
    check(
        run_args(&dir.join("nope.mcap"), &room(), "1.5,2,0", "7.5,2.5,0"),
        "nope.mcap",
    );
    // A library for another object.
    let mut other = run_args(&lib, &room(), "1.5,2,0", "7.5,2.5,0");
    other[2] = "stool".into();
    check(other, "library is for `chair`");
    // A map that does not parse.
    let bad_map = dir.join("bad.toml");
    std::fs::write(&bad_map, "name = \"bad\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [5.0, 5.0]\n[[obstacles]]\nkind = \"blob\"\n").expect("write");
    check(run_args(&lib, &bad_map, "1,1,0", "4,4,0"), "bad.toml");
    // Start in collision, goal outside the map.
    check(
        run_args(&lib, &room(), "5.0,4.8,0", "7.5,2.5,0"),
        "start pose",
    );
    check(run_args(&lib, &room(), "1.5,2,0", "20,2.5,0"), "goal pose");
    // NaN and malformed numbers.
    check(
        run_args(&lib, &room(), "1.5,nan,0", "7.5,2.5,0"),
        "y must be finite",
    );
    check(
        run_args(&lib, &room(), "1.5,2", "7.5,2.5,0"),
        "three comma-separated numbers",
    );
    // Unknown object.
    check(
        vec![
            "learn".into(),
            "--object".into(),
            "sofa".into(),
            "--out".into(),
            dir.join("x.mcap").display().to_string(),
        ],
        "sofa",
    );
    // A corrupt library.
    let corrupt = dir.join("corrupt.mcap");
    std::fs::write(&corrupt, b"\x89MCAP0\r\nthis is not a library").expect("write");
    check(
        run_args(&corrupt, &room(), "1.5,2,0", "7.5,2.5,0"),
        "corrupt.mcap",
    );
    // The benchmark: no trials, a name given twice, a library for another object (named).
    let maps = maps_dir(&dir, "bad-input-maps");
    let libs = libraries_dir(&dir, "bad-input-libs", &lib, "stool");
    let bench = |extra: &[&str]| {
        let mut args: Vec<String> = ["bench", "eval", "--maps"]
            .iter()
            .map(|s| (*s).to_owned())
            .collect();
        args.push(maps.display().to_string());
        args.push("--libraries".to_owned());
        args.push(libs.display().to_string());
        args.extend(extra.iter().map(|s| (*s).to_owned()));
        args
    };
    check(bench(&["--trials", "0"]), "--trials must be at least 1");
    check(
        bench(&["--objects", "chair,stool,chair", "--trials", "1"]),
        "--objects names `chair` twice",
    );
    check(
        bench(&["--objects", "chair", "--variants", "full,no-sigma,full"]),
        "--variants names `full` twice",
    );
    check(
        bench(&["--objects", "stool", "--trials", "1"]),
        "stool.mcap: the library is for `chair`, not for `stool`",
    );
    let out = exp()
        .args(bench(&["--objects", "sofa"]))
        .output()
        .expect("run exp");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.matches("unknown object").count(), 1, "{err}");
}

#[test]
fn every_command_has_help_with_an_example() {
    for cmd in [
        "learn", "run", "demo", "bench", "plan", "import", "inspect", "export", "sim", "map",
    ] {
        exp()
            .args([cmd, "--help"])
            .assert()
            .success()
            .stdout(predicate::str::contains("Usage"));
    }
    exp()
        .args(["run", "--help"])
        .assert()
        .stdout(predicate::str::contains("Example"));
    exp()
        .args(["learn", "--help"])
        .assert()
        .stdout(predicate::str::contains("Example"));
    exp()
        .args(["demo", "--help"])
        .assert()
        .stdout(predicate::str::contains("Example"));
    for sub in ["eval", "compare", "plot"] {
        exp()
            .args(["bench", sub, "--help"])
            .assert()
            .success()
            .stdout(predicate::str::contains("Example"));
    }
}

/// The CI smoke variant of the evaluation benchmark: one object, one map, a few trials.
#[test]
fn bench_eval_smoke_has_the_report_shape_and_no_collisions() {
    let lib = chair_library();
    let dir = tmp();
    let maps = maps_dir(&dir, "maps");
    let libs = libraries_dir(&dir, "libs", &lib, "chair");
    let out_dir = dir.join("bench");
    let out = exp()
        .args([
            "bench",
            "eval",
            "--objects",
            "chair",
            "--trials",
            "2",
            "--jobs",
            "2",
            "--json",
            "--variants",
            "full,no-sigma",
        ])
        .arg("--maps")
        .arg(&maps)
        .arg("--libraries")
        .arg(&libs)
        .arg("--out")
        .arg(&out_dir)
        .output()
        .expect("run exp bench eval");
    let v = success_json(&out);
    for key in [
        "trials",
        "success_rate",
        "mean_replans",
        "collisions",
        "plan_time_ms_p50",
        "plan_time_ms_p95",
        "by_object",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["trials"], 2);
    assert_eq!(v["collisions"], 0, "{v}");
    assert_eq!(v["results_format"], exp_lab::eval::RESULTS_FORMAT, "{v}");
    assert!(v["by_object"]["chair"]["success_rate"].is_f64());
    for f in [
        "results.json",
        "results.md",
        "success.png",
        "plan_time.png",
        "replans.png",
        "ablations.png",
        "ompl/chair_room.log",
    ] {
        assert!(out_dir.join(f).exists(), "{f} not written");
    }
    let log = std::fs::read_to_string(out_dir.join("ompl/chair_room.log")).expect("log");
    assert!(
        log.contains("2 planners")
            && log.contains("exp-rrt_full")
            && log.contains("runs per planner")
    );

    bench_compare_pairs_the_trials(&out_dir, &v);
    bench_plot_redraws_the_run(&out_dir, &dir.join("redrawn"));
    exp_run_replays_each_trial_of_its_variant(&out_dir, &libs.join("chair.mcap"), &maps);
}

/// `exp bench plot` draws from a run's results.json the very plots and results.md that
/// `bench eval` wrote; a file that is not a results.json is refused by name.
fn bench_plot_redraws_the_run(out_dir: &Path, redrawn: &Path) {
    let out = exp()
        .args(["bench", "plot"])
        .arg(out_dir.join("results.json"))
        .arg("--out")
        .arg(redrawn)
        .output()
        .expect("run exp bench plot");
    assert_success(&out);
    for f in [
        "results.md",
        "success.svg",
        "plan_time.svg",
        "replans.svg",
        "ablations.svg",
    ] {
        let read = |d: &Path| std::fs::read(d.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(
            read(redrawn) == read(out_dir),
            "{f} differs from bench eval's"
        );
        if let Some(stem) = f.strip_suffix(".svg") {
            assert!(
                redrawn.join(format!("{stem}.png")).exists(),
                "{stem}.png not written"
            );
        }
    }
    let out = exp()
        .args(["bench", "plot"])
        .arg(out_dir.join("results.md"))
        .output()
        .expect("run exp bench plot");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("is not an `exp bench eval` results.json"),
        "{err}"
    );
}

/// `exp run --variant V --start S --goal G --seed <world_seed>` replays a benchmark trial
/// of `V` exactly: the same pushes, re-plans, guarded pushes, contacts and outcome, for
/// each run of the smoke benchmark in `out_dir` (the full method and `no-sigma`). An
/// unknown variant gets one line that lists the names.
fn exp_run_replays_each_trial_of_its_variant(out_dir: &Path, lib: &Path, maps: &Path) {
    let results: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out_dir.join("results.json")).expect("results.json"),
    )
    .expect("JSON");
    let runs = results["runs"].as_array().expect("runs");
    let pose = |p: &serde_json::Value| {
        let v: Vec<String> = p
            .as_array()
            .expect("pose")
            .iter()
            .map(|x| format!("{:?}", x.as_f64().expect("number")))
            .collect();
        v.join(",")
    };
    let variants: std::collections::BTreeSet<&str> =
        runs.iter().filter_map(|r| r["variant"].as_str()).collect();
    assert_eq!(variants.len(), 2, "{variants:?}");
    for r in runs {
        let mut args = run_args(
            lib,
            &maps.join("room.toml"),
            &pose(&r["start"]),
            &pose(&r["goal"]),
        );
        // `run_args` ends with `--seed 1`: the trial's own seed instead.
        *args.last_mut().expect("seed") = r["world_seed"].to_string();
        let out = exp()
            .args(args)
            .args([
                "--variant",
                r["variant"].as_str().expect("variant"),
                "--json",
            ])
            .output()
            .expect("run exp run");
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        for key in [
            "success",
            "pushes",
            "replans",
            "guarded_pushes",
            "rejoins",
            "direct_arrivals",
            "collisions",
        ] {
            assert_eq!(v[key], r[key], "{key}: exp run {v} against the trial {r}");
        }
    }
    let out = exp()
        .args(run_args(
            lib,
            &maps.join("room.toml"),
            "1.5,2,0",
            "7.5,2.5,0.3",
        ))
        .args(["--variant", "no-such"])
        .output()
        .expect("run exp run");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("unknown variant `no-such`") && err.contains("replan-after-guard"),
        "{err}"
    );
}

/// `exp bench compare` on the smoke run `v` written to `out_dir`.
fn bench_compare_pairs_the_trials(out_dir: &std::path::Path, v: &serde_json::Value) {
    // `bench compare`: a run against itself changes nothing; two configurations of one
    // run pair every trial, and the runs won less those lost are the successes gained.
    let compare = |extra: &[&str]| {
        let out = exp()
            .args(["bench", "compare"])
            .arg(out_dir)
            .arg(out_dir.join("results.json"))
            .args(extra)
            .arg("--json")
            .output()
            .expect("run exp bench compare");
        success_json(&out)
    };
    let same = compare(&[]);
    assert_eq!(same["paired"], 2, "{same}");
    for key in ["won", "lost", "changed", "only_in_base", "only_in_new"] {
        assert_eq!(same[key], serde_json::json!([]), "{key}: {same}");
    }
    // Against itself, every plan takes as long as itself.
    let ratio = &same["plan_time_ratio"];
    assert_eq!(
        (&ratio["p10"], &ratio["p50"], &ratio["p90"]),
        (&1.0.into(), &1.0.into(), &1.0.into()),
        "{same}"
    );
    assert_eq!(ratio["runs"], 2, "{same}");
    let two = compare(&["--base-variant", "full", "--variant", "no-sigma"]);
    assert_eq!(two["paired"], 2, "{two}");
    let rate = |variant: &str| {
        v["by_variant"][variant]["success_rate"]
            .as_f64()
            .expect("rate")
    };
    let count = |key: &str| two[key].as_array().expect("array").len() as f64;
    let gained = (rate("no-sigma") - rate("full")) * 2.0;
    assert!(
        (count("won") - count("lost") - gained).abs() < 1e-9,
        "{two}"
    );
    assert_eq!(
        two["new"]["collisions"],
        v["by_variant"]["no-sigma"]["collisions"]
    );
    // Anything but a results.json is refused, by name.
    let out = exp()
        .args(["bench", "compare"])
        .arg(out_dir)
        .arg(out_dir.join("results.md"))
        .output()
        .expect("run exp bench compare");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("is not an `exp bench eval` results.json"),
        "{err}"
    );
    bench_compare_names_the_runs_that_turned(out_dir);
}

/// `exp bench compare` against a copy of the smoke run with the first full-method trial's
/// outcome turned and a contact added: that trial, and only it, is named.
fn bench_compare_names_the_runs_that_turned(out_dir: &std::path::Path) {
    let text = std::fs::read_to_string(out_dir.join("results.json")).expect("results");
    let mut results: serde_json::Value = serde_json::from_str(&text).expect("json");
    let runs = results["runs"].as_array_mut().expect("runs");
    let first = runs
        .iter_mut()
        .find(|r| r["variant"] == "full")
        .expect("a full run");
    let was = first["success"].as_bool().expect("success");
    first["success"] = (!was).into();
    first["collisions"] = 1.into();
    let key = serde_json::json!([{
        "object": first["object"], "map": first["map"], "trial": first["trial"]
    }]);
    let turned = out_dir.join("turned.json");
    std::fs::write(&turned, results.to_string()).expect("write");
    let run = |new: &std::path::Path, json: bool| {
        let mut cmd = exp();
        cmd.args(["bench", "compare"]).arg(out_dir).arg(new);
        if json {
            cmd.arg("--json");
        }
        cmd.output().expect("run exp bench compare")
    };
    let c = success_json(&run(&turned, true));
    let (gained, gone) = if was {
        ("lost", "won")
    } else {
        ("won", "lost")
    };
    assert_eq!(c[gained], key, "{c}");
    assert_eq!(c[gone], serde_json::json!([]), "{c}");
    assert_eq!(c["changed"], key, "{c}");
    assert_eq!(c["collided"], key, "{c}");
    let md = run(&turned, false);
    assert!(md.status.success());
    let md = String::from_utf8_lossy(&md.stdout);
    assert!(
        md.contains("2 trials paired") && md.contains("runs with contacts: 1 new"),
        "{md}"
    );
    // The same trial in another world is another problem: refused.
    let runs = results["runs"].as_array_mut().expect("runs");
    let first = runs
        .iter_mut()
        .find(|r| r["variant"] == "full")
        .expect("a full run");
    first["world_seed"] = (first["world_seed"].as_u64().expect("seed") ^ 1).into();
    std::fs::write(&turned, results.to_string()).expect("write");
    let out = run(&turned, false);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("is not the same problem"), "{err}");
}

/// The benchmark learns each object's library from the seed and the object's name, not its
/// place in `--objects`: the chair learned second in a run of two is the chair learned
/// alone, and another seed learns another chair.
#[test]
fn bench_eval_learns_each_library_by_name() {
    let dir = tmp().join("learn-by-name");
    let maps = maps_dir(&dir, "maps");
    let learn = |objects: &str, seed: &str, name: &str| {
        let libs = dir.join(name);
        let out = exp()
            .args(["bench", "eval", "--objects", objects, "--seed", seed])
            .args([
                "--trials",
                "1",
                "--replays",
                "1",
                "--variants",
                "full",
                "--json",
            ])
            .arg("--maps")
            .arg(&maps)
            .arg("--libraries")
            .arg(&libs)
            .arg("--out")
            .arg(dir.join(format!("{name}-out")))
            .output()
            .expect("run exp bench eval");
        success_json(&out);
        exp_store::load_library(&libs.join("chair.mcap")).expect("chair library saved")
    };
    let second = learn("stool,chair", "1", "two");
    let alone = learn("chair", "1", "alone");
    assert_eq!(second, alone);
    let other = learn("chair", "2", "other-seed");
    assert_ne!(other.experiences, alone.experiences);
}

/// `--learn` folds every executed push into the library and saves it: the total number of
/// observations grows by exactly the number of pushes, and nothing else changes.
#[test]
fn run_with_learn_updates_the_library_by_the_pushes_made() {
    let lib = tmp().join("learn-copy.mcap");
    std::fs::copy(chair_library(), &lib).expect("copy");
    let before = exp_store::load_library(&lib).expect("load");
    let out = exp()
        .args(run_args(&lib, &room(), "1.5,2,0", "7.5,2.5,0.3"))
        .args(["--json", "--learn"])
        .output()
        .expect("run");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let after = exp_store::load_library(&lib).expect("reload");
    let count =
        |l: &exp_core::Library| l.experiences.iter().map(|e| e.outcome.count()).sum::<u64>();
    assert_eq!(
        count(&after) - count(&before),
        v["pushes"].as_u64().expect("pushes")
    );
    assert_eq!(after.experiences.len(), before.experiences.len());
    for (a, b) in after.experiences.iter().zip(&before.experiences) {
        assert_eq!(a.sequence, b.sequence);
    }
}

/// `exp sim push` and `exp sim bench` print the JSON the simulator issue specifies, and a
/// recorded push imports as one experience.
#[test]
fn sim_push_and_bench_print_their_json() {
    let rec = tmp().join("push.mcap");
    let out = exp()
        .args([
            "sim",
            "push",
            "--object",
            "chair",
            "--dir-deg",
            "0",
            "--offset-m",
            "0.0",
            "--speed",
            "0.3",
            "--duration",
            "3",
            "--seed",
            "7",
            "--json",
            "--record",
        ])
        .arg(&rec)
        .output()
        .expect("run exp sim push");
    let v = success_json(&out);
    for key in [
        "object_start",
        "object_final",
        "robot_final",
        "collisions",
        "sim_secs",
        "wall_secs",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert_eq!(v["collisions"], 0);
    let moved =
        v["object_final"][0].as_f64().expect("x") - v["object_start"][0].as_f64().expect("x");
    assert!(
        (0.6..1.4).contains(&moved),
        "a 3 s push at 0.3 m/s moved the chair {moved} m"
    );
    let lib = tmp().join("push-lib.mcap");
    let out = import(&rec, &lib).output().expect("run exp import");
    assert_success(&out);
    assert_eq!(
        exp_store::load_library(&lib)
            .expect("library")
            .experiences
            .len(),
        1
    );

    let out = exp()
        .args(["sim", "bench", "--object", "chair", "--secs", "1", "--json"])
        .output()
        .expect("run exp sim bench");
    let v = success_json(&out);
    for key in [
        "dt_secs",
        "sim_secs",
        "wall_secs",
        "steps_per_sec",
        "real_time_factor",
    ] {
        assert!(v[key].as_f64().is_some_and(|x| x > 0.0), "{key} in {v}");
    }
}
