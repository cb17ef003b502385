//! Diagnostic, not run by default: which atomic-action dictionary size a
//! Bayesian information criterion would choose per interaction and agent
//! (issue 12; docs/evaluation.md, "Larger atomic-action dictionaries").
//! `cargo test --release -p sag-run --test dictionary_sizes -- --ignored
//! --nocapture`; `SAG_SEED=N` the learner's seed (default 2017). Per
//! interaction (Sec. VIII's training split, the corpus at seed 2017), per
//! size `K` of both agents' dictionaries, each agent's
//! `sag_learn::sizes::parse_bic` and the size it would choose from these
//! (what `sag learn --actions auto` does, with every size printed).
#![allow(clippy::unwrap_used, clippy::print_stderr)]

use sag_aog::intervals_of;
use sag_learn::sizes::parse_bic;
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
                let bic = parse_bic(&l, a).unwrap();
                let used = l.grammar.actions[i].iter().filter(|m| m.count > 0).count();
                let n: usize = l
                    .parses
                    .iter()
                    .map(|pg| intervals_of(pg.actions(a)).len())
                    .sum();
                if bic < best[i].0 {
                    best[i] = (bic, k);
                }
                eprintln!(
                    "seed {seed} {} K={k} agent {}: labels used {used}, intervals {n}, BIC {bic:.0}",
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
