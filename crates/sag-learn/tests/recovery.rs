//! Recovery of the planted phases of the synthetic corpus, and the
//! semantics of the learned grammars.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::collections::HashMap;

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
mod common;

use common::{has, sbu};
use sag_aog::{Relation, Target};
use sag_learn::metrics::adjusted_rand_index;
use sag_learn::{LearnConfig, Learned, Silent, learn};
use sag_skeleton::Sequence;
use sag_synth::{Category, SynthConfig, generate};

/// The training corpus of a category: the Table I instances of its first
/// scenario with instances (both agents' phases are then comparable).
fn corpus(c: Category, n: usize) -> Vec<Sequence> {
    let (s, count) = c.table1().iter().copied().find(|(_, k)| *k > 0).unwrap();
    (0..count.min(n))
        .map(|i| generate(c, s, i, 2017, &SynthConfig::default()).unwrap())
        .collect()
}

fn ids(labels: &[String]) -> Vec<usize> {
    let mut map = HashMap::new();
    labels
        .iter()
        .map(|l| {
            let k = map.len();
            *map.entry(l.clone()).or_insert(k)
        })
        .collect()
}

/// ARI of learned against planted labels, all frames of all sequences
/// together: [agent 1 actions, agent 2 actions, joint sub-tasks].
fn scores(seqs: &[Sequence], learned: &Learned) -> [f64; 3] {
    assert!(
        learned.skipped.is_empty(),
        "parses must line up with the sequences: {:?}",
        learned.skipped
    );
    let mut truth: [Vec<usize>; 3] = Default::default();
    let mut got: [Vec<usize>; 3] = Default::default();
    for (s, p) in seqs.iter().zip(&learned.parses) {
        let l = s.labels.as_ref().unwrap();
        truth[0].extend(ids(&l.agent1));
        truth[1].extend(ids(&l.agent2));
        truth[2].extend(ids(&l.joint));
        got[0].extend(&p.s1);
        got[1].extend(&p.s2);
        got[2].extend(&p.j);
    }
    std::array::from_fn(|k| adjusted_rand_index(&truth[k], &got[k]).unwrap())
}

/// The same intervals with random labels (adjacent ones distinct).
fn random_labels(labels: &[usize], k: usize, r: &mut Xoshiro256PlusPlus) -> Vec<usize> {
    let mut out = Vec::with_capacity(labels.len());
    let mut last = usize::MAX;
    let mut cur = 0;
    for (t, &l) in labels.iter().enumerate() {
        if t == 0 || l != labels[t - 1] {
            loop {
                cur = r.random_range(0..k);
                if cur != last {
                    break;
                }
            }
            last = cur;
        }
        out.push(cur);
    }
    out
}

fn baselines(
    seqs: &[Sequence],
    learned: &Learned,
    cfg: &LearnConfig,
    seed: u64,
) -> ([f64; 3], [f64; 3]) {
    let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
    let random = Learned {
        parses: learned
            .parses
            .iter()
            .map(|p| sag_aog::ParseGraphs {
                j: random_labels(&p.j, cfg.joint_subtasks, &mut r),
                s1: random_labels(&p.s1, learned.grammar.actions[0].len(), &mut r),
                s2: random_labels(&p.s2, learned.grammar.actions[1].len(), &mut r),
            })
            .collect(),
        ..learned.clone()
    };
    let single = Learned {
        parses: learned
            .parses
            .iter()
            .map(|p| sag_aog::ParseGraphs {
                j: vec![0; p.len()],
                s1: vec![0; p.len()],
                s2: vec![0; p.len()],
            })
            .collect(),
        ..learned.clone()
    };
    (scores(seqs, &random), scores(seqs, &single))
}

