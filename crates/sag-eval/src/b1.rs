//! B1, the paper's first baseline (Shu, Ryoo and Zhu, IJCAI 2016, as
//! Sec. VIII adapts it): agent 2's skeleton synthesised from the end
//! positions of the limbs alone, and eq. 13 with the hand-moving weights
//! towards it.
//!
//! The synthesis here is the simplest faithful one: the training frames are
//! examples of where agent 2's hands, base and arms are given where agent
//! 1's hands are (both in agent 1's base frame); at every control tick the
//! `k` examples whose agent-1 hands are nearest to the person's now are
//! averaged into agent 2's hands, relative base pose and arm angles. No
//! grammar: no atomic actions, no sub-tasks, no modes. A synthesised hand
//! within the near distance of one of the person's may touch it.

use std::path::Path;

use glam::DVec3;
use sag_control::Mode;
use sag_hal::HumanFrame;
use sag_kinematics::BasePose;
use sag_sim::SimError;
use sag_sim::replay::{ArmPlan, Policy, ReplayOptions, TrackPlan, agent2_grounding};
use sag_skeleton::Sequence;
use sag_skeleton::grounding::{AgentFrame, GroundingConfig, OnlineGrounder};

use crate::EvalError;
use crate::methods::{Method, Trial};
use crate::metric::NEAR_DISTANCE;
use crate::reference::Relative;

/// One training frame: agent 1's hands (its base frame) and what agent 2
/// did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Example {
    /// Agent 1's `[left, right]` hands in its base frame.
    pub key: [DVec3; 2],
    /// Agent 2's base relative to agent 1.
    pub relative: Relative,
    /// Agent 2's `[left, right]` hands in agent 1's base frame.
    pub hands: [DVec3; 2],
    /// Agent 2's arm angles.
    pub angles: [[f64; 4]; 2],
}

impl Example {
    /// The example of one grounded frame.
    pub fn of(a1: &AgentFrame, a2: &AgentFrame) -> Self {
        Example {
            key: a1.hands,
            relative: Relative::of(a1, a2),
            hands: a2.hands.map(|h| a1.base.to_local(a2.base.to_world(h))),
            angles: a2.angles,
        }
    }
}

/// The mean of `examples` (circular for angles), `None` if empty.
pub fn blend(examples: &[&Example]) -> Option<Example> {
    let n = examples.len();
    if n == 0 {
        return None;
    }
    let circ = |f: &dyn Fn(&Example) -> f64| {
        let (s, c) = examples
            .iter()
            .fold((0.0, 0.0), |(s, c), e| (s + f(e).sin(), c + f(e).cos()));
        s.atan2(c)
    };
    let mean3 =
        |f: &dyn Fn(&Example) -> DVec3| examples.iter().map(|e| f(e)).sum::<DVec3>() / n as f64;
    Some(Example {
        key: [mean3(&|e| e.key[0]), mean3(&|e| e.key[1])],
        relative: Relative {
            position: examples
                .iter()
                .map(|e| e.relative.position)
                .sum::<glam::DVec2>()
                / n as f64,
            facing: circ(&|e| e.relative.facing),
        },
        hands: [mean3(&|e| e.hands[0]), mean3(&|e| e.hands[1])],
        angles: std::array::from_fn(|i| std::array::from_fn(|j| circ(&|e| e.angles[i][j]))),
    })
}

/// The `k` examples whose key is nearest to `key` (Euclidean over both
/// hands; ties in example order).
pub fn nearest<'a>(examples: &'a [Example], key: &[DVec3; 2], k: usize) -> Vec<&'a Example> {
    let mut d: Vec<(f64, usize)> = examples
        .iter()
        .enumerate()
        .map(|(i, e)| {
            (
                (e.key[0] - key[0]).length_squared() + (e.key[1] - key[1]).length_squared(),
                i,
            )
        })
        .collect();
    d.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    d.iter().take(k).map(|&(_, i)| &examples[i]).collect()
}

/// B1.
#[derive(Debug, Clone)]
pub struct B1 {
    examples: Vec<Example>,
    /// Neighbours averaged (default 5).
    pub k: usize,
    /// The tracking loop's settings.
    pub options: ReplayOptions,
}

impl Default for B1 {
    fn default() -> Self {
        B1 {
            examples: Vec::new(),
            k: 5,
            options: ReplayOptions::default(),
        }
    }
}

impl B1 {
    /// The training examples.
    pub fn examples(&self) -> &[Example] {
        &self.examples
    }
}

struct Synth<'a> {
    b1: &'a B1,
    grounder: OnlineGrounder,
    last: Option<AgentFrame>,
    start: BasePose,
    /// Wall-clock seconds of each synthesis.
    times: Vec<f64>,
}

impl Policy for Synth<'_> {
    fn start(&self) -> BasePose {
        self.start
    }

    fn plan(&mut self, _: f64, human: Option<&HumanFrame>) -> Result<TrackPlan, SimError> {
        let started = std::time::Instant::now();
        let plan = self.synthesise(human);
        self.times.push(started.elapsed().as_secs_f64());
        Ok(plan)
    }
}

impl Synth<'_> {
    fn synthesise(&mut self, human: Option<&HumanFrame>) -> TrackPlan {
        if let Some(h) = human
            && let Ok(f) = self.grounder.push(h.t, &h.skeleton)
        {
            self.last = Some(f);
        }
        let synth = self.last.and_then(|a1| {
            blend(&nearest(&self.b1.examples, &a1.hands, self.b1.k)).map(|e| (a1, e))
        });
        let Some((a1, e)) = synth else {
            return TrackPlan::hold(self.start);
        };
        let person = a1.hands.map(|h| a1.base.to_world(h));
        let arm = |i: usize| {
            let hand = a1.base.to_world(e.hands[i]);
            let touch = (0..2)
                .map(|h| (h, (person[h] - hand).length()))
                .filter(|(_, d)| *d < NEAR_DISTANCE)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(h, _)| h);
            ArmPlan {
                angles: Some(e.angles[i]),
                mode: Mode::HandMoving,
                hand: Some(hand),
                touch,
            }
        };
        TrackPlan {
            base: e.relative.place(&a1),
            arms: [arm(0), arm(1)],
        }
    }
}

impl Method for B1 {
    fn name(&self) -> &str {
        "b1"
    }

    fn train(&mut self, _: &str, train: &[Sequence], _: u64) -> Result<(), EvalError> {
        self.examples.clear();
        for s in train {
            if let Ok(Some(g)) = agent2_grounding(s) {
                self.examples.extend(
                    g.agent1
                        .iter()
                        .zip(&g.agent2)
                        .map(|(a1, a2)| Example::of(a1, a2)),
                );
            }
        }
        if self.examples.is_empty() {
            return Err(EvalError::Input {
                what: "the training recordings".into(),
                why: "none has an agent 2 to learn from".into(),
            });
        }
        Ok(())
    }

    fn run(&self, seq: &Sequence, dir: &Path, _: u64) -> Result<Trial, EvalError> {
        if self.examples.is_empty() {
            return Err(EvalError::Untrained("b1"));
        }
        let start = crate::reference::start_pose(seq)?;
        let mut p = Synth {
            b1: self,
            grounder: OnlineGrounder::new(1, GroundingConfig::default()),
            last: None,
            start,
            times: Vec::new(),
        };
        let mut trial = crate::reference::run_policy(seq, &mut p, &self.options, dir)?;
        trial.decision_seconds = p.times;
        Ok(trial)
    }
}
