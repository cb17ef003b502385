//! Recognising the interaction (`sag eval --recognize`): grammars learned
//! per interaction from training recordings, a background grammar from all
//! of them, a descriptor ([`sag_infer::descriptor`], unless asked not to),
//! the online posterior of [`sag_infer::InteractionRecognizer`]
//! run over agent 1 of each test recording, and its accuracy against the
//! fraction of the interaction observed, the confusion matrices and the
//! reliability of its probabilities.

use std::collections::BTreeMap;

use rayon::prelude::*;
use sag_aog::Grammar;
use sag_infer::descriptor::DEFAULT_L2;
use sag_infer::{
    Belief, Calibration, Descriptor, InteractionConfig, InteractionRecognizer, NONE, TRACKS,
    biased_prior, combine, fit_calibration, fit_track_weights, held_out_loss, posterior,
    without_option,
};
use sag_learn::{ActionSizes, LearnConfig, Silent, learn};
use sag_skeleton::Sequence;
use sag_skeleton::clean::clean;
use serde::{Deserialize, Serialize};

use crate::EvalError;

/// The fractions of each test recording at which recognition is scored.
pub const FRACTIONS: [f64; 5] = [0.1, 0.25, 0.5, 0.75, 1.0];

/// The category of the background grammar (the "none of these" option).
pub const BACKGROUND: &str = NONE;

fn input(what: &str, why: impl std::fmt::Display) -> EvalError {
    EvalError::Input {
        what: what.to_owned(),
        why: why.to_string(),
    }
}

/// The atomic-action dictionary sizes of the grammars a recogniser
/// compares when the learner's configuration would choose them
/// ([`ActionSizes::Chosen`], the learner's default): one size for every
/// grammar. A grammar of more labels explains any motion better, and with
/// each interaction's sizes chosen by BIC (Wave Hands 12, the others 5)
/// the Wave Hands grammar won High Five and Shake Hands recordings and the
/// fitted log loss on the synthetic corpus rose above knowing nothing
/// (2.07 nats against ln 6 = 1.79; docs/evaluation.md).
pub const RECOGNITION_SIZES: [usize; 2] = [5, 5];

/// `cfg` with chosen dictionary sizes replaced by [`RECOGNITION_SIZES`];
/// fixed sizes are kept (the same for every grammar).
pub fn recognition_config(cfg: &LearnConfig) -> LearnConfig {
    let mut c = cfg.clone();
    if matches!(c.actions, ActionSizes::Chosen(_)) {
        c.actions = ActionSizes::Fixed(RECOGNITION_SIZES);
    }
    c
}

/// The grammars of a recogniser: one per interaction (by category, in
/// name order) and the background grammar (category [`BACKGROUND`]),
/// learned from [`background_sample`] with [`recognition_config`] of
/// `cfg`. In parallel.
pub fn learn_grammars(
    train: &BTreeMap<String, Vec<Sequence>>,
    cfg: &LearnConfig,
) -> Result<(Vec<Grammar>, Grammar), EvalError> {
    if train.is_empty() {
        return Err(input("training set", "no recordings"));
    }
    let cfg = &recognition_config(cfg);
    let pooled = background_sample(train);
    let mut jobs: Vec<(&str, &[Sequence])> = train
        .iter()
        .map(|(c, s)| (c.as_str(), s.as_slice()))
        .collect();
    jobs.push((BACKGROUND, pooled.as_slice()));
    let learned: Vec<Result<Grammar, EvalError>> = jobs
        .par_iter()
        .map(|(c, s)| {
            learn(c, s, cfg, &Silent)
                .map(|l| l.grammar)
                .map_err(|e| input(c, e))
        })
        .collect();
    let mut grammars = learned.into_iter().collect::<Result<Vec<_>, _>>()?;
    let background = grammars
        .pop()
        .ok_or_else(|| input("training set", "no background grammar"))?;
    Ok((grammars, background))
}

/// The descriptor of a recogniser ([`sag_infer::descriptor`]) fitted to
/// every recording of `train` (cleaned as the learner cleans them, see
/// [`prepared`]; grounded as `cfg` grounds), with the default penalty.
pub fn learn_descriptor(
    train: &BTreeMap<String, Vec<Sequence>>,
    learn_cfg: &LearnConfig,
    cfg: &InteractionConfig,
) -> Result<Descriptor, EvalError> {
    let cleaned: Vec<Sequence> = train
        .values()
        .flatten()
        .map(|s| prepared(s, learn_cfg))
        .collect::<Result<_, _>>()?;
    let refs: Vec<&Sequence> = cleaned.iter().collect();
    Descriptor::fit(&refs, &cfg.grounding, DEFAULT_L2).map_err(|e| input("descriptor", e))
}

