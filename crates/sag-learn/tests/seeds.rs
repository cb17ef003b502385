//! The learned semantics over many seeds (issue 10's table), as a
//! diagnostic: `cargo test --release -p sag-learn --test seeds -- --ignored --nocapture`.
//! `SAG_J`, `SAG_RESTARTS`, `SAG_DECAY`, `SAG_MIN_COUNT` override the joint
//! dictionary, the restarts, the annealing decay and the fit's minimum count
//! of the table; `SAG_SEED0`, `SAG_NSEEDS` its seeds (2017 and 10);
//! `SAG_SETS=a,b` keeps the rows whose names contain `a` or `b`; `SAG_SEED`
//! the seed of `sbu_composition_by_rate`.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::print_stdout
)]

mod common;

use common::{has, resample, sbu};
use sag_aog::{Grammar, Relation, Target};
use sag_learn::{LearnConfig, Silent, learn};
use sag_skeleton::Sequence;
use sag_synth::{Category, SynthConfig, generate};

fn synth(c: Category, scenarios: &[u8]) -> Vec<Sequence> {
    synth_at(c, scenarios, SynthConfig::default().fps)
}

/// The corpus generated at another frame rate (the sensor noise is drawn
/// per frame, as a real sensor's is).
fn synth_at(c: Category, scenarios: &[u8], fps: f64) -> Vec<Sequence> {
    let mut cfg = SynthConfig::default();
    cfg.fps = fps;
    let mut v = Vec::new();
    for &(s, n) in c.table1() {
        if scenarios.contains(&s) {
            for i in 0..n {
                v.push(generate(c, s, i, 2017, &cfg).unwrap());
            }
        }
    }
    v
}

/// Gaussian jitter of `sd` metres on every joint of the odd frames (the
/// ones interpolation made), from a fixed seed.
fn jitter(s: &Sequence, sd: f64) -> Sequence {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let mut r = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
    let n = Normal::new(0.0, sd).unwrap();
    let mut out = s.clone();
    for frames in [&mut out.agent1, &mut out.agent2] {
        for f in frames.iter_mut().skip(1).step_by(2) {
            for j in f.joints.iter_mut() {
                j.position +=
                    glam::DVec3::new(n.sample(&mut r), n.sample(&mut r), n.sample(&mut r));
            }
        }
    }
    out
}

fn describe(g: &Grammar) -> String {
    let mut v: Vec<String> = g
        .subtasks
        .iter()
        .flat_map(|m| {
            m.relations.iter().map(|r| {
                format!(
                    "{} ({:.2}/{:.2}, n={})",
                    r.describe(),
                    r.mean_distance,
                    r.mean_change,
                    m.count
                )
            })
        })
        .collect();
    v.sort();
    v.join("; ")
}

