//! Which interaction is the human starting? An online posterior over a set
//! of learned grammars, from agent 1's motion as it unfolds.
//!
//! Each grammar scores the frames so far by the semi-Markov forward
//! algorithm over its atomic actions for agent 1 (an [`ActionRecognizer`]
//! with [`Combine::Total`]: every parse summed, the interval still open at
//! the newest frame scored by its duration's survival), at a cost per frame
//! that does not grow with the length of the interaction. The posterior is
//! the normalised product of a prior and the evidence, tempered:
//! `p(g | frames) ∝ π_g exp(ln p(frames | g) / T)`. The grammars' terms
//! treat the many correlated numbers of a frame as independent, so the raw
//! evidence is overconfident; the temperature `T` undoes that, and
//! [`fit_temperature`] chooses it by the log loss on labelled recordings
//! the grammars were not learned from. Terms fitted on a few intervals of
//! a few people are narrower than people are; [`InteractionConfig::min_spread`]
//! widens what each grammar scores with (the grammar handed to Alg. 1 stays
//! as learned), and sag-eval's cross-validation chooses it with the
//! temperature. A background grammar, learned from
//! every interaction's recordings pooled, is the "none of these" option: it
//! wins when the motion fits no single interaction better than it fits
//! interactions in general.

use sag_aog::Grammar;
use sag_skeleton::grounding::{AgentFrame, GroundingConfig, OnlineGrounder, relation_frame};
use sag_skeleton::{Agent, Skeleton};

use crate::InferError;
use crate::descriptor::{Descriptor, DescriptorTracker};
use crate::recognize::{ActionRecognizer, Combine, RecognizerConfig, log_add};

/// The tracks of evidence: agent 1's actions, agent 2's actions, the
/// pair's joint sub-tasks, and the descriptor's log-probabilities
/// ([`crate::descriptor`]).
pub const TRACKS: usize = 4;

/// The category name of the "none of these" option.
pub const NONE: &str = "none";

/// The interaction recogniser's settings.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct InteractionConfig {
    /// Each grammar's action recogniser (the look-back bound, the shortest
    /// interval).
    pub recognizer: RecognizerConfig,
    /// The temperature `T` (at least 1e-3): the evidence is divided by it.
    /// Default 1 (the grammars' own probabilities); fit it with
    /// [`fit_temperature`].
    pub temperature: f64,
    /// The prior weight of "none of these", when there is a background
    /// grammar, against 1 for each interaction (default 1: every option
    /// equally likely before any motion is seen).
    pub none_weight: f64,
    /// Added to the background's tempered evidence, nats (default 0): how
    /// far the background's evidence is to be trusted against the
    /// interactions' grammars, which were learned from fewer recordings
    /// each. Fit it with the temperature by [`fit_calibration`].
    pub none_bias: f64,
    /// Whether agent 2's motion counts too when a recording has it (the
    /// robot itself sees only agent 1).
    pub use_agent2: bool,
    /// Whether, with agent 2, the relations between the two (the joint
    /// sub-tasks' terms: relative facing and position, hand-hand vectors)
    /// count too.
    pub use_relations: bool,
    /// The share of intervals taken to be outliers
    /// ([`ActionRecognizer::with_outliers`]; default 0.01).
    pub outliers: f64,
    /// How the skeletons are grounded.
    pub grounding: GroundingConfig,
    /// The weights of the four tracks' evidence ([`TRACKS`]: agent 1's
    /// actions, agent 2's actions, the pair's joint sub-tasks, the
    /// descriptor) before the temperature: each track's terms are
    /// overconfident in their own measure (they count different numbers of
    /// correlated features), so that the effective temperature of track `k`
    /// is `T / w_k`. Default `[1, 1, 1, 1]`; fit them with
    /// [`fit_track_weights`] (sag-eval's cross-validation always fits the
    /// descriptor's).
    pub track_weights: [f64; TRACKS],
    /// The narrowest spread a grammar's term may have when it scores a
    /// person, `sigma` (see [`scoring_limits`]): von Mises concentrations
    /// at most `1 / sigma^2` (a circular sd of about `sigma` radians),
    /// Weibull shapes at most `1.28 / sigma` (a relative sd of about
    /// `sigma`), durations' log-sd at least `sigma`. Terms fitted on a few
    /// intervals of a few people are narrower than the spread of people
    /// the grammar has not seen; `None` scores with the grammars' own
    /// terms. It changes only what the recogniser scores with:
    /// [`InteractionRecognizer::grammar`] is the grammar as learned.
    pub min_spread: Option<f64>,
}

