//! Recognising agent 1's atomic action as frames arrive (the first line of
//! Alg. 1's loop): `s1 = argmax_s p(PG(t-1) + s | Gamma')`.

use std::collections::VecDeque;

use sag_aog::{ActionFeatures, Grammar, SubtaskFeatures};
use sag_skeleton::Agent;
use sag_skeleton::grounding::{AgentFrame, RelationFrame};

/// The recogniser's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct RecognizerConfig {
    /// The longest interval considered, seconds, at most (the bound that
    /// keeps a frame's cost constant). The bound used is the smaller of this
    /// and the duration every action's prior exceeds with probability
    /// below `tail`.
    pub max_seconds: f64,
    /// See `max_seconds`.
    pub tail: f64,
    /// The shortest interval, seconds: a closed interval must last this
    /// long, and so must the open one before its label is the answer (the
    /// learner's shortest atomic action, 0.3 s, by default). Without it the
    /// answer flickers between actions whose first frames look alike.
    pub min_seconds: f64,
}

impl Default for RecognizerConfig {
    fn default() -> Self {
        RecognizerConfig {
            max_seconds: 10.0,
            tail: 1e-4,
            min_seconds: 0.3,
        }
    }
}

/// What the recogniser says after a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Recognition {
    /// The most probable atomic action now.
    pub action: usize,
    /// Where its interval began (the frame index since the start).
    pub since: usize,
    /// Per atomic action, the log score of the best parse of every frame so
    /// far whose last interval carries it (still open at this frame).
    pub scores: Vec<f64>,
}

/// How the recogniser combines the parses that end in the same state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Combine {
    /// The best parse (semi-Markov Viterbi): what Alg. 1 recognises.
    #[default]
    Best,
    /// The sum over every parse (the semi-Markov forward algorithm): the
    /// probability of the frames so far under the grammar, what the
    /// interaction recogniser compares grammars by.
    Total,
}

impl Combine {
    fn add(self, a: f64, b: f64) -> f64 {
        match self {
            Combine::Best => a.max(b),
            Combine::Total => log_add(a, b),
        }
    }
}

/// `ln(e^a + e^b)` without overflow; `-inf` is the zero.
pub(crate) fn log_add(a: f64, b: f64) -> f64 {
    let (hi, lo) = if a >= b { (a, b) } else { (b, a) };
    if hi == f64::NEG_INFINITY {
        return hi;
    }
    if hi.is_nan() || lo.is_nan() {
        return f64::NAN;
    }
    hi + (lo - hi).exp().ln_1p()
}

/// The ln-density of a relation interval's features spread uniformly over
/// where they can be: the facing over the circle (`-ln 2 pi`), the base
/// position over 6 m x 6 m (`-ln 36`), the four final hand-hand vectors
/// and their four changes each in a ball of 2 m radius (`-ln 33.5` each).
/// The outlier component of [`ActionRecognizer::with_outliers`].
pub const LN_UNIFORM_RELATIONS: f64 = -1.8379 - 3.5835 - 8.0 * 3.5119;

/// The same for an agent's action interval: per arm four angle changes and
/// four final angles over the circle (`-ln 2 pi` each), the hand's move
/// and final position each in a ball of 1 m radius (`-ln 4.19` each).
pub const LN_UNIFORM_ACTION: f64 = 2.0 * (-8.0 * 1.8379 - 2.0 * 1.4324);

/// What a recogniser parses: one agent's atomic actions, or the pair's
/// joint sub-tasks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Track {
    Actions(Agent),
    Subtasks,
}

/// A frame of the stream a recogniser parses.
#[derive(Debug, Clone, Copy)]
enum Frame {
    Agent(AgentFrame),
    Pair(RelationFrame),
}

/// One frame the recogniser keeps.
#[derive(Debug, Clone)]
struct Kept {
    t: f64,
    frame: Frame,
    /// `max over s' != s of closed[s'] + ln p(s | s')` of the frame before
    /// this one, per `s`: the best way into an interval starting here (0 for
    /// the first frame of all).
    into: Vec<f64>,
    /// Per `s`, the best parse up to this frame whose last interval carries
    /// `s` and closes here.
    closed: Vec<f64>,
}

