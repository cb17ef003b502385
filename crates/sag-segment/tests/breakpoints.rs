//! Turning points of noisy piecewise-linear signals with known breakpoints.
//!
//! The generator: 2 to 8 channels, 1 to 8 breakpoints, segments of 15 to 50
//! frames. Every channel is piecewise linear with knots at the breakpoints
//! (some channels hold still over some segments, as joints do). At every
//! breakpoint one channel, the driver, genuinely turns: it reverses
//! direction, or starts moving from rest, by 0.3 to 0.7 of its range over
//! the next segment, so that its slope changes by at least 0.6 % of its
//! range per frame; the others change slope arbitrarily, possibly not at
//! all. Gaussian noise of standard deviation up to 1 % of each channel's
//! range is added.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_segment::{SegmentConfig, intervals, turning_points};

#[derive(Debug, Clone)]
struct Case {
    channels: Vec<Vec<f64>>,
    breaks: Vec<usize>,
}

fn runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha))
}

fn case() -> impl Strategy<Value = Case> {
    (2usize..=8, 1usize..=8, 0.0f64..=0.01, any::<u64>())
        .prop_map(|(nc, nb, noise, seed)| make(nc, nb, noise, seed))
}

fn make(nc: usize, nb: usize, noise: f64, seed: u64) -> Case {
    let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
    let lens: Vec<usize> = (0..=nb).map(|_| r.random_range(15..=50)).collect();
    let mut breaks = Vec::new();
    let mut acc = 0;
    for l in &lens[..nb] {
        acc += l;
        breaks.push(acc);
    }
    let total: usize = lens.iter().sum();
    let drivers: Vec<usize> = (0..nb).map(|_| r.random_range(0..nc)).collect();
    let mut channels = Vec::new();
    for c in 0..nc {
        // Knot values in [0, 1]; direction of the last segment (-1, 0, +1).
        let mut knots = vec![r.random::<f64>()];
        let mut dir = 0i32;
        for k in 0..=nb {
            let v = *knots.last().unwrap();
            let driver = k > 0 && drivers[k - 1] == c;
            let next = if driver {
                // Reverse, or start from rest towards the farther side.
                let new_dir = if dir != 0 {
                    -dir
                } else if v < 0.5 {
                    1
                } else {
                    -1
                };
                let room = if new_dir > 0 { 1.0 - v } else { v };
                let m = r.random_range(0.3..0.7f64).min(room.max(0.3));
                dir = new_dir;
                v + new_dir as f64 * m
            } else if r.random::<f64>() < 0.25 {
                dir = 0;
                v
            } else {
                let t = r.random::<f64>();
                dir = if t > v {
                    1
                } else if t < v {
                    -1
                } else {
                    0
                };
                t
            };
            knots.push(next);
        }
        // A channel that holds still throughout has no turning points to
        // find: make its last segment move.
        if knots.windows(2).all(|w| w[0] == w[1]) {
            let v = knots[nb];
            knots[nb + 1] = if v < 0.5 { v + 0.5 } else { v - 0.5 };
        }
        let mut x = Vec::with_capacity(total);
        let mut start = 0;
        for (k, &l) in lens.iter().enumerate() {
            for i in 0..l {
                let a = i as f64 / l as f64;
                x.push(knots[k] + a * (knots[k + 1] - knots[k]));
            }
            start += l;
        }
        debug_assert_eq!(start, total);
        let (lo, hi) = x
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        let range = (hi - lo).max(1e-9);
        for v in &mut x {
            let z: f64 = r.sample(StandardNormal);
            *v += noise * range * z;
        }
        channels.push(x);
    }
    Case { channels, breaks }
}

/// Matches detections to true breakpoints one-to-one within +-tol frames.
fn matches(truth: &[usize], found: &[usize], tol: usize) -> usize {
    let mut used = vec![false; found.len()];
    let mut hit = 0;
    for &b in truth {
        if let Some(j) = (0..found.len())
            .filter(|&j| !used[j] && found[j].abs_diff(b) <= tol)
            .min_by_key(|&j| found[j].abs_diff(b))
        {
            used[j] = true;
            hit += 1;
        }
    }
    hit
}

