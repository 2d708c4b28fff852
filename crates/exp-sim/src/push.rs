//! A standard straight push, as `exp sim push` runs it, and many of them in parallel.
//!
//! The robot starts just off the object's footprint on the side the push comes from, facing
//! the push direction, drives straight at `speed_mps` for `duration_secs`, then stops; the run
//! continues until everything rests (or a time cap).

use std::time::Instant;

use exp_core::na::Vector2;
use exp_core::parry2d::query;
use exp_core::rng::substream_seed;
use exp_core::{Action, Global, Map, Object, Robot, Se2, World};
use rayon::prelude::*;

use crate::config::SimConfig;
use crate::error::{Error, Result};
use crate::spec::ObjectSpec;
use crate::world::{CollisionEvent, SimWorld};

/// A straight push relative to the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushSpec {
    /// Push direction in the object frame, radians (0: the robot pushes towards the
    /// object's +x, starting on its -x side).
    pub dir_rad: f64,
    /// Lateral offset of the push line from the object's origin, metres, positive to the left
    /// of the push direction.
    pub offset_m: f64,
    /// Robot speed, m/s.
    pub speed_mps: f64,
    /// How long the robot drives, seconds.
    pub duration_secs: f64,
    /// Clearance between the footprints at the start, metres.
    pub gap_m: f64,
    /// The behaviour's timestep: how often the world is observed (and recorded), seconds.
    pub sample_secs: f64,
    /// Longest time to wait for rest after the robot stops, seconds.
    pub settle_cap_secs: f64,
}

impl Default for PushSpec {
    fn default() -> Self {
        Self {
            dir_rad: 0.0,
            offset_m: 0.0,
            speed_mps: 0.3,
            duration_secs: 3.0,
            gap_m: 0.01,
            sample_secs: 0.02,
            settle_cap_secs: 30.0,
        }
    }
}

impl PushSpec {
    fn validate(&self) -> Result<()> {
        for (what, v) in [
            ("push direction", self.dir_rad),
            ("push offset", self.offset_m),
            ("push speed", self.speed_mps),
        ] {
            if !v.is_finite() {
                return Err(Error::NonFinite { what, value: v });
            }
        }
        for (what, v) in [
            ("push duration", self.duration_secs),
            ("start gap", self.gap_m),
            ("settle cap", self.settle_cap_secs),
        ] {
            if !v.is_finite() {
                return Err(Error::NonFinite { what, value: v });
            }
            if v < 0.0 {
                return Err(Error::NegativeDuration { what, secs: v });
            }
        }
        if !(self.sample_secs.is_finite() && self.sample_secs > 0.0) {
            return Err(Error::InvalidConfig {
                field: "sample_secs",
                reason: format!("must be positive, got {}", self.sample_secs),
            });
        }
        Ok(())
    }
}

/// One recorded instant of a push (observed poses, the command in force).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushSample {
    /// Simulation time, seconds.
    pub time_secs: f64,
    /// Observed robot pose.
    pub robot: Se2<Global, Robot>,
    /// Observed object pose.
    pub object: Se2<Global, Object>,
    /// The command in force from this instant.
    pub command: Action,
}

/// How a push ended (true poses).
#[derive(Debug, Clone, PartialEq)]
pub struct PushOutcome {
    /// The object's pose before the push.
    pub object_start: Se2<Global, Object>,
    /// The object's pose at rest (or at the time cap).
    pub object_final: Se2<Global, Object>,
    /// The robot's start pose.
    pub robot_start: Se2<Global, Robot>,
    /// The robot's final pose.
    pub robot_final: Se2<Global, Robot>,
    /// The collision events of the run.
    pub collisions: Vec<CollisionEvent>,
    /// Simulated seconds.
    pub sim_secs: f64,
    /// Whether everything came to rest before the cap.
    pub settled: bool,
    /// Wall-clock seconds the run took (informational; never compared in tests).
    pub wall_secs: f64,
}

