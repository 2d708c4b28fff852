//! Independent re-checking of plans, with the brute-force reference [`Map::collides_shape`]
//! and its own trajectory subdivision rather than the planner's accelerated checker.
//!
//! Tests use it to confirm that what the planner returns is collision-free; execution can
//! use it to re-check the rest of a plan. It is deliberately simple and slow.

use std::f64::consts::FRAC_PI_2;

use exp_core::na::{Isometry2, Point2};
use exp_core::parry2d::shape::SharedShape;
use exp_core::{Global, Library, Map, Object, Robot, Se2, SigmaParams};

use crate::planner::{ExpRrtConfig, Plan, PlanStep};
use crate::transit::{transit_allowances, transit_allowed_at};

/// What the re-check uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerifyConfig {
    /// Largest motion of any footprint point between two checked poses, metres.
    pub step_m: f64,
    /// Sigma point spread.
    pub sigma: SigmaParams,
    /// Check the sigma points (else the mean only).
    pub check_sigma_points: bool,
    /// With `check_sigma_points`, also the 20 more points of their ellipsoid (see
    /// [`ExpRrtConfig::sigma_surface`]).
    pub sigma_surface: bool,
    /// Added to each step's expected distribution before its sigma points are checked
    /// (see [`ExpRrtConfig::outcome_floor_std`]).
    pub outcome_floor_std: [f64; 3],
    /// The clearance transits keep from the object, metres (see
    /// [`crate::transit::TransitConfig::object_clearance_m`]).
    pub object_clearance_m: f64,
    /// The clearance transits keep from the map's obstacles, metres (see
    /// [`crate::transit::TransitConfig::obstacle_clearance_m`]).
    pub obstacle_clearance_m: f64,
    /// The clearance the robot keeps from the obstacles along each push, metres (see
    /// [`ExpRrtConfig::push_robot_clearance_m`]).
    pub push_robot_clearance_m: f64,
    /// Goal tolerances: metres and radians.
    pub goal_tolerance: (f64, f64),
}

impl From<&ExpRrtConfig> for VerifyConfig {
    fn from(c: &ExpRrtConfig) -> Self {
        Self {
            step_m: c.collision_step_m,
            sigma: c.sigma,
            check_sigma_points: c.check_sigma_points,
            sigma_surface: c.sigma_surface,
            outcome_floor_std: c.outcome_floor_std,
            object_clearance_m: c.transit.object_clearance_m,
            obstacle_clearance_m: c.transit.obstacle_clearance_m,
            push_robot_clearance_m: c.push_robot_clearance_m,
            goal_tolerance: (c.goal_tolerance_m, c.goal_tolerance_rad),
        }
    }
}

/// A problem found in a plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Violation {
    /// The step names an experience the library does not have.
    #[error("step {step}: experience {experience} is not in the library")]
    UnknownExperience {
        /// Step index.
        step: usize,
        /// The experience id.
        experience: u32,
    },
    /// The step's trajectories or expected distribution are not its experience replayed
    /// from its start pose.
    #[error("step {step}: {what} does not match the experience replayed from the step's start")]
    NotTheReplay {
        /// Step index.
        step: usize,
        /// Which part.
        what: &'static str,
    },
    /// A step does not start where the previous one is expected to end.
    #[error("step {step} does not start at the previous step's expected final pose")]
    Discontinuous {
        /// Step index.
        step: usize,
    },
    /// The object at a sigma point collides.
    #[error("step {step}: the object at sigma point {point} collides")]
    SigmaPoint {
        /// Step index.
        step: usize,
        /// Sigma point index (0 is the mean).
        point: usize,
    },
    /// The object at a point of the sigma points' ellipsoid between them collides (with
    /// [`VerifyConfig::sigma_surface`]).
    #[error("step {step}: the object at point {point} of the sigma ellipsoid collides")]
    SurfacePoint {
        /// Step index.
        step: usize,
        /// Index in [`exp_core::PoseGaussian::surface_points`] (6-25).
        point: usize,
    },
    /// A footprint collides along the push.
    #[error("step {step}: the {who} collides along the push near sample {sample}")]
    Sweep {
        /// Step index.
        step: usize,
        /// `object` or `robot`.
        who: &'static str,
        /// The sequence sample the colliding pose follows.
        sample: usize,
    },
    /// The transit collides with an obstacle or cuts into the object.
    #[error("step {step}: transit segment {segment} {what}")]
    Transit {
        /// Step index.
        step: usize,
        /// Segment index.
        segment: usize,
        /// What it hits.
        what: &'static str,
    },
    /// The transit does not connect where the robot is to where the push starts.
    #[error("step {step}: the transit does not lead from the robot's pose to the push start")]
    TransitEnds {
        /// Step index.
        step: usize,
    },
    /// The plan does not end in the goal region.
    #[error("the plan ends {distance_m:.3} m and {angle_rad:.3} rad from the goal")]
    GoalMissed {
        /// Distance to the goal, metres.
        distance_m: f64,
        /// Orientation difference, radians.
        angle_rad: f64,
    },
}

