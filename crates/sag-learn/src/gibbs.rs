//! One Gibbs chain over the labels of proposed intervals (eq. 9-12), generic
//! over what is labelled: atomic actions of one agent, or joint sub-tasks.

use rand::{Rng, RngExt};
use sag_aog::{
    ActionModel, ActionStats, FitLimits, PreparedAction, PreparedSubtask, SubtaskModel,
    SubtaskStats,
};
use sag_dist::{DistError, TransitionTable};

/// What a chain labels: the features of an interval, the per-label
/// statistics, and the per-label model that scores an interval.
pub trait Stage {
    /// Features of one interval.
    type Feat: Clone;
    /// Sufficient statistics of one label.
    type Stats: Clone;
    /// The fitted model of one label.
    type Model: Clone;
    /// Empty statistics.
    fn empty(&self) -> Self::Stats;
    /// Adds an interval to a label's statistics.
    fn add(&self, s: &mut Self::Stats, f: &Self::Feat) -> Result<(), DistError>;
    /// Removes it again.
    fn remove(&self, s: &mut Self::Stats, f: &Self::Feat) -> Result<(), DistError>;
    /// Fits a label's model (falling back on `pooled` for scarce labels).
    fn fit(&self, s: &Self::Stats, pooled: &Self::Model) -> Result<Self::Model, DistError>;
    /// The same fit, started at `previous` (the label's model before one
    /// interval joined or left it): equal to [`Stage::fit`] to the solvers'
    /// tolerance and cheaper. The default is `fit`.
    fn refit(
        &self,
        s: &mut Self::Stats,
        pooled: &Self::Model,
        previous: &Self::Model,
    ) -> Result<Self::Model, DistError> {
        let _ = previous;
        self.fit(s, pooled)
    }
    /// Fits the pooled model of all intervals.
    fn fit_pooled(&self, s: &Self::Stats) -> Result<Self::Model, DistError>;
    /// ln of the likelihood and the label-dependent prior terms of one
    /// interval other than the transitions: eq. 10's `p(Gamma | tau, s) p(|tau| | s)`,
    /// or eq. 11-12's relation likelihood, duration and concurrency.
    fn score(&self, m: &Self::Model, f: &Self::Feat) -> f64;
}

/// Atomic actions of one agent (eq. 9-10).
#[derive(Debug, Clone, Copy)]
pub struct ActionStage {
    /// Fitting limits.
    pub limits: FitLimits,
}

impl Stage for ActionStage {
    type Feat = PreparedAction;
    type Stats = ActionStats;
    type Model = ActionModel;

    fn empty(&self) -> ActionStats {
        ActionStats::default()
    }
    fn add(&self, s: &mut ActionStats, f: &PreparedAction) -> Result<(), DistError> {
        s.add_prepared(f)
    }
    fn remove(&self, s: &mut ActionStats, f: &PreparedAction) -> Result<(), DistError> {
        s.remove_prepared(f)
    }
    fn fit(&self, s: &ActionStats, pooled: &ActionModel) -> Result<ActionModel, DistError> {
        s.fit(pooled, &self.limits)
    }
    fn refit(
        &self,
        s: &mut ActionStats,
        pooled: &ActionModel,
        previous: &ActionModel,
    ) -> Result<ActionModel, DistError> {
        s.fit_from(pooled, &self.limits, previous)
    }
    fn fit_pooled(&self, s: &ActionStats) -> Result<ActionModel, DistError> {
        s.fit_pooled(&self.limits)
    }
    fn score(&self, m: &ActionModel, f: &PreparedAction) -> f64 {
        m.ln_likelihood_prepared(f) + m.duration.ln_pdf_log(f.ln_frames)
    }
}

/// A joint sub-task interval: its relation features and how many of its
/// frames carry each atomic action of each agent.
#[derive(Debug, Clone, PartialEq)]
pub struct SubtaskFeat {
    /// Relation features.
    pub features: PreparedSubtask,
    /// `histogram[i][s]`: frames of the interval where agent `i + 1` does `s`.
    pub histogram: [Vec<u32>; 2],
}

/// Statistics of a joint sub-task: its relation statistics and the counts
/// of concurrent atomic actions.
#[derive(Debug, Clone)]
pub struct SubtaskStageStats {
    relation: SubtaskStats,
    counts: [Vec<u64>; 2],
}

/// A fitted joint sub-task with its concurrency `ln p(s_i | j)`.
#[derive(Debug, Clone)]
pub struct SubtaskStageModel {
    /// The relation model.
    pub model: SubtaskModel,
    /// `ln p(s_i | j)`, Dirichlet-smoothed.
    pub ln_concurrency: [Vec<f64>; 2],
}

