//! Writing a run as an MCAP log that Foxglove opens and `exp import` reads back.
//!
//! Topics (all JSON with their JSON Schemas):
//! - `/robot/pose`, `/object/pose` (`foxglove.PoseInFrame`) and `/cmd_vel` (`exp.Twist`):
//!   the three topics the importer reads, so run -> log -> library closes the loop;
//! - `/tf` (`foxglove.FrameTransform`): `world -> robot` and `world -> object`;
//! - `/scene` (`foxglove.SceneUpdate`): the obstacles in `world`, and the object's and the
//!   robot's footprints as line loops locked to their frames;
//! - `/plan` (`foxglove.SceneUpdate`): each plan's object path as a line strip, and its
//!   expected poses, published when the plan was made.

use std::path::Path;

use exp_behave::execute::Event;
use exp_core::{Footprint, Map, Obstacle};
use exp_rrt::Plan;
use exp_store::foxglove;
use exp_store::log::{FoxgloveLogWriter, LogTopics};
use serde_json::{Value, json};

use crate::error::Result;
use crate::run::RunOutcome;

fn ns(t_secs: f64) -> u64 {
    (t_secs.max(0.0) * 1e9).round() as u64
}

fn ts(t_ns: u64) -> Value {
    exp_store::log::timestamp_json(t_ns)
}

