//! Benches: forward kinematics and the position Jacobian of one Baxter arm.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use sag_kinematics::Baxter;

fn bench(c: &mut Criterion) {
    let b = Baxter::load().unwrap();
    let q = [0.3, -0.5, 0.2, 1.1, -0.4, 0.6, 0.1];
    let mut jac = Vec::with_capacity(7);
    let mut frames = Vec::with_capacity(8);
    let mut g = c.benchmark_group("baxter_arm");
    g.bench_function("tip_position", |bn| {
        bn.iter(|| b.left.tip_position(black_box(&q)).unwrap())
    });
    g.bench_function("tip_and_jacobian", |bn| {
        bn.iter(|| b.left.tip_and_jacobian(black_box(&q), &mut jac).unwrap())
    });
    g.bench_function("forward_all_frames", |bn| {
        bn.iter(|| b.left.forward_into(black_box(&q), &mut frames).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