/// The limits [`InteractionConfig::min_spread`] caps the terms at (the
/// learner's own where they are tighter).
pub fn scoring_limits(sigma: f64) -> sag_aog::FitLimits {
    let own = sag_aog::FitLimits::default();
    let mut lim = own;
    lim.max_kappa = (1.0 / (sigma * sigma)).min(own.max_kappa);
    lim.max_shape = (1.28 / sigma).min(own.max_shape);
    lim.min_sigma = sigma.max(own.min_sigma);
    lim
}

impl Default for InteractionConfig {
    fn default() -> Self {
        InteractionConfig {
            recognizer: RecognizerConfig::default(),
            temperature: 1.0,
            none_weight: 1.0,
            none_bias: 0.0,
            use_agent2: true,
            use_relations: true,
            outliers: 0.01,
            grounding: GroundingConfig::default(),
            track_weights: [1.0; TRACKS],
            min_spread: None,
        }
    }
}

/// What the recogniser believes after a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Belief {
    /// The frame's time, seconds.
    pub t: f64,
    /// Per option (the grammars in order, then "none" if there is a
    /// background grammar), the posterior probability; they sum to 1.
    pub probabilities: Vec<f64>,
    /// Per option, the tracks' evidence weighted by
    /// [`InteractionConfig::track_weights`] and summed (untempered): what
    /// the posterior tempers.
    pub ln_evidence: Vec<f64>,
    /// Per option, each track's `ln p(frames so far | grammar)`: agent 1's
    /// actions, agent 2's, the pair's joint sub-tasks (0 for a track that
    /// saw no frame), and the descriptor's `ln p(interaction | frames so
    /// far)` ("none": the mean of the interactions' probabilities, see
    /// [`descriptor_none`]; 0 everywhere without a descriptor).
    pub tracks: Vec<[f64; TRACKS]>,
    /// The most probable option.
    pub best: usize,
}

impl Belief {
    /// The belief at `t` given each option's tracks: their evidence
    /// weighted by `weights` ([`combine`]), its posterior over `ln_prior` at
    /// `temperature` ([`posterior`]), and the first option of highest
    /// probability. What the recogniser says after each frame, and what a
    /// belief scored again under other settings says.
    pub fn from_tracks(
        t: f64,
        tracks: Vec<[f64; TRACKS]>,
        weights: &[f64; TRACKS],
        ln_prior: &[f64],
        temperature: f64,
    ) -> Belief {
        let ln_evidence = combine(&tracks, weights);
        let probabilities = posterior(&ln_evidence, ln_prior, temperature);
        let best = crate::recognize::argmax(&probabilities);
        Belief {
            t,
            probabilities,
            ln_evidence,
            tracks,
            best,
        }
    }
}

/// One option: a grammar and its recognisers of agent 1's actions, agent
/// 2's actions, and the pair's joint sub-tasks.
#[derive(Debug, Clone)]
struct Option_ {
    /// The grammar as learned.
    grammar: Grammar,
    /// What the recognisers score with: `grammar` widened to
    /// [`InteractionConfig::min_spread`].
    scored: Grammar,
    recognizers: [ActionRecognizer; 3],
    /// The last time a frame went into each recogniser (frames come at the
    /// grammar's own rate).
    last: [f64; 3],
}

