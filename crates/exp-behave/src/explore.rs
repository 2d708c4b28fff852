//! Self-exploration (paper, section 2): push the object from many directions, record each
//! push as a [`Sequence`], replay it several times from the same relative start and fold
//! the observed final poses into its [`Welford`] statistics.

use exp_core::parry2d::query::{Ray, ShapeCastOptions, cast_shapes};
use exp_core::{
    Action, Experience, Footprint, Global, Object, Provenance, Robot, Se2, Sequence, Stationary,
    Welford, World,
    na::{Isometry2, Point2, Vector2},
    rng::substream_seed,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::control::{NoObserver, RestConfig, settle, step};
use crate::error::{Error, Result};

/// How the robot moves during a push.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum CommandProfile {
    /// Straight ahead at the push speed.
    Straight,
    /// Forward at the push speed while turning at `yaw_rate` (rad/s, positive = left).
    Turn {
        /// Yaw rate, rad/s.
        yaw_rate: f64,
    },
}

/// What to explore.
///
/// The defaults: 24 directions x 3 durations (0.5, 1, 1.5 s) straight through the centre,
/// plus 24 directions x 2 turning pushes (1 s at +-0.35 rad/s), all at 0.15 m/s, each
/// replayed 10 times: 120 sequences, 1320 simulated pushes. A push moves the object about
/// 0.1, 0.2 or 0.3 m (straight) and turns it 10-20 degrees (turning).
///
/// Why short and slow: in exp-sim the spread over random caster angles grows with how far the
/// object travels, and hardly with how it travels. A tray cart pushed at 0.3 m/s through its
/// centre has a heading std of 1.6 deg after 0.23 m (1 s) of contact and 6.6 deg after 0.84 m
/// (3 s), about 8 deg per metre; a ramped stop that keeps it on the bumper is no better per
/// metre than letting it roll. But after the robot stops, the object rolls on free for
/// v^2 / (2 mu_roll g): 0.6 m for the tray cart at 0.3 m/s (mu_roll 0.008), 0.25-0.4 m
/// for the others, so a 1 s tray-cart push ended 0.82 m away instead of 0.23 m, with a
/// heading std of 7.2 deg at rest. At 0.15 m/s that tail is 4x shorter (0.1 m), and the
/// commanded part is short. Short pushes also chain better: if the spread grows linearly with
/// distance, n independent pushes of d/n end within d/sqrt(n) times the per-metre rate, and
/// the robot re-plans in between.
///
/// Median position std (largest axis) / heading std per experience, seed 1, before (16
/// directions, 1-3 s and 2.5 s turns at 0.3 m/s) and with these defaults: chair 6.4 cm /
/// 6.7 deg -> 1.8 cm / 2.9 deg, tray cart 37 cm / 26 deg -> 6.3 cm / 5.1 deg, shopping cart
/// 14 cm / 14 deg -> 4.2 cm / 3.8 deg, stool 20 cm / 34 deg -> 4.7 cm / 11 deg. The stool
/// stays worst: from every side the bumper meets its round seat or a leg tip, a single
/// point it pivots about (40-70 deg of heading std per metre of travel).
///
/// Not used by default, measured: off-centre pushes (`offsets_m`) do not steer, because the
/// flat bumper holds the object's yaw (tray cart pushed 0.2 m off centre: -2 +- 7 deg); a
/// deceleration ramp (`ramp_secs`) changes nothing at 0.15 m/s, where little is left to
/// coast; 0.3 m/s with 0.25-0.75 s pushes still coasts (tray cart median 12 cm / 9.5 deg).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExploreConfig {
    /// Push directions, evenly spaced around the object.
    pub directions: usize,
    /// Lateral contact offsets from the centre line, metres.
    pub offsets_m: Vec<f64>,
    /// Durations of the straight pushes, seconds.
    pub durations_secs: Vec<f64>,
    /// Turning pushes: (duration seconds, yaw rate rad/s), each from every direction.
    pub turns: Vec<(f64, f64)>,
    /// Push speed, m/s.
    pub speed: f64,
    /// Deceleration ramp after each push's `duration_secs`, seconds: the command (speed and
    /// yaw rate alike, so a turn keeps its curvature) falls linearly to zero over this long
    /// instead of stopping at once. 0 (the default): stop at once. It keeps the object on
    /// the bumper only if it decelerates slower than rolling resistance alone would
    /// (0.08-0.18 m/s^2 for the shipped objects); see [`ExploreConfig`] for why it is off.
    #[serde(default)]
    pub ramp_secs: f64,
    /// Replays per new sequence.
    pub replays: usize,
    /// Sequence timestep, seconds.
    pub dt_secs: f64,
    /// Gap between robot and object footprints at the start of a push, metres.
    pub start_gap_m: f64,
    /// Pushes that move the object less than this (metres) and turn it less than
    /// `min_turn_rad` are discarded: the robot missed.
    pub min_move_m: f64,
    /// See `min_move_m`.
    pub min_turn_rad: f64,
    /// Rest detection after the commands end.
    pub rest: RestConfig,
}

