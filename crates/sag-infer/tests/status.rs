//! The robot status sampler of Sec. VII-B on learned grammars.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::{grammar, shake};
use glam::{DVec2, DVec3};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_aog::{Motion, Relation, Target};
use sag_control::Mode;
use sag_infer::{Agent1, InferError, StatusConfig, sample_status};
use sag_skeleton::grounding::BaseFrame;
use sag_synth::Category;

fn agent1() -> Agent1 {
    Agent1 {
        base: BaseFrame {
            origin: DVec3::new(2.0, -1.0, 0.0),
            yaw: 2.5,
        },
        hands: [DVec3::new(1.8, -1.1, 1.0), DVec3::new(1.7, -0.8, 1.05)],
        object: None,
    }
}

/// The first sub-task with a holding relation, the relation, and the hand
/// of agent 1 it holds.
fn holding(g: &sag_aog::Grammar) -> (usize, sag_aog::RelationAttr, usize) {
    let (j, attr) = g
        .subtasks
        .iter()
        .enumerate()
        .find_map(|(j, m)| {
            m.relations
                .iter()
                .find(|r| r.relation == Relation::Holding)
                .map(|r| (j, *r))
        })
        .expect("the grammar holds hands");
    let Target::Hand(h) = attr.target else {
        panic!("a hand-hand relation")
    };
    (j, attr, h)
}

fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

#[test]
fn a_holding_hand_targets_agent_1s_hand_in_hand_moving_mode() {
    let g = shake();
    let (j, attr, h) = holding(g);
    let a = agent1();
    for s2 in 0..g.actions[1].len() {
        let st = sample_status(g, j, s2, &a, None, &StatusConfig::default(), &mut rng(1)).unwrap();
        let arm = &st.arms[attr.hand];
        assert_eq!(arm.mode, Mode::HandMoving);
        assert_eq!(arm.hand, a.hands[h]);
        assert_eq!(&arm.desired[4..], &[0.0; 3], "wrists at 0");
    }
}

/// Of several qualifying relations for one hand, the one of shortest mean
/// distance gives the target (Sec. VI-C), whichever is listed first.
#[test]
fn of_two_relations_for_a_hand_the_nearer_gives_the_target() {
    let mut g = shake().clone();
    let (j, attr, h) = holding(&g);
    let mut farther = attr;
    farther.target = Target::Hand(1 - h.min(1));
    farther.relation = Relation::Approaching;
    farther.mean_distance = attr.mean_distance + 0.1;
    let a = agent1();
    for before in [false, true] {
        let rel = &mut g.subtasks[j].relations;
        rel.retain(|r| r.hand != attr.hand);
        if before {
            rel.insert(0, farther);
            rel.push(attr);
        } else {
            rel.push(attr);
            rel.push(farther);
        }
        let st = sample_status(&g, j, 0, &a, None, &StatusConfig::default(), &mut rng(1)).unwrap();
        assert_eq!(
            st.arms[attr.hand].hand, a.hands[h],
            "farther listed first: {before}"
        );
    }
}

#[test]
fn limbs_without_a_relation_follow_the_actions_motion_attribute() {
    let g = shake();
    let a = agent1();
    let mut seen = [false; 2];
    for (j, m) in g.subtasks.iter().enumerate() {
        for s2 in 0..g.actions[1].len() {
            let st =
                sample_status(g, j, s2, &a, None, &StatusConfig::default(), &mut rng(2)).unwrap();
            for l in 0..2 {
                if m.relations.iter().any(|r| r.hand == l) {
                    continue;
                }
                let want = match g.actions[1][s2].motion[l] {
                    Motion::Static => Mode::Static,
                    Motion::Moving => Mode::MotionMimicking,
                };
                assert_eq!(st.arms[l].mode, want, "j {j} s2 {s2} limb {l}");
                seen[usize::from(want == Mode::Static)] = true;
                // The sampled hand is placed by the sampled base.
                assert!(st.arms[l].hand.is_finite());
            }
        }
    }
    assert!(
        seen[0] && seen[1],
        "both modes occur in this grammar: {seen:?}"
    );
}

