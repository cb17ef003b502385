//! The descriptor: which interaction a prefix of a recording looks like to
//! a discriminative model over features the grammars do not have.
//!
//! The grammars score each interval by its first and last frames' arm
//! angles, hands, facing and relations; they see neither the legs nor how
//! the motion went between an interval's ends, and they are generative:
//! each explains its own interaction, none is trained to tell two apart.
//! The descriptor is what a practitioner would train instead: per frame a
//! person's arm angles (as cosine and sine), hands, head, knees and feet in
//! the person's base frame ([`person_features`]), and with a second person
//! theirs and the pair's relations (facing, base offset, the four
//! hand-hand distances; [`pair_features`]); over the frames so far each
//! feature's mean, minimum, maximum, latest value and mean speed
//! ([`PrefixSummary`], constant cost per frame); a multinomial logistic
//! regression with an L2 penalty over those summaries ([`Model`], fitted by
//! L-BFGS to the penalised log loss, which is convex), trained on summaries
//! of every tenth of each training recording so that it answers at any
//! point of one. Two models: one over agent 1's features alone (what a
//! robot sees), one over both people's and their relations (a recording of
//! two), used once agent 2 has been seen.
//!
//! A feature a skeleton source does not give (an upper-body tracker has no
//! legs) is scored at its training mean, so the model still answers, less
//! sure. The recogniser ([`crate::InteractionRecognizer::with_descriptor`])
//! adds the descriptor's log-probabilities as a fourth track of evidence,
//! weighed by cross-validation like the others.

use sag_skeleton::grounding::{AgentFrame, GroundingConfig, OnlineGrounder, relation_frame};
use sag_skeleton::{Joint, Sequence, Skeleton};
use serde::{Deserialize, Serialize};

use crate::InferError;

mod logistic;

pub use logistic::Model;

/// The joints beyond the arms a person's features place in their base
/// frame (a foot falls back to the ankle when a source has no foot).
const BODY: [Joint; 5] = [
    Joint::Head,
    Joint::KneeLeft,
    Joint::KneeRight,
    Joint::FootLeft,
    Joint::FootRight,
];

/// Number of a person's arm and hand features per frame.
pub const ARM_FEATURES: usize = 16 + 6;

/// Number of a person's head, knee and foot features per frame.
pub const BODY_FEATURES: usize = 3 * BODY.len();

/// Number of a person's features per frame ([`person_features`]).
pub const PERSON_FEATURES: usize = ARM_FEATURES + BODY_FEATURES;

/// Number of the pair's features per frame ([`pair_features`]).
pub const PAIR_FEATURES: usize = 8;

/// Statistics a [`PrefixSummary`] keeps per feature.
pub const STATISTICS: usize = 5;

/// A person's features at one frame: per arm `[s0, s1, e0, e1]` as cosine
/// and sine (16), both hands in the base frame (6), and head, knees and
/// feet in the base frame when the skeleton is given and has them (15,
/// `None` where not; [`BODY_FEATURES`] from index [`ARM_FEATURES`]).
pub fn person_features(frame: &AgentFrame, skeleton: Option<&Skeleton>) -> Vec<Option<f64>> {
    let mut out = Vec::with_capacity(PERSON_FEATURES);
    for arm in frame.angles {
        for a in arm {
            out.push(Some(a.cos()));
            out.push(Some(a.sin()));
        }
    }
    for h in frame.hands {
        out.extend([Some(h.x), Some(h.y), Some(h.z)]);
    }
    for j in BODY {
        let p = skeleton.and_then(|s| {
            s.get(j).or_else(|| match j {
                Joint::FootLeft => s.get(Joint::AnkleLeft),
                Joint::FootRight => s.get(Joint::AnkleRight),
                _ => None,
            })
        });
        match p.map(|p| frame.base.to_local(p)) {
            Some(p) if p.is_finite() => out.extend([Some(p.x), Some(p.y), Some(p.z)]),
            _ => out.extend([None, None, None]),
        }
    }
    out
}

/// The pair's features at one frame: agent 2's facing relative to agent
/// 1's as cosine and sine, agent 2's base position in agent 1's base frame
/// (2), and the distances between the hands (agent 1's left and right to
/// agent 2's left and right, 4).
pub fn pair_features(agent1: &AgentFrame, agent2: &AgentFrame) -> Vec<Option<f64>> {
    let r = relation_frame(agent1, agent2, None);
    let mut out = vec![Some(r.o.cos()), Some(r.o.sin()), Some(r.x.x), Some(r.x.y)];
    for row in r.d {
        for d in row {
            out.push(Some(d.length()));
        }
    }
    out
}

