//! Interaction ProMP (Maeda et al. 2017; Amor et al. 2014): what a
//! practitioner would pick instead of a grammar. A probabilistic movement
//! primitive over both agents' eight arm angles: each training recording's
//! angles as weights of Gaussian basis functions of its phase (its
//! normalised time), a Gaussian over the stacked weights of both agents;
//! online, the human's phase speed is the recording duration under which
//! the angles seen so far are most likely, and the robot's angles are the
//! mean of the weights conditioned on them (Gaussian conditioning). The
//! base stands at agent 2's mean pose relative to agent 1. Linear algebra
//! by faer.

use std::path::Path;

use faer::prelude::*;
use faer::{Mat, Side};
use sag_control::Mode;
use sag_dist::angle_diff;
use sag_hal::HumanFrame;
use sag_kinematics::BasePose;
use sag_sim::SimError;
use sag_sim::replay::{ArmPlan, Policy, ReplayOptions, TrackPlan, agent2_grounding};
use sag_skeleton::Sequence;
use sag_skeleton::grounding::{AgentFrame, GroundingConfig, OnlineGrounder};

use crate::EvalError;
use crate::methods::{Method, Trial};
use crate::reference::{Relative, StaticMean};

/// Basis functions per angle.
pub const BASES: usize = 10;
/// Angles per agent (`s0, s1, e0, e1` of both arms).
const DOF: usize = 8;
/// Observations of the human the conditioning uses at most (spread over
/// what was seen), so that a step costs the same however long the
/// interaction.
pub const MAX_OBSERVATIONS: usize = 12;
/// Candidate durations of the interaction tried for the phase.
pub const DURATIONS: usize = 15;

