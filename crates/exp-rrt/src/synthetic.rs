//! A synthetic experience library from a simple kinematic push model, for tests, examples
//! and benchmarks until libraries learned in the simulator are available.
//!
//! The robot (a disc) stands against one face of a rectangular object and the pair moves
//! rigidly: the object slides along a circular arc (or turns on the spot when pushed at a
//! corner), the robot keeps its pose relative to the object. Each push is recorded as a
//! [`Sequence`] of (robot in object, command, object in stationary) samples, and its outcome
//! distribution is the recorded final pose with a small diagonal covariance that grows with
//! the push's length and turn. Nothing here is the simulator's dynamics: the planner only
//! ever sees the resulting library.
//!
//! ```
//! use exp_rrt::synthetic::{kinematic_library, KinematicSpec};
//! let lib = kinematic_library(&KinematicSpec::default());
//! assert_eq!(lib.experiences.len(), 56);
//! lib.validate().unwrap();
//! ```

use std::f64::consts::FRAC_PI_2;

use exp_core::na::{Matrix3, Vector3};
use exp_core::{
    Action, Experience, Footprint, Library, Object, Provenance, Robot, Sample, Se2, Sequence,
    Stationary, Welford,
};

/// Parameters of the kinematic push model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicSpec {
    /// Object footprint length along its x axis, metres (default 0.66: an office chair).
    pub object_length_m: f64,
    /// Object footprint width, metres (default 0.66).
    pub object_width_m: f64,
    /// Robot disc radius, metres (default 0.25).
    pub robot_radius_m: f64,
    /// Gap between the robot and the face it pushes, metres (default 0.01).
    pub contact_gap_m: f64,
    /// Pushing speed, metres per second (default 0.4).
    pub speed_mps: f64,
    /// Turning rate of the on-the-spot turns, radians per second (default 0.5).
    pub turn_rate_rps: f64,
    /// Sample period, seconds (default 0.1).
    pub dt_secs: f64,
    /// Observations the outcome statistics claim (default 10).
    pub observations: u64,
    /// Position standard deviation of every outcome, metres (default 0.01) ...
    pub position_std_m: f64,
    /// ... plus this much per metre pushed (default 0.02).
    pub position_std_per_m: f64,
    /// Heading standard deviation of every outcome, radians (default 0.01) ...
    pub theta_std_rad: f64,
    /// ... plus this much per radian turned (default 0.05) ...
    pub theta_std_per_rad: f64,
    /// ... plus this much per metre pushed (default 0.01).
    pub theta_std_per_m: f64,
}

impl Default for KinematicSpec {
    fn default() -> Self {
        Self {
            object_length_m: 0.66,
            object_width_m: 0.66,
            robot_radius_m: 0.25,
            contact_gap_m: 0.01,
            speed_mps: 0.4,
            turn_rate_rps: 0.5,
            dt_secs: 0.1,
            observations: 10,
            position_std_m: 0.01,
            position_std_per_m: 0.02,
            theta_std_rad: 0.01,
            theta_std_per_rad: 0.05,
            theta_std_per_m: 0.01,
        }
    }
}

/// One push of the model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KinematicPush {
    /// Push the face opposite `direction_rad` (in the object frame: 0 pushes it forward,
    /// pi/2 to its left) for `length_m` along an arc turning by `turn_rad`.
    Arc {
        /// Direction of travel in the object's frame, radians.
        direction_rad: f64,
        /// Distance travelled, metres.
        length_m: f64,
        /// Heading change, radians.
        turn_rad: f64,
    },
    /// Push the back face off-centre so the object turns on the spot by `turn_rad`.
    Turn {
        /// Heading change, radians.
        turn_rad: f64,
    },
}

/// The default push set: 56 pushes. Forward arcs of 0.3 to 2 m turning up to 35 degrees
/// either way (25), backward and sideways arcs of 0.3 to 1 m turning up to 20 degrees
/// (27), and four turns on the spot (20 and 45 degrees either way).
#[must_use]
pub fn default_pushes() -> Vec<KinematicPush> {
    let deg = f64::to_radians;
    let mut pushes = Vec::new();
    for length_m in [0.3, 0.6, 1.0, 1.5, 2.0] {
        for turn in [0.0, 15.0, -15.0, 35.0, -35.0] {
            pushes.push(KinematicPush::Arc {
                direction_rad: 0.0,
                length_m,
                turn_rad: deg(turn),
            });
        }
    }
    for direction_rad in [std::f64::consts::PI, FRAC_PI_2, -FRAC_PI_2] {
        for length_m in [0.3, 0.6, 1.0] {
            for turn in [0.0, 20.0, -20.0] {
                pushes.push(KinematicPush::Arc {
                    direction_rad,
                    length_m,
                    turn_rad: deg(turn),
                });
            }
        }
    }
    for turn in [20.0, -20.0, 45.0, -45.0] {
        pushes.push(KinematicPush::Turn {
            turn_rad: deg(turn),
        });
    }
    pushes
}

