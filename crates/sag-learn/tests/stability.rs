//! Learned semantics that hold for every seed, not one: seeds 2017 to
//! 2026 with the default settings (issue 10). The rows of the seed table
//! that are at 10 of 10 are tested here; the others are measured by
//! `tests/seeds.rs` (see docs/benchmarks.md).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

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

fn has(g: &Grammar, hand: usize, target: Target, relations: &[Relation]) -> bool {
    g.subtasks.iter().any(|m| {
        m.relations
            .iter()
            .any(|r| r.hand == hand && r.target == target && relations.contains(&r.relation))
    })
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

/// The shipped SBU handshakes: the hold between the right hands in at
/// least 7 of 10 seeds (measured: 7; issue 10 asks for 9, still open), so
/// that a change that loses it fails here.
#[test]
fn sbu_handshakes_hold_right_hands_for_most_seeds() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/sbu");
    let seqs: Vec<Sequence> = sag_skeleton::datasets::sbu::read(&root)
        .unwrap()
        .into_iter()
        .filter(|s| s.meta.category == "shake-hands")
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
    assert!(hits >= 7, "holding in {hits} of 10 seeds");
}
