//! The Gibbs step against the exact conditional of eq. 9, on problems small
//! enough to enumerate.
//!
//! Significance: each case is a chi-square test at alpha = 0.001 of 4000
//! draws of one step against the enumerated conditional. The runner's seed
//! is fixed, so the suite is deterministic.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use glam::DVec3;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_aog::{ActionFeatures, ActionStats, FitLimits, LimbFeatures, PreparedAction};
use sag_learn::gibbs::{ActionStage, Chain, Stage};

const ALPHA: f64 = 0.001;
const DRAWS: usize = 4000;
const SMOOTHING: f64 = 1.0;

fn runner(cases: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    )
}

/// Features around a common pose, so that the labels' scores are of the same
/// order and every candidate has a real chance.
fn feature(r: &mut Xoshiro256PlusPlus) -> PreparedAction {
    let mut limb = || LimbFeatures {
        angle_change: std::array::from_fn(|_| r.random_range(-0.3..0.3)),
        final_angles: std::array::from_fn(|_| 0.5 + r.random_range(-0.3..0.3)),
        hand_move: DVec3::new(0.1, 0.05, 0.0)
            + DVec3::new(
                r.random_range(-0.05..0.05),
                r.random_range(-0.05..0.05),
                r.random_range(-0.05..0.05),
            ),
        final_hand: DVec3::new(0.4, 0.2, 1.2)
            + DVec3::new(
                r.random_range(-0.05..0.05),
                r.random_range(-0.05..0.05),
                r.random_range(-0.05..0.05),
            ),
    };
    ActionFeatures {
        limbs: [limb(), limb()],
        frames: r.random_range(6..20),
    }
    .prepare()
}

/// A random problem: 1-2 sequences of 3-5 intervals, 2-3 labels, a valid labelling.
fn problem(seed: u64, k: usize) -> (Vec<Vec<PreparedAction>>, Vec<Vec<usize>>) {
    let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
    let nseq = r.random_range(1..=2);
    let mut feats = Vec::new();
    let mut labels = Vec::new();
    for _ in 0..nseq {
        let n = r.random_range(3..=5);
        feats.push((0..n).map(|_| feature(&mut r)).collect());
        let mut ls: Vec<usize> = Vec::new();
        for i in 0..n {
            let mut l = r.random_range(0..k);
            while i > 0 && l == ls[i - 1] {
                l = r.random_range(0..k);
            }
            ls.push(l);
        }
        labels.push(ls);
    }
    (feats, labels)
}

/// The conditional of eq. 9 for interval (n, i), enumerated from scratch:
/// every model refitted without the interval, transitions counted without
/// its two transitions, scores tempered by `temp`.
fn exact(
    stage: &ActionStage,
    k: usize,
    feats: &[Vec<PreparedAction>],
    labels: &[Vec<usize>],
    n: usize,
    i: usize,
    temp: f64,
) -> Vec<f64> {
    let mut all = ActionStats::default();
    for fs in feats {
        for f in fs {
            all.add_prepared(f).unwrap();
        }
    }
    let pooled = stage.fit_pooled(&all).unwrap();
    let prev = i.checked_sub(1).map(|j| labels[n][j]);
    let next = labels[n].get(i + 1).copied();
    // Transition counts without the interval's own transitions.
    let mut counts = vec![vec![0.0; k]; k];
    for (m, ls) in labels.iter().enumerate() {
        for t in 1..ls.len() {
            if m == n && (t == i || t == i + 1) {
                continue;
            }
            counts[ls[t - 1]][ls[t]] += 1.0;
        }
    }
    let p = |a: usize, b: usize| {
        let row: f64 = counts[a].iter().sum();
        (counts[a][b] + SMOOTHING) / (row + (k - 1) as f64 * SMOOTHING)
    };
    let mut scores = vec![f64::NEG_INFINITY; k];
    for s in 0..k {
        if Some(s) == prev || Some(s) == next {
            continue;
        }
        let mut st = ActionStats::default();
        for (m, fs) in feats.iter().enumerate() {
            for (j, f) in fs.iter().enumerate() {
                if labels[m][j] == s && !(m == n && j == i) {
                    st.add_prepared(f).unwrap();
                }
            }
        }
        let model = stage.fit(&st, &pooled).unwrap();
        let mut sc = stage.score(&model, &feats[n][i]);
        if let Some(a) = prev {
            sc += p(a, s).ln();
        }
        if let Some(b) = next {
            sc += p(s, b).ln();
        }
        scores[s] = sc / temp;
    }
    let max = scores.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let w: Vec<f64> = scores.iter().map(|s| (s - max).exp()).collect();
    let total: f64 = w.iter().sum();
    w.iter().map(|x| x / total).collect()
}

/// Pearson chi-square p-value, pooling categories with expected counts
/// under 5 into one bin.
fn chi_square(observed: &[u64], probs: &[f64], n: usize) -> f64 {
    let (mut stat, mut df) = (0.0, 0i32);
    let (mut po, mut pe) = (0.0, 0.0);
    for (&o, &p) in observed.iter().zip(probs) {
        let e = p * n as f64;
        if e >= 5.0 {
            stat += (o as f64 - e).powi(2) / e;
            df += 1;
        } else {
            po += o as f64;
            pe += e;
        }
    }
    if pe >= 5.0 {
        stat += (po - pe).powi(2) / pe;
        df += 1;
    } else if po > pe + 10.0 * pe.sqrt().max(1.0) {
        return 0.0; // far too many draws of nearly impossible labels
    }
    gamma_q(f64::from((df - 1).max(1)) / 2.0, stat / 2.0)
}

