//! Which interaction is the human starting: the online posterior over
//! learned grammars, measured on SBU's eight classes (actors s01-s03 train,
//! s04-s05 test) and on the synthetic corpus's five interactions.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::print_stderr
)]

use std::collections::BTreeMap;
use std::path::Path;

use sag_eval::recognition::{
    Calibrate, HeldOut, RecognitionResults, TestBeliefs, evaluate_recognition, fit_cross_validated,
    held_out, learn_descriptor, learn_grammars, prepared, recognizer, score_beliefs, test_beliefs,
    timeline,
};
use sag_infer::InteractionConfig;
use sag_learn::LearnConfig;
use sag_skeleton::Sequence;
use sag_skeleton::datasets::sbu;

fn fixtures(dir: &str) -> Vec<Sequence> {
    sbu::read(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../fixtures")
            .join(dir),
    )
    .unwrap()
}

/// Every shipped SBU recording: those of actors s01-s03 only (train) and
/// those with s04 or s05 (test).
fn sbu_split() -> (BTreeMap<String, Vec<Sequence>>, Vec<Sequence>) {
    let mut train: BTreeMap<String, Vec<Sequence>> = BTreeMap::new();
    let mut test = Vec::new();
    for s in fixtures("sbu").into_iter().chain(fixtures("sbu-more")) {
        let set = s.meta.name.split('/').next().unwrap_or_default().to_owned();
        if set.contains("s04") || set.contains("s05") {
            test.push(s);
        } else {
            train.entry(s.meta.category.clone()).or_default().push(s);
        }
    }
    (train, test)
}

fn show(what: &str, r: &RecognitionResults) {
    eprintln!(
        "{what}: spread {:?}, w {:.2?}, T = {:.3}, bias {:.2}, accuracy at {:?} = {:?} (chance {:.3}), log loss {:?}, ECE {:.3}, none when unknown {:?}, its log loss {:?}",
        r.min_spread,
        r.track_weights,
        r.temperature,
        r.none_bias,
        r.fractions,
        r.accuracy
            .iter()
            .map(|a| (a * 1000.0).round() / 1000.0)
            .collect::<Vec<_>>(),
        r.chance,
        r.log_loss
            .iter()
            .map(|a| (a * 100.0).round() / 100.0)
            .collect::<Vec<_>>(),
        r.expected_calibration_error,
        r.none_when_unknown
            .iter()
            .map(|a| (a * 1000.0).round() / 1000.0)
            .collect::<Vec<_>>(),
        r.none_log_loss
            .iter()
            .map(|a| (a * 100.0).round() / 100.0)
            .collect::<Vec<_>>(),
    );
    eprintln!("options {:?}", r.options);
    for row in r.confusion.last().unwrap() {
        eprintln!("  {row:?}");
    }
}

/// The synthetic corpus: 8 training recordings per interaction from
/// Sec. VIII's training split, 6 test recordings from its test split.
fn synthetic_split() -> (BTreeMap<String, Vec<Sequence>>, Vec<Sequence>) {
    use sag_synth::{Category, RecordingId, SynthConfig, generate, protocol_split};
    let mut train: BTreeMap<String, Vec<Sequence>> = BTreeMap::new();
    let mut test = Vec::new();
    let pick = |v: &[RecordingId], n: usize| -> Vec<RecordingId> {
        let n = n.min(v.len());
        (0..n).map(|k| v[k * v.len() / n]).collect()
    };
    for c in Category::ALL {
        let (tr, te) = protocol_split(c);
        for (c2, s, i) in pick(&tr, 8) {
            let seq = generate(c2, s, i, 2017, &SynthConfig::default()).unwrap();
            train.entry(c.name().to_owned()).or_default().push(seq);
        }
        for (c2, s, i) in pick(&te, 6) {
            test.push(generate(c2, s, i, 2017, &SynthConfig::default()).unwrap());
        }
    }
    (train, test)
}

/// Grammars learned from a training set and the recogniser's settings
/// with the temperature fitted by cross-validation on it.
struct Learned {
    grammars: Vec<sag_aog::Grammar>,
    background: sag_aog::Grammar,
    /// The descriptor (none with `SAG_NO_DESCRIPTOR` set: the grammars'
    /// evidence alone, for docs/evaluation.md's comparison).
    descriptor: Option<sag_infer::Descriptor>,
    cfg: InteractionConfig,
    learn: LearnConfig,
    /// The cross-validation's held-out evidence.
    held: HeldOut,
}

