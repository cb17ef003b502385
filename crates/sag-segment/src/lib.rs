//! # sag-segment: turning points and interval proposals (Sec. VI-A)
//!
//! Proposes the time intervals that the Gibbs sampler of `sag-learn` labels
//! with atomic actions (from the joint angles of one agent) or joint sub-tasks
//! (from the relations `O`, `X`, `D`). Inside an atomic action the motion is
//! consistent, so the frame-to-frame changes of every channel stay alike; at a
//! turning point they change. The paper measures this with the entropy
//! `E(t, w)` of the histogram of consecutive differences in the window
//! `[t - w, t + w]`, for `w = 2, 5, 10, 15`, keeps the locations above a
//! threshold and thins them by non-maximum suppression.
//!
//! The paper leaves open how the histogram is binned, the threshold, the
//! suppression radius and how channels combine. The choices, all fields of
//! [`SegmentConfig`] with the defaults below, and why:
//!
//! 1. **Normalisation.** Each channel is mapped to `[0, 1]` by its minimum and
//!    maximum over the sequence (as the paper says). A channel whose range is
//!    at most [`SegmentConfig::constant_range`] times its largest magnitude is
//!    numerically constant and contributes nothing. Both rules are invariant
//!    to scaling a channel (including a sign flip), so the result is invariant
//!    to an affine change of any channel that is not within a few orders of
//!    magnitude of that constancy threshold before and after the change.
//! 2. **Differences at the window's scale.** For window `w` the differences
//!    are taken on the channel smoothed by a centred moving average of radius
//!    `ceil(w * smoothing)` (default `smoothing = 1/3`, so radii 1, 2, 4, 5).
//!    Kinect joints jitter by 1-3 % of a channel's range from frame to frame,
//!    about as much as the change of slope at a real turning point, so raw
//!    consecutive differences are mostly noise. Smoothing at the window's own
//!    scale keeps small windows sharp (precise location when the signal is
//!    clean) and lets large windows see through the noise. A symmetric kernel
//!    keeps a corner where it is.
//! 3. **Binning.** Bins of width `h` centred on the median difference of the
//!    window: bin `round((d - median) / h)`. Centring on the median removes the
//!    arbitrary bin edges that would otherwise make a steady slope straddle
//!    two bins (entropy `ln 2` with no turning point at all). The width is
//!    `h = max(noise_bins * sigma_d, min_bin_width)`, where `sigma_d` is the
//!    standard deviation of a smoothed difference implied by the channel's
//!    noise level, estimated robustly from the median absolute second
//!    difference. With the default `noise_bins = 6`, steady motion stays in one
//!    bin (99.7 % of differences within +-3 sigma) and a slope change of more
//!    than about 3 sigma_d moves the differences on one side into another
//!    bin; `min_bin_width = 0.004` (per frame, in normalised units) keeps
//!    noise-free data from splitting smooth curvature into many bins.
//! 4. **Scores.** `E(t, w)` in nats; a channel's score at `t` is the mean of
//!    `E(t, w)` over the windows; the sequence's score is the maximum over
//!    channels (a turning point of one joint is a turning point of the
//!    action, and the maximum does not dilute it as a mean over many still
//!    channels would).
//! 5. **Threshold, prominence and suppression.** Candidates are local maxima
//!    of the score at least [`SegmentConfig::threshold`] (default 0.3 nats: a
//!    window split 10 % / 90 % between two bins has entropy 0.33) and with a
//!    topographic prominence of at least [`SegmentConfig::min_prominence`]
//!    (default 0.2 nats). The wide windows stay high for up to `w` frames on
//!    either side of a turning point, and noise raises small bumps on those
//!    shoulders; prominence removes them where a plain radius cannot without
//!    also merging true turning points 15 frames apart. On the generated
//!    piecewise-linear test signals (`tests/breakpoints.rs`, 300 cases,
//!    matches within +-2 frames) recall is 0.999 throughout, and precision
//!    is 0.62 with no prominence rule, 0.88 at 0.1, 0.987 at 0.2 and 0.996 at
//!    0.3. The default keeps some margin below 0.3 for the gentler turns of
//!    real motion. Greedy
//!    non-maximum suppression then keeps the highest and removes everything
//!    within [`SegmentConfig::nms_radius`] frames (default 5); a kept peak
//!    that is a plateau is moved to the plateau's centre.
//! 6. **Minimum interval.** No turning point closer than
//!    [`SegmentConfig::min_interval`] frames (default 4) to another or to
//!    either end, so every proposed interval has at least that many frames
//!    (a sequence shorter than two minimum intervals is one interval).
//!
//! Windows are clipped at the ends of the sequence; a window holding fewer
//! than two differences has entropy 0. Sequences of any length are accepted.
//!
//! Depends on: `serde` (the config is part of learning configs saved to
//! files), `thiserror`. Must never depend on: other `sag-*` crates, robot
//! kinematics, solvers or hardware.

