//! Push sequences: recording them from global time series and replaying them anywhere.
//!
//! A sample is (pR, a, pO): pR is the robot's pose in the *current* object frame phi_O,
//! a the command sent at that moment, pO the object's pose in the stationary frame phi_S
//! (the object's pose when the push started). Because both poses are object-relative, a
//! sequence recorded with the object at one place in the world replays anywhere.

use serde::{Deserialize, Serialize};

use crate::action::Action;
use crate::error::{Error, Result};
use crate::frame::{Global, Object, Robot, Se2, Stationary};

/// One step of a push: (pR, a, pO).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// pR: the robot's pose in the object's current frame ("object from robot").
    pub robot_in_object: Se2<Object, Robot>,
    /// a: the velocity command sent at this step.
    pub action: Action,
    /// pO: the object's pose in the stationary frame of the push ("stationary from object").
    pub object_in_stationary: Se2<Stationary, Object>,
}

/// A push sequence S = ((pR_0, a_0, pO_0), ..., (pR_n-1, a_n-1, pO_n-1)) at a fixed timestep.
///
/// Serialised with the frame names of its poses, which are checked on load, so a file that
/// stores `robot_from_object` is never read as `object_from_robot`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SequenceRepr", into = "SequenceRepr")]
pub struct Sequence {
    dt_secs: f64,
    samples: Vec<Sample>,
}

/// How the object rolled on once the pushing stopped ([`Sequence::coast`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coast {
    /// The object's speed when the last push command ended, m/s: the distance its centre
    /// moved over the window before then, divided by the window.
    pub speed_mps: f64,
    /// How far its centre went from there to the last sample, metres (straight line).
    pub distance_m: f64,
}

impl Coast {
    /// The distance over the speed, seconds: how long the object would have to keep its
    /// speed to go as far (`None` below 1 mm/s, where the ratio means nothing).
    #[must_use]
    pub fn secs_at_speed(&self) -> Option<f64> {
        (self.speed_mps >= 1e-3).then(|| self.distance_m / self.speed_mps)
    }
}

/// The expected outcome of replaying a sequence from a given object pose, in the global frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Replay {
    /// Where the robot must stand before the first command.
    pub robot_start: Se2<Global, Robot>,
    /// The commands to send, one per timestep.
    pub commands: Vec<Action>,
    /// The object's expected global poses, one per sample.
    pub object_trajectory: Vec<Se2<Global, Object>>,
    /// The robot's expected global poses, one per sample.
    pub robot_trajectory: Vec<Se2<Global, Robot>>,
}

impl Sequence {
    /// A sequence from samples at a fixed timestep.
    pub fn new(dt_secs: f64, samples: Vec<Sample>) -> Result<Self> {
        if !(dt_secs.is_finite() && dt_secs > 0.0) {
            return Err(Error::BadTimestep { dt_secs });
        }
        if samples.is_empty() {
            return Err(Error::EmptySequence);
        }
        Ok(Self { dt_secs, samples })
    }

    /// Records a sequence from equally spaced global time series (one entry per timestep):
    /// robot poses, the commands sent, and object poses. The stationary frame phi_S is the
    /// object's pose at the first entry (the push starts from rest).
    pub fn record(
        dt_secs: f64,
        global_from_robot: &[Se2<Global, Robot>],
        actions: &[Action],
        global_from_object: &[Se2<Global, Object>],
    ) -> Result<Self> {
        if global_from_robot.len() != actions.len() || actions.len() != global_from_object.len() {
            return Err(Error::LengthMismatch {
                robot: global_from_robot.len(),
                actions: actions.len(),
                object: global_from_object.len(),
            });
        }
        let Some(first) = global_from_object.first() else {
            return Err(Error::EmptySequence);
        };
        let stationary_from_global: Se2<Stationary, Global> =
            first.retag::<Global, Stationary>().inverse();
        let samples = global_from_robot
            .iter()
            .zip(actions)
            .zip(global_from_object)
            .map(|((g_r, a), g_o)| Sample {
                robot_in_object: g_o.inverse() * *g_r,
                action: *a,
                object_in_stationary: stationary_from_global * *g_o,
            })
            .collect();
        Self::new(dt_secs, samples)
    }

    /// The timestep between samples, in seconds.
    #[must_use]
    pub fn dt_secs(&self) -> f64 {
        self.dt_secs
    }

    /// The samples, in time order (never empty).
    #[must_use]
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Always false: a sequence has at least one sample.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Duration covered by the commands, `len * dt_secs`.
    #[must_use]
    pub fn duration_secs(&self) -> f64 {
        self.samples.len() as f64 * self.dt_secs
    }

    /// The first sample's robot pose in the object frame: where the robot starts the push.
    #[must_use]
    pub fn start_robot_in_object(&self) -> Se2<Object, Robot> {
        self.samples[0].robot_in_object
    }

    /// The recorded final object pose relative to where it started.
    #[must_use]
    pub fn final_object_in_stationary(&self) -> Se2<Stationary, Object> {
        self.samples[self.samples.len() - 1].object_in_stationary
    }