/// A recogniser over `grammars`, `background` as "none of these", and the
/// descriptor when there is one.
pub fn recognizer(
    grammars: &[Grammar],
    background: &Grammar,
    descriptor: Option<&Descriptor>,
    cfg: &InteractionConfig,
) -> Result<InteractionRecognizer, EvalError> {
    let rec = InteractionRecognizer::new(grammars.to_vec(), Some(background.clone()), cfg)
        .map_err(|e| input("recogniser", e))?;
    match descriptor {
        Some(d) => rec
            .with_descriptor(d.clone())
            .map_err(|e| input("recogniser", e)),
        None => Ok(rec),
    }
}

/// The background grammar's recordings: as many as the median interaction
/// has, taken in turn from every interaction (the first of each, then the
/// second, ...), so that the background is learned from as much data as
/// any one interaction's grammar. Learned from everything pooled, it would
/// describe new people better than grammars learned from a few recordings
/// each do, and "none of these" would win every time.
pub fn background_sample(train: &BTreeMap<String, Vec<Sequence>>) -> Vec<Sequence> {
    let mut sizes: Vec<usize> = train.values().map(Vec::len).collect();
    sizes.sort_unstable();
    let want = sizes.get(sizes.len() / 2).copied().unwrap_or(0).max(1);
    let mut out = Vec::with_capacity(want);
    let longest = sizes.last().copied().unwrap_or(0);
    'fill: for k in 0..longest {
        for v in train.values() {
            if let Some(s) = v.get(k) {
                out.push(s.clone());
                if out.len() == want {
                    break 'fill;
                }
            }
        }
    }
    out
}

/// Agent 1 of `seq` cleaned as the learner cleans it: what the recogniser
/// is given, frame by frame.
pub fn prepared(seq: &Sequence, cfg: &LearnConfig) -> Result<Sequence, EvalError> {
    let mut s = seq.clone();
    clean(&mut s, &cfg.clean).map_err(|e| input(&seq.meta.name, e))?;
    Ok(s)
}

/// The recogniser's belief after each frame of `seq` (agent 1's, with
/// agent 2's as the recogniser's settings say; frames the grounding cannot
/// use are skipped; `seq` cleaned already), each at its own timestamp, as
/// `sag run --grammars` replays it, in seconds from the first frame (frame
/// `i` at `i / fps` where a recording has fewer timestamps than frames).
/// The recogniser is reset first.
pub fn timeline(rec: &mut InteractionRecognizer, seq: &Sequence) -> Result<Vec<Belief>, EvalError> {
    rec.reset();
    let mut out = Vec::with_capacity(seq.len());
    for (i, sk) in seq.agent1.iter().enumerate() {
        let t = match (seq.timestamps.get(i), seq.timestamps.first()) {
            (Some(t), Some(t0)) => t - t0,
            _ => i as f64 / seq.fps,
        };
        if let Ok(b) = rec.push(t, sk, seq.agent2.get(i)) {
            out.push(b.clone());
        }
    }
    if out.is_empty() {
        return Err(input(
            &seq.meta.name,
            "no frame of agent 1 could be grounded",
        ));
    }
    Ok(out)
}

/// The belief once `fraction` of the recording has been seen (its frame
/// `ceil(fraction * n) - 1`, at least the first).
pub fn at_fraction(beliefs: &[Belief], fraction: f64) -> Option<&Belief> {
    let n = beliefs.len();
    if n == 0 {
        return None;
    }
    let k = ((fraction * n as f64).ceil() as usize).clamp(1, n) - 1;
    beliefs.get(k)
}

/// One test recording's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileResult {
    /// The recording.
    pub source: String,
    /// Its interaction.
    pub truth: String,
    /// The option recognised at each of [`FRACTIONS`].
    pub recognized: Vec<String>,
    /// The probability of each option at the end.
    pub probabilities: BTreeMap<String, f64>,
}

/// One bin of the reliability diagram.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReliabilityBin {
    /// The bin's range of the top probability.
    pub range: [f64; 2],
    /// Beliefs in the bin.
    pub count: usize,
    /// Their mean top probability.
    pub confidence: f64,
    /// How often their top option was right.
    pub accuracy: f64,
}