use std::ops::Range;

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Why a segmentation was refused.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SegmentError {
    /// The channels do not all have the same number of frames.
    #[error("channel {channel} has {got} frames, channel 0 has {expected}")]
    UnequalLength {
        /// Index of the offending channel.
        channel: usize,
        /// Frames in channel 0.
        expected: usize,
        /// Frames in this channel.
        got: usize,
    },
    /// A sample is NaN or infinite.
    #[error("channel {channel}, frame {frame}: value {value} is not finite")]
    NonFinite {
        /// Channel index.
        channel: usize,
        /// Frame index.
        frame: usize,
        /// The value.
        value: f64,
    },
    /// A configuration field is out of range.
    #[error("invalid segmentation config: {field} {reason}")]
    InvalidConfig {
        /// The field.
        field: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
}

/// The knobs of turning-point detection; see the crate documentation for
/// why each default is what it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct SegmentConfig {
    /// Half-widths `w` of the entropy windows `[t - w, t + w]`, in frames.
    pub windows: Vec<usize>,
    /// Moving-average radius for window `w` is `ceil(w * smoothing)`.
    pub smoothing: f64,
    /// Bin width in standard deviations of a smoothed difference.
    pub noise_bins: f64,
    /// Smallest bin width, in normalised units per frame.
    pub min_bin_width: f64,
    /// Smallest score of a turning point, in nats.
    pub threshold: f64,
    /// Smallest prominence of a turning point, in nats: how far the score
    /// must fall, on the way to any higher peak, before rising again.
    pub min_prominence: f64,
    /// Non-maximum suppression radius, in frames.
    pub nms_radius: usize,
    /// Smallest interval length, in frames.
    pub min_interval: usize,
    /// A channel whose range (max - min) is at most this fraction of its
    /// largest absolute value is constant (relative, so that scaling a channel
    /// does not change the verdict).
    pub constant_range: f64,
}

impl Default for SegmentConfig {
    fn default() -> Self {
        SegmentConfig {
            windows: vec![2, 5, 10, 15],
            smoothing: 1.0 / 3.0,
            noise_bins: 6.0,
            min_bin_width: 0.004,
            threshold: 0.3,
            min_prominence: 0.2,
            nms_radius: 5,
            min_interval: 4,
            constant_range: 1e-9,
        }
    }
}

impl SegmentConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), SegmentError> {
        let bad = |field, reason| Err(SegmentError::InvalidConfig { field, reason });
        if self.windows.is_empty() {
            return bad("windows", "must not be empty");
        }
        if self.windows.contains(&0) {
            return bad("windows", "must all be at least 1");
        }
        if !(self.smoothing >= 0.0) || !self.smoothing.is_finite() {
            return bad("smoothing", "must be finite and non-negative");
        }
        if !(self.noise_bins > 0.0) || !self.noise_bins.is_finite() {
            return bad("noise_bins", "must be finite and positive");
        }
        if !(self.min_bin_width > 0.0) || !self.min_bin_width.is_finite() {
            return bad("min_bin_width", "must be finite and positive");
        }
        if !self.threshold.is_finite() {
            return bad("threshold", "must be finite");
        }
        if !(self.min_prominence >= 0.0) || !self.min_prominence.is_finite() {
            return bad("min_prominence", "must be finite and non-negative");
        }
        if self.min_interval == 0 {
            return bad("min_interval", "must be at least 1");
        }
        if !(self.constant_range >= 0.0) || !self.constant_range.is_finite() {
            return bad("constant_range", "must be finite and non-negative");
        }
        Ok(())
    }
}