#[test]
#[ignore = "diagnostic: the semantics table over seeds 2017-2026"]
fn semantics_over_seeds() {
    let sets: Vec<(&str, &str, Vec<Sequence>)> = vec![
        ("sbu shake", "shake-hands", sbu("shake-hands")),
        (
            "syn shake s1",
            "shake-hands",
            synth(Category::ShakeHands, &[1]),
        ),
        (
            "syn shake all",
            "shake-hands",
            synth(Category::ShakeHands, &[1, 2, 3, 4]),
        ),
        (
            "syn high five s1",
            "high-five",
            synth(Category::HighFive, &[1]),
        ),
        (
            "syn hand over s1",
            "hand-over",
            synth(Category::HandOver, &[1]),
        ),
        (
            "syn wave s2",
            "wave-hands",
            synth(Category::WaveHands, &[2]),
        ),
        ("syn pull up s1", "pull-up", synth(Category::PullUp, &[1])),
        (
            "sbu shake 30 fps, 1 cm jitter on the new frames",
            "shake-hands",
            sbu("shake-hands")
                .into_iter()
                .map(|s| jitter(&resample(&s, 1, 2), 0.01))
                .collect(),
        ),
        (
            "syn shake s1 15 fps",
            "shake-hands",
            synth_at(Category::ShakeHands, &[1], 15.0),
        ),
        (
            "syn shake s1 60 fps",
            "shake-hands",
            synth_at(Category::ShakeHands, &[1], 60.0),
        ),
        (
            "sbu shake 7.5 fps",
            "shake-hands",
            sbu("shake-hands")
                .into_iter()
                .map(|s| resample(&s, 2, 1))
                .collect(),
        ),
        (
            "sbu shake 30 fps",
            "shake-hands",
            sbu("shake-hands")
                .into_iter()
                .map(|s| resample(&s, 1, 2))
                .collect(),
        ),
    ];
    let only = std::env::var("SAG_SETS").unwrap_or_default();
    for (name, cat, seqs) in &sets {
        if !only.is_empty() && !only.split(',').any(|o| name.contains(o)) {
            continue;
        }
        let mut hits = 0;
        let t0 = std::time::Instant::now();
        let seed0: u64 = std::env::var("SAG_SEED0").map_or(2017, |v| v.parse().unwrap());
        let nseeds: u64 = std::env::var("SAG_NSEEDS").map_or(10, |v| v.parse().unwrap());
        for seed in seed0..seed0 + nseeds {
            let mut cfg = LearnConfig::default();
            cfg.seed = seed;
            if let Ok(j) = std::env::var("SAG_J") {
                cfg.joint_subtasks = j.parse().unwrap();
            }
            if let Ok(d) = std::env::var("SAG_DECAY") {
                cfg.anneal.decay = d.parse().unwrap();
            }
            if let Ok(m) = std::env::var("SAG_MIN_COUNT") {
                cfg.limits.min_count = m.parse().unwrap();
            }
            if let Ok(r) = std::env::var("SAG_RESTARTS") {
                cfg.restarts = r.parse().unwrap();
            }
            let l = learn(cat, seqs, &cfg, &Silent).unwrap();
            let g = &l.grammar;
            let ok = match *cat {
                "shake-hands" => has(g, 1, Target::Hand(1), &[Relation::Holding]),
                "high-five" => has(g, 1, Target::Hand(1), &[Relation::Approaching]),
                "hand-over" => {
                    has(
                        g,
                        1,
                        Target::Object,
                        &[Relation::Approaching, Relation::Holding],
                    ) || has(
                        g,
                        1,
                        Target::Hand(1),
                        &[Relation::Approaching, Relation::Holding],
                    )
                }
                "wave-hands" => g.subtasks.iter().all(|m| m.relations.is_empty()),
                _ => {
                    has(g, 1, Target::Hand(0), &[Relation::Holding])
                        && has(g, 0, Target::Hand(1), &[Relation::Holding])
                }
            };
            hits += usize::from(ok);
            println!(
                "  {name} seed {seed}: {} lp {:.1} | {}",
                if ok { "yes" } else { "no " },
                l.log_posterior,
                describe(g)
            );
        }
        println!(
            "{name}: {hits}/{nseeds} ({:.2} s per run)",
            t0.elapsed().as_secs_f64() / nseeds as f64
        );
    }
}

#[test]
#[ignore = "diagnostic: joint sub-task proposals against the planted phases"]
fn proposals_against_planted_phases() {
    use sag_skeleton::clean::clean;
    use sag_skeleton::grounding::ground;
    let cfg = LearnConfig::default();
    let mut seqs = synth(Category::ShakeHands, &[1, 2]);
    seqs.truncate(25);
    for s in seqs.iter().step_by(4) {
        let mut c = s.clone();
        clean(&mut c, &cfg.clean).unwrap();
        let g = ground(&c, &cfg.grounding).unwrap();
        let ivs = sag_learn::interval_proposals(&c, &g, None, &cfg).unwrap();
        let l = s.labels.as_ref().unwrap();
        let mut planted = Vec::new();
        for t in 1..l.joint.len() {
            if l.joint[t] != l.joint[t - 1] {
                planted.push(format!("{}:{}", t, l.joint[t]));
            }
        }
        let d: Vec<String> = (0..g.len())
            .step_by(5)
            .map(|t| format!("{:.2}", g.relations[t].d[1][1].length()))
            .collect();
        println!(
            "{} ({} frames) planted {:?}\n  proposed {:?}\n  d_rr {}",
            s.meta.name,
            s.len(),
            planted,
            ivs.iter().map(|r| r.start).collect::<Vec<_>>(),
            d.join(" ")
        );
    }
}

