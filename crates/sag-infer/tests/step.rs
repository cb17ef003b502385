//! One step of Alg. 1 against a brute-force evaluation of every
//! compatible pair, and seeded reproducibility.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use glam::DVec3;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_aog::{ActionFeatures, Grammar, SubtaskFeatures};
use sag_control::{ClarabelSqp, Mode, desired_from_arm_angles};
use sag_hal::{RobotGeometry, human_points};
use sag_infer::{
    Inference, InferenceConfig, Observation, Outcome, RobotMotionScore, RobotNow, RobotStatus,
};
use sag_kinematics::{BasePose, Baxter};
use sag_skeleton::clean::{CleanConfig, clean};
use sag_skeleton::grounding::{
    AgentFrame, BaseFrame, FacingSource, GroundingConfig, OnlineGrounder, ground, relation_frame,
};
use sag_synth::{Category, SynthConfig, generate};

fn ln(p: f64) -> f64 {
    if p > 0.0 { p.ln() } else { f64::NEG_INFINITY }
}

/// `ln(S(a) - S(b))` from the survival function, directly.
fn ln_ended(d: &sag_dist::LogNormal, a: f64, b: f64) -> f64 {
    (d.ln_survival(a).exp() - d.ln_survival(b).exp()).ln()
}

/// The robot as agent 2 in the state a status asks for.
fn status_frame(s: &RobotStatus) -> AgentFrame {
    let base = BaseFrame {
        origin: DVec3::new(s.base.x, s.base.y, 0.0),
        yaw: s.base.yaw,
    };
    let arm = |i: usize| {
        let a = &s.arms[i];
        let hand = if a.mode == Mode::HandMoving {
            base.to_local(a.hand + a.offset)
        } else {
            a.hand_local
        };
        (
            [a.desired[0], a.desired[1], a.desired[2], a.desired[3]],
            hand,
        )
    };
    AgentFrame {
        angles: [arm(0).0, arm(1).0],
        hands: [arm(0).1, arm(1).1],
        base,
        facing: FacingSource::Robot,
    }
}

struct Case {
    inference: Inference<ClarabelSqp>,
    obs: Observation,
    robot: RobotNow,
    t0: f64,
    first: (sag_skeleton::grounding::RelationFrame, AgentFrame),
    j0: usize,
    s2_0: usize,
    score: RobotMotionScore,
}

/// A step `k` frames into a Shake Hands recording, after the Sec. VIII
/// initialisation on its first two frames, the robot's motion scored by
/// `score`.
fn case(index: usize, k: usize, samples: usize, score: RobotMotionScore) -> Case {
    case_with(index, k, samples, score, false)
}

/// [`case`], a new robot action's final state drawn given where the arm is
/// when `from_start`.
fn case_with(
    index: usize,
    k: usize,
    samples: usize,
    score: RobotMotionScore,
    from_start: bool,
) -> Case {
    let g = common::shake().clone();
    let mut seq = generate(
        Category::ShakeHands,
        1,
        index,
        2017,
        &SynthConfig::default(),
    )
    .unwrap();
    clean(&mut seq, &CleanConfig::default()).unwrap();
    let batch = ground(&seq, &GroundingConfig::default()).unwrap();
    let mut grounder = OnlineGrounder::new(1, GroundingConfig::default());
    let a1: Vec<AgentFrame> = (0..=k)
        .map(|f| grounder.push(seq.timestamps[f], &seq.agent1[f]).unwrap())
        .collect();
    let b = Baxter::load().unwrap();
    let mut cfg = InferenceConfig::default();
    cfg.samples = samples;
    cfg.robot_motion = score;
    cfg.status.from_start = from_start;
    let mut inference = Inference::new(
        g,
        RobotGeometry::baxter(&b).unwrap(),
        ClarabelSqp::default(),
        cfg,
    )
    .unwrap();
    let t = &seq.timestamps;
    let a2 = [batch.agent2[0], batch.agent2[1]];
    let (j0, _, s2_0) = inference.initialise([t[0], t[1]], [a1[0], a1[1]], a2, [None, None]);
    for f in 2..=k {
        inference.observe(t[f], a1[f]);
    }
    let base = BasePose {
        x: a2[1].base.origin.x,
        y: a2[1].base.origin.y,
        yaw: a2[1].base.yaw,
    };
    let q = [0, 1].map(|i| desired_from_arm_angles(a2[1].angles[i]).to_vec());
    Case {
        inference,
        obs: Observation {
            t: t[k],
            agent1: a1[k],
            object: None,
            body: human_points(&seq.agent1[k]),
        },
        robot: RobotNow {
            base,
            measured: q.clone(),
            commanded: q,
        },
        t0: t[1],
        first: (relation_frame(&a1[1], &a2[1], None), a2[1]),
        j0,
        s2_0,
        score,
    }
}