impl Default for ExploreConfig {
    fn default() -> Self {
        Self {
            directions: 24,
            offsets_m: vec![0.0],
            durations_secs: vec![0.5, 1.0, 1.5],
            turns: vec![(1.0, 0.35), (1.0, -0.35)],
            speed: 0.15,
            ramp_secs: 0.0,
            replays: 10,
            dt_secs: 0.05,
            start_gap_m: 0.03,
            min_move_m: 0.05,
            min_turn_rad: 0.05,
            rest: RestConfig::default(),
        }
    }
}

/// One push to try: from which side, where, how long, how.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PushSpec {
    /// Direction the push drives the object, radians in the object frame (0 = +x): the
    /// robot starts on the opposite side.
    pub direction_rad: f64,
    /// Lateral offset of the robot's line of motion from the object's centre, metres.
    pub offset_m: f64,
    /// How long the commands last, seconds.
    pub duration_secs: f64,
    /// The command profile.
    pub profile: CommandProfile,
}

/// Where a replay starts: the object at rest at `object`, the robot at `robot`, and a seed
/// for everything the world randomises (caster angles, friction, noise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setup {
    /// The object's global pose.
    pub object: Se2<Global, Object>,
    /// The robot's global pose.
    pub robot: Se2<Global, Robot>,
    /// The world's seed.
    pub seed: u64,
}

/// The result of an exploration.
#[derive(Debug, Clone, PartialEq)]
pub struct Exploration {
    /// The learned experiences, ids from 0 in push order.
    pub experiences: Vec<Experience>,
    /// Pushes tried.
    pub pushes_tried: usize,
    /// Pushes discarded because the object barely moved.
    pub discarded_no_motion: usize,
    /// Recordings and replays in which the object did not come to rest in time.
    pub unsettled_runs: usize,
    /// Total simulated (or real) time, seconds.
    pub world_secs: f64,
}

/// All pushes the configuration asks for, in a fixed order.
#[must_use]
pub fn push_specs(cfg: &ExploreConfig) -> Vec<PushSpec> {
    let mut specs = Vec::new();
    for i in 0..cfg.directions {
        let direction_rad =
            exp_core::wrap_angle(i as f64 * std::f64::consts::TAU / cfg.directions as f64);
        for &offset_m in &cfg.offsets_m {
            for &duration_secs in &cfg.durations_secs {
                specs.push(PushSpec {
                    direction_rad,
                    offset_m,
                    duration_secs,
                    profile: CommandProfile::Straight,
                });
            }
            for &(duration_secs, yaw_rate) in &cfg.turns {
                specs.push(PushSpec {
                    direction_rad,
                    offset_m,
                    duration_secs,
                    profile: CommandProfile::Turn { yaw_rate },
                });
            }
        }
    }
    specs
}