/// What `sag eval --recognize` measures (`recognition.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecognitionResults {
    /// The options, in the order of the confusion matrices' rows and
    /// columns (the interactions, then `none`).
    pub options: Vec<String>,
    /// The temperature used.
    pub temperature: f64,
    /// The background's bias used, nats.
    pub none_bias: f64,
    /// The tracks' weights used (agent 1's actions, agent 2's, the pair's
    /// joint sub-tasks, the descriptor's).
    pub track_weights: [f64; TRACKS],
    /// The terms' narrowest spread used ([`InteractionConfig::min_spread`];
    /// `None`: as learned).
    pub min_spread: Option<f64>,
    /// [`FRACTIONS`].
    pub fractions: Vec<f64>,
    /// Per fraction, the share of test recordings recognised right.
    pub accuracy: Vec<f64>,
    /// Chance: one over the number of interactions.
    pub chance: f64,
    /// Per fraction, `[truth][recognised]` counts.
    pub confusion: Vec<Vec<Vec<usize>>>,
    /// The reliability of the top probability over every fraction's
    /// belief, ten bins.
    pub reliability: Vec<ReliabilityBin>,
    /// Expected calibration error: the bins' `|accuracy - confidence|`
    /// weighted by their counts.
    pub expected_calibration_error: f64,
    /// Mean log loss of the true interaction at each fraction (nats).
    pub log_loss: Vec<f64>,
    /// Per fraction, the share of test recordings answered "none" when
    /// their own interaction's grammar is left out of the set (the person
    /// does none of the robot's interactions; empty with one grammar).
    pub none_when_unknown: Vec<f64>,
    /// Per fraction, the mean log loss of "none" then (nats).
    pub none_log_loss: Vec<f64>,
    /// Per test recording.
    pub files: Vec<FileResult>,
}

/// Evidence cases: per option each track's evidence ([`Belief::tracks`];
/// "none" last), and the index of the true option.
pub type TrackCases = Vec<(Vec<[f64; TRACKS]>, usize)>;

/// The evidence cases of `held_out` (labelled by category, cleaned) under
/// a recogniser over `grammars`, `background` and `descriptor`: at every fraction of
/// [`FRACTIONS`] of each recording, its options' evidence per track
/// ("none" last) and the index of its true interaction, and, with two grammars or more,
/// the same evidence with the true interaction's grammar left out and
/// "none" the truth ([`without_option`]; one option fewer). Recordings of other
/// interactions are left out.
pub fn cases_on(
    grammars: &[Grammar],
    background: &Grammar,
    descriptor: Option<&Descriptor>,
    held_out: &[Sequence],
    cfg: &InteractionConfig,
) -> Result<TrackCases, EvalError> {
    let rec = recognizer(grammars, background, descriptor, cfg)?;
    let names = rec.names().to_vec();
    let open_set = grammars.len() >= 2;
    let cases: Vec<TrackCases> = held_out
        .par_iter()
        .map(|seq| -> Result<TrackCases, EvalError> {
            let Some(truth) = names.iter().position(|n| *n == seq.meta.category) else {
                return Ok(Vec::new());
            };
            let mut rec = rec.clone();
            let beliefs = timeline(&mut rec, seq)?;
            let mut out = Vec::new();
            for b in FRACTIONS.iter().filter_map(|&f| at_fraction(&beliefs, f)) {
                if open_set {
                    let e = without_option(&b.tracks, truth);
                    let none = e.len() - 1;
                    out.push((e, none));
                }
                out.push((b.tracks.clone(), truth));
            }
            Ok(out)
        })
        .collect::<Result<_, _>>()?;
    Ok(cases.into_iter().flatten().collect())
}

/// What [`fit_cross_validated`] fits besides the temperature and the
/// descriptor's weight (by default nothing: the grammars' tracks weigh 1
/// each and the background has no bias).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct Calibrate {
    /// The weights of the grammars' three tracks' evidence besides the
    /// descriptor's ([`sag_infer::fit_track_weights`], on the recordings of
    /// the grammars' interactions).
    pub track_weights: bool,
    /// The background's bias, on those recordings and on the same with
    /// their own grammar left out ("none" right), weighed by how often the
    /// prior says people do none of the interactions
    /// ([`sag_infer::fit_calibration`]).
    pub none_bias: bool,
    /// Whether the recogniser goes without a descriptor (the grammars'
    /// evidence alone; by default a descriptor is learned with the grammars
    /// and its weight fitted).
    pub no_descriptor: bool,
}

