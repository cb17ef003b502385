//! Each agent's dictionary size chosen by BIC on the learned parse: the
//! gesture without a relation (Wave Hands) gets the fine dictionary, the
//! interaction that ends in one (Hand Over) keeps the coarse one.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use sag_learn::sizes::{learn_choosing_sizes, parse_bic};
use sag_learn::{LearnConfig, Silent, learn};
use sag_skeleton::Agent;
use sag_synth::{Category, SynthConfig, generate, protocol_split};

fn training(c: Category) -> Vec<sag_skeleton::Sequence> {
    let (train, _) = protocol_split(c);
    train
        .iter()
        .map(|&(c, s, i)| generate(c, s, i, 2017, &SynthConfig::default()).unwrap())
        .collect()
}

#[test]
fn bic_gives_wave_hands_twelve_labels_and_hand_over_five() {
    // Measured (docs/evaluation.md, learner seeds 2017 and 1-3, sizes 5, 8,
    // 12, 16): Wave Hands 12 / 12 and Hand Over 5 / 5 at every seed, by
    // hundreds to thousands of BIC units.
    let cfg = LearnConfig::default();
    for (c, want) in [
        (Category::WaveHands, [12, 12]),
        (Category::HandOver, [5, 5]),
    ] {
        let seqs = training(c);
        let (l, choice) = learn_choosing_sizes(c.name(), &seqs, &cfg, &[5, 12], &Silent).unwrap();
        assert_eq!(choice.chosen, want, "{}: {choice:?}", c.name());
        assert_eq!(choice.sizes, [5, 12]);
        // The grammar is the one learned at the chosen sizes, and its BIC
        // is the one reported for them.
        assert_eq!(l.grammar.actions[0].len(), want[0]);
        assert_eq!(l.grammar.actions[1].len(), want[1]);
        let at = if want[0] == 5 { 0 } else { 1 };
        assert_eq!(parse_bic(&l, Agent::One).unwrap(), choice.bic[0][at]);
        // Each agent's BIC is of its own terms: -2 (motion + durations +
        // transitions) + (58 k + k^2) ln n.
        for a in [Agent::One, Agent::Two] {
            let i = a.index();
            let (mut ln_l, mut n) = (0.0, 0);
            for (g, pg) in l.groundings.iter().zip(&l.parses) {
                let lp = l.grammar.log_posterior(g, pg).unwrap();
                ln_l += lp.motion[i] + lp.action_durations[i] + lp.action_transitions[i];
                n += sag_aog::intervals_of(pg.actions(a)).len();
            }
            let k = l.grammar.actions[i].iter().filter(|m| m.count > 0).count() as f64;
            let want = -2.0 * ln_l + (58.0 * k + k * k) * (n as f64).ln();
            let got = parse_bic(&l, a).unwrap();
            assert!((got - want).abs() <= 1e-9 * want.abs(), "{got} {want}");
        }
        let mut fixed = cfg.clone();
        fixed.actions = want;
        assert_eq!(
            learn(c.name(), &seqs, &fixed, &Silent).unwrap().grammar,
            l.grammar
        );
    }
    assert!(learn_choosing_sizes("x", &training(Category::HandOver), &cfg, &[], &Silent).is_err());
}
