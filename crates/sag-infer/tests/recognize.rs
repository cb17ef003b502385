//! Agent 1's online action recogniser against exact enumeration of every
//! parse, and against the learner's own parses of its training recordings.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use sag_aog::{ActionFeatures, Grammar};
use sag_infer::{ActionRecognizer, Combine, RecognizerConfig};
use sag_learn::{LearnConfig, Silent, learn};
use sag_skeleton::Agent;
use sag_skeleton::clean::{CleanConfig, clean};
use sag_skeleton::grounding::{AgentFrame, GroundingConfig, OnlineGrounder, ground};
use sag_synth::{Category, SynthConfig, generate, protocol_split};

fn ln(p: f64) -> f64 {
    if p > 0.0 { p.ln() } else { f64::NEG_INFINITY }
}

/// The best score of every parse of `frames` (at 1 / fps apart) whose last
/// interval carries each label, by enumerating every segmentation and
/// labelling: closed intervals by their likelihood and duration density,
/// the open last one by its likelihood and duration survival, transitions
/// between consecutive intervals; only actions of the pruned graph as
/// labels.
fn enumerate(g: &Grammar, t: &[f64], frames: &[AgentFrame]) -> Vec<f64> {
    enumerate_as(g, t, frames, false)
}

fn log_add(a: f64, b: f64) -> f64 {
    let (hi, lo) = if a >= b { (a, b) } else { (b, a) };
    if hi == f64::NEG_INFINITY {
        hi
    } else {
        hi + (lo - hi).exp().ln_1p()
    }
}

/// [`enumerate`], or with `total` the log of the sum over every parse
/// instead of the best.
fn enumerate_as(g: &Grammar, t: &[f64], frames: &[AgentFrame], total: bool) -> Vec<f64> {
    let fps = g.provenance.frame_rate_or_default();
    let actions = &g.actions[0];
    let k = actions.len();
    let n = frames.len();
    let mut best = vec![f64::NEG_INFINITY; k];
    // The labels: actions some joint sub-task has a concurrency edge to,
    // a sub-task with an edge to an action of agent 2 too.
    let c = &g.edges.concurrency;
    let in_graph: Vec<bool> = (0..k)
        .map(|s| {
            c[0].iter()
                .any(|e| e.to == s && c[1].iter().any(|o| o.from == e.from))
        })
        .collect();
    // Every composition of n into interval lengths.
    fn compositions(n: usize) -> Vec<Vec<usize>> {
        if n == 0 {
            return vec![vec![]];
        }
        let mut out = Vec::new();
        for first in 1..=n {
            for mut rest in compositions(n - first) {
                rest.insert(0, first);
                out.push(rest);
            }
        }
        out
    }
    for lengths in compositions(n) {
        let mut bounds = Vec::new();
        let mut at = 0;
        for l in &lengths {
            bounds.push((at, at + l - 1));
            at += l;
        }
        // Every labelling with no two neighbours equal.
        let m = bounds.len();
        let mut labels = vec![0usize; m];
        loop {
            if labels.windows(2).all(|w| w[0] != w[1]) && labels.iter().all(|&l| in_graph[l]) {
                let mut s = 0.0;
                for (i, &(a, e)) in bounds.iter().enumerate() {
                    let d = (t[e] - t[a]) * fps + 1.0;
                    let f = ActionFeatures::between(&frames[a], &frames[e], e - a + 1);
                    let model = &actions[labels[i]];
                    s += model.ln_likelihood(&f);
                    s += if i + 1 == m {
                        model.duration.ln_survival(d)
                    } else {
                        model.duration.ln_pdf(d)
                    };
                    if i > 0 {
                        s += ln(g.action_transitions[0][labels[i - 1]][labels[i]]);
                    }
                }
                let last = labels[m - 1];
                best[last] = if total {
                    log_add(best[last], s)
                } else {
                    best[last].max(s)
                };
            }
            // Next labelling.
            let mut i = 0;
            loop {
                if i == m {
                    return_or_continue(&mut best);
                    break;
                }
                labels[i] += 1;
                if labels[i] < k {
                    break;
                }
                labels[i] = 0;
                i += 1;
            }
            if i == m {
                break;
            }
        }
    }
    best
}

fn return_or_continue(_: &mut [f64]) {}