impl Calibrate {
    /// The temperature and what is asked for (`Calibrate::default()`: the
    /// temperature alone).
    pub fn new(track_weights: bool, none_bias: bool) -> Self {
        Calibrate {
            track_weights,
            none_bias,
            no_descriptor: false,
        }
    }

    /// The same, without a descriptor when `no` says so.
    pub fn without_descriptor(mut self, no: bool) -> Self {
        self.no_descriptor = no;
        self
    }
}

/// The spreads [`HeldOut::fit`] chooses [`InteractionConfig::min_spread`]
/// from: the grammars' own terms, and terms no narrower than 0.1 to 1
/// (radians, or relative).
pub const SPREADS: [Option<f64>; 7] = [
    None,
    Some(0.1),
    Some(0.2),
    Some(0.35),
    Some(0.5),
    Some(0.7),
    Some(1.0),
];

/// The held-out evidence of two-fold cross-validation on the training
/// recordings: each interaction's recordings split in two by their order,
/// grammars (and a background) learned on one half score the other
/// ([`cases_on`]), at the spreads of a grid ([`SPREADS`]), each scored
/// when it is first asked for and kept.
#[derive(Debug, Clone)]
pub struct HeldOut {
    /// Per fold, the grammars, background and descriptor (if asked for)
    /// learned on one half, and the other half, prepared (none for cases
    /// given ready).
    folds: Vec<Fold>,
    /// The recogniser's settings the cases are scored with (but the
    /// spread).
    cfg: InteractionConfig,
    /// Interactions of the training set.
    interactions: usize,
    /// The spreads, in the order the fit walks them.
    grid: Vec<Option<f64>>,
    /// Per spread of `grid`, its cases once scored.
    scored: Vec<std::sync::OnceLock<SpreadCases>>,
    /// The prior weight of "none" the cases were scored for.
    pub none_weight: f64,
}

/// One fold of [`HeldOut`].
type Fold = (Vec<Grammar>, Grammar, Option<Descriptor>, Vec<Sequence>);

/// A spread in words: `as learned` or `at least 0.35`.
pub fn spread_words(s: Option<f64>) -> String {
    s.map_or_else(|| "as learned".to_owned(), |s| format!("at least {s}"))
}

/// The held-out cases at one spread.
#[derive(Debug, Clone, PartialEq)]
pub struct SpreadCases {
    /// [`InteractionConfig::min_spread`] they were scored at.
    pub min_spread: Option<f64>,
    /// Each recording under every grammar, its interaction the truth.
    pub known: TrackCases,
    /// Each recording with its own grammar left out, "none" the truth.
    pub unknown: TrackCases,
}

impl SpreadCases {
    /// The calibration `what` asks for on these cases, and the held-out
    /// loss it leaves ([`sag_infer::held_out_loss`], what it minimised).
    pub fn fit(&self, what: Calibrate, none_weight: f64) -> (Calibration, f64) {
        // The descriptor's weight is always fitted (its log-probabilities
        // are in nats of another measure than the grammars' evidence); the
        // grammars' agent 2 and pair tracks when asked.
        let free: &[usize] = if what.track_weights { &[1, 2, 3] } else { &[3] };
        let w = fit_track_weights(&self.known, none_weight, free);
        let weighed = |cases: &TrackCases| -> Vec<(Vec<f64>, usize)> {
            cases.iter().map(|(e, t)| (combine(e, &w), *t)).collect()
        };
        let known = weighed(&self.known);
        let unknown = if what.none_bias {
            weighed(&self.unknown)
        } else {
            Vec::new()
        };
        let mut c = fit_calibration(&known, &unknown, none_weight);
        c.track_weights = w;
        c.min_spread = self.min_spread;
        let loss = held_out_loss(&known, &unknown, none_weight, &c);
        (c, loss)
    }
}

impl HeldOut {
    /// Cases scored already, one [`SpreadCases`] per spread, in the order
    /// the fit walks them.
    pub fn from_cases(spreads: Vec<SpreadCases>, none_weight: f64) -> Self {
        HeldOut {
            folds: Vec::new(),
            cfg: InteractionConfig::default(),
            interactions: 0,
            grid: spreads.iter().map(|s| s.min_spread).collect(),
            scored: spreads.into_iter().map(std::sync::OnceLock::from).collect(),
            none_weight,
        }
    }

