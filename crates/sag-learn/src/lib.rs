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
pub mod gibbs;
pub mod metrics;
pub mod sizes;

pub use sizes::{ActionSizes, SizeChoice};

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use sag_aog::{
    Edge, Edges, FitLimits, Grammar, Interval, ParseGraphs, Provenance, action_features, labels_of,
    subtask_features,
};
use sag_segment::SegmentConfig;
use sag_skeleton::clean::{CleanConfig, clean};
use sag_skeleton::grounding::{Grounding, GroundingConfig, ground};
use sag_skeleton::{Agent, Sequence};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use gibbs::{ActionStage, Chain, ChainError, Stage, SubtaskFeat, SubtaskStage};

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

/// The interval proposals of one sequence, as [`learn`] makes them: for
/// `Some(agent)` the atomic-action intervals of that agent (turning points
/// of its eight arm angles), for `None` the joint sub-task intervals
/// (turning points of the relation channels). `g` is the sequence's
/// grounding after cleaning.
pub fn interval_proposals(
    seq: &Sequence,
    g: &Grounding,
    agent: Option<Agent>,
    cfg: &LearnConfig,
) -> Result<Vec<std::ops::Range<usize>>, LearnError> {
    match agent {
        Some(a) => action_proposals(seq, g, a, cfg),
        None => subtask_proposals(seq, g, cfg),
    }
}

/// Atomic-action proposals of agent `a`: turning points of its eight arm
/// angles, with consecutive proposals over which the agent keeps still
/// joined into one when [`LearnConfig::merge_still`] says so.
fn action_proposals(
    seq: &Sequence,
    g: &Grounding,
    a: Agent,
    cfg: &LearnConfig,
) -> Result<Vec<std::ops::Range<usize>>, LearnError> {
    let ivs = proposals(
        seq,
        &action_channels(g, a),
        &cfg.action_segments,
        cfg.action_seconds,
    )?;
    let (frames, merge) = match a {
        Agent::One => (&g.agent1, cfg.merge_still[0]),
        Agent::Two => (&g.agent2, cfg.merge_still[1]),
    };
    if !merge {
        return Ok(ivs);
    }
    Ok(merge_still(ivs, frames, cfg.static_hand_movement))
}

/// Joins consecutive intervals while neither hand of the joined interval
/// leaves the ball of radius `radius` around where it was at the joined
/// interval's first frame (positions in the agent's own base frame, so
/// walking with the arms still is keeping still). Greedy from the first
/// interval on; intervals that do not touch (`end != start`), or that reach
/// past `frames`, are never joined. Linear in the frames.
pub fn merge_still(
    ivs: Vec<std::ops::Range<usize>>,
    frames: &[sag_skeleton::grounding::AgentFrame],
    radius: f64,
) -> Vec<std::ops::Range<usize>> {
    // Whether every frame of `range` is within `radius` of frame `from`.
    let within = |from: usize, range: std::ops::Range<usize>| {
        let (Some(first), Some(fs)) = (frames.get(from), frames.get(range)) else {
            return false;
        };
        fs.iter()
            .all(|f| (0..2).all(|l| (f.hands[l] - first.hands[l]).length() <= radius))
    };
    // The intervals so far, and whether the last one is still.
    let mut out: Vec<std::ops::Range<usize>> = Vec::with_capacity(ivs.len());
    let mut still = false;
    for iv in ivs {
        match out.last_mut() {
            Some(cur) if still && cur.end == iv.start && within(cur.start, iv.clone()) => {
                cur.end = iv.end;
            }
            _ => {
                still = within(iv.start, iv.clone());
                out.push(iv);
            }
        }
    }
    out
}

