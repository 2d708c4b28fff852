//! The interface between the robot's behaviours and a world: the simulator or a real robot.

use crate::action::Action;
use crate::frame::{Global, Object, Robot, Se2};

/// What the robot perceives at one instant: its own and the object's global poses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Time of the observation, seconds since the world started.
    pub time_secs: f64,
    /// The robot's global pose.
    pub robot: Se2<Global, Robot>,
    /// The object's global pose.
    pub object: Se2<Global, Object>,
}

/// A world the robot acts in: observe poses, send a velocity command, let time pass.
///
/// Behaviours (explore, replay, execute) are written against this trait only, so they drive
/// a simulator and a real robot driver alike. A command stays in force until the next one.
///
/// ```
/// use exp_core::{Action, Global, Object, Observation, Robot, Se2, World};
///
/// /// A robot that moves exactly as commanded and an object nobody touches.
/// struct Ideal { t: f64, robot: Se2<Global, Robot>, cmd: Action }
///
/// impl World for Ideal {
///     type Error = std::convert::Infallible;
///     fn observe(&self) -> Observation {
///         Observation { time_secs: self.t, robot: self.robot, object: Se2::identity() }
///     }
///     fn command(&mut self, action: Action) { self.cmd = action; }
///     fn advance(&mut self, dt_secs: f64) -> Result<(), Self::Error> {
///         let step = Se2::<Robot, Robot>::new_unchecked(
///             self.cmd.vx * dt_secs, self.cmd.vy * dt_secs, self.cmd.vtheta * dt_secs);
///         self.robot = self.robot * step;
///         self.t += dt_secs;
///         Ok(())
///     }
/// }
///
/// let mut w = Ideal { t: 0.0, robot: Se2::identity(), cmd: Action::stop() };
/// w.command(Action::new(0.5, 0.0, 0.0).unwrap());
/// w.advance(2.0).unwrap();
/// assert!((w.observe().robot.x() - 1.0).abs() < 1e-12);
/// ```
pub trait World {
    /// What can go wrong in this world (a driver fault; `Infallible` for a simulator).
    type Error: std::error::Error + Send + Sync + 'static;

    /// The current poses and time.
    fn observe(&self) -> Observation;

    /// Sets the robot's velocity command, in its own frame, until the next command.
    fn command(&mut self, action: Action);

    /// Lets `dt_secs` seconds pass (a simulator steps; a robot driver waits).
    fn advance(&mut self, dt_secs: f64) -> Result<(), Self::Error>;

    /// The current time, seconds.
    fn now_secs(&self) -> f64 {
        self.observe().time_secs
    }
}

impl<W: World + ?Sized> World for &mut W {
    type Error = W::Error;
    fn observe(&self) -> Observation {
        (**self).observe()
    }
    fn command(&mut self, action: Action) {
        (**self).command(action);
    }
    fn advance(&mut self, dt_secs: f64) -> Result<(), Self::Error> {
        (**self).advance(dt_secs)
    }
}