/// Every pair compatible with `s1` after `(j0, s2_0)`, read off the edge
/// lists directly: concurrency edges to `s1` and to `s2`, and `j`, `s2`
/// each the previous one or reached by a transition edge.
fn brute_pairs(g: &Grammar, s1: usize, prev: Option<(usize, usize)>) -> Vec<(usize, usize)> {
    let e = &g.edges;
    let mut out = Vec::new();
    for j in 0..g.subtasks.len() {
        for s2 in 0..g.actions[1].len() {
            let c1 = e.concurrency[0].iter().any(|x| x.from == j && x.to == s1);
            let c2 = e.concurrency[1].iter().any(|x| x.from == j && x.to == s2);
            let follows = prev.is_none_or(|(pj, ps)| {
                (pj == j
                    || e.subtask_transitions
                        .iter()
                        .any(|x| x.from == pj && x.to == j))
                    && (ps == s2
                        || e.action_transitions[1]
                            .iter()
                            .any(|x| x.from == ps && x.to == s2))
            });
            if c1 && c2 && follows {
                out.push((j, s2));
            }
        }
    }
    out
}

/// The step's posterior terms of a candidate, recomputed from the
/// grammar's models for the first step after initialisation (the open
/// intervals began at `t0` with the frames `first`).
fn brute_total(c: &Case, g: &Grammar, j: usize, s1: usize, s2: usize, status: &RobotStatus) -> f64 {
    let fps = g.provenance.frame_rate_or_default();
    let robot = status_frame(status);
    let rel = relation_frame(&c.obs.agent1, &robot, None);
    let (rel0, robot0) = c.first;
    let d = (c.obs.t - c.t0) * fps + 1.0;
    let n = d.round() as usize;
    let mut total = ln(g.concurrency[j][0][s1]) + ln(g.concurrency[j][1][s2]);
    let sub = |k: usize| &g.subtasks[k];
    if j == c.j0 {
        total += sub(j).ln_likelihood(&SubtaskFeatures::between(&rel0, &rel, None, n))
            + sub(j).duration.ln_survival(d);
    } else {
        total += sub(c.j0).ln_likelihood(&SubtaskFeatures::between(&rel0, &rel0, None, 1))
            + ln_ended(&sub(c.j0).duration, 1.0, d)
            + ln(g.subtask_transitions[c.j0][j])
            + sub(j).ln_likelihood(&SubtaskFeatures::between(&rel0, &rel, None, n))
            + sub(j).duration.ln_survival(d);
    }
    let act = |k: usize| &g.actions[1][k];
    // Typicality: each robot action's motion term plus its entropy, the
    // four factors of each limb summed.
    let h = |k: usize| match c.score {
        RobotMotionScore::Likelihood => 0.0,
        _ => act(k)
            .limbs
            .iter()
            .map(|l| {
                l.angle_change.entropy()
                    + l.final_angles.entropy()
                    + l.hand_move.entropy()
                    + l.final_hand.entropy()
            })
            .sum(),
    };
    if s2 == c.s2_0 {
        total += act(s2).ln_likelihood(&ActionFeatures::between(&robot0, &robot, n))
            + h(s2)
            + act(s2).duration.ln_survival(d);
    } else {
        total += act(c.s2_0).ln_likelihood(&ActionFeatures::between(&robot0, &robot0, 1))
            + h(c.s2_0)
            + ln_ended(&act(c.s2_0).duration, 1.0, d)
            + ln(g.action_transitions[1][c.s2_0][s2])
            + act(s2).ln_likelihood(&ActionFeatures::between(&robot0, &robot, n))
            + h(s2)
            + act(s2).duration.ln_survival(d);
    }
    total
}

#[test]
fn the_step_executes_the_best_of_every_compatible_pair_by_brute_force() {
    brute_force(RobotMotionScore::Typicality);
}

#[test]
fn the_paper_s_posterior_too() {
    brute_force(RobotMotionScore::Likelihood);
}

