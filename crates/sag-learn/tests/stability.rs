//! Learned semantics that hold for every seed, not one: seeds 2017 to
//! 2026 with the default settings (issue 10). Every row of the seed table
//! is tested here: the synthetic ones at 10 of 10 (9 of 10 for every Shake
//! Hands scenario together), the real SBU clips at 9 of 10;
//! `tests/seeds.rs` prints the whole table (see docs/benchmarks.md).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::{has, resample, sbu};
use sag_aog::{Grammar, Relation, Target};
use sag_learn::{LearnConfig, Silent, learn};
use sag_skeleton::Sequence;
use sag_synth::{Category, SynthConfig, generate};

fn corpus(c: Category, scenario: u8) -> Vec<Sequence> {
    let n = c
        .table1()
        .iter()
        .find(|(s, _)| *s == scenario)
        .map_or(0, |x| x.1);
    (0..n)
        .map(|i| generate(c, scenario, i, 2017, &SynthConfig::default()).unwrap())
        .collect()
}

/// The seeds for which `holds` fails.
fn failing(c: Category, scenario: u8, holds: impl Fn(&Grammar) -> bool) -> Vec<u64> {
    let seqs = corpus(c, scenario);
    (2017..2027u64)
        .filter(|&seed| {
            let mut cfg = LearnConfig::default();
            cfg.seed = seed;
            !holds(&learn(c.name(), &seqs, &cfg, &Silent).unwrap().grammar)
        })
        .collect()
}

#[test]
fn shake_hands_holds_right_hands_for_every_seed() {
    let bad = failing(Category::ShakeHands, 1, |g| {
        has(g, 1, Target::Hand(1), &[Relation::Holding])
    });
    assert!(bad.is_empty(), "no right-right holding for seeds {bad:?}");
}

#[test]
fn hand_over_relates_the_right_hand_to_the_cup_for_every_seed() {
    let bad = failing(Category::HandOver, 1, |g| {
        has(
            g,
            1,
            Target::Object,
            &[Relation::Approaching, Relation::Holding],
        )
    });
    assert!(bad.is_empty(), "no cup relation for seeds {bad:?}");
}

#[test]
fn pull_up_holds_both_crossed_hand_pairs_for_every_seed() {
    let bad = failing(Category::PullUp, 1, |g| {
        has(g, 1, Target::Hand(0), &[Relation::Holding])
            && has(g, 0, Target::Hand(1), &[Relation::Holding])
    });
    assert!(
        bad.is_empty(),
        "a crossed pair without holding for seeds {bad:?}"
    );
}

#[test]
fn wave_hands_has_no_relation_for_any_seed() {
    let bad = failing(Category::WaveHands, 2, |g| {
        g.subtasks.iter().all(|m| m.relations.is_empty())
    });
    assert!(bad.is_empty(), "a hand relation for seeds {bad:?}");
}

#[test]
fn high_five_approaches_with_the_right_hands_for_every_seed() {
    let bad = failing(Category::HighFive, 1, |g| {
        has(g, 1, Target::Hand(1), &[Relation::Approaching])
    });
    assert!(
        bad.is_empty(),
        "no right-right approaching for seeds {bad:?}"
    );
}

/// The shipped SBU handshakes (9 real clips of 8 actor pairs, 15 fps), and
/// the same clips interpolated to 30 fps, a sensor's other rate: the hold
/// between the right hands in at least 9 of 10 seeds each (measured: 9 and
/// 10; on seeds 3000-3019, 18 and 19 of 20).
#[test]
fn sbu_handshakes_hold_right_hands_for_nine_seeds_in_ten_at_15_and_30_fps() {
    let seqs = sbu("shake-hands");
    // A midpoint between every two frames: the clips at twice their rate.
    let doubled: Vec<Sequence> = seqs.iter().map(|s| resample(s, 1, 2)).collect();
    for (rate, set) in [("15 fps", &seqs), ("30 fps", &doubled)] {
        let hits = (2017..2027u64)
            .filter(|&seed| {
                let mut cfg = LearnConfig::default();
                cfg.seed = seed;
                has(
                    &learn("shake-hands", set, &cfg, &Silent).unwrap().grammar,
                    1,
                    Target::Hand(1),
                    &[Relation::Holding],
                )
            })
            .count();
        assert!(hits >= 9, "{rate}: holding in {hits} of 10 seeds");
    }
}

#[test]
fn shake_hands_of_every_scenario_holds_right_hands_for_nine_seeds_in_ten() {
    let seqs: Vec<Sequence> = [1u8, 2, 3, 4]
        .iter()
        .flat_map(|&s| corpus(Category::ShakeHands, s))
        .collect();
    let hits = (2017..2027u64)
        .filter(|&seed| {
            let mut cfg = LearnConfig::default();
            cfg.seed = seed;
            has(
                &learn("shake-hands", &seqs, &cfg, &Silent).unwrap().grammar,
                1,
                Target::Hand(1),
                &[Relation::Holding],
            )
        })
        .count();
    assert!(hits >= 9, "holding in {hits} of 10 seeds");
}

