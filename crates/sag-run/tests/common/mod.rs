//! What the simulator tests share: the grammar learned from an
//! interaction's training split (Sec. VIII's protocol).
#![allow(clippy::unwrap_used, dead_code)]

use sag_aog::Grammar;
use sag_learn::{LearnConfig, Silent, learn};
use sag_run::SimRun;
use sag_synth::{Category, SynthConfig, generate, protocol_split};

/// The grammar of `c` learned from its training split, the corpus at
/// `seed` and the learner with `cfg` at `seed`.
pub(crate) fn trained(c: Category, seed: u64, cfg: LearnConfig) -> Grammar {
    trained_from(c, seed, seed, cfg)
}

/// The grammar of `c` learned from its training split with the corpus at
/// `corpus` and the learner with `cfg` at `learner`.
pub(crate) fn trained_from(
    c: Category,
    corpus: u64,
    learner: u64,
    mut cfg: LearnConfig,
) -> Grammar {
    let (train, _) = protocol_split(c);
    let seqs: Vec<_> = train
        .iter()
        .map(|&(c, s, i)| generate(c, s, i, corpus, &SynthConfig::default()).unwrap())
        .collect();
    cfg.seed = learner;
    learn(c.name(), &seqs, &cfg, &Silent).unwrap().grammar
}

/// Arm commands the collision guard cut because of the robot's torso,
/// head or pedestal (the guard logs one intervention per joint of a cut
/// command; they are counted once per tick and arm). The body does not
/// move; the controller plans the servo's straight path with a margin the
/// guard keeps inside, so it should never need this (the other arm and the
/// person do move).
pub(crate) fn body_cuts(r: &SimRun) -> usize {
    let mut cut: Vec<(u64, bool)> = r
        .steps
        .iter()
        .flat_map(|s| &s.interventions)
        .filter(|i| i.by == "collision_guard" && i.what != "base")
        .filter(|i| {
            ["- torso)", "- head)", "- pedestal)"]
                .iter()
                .any(|b| i.reason.contains(b))
        })
        .map(|i| (i.t.to_bits(), i.what.starts_with("left_")))
        .collect();
    cut.sort_unstable();
    cut.dedup();
    cut.len()
}