/// Recovery and semantics on the synthetic corpus, every category.
#[test]
fn learning_recovers_phases_and_meaning() {
    let cfg = LearnConfig::default();
    let mut table = String::new();
    for c in Category::ALL {
        let seqs = corpus(c, 100);
        let learned = learn(c.name(), &seqs, &cfg, &Silent).unwrap();
        let got = scores(&seqs, &learned);
        let (random, single) = baselines(&seqs, &learned, &cfg, 7);
        table.push_str(&format!(
            "{:<12} {:>2} seqs | ARI learned a1 {:.3} a2 {:.3} joint {:.3} | random labels {:.3} {:.3} {:.3} | single label {:.3} {:.3} {:.3}\n",
            c.name(), seqs.len(), got[0], got[1], got[2], random[0], random[1], random[2], single[0], single[1], single[2]
        ));
        for k in 0..3 {
            assert!(
                got[k] > random[k] + 0.1 && got[k] > single[k] + 0.1,
                "{}: {got:?} vs random {random:?}, single {single:?}",
                c.name()
            );
        }
        let g = &learned.grammar;
        let either = [Relation::Approaching, Relation::Holding];
        match c {
            Category::ShakeHands => assert!(
                has(g, 1, Target::Hand(1), &[Relation::Holding]),
                "shake hands: no right-right holding"
            ),
            Category::HighFive => assert!(
                has(g, 1, Target::Hand(1), &[Relation::Approaching]),
                "high five: no right-right approaching"
            ),
            Category::PullUp => assert!(
                has(g, 1, Target::Hand(0), &either) && has(g, 0, Target::Hand(1), &either),
                "pull up: the crossed hand pairs are not related"
            ),
            Category::HandOver => assert!(
                has(g, 1, Target::Object, &either),
                "hand over: agent 2's right hand has no relation to the cup"
            ),
            Category::WaveHands => {
                assert!(
                    g.subtasks.iter().all(|m| m.relations.is_empty()),
                    "wave hands: a hand relation"
                );
                assert!(
                    g.actions[1]
                        .iter()
                        .any(|a| a.motion[1] == sag_aog::Motion::Moving),
                    "wave hands: agent 2's right arm never moves"
                );
            }
        }
        // The motion attributes against the script's phases at five labels
        // an agent, about as many as the script has phases: the chosen
        // dictionaries (8 to 16 labels from the whole corpus) split a reach
        // into pieces whose hands move less than the 0.2 m of a moving
        // limb, so a piece of a reach is rightly static.
        let mut five = cfg.clone();
        five.actions = sag_learn::ActionSizes::Fixed([5, 5]);
        let at_five = learn(c.name(), &seqs, &five, &Silent).unwrap();
        check_motion_against_script(c, &seqs, &at_five);
    }
    eprint!("{table}");
}

/// Each learned atomic action whose frames are mostly (60 % or more) one
/// planted phase must have that phase's motion attributes, wherever the
/// phase decides them: a limb whose hand moves less than 8 cm over the
/// phase's runs is static, more than 30 cm moving (between the two the
/// 0.2 m rule could go either way on the learned intervals).
fn check_motion_against_script(c: Category, seqs: &[Sequence], learned: &Learned) {
    use std::collections::BTreeMap;
    let mut checked = 0;
    for agent in 0..2 {
        let mut phase_moves: BTreeMap<String, Vec<[f64; 2]>> = BTreeMap::new();
        let k = learned.grammar.actions[agent].len();
        let mut by_action: Vec<BTreeMap<String, usize>> = vec![BTreeMap::new(); k];
        for ((s, g), p) in seqs.iter().zip(&learned.groundings).zip(&learned.parses) {
            let lab = s.labels.as_ref().unwrap();
            let planted = if agent == 0 { &lab.agent1 } else { &lab.agent2 };
            let frames = if agent == 0 { &g.agent1 } else { &g.agent2 };
            let labels = if agent == 0 { &p.s1 } else { &p.s2 };
            let mut start = 0;
            for t in 1..=planted.len() {
                if t == planted.len() || planted[t] != planted[start] {
                    let mv =
                        [0, 1].map(|l| (frames[t - 1].hands[l] - frames[start].hands[l]).length());
                    phase_moves
                        .entry(planted[start].clone())
                        .or_default()
                        .push(mv);
                    start = t;
                }
            }
            for t in 0..planted.len() {
                *by_action[labels[t]].entry(planted[t].clone()).or_default() += 1;
            }
        }
        for (a, model) in learned.grammar.actions[agent].iter().enumerate() {
            let total: usize = by_action[a].values().sum();
            let Some((phase, n)) = by_action[a].iter().max_by_key(|x| x.1) else {
                continue;
            };
            if (*n as f64) < 0.6 * total as f64 {
                continue;
            }
            let runs = &phase_moves[phase];
            for l in 0..2 {
                let planted = runs.iter().map(|m| m[l]).sum::<f64>() / runs.len() as f64;
                let want = if planted < 0.08 {
                    sag_aog::Motion::Static
                } else if planted > 0.3 {
                    sag_aog::Motion::Moving
                } else {
                    continue;
                };
                assert_eq!(
                    model.motion[l],
                    want,
                    "{}: agent {} action {a} ({phase}, limb {l}): planted movement {planted:.2} m, learned {:.2} m",
                    c.name(),
                    agent + 1,
                    model.limbs[l].hand_move.mean_length()
                );
                checked += 1;
            }
        }
    }
    // Pull Up mixes its phases most (2 decided attributes), the others 8 or more.
    assert!(
        checked >= 2,
        "{}: only {checked} attributes checked",
        c.name()
    );
}

