//! Alg. 1 in the simulator on held-out synthetic recordings (Sec. VIII's
//! split): each interaction reaches its purpose, and the robot keeps its
//! limits and its distance.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use sag_aog::Grammar;
use sag_kinematics::{BasePose, Baxter};
use sag_learn::{LearnConfig, Silent, learn};
use sag_run::{RunOptions, SimRun, run_in_sim};
use sag_skeleton::Joint;
use sag_synth::{Category, SynthConfig, generate, protocol_split};

/// The grammar learned from the category's training split.
fn grammar(c: Category) -> Grammar {
    grammar_at(c, 2017)
}

/// [`grammar`] with the corpus and the learner at `seed`.
fn grammar_at(c: Category, seed: u64) -> Grammar {
    common::trained(c, seed, LearnConfig::default())
}

/// Runs five held-out test recordings spread over the test list (every
/// scenario the list holds).
fn runs(c: Category) -> Vec<SimRun> {
    let g = grammar(c);
    let (train, test) = protocol_split(c);
    let picks: Vec<_> = (0..5).map(|k| test[k * test.len() / 5]).collect();
    let dir =
        std::env::temp_dir().join(format!("sag-behaviour-{}-{}", c.name(), std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = picks
        .iter()
        .map(|&(c2, s, i)| {
            assert!(
                !train.contains(&(c2, s, i)),
                "a training recording in the test"
            );
            let seq = generate(c2, s, i, 2017, &SynthConfig::default()).unwrap();
            run_in_sim(&g, &seq, &RunOptions::default(), &dir).unwrap()
        })
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    out
}

/// Every run stays within the joint limits (measured at every step), the
/// limiters never had to step in, the robot's own motion never took a
/// pair of capsules below d_safe, and the collision guard never had to cut
/// an arm's command for the robot's own body.
fn safe(c: Category, runs: &[SimRun]) {
    let b = Baxter::load().unwrap();
    for r in runs {
        let s = &r.summary;
        assert_eq!(s.limit_interventions, 0, "{}: {s:?}", s.source);
        assert_eq!(s.robot_clearance_violations, 0, "{}: {s:?}", s.source);
        let cuts = common::body_cuts(r);
        assert_eq!(
            cuts, 0,
            "{}: {cuts} arm commands cut for the robot's body",
            s.source
        );
        for step in &r.steps {
            for chain in [&b.left, &b.right] {
                for (name, l) in chain.joint_names().iter().zip(chain.limits()) {
                    let q = step.robot.joints[name];
                    assert!(
                        q >= l.lower - 1e-9 && q <= l.upper + 1e-9,
                        "{}: {name} = {q} at {}",
                        c.name(),
                        step.t
                    );
                }
            }
        }
    }
}

fn count(runs: &[SimRun], f: impl Fn(&SimRun) -> bool) -> usize {
    runs.iter().filter(|r| f(r)).count()
}

fn report(runs: &[SimRun]) -> String {
    runs.iter()
        .map(|r| {
            let s = &r.summary;
            format!(
                "{}: contact {:?} ({:?} s, closest {:?}) cup {:?} mjad {:?}",
                s.source,
                s.contact,
                s.longest_contact_s,
                s.min_target_distance,
                s.cup_taken,
                s.mean_joint_angle_difference
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn shake_hands_holds_the_right_hand() {
    // Measured: 10 of the first 10 test recordings.
    let r = runs(Category::ShakeHands);
    safe(Category::ShakeHands, &r);
    assert!(
        count(&r, |r| r.summary.contact == Some(true)) >= 4,
        "{}",
        report(&r)
    );
    assert!(
        r.iter()
            .all(|r| r.summary.contact_targets == ["robot's right hand - agent 1's right hand"])
    );
    // The right hand reaches out and back; the left stays by the body
    // (measured: right 0.9-1.1 m, left 0.04-0.2 m).
    assert!(
        count(&r, |r| {
            let [l, rt] = r.summary.hand_extent;
            rt > 0.4 && rt > 2.0 * l
        }) >= 4,
        "{:?}",
        r.iter().map(|r| r.summary.hand_extent).collect::<Vec<_>>()
    );
}

#[test]
fn high_five_reaches_the_raised_hand() {
    // Approaching: the robot's right hand comes within 0.15 m (the
    // paper's near threshold) of agent 1's. Measured: 10 of the first 10
    // test recordings within 0.15 m, 9 within 0.1 m; a high five touches
    // for less than 0.4 s (the recorded agent 2 stays within 0.1 m for
    // 0.23-0.83 s), so the 0.4 s contact of holding is not asked.
    let r = runs(Category::HighFive);
    safe(Category::HighFive, &r);
    assert!(
        count(&r, |r| r
            .summary
            .min_target_distance
            .is_some_and(|d| d < 0.15))
            >= 4,
        "{}",
        report(&r)
    );
}

#[test]
fn hand_over_takes_the_cup() {
    // Measured: 27 of the 29 test recordings.
    let r = runs(Category::HandOver);
    safe(Category::HandOver, &r);
    assert!(
        count(&r, |r| r.summary.cup_taken == Some(true)) >= 4,
        "{}",
        report(&r)
    );
}

#[test]
fn a_seated_person_s_cup_is_reached_past_the_pedestal() {
    // At seed 6 the robot reaching down for the cups of these two seated
    // people (scenario 4) stopped its right hand next to the pedestal, and
    // the guard cut every later command there (134 and 119 of them), since
    // the controller's steps added up to a way that first closed in on the
    // pedestal: the hand stayed 0.22 and 0.42 m from the cup. Planned along
    // the servo's path, it gets within 0.05 and 0.16 m.
    let g = grammar_at(Category::HandOver, 6);
    let dir = std::env::temp_dir().join(format!("sag-pedestal-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut opts = RunOptions::default();
    opts.seed = 6;
    for i in [0, 1] {
        let seq = generate(Category::HandOver, 4, i, 6, &SynthConfig::default()).unwrap();
        let r = run_in_sim(&g, &seq, &opts, &dir).unwrap();
        assert_eq!(common::body_cuts(&r), 0, "{}", report(&[r]));
        let closest = r.summary.min_target_distance.unwrap();
        assert!(closest < 0.2, "{}", report(&[r]));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn pull_up_holds_both_hands_of_the_person() {
    // Measured: 9 of the first 10 test recordings.
    let r = runs(Category::PullUp);
    safe(Category::PullUp, &r);
    assert!(
        count(&r, |r| r.summary.contact == Some(true)) >= 4,
        "{}",
        report(&r)
    );
}

#[test]
fn wave_hands_keeps_its_hands_away_from_the_person() {
    // No approaching or holding: the robot's hands stay more than 0.5 m
    // from the person's at every step, and the right arm waves as agent 2
    // does: the right hand ranges more than 0.6 m relative to the base
    // (`hand_extent`) in 4 of these 5 runs, the left in none. With the
    // robot's motion scored by its likelihood (the paper's posterior), 1 of
    // 5: the idle actions' concentrated terms outbid the wave. Over every
    // test recording, the right arm waves in 11 of 25 at seed 2017 and in
    // 134 of 300 over twelve seeds (87 by likelihood); docs/evaluation.md.
    let r = runs(Category::WaveHands);
    safe(Category::WaveHands, &r);
    let extents: Vec<[f64; 2]> = r.iter().map(|x| x.summary.hand_extent).collect();
    let waves = extents.iter().filter(|e| e[1] > 0.6).count();
    assert!(
        waves >= 3,
        "the right arm waved in {waves} of 5: {extents:?}"
    );
    assert!(
        extents.iter().all(|e| e[0] < 0.6),
        "the left arm waved: {extents:?}"
    );
    let b = Baxter::load().unwrap();
    for run in &r {
        assert_eq!(run.summary.contact, None);
        let mut closest = f64::INFINITY;
        for step in &run.steps {
            let base = BasePose {
                x: step.robot.base[0],
                y: step.robot.base[1],
                yaw: step.robot.base[2],
            };
            for c in [&b.left, &b.right] {
                let q: Vec<f64> = c
                    .joint_names()
                    .iter()
                    .map(|n| step.robot.joints[n])
                    .collect();
                let hand = c
                    .tip_position_world(&q, &base, Baxter::BASE_HEIGHT)
                    .unwrap();
                for name in [Joint::HandLeft.name(), Joint::HandRight.name()] {
                    if let Some(h) = step.human.get(name) {
                        closest = closest.min((hand - glam::DVec3::from_array(*h)).length());
                    }
                }
            }
        }
        let s = &run.summary.source;
        assert!(
            closest.is_finite(),
            "{s}: the person's hands were never seen"
        );
        assert!(
            closest > 0.5,
            "{s}: a hand came {closest:.2} m from the person's"
        );
    }
}

#[test]
fn a_recording_that_cannot_be_grounded_whole_still_runs_and_says_so() {
    // Agent 1 loses the right hand for 40 frames (longer than cleaning
    // fills): the batch grounding refuses the recording, the loop skips
    // those frames, and the summary says what was not measured.
    let (train, test) = protocol_split(Category::ShakeHands);
    let seqs: Vec<_> = train
        .iter()
        .take(6)
        .map(|&(c, s, i)| generate(c, s, i, 2017, &SynthConfig::default()).unwrap())
        .collect();
    let mut cfg = LearnConfig::default();
    cfg.restarts = 1;
    let g = learn("shake-hands", &seqs, &cfg, &Silent).unwrap().grammar;
    let (c, s, i) = test[0];
    let mut seq = generate(c, s, i, 2017, &SynthConfig::default()).unwrap();
    for f in 20..60 {
        seq.agent1[f].clear(Joint::HandRight);
    }
    let dir = std::env::temp_dir().join(format!("sag-behaviour-gap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let r = run_in_sim(&g, &seq, &RunOptions::default(), &dir).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(r.summary.mean_joint_angle_difference, None);
    assert_eq!(r.summary.notes.len(), 1, "{:?}", r.summary.notes);
    assert!(
        r.summary.notes[0].contains("hand_right"),
        "{:?}",
        r.summary.notes
    );
    assert!(r.summary.decisions > 10);
}

#[test]
fn the_purposes_are_reached_for_other_seeds_too() {
    // Corpus, learner and sampler at seeds 1 and 2, six held-out test
    // recordings each, spread over the test list. Measured over every test
    // recording at these seeds with the learner's default (each agent's
    // dictionary size chosen by BIC; the twelve-seed scan,
    // docs/evaluation.md): Shake Hands held in 29 of 30, High Five came
    // within 0.15 m in 52 of 68, Pull Up held in 41 of 60 (12 / 8 labels
    // at seed 1, 16 of 30), Wave Hands raised the right arm in 48 of 50,
    // Hand Over took the cup in 57 of 58. The bar is set from those rates:
    // 10 of 12 where they are 0.96 or more (passed with probability 0.99;
    // a grammar that reaches its purpose half the time passes with 0.02),
    // 7 of 12 for High Five (0.96) and Pull Up (0.85; a grammar at 0.3
    // passes with 0.04). At five labels an agent (the old default) the
    // rates were 29, 67, 52 and 57 of the same and Wave Hands raised the
    // right arm in 31 of 50, which this test did not ask for then.
    // (Three recordings a seed and 5 of 6 failed a quarter of the time at
    // High Five's rate. Before the learner cut the edges of joint sub-tasks
    // and actions that no interval carries, Shake Hands at seed 1 held in
    // 1 of 15: the robot stayed in an empty sub-task.)
    let dir = std::env::temp_dir().join(format!("sag-seeds-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    type Reached = fn(&sag_run::RunSummary) -> bool;
    let purposes: [(Category, Reached, usize); 5] = [
        (Category::ShakeHands, |s| s.contact == Some(true), 10),
        (
            Category::HighFive,
            |s| s.min_target_distance.is_some_and(|d| d < 0.15),
            7,
        ),
        (Category::PullUp, |s| s.contact == Some(true), 7),
        (Category::WaveHands, |s| s.hand_extent[1] > 0.6, 10),
        (Category::HandOver, |s| s.cup_taken == Some(true), 10),
    ];
    for (c, reached, bar) in purposes {
        let mut hits = 0;
        let mut lines = Vec::new();
        for seed in [1u64, 2] {
            let g = grammar_at(c, seed);
            let (_, test) = protocol_split(c);
            let mut opts = RunOptions::default();
            opts.seed = seed;
            for k in 0..6 {
                let (c2, s, i) = test[k * test.len() / 6];
                let seq = generate(c2, s, i, seed, &SynthConfig::default()).unwrap();
                let r = run_in_sim(&g, &seq, &opts, &dir).unwrap();
                hits += usize::from(reached(&r.summary));
                lines.push(format!("seed {seed}: {}", report(&[r])));
            }
        }
        eprintln!("{}: {hits} of 12", c.name());
        assert!(
            hits >= bar,
            "{}: {hits} of 12, {bar} asked\n{}",
            c.name(),
            lines.join("\n")
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