fn agent1_frames(c: Category, index: usize, n: usize) -> (Vec<f64>, Vec<AgentFrame>) {
    let mut seq = generate(c, 1, index, 2017, &SynthConfig::default()).unwrap();
    clean(&mut seq, &CleanConfig::default()).unwrap();
    let mut grounder = OnlineGrounder::new(1, GroundingConfig::default());
    let mut t = Vec::new();
    let mut f = Vec::new();
    // Frames from the middle of the interaction, where actions change.
    let start = seq.len() / 3;
    for k in start..start + n {
        f.push(grounder.push(seq.timestamps[k], &seq.agent1[k]).unwrap());
        t.push(seq.timestamps[k]);
    }
    (t, f)
}

#[test]
fn recognition_equals_exact_enumeration_of_every_parse() {
    let g = common::shake();
    assert!(g.actions[0].len() >= 3, "a grammar with a choice to make");
    for index in [0, 3] {
        let (t, frames) = agent1_frames(Category::ShakeHands, index, 5);
        // Intervals of any length, as the enumeration has them.
        let mut cfg = RecognizerConfig::default();
        cfg.min_seconds = 0.0;
        let mut r = ActionRecognizer::new(g, Agent::One, &cfg);
        assert!(r.bound() >= 5);
        for m in 1..=frames.len() {
            let got = r.push(g, t[m - 1], frames[m - 1]);
            let want = enumerate(g, &t[..m], &frames[..m]);
            for (s, (a, b)) in got.scores.iter().zip(&want).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-9 * b.abs().max(1.0) || (a.is_infinite() && a == b),
                    "frame {m}, action {s}: recogniser {a}, enumeration {b}"
                );
            }
            let best = want
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .unwrap()
                .0;
            assert_eq!(got.action, best, "frame {m}");
        }
    }
}

#[test]
fn the_total_equals_the_exact_sum_over_every_parse() {
    // The forward algorithm the interaction recogniser compares grammars
    // by: per action, the log of the sum over every parse of the frames so
    // far whose open interval carries it.
    let g = common::shake();
    for index in [0, 3] {
        let (t, frames) = agent1_frames(Category::ShakeHands, index, 5);
        let mut cfg = RecognizerConfig::default();
        cfg.min_seconds = 0.0;
        let mut r = ActionRecognizer::new(g, Agent::One, &cfg).combining(Combine::Total);
        let mut best = ActionRecognizer::new(g, Agent::One, &cfg);
        for m in 1..=frames.len() {
            let got = r.push(g, t[m - 1], frames[m - 1]);
            let viterbi = best.push(g, t[m - 1], frames[m - 1]);
            let want = enumerate_as(g, &t[..m], &frames[..m], true);
            for (s, (a, b)) in got.scores.iter().zip(&want).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-9 * b.abs().max(1.0) || (a.is_infinite() && a == b),
                    "frame {m}, action {s}: recogniser {a}, enumeration {b}"
                );
                // A sum of positive terms is at least its largest.
                assert!(*a >= viterbi.scores[s] - 1e-9);
            }
            let evidence = want.iter().fold(f64::NEG_INFINITY, |a, &b| log_add(a, b));
            assert!((r.ln_evidence() - evidence).abs() <= 1e-9 * evidence.abs().max(1.0));
            assert!(r.ln_evidence() >= best.ln_evidence() - 1e-9, "frame {m}");
        }
    }
}

