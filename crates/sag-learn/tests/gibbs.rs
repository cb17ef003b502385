//! The Gibbs step against the exact conditional of eq. 9-12, on problems
//! small enough to enumerate, for both stages: atomic actions (eq. 9-10) and
//! joint sub-tasks with their concurrency term (eq. 11-12).
//!
//! The expected conditional is assembled here from the terms of the paper,
//! written out in this file: every label's potentials refitted without the
//! interval by sag-dist's batch maximum-likelihood fits (checked against
//! SciPy in sag-dist's own tests), capped as `FitLimits` says, the pooled
//! model for labels with fewer than `min_count` intervals, the smoothed
//! transitions without the interval's two transitions, the log-normal
//! duration, and for joint sub-tasks `prod_t p(s1_t | j) p(s2_t | j)` from
//! the other intervals' frames. Nothing of the chain's own `score` or `fit`
//! is used, so a stage that drops or changes a term fails here.
//!
//! Dictionaries have 5 or 6 labels, so every site has at least 3 candidates
//! even when both neighbours exclude theirs.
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
use sag_aog::{ActionFeatures, FitLimits, LimbFeatures, SubtaskFeatures};
use sag_dist::{Gaussian2, LogNormal, Spherical3, VonMises, VonMisesProduct, Weibull};
use sag_learn::gibbs::{ActionStage, Chain, SubtaskFeat, SubtaskStage};

const ALPHA: f64 = 0.001;
const DRAWS: usize = 4000;
const SMOOTHING: f64 = 1.0;
/// Atomic actions of each agent in the joint sub-task problems.
const ACTIONS: [usize; 2] = [3, 4];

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

fn jitter(r: &mut Xoshiro256PlusPlus, centre: DVec3, spread: f64) -> DVec3 {
    centre
        + DVec3::new(
            r.random_range(-spread..spread),
            r.random_range(-spread..spread),
            r.random_range(-spread..spread),
        )
}

/// Action features around a common pose, so that the labels' scores are of
/// the same order and every candidate has a real chance.
fn action_feature(r: &mut Xoshiro256PlusPlus) -> ActionFeatures {
    let mut limb = || LimbFeatures {
        angle_change: std::array::from_fn(|_| r.random_range(-0.3..0.3)),
        final_angles: std::array::from_fn(|_| 0.5 + r.random_range(-0.3..0.3)),
        hand_move: jitter(r, DVec3::new(0.1, 0.05, 0.0), 0.05),
        final_hand: jitter(r, DVec3::new(0.4, 0.2, 1.2), 0.05),
    };
    ActionFeatures {
        limbs: [limb(), limb()],
        frames: r.random_range(6..20),
    }
}

/// Joint sub-task features, with frame histograms of both agents' actions
/// concentrated on one action each (so that the concurrency term matters).
fn subtask_feature(r: &mut Xoshiro256PlusPlus) -> SubtaskFeat {
    let frames = r.random_range(6..20);
    let grid = |r: &mut Xoshiro256PlusPlus, c: DVec3, s: f64| -> [[DVec3; 2]; 2] {
        std::array::from_fn(|_| std::array::from_fn(|_| jitter(r, c, s)))
    };
    let features = SubtaskFeatures {
        facing: 3.0 + r.random_range(-0.4..0.4),
        base: [0.8 + r.random_range(-0.1..0.1), r.random_range(-0.1..0.1)],
        final_distance: grid(r, DVec3::new(0.3, 0.1, 0.05), 0.08),
        distance_change: grid(r, DVec3::new(-0.1, 0.05, 0.0), 0.05),
        object: None,
        frames,
    };
    let histogram = std::array::from_fn(|i| {
        let mut h = vec![0u32; ACTIONS[i]];
        let main = r.random_range(0..ACTIONS[i]);
        for _ in 0..frames {
            let s = if r.random_bool(0.7) {
                main
            } else {
                r.random_range(0..ACTIONS[i])
            };
            h[s] += 1;
        }
        h
    });
    SubtaskFeat {
        features: features.prepare(),
        histogram,
    }
}

