//! The trivial references: what a method must beat to have learned
//! anything. Each is a [`Policy`] executed by `sag-sim`'s `track` through
//! eq. 13 (motion-mimicking weights) and the safety decorators, with the
//! base placed relative to agent 1 as the training recordings place agent 2.

use std::path::Path;

use glam::{DVec2, DVec3};
use sag_control::Mode;
use sag_hal::HumanFrame;
use sag_kinematics::BasePose;
use sag_sim::replay::{
    Agent2Policy, ArmPlan, Policy, ReplayOptions, TrackPlan, agent2_grounding, standby_pose,
};
use sag_sim::{SimError, track};
use sag_skeleton::Sequence;
use sag_skeleton::grounding::{AgentFrame, GroundingConfig, OnlineGrounder};

use crate::EvalError;
use crate::methods::{Method, Trial};

/// Bins of normalised time of [`MeanTrajectory`].
pub const TIME_BINS: usize = 20;

/// Agent 2 relative to agent 1: where it stands in agent 1's base frame and
/// its facing relative to agent 1's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Relative {
    /// Position in agent 1's base frame, metres.
    pub position: DVec2,
    /// Facing minus agent 1's, radians.
    pub facing: f64,
}

impl Relative {
    /// Agent 2's relative pose at one grounded frame.
    pub fn of(a1: &AgentFrame, a2: &AgentFrame) -> Self {
        let p = a1.base.to_local(a2.base.origin);
        Relative {
            position: DVec2::new(p.x, p.y),
            facing: sag_dist::wrap_angle(a2.base.yaw - a1.base.yaw),
        }
    }

    /// The world pose it gives with agent 1 at `a1`.
    pub fn place(&self, a1: &AgentFrame) -> BasePose {
        let o = a1
            .base
            .to_world(DVec3::new(self.position.x, self.position.y, 0.0));
        BasePose {
            x: o.x,
            y: o.y,
            yaw: sag_dist::wrap_angle(a1.base.yaw + self.facing),
        }
    }
}

/// Sums for circular and plain means of agent 2's angles and relative pose.
#[derive(Debug, Clone, Copy, Default)]
struct Mean {
    angles: [[(f64, f64); 4]; 2],
    position: DVec2,
    facing: (f64, f64),
    n: usize,
}

impl Mean {
    fn add(&mut self, a1: &AgentFrame, a2: &AgentFrame) {
        for i in 0..2 {
            for j in 0..4 {
                let (s, c) = a2.angles[i][j].sin_cos();
                self.angles[i][j].0 += s;
                self.angles[i][j].1 += c;
            }
        }
        let r = Relative::of(a1, a2);
        self.position += r.position;
        let (s, c) = r.facing.sin_cos();
        self.facing.0 += s;
        self.facing.1 += c;
        self.n += 1;
    }

    fn get(&self) -> Option<([[f64; 4]; 2], Relative)> {
        if self.n == 0 {
            return None;
        }
        let circ = |(s, c): (f64, f64)| s.atan2(c);
        Some((
            self.angles.map(|arm| arm.map(circ)),
            Relative {
                position: self.position / self.n as f64,
                facing: circ(self.facing),
            },
        ))
    }
}

/// Agent 2's grounded frames of every training recording that has one and
/// can be grounded whole, with agent 1's: `(agent 1, agent 2)` per frame,
/// per recording.
fn frames(train: &[Sequence]) -> Result<Vec<Vec<(AgentFrame, AgentFrame)>>, EvalError> {
    let mut out = Vec::new();
    for s in train {
        // A recording that cannot be grounded whole is left out.
        if let Ok(Some(g)) = agent2_grounding(s) {
            out.push(g.agent1.into_iter().zip(g.agent2).collect());
        }
    }
    if out.is_empty() {
        return Err(EvalError::Input {
            what: "the training recordings".into(),
            why: "none has an agent 2 to learn from".into(),
        });
    }
    Ok(out)
}

