//! Bench: a whole `sag run` in process (Alg. 1 at 5 Hz, eq. 13 at 20 Hz,
//! the simulator at 200 Hz, the recording written) of the first held-out
//! test recording of each interaction, under the grammar of its training
//! split.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use sag_learn::{LearnConfig, Silent, learn};
use sag_run::{RunOptions, run_in_sim};
use sag_synth::{Category, SynthConfig, generate, protocol_split};

fn bench(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("sag-run-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut group = c.benchmark_group("sag run");
    group.sample_size(10);
    for cat in Category::ALL {
        let (train, test) = protocol_split(cat);
        let seqs: Vec<_> = train
            .iter()
            .map(|&(c, s, i)| generate(c, s, i, 2017, &SynthConfig::default()).unwrap())
            .collect();
        let g = learn(cat.name(), &seqs, &LearnConfig::default(), &Silent)
            .unwrap()
            .grammar;
        let (c2, s, i) = test[0];
        let human = generate(c2, s, i, 2017, &SynthConfig::default()).unwrap();
        let secs = human.timestamps.last().unwrap() - human.timestamps[0];
        group.bench_function(format!("{} ({:.1} s)", human.meta.name, secs), |b| {
            b.iter(|| black_box(run_in_sim(&g, &human, &RunOptions::default(), &dir).unwrap()))
        });
    }
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
