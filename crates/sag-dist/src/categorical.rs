//! Categorical distributions and transition tables with additive (Dirichlet)
//! smoothing: the multinomial priors of eq. 8 (transitions between atomic
//! actions and between joint sub-tasks, and the concurrency `p(s | j)`).

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::error::DistError;
use crate::{LogDensity, SufficientStats};

/// A distribution over the categories `0..len`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CategoricalParams", into = "CategoricalParams")]
pub struct Categorical {
    probs: Vec<f64>,
    ln_probs: Vec<f64>,
}

/// The serialised form of a [`Categorical`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CategoricalParams {
    /// One probability per category, summing to 1.
    pub probs: Vec<f64>,
}

impl TryFrom<CategoricalParams> for Categorical {
    type Error = DistError;
    fn try_from(p: CategoricalParams) -> Result<Self, DistError> {
        Categorical::new(&p.probs)
    }
}

impl From<Categorical> for CategoricalParams {
    fn from(d: Categorical) -> Self {
        CategoricalParams { probs: d.probs }
    }
}

impl Categorical {
    /// From non-negative finite weights, not all zero; they are normalised.
    pub fn new(weights: &[f64]) -> Result<Self, DistError> {
        if weights.is_empty() {
            return Err(DistError::NoCategories);
        }
        for (index, &w) in weights.iter().enumerate() {
            if !w.is_finite() {
                return Err(DistError::NonFinite { index, value: w });
            }
            if w < 0.0 {
                return Err(DistError::OutOfSupport {
                    index,
                    value: w,
                    support: "weights >= 0",
                });
            }
        }
        let total: f64 = weights.iter().sum();
        if !(total > 0.0) {
            return Err(DistError::InvalidParameter {
                name: "weights",
                value: total,
                reason: "must not all be zero",
            });
        }
        let probs: Vec<f64> = weights.iter().map(|w| w / total).collect();
        let ln_probs = probs.iter().map(|p| p.ln()).collect();
        Ok(Categorical { probs, ln_probs })
    }

    /// The posterior mean under a symmetric Dirichlet(`alpha`) prior:
    /// `p_k = (c_k + alpha) / (N + K alpha)`. `alpha = 0` is the MLE.
    pub fn from_counts(counts: &[u64], alpha: f64) -> Result<Self, DistError> {
        check_alpha(alpha)?;
        let w: Vec<f64> = counts.iter().map(|&c| c as f64 + alpha).collect();
        Categorical::new(&w)
    }

    /// Fits from observed categories in `0..len` with smoothing `alpha`.
    pub fn fit(data: &[usize], len: usize, alpha: f64) -> Result<Self, DistError> {
        let mut stats = CategoricalStats::new(len, alpha)?;
        for k in data {
            stats.add(k)?;
        }
        stats.fit()
    }

    /// Number of categories.
    pub fn len(&self) -> usize {
        self.probs.len()
    }

    /// Always false: a categorical has at least one category.
    pub fn is_empty(&self) -> bool {
        self.probs.is_empty()
    }

    /// The probabilities.
    pub fn probs(&self) -> &[f64] {
        &self.probs
    }

    /// Probability of category `k` (0 outside the range).
    pub fn prob(&self, k: usize) -> f64 {
        self.probs.get(k).copied().unwrap_or(0.0)
    }

    /// Log probability of category `k` (`-inf` outside the range).
    pub fn ln_prob(&self, k: usize) -> f64 {
        self.ln_probs.get(k).copied().unwrap_or(f64::NEG_INFINITY)
    }

    /// Draws a category by inversion of the cumulative probabilities.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        let u: f64 = rng.random();
        let mut acc = 0.0;
        let mut last = 0;
        for (k, &p) in self.probs.iter().enumerate() {
            if p > 0.0 {
                acc += p;
                last = k;
                if u < acc {
                    return k;
                }
            }
        }
        last // only reached through rounding, when u is within an ulp of 1
    }
}

impl LogDensity<usize> for Categorical {
    fn ln_pdf(&self, x: &usize) -> f64 {
        self.ln_prob(*x)
    }
}

impl rand::distr::Distribution<usize> for Categorical {
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        Categorical::sample(self, rng)
    }
}

fn check_alpha(alpha: f64) -> Result<(), DistError> {
    if !alpha.is_finite() || alpha < 0.0 {
        return Err(DistError::InvalidParameter {
            name: "alpha",
            value: alpha,
            reason: "must be finite and non-negative",
        });
    }
    Ok(())
}

/// Counts over `0..len` with Dirichlet smoothing `alpha`; add, remove and
/// [`CategoricalStats::ln_prob`] are O(1), so a Gibbs step reads smoothed
/// probabilities straight off the counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CategoricalStats {
    counts: Vec<u64>,
    total: u64,
    alpha: f64,
}

impl CategoricalStats {
    /// Empty counts over `len >= 1` categories.
    pub fn new(len: usize, alpha: f64) -> Result<Self, DistError> {
        if len == 0 {
            return Err(DistError::NoCategories);
        }
        check_alpha(alpha)?;
        Ok(Self {
            counts: vec![0; len],
            total: 0,
            alpha,
        })
    }

    /// The counts.
    pub fn counts(&self) -> &[u64] {
        &self.counts
    }

    /// The smoothing constant.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// `ln((c_k + alpha) / (N + K alpha))`, O(1); `-inf` outside the range.
    /// With nothing counted and `alpha = 0` (no data and no prior) every
    /// category is equally likely: `-ln K`.
    pub fn ln_prob(&self, k: usize) -> f64 {
        let Some(&c) = self.counts.get(k) else {
            return f64::NEG_INFINITY;
        };
        let len = self.counts.len() as f64;
        let denom = self.total as f64 + len * self.alpha;
        if denom <= 0.0 {
            return -len.ln();
        }
        ((c as f64 + self.alpha) / denom).ln()
    }
}