/// A policy from a function of the time, the duration and agent 1 now to
/// agent 2's relative pose and arm angles.
struct Placed<F> {
    grounder: OnlineGrounder,
    last: Option<AgentFrame>,
    start: BasePose,
    duration: f64,
    f: F,
}

impl<F> Placed<F> {
    fn new(seq: &Sequence, f: F) -> Result<Self, EvalError> {
        let t0 = seq.timestamps.first().copied().unwrap_or(0.0);
        Ok(Placed {
            grounder: OnlineGrounder::new(1, GroundingConfig::default()),
            last: None,
            start: start_pose(seq)?,
            duration: seq.timestamps.last().copied().unwrap_or(t0) - t0,
            f,
        })
    }
}

impl<F: FnMut(f64, f64, &AgentFrame) -> (Relative, [[f64; 4]; 2])> Policy for Placed<F> {
    fn start(&self) -> BasePose {
        self.start
    }

    fn plan(&mut self, t: f64, human: Option<&HumanFrame>) -> Result<TrackPlan, SimError> {
        if let Some(h) = human
            && let Ok(f) = self.grounder.push(h.t, &h.skeleton)
        {
            self.last = Some(f);
        }
        let Some(a1) = self.last else {
            return Ok(TrackPlan::hold(self.start));
        };
        let (rel, angles) = (self.f)(t, self.duration, &a1);
        let arm = |i: usize| ArmPlan {
            angles: Some(angles[i]),
            mode: Mode::MotionMimicking,
            hand: None,
            touch: None,
        };
        Ok(TrackPlan {
            base: rel.place(&a1),
            arms: [arm(0), arm(1)],
        })
    }
}

/// Where every method's robot starts: where agent 2 starts (Sec. VIII
/// gives the first frames of both agents), or in front of agent 1 when
/// agent 2 cannot be grounded.
pub(crate) fn start_pose(seq: &Sequence) -> Result<BasePose, EvalError> {
    match Agent2Policy::new(seq) {
        Ok(p) => Ok(p.start()),
        Err(_) => standby_pose(seq).map_err(|e| EvalError::Input {
            what: seq.meta.name.clone(),
            why: e.to_string(),
        }),
    }
}

/// Runs `policy` through `sag-sim`'s `track` (no decision times: the
/// caller adds its own).
pub(crate) fn run_policy(
    seq: &Sequence,
    policy: &mut dyn Policy,
    options: &ReplayOptions,
    dir: &Path,
) -> Result<Trial, EvalError> {
    let r = track(seq, policy, options, dir).map_err(|e| EvalError::Input {
        what: seq.meta.name.clone(),
        why: e.to_string(),
    })?;
    Ok(Trial {
        steps: r.steps,
        period: options.period,
        min_clearance: r.summary.min_clearance,
        cup_taken: r.summary.cup_taken,
        decision_seconds: Vec::new(),
        planning_seconds: 0.0,
    })
}

/// `static-mean`: agent 2's mean arm angles over every training frame
/// (circular means), held still, the base at agent 2's mean pose relative
/// to agent 1.
#[derive(Debug, Clone, Default)]
pub struct StaticMean {
    mean: Option<([[f64; 4]; 2], Relative)>,
    /// The tracking loop's settings.
    pub options: ReplayOptions,
}

impl StaticMean {
    /// The mean angles and relative pose, once trained.
    pub fn mean(&self) -> Option<([[f64; 4]; 2], Relative)> {
        self.mean
    }
}

impl Method for StaticMean {
    fn name(&self) -> &str {
        "static-mean"
    }

    fn train(&mut self, _: &str, train: &[Sequence], _: u64) -> Result<(), EvalError> {
        let mut m = Mean::default();
        for rec in frames(train)? {
            for (a1, a2) in &rec {
                m.add(a1, a2);
            }
        }
        self.mean = m.get();
        Ok(())
    }

    fn run(&self, seq: &Sequence, dir: &Path, _: u64) -> Result<Trial, EvalError> {
        let (angles, rel) = self.mean.ok_or(EvalError::Untrained("static-mean"))?;
        let mut p = Placed::new(seq, move |_: f64, _: f64, _: &AgentFrame| (rel, angles))?;
        run_policy(seq, &mut p, &self.options, dir)
    }
}

