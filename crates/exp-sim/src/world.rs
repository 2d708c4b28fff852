//! [`SimWorld`]: the object on its wheels, the robot, the obstacles, and the fixed-step solver.
//!
//! # One step (h = `dt_secs`)
//!
//! 1. The robot's velocity reference moves towards the command within the acceleration
//!    limits (robot frame).
//! 2. Contacts: robot-object, object-obstacles and robot-obstacles from parry2d contact
//!    manifolds, for shapes closer than the speculative margin only (a bounding-disc test
//!    against a cached list of nearby obstacles first).
//! 3. Velocity-level impulses, solved together by a fixed number of projected Gauss-Seidel
//!    passes in a fixed order, warm-started from the previous step:
//!    the robot's drive (its velocity servo, force- and torque-limited), each wheel's
//!    rolling row (|lambda| <= c_rr N h) and sideways row (swivel: kingpin friction over the
//!    trail, |lambda| <= min((tau_swivel + mu_lat N r_scrub) / d, mu_lat N) h; fixed:
//!    |lambda| <= mu_lat N h), then the contacts (normal lambda >= 0, speculative or soft;
//!    tangential |lambda_t| <= mu lambda_n). Every row with a zero target velocity is an exact
//!    coordinate minimisation of kinetic energy within its bounds, which is what gives real
//!    stiction and energy that never increases without input.
//! 4. Semi-implicit Euler for the poses, then the exact tractrix update of every caster
//!    heading from its mount's new velocity.
//!
//! No allocation happens per step once the buffers have grown to the largest contact count.

use std::f64::consts::PI;

use exp_core::na::{Isometry2, Point2, Vector2};
use exp_core::parry2d::bounding_volume::{Aabb, BoundingVolume};
use exp_core::parry2d::query::{
    ContactManifold, DefaultQueryDispatcher, PersistentQueryDispatcher,
};
use exp_core::parry2d::shape::SharedShape;
use exp_core::rng::{DetRng, rng_from_seed, substream_seed};
use exp_core::{Action, Footprint, Global, Map, Object, Observation, Robot, Se2, World};
use rand::RngExt as _;
use rand_distr::{Distribution, StandardNormal};

use crate::caster;
use crate::config::SimConfig;
use crate::error::{Error, Result};
use crate::spec::{ObjectSpec, WheelKind};

const OBJ: usize = 0;
const ROB: usize = 1;
const STATIC: usize = 2;
/// Obstacles within this distance of a body's bounding disc stay on its candidate list; the
/// list is rebuilt when the body has moved half of it.
const BROADPHASE_MARGIN_M: f64 = 0.3;
/// Gauss-Seidel stops early once no impulse changed by more than this in a pass, N s
/// (1e-6 N s over a 1 ms step is a 1 mN force, 1/2000 of the chair's rolling resistance).
const SOLVER_TOL_NS: f64 = 1e-6;
/// Thickness of the walls that stand for the map bounds.
const WALL_M: f64 = 1.0;

/// Which body touched an obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum BodyId {
    /// The pushed object.
    Object,
    /// The robot.
    Robot,
}

/// What was touched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ObstacleRef {
    /// `map.obstacles[i]`.
    Obstacle(usize),
    /// The map bounds.
    Bounds,
}

/// A body came into contact with an obstacle or the bounds (closer than
/// `contact.touch_tolerance_m`). A contact that persists is one event; it must separate by
/// three times the tolerance before touching again counts anew.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionEvent {
    /// Simulation time of the first touching step, seconds.
    pub time_secs: f64,
    /// Who touched.
    pub body: BodyId,
    /// What was touched.
    pub obstacle: ObstacleRef,
    /// Contact point, global frame.
    pub point: [f64; 2],
}

/// One contact point of the last step with the impulses the solver applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactReport {
    /// The body the normal points away from.
    pub body: BodyId,
    /// The other side: `None` for the robot-object contact (then `body` is the robot).
    pub obstacle: Option<ObstacleRef>,
    /// Contact point (midpoint of the two surface points), global frame.
    pub point: [f64; 2],
    /// Unit normal from `body` towards the other side, global frame.
    pub normal: [f64; 2],
    /// Signed distance between the surfaces at the start of the step (negative: overlap).
    pub distance_m: f64,
    /// Normal impulse, N s (>= 0).
    pub normal_impulse: f64,
    /// Tangential (friction) impulse along (-normal.y, normal.x), N s.
    pub tangent_impulse: f64,
}

