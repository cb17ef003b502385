//! Helpers the inference tests share.
#![allow(dead_code, unreachable_pub)]

use sag_aog::Grammar;
use sag_learn::{LearnConfig, Silent, learn};
use sag_synth::{Category, SynthConfig, generate};

/// A grammar learned from the first 8 synthetic recordings of scenario 1
/// (one restart: quick, and what the tests need is its structure).
pub fn grammar(c: Category) -> Grammar {
    let seqs: Vec<_> = (0..8)
        .map(|i| generate(c, 1, i, 2017, &SynthConfig::default()).unwrap())
        .collect();
    let mut cfg = LearnConfig::default();
    cfg.restarts = 1;
    learn(c.name(), &seqs, &cfg, &Silent).unwrap().grammar
}

/// [`grammar`] of Shake Hands, learned once per test binary.
pub fn shake() -> &'static Grammar {
    static G: std::sync::OnceLock<Grammar> = std::sync::OnceLock::new();
    G.get_or_init(|| grammar(Category::ShakeHands))
}