/// Per feature, the mean, minimum, maximum, latest value and mean speed
/// (absolute change per second between consecutive frames that have it)
/// of the frames so far; each frame costs the same however many came
/// before.
#[derive(Debug, Clone, PartialEq)]
pub struct PrefixSummary {
    count: Vec<usize>,
    sum: Vec<f64>,
    min: Vec<f64>,
    max: Vec<f64>,
    last: Vec<Option<(f64, f64)>>,
    speed_sum: Vec<f64>,
    speed_count: Vec<usize>,
}

impl PrefixSummary {
    /// A summary of `features` features, no frame seen.
    pub fn new(features: usize) -> Self {
        PrefixSummary {
            count: vec![0; features],
            sum: vec![0.0; features],
            min: vec![f64::INFINITY; features],
            max: vec![f64::NEG_INFINITY; features],
            last: vec![None; features],
            speed_sum: vec![0.0; features],
            speed_count: vec![0; features],
        }
    }

    /// Number of features.
    pub fn features(&self) -> usize {
        self.count.len()
    }

    /// Takes the frame at `t` seconds (`None` or a non-finite value: the
    /// feature not seen at this frame; features beyond the summary's are
    /// ignored).
    pub fn push(&mut self, t: f64, frame: &[Option<f64>]) {
        for (k, x) in frame.iter().enumerate().take(self.features()) {
            let Some(x) = x.filter(|x| x.is_finite()) else {
                continue;
            };
            self.count[k] += 1;
            self.sum[k] += x;
            self.min[k] = self.min[k].min(x);
            self.max[k] = self.max[k].max(x);
            if let Some((t0, x0)) = self.last[k]
                && t > t0
            {
                self.speed_sum[k] += (x - x0).abs() / (t - t0);
                self.speed_count[k] += 1;
            }
            self.last[k] = Some((t, x));
        }
    }

    /// The statistics, feature by feature (`[mean, min, max, latest,
    /// speed]` of feature 0, then of feature 1, ...); `None` for a feature
    /// never seen (and a speed seen at one frame only).
    pub fn values(&self) -> Vec<Option<f64>> {
        let mut out = Vec::with_capacity(STATISTICS * self.features());
        for k in 0..self.features() {
            if self.count[k] == 0 {
                out.extend([None; STATISTICS]);
                continue;
            }
            out.push(Some(self.sum[k] / self.count[k] as f64));
            out.push(Some(self.min[k]));
            out.push(Some(self.max[k]));
            out.push(self.last[k].map(|(_, x)| x));
            out.push(
                (self.speed_count[k] > 0).then(|| self.speed_sum[k] / self.speed_count[k] as f64),
            );
        }
        out
    }
}

/// The descriptor: the interactions it tells apart, and a model over agent
/// 1's features alone and one over both people's and their relations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Descriptor {
    /// The interactions, in the models' class order.
    pub classes: Vec<String>,
    /// Over agent 1's [`PrefixSummary`] ([`PERSON_FEATURES`] features).
    pub one: Model,
    /// Over agent 1's, agent 2's and the pair's features, in that order.
    pub two: Model,
    /// The shortest stretch of a recording it was trained on, seconds
    /// (from a recording's first frame to the last of the prefix): before
    /// it has seen agent 1 that long it answers nothing (uniform), rather
    /// than extrapolate from fewer frames than it learned from.
    #[serde(default)]
    pub min_seconds: f64,
}

/// The default L2 penalty of [`Descriptor::fit`] (per example of the mean
/// log loss, on standardised inputs).
pub const DEFAULT_L2: f64 = 0.03;

/// The fractions of each training recording whose summaries train the
/// descriptor: every tenth.
const TRAINING_TENTHS: usize = 10;

impl Descriptor {
    /// Checks that the models fit together (a descriptor read from a file
    /// may not): at least two classes, each model's inputs those of its
    /// summaries ([`PERSON_FEATURES`] and `2 x PERSON_FEATURES +
    /// PAIR_FEATURES` features, [`STATISTICS`] each), a weight row per
    /// class of one more entry than inputs, finite numbers and positive
    /// standard deviations. The error names the model and the field.
    pub fn validate(&self) -> Result<(), InferError> {
        let bad = |why: String| Err(InferError::Interaction(format!("descriptor: {why}")));
        if self.classes.len() < 2 {
            return bad(format!(
                "classes: needs at least two, has {}",
                self.classes.len()
            ));
        }
        if !(self.min_seconds >= 0.0 && self.min_seconds.is_finite()) {
            return bad(format!("min_seconds: {}", self.min_seconds));
        }
        for (name, m, inputs) in [
            ("one", &self.one, PERSON_FEATURES * STATISTICS),
            (
                "two",
                &self.two,
                (2 * PERSON_FEATURES + PAIR_FEATURES) * STATISTICS,
            ),
        ] {
            if m.mean.len() != inputs || m.sd.len() != inputs {
                return bad(format!(
                    "{name}: mean and sd need {inputs} entries, have {} and {}",
                    m.mean.len(),
                    m.sd.len()
                ));
            }
            if m.weights.len() != self.classes.len() {
                return bad(format!(
                    "{name}: weights need a row per class ({}), have {}",
                    self.classes.len(),
                    m.weights.len()
                ));
            }
            if let Some((c, w)) = m
                .weights
                .iter()
                .enumerate()
                .find(|(_, w)| w.len() != inputs + 1)
            {
                return bad(format!(
                    "{name}: weights row {c} needs {} entries, has {}",
                    inputs + 1,
                    w.len()
                ));
            }
            let finite = m.mean.iter().chain(m.weights.iter().flatten());
            if finite.clone().any(|v| !v.is_finite())
                || m.sd.iter().any(|v| !(v.is_finite() && *v > 0.0))
            {
                return bad(format!(
                    "{name}: mean, sd and weights must be finite, sd positive"
                ));
            }
        }
        Ok(())
    }