/// Joint sub-task proposals: turning points of the relation channels, and,
/// for every run of frames where a hand pair (or a hand and the object) is
/// within the near distance of the relation attributes, the frames where the
/// distance passes half way between the near distance and the run's
/// closest approach, going in and coming out (contact onset and release).
fn subtask_proposals(
    seq: &Sequence,
    g: &Grounding,
    cfg: &LearnConfig,
) -> Result<Vec<std::ops::Range<usize>>, LearnError> {
    let base = proposals(
        seq,
        &relation_channels(g),
        &cfg.subtask_segments,
        cfg.subtask_seconds,
    )?;
    let n = g.len();
    // Each contact onset and release, with the length of its near run.
    let mut cuts: Vec<(usize, usize)> = Vec::new();
    for ch in distance_channels(g) {
        let near: Vec<bool> = ch.iter().map(|d| *d < cfg.near_distance).collect();
        let mut t = 0;
        while t < near.len() {
            if near[t] {
                let start = t;
                while t < near.len() && near[t] {
                    t += 1;
                }
                let len = t - start;
                // Contact begins where the distance has fallen half way from
                // the near distance to the run's closest approach, and ends
                // where it has risen back there: the reach then ends near
                // the contact (its final distance well inside the near
                // distance), and a touch with no plateau stays with its reach.
                let run = &ch[start..t];
                let low = run.iter().copied().fold(f64::INFINITY, f64::min);
                let level = 0.5 * (low + cfg.near_distance);
                let first = run.iter().position(|d| *d <= level).unwrap_or(0);
                let last = run
                    .iter()
                    .rposition(|d| *d <= level)
                    .unwrap_or(run.len().saturating_sub(1));
                let (onset, release) = (start + first, start + last + 1);
                if onset > 0 {
                    cuts.push((onset, len));
                }
                if release < near.len() {
                    cuts.push((release, len));
                }
            } else {
                t += 1;
            }
        }
    }
    if cuts.is_empty() {
        return Ok(base);
    }
    let min = ((cfg.action_seconds.0 * seq.fps).round() as usize).max(1);
    // The crossings of the longest near runs first; keep those at least
    // `min` from every crossing kept before and from the ends, then the
    // turning points not too near any crossing.
    cuts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let mut kept: Vec<usize> = Vec::new();
    for (c, _) in cuts {
        if c >= min && c + min <= n && kept.iter().all(|&k| k.abs_diff(c) >= min) {
            kept.push(c);
        }
    }
    for r in base.iter().skip(1) {
        if kept.iter().all(|&k| r.start.abs_diff(k) >= min) {
            kept.push(r.start);
        }
    }
    kept.sort_unstable();
    Ok(sag_segment::intervals_from_points(&kept, n))
}

/// The four hand-hand distances `|d_ll'|` over the sequence.
fn hand_distances(g: &Grounding) -> impl Iterator<Item = Vec<f64>> + '_ {
    (0..4).map(|k| {
        g.relations
            .iter()
            .map(|r| r.d[k / 2][k % 2].length())
            .collect()
    })
}

/// The hand-hand distances and agent 2's hand-object distances (infinite
/// where the object is not seen).
fn distance_channels(g: &Grounding) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = hand_distances(g).collect();
    if g.relations.iter().any(|r| r.object.is_some()) {
        for lp in 0..2 {
            out.push(
                g.relations
                    .iter()
                    .map(|r| r.object.map_or(f64::INFINITY, |v| v[1][lp].length()))
                    .collect(),
            );
        }
    }
    out
}

fn unwrap_angles(x: &mut [f64]) {
    for t in 1..x.len() {
        x[t] = x[t - 1] + sag_dist::angle_diff(x[t], x[t - 1]);
    }
}

/// Interval proposals over the whole sequence from the given channels, with
/// the minimum interval and suppression radius raised to `seconds`
/// at the sequence's frame rate.
fn proposals(
    seq: &Sequence,
    channels: &[Vec<f64>],
    seg: &SegmentConfig,
    seconds: (f64, f64),
) -> Result<Vec<std::ops::Range<usize>>, LearnError> {
    let frames = |s: f64| (s * seq.fps).round().max(0.0) as usize;
    let seg = {
        let mut value = seg.clone();
        value.min_interval = seg.min_interval.max(frames(seconds.0));
        value.nms_radius = seg.nms_radius.max(frames(seconds.1));
        value
    };
    let refs: Vec<&[f64]> = channels.iter().map(Vec::as_slice).collect();
    sag_segment::intervals(&refs, &seg).map_err(|source| LearnError::Segment {
        name: seq.meta.name.clone(),
        source,
    })
}

