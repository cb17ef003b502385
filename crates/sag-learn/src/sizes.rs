//! Each agent's atomic-action dictionary size, fixed or chosen by a
//! Bayesian information criterion on the parse the learner finds (issue
//! 12; docs/evaluation.md, "Larger atomic-action dictionaries").
//!
//! By default ([`ActionSizes::default`], `sag learn --actions auto`)
//! [`learn`](crate::learn) chooses: for each agent it runs the
//! atomic-action stage at the candidate sizes in ascending order, scores
//! each parse by [`parse_bic`], and stops at the first size that does not
//! lower it; the joint sub-task stage then runs once, on the agents' chosen
//! parses. On the training splits five labels come out for the
//! interactions that end in a relation and twelve for the gesture without
//! one (Wave Hands), which a single size for every interaction cannot
//! serve; from more recordings every interaction keeps more.

use std::ops::Range;

use sag_aog::{ActionModel, Interval, action_features, intervals_of};
use sag_skeleton::Agent;
use sag_skeleton::grounding::Grounding;
use serde::{Deserialize, Serialize};

use crate::{LearnError, Learned};

/// The sizes the default [`ActionSizes::Chosen`] tries.
pub const SIZES: [usize; 4] = [5, 8, 12, 16];

/// Parameters of one atomic action's terms: per limb eight von Mises of
/// two (the arm angles' change and final value) and two hand terms of six
/// (a Weibull and two von Mises each), and the duration's two.
pub const ACTION_PARAMETERS: usize = 2 * (8 * 2 + 2 * 6) + 2;

/// The sizes of the atomic-action dictionaries `|S_1|`, `|S_2|`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionSizes {
    /// These sizes, agent 1's and agent 2's.
    Fixed([usize; 2]),
    /// Each agent's size chosen from these (ascending, each at least 2):
    /// the atomic-action stage runs at each in turn while [`parse_bic`]
    /// falls, and the last size that lowered it is kept. The walk stops at
    /// the first rise because the criterion fell and then rose in size in
    /// every case measured (five interactions, four learner seeds, sizes
    /// 5 to 16; docs/evaluation.md); it saves the larger sizes' stages for
    /// the interactions that keep five labels.
    Chosen(Vec<usize>),
}

impl Default for ActionSizes {
    /// Chosen from [`SIZES`]. From the training splits Wave Hands waved
    /// back in 265 of 300 scanned runs over twelve learner seeds (12 / 12)
    /// against 134 at a fixed 5 / 5, and the interactions that end in a
    /// relation kept 5 / 5 and did what they did at it; from the whole
    /// synthetic corpus the criterion keeps 8 to 16 labels an agent, and
    /// the robot reached the purpose more often with them than at 5 / 5 on
    /// people of another corpus (docs/evaluation.md, "Larger atomic-action
    /// dictionaries").
    fn default() -> Self {
        ActionSizes::Chosen(SIZES.to_vec())
    }
}

impl ActionSizes {
    /// Refuses sizes below 2 (adjacent intervals must differ), an empty
    /// or unordered candidate list.
    pub fn check(&self) -> Result<(), LearnError> {
        let bad = |why: &str| Err(LearnError::Config(format!("atomic-action sizes: {why}")));
        match self {
            ActionSizes::Fixed(k) if k.iter().any(|&k| k < 2) => {
                bad("every dictionary needs at least 2 labels (adjacent intervals must differ)")
            }
            ActionSizes::Fixed(_) => Ok(()),
            ActionSizes::Chosen(s) if s.is_empty() => bad("no size to choose from"),
            ActionSizes::Chosen(s) if s.iter().any(|&k| k < 2) => {
                bad("every dictionary needs at least 2 labels (adjacent intervals must differ)")
            }
            ActionSizes::Chosen(s) if s.windows(2).any(|w| w[0] >= w[1]) => {
                bad("the sizes to choose from must ascend")
            }
            ActionSizes::Chosen(_) => Ok(()),
        }
    }
}

/// How each agent's dictionary size was chosen ([`ActionSizes::Chosen`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SizeChoice {
    /// The candidate sizes, ascending.
    pub sizes: Vec<usize>,
    /// Per agent, the BIC of the parse learned at each size tried: the
    /// first `bic[a].len()` of `sizes` (the walk stops at the first rise).
    pub bic: [Vec<f64>; 2],
    /// Per agent, the size kept.
    pub chosen: [usize; 2],
}

/// `BIC = -2 ln L + p ln n` of agent `a`'s atomic actions in `l`: `ln L` the
/// parse's motion likelihood, action durations and action transitions
/// (eq. 4, 8), `n` the agent's intervals, `p` [`ACTION_PARAMETERS`] per
/// label that holds an interval and one transition probability per pair of
/// them. Lower is better. Errors: a parse that does not fit the grammar
/// or its grounding.
pub fn parse_bic(l: &Learned, a: Agent) -> Result<f64, LearnError> {
    let i = a.index();
    let k = l.grammar.actions[i].len();
    if l.parses.len() != l.groundings.len() {
        return Err(LearnError::LengthMismatch {
            what: "parses and groundings",
            left: l.parses.len(),
            right: l.groundings.len(),
        });
    }
    let mut parses = Vec::with_capacity(l.parses.len());
    for (pg, g) in l.parses.iter().zip(&l.groundings) {
        if pg.actions(a).len() != g.len() {
            return Err(LearnError::LengthMismatch {
                what: "a parse and its grounding",
                left: pg.actions(a).len(),
                right: g.len(),
            });
        }
        let ivs = intervals_of(pg.actions(a));
        if let Some(iv) = ivs.iter().find(|iv| iv.label >= k) {
            return Err(LearnError::Config(format!(
                "scoring the parse: agent {} action label {} of {k}",
                i + 1,
                iv.label
            )));
        }
        parses.push(ivs);
    }
    Ok(bic(
        &l.grammar.actions[i],
        &l.grammar.action_transitions[i],
        &l.groundings,
        &parses,
        a,
    ))
}

/// The criterion of [`parse_bic`] from an agent's action models, their
/// transition probabilities and its intervals in each grounding (labels
/// within `models`, ranges within their grounding).
pub(crate) fn bic(
    models: &[ActionModel],
    transitions: &[Vec<f64>],
    groundings: &[Grounding],
    parses: &[Vec<Interval>],
    a: Agent,
) -> f64 {
    let ln = |p: f64| if p > 0.0 { p.ln() } else { f64::NEG_INFINITY };
    let (mut ln_l, mut n) = (0.0, 0usize);
    for (g, ivs) in groundings.iter().zip(parses) {
        for (k, iv) in ivs.iter().enumerate() {
            let Some(m) = models.get(iv.label) else {
                return f64::INFINITY;
            };
            let range: Range<usize> = iv.range.start.min(g.len())..iv.range.end.min(g.len());
            ln_l += m.ln_likelihood(&action_features(g, a, range.clone()))
                + m.duration.ln_pdf(range.len() as f64);
            if k > 0 {
                let p = transitions
                    .get(ivs[k - 1].label)
                    .and_then(|row| row.get(iv.label))
                    .copied()
                    .unwrap_or(0.0);
                ln_l += ln(p);
            }
        }
        n += ivs.len();
    }
    let used = models.iter().filter(|m| m.count > 0).count();
    let p = (used * ACTION_PARAMETERS + used * used) as f64;
    -2.0 * ln_l + p * (n.max(1) as f64).ln()
}