#[derive(Debug, Clone, Copy)]
struct Wheel {
    /// Mount (kingpin or contact point) minus centre of mass, object frame.
    mount_com: Vector2<f64>,
    kind: WheelKind,
    trail_m: f64,
    /// Rolling direction, global frame (unit).
    heading: Vector2<f64>,
    /// Rolling direction of a fixed wheel, object frame.
    fixed_dir: Vector2<f64>,
    /// Largest rolling-resistance force, N.
    roll_max_n: f64,
    /// Largest sideways force, N.
    lat_max_n: f64,
    lam_roll: f64,
    lam_lat: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct Row {
    a: usize,
    b: usize,
    ja: [f64; 3],
    jb: [f64; 3],
    ma: [f64; 3],
    mb: [f64; 3],
    meff: f64,
    bias: f64,
    mass_scale: f64,
    impulse_scale: f64,
    mu: f64,
    lambda: f64,
}

impl Row {
    #[inline]
    fn solve(&mut self, vel: &mut [[f64; 3]; 3], lo: f64, hi: f64) -> f64 {
        let va = vel[self.a];
        let vb = vel[self.b];
        let jv = self.ja[0] * va[0]
            + self.ja[1] * va[1]
            + self.ja[2] * va[2]
            + self.jb[0] * vb[0]
            + self.jb[1] * vb[1]
            + self.jb[2] * vb[2];
        let dl = -self.meff * self.mass_scale * (jv + self.bias) - self.impulse_scale * self.lambda;
        let new = (self.lambda + dl).clamp(lo, hi);
        let d = new - self.lambda;
        self.lambda = new;
        let a = &mut vel[self.a];
        a[0] += self.ma[0] * d;
        a[1] += self.ma[1] * d;
        a[2] += self.ma[2] * d;
        let b = &mut vel[self.b];
        b[0] += self.mb[0] * d;
        b[1] += self.mb[1] * d;
        b[2] += self.mb[2] * d;
        d.abs()
    }
}

/// A wheel's rolling or sideways row: object only, fixed bounds, zero target velocity.
#[derive(Debug, Clone, Copy, Default)]
struct WheelRow {
    j: [f64; 3],
    m: [f64; 3],
    meff: f64,
    lim: f64,
    lambda: f64,
}

impl WheelRow {
    #[inline]
    fn solve(&mut self, v: &mut [f64; 3]) -> f64 {
        let jv = self.j[0] * v[0] + self.j[1] * v[1] + self.j[2] * v[2];
        let new = (self.lambda - self.meff * jv).clamp(-self.lim, self.lim);
        let d = new - self.lambda;
        self.lambda = new;
        v[0] += self.m[0] * d;
        v[1] += self.m[1] * d;
        v[2] += self.m[2] * d;
        d.abs()
    }
}

/// Contact bookkeeping alongside the rows: a normal row at `row`, its friction row at `row + 1`.
#[derive(Debug, Clone, Copy)]
struct ContactMeta {
    key: (u32, u32, u32, u32),
    row: u32,
    report: ContactReport,
}

#[derive(Debug, Clone)]
struct Part {
    local: Isometry2<f64>,
    shape: SharedShape,
}

#[derive(Debug, Clone)]
struct StaticShape {
    iso: Isometry2<f64>,
    shape: SharedShape,
    aabb: Aabb,
    source: ObstacleRef,
}

#[derive(Debug, Clone, Default)]
struct Broadphase {
    center: Vector2<f64>,
    valid: bool,
    candidates: Vec<u32>,
}

/// The simulated world: one object on wheels, one omnidirectional robot, static obstacles.
///
/// Implements [`exp_core::World`]: `command` sets the robot's velocity command (robot frame,
/// held until the next command), `advance(dt)` runs whole dynamics steps up to the requested
/// time (the dynamics step stays `dt_secs` whatever the caller's timestep), `observe` reports
/// the poses (with noise if configured). Same seed and same calls give a bit-identical run.
///
/// Poses are those of the object frame (its footprint origin) and the robot frame; internally
/// the object is integrated about its centre of mass.
#[derive(Debug, Clone)]
pub struct SimWorld {
    cfg: SimConfig,
    spec: ObjectSpec,
    h: f64,
    /// Centre-of-mass positions (object, robot, static).
    pos: [Vector2<f64>; 3],
    theta: [f64; 3],
    vel: [[f64; 3]; 3],
    inv_mass: [f64; 3],
    inv_inertia: [f64; 3],
    object_locked: bool,
    com_local: Vector2<f64>,
    wheels: Vec<Wheel>,
    loads_n: Vec<f64>,
    command: Action,
    robot_ref: [f64; 3],
    servo_lin: Vector2<f64>,
    servo_ang: f64,
    obj_parts: Vec<Part>,
    robot_parts: Vec<Part>,
    obj_radius: f64,
    robot_radius: f64,
    statics: Vec<StaticShape>,
    broadphase: [Broadphase; 2],
    rows: Vec<Row>,
    wheel_rows: Vec<WheelRow>,
    contacts: Vec<ContactMeta>,
    prev_contacts: Vec<(u32, u32, u32, u32, f64, f64)>,
    manifold: ContactManifold<(), ()>,
    /// Robot part x object part manifolds kept between steps (parry's coherent update).
    pair_manifolds: Vec<ContactManifold<(), ()>>,
    touching: Vec<(u8, ObstacleRef, f64, [f64; 2])>,
    touching_prev: Vec<(u8, ObstacleRef)>,
    events: Vec<CollisionEvent>,
    reports: Vec<ContactReport>,
    steps: u64,
    target_secs: f64,
    external: Option<(Vector2<f64>, Vector2<f64>)>,
    noise_rng: DetRng,
    observed: Observation,
    push_impulse: Vector2<f64>,
}

fn parts_of(footprint: &Footprint) -> Vec<Part> {
    let shape = footprint.shape();
    match shape.as_compound() {
        Some(c) => c
            .shapes()
            .iter()
            .map(|(iso, s)| Part {
                local: *iso,
                shape: s.clone(),
            })
            .collect(),
        None => vec![Part {
            local: Isometry2::identity(),
            shape,
        }],
    }
}

fn rot(theta: f64) -> (f64, f64) {
    theta.sin_cos()
}

#[inline]
fn rotate(sc: (f64, f64), v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(sc.1 * v.x - sc.0 * v.y, sc.0 * v.x + sc.1 * v.y)
}

#[inline]
fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

fn finite_pose<A, B>(what: &'static str, p: &Se2<A, B>) -> Result<()> {
    for v in p.to_array() {
        if !v.is_finite() {
            return Err(Error::NonFinite { what, value: v });
        }
    }
    Ok(())
}

impl SimWorld {
    /// A world with `spec` at the global origin, the robot 0.5 m behind it (facing +x),
    /// the obstacles and bounds of `map` (none: an unbounded empty floor), and `seed` for
    /// every random choice: caster angles (uniform), per-wheel friction variation and
    /// observation noise, each from its own substream so that turning noise on does not
    /// change the casters.
    #[allow(clippy::too_many_lines)] // one struct literal with its buffers; reads top to bottom
    pub fn new(spec: &ObjectSpec, map: Option<&Map>, cfg: SimConfig, seed: u64) -> Result<Self> {
        cfg.validate()?;
        spec.validate_as(&spec.name)?;
        if let Some(m) = map {
            m.validate()?;
        }
        let g = cfg.gravity_mps2;
        let loads_n = spec.wheel_loads(g);
        let mut friction_rng = rng_from_seed(substream_seed(seed, 1));
        let sigma = cfg.friction_variation;
        let mut factor = || {
            if sigma > 0.0 {
                let z: f64 = StandardNormal.sample(&mut friction_rng);
                (sigma * z).exp()
            } else {
                1.0
            }
        };
        let com_local = Vector2::new(spec.com[0], spec.com[1]);
        let wheels = spec
            .wheels
            .iter()
            .zip(&loads_n)
            .map(|(w, &n)| {
                let (c_rr, mu, tau) = (
                    w.rolling_resistance * factor(),
                    w.lateral_friction * factor(),
                    w.swivel_friction_nm * factor(),
                );
                let lat_max_n = match w.kind {
                    WheelKind::Swivel => {
                        ((tau + mu * n * w.scrub_radius_m) / w.trail_m).min(mu * n)
                    }
                    WheelKind::Fixed => mu * n,
                };
                let fixed_dir = Vector2::new(w.heading.cos(), w.heading.sin());
                Wheel {
                    mount_com: Vector2::new(w.mount[0], w.mount[1]) - com_local,
                    kind: w.kind,
                    trail_m: w.trail_m,
                    heading: fixed_dir,
                    fixed_dir,
                    roll_max_n: c_rr * n,
                    lat_max_n,
                    lam_roll: 0.0,
                    lam_lat: 0.0,
                }
            })
            .collect();

        let mut statics = Vec::new();
        if let Some(m) = map {
            for (i, o) in m.obstacles.iter().enumerate() {
                for (iso, shape) in o.shapes() {
                    let aabb = shape.compute_aabb(&iso);
                    statics.push(StaticShape {
                        iso,
                        shape,
                        aabb,
                        source: ObstacleRef::Obstacle(i),
                    });
                }
            }
            let [x0, y0] = m.bounds.min;
            let [x1, y1] = m.bounds.max;
            let (cx, cy) = (f64::midpoint(x0, x1), f64::midpoint(y0, y1));
            let (hx, hy) = ((x1 - x0) / 2.0 + WALL_M, (y1 - y0) / 2.0 + WALL_M);
            let t = WALL_M / 2.0;
            for (c, half) in [
                ([x0 - t, cy], [t, hy]),
                ([x1 + t, cy], [t, hy]),
                ([cx, y0 - t], [hx, t]),
                ([cx, y1 + t], [hx, t]),
            ] {
                let iso = Isometry2::translation(c[0], c[1]);
                let shape = SharedShape::cuboid(half[0], half[1]);
                let aabb = shape.compute_aabb(&iso);
                statics.push(StaticShape {
                    iso,
                    shape,
                    aabb,
                    source: ObstacleRef::Bounds,
                });
            }
        }
        let n_static = statics.len();
        let obj_radius = spec.footprint.bounding_radius();
        let robot_radius = cfg.robot.footprint.bounding_radius();
        let robot_x = -(obj_radius + robot_radius + 0.5);
        let h = cfg.dt_secs;
        let mut w = Self {
            h,
            pos: [com_local, Vector2::new(robot_x, 0.0), Vector2::zeros()],
            theta: [0.0; 3],
            vel: [[0.0; 3]; 3],
            inv_mass: [1.0 / spec.mass_kg, 1.0 / cfg.robot.mass_kg, 0.0],
            inv_inertia: [
                1.0 / spec.yaw_inertia_kgm2,
                1.0 / cfg.robot.yaw_inertia_kgm2,
                0.0,
            ],
            object_locked: false,
            com_local,
            wheels,
            loads_n,
            command: Action::stop(),
            robot_ref: [0.0; 3],
            servo_lin: Vector2::zeros(),
            servo_ang: 0.0,
            obj_parts: parts_of(&spec.footprint),
            robot_parts: parts_of(&cfg.robot.footprint),
            obj_radius,
            robot_radius,
            statics,
            broadphase: [
                Broadphase {
                    candidates: Vec::with_capacity(n_static),
                    ..Broadphase::default()
                },
                Broadphase {
                    candidates: Vec::with_capacity(n_static),
                    ..Broadphase::default()
                },
            ],
            rows: Vec::with_capacity(64),
            wheel_rows: Vec::with_capacity(2 * spec.wheels.len()),
            contacts: Vec::with_capacity(16),
            prev_contacts: Vec::with_capacity(16),
            manifold: ContactManifold::new(),
            pair_manifolds: (0..spec.footprint.parts.len() * cfg.robot.footprint.parts.len())
                .map(|_| ContactManifold::new())
                .collect(),
            touching: Vec::with_capacity(8),
            touching_prev: Vec::with_capacity(8),
            events: Vec::new(),
            reports: Vec::with_capacity(16),
            steps: 0,
            target_secs: 0.0,
            external: None,
            noise_rng: rng_from_seed(substream_seed(seed, 2)),
            observed: Observation {
                time_secs: 0.0,
                robot: Se2::identity(),
                object: Se2::identity(),
            },
            push_impulse: Vector2::zeros(),
            cfg,
            spec: spec.clone(),
        };
        let mut caster_rng = rng_from_seed(substream_seed(seed, 0));
        let angles: Vec<f64> = (0..w.spec.swivel_count())
            .map(|_| caster_rng.random_range(-PI..PI))
            .collect();
        w.set_caster_angles(&angles)?;
        w.refresh_observation();
        Ok(w)
    }