fn action_channels(g: &Grounding, a: Agent) -> Vec<Vec<f64>> {
    let frames = if a == Agent::One {
        &g.agent1
    } else {
        &g.agent2
    };
    let mut out = Vec::with_capacity(8);
    for l in 0..2 {
        for k in 0..4 {
            let mut x: Vec<f64> = frames.iter().map(|f| f.angles[l][k]).collect();
            unwrap_angles(&mut x);
            out.push(x);
        }
    }
    out
}

/// The channels whose turning points propose joint sub-task intervals: the
/// relative facing `o` (unwrapped), the base distance `|x|`, the four hand
/// distances `|d_ll'|` and, with an object, agent 2's hand-object distances.
/// The paper segments "the normalized sequences of O, X and D"; distances
/// turn where the relation turns, whereas the vector components also turn
/// whenever either body moves or turns.
fn relation_channels(g: &Grounding) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    let mut o: Vec<f64> = g.relations.iter().map(|r| r.o).collect();
    unwrap_angles(&mut o);
    out.push(o);
    out.push(g.relations.iter().map(|r| r.x.length()).collect());
    out.extend(hand_distances(g));
    if g.relations.iter().any(|r| r.object.is_some()) {
        for lp in 0..2 {
            let mut last = 0.0;
            out.push(
                g.relations
                    .iter()
                    .map(|r| {
                        if let Some(v) = r.object {
                            last = v[1][lp].length();
                        }
                        last
                    })
                    .collect(),
            );
        }
    }
    out
}

/// A finished chain, the sweeps it ran, and its log posterior.
type Run<S> = (Chain<S>, usize, f64);

/// Runs `restarts` chains and returns every one of them in restart order
/// with the index of the best by log posterior (ties: the lowest restart).
fn best_chain<S>(
    stage: S,
    stage_name: StageName,
    k: usize,
    feats: &[Vec<S::Feat>],
    cfg: &LearnConfig,
    salt: u64,
    observer: &dyn Observer,
) -> Result<(Vec<Run<S>>, usize), LearnError>
where
    S: Stage + Clone + Send + Sync,
    S::Feat: Send + Sync,
    S::Stats: Send,
    S::Model: Send,
{
    let name = format!("{stage_name:?}");
    let wrap = |source: ChainError| LearnError::Chain {
        stage: name.clone(),
        source,
    };
    let runs: Vec<Result<Run<S>, LearnError>> = (0..cfg.restarts.max(1))
        .into_par_iter()
        .map(|r| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(
                cfg.seed
                    ^ salt.wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    ^ (r as u64).wrapping_mul(0xD1B5_4A32_D192_ED03),
            );
            let mut chain = Chain::random(stage.clone(), k, feats.to_vec(), cfg.alpha, &mut rng)
                .map_err(wrap)?;
            let mut sweeps = 0;
            for s in 0..cfg.sweeps {
                let temperature = cfg.anneal.temperature(s);
                let changed = chain.sweep(temperature, &mut rng).map_err(wrap)?;
                sweeps = s + 1;
                observer.sweep(&Progress {
                    job: 0,
                    stage: stage_name,
                    restart: r,
                    sweep: s,
                    changed,
                    log_posterior: chain.log_posterior(),
                    temperature,
                });
                // Converged only once the schedule has cooled to its end: a
                // sweep without changes at a high temperature is chance,
                // not a maximum (the chain used to stop there, often after
                // five sweeps at T = 1.8).
                if changed == 0 && temperature <= cfg.anneal.t_min {
                    break;
                }
            }
            let lp = chain.log_posterior();
            Ok((chain, sweeps, lp))
        })
        .collect();
    let runs: Vec<Run<S>> = runs.into_iter().collect::<Result<_, _>>()?;
    let mut best: Option<usize> = None;
    for (i, run) in runs.iter().enumerate() {
        if best.is_none_or(|b| run.2 > runs[b].2) {
            best = Some(i);
        }
    }
    let b = best.ok_or_else(|| LearnError::Config("no restarts".into()))?;
    Ok((runs, b))
}