    /// The index just past the last command that is not a stop: the samples before it push,
    /// the ones from it on record the wait for rest. `None` when every command is a stop.
    #[must_use]
    pub fn commands_end(&self) -> Option<usize> {
        self.samples
            .iter()
            .rposition(|s| s.action != Action::stop())
            .map(|last| last + 1)
    }

    /// How the object rolled on after the last command that is not a stop, with its speed
    /// measured over `window_secs` (at least one step) before that command ended; `None`
    /// when no sample follows that command (a sequence that does not record the wait for
    /// rest) or every command is a stop.
    #[must_use]
    pub fn coast(&self, window_secs: f64) -> Option<Coast> {
        let end = self.commands_end()?;
        if end >= self.samples.len() {
            return None;
        }
        let steps = ((window_secs / self.dt_secs).round().max(1.0) as usize).min(end);
        let from = self.samples[end - steps].object_in_stationary;
        let at = self.samples[end].object_in_stationary;
        Some(Coast {
            speed_mps: from.distance(&at) / (steps as f64 * self.dt_secs),
            distance_m: at.distance(&self.final_object_in_stationary()),
        })
    }

    /// The commands, in order.
    #[must_use]
    pub fn actions(&self) -> impl ExactSizeIterator<Item = Action> + '_ {
        self.samples.iter().map(|s| s.action)
    }

    /// Replays the sequence with the object resting at `global_from_object`, which becomes
    /// the stationary frame of this replay. Returns where the robot must start, the commands,
    /// and the expected global trajectories of object and robot.
    #[must_use]
    pub fn replay(&self, global_from_object: &Se2<Global, Object>) -> Replay {
        let global_from_stationary: Se2<Global, Stationary> = global_from_object.retag();
        let object_trajectory: Vec<Se2<Global, Object>> = self
            .samples
            .iter()
            .map(|s| global_from_stationary * s.object_in_stationary)
            .collect();
        let robot_trajectory: Vec<Se2<Global, Robot>> = object_trajectory
            .iter()
            .zip(&self.samples)
            .map(|(g_o, s)| *g_o * s.robot_in_object)
            .collect();
        Replay {
            robot_start: robot_trajectory[0],
            commands: self.actions().collect(),
            object_trajectory,
            robot_trajectory,
        }
    }

    /// The expected global poses of the object and the robot along the replay from
    /// `global_from_stationary`, without allocating.
    #[must_use]
    pub fn poses_from<'a>(
        &'a self,
        global_from_stationary: &'a Se2<Global, Stationary>,
    ) -> impl ExactSizeIterator<Item = (Se2<Global, Object>, Se2<Global, Robot>)> + 'a {
        self.samples.iter().map(move |s| {
            let g_o = *global_from_stationary * s.object_in_stationary;
            (g_o, g_o * s.robot_in_object)
        })
    }
}

const ROBOT_FRAME: &str = "object_from_robot";
const OBJECT_FRAME: &str = "stationary_from_object";

#[derive(Serialize, Deserialize)]
struct SequenceRepr {
    robot_frame: String,
    object_frame: String,
    dt_secs: f64,
    samples: Vec<Sample>,
}

impl From<Sequence> for SequenceRepr {
    fn from(s: Sequence) -> Self {
        Self {
            robot_frame: ROBOT_FRAME.to_owned(),
            object_frame: OBJECT_FRAME.to_owned(),
            dt_secs: s.dt_secs,
            samples: s.samples,
        }
    }
}

impl TryFrom<SequenceRepr> for Sequence {
    type Error = Error;
    fn try_from(r: SequenceRepr) -> Result<Self> {
        debug_assert_eq!(Se2::<Object, Robot>::frame_name(), ROBOT_FRAME);
        debug_assert_eq!(Se2::<Stationary, Object>::frame_name(), OBJECT_FRAME);
        for (field, found, expected) in [
            ("robot_in_object", &r.robot_frame, ROBOT_FRAME),
            ("object_in_stationary", &r.object_frame, OBJECT_FRAME),
        ] {
            if found != expected {
                return Err(Error::FrameMismatch {
                    field,
                    found: found.clone(),
                    expected: expected.to_owned(),
                });
            }
        }
        for s in &r.samples {
            Action::new(s.action.vx, s.action.vy, s.action.vtheta)?;
        }
        Sequence::new(r.dt_secs, r.samples)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_names_are_checked_on_load() {
        let seq = Sequence::record(
            0.1,
            &[Se2::new(-1.0, 0.0, 0.0).unwrap()],
            &[Action::stop()],
            &[Se2::identity()],
        )
        .unwrap();
        let json = serde_json::to_string(&seq).unwrap();
        assert!(json.contains("object_from_robot"));
        let back: Sequence = serde_json::from_str(&json).unwrap();
        assert_eq!(back, seq);
        let swapped = json.replace("object_from_robot", "robot_from_object");
        let err = serde_json::from_str::<Sequence>(&swapped).unwrap_err();
        assert!(err.to_string().contains("robot_from_object"), "{err}");
    }

    #[test]
    fn record_rejects_mismatched_lengths() {
        let err = Sequence::record(0.1, &[Se2::identity()], &[], &[Se2::identity()]).unwrap_err();
        assert!(matches!(err, Error::LengthMismatch { .. }));
    }
}