fn identity_pose() -> Value {
    json!({"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}})
}

fn pose_json(x: f64, y: f64, yaw: f64, z: f64) -> Value {
    let h = yaw / 2.0;
    json!({"position": {"x": x, "y": y, "z": z}, "orientation": {"x": 0.0, "y": 0.0, "z": h.sin(), "w": h.cos()}})
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Value {
    json!({"r": r, "g": g, "b": b, "a": a})
}

fn entity(t_ns: u64, frame: &str, id: &str, frame_locked: bool) -> serde_json::Map<String, Value> {
    let mut m = serde_json::Map::new();
    m.insert("timestamp".into(), ts(t_ns));
    m.insert("frame_id".into(), frame.into());
    m.insert("id".into(), id.into());
    m.insert("lifetime".into(), json!({"sec": 0, "nsec": 0}));
    m.insert("frame_locked".into(), frame_locked.into());
    for k in [
        "metadata",
        "arrows",
        "cubes",
        "spheres",
        "cylinders",
        "lines",
        "triangles",
        "texts",
    ] {
        m.insert(k.into(), json!([]));
    }
    m
}

fn line(kind: u8, points: &[[f64; 2]], z: f64, thickness: f64, c: &Value) -> Value {
    let pts: Vec<Value> = points
        .iter()
        .map(|p| json!({"x": p[0], "y": p[1], "z": z}))
        .collect();
    json!({"type": kind, "pose": identity_pose(), "thickness": thickness, "scale_invariant": false,
           "points": pts, "color": c.clone(), "colors": [], "indices": []})
}

fn obstacles_entity(map: &Map) -> Value {
    let mut e = entity(0, "world", "obstacles", false);
    let grey = color(0.55, 0.55, 0.55, 1.0);
    let mut cubes = Vec::new();
    let mut cylinders = Vec::new();
    let mut triangles = Vec::new();
    for o in &map.obstacles {
        match o {
            Obstacle::Box { center, size, yaw } => cubes.push(json!({
                "pose": pose_json(center[0], center[1], *yaw, 0.4),
                "size": {"x": size[0], "y": size[1], "z": 0.8}, "color": grey})),
            Obstacle::Circle { center, radius } => cylinders.push(json!({
                "pose": pose_json(center[0], center[1], 0.0, 0.4),
                "size": {"x": 2.0 * radius, "y": 2.0 * radius, "z": 0.8},
                "bottom_scale": 1.0, "top_scale": 1.0, "color": grey})),
            Obstacle::Polygon { .. } => {
                let mut pts = Vec::new();
                for (iso, shape) in o.shapes() {
                    if let Some(t) = shape.as_triangle() {
                        for v in [t.a, t.b, t.c] {
                            let p = iso.transform_point(&v);
                            pts.push(json!({"x": p.x, "y": p.y, "z": 0.01}));
                        }
                    } else if let Some(poly) = shape.as_convex_polygon() {
                        let v = poly.points();
                        for k in 1..v.len().saturating_sub(1) {
                            for q in [v[0], v[k], v[k + 1]] {
                                let p = iso.transform_point(&q);
                                pts.push(json!({"x": p.x, "y": p.y, "z": 0.01}));
                            }
                        }
                    }
                }
                triangles.push(json!({"pose": identity_pose(), "points": pts, "color": grey, "colors": [], "indices": []}));
            }
        }
    }
    let b = map.bounds;
    let bounds = [
        [b.min[0], b.min[1]],
        [b.max[0], b.min[1]],
        [b.max[0], b.max[1]],
        [b.min[0], b.max[1]],
    ];
    e.insert("cubes".into(), cubes.into());
    e.insert("cylinders".into(), cylinders.into());
    e.insert("triangles".into(), triangles.into());
    e.insert(
        "lines".into(),
        json!([line(1, &bounds, 0.0, 0.05, &color(0.2, 0.2, 0.2, 1.0))]),
    );
    Value::Object(e)
}

fn footprint_entity(fp: &Footprint, frame: &str, c: &Value) -> Value {
    let mut e = entity(0, frame, frame, true);
    let lines: Vec<Value> = fp
        .outlines()
        .iter()
        .map(|o| line(1, o, 0.02, 0.03, c))
        .collect();
    e.insert("lines".into(), lines.into());
    Value::Object(e)
}

fn plan_entity(t_ns: u64, index: usize, plan: &Plan) -> Value {
    let mut e = entity(t_ns, "world", "plan", false);
    let mut path: Vec<[f64; 2]> = Vec::new();
    for s in &plan.steps {
        path.extend(s.object_path.iter().map(|p| [p.x(), p.y()]));
    }
    let ends: Vec<Value> = plan
        .steps
        .iter()
        .map(|s| {
            let m = s.expected.mean();
            json!({"pose": pose_json(m.x(), m.y(), m.theta(), 0.05), "size": {"x": 0.12, "y": 0.12, "z": 0.1},
                   "color": color(0.1, 0.4, 0.9, 0.8)})
        })
        .collect();
    e.insert(
        "lines".into(),
        json!([line(0, &path, 0.03, 0.06, &color(0.88, 0.33, 0.61, 1.0))]),
    );
    e.insert("cubes".into(), ends.into());
    e.insert("metadata".into(), json!([{"key": "plan", "value": index.to_string()}, {"key": "pushes", "value": plan.steps.len().to_string()}]));
    Value::Object(e)
}

/// Writes `outcome` (with its map and footprints) to `path`, crash-safely.
pub fn write_run_mcap(
    path: &Path,
    map: &Map,
    object: &str,
    object_fp: &Footprint,
    robot_fp: &Footprint,
    outcome: &RunOutcome,
) -> Result<()> {
    let mut w = FoxgloveLogWriter::create(path, &LogTopics::default())?;
    w.object_info(object, object_fp, robot_fp)?;
    let tf = w.add_json_channel(
        "/tf",
        foxglove::FRAME_TRANSFORM_NAME,
        foxglove::FRAME_TRANSFORM,
    )?;
    let scene = w.add_json_channel(
        "/scene",
        foxglove::SCENE_UPDATE_NAME,
        foxglove::SCENE_UPDATE,
    )?;
    let plan_ch =
        w.add_json_channel("/plan", foxglove::SCENE_UPDATE_NAME, foxglove::SCENE_UPDATE)?;

    let t0 = outcome.ticks.first().map_or(0, |t| ns(t.time_secs));
    let entities = json!({"deletions": [], "entities": [
        obstacles_entity(map),
        footprint_entity(object_fp, "object", &color(0.11, 0.31, 0.54, 1.0)),
        footprint_entity(robot_fp, "robot", &color(0.3, 0.3, 0.3, 1.0)),
    ]});
    w.json_message(scene, t0, &entities)?;

    // Each plan is published when it was made.
    let plan_times = outcome.report.events.iter().filter_map(|ev| match ev {
        Event::Planned { time_secs, .. } => Some(ns(*time_secs)),
        _ => None,
    });
    for (k, (plan, t)) in outcome.report.plans.iter().zip(plan_times).enumerate() {
        w.json_message(
            plan_ch,
            t,
            &json!({"deletions": [], "entities": [plan_entity(t, k, plan)]}),
        )?;
    }

    for tick in &outcome.ticks {
        let t = ns(tick.time_secs);
        let robot = exp_core::Se2::<exp_core::Global, exp_core::Robot>::new_unchecked(
            tick.robot[0],
            tick.robot[1],
            tick.robot[2],
        );
        let object = exp_core::Se2::<exp_core::Global, exp_core::Object>::new_unchecked(
            tick.object[0],
            tick.object[1],
            tick.object[2],
        );
        w.robot_pose(t, &robot)?;
        w.object_pose(t, &object)?;
        w.command(
            t,
            &exp_core::Action {
                vx: tick.action[0],
                vy: tick.action[1],
                vtheta: tick.action[2],
            },
        )?;
        for (child, p) in [("robot", tick.robot), ("object", tick.object)] {
            let h = p[2] / 2.0;
            w.json_message(tf, t, &json!({"timestamp": ts(t), "parent_frame_id": "world", "child_frame_id": child,
                "translation": {"x": p[0], "y": p[1], "z": 0.0}, "rotation": {"x": 0.0, "y": 0.0, "z": h.sin(), "w": h.cos()}}))?;
        }
    }
    w.finish()?;
    Ok(())
}