    /// The spreads, in the order the fit walks them.
    pub fn grid(&self) -> &[Option<f64>] {
        &self.grid
    }

    /// How many spreads have been scored so far.
    pub fn scored(&self) -> usize {
        self.scored.iter().filter(|c| c.get().is_some()).count()
    }

    /// The cases at the `i`-th spread of the grid, scored now if they were
    /// not yet.
    fn cases(&self, i: usize) -> Result<&SpreadCases, EvalError> {
        let cell = self
            .scored
            .get(i)
            .ok_or_else(|| input("held-out cases", format!("no spread {i}")))?;
        if let Some(c) = cell.get() {
            return Ok(c);
        }
        let mut at = self.cfg.clone();
        at.min_spread = self.grid[i];
        let mut cases = Vec::new();
        for (grammars, background, descriptor, scored) in &self.folds {
            cases.extend(cases_on(
                grammars,
                background,
                descriptor.as_ref(),
                scored,
                &at,
            )?);
        }
        // A known case weighs every interaction and "none"; an unknown one
        // has one interaction fewer.
        let (unknown, known) = cases
            .into_iter()
            .partition(|(e, _)| e.len() == self.interactions);
        let _ = cell.set(SpreadCases {
            min_spread: self.grid[i],
            known,
            unknown,
        });
        cell.get()
            .ok_or_else(|| input("held-out cases", "could not keep them"))
    }

    /// The cases at the spread `min_spread` (scored now if they were not
    /// yet), or `None` when it is not on the grid.
    pub fn at(&self, min_spread: Option<f64>) -> Result<Option<&SpreadCases>, EvalError> {
        match self.grid.iter().position(|s| *s == min_spread) {
            Some(i) => self.cases(i).map(Some),
            None => Ok(None),
        }
    }

    /// The calibration `what` asks for at the spread of the grid whose
    /// calibration leaves the lowest held-out loss ([`SpreadCases::fit`]:
    /// per spread the tracks' weights if asked, on the known cases, else 1
    /// each; then with the tracks so weighted the temperature, and the
    /// background's bias if asked). The grid is walked downhill from its
    /// middle: towards the first neighbour that is better, as long as the
    /// next is better still; the loss over the grid was unimodal in every
    /// case measured (docs/evaluation.md), and then the walk finds its
    /// minimum, scoring three or four spreads of seven. Without spreads,
    /// the temperature 1 and the grammars' own terms.
    pub fn fit(&self, what: Calibrate) -> Result<Calibration, EvalError> {
        let n = self.grid.len();
        if n == 0 {
            return Ok(fit_calibration(&[], &[], self.none_weight));
        }
        let at = |i: usize| -> Result<(Calibration, f64), EvalError> {
            Ok(self.cases(i)?.fit(what, self.none_weight))
        };
        let mut best = at(n / 2)?;
        for step in [-1isize, 1] {
            let mut moved = false;
            let mut j = (n / 2) as isize + step;
            while let Some(i) = usize::try_from(j).ok().filter(|&i| i < n) {
                let c = at(i)?;
                if c.1 >= best.1 {
                    break;
                }
                best = c;
                moved = true;
                j += step;
            }
            if moved {
                break;
            }
        }
        Ok(best.0)
    }
}

/// [`HeldOut`] of `train` at the spreads of [`SPREADS`] (`cfg`'s own
/// spread is not used; the grammars, and with `describe` a descriptor, are
/// learned once per fold, the cases scored as the fit asks for them).
/// Every interaction needs at least two recordings.
pub fn held_out(
    train: &BTreeMap<String, Vec<Sequence>>,
    learn_cfg: &LearnConfig,
    cfg: &InteractionConfig,
    describe: bool,
) -> Result<HeldOut, EvalError> {
    if let Some((c, _)) = train.iter().find(|(_, v)| v.len() < 2) {
        return Err(input(
            c,
            "fitting the calibration needs at least two training recordings of each interaction",
        ));
    }
    let mut folds = Vec::new();
    for fold in 0..2 {
        let half = |keep: usize| -> BTreeMap<String, Vec<Sequence>> {
            train
                .iter()
                .map(|(c, v)| {
                    let part = v
                        .iter()
                        .enumerate()
                        .filter(|(i, _)| i % 2 == keep)
                        .map(|(_, s)| s.clone())
                        .collect();
                    (c.clone(), part)
                })
                .collect()
        };
        let (fit, score) = (half(fold), half(1 - fold));
        let (grammars, background) = learn_grammars(&fit, learn_cfg)?;
        let descriptor = if describe {
            Some(learn_descriptor(&fit, learn_cfg, cfg)?)
        } else {
            None
        };
        let scored: Vec<Sequence> = score
            .values()
            .flatten()
            .map(|s| prepared(s, learn_cfg))
            .collect::<Result<_, _>>()?;
        folds.push((grammars, background, descriptor, scored));
    }
    Ok(HeldOut {
        folds,
        cfg: cfg.clone(),
        interactions: train.len(),
        grid: SPREADS.to_vec(),
        scored: SPREADS.iter().map(|_| std::sync::OnceLock::new()).collect(),
        none_weight: cfg.none_weight,
    })
}

