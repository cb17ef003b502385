//! The robot's side of the parse graph `PG(t)`: the joint sub-task and the
//! robot's atomic action still open, and the posterior terms of extending
//! them by one step.

use glam::DVec3;
use sag_aog::{ActionFeatures, Grammar, SubtaskFeatures};
use sag_hal::RobotGeometry;
use sag_kinematics::BasePose;
use sag_skeleton::grounding::{AgentFrame, BaseFrame, FacingSource, RelationFrame};
use serde::{Deserialize, Serialize};

use crate::InferError;

/// The robot grounded as agent 2 (Sec. IV): its arm angles `(s0, s1, e0,
/// e1)` are its first four joints (the grounding maps a person's arms onto
/// exactly these), its hands the tips of its chains in the frame of its
/// base on the floor, its facing the base's yaw. `hands_at` places the
/// hands (where the arms are), `base` the frame (which may be where the
/// base is going).
pub fn robot_frame(
    geometry: &RobotGeometry,
    q: [&[f64]; 2],
    hands_at: &BasePose,
    base: &BasePose,
) -> Result<AgentFrame, InferError> {
    let frame = BaseFrame {
        origin: DVec3::new(base.x, base.y, 0.0),
        yaw: base.yaw,
    };
    let mut angles = [[0.0; 4]; 2];
    let mut hands = [DVec3::ZERO; 2];
    for i in 0..2 {
        let qi = q[i];
        if qi.len() < 4 {
            return Err(InferError::Robot(format!(
                "arm {i} has {} joints; the grounding needs 4",
                qi.len()
            )));
        }
        angles[i] = [qi[0], qi[1], qi[2], qi[3]];
        let tip = geometry.chains[i]
            .tip_position_world(qi, hands_at, geometry.height)
            .map_err(|e| InferError::Robot(e.to_string()))?;
        hands[i] = frame.to_local(tip);
    }
    Ok(AgentFrame {
        angles,
        hands,
        base: frame,
        facing: FacingSource::Robot,
    })
}

/// How the robot's atomic actions are scored on the statuses drawn for
/// them ([`crate::InferenceConfig::robot_motion`]).
///
/// The robot's final state under a candidate action is drawn from that
/// action's own motion terms, so its log-likelihood under them is, on
/// average, minus the action's entropy: it measures how concentrated the
/// action is, not how well it fits what the person is doing. Scored as it
/// is, an action fitted on many near-identical intervals (standing still)
/// outbids a broad one (raising an arm to wave) by tens of nats whatever
/// the person does, more than the transition and concurrency terms can
/// ever give back (docs/evaluation.md, "the robot's motion scored by
/// typicality").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum RobotMotionScore {
    /// The log-likelihood plus the action's entropy, `ln p(x | s2) +
    /// H(s2)`: zero on average for a status typical of the action, so that
    /// actions compete on how well the status fits them relative to their
    /// own draws, and on the grammar's other terms (default).
    #[default]
    Typicality,
    /// The log-likelihood as it is: the posterior of eq. 1 as the paper
    /// writes it.
    Likelihood,
}

/// The offsets [`RobotParse::terms`] adds to each robot action's motion
/// term under `score`: the actions' entropies for
/// [`RobotMotionScore::Typicality`], nothing for
/// [`RobotMotionScore::Likelihood`].
pub fn motion_offsets(grammar: &Grammar, score: RobotMotionScore) -> Vec<f64> {
    match score {
        RobotMotionScore::Typicality => grammar.actions[1]
            .iter()
            .map(sag_aog::ActionModel::entropy)
            .collect(),
        RobotMotionScore::Likelihood => Vec::new(),
    }
}

/// The terms of eq. 1 that a step changes, natural logs: the parse graph
/// up to the previous step is shared by every candidate and left out.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Terms {
    /// Agent 2's (the robot's) arm motion likelihood over its open atomic
    /// action (eq. 3), and over the one it closes when it changes.
    pub motion: f64,
    /// The relation likelihood over the open joint sub-task (eq. 6), and
    /// over the one it closes.
    pub relation: f64,
    /// Duration priors: survival of the open intervals, and the
    /// probability that a closed one ended within the last step.
    pub durations: f64,
    /// Transitions into a new joint sub-task or robot action.
    pub transitions: f64,
    /// `ln p(s1 | j) + ln p(s2 | j)`.
    pub concurrency: f64,
}

