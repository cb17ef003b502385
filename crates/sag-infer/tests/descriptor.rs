//! The descriptor ([`sag_infer::descriptor`]): its logistic regression is
//! the penalised maximum-likelihood estimate and recovers the model that
//! made the labels, its summaries are the frames' statistics however they
//! come, and the recogniser adds it as the fourth track, normalised over
//! its own interactions.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_infer::descriptor::{
    ARM_FEATURES, DEFAULT_L2, Descriptor, DescriptorTracker, Model, PERSON_FEATURES, PrefixSummary,
    STATISTICS, person_features,
};
use sag_infer::{InteractionConfig, InteractionRecognizer, NONE, descriptor_none, without_option};
use sag_skeleton::Sequence;
use sag_skeleton::clean::{CleanConfig, clean};
use sag_skeleton::grounding::{GroundingConfig, OnlineGrounder};
use sag_synth::{Category, SynthConfig, generate};

/// The penalised mean log loss of `model` on `examples`, computed here
/// from the model's probabilities and weights (not from the fit's code).
fn objective(model: &Model, examples: &[(Vec<Option<f64>>, usize)]) -> f64 {
    let n = examples.len() as f64;
    let loss: f64 = examples
        .iter()
        .map(|(x, y)| -model.ln_probabilities(x)[*y])
        .sum::<f64>()
        / n;
    let d = model.mean.len();
    let penalty: f64 = model
        .weights
        .iter()
        .map(|w| w[..d].iter().map(|v| v * v).sum::<f64>())
        .sum();
    loss + 0.5 * model.l2 * penalty
}

/// Labels of `n` points drawn from a softmax over `weights` (per class a
/// weight per input, then the intercept) of inputs uniform in [-2, 2].
fn drawn(weights: &[Vec<f64>], n: usize, seed: u64) -> Vec<(Vec<Option<f64>>, usize)> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let d = weights[0].len() - 1;
    (0..n)
        .map(|_| {
            let x: Vec<f64> = (0..d).map(|_| rng.random_range(-2.0..2.0)).collect();
            let s: Vec<f64> = weights
                .iter()
                .map(|w| w[d] + w[..d].iter().zip(&x).map(|(a, b)| a * b).sum::<f64>())
                .collect();
            let m = s.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let e: Vec<f64> = s.iter().map(|v| (v - m).exp()).collect();
            let total: f64 = e.iter().sum();
            let mut u = rng.random::<f64>() * total;
            let mut label = e.len() - 1;
            for (k, v) in e.iter().enumerate() {
                if u < *v {
                    label = k;
                    break;
                }
                u -= v;
            }
            (x.into_iter().map(Some).collect(), label)
        })
        .collect()
}

