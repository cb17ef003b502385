//! Several categories learned at once, in parallel, give what each gives
//! alone.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::collections::BTreeSet;
use std::sync::Mutex;

use sag_learn::{LearnConfig, Observer, Progress, Silent, learn, learn_many};
use sag_skeleton::Sequence;
use sag_synth::{Category, SynthConfig, generate};

fn seqs(c: Category, scenario: u8, n: usize) -> Vec<Sequence> {
    (0..n)
        .map(|i| generate(c, scenario, i, 11, &SynthConfig::default()).unwrap())
        .collect()
}

/// Records which jobs reported progress.
#[derive(Default)]
struct Jobs(Mutex<BTreeSet<usize>>);

impl Observer for Jobs {
    fn sweep(&self, p: &Progress) {
        self.0.lock().unwrap().insert(p.job);
    }
}

#[test]
fn learn_many_equals_learning_each_alone() {
    let shake = seqs(Category::ShakeHands, 1, 5);
    let five = seqs(Category::HighFive, 1, 5);
    let wave = seqs(Category::WaveHands, 2, 4);
    let cfg = {
        let mut value = LearnConfig::default();
        value.restarts = 2;
        value
    };
    let jobs: Vec<(&str, &[Sequence])> = vec![
        ("shake-hands", &shake),
        ("high-five", &five),
        ("wave-hands", &wave),
    ];
    let seen = Jobs::default();
    let together = learn_many(&jobs, &cfg, &seen);
    assert_eq!(together.len(), 3);
    for ((category, s), got) in jobs.iter().zip(together) {
        let got = got.unwrap();
        let alone = learn(category, s, &cfg, &Silent).unwrap();
        assert_eq!(got.grammar.category, *category);
        assert_eq!(got.grammar, alone.grammar, "{category}");
        assert_eq!(
            got.grammar.to_json().unwrap(),
            alone.grammar.to_json().unwrap(),
            "{category}"
        );
        assert_eq!(got.log_posterior.to_bits(), alone.log_posterior.to_bits());
        assert_eq!(got.parses, alone.parses);
    }
    assert_eq!(*seen.0.lock().unwrap(), BTreeSet::from([0, 1, 2]));
    // A job that fails does not take the others down.
    let empty: Vec<Sequence> = Vec::new();
    let mixed = learn_many(&[("none", &empty), ("shake-hands", &shake)], &cfg, &Silent);
    assert!(mixed[0].is_err());
    assert!(mixed[1].is_ok());
}

#[test]
fn the_grammar_does_not_depend_on_the_number_of_threads() {
    let shake = seqs(Category::ShakeHands, 1, 5);
    let cfg = {
        let mut value = LearnConfig::default();
        value.restarts = 3;
        value
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let one = pool.install(|| learn("shake-hands", &shake, &cfg, &Silent).unwrap());
    let many = learn("shake-hands", &shake, &cfg, &Silent).unwrap();
    assert_eq!(
        one.grammar.to_json().unwrap(),
        many.grammar.to_json().unwrap()
    );
    assert_eq!(one.log_posterior.to_bits(), many.log_posterior.to_bits());
}
