//! Learned semantics that hold for every seed, not one: seeds 2017 to
//! 2026 with the default settings (issue 10). Every row of the seed table
//! is tested here: the synthetic ones at 10 of 10 (9 of 10 for every Shake
//! Hands scenario together), the real SBU clips at 9 of 10;
//! `tests/seeds.rs` prints the whole table (see docs/benchmarks.md).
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

/// The shipped SBU handshakes (9 real clips of 8 actor pairs, 15 fps), and
/// the same clips interpolated to 30 fps, a sensor's other rate: the hold
/// between the right hands in at least 9 of 10 seeds each (measured: 9 and
/// 10; on seeds 3000-3019, 18 and 19 of 20).
#[test]
fn sbu_handshakes_hold_right_hands_for_nine_seeds_in_ten_at_15_and_30_fps() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/sbu");
    let seqs: Vec<Sequence> = sag_skeleton::datasets::sbu::read(&root)
        .unwrap()
        .into_iter()
        .filter(|s| s.meta.category == "shake-hands")
        .collect();
    let doubled: Vec<Sequence> = seqs.iter().map(at_twice_the_rate).collect();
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

/// A midpoint between every two frames: the clip at twice its frame rate
/// (as `tests/seeds.rs` measures it).
fn at_twice_the_rate(s: &Sequence) -> Sequence {
    let mut out = s.clone();
    out.object = None;
    out.labels = None;
    out.timestamps.clear();
    out.agent1.clear();
    out.agent2.clear();
    let n = s.len();
    for i in 0..n {
        let j = (i + 1).min(n - 1);
        for k in 0..if i + 1 == n { 1 } else { 2 } {
            let w = k as f64 / 2.0;
            let mix = |a: &sag_skeleton::Skeleton, b: &sag_skeleton::Skeleton| {
                let mut m = *a;
                for (x, y) in m.joints.iter_mut().zip(&b.joints) {
                    x.position = x.position.lerp(y.position, w);
                }
                m
            };
            out.timestamps
                .push(s.timestamps[i] + w * (s.timestamps[j] - s.timestamps[i]));
            out.agent1.push(mix(&s.agent1[i], &s.agent1[j]));
            out.agent2.push(mix(&s.agent2[i], &s.agent2[j]));
        }
    }
    out.fps = s.fps * 2.0;
    out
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
