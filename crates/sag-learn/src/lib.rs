//! # sag-learn: weakly supervised learning of the grammar (Sec. VI)
//!
//! From the unlabelled training sequences of one interaction category and
//! the sizes of the dictionaries, [`learn`] finds the parse graphs and builds
//! the ST-AOG:
//!
//! 1. **Atomic actions**, for each agent independently: interval proposals
//!    from turning points of the eight joint-angle sequences (`sag-segment`),
//!    random initial labels, then Gibbs sweeps that resample each interval's
//!    label from eq. 9-10 (likelihood of eq. 4, transitions and duration),
//!    never equal to a neighbour's, with every affected distribution refitted
//!    from incremental statistics after each change (warm refits from the
//!    label's previous model, `SufficientStats::fit_from`), under a simulated-
//!    annealing temperature `T_k = max(t_min, t0 * decay^k)`; a chain stops
//!    when a sweep changes nothing, or after `sweeps` sweeps.
//! 2. **Joint sub-tasks**: proposals from turning points of `O`, `X`, `D`
//!    (and the hand-object vectors), and cuts where a hand pair (or a hand
//!    and the object) comes within or leaves the near distance of the
//!    relation attributes (0.15 m), so that a contact is not one interval
//!    with the reach before it: turning points alone placed the cut in the
//!    middle of the reach's deceleration, and every hold then shared an
//!    interval with its reach; Gibbs sweeps with eq. 11-12, including
//!    the concurrency `prod_t p(s1_t | j) p(s2_t | j)`.
//! 3. **Construction** (Sec. VI-C): transition edges below 0.05 and
//!    concurrency edges below 0.1 removed; motion attributes (a limb of an
//!    atomic action is *static* when its mean hand movement is below 0.2 m and
//!    *moving* otherwise: the paper's sentence states the two the other way
//!    round, which contradicts their meaning; we follow the meaning);
//!    relation attributes (*holding* when the mean final hand distance is
//!    below 0.15 m and the mean change below 0.1 m, *approaching* when only
//!    the first holds; the nearest qualifying target per hand of agent 2).
//!
//! Each stage runs several independent restarts (in parallel with rayon) and
//! keeps the one with the highest log posterior; the same seed and data give
//! the same grammar bit for bit. Progress goes to an [`Observer`].
//!
//! [`learn`] learns one category; [`learn_many`] learns several in parallel,
//! each with the result [`learn`] gives it alone. The two agents' atomic-action
//! stages run side by side; each agent's dictionary size is fixed or
//! chosen by a Bayesian information criterion on the learned parse
//! ([`ActionSizes`]).
//!
//! Depends on: `sag-aog`, `sag-dist`, `sag-segment`, `sag-skeleton`, `rand`,
//! `rand_xoshiro`, `rayon`. Must never depend on: kinematics, control or
//! hardware.

pub mod attributes;
mod construct;
pub mod gibbs;
pub mod metrics;
mod proposals;
pub mod sizes;
mod stages;

pub use proposals::{interval_proposals, merge_still};
pub use sizes::{ActionSizes, SizeChoice};
pub use stages::{learn, learn_many};

use sag_aog::{FitLimits, Grammar, ParseGraphs};
use sag_segment::SegmentConfig;
use sag_skeleton::clean::CleanConfig;
use sag_skeleton::grounding::{Grounding, GroundingConfig};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use gibbs::ChainError;

/// Why learning failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LearnError {
    /// No training sequences.
    #[error("no training sequences")]
    NoData,
    /// A configuration value is unusable.
    #[error("invalid learning config: {0}")]
    Config(String),
    /// No sequence could be cleaned and grounded; the first one's error.
    #[error("{name}: {source} (and no other sequence could be grounded)")]
    NothingGrounded {
        /// The first sequence.
        name: String,
        /// Why it could not be grounded.
        source: sag_skeleton::SkeletonError,
    },
    /// A sequence's channels could not be segmented.
    #[error("{name}: {source}")]
    Segment {
        /// The sequence.
        name: String,
        /// What the segmentation said.
        source: sag_segment::SegmentError,
    },
    /// Two inputs that must have the same length do not.
    #[error("{what}: lengths {left} and {right} differ")]
    LengthMismatch {
        /// What was compared.
        what: &'static str,
        /// Length of the first.
        left: usize,
        /// Length of the second.
        right: usize,
    },
    /// The sampler failed.
    #[error("{stage}: {source}")]
    Chain {
        /// Which stage.
        stage: String,
        /// Why.
        source: ChainError,
    },
}

/// The simulated-annealing schedule: sweep `k` runs at
/// `T_k = max(t_min, t0 * decay^k)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct Anneal {
    /// Starting temperature.
    pub t0: f64,
    /// Factor per sweep.
    pub decay: f64,
    /// Final temperature (near 0: the chain ends in a local maximum and stops).
    pub t_min: f64,
}