#[test]
#[ignore = "diagnostic: what each learned joint sub-task holds"]
fn subtask_composition() {
    let seqs = synth(Category::ShakeHands, &[1, 2]);
    let mut cfg = LearnConfig::default();
    cfg.seed = 2017;
    let l = learn("shake-hands", &seqs, &cfg, &Silent).unwrap();
    let mut rows: Vec<(usize, String)> = Vec::new();
    for ((s, g), p) in seqs.iter().zip(&l.groundings).zip(&l.parses) {
        let planted = &s.labels.as_ref().unwrap().joint;
        for iv in sag_aog::intervals_of(&p.j) {
            let f = sag_aog::subtask_features(g, iv.range.clone());
            let mut counts = std::collections::BTreeMap::new();
            for t in iv.range.clone() {
                *counts.entry(planted[t].clone()).or_insert(0) += 1;
            }
            rows.push((
                iv.label,
                format!(
                    "{} len {:3} final {:.2} change {:.2} planted {:?}",
                    s.meta.name,
                    iv.range.len(),
                    f.final_distance[1][1].length(),
                    f.distance_change[1][1].length(),
                    counts
                ),
            ));
        }
    }
    rows.sort_by_key(|r| r.0);
    for (j, m) in l.grammar.subtasks.iter().enumerate() {
        println!(
            "J{j}: final {:.3} change {:.3} n {} {:?}",
            m.final_distance[1][1].mean_length(),
            m.distance_change[1][1].mean_length(),
            m.count,
            m.relations.iter().map(|r| r.describe()).collect::<Vec<_>>()
        );
    }
    for (j, r) in rows.iter().filter(|r| r.1.contains("s2-")).take(60) {
        println!("  J{j} {r}");
    }
}

#[test]
#[ignore = "diagnostic: how long hands stay near"]
fn near_runs() {
    use sag_skeleton::clean::clean;
    use sag_skeleton::grounding::ground;
    let cfg = LearnConfig::default();
    for (name, seqs) in [
        ("sbu shake", sbu("shake-hands")),
        ("sbu exchange", sbu("hand-over")),
        ("syn shake s1", synth(Category::ShakeHands, &[1])),
        ("syn shake s2", synth(Category::ShakeHands, &[2])),
        ("syn high five s1", synth(Category::HighFive, &[1])),
        ("syn high five s4", synth(Category::HighFive, &[4])),
    ] {
        let mut runs = Vec::new();
        for s in &seqs {
            let mut c = s.clone();
            clean(&mut c, &cfg.clean).unwrap();
            let g = ground(&c, &cfg.grounding).unwrap();
            let d: Vec<f64> = g.relations.iter().map(|r| r.d[1][1].length()).collect();
            let mut best = 0usize;
            let mut cur = 0usize;
            for x in &d {
                if *x < cfg.near_distance {
                    cur += 1;
                    best = best.max(cur);
                } else {
                    cur = 0;
                }
            }
            runs.push(best as f64 / s.fps);
        }
        runs.sort_by(f64::total_cmp);
        println!(
            "{name}: longest right-right near run per clip (s): {:?}",
            runs.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>()
        );
    }
}