impl Option_ {
    fn new(grammar: Grammar, scored: Grammar, cfg: &RecognizerConfig, outliers: f64) -> Self {
        let total = |r: ActionRecognizer| r.combining(Combine::Total).with_outliers(outliers);
        Option_ {
            recognizers: [
                total(ActionRecognizer::new(&scored, Agent::One, cfg)),
                total(ActionRecognizer::new(&scored, Agent::Two, cfg)),
                total(ActionRecognizer::of_subtasks(&scored, cfg)),
            ],
            grammar,
            scored,
            last: [f64::NEG_INFINITY; 3],
        }
    }

    /// The same option with no frame seen.
    fn fresh(&self, cfg: &RecognizerConfig, outliers: f64) -> Self {
        Option_::new(self.grammar.clone(), self.scored.clone(), cfg, outliers)
    }

    /// The evidence of the frames so far, per track: agent 1's, and agent
    /// 2's and the pair's when agent 2 was seen (0 otherwise; each track's
    /// own forward evidence; the grammar's coupling of the tracks is left
    /// out).
    fn tracks(&self) -> [f64; TRACKS] {
        let [a, b, pair] = &self.recognizers;
        let more = |r: &ActionRecognizer| if r.frames() > 0 { r.ln_evidence() } else { 0.0 };
        [a.ln_evidence(), more(b), more(pair), 0.0]
    }
}

/// The online posterior over a set of grammars (see the module docs).
#[derive(Debug, Clone)]
pub struct InteractionRecognizer {
    names: Vec<String>,
    options: Vec<Option_>,
    ln_prior: Vec<f64>,
    temperature: f64,
    grounders: [OnlineGrounder; 2],
    cfg: InteractionConfig,
    latest: Option<Belief>,
    descriptor: Option<Described>,
}

/// A recogniser's descriptor: the model, per interaction option its class,
/// and what it has seen.
#[derive(Debug, Clone)]
struct Described {
    descriptor: Descriptor,
    classes: Vec<usize>,
    tracker: DescriptorTracker,
}

impl InteractionRecognizer {
    /// A recogniser over `grammars` (distinct categories), with
    /// `background` as "none of these" if given.
    pub fn new(
        grammars: Vec<Grammar>,
        background: Option<Grammar>,
        cfg: &InteractionConfig,
    ) -> Result<Self, InferError> {
        if grammars.is_empty() {
            return Err(InferError::Interaction(
                "at least one grammar is needed".into(),
            ));
        }
        if !(cfg.temperature >= 1e-3) || !cfg.temperature.is_finite() {
            return Err(InferError::Interaction(format!(
                "temperature must be at least 1e-3, got {}",
                cfg.temperature
            )));
        }
        let has_none = background.is_some();
        if has_none && !(cfg.none_weight > 0.0 && cfg.none_weight.is_finite()) {
            return Err(InferError::Interaction(format!(
                "none_weight must be positive, got {}",
                cfg.none_weight
            )));
        }
        if cfg
            .track_weights
            .iter()
            .any(|w| !(w.is_finite() && *w >= 0.0))
        {
            return Err(InferError::Interaction(format!(
                "track weights must be finite and non-negative, got {:?}",
                cfg.track_weights
            )));
        }
        if let Some(s) = cfg.min_spread
            && !(s > 0.0 && s.is_finite())
        {
            return Err(InferError::Interaction(format!(
                "min_spread must be a positive number, got {s}"
            )));
        }
        if !cfg.none_bias.is_finite() {
            return Err(InferError::Interaction(format!(
                "none_bias must be finite, got {}",
                cfg.none_bias
            )));
        }
        let mut names: Vec<String> = grammars.iter().map(|g| g.category.clone()).collect();
        for (i, n) in names.iter().enumerate() {
            if names[..i].contains(n) {
                return Err(InferError::Interaction(format!(
                    "two grammars of the same interaction: {n}"
                )));
            }
            if n == NONE {
                return Err(InferError::Interaction(format!(
                    "an interaction may not be called {NONE:?} (it is the background's option)"
                )));
            }
        }
        let n = grammars.len();
        let ln_prior = biased_prior(n, has_none.then_some(cfg.none_weight), cfg.none_bias);
        let mut all = grammars;
        if let Some(b) = background {
            all.push(b);
            names.push(NONE.to_owned());
        }
        let options = all
            .into_iter()
            .map(|grammar| {
                let scored = match cfg.min_spread {
                    Some(s) => grammar
                        .widened(&scoring_limits(s))
                        .map_err(|e| InferError::Interaction(e.to_string()))?,
                    None => grammar.clone(),
                };
                Ok(Option_::new(grammar, scored, &cfg.recognizer, cfg.outliers))
            })
            .collect::<Result<_, InferError>>()?;
        Ok(InteractionRecognizer {
            names,
            options,
            ln_prior,
            temperature: cfg.temperature,
            grounders: [
                OnlineGrounder::new(1, cfg.grounding.clone()),
                OnlineGrounder::new(2, cfg.grounding.clone()),
            ],
            cfg: cfg.clone(),
            latest: None,
            descriptor: None,
        })
    }