impl Default for Anneal {
    fn default() -> Self {
        Anneal {
            t0: 3.0,
            decay: 0.9,
            t_min: 0.05,
        }
    }
}

impl Anneal {
    /// The temperature of sweep `k`.
    pub fn temperature(&self, k: usize) -> f64 {
        (self.t0 * self.decay.powi(k.min(100_000) as i32)).max(self.t_min)
    }
}

/// Everything learning can be told; defaults are the paper's values where it
/// gives them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct LearnConfig {
    /// Size of the joint sub-task dictionary `|J|` (default 10: the paper
    /// leaves the sizes to the user; with fewer, distinct phases of the
    /// richer corpora share labels, and the hold of a handshake its reach;
    /// labels the data do not need stay small. See docs/benchmarks.md).
    pub joint_subtasks: usize,
    /// Sizes of the atomic-action dictionaries `|S_1|`, `|S_2|`: by default
    /// each agent's chosen by BIC from 5, 8, 12 and 16 ([`ActionSizes`]). A
    /// gesture without a relation needs more labels than an interaction
    /// that ends in one: at a fixed 5 / 5 Wave Hands waved back in 134 of
    /// 300 scanned runs, at 12 / 12 in 265, and 12 / 12 for every
    /// interaction cost Hand Over 34 of 348 runs; see [`ActionSizes`] and
    /// docs/evaluation.md, "Larger atomic-action dictionaries".
    pub actions: ActionSizes,
    /// Most sweeps per chain (the paper: converges within 100). A chain
    /// stops earlier only when the annealing has reached `t_min` and a
    /// sweep changes no label (about 40 sweeps with the default schedule).
    pub sweeps: usize,
    /// Independent restarts per stage; the best posterior wins (default 3:
    /// with chains annealed to the end, 3 find the semantics of 4, and
    /// every category learns in under 2 s on one core).
    pub restarts: usize,
    /// Seed of everything random.
    pub seed: u64,
    /// Annealing schedule.
    pub anneal: Anneal,
    /// Turning points of the joint angles.
    pub action_segments: SegmentConfig,
    /// Shortest proposed atomic-action interval and its suppression radius,
    /// in seconds: the frame counts of `action_segments` are raised to these
    /// at each sequence's frame rate (0.3 s and 0.25 s: an atomic action
    /// lasts at least a third of a second).
    pub action_seconds: (f64, f64),
    /// The same for joint sub-tasks (0.6 s and 0.5 s). The paper's joint
    /// sub-tasks are long-term and its atomic actions short-term; a longer
    /// minimum also keeps a relation that oscillates within a sub-task (the
    /// left-to-right hand distances while right hands shake) from cutting it
    /// at every swing.
    pub subtask_seconds: (f64, f64),
    /// Turning points of the relations.
    pub subtask_segments: SegmentConfig,
    /// Limits when fitting from few intervals.
    pub limits: FitLimits,
    /// Dirichlet smoothing of transitions and concurrency.
    pub alpha: f64,
    /// Transition edges below this are removed (paper: 0.05).
    pub prune_transitions: f64,
    /// Concurrency edges below this are removed (paper: 0.1).
    pub prune_concurrency: f64,
    /// A joint sub-task or atomic action that fewer training intervals
    /// carry than this keeps no edges (default 1: a node no interval
    /// carries). Such a node's terms are the fit's fallback and its
    /// smoothed transition and concurrency probabilities the Dirichlet
    /// prior (uniform, so above every pruning threshold): in inference it
    /// scored middling everywhere and won wherever the learned nodes fit
    /// badly (a seed-1 Shake Hands grammar held the robot in an empty
    /// sub-task). Raising it also cuts nodes fitted from very few
    /// intervals, which starves grammars learned from a handful of
    /// recordings. Its index stays (the parses use it).
    pub min_node_intervals: usize,
    /// Mean hand movement below this is a static limb, metres (paper: 0.2).
    pub static_hand_movement: f64,
    /// Mean final distance below this qualifies a relation, metres (paper: 0.15).
    pub near_distance: f64,
    /// Mean change below this makes it holding, metres (paper: 0.1).
    pub holding_change: f64,
    /// Per agent, whether consecutive atomic-action proposals over which
    /// the agent keeps still (neither hand leaves a ball of
    /// `static_hand_movement`, the paper's 0.2 m, around where it was at the
    /// first frame; [`merge_still`]) are one proposal (default: neither,
    /// the paper's proposals as they are). The turning points cut a long
    /// still stretch wherever the fidgeting changes pace, and since
    /// adjacent intervals take different labels, a wait then alternates
    /// between two labels with the same terms: a label of the dictionary
    /// spent on standing still, and a duration of one piece instead of the
    /// whole wait. For agent 2 in Wave Hands this is one of the things that
    /// keep the robot's arm down; joined, it waved in 142 of 300 synthetic
    /// test runs over twelve seeds instead of 87, but no change in any
    /// interaction was significant against the seed-to-seed variation
    /// (docs/evaluation.md), so it is not the default.
    pub merge_still: [bool; 2],
    /// Cleaning before grounding.
    pub clean: CleanConfig,
    /// Grounding.
    pub grounding: GroundingConfig,
}