/// Detections over the first `cases` generated cases: (breakpoints, detections,
/// detections within +-2 frames of a distinct breakpoint).
fn score(cfg: &SegmentConfig, cases: usize) -> (usize, usize, usize) {
    let mut runner = runner(1);
    let strategy = case();
    let (mut truth, mut found, mut hits) = (0usize, 0usize, 0usize);
    for _ in 0..cases {
        let case = strategy.new_tree(&mut runner).unwrap().current();
        let refs: Vec<&[f64]> = case.channels.iter().map(|c| c.as_slice()).collect();
        let tp = turning_points(&refs, cfg).unwrap();
        truth += case.breaks.len();
        found += tp.len();
        hits += matches(&case.breaks, &tp, 2);
    }
    (truth, found, hits)
}

#[test]
fn breakpoints_are_found_within_two_frames() {
    let cases = 300;
    let (truth, found, hits) = score(&SegmentConfig::default(), cases);
    let recall = hits as f64 / truth as f64;
    let precision = hits as f64 / found as f64;
    eprintln!(
        "{cases} cases: {truth} breakpoints, {found} detections, {hits} within +-2 frames: recall {recall:.3}, precision {precision:.3}"
    );
    assert!(recall >= 0.9, "recall {recall:.3}");
    assert!(precision >= 0.8, "precision {precision:.3}");
}

fn arbitrary_channels() -> impl Strategy<Value = Vec<Vec<f64>>> {
    (1usize..6, 0usize..120).prop_flat_map(|(nc, len)| {
        proptest::collection::vec(
            prop_oneof![
                proptest::collection::vec(-1e3f64..1e3, len),
                (-5.0f64..5.0).prop_map(move |c| vec![c; len]),
                (any::<u64>(), 0.0f64..0.05).prop_map(move |(s, n)| make(1, 3, n, s).channels[0]
                    .iter()
                    .cycle()
                    .take(len)
                    .copied()
                    .collect()),
            ],
            nc,
        )
    })
}

proptest! {
    #![proptest_config(Config { cases: 1000, failure_persistence: None, rng_algorithm: RngAlgorithm::ChaCha, rng_seed: proptest::test_runner::RngSeed::Fixed(20170529), ..Config::default() })]

    #[test]
    fn intervals_partition_the_sequence(channels in arbitrary_channels()) {
        let cfg = SegmentConfig::default();
        let refs: Vec<&[f64]> = channels.iter().map(|c| c.as_slice()).collect();
        let len = channels[0].len();
        let iv = intervals(&refs, &cfg).unwrap();
        if len == 0 {
            prop_assert!(iv.is_empty());
        } else {
            prop_assert_eq!(iv[0].start, 0);
            prop_assert_eq!(iv.last().unwrap().end, len);
            for w in iv.windows(2) {
                prop_assert_eq!(w[0].end, w[1].start);
            }
            // Every interval is at least the minimum, unless the sequence is
            // too short to hold two.
            if iv.len() > 1 {
                prop_assert!(iv.iter().all(|r| r.len() >= cfg.min_interval));
            }
        }
    }

    #[test]
    fn invariant_to_affine_changes_of_any_channel(seed in any::<u64>(), nc in 2usize..=8, nb in 1usize..=8, noise in 0.0f64..0.01, which in 0usize..8, a in prop_oneof![-50.0f64..-0.02, 0.02f64..50.0], b in -100.0f64..100.0) {
        let case = make(nc, nb, noise, seed);
        let cfg = SegmentConfig::default();
        let refs: Vec<&[f64]> = case.channels.iter().map(|c| c.as_slice()).collect();
        let before = turning_points(&refs, &cfg).unwrap();
        let mut changed = case.channels.clone();
        let k = which % nc;
        for v in &mut changed[k] {
            *v = a * *v + b;
        }
        let refs: Vec<&[f64]> = changed.iter().map(|c| c.as_slice()).collect();
        prop_assert_eq!(before, turning_points(&refs, &cfg).unwrap());
    }
}

