//! What the likelihood terms of eq. 2-7 look at in one interval: its start
//! and end states.

use std::ops::Range;

use glam::DVec3;
use sag_dist::{SphericalPoint, UnitAngle};
use sag_skeleton::Agent;
use sag_skeleton::grounding::{AgentFrame, Grounding, RelationFrame};
use serde::{Deserialize, Serialize};

/// One limb over an atomic-action interval (eq. 2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LimbFeatures {
    /// Change of the joint angles `theta(t') - theta(t)`.
    pub angle_change: [f64; 4],
    /// Final joint angles `theta(t')`.
    pub final_angles: [f64; 4],
    /// Hand movement `h(t') - h(t)`, in the agent's base frame at `t'`
    /// (both points expressed in their own frames, as the paper's `h`).
    pub hand_move: DVec3,
    /// Final hand position `h(t')`.
    pub final_hand: DVec3,
}

/// One agent over an atomic-action interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActionFeatures {
    /// `[left, right]`.
    pub limbs: [LimbFeatures; 2],
    /// Number of frames `|tau|`.
    pub frames: usize,
}

/// The pair over a joint sub-task interval (eq. 6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SubtaskFeatures {
    /// Final relative facing `o(t')`.
    pub facing: f64,
    /// Final relative base position `x(t')`.
    pub base: [f64; 2],
    /// Final hand vectors `d[l][l'](t')`.
    pub final_distance: [[DVec3; 2]; 2],
    /// Their change `d(t') - d(t)`.
    pub distance_change: [[DVec3; 2]; 2],
    /// Object minus agent 2's hands `[l']` at the last frame of the interval
    /// where the object is seen, and its change from the first such frame.
    pub object: Option<([DVec3; 2], [DVec3; 2])>,
    /// Number of frames.
    pub frames: usize,
}

/// First and last frame of `range` in a sequence of `len` frames, clamped
/// into it (an interval past the end scores its last frame).
fn ends(range: Range<usize>, len: usize) -> (usize, usize) {
    let last = len.saturating_sub(1);
    let a = range.start.min(last);
    (a, range.end.saturating_sub(1).clamp(a, last))
}

/// Features of agent `agent` over the frames `range` (an interval past the
/// end is clamped to the last frame; an empty grounding gives all-zero
/// features with `frames = 0`).
pub fn action_features(g: &Grounding, agent: Agent, range: Range<usize>) -> ActionFeatures {
    let frames = match agent {
        Agent::One => &g.agent1,
        Agent::Two => &g.agent2,
    };
    if frames.is_empty() {
        let zero = LimbFeatures {
            angle_change: [0.0; 4],
            final_angles: [0.0; 4],
            hand_move: DVec3::ZERO,
            final_hand: DVec3::ZERO,
        };
        return ActionFeatures {
            limbs: [zero, zero],
            frames: 0,
        };
    }
    let (a, e) = ends(range, frames.len());
    ActionFeatures::between(&frames[a], &frames[e], e + 1 - a)
}

impl ActionFeatures {
    /// The features of an interval of `frames` frames that begins at
    /// `first` and ends at `last` (what online inference scores as frames
    /// arrive).
    pub fn between(first: &AgentFrame, last: &AgentFrame, frames: usize) -> ActionFeatures {
        let limb = |l: usize| LimbFeatures {
            angle_change: std::array::from_fn(|k| {
                sag_dist::angle_diff(last.angles[l][k], first.angles[l][k])
            }),
            final_angles: last.angles[l],
            hand_move: last.hands[l] - first.hands[l],
            final_hand: last.hands[l],
        };
        ActionFeatures {
            limbs: [limb(0), limb(1)],
            frames,
        }
    }
}

/// The object terms of one frame of the relation grounding
/// ([`RelationFrame::object`]): `[agent][hand]`, the object minus the hand.
pub type ObjectVectors = [[DVec3; 2]; 2];