/// The calibration `what` asks for, by two-fold cross-validation on the
/// training recordings ([`held_out`], [`HeldOut::fit`]), so that it is
/// chosen on recordings the grammars did not see.
pub fn fit_cross_validated(
    train: &BTreeMap<String, Vec<Sequence>>,
    learn_cfg: &LearnConfig,
    cfg: &InteractionConfig,
    describe: bool,
    what: Calibrate,
) -> Result<Calibration, EvalError> {
    held_out(train, learn_cfg, cfg, describe)?.fit(what)
}

/// What a recogniser believed of each test recording at each of
/// [`FRACTIONS`] and at its end ([`test_beliefs`]): the costly part of
/// [`evaluate_recognition`], kept so that [`score_beliefs`] can score it
/// under other temperatures, biases and track weights (the evidence of
/// each track depends only on the grammars and their spread).
#[derive(Debug, Clone)]
pub struct TestBeliefs {
    options: Vec<String>,
    interactions: usize,
    min_spread: Option<f64>,
    files: Vec<BelievedFile>,
}

/// One recording of [`TestBeliefs`]: its name, its interaction, that
/// interaction's index, the beliefs at the fractions and at the end.
type BelievedFile = (String, String, usize, Vec<Belief>, Option<Belief>);

impl TestBeliefs {
    /// The spread the evidence was scored at.
    pub fn min_spread(&self) -> Option<f64> {
        self.min_spread
    }

    /// Per recording, its name, the recogniser's own beliefs at the
    /// fractions and at its end.
    pub fn files(&self) -> impl Iterator<Item = (&str, &[Belief], Option<&Belief>)> {
        self.files
            .iter()
            .map(|(name, _, _, at, last)| (name.as_str(), at.as_slice(), last.as_ref()))
    }
}

/// The beliefs of a recogniser over `grammars`, `background` and
/// `descriptor` with `cfg` on every recording of `test` (labelled by
/// category; cleaned already, see [`prepared`]), in parallel.
pub fn test_beliefs(
    grammars: &[Grammar],
    background: &Grammar,
    descriptor: Option<&Descriptor>,
    test: &[Sequence],
    cfg: &InteractionConfig,
) -> Result<TestBeliefs, EvalError> {
    let rec = recognizer(grammars, background, descriptor, cfg)?;
    let options = rec.names().to_vec();
    let files = test
        .par_iter()
        .map(|seq| -> Result<_, EvalError> {
            let truth = options
                .iter()
                .position(|n| *n == seq.meta.category)
                .ok_or_else(|| {
                    input(
                        &seq.meta.name,
                        format!("its interaction {:?} has no grammar", seq.meta.category),
                    )
                })?;
            let mut rec = rec.clone();
            let beliefs = timeline(&mut rec, seq)?;
            let at: Vec<Belief> = FRACTIONS
                .iter()
                .filter_map(|&f| at_fraction(&beliefs, f).cloned())
                .collect();
            let last = beliefs.last().cloned();
            Ok((
                seq.meta.name.clone(),
                seq.meta.category.clone(),
                truth,
                at,
                last,
            ))
        })
        .collect::<Result<_, _>>()?;
    Ok(TestBeliefs {
        options,
        interactions: grammars.len(),
        min_spread: cfg.min_spread,
        files,
    })
}

/// Recognition of every recording of `test` (labelled by category; cleaned
/// already, see [`prepared`]) by a recogniser over `grammars`,
/// `background` and `descriptor`, scored at each of [`FRACTIONS`]:
/// [`score_beliefs`] of [`test_beliefs`].
pub fn evaluate_recognition(
    grammars: &[Grammar],
    background: &Grammar,
    descriptor: Option<&Descriptor>,
    test: &[Sequence],
    cfg: &InteractionConfig,
) -> Result<RecognitionResults, EvalError> {
    score_beliefs(
        &test_beliefs(grammars, background, descriptor, test, cfg)?,
        cfg,
    )
}