#[test]
fn the_joint_subtasks_are_parsed_from_the_pairs_relations_with_outliers_bounded() {
    // Two frames of relations between the agents, intervals of any length:
    // the forward scores by hand from the sub-tasks' own terms, with the
    // uniform outlier component mixed in.
    use sag_aog::SubtaskFeatures;
    use sag_infer::recognize::LN_UNIFORM_RELATIONS;
    use sag_skeleton::grounding::relation_frame;
    let g = common::shake();
    let k = g.subtasks.len();
    assert!(k >= 2);
    let mut seq = generate(Category::ShakeHands, 1, 0, 2017, &SynthConfig::default()).unwrap();
    clean(&mut seq, &CleanConfig::default()).unwrap();
    let batch = ground(&seq, &GroundingConfig::default()).unwrap();
    let f = seq.len() / 2;
    let rel = [0, 1].map(|i| relation_frame(&batch.agent1[f + i], &batch.agent2[f + i], None));
    let t = [seq.timestamps[f], seq.timestamps[f + 1]];
    let fps = g.provenance.frame_rate_or_default();
    let eps = 0.01;
    let mut cfg = RecognizerConfig::default();
    cfg.min_seconds = 0.0;
    let mut r = ActionRecognizer::of_subtasks(g, &cfg)
        .combining(Combine::Total)
        .with_outliers(eps);
    let lik = |a: usize, b: usize, j: usize| {
        let fe = SubtaskFeatures::between(&rel[a], &rel[b], None, b - a + 1);
        log_add(
            (1.0 - eps).ln() + g.subtasks[j].ln_likelihood(&fe),
            eps.ln() + LN_UNIFORM_RELATIONS,
        )
    };
    let one = r.push_pair(g, t[0], rel[0]);
    for j in 0..k {
        let want = lik(0, 0, j) + g.subtasks[j].duration.ln_survival(1.0);
        assert!((one.scores[j] - want).abs() < 1e-9, "frame 1, sub-task {j}");
    }
    let two = r.push_pair(g, t[1], rel[1]);
    let d = (t[1] - t[0]) * fps + 1.0;
    for j in 0..k {
        // One interval over both frames, or a closed one and then j.
        let mut want = lik(0, 1, j) + g.subtasks[j].duration.ln_survival(d);
        for jp in (0..k).filter(|&jp| jp != j) {
            let p = g.subtask_transitions[jp][j];
            if p > 0.0 {
                let path = lik(0, 0, jp)
                    + g.subtasks[jp].duration.ln_pdf(1.0)
                    + p.ln()
                    + lik(1, 1, j)
                    + g.subtasks[j].duration.ln_survival(1.0);
                want = log_add(want, path);
            }
        }
        assert!(
            (two.scores[j] - want).abs() < 1e-9 * want.abs().max(1.0),
            "frame 2, sub-task {j}: {} against {want}",
            two.scores[j]
        );
    }
    // The outlier component bounds what one interval can cost.
    for j in 0..k {
        assert!(lik(0, 1, j) >= eps.ln() + LN_UNIFORM_RELATIONS - 1e-12);
    }
    // Agent frames go nowhere in it.
    let before = r.ln_evidence();
    r.push(g, t[1], batch.agent1[f]);
    assert_eq!(r.ln_evidence(), before);
}

#[test]
fn intervals_longer_than_the_bound_are_not_considered() {
    // With a bound of 2 frames, the recogniser's scores equal enumeration
    // over parses whose intervals have at most 2 frames.
    let g = common::shake();
    let (t, frames) = agent1_frames(Category::ShakeHands, 1, 4);
    let mut cfg = RecognizerConfig::default();
    cfg.min_seconds = 0.0;
    cfg.max_seconds = 1.0 / g.provenance.frame_rate_or_default();
    let mut r = ActionRecognizer::new(g, Agent::One, &cfg);
    assert_eq!(r.bound(), 2);
    let mut last = None;
    for k in 0..frames.len() {
        last = Some(r.push(g, t[k], frames[k]));
    }
    let last = last.unwrap();
    let unbounded = enumerate(g, &t, &frames);
    // Some parse needs an interval of 3 or 4 frames to be best, so the two
    // differ somewhere; and the bounded scores are never above.
    for (a, b) in last.scores.iter().zip(&unbounded) {
        assert!(*a <= *b + 1e-9, "{a} > {b}");
    }
    assert!(
        last.scores
            .iter()
            .zip(&unbounded)
            .any(|(a, b)| (a - b).abs() > 1e-6),
        "the bound made no difference: the test does not test it"
    );
}

