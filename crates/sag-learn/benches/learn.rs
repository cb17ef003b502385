//! Benches: one Gibbs sweep, a whole learning run per category with the
//! Table I counts, and how a sweep's cost grows with the training set.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_aog::action_features;
use sag_learn::gibbs::{ActionStage, Chain};
use sag_learn::{LearnConfig, Silent, learn};
use sag_skeleton::Agent;
use sag_skeleton::clean::clean;
use sag_skeleton::grounding::ground;
use sag_synth::{Category, SynthConfig, generate, table1};

fn category(c: Category) -> Vec<sag_skeleton::Sequence> {
    table1()
        .into_iter()
        .filter(|t| t.0 == c)
        .flat_map(|(c, s, n)| {
            (0..n).map(move |i| generate(c, s, i, 2017, &SynthConfig::default()).unwrap())
        })
        .collect()
}

/// Agent 2's action-stage chain over `seqs` at five labels, as `learn`
/// builds it.
fn chain(seqs: &[sag_skeleton::Sequence], cfg: &LearnConfig) -> Chain<ActionStage> {
    let feats: Vec<_> = seqs
        .iter()
        .filter_map(|s| {
            let mut s = s.clone();
            clean(&mut s, &cfg.clean).ok()?;
            // Skipped as `learn` skips them: a gap too long to fill.
            let g = ground(&s, &cfg.grounding).ok()?;
            let mut chans = Vec::new();
            for l in 0..2 {
                for k in 0..4 {
                    let mut x: Vec<f64> = g.agent2.iter().map(|f| f.angles[l][k]).collect();
                    for t in 1..x.len() {
                        x[t] = x[t - 1] + sag_dist::angle_diff(x[t], x[t - 1]);
                    }
                    chans.push(x);
                }
            }
            let refs: Vec<&[f64]> = chans.iter().map(Vec::as_slice).collect();
            let seg = {
                let mut value = cfg.action_segments.clone();
                value.min_interval = 9;
                value.nms_radius = 8;
                value
            };
            Some(
                sag_segment::intervals(&refs, &seg)
                    .unwrap()
                    .into_iter()
                    .map(|r| action_features(&g, Agent::Two, r).prepare())
                    .collect::<Vec<_>>(),
            )
        })
        .collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    Chain::random(
        ActionStage { limits: cfg.limits },
        5,
        feats,
        cfg.alpha,
        &mut rng,
    )
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let cfg = LearnConfig::default();
    let mut g = c.benchmark_group("gibbs_sweep_agent2_actions");
    for cat in Category::ALL {
        let seqs = category(cat);
        let chain0 = chain(&seqs, &cfg);
        g.bench_function(BenchmarkId::new(cat.name(), seqs.len()), |b| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
            b.iter_batched(
                || chain0.clone(),
                |mut ch| ch.sweep(1.0, &mut rng).unwrap(),
                criterion::BatchSize::LargeInput,
            )
        });
    }
    g.finish();

    let mut g = c.benchmark_group("sweep_scaling_shake_hands");
    g.sample_size(10);
    let many: Vec<_> = (0..300)
        .map(|i| generate(Category::ShakeHands, 1, i, 2017, &SynthConfig::default()).unwrap())
        .collect();
    for n in [10usize, 30, 100, 300] {
        let chain0 = chain(&many[..n], &cfg);
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
            b.iter_batched(
                || chain0.clone(),
                |mut ch| ch.sweep(1.0, &mut rng).unwrap(),
                criterion::BatchSize::LargeInput,
            )
        });
    }
    g.finish();

    let mut g = c.benchmark_group("learn_category_table1");
    g.sample_size(10);
    for cat in Category::ALL {
        let seqs = category(cat);
        g.bench_function(BenchmarkId::new(cat.name(), seqs.len()), |b| {
            b.iter(|| learn(cat.name(), &seqs, &cfg, &Silent).unwrap())
        });
    }
    g.finish();

    // The same on one thread, with the sizes chosen (the default) and at a
    // fixed five labels an agent (one atomic-action stage per agent: the
    // target of issue 4 is a whole category in under 2 s on one core).
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut fixed = cfg.clone();
    fixed.actions = sag_learn::ActionSizes::Fixed([5, 5]);
    for (name, cfg) in [
        ("learn_category_table1_one_thread", &cfg),
        ("learn_category_table1_fixed_5_one_thread", &fixed),
    ] {
        let mut g = c.benchmark_group(name);
        g.sample_size(10);
        for cat in Category::ALL {
            let seqs = category(cat);
            g.bench_function(BenchmarkId::new(cat.name(), seqs.len()), |b| {
                b.iter(|| pool.install(|| learn(cat.name(), &seqs, cfg, &Silent).unwrap()))
            });
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