proptest! {
    #![proptest_config(sag_testkit::config(24, 0x6465_7363))]
    /// The fit minimises the penalised log loss: no weight moved by 1e-3
    /// either way lowers the objective (computed here, independently of
    /// the fit), and the model's gradient is that objective's (central
    /// differences, within 1e-5) and vanishes (below 1e-5).
    #[test]
    fn the_fit_is_the_penalised_optimum(
        n in 20usize..80,
        d in 1usize..5,
        classes in 2usize..5,
        l2 in 1e-3f64..1.0,
        seed in 0u64..1_000_000,
    ) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let truth: Vec<Vec<f64>> = (0..classes)
            .map(|_| (0..=d).map(|_| rng.random_range(-2.0..2.0)).collect())
            .collect();
        let mut examples = drawn(&truth, n, seed ^ 1);
        // Every class seen, and an input missing now and then.
        for (k, e) in examples.iter_mut().enumerate().take(classes) {
            e.1 = k;
        }
        examples[0].0[0] = None;
        let model = Model::fit(&examples, classes, l2).unwrap();
        let best = objective(&model, &examples);
        let g = model.gradient(&examples);
        prop_assert!(g.iter().all(|v| v.abs() < 1e-5), "gradient {:?}", g);
        let h = 1e-3;
        for c in 0..classes {
            for j in 0..=d {
                let mut moved = model.clone();
                moved.weights[c][j] += h;
                let up = objective(&moved, &examples);
                moved.weights[c][j] -= 2.0 * h;
                let down = objective(&moved, &examples);
                prop_assert!(up >= best - 1e-12 && down >= best - 1e-12, "class {} input {}: {} {} {}", c, j, down, best, up);
                let fd = (up - down) / (2.0 * h);
                prop_assert!((fd - g[c * (d + 1) + j]).abs() < 1e-5, "class {} input {}: {} against {}", c, j, fd, g[c * (d + 1) + j]);
            }
        }
    }

    /// Labels drawn from a known softmax model over two inputs and three
    /// classes, 3000 of them, fitted with almost no penalty: the fit's log
    /// likelihood is at least the true model's (it is the maximum, but for
    /// the penalty), and twice the difference, the likelihood-ratio
    /// statistic, is below 27.86, the 1 - 1e-4 quantile of its chi-square
    /// distribution with 6 degrees of freedom (the free parameters: three
    /// per class but the first, whose scores the softmax does not
    /// identify). A false alarm once in 10 000 cases.
    #[test]
    fn the_fit_recovers_the_model_that_made_the_labels(
        w in proptest::collection::vec(-1.5f64..1.5, 9),
        seed in 0u64..1_000_000,
    ) {
        let truth: Vec<Vec<f64>> = w.chunks(3).map(<[f64]>::to_vec).collect();
        let examples = drawn(&truth, 3000, seed);
        let seen: std::collections::BTreeSet<usize> = examples.iter().map(|e| e.1).collect();
        prop_assume!(seen.len() == 3);
        let model = Model::fit(&examples, 3, 1e-6).unwrap();
        let ln_true = |x: &[Option<f64>], y: usize| {
            let (a, b) = (x[0].unwrap(), x[1].unwrap());
            let s: Vec<f64> = truth.iter().map(|t| t[0] * a + t[1] * b + t[2]).collect();
            let m = s.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let z = m + s.iter().map(|v| (v - m).exp()).sum::<f64>().ln();
            s[y] - z
        };
        let fitted: f64 = examples.iter().map(|(x, y)| model.ln_probabilities(x)[*y]).sum();
        let true_ll: f64 = examples.iter().map(|(x, y)| ln_true(x, *y)).sum();
        let lr = 2.0 * (fitted - true_ll);
        prop_assert!(lr > -1e-2, "the fit is worse than the truth: {}", lr);
        prop_assert!(lr < 27.86, "likelihood-ratio statistic {}", lr);
    }

    /// Frames in any order of missing values: the summary's statistics
    /// are those of each feature's frames, computed here at once.
    #[test]
    fn the_summary_is_the_statistics_of_the_frames_so_far(
        frames in proptest::collection::vec(
            proptest::collection::vec(proptest::option::weighted(0.8, -5.0f64..5.0), 3),
            1..30,
        ),
    ) {
        let mut s = PrefixSummary::new(3);
        for (i, f) in frames.iter().enumerate() {
            s.push(0.1 * i as f64, f);
        }
        let v = s.values();
        prop_assert_eq!(v.len(), 3 * STATISTICS);
        for k in 0..3 {
            let seen: Vec<(usize, f64)> = frames
                .iter()
                .enumerate()
                .filter_map(|(i, f)| f[k].map(|x| (i, x)))
                .collect();
            let got = &v[k * STATISTICS..(k + 1) * STATISTICS];
            if seen.is_empty() {
                prop_assert!(got.iter().all(Option::is_none));
                continue;
            }
            let xs: Vec<f64> = seen.iter().map(|p| p.1).collect();
            let mean = xs.iter().sum::<f64>() / xs.len() as f64;
            prop_assert!((got[0].unwrap() - mean).abs() < 1e-9);
            prop_assert_eq!(got[1], xs.iter().copied().reduce(f64::min));
            prop_assert_eq!(got[2], xs.iter().copied().reduce(f64::max));
            prop_assert_eq!(got[3], xs.last().copied());
            let speeds: Vec<f64> = seen
                .windows(2)
                .map(|w| (w[1].1 - w[0].1).abs() / (0.1 * (w[1].0 - w[0].0) as f64))
                .collect();
            match got[4] {
                None => prop_assert!(speeds.is_empty()),
                Some(sp) => {
                    let want = speeds.iter().sum::<f64>() / speeds.len() as f64;
                    prop_assert!((sp - want).abs() < 1e-6 * want.max(1.0), "{} against {}", sp, want);
                }
            }
        }
    }
}

fn recording(c: Category, scenario: u8, index: usize) -> Sequence {
    let mut s = generate(c, scenario, index, 2017, &SynthConfig::default()).unwrap();
    clean(&mut s, &CleanConfig::default()).unwrap();
    s
}