/// Re-checks a whole plan: continuity from `object_start`, every step as [`check_step`]
/// (transits included when `check_transits`), and the goal.
#[must_use]
#[allow(clippy::too_many_arguments)]
pub fn check_plan(
    map: &Map,
    library: &Library,
    plan: &Plan,
    object_start: &Se2<Global, Object>,
    robot_start: Option<Se2<Global, Robot>>,
    goal: &Se2<Global, Object>,
    check_transits: bool,
    config: &VerifyConfig,
) -> Vec<Violation> {
    let mut out = Vec::new();
    let mut at = *object_start;
    let mut robot = robot_start;
    for (k, step) in plan.steps.iter().enumerate() {
        if step.object_start.distance(&at) > 1e-9 || step.object_start.angle_to(&at) > 1e-9 {
            out.push(Violation::Discontinuous { step: k });
        }
        let previous_robot = if check_transits { robot } else { None };
        out.extend(check_step(map, library, k, step, previous_robot, config));
        at = step.expected.mean();
        robot = step.robot_path.last().copied();
    }
    let (d, a) = (at.distance(goal), at.angle_to(goal));
    if d > config.goal_tolerance.0 || a > config.goal_tolerance.1 {
        out.push(Violation::GoalMissed {
            distance_m: d,
            angle_rad: a,
        });
    }
    out
}

