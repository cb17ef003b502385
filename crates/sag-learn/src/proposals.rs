//! Interval proposals (Sec. VI-A): turning points of the joint angles for
//! atomic actions; of facing, base distance and hand distances for joint
//! sub-tasks, with cuts at contact onset and release; still stretches
//! joined when asked.

use sag_segment::SegmentConfig;
use sag_skeleton::grounding::Grounding;
use sag_skeleton::{Agent, Sequence};

use crate::{LearnConfig, LearnError};

/// The interval proposals of one sequence, as [`learn`](crate::learn) makes them: for
/// `Some(agent)` the atomic-action intervals of that agent (turning points
/// of its eight arm angles), for `None` the joint sub-task intervals
/// (turning points of the relation channels). `g` is the sequence's
/// grounding after cleaning.
pub fn interval_proposals(
    seq: &Sequence,
    g: &Grounding,
    agent: Option<Agent>,
    cfg: &LearnConfig,
) -> Result<Vec<std::ops::Range<usize>>, LearnError> {
    match agent {
        Some(a) => action_proposals(seq, g, a, cfg),
        None => subtask_proposals(seq, g, cfg),
    }
}

/// Atomic-action proposals of agent `a`: turning points of its eight arm
/// angles, with consecutive proposals over which the agent keeps still
/// joined into one when [`LearnConfig::merge_still`] says so.
pub(crate) fn action_proposals(
    seq: &Sequence,
    g: &Grounding,
    a: Agent,
    cfg: &LearnConfig,
) -> Result<Vec<std::ops::Range<usize>>, LearnError> {
    let ivs = proposals(
        seq,
        &action_channels(g, a),
        &cfg.action_segments,
        cfg.action_seconds,
    )?;
    let (frames, merge) = match a {
        Agent::One => (&g.agent1, cfg.merge_still[0]),
        Agent::Two => (&g.agent2, cfg.merge_still[1]),
    };
    if !merge {
        return Ok(ivs);
    }
    Ok(merge_still(ivs, frames, cfg.static_hand_movement))
}

/// Joins consecutive intervals while neither hand of the joined interval
/// leaves the ball of radius `radius` around where it was at the joined
/// interval's first frame (positions in the agent's own base frame, so
/// walking with the arms still is keeping still). Greedy from the first
/// interval on; intervals that do not touch (`end != start`), or that reach
/// past `frames`, are never joined. Linear in the frames.
pub fn merge_still(
    ivs: Vec<std::ops::Range<usize>>,
    frames: &[sag_skeleton::grounding::AgentFrame],
    radius: f64,
) -> Vec<std::ops::Range<usize>> {
    // Whether every frame of `range` is within `radius` of frame `from`.
    let within = |from: usize, range: std::ops::Range<usize>| {
        let (Some(first), Some(fs)) = (frames.get(from), frames.get(range)) else {
            return false;
        };
        fs.iter()
            .all(|f| (0..2).all(|l| (f.hands[l] - first.hands[l]).length() <= radius))
    };
    // The intervals so far, and whether the last one is still.
    let mut out: Vec<std::ops::Range<usize>> = Vec::with_capacity(ivs.len());
    let mut still = false;
    for iv in ivs {
        match out.last_mut() {
            Some(cur) if still && cur.end == iv.start && within(cur.start, iv.clone()) => {
                cur.end = iv.end;
            }
            _ => {
                still = within(iv.start, iv.clone());
                out.push(iv);
            }
        }
    }
    out
}