impl SubtaskFeatures {
    /// The features of a joint sub-task interval of `frames` frames that
    /// begins at `first` and ends at `last`; `object` is the object terms
    /// of the interval's first and last frames where the object was seen.
    pub fn between(
        first: &RelationFrame,
        last: &RelationFrame,
        object: Option<(ObjectVectors, ObjectVectors)>,
        frames: usize,
    ) -> SubtaskFeatures {
        let change: [[DVec3; 2]; 2] =
            std::array::from_fn(|l| std::array::from_fn(|lp| last.d[l][lp] - first.d[l][lp]));
        let object = object.map(|(f, l)| (l[1], [l[1][0] - f[1][0], l[1][1] - f[1][1]]));
        SubtaskFeatures {
            facing: last.o,
            base: [last.x.x, last.x.y],
            final_distance: last.d,
            distance_change: change,
            object,
            frames,
        }
    }
}

/// Features of the pair over the frames `range` (clamped like
/// [`action_features`]; an empty grounding gives all-zero features).
pub fn subtask_features(g: &Grounding, range: Range<usize>) -> SubtaskFeatures {
    if g.relations.is_empty() {
        let zero = [[DVec3::ZERO; 2]; 2];
        return SubtaskFeatures {
            facing: 0.0,
            base: [0.0; 2],
            final_distance: zero,
            distance_change: zero,
            object: None,
            frames: 0,
        };
    }
    let (a, e) = ends(range, g.relations.len());
    let seen = || (a..=e).filter_map(|f| g.relations[f].object);
    let object = seen().next().zip(seen().next_back());
    SubtaskFeatures::between(&g.relations[a], &g.relations[e], object, e + 1 - a)
}

/// [`LimbFeatures`] prepared for scoring (see [`sag_dist::UnitAngle`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedLimb {
    /// The angle changes.
    pub angle_change: [UnitAngle; 4],
    /// The final angles.
    pub final_angles: [UnitAngle; 4],
    /// The hand movement.
    pub hand_move: SphericalPoint,
    /// The final hand position.
    pub final_hand: SphericalPoint,
}

/// [`ActionFeatures`] prepared once for scoring under many atomic actions
/// and counting in their statistics: what the Gibbs sampler labels, and what
/// online inference scores every candidate against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedAction {
    /// The features themselves.
    pub features: ActionFeatures,
    /// `[left, right]`.
    pub limbs: [PreparedLimb; 2],
    /// `ln |tau|` (`-inf` for an empty interval).
    pub ln_frames: f64,
}

/// [`SubtaskFeatures`] prepared once for scoring and counting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedSubtask {
    /// The features themselves.
    pub features: SubtaskFeatures,
    /// The final facing.
    pub facing: UnitAngle,
    /// The final hand vectors.
    pub final_distance: [[SphericalPoint; 2]; 2],
    /// Their change.
    pub distance_change: [[SphericalPoint; 2]; 2],
    /// The object terms.
    pub object: Option<([SphericalPoint; 2], [SphericalPoint; 2])>,
    /// `ln` of the number of frames.
    pub ln_frames: f64,
}

impl LimbFeatures {
    /// The prepared form.
    pub fn prepare(&self) -> PreparedLimb {
        PreparedLimb {
            angle_change: self.angle_change.map(UnitAngle::new),
            final_angles: self.final_angles.map(UnitAngle::new),
            hand_move: SphericalPoint::new(self.hand_move),
            final_hand: SphericalPoint::new(self.final_hand),
        }
    }
}

impl ActionFeatures {
    /// The prepared form.
    pub fn prepare(&self) -> PreparedAction {
        PreparedAction {
            features: *self,
            limbs: [self.limbs[0].prepare(), self.limbs[1].prepare()],
            ln_frames: (self.frames as f64).ln(),
        }
    }
}

impl SubtaskFeatures {
    /// The prepared form.
    pub fn prepare(&self) -> PreparedSubtask {
        let grid = |g: &[[DVec3; 2]; 2]| g.map(|row| row.map(SphericalPoint::new));
        PreparedSubtask {
            features: *self,
            facing: UnitAngle::new(self.facing),
            final_distance: grid(&self.final_distance),
            distance_change: grid(&self.distance_change),
            object: self
                .object
                .map(|(f, c)| (f.map(SphericalPoint::new), c.map(SphericalPoint::new))),
            ln_frames: (self.frames as f64).ln(),
        }
    }
}
