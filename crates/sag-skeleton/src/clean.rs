//! Gap filling and temporal smoothing of joint tracks.
//!
//! Kinect drops joints for a few frames and jitters by a centimetre or two;
//! the paper notes that temporal smoothing helps. [`clean`] does two things
//! per agent and joint (and for the object track):
//!
//! 1. **Gap filling.** A run of missing frames (and, with
//!    [`CleanConfig::inferred_as_missing`], inferred frames) of at most
//!    [`CleanConfig::max_gap`] frames is filled: linearly in time between the
//!    frames that bound it, or by holding the nearest frame at either end of
//!    the sequence. Filled joints are marked `Inferred`. Longer runs are an
//!    error or stay missing (a mask), as [`CleanConfig::long_gaps`] says.
//!    Joints a source never provides are left alone.
//! 2. **Smoothing.** A centred Gaussian of standard deviation
//!    [`CleanConfig::sigma`] frames (truncated at 3 sigma, renormalised over
//!    the frames present), never across a masked gap.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::error::SkeletonError;
use crate::joint::{Joint, Tracking};
use crate::sequence::Sequence;

/// What to do with a gap longer than [`CleanConfig::max_gap`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum LongGaps {
    /// Fail with [`SkeletonError::GapTooLong`].
    Error,
    /// Leave the frames missing.
    Mask,
}

/// Parameters of [`clean`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct CleanConfig {
    /// Longest gap filled, in frames (default 10: a third of a second at 30 fps).
    pub max_gap: usize,
    /// Treat inferred joints as missing before filling (default false).
    pub inferred_as_missing: bool,
    /// Longer gaps (default: mask).
    pub long_gaps: LongGaps,
    /// Gaussian smoothing, standard deviation in frames; 0 turns it off (default 1).
    pub sigma: f64,
}

impl Default for CleanConfig {
    fn default() -> Self {
        CleanConfig {
            max_gap: 10,
            inferred_as_missing: false,
            long_gaps: LongGaps::Mask,
            sigma: 1.0,
        }
    }
}

/// What [`clean`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CleanReport {
    /// Joint-frames filled by interpolation or holding.
    pub filled: usize,
    /// Joint-frames left missing in gaps too long to fill.
    pub masked: usize,
}

/// Fills short gaps and smooths every track of `seq` in place. On error
/// `seq` is unchanged.
pub fn clean(seq: &mut Sequence, cfg: &CleanConfig) -> Result<CleanReport, SkeletonError> {
    seq.validate()?;
    if !(cfg.sigma >= 0.0) || !cfg.sigma.is_finite() {
        return Err(SkeletonError::Invalid {
            name: seq.meta.name.clone(),
            message: format!(
                "smoothing sigma {} must be finite and non-negative",
                cfg.sigma
            ),
        });
    }
    let mut out = seq.clone();
    let mut report = CleanReport::default();
    let times = out.timestamps.clone();
    for (a, frames) in [&mut out.agent1, &mut out.agent2].into_iter().enumerate() {
        for j in Joint::ALL {
            let mut track: Vec<Option<DVec3>> = frames
                .iter()
                .map(|s| {
                    let js = s.joint(j);
                    let usable = match js.tracking {
                        Tracking::Tracked => true,
                        Tracking::Inferred => !cfg.inferred_as_missing,
                        Tracking::Missing => false,
                    };
                    usable.then_some(js.position)
                })
                .collect();
            if track.iter().all(Option::is_none) {
                continue;
            }
            let (filled, gaps) = fill(&mut track, &times, cfg.max_gap);
            if let Some(&(start, len)) = gaps.first()
                && cfg.long_gaps == LongGaps::Error
            {
                return Err(SkeletonError::GapTooLong {
                    agent: a + 1,
                    joint: j.name(),
                    start,
                    len,
                    max: cfg.max_gap,
                });
            }
            report.filled += filled.len();
            report.masked += gaps.iter().map(|g| g.1).sum::<usize>();
            smooth(&mut track, cfg.sigma);
            for (f, s) in frames.iter_mut().enumerate() {
                let js = s.joint_mut(j);
                match track[f] {
                    Some(p) => {
                        js.position = p;
                        if filled.contains(&f) || js.tracking == Tracking::Missing {
                            js.tracking = Tracking::Inferred;
                        }
                    }
                    None => js.tracking = Tracking::Missing,
                }
            }
        }
    }
    if let Some(track) = &mut out.object
        && track.iter().any(Option::is_some)
    {
        let (filled, gaps) = fill(track, &times, cfg.max_gap);
        report.filled += filled.len();
        report.masked += gaps.iter().map(|g| g.1).sum::<usize>();
        smooth(track, cfg.sigma);
    }
    *seq = out;
    Ok(report)
}

/// Fills gaps of at most `max` frames; returns the frames filled and the
/// (start, length) of the gaps left.
fn fill(
    track: &mut [Option<DVec3>],
    times: &[f64],
    max: usize,
) -> (Vec<usize>, Vec<(usize, usize)>) {
    let n = track.len();
    let mut filled = Vec::new();
    let mut left = Vec::new();
    let mut f = 0;
    while f < n {
        if track[f].is_some() {
            f += 1;
            continue;
        }
        let start = f;
        while f < n && track[f].is_none() {
            f += 1;
        }
        let len = f - start;
        if len > max {
            left.push((start, len));
            continue;
        }
        let before = start.checked_sub(1).and_then(|i| track[i].map(|p| (i, p)));
        let after = (f < n).then(|| track[f].map(|p| (f, p))).flatten();
        for g in start..f {
            track[g] = match (before, after) {
                (Some((i0, p0)), Some((i1, p1))) => {
                    let span = times[i1] - times[i0];
                    let a = if span > 0.0 {
                        (times[g] - times[i0]) / span
                    } else {
                        (g - i0) as f64 / (i1 - i0) as f64
                    };
                    Some(p0.lerp(p1, a))
                }
                (Some((_, p)), None) | (None, Some((_, p))) => Some(p),
                (None, None) => None,
            };
            filled.push(g);
        }
    }
    (filled, left)
}

/// Gaussian smoothing over present frames, never across a gap.
fn smooth(track: &mut [Option<DVec3>], sigma: f64) {
    if sigma <= 0.0 {
        return;
    }
    // A kernel wider than the track adds nothing: every frame already sees
    // the whole track. Capping the radius keeps a huge sigma from
    // allocating without bound.
    let radius = ((3.0 * sigma).ceil().min(track.len() as f64)) as usize;
    let weights: Vec<f64> = (0..=radius)
        .map(|k| (-0.5 * (k as f64 / sigma).powi(2)).exp())
        .collect();
    let src: Vec<Option<DVec3>> = track.to_vec();
    let n = src.len();
    for f in 0..n {
        if src[f].is_none() {
            continue;
        }
        let mut acc = DVec3::ZERO;
        let mut wsum = 0.0;
        // Walk outwards until a gap stops the run.
        for dir in [-1i64, 1] {
            for (k, &w) in weights.iter().enumerate() {
                if dir == 1 && k == 0 {
                    continue;
                }
                let g = f as i64 + dir * k as i64;
                if g < 0 || g >= n as i64 {
                    break;
                }
                match src[g as usize] {
                    Some(p) => {
                        acc += w * p;
                        wsum += w;
                    }
                    None => break,
                }
            }
        }
        track[f] = Some(acc / wsum);
    }
}