/// The robot's start pose in the object frame for a push: on the push line (the line
/// through the object's origin along the push direction, shifted `offset_m` to its left),
/// facing along it, its whole footprint `gap_m` short of touching the object's footprint.
///
/// The clearance is between the two footprints, not along the centre line: where the face
/// the push line meets is oblique to it (a cart pushed at 45 degrees, a chair leg tip), a
/// bumper placed by the centre line alone would start inside the object and the contact
/// solver would throw the object away (a tray cart pushed for 1 s at 0.15 m/s at 45 degrees
/// ended 1.6 m away from such a start, 0.2 m from a clear one). The robot's footprint is
/// swept along the line toward the object (a parry2d shape cast) and stops `gap_m` short.
///
/// # Errors
/// [`Error::PushMissesObject`] if the push line misses the object's footprint.
pub fn start_pose(
    spec: &PushSpec,
    object: &Footprint,
    robot: &Footprint,
    gap_m: f64,
) -> Result<Se2<Object, Robot>> {
    let (s, c) = spec.direction_rad.sin_cos();
    let heading = Vector2::new(c, s);
    let lateral = Vector2::new(-s, c) * spec.offset_m;
    let far = object.bounding_radius() + robot.bounding_radius() + 1.0;
    let origin = Point2::from(lateral - heading * far);
    let missed = || Error::PushMissesObject {
        direction_rad: spec.direction_rad,
        offset_m: spec.offset_m,
    };
    // The push must drive into the object: its centre line hits the footprint.
    let shape = object.shape();
    shape
        .cast_local_ray(&Ray::new(origin, heading), 2.0 * far, true)
        .ok_or_else(missed)?;
    let robot_shape = robot.shape();
    let hit = cast_shapes(
        &Isometry2::new(origin.coords, spec.direction_rad),
        &heading,
        robot_shape.as_ref(),
        &Isometry2::identity(),
        &Vector2::zeros(),
        shape.as_ref(),
        ShapeCastOptions {
            max_time_of_impact: 2.0 * far,
            target_distance: gap_m.max(0.0),
            stop_at_penetration: true,
            compute_impact_geometry_on_penetration: false,
        },
    )
    .ok()
    .flatten()
    .ok_or_else(missed)?;
    let p = origin + heading * hit.time_of_impact;
    Ok(Se2::new_unchecked(p.x, p.y, spec.direction_rad))
}

/// The commands of a push, one per timestep: `spec.duration_secs` at the push command, then
/// `ramp_secs` over which it falls linearly to zero (the last ramp command is the smallest
/// non-zero one; the stop that follows belongs to the rest wait).
#[must_use]
pub fn commands(spec: &PushSpec, speed: f64, ramp_secs: f64, dt_secs: f64) -> Vec<Action> {
    let n = (spec.duration_secs / dt_secs).round().max(1.0) as usize;
    let a = match spec.profile {
        CommandProfile::Straight => Action {
            vx: speed,
            vy: 0.0,
            vtheta: 0.0,
        },
        CommandProfile::Turn { yaw_rate } => Action {
            vx: speed,
            vy: 0.0,
            vtheta: yaw_rate,
        },
    };
    let m = (ramp_secs.max(0.0) / dt_secs).round() as usize;
    let mut out = vec![a; n];
    out.extend((0..m).map(|k| {
        let f = (m - k) as f64 / (m + 1) as f64;
        Action {
            vx: a.vx * f,
            vy: a.vy * f,
            vtheta: a.vtheta * f,
        }
    }));
    out
}

/// Runs `actions` in `world`, recording every step, then waits (commanding zero) until the
/// object rests; the wait is part of the sequence so its last pO is the rest pose.
/// Returns the sequence and whether the object settled.
pub fn record<W: World>(
    world: &mut W,
    actions: &[Action],
    dt_secs: f64,
    rest: &RestConfig,
) -> Result<(Sequence, bool)> {
    let mut robot = Vec::with_capacity(actions.len() * 2);
    let mut object = Vec::with_capacity(actions.len() * 2);
    let mut sent = Vec::with_capacity(actions.len() * 2);
    let mut rec = |obs: &exp_core::Observation, a: &Action| {
        robot.push(obs.robot);
        object.push(obs.object);
        sent.push(*a);
    };
    for a in actions {
        step(world, *a, dt_secs, &mut rec).map_err(Error::world)?;
    }
    let (last, settled) = settle(world, dt_secs, rest, &mut rec).map_err(Error::world)?;
    rec(&last, &Action::stop());
    Ok((Sequence::record(dt_secs, &robot, &sent, &object)?, settled))
}

/// Replays a sequence's commands open loop from the world's current state, waits for rest,
/// and returns the final object pose relative to the start (stationary frame) and whether
/// it settled.
pub fn replay_outcome<W: World>(
    world: &mut W,
    sequence: &Sequence,
    rest: &RestConfig,
) -> Result<(Se2<Stationary, Object>, bool)> {
    let start: Se2<Global, Stationary> = world.observe().object.retag();
    for a in sequence.actions() {
        step(world, a, sequence.dt_secs(), &mut NoObserver).map_err(Error::world)?;
    }
    let (obs, settled) =
        settle(world, sequence.dt_secs(), rest, &mut NoObserver).map_err(Error::world)?;
    Ok((start.inverse() * obs.object, settled))
}

