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
            self.object =
                Se2::new_unchecked(p.x, p.y, self.object.theta() + 0.3 * self.slip * d.norm());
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
    exp_behave::explore::explore(
        |s| Ok::<_, std::convert::Infallible>(Toy::new(s.object, s.robot, s.seed, spread)),
        &exp_core::Footprint::circle(OBJECT_R).unwrap(),
        &exp_core::Footprint::circle(ROBOT_R).unwrap(),
        cfg,
        seed,
        "toy",
        &|_| {},
    )
    .unwrap()
}