/// `mean-trajectory`: agent 2's mean angles and relative pose in each of
/// [`TIME_BINS`] bins of normalised time (each training recording spread
/// over `[0, 1]`), played over the test recording's duration. It is told
/// how long the test interaction lasts, which no online method is.
#[derive(Debug, Clone, Default)]
pub struct MeanTrajectory {
    bins: Vec<([[f64; 4]; 2], Relative)>,
    /// The tracking loop's settings.
    pub options: ReplayOptions,
}

impl MeanTrajectory {
    /// The bins, once trained.
    pub fn bins(&self) -> &[([[f64; 4]; 2], Relative)] {
        &self.bins
    }
}

/// The bin of normalised time `u` (clamped into `[0, 1]`).
pub fn time_bin(u: f64, bins: usize) -> usize {
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((u * bins as f64) as usize).min(bins.saturating_sub(1))
}

impl Method for MeanTrajectory {
    fn name(&self) -> &str {
        "mean-trajectory"
    }

    fn train(&mut self, _: &str, train: &[Sequence], _: u64) -> Result<(), EvalError> {
        let mut m = vec![Mean::default(); TIME_BINS];
        for rec in frames(train)? {
            let n = rec.len().max(1);
            for (k, (a1, a2)) in rec.iter().enumerate() {
                let u = if n > 1 {
                    k as f64 / (n - 1) as f64
                } else {
                    0.0
                };
                m[time_bin(u, TIME_BINS)].add(a1, a2);
            }
        }
        // A bin no recording reached takes its predecessor's mean.
        let mut bins = Vec::with_capacity(TIME_BINS);
        let mut prev = None;
        for b in &m {
            let v = b.get().or(prev);
            if let Some(v) = v {
                bins.push(v);
            }
            prev = v;
        }
        if bins.len() < TIME_BINS {
            let first = m
                .iter()
                .find_map(Mean::get)
                .ok_or(EvalError::Untrained("mean-trajectory"))?;
            while bins.len() < TIME_BINS {
                bins.insert(0, first);
            }
        }
        self.bins = bins;
        Ok(())
    }

    fn run(&self, seq: &Sequence, dir: &Path, _: u64) -> Result<Trial, EvalError> {
        if self.bins.len() != TIME_BINS {
            return Err(EvalError::Untrained("mean-trajectory"));
        }
        let bins = self.bins.clone();
        let mut p = Placed::new(seq, move |t: f64, d: f64, _: &AgentFrame| {
            let (angles, rel) = bins[time_bin(if d > 0.0 { t / d } else { 0.0 }, TIME_BINS)];
            (rel, angles)
        })?;
        run_policy(seq, &mut p, &self.options, dir)
    }
}

/// `copy-human`: the robot's arms copy agent 1's grounded angles, arm for
/// arm (each agent's angles are in its own body frame, so a raised right
/// hand raises the robot's right hand: the mirror image a person facing
/// you sees), the base at agent 2's mean pose relative to agent 1.
#[derive(Debug, Clone, Default)]
pub struct CopyHuman {
    relative: Option<Relative>,
    /// The tracking loop's settings.
    pub options: ReplayOptions,
}

impl Method for CopyHuman {
    fn name(&self) -> &str {
        "copy-human"
    }

    fn train(&mut self, category: &str, train: &[Sequence], seed: u64) -> Result<(), EvalError> {
        let mut s = StaticMean::default();
        s.train(category, train, seed)?;
        self.relative = s.mean().map(|m| m.1);
        Ok(())
    }

    fn run(&self, seq: &Sequence, dir: &Path, _: u64) -> Result<Trial, EvalError> {
        let rel = self.relative.ok_or(EvalError::Untrained("copy-human"))?;
        let mut p = Placed::new(seq, move |_: f64, _: f64, a1: &AgentFrame| (rel, a1.angles))?;
        run_policy(seq, &mut p, &self.options, dir)
    }
}
