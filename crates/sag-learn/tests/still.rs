//! Still stretches joined into one atomic-action proposal
//! (`LearnConfig::merge_still`, `sag_learn::merge_still`).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use glam::DVec3;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use sag_learn::{LearnConfig, Silent, learn, merge_still};
use sag_skeleton::grounding::{AgentFrame, BaseFrame, FacingSource};
use sag_synth::{Category, SynthConfig, generate, protocol_split};

fn frame(hands: [DVec3; 2]) -> AgentFrame {
    AgentFrame {
        angles: [[0.0; 4]; 2],
        hands,
        base: BaseFrame {
            origin: DVec3::ZERO,
            yaw: 0.0,
        },
        facing: FacingSource::Shoulders,
    }
}

/// Hands on a random walk (steps of up to `step` per frame per axis, with
/// stretches of standing still), and a random cut of the frames into
/// consecutive intervals.
fn case() -> impl Strategy<Value = (Vec<AgentFrame>, Vec<std::ops::Range<usize>>)> {
    (
        prop::collection::vec(
            (0.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
            2..120,
        ),
        prop::collection::vec(1usize..15, 1..20),
        0.005f64..0.08,
    )
        .prop_map(|(moves, cuts, step)| {
            let mut h = [DVec3::new(0.3, -0.2, 1.0), DVec3::new(0.3, 0.2, 1.0)];
            let frames: Vec<AgentFrame> = moves
                .iter()
                .map(|&(still, x, y, z)| {
                    if still > 0.5 {
                        let d = DVec3::new(x, y, z) * step;
                        h[0] += d;
                        h[1] -= d * 0.5;
                    }
                    frame(h)
                })
                .collect();
            let mut ivs = Vec::new();
            let mut start = 0;
            for c in cuts {
                let end = (start + c).min(frames.len());
                if end > start {
                    ivs.push(start..end);
                    start = end;
                }
            }
            if start < frames.len() {
                ivs.push(start..frames.len());
            }
            (frames, ivs)
        })
}

fn still(frames: &[AgentFrame], r: std::ops::Range<usize>, radius: f64) -> bool {
    let first = frames[r.start];
    frames[r]
        .iter()
        .all(|f| (0..2).all(|l| (f.hands[l] - first.hands[l]).length() <= radius))
}

#[test]
fn joins_exactly_the_still_stretches() {
    // Against the definition: the output covers the same frames with a
    // subset of the input's cuts; an interval joined from several keeps
    // still; a moving input interval is never joined to the next; and no
    // cut is left where the interval before it is still and would stay
    // still with the next input interval added (greedy maximality). A
    // merge that never joins fails the last, one that joins a moving
    // interval the third, one that does not check the new frames the second.
    let radius = 0.2;
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: 400,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    );
    let joined = std::cell::Cell::new(0usize);
    runner
        .run(&case(), |(frames, ivs)| {
            let out = merge_still(ivs.clone(), &frames, radius);
            let starts: Vec<usize> = ivs.iter().map(|r| r.start).collect();
            prop_assert_eq!(out.first().map(|r| r.start), Some(0));
            prop_assert_eq!(out.last().map(|r| r.end), Some(frames.len()));
            for w in out.windows(2) {
                prop_assert_eq!(w[0].end, w[1].start);
                prop_assert!(starts.contains(&w[1].start));
            }
            for r in &out {
                let parts: Vec<&std::ops::Range<usize>> = ivs
                    .iter()
                    .filter(|p| p.start >= r.start && p.end <= r.end)
                    .collect();
                if parts.len() > 1 {
                    joined.set(joined.get() + 1);
                    prop_assert!(still(&frames, r.clone(), radius), "{r:?} moves");
                    prop_assert!(still(&frames, parts[0].clone(), radius));
                }
                // Greedy maximality: the input interval that follows.
                if let Some(next) = ivs.iter().find(|p| p.start == r.end) {
                    prop_assert!(
                        !still(&frames, r.start..next.end, radius),
                        "{r:?} and {next:?} keep still but were not joined"
                    );
                }
            }
            Ok(())
        })
        .unwrap();
    // The cases join often enough to mean something.
    assert!(joined.get() > 200, "only {} joins", joined.get());
}

#[test]
fn intervals_that_do_not_touch_or_reach_past_the_frames_are_not_joined() {
    let frames: Vec<AgentFrame> = (0..10).map(|_| frame([DVec3::ZERO; 2])).collect();
    assert_eq!(
        merge_still(vec![0..3, 4..6, 6..12], &frames, 0.2),
        vec![0..3, 4..6, 6..12]
    );
    assert_eq!(
        merge_still(vec![0..3, 3..6, 6..10], &frames, 0.2),
        vec![0..10]
    );
}

#[test]
fn the_robots_wait_in_wave_hands_is_one_atomic_action() {
    // In Wave Hands agent 2 waits while agent 1 waves first. With agent
    // 2's still stretches joined, the wait is one interval with one label:
    // the parse's first run of agent 2's actions lasts 4 s or more in the
    // median training recording, at learner seeds 2017 and 1 (measured:
    // medians 4.8 and 4.8 s, 0.8-7.1 s). Without it, the turning points
    // cut the wait into pieces that alternate between two labels
    // (measured: 0.3-1.3 s, medians 0.5 and 0.6 s).
    let (train, _) = protocol_split(Category::WaveHands);
    for seed in [2017, 1] {
        let seqs: Vec<_> = train
            .iter()
            .map(|&(c, s, i)| generate(c, s, i, seed, &SynthConfig::default()).unwrap())
            .collect();
        let first_runs = |merge: bool| -> Vec<f64> {
            let mut cfg = LearnConfig::default();
            cfg.seed = seed;
            cfg.restarts = 1;
            cfg.merge_still = [false, merge];
            let l = learn("wave-hands", &seqs, &cfg, &Silent).unwrap();
            l.parses
                .iter()
                .zip(&seqs)
                .map(|(p, s)| {
                    let first = p.s2[0];
                    let n = p.s2.iter().take_while(|&&l| l == first).count();
                    n as f64 / s.fps
                })
                .collect()
        };
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let joined = first_runs(true);
        let cut = first_runs(false);
        eprintln!("seed {seed}: first runs joined {joined:.1?} s, cut {cut:.1?} s");
        assert!(median(joined.clone()) >= 4.0, "seed {seed}: {joined:?} s");
        assert!(median(cut.clone()) <= 1.5, "seed {seed}: {cut:?} s");
    }
}