/// The online parse of one agent's atomic actions: a semi-Markov Viterbi
/// over the grammar's actions, with each interval scored as the grammar
/// scores it (eq. 3 on the interval's first and last frames, eq. 8's
/// duration prior and action transitions). The interval that is still
/// open at the newest frame is scored with the survival function of its
/// duration prior (it lasts at least this long) instead of the density.
/// Intervals are at least [`RecognizerConfig::min_seconds`] long (the open
/// one too, except the very first while the sequence is younger than that).
/// Only the actions of the pruned graph (see [`in_graph`]) are labels.
/// Intervals longer than a bound (see [`RecognizerConfig`]) are not
/// considered, so each frame costs `O(bound x actions)`, whatever the length
/// of the interaction.
#[derive(Debug, Clone)]
pub struct ActionRecognizer {
    track: Track,
    fps: f64,
    bound: usize,
    kept: VecDeque<Kept>,
    pushed: usize,
    /// The shortest interval, frames at the grammar's rate.
    min_frames: f64,
    /// `ln p(s | s')`, `[s'][s]`.
    ln_trans: Vec<Vec<f64>>,
    /// Per action, whether the pruned graph can put it in a parse (see
    /// [`in_graph`]); the others are never the answer.
    in_graph: Vec<bool>,
    /// Each label's duration prior, frames.
    durations: Vec<sag_dist::LogNormal>,
    /// The weight of the uniform outlier component in each interval's
    /// likelihood (0: none).
    outliers: f64,
    combine: Combine,
    last: Option<Recognition>,
}

fn ln(p: f64) -> f64 {
    if p > 0.0 { p.ln() } else { f64::NEG_INFINITY }
}

impl ActionRecognizer {
    /// A recogniser of `agent`'s actions under `grammar`, whose durations
    /// are in frames at `grammar.provenance`'s frame rate.
    pub fn new(grammar: &Grammar, agent: Agent, cfg: &RecognizerConfig) -> Self {
        let durations: Vec<_> = grammar.actions[agent.index()]
            .iter()
            .map(|a| a.duration)
            .collect();
        Self::of(
            grammar,
            Track::Actions(agent),
            &durations,
            &grammar.action_transitions[agent.index()],
            in_graph(grammar, agent),
            cfg,
        )
    }

    /// A recogniser of the pair's joint sub-tasks under `grammar`, from the
    /// relations between the two agents (eq. 6 on an interval's first and
    /// last frames, the sub-tasks' duration priors and transitions): what a
    /// recording of both people says beyond each one's actions. Every
    /// sub-task is a label. Give it frames with [`ActionRecognizer::push_pair`].
    pub fn of_subtasks(grammar: &Grammar, cfg: &RecognizerConfig) -> Self {
        let durations: Vec<_> = grammar.subtasks.iter().map(|j| j.duration).collect();
        Self::of(
            grammar,
            Track::Subtasks,
            &durations,
            &grammar.subtask_transitions,
            vec![true; durations.len()],
            cfg,
        )
    }

    fn of(
        grammar: &Grammar,
        track: Track,
        durations: &[sag_dist::LogNormal],
        transitions: &[Vec<f64>],
        in_graph: Vec<bool>,
        cfg: &RecognizerConfig,
    ) -> Self {
        let fps = grammar.provenance.frame_rate_or_default();
        // Where the survival of the longest-lasting label drops below `tail`.
        let z = inverse_normal_tail(cfg.tail.clamp(1e-12, 0.5));
        let longest = durations
            .iter()
            .map(|d| (d.mu() + z * d.sigma()).exp())
            .fold(1.0, f64::max);
        let cap = (cfg.max_seconds * fps).max(2.0);
        let bound = longest.min(cap).ceil().max(2.0) as usize;
        ActionRecognizer {
            track,
            fps,
            bound,
            kept: VecDeque::with_capacity(bound + 1),
            pushed: 0,
            min_frames: (cfg.min_seconds * fps).round().clamp(1.0, bound as f64),
            ln_trans: transitions
                .iter()
                .map(|row| row.iter().map(|&p| ln(p)).collect())
                .collect(),
            in_graph,
            durations: durations.to_vec(),
            outliers: 0.0,
            combine: Combine::Best,
            last: None,
        }
    }

