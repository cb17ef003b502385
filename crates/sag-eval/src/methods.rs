//! The methods compared, each behind [`Method`]: what a user implements to
//! put their own beside them.

use std::path::Path;

use sag_aog::Grammar;
use sag_learn::{LearnConfig, Silent, learn};
use sag_run::{RunOptions, run_in_sim};
use sag_sim::record::Step;
use sag_sim::replay::{ReplayOptions, replay};
use sag_skeleton::Sequence;

use crate::EvalError;

/// What one run of a method against one test recording produced: every
/// control step as the simulator recorded it, and the method's own timing.
#[derive(Debug, Clone)]
pub struct Trial {
    /// Every control step (the robot measured, the human, the cup, the
    /// decorators' interventions).
    pub steps: Vec<Step>,
    /// The control period, seconds.
    pub period: f64,
    /// The smallest clearance the run saw, metres (contacts the method was
    /// allowed left out).
    pub min_clearance: f64,
    /// Whether a robot hand took the cup (`None` without one).
    pub cup_taken: Option<bool>,
    /// Wall-clock seconds of each decision the method took while running
    /// (empty for methods that decide nothing online).
    pub decision_seconds: Vec<f64>,
    /// Wall-clock seconds the method spent planning before the run (B2's
    /// offline planning; 0 for the others).
    pub planning_seconds: f64,
}

/// A way to make the robot answer the human, trained on recordings of two
/// people and run against held-out ones in the simulator behind the safety
/// decorators. [`crate::evaluate`] scores every method's [`Trial`] the same
/// way.
pub trait Method: Send + Sync {
    /// The name in the results (`sag`, `replay`, ...).
    fn name(&self) -> &str;
    /// Learns whatever the method needs from the training recordings of one
    /// interaction (both agents; no labels). `seed` seeds every random
    /// choice.
    fn train(&mut self, category: &str, train: &[Sequence], seed: u64) -> Result<(), EvalError>;
    /// Runs against agent 1 of `seq` in the simulator, writing what the
    /// simulator records into `dir`.
    fn run(&self, seq: &Sequence, dir: &Path, seed: u64) -> Result<Trial, EvalError>;
}

fn input(what: &str, e: impl std::fmt::Display) -> EvalError {
    EvalError::Input {
        what: what.to_owned(),
        why: e.to_string(),
    }
}

/// sag: the grammar learned from the training recordings (`sag-learn`'s
/// defaults), Alg. 1 in the simulator (`sag run`'s defaults).
#[derive(Debug, Clone, Default)]
pub struct Sag {
    grammar: Option<Grammar>,
    /// The run's settings (the seed is the evaluation's).
    pub options: RunOptions,
}

impl Sag {
    /// The grammar learned, once trained.
    pub fn grammar(&self) -> Option<&Grammar> {
        self.grammar.as_ref()
    }
}

impl Method for Sag {
    fn name(&self) -> &str {
        "sag"
    }

    fn train(&mut self, category: &str, train: &[Sequence], seed: u64) -> Result<(), EvalError> {
        let mut cfg = LearnConfig::default();
        cfg.seed = seed;
        let learned = learn(category, train, &cfg, &Silent).map_err(|e| input(category, e))?;
        self.grammar = Some(learned.grammar);
        Ok(())
    }

    fn run(&self, seq: &Sequence, dir: &Path, seed: u64) -> Result<Trial, EvalError> {
        let g = self.grammar.as_ref().ok_or(EvalError::Untrained("sag"))?;
        let mut opts = self.options.clone();
        opts.seed = seed;
        let r = run_in_sim(g, seq, &opts, dir).map_err(|e| input(&seq.meta.name, e))?;
        Ok(Trial {
            steps: r.steps,
            period: opts.runner.inference.period,
            min_clearance: r.summary.min_clearance,
            cup_taken: r.summary.cup_taken,
            decision_seconds: r.ticks.iter().filter_map(|t| t.step_seconds).collect(),
            planning_seconds: 0.0,
        })
    }
}

/// The floor the controller allows: agent 2's own recorded angles and base
/// through eq. 13 and the decorators (`sag replay`). Needs no training; a
/// test recording without an agent 2 gives the neutral pose.
#[derive(Debug, Clone, Default)]
pub struct Replay {
    /// The replay's settings.
    pub options: ReplayOptions,
}

impl Method for Replay {
    fn name(&self) -> &str {
        "replay"
    }

    fn train(&mut self, _: &str, _: &[Sequence], _: u64) -> Result<(), EvalError> {
        Ok(())
    }

    fn run(&self, seq: &Sequence, dir: &Path, _: u64) -> Result<Trial, EvalError> {
        let r = replay(seq, &self.options, dir).map_err(|e| input(&seq.meta.name, e))?;
        Ok(Trial {
            steps: r.steps,
            period: self.options.period,
            min_clearance: r.summary.min_clearance,
            cup_taken: r.summary.cup_taken,
            decision_seconds: Vec::new(),
            planning_seconds: 0.0,
        })
    }
}