impl Terms {
    /// Their sum: the step's log posterior, up to the shared part.
    pub fn total(&self) -> f64 {
        self.motion + self.relation + self.durations + self.transitions + self.concurrency
    }
}

/// One open interval.
#[derive(Debug, Clone, PartialEq)]
struct Open<F> {
    label: usize,
    /// When it began, seconds.
    t0: f64,
    /// Its first frame.
    first: F,
}

/// The robot's side of `PG(t)`.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotParse {
    fps: f64,
    j: Open<RelationFrame>,
    /// The object terms of the open sub-task's first frame that saw it.
    j_object: Option<[[DVec3; 2]; 2]>,
    s2: Open<AgentFrame>,
    /// The last step: time, relations, robot.
    last_t: f64,
    last_relation: RelationFrame,
    last_robot: AgentFrame,
}

fn ln(p: f64) -> f64 {
    if p > 0.0 { p.ln() } else { f64::NEG_INFINITY }
}

/// `ln(S(a) - S(b))` from `ln S(a) >= ln S(b)`.
fn ln_ended_between(ln_sa: f64, ln_sb: f64) -> f64 {
    if ln_sa == f64::NEG_INFINITY {
        return f64::NEG_INFINITY;
    }
    let x = (ln_sb - ln_sa).min(0.0);
    ln_sa + (-(x.exp())).ln_1p()
}

impl RobotParse {
    /// `PG(T0)`: sub-task `j` and robot action `s2` open since `t`, the
    /// pair then at `relation` and the robot at `robot`. Durations are in
    /// frames at `fps`.
    pub fn start(
        j: usize,
        s2: usize,
        t: f64,
        relation: RelationFrame,
        robot: AgentFrame,
        fps: f64,
    ) -> Self {
        RobotParse {
            fps,
            j: Open {
                label: j,
                t0: t,
                first: relation,
            },
            j_object: relation.object,
            s2: Open {
                label: s2,
                t0: t,
                first: robot,
            },
            last_t: t,
            last_relation: relation,
            last_robot: robot,
        }
    }

    /// The open joint sub-task.
    pub fn j(&self) -> usize {
        self.j.label
    }

    /// The open robot action.
    pub fn s2(&self) -> usize {
        self.s2.label
    }

    /// The robot's frame at the latest step: where an action begun now
    /// begins.
    pub fn last_robot(&self) -> &AgentFrame {
        &self.last_robot
    }

    fn frames(&self, t0: f64, t1: f64) -> f64 {
        ((t1 - t0) * self.fps).max(0.0) + 1.0
    }