    /// The same recogniser with `descriptor`'s log-probabilities as the
    /// fourth track (weighed by [`InteractionConfig::track_weights`]`[3]`).
    /// The descriptor must know every interaction of the recogniser (it
    /// may know more: its probabilities are then over the recogniser's
    /// interactions) and hold together ([`Descriptor::validate`]). Forgets
    /// every frame.
    pub fn with_descriptor(mut self, descriptor: Descriptor) -> Result<Self, InferError> {
        descriptor.validate()?;
        let interactions = self.names.iter().filter(|n| *n != NONE);
        let classes = interactions
            .map(|n| {
                descriptor
                    .classes
                    .iter()
                    .position(|c| c == n)
                    .ok_or_else(|| {
                        InferError::Interaction(format!(
                            "the descriptor does not know {n} (it knows {:?})",
                            descriptor.classes
                        ))
                    })
            })
            .collect::<Result<Vec<usize>, InferError>>()?;
        self.descriptor = Some(Described {
            descriptor,
            classes,
            tracker: DescriptorTracker::new(),
        });
        self.reset();
        Ok(self)
    }

    /// The descriptor, when there is one.
    pub fn descriptor(&self) -> Option<&Descriptor> {
        self.descriptor.as_ref().map(|d| &d.descriptor)
    }

    /// The options' names: the grammars' categories, then [`NONE`] when
    /// there is a background grammar.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The grammar of option `i` (the background's for [`NONE`]).
    pub fn grammar(&self, i: usize) -> Option<&Grammar> {
        self.options.get(i).map(|o| &o.grammar)
    }

    /// The latest belief (`None` before the first frame).
    pub fn latest(&self) -> Option<&Belief> {
        self.latest.as_ref()
    }

    /// Forgets every frame (a new person, say).
    pub fn reset(&mut self) {
        for o in &mut self.options {
            *o = o.fresh(&self.cfg.recognizer, self.cfg.outliers);
        }
        self.grounders = [
            OnlineGrounder::new(1, self.cfg.grounding.clone()),
            OnlineGrounder::new(2, self.cfg.grounding.clone()),
        ];
        if let Some(d) = &mut self.descriptor {
            d.tracker = DescriptorTracker::new();
        }
        self.latest = None;
    }

    /// Takes agent 1's next skeleton, at `t` seconds, and agent 2's of the
    /// same moment when there is one (a recording of two people; a robot
    /// sees only agent 1) and [`InteractionConfig::use_agent2`] says so. A
    /// skeleton of agent 1 the grounding cannot use (a joint missing) is an
    /// error and changes nothing; one of agent 2 is skipped.
    pub fn push(
        &mut self,
        t: f64,
        agent1: &Skeleton,
        agent2: Option<&Skeleton>,
    ) -> Result<&Belief, InferError> {
        let a1 = self.grounders[0]
            .push(t, agent1)
            .map_err(|e| InferError::Interaction(e.to_string()))?;
        let agent2 = agent2.filter(|_| self.cfg.use_agent2);
        let a2 = agent2.and_then(|s| self.grounders[1].push(t, s).ok());
        Ok(self.push_frames(t, a1, a2, [Some(agent1), agent2]))
    }

