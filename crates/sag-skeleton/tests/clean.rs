//! Gap filling and smoothing.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_skeleton::clean::{CleanConfig, LongGaps, clean};
use sag_skeleton::{Joint, Meta, Sequence, Skeleton, SkeletonError, Tracking};

fn line(n: usize) -> Sequence {
    let mut seq = Sequence {
        meta: Meta {
            name: "t".into(),
            category: "t".into(),
            source: "t".into(),
        },
        fps: 30.0,
        ..Sequence::default()
    };
    for f in 0..n {
        seq.timestamps.push(f as f64 / 30.0);
        let mut s = Skeleton::default();
        s.set(Joint::HandRight, DVec3::new(f as f64 * 0.01, 0.0, 1.0));
        seq.agent1.push(s);
        seq.agent2.push(s);
    }
    seq
}

#[test]
fn short_gaps_are_interpolated_and_marked_inferred() {
    let mut seq = line(30);
    for f in 10..15 {
        seq.agent1[f].clear(Joint::HandRight);
    }
    seq.agent1[0].clear(Joint::HandRight);
    let cfg = {
        let mut value = CleanConfig::default();
        value.sigma = 0.0;
        value
    };
    let report = clean(&mut seq, &cfg).unwrap();
    assert_eq!(report.filled, 6);
    for f in 10..15 {
        let j = seq.agent1[f].joint(Joint::HandRight);
        assert_eq!(j.tracking, Tracking::Inferred);
        assert!(
            (j.position.x - f as f64 * 0.01).abs() < 1e-12,
            "linear in time"
        );
    }
    // Held at the start.
    assert!((seq.agent1[0].joint(Joint::HandRight).position.x - 0.01).abs() < 1e-12);
    // Joints never provided stay missing.
    assert_eq!(seq.agent1[5].joint(Joint::Head).tracking, Tracking::Missing);
}

#[test]
fn long_gaps_are_masked_or_refused() {
    let mut seq = line(40);
    for f in 5..25 {
        seq.agent2[f].clear(Joint::HandRight);
    }
    let before = seq.clone();
    let err = clean(&mut seq, &{
        let mut value = CleanConfig::default();
        value.long_gaps = LongGaps::Error;
        value
    })
    .unwrap_err();
    assert!(
        matches!(
            err,
            SkeletonError::GapTooLong {
                agent: 2,
                start: 5,
                len: 20,
                ..
            }
        ),
        "{err}"
    );
    assert_eq!(seq, before, "nothing changed on error");
    let report = clean(&mut seq, &CleanConfig::default()).unwrap();
    assert_eq!(report.masked, 20);
    assert!((5..25).all(|f| seq.agent2[f].joint(Joint::HandRight).tracking == Tracking::Missing));
}

#[test]
fn smoothing_reduces_noise_and_keeps_lines() {
    let mut r = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut seq = line(200);
    let truth: Vec<f64> = seq
        .agent1
        .iter()
        .map(|s| s.joint(Joint::HandRight).position.y)
        .collect();
    for s in &mut seq.agent1 {
        s.joint_mut(Joint::HandRight).position.y += 0.02 * (r.random::<f64>() - 0.5);
    }
    let err = |s: &Sequence| {
        s.agent1
            .iter()
            .zip(&truth)
            .map(|(s, t)| (s.joint(Joint::HandRight).position.y - t).powi(2))
            .sum::<f64>()
    };
    let before = err(&seq);
    clean(&mut seq, &{
        let mut value = CleanConfig::default();
        value.sigma = 2.0;
        value
    })
    .unwrap();
    assert!(err(&seq) < 0.3 * before, "{} vs {before}", err(&seq));
    // A straight line (agent 2, noise-free) is unchanged away from the ends.
    for f in 10..190 {
        assert!((seq.agent2[f].joint(Joint::HandRight).position.x - f as f64 * 0.01).abs() < 1e-12);
    }
}

#[test]
fn a_broken_sequence_is_refused_not_indexed() {
    let mut seq = line(40);
    // Fewer timestamps than frames: the cleaner used to index past them.
    seq.timestamps.truncate(seq.len() / 2);
    let before = seq.clone();
    let e = clean(&mut seq, &CleanConfig::default()).unwrap_err();
    assert!(matches!(e, SkeletonError::Invalid { .. }), "{e}");
    assert_eq!(seq, before, "nothing changed on error");
    // A huge but finite sigma is bounded by the track, not allocated.
    let mut seq = line(40);
    clean(&mut seq, &{
        let mut value = CleanConfig::default();
        value.sigma = 1e300;
        value
    })
    .unwrap();
}
