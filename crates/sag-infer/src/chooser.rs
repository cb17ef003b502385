//! Alg. 1 without a given interaction: the robot holds a neutral pose
//! while the [`InteractionRecognizer`] watches the human, acts under the
//! grammar of the interaction whose probability passes a threshold, and
//! changes its mind when another one's does (or goes back to neutral when
//! "none of these" does).

use std::collections::VecDeque;

use rand::Rng;
use sag_control::ArmSolver;
use sag_hal::{
    ArmSide, BaseCommand, BaseVelocity, HalError, HumanFrame, JointCommand, RobotDriver,
    SkeletonSource,
};

use crate::InferError;
use crate::interaction::{InteractionRecognizer, NONE};
use crate::runner::{Runner, Tick};

/// The chooser's settings.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ChooserConfig {
    /// An interaction is acted on once its probability reaches this (and
    /// "none of these" sends the robot back to neutral once its does).
    pub threshold: f64,
    /// The neutral pose, per arm `[left, right]`, in the arms' joint order.
    pub neutral: [Vec<f64>; 2],
}

impl ChooserConfig {
    /// Acting at `threshold`, `neutral` the pose before.
    pub fn new(threshold: f64, neutral: [Vec<f64>; 2]) -> Self {
        ChooserConfig { threshold, neutral }
    }
}

/// Frames read once and given to every loop.
struct Frames(VecDeque<HumanFrame>);

impl SkeletonSource for Frames {
    fn poll(&mut self, now: f64) -> Result<Option<HumanFrame>, HalError> {
        if self.0.front().is_some_and(|f| f.t <= now) {
            Ok(self.0.pop_front())
        } else {
            Ok(None)
        }
    }
}

/// What one tick of the chooser did.
#[derive(Debug, Clone, PartialEq)]
pub struct ChooserTick {
    /// The acting loop's tick, or the neutral hold's.
    pub tick: Tick,
    /// The interaction acted on (`None`: neutral).
    pub acting: Option<String>,
    /// The recogniser's probabilities now, by option (empty before the
    /// first frame).
    pub probabilities: Vec<(String, f64)>,
}

/// Alg. 1 over several grammars (see the module docs).
pub struct Chooser<S> {
    recognizer: InteractionRecognizer,
    runners: Vec<Runner<S>>,
    acting: Option<usize>,
    cfg: ChooserConfig,
    latest: Option<HumanFrame>,
}

impl<S: ArmSolver> Chooser<S> {
    /// A chooser among `runners`, one per interaction of `recognizer` in its
    /// order (build them with [`Runner::sharing`] so that they share one
    /// human and one heartbeat with the safety stack).
    pub fn new(
        recognizer: InteractionRecognizer,
        runners: Vec<Runner<S>>,
        cfg: ChooserConfig,
    ) -> Result<Self, InferError> {
        let interactions: Vec<&String> = recognizer.names().iter().filter(|n| *n != NONE).collect();
        if interactions.len() != runners.len() {
            return Err(InferError::Interaction(format!(
                "{} loops for {} interactions",
                runners.len(),
                interactions.len()
            )));
        }
        for (n, r) in interactions.iter().zip(&runners) {
            if &r.inference().grammar().category != *n {
                return Err(InferError::Interaction(format!(
                    "the loop for {n} runs the grammar of {}",
                    r.inference().grammar().category
                )));
            }
        }
        if !(cfg.threshold > 0.0 && cfg.threshold <= 1.0) {
            return Err(InferError::Interaction(format!(
                "the threshold must be in (0, 1], got {}",
                cfg.threshold
            )));
        }
        Ok(Chooser {
            recognizer,
            runners,
            acting: None,
            cfg,
            latest: None,
        })
    }

    /// The loops, in the recogniser's order.
    pub fn runners(&self) -> &[Runner<S>] {
        &self.runners
    }

    /// One control tick at `t`: reads the human's frames due, updates the
    /// recogniser, chooses, and lets the chosen loop act (or holds the
    /// neutral pose and stops the base).
    pub fn tick<R: Rng + ?Sized>(
        &mut self,
        t: f64,
        source: &mut dyn SkeletonSource,
        robot: &mut dyn RobotDriver,
        rng: &mut R,
    ) -> Result<ChooserTick, InferError> {
        let mut frames = VecDeque::new();
        while let Some(f) = source.poll(t)? {
            frames.push_back(f);
        }
        if let Some(f) = frames.back() {
            self.latest = Some(f.clone());
        }
        for f in &frames {
            // A frame the grounding cannot use changes nothing.
            let _ = self.recognizer.push(f.t, &f.skeleton, None);
        }
        let names = self.recognizer.names().to_vec();
        let mut probabilities = Vec::new();
        if let Some(b) = self.recognizer.latest() {
            probabilities = names
                .iter()
                .cloned()
                .zip(b.probabilities.iter().copied())
                .collect();
            if b.probabilities[b.best] >= self.cfg.threshold {
                let now = (names[b.best] != NONE).then_some(b.best);
                if now != self.acting
                    && let Some(i) = now
                {
                    self.runners[i].resume();
                }
                self.acting = now;
            }
        }
        for (i, r) in self.runners.iter_mut().enumerate() {
            if Some(i) != self.acting {
                r.observe(t, &mut Frames(frames.clone()), robot)?;
            }
        }
        let tick = match self.acting {
            Some(i) => self.runners[i].tick(t, &mut Frames(frames), robot, rng)?,
            None => {
                let geometry = self.runners[0].inference().geometry().clone();
                for side in ArmSide::BOTH {
                    let chain = &geometry.chains[side.index()];
                    robot.command_joints(&JointCommand::new(
                        side,
                        chain.joint_names(),
                        &self.cfg.neutral[side.index()],
                    ))?;
                }
                robot.command_base(&BaseCommand::Velocity(BaseVelocity::ZERO))?;
                robot.tick(t)?;
                let mut interventions = Vec::new();
                robot.drain_interventions(&mut interventions);
                Tick {
                    t,
                    choice: None,
                    status: None,
                    contacts: Vec::new(),
                    hold: Some("recognising the interaction (neutral pose)".into()),
                    step_seconds: None,
                    human: self.latest.clone(),
                    interventions,
                }
            }
        };
        Ok(ChooserTick {
            tick,
            acting: self.acting.map(|i| names[i].clone()),
            probabilities,
        })
    }
}