impl Learned {
    /// A recogniser over what was learned, set by `cfg`.
    fn recognizer(&self, cfg: &InteractionConfig) -> sag_infer::InteractionRecognizer {
        recognizer(
            &self.grammars,
            &self.background,
            self.descriptor.as_ref(),
            cfg,
        )
        .unwrap()
    }

    /// What a recogniser over what was learned, set by `cfg`, believed of
    /// each prepared test recording.
    fn beliefs(&self, test: &[Sequence], cfg: &InteractionConfig) -> TestBeliefs {
        test_beliefs(
            &self.grammars,
            &self.background,
            self.descriptor.as_ref(),
            test,
            cfg,
        )
        .unwrap()
    }

    /// The test recordings prepared as the learner prepares its own.
    fn prepare(&self, test: &[Sequence]) -> Vec<Sequence> {
        test.iter()
            .map(|s| prepared(s, &self.learn).unwrap())
            .collect()
    }

    /// Scores the prepared test recordings with `calibrate` fitted on the
    /// held-out evidence instead of the temperature alone: the fit, the
    /// settings it gives, and the results, shown under `what`. `beliefs`,
    /// the test recordings' evidence at some spread, is scored again when
    /// the fit keeps that spread (the recogniser is run again otherwise).
    fn evaluate_fitted(
        &self,
        what: &str,
        test: &[Sequence],
        beliefs: &TestBeliefs,
        calibrate: Calibrate,
    ) -> (
        sag_infer::Calibration,
        InteractionConfig,
        RecognitionResults,
    ) {
        let fitted = self.held.fit(calibrate).unwrap();
        let mut cfg = self.cfg.clone();
        fitted.apply(&mut cfg);
        let r = if cfg.min_spread == beliefs.min_spread() {
            score_beliefs(beliefs, &cfg).unwrap()
        } else {
            score_beliefs(&self.beliefs(test, &cfg), &cfg).unwrap()
        };
        show(what, &r);
        (fitted, cfg, r)
    }
}

/// Whether the recognisers of these tests have a descriptor (not with
/// `SAG_NO_DESCRIPTOR` set, for docs/evaluation.md's comparison), and the
/// descriptor of `train` if so.
fn descriptor_of(
    train: &BTreeMap<String, Vec<Sequence>>,
    learn: &LearnConfig,
    cfg: &InteractionConfig,
) -> (bool, Option<sag_infer::Descriptor>) {
    let describe = std::env::var("SAG_NO_DESCRIPTOR").is_err();
    (
        describe,
        describe.then(|| learn_descriptor(train, learn, cfg).unwrap()),
    )
}

fn learned(train: &BTreeMap<String, Vec<Sequence>>) -> Learned {
    let learn = LearnConfig::default();
    let (grammars, background) = learn_grammars(train, &learn).unwrap();
    let mut cfg = InteractionConfig::default();
    let (describe, descriptor) = descriptor_of(train, &learn, &cfg);
    let held = held_out(train, &learn, &cfg, describe).unwrap();
    let fitted = held.fit(Calibrate::default()).unwrap();
    assert_eq!(fitted.none_bias, 0.0);
    fitted.apply(&mut cfg);
    Learned {
        grammars,
        background,
        descriptor,
        cfg,
        learn,
        held,
    }
}

/// The synthetic split's test recordings and what was learned from its
/// training recordings, once for every test of this file.
struct Synthetic {
    test: Vec<Sequence>,
    learned: Learned,
}

fn synthetic() -> &'static Synthetic {
    static ONCE: std::sync::OnceLock<Synthetic> = std::sync::OnceLock::new();
    ONCE.get_or_init(|| {
        let (train, test) = synthetic_split();
        Synthetic {
            learned: learned(&train),
            test,
        }
    })
}