    /// Takes the agents' next frames, grounded already, at `t` seconds.
    /// Each grammar takes frames at its own rate (a frame within 0.9 of its
    /// period after the last it took is skipped by it).
    /// The descriptor, if any, sees no skeleton (no legs, no head).
    pub fn push_grounded(
        &mut self,
        t: f64,
        agent1: AgentFrame,
        agent2: Option<AgentFrame>,
    ) -> &Belief {
        self.push_frames(t, agent1, agent2, [None, None])
    }

    /// [`Self::push_grounded`] with the skeletons the frames were grounded
    /// from, when there are.
    fn push_frames(
        &mut self,
        t: f64,
        agent1: AgentFrame,
        agent2: Option<AgentFrame>,
        skeletons: [Option<&Skeleton>; 2],
    ) -> &Belief {
        let pair = agent2
            .filter(|_| self.cfg.use_relations)
            .map(|a2| relation_frame(&agent1, &a2, None));
        for o in &mut self.options {
            let fps = o.grammar.provenance.frame_rate_or_default();
            for (i, f) in [Some(agent1), agent2].into_iter().enumerate() {
                if let Some(f) = f
                    && t - o.last[i] >= 0.9 / fps
                {
                    o.last[i] = t;
                    o.recognizers[i].push(&o.scored, t, f);
                }
            }
            if let Some(p) = pair
                && t - o.last[2] >= 0.9 / fps
            {
                o.last[2] = t;
                o.recognizers[2].push_pair(&o.scored, t, p);
            }
        }
        let mut tracks: Vec<[f64; TRACKS]> = self.options.iter().map(Option_::tracks).collect();
        if let Some(d) = &mut self.descriptor {
            let two = agent2.as_ref().map(|a2| (a2, skeletons[1]));
            d.tracker.push(t, &agent1, skeletons[0], two);
            let lp = d.tracker.ln_probabilities(&d.descriptor);
            let mut own: Vec<f64> = d.classes.iter().map(|&c| lp[c]).collect();
            let z = log_sum(&own);
            for v in &mut own {
                *v -= z;
            }
            for (o, v) in tracks.iter_mut().zip(&own) {
                o[3] = *v;
            }
            if let Some(none) = tracks.get_mut(own.len()) {
                none[3] = descriptor_none(&own);
            }
        }
        self.latest.insert(Belief::from_tracks(
            t,
            tracks,
            &self.cfg.track_weights,
            &self.ln_prior,
            self.temperature,
        ))
    }
}

/// The log prior over `interactions` options and, with a weight, "none of
/// these" last (each interaction weighing 1), normalised. Without a weight
/// there are only the interactions.
pub fn prior(interactions: usize, none_weight: Option<f64>) -> Vec<f64> {
    let n = interactions as f64;
    let z = n + none_weight.unwrap_or(0.0);
    let mut p = vec![(1.0 / z).ln(); interactions];
    if let Some(w) = none_weight {
        p.push((w / z).ln());
    }
    p
}

/// [`prior`] with "none" (when weighed) moved by `none_bias` nats: the log
/// prior the posterior of a recogniser with that bias adds the tempered
/// evidence to (not normalised once biased).
pub fn biased_prior(interactions: usize, none_weight: Option<f64>, none_bias: f64) -> Vec<f64> {
    let mut p = prior(interactions, none_weight);
    if none_weight.is_some()
        && let Some(last) = p.last_mut()
    {
        *last += none_bias;
    }
    p
}

/// The descriptor's track for "none of these": `ln` of the mean of the
/// interactions' probabilities (`interactions`, their log-probabilities),
/// the level of an interaction the descriptor cannot tell from the others.
/// Only differences between options count (the posterior is normalised),
/// so the interactions' values need not be normalised.
pub fn descriptor_none(interactions: &[f64]) -> f64 {
    log_sum(interactions) - (interactions.len().max(1) as f64).ln()
}

