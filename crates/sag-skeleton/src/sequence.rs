//! Skeletons and two-person sequences.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::SkeletonError;
use crate::joint::{JOINT_COUNT, Joint, Tracking};

/// One joint observation: a position in metres (world frame, see
/// `docs/conventions.md`) and how far it can be trusted.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct JointState {
    /// Position, metres. Meaningless (kept at zero) when `tracking` is `Missing`.
    pub position: DVec3,
    /// Tracking state.
    pub tracking: Tracking,
}

/// One body at one instant: a state for every joint of the vocabulary
/// (joints a source does not provide are `Missing`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Skeleton {
    /// Indexed by [`Joint::index`].
    pub joints: [JointState; JOINT_COUNT],
}

impl Skeleton {
    /// The state of joint `j`.
    pub fn joint(&self, j: Joint) -> &JointState {
        &self.joints[j.index()]
    }

    /// Mutable state of joint `j`.
    pub fn joint_mut(&mut self, j: Joint) -> &mut JointState {
        &mut self.joints[j.index()]
    }

    /// The position of `j` if it is tracked or inferred.
    pub fn get(&self, j: Joint) -> Option<DVec3> {
        let s = self.joint(j);
        s.tracking.is_present().then_some(s.position)
    }

    /// Sets `j` to a tracked position.
    pub fn set(&mut self, j: Joint, position: DVec3) {
        *self.joint_mut(j) = JointState {
            position,
            tracking: Tracking::Tracked,
        };
    }

    /// Marks `j` missing.
    pub fn clear(&mut self, j: Joint) {
        *self.joint_mut(j) = JointState::default();
    }
}

/// Which agent: agent 1 stays human; agent 2 is the one the robot replaces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Agent {
    /// The human the robot interacts with.
    One,
    /// The human whose role the robot takes.
    Two,
}

impl Agent {
    /// 0 for agent 1, 1 for agent 2.
    pub fn index(self) -> usize {
        match self {
            Agent::One => 0,
            Agent::Two => 1,
        }
    }
}

/// Per-frame ground-truth labels (synthetic data carries them): the phase of
/// each agent and of the pair, one word each per frame.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Labels {
    /// Phase of agent 1 at each frame.
    pub agent1: Vec<String>,
    /// Phase of agent 2 at each frame.
    pub agent2: Vec<String>,
    /// Joint phase (sub-task) of the pair at each frame.
    pub joint: Vec<String>,
}

/// Where a sequence came from and what it shows.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Meta {
    /// A name unique within its corpus, e.g. `s01s02/05/001`.
    pub name: String,
    /// The interaction category, e.g. `shake-hands`.
    pub category: String,
    /// Free text: dataset, generator and seed, conversion.
    pub source: String,
}

/// Two people over time, in the world frame of `docs/conventions.md`.
///
/// Invariant (checked by [`Sequence::validate`]): `timestamps`, both agents'
/// frames, the object track and the labels all have the same length.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Sequence {
    /// Name, category, provenance.
    pub meta: Meta,
    /// Nominal frame rate, frames per second.
    pub fps: f64,
    /// Time of each frame, seconds, non-decreasing.
    pub timestamps: Vec<f64>,
    /// Agent 1's skeleton at each frame.
    pub agent1: Vec<Skeleton>,
    /// Agent 2's skeleton at each frame.
    pub agent2: Vec<Skeleton>,
    /// The object's centre at each frame (`None` where it is not seen), if
    /// the interaction has an object.
    pub object: Option<Vec<Option<DVec3>>>,
    /// Ground-truth labels, if known.
    pub labels: Option<Labels>,
}

impl Sequence {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.timestamps.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.timestamps.is_empty()
    }

    /// The frames of one agent.
    pub fn agent(&self, a: Agent) -> &[Skeleton] {
        match a {
            Agent::One => &self.agent1,
            Agent::Two => &self.agent2,
        }
    }

    /// Mutable frames of one agent.
    pub fn agent_mut(&mut self, a: Agent) -> &mut Vec<Skeleton> {
        match a {
            Agent::One => &mut self.agent1,
            Agent::Two => &mut self.agent2,
        }
    }

    /// Exchanges the roles of the two agents (for datasets that do not say
    /// who initiates).
    pub fn swap_agents(&mut self) {
        std::mem::swap(&mut self.agent1, &mut self.agent2);
        if let Some(l) = &mut self.labels {
            std::mem::swap(&mut l.agent1, &mut l.agent2);
        }
    }

    /// The joints present (tracked or inferred) in at least one frame of either agent.
    pub fn joints_present(&self) -> Vec<Joint> {
        Joint::ALL
            .into_iter()
            .filter(|&j| {
                self.agent1
                    .iter()
                    .chain(&self.agent2)
                    .any(|s| s.joint(j).tracking.is_present())
            })
            .collect()
    }

    /// Checks the structural invariants: one timestamp, skeleton pair,
    /// object position and label per frame, finite increasing time, finite
    /// joints, a positive frame rate. The error names the sequence and says
    /// what is wrong.
    pub fn validate(&self) -> Result<(), SkeletonError> {
        self.check().map_err(|message| SkeletonError::Invalid {
            name: self.meta.name.clone(),
            message,
        })
    }

    /// What [`Sequence::validate`] finds wrong, as a message.
    pub(crate) fn check(&self) -> Result<(), String> {
        let n = self.len();
        if !(self.fps > 0.0) || !self.fps.is_finite() {
            return Err(format!("frame rate {} is not a positive number", self.fps));
        }
        if self.agent1.len() != n || self.agent2.len() != n {
            return Err(format!(
                "{} timestamps but {} and {} skeletons",
                n,
                self.agent1.len(),
                self.agent2.len()
            ));
        }
        if let Some(o) = &self.object
            && o.len() != n
        {
            return Err(format!("{n} frames but {} object positions", o.len()));
        }
        if let Some(l) = &self.labels
            && (l.agent1.len() != n || l.agent2.len() != n || l.joint.len() != n)
        {
            return Err(format!("{n} frames but labels of other lengths"));
        }
        if let Some(i) = self.timestamps.iter().position(|t| !t.is_finite()) {
            return Err(format!("timestamp of frame {i} is not finite"));
        }
        if let Some(i) = self.timestamps.windows(2).position(|w| w[1] < w[0]) {
            return Err(format!("timestamps decrease at frame {}", i + 1));
        }
        for (a, frames) in [&self.agent1, &self.agent2].into_iter().enumerate() {
            for (f, s) in frames.iter().enumerate() {
                if let Some(j) = s.joints.iter().position(|j| !j.position.is_finite()) {
                    return Err(format!(
                        "agent {} frame {f} joint {} is not finite",
                        a + 1,
                        Joint::ALL[j].name()
                    ));
                }
            }
        }
        Ok(())
    }
}