/// The fraction of training frames at which the online recogniser agrees
/// with the learner's parse, over the whole training split of a category.
fn agreement(c: Category) -> (f64, f64, f64) {
    let (train, _) = protocol_split(c);
    let seqs: Vec<_> = train
        .iter()
        .map(|&(c, s, i)| generate(c, s, i, 2017, &SynthConfig::default()).unwrap())
        .collect();
    let learned = learn(c.name(), &seqs, &LearnConfig::default(), &Silent).unwrap();
    let g = &learned.grammar;
    let (mut same, mut all, mut near) = (0usize, 0usize, 0usize);
    let mut counts = vec![0usize; g.actions[0].len()];
    for (seq, pg) in seqs.iter().zip(&learned.parses) {
        let mut cleaned = seq.clone();
        clean(&mut cleaned, &CleanConfig::default()).unwrap();
        let batch = ground(&cleaned, &GroundingConfig::default()).unwrap();
        assert_eq!(batch.len(), pg.len());
        let mut grounder = OnlineGrounder::new(1, GroundingConfig::default());
        let mut r = ActionRecognizer::new(g, Agent::One, &RecognizerConfig::default());
        for k in 0..cleaned.len() {
            let f = grounder
                .push(cleaned.timestamps[k], &cleaned.agent1[k])
                .unwrap();
            let s = r.push(g, cleaned.timestamps[k], f).action;
            same += usize::from(s == pg.s1[k]);
            all += 1;
            counts[pg.s1[k]] += 1;
            let lo = k.saturating_sub(5);
            near += usize::from(pg.s1[lo..=k].contains(&s));
        }
    }
    let majority = counts.iter().copied().max().unwrap_or(0);
    (
        same as f64 / all as f64,
        near as f64 / all as f64,
        majority as f64 / all as f64,
    )
}

#[test]
fn online_recognition_agrees_with_the_learned_parses_well_above_chance() {
    // Measured (seed 2017, the default learner, the training split of each
    // category): agreement with the learner's parse 0.42-0.53 frame by
    // frame (0.53-0.67 when the learner's label of any of the last five
    // frames counts: the online answer lags a boundary), against 0.18-0.25
    // for always answering the most frequent label; Pull Up (12 / 8 labels
    // chosen) 0.42 and Wave Hands (12 / 12) 0.43, where at five labels
    // an agent every category was at 0.45-0.53 against 0.24-0.26. The
    // figures below are of five labels an agent. The recogniser sees
    // only the frames so far; the learner's parse saw the whole recording.
    // What that costs, measured with the same grammars: the best parse of
    // the whole recording under the same terms (semi-Markov Viterbi with
    // hindsight, intervals of at least 0.3 s) agrees with the learner's
    // parse on 0.39-0.65 of the frames (wave 0.39, pull up 0.65), and an
    // online parse whose boundaries are the turning points the learner's
    // proposals would find 12 or 20 frames later on 0.42-0.51, neither
    // better than this recogniser; given the learner's own intervals
    // (where each ends, which no online parse knows), the labels agree on
    // 0.72-0.96. The learner's parse is one Gibbs sample on turning-point
    // intervals, not the best parse under its grammar.
    for c in Category::ALL {
        let (a, near, chance) = agreement(c);
        assert!(
            a >= 0.4 && a >= 1.6 * chance && near >= a,
            "{}: online recognition agrees on {a:.3} (chance {chance:.3})",
            c.name()
        );
    }
}

#[test]
fn the_answer_is_an_action_that_has_lasted_the_shortest_interval() {
    // With the default 0.3 s, the interval of the answer holds at least
    // 0.3 s of frames (counted inclusively) once the sequence is that old.
    let g = common::shake();
    let (t, frames) = agent1_frames(Category::ShakeHands, 2, 40);
    let mut r = ActionRecognizer::new(g, Agent::One, &RecognizerConfig::default());
    let fps = g.provenance.frame_rate_or_default();
    let min = (0.3 * fps).round();
    let mut checked = 0;
    for k in 0..frames.len() {
        let got = r.push(g, t[k], frames[k]);
        if (k + 1) as f64 >= min {
            let since = got.since;
            assert!(
                ((k - since) as f64 + 1.0) >= min - 1e-9,
                "frame {k}: the answer's interval began at {since} ({min} frames needed)"
            );
            checked += 1;
        }
    }
    assert!(checked > 20);
}