/// Joint sub-tasks (eq. 11-12).
#[derive(Debug, Clone, Copy)]
pub struct SubtaskStage {
    /// Fitting limits.
    pub limits: FitLimits,
    /// Number of atomic actions of each agent.
    pub actions: [usize; 2],
    /// Dirichlet smoothing of the concurrency.
    pub alpha: f64,
}

impl SubtaskStage {
    fn concurrency(&self, counts: &[Vec<u64>; 2]) -> [Vec<f64>; 2] {
        std::array::from_fn(|i| {
            let total: u64 = counts[i].iter().sum();
            let denom = total as f64 + self.actions[i] as f64 * self.alpha;
            counts[i]
                .iter()
                .map(|&c| {
                    if denom > 0.0 {
                        ((c as f64 + self.alpha) / denom).ln()
                    } else {
                        -(self.actions[i] as f64).ln()
                    }
                })
                .collect()
        })
    }

    fn apply(
        &self,
        s: &mut SubtaskStageStats,
        f: &SubtaskFeat,
        add: bool,
    ) -> Result<(), DistError> {
        for i in 0..2 {
            if f.histogram[i].len() != s.counts[i].len() {
                return Err(DistError::DimensionMismatch {
                    expected: s.counts[i].len(),
                    got: f.histogram[i].len(),
                });
            }
        }
        if add {
            s.relation.add_prepared(&f.features)?;
        } else {
            s.relation.remove_prepared(&f.features)?;
        }
        for i in 0..2 {
            for (c, &h) in s.counts[i].iter_mut().zip(&f.histogram[i]) {
                if add {
                    *c += u64::from(h);
                } else {
                    *c = c.checked_sub(u64::from(h)).ok_or(DistError::NotPresent)?;
                }
            }
        }
        Ok(())
    }
}

impl Stage for SubtaskStage {
    type Feat = SubtaskFeat;
    type Stats = SubtaskStageStats;
    type Model = SubtaskStageModel;

    fn empty(&self) -> SubtaskStageStats {
        SubtaskStageStats {
            relation: SubtaskStats::default(),
            counts: [vec![0; self.actions[0]], vec![0; self.actions[1]]],
        }
    }
    fn add(&self, s: &mut SubtaskStageStats, f: &SubtaskFeat) -> Result<(), DistError> {
        self.apply(s, f, true)
    }
    fn remove(&self, s: &mut SubtaskStageStats, f: &SubtaskFeat) -> Result<(), DistError> {
        self.apply(s, f, false)
    }
    fn fit(
        &self,
        s: &SubtaskStageStats,
        pooled: &SubtaskStageModel,
    ) -> Result<SubtaskStageModel, DistError> {
        Ok(SubtaskStageModel {
            model: s.relation.fit(&pooled.model, &self.limits)?,
            ln_concurrency: self.concurrency(&s.counts),
        })
    }
    fn refit(
        &self,
        s: &mut SubtaskStageStats,
        pooled: &SubtaskStageModel,
        previous: &SubtaskStageModel,
    ) -> Result<SubtaskStageModel, DistError> {
        Ok(SubtaskStageModel {
            model: s
                .relation
                .fit_from(&pooled.model, &self.limits, &previous.model)?,
            ln_concurrency: self.concurrency(&s.counts),
        })
    }
    fn fit_pooled(&self, s: &SubtaskStageStats) -> Result<SubtaskStageModel, DistError> {
        Ok(SubtaskStageModel {
            model: s.relation.fit_pooled(&self.limits)?,
            ln_concurrency: self.concurrency(&s.counts),
        })
    }
    fn score(&self, m: &SubtaskStageModel, f: &SubtaskFeat) -> f64 {
        let mut s = m.model.ln_likelihood_prepared(&f.features)
            + m.model.duration.ln_pdf_log(f.features.ln_frames);
        for i in 0..2 {
            for (h, l) in f.histogram[i].iter().zip(&m.ln_concurrency[i]) {
                if *h > 0 {
                    s += f64::from(*h) * l;
                }
            }
        }
        s
    }
}

/// The state of one Gibbs chain: interval features of every sequence, their
/// labels, and per-label statistics and models kept in step with the labels.
#[derive(Debug, Clone)]
pub struct Chain<S: Stage> {
    /// What is labelled.
    pub stage: S,
    /// Number of labels.
    pub k: usize,
    feats: Vec<Vec<S::Feat>>,
    labels: Vec<Vec<usize>>,
    stats: Vec<S::Stats>,
    models: Vec<S::Model>,
    pooled: S::Model,
    transitions: TransitionTable,
}