#[test]
fn reported_posterior_equals_the_posterior_from_scratch() {
    let seqs = corpus(Category::HandOver, 12);
    let learned = learn(
        "hand-over",
        &seqs,
        &{
            let mut value = LearnConfig::default();
            value.restarts = 2;
            value
        },
        &Silent,
    )
    .unwrap();
    let mut total = 0.0;
    for (g, p) in learned.groundings.iter().zip(&learned.parses) {
        total += learned.grammar.log_posterior(g, p).unwrap().total();
    }
    eprintln!(
        "learner {:.6}, from scratch {:.6}",
        learned.log_posterior, total
    );
    assert!(
        (learned.log_posterior - total).abs() <= 1e-9 * total.abs(),
        "{} vs {total}",
        learned.log_posterior
    );
    assert_eq!(
        learned.grammar.provenance.log_posterior,
        learned.log_posterior
    );
}

#[test]
fn same_seed_same_grammar_bit_for_bit() {
    let seqs = corpus(Category::HighFive, 8);
    let cfg = {
        let mut value = LearnConfig::default();
        value.restarts = 3;
        value
    };
    let a = learn("high-five", &seqs, &cfg, &Silent).unwrap();
    let b = learn("high-five", &seqs, &cfg, &Silent).unwrap();
    assert_eq!(a.grammar.to_json().unwrap(), b.grammar.to_json().unwrap());
    assert_eq!(a.parses, b.parses);
    let c = learn(
        "high-five",
        &seqs,
        &{
            let mut value = cfg;
            value.seed = 99;
            value
        },
        &Silent,
    )
    .unwrap();
    assert_ne!(a.grammar.to_json().unwrap(), c.grammar.to_json().unwrap());
}

/// The real SBU handshakes (9 recordings of 1 to 3 s at 15 fps), with the
/// default settings (the README's main job): holding between the right
/// hands, and an agreement report that matches the grammar. Their holds
/// last 0.6 to 1.7 s; the contact cuts give them intervals of their own.
#[test]
fn sbu_handshakes_hold_right_hands() {
    let seqs = sbu("shake-hands");
    assert_eq!(seqs.len(), 9);
    let learned = learn("shake-hands", &seqs, &LearnConfig::default(), &Silent).unwrap();
    let g = &learned.grammar;
    for m in &g.subtasks {
        eprintln!(
            "J: {} intervals, right-right final {:.3} m, change {:.3} m, {:?}",
            m.count,
            m.final_distance[1][1].mean_length(),
            m.distance_change[1][1].mean_length(),
            m.relations
        );
    }
    assert!(has(g, 1, Target::Hand(1), &[Relation::Holding]));
    // The agreement report covers exactly the grammar's attributes, and
    // counts restarts within their number.
    let cfg = LearnConfig::default();
    assert_eq!(learned.restart_log_posteriors.len(), cfg.restarts);
    for m in &g.subtasks {
        for r in &m.relations {
            let a = learned
                .agreement
                .iter()
                .find(|a| a.attribute == r.describe())
                .unwrap();
            assert!(
                a.in_grammar && a.restarts >= 1 && a.of == cfg.restarts,
                "{a:?}"
            );
        }
    }
    for a in &learned.agreement {
        assert!(a.restarts <= a.of);
        let in_grammar = g
            .subtasks
            .iter()
            .any(|m| m.relations.iter().any(|r| r.describe() == a.attribute));
        assert_eq!(a.in_grammar, in_grammar, "{a:?}");
    }
}