fn brute_force(score: RobotMotionScore) {
    let mut checked = 0;
    for (index, k) in [(0, 12), (1, 25), (2, 40), (3, 55), (4, 70)] {
        let mut c = case(index, k, 2, score);
        let g = c.inference.grammar().clone();
        let s1 = c.inference.recognizer().latest().unwrap().action;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let mut probe = c.inference.clone();
        let (cands, resync) = probe
            .candidates(&c.obs, &c.robot, &mut rng.clone())
            .unwrap();
        // The pairs: each compatible one, twice (two samples), in order.
        let mut want = brute_pairs(&g, s1, Some((c.j0, c.s2_0)));
        assert_eq!(resync, want.is_empty());
        if want.is_empty() {
            want = brute_pairs(&g, s1, None);
        }
        let got: Vec<(usize, usize)> = cands.iter().map(|x| (x.j, x.s2)).collect();
        let doubled: Vec<(usize, usize)> = want.iter().flat_map(|&p| [p, p]).collect();
        assert_eq!(got, doubled, "frame {k}");
        // Each candidate's posterior, recomputed from the models.
        let mut best: Option<(f64, usize, usize)> = None;
        for x in &cands {
            let t = brute_total(&c, &g, x.j, s1, x.s2, &x.status);
            let have = x.terms.total();
            assert!(
                (t - have).abs() <= 1e-9 * t.abs().max(1.0) || (t.is_infinite() && t == have),
                "frame {k}, pair ({}, {}): brute force {t}, step {have}",
                x.j,
                x.s2
            );
            if best.is_none_or(|b| t > b.0) {
                best = Some((t, x.j, x.s2));
            }
        }
        // The step, from the same generator state, executes the best.
        let Outcome::Act(plan) = c.inference.step(&c.obs, &c.robot, &mut rng).unwrap() else {
            panic!("frame {k}: the step held");
        };
        let (t, j, s2) = best.unwrap();
        assert_eq!((plan.choice.j, plan.choice.s2), (j, s2), "frame {k}");
        assert!((plan.choice.log_posterior - t).abs() <= 1e-9 * t.abs().max(1.0));
        assert_eq!(plan.choice.s1, s1);
        assert_eq!(plan.choice.candidates, want.len());
        checked += cands.len();
    }
    assert!(checked >= 20, "only {checked} candidates compared");
}

#[test]
fn a_seeded_step_sequence_is_reproducible_bit_for_bit() {
    let run = || {
        let mut c = case(1, 20, 2, RobotMotionScore::default());
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2017);
        let mut out = Vec::new();
        for step in 0..6 {
            let mut obs = c.obs;
            obs.t += 0.2 * step as f64;
            match c.inference.step(&obs, &c.robot, &mut rng).unwrap() {
                Outcome::Act(p) => {
                    out.push(format!("{:?} {:?}", p.choice, p.q));
                    c.robot.commanded = p.q.clone();
                }
                Outcome::Hold(why) => out.push(why),
            }
        }
        out
    };
    let (a, b) = (run(), run());
    assert_eq!(a, b);
    // And another seed samples other statuses.
    let other = {
        let mut c = case(1, 20, 2, RobotMotionScore::default());
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2018);
        match c.inference.step(&c.obs, &c.robot, &mut rng).unwrap() {
            Outcome::Act(p) => format!("{:?} {:?}", p.choice, p.q),
            Outcome::Hold(why) => why,
        }
    };
    assert_ne!(a[0], other);
}

/// Drawn given where the arm is, the candidates of actions the robot would
/// begin put their arms' final angles nearer the robot's latest frame than
/// draws of the final terms alone (the same seeds): the change terms pull
/// them there. Skipping the draw, or drawing from the final terms, fails.
#[test]
fn new_actions_drawn_from_the_start_begin_where_the_arm_is() {
    let mean_change = |from_start: bool| {
        let mut c = case_with(3, 12, 8, RobotMotionScore::Typicality, from_start);
        let here = c.first.1;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let (cands, _) = c.inference.candidates(&c.obs, &c.robot, &mut rng).unwrap();
        let fresh: Vec<_> = cands.iter().filter(|x| x.s2 != c.s2_0).collect();
        assert!(!fresh.is_empty(), "no candidate begins a new action");
        let sum: f64 = fresh
            .iter()
            .map(|x| {
                (0..2)
                    .flat_map(|l| {
                        (0..4).map(move |k| {
                            sag_dist::angle_diff(x.status.arms[l].desired[k], here.angles[l][k])
                                .abs()
                        })
                    })
                    .sum::<f64>()
            })
            .sum();
        sum / (8 * fresh.len()) as f64
    };
    let (alone, given) = (mean_change(false), mean_change(true));
    assert!(
        given < 0.8 * alone,
        "mean angle change {given:.3} rad given the start, {alone:.3} from the final terms"
    );
}