/// Why a chain cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ChainError {
    /// Fewer than two labels, or no intervals.
    #[error("{0}")]
    Setup(String),
    /// Fitting failed (should not happen on grounded data).
    #[error("fitting: {0}")]
    Dist(#[from] DistError),
}

impl<S: Stage> Chain<S> {
    /// A chain with the given labels (adjacent intervals must differ).
    pub fn with_labels(
        stage: S,
        k: usize,
        feats: Vec<Vec<S::Feat>>,
        labels: Vec<Vec<usize>>,
        alpha: f64,
    ) -> Result<Self, ChainError> {
        if k < 2 {
            return Err(ChainError::Setup(format!(
                "need at least 2 labels, got {k}"
            )));
        }
        let mut all = stage.empty();
        let mut stats = vec![stage.empty(); k];
        let mut transitions = TransitionTable::new(k, alpha, false)?;
        let mut any = false;
        for (fs, ls) in feats.iter().zip(&labels) {
            if fs.len() != ls.len() {
                return Err(ChainError::Setup(
                    "features and labels differ in length".into(),
                ));
            }
            for (i, (f, &l)) in fs.iter().zip(ls).enumerate() {
                if l >= k || (i > 0 && ls[i - 1] == l) {
                    return Err(ChainError::Setup(format!(
                        "label {l} at interval {i} is out of range or equals its neighbour"
                    )));
                }
                stage.add(&mut all, f)?;
                stage.add(&mut stats[l], f)?;
                if i > 0 {
                    transitions.add(ls[i - 1], l)?;
                }
                any = true;
            }
        }
        if !any {
            return Err(ChainError::Setup("no intervals to label".into()));
        }
        let pooled = stage.fit_pooled(&all)?;
        let models = stats
            .iter()
            .map(|s| stage.fit(s, &pooled))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Chain {
            stage,
            k,
            feats,
            labels,
            stats,
            models,
            pooled,
            transitions,
        })
    }

    /// A chain with random labels, adjacent intervals distinct.
    pub fn random<R: Rng + ?Sized>(
        stage: S,
        k: usize,
        feats: Vec<Vec<S::Feat>>,
        alpha: f64,
        rng: &mut R,
    ) -> Result<Self, ChainError> {
        let labels = feats
            .iter()
            .map(|fs| {
                let mut ls: Vec<usize> = Vec::with_capacity(fs.len());
                for i in 0..fs.len() {
                    let mut l = rng.random_range(0..k.max(1));
                    if i > 0 && k > 1 && l == ls[i - 1] {
                        l = (l + 1 + rng.random_range(0..k - 1)) % k;
                    }
                    ls.push(l);
                }
                ls
            })
            .collect();
        Chain::with_labels(stage, k, feats, labels, alpha)
    }

    /// `feats()[n][i]`: the features of interval `i` of sequence `n`.
    /// Read-only: the chain's statistics follow its features and labels, so
    /// they change only through [`Chain::step`] and [`Chain::sweep`].
    pub fn feats(&self) -> &[Vec<S::Feat>] {
        &self.feats
    }

    /// `labels()[n][i]`: the label of interval `i` of sequence `n`.
    pub fn labels(&self) -> &[Vec<usize>] {
        &self.labels
    }

    /// The fitted model of every label.
    pub fn models(&self) -> &[S::Model] {
        &self.models
    }

    /// The transition counts.
    pub fn transitions(&self) -> &TransitionTable {
        &self.transitions
    }

    /// The log posterior of the current labelling under the current models:
    /// every interval's score plus the transitions.
    pub fn log_posterior(&self) -> f64 {
        let mut total = 0.0;
        for (fs, ls) in self.feats.iter().zip(&self.labels) {
            for (i, (f, &l)) in fs.iter().zip(ls).enumerate() {
                total += self.stage.score(&self.models[l], f);
                if i > 0 {
                    total += self.transitions.ln_prob(ls[i - 1], l);
                }
            }
        }
        total
    }

    /// One Gibbs step at temperature `temp` on interval `i` of sequence `n`:
    /// take the interval out of its label's statistics and the transition
    /// counts, score every label that differs from both neighbours,
    /// sample one with probability proportional to `exp(score / temp)`, and
    /// put the interval back under it. Returns whether the label changed.
    ///
    /// The label left and the label joined are refitted with
    /// [`Stage::refit`] from their previous models (one interval away), which
    /// gives the maximum-likelihood fits to about 1e-13 at a fraction of the
    /// cost of fitting afresh; the step's conditional is the one of eq. 9
    /// with every model refitted without the interval (tested against exact
    /// enumeration).
    pub fn step<R: Rng + ?Sized>(
        &mut self,
        n: usize,
        i: usize,
        temp: f64,
        rng: &mut R,
    ) -> Result<bool, ChainError> {
        let cur = self.labels[n][i];
        let prev = i.checked_sub(1).map(|j| self.labels[n][j]);
        let next = self.labels[n].get(i + 1).copied();
        // Fields are borrowed one by one (the features stay where they
        // are: no copy per step).
        let f = &self.feats[n][i];
        self.stage.remove(&mut self.stats[cur], f)?;
        if let Some(p) = prev {
            self.transitions.remove(p, cur)?;
        }
        if let Some(x) = next {
            self.transitions.remove(cur, x)?;
        }
        let without = self
            .stage
            .refit(&mut self.stats[cur], &self.pooled, &self.models[cur])?;
        let kept = std::mem::replace(&mut self.models[cur], without);
        let mut cands: Vec<(usize, f64)> = Vec::with_capacity(self.k);
        for s in 0..self.k {
            if Some(s) == prev || Some(s) == next {
                continue;
            }
            let mut score = self.stage.score(&self.models[s], f);
            if let Some(p) = prev {
                score += self.transitions.ln_prob(p, s);
            }
            if let Some(x) = next {
                score += self.transitions.ln_prob(s, x);
            }
            cands.push((s, score));
        }
        let chosen = sample_tempered(&cands, temp, rng).unwrap_or(cur);
        self.stage.add(&mut self.stats[chosen], f)?;
        if let Some(p) = prev {
            self.transitions.add(p, chosen)?;
        }
        if let Some(x) = next {
            self.transitions.add(chosen, x)?;
        }
        // Unchanged label: its statistics are back where they were, and so
        // is its model (kept, rather than refitted, which would only add rounding).
        self.models[chosen] = if chosen == cur {
            kept
        } else {
            self.stage
                .refit(&mut self.stats[chosen], &self.pooled, &self.models[chosen])?
        };
        self.labels[n][i] = chosen;
        Ok(chosen != cur)
    }

    /// One sweep over every interval in order; returns how many changed label.
    pub fn sweep<R: Rng + ?Sized>(&mut self, temp: f64, rng: &mut R) -> Result<usize, ChainError> {
        let mut changed = 0;
        for n in 0..self.feats.len() {
            for i in 0..self.feats[n].len() {
                changed += usize::from(self.step(n, i, temp, rng)?);
            }
        }
        Ok(changed)
    }
}