/// Joint sub-task proposals: turning points of the relation channels, and,
/// for every run of frames where a hand pair (or a hand and the object) is
/// within the near distance of the relation attributes, the frames where the
/// distance passes half way between the near distance and the run's
/// closest approach, going in and coming out (contact onset and release).
pub(crate) fn subtask_proposals(
    seq: &Sequence,
    g: &Grounding,
    cfg: &LearnConfig,
) -> Result<Vec<std::ops::Range<usize>>, LearnError> {
    let base = proposals(
        seq,
        &relation_channels(g),
        &cfg.subtask_segments,
        cfg.subtask_seconds,
    )?;
    let n = g.len();
    // Each contact onset and release, with the length of its near run.
    let mut cuts: Vec<(usize, usize)> = Vec::new();
    for ch in distance_channels(g) {
        let near: Vec<bool> = ch.iter().map(|d| *d < cfg.near_distance).collect();
        let mut t = 0;
        while t < near.len() {
            if near[t] {
                let start = t;
                while t < near.len() && near[t] {
                    t += 1;
                }
                let len = t - start;
                // Contact begins where the distance has fallen half way from
                // the near distance to the run's closest approach, and ends
                // where it has risen back there: the reach then ends near
                // the contact (its final distance well inside the near
                // distance), and a touch with no plateau stays with its reach.
                let run = &ch[start..t];
                let low = run.iter().copied().fold(f64::INFINITY, f64::min);
                let level = 0.5 * (low + cfg.near_distance);
                let first = run.iter().position(|d| *d <= level).unwrap_or(0);
                let last = run
                    .iter()
                    .rposition(|d| *d <= level)
                    .unwrap_or(run.len().saturating_sub(1));
                let (onset, release) = (start + first, start + last + 1);
                if onset > 0 {
                    cuts.push((onset, len));
                }
                if release < near.len() {
                    cuts.push((release, len));
                }
            } else {
                t += 1;
            }
        }
    }
    if cuts.is_empty() {
        return Ok(base);
    }
    let min = ((cfg.action_seconds.0 * seq.fps).round() as usize).max(1);
    // The crossings of the longest near runs first; keep those at least
    // `min` from every crossing kept before and from the ends, then the
    // turning points not too near any crossing.
    cuts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let mut kept: Vec<usize> = Vec::new();
    for (c, _) in cuts {
        if c >= min && c + min <= n && kept.iter().all(|&k| k.abs_diff(c) >= min) {
            kept.push(c);
        }
    }
    for r in base.iter().skip(1) {
        if kept.iter().all(|&k| r.start.abs_diff(k) >= min) {
            kept.push(r.start);
        }
    }
    kept.sort_unstable();
    Ok(sag_segment::intervals_from_points(&kept, n))
}

/// The four hand-hand distances `|d_ll'|` over the sequence.
fn hand_distances(g: &Grounding) -> impl Iterator<Item = Vec<f64>> + '_ {
    (0..4).map(|k| {
        g.relations
            .iter()
            .map(|r| r.d[k / 2][k % 2].length())
            .collect()
    })
}

/// The hand-hand distances and agent 2's hand-object distances (infinite
/// where the object is not seen).
fn distance_channels(g: &Grounding) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = hand_distances(g).collect();
    if g.relations.iter().any(|r| r.object.is_some()) {
        for lp in 0..2 {
            out.push(
                g.relations
                    .iter()
                    .map(|r| r.object.map_or(f64::INFINITY, |v| v[1][lp].length()))
                    .collect(),
            );
        }
    }
    out
}

fn unwrap_angles(x: &mut [f64]) {
    for t in 1..x.len() {
        x[t] = x[t - 1] + sag_dist::angle_diff(x[t], x[t - 1]);
    }
}

/// Interval proposals over the whole sequence from the given channels, with
/// the minimum interval and suppression radius raised to `seconds`
/// at the sequence's frame rate.
fn proposals(
    seq: &Sequence,
    channels: &[Vec<f64>],
    seg: &SegmentConfig,
    seconds: (f64, f64),
) -> Result<Vec<std::ops::Range<usize>>, LearnError> {
    let frames = |s: f64| (s * seq.fps).round().max(0.0) as usize;
    let seg = {
        let mut value = seg.clone();
        value.min_interval = seg.min_interval.max(frames(seconds.0));
        value.nms_radius = seg.nms_radius.max(frames(seconds.1));
        value
    };
    let refs: Vec<&[f64]> = channels.iter().map(Vec::as_slice).collect();
    sag_segment::intervals(&refs, &seg).map_err(|source| LearnError::Segment {
        name: seq.meta.name.clone(),
        source,
    })
}

fn action_channels(g: &Grounding, a: Agent) -> Vec<Vec<f64>> {
    let frames = if a == Agent::One {
        &g.agent1
    } else {
        &g.agent2
    };
    let mut out = Vec::with_capacity(8);
    for l in 0..2 {
        for k in 0..4 {
            let mut x: Vec<f64> = frames.iter().map(|f| f.angles[l][k]).collect();
            unwrap_angles(&mut x);
            out.push(x);
        }
    }
    out
}

/// The channels whose turning points propose joint sub-task intervals: the
/// relative facing `o` (unwrapped), the base distance `|x|`, the four hand
/// distances `|d_ll'|` and, with an object, agent 2's hand-object distances.
/// The paper segments "the normalized sequences of O, X and D"; distances
/// turn where the relation turns, whereas the vector components also turn
/// whenever either body moves or turns.
fn relation_channels(g: &Grounding) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    let mut o: Vec<f64> = g.relations.iter().map(|r| r.o).collect();
    unwrap_angles(&mut o);
    out.push(o);
    out.push(g.relations.iter().map(|r| r.x.length()).collect());
    out.extend(hand_distances(g));
    if g.relations.iter().any(|r| r.object.is_some()) {
        for lp in 0..2 {
            let mut last = 0.0;
            out.push(
                g.relations
                    .iter()
                    .map(|r| {
                        if let Some(v) = r.object {
                            last = v[1][lp].length();
                        }
                        last
                    })
                    .collect(),
            );
        }
    }
    out
}