#[test]
fn the_base_meets_the_thresholds_and_is_kept_while_it_does() {
    let g = shake();
    let cfg = StatusConfig::default();
    let a = agent1();
    for (j, m) in g.subtasks.iter().enumerate() {
        let mean = DVec2::from_array(m.base.mean());
        let feasible = m.base.ln_pdf(mean.to_array()) >= cfg.position_threshold.ln()
            && m.facing.ln_pdf(m.facing.mu()) >= cfg.facing_threshold.ln();
        let first = sample_status(g, j, 0, &a, None, &cfg, &mut rng(3)).unwrap();
        if feasible {
            assert!(
                m.base.ln_pdf(first.relative_position.to_array()) >= cfg.position_threshold.ln()
            );
            assert!(m.facing.ln_pdf(first.relative_facing) >= cfg.facing_threshold.ln());
        }
        // Placed in the world from agent 1's frame.
        let (s, c) = a.base.yaw.sin_cos();
        let x = first.relative_position;
        assert!((first.base.x - (a.base.origin.x + c * x.x - s * x.y)).abs() < 1e-12);
        assert!((first.base.y - (a.base.origin.y + s * x.x + c * x.y)).abs() < 1e-12);
        assert!(
            sag_dist::angle_diff(first.base.yaw, a.base.yaw + first.relative_facing).abs() < 1e-12
        );
        // Kept while it meets the thresholds, with another seed.
        let again = sample_status(g, j, 1, &a, Some(&first), &cfg, &mut rng(4)).unwrap();
        if feasible {
            assert_eq!(again.relative_position, first.relative_position, "j {j}");
            assert_eq!(again.relative_facing, first.relative_facing, "j {j}");
        }
        // Not kept once it fails them.
        let mut far = first;
        far.relative_position = mean + DVec2::new(50.0, 0.0);
        far.relative_facing = sag_dist::wrap_angle(m.facing.mu() + std::f64::consts::PI);
        let moved = sample_status(g, j, 1, &a, Some(&far), &cfg, &mut rng(4)).unwrap();
        assert_ne!(moved.relative_position, far.relative_position);
        if m.facing.ln_pdf(far.relative_facing) < cfg.facing_threshold.ln() {
            assert_ne!(moved.relative_facing, far.relative_facing);
        }
    }
}

/// Each threshold is its own term's: a previous facing whose density is
/// between the position's threshold (0.05) and the facing's (0.3) is
/// drawn again, and a previous position whose density is between them is
/// kept (both found by bisection along the terms, where the sub-task's
/// terms reach past both thresholds).
#[test]
fn each_threshold_is_its_own_terms() {
    let g = shake();
    let cfg = StatusConfig::default();
    let a = agent1();
    let between = 0.5 * (cfg.position_threshold + cfg.facing_threshold);
    // The x in [0, hi] where `f` (falling from above `between` at 0 to
    // below it at hi) crosses it.
    let cross = |f: &dyn Fn(f64) -> f64, hi: f64| {
        let (mut lo, mut hi) = (0.0, hi);
        for _ in 0..60 {
            let m = 0.5 * (lo + hi);
            if f(m) > between.ln() { lo = m } else { hi = m }
        }
        0.5 * (lo + hi)
    };
    let (mut facings, mut positions) = (0, 0);
    for (j, m) in g.subtasks.iter().enumerate() {
        let mean = DVec2::from_array(m.base.mean());
        let mu = m.facing.mu();
        let first = sample_status(g, j, 0, &a, None, &cfg, &mut rng(6)).unwrap();
        let facing_at = |d: f64| m.facing.ln_pdf(mu + d);
        if facing_at(0.0) > between.ln() && facing_at(std::f64::consts::PI) < between.ln() {
            let mut prev = first;
            prev.relative_position = mean;
            prev.relative_facing = mu + cross(&facing_at, std::f64::consts::PI);
            let next = sample_status(g, j, 1, &a, Some(&prev), &cfg, &mut rng(7)).unwrap();
            assert_ne!(
                next.relative_facing, prev.relative_facing,
                "j {j}: facing kept"
            );
            facings += 1;
        }
        let position_at = |r: f64| m.base.ln_pdf((mean + DVec2::new(r, 0.0)).to_array());
        if position_at(0.0) > between.ln() && m.facing.ln_pdf(mu) >= cfg.facing_threshold.ln() {
            let mut prev = first;
            prev.relative_position = mean + DVec2::new(cross(&position_at, 50.0), 0.0);
            prev.relative_facing = mu;
            let next = sample_status(g, j, 1, &a, Some(&prev), &cfg, &mut rng(7)).unwrap();
            assert_eq!(
                next.relative_position, prev.relative_position,
                "j {j}: position redrawn"
            );
            positions += 1;
        }
    }
    assert!(
        facings >= 2 && positions >= 2,
        "checked {facings} facings, {positions} positions"
    );
}