/// Self-exploration: for each [`PushSpec`], a fresh world from `make_world` (object at the
/// origin at rest, robot at the push's start pose) records the push; then `replays` fresh
/// worlds with other seeds replay it and their final poses fold into its statistics.
///
/// Runs in parallel with rayon. Every world's seed is `substream_seed(seed, index)` of its
/// position in the fixed work order, so the result is the same whatever the thread count.
pub fn explore<W, E, F>(
    make_world: F,
    object: &Footprint,
    robot: &Footprint,
    cfg: &ExploreConfig,
    seed: u64,
    world_name: &str,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Exploration>
where
    W: World,
    E: std::error::Error + Send + Sync + 'static,
    F: Fn(&Setup) -> std::result::Result<W, E> + Sync,
{
    if !(cfg.dt_secs.is_finite() && cfg.dt_secs > 0.0) {
        return Err(Error::Config {
            reason: format!("dt_secs must be positive, got {}", cfg.dt_secs),
        });
    }
    if !(cfg.ramp_secs.is_finite() && cfg.ramp_secs >= 0.0) {
        return Err(Error::Config {
            reason: format!("ramp_secs must be zero or positive, got {}", cfg.ramp_secs),
        });
    }
    let specs = push_specs(cfg);
    let starts: Vec<Se2<Object, Robot>> = specs
        .iter()
        .map(|s| start_pose(s, object, robot, cfg.start_gap_m))
        .collect::<Result<_>>()?;
    let origin = Se2::<Global, Object>::identity();
    let n_specs = specs.len() as u64;

    // Phase 1: record each push once.
    let recorded: Vec<(Sequence, bool, f64)> = specs
        .par_iter()
        .zip(&starts)
        .enumerate()
        .map(|(i, (spec, start))| {
            let mut w = make_world(&Setup {
                object: origin,
                robot: origin * *start,
                seed: substream_seed(seed, i as u64),
            })
            .map_err(Error::world)?;
            let t0 = w.now_secs();
            let acts = commands(spec, cfg.speed, cfg.ramp_secs, cfg.dt_secs);
            let (seq, settled) = record(&mut w, &acts, cfg.dt_secs, &cfg.rest)?;
            progress(1);
            Ok((seq, settled, w.now_secs() - t0))
        })
        .collect::<Result<_>>()?;

    let keep: Vec<usize> = (0..specs.len())
        .filter(|&i| {
            let f = recorded[i].0.final_object_in_stationary();
            f.x().hypot(f.y()) >= cfg.min_move_m || f.theta().abs() >= cfg.min_turn_rad
        })
        .collect();

    // Phase 2: replay the kept sequences from the same relative start.
    let jobs: Vec<(usize, usize)> = keep
        .iter()
        .flat_map(|&i| (0..cfg.replays).map(move |k| (i, k)))
        .collect();
    let outcomes: Vec<(Se2<Stationary, Object>, bool, f64)> = jobs
        .par_iter()
        .map(|&(i, k)| {
            let seq = &recorded[i].0;
            let index = n_specs + (i * cfg.replays + k) as u64;
            let robot_start = origin * seq.start_robot_in_object();
            let mut w = make_world(&Setup {
                object: origin,
                robot: robot_start,
                seed: substream_seed(seed, index),
            })
            .map_err(Error::world)?;
            let t0 = w.now_secs();
            let (fin, settled) = replay_outcome(&mut w, seq, &cfg.rest)?;
            progress(1);
            Ok((fin, settled, w.now_secs() - t0))
        })
        .collect::<Result<_>>()?;

    let mut experiences = Vec::with_capacity(keep.len());
    for (j, &i) in keep.iter().enumerate() {
        let mut stats = Welford::new();
        for (fin, _, _) in &outcomes[j * cfg.replays..(j + 1) * cfg.replays] {
            stats.push(fin);
        }
        experiences.push(Experience {
            id: j as u32,
            sequence: recorded[i].0.clone(),
            outcome: stats,
            provenance: Provenance::SelfExploration {
                seed,
                world: world_name.to_owned(),
            },
        });
    }
    let unsettled =
        recorded.iter().filter(|r| !r.1).count() + outcomes.iter().filter(|o| !o.1).count();
    let world_secs =
        recorded.iter().map(|r| r.2).sum::<f64>() + outcomes.iter().map(|o| o.2).sum::<f64>();
    Ok(Exploration {
        experiences,
        pushes_tried: specs.len(),
        discarded_no_motion: specs.len() - keep.len(),
        unsettled_runs: unsettled,
        world_secs,
    })
}

/// How many world runs [`explore`] performs at most (for progress bars): one recording per
/// push plus `replays` per kept push.
#[must_use]
pub fn planned_runs(cfg: &ExploreConfig) -> usize {
    push_specs(cfg).len() * (1 + cfg.replays)
}