    /// The terms of extending the parse to step `t` with `(j, s1, s2)`, the
    /// pair then at `relation` and the robot at `robot`. A label that
    /// continues the open one extends its interval; another closes it at
    /// the last step and opens a new one there (the new interval's first
    /// frame is the last step's, so that its change terms see the motion).
    /// `motion_offsets[k]` is added to robot action `k`'s motion term
    /// wherever it is scored ([`motion_offsets`]; an empty slice adds
    /// nothing).
    #[allow(clippy::too_many_arguments)]
    pub fn terms(
        &self,
        grammar: &Grammar,
        motion_offsets: &[f64],
        j: usize,
        s1: usize,
        s2: usize,
        t: f64,
        relation: &RelationFrame,
        robot: &AgentFrame,
    ) -> Result<Terms, InferError> {
        let sub = |k: usize| {
            grammar.subtasks.get(k).ok_or(InferError::NoSuchLabel {
                category: grammar.category.clone(),
                what: "joint sub-task",
                index: k,
                count: grammar.subtasks.len(),
            })
        };
        let act = |k: usize| {
            grammar.actions[1].get(k).ok_or(InferError::NoSuchLabel {
                category: grammar.category.clone(),
                what: "atomic action of agent 2",
                index: k,
                count: grammar.actions[1].len(),
            })
        };
        let s1_count = grammar.actions[0].len();
        if s1 >= s1_count {
            return Err(InferError::NoSuchLabel {
                category: grammar.category.clone(),
                what: "atomic action of agent 1",
                index: s1,
                count: s1_count,
            });
        }
        let mut out = Terms::default();
        // The joint sub-task.
        let object_now = relation.object;
        let cur = sub(self.j.label)?;
        let d_now = self.frames(self.j.t0, t);
        if j == self.j.label {
            let obj = self.j_object.or(object_now).zip(object_now);
            let f = SubtaskFeatures::between(&self.j.first, relation, obj, d_now.round() as usize);
            out.relation += cur.ln_likelihood(&f);
            out.durations += cur.duration.ln_survival(d_now);
        } else {
            let next = sub(j)?;
            let d_prev = self.frames(self.j.t0, self.last_t);
            let obj = self.j_object.zip(self.last_relation.object);
            let f = SubtaskFeatures::between(
                &self.j.first,
                &self.last_relation,
                obj,
                d_prev.round() as usize,
            );
            out.relation += cur.ln_likelihood(&f);
            out.durations += ln_ended_between(
                cur.duration.ln_survival(d_prev),
                cur.duration.ln_survival(d_now),
            );
            out.transitions += ln(grammar.subtask_transitions[self.j.label][j]);
            let d_new = self.frames(self.last_t, t);
            let obj = self.last_relation.object.or(object_now).zip(object_now);
            let f = SubtaskFeatures::between(
                &self.last_relation,
                relation,
                obj,
                d_new.round() as usize,
            );
            out.relation += next.ln_likelihood(&f);
            out.durations += next.duration.ln_survival(d_new);
        }
        // The robot's atomic action.
        let offset = |k: usize| motion_offsets.get(k).copied().unwrap_or(0.0);
        let cur = act(self.s2.label)?;
        let d_now = self.frames(self.s2.t0, t);
        if s2 == self.s2.label {
            let f = ActionFeatures::between(&self.s2.first, robot, d_now.round() as usize);
            out.motion += cur.ln_likelihood(&f) + offset(s2);
            out.durations += cur.duration.ln_survival(d_now);
        } else {
            let next = act(s2)?;
            let d_prev = self.frames(self.s2.t0, self.last_t);
            let f =
                ActionFeatures::between(&self.s2.first, &self.last_robot, d_prev.round() as usize);
            out.motion += cur.ln_likelihood(&f) + offset(self.s2.label);
            out.durations += ln_ended_between(
                cur.duration.ln_survival(d_prev),
                cur.duration.ln_survival(d_now),
            );
            out.transitions += ln(grammar.action_transitions[1][self.s2.label][s2]);
            let d_new = self.frames(self.last_t, t);
            let f = ActionFeatures::between(&self.last_robot, robot, d_new.round() as usize);
            out.motion += next.ln_likelihood(&f) + offset(s2);
            out.durations += next.duration.ln_survival(d_new);
        }
        let c = &grammar.concurrency[j];
        out.concurrency = ln(c[0][s1]) + ln(c[1][s2]);
        Ok(out)
    }

    /// Extends the parse to step `t` with what was executed.
    pub fn advance(
        &mut self,
        j: usize,
        s2: usize,
        t: f64,
        relation: RelationFrame,
        robot: AgentFrame,
    ) {
        if j != self.j.label {
            self.j = Open {
                label: j,
                t0: self.last_t,
                first: self.last_relation,
            };
            self.j_object = self.last_relation.object;
        }
        if self.j_object.is_none() {
            self.j_object = relation.object;
        }
        if s2 != self.s2.label {
            self.s2 = Open {
                label: s2,
                t0: self.last_t,
                first: self.last_robot,
            };
        }
        self.last_t = t;
        self.last_relation = relation;
        self.last_robot = robot;
    }
}
