//! Kinect-like corruption of clean skeletons.

use glam::DVec3;
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use sag_skeleton::{Joint, Sequence, Tracking};
use serde::{Deserialize, Serialize};

/// Parameters of the corruption; the defaults follow published Kinect v2
/// accuracy figures (about 1 cm of jitter near the sensor, growing with
/// depth, worse at the hands).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct KinectNoise {
    /// Noise standard deviation per axis at `near` metres of depth.
    pub sd_near: f64,
    /// Noise standard deviation per axis at `far` metres and beyond.
    pub sd_far: f64,
    /// Depth of `sd_near`, metres.
    pub near: f64,
    /// Depth of `sd_far`, metres.
    pub far: f64,
    /// Frame-to-frame correlation of the noise (AR(1) coefficient): jitter
    /// that wanders rather than white noise.
    pub correlation: f64,
    /// Chance per joint and frame that a dropout (missing joint) starts.
    pub dropout: f64,
    /// Longest dropout, frames.
    pub dropout_frames: usize,
    /// Chance per joint and frame that an inferred stretch starts.
    pub inferred: f64,
    /// Longest inferred stretch, frames.
    pub inferred_frames: usize,
    /// Noise multiplier while a joint is inferred.
    pub inferred_noise: f64,
    /// Rate multiplier for hands, wrists, hand tips and thumbs.
    pub hand_factor: f64,
    /// Positions are rounded to this step, metres (Kinect reports millimetres: 1e-3).
    pub quantum: f64,
}

impl Default for KinectNoise {
    fn default() -> Self {
        KinectNoise {
            sd_near: 0.01,
            sd_far: 0.03,
            near: 1.5,
            far: 4.5,
            correlation: 0.6,
            dropout: 0.001,
            dropout_frames: 8,
            inferred: 0.003,
            inferred_frames: 6,
            inferred_noise: 2.0,
            hand_factor: 3.0,
            quantum: 1e-3,
        }
    }
}

fn is_hand(j: Joint) -> bool {
    matches!(
        j,
        Joint::HandLeft
            | Joint::HandRight
            | Joint::WristLeft
            | Joint::WristRight
            | Joint::HandTipLeft
            | Joint::HandTipRight
            | Joint::ThumbLeft
            | Joint::ThumbRight
    )
}

/// Rounds every coordinate to `quantum`.
pub(crate) fn quantise(seq: &mut Sequence, quantum: f64) {
    if !(quantum > 0.0) {
        return;
    }
    let q = |v: f64| (v / quantum).round() * quantum;
    for s in seq.agent1.iter_mut().chain(seq.agent2.iter_mut()) {
        for j in &mut s.joints {
            j.position = DVec3::new(q(j.position.x), q(j.position.y), q(j.position.z));
        }
    }
    if let Some(o) = &mut seq.object {
        for p in o.iter_mut().flatten() {
            *p = DVec3::new(q(p.x), q(p.y), q(p.z));
        }
    }
    for t in &mut seq.timestamps {
        *t = (*t * 1e6).round() / 1e6;
    }
}

/// Corrupts `seq` in place. The sensor sits at the world origin looking
/// along +x, so a joint's depth is its x coordinate.
pub fn corrupt<R: Rng + ?Sized>(seq: &mut Sequence, cfg: &KinectNoise, rng: &mut R) {
    let n = seq.len();
    let rho = cfg.correlation.clamp(0.0, 0.99);
    let innovation = (1.0 - rho * rho).sqrt();
    let sd_at = |depth: f64| {
        let a = ((depth - cfg.near) / (cfg.far - cfg.near)).clamp(0.0, 1.0);
        cfg.sd_near + a * (cfg.sd_far - cfg.sd_near)
    };
    for frames in [&mut seq.agent1, &mut seq.agent2] {
        for j in Joint::ALL {
            let rate = if is_hand(j) { cfg.hand_factor } else { 1.0 };
            let mut e = DVec3::ZERO;
            let mut missing_left = 0usize;
            let mut inferred_left = 0usize;
            for s in frames.iter_mut().take(n) {
                let js = s.joint_mut(j);
                if !js.tracking.is_present() {
                    continue;
                }
                let z = DVec3::new(
                    rng.sample(StandardNormal),
                    rng.sample(StandardNormal),
                    rng.sample(StandardNormal),
                );
                e = rho * e + innovation * z;
                if missing_left == 0 && rng.random::<f64>() < cfg.dropout * rate {
                    missing_left = rng.random_range(1..=cfg.dropout_frames.max(1));
                }
                if inferred_left == 0 && rng.random::<f64>() < cfg.inferred * rate {
                    inferred_left = rng.random_range(1..=cfg.inferred_frames.max(1));
                }
                let mut sd = sd_at(js.position.x);
                if inferred_left > 0 {
                    sd *= cfg.inferred_noise;
                    js.tracking = Tracking::Inferred;
                    inferred_left -= 1;
                }
                js.position += e * sd;
                if missing_left > 0 {
                    js.position = DVec3::ZERO;
                    js.tracking = Tracking::Missing;
                    missing_left -= 1;
                }
            }
        }
    }
    if let Some(track) = &mut seq.object {
        for p in track.iter_mut() {
            if let Some(v) = p {
                if rng.random::<f64>() < 0.01 {
                    *p = None;
                } else {
                    let z = DVec3::new(
                        rng.sample(StandardNormal),
                        rng.sample(StandardNormal),
                        rng.sample(StandardNormal),
                    );
                    *v += z * (0.5 * sd_at(v.x));
                }
            }
        }
    }
    quantise(seq, cfg.quantum);
}
