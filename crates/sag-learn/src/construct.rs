//! The ST-AOG's construction from the final chains (Sec. VI-C): pruned
//! transition and concurrency edges, motion and relation attributes, and
//! how many restarts of the joint stage agree on each relation attribute.

use sag_aog::{Edge, Edges, Grammar, Provenance};

use crate::gibbs::{ActionStage, Chain, SubtaskStage};
use crate::stages::Run;
use crate::{Agreement, LearnConfig, attributes};

/// The relation attributes of every restart of the joint stage, counted.
pub(crate) fn agreement(
    grammar: &Grammar,
    runs: &[Run<SubtaskStage>],
    cfg: &LearnConfig,
) -> Vec<Agreement> {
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

pub(crate) fn table(t: &sag_dist::TransitionTable) -> Vec<Vec<f64>> {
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
pub(crate) fn build(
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