    /// Fits the descriptor to `recordings` (cleaned, each labelled by its
    /// category), grounded as the recogniser grounds them: per recording
    /// the summaries at every tenth of its frames, the interactions those
    /// of the categories (in name order). At least two interactions.
    pub fn fit(
        recordings: &[&Sequence],
        grounding: &GroundingConfig,
        l2: f64,
    ) -> Result<Descriptor, InferError> {
        let mut classes: Vec<String> = recordings.iter().map(|s| s.meta.category.clone()).collect();
        classes.sort();
        classes.dedup();
        let mut one = Vec::new();
        let mut two = Vec::new();
        let mut min_seconds = f64::INFINITY;
        for seq in recordings {
            let class = classes
                .iter()
                .position(|c| *c == seq.meta.category)
                .unwrap_or(0);
            let tracked = summaries(seq, grounding)?;
            let n = tracked.len();
            for k in 1..=TRAINING_TENTHS {
                let at = (n * k).div_ceil(TRAINING_TENTHS).max(1) - 1;
                if let Some((a, b, seen)) = tracked.get(at) {
                    one.push((a.clone(), class));
                    two.push((b.clone(), class));
                    min_seconds = min_seconds.min(*seen);
                }
            }
        }
        Ok(Descriptor {
            one: Model::fit(&one, classes.len(), l2)?,
            two: Model::fit(&two, classes.len(), l2)?,
            classes,
            min_seconds: if min_seconds.is_finite() {
                min_seconds
            } else {
                0.0
            },
        })
    }
}

/// The summaries after a frame: agent 1's alone, both people's, and the
/// seconds seen.
type Summaries = (Vec<Option<f64>>, Vec<Option<f64>>, f64);

/// Per frame of `seq` agent 1 can be grounded at, the summaries so far
/// ([`DescriptorTracker`]'s: agent 1's alone, and both people's) and the
/// seconds seen.
fn summaries(seq: &Sequence, grounding: &GroundingConfig) -> Result<Vec<Summaries>, InferError> {
    let mut grounders = [
        OnlineGrounder::new(1, grounding.clone()),
        OnlineGrounder::new(2, grounding.clone()),
    ];
    let mut tracker = DescriptorTracker::new();
    let mut out = Vec::with_capacity(seq.len());
    for (i, sk) in seq.agent1.iter().enumerate() {
        let t = match (seq.timestamps.get(i), seq.timestamps.first()) {
            (Some(t), Some(t0)) => t - t0,
            _ => i as f64 / seq.fps,
        };
        let Ok(a1) = grounders[0].push(t, sk) else {
            continue;
        };
        let other = seq.agent2.get(i);
        let a2 = other.and_then(|s| grounders[1].push(t, s).ok());
        tracker.push(t, &a1, Some(sk), a2.as_ref().map(|a| (a, other)));
        let (one, two) = tracker.values();
        out.push((one, two, tracker.seconds()));
    }
    if out.is_empty() {
        return Err(InferError::Interaction(format!(
            "descriptor: no frame of {} could be grounded",
            seq.meta.name
        )));
    }
    Ok(out)
}

/// The descriptor's online state: the summaries of agent 1's features and
/// of agent 2's and the pair's.
///
/// A person's head, knees and feet are summarised as their displacement
/// from where they were first seen (in the person's base frame), not as
/// positions: where they are says whether the person sits or stands, which
/// any interaction may be done in (a descriptor that learned "seated
/// means Pull Up" from one scenario took seated High Fives for Pull Ups);
/// how they move says whether a leg kicks or the head leans in.
#[derive(Debug, Clone, PartialEq)]
pub struct DescriptorTracker {
    one: PrefixSummary,
    other: PrefixSummary,
    seen_two: bool,
    /// Per person, the body features where first seen.
    origin: [Vec<Option<f64>>; 2],
    /// The first and the latest frame's time.
    span: Option<(f64, f64)>,
}