/// The normalised Gaussian basis at phase `z` (clamped into `[0, 1]`).
pub fn basis(z: f64) -> [f64; BASES] {
    let z = if z.is_finite() {
        z.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let h = 1.0 / (BASES as f64 - 1.0);
    let mut out = [0.0; BASES];
    for (b, o) in out.iter_mut().enumerate() {
        let c = b as f64 * h;
        *o = (-(z - c).powi(2) / (2.0 * h * h)).exp();
    }
    let s: f64 = out.iter().sum();
    out.map(|x| x / s)
}

/// Angles of one agent, unwrapped along time (no jumps of 2 pi).
fn unwrapped(frames: &[AgentFrame]) -> Vec<[f64; DOF]> {
    let mut out: Vec<[f64; DOF]> = Vec::with_capacity(frames.len());
    for f in frames {
        let mut a = [0.0; DOF];
        for i in 0..2 {
            for j in 0..4 {
                let x = f.angles[i][j];
                a[4 * i + j] = match out.last() {
                    Some(p) => p[4 * i + j] + angle_diff(x, p[4 * i + j]),
                    None => x,
                };
            }
        }
        out.push(a);
    }
    out
}

/// Least-squares basis weights of one angle over `n` samples at phases
/// `k / (n - 1)` (a little ridge so that short recordings solve).
fn weights(y: &[f64]) -> Option<[f64; BASES]> {
    let n = y.len();
    if n < 2 {
        return None;
    }
    let phi = Mat::<f64>::from_fn(n, BASES, |k, b| basis(k as f64 / (n - 1) as f64)[b]);
    let mut a = phi.transpose() * &phi;
    for b in 0..BASES {
        a[(b, b)] += 1e-6;
    }
    let rhs = phi.transpose() * Mat::<f64>::from_fn(n, 1, |k, _| y[k]);
    let llt = a.llt(Side::Lower).ok()?;
    let w = llt.solve(&rhs);
    Some(std::array::from_fn(|b| w[(b, 0)]))
}

/// The learned primitive.
#[derive(Debug, Clone)]
pub struct Model {
    /// Mean of the stacked weights: agent 1's eight angles, then agent 2's,
    /// [`BASES`] each.
    pub mean: Vec<f64>,
    /// Their covariance.
    pub cov: Mat<f64>,
    /// The training recordings' durations, seconds.
    pub durations: Vec<f64>,
    /// Agent 2's mean pose relative to agent 1.
    pub relative: Relative,
}

impl Model {
    /// The mean conditioned on agent 1's angles `obs` (`(t, angles)`, t
    /// from the start) under a duration of `duration` seconds, and the log
    /// likelihood of the observations (observation noise `sigma` rad).
    pub fn condition(
        &self,
        obs: &[(f64, [f64; DOF])],
        duration: f64,
        sigma: f64,
    ) -> Option<(Vec<f64>, f64)> {
        let m = obs.len() * DOF;
        let p = self.mean.len();
        if m == 0 {
            return Some((self.mean.clone(), 0.0));
        }
        let h = Mat::<f64>::from_fn(m, p, |r, c| {
            let (k, d) = (r / DOF, r % DOF);
            if c / BASES == d {
                basis(obs[k].0 / duration)[c % BASES]
            } else {
                0.0
            }
        });
        let hs = &h * &self.cov;
        let mut s = &hs * h.transpose();
        for r in 0..m {
            s[(r, r)] += sigma * sigma;
        }
        let mu = Mat::<f64>::from_fn(p, 1, |r, _| self.mean[r]);
        let pred = &h * &mu;
        let resid = Mat::<f64>::from_fn(m, 1, |r, _| obs[r / DOF].1[r % DOF] - pred[(r, 0)]);
        let llt = s.llt(Side::Lower).ok()?;
        let alpha = llt.solve(&resid);
        let l = llt.L();
        let log_det: f64 = (0..m).map(|i| 2.0 * l[(i, i)].ln()).sum();
        let quad: f64 = (0..m).map(|i| resid[(i, 0)] * alpha[(i, 0)]).sum();
        let post = &mu + hs.transpose() * &alpha;
        Some((
            (0..p).map(|r| post[(r, 0)]).collect(),
            -0.5 * (quad + log_det),
        ))
    }
}

/// `promp`.
#[derive(Debug, Clone)]
pub struct ProMp {
    model: Option<Model>,
    /// Observation noise, radians.
    pub sigma: f64,
    /// The tracking loop's settings.
    pub options: ReplayOptions,
}

impl Default for ProMp {
    fn default() -> Self {
        ProMp {
            model: None,
            sigma: 0.1,
            options: ReplayOptions::default(),
        }
    }
}

impl ProMp {
    /// The primitive, once trained.
    pub fn model(&self) -> Option<&Model> {
        self.model.as_ref()
    }
}

impl Method for ProMp {
    fn name(&self) -> &str {
        "promp"
    }

    fn train(&mut self, category: &str, train: &[Sequence], seed: u64) -> Result<(), EvalError> {
        let mut demos: Vec<Vec<f64>> = Vec::new();
        let mut durations = Vec::new();
        for s in train {
            let Ok(Some(g)) = agent2_grounding(s) else {
                continue;
            };
            let a = [unwrapped(&g.agent1), unwrapped(&g.agent2)];
            let mut w = Vec::with_capacity(2 * DOF * BASES);
            for agent in &a {
                for d in 0..DOF {
                    let y: Vec<f64> = agent.iter().map(|x| x[d]).collect();
                    match weights(&y) {
                        Some(v) => w.extend(v),
                        None => break,
                    }
                }
            }
            if w.len() == 2 * DOF * BASES {
                demos.push(w);
                let t0 = s.timestamps.first().copied().unwrap_or(0.0);
                durations.push(s.timestamps.last().copied().unwrap_or(t0) - t0);
            }
        }
        if demos.len() < 2 {
            return Err(EvalError::Input {
                what: category.to_owned(),
                why: "ProMP needs at least two training recordings with an agent 2".into(),
            });
        }
        let p = 2 * DOF * BASES;
        let n = demos.len() as f64;
        let mean: Vec<f64> = (0..p)
            .map(|r| demos.iter().map(|w| w[r]).sum::<f64>() / n)
            .collect();
        let mut cov = Mat::<f64>::from_fn(p, p, |r, c| {
            demos
                .iter()
                .map(|w| (w[r] - mean[r]) * (w[c] - mean[c]))
                .sum::<f64>()
                / (n - 1.0)
        });
        for r in 0..p {
            cov[(r, r)] += 1e-4;
        }
        let mut sm = StaticMean::default();
        sm.train(category, train, seed)?;
        let relative = sm
            .mean()
            .map(|m| m.1)
            .ok_or(EvalError::Untrained("promp"))?;
        self.model = Some(Model {
            mean,
            cov,
            durations,
            relative,
        });
        Ok(())
    }

    fn run(&self, seq: &Sequence, dir: &Path, _: u64) -> Result<Trial, EvalError> {
        let model = self.model.as_ref().ok_or(EvalError::Untrained("promp"))?;
        let start = crate::reference::start_pose(seq)?;
        let lo = model
            .durations
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let hi = model.durations.iter().copied().fold(0.0, f64::max);
        let candidates: Vec<f64> = (0..DURATIONS)
            .map(|k| (0.7 * lo) + (1.3 * hi - 0.7 * lo) * k as f64 / (DURATIONS - 1) as f64)
            .filter(|d| *d > 0.0)
            .collect();
        let mut p = Follow {
            model,
            sigma: self.sigma,
            candidates,
            grounder: OnlineGrounder::new(1, GroundingConfig::default()),
            last: None,
            seen: Vec::new(),
            posterior: None,
            next: 0.0,
            start,
            times: Vec::new(),
        };
        let mut trial = crate::reference::run_policy(seq, &mut p, &self.options, dir)?;
        trial.decision_seconds = p.times;
        Ok(trial)
    }
}

/// The online policy: the phase and the conditioning again at 5 Hz, the
/// robot's angles at the current phase every tick.
struct Follow<'a> {
    model: &'a Model,
    sigma: f64,
    candidates: Vec<f64>,
    grounder: OnlineGrounder,
    last: Option<AgentFrame>,
    /// `(t, unwrapped angles)` of agent 1, `t` on the run's clock.
    seen: Vec<(f64, [f64; DOF])>,
    /// `(duration, conditioned weights)`.
    posterior: Option<(f64, Vec<f64>)>,
    next: f64,
    start: BasePose,
    times: Vec<f64>,
}