/// Re-checks one step (index `k`, for the messages): it is its experience replayed from its
/// start; the object at the sigma points of `expected` and both footprints along the push
/// are collision-free; and, when `previous_robot` is given, the transit leads from there to
/// the push start without touching obstacles or cutting into the object.
#[must_use]
// A checklist read top to bottom; each block is one of the checks the docs list.
#[allow(clippy::too_many_lines)]
pub fn check_step(
    map: &Map,
    library: &Library,
    k: usize,
    step: &PlanStep,
    previous_robot: Option<Se2<Global, Robot>>,
    config: &VerifyConfig,
) -> Vec<Violation> {
    let mut out = Vec::new();
    let Some(e) = library.get(step.experience) else {
        return vec![Violation::UnknownExperience {
            step: k,
            experience: step.experience,
        }];
    };
    let replay = e.sequence.replay(&step.object_start);
    let same_path = |a: &[Se2<Global, Object>], b: &[Se2<Global, Object>]| {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(p, q)| p.distance(q) < 1e-9 && p.angle_to(q) < 1e-9)
    };
    if !same_path(&replay.object_trajectory, &step.object_path) {
        out.push(Violation::NotTheReplay {
            step: k,
            what: "the object path",
        });
    }
    let same_robot = replay.robot_trajectory.len() == step.robot_path.len()
        && replay
            .robot_trajectory
            .iter()
            .zip(&step.robot_path)
            .all(|(p, q)| p.distance(q) < 1e-9 && p.angle_to(q) < 1e-9);
    if !same_robot {
        out.push(Violation::NotTheReplay {
            step: k,
            what: "the robot path",
        });
    }
    let expected = e
        .outcome_gaussian()
        .transformed(&step.object_start.retag::<Global, exp_core::Stationary>());
    if expected.mean().distance(&step.expected.mean()) > 1e-9
        || (expected.covariance() - step.expected.covariance())
            .abs()
            .max()
            > 1e-12
    {
        out.push(Violation::NotTheReplay {
            step: k,
            what: "the expected distribution",
        });
    }

    let object = library.object_footprint.shape();
    let robot = library.robot_footprint.shape();
    let r_object = library.object_footprint.bounding_radius();
    let r_robot = library.robot_footprint.bounding_radius();
    let expected = crate::planner::outcome_floored(&step.expected, &config.outcome_floor_std);
    let points = expected.sigma_points(config.sigma);
    let n_points = if config.check_sigma_points { 7 } else { 1 };
    for (i, sp) in points.iter().take(n_points).enumerate() {
        if map.collides_shape(&object, sp.pose.isometry()) {
            out.push(Violation::SigmaPoint { step: k, point: i });
        }
    }
    if config.check_sigma_points && config.sigma_surface {
        for (i, pose) in expected
            .surface_points(config.sigma)
            .iter()
            .enumerate()
            .skip(6)
        {
            if map.collides_shape(&object, pose.isometry()) {
                out.push(Violation::SurfacePoint { step: k, point: i });
            }
        }
    }
    if let Some(sample) = first_collision(map, &object, r_object, &step.object_path, config.step_m)
    {
        out.push(Violation::Sweep {
            step: k,
            who: "object",
            sample,
        });
    }
    let pushing = library
        .robot_footprint
        .inflated(config.push_robot_clearance_m.max(0.0));
    if let Some(sample) = first_collision(
        map,
        &pushing.shape(),
        pushing.bounding_radius(),
        &step.robot_path,
        config.step_m,
    ) {
        out.push(Violation::Sweep {
            step: k,
            who: "robot",
            sample,
        });
    }

    if let Some(from) = previous_robot {
        let (Some(first), Some(last), Some(push_start)) = (
            step.transit.first(),
            step.transit.last(),
            step.robot_path.first(),
        ) else {
            out.push(Violation::TransitEnds { step: k });
            return out;
        };
        if first.distance(&from) > 1e-9 || last.distance(push_start) > 1e-9 {
            out.push(Violation::TransitEnds { step: k });
        }
        let pts: Vec<Point2<f64>> = step.transit.iter().map(Se2::position).collect();
        let (strict, relaxed_ends) = transit_allowances(
            r_robot,
            object.as_ref(),
            step.object_start.isometry(),
            config.object_clearance_m,
            &pts[0],
            &pts[pts.len() - 1],
        );
        // Against the map the disc keeps the obstacle clearance.
        let disc = SharedShape::ball(r_robot + config.obstacle_clearance_m.max(0.0));
        // A robot whose (grown) disc overlaps an obstacle at an end escapes (or approaches)
        // along the first (last) segment without turning: that segment is checked with its
        // own footprint at the end's heading.
        let last_segment = pts.len().saturating_sub(2);
        let hold = |s: usize| -> Option<f64> {
            let hits =
                |p: &Point2<f64>| map.collides_shape(&disc, &Isometry2::translation(p.x, p.y));
            if s == 0 && pts.len() >= 3 && hits(&pts[0]) {
                Some(step.transit[0].theta())
            } else if s == last_segment && pts.len() >= 3 && hits(&pts[pts.len() - 1]) {
                Some(step.transit[pts.len() - 1].theta())
            } else {
                None
            }
        };
        for (s, w) in pts.windows(2).enumerate() {
            let n = (((w[1] - w[0]).norm() / config.step_m).ceil() as usize).max(1);
            let held = hold(s);
            for j in 0..=n {
                let p = w[0] + (w[1] - w[0]) * (j as f64 / n as f64);
                let iso = Isometry2::translation(p.x, p.y);
                let hits_map = match held {
                    Some(theta) => map.collides_shape(&robot, &Isometry2::new(p.coords, theta)),
                    None => map.collides_shape(&disc, &iso),
                };
                if hits_map {
                    out.push(Violation::Transit {
                        step: k,
                        segment: s,
                        what: "hits an obstacle",
                    });
                    break;
                }
                let depth = crate::collision::segment_signed_depth(
                    &p,
                    &p,
                    r_robot,
                    object.as_ref(),
                    step.object_start.isometry(),
                    config.object_clearance_m,
                );
                if depth > transit_allowed_at(&p, strict, &relaxed_ends) {
                    out.push(Violation::Transit {
                        step: k,
                        segment: s,
                        what: "cuts into the object",
                    });
                    break;
                }
            }
        }
    }
    out
}

/// The index of the first sample after which the footprint collides, checking poses
/// interpolated so that no footprint point moves more than `step_m` between checks. The
/// bound used here is the crude `chord * pi / 2 + radius * dtheta`, independent of the
/// planner's.
fn first_collision<B>(
    map: &Map,
    shape: &SharedShape,
    radius: f64,
    path: &[Se2<Global, B>],
    step_m: f64,
) -> Option<usize> {
    if let Some(p) = path.first()
        && map.collides_shape(shape, p.isometry())
    {
        return Some(0);
    }
    for (i, w) in path.windows(2).enumerate() {
        let bound = w[0].distance(&w[1]) * FRAC_PI_2 + radius * w[0].angle_to(&w[1]);
        let n = ((bound / step_m).ceil() as usize).max(1);
        for j in 1..=n {
            let p = w[0].interpolate(&w[1], j as f64 / n as f64);
            if map.collides_shape(shape, p.isometry()) {
                return Some(i);
            }
        }
    }
    None
}
