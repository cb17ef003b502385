//! Diagnostic, not run by default: which atomic-action dictionary size a
//! Bayesian information criterion would choose per interaction and agent
//! (issue 12; docs/evaluation.md, "Larger atomic-action dictionaries").
//! `cargo test --release -p sag-run --test dictionary_sizes -- --ignored
//! --nocapture`; `SAG_SEED=N` the learner's seed (default 2017). Per
//! interaction (Sec. VIII's training split, the corpus at seed 2017), per
//! size `K` of both agents' dictionaries: the learned parse's motion,
//! duration and transition log likelihood of each agent, and
//! `BIC = -2 ln L + p ln n` with `n` the agent's intervals and `p` the
//! parameters of the labels used: per label two limbs of 28 (eight von
//! Mises of two each for the arm angles' change and final value, two
//! Weibull-and-two-von-Mises hand terms of six each) and two of the
//! duration, plus one transition probability per pair of labels.
#![allow(clippy::unwrap_used, clippy::print_stderr)]

use sag_aog::intervals_of;
use sag_learn::{LearnConfig, Silent, learn};
use sag_skeleton::Agent;
use sag_synth::{Category, SynthConfig, generate, protocol_split};

#[test]
#[ignore = "a measurement, a minute"]
fn dictionary_sizes_by_bic() {
    let seed: u64 = std::env::var("SAG_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2017);
    for c in Category::ALL {
        let (train, _) = protocol_split(c);
        let seqs: Vec<_> = train
            .iter()
            .map(|&(c, s, i)| generate(c, s, i, 2017, &SynthConfig::default()).unwrap())
            .collect();
        let mut best = [(f64::INFINITY, 0usize); 2];
        for k in [5usize, 8, 12, 16] {
            let mut cfg = LearnConfig::default();
            cfg.actions = [k, k];
            cfg.seed = seed;
            let l = learn(c.name(), &seqs, &cfg, &Silent).unwrap();
            for a in [Agent::One, Agent::Two] {
                let i = a.index();
                let (mut ll, mut n) = (0.0, 0usize);
                for (g, pg) in l.groundings.iter().zip(&l.parses) {
                    let lp = l.grammar.log_posterior(g, pg).unwrap();
                    ll += lp.motion[i] + lp.action_durations[i] + lp.action_transitions[i];
                    n += intervals_of(pg.actions(a)).len();
                }
                let used = l.grammar.actions[i].iter().filter(|m| m.count > 0).count();
                let params = used as f64 * 58.0 + (used * used) as f64;
                let bic = -2.0 * ll + params * (n as f64).ln();
                if bic < best[i].0 {
                    best[i] = (bic, k);
                }
                eprintln!(
                    "seed {seed} {} K={k} agent {}: labels used {used}, intervals {n}, ln L {ll:.0}, BIC {bic:.0}",
                    c.name(),
                    i + 1
                );
            }
        }
        eprintln!(
            "seed {seed} {}: BIC chooses {} for agent 1, {} for agent 2",
            c.name(),
            best[0].1,
            best[1].1
        );
    }
}