/// Without a previous status, the facing is the relation term's von Mises
/// restricted to where its density is at least 0.3, which is symmetric
/// about its mean: the circular mean of 2000 draws lies within 4 standard
/// errors of it (a failure rate below 1e-4 for a correct sampler).
#[test]
fn sampled_facings_centre_on_the_terms_mean() {
    let g = shake();
    let cfg = StatusConfig::default();
    let a = agent1();
    let mut r = rng(5);
    for (j, m) in g.subtasks.iter().enumerate() {
        if m.facing.ln_pdf(m.facing.mu()) < cfg.facing_threshold.ln() {
            continue;
        }
        let n = 2000;
        let (mut sx, mut sy, mut syy) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let o = sample_status(g, j, 0, &a, None, &cfg, &mut r)
                .unwrap()
                .relative_facing;
            let d = sag_dist::angle_diff(o, m.facing.mu());
            sx += d.cos();
            sy += d.sin();
            syy += d.sin() * d.sin();
        }
        let nf = n as f64;
        let mean = sy.atan2(sx);
        // Delta method: the mean angle's standard error is sd(sin d) over
        // mean(cos d) and the square root of n.
        let sd = (syy / nf - (sy / nf).powi(2)).max(0.0).sqrt();
        let se = sd / (sx / nf).max(1e-3) / nf.sqrt();
        assert!(
            mean.abs() < 4.0 * se + 1e-9,
            "j {j}: mean offset {mean}, se {se}"
        );
    }
}

#[test]
fn the_same_seed_gives_the_same_status() {
    let g = shake();
    let a = agent1();
    let cfg = StatusConfig::default();
    let one = sample_status(g, 0, 0, &a, None, &cfg, &mut rng(9)).unwrap();
    let two = sample_status(g, 0, 0, &a, None, &cfg, &mut rng(9)).unwrap();
    assert_eq!(one, two);
}