/// Regularised upper incomplete gamma function (series / continued fraction).
fn gamma_q(a: f64, x: f64) -> f64 {
    let ln_gamma = |z: f64| -> f64 {
        // Stirling's series at z + 8 (error below 1e-13), shifted back.
        let w = z + 8.0;
        let s = (w - 0.5) * w.ln() - w + 0.5 * (2.0 * std::f64::consts::PI).ln() + 1.0 / (12.0 * w)
            - 1.0 / (360.0 * w.powi(3))
            + 1.0 / (1260.0 * w.powi(5));
        s - (0..8).map(|k| (z + k as f64).ln()).sum::<f64>()
    };
    if x <= 0.0 {
        return 1.0;
    }
    if x < a + 1.0 {
        let (mut sum, mut del, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..1000 {
            ap += 1.0;
            del *= x / ap;
            sum += del;
        }
        1.0 - sum * (-x + a * x.ln() - ln_gamma(a)).exp()
    } else {
        let (mut b, mut c, mut d) = (x + 1.0 - a, 1e300, 1.0 / (x + 1.0 - a));
        let mut h = d;
        for i in 1..1000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = 1.0 / (an * d + b);
            c = b + an / c;
            h *= d * c;
        }
        (-x + a * x.ln() - ln_gamma(a)).exp() * h
    }
}

#[test]
fn chi_square_helper_is_right() {
    // chi-square with 2 df: Q(1, x/2) = exp(-x/2).
    assert!((gamma_q(1.0, 3.0) - (-3.0f64).exp()).abs() < 1e-10);
    assert!((gamma_q(1.5, 2.0) - 0.261_464_129_949_111_17).abs() < 1e-8);
}

#[test]
fn gibbs_step_samples_the_exact_tempered_conditional() {
    let stage = ActionStage {
        limits: FitLimits::default(),
    };
    runner(40)
        .run(
            &(
                any::<u64>(),
                2usize..=3,
                prop_oneof![Just(1.0), 0.5f64..20.0],
                any::<prop::sample::Index>(),
            ),
            |(seed, k, temp, pick)| {
                let (feats, labels) = problem(seed, k);
                let sites: Vec<(usize, usize)> = feats
                    .iter()
                    .enumerate()
                    .flat_map(|(n, fs)| (0..fs.len()).map(move |i| (n, i)))
                    .collect();
                let (n, i) = sites[pick.index(sites.len())];
                let want = exact(&stage, k, &feats, &labels, n, i, temp);
                let chain =
                    Chain::with_labels(stage, k, feats.clone(), labels.clone(), SMOOTHING).unwrap();
                let mut counts = vec![0u64; k];
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5eed);
                for _ in 0..DRAWS {
                    let mut c = chain.clone();
                    c.step(n, i, temp, &mut rng).unwrap();
                    let l = c.labels[n][i];
                    // Never equal to a neighbour.
                    prop_assert!(i == 0 || l != labels[n][i - 1]);
                    prop_assert!(i + 1 >= labels[n].len() || l != labels[n][i + 1]);
                    counts[l] += 1;
                }
                let p = chi_square(&counts, &want, DRAWS);
                prop_assert!(
                    p > ALPHA,
                    "T {temp}: counts {counts:?}, expected {:?}, p = {p}",
                    want.iter().map(|w| w * DRAWS as f64).collect::<Vec<_>>()
                );
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn the_test_detects_a_wrong_temperature() {
    // Power check: sampling at T = 1 judged against the conditional at T = 4
    // must fail for a problem whose conditional is far from uniform.
    let stage = ActionStage {
        limits: FitLimits::default(),
    };
    let mut rejected = 0;
    for seed in 0..20u64 {
        let (feats, labels) = problem(seed, 3);
        let want_t4 = exact(&stage, 3, &feats, &labels, 0, 1, 4.0);
        let want_t1 = exact(&stage, 3, &feats, &labels, 0, 1, 1.0);
        if want_t1
            .iter()
            .zip(&want_t4)
            .map(|(a, b)| (a - b).abs())
            .sum::<f64>()
            < 0.2
        {
            continue;
        }
        let chain = Chain::with_labels(stage, 3, feats, labels, SMOOTHING).unwrap();
        let mut counts = vec![0u64; 3];
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        for _ in 0..DRAWS {
            let mut c = chain.clone();
            c.step(0, 1, 1.0, &mut rng).unwrap();
            counts[c.labels[0][1]] += 1;
        }
        if chi_square(&counts, &want_t4, DRAWS) < ALPHA {
            rejected += 1;
        } else {
            panic!("seed {seed}: T=1 draws {counts:?} passed as T=4 {want_t4:?}");
        }
    }
    assert!(rejected >= 3, "too few informative problems ({rejected})");
}

#[test]
fn sweeps_never_give_neighbours_the_same_label() {
    let stage = ActionStage {
        limits: FitLimits::default(),
    };
    for seed in 0..30u64 {
        let (feats, _) = problem(seed, 3);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut chain = Chain::random(stage, 3, feats, SMOOTHING, &mut rng).unwrap();
        for s in 0..20 {
            chain.sweep(3.0 * 0.8f64.powi(s), &mut rng).unwrap();
            for ls in &chain.labels {
                assert!(ls.windows(2).all(|w| w[0] != w[1]), "{ls:?}");
            }
        }
    }
}
