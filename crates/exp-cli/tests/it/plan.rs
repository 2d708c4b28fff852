//! `exp plan` end to end, with a synthetic library written to a temporary file.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use predicates::prelude::*;

use crate::{assert_success, success_json};

fn maps() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/maps")
}

/// Writes the synthetic chair library once per test process.
fn library() -> PathBuf {
    static PATH: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    PATH.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("exp-cli-plan-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("chair.mcap");
        let lib =
            exp_rrt::synthetic::kinematic_library(&exp_rrt::synthetic::KinematicSpec::default());
        exp_store::save_library(&path, &lib).unwrap();
        path
    })
    .clone()
}

/// A free start/goal pair at least 8 m apart on a shipped map, as `x,y,yaw` strings.
fn problem(map: &str) -> (String, String) {
    let m = exp_core::Map::load(maps().join(map)).unwrap();
    let lib = exp_rrt::synthetic::kinematic_library(&exp_rrt::synthetic::KinematicSpec::default());
    let spec = exp_rrt::problems::ProblemSpec {
        count: 1,
        seed: 2,
        ..Default::default()
    };
    let p = exp_rrt::problems::draw_problems(&m, &lib.object_footprint, &spec)[0];
    let f = |q: exp_core::Se2<exp_core::Global, exp_core::Object>| {
        let [x, y, t] = q.to_array();
        format!("{x},{y},{t}")
    };
    (f(p.start), f(p.goal))
}

fn exp() -> Command {
    Command::cargo_bin("exp").unwrap()
}

/// `exp plan --library <the synthetic library> --map <map>`, for the remaining arguments.
fn plan_on(map: impl AsRef<std::ffi::OsStr>) -> Command {
    let mut cmd = exp();
    cmd.args(["plan", "--library"])
        .arg(library())
        .arg("--map")
        .arg(map);
    cmd
}

#[test]
fn plans_on_a_shipped_map_as_json() {
    let (start, goal) = problem("hall.toml");
    let args = ["--start", &start, "--goal", &goal, "--seed", "3", "--json"];
    let out = plan_on(maps().join("hall.toml"))
        .args(args)
        .output()
        .unwrap();
    let v = success_json(&out);
    assert_eq!(v["found"], true);
    assert!(v["nodes"].as_u64().unwrap() >= 2);
    assert!(v["plan_time_ms"].as_f64().unwrap() >= v["search_time_ms"].as_f64().unwrap());
    assert!(v["collision_checks"].as_u64().unwrap() >= 1);
    let steps = v["steps"].as_array().unwrap();
    assert!(!steps.is_empty());
    let first: Vec<f64> = start.split(',').map(|v| v.parse().unwrap()).collect();
    let got: Vec<f64> = serde_json::from_value(steps[0]["object_start"].clone()).unwrap();
    assert!(
        got.iter().zip(&first).all(|(a, b)| (a - b).abs() < 1e-9),
        "{got:?} vs {first:?}"
    );
    for s in steps {
        assert!(s["experience"].is_u64());
        assert_eq!(s["object_end"].as_array().unwrap().len(), 3);
    }
    let end: Vec<f64> =
        serde_json::from_value(steps.last().unwrap()["object_end"].clone()).unwrap();
    let g: Vec<f64> = goal.split(',').map(|v| v.parse().unwrap()).collect();
    assert!((end[0] - g[0]).hypot(end[1] - g[1]) <= 0.2);
    // Same seed, same plan.
    let again = plan_on(maps().join("hall.toml"))
        .args(args)
        .output()
        .unwrap();
    let w: serde_json::Value = serde_json::from_slice(&again.stdout).unwrap();
    assert_eq!(v["steps"], w["steps"]);
}

#[test]
fn start_or_goal_in_collision_or_outside_is_a_clear_error() {
    let office = maps().join("office.toml");
    // (3.2, 3.0) is a desk in the office map; (20, 5) is outside it.
    for (start, goal, words) in [
        ("3.2,3.0,0", "12,12,0", "object start"),
        ("1.5,6.5,0", "20,5,0", "outside the map bounds"),
        ("1.5,6.5,0", "3.2,3.0,0", "object goal"),
    ] {
        plan_on(&office)
            .args(["--start", start, "--goal", goal, "--json"])
            .assert()
            .failure()
            .stdout(predicate::str::is_empty())
            .stderr(predicate::str::contains(words));
    }
}

#[test]
fn an_unreachable_goal_reports_not_found() {
    // A tiny node budget: the search stops at the limit and says so.
    let (start, goal) = problem("maze.toml");
    let out = plan_on(maps().join("maze.toml"))
        .args([
            "--start",
            &start,
            "--goal",
            &goal,
            "--max-nodes",
            "5",
            "--json",
        ])
        .output()
        .unwrap();
    let v = success_json(&out);
    assert_eq!(v["found"], false);
    assert_eq!(v["nodes"], 5);
    assert!(v["failure"].as_str().unwrap().contains("limit"));
}

#[test]
fn bad_pose_syntax_and_missing_files_are_named() {
    exp()
        .args(["plan", "--library", "nope.mcap", "--map"])
        .arg(maps().join("hall.toml"))
        .args(["--start", "1,2", "--goal", "3,4,0"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("three"));
    exp()
        .args(["plan", "--library", "/nonexistent/lib.mcap", "--map"])
        .arg(maps().join("hall.toml"))
        .args(["--start", "1,2,0", "--goal", "3,4,0"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("/nonexistent/lib.mcap"));
}

#[test]
fn svg_draws_the_plan_and_the_search_tree() {
    let (start, goal) = problem("office.toml");
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("plan.svg");
    let out = plan_on(maps().join("office.toml"))
        .args(["--start", &start, "--goal", &goal, "--seed", "1", "--svg"])
        .arg(&svg)
        .output()
        .unwrap();
    assert_success(&out);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("picture: "), "{stdout}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"));
    for label in [
        "search tree",
        "planned object path",
        "2-sigma outcome ellipse",
        "robot transit",
        "goal (0.2 m circle)",
    ] {
        assert!(text.contains(label), "no {label:?} in the picture");
    }
    // One outcome ellipse per push at least: the plan's steps are drawn.
    let pushes = stdout
        .split_whitespace()
        .nth(1)
        .and_then(|n| n.parse::<usize>().ok())
        .unwrap();
    assert!(
        text.matches("<ellipse").count() >= pushes,
        "{pushes} pushes"
    );
    let png = std::fs::read(svg.with_extension("png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // A .png path would have the PNG overwrite the SVG: refused before planning.
    plan_on(maps().join("office.toml"))
        .args(["--start", &start, "--goal", &goal, "--svg"])
        .arg(dir.path().join("plan.png"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("ends in .png"));
}
