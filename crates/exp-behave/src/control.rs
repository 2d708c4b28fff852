//! Low-level motion over a [`World`]: driving the robot to a pose, following a path, and
//! waiting for the object to come to rest.

use exp_core::{Action, Global, Object, Observation, Robot, Se2, World};
use serde::{Deserialize, Serialize};

/// Gains and limits of the holonomic pose controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DriveConfig {
    /// Control period, seconds.
    pub dt_secs: f64,
    /// Proportional gain on position and heading errors, 1/s.
    pub gain: f64,
    /// Translational speed limit, m/s.
    pub max_speed: f64,
    /// Yaw-rate limit, rad/s.
    pub max_yaw_rate: f64,
    /// Position tolerance at the final waypoint, metres.
    pub pos_tol_m: f64,
    /// Heading tolerance at the final waypoint, radians.
    pub yaw_tol_rad: f64,
    /// Tolerance at intermediate waypoints, metres (they are passed, not stopped at).
    /// Default 0.01: the robot heads for the next waypoint from wherever it passed this
    /// one, so this is how far it may run beside the planned segment, and it must stay well
    /// under the transit's clearance from the obstacles (3 cm by default).
    pub waypoint_tol_m: f64,
    /// Give up on one waypoint after this long, seconds.
    pub timeout_secs: f64,
    /// A waypoint whose heading differs from the robot's by more than this, radians, is
    /// turned to on the spot first, holding position, and then driven to (default 0.1).
    /// Turning while it drives, the robot's velocity (its servo lags the command and
    /// limits acceleration in the robot's own frame) swings off the straight segment the
    /// transit planner checked: measured 7 cm off a 3 m segment turning through 1 rad,
    /// more than the transit's 3 cm clearance from the furniture. Pi or more: turn while
    /// driving (no heading differs by more than pi).
    #[serde(default = "default_turn_in_place")]
    pub turn_in_place_rad: f64,
    /// A disc to drive through slowly (default none): see [`DriveConfig::speed_limit_at`].
    /// Execution sets it for each transit (`exp_behave::execute`; one set in
    /// `ExecuteConfig::drive` is replaced there, and holds for its other motions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slow_zone: Option<SlowZone>,
}

/// A disc the robot drives through slowly ([`DriveConfig::slow_zone`]): execution puts one
/// round the end of a transit that may come closer to the object there than elsewhere.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlowZone {
    /// The disc's centre (global frame), metres.
    pub center: [f64; 2],
    /// Its radius, metres.
    pub radius_m: f64,
    /// The translational speed limit with the robot's origin inside, m/s.
    pub max_speed: f64,
}

impl DriveConfig {
    /// The translational speed limit with the robot at `robot`: [`DriveConfig::max_speed`],
    /// or within [`DriveConfig::slow_zone`] the zone's limit, where lower. Outside the
    /// zone the limit rises from the zone's by [`DriveConfig::gain`] times the distance to
    /// it, so that the robot has slowed down as it enters (at the default gain of 2.5/s, it
    /// starts slowing 16 cm before the zone from 0.5 m/s to 0.1 m/s; at exp-sim's 1 m/s^2
    /// it needs 12 cm); with a gain of 0 or less the zone's limit holds everywhere. A zone
    /// whose limit is negative or NaN stops the robot in and near it (the limit is 0).
    #[must_use]
    pub fn speed_limit_at(&self, robot: &Se2<Global, Robot>) -> f64 {
        let Some(zone) = &self.slow_zone else {
            return self.max_speed;
        };
        let [cx, cy] = zone.center;
        let outside = ((robot.x() - cx).hypot(robot.y() - cy) - zone.radius_m).max(0.0);
        let ramp = zone.max_speed + self.gain.max(0.0) * outside;
        // A NaN ramp counts as 0: `f64::min` would drop it.
        self.max_speed.min(if ramp >= 0.0 { ramp } else { 0.0 })
    }
}

fn default_turn_in_place() -> f64 {
    0.1
}

impl Default for DriveConfig {
    fn default() -> Self {
        Self {
            dt_secs: 0.05,
            gain: 2.5,
            max_speed: 0.5,
            max_yaw_rate: 1.2,
            pos_tol_m: 0.01,
            yaw_tol_rad: 0.02,
            waypoint_tol_m: 0.01,
            timeout_secs: 30.0,
            turn_in_place_rad: default_turn_in_place(),
            slow_zone: None,
        }
    }
}