/// Segmentation with bins of 10 estimated noise deviations (see
/// [`LearnConfig::default`]).
fn segments() -> SegmentConfig {
    let mut c = SegmentConfig::default();
    c.noise_bins = 10.0;
    c
}

impl Default for LearnConfig {
    fn default() -> Self {
        LearnConfig {
            joint_subtasks: 10,
            actions: ActionSizes::default(),
            sweeps: 100,
            restarts: 3,
            seed: 2017,
            anneal: Anneal::default(),
            // Kinect jitter is correlated from frame to frame (the synthetic
            // corpus uses an AR(1) coefficient of 0.6), and sag-segment's noise
            // estimate from second differences then falls short by a factor
            // of about 1.8 (variance 6 - 8 rho + 2 rho^2 instead of 6): bins of
            // 6 x 1.8 ~ 10 estimated standard deviations restore the intended width.
            action_segments: segments(),
            subtask_segments: segments(),
            action_seconds: (0.3, 0.25),
            subtask_seconds: (0.6, 0.5),
            limits: FitLimits::default(),
            alpha: 1.0,
            prune_transitions: 0.05,
            prune_concurrency: 0.1,
            min_node_intervals: 1,
            static_hand_movement: 0.2,
            near_distance: 0.15,
            holding_change: 0.1,
            merge_still: [false, false],
            // Kinect jitter of 1-3 cm is correlated over a few frames: smooth
            // a little more than the cleaning default before grounding.
            clean: {
                let mut c = CleanConfig::default();
                c.sigma = 2.0;
                c
            },
            grounding: GroundingConfig::default(),
        }
    }
}

/// Which part of learning a progress report is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StageName {
    /// Atomic actions of agent 1 or 2.
    Actions(u8),
    /// Joint sub-tasks.
    Subtasks,
}

/// One sweep's report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Which of [`learn_many`]'s jobs (0 for [`learn`]).
    pub job: usize,
    /// The stage.
    pub stage: StageName,
    /// The restart.
    pub restart: usize,
    /// The sweep, from 0.
    pub sweep: usize,
    /// Labels changed in the sweep.
    pub changed: usize,
    /// Log posterior of the chain after the sweep (the stage's terms only).
    pub log_posterior: f64,
    /// Temperature of the sweep.
    pub temperature: f64,
}

/// Receives progress; called from several threads when restarts run in parallel.
pub trait Observer: Sync {
    /// After every sweep of every chain.
    fn sweep(&self, _p: &Progress) {}
}

/// An observer that ignores everything.
pub struct Silent;
impl Observer for Silent {}

/// Passes reports on with the job they belong to.
struct Tagged<'a> {
    inner: &'a dyn Observer,
    job: usize,
}

impl Observer for Tagged<'_> {
    fn sweep(&self, p: &Progress) {
        self.inner.sweep(&Progress {
            job: self.job,
            ..*p
        });
    }
}

/// What learning produced.
#[derive(Debug, Clone)]
pub struct Learned {
    /// The ST-AOG.
    pub grammar: Grammar,
    /// The parse graphs of every training sequence.
    pub parses: Vec<ParseGraphs>,
    /// The groundings they parse.
    pub groundings: Vec<Grounding>,
    /// Names of the sequences that could not be grounded, and why; the
    /// others were learned from, and `parses` and `groundings` follow them.
    pub skipped: Vec<(String, String)>,
    /// Sweeps run by the winning chain of agent 1, agent 2 and the joint stage.
    pub sweeps: [usize; 3],
    /// The learner's own log posterior of the final parses (sum over
    /// sequences), computed from its interval tables.
    pub log_posterior: f64,
    /// How stable the relation attributes are: every attribute that some
    /// restart of the joint sub-task stage would bundle, with how many of
    /// the restarts do and whether the grammar (the best restart) does.
    pub agreement: Vec<Agreement>,
    /// The log posterior (joint sub-task terms) of each restart of the joint
    /// stage, in restart order.
    pub restart_log_posteriors: Vec<f64>,
    /// How the agents' dictionary sizes were chosen ([`ActionSizes::Chosen`];
    /// `None` for fixed sizes).
    pub sizes: Option<SizeChoice>,
}

/// One relation attribute across the restarts of the joint stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Agreement {
    /// In words, e.g. `holding: agent 2's right hand - agent 1's right hand`.
    pub attribute: String,
    /// Restarts whose sub-tasks have it.
    pub restarts: usize,
    /// Restarts in all.
    pub of: usize,
    /// Whether the learned grammar has it.
    pub in_grammar: bool,
}
