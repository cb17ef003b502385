//! Diagnostic, not run by default: which atomic-action dictionary size a
//! Bayesian information criterion would choose per interaction and agent
//! (issue 12; docs/evaluation.md, "Larger atomic-action dictionaries").
//! `cargo test --release -p sag-run --test dictionary_sizes -- --ignored
//! --nocapture`; `SAG_SEED=N` the learner's seed (default 2017). Per
//! interaction (Sec. VIII's training split, the corpus at seed 2017), per
//! size `K` of both agents' dictionaries, each agent's
//! `sag_learn::sizes::parse_bic`, and the sizes
//! `sag_learn::sizes::learn_choosing_sizes` keeps (what `sag learn
//! --actions auto` does).
#![allow(clippy::unwrap_used, clippy::print_stderr)]

use sag_learn::sizes::{SIZES, learn_choosing_sizes};
use sag_learn::{LearnConfig, Silent};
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
        let mut cfg = LearnConfig::default();
        cfg.seed = seed;
        let (_, choice) = learn_choosing_sizes(c.name(), &seqs, &cfg, &SIZES, &Silent).unwrap();
        for (j, k) in choice.sizes.iter().enumerate() {
            eprintln!(
                "seed {seed} {} K={k}: BIC agent 1 {:.0}, agent 2 {:.0}",
                c.name(),
                choice.bic[0][j],
                choice.bic[1][j]
            );
        }
        eprintln!(
            "seed {seed} {}: BIC chooses {} for agent 1, {} for agent 2",
            c.name(),
            choice.chosen[0],
            choice.chosen[1]
        );
    }
}