#[test]
fn an_action_outside_the_pruned_graph_is_never_the_answer() {
    // Cut every concurrency edge into the action the recogniser answers
    // most often: it must never answer it again.
    let mut g = common::shake().clone();
    let (t, frames) = agent1_frames(Category::ShakeHands, 2, 40);
    let mut r = ActionRecognizer::new(&g, Agent::One, &RecognizerConfig::default());
    let mut counts = vec![0usize; g.actions[0].len()];
    for k in 0..frames.len() {
        counts[r.push(&g, t[k], frames[k]).action] += 1;
    }
    let top = (0..counts.len()).max_by_key(|&s| counts[s]).unwrap();
    assert!(counts[top] > 0);
    g.edges.concurrency[0].retain(|e| e.to != top);
    let mut r = ActionRecognizer::new(&g, Agent::One, &RecognizerConfig::default());
    for k in 0..frames.len() {
        let got = r.push(&g, t[k], frames[k]);
        assert_ne!(got.action, top, "frame {k}");
        assert_eq!(got.scores[top], f64::NEG_INFINITY);
    }
}

/// The beliefs of a recogniser over `grammars` (no background) after each
/// frame of `seq`, both agents seen, and the recogniser.
fn beliefs_of(
    grammars: Vec<Grammar>,
    cfg: &sag_infer::InteractionConfig,
    seq: &sag_skeleton::Sequence,
) -> (sag_infer::InteractionRecognizer, Vec<sag_infer::Belief>) {
    let mut rec = sag_infer::InteractionRecognizer::new(grammars, None, cfg).unwrap();
    let b = (0..seq.len())
        .map(|k| {
            rec.push(seq.timestamps[k], &seq.agent1[k], Some(&seq.agent2[k]))
                .unwrap()
                .clone()
        })
        .collect();
    (rec, b)
}

#[test]
fn a_minimum_spread_widens_what_is_scored_and_leaves_the_grammars_as_learned() {
    let shake = common::shake().clone();
    let five = common::grammar(Category::HighFive);
    // A scenario the grammars were not learned from.
    let mut seq = generate(Category::HighFive, 3, 0, 2017, &SynthConfig::default()).unwrap();
    clean(&mut seq, &CleanConfig::default()).unwrap();
    let both = || vec![shake.clone(), five.clone()];
    let own = sag_infer::InteractionConfig::default();
    assert_eq!(own.min_spread, None);
    let mut wide = own.clone();
    wide.min_spread = Some(0.5);
    let (_, narrow) = beliefs_of(both(), &own, &seq);
    let (mut rec, widened) = beliefs_of(both(), &wide, &seq);
    // Alg. 1 is handed the grammars as learned.
    assert_eq!(rec.grammar(0), Some(&shake));
    assert_eq!(rec.grammar(1), Some(&five));
    // What is scored is each grammar widened to the spread: exactly what a
    // recogniser of the widened grammars at their own terms says.
    let lim = sag_infer::scoring_limits(0.5);
    let (_, by_hand) = beliefs_of(
        vec![shake.widened(&lim).unwrap(), five.widened(&lim).unwrap()],
        &own,
        &seq,
    );
    assert_eq!(widened, by_hand);
    assert_ne!(
        narrow.last().unwrap().tracks,
        widened.last().unwrap().tracks
    );
    // And so it stays after a reset.
    rec.reset();
    for (k, b) in widened.iter().enumerate() {
        let got = rec
            .push(seq.timestamps[k], &seq.agent1[k], Some(&seq.agent2[k]))
            .unwrap();
        assert_eq!(got, b, "frame {k}");
    }
    // The limits: a circular sd of about sigma, a relative sd of about
    // sigma, never tighter than the learner's own.
    let l = sag_infer::scoring_limits(0.5);
    assert_eq!((l.max_kappa, l.max_shape, l.min_sigma), (4.0, 2.56, 0.5));
    let l = sag_infer::scoring_limits(0.01);
    let learner = sag_aog::FitLimits::default();
    assert_eq!(
        (l.max_kappa, l.max_shape, l.min_sigma),
        (learner.max_kappa, learner.max_shape, learner.min_sigma)
    );
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut c = own.clone();
        c.min_spread = Some(bad);
        assert!(sag_infer::InteractionRecognizer::new(both(), None, &c).is_err());
    }
}

mod interaction {
    use proptest::prelude::*;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;
    use sag_infer::{
        combine, fit_calibration, fit_temperature, fit_track_weights, posterior, prior,
    };

