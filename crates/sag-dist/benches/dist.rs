//! Benches: maximum-likelihood fits on 1000 samples, `ln_pdf` throughput, and
//! the incremental add/remove/refit step that the Gibbs sampler performs.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_dist::{
    Categorical, Gaussian2, LogNormal, LogNormalStats, Spherical3, SufficientStats, VonMises,
    VonMisesProduct, VonMisesStats, Weibull, WeibullStats,
};

const N: usize = 1000;

fn rng() -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(7)
}

fn fits(c: &mut Criterion) {
    let mut r = rng();
    let vm = VonMises::new(0.4, 8.0).unwrap();
    let angles: Vec<f64> = (0..N).map(|_| vm.sample(&mut r)).collect();
    let quads: Vec<[f64; 4]> = angles
        .chunks(1)
        .map(|a| [a[0], -a[0], 0.5 * a[0], a[0] + 0.1])
        .collect();
    let wb = Weibull::new(1.7, 0.3).unwrap();
    let lengths: Vec<f64> = (0..N).map(|_| wb.sample(&mut r)).collect();
    let ln = LogNormal::new(2.0, 0.5).unwrap();
    let durations: Vec<f64> = (0..N).map(|_| ln.sample(&mut r)).collect();
    let g = Gaussian2::new([1.0, 0.2], [[0.04, 0.01], [0.01, 0.09]]).unwrap();
    let points: Vec<[f64; 2]> = (0..N).map(|_| g.sample(&mut r)).collect();
    let sph = Spherical3 {
        radial: wb,
        polar: VonMises::new(1.2, 5.0).unwrap(),
        azimuth: vm,
    };
    let vectors: Vec<DVec3> = (0..N).map(|_| sph.sample(&mut r)).collect();
    let cats: Vec<usize> = (0..N).map(|i| (i * 7919) % 6).collect();

    let mut group = c.benchmark_group("fit_1000");
    group.throughput(Throughput::Elements(N as u64));
    group.bench_function("von_mises", |b| {
        b.iter(|| VonMises::fit(black_box(&angles)).unwrap())
    });
    group.bench_function("von_mises_product4", |b| {
        b.iter(|| VonMisesProduct::fit(black_box(&quads)).unwrap())
    });
    group.bench_function("weibull", |b| {
        b.iter(|| Weibull::fit(black_box(&lengths)).unwrap())
    });
    group.bench_function("spherical3", |b| {
        b.iter(|| Spherical3::fit(black_box(&vectors)).unwrap())
    });
    group.bench_function("gaussian2", |b| {
        b.iter(|| Gaussian2::fit(black_box(&points)).unwrap())
    });
    group.bench_function("log_normal", |b| {
        b.iter(|| LogNormal::fit(black_box(&durations)).unwrap())
    });
    group.bench_function("categorical", |b| {
        b.iter(|| Categorical::fit(black_box(&cats), 6, 1.0).unwrap())
    });
    group.finish();

    let mut group = c.benchmark_group("ln_pdf_1000");
    group.throughput(Throughput::Elements(N as u64));
    let prod = VonMisesProduct::fit(&quads).unwrap();
    group.bench_function("von_mises", |b| {
        b.iter(|| {
            black_box(&angles)
                .iter()
                .map(|&x| vm.ln_pdf(x))
                .sum::<f64>()
        })
    });
    group.bench_function("von_mises_product4", |b| {
        b.iter(|| {
            black_box(&quads)
                .iter()
                .map(|x| prod.ln_pdf(x))
                .sum::<f64>()
        })
    });
    group.bench_function("weibull", |b| {
        b.iter(|| {
            black_box(&lengths)
                .iter()
                .map(|&x| wb.ln_pdf(x))
                .sum::<f64>()
        })
    });
    group.bench_function("spherical3", |b| {
        b.iter(|| {
            black_box(&vectors)
                .iter()
                .map(|&v| sph.ln_pdf(v))
                .sum::<f64>()
        })
    });
    group.bench_function("gaussian2", |b| {
        b.iter(|| black_box(&points).iter().map(|&p| g.ln_pdf(p)).sum::<f64>())
    });
    group.bench_function("log_normal", |b| {
        b.iter(|| {
            black_box(&durations)
                .iter()
                .map(|&x| ln.ln_pdf(x))
                .sum::<f64>()
        })
    });
    group.finish();

    // One Gibbs-style label change: move an observation out of one
    // component's statistics and into another's, then refit both.
    let mut group = c.benchmark_group("incremental");
    let mut a = VonMisesStats::new();
    let mut bstats = VonMisesStats::new();
    for x in &angles[..500] {
        a.add(x).unwrap();
    }
    for x in &angles[500..] {
        bstats.add(x).unwrap();
    }
    group.bench_function("von_mises_move_and_refit", |b| {
        b.iter(|| {
            let x = black_box(angles[3]);
            a.remove(&x).unwrap();
            bstats.add(&x).unwrap();
            let fa = a.fit().unwrap();
            let fb = bstats.fit().unwrap();
            bstats.remove(&x).unwrap();
            a.add(&x).unwrap();
            (fa, fb)
        })
    });
    // The same move, refitted the way the Gibbs sampler does: from the
    // previous fits (the anchored series: kappa 8 below the asymptotic
    // range, kappa 60 in it).
    for (name, kappa) in [
        ("von_mises_move_and_refit_warm", 8.0),
        ("von_mises_move_and_refit_warm_kappa60", 60.0),
    ] {
        let d = VonMises::new(0.4, kappa).unwrap();
        let xs: Vec<f64> = (0..N).map(|_| d.sample(&mut r)).collect();
        let (mut a, mut bs) = (VonMisesStats::new(), VonMisesStats::new());
        for x in &xs[..500] {
            a.add(x).unwrap();
        }
        for x in &xs[500..] {
            bs.add(x).unwrap();
        }
        let (mut fa, mut fb) = (a.fit().unwrap(), bs.fit().unwrap());
        group.bench_function(name, |b| {
            b.iter(|| {
                let x = black_box(xs[3]);
                a.remove(&x).unwrap();
                bs.add(&x).unwrap();
                fa = a.fit_from(&fa).unwrap();
                fb = bs.fit_from(&fb).unwrap();
                bs.remove(&x).unwrap();
                a.add(&x).unwrap();
                fa = a.fit_from(&fa).unwrap();
                fb = bs.fit_from(&fb).unwrap();
                (fa, fb)
            })
        });
    }
    // A Weibull of 200 lengths losing and regaining one, refitted cold (the
    // rescan) and warm (the anchored moments).
    let mut w = WeibullStats::new();
    for x in &lengths[..200] {
        w.add(x).unwrap();
    }
    group.bench_function("weibull_200_remove_refit_add_cold", |b| {
        b.iter(|| {
            let x = black_box(lengths[7]);
            w.remove(&x).unwrap();
            let f = w.fit().unwrap();
            w.add(&x).unwrap();
            f
        })
    });
    let mut fw = w.fit().unwrap();
    group.bench_function("weibull_200_remove_refit_add_warm", |b| {
        b.iter(|| {
            let x = black_box(lengths[7]);
            w.remove(&x).unwrap();
            fw = w.fit_from(&fw).unwrap();
            w.add(&x).unwrap();
            fw
        })
    });
    let mut l = LogNormalStats::new();
    for x in &durations {
        l.add(x).unwrap();
    }
    group.bench_function("log_normal_add_remove_refit", |b| {
        b.iter(|| {
            let x = black_box(durations[5]);
            l.remove(&x).unwrap();
            let f = l.fit().unwrap();
            l.add(&x).unwrap();
            f
        })
    });
    group.finish();
}

criterion_group!(benches, fits);
criterion_main!(benches);
