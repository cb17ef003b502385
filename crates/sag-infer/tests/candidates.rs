//! The compatible (joint sub-task, robot action) pairs, against the edges
//! read one by one.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::shake as grammar;
use proptest::prelude::*;
use sag_aog::Edge;
use sag_infer::{Previous, compatible};

fn has(edges: &[Edge], from: usize, to: usize) -> bool {
    edges.iter().any(|e| e.from == from && e.to == to)
}

proptest! {
    #![proptest_config(sag_testkit::config(256, 0x494e_4601))]

    /// The enumeration equals the definition evaluated pair by pair, on the
    /// learned grammar with edges pruned at random.
    #[test]
    fn the_pairs_are_exactly_those_the_edges_allow(
        s1 in 0usize..5,
        prev in proptest::option::of((0usize..10, 0usize..5)),
        keep in prop::collection::vec(any::<bool>(), 5 * 200),
    ) {
        // The learned grammar with a random half of every edge list pruned,
        // so that the lists differ from each other.
        let mut g = grammar().clone();
        let mut k = keep.iter().cycle();
        let mut prune = |v: &mut Vec<Edge>| v.retain(|_| *k.next().unwrap_or(&true));
        prune(&mut g.edges.subtask_transitions);
        prune(&mut g.edges.action_transitions[0]);
        prune(&mut g.edges.action_transitions[1]);
        prune(&mut g.edges.concurrency[0]);
        prune(&mut g.edges.concurrency[1]);
        let previous = prev.map(|(j, s2)| Previous { j, s2 });
        let got = compatible(&g, s1, previous);
        let e = &g.edges;
        let mut want = Vec::new();
        for j in 0..g.subtasks.len() {
            for s2 in 0..g.actions[1].len() {
                let ok = has(&e.concurrency[0], j, s1)
                    && has(&e.concurrency[1], j, s2)
                    && previous.is_none_or(|p| {
                        (p.j == j || has(&e.subtask_transitions, p.j, j))
                            && (p.s2 == s2 || has(&e.action_transitions[1], p.s2, s2))
                    });
                if ok {
                    want.push((j, s2));
                }
            }
        }
        prop_assert_eq!(got, want);
    }
}

#[test]
fn a_learned_grammar_offers_pairs_for_the_actions_it_has_seen() {
    let g = grammar();
    let total: usize = (0..g.actions[0].len())
        .map(|s1| compatible(g, s1, None).len())
        .sum();
    assert!(total > 0);
    // Continuing the same pair is always allowed when its edges exist.
    for s1 in 0..g.actions[0].len() {
        for (j, s2) in compatible(g, s1, None) {
            assert!(compatible(g, s1, Some(Previous { j, s2 })).contains(&(j, s2)));
        }
    }
}
