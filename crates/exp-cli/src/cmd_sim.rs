//! `exp sim push` and `exp sim bench`: run the caster-dynamics simulator directly.

use std::path::PathBuf;

use anyhow::Context as _;
use clap::{Args, Subcommand};
use exp_core::{Global, Map, Object, Se2, World as _};
use exp_sim::bench::run_bench;
use exp_sim::{ObjectSpec, PushSample, PushSpec, SimConfig, SimWorld, run_push};
use exp_store::log::{FoxgloveLogWriter, LogTopics};

use crate::args::parse_pose;

/// The simulator: single pushes and its speed benchmark.
#[derive(Debug, Args)]
pub struct SimArgs {
    #[command(subcommand)]
    command: SimCommand,
}

#[derive(Debug, Subcommand)]
enum SimCommand {
    /// Push an object once: the robot starts just off its footprint on the side the push
    /// comes from, drives through it for the duration, then the run goes on until it rests.
    ///
    /// Example: `exp sim push --object chair --dir-deg 0 --offset-m 0.0 --speed 0.3
    /// --duration 3 --seed 7 --json`
    Push(PushArgs),
    /// Time the simulator: the object pushed by the robot (in contact) through a map with 30
    /// obstacles at the 1 ms dynamics step, on one thread.
    ///
    /// Example: `exp sim bench --object chair --json`
    Bench(BenchArgs),
}