/// `tracks` (the interactions', then "none"'s) with interaction `truth`
/// left out: what a recogniser without that interaction's grammar (and a
/// descriptor without its class) would have weighed. "None"'s descriptor
/// track is the mean over the interactions left ([`descriptor_none`]).
pub fn without_option(tracks: &[[f64; TRACKS]], truth: usize) -> Vec<[f64; TRACKS]> {
    let mut out: Vec<[f64; TRACKS]> = tracks
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != truth)
        .map(|(_, e)| *e)
        .collect();
    let n = out.len().saturating_sub(1);
    let left: Vec<f64> = out[..n].iter().map(|o| o[3]).collect();
    if let Some(none) = out.last_mut()
        && left.iter().any(|v| *v != 0.0)
    {
        none[3] = descriptor_none(&left);
    }
    out
}

/// Per option, the tracks' evidence weighted and summed (a weight of 0
/// leaves its track out, whatever its evidence).
pub fn combine(tracks: &[[f64; TRACKS]], weights: &[f64; TRACKS]) -> Vec<f64> {
    tracks
        .iter()
        .map(|e| {
            e.iter()
                .zip(weights)
                .filter(|(_, w)| **w != 0.0)
                .map(|(e, w)| e * w)
                .sum()
        })
        .collect()
}

/// The weights of the tracks `free` (agent 1's, track 0, stays at 1;
/// the others at 1 unless free) that, with the best
/// temperature for them, minimise the mean log loss of the
/// true option over `cases` (per option each track's evidence, and the
/// index of the true option; "none" last), under the prior of a recogniser
/// with "none" weighing `none_weight`. Coordinate descent over `ln w` in
/// `[ln 1e-2, ln 1e3]`, three rounds of golden-section searches (one with
/// one track free; the temperature searched as [`fit_temperature`] does,
/// in fewer steps); a track with no evidence in any case keeps weight 1.
/// `[1, 1, 1, 1]` without cases.
pub fn fit_track_weights(
    cases: &[(Vec<[f64; TRACKS]>, usize)],
    none_weight: f64,
    free: &[usize],
) -> [f64; TRACKS] {
    let mut w = [1.0; TRACKS];
    if cases.is_empty() {
        return w;
    }
    // The loss at the best temperature for these weights (the search of
    // `fit_temperature`, shorter).
    let loss = |w: &[f64; TRACKS]| -> f64 {
        let combined: Vec<(Vec<f64>, usize)> = cases
            .iter()
            .map(|(e, truth)| (combine(e, w), *truth))
            .collect();
        let at = |ln_t: f64| calibration_loss(&combined, none_weight, ln_t, 0.0);
        at(golden(1e-2f64.ln(), 1e4f64.ln(), 40, at))
    };
    let seen = |k: usize| cases.iter().any(|(e, _)| e.iter().any(|o| o[k] != 0.0));
    let free: Vec<usize> = free
        .iter()
        .copied()
        .filter(|&k| k > 0 && k < TRACKS && seen(k))
        .collect();
    let rounds = if free.len() > 1 { 3 } else { 1 };
    for _ in 0..rounds {
        for &k in &free {
            let ln_w = golden(1e-2f64.ln(), 1e3f64.ln(), 30, |x| {
                let mut v = w;
                v[k] = x.exp();
                loss(&v)
            });
            w[k] = ln_w.exp();
        }
    }
    w
}

/// `p_g ∝ exp(ln_prior_g + ln_evidence_g / T)`, normalised; options with no
/// evidence (`-inf`) get 0; all equal to the prior when none has any.
pub fn posterior(ln_evidence: &[f64], ln_prior: &[f64], temperature: f64) -> Vec<f64> {
    let logits: Vec<f64> = ln_evidence
        .iter()
        .zip(ln_prior)
        .map(|(&e, &p)| p + e / temperature)
        .collect();
    let z = log_sum(&logits);
    if !z.is_finite() {
        let z = log_sum(ln_prior);
        return ln_prior.iter().map(|&p| (p - z).exp()).collect();
    }
    logits.iter().map(|&l| (l - z).exp()).collect()
}