    /// The same recogniser combining parses as `combine` says: with
    /// [`Combine::Total`] the scores are the log probability of the frames
    /// so far summed over every parse whose open interval carries each
    /// action (the answer is still the action of the largest).
    pub fn combining(mut self, combine: Combine) -> Self {
        self.combine = combine;
        self
    }

    /// The same recogniser with each interval's likelihood a mixture: the
    /// label's, and with weight `share` (clamped to `[0, 0.5]`) the features
    /// spread uniformly over where they can be ([`LN_UNIFORM_ACTION`],
    /// [`LN_UNIFORM_RELATIONS`]). Terms fitted on a few intervals can be so
    /// concentrated that one odd interval costs thousands of nats; with
    /// outliers it costs at most `-ln share` plus the uniform's density.
    /// Alg. 1's own recogniser has none.
    pub fn with_outliers(mut self, share: f64) -> Self {
        self.outliers = if share.is_finite() {
            share.clamp(0.0, 0.5)
        } else {
            0.0
        };
        self
    }

    /// The log probability of every frame so far under the grammar: the
    /// parses' scores combined over the open interval's action (the best
    /// parse's with [`Combine::Best`], the sum with [`Combine::Total`]);
    /// `-inf` before the first frame.
    pub fn ln_evidence(&self) -> f64 {
        self.last.as_ref().map_or(f64::NEG_INFINITY, |r| {
            r.scores
                .iter()
                .fold(f64::NEG_INFINITY, |a, &b| self.combine.add(a, b))
        })
    }

    /// The longest interval considered, frames.
    pub fn bound(&self) -> usize {
        self.bound
    }

    /// Frames pushed so far.
    pub fn frames(&self) -> usize {
        self.pushed
    }

    /// The latest recognition (`None` before the first frame).
    pub fn latest(&self) -> Option<&Recognition> {
        self.last.as_ref()
    }

    /// Duration in prior units (frames at the grammar's rate) of an interval
    /// from `t0` to `t1` inclusive.
    fn frames_between(&self, t0: f64, t1: f64) -> f64 {
        ((t1 - t0) * self.fps).max(0.0) + 1.0
    }

    /// Takes the next frame of the agent, grounded, at `t` seconds, and
    /// returns the recognition. (Ignored by a recogniser of sub-tasks,
    /// which returns its latest.)
    pub fn push(&mut self, grammar: &Grammar, t: f64, frame: AgentFrame) -> Recognition {
        if self.track == Track::Subtasks {
            return self.latest_or_empty();
        }
        self.push_frame(grammar, t, Frame::Agent(frame))
    }

    /// Takes the next relations between the two agents, at `t` seconds, and
    /// returns the recognition of joint sub-tasks. (Ignored by a recogniser
    /// of one agent's actions, which returns its latest.)
    pub fn push_pair(&mut self, grammar: &Grammar, t: f64, frame: RelationFrame) -> Recognition {
        if self.track != Track::Subtasks {
            return self.latest_or_empty();
        }
        self.push_frame(grammar, t, Frame::Pair(frame))
    }

    fn latest_or_empty(&self) -> Recognition {
        self.last.clone().unwrap_or(Recognition {
            action: 0,
            since: 0,
            scores: Vec::new(),
        })
    }

    /// Each label's ln-likelihood of the interval from `first` to `last`
    /// (`frames` long) into `out`.
    fn interval(
        &self,
        grammar: &Grammar,
        first: &Frame,
        last: &Frame,
        frames: usize,
        out: &mut [f64],
    ) {
        match (self.track, first, last) {
            (Track::Actions(agent), Frame::Agent(a), Frame::Agent(b)) => {
                let f = ActionFeatures::between(a, b, frames).prepare();
                for (o, m) in out.iter_mut().zip(&grammar.actions[agent.index()]) {
                    *o = m.ln_likelihood_prepared(&f);
                }
            }
            (Track::Subtasks, Frame::Pair(a), Frame::Pair(b)) => {
                let f = SubtaskFeatures::between(a, b, a.object.zip(b.object), frames).prepare();
                for (o, m) in out.iter_mut().zip(&grammar.subtasks) {
                    *o = m.ln_likelihood_prepared(&f);
                }
            }
            _ => out.iter_mut().for_each(|o| *o = f64::NEG_INFINITY),
        }
        if self.outliers > 0.0 {
            let ln_u = match self.track {
                Track::Actions(_) => LN_UNIFORM_ACTION,
                Track::Subtasks => LN_UNIFORM_RELATIONS,
            };
            let (keep, odd) = ((1.0 - self.outliers).ln(), self.outliers.ln() + ln_u);
            for o in out.iter_mut() {
                *o = log_add(keep + *o, odd);
            }
        }
    }