/// A descriptor of three interactions from four recordings each.
fn descriptor() -> &'static Descriptor {
    static ONCE: std::sync::OnceLock<Descriptor> = std::sync::OnceLock::new();
    ONCE.get_or_init(|| {
        let seqs: Vec<Sequence> = [Category::ShakeHands, Category::HighFive, Category::PullUp]
            .into_iter()
            .flat_map(|c| (0..4).map(move |i| recording(c, 1, i)))
            .collect();
        let refs: Vec<&Sequence> = seqs.iter().collect();
        Descriptor::fit(&refs, &GroundingConfig::default(), DEFAULT_L2).unwrap()
    })
}

#[test]
fn a_persons_legs_and_head_are_summarised_as_how_far_they_moved() {
    // A person seated or standing: their head, knees and feet are
    // summarised as displacements from where they were first seen, so
    // moving every joint of a recording up by 0.4 m (the same motion,
    // higher) changes nothing the descriptor sees of the body.
    let seq = recording(Category::HighFive, 1, 0);
    let mut higher = seq.clone();
    for sk in &mut higher.agent1 {
        for j in sag_skeleton::Joint::ALL {
            if let Some(p) = sk.get(j) {
                sk.set(j, p + glam::DVec3::new(0.0, 0.0, 0.4));
            }
        }
    }
    let summary = |s: &Sequence| {
        let mut g = OnlineGrounder::new(1, GroundingConfig::default());
        let mut tr = DescriptorTracker::new();
        for (i, sk) in s.agent1.iter().enumerate() {
            let f = g.push(s.timestamps[i], sk).unwrap();
            tr.push(s.timestamps[i], &f, Some(sk), None);
        }
        tr.values().0
    };
    let (a, b) = (summary(&seq), summary(&higher));
    let body = ARM_FEATURES * STATISTICS..PERSON_FEATURES * STATISTICS;
    for k in body {
        let (x, y) = (a[k].unwrap(), b[k].unwrap());
        assert!((x - y).abs() < 1e-9, "statistic {k}: {x} and {y}");
    }
    // ... while the raw features of a frame do see it.
    let mut g = OnlineGrounder::new(1, GroundingConfig::default());
    let f = g.push(0.0, &higher.agent1[0]).unwrap();
    let raw = person_features(&f, Some(&higher.agent1[0]));
    let mut g = OnlineGrounder::new(1, GroundingConfig::default());
    let f0 = g.push(0.0, &seq.agent1[0]).unwrap();
    let raw0 = person_features(&f0, Some(&seq.agent1[0]));
    let head_z = ARM_FEATURES + 2;
    assert!((raw[head_z].unwrap() - raw0[head_z].unwrap() - 0.4).abs() < 1e-9);
}