/// The results of `beliefs` under `cfg`'s temperature, background bias
/// and track weights: each belief's probabilities and answer computed
/// again from its tracks' evidence, as the recogniser computes them.
/// Refused when `cfg`'s spread is not the one the evidence was scored at.
pub fn score_beliefs(
    beliefs: &TestBeliefs,
    cfg: &InteractionConfig,
) -> Result<RecognitionResults, EvalError> {
    if cfg.min_spread != beliefs.min_spread {
        return Err(input(
            "recognition",
            format!(
                "the evidence was scored with the terms' spread {}, not {}",
                spread_words(beliefs.min_spread),
                spread_words(cfg.min_spread)
            ),
        ));
    }
    let options = beliefs.options.clone();
    let k = options.len();
    let interactions = beliefs.interactions;
    let ln_prior = biased_prior(interactions, Some(cfg.none_weight), cfg.none_bias);
    let again = |b: &Belief| -> Belief {
        Belief::from_tracks(
            b.t,
            b.tracks.clone(),
            &cfg.track_weights,
            &ln_prior,
            cfg.temperature,
        )
    };
    let per_file: Vec<(FileResult, Vec<Belief>, usize)> = beliefs
        .files
        .iter()
        .map(|(source, truth_name, truth, at, last)| {
            let at: Vec<Belief> = at.iter().map(again).collect();
            let last = last.as_ref().map(again);
            let file = FileResult {
                source: source.clone(),
                truth: truth_name.clone(),
                recognized: at.iter().map(|b| options[b.best].clone()).collect(),
                probabilities: last
                    .map(|b| options.iter().cloned().zip(b.probabilities).collect())
                    .unwrap_or_default(),
            };
            (file, at, *truth)
        })
        .collect();
    let m = FRACTIONS.len();
    // Each belief again without the truth's grammar: the others' evidence
    // is their own, so this is what a recogniser without it would say.
    let open_set = interactions >= 2;
    let ln_prior_without = biased_prior(
        interactions.saturating_sub(1),
        Some(cfg.none_weight),
        cfg.none_bias,
    );
    let (mut none_when_unknown, mut none_log_loss) = (vec![0.0; m], vec![0.0; m]);
    if open_set {
        for (_, at, truth) in &per_file {
            for (i, b) in at.iter().enumerate() {
                let p = posterior(
                    &combine(&without_option(&b.tracks, *truth), &cfg.track_weights),
                    &ln_prior_without,
                    cfg.temperature,
                );
                let none = p.len() - 1;
                // The first option of highest probability wins, as in a
                // belief: "none", the last, only when above every other.
                let wins = p[..none].iter().all(|&q| q < p[none]);
                none_when_unknown[i] += f64::from(u8::from(wins));
                none_log_loss[i] -= p[none].max(1e-300).ln();
            }
        }
    } else {
        none_when_unknown.clear();
        none_log_loss.clear();
    }
    let mut confusion = vec![vec![vec![0usize; k]; k]; m];
    let mut log_loss = vec![0.0; m];
    let mut tops: Vec<(f64, bool)> = Vec::new();
    for (_, at, truth) in &per_file {
        for (i, b) in at.iter().enumerate() {
            confusion[i][*truth][b.best] += 1;
            log_loss[i] -= b.probabilities[*truth].max(1e-300).ln();
            tops.push((b.probabilities[b.best], b.best == *truth));
        }
    }
    let n = per_file.len().max(1) as f64;
    for l in log_loss
        .iter_mut()
        .chain(&mut none_when_unknown)
        .chain(&mut none_log_loss)
    {
        *l /= n;
    }
    let accuracy = confusion
        .iter()
        .map(|c| (0..k).map(|i| c[i][i]).sum::<usize>() as f64 / n)
        .collect();
    let reliability: Vec<ReliabilityBin> = (0..10)
        .map(|b| {
            let (lo, hi) = (b as f64 / 10.0, (b + 1) as f64 / 10.0);
            let inside: Vec<&(f64, bool)> = tops
                .iter()
                .filter(|(p, _)| *p >= lo && (*p < hi || (b == 9 && *p <= hi)))
                .collect();
            let count = inside.len();
            let c = count.max(1) as f64;
            ReliabilityBin {
                range: [lo, hi],
                count,
                confidence: inside.iter().map(|(p, _)| p).sum::<f64>() / c,
                accuracy: inside.iter().filter(|(_, ok)| *ok).count() as f64 / c,
            }
        })
        .collect();
    let total = tops.len().max(1) as f64;
    let ece = reliability
        .iter()
        .map(|b| b.count as f64 / total * (b.accuracy - b.confidence).abs())
        .sum();
    Ok(RecognitionResults {
        chance: 1.0 / interactions.max(1) as f64,
        options,
        temperature: cfg.temperature,
        none_bias: cfg.none_bias,
        track_weights: cfg.track_weights,
        min_spread: cfg.min_spread,
        fractions: FRACTIONS.to_vec(),
        accuracy,
        confusion,
        reliability,
        expected_calibration_error: ece,
        log_loss,
        none_when_unknown,
        none_log_loss,
        files: per_file.into_iter().map(|(f, _, _)| f).collect(),
    })
}