    /// An option drawn with the probabilities `p` (the last when rounding
    /// leaves the draw past their sum).
    fn draw(p: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
        let u: f64 = rng.random();
        let mut acc = 0.0;
        for (i, q) in p.iter().enumerate() {
            acc += q;
            if u < acc {
                return i;
            }
        }
        p.len() - 1
    }

    proptest! {
        #![proptest_config(sag_testkit::config(64, 0x7265_6331))]
        /// The posterior is a distribution: non-negative, summing to 1,
        /// ordered as prior plus tempered evidence; an option without
        /// evidence gets 0, and none with any gives the prior.
        #[test]
        fn the_posterior_sums_to_one(
            e in proptest::collection::vec(-1e4f64..1e4, 2..9),
            t in 0.01f64..1e3,
            dead in proptest::option::of(0usize..8),
        ) {
            let k = e.len();
            let mut e = e;
            if let Some(d) = dead.filter(|&d| d < k) {
                e[d] = f64::NEG_INFINITY;
            }
            let prior: Vec<f64> = (0..k).map(|i| ((i + 1) as f64 / (k * (k + 1) / 2) as f64).ln()).collect();
            let p = posterior(&e, &prior, t);
            let sum: f64 = p.iter().sum();
            prop_assert!((sum - 1.0).abs() < 1e-9, "{p:?}");
            prop_assert!(p.iter().all(|&x| (0.0..=1.0).contains(&x)));
            for i in 0..k {
                for j in 0..k {
                    let (li, lj) = (prior[i] + e[i] / t, prior[j] + e[j] / t);
                    if li > lj + 1e-9 { prop_assert!(p[i] >= p[j]); }
                }
                if e[i] == f64::NEG_INFINITY { prop_assert_eq!(p[i], 0.0); }
            }
            let none = posterior(&vec![f64::NEG_INFINITY; k], &prior, t);
            for (a, b) in none.iter().zip(&prior) {
                prop_assert!((a - b.exp()).abs() < 1e-12);
            }
        }

        /// The recogniser's prior is a distribution: each interaction
        /// weighs 1 and "none" its weight, normalised.
        #[test]
        fn the_prior_is_normalised(n in 1usize..10, w in proptest::option::of(0.01f64..5.0)) {
            let p = prior(n, w);
            prop_assert_eq!(p.len(), n + usize::from(w.is_some()));
            let z = n as f64 + w.unwrap_or(0.0);
            for (i, x) in p.iter().enumerate() {
                let want = if i < n { 1.0 / z } else { w.unwrap_or(0.0) / z };
                prop_assert!((x.exp() - want).abs() < 1e-12, "{p:?}");
            }
        }
    }

    proptest! {
        #![proptest_config(sag_testkit::config(12, 0x7265_6332))]
        /// With labels drawn from `softmax(prior + e / T)`, the fitted
        /// temperature is the maximum-likelihood one: 2000 cases put it
        /// within 25 % of the true `T` (its standard error there is about
        /// 4 %, so a miss is a six-sigma event, not chance).
        #[test]
        fn the_fitted_temperature_is_the_one_that_made_the_labels(
            ln_t in (0.1f64).ln()..(300.0f64).ln(),
            seed in 0u64..1_000_000,
        ) {
            let t = ln_t.exp();
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let k = 5;
            let prior = vec![(1.0 / k as f64).ln(); k];
            let cases: Vec<(Vec<f64>, usize)> = (0..2000)
                .map(|_| {
                    // Evidence on the scale of the temperature, so the
                    // labels are neither certain nor random.
                    let e: Vec<f64> = (0..k).map(|_| t * 2.0 * (rng.random::<f64>() - 0.5) * 3.0).collect();
                    let p = posterior(&e, &prior, t);
                    let label = draw(&p, &mut rng);
                    (e, label)
                })
                .collect();
            let fit = fit_temperature(&cases, &prior);
            prop_assert!((fit / t - 1.0).abs() < 0.25, "true {t}, fitted {fit}");
        }
    }

