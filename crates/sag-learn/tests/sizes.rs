//! Each agent's dictionary size chosen by BIC on the learned parse: the
//! gesture without a relation (Wave Hands) gets the fine dictionary, the
//! interaction that ends in one (Hand Over) keeps the coarse one.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use sag_learn::sizes::{SIZES, parse_bic};
use sag_learn::{ActionSizes, LearnConfig, Silent, learn};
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
    // hundreds to thousands of BIC units, the criterion falling and then
    // rising in size.
    assert_eq!(ActionSizes::default(), ActionSizes::Chosen(SIZES.to_vec()));
    for (c, sizes, want, tried) in [
        (Category::WaveHands, vec![5, 12], [12, 12], 2),
        // 12 is worse than 5 for both agents: the walk stops there and
        // never learns at 16.
        (Category::HandOver, vec![5, 12, 16], [5, 5], 2),
    ] {
        let seqs = training(c);
        let mut cfg = LearnConfig::default();
        cfg.actions = ActionSizes::Chosen(sizes.clone());
        let l = learn(c.name(), &seqs, &cfg, &Silent).unwrap();
        let choice = l.sizes.clone().unwrap();
        assert_eq!(choice.chosen, want, "{}: {choice:?}", c.name());
        assert_eq!(choice.sizes, sizes);
        assert_eq!([choice.bic[0].len(), choice.bic[1].len()], [tried, tried]);
        // The grammar is the one learned at the chosen sizes, and its BIC
        // is the one reported for them.
        assert_eq!(l.grammar.actions[0].len(), want[0]);
        assert_eq!(l.grammar.actions[1].len(), want[1]);
        for a in [Agent::One, Agent::Two] {
            let i = a.index();
            let at = sizes.iter().position(|&k| k == want[i]).unwrap();
            assert_eq!(parse_bic(&l, a).unwrap(), choice.bic[i][at]);
            // Each agent's BIC is of its own terms: -2 (motion + durations +
            // transitions) + (58 k + k^2) ln n.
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
        // The sizes tried and not kept were worse.
        for i in 0..2 {
            let at = sizes.iter().position(|&k| k == want[i]).unwrap();
            for (j, b) in choice.bic[i].iter().enumerate() {
                assert!(
                    j == at || *b > choice.bic[i][at],
                    "{}: {choice:?}",
                    c.name()
                );
            }
        }
        // A parse that does not fit: an error, not a panic.
        let mut bad = l.clone();
        bad.parses[0].s1.pop();
        assert!(parse_bic(&bad, Agent::One).is_err());
        bad.parses.pop();
        assert!(parse_bic(&bad, Agent::Two).is_err());
        let mut wrong = l.clone();
        wrong.parses[0].s2[0] = 99;
        assert!(parse_bic(&wrong, Agent::Two).is_err());
        let mut fixed = cfg.clone();
        fixed.actions = ActionSizes::Fixed(want);
        let plain = learn(c.name(), &seqs, &fixed, &Silent).unwrap();
        // The same grammar but for the provenance saying how the sizes came.
        let mut same = l.grammar.clone();
        let how = format!(" (chosen by BIC from {sizes:?})");
        assert!(
            same.provenance.notes.contains(&how),
            "{}",
            same.provenance.notes
        );
        same.provenance.notes = same.provenance.notes.replace(&how, "");
        assert_eq!(plain.grammar, same);
        assert_eq!(plain.sizes, None);
    }
}

#[test]
fn unusable_sizes_are_refused() {
    let seqs = training(Category::HandOver);
    for bad in [
        ActionSizes::Chosen(vec![]),
        ActionSizes::Chosen(vec![12, 5]),
        ActionSizes::Chosen(vec![5, 5]),
        ActionSizes::Chosen(vec![1, 5]),
        ActionSizes::Fixed([5, 1]),
    ] {
        let mut cfg = LearnConfig::default();
        cfg.actions = bad.clone();
        let e = learn("hand-over", &seqs, &cfg, &Silent).unwrap_err();
        assert!(
            e.to_string().contains("atomic-action sizes"),
            "{bad:?}: {e}"
        );
    }
}
