//! Bench: generating the synthetic corpus.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sag_synth::{Category, SynthConfig, corpus, generate};

fn bench(c: &mut Criterion) {
    let cfg = SynthConfig::default();
    let frames: usize = corpus(2017, &cfg).unwrap().iter().map(|s| s.len()).sum();
    let mut g = c.benchmark_group("synth");
    g.sample_size(10);
    g.throughput(Throughput::Elements(frames as u64));
    g.bench_function("full_corpus_224_sequences", |b| {
        b.iter(|| corpus(black_box(2017), &cfg).unwrap())
    });
    g.finish();
    let mut g = c.benchmark_group("synth_one");
    g.bench_function("shake_hands_s2", |b| {
        b.iter(|| generate(Category::ShakeHands, 2, black_box(0), 2017, &cfg).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