/// Where the robot starts for `push` on an object at `object_pose`: on the push line,
/// facing along it, `push.gap_m` short of touching the object's footprint. If the line
/// misses the object, the robot starts one footprint radius behind it.
pub fn start_pose(
    world: &SimWorld,
    object_pose: &Se2<Global, Object>,
    push: &PushSpec,
) -> Result<Se2<Global, Robot>> {
    push.validate()?;
    let obj_shape = world.spec().footprint.shape();
    let robot_fp = world.robot_footprint();
    let robot_shape = robot_fp.shape();
    let heading = object_pose.theta() + push.dir_rad;
    let u = Vector2::new(heading.cos(), heading.sin());
    let left = Vector2::new(-u.y, u.x);
    let base = object_pose.position().coords + left * push.offset_m;
    let place = |s: f64| {
        let p = base + u * s;
        Se2::<Global, Robot>::new_unchecked(p.x, p.y, heading)
    };
    let dist = |s: f64| {
        query::distance(
            place(s).isometry(),
            robot_shape.as_ref(),
            object_pose.isometry(),
            obj_shape.as_ref(),
        )
        .unwrap_or(0.0)
    };
    let reach = world.spec().footprint.bounding_radius() + robot_fp.bounding_radius();
    let s0 = -(reach + push.gap_m + 0.01);
    // The closest approach along the line, then the last clear point before it.
    let (mut s_min, mut d_min) = (s0, dist(s0));
    for k in 1..=200 {
        let s = s0 + (-2.0 * s0) * f64::from(k) / 200.0;
        let d = dist(s);
        if d < d_min {
            (s_min, d_min) = (s, d);
        }
    }
    if d_min >= push.gap_m {
        return Ok(place(s0));
    }
    let (mut lo, mut hi) = (s0, s_min); // dist(lo) >= gap > dist(hi)
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if dist(mid) >= push.gap_m {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(place(lo))
}

/// Runs `push` in `world` from the object's current pose; calls `on_sample` at the start and
/// after every `sample_secs` (observed poses, as a behaviour would see them).
pub fn run_push(
    world: &mut SimWorld,
    push: &PushSpec,
    mut on_sample: impl FnMut(&PushSample),
) -> Result<PushOutcome> {
    let wall = Instant::now();
    let object_start = world.object_pose();
    let robot_start = start_pose(world, &object_start, push)?;
    world.set_robot_pose(&robot_start)?;
    let events_before = world.collision_count();
    let t0 = world.time_secs();
    let drive = Action::new(push.speed_mps, 0.0, 0.0)?;
    let sample = |w: &SimWorld, cmd: Action, f: &mut dyn FnMut(&PushSample)| {
        let o = w.observe();
        f(&PushSample {
            time_secs: o.time_secs,
            robot: o.robot,
            object: o.object,
            command: cmd,
        });
    };
    world.command(drive);
    sample(world, drive, &mut on_sample);
    let end = t0 + push.duration_secs;
    while world.time_secs() < end - 0.5 * world.config().dt_secs {
        world.advance((end - world.time_secs()).min(push.sample_secs))?;
        let cmd = if world.time_secs() < end - 0.5 * world.config().dt_secs {
            drive
        } else {
            Action::stop()
        };
        sample(world, cmd, &mut on_sample);
    }
    world.command(Action::stop());
    let cap = world.time_secs() + push.settle_cap_secs;
    let mut settled = world.at_rest();
    while !settled && world.time_secs() < cap - 0.5 * world.config().dt_secs {
        world.advance((cap - world.time_secs()).min(push.sample_secs))?;
        sample(world, Action::stop(), &mut on_sample);
        settled = world.at_rest();
    }
    Ok(PushOutcome {
        object_start,
        object_final: world.object_pose(),
        robot_start,
        robot_final: world.robot_pose(),
        collisions: world.collisions()[events_before..].to_vec(),
        sim_secs: world.time_secs() - t0,
        settled,
        wall_secs: wall.elapsed().as_secs_f64(),
    })
}

/// One push in a fresh world built from `seed`.
pub fn push_once(
    spec: &ObjectSpec,
    map: Option<&Map>,
    cfg: &SimConfig,
    object_start: &Se2<Global, Object>,
    push: &PushSpec,
    seed: u64,
) -> Result<PushOutcome> {
    let mut w = SimWorld::new(spec, map, cfg.clone(), seed)?;
    w.set_object_pose(object_start)?;
    run_push(&mut w, push, |_| {})
}

/// `f(index, substream_seed(seed, index))` for `index in 0..n`, in parallel on the rayon
/// pool, results in index order. Each run gets its own seed derived from `seed` and its
/// index, so results do not depend on the number of threads.
pub fn par_map_seeds<T, F>(seed: u64, n: usize, f: F) -> Vec<T>
where
    T: Send,
    F: Fn(usize, u64) -> T + Sync + Send,
{
    (0..n)
        .into_par_iter()
        .map(|i| f(i, substream_seed(seed, i as u64)))
        .collect()
}

/// `n` independent pushes (different caster angles, friction variation and noise per run),
/// in parallel; run `i` uses `substream_seed(seed, i)`.
pub fn push_many(
    spec: &ObjectSpec,
    map: Option<&Map>,
    cfg: &SimConfig,
    object_start: &Se2<Global, Object>,
    push: &PushSpec,
    seed: u64,
    n: usize,
) -> Result<Vec<PushOutcome>> {
    par_map_seeds(seed, n, |_, s| {
        push_once(spec, map, cfg, object_start, push, s)
    })
    .into_iter()
    .collect()
}