/// Checks the channels and returns their common length.
fn check_channels(channels: &[&[f64]]) -> Result<usize, SegmentError> {
    let Some(first) = channels.first() else {
        return Ok(0);
    };
    let len = first.len();
    for (c, ch) in channels.iter().enumerate() {
        if ch.len() != len {
            return Err(SegmentError::UnequalLength {
                channel: c,
                expected: len,
                got: ch.len(),
            });
        }
        if let Some(frame) = ch.iter().position(|x| !x.is_finite()) {
            return Err(SegmentError::NonFinite {
                channel: c,
                frame,
                value: ch[frame],
            });
        }
    }
    Ok(len)
}

/// The turning-point score of every frame: for each channel the mean over
/// windows of the entropy `E(t, w)` (nats), then the maximum over channels.
/// All zeros for constant channels; empty for no channels.
pub fn entropy_profile(channels: &[&[f64]], cfg: &SegmentConfig) -> Result<Vec<f64>, SegmentError> {
    cfg.validate()?;
    let len = check_channels(channels)?;
    let mut score = vec![0.0_f64; len];
    let mut scratch = Scratch::default();
    for ch in channels {
        let Some(norm) = normalise(ch, cfg.constant_range) else {
            continue;
        };
        let sigma_e = noise_sd(&norm);
        let mut channel_score = vec![0.0_f64; len];
        for &w in &cfg.windows {
            let radius = (w as f64 * cfg.smoothing).ceil() as usize;
            let diffs = smoothed_differences(&norm, radius, &mut scratch.smooth);
            // Interior noise of a difference of a (2r+1)-point moving average.
            let sigma_d = std::f64::consts::SQRT_2 * sigma_e / (2 * radius + 1) as f64;
            let h = (cfg.noise_bins * sigma_d).max(cfg.min_bin_width);
            add_window_entropies(&diffs, w, h, &mut channel_score, &mut scratch.window);
        }
        let nw = cfg.windows.len() as f64;
        for (s, c) in score.iter_mut().zip(&channel_score) {
            *s = (*s).max(c / nw);
        }
    }
    Ok(score)
}

/// Turning points: frames where a new interval starts, strictly increasing,
/// each at least `min_interval` from its neighbours and from both ends.
/// The channels must all have the same length and finite values; no
/// channels, or constant ones, give no turning points.
pub fn turning_points(
    channels: &[&[f64]],
    cfg: &SegmentConfig,
) -> Result<Vec<usize>, SegmentError> {
    let score = entropy_profile(channels, cfg)?;
    Ok(pick_peaks(&score, cfg))
}

/// The intervals between turning points: `[0, t1), [t1, t2), ..., [tk, T)`,
/// which partition `[0, T)` exactly. Empty for no channels or `T = 0`.
pub fn intervals(
    channels: &[&[f64]],
    cfg: &SegmentConfig,
) -> Result<Vec<Range<usize>>, SegmentError> {
    let len = check_channels(channels)?;
    let points = turning_points(channels, cfg)?;
    Ok(intervals_from_points(&points, len))
}