#[test]
fn bad_input_is_refused_not_panicked_on() {
    let cfg = SegmentConfig::default();
    let a = [0.0, 1.0, 2.0];
    let b = [0.0, 1.0];
    assert!(matches!(
        turning_points(&[&a, &b], &cfg),
        Err(sag_segment::SegmentError::UnequalLength {
            channel: 1,
            expected: 3,
            got: 2
        })
    ));
    let c = [0.0, f64::NAN, 2.0];
    assert!(matches!(
        intervals(&[&a, &c], &cfg),
        Err(sag_segment::SegmentError::NonFinite {
            channel: 1,
            frame: 1,
            ..
        })
    ));
    let bad = {
        let mut value = SegmentConfig::default();
        value.windows = vec![];
        value
    };
    assert!(turning_points(&[&a], &bad).is_err());
    // No channels, empty and very short sequences.
    assert_eq!(turning_points(&[], &cfg).unwrap(), Vec::<usize>::new());
    assert!(intervals(&[], &cfg).unwrap().is_empty());
    let empty: [f64; 0] = [];
    assert!(intervals(&[&empty], &cfg).unwrap().is_empty());
    assert_eq!(intervals(&[&[1.0]], &cfg).unwrap(), vec![0..1]);
    assert_eq!(intervals(&[&a], &cfg).unwrap(), vec![0..3]);
    // Constant channels contribute nothing; a constant sequence is one interval.
    let flat = [2.5; 40];
    assert_eq!(intervals(&[&flat, &flat], &cfg).unwrap(), vec![0..40]);
    // Extreme magnitudes do not panic.
    let huge: Vec<f64> = (0..60)
        .map(|i| if i % 7 == 0 { 1e308 } else { -1e308 })
        .collect();
    assert!(turning_points(&[&huge], &cfg).is_ok());
}

#[test]
fn a_single_clean_corner_is_found_exactly() {
    // Rest, then move: the corner at frame 30 of a noise-free ramp.
    let x: Vec<f64> = (0..80)
        .map(|t| if t < 30 { 0.0 } else { (t - 30) as f64 / 50.0 })
        .collect();
    let tp = turning_points(&[&x], &SegmentConfig::default()).unwrap();
    assert_eq!(tp, vec![30]);
}

#[test]
#[ignore = "diagnostic: prints recall and precision over a grid of prominence and radius"]
fn sweep() {
    for prom in [0.0, 0.1, 0.2, 0.3] {
        for nms in [3, 5, 7] {
            let cfg = {
                let mut value = SegmentConfig::default();
                value.min_prominence = prom;
                value.nms_radius = nms;
                value
            };
            let (truth, found, hits) = score(&cfg, 300);
            eprintln!(
                "prom {prom} nms {nms}: recall {:.3} precision {:.3}",
                hits as f64 / truth as f64,
                hits as f64 / found as f64
            );
        }
    }
}

/// Non-maximum suppression: no two turning points closer than the
/// suppression spacing, on the generated piecewise-linear cases; and two
/// corners closer than the radius give one turning point, not two.
#[test]
fn suppression_keeps_one_turning_point_per_neighbourhood() {
    let cfg = SegmentConfig::default();
    let spacing = (cfg.nms_radius + 1).max(cfg.min_interval);
    let mut runner = runner(200);
    runner
        .run(&case(), |c| {
            let refs: Vec<&[f64]> = c.channels.iter().map(Vec::as_slice).collect();
            let tp = turning_points(&refs, &cfg).unwrap();
            for w in tp.windows(2) {
                prop_assert!(w[1] - w[0] >= spacing, "{tp:?} closer than {spacing}");
            }
            Ok(())
        })
        .unwrap();
    // Rest, a short steeper stretch of 3 frames, then a steady slope: two
    // corners 3 frames apart are one event at this scale.
    let x: Vec<f64> = (0..80)
        .map(|t| match t {
            0..30 => 0.0,
            30..33 => (t - 30) as f64 * 0.03,
            _ => 0.09 + (t - 33) as f64 * 0.02,
        })
        .collect();
    let tp = turning_points(&[&x], &cfg).unwrap();
    assert_eq!(tp.len(), 1, "{tp:?}");
    assert!(tp[0].abs_diff(31) <= 2, "{tp:?}");
}

#[test]
fn points_cut_the_sequence_into_non_empty_intervals() {
    use sag_segment::intervals_from_points;
    // A point at the start, a repeated one and one past the end cut
    // nothing; the rest cut where they are.
    assert_eq!(
        intervals_from_points(&[0, 5, 5, 9, 12], 10),
        vec![0..5, 5..9, 9..10]
    );
    assert_eq!(intervals_from_points(&[], 4), vec![0..4]);
    assert!(intervals_from_points(&[1, 2], 0).is_empty());
}