/// `frame`'s body features (from [`ARM_FEATURES`]) made displacements from
/// `origin`, which takes each where it is first seen.
fn displaced(frame: &mut [Option<f64>], origin: &mut [Option<f64>]) {
    for (x, o) in frame[ARM_FEATURES..PERSON_FEATURES].iter_mut().zip(origin) {
        if let Some(v) = x.filter(|v| v.is_finite()) {
            let o = *o.get_or_insert(v);
            *x = Some(v - o);
        }
    }
}

impl Default for DescriptorTracker {
    fn default() -> Self {
        Self::new()
    }
}

impl DescriptorTracker {
    /// No frame seen.
    pub fn new() -> Self {
        DescriptorTracker {
            one: PrefixSummary::new(PERSON_FEATURES),
            other: PrefixSummary::new(PERSON_FEATURES + PAIR_FEATURES),
            seen_two: false,
            origin: [vec![None; BODY_FEATURES], vec![None; BODY_FEATURES]],
            span: None,
        }
    }

    /// Takes agent 1's frame at `t` seconds (its skeleton when there is
    /// one, for the legs and head) and agent 2's of the same moment when
    /// there is one.
    pub fn push(
        &mut self,
        t: f64,
        agent1: &AgentFrame,
        skeleton1: Option<&Skeleton>,
        agent2: Option<(&AgentFrame, Option<&Skeleton>)>,
    ) {
        self.span = Some((self.span.map_or(t, |(t0, _)| t0), t));
        let [o1, o2] = &mut self.origin;
        let mut f1 = person_features(agent1, skeleton1);
        displaced(&mut f1, o1);
        self.one.push(t, &f1);
        if let Some((a2, s2)) = agent2 {
            let mut f = person_features(a2, s2);
            displaced(&mut f, o2);
            f.extend(pair_features(agent1, a2));
            self.other.push(t, &f);
            self.seen_two = true;
        }
    }

    /// Seconds from the first frame to the latest (0 before any).
    pub fn seconds(&self) -> f64 {
        self.span.map_or(0.0, |(t0, t)| t - t0)
    }

    /// Whether agent 2 has been seen.
    pub fn seen_two(&self) -> bool {
        self.seen_two
    }

    /// The inputs of the model over agent 1 alone and of the model over
    /// both.
    pub fn values(&self) -> (Vec<Option<f64>>, Vec<Option<f64>>) {
        let one = self.one.values();
        let mut two = one.clone();
        two.extend(self.other.values());
        (one, two)
    }

    /// Per class of `d`, `ln p(class | frames so far)`: by the model over
    /// both people once agent 2 has been seen, by agent 1's otherwise;
    /// uniform before any frame and until agent 1 has been seen for
    /// [`Descriptor::min_seconds`].
    pub fn ln_probabilities(&self, d: &Descriptor) -> Vec<f64> {
        if self.span.is_none() || self.seconds() < d.min_seconds {
            return vec![-(d.classes.len().max(1) as f64).ln(); d.classes.len()];
        }
        // Only the inputs of the model that answers (every frame: the
        // other's were built for nothing).
        if self.seen_two {
            d.two.ln_probabilities(&self.values().1)
        } else {
            d.one.ln_probabilities(&self.one.values())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summary_is_the_frames_statistics() {
        let mut s = PrefixSummary::new(2);
        s.push(0.0, &[Some(1.0), None]);
        s.push(0.5, &[Some(3.0), Some(2.0)]);
        s.push(1.0, &[Some(2.0), Some(f64::NAN)]);
        let v = s.values();
        assert_eq!(
            v[..5],
            [Some(2.0), Some(1.0), Some(3.0), Some(2.0), Some(3.0)]
        );
        assert_eq!(v[5..], [Some(2.0), Some(2.0), Some(2.0), Some(2.0), None]);
    }

    #[test]
    fn a_fit_refuses_what_it_cannot_fit() {
        let ex = vec![(vec![Some(1.0)], 0), (vec![Some(2.0)], 1)];
        assert!(Model::fit(&ex, 2, 0.0).is_err());
        assert!(Model::fit(&ex, 1, 0.1).is_err());
        assert!(Model::fit(&[], 2, 0.1).is_err());
        let short = vec![(vec![Some(1.0)], 0), (vec![], 1)];
        assert!(Model::fit(&short, 2, 0.1).is_err());
        assert!(Model::fit(&[(vec![Some(1.0)], 2)], 2, 0.1).is_err());
        assert!(Model::fit(&ex, 2, 0.1).is_ok());
    }
}