/// `recognition.md`: accuracy against the fraction observed, and the
/// confusion matrices at half and at the whole recording.
pub fn markdown(r: &RecognitionResults) -> String {
    let mut s = String::new();
    s.push_str("| observed | ");
    s.push_str(
        &r.fractions
            .iter()
            .map(|f| format!("{:.0} %", f * 100.0))
            .collect::<Vec<_>>()
            .join(" | "),
    );
    s.push_str(" |\n|---|");
    s.push_str(&"---:|".repeat(r.fractions.len()));
    let row = |label: &str, values: &[f64], digits: usize| -> String {
        let cells: Vec<String> = values.iter().map(|v| format!("{v:.digits$}")).collect();
        format!("\n| {label} | {}", cells.join(" | "))
    };
    s.push_str(&row("accuracy", &r.accuracy, 3));
    s.push_str(" |");
    s.push_str(&row("log loss (nats)", &r.log_loss, 2));
    if !r.none_when_unknown.is_empty() {
        s.push_str(" |");
        s.push_str(&row(
            "\"none\" with its own grammar left out",
            &r.none_when_unknown,
            3,
        ));
        s.push_str(" |");
        s.push_str(&row("its log loss (nats)", &r.none_log_loss, 2));
    }
    s.push_str(&format!(
        " |\n\n{} test recordings; chance {:.3}; terms' spread {}; track weights {:.2} / {:.2} / {:.2}; temperature {:.1}; background bias {:.1} nats; expected calibration error {:.3}.\n",
        r.files.len(),
        r.chance,
        spread_words(r.min_spread),
        r.track_weights[0],
        r.track_weights[1],
        r.track_weights[2],
        r.temperature,
        r.none_bias,
        r.expected_calibration_error
    ));
    for (i, f) in r.fractions.iter().enumerate() {
        if (*f - 0.5).abs() > 1e-9 && (*f - 1.0).abs() > 1e-9 {
            continue;
        }
        s.push_str(&format!(
            "\nConfusion at {:.0} % (rows: truth, columns: recognised)\n\n| | {} |\n|---|{}\n",
            f * 100.0,
            r.options.join(" | "),
            "---:|".repeat(r.options.len())
        ));
        for (t, row) in r.confusion[i].iter().enumerate() {
            if row.iter().sum::<usize>() == 0 {
                continue;
            }
            s.push_str(&format!(
                "| {} | {} |\n",
                r.options[t],
                row.iter()
                    .map(|c| c.to_string())
                    .collect::<Vec<_>>()
                    .join(" | ")
            ));
        }
    }
    s
}

/// Writes `recognition.json`, `recognition.md` and `recognition.svg`
/// (accuracy against the fraction observed, with chance) into `dir`, each
/// whole or not at all.
pub fn write(r: &RecognitionResults, dir: &std::path::Path) -> Result<(), EvalError> {
    let io = |path: &std::path::Path, e: String| EvalError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    };
    let json = serde_json::to_string_pretty(r).map_err(|e| io(dir, e.to_string()))?;
    for (name, text) in [("recognition.json", json), ("recognition.md", markdown(r))] {
        let path = dir.join(name);
        sag_run::write_text(&path, &text).map_err(|e| io(&path, e.to_string()))?;
    }
    let path = dir.join("recognition.svg");
    sag_run::write_atomic(&path, |p| crate::plot::recognition(r, p))
        .map_err(|e| io(&path, e.to_string()))
}
