//! `exp import`, `exp inspect`, `exp export`: experience libraries and recorded logs.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::Args;
use exp_core::{ConvexPart, Experience, Footprint, Library, Provenance};
use exp_store::log::LogTopics;
use exp_store::{FileInfo, ImportOptions};
use serde_json::{Value, json};

/// Convert a recorded log (ROS 2 bag or Foxglove JSON MCAP) into an experience library.
///
/// The topic types come from the log's schemas: ROS 2 `nav_msgs/msg/Odometry`,
/// `geometry_msgs/msg/PoseStamped` or `PoseWithCovarianceStamped` for the poses, `Twist` or
/// `TwistStamped` for the command; Foxglove `foxglove.PoseInFrame` and a JSON
/// `{linear, angular}` command. The log is cut into pushes (rest, moving, rest); repeats of
/// a push become one experience with one Welford count per repeat. An existing `--out`
/// library is extended (use `--replace` to start afresh); it is written crash-safely.
///
/// Example: `exp import run.mcap --object chair --out chair.mcap --json`
#[derive(Debug, Args)]
pub struct ImportArgs {
    /// The log (MCAP).
    log: PathBuf,
    /// Topic of the robot's pose.
    #[arg(long, default_value = "/robot/pose")]
    robot_topic: String,
    /// Topic of the pushed object's pose.
    #[arg(long, default_value = "/object/pose")]
    object_topic: String,
    /// Topic of the velocity command.
    #[arg(long, default_value = "/cmd_vel")]
    cmd_topic: String,
    /// The object's name (default: from the log's `exp-log` metadata, as `exp` records it).
    #[arg(long)]
    object: Option<String>,
    /// The object's footprint: `rect:LENGTH,WIDTH`, `circle:RADIUS` or
    /// `poly:x,y;x,y;...` (metres, counter-clockwise). Default: from the log or library.
    #[arg(long, value_parser = parse_footprint)]
    object_footprint: Option<Footprint>,
    /// The robot's footprint, as `--object-footprint`.
    #[arg(long, value_parser = parse_footprint)]
    robot_footprint: Option<Footprint>,
    /// The library to write (MCAP).
    #[arg(long)]
    out: PathBuf,
    /// Replace `--out` instead of adding to it.
    #[arg(long)]
    replace: bool,
    /// Timestep of the library's sequences, seconds.
    #[arg(long, default_value_t = 0.1)]
    dt: f64,
    /// Longest hole in a pose topic tolerated inside a push, seconds.
    #[arg(long, default_value_t = 0.3)]
    max_gap: f64,
    /// Keep repeated pushes as separate experiences.
    #[arg(long)]
    no_merge: bool,
    /// Print the import report as JSON.
    #[arg(long)]
    json: bool,
}

/// Summarise a library: experiences, their observation counts and outcome spread.
///
/// Example: `exp inspect chair.mcap --json`
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// The library (MCAP).
    library: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Export a library with every experience, full trajectories and statistics.
///
/// The JSON keys are a stable contract: `format`, `version`, `object {name, footprint}`,
/// `robot {footprint}`, `experiences [{id, count, final_mean, final_cov, dt_secs, samples
/// [{robot_in_object, action, object_in_stationary}], provenance}]`; poses are `[x, y, yaw]`
/// (metres, radians), actions `[vx, vy, vyaw]`, final_mean and object_in_stationary in the
/// push's stationary frame phi_S.
///
/// Example: `exp export chair.mcap --json > chair.json`
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The library (MCAP).
    library: PathBuf,
    /// Export as JSON (the only format so far; required so that others can be added).
    #[arg(long)]
    json: bool,
    /// Write to this file instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Parses `rect:L,W`, `circle:R` or `poly:x,y;x,y;...`.