    proptest! {
        #![proptest_config(sag_testkit::config(12, 0x7265_6332))]
        /// Labels drawn from `softmax(prior + e / T)`, with `b` added to
        /// "none"'s logit and the prior of four interactions and "none"
        /// weighing `w`: the known cases (an interaction drawn) and the
        /// unknown ones ("none" drawn) given apart, the fit weighs them as
        /// if "none" were drawn with the prior's probability `pi = w / (4
        /// + w)` rather than the frequency `f` it was drawn with, which is
        /// a change of prior odds: the fitted bias is `b + ln(pi (1 - f) /
        /// (f (1 - pi)))` and the temperature is unchanged. 3000 cases put
        /// the temperature within 25 % and the bias within 0.35 nats (its
        /// standard error is about 0.07).
        #[test]
        fn the_fitted_calibration_is_the_one_that_made_the_labels(
            ln_t in (0.3f64).ln()..(100.0f64).ln(),
            b in -1.5f64..1.5,
            w in 0.2f64..3.0,
            seed in 0u64..1_000_000,
        ) {
            let t = ln_t.exp();
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let n = 4;
            let mut ln_prior = prior(n, Some(w));
            ln_prior[n] += b;
            let (mut known, mut unknown) = (Vec::new(), Vec::new());
            for _ in 0..3000 {
                let e: Vec<f64> = (0..=n).map(|_| t * 2.0 * (rng.random::<f64>() - 0.5) * 2.0).collect();
                let p = posterior(&e, &ln_prior, t);
                let label = draw(&p, &mut rng);
                if label == n { unknown.push((e, label)); } else { known.push((e, label)); }
            }
            let f = unknown.len() as f64 / 3000.0;
            let pi = w / (n as f64 + w);
            let expected = b + (pi * (1.0 - f) / (f * (1.0 - pi))).ln();
            let fit = fit_calibration(&known, &unknown, w);
            prop_assert!((fit.temperature / t - 1.0).abs() < 0.25, "true {t}, fitted {}", fit.temperature);
            prop_assert!((fit.none_bias - expected).abs() < 0.35, "expected {expected}, fitted {} (b {b}, f {f}, pi {pi})", fit.none_bias);
        }
    }

    /// Without unknown cases there is nothing to fit a bias on: it is 0 and
    /// the temperature is `fit_temperature`'s.
    #[test]
    fn without_unknown_cases_the_calibration_is_the_temperature() {
        let cases = vec![
            (vec![1.0, 2.0, 0.5], 1),
            (vec![3.0, 0.0, 1.0], 0),
            (vec![0.0, 1.0, 2.0], 2),
        ];
        let fit = fit_calibration(&cases, &[], 1.0);
        assert_eq!(fit.none_bias, 0.0);
        assert_eq!(
            fit.temperature,
            fit_temperature(&cases, &prior(2, Some(1.0)))
        );
        let none = fit_calibration(&[], &[], 1.0);
        assert_eq!((none.temperature, none.none_bias), (1.0, 0.0));
    }

    /// The standard errors of the weights `w_2`, `w_3` fitted by maximum
    /// likelihood to `cases` drawn at `w` and `t`: the model's logits are
    /// `prior + a e_1 + b_2 e_2 + b_3 e_3` with `a = 1 / t`, `b_k = w_k / t`,
    /// its Fisher information the sum over cases of the covariance of the
    /// options' evidence under the posterior, and `w_k = b_k / a` by the
    /// delta method.
    fn weight_standard_errors(
        cases: &[(Vec<[f64; 3]>, usize)],
        w: [f64; 3],
        t: f64,
        ln_prior: &[f64],
    ) -> [f64; 2] {
        let mut info = [[0.0f64; 3]; 3];
        let w4 = [w[0], w[1], w[2], 0.0];
        for (e, _) in cases {
            let e4: Vec<[f64; 4]> = e.iter().map(|x| [x[0], x[1], x[2], 0.0]).collect();
            let p = posterior(&combine(&e4, &w4), ln_prior, t);
            let mut m = [0.0; 3];
            for (pj, x) in p.iter().zip(e) {
                for r in 0..3 {
                    m[r] += pj * x[r];
                }
            }
            for (pj, x) in p.iter().zip(e) {
                for r in 0..3 {
                    for c in 0..3 {
                        info[r][c] += pj * (x[r] - m[r]) * (x[c] - m[c]);
                    }
                }
            }
        }
        // The inverse of the 3 x 3 information by cofactors.
        let i = info;
        let cof = |r: usize, c: usize| {
            let (r1, r2) = ((r + 1) % 3, (r + 2) % 3);
            let (c1, c2) = ((c + 1) % 3, (c + 2) % 3);
            i[r1][c1] * i[r2][c2] - i[r1][c2] * i[r2][c1]
        };
        let det: f64 = (0..3).map(|c| i[0][c] * cof(0, c)).sum();
        let inv = |r: usize, c: usize| cof(c, r) / det;
        let (a, b) = (1.0 / t, [w[1] / t, w[2] / t]);
        [0, 1].map(|k| {
            let g = [
                -b[k] / (a * a),
                if k == 0 { 1.0 / a } else { 0.0 },
                if k == 1 { 1.0 / a } else { 0.0 },
            ];
            let mut v = 0.0;
            for r in 0..3 {
                for c in 0..3 {
                    v += g[r] * inv(r, c) * g[c];
                }
            }
            v.max(0.0).sqrt()
        })
    }