/// Samples an index of `cands` with probability proportional to
/// `exp(score / temp)` (log-sum-exp safe); `None` when there is no candidate.
/// Scores of `-inf` and NaN have probability 0; if some score is `+inf`, the
/// draw is uniform over the `+inf` ones; if none is finite or `+inf`, it is
/// uniform over all. A temperature that is not positive acts as 1e-12 (the
/// draw is then the argmax, ties uniform).
pub fn sample_tempered<R: Rng + ?Sized>(
    cands: &[(usize, f64)],
    temp: f64,
    rng: &mut R,
) -> Option<usize> {
    if cands.is_empty() {
        return None;
    }
    let t = temp.max(1e-12);
    let max = cands
        .iter()
        .map(|c| c.1)
        .filter(|s| !s.is_nan())
        .fold(f64::NEG_INFINITY, f64::max);
    let weights: Vec<f64> = if max == f64::INFINITY {
        cands
            .iter()
            .map(|c| if c.1 == f64::INFINITY { 1.0 } else { 0.0 })
            .collect()
    } else if max.is_finite() {
        cands
            .iter()
            .map(|c| {
                if c.1.is_nan() {
                    0.0
                } else {
                    ((c.1 - max) / t).exp()
                }
            })
            .collect()
    } else {
        vec![1.0; cands.len()]
    };
    let total: f64 = weights.iter().sum();
    let mut u = rng.random::<f64>() * total;
    for (c, w) in cands.iter().zip(&weights) {
        if u < *w {
            return Some(c.0);
        }
        u -= w;
    }
    cands
        .iter()
        .zip(&weights)
        .rev()
        .find(|(_, w)| **w > 0.0)
        .map(|(c, _)| c.0)
}