/// Learns several categories at once: the jobs `(category, sequences)` run in
/// parallel with rayon, and each runs its restarts in parallel as [`learn`]
/// does. Results come in the order of `jobs`, each the one [`learn`] gives
/// for that job alone, bit for bit (every random stream is seeded from the
/// config, not from the schedule); reports carry the job's index in
/// [`Progress::job`].
pub fn learn_many(
    jobs: &[(&str, &[Sequence])],
    cfg: &LearnConfig,
    observer: &dyn Observer,
) -> Vec<Result<Learned, LearnError>> {
    jobs.par_iter()
        .enumerate()
        .map(|(job, (category, seqs))| {
            learn(
                category,
                seqs,
                cfg,
                &Tagged {
                    inner: observer,
                    job,
                },
            )
        })
        .collect()
}

/// Learns the ST-AOG of `category` from its training sequences.
///
/// ```
/// use sag_learn::{LearnConfig, Silent, learn};
/// use sag_synth::{Category, SynthConfig, generate};
///
/// let seqs: Vec<_> = (0..6)
///     .map(|i| generate(Category::ShakeHands, 1, i, 2017, &SynthConfig::default()))
///     .collect::<Result<_, _>>()?;
/// let mut cfg = LearnConfig::default();
/// cfg.restarts = 1;
/// let learned = learn("shake-hands", &seqs, &cfg, &Silent)?;
/// assert_eq!(learned.parses.len(), 6);
/// assert_eq!(learned.grammar.subtasks.len(), cfg.joint_subtasks);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn learn(
    category: &str,
    seqs: &[Sequence],
    cfg: &LearnConfig,
    observer: &dyn Observer,
) -> Result<Learned, LearnError> {
    if seqs.is_empty() {
        return Err(LearnError::NoData);
    }
    if cfg.joint_subtasks < 2 {
        return Err(LearnError::Config(
            "every dictionary needs at least 2 labels (adjacent intervals must differ)".into(),
        ));
    }
    cfg.actions.check()?;
    if !(cfg.alpha > 0.0) {
        return Err(LearnError::Config("alpha must be positive".into()));
    }
    let data = prepare(seqs, cfg)?;
    // 1. Atomic actions, per agent: the two agents' stages are independent
    // (each chain seeded from the config, the agent and the restart), so
    // they run side by side.
    let (one, two) = rayon::join(
        || agent_stage(&data, Agent::One, cfg, observer),
        || agent_stage(&data, Agent::Two, cfg, observer),
    );
    let (one, two) = (one?, two?);
    let choice = match &cfg.actions {
        ActionSizes::Fixed(_) => None,
        ActionSizes::Chosen(sizes) => Some(SizeChoice {
            sizes: sizes.clone(),
            bic: [one.1.clone(), two.1.clone()],
            chosen: [one.0.chain.k, two.0.chain.k],
        }),
    };
    finish(category, data, [one.0, two.0], choice, cfg, observer)
}

/// The training sequences that could be cleaned and grounded, and the
/// others with why.
struct Prepared<'a> {
    seqs: Vec<&'a Sequence>,
    groundings: Vec<Grounding>,
    skipped: Vec<(String, String)>,
}

/// Grounds every sequence; one that cannot be grounded (a tracking gap
/// longer than cleaning fills) is skipped and reported, not fatal.
fn prepare<'a>(seqs: &'a [Sequence], cfg: &LearnConfig) -> Result<Prepared<'a>, LearnError> {
    let grounded: Vec<Result<Grounding, sag_skeleton::SkeletonError>> = seqs
        .par_iter()
        .map(|s| {
            let mut s2 = s.clone();
            clean(&mut s2, &cfg.clean)?;
            ground(&s2, &cfg.grounding)
        })
        .collect();
    let mut skipped = Vec::new();
    let mut kept = Vec::new();
    let mut groundings = Vec::new();
    for (s, g) in seqs.iter().zip(grounded) {
        match g {
            Ok(g) => {
                kept.push(s);
                groundings.push(g);
            }
            Err(e) => skipped.push((s.meta.name.clone(), e)),
        }
    }
    if kept.is_empty() {
        let (name, source) = skipped.swap_remove(0);
        return Err(LearnError::NothingGrounded { name, source });
    }
    let skipped = skipped
        .into_iter()
        .map(|(n, e)| (n, e.to_string()))
        .collect();
    Ok(Prepared {
        seqs: kept,
        groundings,
        skipped,
    })
}