    proptest! {
        #![proptest_config(sag_testkit::config(4, 0x7765_6967))]
        /// Labels drawn from `softmax(prior + (e_1 + w_2 e_2 + w_3 e_3) /
        /// T)`: the fitted weights are within five standard errors of `w_2`
        /// and `w_3` (the maximum-likelihood estimate's, from the Fisher
        /// information at the true weights; a false alarm below 6e-7 per
        /// weight), over 1500 cases; a track that never has evidence keeps
        /// weight 1. (Within 25 % of them, as this test first asked, is
        /// more than the estimate can promise where the third track decides
        /// most labels: at T = 1, w = [1, 0.57, 2.52] the fitted w_2 was
        /// 0.41, 28 % off, 3.7 of its standard errors, 0.044.)
        #[test]
        fn the_fitted_track_weights_are_the_ones_that_made_the_labels(
            ln_t in (1.0f64).ln()..(50.0f64).ln(),
            ln_w2 in (0.3f64).ln()..(3.0f64).ln(),
            ln_w3 in (0.3f64).ln()..(3.0f64).ln(),
            seed in 0u64..1_000_000,
        ) {
            let (t, w) = (ln_t.exp(), [1.0, ln_w2.exp(), ln_w3.exp()]);
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let n = 4;
            let ln_prior = prior(n, Some(1.0));
            let cases: Vec<(Vec<[f64; 3]>, usize)> = (0..1500)
                .map(|_| {
                    let e: Vec<[f64; 3]> = (0..=n)
                        .map(|_| [0, 1, 2].map(|_| t * 2.0 * (rng.random::<f64>() - 0.5) * 2.0))
                        .collect();
                    let e4: Vec<[f64; 4]> = e.iter().map(|x| [x[0], x[1], x[2], 0.0]).collect();
                    let p = posterior(&combine(&e4, &[w[0], w[1], w[2], 1.0]), &ln_prior, t);
                    let label = draw(&p, &mut rng);
                    (e, label)
                })
                .collect();
            // Four tracks, the descriptor's without evidence (its weight
            // stays 1 however free).
            let four: Vec<(Vec<[f64; 4]>, usize)> = cases
                .iter()
                .map(|(e, l)| (e.iter().map(|x| [x[0], x[1], x[2], 0.0]).collect(), *l))
                .collect();
            let fit = fit_track_weights(&four, 1.0, &[1, 2, 3]);
            prop_assert_eq!(fit[3], 1.0);
            prop_assert_eq!(fit[0], 1.0);
            let se = weight_standard_errors(&cases, w, t, &ln_prior);
            for k in 1..3 {
                prop_assert!((fit[k] - w[k]).abs() < 5.0 * se[k - 1], "track {}: true {:?}, fitted {:?}, standard errors {:?}", k, w, fit, se);
            }
            // Without the third track's evidence its weight stays 1.
            let blind: Vec<(Vec<[f64; 4]>, usize)> = cases
                .iter()
                .map(|(e, l)| (e.iter().map(|o| [o[0], o[1], 0.0, 0.0]).collect(), *l))
                .collect();
            prop_assert_eq!(fit_track_weights(&blind, 1.0, &[1, 2, 3])[2], 1.0);
            // A track not free keeps 1 whatever its evidence.
            prop_assert_eq!(fit_track_weights(&four, 1.0, &[2])[1], 1.0);
        }
    }
}