#[test]
fn the_recognizer_weighs_the_descriptors_probabilities_over_its_own_interactions() {
    let d = descriptor();
    assert_eq!(d.classes, ["high-five", "pull-up", "shake-hands"]);
    assert!(d.min_seconds > 0.0);
    // Two of the descriptor's three interactions, and a background.
    let grammars = vec![
        common::grammar(Category::PullUp),
        common::grammar(Category::ShakeHands),
    ];
    let background = common::grammar(Category::HighFive);
    let mut background = background.clone();
    background.category = NONE.to_owned();
    let cfg = InteractionConfig::default();
    let rec = InteractionRecognizer::new(grammars.clone(), Some(background.clone()), &cfg)
        .unwrap()
        .with_descriptor(d.clone())
        .unwrap();
    let plain = InteractionRecognizer::new(grammars.clone(), Some(background), &cfg).unwrap();
    let seq = recording(Category::PullUp, 2, 0);
    let mut tracker = DescriptorTracker::new();
    let mut grounders = [
        OnlineGrounder::new(1, GroundingConfig::default()),
        OnlineGrounder::new(2, GroundingConfig::default()),
    ];
    let (mut rec, mut plain) = (rec, plain);
    let mut answered = 0;
    for i in 0..seq.len() {
        let t = seq.timestamps[i] - seq.timestamps[0];
        let b = rec
            .push(t, &seq.agent1[i], Some(&seq.agent2[i]))
            .unwrap()
            .clone();
        let p = plain
            .push(t, &seq.agent1[i], Some(&seq.agent2[i]))
            .unwrap()
            .clone();
        let a1 = grounders[0].push(t, &seq.agent1[i]).unwrap();
        let a2 = grounders[1].push(t, &seq.agent2[i]).unwrap();
        tracker.push(
            t,
            &a1,
            Some(&seq.agent1[i]),
            Some((&a2, Some(&seq.agent2[i]))),
        );
        let lp = tracker.ln_probabilities(d);
        // Pull Up and Shake Hands, renormalised over the two; "none" at
        // their mean probability.
        let z = (lp[1].exp() + lp[2].exp()).ln();
        let own = [lp[1] - z, lp[2] - z];
        for (k, v) in own.iter().enumerate() {
            assert!((b.tracks[k][3] - v).abs() < 1e-9, "frame {i} option {k}");
        }
        let none = ((own[0].exp() + own[1].exp()) / 2.0).ln();
        assert!((b.tracks[2][3] - none).abs() < 1e-9);
        assert!((descriptor_none(&own) - none).abs() < 1e-12);
        if own[0] != own[1] {
            answered += 1;
        }
        // Before it has seen as long a stretch as it was trained on, the
        // descriptor says nothing.
        if t < d.min_seconds {
            assert_eq!(b.tracks[0][3], b.tracks[1][3], "frame {i} at {t} s");
        }
        // The grammars' tracks are those of the recogniser without it.
        for (x, y) in b.tracks.iter().zip(&p.tracks) {
            assert_eq!(x[..3], y[..3]);
            assert_eq!(y[3], 0.0);
        }
        // With Shake Hands left out, "none" is at Pull Up's own level.
        let w = without_option(&b.tracks, 1);
        assert_eq!(w.len(), 2);
        assert!((w[1][3] - w[0][3]).abs() < 1e-12);
    }
    assert!(answered > seq.len() / 2, "{answered} of {}", seq.len());
    // Reset forgets what the descriptor saw.
    rec.reset();
    let b = rec
        .push(0.0, &seq.agent1[0], Some(&seq.agent2[0]))
        .unwrap()
        .clone();
    assert_eq!(b.tracks[0][3], b.tracks[1][3]);
    // A descriptor that does not know an interaction is refused.
    let other =
        InteractionRecognizer::new(vec![common::grammar(Category::WaveHands)], None, &cfg).unwrap();
    assert!(other.with_descriptor(d.clone()).is_err());
    // A descriptor whose models do not hold together (a file edited, say)
    // is refused with the model and the field named, not scored.
    let rec =
        || InteractionRecognizer::new(vec![common::grammar(Category::PullUp)], None, &cfg).unwrap();
    assert!(d.validate().is_ok());
    let mut short = d.clone();
    short.two.sd.pop();
    let e = rec().with_descriptor(short).unwrap_err().to_string();
    assert!(e.contains("two") && e.contains("sd"), "{e}");
    let mut row = d.clone();
    row.one.weights[1].push(0.0);
    let e = rec().with_descriptor(row).unwrap_err().to_string();
    assert!(e.contains("one") && e.contains("row 1"), "{e}");
    let mut nan = d.clone();
    nan.one.weights[0][3] = f64::NAN;
    assert!(rec().with_descriptor(nan).is_err());
    let mut classes = d.clone();
    classes.classes.pop();
    assert!(rec().with_descriptor(classes).is_err());
}

#[test]
fn the_descriptor_tells_the_training_interactions_apart_and_reads_back() {
    // On other recordings of the same scenario (indices 5-11), at the end:
    // each interaction most probable for its own.
    let d = descriptor();
    let mut right = 0;
    for (k, c) in [Category::HighFive, Category::PullUp, Category::ShakeHands]
        .into_iter()
        .enumerate()
    {
        for i in 5..12 {
            let s = recording(c, 1, i);
            let mut g = [
                OnlineGrounder::new(1, GroundingConfig::default()),
                OnlineGrounder::new(2, GroundingConfig::default()),
            ];
            let mut tr = DescriptorTracker::new();
            for f in 0..s.len() {
                let a1 = g[0].push(s.timestamps[f], &s.agent1[f]).unwrap();
                let a2 = g[1].push(s.timestamps[f], &s.agent2[f]).unwrap();
                tr.push(
                    s.timestamps[f],
                    &a1,
                    Some(&s.agent1[f]),
                    Some((&a2, Some(&s.agent2[f]))),
                );
            }
            let lp = tr.ln_probabilities(d);
            let best = (0..3).max_by(|a, b| lp[*a].total_cmp(&lp[*b])).unwrap();
            right += usize::from(best == k);
        }
    }
    eprintln!("{right} of 21");
    assert!(right >= 16, "{right} of 21");
    let text = serde_json::to_string(d).unwrap();
    let back: Descriptor = serde_json::from_str(&text).unwrap();
    assert_eq!(&back, d);
}