/// One agent's atomic-action stage at one dictionary size: the interval
/// proposals of each sequence, the winning chain and the sweeps it ran.
struct AgentActions {
    intervals: Vec<Vec<std::ops::Range<usize>>>,
    chain: Chain<ActionStage>,
    sweeps: usize,
}

/// Agent `agent`'s atomic-action stage at the size `cfg.actions` gives it,
/// or at the size chosen by the walk of [`ActionSizes::Chosen`] with the
/// BIC of every size tried (empty for a fixed size).
fn agent_stage(
    data: &Prepared<'_>,
    agent: Agent,
    cfg: &LearnConfig,
    observer: &dyn Observer,
) -> Result<(AgentActions, Vec<f64>), LearnError> {
    let i = agent.index();
    let mut intervals = Vec::with_capacity(data.seqs.len());
    let mut feats = Vec::with_capacity(data.seqs.len());
    for (s, g) in data.seqs.iter().zip(&data.groundings) {
        let ivs = action_proposals(s, g, agent, cfg)?;
        feats.push(
            ivs.iter()
                .map(|r| action_features(g, agent, r.clone()).prepare())
                .collect::<Vec<_>>(),
        );
        intervals.push(ivs);
    }
    let run = |k: usize| -> Result<AgentActions, LearnError> {
        let stage = ActionStage { limits: cfg.limits };
        let (mut runs, best) = best_chain(
            stage,
            StageName::Actions(i as u8 + 1),
            k,
            &feats,
            cfg,
            1 + i as u64,
            observer,
        )?;
        let (chain, sweeps, _) = runs.swap_remove(best);
        Ok(AgentActions {
            intervals: intervals.clone(),
            chain,
            sweeps,
        })
    };
    match &cfg.actions {
        ActionSizes::Fixed(k) => Ok((run(k[i])?, Vec::new())),
        ActionSizes::Chosen(sizes) => {
            let mut bics = Vec::with_capacity(sizes.len());
            let mut best: Option<(AgentActions, f64)> = None;
            for &k in sizes {
                let here = run(k)?;
                let parses: Vec<Vec<Interval>> = here
                    .intervals
                    .iter()
                    .zip(here.chain.labels())
                    .map(|(ivs, labels)| {
                        ivs.iter()
                            .zip(labels)
                            .map(|(r, &label)| Interval {
                                range: r.clone(),
                                label,
                            })
                            .collect()
                    })
                    .collect();
                let b = sizes::bic(
                    here.chain.models(),
                    &table(here.chain.transitions()),
                    &data.groundings,
                    &parses,
                    agent,
                );
                bics.push(b);
                match &best {
                    Some((_, lowest)) if !(b < *lowest) => break,
                    _ => best = Some((here, b)),
                }
            }
            let (chosen, _) = best.ok_or_else(|| {
                LearnError::Config("atomic-action sizes: no size to choose from".into())
            })?;
            Ok((chosen, bics))
        }
    }
}