fn parse_footprint(s: &str) -> Result<Footprint, String> {
    let (kind, rest) = s
        .split_once(':')
        .ok_or_else(|| format!("expected rect:L,W, circle:R or poly:x,y;x,y;..., got `{s}`"))?;
    let nums = |t: &str| -> Result<Vec<f64>, String> {
        t.split(',')
            .map(|v| {
                let v = v.trim();
                v.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("`{v}` is not a finite number"))
            })
            .collect()
    };
    let fp = match kind {
        "rect" => match nums(rest)?[..] {
            [l, w] => Footprint::rectangle(l, w),
            _ => return Err(format!("rect needs LENGTH,WIDTH, got `{rest}`")),
        },
        "circle" => match nums(rest)?[..] {
            [r] => Footprint::circle(r),
            _ => return Err(format!("circle needs RADIUS, got `{rest}`")),
        },
        "poly" => {
            let mut points = Vec::new();
            for p in rest.split(';') {
                match nums(p)?[..] {
                    [x, y] => points.push([x, y]),
                    _ => return Err(format!("poly vertex `{p}` is not x,y")),
                }
            }
            Footprint::polygon(points)
        }
        other => {
            return Err(format!(
                "unknown footprint kind `{other}` (rect, circle, poly)"
            ));
        }
    };
    fp.map_err(|e| e.to_string())
}

pub fn run_import(a: ImportArgs) -> anyhow::Result<()> {
    let mut opts = ImportOptions::new();
    opts.topics = LogTopics {
        robot: a.robot_topic,
        object: a.object_topic,
        command: a.cmd_topic,
    };
    opts.object = a.object;
    opts.object_footprint = a.object_footprint;
    opts.robot_footprint = a.robot_footprint;
    opts.dt_secs = a.dt;
    opts.max_gap_secs = a.max_gap;
    opts.merge_repeats = !a.no_merge;
    let base = if a.out.exists() && !a.replace {
        let lib = exp_store::load_library(&a.out).with_context(|| {
            format!(
                "cannot add to {} (use --replace to overwrite it)",
                a.out.display()
            )
        })?;
        Some(lib)
    } else {
        None
    };
    let extended = base.is_some();
    let imported = exp_store::import_log_into(&a.log, &opts, base)
        .with_context(|| format!("cannot import {}", a.log.display()))?;
    exp_store::save_library(&a.out, &imported.library)
        .with_context(|| format!("cannot save {}", a.out.display()))?;
    let r = &imported.report;
    if a.json {
        let mut v = serde_json::to_value(r)?;
        v["library"] = json!(a.out.display().to_string());
        v["library_extended"] = json!(extended);
        v["library_experiences"] = json!(imported.library.experiences.len());
        outln!("{v}");
    } else {
        outln!(
            "{}: {} pushes found, {} imported into {} experiences ({} new), {} skipped",
            a.log.display(),
            r.pushes_found,
            r.pushes.len(),
            r.experiences_written,
            r.experiences_new,
            r.skipped.len()
        );
        for s in &r.skipped {
            outln!(
                "  skipped {:.2}-{:.2} s: {}",
                s.start_secs,
                s.end_secs,
                s.reason
            );
        }
        for w in &r.warnings {
            outln!("  warning: {w}");
        }
        outln!(
            "wrote {} ({} experiences for {})",
            a.out.display(),
            imported.library.experiences.len(),
            imported.library.object
        );
    }
    Ok(())
}

fn load(path: &Path) -> anyhow::Result<(Library, FileInfo)> {
    exp_store::load_library_with_info(path).context("cannot read library")
}

fn provenance_text(p: &Provenance) -> String {
    match p {
        Provenance::SelfExploration { seed, world } => format!("explored in {world} (seed {seed})"),
        Provenance::Log {
            file,
            start_ns,
            end_ns,
        } => format!(
            "log {file} {:.2}-{:.2} s",
            *start_ns as f64 * 1e-9,
            *end_ns as f64 * 1e-9
        ),
        Provenance::Manual { note } => format!("manual: {note}"),
    }
}

fn matrix_rows(m: &exp_core::na::Matrix3<f64>) -> Value {
    json!([
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]]
    ])
}