/// The library of [`default_pushes`] under `spec` (object `chair-synthetic`).
///
/// # Panics
/// Never for a `spec` with positive sizes, speeds and period (the footprints and sequences
/// it builds are then valid).
#[must_use]
pub fn kinematic_library(spec: &KinematicSpec) -> Library {
    library_from_pushes(spec, &default_pushes())
}

/// A library of the given pushes under `spec`, ids in order from 0.
///
/// # Panics
/// As [`kinematic_library`].
#[must_use]
pub fn library_from_pushes(spec: &KinematicSpec, pushes: &[KinematicPush]) -> Library {
    let object = Footprint::rectangle(spec.object_length_m, spec.object_width_m)
        .expect("positive object size");
    let robot = Footprint::circle(spec.robot_radius_m).expect("positive robot radius");
    let mut lib = Library::new("chair-synthetic", object, robot);
    for (id, push) in pushes.iter().enumerate() {
        lib.experiences.push(experience(spec, id as u32, push));
    }
    lib
}

fn experience(spec: &KinematicSpec, id: u32, push: &KinematicPush) -> Experience {
    let (hl, hw) = (spec.object_length_m / 2.0, spec.object_width_m / 2.0);
    let stand = spec.robot_radius_m + spec.contact_gap_m;
    // Robot pose in the object frame, the object's body twist per second, and the duration.
    let (robot_in_object, twist, duration, length_m, turn_rad) = match *push {
        KinematicPush::Arc {
            direction_rad,
            length_m,
            turn_rad,
        } => {
            let (s, c) = direction_rad.sin_cos();
            // Stand against the face the travel direction points away from.
            let reach = if c.abs() >= s.abs() { hl } else { hw };
            let back = reach + stand;
            let r = Se2::<Object, Robot>::new_unchecked(-back * c, -back * s, direction_rad);
            let t = length_m / spec.speed_mps;
            let v = spec.speed_mps;
            (
                r,
                Vector3::new(v * c, v * s, turn_rad / t),
                t,
                length_m,
                turn_rad,
            )
        }
        KinematicPush::Turn { turn_rad } => {
            let side = turn_rad.signum();
            // Pushing the back face near a corner turns the object about its centre.
            let r = Se2::<Object, Robot>::new_unchecked(-(hl + stand), -side * 0.6 * hw, 0.0);
            let t = turn_rad.abs() / spec.turn_rate_rps;
            (r, Vector3::new(0.0, 0.0, turn_rad / t), t, 0.0, turn_rad)
        }
    };
    let steps = (duration / spec.dt_secs).ceil().max(1.0) as usize;
    let dt = duration / steps as f64;
    let object_at = |t: f64| -> Se2<Stationary, Object> {
        let (vx, vy, w) = (twist.x, twist.y, twist.z);
        if w.abs() < 1e-12 {
            Se2::new_unchecked(vx * t, vy * t, 0.0)
        } else {
            // Constant body twist: exp of (vx, vy, w) t.
            let th = w * t;
            let (s, c) = th.sin_cos();
            let x = (vx * s - vy * (1.0 - c)) / w;
            let y = (vx * (1.0 - c) + vy * s) / w;
            Se2::new_unchecked(x, y, th)
        }
    };
    // The robot moves rigidly with the object: its body velocity is the object's twist
    // seen from the robot's pose in the object frame.
    let p = robot_in_object.position();
    let (vx, vy, w) = (twist.x - twist.z * p.y, twist.y + twist.z * p.x, twist.z);
    let (s, c) = robot_in_object.theta().sin_cos();
    let action = Action {
        vx: c * vx + s * vy,
        vy: -s * vx + c * vy,
        vtheta: w,
    };
    let samples: Vec<Sample> = (0..=steps)
        .map(|k| Sample {
            robot_in_object,
            action: if k == steps { Action::stop() } else { action },
            object_in_stationary: object_at(k as f64 * dt),
        })
        .collect();
    let sequence = Sequence::new(dt, samples).expect("valid timestep and samples");
    let final_pose = sequence.final_object_in_stationary();
    let sp = spec.position_std_m + spec.position_std_per_m * length_m;
    let st = spec.theta_std_rad
        + spec.theta_std_per_rad * turn_rad.abs()
        + spec.theta_std_per_m * length_m;
    let cov = Matrix3::from_diagonal(&Vector3::new(sp * sp, sp * sp, st * st));
    let n = spec.observations.max(2);
    let outcome = Welford::from_parts(n, final_pose.to_vector(), cov * (n as f64 - 1.0))
        .expect("finite positive semi-definite statistics");
    Experience {
        id,
        sequence,
        outcome,
        provenance: Provenance::Manual {
            note: "kinematic push model (exp-rrt synthetic)".into(),
        },
    }
}

/// The object's final pose of an experience relative to its start, for quick inspection.
#[must_use]
pub fn final_offset(e: &Experience) -> Se2<Stationary, Object> {
    e.sequence.final_object_in_stationary()
}