/// The joint sub-task stage on the agents' atomic actions, and the ST-AOG.
fn finish(
    category: &str,
    data: Prepared<'_>,
    agents: [AgentActions; 2],
    sizes: Option<SizeChoice>,
    cfg: &LearnConfig,
    observer: &dyn Observer,
) -> Result<Learned, LearnError> {
    let Prepared {
        seqs,
        groundings,
        skipped,
    } = data;
    let actions = [agents[0].chain.k, agents[1].chain.k];
    let mut sweeps = [agents[0].sweeps, agents[1].sweeps, 0];
    // Per-frame action labels.
    let per_frame = |i: usize, n: usize| -> Vec<usize> {
        let ivs: Vec<Interval> = agents[i].intervals[n]
            .iter()
            .zip(&agents[i].chain.labels()[n])
            .map(|(r, &l)| Interval {
                range: r.clone(),
                label: l,
            })
            .collect();
        labels_of(&ivs, groundings[n].len())
    };
    let s1: Vec<Vec<usize>> = (0..seqs.len()).map(|n| per_frame(0, n)).collect();
    let s2: Vec<Vec<usize>> = (0..seqs.len()).map(|n| per_frame(1, n)).collect();
    // 2. Joint sub-tasks.
    let mut joint_intervals = Vec::with_capacity(seqs.len());
    let mut feats = Vec::with_capacity(seqs.len());
    for (n, (s, g)) in seqs.iter().zip(&groundings).enumerate() {
        let ivs = subtask_proposals(s, g, cfg)?;
        feats.push(
            ivs.iter()
                .map(|r| {
                    let mut histogram = [vec![0u32; actions[0]], vec![0u32; actions[1]]];
                    for t in r.clone() {
                        histogram[0][s1[n][t]] += 1;
                        histogram[1][s2[n][t]] += 1;
                    }
                    SubtaskFeat {
                        features: subtask_features(g, r.clone()).prepare(),
                        histogram,
                    }
                })
                .collect::<Vec<_>>(),
        );
        joint_intervals.push(ivs);
    }
    let stage = SubtaskStage {
        limits: cfg.limits,
        actions,
        alpha: cfg.alpha,
    };
    let (joint_runs, best) = best_chain(
        stage,
        StageName::Subtasks,
        cfg.joint_subtasks,
        &feats,
        cfg,
        3,
        observer,
    )?;
    let (joint_chain, n, _) = &joint_runs[best];
    sweeps[2] = *n;
    // 3. The grammar.
    let parses: Vec<ParseGraphs> = (0..seqs.len())
        .map(|n| {
            let ivs: Vec<Interval> = joint_intervals[n]
                .iter()
                .zip(&joint_chain.labels()[n])
                .map(|(r, &l)| Interval {
                    range: r.clone(),
                    label: l,
                })
                .collect();
            ParseGraphs {
                j: labels_of(&ivs, groundings[n].len()),
                s1: s1[n].clone(),
                s2: s2[n].clone(),
            }
        })
        .collect();
    let action_chains = [&agents[0].chain, &agents[1].chain];
    let mut grammar = build(category, action_chains, joint_chain, cfg);
    let restart_log_posteriors: Vec<f64> = joint_runs.iter().map(|r| r.2).collect();
    let agreement = agreement(&grammar, &joint_runs, cfg);
    // The learner's own posterior, from its interval tables.
    let mut total = 0.0;
    for chain in action_chains {
        total += chain.log_posterior();
    }
    total += joint_chain.log_posterior();
    let chosen = match &sizes {
        Some(c) => format!(" (chosen by BIC from {:?})", c.sizes),
        None => String::new(),
    };
    grammar.provenance = Provenance {
        sequences: seqs.len(),
        seed: cfg.seed,
        log_posterior: total,
        frame_rate: seqs.iter().map(|s| s.fps).sum::<f64>() / seqs.len().max(1) as f64,
        notes: format!(
            "sag-learn {}: {} sequences skipped, |J| {}, |S| {:?}{chosen}, still stretches joined {:?}, {} restarts, sweeps run {:?}, anneal t0 {} decay {} t_min {}",
            env!("CARGO_PKG_VERSION"),
            skipped.len(),
            cfg.joint_subtasks,
            actions,
            cfg.merge_still,
            cfg.restarts,
            sweeps,
            cfg.anneal.t0,
            cfg.anneal.decay,
            cfg.anneal.t_min
        ),
    };
    Ok(Learned {
        grammar,
        parses,
        groundings,
        skipped,
        sweeps,
        log_posterior: total,
        agreement,
        restart_log_posteriors,
        sizes,
    })
}