/// Final-pose mean and covariance in phi_S (the recorded final pose with zero covariance
/// before the first observation).
fn final_stats(e: &Experience) -> (Value, Value) {
    let g = e.outcome_gaussian();
    let m = g.mean();
    (
        json!([m.x(), m.y(), m.theta()]),
        matrix_rows(g.covariance()),
    )
}

#[allow(clippy::needless_pass_by_value)] // every subcommand's `run` takes its args
#[allow(clippy::too_many_lines)] // one table printed; rustfmt puts `outln!` arguments on lines of their own
pub fn run_inspect(a: InspectArgs) -> anyhow::Result<()> {
    let (lib, info) = load(&a.library)?;
    let total: u64 = lib.experiences.iter().map(|e| e.outcome.count()).sum();
    let stds = |e: &Experience| {
        let g = e.outcome_gaussian();
        (g.position_std_max(), g.theta_std())
    };
    let max_pos_std = lib
        .experiences
        .iter()
        .map(|e| stds(e).0)
        .fold(0.0, f64::max);
    let max_theta_std = lib
        .experiences
        .iter()
        .map(|e| stds(e).1)
        .fold(0.0, f64::max);
    if a.json {
        let experiences: Vec<Value> = lib
            .experiences
            .iter()
            .map(|e| {
                let (mean, cov) = final_stats(e);
                let (sp, st) = stds(e);
                json!({
                    "id": e.id, "samples": e.sequence.len(), "dt_secs": e.sequence.dt_secs(),
                    "duration_secs": e.sequence.duration_secs(), "count": e.outcome.count(),
                    "final_mean": mean, "final_cov": cov,
                    "position_std_max_m": sp, "theta_std_rad": st,
                    "provenance": provenance_text(&e.provenance),
                })
            })
            .collect();
        let v = json!({
            "file": a.library.display().to_string(), "format": info.format,
            "version": info.version, "writer": info.writer, "size_bytes": info.size_bytes,
            "chunks": info.chunks, "compression": info.compressions,
            "object": lib.object,
            "object_footprint_radius_m": lib.object_footprint.bounding_radius(),
            "robot_footprint_radius_m": lib.robot_footprint.bounding_radius(),
            "experience_count": lib.experiences.len(), "observation_count": total,
            "with_covariance": lib.experiences.iter().filter(|e| e.outcome.count() >= 2).count(),
            "position_std_max_m": max_pos_std, "theta_std_max_rad": max_theta_std,
            "experiences": experiences,
        });
        outln!("{v}");
        return Ok(());
    }
    outln!(
        "{}: {} library {} ({} bytes, {} chunks, {}; written by {})",
        a.library.display(),
        info.format,
        info.version,
        info.size_bytes,
        info.chunks,
        info.compressions.join(", "),
        info.writer
    );
    outln!(
        "object {:?}: footprint radius {:.3} m; robot footprint radius {:.3} m",
        lib.object,
        lib.object_footprint.bounding_radius(),
        lib.robot_footprint.bounding_radius()
    );
    outln!(
        "{} experiences, {} observations, {} with a covariance; largest spread {:.3} m, {:.3} rad",
        lib.experiences.len(),
        total,
        lib.experiences
            .iter()
            .filter(|e| e.outcome.count() >= 2)
            .count(),
        max_pos_std,
        max_theta_std
    );
    outln!(
        "{:>6} {:>7} {:>7} {:>6}  {:>24}  {:>17}  provenance",
        "id",
        "samples",
        "secs",
        "count",
        "final mean x,y,yaw",
        "std m / rad"
    );
    for e in &lib.experiences {
        let g = e.outcome_gaussian();
        let m = g.mean();
        let (sp, st) = stds(e);
        outln!(
            "{:>6} {:>7} {:>7.2} {:>6}  {:>7.3},{:>7.3},{:>7.3}  {:>8.4} / {:>6.4}  {}",
            e.id,
            e.sequence.len(),
            e.sequence.duration_secs(),
            e.outcome.count(),
            m.x(),
            m.y(),
            m.theta(),
            sp,
            st,
            provenance_text(&e.provenance)
        );
    }
    Ok(())
}