#[derive(Debug, Args)]
struct PushArgs {
    /// Built-in object (chair, tray-cart, shopping-cart, stool) or a path to an object file.
    #[arg(long, default_value = "chair")]
    object: String,
    /// Push direction in the object's frame, degrees (0: towards the object's +x).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    dir_deg: f64,
    /// Sideways offset of the push line from the object's origin, metres (+: left).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    offset_m: f64,
    /// Robot speed, m/s.
    #[arg(long, default_value_t = 0.3)]
    speed: f64,
    /// How long the robot drives, seconds.
    #[arg(long, default_value_t = 3.0)]
    duration: f64,
    /// Seed for caster angles, friction variation and noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The object's start pose `x,y,yaw` (metres, radians), global frame.
    #[arg(long, value_parser = parse_pose::<Global, Object>, allow_hyphen_values = true)]
    at: Option<Se2<Global, Object>>,
    /// A map file (bounds and obstacles); none: an empty unbounded floor.
    #[arg(long)]
    map: Option<PathBuf>,
    /// Standard deviation of the noise on observed (and recorded) positions, metres.
    #[arg(long, default_value_t = 0.0)]
    noise_m: f64,
    /// Standard deviation of the noise on observed (and recorded) yaw, radians.
    #[arg(long, default_value_t = 0.0)]
    noise_rad: f64,
    /// Longest wait for the object to rest after the robot stops, seconds.
    #[arg(long, default_value_t = 30.0)]
    settle_cap: f64,
    /// Write the run as an MCAP log (robot pose, object pose, command), as `exp import` reads.
    #[arg(long)]
    record: Option<PathBuf>,
    /// How often the run is observed and recorded, seconds.
    #[arg(long, default_value_t = 0.02)]
    sample_secs: f64,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
struct BenchArgs {
    /// Built-in object or object file.
    #[arg(long, default_value = "chair")]
    object: String,
    /// Simulated seconds to time.
    #[arg(long, default_value_t = 20.0)]
    secs: f64,
    /// Seed (caster angles, friction variation).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(args: SimArgs) -> anyhow::Result<()> {
    match args.command {
        SimCommand::Push(a) => push(&a),
        SimCommand::Bench(a) => bench(&a),
    }
}

#[allow(clippy::too_many_lines)] // argument plumbing, the run, the log and the report in order
fn push(a: &PushArgs) -> anyhow::Result<()> {
    let spec = ObjectSpec::resolve(&a.object)?;
    let map = a
        .map
        .as_ref()
        .map(|p| Map::load(p).context("cannot load the map"))
        .transpose()?;
    let mut cfg = SimConfig::default();
    cfg.observation_noise.position_std_m = a.noise_m;
    cfg.observation_noise.yaw_std_rad = a.noise_rad;
    let mut world = SimWorld::new(&spec, map.as_ref(), cfg, a.seed)?;
    world.set_object_pose(&a.at.unwrap_or_else(Se2::identity))?;
    let push = PushSpec {
        dir_rad: a.dir_deg.to_radians(),
        offset_m: a.offset_m,
        speed_mps: a.speed,
        duration_secs: a.duration,
        sample_secs: a.sample_secs,
        settle_cap_secs: a.settle_cap,
        ..PushSpec::default()
    };
    let mut samples: Vec<PushSample> = Vec::new();
    if a.record.is_some() {
        // A log needs the object at rest before the push (the importer segments pushes by
        // rest): record half a second of standing still with the robot at its start pose.
        let start = exp_sim::push::start_pose(&world, &world.object_pose(), &push)?;
        world.set_robot_pose(&start)?;
        for _ in 0..25 {
            let o = world.observe();
            samples.push(PushSample {
                time_secs: o.time_secs,
                robot: o.robot,
                object: o.object,
                command: exp_core::Action::stop(),
            });
            world.advance(a.sample_secs)?;
        }
    }
    let out = run_push(&mut world, &push, |s| {
        if a.record.is_some() {
            samples.push(*s);
        }
    })
    .context("the push failed")?;
    if let Some(path) = &a.record {
        // ...and half a second at rest after it.
        for _ in 0..25 {
            world.advance(a.sample_secs)?;
            let o = world.observe();
            samples.push(PushSample {
                time_secs: o.time_secs,
                robot: o.robot,
                object: o.object,
                command: exp_core::Action::stop(),
            });
        }
        record(path, &spec, &world, &samples)
            .with_context(|| format!("cannot write the log {}", path.display()))?;
    }
    let events: Vec<serde_json::Value> = out
        .collisions
        .iter()
        .map(|e| {
            serde_json::json!({
                "time_secs": e.time_secs,
                "body": format!("{:?}", e.body).to_lowercase(),
                "obstacle": match e.obstacle {
                    exp_sim::ObstacleRef::Obstacle(i) => serde_json::json!(i),
                    exp_sim::ObstacleRef::Bounds => serde_json::json!("bounds"),
                },
                "point": e.point,
            })
        })
        .collect();
    if a.json {
        let v = serde_json::json!({
            "object": spec.name,
            "seed": a.seed,
            "object_start": out.object_start.to_array(),
            "object_final": out.object_final.to_array(),
            "robot_start": out.robot_start.to_array(),
            "robot_final": out.robot_final.to_array(),
            "collisions": out.collisions.len(),
            "collision_events": events,
            "settled": out.settled,
            "sim_secs": out.sim_secs,
            "wall_secs": out.wall_secs,
            "record": a.record.as_ref().map(|p| p.display().to_string()),
        });
        outln!("{v}");
    } else {
        let [x0, y0, t0] = out.object_start.to_array();
        let [x1, y1, t1] = out.object_final.to_array();
        outln!(
            "{}: ({x0:.3}, {y0:.3}, {:.1} deg) -> ({x1:.3}, {y1:.3}, {:.1} deg), {} collisions, {:.2} s simulated{} in {:.3} s",
            spec.name,
            t0.to_degrees(),
            t1.to_degrees(),
            out.collisions.len(),
            out.sim_secs,
            if out.settled { "" } else { " (not at rest)" },
            out.wall_secs
        );
    }
    Ok(())
}

fn record(
    path: &std::path::Path,
    spec: &ObjectSpec,
    world: &SimWorld,
    samples: &[PushSample],
) -> anyhow::Result<()> {
    let mut log = FoxgloveLogWriter::create(path, &LogTopics::default())?;
    log.object_info(&spec.name, &spec.footprint(), &world.robot_footprint())?;
    for s in samples {
        let t_ns = (s.time_secs * 1e9).round() as u64;
        log.robot_pose(t_ns, &s.robot)?;
        log.object_pose(t_ns, &s.object)?;
        log.command(t_ns, &s.command)?;
    }
    log.finish()?;
    Ok(())
}

fn bench(a: &BenchArgs) -> anyhow::Result<()> {
    let spec = ObjectSpec::resolve(&a.object)?;
    anyhow::ensure!(
        a.secs.is_finite() && a.secs > 0.0,
        "--secs must be a positive number of seconds, got {}",
        a.secs
    );
    let r = run_bench(&spec, SimConfig::default(), a.secs, a.seed)?;
    if a.json {
        outln!("{}", serde_json::to_string(&r)?);
    } else {
        outln!(
            "{}: {:.0} steps/s at dt {} s = {:.0}x real time ({:.1} s simulated in {:.3} s, contact {:.0} % of the time, {} obstacles)",
            spec.name,
            r.steps_per_sec,
            r.dt_secs,
            r.real_time_factor,
            r.sim_secs,
            r.wall_secs,
            100.0 * r.contact_fraction,
            r.obstacles
        );
    }
    Ok(())
}
