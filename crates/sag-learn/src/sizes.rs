//! Choosing each agent's atomic-action dictionary size by a Bayesian
//! information criterion on the parse the learner finds (issue 12;
//! docs/evaluation.md, "Larger atomic-action dictionaries").
//!
//! [`learn_choosing_sizes`] learns the category at every candidate size
//! (both agents alike), scores each agent's learned parse by
//! [`parse_bic`], keeps per agent the size of the lowest, and learns once
//! more when the two agents' choices differ. Five labels suit the
//! interactions that end in a relation, twelve the gesture without one
//! (Wave Hands), which a single size for every interaction cannot serve.

use sag_aog::intervals_of;
use sag_skeleton::{Agent, Sequence};

use crate::{LearnConfig, LearnError, Learned, Observer, learn};

/// The sizes [`learn_choosing_sizes`] tries by default.
pub const SIZES: [usize; 4] = [5, 8, 12, 16];

/// Parameters of one atomic action's terms: per limb eight von Mises of
/// two (the arm angles' change and final value) and two hand terms of six
/// (a Weibull and two von Mises each), and the duration's two.
pub const ACTION_PARAMETERS: usize = 2 * (8 * 2 + 2 * 6) + 2;

/// `BIC = -2 ln L + p ln n` of agent `a`'s atomic actions in `l`: `ln L` the
/// parse's motion likelihood, action durations and action transitions
/// (eq. 4, 8), `n` the agent's intervals, `p` [`ACTION_PARAMETERS`] per
/// label that holds an interval and one transition probability per pair of
/// them. Lower is better.
pub fn parse_bic(l: &Learned, a: Agent) -> Result<f64, LearnError> {
    let i = a.index();
    let (mut ln_l, mut n) = (0.0, 0usize);
    for (g, pg) in l.groundings.iter().zip(&l.parses) {
        let lp = l
            .grammar
            .log_posterior(g, pg)
            .map_err(|e| LearnError::Config(format!("scoring the parse: {e}")))?;
        ln_l += lp.motion[i] + lp.action_durations[i] + lp.action_transitions[i];
        n += intervals_of(pg.actions(a)).len();
    }
    let used = l.grammar.actions[i].iter().filter(|m| m.count > 0).count();
    let p = (used * ACTION_PARAMETERS + used * used) as f64;
    Ok(-2.0 * ln_l + p * (n.max(1) as f64).ln())
}

/// What [`learn_choosing_sizes`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct SizeChoice {
    /// The sizes tried, in order.
    pub sizes: Vec<usize>,
    /// Per agent, the BIC of the parse learned at each size.
    pub bic: [Vec<f64>; 2],
    /// Per agent, the size kept.
    pub chosen: [usize; 2],
}

/// Learns `category` with each agent's dictionary size chosen from `sizes`
/// by [`parse_bic`] (ties to the smaller size): the grammar learned at the
/// chosen sizes (`cfg.actions` is not used), and the choice. Errors: no
/// size, a size below 2, or what [`learn`] says.
pub fn learn_choosing_sizes(
    category: &str,
    seqs: &[Sequence],
    cfg: &LearnConfig,
    sizes: &[usize],
    observer: &dyn Observer,
) -> Result<(Learned, SizeChoice), LearnError> {
    if sizes.is_empty() {
        return Err(LearnError::Config(
            "no dictionary size to choose from".into(),
        ));
    }
    let mut runs = Vec::with_capacity(sizes.len());
    let mut bic = [Vec::new(), Vec::new()];
    for &k in sizes {
        let mut c = cfg.clone();
        c.actions = [k, k];
        let l = learn(category, seqs, &c, observer)?;
        for a in [Agent::One, Agent::Two] {
            bic[a.index()].push(parse_bic(&l, a)?);
        }
        runs.push(l);
    }
    let best = |b: &[f64]| -> usize {
        let mut i = 0;
        for (j, v) in b.iter().enumerate() {
            if *v < b[i] || (*v == b[i] && sizes[j] < sizes[i]) {
                i = j;
            }
        }
        i
    };
    let (i1, i2) = (best(&bic[0]), best(&bic[1]));
    let chosen = [sizes[i1], sizes[i2]];
    let learned = if i1 == i2 {
        runs.swap_remove(i1)
    } else {
        let mut c = cfg.clone();
        c.actions = chosen;
        learn(category, seqs, &c, observer)?
    };
    Ok((
        learned,
        SizeChoice {
            sizes: sizes.to_vec(),
            bic,
            chosen,
        },
    ))
}