/// A footprint as one outline `[[x, y], ..]`: the part itself when there is one, the
/// convex hull of all parts' outlines otherwise.
fn footprint_outline(f: &Footprint) -> Vec<[f64; 2]> {
    let outlines = f.outlines();
    if outlines.len() == 1 {
        return outlines.into_iter().next().unwrap_or_default();
    }
    let mut pts: Vec<[f64; 2]> = outlines.into_iter().flatten().collect();
    convex_hull(&mut pts)
}

/// Andrew's monotone chain, counter-clockwise.
fn convex_hull(pts: &mut [[f64; 2]]) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

fn footprint_json(f: &Footprint) -> Value {
    let parts: Vec<Value> = f
        .parts
        .iter()
        .map(|p| match p {
            ConvexPart::Circle { center, radius } => {
                json!({"kind": "circle", "center": center, "radius": radius})
            }
            ConvexPart::Polygon { points } => json!({"kind": "polygon", "points": points}),
        })
        .collect();
    json!({"footprint": footprint_outline(f), "footprint_parts": parts})
}

#[allow(clippy::needless_pass_by_value)] // every subcommand's `run` takes its args
pub fn run_export(a: ExportArgs) -> anyhow::Result<()> {
    anyhow::ensure!(a.json, "choose an export format: --json");
    let (lib, info) = load(&a.library)?;
    let experiences: Vec<Value> = lib
        .experiences
        .iter()
        .map(|e| {
            let (mean, cov) = final_stats(e);
            let samples: Vec<Value> = e
                .sequence
                .samples()
                .iter()
                .map(|s| {
                    json!({
                        "robot_in_object": s.robot_in_object.to_array(),
                        "action": s.action.to_array(),
                        "object_in_stationary": s.object_in_stationary.to_array(),
                    })
                })
                .collect();
            json!({
                "id": e.id, "count": e.outcome.count(), "final_mean": mean, "final_cov": cov,
                "dt_secs": e.sequence.dt_secs(), "samples": samples,
                "provenance": serde_json::to_value(&e.provenance).unwrap_or(Value::Null),
            })
        })
        .collect();
    let mut object = footprint_json(&lib.object_footprint);
    object["name"] = json!(lib.object);
    let v = json!({
        "format": info.format, "version": info.version,
        "units": info.units, "frames": info.frames,
        "object": object, "robot": footprint_json(&lib.robot_footprint),
        "experiences": experiences,
    });
    if let Some(path) = &a.out {
        let text = serde_json::to_vec(&v)?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
    } else {
        let mut out = std::io::BufWriter::new(std::io::stdout().lock());
        serde_json::to_writer(&mut out, &v)?;
        writeln!(out)?;
        out.flush()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn footprints_parse_and_bad_ones_are_named() {
        assert_eq!(
            parse_footprint("rect:0.8,0.5").unwrap(),
            Footprint::rectangle(0.8, 0.5).unwrap()
        );
        assert_eq!(
            parse_footprint("circle:0.25").unwrap(),
            Footprint::circle(0.25).unwrap()
        );
        assert!(parse_footprint("poly:0,0;1,0;0,1").is_ok());
        assert!(
            parse_footprint("rect:1")
                .unwrap_err()
                .contains("LENGTH,WIDTH")
        );
        assert!(parse_footprint("circle:nan").unwrap_err().contains("`nan`"));
        assert!(parse_footprint("blob:1").unwrap_err().contains("unknown"));
        assert!(parse_footprint("circle:-1").is_err());
    }

    #[test]
    fn hull_of_two_discs() {
        let f = Footprint {
            parts: vec![
                ConvexPart::Circle {
                    center: [-0.5, 0.0],
                    radius: 0.2,
                },
                ConvexPart::Circle {
                    center: [0.5, 0.0],
                    radius: 0.2,
                },
            ],
        };
        let hull = footprint_outline(&f);
        assert!(hull.len() >= 4);
        let max_x = hull.iter().map(|p| p[0]).fold(f64::MIN, f64::max);
        assert!((max_x - 0.7).abs() < 1e-9);
    }
}