impl Follow<'_> {
    fn decide(&mut self) {
        let n = self.seen.len();
        let k = n.min(MAX_OBSERVATIONS);
        let obs: Vec<(f64, [f64; DOF])> = (0..k)
            .map(|i| self.seen[if k > 1 { i * (n - 1) / (k - 1) } else { n - 1 }])
            .collect();
        let mut best: Option<(f64, f64, Vec<f64>)> = None;
        for &d in &self.candidates {
            if let Some((w, ll)) = self.model.condition(&obs, d, self.sigma)
                && best.as_ref().is_none_or(|b| ll > b.1)
            {
                best = Some((d, ll, w));
            }
        }
        if let Some((d, _, w)) = best {
            self.posterior = Some((d, w));
        }
    }
}

impl Policy for Follow<'_> {
    fn start(&self) -> BasePose {
        self.start
    }

    fn plan(&mut self, t: f64, human: Option<&HumanFrame>) -> Result<TrackPlan, SimError> {
        if let Some(h) = human
            && self.seen.last().is_none_or(|s| h.t > s.0)
            && let Ok(f) = self.grounder.push(h.t, &h.skeleton)
        {
            let prev = self.seen.last().map(|s| s.1);
            let mut a = [0.0; DOF];
            for i in 0..2 {
                for j in 0..4 {
                    let x = f.angles[i][j];
                    a[4 * i + j] = match prev {
                        Some(p) => p[4 * i + j] + angle_diff(x, p[4 * i + j]),
                        None => x,
                    };
                }
            }
            self.seen.push((h.t, a));
            self.last = Some(f);
        }
        if t + 1e-9 >= self.next && !self.seen.is_empty() {
            let started = std::time::Instant::now();
            self.decide();
            self.times.push(started.elapsed().as_secs_f64());
            self.next = t + 0.2;
        }
        let (Some(a1), Some((d, w))) = (self.last, &self.posterior) else {
            return Ok(TrackPlan::hold(self.start));
        };
        let phi = basis(t / d);
        let angle = |dof: usize| -> f64 {
            let block = (DOF + dof) * BASES;
            (0..BASES).map(|b| phi[b] * w[block + b]).sum()
        };
        let arm = |i: usize| ArmPlan {
            angles: Some(std::array::from_fn(|j| {
                sag_dist::wrap_angle(angle(4 * i + j))
            })),
            mode: Mode::MotionMimicking,
            hand: None,
            touch: None,
        };
        Ok(TrackPlan {
            base: self.model.relative.place(&a1),
            arms: [arm(0), arm(1)],
        })
    }
}
