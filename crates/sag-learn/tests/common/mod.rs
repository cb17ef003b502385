//! Helpers the learner's test files share.
#![allow(dead_code, unreachable_pub)]

use sag_aog::{Grammar, Relation, Target};
use sag_skeleton::Sequence;

/// The shipped SBU recordings of one category.
pub fn sbu(cat: &str) -> Vec<Sequence> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/sbu");
    sag_skeleton::datasets::sbu::read(&root)
        .unwrap()
        .into_iter()
        .filter(|s| s.meta.category == cat)
        .collect()
}

/// Whether a joint sub-task of `g` bundles one of `rel` between agent 2's
/// hand `hand` and `target`.
pub fn has(g: &Grammar, hand: usize, target: Target, rel: &[Relation]) -> bool {
    g.subtasks.iter().any(|m| {
        m.relations
            .iter()
            .any(|r| r.hand == hand && r.target == target && rel.contains(&r.relation))
    })
}

/// Every `down`-th frame, then `up - 1` linear midpoints between frames.
pub fn resample(s: &Sequence, down: usize, up: usize) -> Sequence {
    let mut out = s.clone();
    let keep: Vec<usize> = (0..s.len()).step_by(down).collect();
    out.timestamps = keep.iter().map(|&i| s.timestamps[i]).collect();
    out.agent1 = keep.iter().map(|&i| s.agent1[i]).collect();
    out.agent2 = keep.iter().map(|&i| s.agent2[i]).collect();
    out.fps = s.fps / down as f64;
    out.object = None;
    out.labels = None;
    if up > 1 {
        let (t, a1, a2) = (
            out.timestamps.clone(),
            out.agent1.clone(),
            out.agent2.clone(),
        );
        out.timestamps.clear();
        out.agent1.clear();
        out.agent2.clear();
        for i in 0..t.len() {
            for k in 0..up {
                if i + 1 == t.len() && k > 0 {
                    break;
                }
                let j = (i + 1).min(t.len() - 1);
                let w = k as f64 / up as f64;
                out.timestamps.push(t[i] + w * (t[j] - t[i]));
                let mix = |a: &sag_skeleton::Skeleton, b: &sag_skeleton::Skeleton| {
                    let mut m = *a;
                    for (x, y) in m.joints.iter_mut().zip(&b.joints) {
                        x.position = x.position.lerp(y.position, w);
                    }
                    m
                };
                out.agent1.push(mix(&a1[i], &a1[j]));
                out.agent2.push(mix(&a2[i], &a2[j]));
            }
        }
        out.fps *= up as f64;
    }
    out
}