#[test]
fn nodes_that_no_interval_carries_keep_no_edges() {
    // Every edge of the pruned graph joins nodes that at least one
    // training interval carries; an empty node (the Shake Hands grammar of
    // Sec. VIII's split at each of these seeds has one) keeps no edge,
    // although its smoothed probabilities (the uniform prior) pass every
    // threshold.
    let cfg = LearnConfig::default();
    assert_eq!(cfg.min_node_intervals, 1);
    let mut empty = 0;
    // The last with a robot dictionary larger than two recordings need,
    // so that some node of agent 2 is empty where agent 1's of the same
    // index is not.
    let mut one_sided = false;
    // The default sizes (chosen by BIC) at three seeds, and a lopsided pair.
    for (seed, actions) in [(1u64, None), (2, None), (3, None), (1, Some([3, 40]))] {
        // Sec. VIII's training split, corpus and learner at the seed.
        let (train, _) = sag_synth::protocol_split(Category::ShakeHands);
        let few = if actions.is_some() { 2 } else { train.len() };
        let seqs: Vec<Sequence> = train[..few]
            .iter()
            .map(|&(c, s, i)| generate(c, s, i, seed, &SynthConfig::default()).unwrap())
            .collect();
        let mut c = cfg.clone();
        c.seed = seed;
        if let Some(k) = actions {
            c.actions = sag_learn::ActionSizes::Fixed(k);
        }
        let g = learn("shake-hands", &seqs, &c, &Silent).unwrap().grammar;
        one_sided |= (0..3).any(|s| g.actions[0][s].count > 0 && g.actions[1][s].count == 0)
            && g.actions[1].iter().any(|m| m.count == 0);
        let j_ok = |j: usize| g.subtasks[j].count >= 1;
        let a_ok = |i: usize, s: usize| g.actions[i][s].count >= 1;
        empty += g.subtasks.iter().filter(|m| m.count == 0).count();
        empty += g.actions.iter().flatten().filter(|m| m.count == 0).count();
        for e in &g.edges.subtask_transitions {
            assert!(j_ok(e.from) && j_ok(e.to), "seed {seed}: {e:?}");
        }
        for i in 0..2 {
            for e in &g.edges.action_transitions[i] {
                assert!(a_ok(i, e.from) && a_ok(i, e.to), "seed {seed}: {e:?}");
            }
            for e in &g.edges.concurrency[i] {
                assert!(j_ok(e.from) && a_ok(i, e.to), "seed {seed}: {e:?}");
            }
        }
        // And the pruned graph is exactly the entries at or above the
        // paper's thresholds (0.05 for transitions, 0.1 for concurrency)
        // between nodes some interval carries, each with its probability.
        let exact = |edges: &[sag_aog::Edge],
                     table: &dyn Fn(usize, usize) -> f64,
                     rows: usize,
                     cols: usize,
                     ok: &dyn Fn(usize, usize) -> bool,
                     threshold: f64,
                     what: &str| {
            let mut want = Vec::new();
            for a in 0..rows {
                for b in 0..cols {
                    if table(a, b) >= threshold && ok(a, b) {
                        want.push((a, b, table(a, b)));
                    }
                }
            }
            let mut got: Vec<(usize, usize, f64)> =
                edges.iter().map(|e| (e.from, e.to, e.p)).collect();
            got.sort_by_key(|x| (x.0, x.1));
            assert_eq!(got, want, "seed {seed}: {what}");
        };
        let nj = g.subtasks.len();
        exact(
            &g.edges.subtask_transitions,
            &|a, b| g.subtask_transitions[a][b],
            nj,
            nj,
            &|a, b| j_ok(a) && j_ok(b),
            cfg.prune_transitions,
            "sub-task transitions",
        );
        for i in 0..2 {
            let ns = g.actions[i].len();
            exact(
                &g.edges.action_transitions[i],
                &|a, b| g.action_transitions[i][a][b],
                ns,
                ns,
                &|a, b| a_ok(i, a) && a_ok(i, b),
                cfg.prune_transitions,
                "action transitions",
            );
            exact(
                &g.edges.concurrency[i],
                &|j, s| g.concurrency[j][i][s],
                nj,
                ns,
                &|j, s| j_ok(j) && a_ok(i, s),
                cfg.prune_concurrency,
                "concurrency",
            );
        }
    }
    assert!(empty > 0, "no empty node: the test tests nothing");
    assert!(one_sided, "no node of agent 2 empty where agent 1's is not");
    assert_eq!((cfg.prune_transitions, cfg.prune_concurrency), (0.05, 0.1));
}