/// The robot's side of the parse over several steps, its terms recomputed
/// from the grammar's models: an interval opened by a switch at one step
/// begins at the step before (its first frame that step's, so that its
/// change terms see the motion), lasts from there, and is closed at the
/// last step when the label changes again; a continued one keeps its first
/// frame and its start. The one-step brute force above cannot see where
/// an interval opened by `advance` begins.
#[test]
fn the_parse_opens_closes_and_times_its_intervals_as_eq_1_reads() {
    let g = common::shake().clone();
    let fps = g.provenance.frame_rate_or_default();
    let mut seq = generate(Category::ShakeHands, 1, 2, 2017, &SynthConfig::default()).unwrap();
    clean(&mut seq, &CleanConfig::default()).unwrap();
    let batch = ground(&seq, &GroundingConfig::default()).unwrap();
    // Steps five frames apart, the recorded agent 2 standing in for the
    // robot.
    let at = |k: usize| {
        let f = 10 + 5 * k;
        let rel = relation_frame(&batch.agent1[f], &batch.agent2[f], None);
        (seq.timestamps[f], rel, batch.agent2[f])
    };
    let frames = |a: f64, b: f64| ((b - a) * fps).max(0.0) + 1.0;
    let (nj, ns) = (g.subtasks.len(), g.actions[1].len());
    assert!(nj >= 2 && ns >= 2);
    let sub = |k: usize| &g.subtasks[k];
    let act = |k: usize| &g.actions[1][k];
    let rel_ll = |k: usize, a: &sag_skeleton::grounding::RelationFrame, b, d: f64| {
        sub(k).ln_likelihood(&SubtaskFeatures::between(a, b, None, d.round() as usize))
    };
    let act_ll = |k: usize, a: &AgentFrame, b: &AgentFrame, d: f64| {
        act(k).ln_likelihood(&ActionFeatures::between(a, b, d.round() as usize))
    };
    let close = |v: f64, want: f64, what: &str| {
        assert!(
            (v - want).abs() <= 1e-9 * want.abs().max(1.0),
            "{what}: parse {v}, recomputed {want}"
        );
    };
    let s1 = 0;
    let (t0, r0, a0) = at(0);
    let (t1, r1, a1) = at(1);
    let (t2, r2, a2) = at(2);
    let (t3, r3, a3) = at(3);
    let (j0, j1, s0, s1_) = (0, 1 % nj, 0, 1 % ns);
    // 1. Start at t0; at t1 both labels switch.
    let mut parse = sag_infer::RobotParse::start(j0, s0, t0, r0, a0, fps);
    parse.advance(j1, s1_, t1, r1, a1);
    assert_eq!((parse.j(), parse.s2()), (j1, s1_));
    assert_eq!(parse.last_robot(), &a1);
    // 2. At t2, continuing both: the intervals opened by the switch began
    // at t0 with the frames of t0.
    let c = parse.terms(&g, &[], j1, s1, s1_, t2, &r2, &a2).unwrap();
    let d = frames(t0, t2);
    close(c.relation, rel_ll(j1, &r0, &r2, d), "relation, continued");
    close(c.motion, act_ll(s1_, &a0, &a2, d), "motion, continued");
    close(
        c.durations,
        sub(j1).duration.ln_survival(d) + act(s1_).duration.ln_survival(d),
        "durations, continued",
    );
    close(c.transitions, 0.0, "transitions, continued");
    close(
        c.concurrency,
        ln(g.concurrency[j1][0][s1]) + ln(g.concurrency[j1][1][s1_]),
        "concurrency",
    );
    // 3. At t2, switching both back: the open intervals close at t1 (from
    // t0), the new ones run from t1.
    let s = parse.terms(&g, &[], j0, s1, s0, t2, &r2, &a2).unwrap();
    let (dp, dn, dnew) = (frames(t0, t1), frames(t0, t2), frames(t1, t2));
    close(
        s.relation,
        rel_ll(j1, &r0, &r1, dp) + rel_ll(j0, &r1, &r2, dnew),
        "relation, switched",
    );
    close(
        s.motion,
        act_ll(s1_, &a0, &a1, dp) + act_ll(s0, &a1, &a2, dnew),
        "motion, switched",
    );
    close(
        s.durations,
        ln_ended(&sub(j1).duration, dp, dn)
            + sub(j0).duration.ln_survival(dnew)
            + ln_ended(&act(s1_).duration, dp, dn)
            + act(s0).duration.ln_survival(dnew),
        "durations, switched",
    );
    close(
        s.transitions,
        ln(g.subtask_transitions[j1][j0]) + ln(g.action_transitions[1][s1_][s0]),
        "transitions, switched",
    );
    // 4. Continued at t2, then at t3 still continuing: the first frames
    // and the start stay those of t0.
    parse.advance(j1, s1_, t2, r2, a2);
    let c = parse.terms(&g, &[], j1, s1, s1_, t3, &r3, &a3).unwrap();
    let d = frames(t0, t3);
    close(
        c.relation,
        rel_ll(j1, &r0, &r3, d),
        "relation, continued twice",
    );
    close(
        c.motion,
        act_ll(s1_, &a0, &a3, d),
        "motion, continued twice",
    );
}
