//! Grammar files, drawings and the posterior's terms.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

use sag_aog::{AogError, Grammar, Interval, ParseGraphs, intervals_of, labels_of};
use sag_learn::{LearnConfig, Learned, Silent, learn};
use sag_synth::{Category, SynthConfig, generate};

fn learned() -> Learned {
    let seqs: Vec<_> = (0..6)
        .map(|i| generate(Category::ShakeHands, 1, i, 3, &SynthConfig::default()).unwrap())
        .collect();
    learn(
        "shake-hands",
        &seqs,
        &{
            let mut value = LearnConfig::default();
            value.restarts = 1;
            value
        },
        &Silent,
    )
    .unwrap()
}

#[test]
fn grammar_files_round_trip_exactly_and_refuse_other_versions() {
    let l = learned();
    let text = l.grammar.to_json().unwrap();
    let back = Grammar::from_json(&text, Path::new("g.json")).unwrap();
    assert_eq!(back, l.grammar);
    assert_eq!(back.to_json().unwrap(), text);
    // On disk, atomically.
    let dir = std::env::temp_dir().join(format!("sag-aog-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("g.json");
    l.grammar.write_file(&path).unwrap();
    assert_eq!(Grammar::read_file(&path).unwrap(), l.grammar);
    // Another version, another format, a damaged file, bad parameters.
    let v2 = text.replacen("\"version\": 1", "\"version\": 2", 1);
    assert!(matches!(
        Grammar::from_json(&v2, &path),
        Err(AogError::Version { .. })
    ));
    let other = text.replacen(
        "\"format\": \"sag-grammar\"",
        "\"format\": \"something-else\"",
        1,
    );
    assert!(matches!(
        Grammar::from_json(&other, &path),
        Err(AogError::Version { .. })
    ));
    let cut = &text[..text.len() / 2];
    let e = Grammar::from_json(cut, &path).unwrap_err();
    assert!(matches!(e, AogError::Parse { line, .. } if line > 1), "{e}");
    let bad = text.replacen("\"kappa\": ", "\"kappa\": -", 1);
    assert!(
        Grammar::from_json(&bad, &path).is_err(),
        "a negative concentration must be refused"
    );
    // Tables that do not fit: not written, and not read.
    let mut wrong = l.grammar.clone();
    wrong.subtask_transitions.pop();
    assert!(matches!(wrong.to_json(), Err(AogError::Invalid(_))));
    let e = Grammar::from_json(&serde_json::to_string(&wrong).unwrap(), &path).unwrap_err();
    assert!(matches!(e, AogError::Content { .. }), "{e}");
    // A number JSON cannot carry is refused, not written as null; and
    // nothing is left behind by the failed write.
    let mut nan = l.grammar.clone();
    nan.subtasks[0].relations.push(sag_aog::RelationAttr {
        hand: 1,
        target: sag_aog::Target::Hand(1),
        relation: sag_aog::Relation::Holding,
        mean_distance: f64::NAN,
        mean_change: 0.0,
    });
    assert!(matches!(nan.to_json(), Err(AogError::NotWritable(_))));
    let out = dir.join("nan.json");
    assert!(nan.write_file(&out).is_err());
    assert!(
        std::fs::read_dir(&dir).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with("nan"))
    );
    // An attribute naming a third hand is refused.
    let mut hand = l.grammar.clone();
    hand.subtasks[0].relations.push(sag_aog::RelationAttr {
        hand: 2,
        target: sag_aog::Target::Hand(0),
        relation: sag_aog::Relation::Holding,
        mean_distance: 0.1,
        mean_change: 0.0,
    });
    assert!(matches!(hand.validate(), Err(AogError::Invalid(_))));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn dot_drawing_names_every_node_and_edge() {
    let l = learned();
    let dot = l.grammar.to_dot();
    assert!(dot.starts_with("digraph \"shake-hands\""));
    for j in 0..l.grammar.subtasks.len() {
        assert!(dot.contains(&format!("j{j} [label=\"J{j} (AND)")));
    }
    for i in 0..2 {
        for a in 0..l.grammar.actions[i].len() {
            assert!(dot.contains(&format!("a{i}_{a} [label=")));
        }
        assert_eq!(
            dot.matches(&format!(" -> a{i}_")).count(),
            l.grammar.edges.concurrency[i].len() + l.grammar.edges.action_transitions[i].len()
        );
    }
    assert!(dot.contains("holding") || dot.contains("approaching"));
    if sag_aog::dot::dot_available() {
        let out = std::env::temp_dir().join(format!("sag-aog-{}.svg", std::process::id()));
        sag_aog::dot::render(&dot, &out).unwrap();
        assert!(std::fs::read_to_string(&out).unwrap().contains("<svg"));
        std::fs::remove_file(out).unwrap();
    } else {
        assert!(
            sag_aog::dot::render(&dot, Path::new("/tmp/x.svg"))
                .unwrap_err()
                .to_string()
                .contains("Graphviz")
        );
    }
}

#[test]
fn posterior_terms_add_up_and_change_where_the_parse_changes() {
    let l = learned();
    let (g, p) = (&l.groundings[0], &l.parses[0]);
    let lp = l.grammar.log_posterior(g, p).unwrap();
    assert!(lp.total().is_finite());
    // The prior terms, recomputed here from the grammar's tables and the
    // parse's intervals (eq. 8): transitions between consecutive intervals,
    // log-normal durations, and the per-frame concurrency.
    let gr = &l.grammar;
    let trans = |table: &[Vec<f64>], labels: &[usize]| -> f64 {
        let ivs = intervals_of(labels);
        ivs.windows(2)
            .map(|w| table[w[0].label][w[1].label].ln())
            .sum()
    };
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(1.0);
    assert!(close(
        lp.subtask_transitions,
        trans(&gr.subtask_transitions, &p.j)
    ));
    assert!(close(
        lp.action_transitions[0],
        trans(&gr.action_transitions[0], &p.s1)
    ));
    assert!(close(
        lp.action_transitions[1],
        trans(&gr.action_transitions[1], &p.s2)
    ));
    let durations = |labels: &[usize], d: &dyn Fn(usize) -> sag_dist::LogNormal| -> f64 {
        intervals_of(labels)
            .iter()
            .map(|iv| d(iv.label).ln_pdf(iv.range.len() as f64))
            .sum()
    };
    assert!(close(
        lp.subtask_durations,
        durations(&p.j, &|j| gr.subtasks[j].duration)
    ));
    assert!(close(
        lp.action_durations[0],
        durations(&p.s1, &|s| gr.actions[0][s].duration)
    ));
    assert!(close(
        lp.action_durations[1],
        durations(&p.s2, &|s| gr.actions[1][s].duration)
    ));
    let concurrency: f64 = (0..p.len())
        .map(|t| gr.concurrency[p.j[t]][0][p.s1[t]].ln() + gr.concurrency[p.j[t]][1][p.s2[t]].ln())
        .sum();
    assert!(close(lp.concurrency, concurrency));
    // The relation term is the sum of the joint sub-task intervals' terms.
    let relation: f64 = intervals_of(&p.j)
        .iter()
        .map(|iv| gr.subtask_interval(g, iv).unwrap().0)
        .sum();
    assert!(close(lp.relation, relation));
    // Labels and intervals the grammar or the grounding do not have are
    // errors, not panics.
    let bad_label = Interval {
        range: 0..2,
        label: 99,
    };
    assert!(
        gr.action_interval(g, sag_skeleton::Agent::One, &bad_label)
            .is_err()
    );
    assert!(gr.subtask_interval(g, &bad_label).is_err());
    for range in [0..0, 0..g.len() + 1, g.len()..g.len() + 3] {
        let iv = Interval { range, label: 0 };
        assert!(
            gr.action_interval(g, sag_skeleton::Agent::Two, &iv)
                .is_err()
        );
        assert!(gr.subtask_interval(g, &iv).is_err());
    }
    // The motion term of agent 1 is the sum of its intervals' terms.
    let ivs = intervals_of(&p.s1);
    let by_interval: f64 = ivs
        .iter()
        .map(|iv| {
            l.grammar
                .action_interval(g, sag_skeleton::Agent::One, iv)
                .unwrap()
                .0
        })
        .sum();
    assert!((by_interval - lp.motion[0]).abs() < 1e-9 * by_interval.abs());
    // Relabelling one agent-2 interval changes agent 2's terms and the
    // concurrency, and nothing of agent 1's.
    let mut q = p.clone();
    let iv = &intervals_of(&q.s2)[0];
    let k = l.grammar.action_count(sag_skeleton::Agent::Two);
    let neighbour = intervals_of(&q.s2).get(1).map(|x| x.label);
    let new = (0..k)
        .find(|&s| s != iv.label && Some(s) != neighbour)
        .unwrap();
    for t in iv.range.clone() {
        q.s2[t] = new;
    }
    let lq = l.grammar.log_posterior(g, &q).unwrap();
    assert_eq!(lq.motion[0], lp.motion[0]);
    assert_eq!(lq.relation, lp.relation);
    assert_ne!(lq.motion[1], lp.motion[1]);
    // Parses that do not fit are refused.
    let short = ParseGraphs {
        j: vec![0; 3],
        s1: vec![0; 3],
        s2: vec![0; 3],
    };
    assert!(l.grammar.log_posterior(g, &short).is_err());
    let mut bad = p.clone();
    bad.j[0] = 99;
    assert!(l.grammar.log_posterior(g, &bad).is_err());
}

#[test]
fn intervals_and_labels_convert_both_ways() {
    let labels = vec![2, 2, 0, 0, 0, 1, 2, 2];
    let ivs = intervals_of(&labels);
    assert_eq!(
        ivs,
        vec![
            Interval {
                range: 0..2,
                label: 2
            },
            Interval {
                range: 2..5,
                label: 0
            },
            Interval {
                range: 5..6,
                label: 1
            },
            Interval {
                range: 6..8,
                label: 2
            }
        ]
    );
    assert_eq!(labels_of(&ivs, labels.len()), labels);
    assert!(intervals_of(&[]).is_empty());
}

#[test]
fn features_of_an_empty_grounding_do_not_panic() {
    let g = sag_skeleton::grounding::Grounding::default();
    assert_eq!(
        sag_aog::action_features(&g, sag_skeleton::Agent::Two, 0..5).frames,
        0
    );
    assert_eq!(sag_aog::subtask_features(&g, 3..9).frames, 0);
    let l = learned();
    // An interval past the end is clamped to the last frame.
    let n = l.groundings[0].len();
    assert_eq!(
        sag_aog::action_features(&l.groundings[0], sag_skeleton::Agent::One, n - 2..n + 10).frames,
        2
    );
}

#[test]
fn an_action_s_entropy_is_its_factors_summed() {
    // Eq. 2's four terms per limb are independent factors, so the entropy
    // of eq. 3 is the sum of theirs over both limbs, finite for every
    // action of both agents.
    let g = learned().grammar;
    for actions in &g.actions {
        for a in actions {
            let limb = |l: &sag_aog::LimbModel| {
                l.angle_change.entropy()
                    + l.final_angles.entropy()
                    + l.hand_move.entropy()
                    + l.final_hand.entropy()
            };
            let want = limb(&a.limbs[0]) + limb(&a.limbs[1]);
            assert!(want.is_finite());
            assert!((a.entropy() - want).abs() <= 1e-12 * want.abs().max(1.0));
        }
    }
}

/// Every von Mises concentration, Weibull shape and duration sigma of a
/// grammar's actions and sub-tasks, in one order.
fn spreads(g: &Grammar) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (mut kappa, mut shape, mut sigma) = (Vec::new(), Vec::new(), Vec::new());
    let mut sph = |s: &sag_dist::Spherical3, kappa: &mut Vec<f64>| {
        shape.push(s.radial.shape());
        kappa.extend([s.polar.kappa(), s.azimuth.kappa()]);
    };
    for a in g.actions.iter().flatten() {
        for l in &a.limbs {
            for p in [&l.angle_change, &l.final_angles] {
                kappa.extend(p.factors().iter().map(|v| v.kappa()));
            }
            sph(&l.hand_move, &mut kappa);
            sph(&l.final_hand, &mut kappa);
        }
        sigma.push(a.duration.sigma());
    }
    for j in &g.subtasks {
        kappa.push(j.facing.kappa());
        for s in j.final_distance.iter().chain(&j.distance_change).flatten() {
            sph(s, &mut kappa);
        }
        if let Some((fin, chg)) = &j.object {
            for s in fin.iter().chain(chg) {
                sph(s, &mut kappa);
            }
        }
        sigma.push(j.duration.sigma());
    }
    (kappa, shape, sigma)
}

#[test]
fn a_widened_grammar_caps_its_terms_and_nothing_else() {
    let g = learned().grammar;
    // The learner's own limits are what it fitted under: nothing changes.
    assert_eq!(g.widened(&sag_aog::FitLimits::default()).unwrap(), g);
    let mut lim = sag_aog::FitLimits::default();
    (lim.max_kappa, lim.max_shape, lim.min_sigma) = (8.0, 3.0, 0.35);
    let w = g.widened(&lim).unwrap();
    let (k0, s0, d0) = spreads(&g);
    let (k1, s1, d1) = spreads(&w);
    let capped = |a: &[f64], b: &[f64], f: &dyn Fn(f64) -> f64| {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert_eq!(*y, f(*x), "{x} became {y}");
        }
    };
    capped(&k0, &k1, &|k| k.min(8.0));
    capped(&s0, &s1, &|s| s.min(3.0));
    capped(&d0, &d1, &|s| s.max(0.35));
    // Some terms were narrower than that, so the caps bite.
    assert!(k0.iter().any(|&k| k > 8.0) && s0.iter().any(|&s| s > 3.0));
    assert!(d0.iter().any(|&s| s < 0.35));
    // Means, the base's Gaussian, the tables and the graph are untouched.
    for (a, b) in g.actions.iter().flatten().zip(w.actions.iter().flatten()) {
        assert_eq!(a.duration.mu(), b.duration.mu());
        assert_eq!(a.motion, b.motion);
        assert_eq!(
            a.limbs[1].final_hand.polar.mu(),
            b.limbs[1].final_hand.polar.mu()
        );
    }
    for (a, b) in g.subtasks.iter().zip(&w.subtasks) {
        assert_eq!(a.base, b.base);
        assert_eq!(a.relations, b.relations);
    }
    assert_eq!(
        (&g.action_transitions, &g.concurrency, &g.edges),
        (&w.action_transitions, &w.concurrency, &w.edges)
    );
    lim.max_kappa = f64::NAN;
    assert!(g.widened(&lim).is_err());
}
