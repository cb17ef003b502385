//! Diagnostic, not run by default: which atomic-action dictionary size a
//! Bayesian information criterion would choose per interaction and agent
//! (issue 12; docs/evaluation.md, "Larger atomic-action dictionaries").
//! `cargo test --release -p sag-run --test dictionary_sizes -- --ignored
//! --nocapture`; `SAG_SEED=N` the learner's seed (default 2017). Per
//! interaction (Sec. VIII's training split, the corpus at seed 2017), per
//! size `K` of both agents' dictionaries, each agent's
//! `sag_learn::sizes::parse_bic`; then the sizes the default learner keeps
//! (`ActionSizes::Chosen`, walking up the sizes while the criterion falls)
//! beside the sizes of the lowest criterion over all of them.
#![allow(clippy::unwrap_used, clippy::print_stderr)]

use sag_learn::sizes::{SIZES, parse_bic};
use sag_learn::{ActionSizes, LearnConfig, Silent, learn};
use sag_skeleton::Agent;
use sag_synth::{Category, SynthConfig, generate, protocol_split};

#[test]
#[ignore = "a measurement, two minutes"]
fn dictionary_sizes_by_bic() {
    let seed: u64 = std::env::var("SAG_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2017);
    let mut agree = 0;
    for c in Category::ALL {
        let (train, _) = protocol_split(c);
        let seqs: Vec<_> = train
            .iter()
            .map(|&(c, s, i)| generate(c, s, i, 2017, &SynthConfig::default()).unwrap())
            .collect();
        let mut cfg = LearnConfig::default();
        cfg.seed = seed;
        let mut grid = [Vec::new(), Vec::new()];
        for k in SIZES {
            let mut fixed = cfg.clone();
            fixed.actions = ActionSizes::Fixed([k, k]);
            let l = learn(c.name(), &seqs, &fixed, &Silent).unwrap();
            let b = [Agent::One, Agent::Two].map(|a| parse_bic(&l, a).unwrap());
            eprintln!(
                "seed {seed} {} K={k}: BIC agent 1 {:.0}, agent 2 {:.0}",
                c.name(),
                b[0],
                b[1]
            );
            grid[0].push(b[0]);
            grid[1].push(b[1]);
        }
        let lowest = grid.clone().map(|b| {
            let mut i = 0;
            for (j, v) in b.iter().enumerate() {
                if *v < b[i] {
                    i = j;
                }
            }
            SIZES[i]
        });
        let choice = learn(c.name(), &seqs, &cfg, &Silent)
            .unwrap()
            .sizes
            .unwrap();
        // The walk's criteria are those of the grid's sizes it tried.
        for a in 0..2 {
            assert_eq!(choice.bic[a][..], grid[a][..choice.bic[a].len()]);
        }
        agree += usize::from(choice.chosen == lowest);
        eprintln!(
            "seed {seed} {}: the walk chooses {} / {} (tried {} / {} sizes), the lowest of all {} / {}",
            c.name(),
            choice.chosen[0],
            choice.chosen[1],
            choice.bic[0].len(),
            choice.bic[1].len(),
            lowest[0],
            lowest[1]
        );
    }
    eprintln!("seed {seed}: the walk's choice is the lowest of all in {agree} of 5 interactions");
}
