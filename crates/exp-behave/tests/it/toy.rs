//! A toy world: a disc robot that moves exactly as commanded, and a disc object that is
//! carried along the robot's heading whenever they touch, with a seeded random sideways
//! slip per run (standing in for unknown caster angles).

use exp_core::rng::rng_from_seed;
use exp_core::{Action, Global, Object, Observation, Robot, Se2, World};
use rand::RngExt as _;

pub const ROBOT_R: f64 = 0.25;
pub const OBJECT_R: f64 = 0.3;

pub struct Toy {
    pub t: f64,
    pub robot: Se2<Global, Robot>,
    pub object: Se2<Global, Object>,
    pub cmd: Action,
    /// Sideways slip of the object per metre pushed (seeded).
    pub slip: f64,
    /// How long the object rolls on once nothing pushes it, seconds (0: it stops with the
    /// robot): its speed decays with this time constant, so it coasts about its speed
    /// times this far.
    pub coast_secs: f64,
    /// The object's velocity (x, y, yaw per second), for the coast.
    pub velocity: [f64; 3],
}

impl Toy {
    pub fn new(
        object: Se2<Global, Object>,
        robot: Se2<Global, Robot>,
        seed: u64,
        spread: f64,
    ) -> Self {
        let mut rng = rng_from_seed(seed);
        let slip = if spread > 0.0 {
            rng.random_range(-spread..spread)
        } else {
            0.0
        };
        Self {
            t: 0.0,
            robot,
            object,
            cmd: Action::stop(),
            slip,
            coast_secs: 0.0,
            velocity: [0.0; 3],
        }
    }
}

impl World for Toy {
    type Error = std::convert::Infallible;
    fn observe(&self) -> Observation {
        Observation {
            time_secs: self.t,
            robot: self.robot,
            object: self.object,
        }
    }
    fn command(&mut self, action: Action) {
        self.cmd = action;
    }
    fn advance(&mut self, dt: f64) -> Result<(), Self::Error> {
        let step = Se2::<Robot, Robot>::new_unchecked(
            self.cmd.vx * dt,
            self.cmd.vy * dt,
            self.cmd.vtheta * dt,
        );
        let before = self.robot;
        self.robot = self.robot * step;
        let gap = (self.robot.position() - self.object.position()).norm() - ROBOT_R - OBJECT_R;
        if gap < 0.0 {
            // Push the object out along the centre line, plus the seeded slip sideways.
            let d = self.robot.position() - before.position();
            let dir = (self.object.position() - self.robot.position()).normalize();
            let push = -gap;
            let side = exp_core::na::Vector2::new(-dir.y, dir.x) * self.slip * d.norm();
            let p = self.object.position() + dir * push + side;
            let moved =
                Se2::new_unchecked(p.x, p.y, self.object.theta() + 0.3 * self.slip * d.norm());
            self.velocity = [
                (moved.x() - self.object.x()) / dt,
                (moved.y() - self.object.y()) / dt,
                (moved.theta() - self.object.theta()) / dt,
            ];
            self.object = moved;
        } else if self.coast_secs > 0.0 {
            let [vx, vy, w] = self.velocity;
            self.object = Se2::new_unchecked(
                self.object.x() + vx * dt,
                self.object.y() + vy * dt,
                self.object.theta() + w * dt,
            );
            let slower = (-dt / self.coast_secs).exp();
            self.velocity = [vx * slower, vy * slower, w * slower];
        }
        self.t += dt;
        Ok(())
    }
}

/// Self-exploration of the toy disc object by the toy disc robot, each world's slip drawn
/// from `(-spread, spread)`.
pub fn explore_toy(
    cfg: &exp_behave::explore::ExploreConfig,
    seed: u64,
    spread: f64,
) -> exp_behave::explore::Exploration {
    explore_coasting_toy(cfg, seed, spread, 0.0)
}

/// [`explore_toy`] with an object that rolls on for `coast_secs` ([`Toy::coast_secs`]).
pub fn explore_coasting_toy(
    cfg: &exp_behave::explore::ExploreConfig,
    seed: u64,
    spread: f64,
    coast_secs: f64,
) -> exp_behave::explore::Exploration {
    exp_behave::explore::explore(
        |s| {
            let mut toy = Toy::new(s.object, s.robot, s.seed, spread);
            toy.coast_secs = coast_secs;
            Ok::<_, std::convert::Infallible>(toy)
        },
        &exp_core::Footprint::circle(OBJECT_R).unwrap(),
        &exp_core::Footprint::circle(ROBOT_R).unwrap(),
        cfg,
        seed,
        "toy",
        &|_| {},
    )
    .unwrap()
}