    fn push_frame(&mut self, grammar: &Grammar, t: f64, frame: Frame) -> Recognition {
        let k = self.durations.len();
        // The best way into an interval that starts at this frame.
        let into = match self.kept.back() {
            None => vec![0.0; k],
            Some(prev) => (0..k)
                .map(|s| {
                    (0..k)
                        .filter(|&sp| sp != s)
                        .map(|sp| prev.closed[sp] + self.ln_trans[sp][s])
                        .fold(f64::NEG_INFINITY, |a, b| self.combine.add(a, b))
                })
                .collect(),
        };
        if self.kept.len() == self.bound {
            self.kept.pop_front();
        }
        self.kept.push_back(Kept {
            t,
            frame,
            into,
            closed: Vec::new(),
        });
        self.pushed += 1;
        // The intervals ending here, per action: open (survival) and closed
        // (density), from every kept start.
        let mut open = vec![f64::NEG_INFINITY; k];
        let mut closed = vec![f64::NEG_INFINITY; k];
        let mut since = vec![self.pushed - 1; k];
        let mut lik = vec![f64::NEG_INFINITY; k];
        let first_index = self.pushed - self.kept.len();
        // Until the first interval can be complete, it is the only one.
        let young = (self.pushed as f64) < self.min_frames;
        for (i, start) in self.kept.iter().enumerate() {
            let d = self.frames_between(start.t, t);
            if d < self.min_frames - 1e-6 && !(young && i == 0) {
                continue;
            }
            self.interval(grammar, &start.frame, &frame, d.round() as usize, &mut lik);
            for (s, dur) in self.durations.iter().enumerate() {
                if !self.in_graph.get(s).copied().unwrap_or(false) {
                    continue;
                }
                let base = start.into[s] + lik[s];
                let v = base + dur.ln_survival(d);
                if v > open[s] {
                    since[s] = first_index + i;
                }
                open[s] = self.combine.add(open[s], v);
                if d >= self.min_frames - 1e-6 {
                    closed[s] = self.combine.add(closed[s], base + dur.ln_pdf(d));
                }
            }
        }
        if let Some(newest) = self.kept.back_mut() {
            newest.closed = closed;
        }
        let action = argmax(&open);
        let r = Recognition {
            action,
            since: since[action],
            scores: open,
        };
        self.last = Some(r.clone());
        r
    }
}

/// Per atomic action of `agent`, whether the pruned graph can put it in a
/// parse: some joint sub-task has a concurrency edge to it and one to an
/// action of the other agent. Every action when none can (a grammar with
/// no edges at all, which the recogniser still parses).
pub fn in_graph(grammar: &Grammar, agent: Agent) -> Vec<bool> {
    let i = agent.index();
    let k = grammar.actions[i].len();
    let e = &grammar.edges.concurrency;
    let mut out = vec![false; k];
    for c in &e[i] {
        let paired = e[1 - i].iter().any(|o| o.from == c.from);
        if paired && let Some(x) = out.get_mut(c.to) {
            *x = true;
        }
    }
    if out.iter().all(|x| !x) {
        out = vec![true; k];
    }
    out
}

/// The index of the largest value (the first of equals; 0 if all are NaN or
/// the slice is empty).
pub(crate) fn argmax(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, &x) in v.iter().enumerate() {
        if x > v[best] || v[best].is_nan() {
            best = i;
        }
    }
    best
}

/// `z` with `P(Z > z) = p` for a standard normal, `0 < p <= 0.5`, by
/// bisection on `erfc` (used once per recogniser).
fn inverse_normal_tail(p: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if 0.5 * libm::erfc(mid * std::f64::consts::FRAC_1_SQRT_2) > p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}
