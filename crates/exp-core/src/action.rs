//! The robot's velocity command.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// An omnidirectional velocity command a = <vx, vy, vtheta> in the robot's own frame:
/// metres per second forward and left, radians per second counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Action {
    /// Forward velocity, m/s.
    pub vx: f64,
    /// Leftward velocity, m/s.
    pub vy: f64,
    /// Yaw rate, rad/s.
    pub vtheta: f64,
}

impl Action {
    /// A command from outside numbers; NaN and infinities are rejected.
    pub fn new(vx: f64, vy: f64, vtheta: f64) -> Result<Self> {
        for (what, v) in [("vx", vx), ("vy", vy), ("vtheta", vtheta)] {
            if !v.is_finite() {
                return Err(Error::NonFinite { what, value: v });
            }
        }
        Ok(Self { vx, vy, vtheta })
    }

    /// The zero command (stop).
    #[must_use]
    pub fn stop() -> Self {
        Self::default()
    }

    /// `[vx, vy, vtheta]`.
    #[must_use]
    pub fn to_array(&self) -> [f64; 3] {
        [self.vx, self.vy, self.vtheta]
    }

    /// Largest componentwise difference to another command.
    #[must_use]
    pub fn max_abs_diff(&self, other: &Self) -> f64 {
        (self.vx - other.vx)
            .abs()
            .max((self.vy - other.vy).abs())
            .max((self.vtheta - other.vtheta).abs())
    }
}