/// A random problem: 2-3 sequences of 4-7 intervals and a valid labelling.
fn problem<F>(
    seed: u64,
    k: usize,
    mut feature: impl FnMut(&mut Xoshiro256PlusPlus) -> F,
) -> (Vec<Vec<F>>, Vec<Vec<usize>>) {
    let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
    let nseq = r.random_range(2..=3);
    let mut feats = Vec::new();
    let mut labels = Vec::new();
    for _ in 0..nseq {
        let n = r.random_range(4..=7);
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

// ---- The terms of eq. 2-12, written out for the test ----------------------

fn cap_vm(v: VonMises, lim: &FitLimits) -> VonMises {
    VonMises::new(v.mu(), v.kappa().min(lim.max_kappa)).unwrap()
}

fn cap_product(p: VonMisesProduct<4>, lim: &FitLimits) -> VonMisesProduct<4> {
    VonMisesProduct::new(p.factors().map(|f| cap_vm(f, lim)))
}

/// psi_3v fitted to `data`: a Weibull on the lengths, von Mises on the polar
/// angle and the azimuth, shapes and concentrations capped.
fn psi_3v(data: &[DVec3], lim: &FitLimits) -> Spherical3 {
    let s = Spherical3::fit(data).unwrap();
    Spherical3 {
        radial: Weibull::new(s.radial.shape().min(lim.max_shape), s.radial.scale()).unwrap(),
        polar: cap_vm(s.polar, lim),
        azimuth: cap_vm(s.azimuth, lim),
    }
}

fn duration(frames: &[usize], lim: &FitLimits) -> LogNormal {
    let d = LogNormal::fit(&frames.iter().map(|&f| f as f64).collect::<Vec<_>>()).unwrap();
    LogNormal::new(d.mu(), d.sigma().max(lim.min_sigma)).unwrap()
}

/// Eq. 2-3 and the duration of eq. 10 for one atomic action, fitted to
/// `data`, as a scoring function.
fn action_term(
    data: &[&ActionFeatures],
    all: &[&ActionFeatures],
    lim: &FitLimits,
) -> impl Fn(&ActionFeatures) -> f64 + use<> {
    // A label with too few intervals scores under the pooled fit.
    let data = if data.len() < lim.min_count {
        all
    } else {
        data
    };
    let limb = |l: usize| {
        let col = |f: fn(&LimbFeatures) -> [f64; 4]| -> VonMisesProduct<4> {
            cap_product(
                VonMisesProduct::fit(&data.iter().map(|a| f(&a.limbs[l])).collect::<Vec<_>>())
                    .unwrap(),
                lim,
            )
        };
        let vec = |f: fn(&LimbFeatures) -> DVec3| -> Spherical3 {
            psi_3v(
                &data.iter().map(|a| f(&a.limbs[l])).collect::<Vec<_>>(),
                lim,
            )
        };
        (
            col(|x| x.angle_change),
            col(|x| x.final_angles),
            vec(|x| x.hand_move),
            vec(|x| x.final_hand),
        )
    };
    let limbs = [limb(0), limb(1)];
    let dur = duration(&data.iter().map(|a| a.frames).collect::<Vec<_>>(), lim);
    move |f: &ActionFeatures| {
        let mut s = dur.ln_pdf(f.frames as f64);
        for (l, (change, fin, mv, hand)) in limbs.iter().enumerate() {
            let x = &f.limbs[l];
            s += change.ln_pdf(&x.angle_change)
                + fin.ln_pdf(&x.final_angles)
                + mv.ln_pdf(x.hand_move)
                + hand.ln_pdf(x.final_hand);
        }
        s
    }
}

/// Eq. 6, the duration and the concurrency of eq. 12 for one joint
/// sub-task fitted to `data`, as a scoring function.
fn subtask_term(
    data: &[&SubtaskFeat],
    all: &[&SubtaskFeat],
    lim: &FitLimits,
    with_concurrency: bool,
) -> impl Fn(&SubtaskFeat) -> f64 + use<> {
    // A label with too few intervals takes the pooled relation terms and
    // duration; its concurrency is its own (smoothed) counts.
    let fitted = if data.len() < lim.min_count {
        all
    } else {
        data
    };
    let raw: Vec<&SubtaskFeatures> = fitted.iter().map(|f| &f.features.features).collect();
    let facing = cap_vm(
        VonMises::fit(&raw.iter().map(|f| f.facing).collect::<Vec<_>>()).unwrap(),
        lim,
    );
    let base = Gaussian2::fit(&raw.iter().map(|f| f.base).collect::<Vec<_>>()).unwrap();
    let grid = |g: fn(&SubtaskFeatures) -> [[DVec3; 2]; 2]| -> [[Spherical3; 2]; 2] {
        std::array::from_fn(|l| {
            std::array::from_fn(|lp| {
                psi_3v(&raw.iter().map(|f| g(f)[l][lp]).collect::<Vec<_>>(), lim)
            })
        })
    };
    let fin = grid(|f| f.final_distance);
    let chg = grid(|f| f.distance_change);
    let dur = duration(&raw.iter().map(|f| f.frames).collect::<Vec<_>>(), lim);
    // p(s_i | j): Dirichlet-smoothed frame counts of the label's intervals.
    let conc: [Vec<f64>; 2] = std::array::from_fn(|i| {
        let mut c = vec![0.0; ACTIONS[i]];
        for f in data {
            for (s, &h) in f.histogram[i].iter().enumerate() {
                c[s] += f64::from(h);
            }
        }
        let total: f64 = c.iter().sum();
        c.iter()
            .map(|x| ((x + SMOOTHING) / (total + ACTIONS[i] as f64 * SMOOTHING)).ln())
            .collect()
    });
    move |x: &SubtaskFeat| {
        let f = &x.features.features;
        let mut s = facing.ln_pdf(f.facing) + base.ln_pdf(f.base) + dur.ln_pdf(f.frames as f64);
        for l in 0..2 {
            for lp in 0..2 {
                s += fin[l][lp].ln_pdf(f.final_distance[l][lp])
                    + chg[l][lp].ln_pdf(f.distance_change[l][lp]);
            }
        }
        if with_concurrency {
            for i in 0..2 {
                for (h, lp) in x.histogram[i].iter().zip(&conc[i]) {
                    s += f64::from(*h) * lp;
                }
            }
        }
        s
    }
}

/// The tempered conditional of the label of interval (n, i), enumerated:
/// `fit(data, all)` builds a label's scoring function from the label's
/// other intervals and all intervals (for the pooled fallback);
/// transitions are counted without the interval's own two.
fn exact<F, S: Fn(&F) -> f64>(
    fit: &impl Fn(&[&F], &[&F]) -> S,
    k: usize,
    feats: &[Vec<F>],
    labels: &[Vec<usize>],
    n: usize,
    i: usize,
    temp: f64,
) -> Vec<f64> {
    let all: Vec<&F> = feats.iter().flatten().collect();
    let prev = i.checked_sub(1).map(|j| labels[n][j]);
    let next = labels[n].get(i + 1).copied();
    let mut counts = vec![vec![0.0; k]; k];
    for (m, ls) in labels.iter().enumerate() {
        for t in 1..ls.len() {
            if m == n && (t == i || t == i + 1) {
                continue;
            }
            counts[ls[t - 1]][ls[t]] += 1.0;
        }
    }
    // Self-transitions are impossible: each row spreads over k - 1 labels.
    let p = |a: usize, b: usize| {
        let row: f64 = counts[a].iter().sum();
        (counts[a][b] + SMOOTHING) / (row + (k - 1) as f64 * SMOOTHING)
    };
    let mut scores = vec![f64::NEG_INFINITY; k];
    for s in 0..k {
        if Some(s) == prev || Some(s) == next {
            continue;
        }
        let data: Vec<&F> = feats
            .iter()
            .enumerate()
            .flat_map(|(m, fs)| {
                fs.iter()
                    .enumerate()
                    .filter(move |(j, _)| labels[m][*j] == s && !(m == n && *j == i))
                    .map(|(_, f)| f)
            })
            .collect();
        let mut sc = fit(&data, &all)(&feats[n][i]);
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

/// Draws of one step at (n, i) from a chain with the given labels.
fn draws<S: sag_learn::gibbs::Stage + Clone>(
    chain: &Chain<S>,
    n: usize,
    i: usize,
    temp: f64,
    seed: u64,
) -> Vec<u64> {
    let mut counts = vec![0u64; chain.k];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let before = chain.labels()[n].clone();
    for _ in 0..DRAWS {
        let mut c = chain.clone();
        c.step(n, i, temp, &mut rng).unwrap();
        let l = c.labels()[n][i];
        // Never equal to a neighbour.
        assert!(i == 0 || l != before[i - 1]);
        assert!(i + 1 >= before.len() || l != before[i + 1]);
        counts[l] += 1;
    }
    counts
}

fn site(lens: &[usize], pick: prop::sample::Index) -> (usize, usize) {
    let sites: Vec<(usize, usize)> = lens
        .iter()
        .enumerate()
        .flat_map(|(n, &len)| (0..len).map(move |i| (n, i)))
        .collect();
    sites[pick.index(sites.len())]
}

fn temperature() -> impl Strategy<Value = f64> {
    prop_oneof![Just(1.0), 0.5f64..20.0]
}

fn action_stage() -> ActionStage {
    ActionStage {
        limits: FitLimits::default(),
    }
}

fn subtask_stage() -> SubtaskStage {
    SubtaskStage {
        limits: FitLimits::default(),
        actions: ACTIONS,
        alpha: SMOOTHING,
    }
}

/// How far a conditional is from a point mass: the share of the draws the
/// most likely label does not take.
fn spread(p: &[f64]) -> f64 {
    1.0 - p.iter().copied().fold(0.0, f64::max)
}

/// 40 cases of one stage: a random problem and site, the conditional
/// enumerated from `fit`, and a chi-square test of 4000 draws of the
/// chain's step against it; at least 15 cases must be informative (a
/// conditional that is nearly a point mass cannot tell a sampler from an
/// argmax).
fn step_matches_the_exact_conditional<F, S, T>(
    feature: fn(&mut Xoshiro256PlusPlus) -> F,
    fit: impl Fn(&[&F], &[&F]) -> T,
    chain: impl Fn(usize, Vec<Vec<F>>, Vec<Vec<usize>>) -> Chain<S>,
) where
    F: Clone,
    S: sag_learn::gibbs::Stage + Clone,
    T: Fn(&F) -> f64,
{
    let informative = std::cell::Cell::new(0usize);
    runner(40)
        .run(
            &(
                any::<u64>(),
                5usize..=6,
                temperature(),
                any::<prop::sample::Index>(),
            ),
            |(seed, k, temp, pick)| {
                let (feats, labels) = problem(seed, k, feature);
                let (n, i) = site(&feats.iter().map(Vec::len).collect::<Vec<_>>(), pick);
                let want = exact(&fit, k, &feats, &labels, n, i, temp);
                informative.set(informative.get() + usize::from(spread(&want) > 0.05));
                let counts = draws(&chain(k, feats, labels), n, i, temp, seed ^ 0x5eed);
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
    let informative = informative.get();
    assert!(
        informative >= 15,
        "only {informative} of 40 cases informative"
    );
}

fn prepared(feats: Vec<Vec<ActionFeatures>>) -> Vec<Vec<sag_aog::PreparedAction>> {
    feats
        .iter()
        .map(|fs| fs.iter().map(ActionFeatures::prepare).collect())
        .collect()
}

#[test]
fn action_step_samples_the_exact_tempered_conditional() {
    let lim = FitLimits::default();
    step_matches_the_exact_conditional(
        action_feature,
        |d: &[&ActionFeatures], all: &[&ActionFeatures]| action_term(d, all, &lim),
        |k, feats, labels| {
            Chain::with_labels(action_stage(), k, prepared(feats), labels, SMOOTHING).unwrap()
        },
    );
}

#[test]
fn subtask_step_samples_the_exact_tempered_conditional_with_concurrency() {
    let lim = FitLimits::default();
    step_matches_the_exact_conditional(
        subtask_feature,
        |d: &[&SubtaskFeat], all: &[&SubtaskFeat]| subtask_term(d, all, &lim, true),
        |k, feats, labels| {
            Chain::with_labels(subtask_stage(), k, feats, labels, SMOOTHING).unwrap()
        },
    );
}

/// Total variation distance.
fn tv(a: &[f64], b: &[f64]) -> f64 {
    0.5 * a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f64>()
}

/// The site of a problem where two conditionals differ most, and by how much.
fn most_different(
    lens: &[usize],
    mut pair: impl FnMut(usize, usize) -> (Vec<f64>, Vec<f64>),
) -> ((usize, usize), f64, Vec<f64>) {
    let mut best = ((0, 0), -1.0, Vec::new());
    for (n, &len) in lens.iter().enumerate() {
        for i in 0..len {
            let (a, b) = pair(n, i);
            let d = tv(&a, &b);
            if d > best.1 {
                best = ((n, i), d, b);
            }
        }
    }
    best
}

#[test]
fn the_test_detects_a_wrong_temperature_and_a_missing_concurrency_term() {
    // Power checks: draws at T = 1 judged against the conditional at T = 4,
    // and draws of the real stage judged against the conditional without
    // the concurrency term, must be rejected wherever the two conditionals
    // are 0.2 or more apart in total variation.
    let lim = FitLimits::default();
    let (mut temp_checked, mut conc_checked) = (0, 0);
    for seed in 0..20u64 {
        let (feats, labels) = problem(seed, 5, action_feature);
        let lens: Vec<usize> = feats.iter().map(Vec::len).collect();
        let term = |d: &[&ActionFeatures], all: &[&ActionFeatures]| action_term(d, all, &lim);
        let ((n, i), d, t4) = most_different(&lens, |n, i| {
            (
                exact(&term, 5, &feats, &labels, n, i, 1.0),
                exact(&term, 5, &feats, &labels, n, i, 4.0),
            )
        });
        if d >= 0.2 {
            let chain =
                Chain::with_labels(action_stage(), 5, prepared(feats), labels, SMOOTHING).unwrap();
            let counts = draws(&chain, n, i, 1.0, seed);
            assert!(
                chi_square(&counts, &t4, DRAWS) < ALPHA,
                "seed {seed}: T=1 draws {counts:?} passed as T=4 {t4:?}"
            );
            temp_checked += 1;
        }
        let (feats, labels) = problem(seed, 5, subtask_feature);
        let lens: Vec<usize> = feats.iter().map(Vec::len).collect();
        let term = |with: bool| {
            move |d: &[&SubtaskFeat], all: &[&SubtaskFeat]| subtask_term(d, all, &lim, with)
        };
        let ((n, i), d, without) = most_different(&lens, |n, i| {
            (
                exact(&term(true), 5, &feats, &labels, n, i, 1.0),
                exact(&term(false), 5, &feats, &labels, n, i, 1.0),
            )
        });
        if d >= 0.2 {
            let chain = Chain::with_labels(subtask_stage(), 5, feats, labels, SMOOTHING).unwrap();
            let counts = draws(&chain, n, i, 1.0, seed);
            assert!(
                chi_square(&counts, &without, DRAWS) < ALPHA,
                "seed {seed}: draws {counts:?} passed as the conditional without concurrency {without:?}"
            );
            conc_checked += 1;
        }
    }
    eprintln!("power checks: temperature {temp_checked}, concurrency {conc_checked} of 20");
    assert!(
        temp_checked >= 5,
        "too few informative problems for the temperature ({temp_checked})"
    );
    assert!(
        conc_checked >= 5,
        "too few informative problems for the concurrency ({conc_checked})"
    );
}

#[test]
fn sweeps_never_give_neighbours_the_same_label() {
    for seed in 0..30u64 {
        let (feats, _) = problem(seed, 3, action_feature);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut chain =
            Chain::random(action_stage(), 3, prepared(feats), SMOOTHING, &mut rng).unwrap();
        for s in 0..20 {
            chain.sweep(3.0 * 0.8f64.powi(s), &mut rng).unwrap();
            for ls in chain.labels() {
                assert!(ls.windows(2).all(|w| w[0] != w[1]), "{ls:?}");
            }
        }
    }
}

#[test]
fn infinite_and_nan_scores_are_handled_as_stated() {
    use sag_learn::gibbs::sample_tempered;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut seen = [0usize; 4];
    for _ in 0..2000 {
        // +inf wins outright (uniform among the +inf ones); NaN never.
        let c = [
            (0, 1.0),
            (1, f64::INFINITY),
            (2, f64::NAN),
            (3, f64::INFINITY),
        ];
        seen[sample_tempered(&c, 1.0, &mut rng).unwrap()] += 1;
        let c = [(0, f64::NAN), (1, -3.0), (2, f64::NEG_INFINITY)];
        assert_eq!(sample_tempered(&c, 1.0, &mut rng), Some(1));
    }
    assert_eq!(seen[0] + seen[2], 0, "{seen:?}");
    assert!(seen[1] > 900 && seen[3] > 900, "{seen:?}");
    assert_eq!(sample_tempered(&[], 1.0, &mut rng), None);
    // A non-positive temperature is the argmax.
    let c = [(0, 1.0), (1, 2.0), (2, 1.5)];
    for t in [0.0, -1.0, f64::NAN] {
        assert_eq!(sample_tempered(&c, t, &mut rng), Some(1));
    }
}
