//! Grammar files and parses from anywhere: a damaged file is refused with
//! its position, an arbitrary parse with an error, never a panic.
//! `cargo xtask fuzz` runs 100 000 cases of the file test.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::sync::OnceLock;

use proptest::prelude::*;
use sag_aog::{AogError, Grammar, ParseGraphs};
use sag_learn::{LearnConfig, Learned, Silent, learn};
use sag_synth::{Category, SynthConfig, generate};

fn learned() -> &'static Learned {
    static L: OnceLock<Learned> = OnceLock::new();
    L.get_or_init(|| {
        let seqs: Vec<_> = (0..4)
            .map(|i| generate(Category::HandOver, 1, i, 2017, &SynthConfig::default()).unwrap())
            .collect();
        let mut cfg = LearnConfig::default();
        cfg.restarts = 1;
        learn("hand-over", &seqs, &cfg, &Silent).unwrap()
    })
}

fn text() -> &'static str {
    static T: OnceLock<String> = OnceLock::new();
    T.get_or_init(|| learned().grammar.to_json().unwrap())
}

proptest! {
    #![proptest_config(sag_testkit::config(256, 20170601))]

    #[test]
    fn mutated_grammar_files_are_refused_with_their_position(muts in sag_testkit::mutations(" a-z0-9.,:{}\\\\[\\\\]\"\\\\n-")) {
        let t = sag_testkit::mutate(text(), &muts);
        match Grammar::from_json(&t, Path::new("g.json")) {
            Ok(g) => {
                // What is read holds together and writes back.
                prop_assert!(g.validate().is_ok());
                prop_assert!(g.to_json().is_ok());
            }
            Err(e @ AogError::Parse { .. }) => {
                let m = e.to_string();
                prop_assert!(sag_testkit::error_names_position(&m, "g.json", &t), "{m}");
            }
            Err(e @ (AogError::Version { .. } | AogError::Content { .. })) => {
                prop_assert!(e.to_string().starts_with("g.json: "), "{e}");
            }
            Err(other) => prop_assert!(false, "unexpected error {other}"),
        }
    }
}

proptest! {
    #![proptest_config(sag_testkit::config(256, 20170602))]

    /// Parses of any length and labels, scored against any grounding.
    #[test]
    fn arbitrary_parses_are_scored_or_refused(
        n in 0usize..3,
        len in 0usize..80,
        labels in proptest::collection::vec(0usize..8, 0..80),
        cut in 0usize..3,
    ) {
        let l = learned();
        let g = &l.groundings[n.min(l.groundings.len() - 1)];
        let take = |k: usize| -> Vec<usize> {
            labels.iter().cycle().skip(k).take(len.max(usize::from(!labels.is_empty()))).copied().collect()
        };
        let mut pg = ParseGraphs { j: take(0), s1: take(1), s2: take(2) };
        if cut == 1 {
            pg.s2.pop();
        }
        match l.grammar.log_posterior(g, &pg) {
            Ok(lp) => {
                prop_assert_eq!(pg.len(), g.len());
                prop_assert!(!lp.total().is_nan());
            }
            Err(e) => prop_assert!(matches!(e, AogError::Mismatch(_)), "{e}"),
        }
        for iv in sag_aog::intervals_of(&pg.j) {
            let _ = l.grammar.subtask_interval(g, &iv);
            let _ = l.grammar.action_interval(g, sag_skeleton::Agent::One, &iv);
        }
    }
}