/// When the object counts as at rest: over the last `window_secs` it moved less than
/// `move_tol_m` and turned less than `turn_tol_rad`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RestConfig {
    /// Observation window, seconds.
    pub window_secs: f64,
    /// Largest displacement over the window, metres (above the observation noise).
    pub move_tol_m: f64,
    /// Largest rotation over the window, radians.
    pub turn_tol_rad: f64,
    /// Give up waiting after this long, seconds.
    pub timeout_secs: f64,
}

impl Default for RestConfig {
    fn default() -> Self {
        Self {
            window_secs: 0.3,
            move_tol_m: 0.003,
            turn_tol_rad: 0.005,
            timeout_secs: 6.0,
        }
    }
}

/// Called with every observation and the command sent after it (for logs and recordings).
pub trait Observer {
    /// One control tick.
    fn tick(&mut self, obs: &Observation, action: &Action);
}

impl<F: FnMut(&Observation, &Action)> Observer for F {
    fn tick(&mut self, obs: &Observation, action: &Action) {
        self(obs, action);
    }
}

/// An observer that ignores everything.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoObserver;

impl Observer for NoObserver {
    fn tick(&mut self, _: &Observation, _: &Action) {}
}

/// Sends `action`, reports it, and lets `dt_secs` pass.
pub fn step<W: World, O: Observer + ?Sized>(
    world: &mut W,
    action: Action,
    dt_secs: f64,
    observer: &mut O,
) -> Result<Observation, W::Error> {
    let obs = world.observe();
    observer.tick(&obs, &action);
    world.command(action);
    world.advance(dt_secs)?;
    Ok(obs)
}

/// The speed under which the robot counts as stopped ([`stop_robot`]), m/s: how fast any
/// point of its footprint may still move.
pub const ROBOT_REST_SPEED_MPS: f64 = 0.01;

/// The longest wait for the robot to stop ([`stop_robot`]), seconds.
pub const ROBOT_STOP_SECS: f64 = 1.0;

/// Commands the robot to stop and waits until it has: until no point of its footprint
/// (within `radius` of its origin) moved faster than [`ROBOT_REST_SPEED_MPS`] over the last
/// control period, or [`ROBOT_STOP_SECS`] have passed. Returns whether it stopped. A base's
/// velocity servo lags its commands: in exp-sim (1 m/s^2), a robot backing off at 0.24 m/s
/// rolls on 3 cm after its last command, one stopped at a transit's 0.5 m/s about 12 cm.
/// Plans and transits made from where it stood at that command start where it is not.
/// A robot already at rest waits one control period. Judged on single observations: on a
/// real robot, set the speed above what the pose estimate's noise makes of a robot at rest,
/// or every wait runs to the limit.
pub fn stop_robot<W: World, O: Observer + ?Sized>(
    world: &mut W,
    radius: f64,
    dt_secs: f64,
    observer: &mut O,
) -> Result<bool, W::Error> {
    let steps = (ROBOT_STOP_SECS / dt_secs).ceil().max(1.0) as usize;
    let mut last = world.observe().robot;
    for _ in 0..steps {
        step(world, Action::stop(), dt_secs, observer)?;
        let now = world.observe().robot;
        // Any footprint point's motion, bounded (the chord plus the turn at the radius).
        if now.distance(&last) + now.angle_to(&last) * radius < ROBOT_REST_SPEED_MPS * dt_secs {
            return Ok(true);
        }
        last = now;
    }
    tracing::debug!(
        secs = ROBOT_STOP_SECS,
        "the robot did not come to a stop within the wait"
    );
    Ok(false)
}

/// The command that moves the robot from `robot` toward `target`: proportional in the
/// robot's own frame, saturated to the limits (the speed limit where the robot is:
/// [`DriveConfig::speed_limit_at`]).
#[must_use]
pub fn pose_command(
    robot: &Se2<Global, Robot>,
    target: &Se2<Global, Robot>,
    cfg: &DriveConfig,
) -> Action {
    let err = robot.inverse() * *target;
    let (mut vx, mut vy) = (cfg.gain * err.x(), cfg.gain * err.y());
    let speed = vx.hypot(vy);
    let limit = cfg.speed_limit_at(robot);
    if speed > limit {
        vx *= limit / speed;
        vy *= limit / speed;
    }
    let vtheta = (cfg.gain * err.theta()).clamp(-cfg.max_yaw_rate, cfg.max_yaw_rate);
    Action { vx, vy, vtheta }
}