/// The temperature that minimises the mean log loss of the true
/// interaction over `cases`: each case the per-option evidence at some
/// point of a labelled recording and the index of its true option. A
/// golden-section search over `ln T` in `[ln 1e-2, ln 1e4]`; 1 when there
/// are no cases.
pub fn fit_temperature(cases: &[(Vec<f64>, usize)], ln_prior: &[f64]) -> f64 {
    if cases.is_empty() {
        return 1.0;
    }
    let loss = |ln_t: f64| -> f64 {
        let t = ln_t.exp();
        cases
            .iter()
            .map(|(e, truth)| {
                let p = posterior(e, ln_prior, t);
                -p.get(*truth).copied().unwrap_or(0.0).max(1e-300).ln()
            })
            .sum::<f64>()
            / cases.len() as f64
    };
    golden(1e-2f64.ln(), 1e4f64.ln(), 80, loss).exp()
}

/// A recogniser's calibration: the temperature and the background's bias
/// ([`InteractionConfig::temperature`], [`InteractionConfig::none_bias`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// The tracks' weights ([`fit_track_weights`]; [`fit_calibration`]
    /// leaves them at 1).
    pub track_weights: [f64; TRACKS],
    /// The temperature.
    pub temperature: f64,
    /// The background's bias, nats.
    pub none_bias: f64,
    /// The terms' narrowest spread ([`InteractionConfig::min_spread`]; the
    /// fits of this module leave it at `None`, the evidence they are given
    /// having been scored at some spread already).
    pub min_spread: Option<f64>,
}

impl Calibration {
    /// Sets `cfg`'s track weights, temperature, background bias and
    /// spread to these.
    pub fn apply(&self, cfg: &mut InteractionConfig) {
        cfg.track_weights = self.track_weights;
        cfg.temperature = self.temperature;
        cfg.none_bias = self.none_bias;
        cfg.min_spread = self.min_spread;
    }
}

/// What [`fit_calibration`] minimises, at `c`'s temperature and bias (its
/// track weights are not applied: `known` and `unknown` carry one evidence
/// per option, weighed already): the mean log loss of the truth over
/// `known`, and with `unknown` cases, the two kinds' mean losses weighted
/// by how often the prior says people do one of the interactions or none.
/// What tells two calibrations of different evidence apart (the spread's
/// choice, say).
pub fn held_out_loss(
    known: &[(Vec<f64>, usize)],
    unknown: &[(Vec<f64>, usize)],
    none_weight: f64,
    c: &Calibration,
) -> f64 {
    let ln_t = c.temperature.ln();
    let known_loss = calibration_loss(known, none_weight, ln_t, c.none_bias);
    if unknown.is_empty() || known.is_empty() {
        return if known.is_empty() {
            calibration_loss(unknown, none_weight, ln_t, c.none_bias)
        } else {
            known_loss
        };
    }
    let n = known.first().map_or(0, |(e, _)| e.len().saturating_sub(1)) as f64;
    let share = none_weight / (n + none_weight);
    (1.0 - share) * known_loss + share * calibration_loss(unknown, none_weight, ln_t, c.none_bias)
}

