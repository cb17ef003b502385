//! The (joint sub-task, robot action) pairs Alg. 1 considers at a step.

use sag_aog::Grammar;

/// What the previous step executed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Previous {
    /// Its joint sub-task.
    pub j: usize,
    /// Its robot (agent 2) atomic action.
    pub s2: usize,
}

/// Every pair `(j, s2)` compatible with agent 1's atomic action `s1` under
/// the grammar's pruned edges (Sec. VI-C, Alg. 1): `j` has a concurrency
/// edge to `s1` and one to `s2`; and, after a previous step, `j` continues
/// the previous joint sub-task or follows it by a transition edge, and
/// `s2` continues the previous robot action or follows it by one. In
/// increasing `(j, s2)` order. Empty when nothing is compatible (the loop
/// then holds the robot).
pub fn compatible(grammar: &Grammar, s1: usize, previous: Option<Previous>) -> Vec<(usize, usize)> {
    let e = &grammar.edges;
    let concurrent = |agent: usize, j: usize, s: usize| {
        e.concurrency[agent]
            .iter()
            .any(|x| x.from == j && x.to == s)
    };
    let follows = |edges: &[sag_aog::Edge], a: usize, b: usize| {
        a == b || edges.iter().any(|x| x.from == a && x.to == b)
    };
    let mut out = Vec::new();
    for j in 0..grammar.subtasks.len() {
        if !concurrent(0, j, s1) {
            continue;
        }
        if let Some(p) = previous
            && !follows(&e.subtask_transitions, p.j, j)
        {
            continue;
        }
        for s2 in 0..grammar.actions[1].len() {
            if !concurrent(1, j, s2) {
                continue;
            }
            if let Some(p) = previous
                && !follows(&e.action_transitions[1], p.s2, s2)
            {
                continue;
            }
            out.push((j, s2));
        }
    }
    out
}