/// The relation attributes of every restart of the joint stage, counted.
fn agreement(grammar: &Grammar, runs: &[Run<SubtaskStage>], cfg: &LearnConfig) -> Vec<Agreement> {
    let words = |relations: &[sag_aog::RelationAttr]| -> Vec<String> {
        let mut v: Vec<String> = relations.iter().map(|r| r.describe()).collect();
        v.sort();
        v.dedup();
        v
    };
    let mut seen: Vec<(String, usize)> = Vec::new();
    for (chain, _, _) in runs {
        let mut here: Vec<String> = Vec::new();
        for m in chain.models() {
            here.extend(words(&attributes::relation_attributes(&m.model, cfg)));
        }
        here.sort();
        here.dedup();
        for w in here {
            match seen.iter_mut().find(|(a, _)| *a == w) {
                Some(e) => e.1 += 1,
                None => seen.push((w, 1)),
            }
        }
    }
    let mine: Vec<String> = grammar
        .subtasks
        .iter()
        .flat_map(|m| words(&m.relations))
        .collect();
    let mut out: Vec<Agreement> = seen
        .into_iter()
        .map(|(attribute, restarts)| Agreement {
            in_grammar: mine.contains(&attribute),
            attribute,
            restarts,
            of: runs.len(),
        })
        .collect();
    out.sort_by(|a, b| {
        b.restarts
            .cmp(&a.restarts)
            .then(a.attribute.cmp(&b.attribute))
    });
    out
}

fn table(t: &sag_dist::TransitionTable) -> Vec<Vec<f64>> {
    (0..t.len())
        .map(|a| (0..t.len()).map(|b| t.prob(a, b)).collect())
        .collect()
}

/// The transitions of at least `threshold` between nodes that are `used`.
fn edges_of(m: &[Vec<f64>], threshold: f64, used: &[bool]) -> Vec<Edge> {
    let used = |k: usize| used.get(k).copied().unwrap_or(false);
    let mut out = Vec::new();
    for (from, row) in m.iter().enumerate() {
        for (to, &p) in row.iter().enumerate() {
            if p >= threshold && used(from) && used(to) {
                out.push(Edge { from, to, p });
            }
        }
    }
    out
}

/// ST-AOG construction (Sec. VI-C) from the final chains.
fn build(
    category: &str,
    actions: [&Chain<ActionStage>; 2],
    joint: &Chain<SubtaskStage>,
    cfg: &LearnConfig,
) -> Grammar {
    let mut action_models: [Vec<sag_aog::ActionModel>; 2] =
        [actions[0].models().to_vec(), actions[1].models().to_vec()];
    for models in &mut action_models {
        for m in models.iter_mut() {
            m.motion = attributes::motion_attributes(m, cfg);
        }
    }
    let mut subtasks = Vec::with_capacity(joint.k);
    let mut concurrency = Vec::with_capacity(joint.k);
    for sm in joint.models() {
        let mut m = sm.model.clone();
        m.relations = attributes::relation_attributes(&m, cfg);
        subtasks.push(m);
        concurrency.push([
            sm.ln_concurrency[0]
                .iter()
                .map(|l| l.exp())
                .collect::<Vec<_>>(),
            sm.ln_concurrency[1].iter().map(|l| l.exp()).collect(),
        ]);
    }
    let subtask_transitions = table(joint.transitions());
    let action_transitions = [
        table(actions[0].transitions()),
        table(actions[1].transitions()),
    ];
    let min = cfg.min_node_intervals;
    let used_j: Vec<bool> = subtasks.iter().map(|m| m.count >= min).collect();
    let used_a: [Vec<bool>; 2] = [0, 1].map(|i| {
        action_models[i]
            .iter()
            .map(|m| m.count >= min)
            .collect::<Vec<bool>>()
    });
    let conc_edges = |i: usize| {
        let mut v = Vec::new();
        for (j, c) in concurrency.iter().enumerate() {
            for (s, &p) in c[i].iter().enumerate() {
                if p >= cfg.prune_concurrency && used_j[j] && used_a[i][s] {
                    v.push(Edge { from: j, to: s, p });
                }
            }
        }
        v
    };
    let edges = Edges {
        subtask_transitions: edges_of(&subtask_transitions, cfg.prune_transitions, &used_j),
        action_transitions: [
            edges_of(&action_transitions[0], cfg.prune_transitions, &used_a[0]),
            edges_of(&action_transitions[1], cfg.prune_transitions, &used_a[1]),
        ],
        concurrency: [conc_edges(0), conc_edges(1)],
    };
    Grammar {
        format: sag_aog::FORMAT.to_owned(),
        version: sag_aog::VERSION,
        category: category.to_owned(),
        subtasks,
        actions: action_models,
        subtask_transitions,
        action_transitions,
        concurrency,
        edges,
        provenance: Provenance::default(),
    }
}