#[test]
fn bad_labels_and_inputs_are_errors_that_say_what() {
    let g = shake();
    let cfg = StatusConfig::default();
    let a = agent1();
    let e = sample_status(g, 99, 0, &a, None, &cfg, &mut rng(1)).unwrap_err();
    assert!(
        matches!(e, InferError::NoSuchLabel { index: 99, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("joint sub-task 99"), "{e}");
    let e = sample_status(g, 0, 99, &a, None, &cfg, &mut rng(1)).unwrap_err();
    assert!(e.to_string().contains("atomic action of agent 2 99"), "{e}");
    let mut bad = a;
    bad.hands[1].x = f64::NAN;
    assert!(matches!(
        sample_status(g, 0, 0, &bad, None, &cfg, &mut rng(1)),
        Err(InferError::NonFinite(_))
    ));
}

#[test]
fn a_cup_relation_needs_a_seen_cup() {
    let g = grammar(Category::HandOver);
    let j = g
        .subtasks
        .iter()
        .position(|m| m.relations.iter().any(|r| r.target == Target::Object))
        .expect("hand over relates a hand to the cup");
    let cfg = StatusConfig::default();
    let mut a = agent1();
    assert!(matches!(
        sample_status(&g, j, 0, &a, None, &cfg, &mut rng(1)),
        Err(InferError::NoObject(_))
    ));
    a.object = Some(DVec3::new(1.5, -0.9, 1.0));
    let st = sample_status(&g, j, 0, &a, None, &cfg, &mut rng(1)).unwrap();
    let hand = g.subtasks[j]
        .relations
        .iter()
        .find(|r| r.target == Target::Object)
        .unwrap()
        .hand;
    assert_eq!(st.arms[hand].hand, a.object.unwrap());
    assert_eq!(st.arms[hand].mode, Mode::HandMoving);
}

/// Given where the robot is, a new action's final angles are drawn from
/// its final and change terms together (`sample_status_from`), so that a
/// static limb ends near where it starts; without it, from the final term
/// alone, as `sample_status` draws them, number for number. Fails if the
/// start is ignored.
#[test]
fn a_start_pulls_the_final_angles_of_a_static_limb_towards_it() {
    use sag_infer::sample_status_from;
    use sag_skeleton::grounding::{AgentFrame, FacingSource};
    let g = shake();
    let a = agent1();
    let cfg = StatusConfig::default();
    let mut checked = 0;
    for (s2, action) in g.actions[1].iter().enumerate() {
        for l in 0..2 {
            if action.motion[l] != Motion::Static {
                continue;
            }
            // The limb 0.4 rad off its final mean in every angle.
            let mean = action.limbs[l].final_angles.factors().map(|f| f.mu());
            let here = mean.map(|m| m + 0.4);
            let from = AgentFrame {
                angles: [here, here],
                hands: [DVec3::new(0.3, 0.2, 0.4), DVec3::new(0.3, -0.2, 0.4)],
                base: BaseFrame {
                    origin: DVec3::ZERO,
                    yaw: 0.0,
                },
                facing: FacingSource::Robot,
            };
            let off = |st: &sag_infer::RobotStatus| -> f64 {
                (0..4)
                    .map(|k| sag_dist::angle_diff(st.arms[l].desired[k], here[k]).abs())
                    .sum::<f64>()
            };
            let (mut given, mut alone) = (Vec::new(), Vec::new());
            for seed in 0..200 {
                let with =
                    sample_status_from(g, 0, s2, &a, None, Some(&from), &cfg, &mut rng(seed))
                        .unwrap();
                let without =
                    sample_status_from(g, 0, s2, &a, None, None, &cfg, &mut rng(seed)).unwrap();
                let plain = sample_status(g, 0, s2, &a, None, &cfg, &mut rng(seed)).unwrap();
                assert_eq!(without, plain, "no start: the draws of sample_status");
                given.push(off(&with));
                alone.push(off(&without));
            }
            // Closer on average by more than five standard errors of the
            // difference of the two means (a false alarm below 3e-7).
            let stats = |x: &[f64]| {
                let n = x.len() as f64;
                let m = x.iter().sum::<f64>() / n;
                let v = x.iter().map(|y| (y - m).powi(2)).sum::<f64>() / (n - 1.0);
                (m, v / n)
            };
            let ((mg, vg), (ma, va)) = (stats(&given), stats(&alone));
            assert!(
                mg < ma - 5.0 * (vg + va).sqrt(),
                "action {s2} limb {l}: {mg} rad given the start, {ma} alone (se {})",
                (vg + va).sqrt()
            );
            checked += 1;
        }
    }
    assert!(checked > 0, "the grammar has a static limb");
}