/// Turns sorted turning points into the intervals they delimit in `[0, len)`.
/// Points outside `(0, len)` and repeated points are ignored.
pub fn intervals_from_points(points: &[usize], len: usize) -> Vec<Range<usize>> {
    if len == 0 {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(points.len() + 1);
    let mut start = 0;
    for &p in points {
        if p > start && p < len {
            out.push(start..p);
            start = p;
        }
    }
    out.push(start..len);
    out
}

#[derive(Default)]
struct Scratch {
    smooth: Vec<f64>,
    window: Vec<f64>,
}

/// `(x - min) / (max - min)`, or `None` for a constant channel.
fn normalise(x: &[f64], constant_range: f64) -> Option<Vec<f64>> {
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let range = hi - lo;
    if !(range > constant_range) {
        return None;
    }
    Some(x.iter().map(|v| (v - lo) / range).collect())
}

/// Robust noise standard deviation of a channel: for white noise `e`, the
/// second difference has variance `6 sigma^2`; its median absolute value is
/// `0.6745 sqrt(6) sigma`. Steady slopes contribute nothing to second
/// differences and corners are outvoted by the median.
fn noise_sd(y: &[f64]) -> f64 {
    if y.len() < 3 {
        return 0.0;
    }
    let mut second: Vec<f64> = y
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
        .collect();
    median(&mut second) / (0.674_489_750_196_081_7 * 6f64.sqrt())
}

/// Differences `d[t] = s[t] - s[t - 1]` (for `t >= 1`; `d[0] = 0`) of the
/// centred moving average `s` of radius `radius`, shrunk symmetrically at
/// the ends so that it stays centred.
fn smoothed_differences(y: &[f64], radius: usize, buf: &mut Vec<f64>) -> Vec<f64> {
    let n = y.len();
    buf.clear();
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    for &v in y {
        let last = prefix[prefix.len() - 1];
        prefix.push(last + v);
    }
    for t in 0..n {
        let r = radius.min(t).min(n - 1 - t);
        let sum = prefix[t + r + 1] - prefix[t - r];
        buf.push(sum / (2 * r + 1) as f64);
    }
    let mut d = vec![0.0; n];
    for t in 1..n {
        d[t] = buf[t] - buf[t - 1];
    }
    d
}

/// The median; for an even count the mean of the two middle values, so that
/// negating the data negates the median exactly (sign-flip invariance).
fn median(v: &mut [f64]) -> f64 {
    let n = v.len();
    let mid = n / 2;
    let (lower, upper, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    let upper = *upper;
    if n % 2 == 1 {
        return upper;
    }
    let below = lower.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    0.5 * (below + upper)
}

/// Adds to `out[t]` the entropy (nats) of the histogram of the differences
/// `d[t']`, `t' in (t - w, t + w]`, clipped to `[1, T)`: exactly the
/// differences inside the sub-sequence `x[t - w ..= t + w]`. Bins of width
/// `h` are centred on the window's median.
///
/// The window only moves forwards, so its values are kept sorted as it
/// slides (one insertion and one removal per frame); the median is then
/// the middle, and the bins, a monotone function of the values, come out
/// in order, so their counts are runs.
fn add_window_entropies(d: &[f64], w: usize, h: f64, out: &mut [f64], sorted: &mut Vec<f64>) {
    let n = d.len();
    sorted.clear();
    // The window held is d[held_lo..held_hi].
    let (mut held_lo, mut held_hi) = (1usize, 1usize);
    for (t, o) in out.iter_mut().enumerate().take(n) {
        let lo = (t + 1).saturating_sub(w).max(1);
        let hi = (t + w).min(n.saturating_sub(1));
        if hi < lo + 1 {
            continue;
        }
        while held_hi <= hi {
            let x = d[held_hi];
            let at = sorted.partition_point(|y| y.total_cmp(&x).is_lt());
            sorted.insert(at, x);
            held_hi += 1;
        }
        while held_lo < lo {
            let x = d[held_lo];
            if let Ok(at) = sorted.binary_search_by(|y| y.total_cmp(&x)) {
                sorted.remove(at);
            }
            held_lo += 1;
        }
        *o += sorted_entropy(sorted, h);
    }
}

/// `r ln r`, from a table for the counts a window holds.
fn r_ln_r(r: usize) -> f64 {
    const TABLE: usize = 64;
    static T: std::sync::OnceLock<[f64; TABLE]> = std::sync::OnceLock::new();
    let t = T.get_or_init(|| std::array::from_fn(|i| i as f64 * (i as f64).ln().max(0.0)));
    match t.get(r) {
        Some(v) => *v,
        None => r as f64 * (r as f64).ln(),
    }
}

/// The entropy of the histogram of sorted values in bins of width `h`
/// centred on their median.
fn sorted_entropy(v: &[f64], h: f64) -> f64 {
    let n = v.len();
    let mid = n / 2;
    let median = if n % 2 == 1 {
        v[mid]
    } else {
        0.5 * (v[mid - 1] + v[mid])
    };
    let bin = |x: f64| ((x - median) / h).round() as i64;
    // -sum (r/n) ln(r/n) = ln n - sum r ln r / n over the runs r of equal bins.
    let mut sum_r_ln_r = 0.0;
    let mut run = 1usize;
    let mut last = bin(v[0]);
    for &x in &v[1..] {
        let b = bin(x);
        if b == last {
            run += 1;
        } else {
            sum_r_ln_r += r_ln_r(run);
            run = 1;
            last = b;
        }
    }
    sum_r_ln_r += r_ln_r(run);
    let entropy = (n as f64).ln() - sum_r_ln_r / n as f64;
    entropy.max(0.0)
}

/// Scores are compared in units of `1e-9` nats.
const SCORE_QUANTUM: f64 = 1e-9;

/// Threshold, non-maximum suppression, plateau centring and the
/// minimum-interval rule.
///
/// Scores are compared after rounding to [`SCORE_QUANTUM`], so that values
/// equal in exact arithmetic (a symmetric corner scores the same on both
/// sides) stay equal whatever rounding an affine change of a channel brings.
fn pick_peaks(score: &[f64], cfg: &SegmentConfig) -> Vec<usize> {
    let n = score.len();
    let m = cfg.min_interval;
    if n < 2 * m {
        return Vec::new();
    }
    let q: Vec<i64> = score
        .iter()
        .map(|s| (s / SCORE_QUANTUM).round() as i64)
        .collect();
    let threshold = (cfg.threshold / SCORE_QUANTUM).round() as i64;
    let min_prominence = (cfg.min_prominence / SCORE_QUANTUM).round() as i64;
    let mut candidates: Vec<usize> = (m..=n - m)
        .filter(|&t| {
            let s = q[t];
            s >= threshold
                && (t == 0 || s >= q[t - 1])
                && (t + 1 >= n || s >= q[t + 1])
                && prominence(&q, t) >= min_prominence
        })
        .collect();
    // Highest first; ties by position, so the result is deterministic.
    candidates.sort_by(|&a, &b| q[b].cmp(&q[a]).then(a.cmp(&b)));
    let spacing = (cfg.nms_radius + 1).max(m);
    let mut kept: Vec<usize> = Vec::new();
    for t in candidates {
        let centre = plateau_centre(&q, t).clamp(m, n - m);
        if kept.iter().all(|&k| k.abs_diff(centre) >= spacing) {
            kept.push(centre);
        }
    }
    kept.sort_unstable();
    kept
}

/// Topographic prominence of the peak at `t`: its height above the higher
/// of the two lowest points that separate it from higher ground on either
/// side (or from the end of the sequence).
fn prominence(score: &[i64], t: usize) -> i64 {
    let v = score[t];
    let left_min = score[..t]
        .iter()
        .rev()
        .take_while(|&&s| s <= v)
        .fold(v, |m, &s| m.min(s));
    let right_min = score[t + 1..]
        .iter()
        .take_while(|&&s| s <= v)
        .fold(v, |m, &s| m.min(s));
    v - left_min.max(right_min)
}

/// The middle of the run of frames around `t` whose score equals `score[t]`.
fn plateau_centre(score: &[i64], t: usize) -> usize {
    let v = score[t];
    let lo = t - score[..t].iter().rev().take_while(|&&s| s == v).count();
    let hi = t + score[t + 1..].iter().take_while(|&&s| s == v).count();
    (lo + hi) / 2
}

#[cfg(test)]
mod tests {
    use super::{SegmentConfig, pick_peaks};

    /// A score of zeros with the given `(frame, height)` peaks, each
    /// falling to 0 at its neighbours, over `n` frames.
    fn score(n: usize, peaks: &[(usize, f64)]) -> Vec<f64> {
        let mut s = vec![0.0; n];
        for &(t, h) in peaks {
            s[t] = h;
        }
        s
    }

    #[test]
    fn suppression_keeps_the_highest_of_close_peaks_wherever_it_is() {
        let cfg = SegmentConfig::default();
        // Within the suppression radius of each other: the higher wins,
        // before or after the lower.
        assert_eq!(pick_peaks(&score(40, &[(10, 1.0), (14, 2.0)]), &cfg), [14]);
        assert_eq!(pick_peaks(&score(40, &[(10, 2.0), (14, 1.0)]), &cfg), [10]);
        // Far enough apart: both.
        assert_eq!(
            pick_peaks(&score(40, &[(10, 1.0), (20, 2.0)]), &cfg),
            [10, 20]
        );
        // Below the threshold: none.
        assert!(pick_peaks(&score(40, &[(10, 0.29)]), &cfg).is_empty());
    }

    #[test]
    fn a_flat_topped_peak_is_cut_at_its_middle() {
        let cfg = SegmentConfig::default();
        let mut s = score(40, &[]);
        for v in &mut s[20..=24] {
            *v = 1.5;
        }
        assert_eq!(pick_peaks(&s, &cfg), [22]);
        // A peak is a local maximum: a rising slope is not one.
        let ramp: Vec<f64> = (0..40).map(|t| 0.05 * t as f64).collect();
        assert!(
            pick_peaks(&ramp, &cfg).iter().all(|&t| t >= 36),
            "{:?}",
            pick_peaks(&ramp, &cfg)
        );
    }
}