/// Drives the robot through `path` (global poses) and stops at its last pose within the
/// final tolerances. Returns whether it got there before the timeouts.
pub fn follow_path<W: World, O: Observer + ?Sized>(
    world: &mut W,
    path: &[Se2<Global, Robot>],
    cfg: &DriveConfig,
    observer: &mut O,
) -> Result<bool, W::Error> {
    let followed = follow_path_guarded(world, path, cfg, observer, |_| false)?;
    Ok(followed == Followed::Reached)
}

/// How [`follow_path_guarded`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Followed {
    /// The robot reached the last pose.
    Reached,
    /// A waypoint's timeout ran out.
    TimedOut,
    /// The guard asked to stop.
    Stopped,
}

/// [`follow_path`], checking `stop` on every observation: when it returns true the robot
/// stops where it is (a transit that moves the object is stopped at once, before it shoves
/// the object into the furniture).
pub fn follow_path_guarded<W: World, O: Observer + ?Sized>(
    world: &mut W,
    path: &[Se2<Global, Robot>],
    cfg: &DriveConfig,
    observer: &mut O,
    mut stop: impl FnMut(&Observation) -> bool,
) -> Result<Followed, W::Error> {
    for (i, target) in path.iter().enumerate() {
        let last = i + 1 == path.len();
        let start = world.now_secs();
        let here = world.observe().robot;
        if here.angle_to(target) > cfg.turn_in_place_rad {
            // Turn on the spot first (holding position), then drive straight.
            let turn = Se2::<Global, Robot>::new_unchecked(here.x(), here.y(), target.theta());
            loop {
                let obs = world.observe();
                if stop(&obs) {
                    step(world, Action::stop(), cfg.dt_secs, observer)?;
                    return Ok(Followed::Stopped);
                }
                if obs.robot.angle_to(&turn) <= cfg.yaw_tol_rad {
                    break;
                }
                if world.now_secs() - start > cfg.timeout_secs {
                    step(world, Action::stop(), cfg.dt_secs, observer)?;
                    return Ok(Followed::TimedOut);
                }
                let cmd = pose_command(&obs.robot, &turn, cfg);
                step(world, cmd, cfg.dt_secs, observer)?;
            }
        }
        loop {
            let obs = world.observe();
            if stop(&obs) {
                step(world, Action::stop(), cfg.dt_secs, observer)?;
                return Ok(Followed::Stopped);
            }
            let robot = obs.robot;
            let d = robot.distance(target);
            let done = if last {
                d <= cfg.pos_tol_m && robot.angle_to(target) <= cfg.yaw_tol_rad
            } else {
                d <= cfg.waypoint_tol_m
            };
            if done {
                break;
            }
            if world.now_secs() - start > cfg.timeout_secs {
                step(world, Action::stop(), cfg.dt_secs, observer)?;
                return Ok(Followed::TimedOut);
            }
            // Plain proportional control, also toward intermediate waypoints: the robot slows
            // into every corner of the transit instead of cutting it (a cut corner is where
            // a transit planned around the object would clip it).
            let cmd = pose_command(&robot, target, cfg);
            step(world, cmd, cfg.dt_secs, observer)?;
        }
    }
    step(world, Action::stop(), cfg.dt_secs, observer)?;
    Ok(Followed::Reached)
}

/// How finely [`follow_path_leaving`] searches the first segment for where the robot may
/// turn, metres.
pub const LEAVE_STEP_M: f64 = 0.01;

