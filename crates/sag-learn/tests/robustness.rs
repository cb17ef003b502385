//! Learning from recordings from anywhere: too short, damaged, of mixed
//! frame rates, with any dictionary sizes. A typed error or a grammar that
//! validates and writes, never a panic.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::sync::OnceLock;

use glam::DVec3;
use proptest::prelude::*;
use sag_learn::{LearnConfig, Silent, learn};
use sag_skeleton::{Joint, Sequence};
use sag_synth::{Category, SynthConfig, generate};

fn corpus() -> &'static [Sequence] {
    static C: OnceLock<Vec<Sequence>> = OnceLock::new();
    C.get_or_init(|| {
        (0..3)
            .map(|i| generate(Category::HighFive, 1, i, 2017, &SynthConfig::default()).unwrap())
            .collect()
    })
}

thread_local! {
    static OK: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    static LEARNED: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

#[test]
fn enough_of_the_generated_training_sets_are_learnable() {
    arbitrary_training_sets_learn_or_are_refused();
    let (ok, all) = (OK.with(|c| c.get()), LEARNED.with(|c| c.get()));
    // The generator must exercise learning itself, not only the refusals.
    assert!(ok * 4 >= all, "only {ok} of {all} learned");
}

proptest! {
    #![proptest_config(sag_testkit::config(48, 20170608))]

    #[test]
    fn arbitrary_training_sets_learn_or_are_refused(
        keep in proptest::collection::vec((0usize..3, prop_oneof![3 => 20usize..200, 1 => 0usize..20]), 0..4),
        poison in proptest::option::of((0usize..3, any::<prop::sample::Index>(), prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(1e9)])),
        fps in prop_oneof![6 => Just(None), 2 => Just(Some(7.5)), 1 => Just(Some(0.0)), 1 => Just(Some(f64::NAN))],
        k in prop_oneof![6 => (1usize..4, 1usize..4), 1 => (0usize..4, 0usize..4)],
        alpha in prop_oneof![8 => Just(1.0), 1 => Just(0.0), 1 => Just(f64::NAN)],
    ) {
        let mut seqs: Vec<Sequence> = keep
            .iter()
            .map(|&(i, frames)| {
                let mut s = corpus()[i].clone();
                s.timestamps.truncate(frames);
                s.agent1.truncate(frames);
                s.agent2.truncate(frames);
                if let Some(o) = &mut s.object { o.truncate(frames); }
                if let Some(l) = &mut s.labels {
                    l.agent1.truncate(frames);
                    l.agent2.truncate(frames);
                    l.joint.truncate(frames);
                }
                if let Some(f) = fps { s.fps = f; }
                s
            })
            .collect();
        if let (Some((i, at, v)), false) = (poison, seqs.is_empty()) {
            let n = seqs.len();
            let s = &mut seqs[i % n];
            if !s.agent1.is_empty() {
                let f = at.index(s.agent1.len());
                s.agent1[f].set(Joint::HandRight, DVec3::splat(v));
            }
        }
        let mut cfg = LearnConfig::default();
        cfg.restarts = 1;
        cfg.sweeps = 8;
        cfg.joint_subtasks = k.0 + 1;
        cfg.actions = sag_learn::ActionSizes::Fixed([k.1 + 1, k.0 + 2]);
        cfg.alpha = alpha;
        match learn("high-five", &seqs, &cfg, &Silent) {
            Ok(l) => {
                OK.with(|c| c.set(c.get() + 1));
                prop_assert!(l.grammar.validate().is_ok());
                prop_assert!(l.grammar.to_json().is_ok(), "{:?}", l.grammar.to_json().err());
                prop_assert!(l.log_posterior.is_finite());
                prop_assert_eq!(l.parses.len(), l.groundings.len());
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
        LEARNED.with(|c| c.set(c.get() + 1));
    }
}