    /// The object description.
    #[must_use]
    pub fn spec(&self) -> &ObjectSpec {
        &self.spec
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// The robot's footprint (robot frame).
    #[must_use]
    pub fn robot_footprint(&self) -> Footprint {
        self.cfg.robot.footprint.clone()
    }

    /// Places the object (true pose of its frame), at rest. Caster angles relative to the
    /// object are kept.
    pub fn set_object_pose(&mut self, global_from_object: &Se2<Global, Object>) -> Result<()> {
        finite_pose("object pose", global_from_object)?;
        let angles = self.caster_angles();
        let th = global_from_object.theta();
        self.theta[OBJ] = th;
        self.pos[OBJ] = global_from_object.position().coords + rotate(rot(th), self.com_local);
        self.vel[OBJ] = [0.0; 3];
        self.broadphase[0].valid = false;
        self.set_caster_angles(&angles)?;
        self.refresh_observation();
        Ok(())
    }

    /// Places the robot (true pose), at rest, with its velocity reference reset to zero.
    /// The current command stays in force.
    pub fn set_robot_pose(&mut self, global_from_robot: &Se2<Global, Robot>) -> Result<()> {
        finite_pose("robot pose", global_from_robot)?;
        self.theta[ROB] = global_from_robot.theta();
        self.pos[ROB] = global_from_robot.position().coords;
        self.vel[ROB] = [0.0; 3];
        self.robot_ref = [0.0; 3];
        self.servo_lin = Vector2::zeros();
        self.servo_ang = 0.0;
        self.broadphase[1].valid = false;
        self.refresh_observation();
        Ok(())
    }

    /// Sets the object's velocity: centre-of-mass velocity (global, m/s) and yaw rate (rad/s).
    pub fn set_object_velocity(&mut self, v_global_mps: [f64; 2], omega_radps: f64) -> Result<()> {
        for (what, v) in [
            ("object vx", v_global_mps[0]),
            ("object vy", v_global_mps[1]),
            ("object yaw rate", omega_radps),
        ] {
            if !v.is_finite() {
                return Err(Error::NonFinite { what, value: v });
            }
        }
        if !self.object_locked {
            self.vel[OBJ] = [v_global_mps[0], v_global_mps[1], omega_radps];
        }
        Ok(())
    }

    /// Swivel angles of the swivel casters (in the order of the object file, fixed wheels
    /// skipped), radians in the object frame: the direction each wheel rolls along, so 0 means
    /// aligned for motion along the object's +x (the contact trails behind the kingpin).
    #[must_use]
    pub fn caster_angles(&self) -> Vec<f64> {
        let th = self.theta[OBJ];
        self.wheels
            .iter()
            .filter(|w| w.kind == WheelKind::Swivel)
            .map(|w| exp_core::wrap_angle(w.heading.y.atan2(w.heading.x) - th))
            .collect()
    }

    /// Sets the swivel angles (see [`SimWorld::caster_angles`]); one per swivel caster.
    pub fn set_caster_angles(&mut self, angles: &[f64]) -> Result<()> {
        let expected = self.spec.swivel_count();
        if angles.len() != expected {
            return Err(Error::CasterCount {
                expected,
                got: angles.len(),
            });
        }
        if let Some(&bad) = angles.iter().find(|a| !a.is_finite()) {
            return Err(Error::NonFinite {
                what: "caster angle",
                value: bad,
            });
        }
        let sc = rot(self.theta[OBJ]);
        let mut it = angles.iter();
        for w in &mut self.wheels {
            let dir = match w.kind {
                WheelKind::Swivel => {
                    let a = it.next().copied().unwrap_or(0.0);
                    Vector2::new(a.cos(), a.sin())
                }
                WheelKind::Fixed => w.fixed_dir,
            };
            w.heading = rotate(sc, dir);
            w.lam_roll = 0.0;
            w.lam_lat = 0.0;
        }
        Ok(())
    }

    /// Holds the object fixed in place (infinite mass) or releases it. For tests of the
    /// robot's contact (pushing an immovable object) and for using the object as an obstacle.
    pub fn set_object_locked(&mut self, locked: bool) {
        self.object_locked = locked;
        if locked {
            self.inv_mass[OBJ] = 0.0;
            self.inv_inertia[OBJ] = 0.0;
            self.vel[OBJ] = [0.0; 3];
        } else {
            self.inv_mass[OBJ] = 1.0 / self.spec.mass_kg;
            self.inv_inertia[OBJ] = 1.0 / self.spec.yaw_inertia_kgm2;
        }
    }

    /// Applies a constant external force (global frame, N) at a point given in the object
    /// frame, from now until cleared: a hand pushing, a disturbance, a test probe.
    pub fn set_external_force(
        &mut self,
        force_global_n: [f64; 2],
        point_in_object: [f64; 2],
    ) -> Result<()> {
        for (what, v) in [
            ("force x", force_global_n[0]),
            ("force y", force_global_n[1]),
            ("force point x", point_in_object[0]),
            ("force point y", point_in_object[1]),
        ] {
            if !v.is_finite() {
                return Err(Error::NonFinite { what, value: v });
            }
        }
        self.external = Some((
            Vector2::new(force_global_n[0], force_global_n[1]),
            Vector2::new(point_in_object[0], point_in_object[1]) - self.com_local,
        ));
        Ok(())
    }

    /// Removes the external force.
    pub fn clear_external_force(&mut self) {
        self.external = None;
    }

    /// The object's true pose.
    #[must_use]
    pub fn object_pose(&self) -> Se2<Global, Object> {
        let th = self.theta[OBJ];
        let o = self.pos[OBJ] - rotate(rot(th), self.com_local);
        Se2::new_unchecked(o.x, o.y, th)
    }

    /// The robot's true pose.
    #[must_use]
    pub fn robot_pose(&self) -> Se2<Global, Robot> {
        Se2::new_unchecked(self.pos[ROB].x, self.pos[ROB].y, self.theta[ROB])
    }

    /// Object centre-of-mass velocity (global, m/s) and yaw rate (rad/s).
    #[must_use]
    pub fn object_velocity(&self) -> ([f64; 2], f64) {
        let v = self.vel[OBJ];
        ([v[0], v[1]], v[2])
    }

    /// Robot velocity (global, m/s) and yaw rate (rad/s).
    #[must_use]
    pub fn robot_velocity(&self) -> ([f64; 2], f64) {
        let v = self.vel[ROB];
        ([v[0], v[1]], v[2])
    }

    /// The object's kinetic energy, J.
    #[must_use]
    pub fn object_kinetic_energy(&self) -> f64 {
        let v = self.vel[OBJ];
        0.5 * self.spec.mass_kg * (v[0] * v[0] + v[1] * v[1])
            + 0.5 * self.spec.yaw_inertia_kgm2 * v[2] * v[2]
    }

    /// Static normal load of each wheel (object-file order), N.
    #[must_use]
    pub fn wheel_loads(&self) -> &[f64] {
        &self.loads_n
    }

    /// Simulated time, seconds (whole dynamics steps).
    #[must_use]
    pub fn time_secs(&self) -> f64 {
        self.steps as f64 * self.h
    }

    /// Dynamics steps taken.
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The command in force.
    #[must_use]
    pub fn current_command(&self) -> Action {
        self.command
    }

    /// Every collision event so far, in time order.
    #[must_use]
    pub fn collisions(&self) -> &[CollisionEvent] {
        &self.events
    }

    /// The number of collision events so far.
    #[must_use]
    pub fn collision_count(&self) -> usize {
        self.events.len()
    }

    /// The contact points of the last step and their impulses.
    #[must_use]
    pub fn contacts(&self) -> &[ContactReport] {
        &self.reports
    }

    /// The force the robot exerted on the object during the last step (impulse / h), global, N.
    #[must_use]
    pub fn robot_push_force(&self) -> [f64; 2] {
        let f = self.push_impulse / self.h;
        [f.x, f.y]
    }

    /// Whether the object is at rest (speed and yaw rate below the rest thresholds).
    #[must_use]
    pub fn object_at_rest(&self) -> bool {
        let v = self.vel[OBJ];
        v[0].hypot(v[1]) < self.cfg.rest.linear_mps && v[2].abs() < self.cfg.rest.angular_radps
    }

    /// Whether the object and the robot are both at rest and the robot is commanded to stop.
    #[must_use]
    pub fn at_rest(&self) -> bool {
        let v = self.vel[ROB];
        self.object_at_rest()
            && v[0].hypot(v[1]) < self.cfg.rest.linear_mps
            && v[2].abs() < self.cfg.rest.angular_radps
            && self.robot_ref == [0.0; 3]
            && self.command == Action::stop()
    }

    /// Commands the robot to stop and runs until everything rests or `max_secs` more seconds
    /// have passed (checked every 10 ms). Returns whether it came to rest.
    pub fn run_until_rest(&mut self, max_secs: f64) -> Result<bool> {
        if !max_secs.is_finite() {
            return Err(Error::NonFinite {
                what: "max_secs",
                value: max_secs,
            });
        }
        self.command = Action::stop();
        let end = self.time_secs() + max_secs;
        while !self.at_rest() {
            if self.time_secs() >= end - 0.5 * self.h {
                return Ok(false);
            }
            self.advance_by((end - self.time_secs()).min(0.01))?;
        }
        Ok(true)
    }

    /// Lets `dt_secs` pass: whole dynamics steps up to the accumulated requested time.
    pub fn advance_by(&mut self, dt_secs: f64) -> Result<()> {
        if !dt_secs.is_finite() {
            return Err(Error::NonFinite {
                what: "dt_secs",
                value: dt_secs,
            });
        }
        if dt_secs < 0.0 {
            return Err(Error::NegativeDuration {
                what: "dt_secs",
                secs: dt_secs,
            });
        }
        self.target_secs += dt_secs;
        // A step counts once the target is within a millionth of a step of it, so that
        // sums like 100 x 0.01 s land on whole steps despite rounding.
        let target = (self.target_secs / self.h + 1e-6).floor() as u64;
        while self.steps < target {
            self.step();
        }
        self.refresh_observation();
        Ok(())
    }

    /// Runs exactly `n` dynamics steps.
    pub fn step_n(&mut self, n: u64) {
        for _ in 0..n {
            self.step();
        }
        self.target_secs = self.time_secs();
        self.refresh_observation();
    }

    fn refresh_observation(&mut self) {
        let mut object = self.object_pose();
        let mut robot = self.robot_pose();
        let noise = self.cfg.observation_noise;
        if noise.position_std_m > 0.0 || noise.yaw_std_rad > 0.0 {
            let rng = &mut self.noise_rng;
            let mut n = || -> f64 { StandardNormal.sample(rng) };
            let (s, a) = (noise.position_std_m, noise.yaw_std_rad);
            object = Se2::new_unchecked(
                object.x() + s * n(),
                object.y() + s * n(),
                object.theta() + a * n(),
            );
            robot = Se2::new_unchecked(
                robot.x() + s * n(),
                robot.y() + s * n(),
                robot.theta() + a * n(),
            );
        }
        self.observed = Observation {
            time_secs: self.time_secs(),
            robot,
            object,
        };
    }

    /// One dynamics step.
    #[allow(clippy::too_many_lines)] // the step's phases in their order; splitting hides it
    fn step(&mut self) {
        let h = self.h;
        self.update_robot_reference();
        let sc_obj = rot(self.theta[OBJ]);
        let sc_rob = rot(self.theta[ROB]);

        // External force (explicit, before the constraint solve).
        if let Some((f, r_local)) = self.external
            && !self.object_locked
        {
            let r = rotate(sc_obj, r_local);
            let v = &mut self.vel[OBJ];
            v[0] += f.x * h * self.inv_mass[OBJ];
            v[1] += f.y * h * self.inv_mass[OBJ];
            v[2] += cross(r, f) * h * self.inv_inertia[OBJ];
        }

        self.rows.clear();
        self.contacts.clear();
        self.touching.clear();
        self.generate_contacts(sc_obj, sc_rob);
        self.detect_collisions();

        // Warm start: the robot's drive, contacts, then the wheels (kept only if they do not
        // add kinetic energy to the object, so energy is monotone without input).
        let m_r = 1.0 / self.inv_mass[ROB];
        {
            let v = &mut self.vel[ROB];
            v[0] += self.servo_lin.x / m_r;
            v[1] += self.servo_lin.y / m_r;
            v[2] += self.servo_ang * self.inv_inertia[ROB];
        }
        for r in &self.rows {
            let d = r.lambda;
            let a = &mut self.vel[r.a];
            a[0] += r.ma[0] * d;
            a[1] += r.ma[1] * d;
            a[2] += r.ma[2] * d;
            let b = &mut self.vel[r.b];
            b[0] += r.mb[0] * d;
            b[1] += r.mb[1] * d;
            b[2] += r.mb[2] * d;
        }
        let contact_rows = self.rows.len();
        self.wheel_rows.clear();
        if !self.object_locked {
            self.build_wheel_rows(sc_obj);
        }
        let ke0 = self.object_ke_from(self.vel[OBJ]);
        let v_before = self.vel[OBJ];
        {
            let v = &mut self.vel[OBJ];
            for r in &self.wheel_rows {
                v[0] += r.m[0] * r.lambda;
                v[1] += r.m[1] * r.lambda;
                v[2] += r.m[2] * r.lambda;
            }
        }
        if self.object_ke_from(self.vel[OBJ]) > ke0 {
            self.vel[OBJ] = v_before;
            for r in &mut self.wheel_rows {
                r.lambda = 0.0;
            }
        }

        // Projected Gauss-Seidel in a fixed order: drive, wheel rolling rows, wheel sideways
        // rows, contacts (friction then normal, so non-penetration has the last word).
        let v_des = rotate(sc_rob, Vector2::new(self.robot_ref[0], self.robot_ref[1]));
        let f_lim = self.cfg.robot.max_force_n * h;
        let t_lim = self.cfg.robot.max_torque_nm * h;
        let i_r = 1.0 / self.inv_inertia[ROB];
        for _ in 0..self.cfg.solver_iterations {
            // Largest impulse change of this pass: once below SOLVER_TOL_NS the pass changed
            // nothing that matters and the remaining passes are skipped (deterministic: it
            // depends on the state only).
            let mut change: f64 = 0.0;
            // The drive: a 2-D impulse within a disc (isotropic force limit) and a torque.
            {
                let v = &mut self.vel[ROB];
                let p_new = self.servo_lin + m_r * (v_des - Vector2::new(v[0], v[1]));
                let n = p_new.norm();
                let p_new = if n > f_lim {
                    p_new * (f_lim / n)
                } else {
                    p_new
                };
                let d = p_new - self.servo_lin;
                self.servo_lin = p_new;
                v[0] += d.x / m_r;
                v[1] += d.y / m_r;
                let a_new =
                    (self.servo_ang + i_r * (self.robot_ref[2] - v[2])).clamp(-t_lim, t_lim);
                v[2] += (a_new - self.servo_ang) / i_r;
                change = change
                    .max(d.x.abs())
                    .max(d.y.abs())
                    .max((a_new - self.servo_ang).abs());
                self.servo_ang = a_new;
            }
            // Wheels: all rolling rows, then all sideways rows (rows come in pairs).
            {
                let mut v = self.vel[OBJ];
                for r in self.wheel_rows.iter_mut().step_by(2) {
                    change = change.max(r.solve(&mut v));
                }
                for r in self.wheel_rows.iter_mut().skip(1).step_by(2) {
                    change = change.max(r.solve(&mut v));
                }
                self.vel[OBJ] = v;
            }
            let mut i = 0;
            while i < contact_rows {
                let ln = self.rows[i].lambda;
                let t = &mut self.rows[i + 1];
                let lim = t.mu * ln;
                change = change.max(t.solve(&mut self.vel, -lim, lim));
                change = change.max(self.rows[i].solve(&mut self.vel, 0.0, f64::INFINITY));
                i += 2;
            }
            if change < SOLVER_TOL_NS {
                break;
            }
        }

        // The friction rows above were bounded by the normal impulse of the previous pass;
        // project them once more onto the final cone so |lambda_t| <= mu lambda_n holds exactly.
        let mut i = 0;
        while i < contact_rows {
            let lim = self.rows[i + 1].mu * self.rows[i].lambda;
            let t = &mut self.rows[i + 1];
            let clamped = t.lambda.clamp(-lim, lim);
            let d = clamped - t.lambda;
            if d != 0.0 {
                t.lambda = clamped;
                let (a, b, ma, mb) = (t.a, t.b, t.ma, t.mb);
                for k in 0..3 {
                    self.vel[a][k] += ma[k] * d;
                    self.vel[b][k] += mb[k] * d;
                }
            }
            i += 2;
        }

        // Keep impulses for the next step's warm start and for the reports.
        self.prev_contacts.clear();
        self.reports.clear();
        self.push_impulse = Vector2::zeros();
        for c in &self.contacts {
            let (ln, lt) = (
                self.rows[c.row as usize].lambda,
                self.rows[c.row as usize + 1].lambda,
            );
            self.prev_contacts
                .push((c.key.0, c.key.1, c.key.2, c.key.3, ln, lt));
            let mut rep = c.report;
            rep.normal_impulse = ln;
            rep.tangent_impulse = lt;
            if rep.obstacle.is_none() {
                let n = Vector2::new(rep.normal[0], rep.normal[1]);
                let t = Vector2::new(-n.y, n.x);
                self.push_impulse += n * ln + t * lt;
            }
            self.reports.push(rep);
        }
        for (w, r) in self.wheels.iter_mut().zip(self.wheel_rows.chunks_exact(2)) {
            w.lam_roll = r[0].lambda;
            w.lam_lat = r[1].lambda;
        }

        // Semi-implicit Euler.
        for b in [OBJ, ROB] {
            let v = self.vel[b];
            self.pos[b].x += v[0] * h;
            self.pos[b].y += v[1] * h;
            self.theta[b] += v[2] * h;
        }
        if self.theta[OBJ].abs() > PI {
            self.theta[OBJ] = exp_core::wrap_angle(self.theta[OBJ]);
        }
        if self.theta[ROB].abs() > PI {
            self.theta[ROB] = exp_core::wrap_angle(self.theta[ROB]);
        }

        // Casters follow their mounts (exact tractrix); fixed wheels turn with the body.
        let sc = rot(self.theta[OBJ]);
        let v = self.vel[OBJ];
        for w in &mut self.wheels {
            match w.kind {
                WheelKind::Fixed => w.heading = rotate(sc, w.fixed_dir),
                WheelKind::Swivel => {
                    let r = rotate(sc, w.mount_com);
                    let va = Vector2::new(v[0] - v[2] * r.y, v[1] + v[2] * r.x);
                    let speed = va.norm();
                    let s = speed * h;
                    if s > 1e-15 {
                        w.heading = caster::align(w.heading, va / speed, s, w.trail_m);
                    }
                }
            }
        }
        self.steps += 1;
    }

    fn object_ke_from(&self, v: [f64; 3]) -> f64 {
        0.5 * self.spec.mass_kg * (v[0] * v[0] + v[1] * v[1])
            + 0.5 * self.spec.yaw_inertia_kgm2 * v[2] * v[2]
    }

    fn update_robot_reference(&mut self) {
        let rc = &self.cfg.robot;
        let h = self.h;
        let (mut vx, mut vy) = (self.command.vx, self.command.vy);
        let sp = vx.hypot(vy);
        if sp > rc.max_speed_mps {
            vx *= rc.max_speed_mps / sp;
            vy *= rc.max_speed_mps / sp;
        }
        let w = self
            .command
            .vtheta
            .clamp(-rc.max_yaw_rate_radps, rc.max_yaw_rate_radps);
        // The reference is kept in the robot frame: the command is.
        let (dx, dy) = (vx - self.robot_ref[0], vy - self.robot_ref[1]);
        let dn = dx.hypot(dy);
        let lim = rc.max_accel_mps2 * h;
        if dn > lim {
            self.robot_ref[0] += dx * lim / dn;
            self.robot_ref[1] += dy * lim / dn;
        } else {
            self.robot_ref[0] = vx;
            self.robot_ref[1] = vy;
        }
        let dw = w - self.robot_ref[2];
        let wl = rc.max_yaw_accel_radps2 * h;
        self.robot_ref[2] += dw.clamp(-wl, wl);
    }

    fn build_wheel_rows(&mut self, sc_obj: (f64, f64)) {
        self.wheel_rows.clear();
        let (im, ii) = (self.inv_mass[OBJ], self.inv_inertia[OBJ]);
        let h = self.h;
        for w in &self.wheels {
            let e = w.heading;
            let n = Vector2::new(-e.y, e.x);
            let r_mount = rotate(sc_obj, w.mount_com);
            let r_c = r_mount - e * w.trail_m;
            for (dir, max, lam) in [(e, w.roll_max_n, w.lam_roll), (n, w.lat_max_n, w.lam_lat)] {
                let ja = [dir.x, dir.y, cross(r_c, dir)];
                let ma = [ja[0] * im, ja[1] * im, ja[2] * ii];
                let k = ja[0] * ma[0] + ja[1] * ma[1] + ja[2] * ma[2];
                let lim = max * h;
                self.wheel_rows.push(WheelRow {
                    j: ja,
                    m: ma,
                    meff: 1.0 / k,
                    lim,
                    lambda: lam.clamp(-lim, lim),
                });
            }
        }
    }

    fn generate_contacts(&mut self, sc_obj: (f64, f64), sc_rob: (f64, f64)) {
        let margin = self.cfg.contact.speculative_margin_m;
        let th_o = self.theta[OBJ];
        let origin_o = self.pos[OBJ] - rotate(sc_obj, self.com_local);
        let iso_o = Isometry2::new(origin_o, th_o);
        let iso_r = Isometry2::new(self.pos[ROB], self.theta[ROB]);
        let _ = sc_rob;

        // Robot-object.
        if (self.pos[ROB] - origin_o).norm() <= self.robot_radius + self.obj_radius + margin {
            let n_obj = self.obj_parts.len();
            for ir in 0..self.robot_parts.len() {
                for io in 0..n_obj {
                    let pos1 = iso_r * self.robot_parts[ir].local;
                    let pos2 = iso_o * self.obj_parts[io].local;
                    let s1 = self.robot_parts[ir].shape.clone();
                    let s2 = self.obj_parts[io].shape.clone();
                    let key = (0, ir as u32, io as u32, 0);
                    let slot = ir * n_obj + io;
                    std::mem::swap(&mut self.manifold, &mut self.pair_manifolds[slot]);
                    self.add_manifold(&pos1, &s1, &pos2, &s2, ROB, OBJ, None, key, true);
                    std::mem::swap(&mut self.manifold, &mut self.pair_manifolds[slot]);
                }
            }
        } else {
            for m in &mut self.pair_manifolds {
                m.clear();
            }
        }

        // Each body against nearby obstacles.
        for (bi, body) in [(0usize, OBJ), (1usize, ROB)] {
            if self.statics.is_empty() {
                break;
            }
            let (origin, radius, iso) = if body == OBJ {
                (origin_o, self.obj_radius, iso_o)
            } else {
                (self.pos[ROB], self.robot_radius, iso_r)
            };
            self.refresh_broadphase(bi, origin, radius);
            let reach = radius + margin;
            let bb = Aabb::new(
                Point2::new(origin.x - reach, origin.y - reach),
                Point2::new(origin.x + reach, origin.y + reach),
            );
            for c in 0..self.broadphase[bi].candidates.len() {
                let si = self.broadphase[bi].candidates[c] as usize;
                if !self.statics[si].aabb.intersects(&bb) {
                    continue;
                }
                let n_parts = if body == OBJ {
                    self.obj_parts.len()
                } else {
                    self.robot_parts.len()
                };
                for ip in 0..n_parts {
                    let part = if body == OBJ {
                        &self.obj_parts[ip]
                    } else {
                        &self.robot_parts[ip]
                    };
                    let pos1 = iso * part.local;
                    let s1 = part.shape.clone();
                    let st = &self.statics[si];
                    let (pos2, s2, src) = (st.iso, st.shape.clone(), st.source);
                    let key = (1 + bi as u32, ip as u32, si as u32, 0);
                    self.add_manifold(&pos1, &s1, &pos2, &s2, body, STATIC, Some(src), key, false);
                }
            }
        }
    }

    fn refresh_broadphase(&mut self, bi: usize, origin: Vector2<f64>, radius: f64) {
        let bp = &mut self.broadphase[bi];
        if bp.valid && (origin - bp.center).norm() < 0.5 * BROADPHASE_MARGIN_M {
            return;
        }
        bp.valid = true;
        bp.center = origin;
        bp.candidates.clear();
        let reach = radius + BROADPHASE_MARGIN_M + self.cfg.contact.speculative_margin_m;
        let bb = Aabb::new(
            Point2::new(origin.x - reach, origin.y - reach),
            Point2::new(origin.x + reach, origin.y + reach),
        );
        for (i, s) in self.statics.iter().enumerate() {
            if s.aabb.intersects(&bb) {
                bp.candidates.push(i as u32);
            }
        }
    }

    #[allow(clippy::too_many_arguments, clippy::too_many_lines)]
    fn add_manifold(
        &mut self,
        pos1: &Isometry2<f64>,
        s1: &SharedShape,
        pos2: &Isometry2<f64>,
        s2: &SharedShape,
        a: usize,
        b: usize,
        obstacle: Option<ObstacleRef>,
        key: (u32, u32, u32, u32),
        coherent: bool,
    ) {
        let cc = self.cfg.contact;
        let pos12 = pos1.inv_mul(pos2);
        // A persistent pair first tries parry's coherent update (valid while the normal turns
        // by less than 1 degree and the contact points move by less than 1 mm).
        let updated = coherent && self.manifold.try_update_contacts(&pos12);
        if !updated {
            self.manifold.clear();
            let computed = DefaultQueryDispatcher.contact_manifold_convex_convex(
                &pos12,
                s1.as_ref(),
                s2.as_ref(),
                None,
                None,
                cc.speculative_margin_m,
                &mut self.manifold,
            );
            if computed.is_err() {
                return;
            }
        }
        if self
            .manifold
            .points
            .iter()
            .all(|p| p.dist > cc.speculative_margin_m)
        {
            return;
        }
        let n = pos1.rotation * self.manifold.local_n1;
        let t = Vector2::new(-n.y, n.x);
        let h = self.h;
        // Soft contact coefficients (Box2D v3): stiffness and damping for penetration recovery.
        let omega = 2.0 * PI * cc.contact_hertz;
        let a1 = 2.0 * cc.damping_ratio + h * omega;
        let a2 = h * omega * a1;
        let a3 = 1.0 / (1.0 + a2);
        let bias_rate = omega / a1;
        let mu = if obstacle.is_some() {
            cc.obstacle_friction
        } else {
            cc.robot_object_friction
        };
        for k in 0..self.manifold.points.len() {
            let tc = self.manifold.points[k];
            let p1 = pos1 * tc.local_p1;
            let p2 = pos2 * tc.local_p2;
            let p = Vector2::new(0.5 * (p1.x + p2.x), 0.5 * (p1.y + p2.y));
            let dist = tc.dist;
            let ra = p - self.pos[a];
            let rb = p - self.pos[b];
            let key = (key.0, key.1 | (tc.fid1.0 << 8), key.2, key.3 | tc.fid2.0);
            let (mut ln, mut lt) = (0.0, 0.0);
            if let Some(pc) = self
                .prev_contacts
                .iter()
                .find(|c| (c.0, c.1, c.2, c.3) == key)
            {
                ln = pc.4;
                lt = pc.5;
            }
            let row_index = self.rows.len() as u32;
            for (dir, is_normal) in [(n, true), (t, false)] {
                let ja = [-dir.x, -dir.y, -cross(ra, dir)];
                let jb = [dir.x, dir.y, cross(rb, dir)];
                let ma = [
                    ja[0] * self.inv_mass[a],
                    ja[1] * self.inv_mass[a],
                    ja[2] * self.inv_inertia[a],
                ];
                let mb = [
                    jb[0] * self.inv_mass[b],
                    jb[1] * self.inv_mass[b],
                    jb[2] * self.inv_inertia[b],
                ];
                let k = ja[0] * ma[0]
                    + ja[1] * ma[1]
                    + ja[2] * ma[2]
                    + jb[0] * mb[0]
                    + jb[1] * mb[1]
                    + jb[2] * mb[2];
                let meff = if k > 0.0 { 1.0 / k } else { 0.0 };
                let (bias, mass_scale, impulse_scale) = if !is_normal {
                    (0.0, 1.0, 0.0)
                } else if dist > 0.0 {
                    (dist / h, 1.0, 0.0)
                } else {
                    ((bias_rate * dist).max(-cc.max_push_out_mps), a2 * a3, a3)
                };
                self.rows.push(Row {
                    a,
                    b,
                    ja,
                    jb,
                    ma,
                    mb,
                    meff,
                    bias,
                    mass_scale,
                    impulse_scale,
                    mu,
                    lambda: if is_normal { ln } else { lt },
                });
            }
            let body = if a == OBJ {
                BodyId::Object
            } else {
                BodyId::Robot
            };
            self.contacts.push(ContactMeta {
                key,
                row: row_index,
                report: ContactReport {
                    body,
                    obstacle,
                    point: [p.x, p.y],
                    normal: [n.x, n.y],
                    distance_m: dist,
                    normal_impulse: 0.0,
                    tangent_impulse: 0.0,
                },
            });
            if let Some(src) = obstacle {
                self.touching.push((a as u8, src, dist, [p.x, p.y]));
            }
        }
    }

    /// New touching (body, obstacle) pairs become collision events.
    fn detect_collisions(&mut self) {
        let tol = self.cfg.contact.touch_tolerance_m;
        let t = self.time_secs() + self.h;
        let mut now: Vec<(u8, ObstacleRef)> = std::mem::take(&mut self.touching_prev);
        let prev_len = now.len();
        // `now` holds the previous set in [..prev_len]; survivors and new pairs go after it.
        for i in 0..self.touching.len() {
            let (b, src, dist, p) = self.touching[i];
            let was = now[..prev_len].contains(&(b, src));
            let touching = dist <= if was { 3.0 * tol } else { tol };
            if !touching || now[prev_len..].contains(&(b, src)) {
                continue;
            }
            if !was {
                self.events.push(CollisionEvent {
                    time_secs: t,
                    body: if b as usize == OBJ {
                        BodyId::Object
                    } else {
                        BodyId::Robot
                    },
                    obstacle: src,
                    point: p,
                });
            }
            now.push((b, src));
        }
        now.drain(..prev_len);
        self.touching_prev = now;
    }
}

impl World for SimWorld {
    type Error = Error;

    fn observe(&self) -> Observation {
        self.observed
    }

    fn command(&mut self, action: Action) {
        // Non-finite commands cannot be built through `Action::new`; a hand-built one is
        // treated as stop rather than poisoning the state.
        self.command = if action.to_array().iter().all(|v| v.is_finite()) {
            action
        } else {
            Action::stop()
        };
    }

    fn advance(&mut self, dt_secs: f64) -> Result<()> {
        self.advance_by(dt_secs)
    }
}