/// The mean log loss of `cases` (per option evidence, "none" last, and the
/// index of the true option) at temperature `exp(ln_t)` and background bias
/// `b`, under the prior of a recogniser over the case's interactions with
/// "none" weighing `none_weight`.
fn calibration_loss(cases: &[(Vec<f64>, usize)], none_weight: f64, ln_t: f64, b: f64) -> f64 {
    let t = ln_t.exp();
    let mut total = 0.0;
    // The prior of the last case's number of options, reused while the
    // next case has as many.
    let mut ln_prior: Vec<f64> = Vec::new();
    for (e, truth) in cases {
        if ln_prior.len() != e.len() {
            ln_prior = biased_prior(e.len().saturating_sub(1), Some(none_weight), b);
        }
        // -ln p(truth) = ln sum exp(logits) - logit(truth), without
        // allocating: the logits are prior + evidence / T.
        let logit = |i: usize| ln_prior[i] + e[i] / t;
        let max = (0..e.len()).map(logit).fold(f64::NEG_INFINITY, f64::max);
        let Some(&et) = e.get(*truth) else {
            total += 690.0;
            continue;
        };
        if !max.is_finite() || et == f64::NEG_INFINITY {
            // No evidence for anything, or none for the truth: the prior
            // decides, or the truth is impossible (capped like a
            // probability of 1e-300).
            total += if max.is_finite() {
                690.0
            } else {
                -(ln_prior[*truth] - log_sum(&ln_prior))
            };
            continue;
        }
        let z: f64 = (0..e.len()).map(|i| (logit(i) - max).exp()).sum();
        total += (max + z.ln() - logit(*truth)).min(690.0);
    }
    total / cases.len().max(1) as f64
}

/// `ln sum exp(v)`.
fn log_sum(v: &[f64]) -> f64 {
    v.iter().fold(f64::NEG_INFINITY, |a, &b| log_add(a, b))
}

/// The minimum of `f` over `[a, b]` by golden-section search (`f`
/// unimodal there).
fn golden(mut a: f64, mut b: f64, iterations: usize, f: impl Fn(f64) -> f64) -> f64 {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..iterations {
        if fc <= fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

/// The temperature and the background's bias that minimise the expected
/// log loss of the truth where people do one of `n` interactions with
/// probability `n / (n + none_weight)` and none of them otherwise, the
/// recogniser's own prior ([`InteractionConfig::none_weight`]):
/// `known` are cases of people doing one (per option evidence, "none"
/// last, and the index of the true interaction), `unknown` of people doing
/// none (a recording scored with its own interaction's grammar left out is
/// one; the truth is "none", the last option), their mean losses weighted
/// by those probabilities. The bias is how far the background's evidence
/// is to be trusted against the grammars' beyond what the prior says; for
/// each temperature it minimises a convex loss; the temperature is searched
/// over `ln T` in `[ln 1e-2, ln 1e4]`, the bias over `[-1e3, 1e3]` nats.
/// Without unknown cases the bias is 0 and the temperature is
/// [`fit_temperature`]'s; `T = 1`, no bias, without any case.
pub fn fit_calibration(
    known: &[(Vec<f64>, usize)],
    unknown: &[(Vec<f64>, usize)],
    none_weight: f64,
) -> Calibration {
    let n = known.first().map_or(0, |(e, _)| e.len().saturating_sub(1)) as f64;
    if unknown.is_empty() || known.is_empty() {
        let cases = if known.is_empty() { unknown } else { known };
        let k = cases.first().map_or(0, |(e, _)| e.len().saturating_sub(1));
        return Calibration {
            track_weights: [1.0; TRACKS],
            temperature: fit_temperature(cases, &prior(k, Some(none_weight))),
            none_bias: 0.0,
            min_spread: None,
        };
    }
    let share = none_weight / (n + none_weight);
    let loss = |ln_t: f64, b: f64| {
        (1.0 - share) * calibration_loss(known, none_weight, ln_t, b)
            + share * calibration_loss(unknown, none_weight, ln_t, b)
    };
    let bias_at = |ln_t: f64| golden(-1e3, 1e3, 55, |b| loss(ln_t, b));
    let ln_t = golden(1e-2f64.ln(), 1e4f64.ln(), 40, |ln_t| {
        loss(ln_t, bias_at(ln_t))
    });
    Calibration {
        track_weights: [1.0; TRACKS],
        temperature: ln_t.exp(),
        none_bias: bias_at(ln_t),
        min_spread: None,
    }
}