/// [`follow_path_guarded`] for a robot that may not turn on the spot where it stands: its
/// corners, turning, sweep out to its bounding disc, and `clear` says where that disc is
/// clear of the object beside it. The robot leaves along the first segment without
/// turning (it is holonomic) to the first point of it (every [`LEAVE_STEP_M`]) that is
/// `clear` (plus `cfg.waypoint_tol_m`, within which it passes a waypoint), turns there on
/// the spot and goes on as `cfg` says. Where no point of the first segment is clear, or
/// `fits` (the footprint keeps clear of the object) fails for a pose on the way out at the
/// start's heading, it turns as it drives the whole first segment instead: turning as it
/// drives a short way, it would turn almost on the spot, and sweep its corners into the
/// object. `path[0]` is where the robot stands.
///
/// Turning while it drives, the robot swings off the straight segment a planner checked
/// (see [`DriveConfig::turn_in_place_rad`]), the more the longer the segment: measured in
/// exp-sim from beside a tray cart, 2.1 cm off a 3.7 m segment turned through 1 rad,
/// against 0.4 mm leaving without turning. In a benchmark run (tray cart, hall) a robot
/// turning through 0.8 rad along such a segment clipped a post that the transit
/// planner's 3 cm clearance kept the segment from.
pub fn follow_path_leaving<W: World, O: Observer + ?Sized>(
    world: &mut W,
    path: &[Se2<Global, Robot>],
    cfg: &DriveConfig,
    clear: impl Fn(&Se2<Global, Robot>) -> bool,
    fits: impl Fn(&Se2<Global, Robot>) -> bool,
    observer: &mut O,
    mut stop: impl FnMut(&Observation) -> bool,
) -> Result<Followed, W::Error> {
    if path.len() < 2 {
        return follow_path_guarded(world, path, cfg, observer, stop);
    }
    let away = DriveConfig {
        turn_in_place_rad: std::f64::consts::PI,
        ..*cfg
    };
    let (a, b) = (path[0], path[1]);
    let steps = (a.distance(&b) / LEAVE_STEP_M).ceil().max(1.0) as usize;
    // The pose `k` steps along the first segment, at the start's heading.
    let along = |k: usize| {
        let p = a.position() + (b.position() - a.position()) * (k as f64 / steps as f64);
        Se2::<Global, Robot>::new_unchecked(p.x, p.y, a.theta())
    };
    // The first clear point (the segment's end included), plus the tolerance the robot
    // passes it within, and every pose up to there fitting.
    let past = (cfg.waypoint_tol_m.max(0.0) / LEAVE_STEP_M).ceil() as usize;
    let out = (1..=steps)
        .find(|&k| clear(&along(k)))
        .map(|k| (k + past).min(steps))
        .filter(|&k_out| (1..=k_out).all(|k| fits(&along(k))))
        .map(along);
    let Some(out) = out else {
        // Turn along the whole first segment.
        return match follow_path_guarded(world, &path[..2], &away, observer, &mut stop)? {
            Followed::Reached => follow_path_guarded(world, &path[1..], cfg, observer, stop),
            other => Ok(other),
        };
    };
    // Out without turning (the start's heading), then on the spot to the next waypoint's.
    let rest: Vec<Se2<Global, Robot>> = std::iter::once(out)
        .chain(path[1..].iter().copied())
        .collect();
    follow_path_guarded(world, &rest, cfg, observer, stop)
}

/// Holds the robot still until the object is at rest (see [`RestConfig`]) or the timeout.
/// Returns the last observation and whether the object came to rest.
pub fn settle<W: World, O: Observer + ?Sized>(
    world: &mut W,
    dt_secs: f64,
    cfg: &RestConfig,
    observer: &mut O,
) -> Result<(Observation, bool), W::Error> {
    let window = (cfg.window_secs / dt_secs).ceil().max(1.0) as usize;
    let mut history: std::collections::VecDeque<Se2<Global, Object>> =
        std::collections::VecDeque::with_capacity(window + 1);
    let start = world.now_secs();
    loop {
        let obs = step(world, Action::stop(), dt_secs, observer)?;
        history.push_back(obs.object);
        if history.len() > window + 1 {
            history.pop_front();
        }
        if history.len() == window + 1 {
            let first = history[0];
            let still = history.iter().all(|p| {
                p.distance(&first) <= cfg.move_tol_m && p.angle_to(&first) <= cfg.turn_tol_rad
            });
            if still {
                return Ok((world.observe(), true));
            }
        }
        if world.now_secs() - start > cfg.timeout_secs {
            return Ok((world.observe(), false));
        }
    }
}