#[test]
#[ignore = "diagnostic: proposals of SBU at 15 and 30 fps"]
fn sbu_rates() {
    use sag_skeleton::clean::clean;
    use sag_skeleton::grounding::ground;
    let cfg = LearnConfig::default();
    for s in sbu("shake-hands").iter().take(4) {
        for (name, seq) in [("15", s.clone()), ("30", resample(s, 1, 2))] {
            let mut c = seq.clone();
            clean(&mut c, &cfg.clean).unwrap();
            let g = ground(&c, &cfg.grounding).unwrap();
            let j = sag_learn::interval_proposals(&c, &g, None, &cfg).unwrap();
            let a2 = sag_learn::interval_proposals(&c, &g, Some(sag_skeleton::Agent::Two), &cfg)
                .unwrap();
            let secs = |v: &Vec<std::ops::Range<usize>>| {
                v.iter()
                    .map(|r| format!("{:.2}", r.start as f64 / c.fps))
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            println!(
                "{} @{name}: joint [{}] | a2 [{}]",
                s.meta.name,
                secs(&j),
                secs(&a2)
            );
        }
    }
}

#[test]
#[ignore = "diagnostic: SBU joint sub-tasks at 15 and 30 fps"]
fn sbu_composition_by_rate() {
    for (name, seqs) in [
        ("15", sbu("shake-hands")),
        (
            "30",
            sbu("shake-hands")
                .into_iter()
                .map(|s| resample(&s, 1, 2))
                .collect::<Vec<_>>(),
        ),
    ] {
        let mut cfg = LearnConfig::default();
        if let Ok(seed) = std::env::var("SAG_SEED") {
            cfg.seed = seed.parse().unwrap();
        }
        let l = learn("shake-hands", &seqs, &cfg, &Silent).unwrap();
        println!("@{name} seed {}", cfg.seed);
        for (j, m) in l.grammar.subtasks.iter().enumerate() {
            println!(
                "  J{j}: n {} final {:.3} change {:.3} dur {:.1} {:?}",
                m.count,
                m.final_distance[1][1].mean_length(),
                m.distance_change[1][1].mean_length(),
                m.duration.median(),
                m.relations.iter().map(|r| r.describe()).collect::<Vec<_>>()
            );
        }
        for (g, p) in l.groundings.iter().zip(&l.parses).take(9) {
            let ivs = sag_aog::intervals_of(&p.j);
            let desc: Vec<String> = ivs
                .iter()
                .map(|iv| {
                    let f = sag_aog::subtask_features(g, iv.range.clone());
                    format!(
                        "J{}[{}..{}] {:.2}/{:.2}",
                        iv.label,
                        iv.range.start,
                        iv.range.end,
                        f.final_distance[1][1].length(),
                        f.distance_change[1][1].length()
                    )
                })
                .collect();
            println!("    {}", desc.join("  "));
        }
    }
}

#[test]
#[ignore = "diagnostic: the right-right distance around contact"]
fn contact_profiles() {
    use sag_skeleton::clean::clean;
    use sag_skeleton::grounding::ground;
    let cfg = LearnConfig::default();
    for (name, seqs) in [
        ("sbu shake", sbu("shake-hands")),
        ("syn shake s1", synth(Category::ShakeHands, &[1])),
        ("syn shake s3", synth(Category::ShakeHands, &[3])),
        ("syn high five s1", synth(Category::HighFive, &[1])),
    ] {
        for s in seqs.iter().take(3) {
            let mut c = s.clone();
            clean(&mut c, &cfg.clean).unwrap();
            let g = ground(&c, &cfg.grounding).unwrap();
            let d: Vec<f64> = g.relations.iter().map(|r| r.d[1][1].length()).collect();
            let step = (s.fps / 15.0).round().max(1.0) as usize;
            println!(
                "{name} {} ({} fps): {}",
                s.meta.name,
                s.fps,
                d.iter()
                    .step_by(step)
                    .map(|x| format!("{:.0}", x * 100.0))
                    .collect::<Vec<_>>()
                    .join(" ")
            );
        }
    }
}

#[test]
#[ignore = "diagnostic: interval counts per label, parse against grammar"]
fn label_counts() {
    let seqs = sbu("shake-hands");
    let l = learn("shake-hands", &seqs, &LearnConfig::default(), &Silent).unwrap();
    let mut counts = vec![0usize; l.grammar.subtasks.len()];
    for p in &l.parses {
        for iv in sag_aog::intervals_of(&p.j) {
            counts[iv.label] += 1;
        }
    }
    let model: Vec<usize> = l.grammar.subtasks.iter().map(|m| m.count).collect();
    println!("parse {counts:?}\nmodel {model:?}");
}
