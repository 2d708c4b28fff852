//! The in-memory experience library: what the robot knows about one object.
//!
//! exp-store reads and writes it as MCAP; the planner reads it; the behaviours add to it.
//! Keeping the type here lets the planner use libraries without depending on the store.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::frame::{Object, Stationary};
use crate::geometry::Footprint;
use crate::sequence::Sequence;
use crate::uncertainty::{PoseGaussian, Welford};

/// Where an experience came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Provenance {
    /// Learned by self-exploration in a world (simulated or real).
    SelfExploration {
        /// The seed of the exploration run.
        seed: u64,
        /// The world it ran in, for example `exp-sim` or a robot's name.
        world: String,
    },
    /// Imported from a recorded log.
    Log {
        /// The log file name.
        file: String,
        /// Start of the push in the log, nanoseconds (the log's clock).
        start_ns: u64,
        /// End of the push in the log, nanoseconds.
        end_ns: u64,
    },
    /// Written by hand or by a tool.
    Manual {
        /// Free text.
        note: String,
    },
}

/// One learned push: the sequence and the distribution of the object's final pose, in the
/// stationary frame phi_S of the push.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Experience {
    /// Identifier, unique within its library.
    pub id: u32,
    /// The recorded push.
    pub sequence: Sequence,
    /// Welford statistics of the observed final object poses (stationary from object).
    pub outcome: Welford,
    /// Where it came from.
    pub provenance: Provenance,
}

impl Experience {
    /// The final-pose distribution ("stationary from object"). An experience with no
    /// observation yet uses its recorded final pose with zero covariance.
    #[must_use]
    pub fn outcome_gaussian(&self) -> PoseGaussian<Stationary, Object> {
        self.outcome
            .gaussian()
            .unwrap_or_else(|| PoseGaussian::certain(self.sequence.final_object_in_stationary()))
    }
}

/// All experiences for one object, with the footprints they were learned with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Library {
    /// The object's name (`chair`, `tray-cart`, ...).
    pub object: String,
    /// The object's footprint in its body frame.
    pub object_footprint: Footprint,
    /// The robot's footprint in its body frame.
    pub robot_footprint: Footprint,
    /// The experiences, in id order.
    pub experiences: Vec<Experience>,
}

impl Library {
    /// An empty library.
    #[must_use]
    pub fn new(
        object: impl Into<String>,
        object_footprint: Footprint,
        robot_footprint: Footprint,
    ) -> Self {
        Self {
            object: object.into(),
            object_footprint,
            robot_footprint,
            experiences: Vec::new(),
        }
    }

    /// Checks the footprints and that ids are unique.
    pub fn validate(&self) -> Result<()> {
        self.object_footprint.validate("object footprint")?;
        self.robot_footprint.validate("robot footprint")?;
        let mut ids: Vec<u32> = self.experiences.iter().map(|e| e.id).collect();
        ids.sort_unstable();
        if let Some(&[dup, _]) = ids.windows(2).find(|w| w[0] == w[1]) {
            return Err(Error::Invalid {
                what: format!("experience {dup}"),
                reason: "id appears more than once".into(),
            });
        }
        Ok(())
    }

    /// The experience with this id.
    #[must_use]
    pub fn get(&self, id: u32) -> Option<&Experience> {
        self.experiences.iter().find(|e| e.id == id)
    }

    /// Mutable access to the experience with this id.
    pub fn get_mut(&mut self, id: u32) -> Option<&mut Experience> {
        self.experiences.iter_mut().find(|e| e.id == id)
    }

    /// The next unused id.
    #[must_use]
    pub fn next_id(&self) -> u32 {
        self.experiences.iter().map(|e| e.id + 1).max().unwrap_or(0)
    }
}