/// Scores the prepared test set under what was learned, at T = 1 and at
/// the fitted T (the recogniser run once: the evidence does not depend on
/// the temperature), and returns the evidence for other calibrations.
fn measure(
    what: &str,
    l: &Learned,
    test: &[Sequence],
) -> (RecognitionResults, RecognitionResults, TestBeliefs) {
    let beliefs = l.beliefs(test, &l.cfg);
    let mut raw_cfg = l.cfg.clone();
    raw_cfg.temperature = 1.0;
    raw_cfg.none_bias = 0.0;
    let raw = score_beliefs(&beliefs, &raw_cfg).unwrap();
    show(&format!("{what}, T = 1"), &raw);
    let fitted = score_beliefs(&beliefs, &l.cfg).unwrap();
    show(&format!("{what}, fitted"), &fitted);
    (raw, fitted, beliefs)
}

/// What every evaluation must show: from half of each recording on, at
/// least `right_from_half` recognised right; the probabilities are distributions,
/// the tempered ones are on average over the fractions better than knowing
/// nothing and at least twice as well calibrated as the raw ones, the
/// temperature changes no answer (every option has the same prior), and
/// "none of these" means something.
fn common_checks(raw: &RecognitionResults, fitted: &RecognitionResults, right_from_half: f64) {
    for (i, (f, a)) in fitted.fractions.iter().zip(&fitted.accuracy).enumerate() {
        // The accuracy is the share of files whose answer is their label.
        let right = fitted
            .files
            .iter()
            .filter(|x| x.recognized[i] == x.truth)
            .count();
        assert!((a - right as f64 / fitted.files.len() as f64).abs() < 1e-12);
        if *f >= 0.5 {
            assert!(
                *a >= right_from_half,
                "accuracy {a} at {f} of the interaction"
            );
        }
    }
    for f in &fitted.files {
        let sum: f64 = f.probabilities.values().sum();
        assert!((sum - 1.0).abs() < 1e-9, "{}: {sum}", f.source);
    }
    let uniform = (fitted.options.len() as f64).ln();
    let mean = fitted.log_loss.iter().sum::<f64>() / fitted.log_loss.len() as f64;
    assert!(
        mean < uniform,
        "mean log loss {mean} against {uniform} for knowing nothing"
    );
    assert!(
        fitted.expected_calibration_error < 0.5 * raw.expected_calibration_error,
        "calibration: {} fitted, {} raw",
        fitted.expected_calibration_error,
        raw.expected_calibration_error
    );
    assert_eq!(raw.accuracy, fitted.accuracy);
    assert!(
        fitted.temperature > 1.0,
        "the raw evidence is overconfident"
    );
}

