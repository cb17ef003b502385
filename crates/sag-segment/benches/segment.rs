//! Bench: turning points of a 300-frame, 8-channel noisy piecewise-linear sequence.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_segment::{SegmentConfig, entropy_profile, turning_points};

fn sequence(frames: usize, channels: usize) -> Vec<Vec<f64>> {
    let mut r = Xoshiro256PlusPlus::seed_from_u64(300);
    let knots: Vec<usize> = (0..=6).map(|k| k * frames / 6).collect();
    (0..channels)
        .map(|_| {
            let values: Vec<f64> = (0..knots.len()).map(|_| r.random::<f64>()).collect();
            (0..frames)
                .map(|t| {
                    let k = knots
                        .iter()
                        .rposition(|&b| b <= t)
                        .unwrap()
                        .min(knots.len() - 2);
                    let a = (t - knots[k]) as f64 / (knots[k + 1] - knots[k]) as f64;
                    let z: f64 = r.sample(StandardNormal);
                    values[k] + a * (values[k + 1] - values[k]) + 0.005 * z
                })
                .collect()
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let cfg = SegmentConfig::default();
    let data = sequence(300, 8);
    let refs: Vec<&[f64]> = data.iter().map(|c| c.as_slice()).collect();
    let mut group = c.benchmark_group("segment");
    group.throughput(Throughput::Elements(300));
    group.bench_function("turning_points_300x8", |b| {
        b.iter(|| turning_points(black_box(&refs), &cfg).unwrap())
    });
    group.bench_function("entropy_profile_300x8", |b| {
        b.iter(|| entropy_profile(black_box(&refs), &cfg).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