impl SufficientStats<usize> for CategoricalStats {
    type Model = Categorical;

    fn add(&mut self, k: &usize) -> Result<(), DistError> {
        let len = self.counts.len();
        let c = self
            .counts
            .get_mut(*k)
            .ok_or(DistError::CategoryOutOfRange { index: *k, len })?;
        *c += 1;
        self.total += 1;
        Ok(())
    }

    fn remove(&mut self, k: &usize) -> Result<(), DistError> {
        let len = self.counts.len();
        let c = self
            .counts
            .get_mut(*k)
            .ok_or(DistError::CategoryOutOfRange { index: *k, len })?;
        if *c == 0 {
            return Err(DistError::NotPresent);
        }
        *c -= 1;
        self.total -= 1;
        Ok(())
    }

    fn count(&self) -> usize {
        self.total as usize
    }

    /// The smoothed distribution; with no counts and `alpha = 0`, uniform.
    fn fit(&self) -> Result<Categorical, DistError> {
        if self.total == 0 && self.alpha == 0.0 {
            return Categorical::new(&vec![1.0; self.counts.len()]);
        }
        Categorical::from_counts(&self.counts, self.alpha)
    }
}

/// A table of transition counts between `len` states (`from` -> `to`), each
/// row smoothed by a symmetric Dirichlet(`alpha`). Rows with no counts and
/// `alpha = 0` read as uniform. A self-transition can be excluded, as the
/// paper's adjacent intervals always carry different labels: then each row
/// is a distribution over the other `len - 1` states.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransitionTable {
    len: usize,
    counts: Vec<u64>,
    row_totals: Vec<u64>,
    alpha: f64,
    allow_self: bool,
}

impl TransitionTable {
    /// An empty table over `len >= 1` states. With `allow_self = false`,
    /// `len` must be at least 2 and self-transitions have probability 0.
    pub fn new(len: usize, alpha: f64, allow_self: bool) -> Result<Self, DistError> {
        if len == 0 || (!allow_self && len < 2) {
            return Err(DistError::NoCategories);
        }
        check_alpha(alpha)?;
        Ok(Self {
            len,
            counts: vec![0; len * len],
            row_totals: vec![0; len],
            alpha,
            allow_self,
        })
    }

    /// Number of states.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: a table has at least one state.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The smoothing constant.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// Whether self-transitions are allowed.
    pub fn allows_self(&self) -> bool {
        self.allow_self
    }

    /// The count of `from -> to` (0 outside the range).
    pub fn count_of(&self, from: usize, to: usize) -> u64 {
        if from >= self.len || to >= self.len {
            return 0;
        }
        self.counts[from * self.len + to]
    }

    fn check(&self, from: usize, to: usize) -> Result<usize, DistError> {
        for k in [from, to] {
            if k >= self.len {
                return Err(DistError::CategoryOutOfRange {
                    index: k,
                    len: self.len,
                });
            }
        }
        if !self.allow_self && from == to {
            return Err(DistError::InvalidParameter {
                name: "to",
                value: to as f64,
                reason: "self-transitions are excluded from this table",
            });
        }
        Ok(from * self.len + to)
    }

    /// Counts one transition.
    pub fn add(&mut self, from: usize, to: usize) -> Result<(), DistError> {
        let i = self.check(from, to)?;
        self.counts[i] += 1;
        self.row_totals[from] += 1;
        Ok(())
    }

    /// Removes one counted transition.
    pub fn remove(&mut self, from: usize, to: usize) -> Result<(), DistError> {
        let i = self.check(from, to)?;
        if self.counts[i] == 0 {
            return Err(DistError::NotPresent);
        }
        self.counts[i] -= 1;
        self.row_totals[from] -= 1;
        Ok(())
    }

    /// `ln p(to | from)`, O(1): `-inf` outside the range or for an excluded
    /// self-transition.
    pub fn ln_prob(&self, from: usize, to: usize) -> f64 {
        if from >= self.len || to >= self.len || (!self.allow_self && from == to) {
            return f64::NEG_INFINITY;
        }
        let targets = if self.allow_self {
            self.len
        } else {
            self.len - 1
        } as f64;
        let denom = self.row_totals[from] as f64 + targets * self.alpha;
        if denom <= 0.0 {
            return -targets.ln();
        }
        ((self.counts[from * self.len + to] as f64 + self.alpha) / denom).ln()
    }

    /// `p(to | from)`.
    pub fn prob(&self, from: usize, to: usize) -> f64 {
        self.ln_prob(from, to).exp()
    }

    /// The smoothed row `p(. | from)` as a [`Categorical`].
    pub fn row(&self, from: usize) -> Result<Categorical, DistError> {
        if from >= self.len {
            return Err(DistError::CategoryOutOfRange {
                index: from,
                len: self.len,
            });
        }
        let w: Vec<f64> = (0..self.len).map(|to| self.prob(from, to)).collect();
        Categorical::new(&w)
    }
}

impl SufficientStats<(usize, usize)> for TransitionTable {
    type Model = Vec<Categorical>;

    fn add(&mut self, x: &(usize, usize)) -> Result<(), DistError> {
        TransitionTable::add(self, x.0, x.1)
    }

    fn remove(&mut self, x: &(usize, usize)) -> Result<(), DistError> {
        TransitionTable::remove(self, x.0, x.1)
    }

    fn count(&self) -> usize {
        self.row_totals.iter().sum::<u64>() as usize
    }

    /// Every row as a [`Categorical`].
    fn fit(&self) -> Result<Vec<Categorical>, DistError> {
        (0..self.len).map(|from| self.row(from)).collect()
    }
}
