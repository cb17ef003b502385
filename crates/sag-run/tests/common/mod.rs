//! What the simulator tests share: the grammar learned from an
//! interaction's training split (Sec. VIII's protocol).
#![allow(clippy::unwrap_used, dead_code)]

use sag_aog::Grammar;
use sag_learn::{LearnConfig, Silent, learn};
use sag_synth::{Category, SynthConfig, generate, protocol_split};

/// The grammar of `c` learned from its training split, the corpus at
/// `seed` and the learner with `cfg` at `seed`.
pub(crate) fn trained(c: Category, seed: u64, mut cfg: LearnConfig) -> Grammar {
    let (train, _) = protocol_split(c);
    let seqs: Vec<_> = train
        .iter()
        .map(|&(c, s, i)| generate(c, s, i, seed, &SynthConfig::default()).unwrap())
        .collect();
    cfg.seed = seed;
    learn(c.name(), &seqs, &cfg, &Silent).unwrap().grammar
}