/// With the background's bias fitted too (`--calibrate-none`), the test
/// recordings' log loss of both kinds of case together (people doing one
/// of the interactions, and the same with their own grammar left out,
/// "none" then right), weighed by the prior, is below the
/// temperature-only fit's, and "none"'s below knowing nothing over the
/// options left; the bias is the recogniser's (its beliefs' odds of "none"
/// move by exactly the bias). Returns the calibrated results.
fn none_calibrated(
    what: &str,
    l: &Learned,
    test: &[Sequence],
    beliefs: &TestBeliefs,
    default: &RecognitionResults,
) -> RecognitionResults {
    let (fitted, cfg, r) = l.evaluate_fitted(
        &format!("{what}, none calibrated"),
        test,
        beliefs,
        Calibrate::new(false, true),
    );
    assert_eq!(l.cfg.track_weights, fitted.track_weights);
    let none = r.options.len() - 1;
    let said_none: Vec<usize> = r
        .confusion
        .iter()
        .map(|c| c.iter().map(|row| row[none]).sum())
        .collect();
    eprintln!("known recordings answered none, per fraction: {said_none:?}");
    // "None of these" means something: with each recording's own grammar
    // left out (the person does none of the interactions), it is the
    // answer more often than when the grammar is there, from half of the
    // recording on. (Without the bias fitted, on SBU, it is not: the
    // descriptor, a closed-set classifier, always votes for some
    // interaction; docs/evaluation.md.)
    for (i, f) in r.fractions.iter().enumerate() {
        let known = said_none[i] as f64 / r.files.len() as f64;
        if *f >= 0.5 {
            assert!(
                r.none_when_unknown[i] > known,
                "at {f}: none for {} of the unknown, {known} of the known",
                r.none_when_unknown[i]
            );
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    // What the bias is fitted for, carried over to the test people: the
    // log loss of both kinds of case together, weighed as the prior weighs
    // doing one of the n interactions against none (n to 1).
    let n = (r.options.len() - 1) as f64;
    let both =
        |x: &RecognitionResults| (n * mean(&x.log_loss) + mean(&x.none_log_loss)) / (n + 1.0);
    let (calibrated, plain) = (both(&r), both(default));
    let none = mean(&r.none_log_loss);
    assert!(
        calibrated < plain && none < (n - 1.0).ln(),
        "log loss of both kinds: {calibrated} calibrated, {plain} not; none's {none} against {} for knowing nothing",
        (n - 1.0).ln()
    );
    let odds = |c: &InteractionConfig| {
        let mut rec = l.recognizer(c);
        let b = timeline(&mut rec, &test[0]).unwrap();
        let p = &b.last().unwrap().probabilities;
        (p[p.len() - 1] / p[0]).ln()
    };
    let mut unbiased = cfg.clone();
    unbiased.none_bias = 0.0;
    let moved = odds(&cfg) - odds(&unbiased);
    assert!(
        (moved - fitted.none_bias).abs() < 1e-6,
        "the odds of none moved by {moved}, the bias is {}",
        fitted.none_bias
    );
    r
}

/// With each track's weight fitted too (`--weigh-tracks`), on SBU: the
/// pair's relations weigh more than agent 1's actions (they tell its
/// classes apart best), and from half of each recording on at least 30 of
/// 78 are recognised right. Measured: weights 1 / 0.39 / 1.18, right 0.47
/// / 0.51 / 0.54 at 50 / 75 / 100 % (0.45 / 0.49 / 0.46 with equal
/// weights); over learner seeds 2017 and 1-4 the relations' weight
/// 1.09-1.82 and 0.40-0.54 right from half on (0.45-0.54 with equal
/// weights: with the terms widened, weighing the tracks no longer helps).
fn weighed_tracks(l: &Learned, test: &[Sequence], beliefs: &TestBeliefs) {
    let (_, _, r) = l.evaluate_fitted(
        "SBU, tracks weighed",
        test,
        beliefs,
        Calibrate::new(true, false),
    );
    assert_eq!(r.track_weights[0], 1.0);
    assert!(r.track_weights[2] > 1.0, "{:?}", r.track_weights);
    for (i, f) in r.fractions.iter().enumerate() {
        if *f >= 0.5 {
            assert!(r.accuracy[i] >= 30.0 / 78.0, "at {f}: {}", r.accuracy[i]);
        }
    }
}

#[test]
fn sbu_eight_classes_are_recognised_above_chance() {
    // Actors s01-s03 train (69 recordings), the sets with s04 or s05 test
    // (78). Chance is 1/8. Measured with the descriptor (the default):
    // 0.55 at a tenth, 0.58 at a quarter, 0.69-0.76 from half on (over
    // learner seeds 2017 and 1-4: 0.53-0.55, 0.58-0.63, 0.68-0.78); the
    // spread 0.1, the descriptor's weight 32, the temperature 30; the log
    // loss of the fitted probabilities 0.76-1.68 nats (2.20 for knowing
    // nothing); ECE 0.045 fitted, 0.33 raw. The grammars alone (`SAG_NO_DESCRIPTOR=1`): 0.30, 0.40,
    // 0.45-0.49. The thresholds: 50 of 78 right from half on and 31 of 78
    // at a tenth, which the grammars alone never reached at any seed (at
    // most 42 and 24); under chance each has probability below 1e-9.
    let (train, test) = sbu_split();
    assert_eq!(train.values().map(Vec::len).sum::<usize>(), 69);
    assert_eq!(test.len(), 78);
    assert_eq!(train.len(), 8);
    let l = learned(&train);
    // The walk over the spreads scored three or four of the seven, and
    // kept the one every spread's fit would have kept.
    assert!(l.held.scored() <= 4, "{} spreads scored", l.held.scored());
    let every: Vec<(Option<f64>, f64)> = l
        .held
        .grid()
        .iter()
        .map(|&s| {
            let c = l.held.at(s).unwrap().unwrap();
            (s, c.fit(Calibrate::default(), l.held.none_weight).1)
        })
        .collect();
    let best = every.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    assert_eq!(l.cfg.min_spread, best.0, "{every:?}");
    let test = l.prepare(&test);
    let (raw, fitted, beliefs) = measure("SBU", &l, &test);
    common_checks(&raw, &fitted, 50.0 / 78.0);
    if l.descriptor.is_some() {
        assert!(fitted.accuracy[0] >= 31.0 / 78.0, "{:?}", fitted.accuracy);
    }
    none_calibrated("SBU", &l, &test, &beliefs, &fitted);
    weighed_tracks(&l, &test, &beliefs);
    // Scoring the evidence again says what the recogniser itself says when
    // run again at those settings, exactly (on a few recordings, at T = 1,
    // with a background bias and the tracks weighed otherwise), and another
    // spread is refused.
    let few = &test[..12];
    let again = l.beliefs(few, &l.cfg);
    let mut other = l.cfg.clone();
    other.temperature = 1.0;
    other.none_bias = -0.7;
    other.track_weights = [1.0, 0.5, 1.5, 0.7];
    let rescored = score_beliefs(&again, &other).unwrap();
    let own = l.beliefs(few, &other);
    for (file, (name, at, last)) in rescored.files.iter().zip(own.files()) {
        assert_eq!(file.source, name);
        let said: Vec<&String> = at.iter().map(|b| &rescored.options[b.best]).collect();
        assert_eq!(file.recognized.iter().collect::<Vec<_>>(), said, "{name}");
        let p: Vec<f64> = rescored
            .options
            .iter()
            .map(|o| file.probabilities[o])
            .collect();
        assert_eq!(p, last.unwrap().probabilities, "{name}");
    }
    other.min_spread = Some(0.123);
    assert!(score_beliefs(&again, &other).is_err());
    assert!(fitted.expected_calibration_error < 0.1);
    let uniform = (fitted.options.len() as f64).ln();
    for l in &fitted.log_loss {
        assert!(*l < uniform, "log loss {l} against {uniform}");
    }
}

#[test]
fn the_five_synthetic_interactions_are_recognised_above_chance() {
    // 8 training recordings per interaction (Sec. VIII's training split:
    // scenario 1, or 2 for Wave Hands), 6 held out (mostly the other
    // scenarios). Chance is 1/5. Measured with the descriptor (the
    // default): 0.27 at a tenth, 0.50 at a quarter and at half, 0.57 at
    // three quarters, 0.63 at the end; the spread 0.2, the descriptor's
    // weight 15, the temperature 31; ECE 0.21 fitted, 0.50 raw; the log
    // loss 1.15-2.20 nats (1.79 for knowing nothing: above it up to half,
    // where the test scenarios differ from the training one more than the
    // cross-validation, within the training scenario, can know: a seated
    // High Five is not in the training set). The grammars alone: 0.27,
    // 0.43, 0.53, 0.67, 0.63; ECE 0.13; log loss 0.97-1.95. The
    // threshold: 12 of 30 right has probability 0.01 under chance.
    let Synthetic { test, learned } = synthetic();
    assert_eq!(test.len(), 30);
    let test = learned.prepare(test);
    let (raw, fitted, scored) = measure("synthetic", learned, &test);
    common_checks(&raw, &fitted, 12.0 / 30.0);
    // Frames are timed by the recording's own timestamps, from its first
    // frame, as `sag run --grammars` replays them, not by their index: a
    // recording with frames missing (cleaning drops some) keeps its time.
    let mut seq = test[0].clone();
    for v in [&mut seq.agent1, &mut seq.agent2] {
        v.drain(10..20);
    }
    seq.timestamps.drain(10..20);
    if let Some(o) = &mut seq.object {
        o.drain(10..20);
    }
    let mut rec = learned.recognizer(&learned.cfg);
    let beliefs = timeline(&mut rec, &seq).unwrap();
    assert_eq!(beliefs.len(), seq.len());
    for (b, t) in beliefs.iter().zip(&seq.timestamps) {
        assert_eq!(b.t, t - seq.timestamps[0]);
    }
    none_calibrated("synthetic", learned, &test, &scored, &fitted);
    assert!(fitted.expected_calibration_error < 0.25);
}

/// Over learner seeds (`cargo test --release -p sag-eval --test
/// recognition -- --ignored --nocapture`): SBU's accuracy, temperature and
/// calibration per seed, for docs/evaluation.md. `SAG_CALIBRATE_NONE`,
/// `SAG_WEIGH_TRACKS` and `SAG_MERGE_STILL` (the agents, `1`, `2` or `1,2`,
/// of `LearnConfig::merge_still`) change the fit and the learner;
/// `SAG_NO_DESCRIPTOR` leaves the descriptor out, `SAG_AGENT1_ONLY` gives
/// the recogniser agent 1 alone (as a robot sees the person).
#[test]
#[ignore = "a measurement over seeds, minutes"]
fn sbu_over_seeds() {
    let (train, test) = sbu_split();
    for seed in [2017u64, 1, 2, 3, 4] {
        let mut learn = LearnConfig::default();
        learn.seed = seed;
        let merge = std::env::var("SAG_MERGE_STILL").unwrap_or_default();
        learn.merge_still = [merge.contains('1'), merge.contains('2')];
        let (grammars, background) = learn_grammars(&train, &learn).unwrap();
        let prepared_test: Vec<Sequence> =
            test.iter().map(|s| prepared(s, &learn).unwrap()).collect();
        let mut cfg = InteractionConfig::default();
        cfg.use_agent2 = std::env::var("SAG_AGENT1_ONLY").is_err();
        let calibrate = if std::env::var("SAG_CALIBRATE_NONE").is_ok() {
            Calibrate::new(false, true)
        } else {
            Calibrate::default()
        };
        let calibrate = Calibrate::new(
            std::env::var("SAG_WEIGH_TRACKS").is_ok(),
            calibrate.none_bias,
        );
        let (describe, descriptor) = descriptor_of(&train, &learn, &cfg);
        let fitted = fit_cross_validated(&train, &learn, &cfg, describe, calibrate).unwrap();
        fitted.apply(&mut cfg);
        let r = evaluate_recognition(
            &grammars,
            &background,
            descriptor.as_ref(),
            &prepared_test,
            &cfg,
        )
        .unwrap();
        show(&format!("SBU, seed {seed}"), &r);
    }
}

/// The run's `recording.jsonl` in `dir`, after checking that every arm
/// joint stayed within its own velocity limit from one tick to the next
/// (across every switch of the chooser).
fn within_velocity_limits(dir: &Path, source: &str, period: f64) -> Vec<serde_json::Value> {
    let b = sag_kinematics::Baxter::load().unwrap();
    let steps: Vec<serde_json::Value> = std::fs::read_to_string(dir.join("recording.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    for chain in [&b.left, &b.right] {
        for (name, l) in chain.joint_names().iter().zip(chain.limits()) {
            for w in steps.windows(2) {
                let dq = (w[1]["robot"]["joints"][name].as_f64().unwrap()
                    - w[0]["robot"]["joints"][name].as_f64().unwrap())
                .abs();
                assert!(
                    dq <= l.velocity * period + 1e-6,
                    "{source}: {name} moved {dq} rad in one tick"
                );
            }
        }
    }
    steps
}

#[test]
fn without_a_given_interaction_the_robot_waits_chooses_and_never_jumps() {
    use sag_kinematics::Baxter;
    let Synthetic {
        test,
        learned:
            Learned {
                grammars,
                background,
                descriptor,
                cfg,
                learn,
                ..
            },
    } = synthetic();
    let b = Baxter::load().unwrap();
    let opts = sag_run::RunOptions::default();
    let period = opts.runner.inference.period;
    let v_max = b
        .left
        .limits()
        .iter()
        .chain(b.right.limits())
        .map(|l| l.velocity)
        .fold(0.0, f64::max);
    let dir = std::env::temp_dir().join(format!("sag-choose-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let threshold = 0.5;
    let mut acted = 0;
    let mut right = 0;
    let picks: Vec<&Sequence> = test.iter().step_by(6).collect();
    for seq in &picks {
        let rec = recognizer(grammars, background, descriptor.as_ref(), cfg).unwrap();
        let prepared_seq = prepared(seq, learn).unwrap();
        let s =
            sag_run::run_choosing(rec, grammars, &prepared_seq, &opts, threshold, &dir).unwrap();
        eprintln!(
            "{} ({}): first acting at {:?}, changes {:?}, max joint step {:.4} rad",
            s.source, s.truth, s.first_acting_at, s.changes, s.max_joint_step
        );
        // No jump: the velocity limiter's bound per tick, whatever the
        // chooser switched between.
        assert!(
            s.max_joint_step <= v_max * period + 1e-6,
            "{}: {} rad in one tick",
            s.source,
            s.max_joint_step
        );
        let steps = within_velocity_limits(&dir, &s.source, period);
        // It changes its mind only when the recogniser is sure enough.
        for (t, _, p) in &s.changes {
            assert!(
                *p >= threshold,
                "{}: changed at {t} s with p = {p}",
                s.source
            );
        }
        // Until it acts, it does not decide anything.
        let until = s.first_acting_at.unwrap_or(f64::INFINITY);
        for st in steps.iter().filter(|st| st["t"].as_f64().unwrap() < until) {
            assert!(
                st["choice"].get("j").is_none(),
                "a decision before acting: {st}"
            );
        }
        if s.first_acting_at.is_some() {
            acted += 1;
            assert!(s.decisions > 0);
            if s.final_acting.as_deref() == Some(s.truth.as_str()) {
                right += 1;
            }
        }
    }
    eprintln!(
        "{acted} of {} acted, {right} on the right interaction at the end",
        picks.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// One recording followed by another of a different interaction, agent 1
/// continuing where the first left off in time (and moved to where the
/// second begins).
fn concatenated(a: &Sequence, b: &Sequence) -> Sequence {
    let mut s = a.clone();
    let dt = 1.0 / a.fps;
    let t0 = a.timestamps.last().copied().unwrap_or(0.0) + dt;
    let b0 = b.timestamps.first().copied().unwrap_or(0.0);
    s.timestamps
        .extend(b.timestamps.iter().map(|t| t - b0 + t0));
    s.agent1.extend(b.agent1.iter().cloned());
    s.agent2.extend(b.agent2.iter().cloned());
    s.object = None;
    s.labels = None;
    s.meta.name = format!("{}+{}", a.meta.name, b.meta.name);
    s
}

#[test]
fn the_robot_changes_its_mind_when_the_person_does_something_else() {
    let Synthetic {
        test,
        learned:
            Learned {
                grammars,
                background,
                descriptor,
                cfg,
                learn,
                ..
            },
    } = synthetic();
    let pick = |c: &str| test.iter().find(|s| s.meta.category == c).unwrap();
    let dir = std::env::temp_dir().join(format!("sag-switch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Measured: High Five then Pull Up: High Five from 2.1 s, back to
    // neutral at 8.0 s; Pull Up then Wave Hands: Pull Up from 1.5 s, Wave
    // Hands from 6.65 s; Wave Hands then High Five: Wave Hands from 2.8 s
    // to the end.
    let opts = sag_run::RunOptions::default();
    let threshold = 0.5;
    let mut switched = 0;
    for (a, b) in [
        ("high-five", "pull-up"),
        ("pull-up", "wave-hands"),
        ("wave-hands", "high-five"),
    ] {
        let (first, second) = (pick(a), pick(b));
        let boundary = first.timestamps.last().unwrap() - first.timestamps[0];
        let seq = prepared(&concatenated(first, second), learn).unwrap();
        let rec = recognizer(grammars, background, descriptor.as_ref(), cfg).unwrap();
        let s = sag_run::run_choosing(rec, grammars, &seq, &opts, threshold, &dir).unwrap();
        eprintln!(
            "{a} then {b} (at {boundary:.2} s): changes {:?}, final {:?}",
            s.changes, s.final_acting
        );
        within_velocity_limits(&dir, &s.source, opts.runner.inference.period);
        for (t, what, p) in &s.changes {
            assert!(*p >= threshold);
            // Never on the second interaction before it began.
            if what.as_deref() == Some(b) {
                assert!(
                    *t > boundary,
                    "{b} at {t} s, before it began at {boundary} s"
                );
            }
        }
        let acted_first = s.changes.iter().any(|c| c.1.as_deref() == Some(a));
        if acted_first && s.final_acting.as_deref() == Some(b) {
            switched += 1;
        }
    }
    assert!(
        switched >= 1,
        "it never went from the first interaction to the second"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_cross_validation_keeps_the_spread_whose_evidence_predicts_best() {
    use sag_eval::recognition::SpreadCases;
    // Two interactions and "none", seven spreads. At spread k the truth's
    // evidence trails in 1 + |k - m| of 12 cases: the held-out loss is
    // lowest at m and grows away from it (a temperature alone cannot make
    // the others as good: it scales every lead alike). Wherever m is, the
    // walk from the middle keeps it, with the temperature fitted on its
    // own cases, scoring no more spreads than it needs.
    let case = |lead: f64, truth: usize| -> (Vec<[f64; 4]>, usize) {
        let mut e = vec![[0.0; 4]; 3];
        e[truth][0] = lead;
        (e, truth)
    };
    let at = |k: usize, wrong: usize| SpreadCases {
        min_spread: (k > 0).then_some(0.1 * k as f64),
        known: (0..12)
            .map(|i| case(if i < wrong { -2.0 } else { 2.0 }, i % 3))
            .collect(),
        unknown: Vec::new(),
    };
    for m in 0..7 {
        let held = HeldOut::from_cases((0..7).map(|k| at(k, 1 + k.abs_diff(m))).collect(), 1.0);
        let fit = held.fit(Calibrate::default()).unwrap();
        let want = held.grid()[m];
        assert_eq!(fit.min_spread, want, "minimum at {m}");
        let (own, loss) = held
            .at(want)
            .unwrap()
            .unwrap()
            .fit(Calibrate::default(), 1.0);
        assert_eq!(fit, own);
        assert!(loss.is_finite() && loss > 0.0);
    }
    // Without cases: the grammars' own terms at temperature 1.
    let none = HeldOut::from_cases(Vec::new(), 1.0)
        .fit(Calibrate::default())
        .unwrap();
    assert_eq!((none.min_spread, none.temperature), (None, 1.0));
}

/// Every spread of the cross-validation's grid over learner seeds
/// (`SAG_SEEDS`, default 2017; `SAG_DATA=synthetic` for the synthetic
/// corpus, SBU otherwise): its held-out loss, its temperature, and what it
/// gives on the test recordings; `*` marks the spread the fit keeps. For
/// docs/evaluation.md (`cargo test --release -p sag-eval --test
/// recognition spreads_over_seeds -- --ignored --nocapture`; SBU seconds a
/// seed, the synthetic corpus minutes).
#[test]
#[ignore = "a measurement over seeds, minutes"]
fn spreads_over_seeds() {
    let which = std::env::var("SAG_DATA").unwrap_or_default();
    let (train, test) = if which == "synthetic" {
        synthetic_split()
    } else {
        sbu_split()
    };
    let seeds: Vec<u64> = std::env::var("SAG_SEEDS")
        .unwrap_or("2017".into())
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    for seed in seeds {
        let mut learn = LearnConfig::default();
        learn.seed = seed;
        let (grammars, background) = learn_grammars(&train, &learn).unwrap();
        let prepared_test: Vec<Sequence> =
            test.iter().map(|s| prepared(s, &learn).unwrap()).collect();
        let cfg0 = InteractionConfig::default();
        let (describe, descriptor) = descriptor_of(&train, &learn, &cfg0);
        let held = held_out(&train, &learn, &cfg0, describe).unwrap();
        let chosen = held.fit(Calibrate::default()).unwrap().min_spread;
        for &s in held.grid() {
            let sc = held.at(s).unwrap().unwrap();
            let (c, cv) = sc.fit(Calibrate::default(), held.none_weight);
            let mut cfg = cfg0.clone();
            c.apply(&mut cfg);
            let r = evaluate_recognition(
                &grammars,
                &background,
                descriptor.as_ref(),
                &prepared_test,
                &cfg,
            )
            .unwrap();
            eprintln!(
                "{which} seed {seed} spread {:?}{}: cv loss {cv:.3} T {:.1} acc {:?} loss {:?}",
                sc.min_spread,
                if sc.min_spread == chosen { " *" } else { "" },
                cfg.temperature,
                r.accuracy
                    .iter()
                    .map(|a| (a * 100.0).round() / 100.0)
                    .collect::<Vec<_>>(),
                r.log_loss
                    .iter()
                    .map(|a| (a * 100.0).round() / 100.0)
                    .collect::<Vec<_>>()
            );
        }
    }
}
