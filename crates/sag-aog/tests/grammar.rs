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
        &LearnConfig {
            restarts: 1,
            ..LearnConfig::default()
        },
        &Silent,
    )
    .unwrap()
}

#[test]
fn grammar_files_round_trip_exactly_and_refuse_other_versions() {
    let l = learned();
    let text = l.grammar.to_json();
    let back = Grammar::from_json(&text, Path::new("g.json")).unwrap();
    assert_eq!(back, l.grammar);
    assert_eq!(back.to_json(), text);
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
    let mut wrong = l.grammar.clone();
    wrong.subtask_transitions.pop();
    assert!(Grammar::from_json(&wrong.to_json(), &path).is_err());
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
    let sum = lp.motion[0]
        + lp.motion[1]
        + lp.relation
        + lp.subtask_durations
        + lp.action_durations[0]
        + lp.action_durations[1]
        + lp.action_transitions[0]
        + lp.action_transitions[1]
        + lp.concurrency
        + lp.subtask_transitions;
    assert!((sum - lp.total()).abs() < 1e-9 * sum.abs());
    // The motion term of agent 1 is the sum of its intervals' terms.
    let ivs = intervals_of(&p.s1);
    let by_interval: f64 = ivs
        .iter()
        .map(|iv| l.grammar.action_interval(g, sag_skeleton::Agent::One, iv).0)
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
