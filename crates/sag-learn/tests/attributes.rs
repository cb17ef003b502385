//! The attribute rules of Sec. VI-C at their thresholds, under the default
//! configuration: the semantics every robot behaviour hangs on.
//!
//! Models are built with exactly known means (a Weibull of shape 1 has mean
//! equal to its scale), 1 mm on either side of each threshold.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use glam::DVec3;
use sag_aog::{
    ActionFeatures, ActionModel, ActionStats, FitLimits, LimbFeatures, Motion, Relation,
    SubtaskFeatures, SubtaskModel, SubtaskStats, Target,
};
use sag_dist::{Spherical3, VonMises, Weibull};
use sag_learn::LearnConfig;
use sag_learn::attributes::{motion_attributes, relation_attributes};

/// psi_3v whose mean length is `mean` metres.
fn with_mean(mean: f64) -> Spherical3 {
    Spherical3 {
        radial: Weibull::new(1.0, mean).unwrap(),
        polar: VonMises::uniform(),
        azimuth: VonMises::uniform(),
    }
}

/// A joint sub-task whose every hand pair is far (1 m final, 0.5 m change).
fn far_subtask(object: bool) -> SubtaskModel {
    let mut st = SubtaskStats::default();
    for k in 0..3 {
        let v = DVec3::new(0.5 + 0.1 * k as f64, 0.2, 0.1);
        st.add(&SubtaskFeatures {
            facing: 3.0 + 0.1 * k as f64,
            base: [0.8, 0.1 * k as f64],
            final_distance: [[v; 2]; 2],
            distance_change: [[v; 2]; 2],
            object: object.then_some(([v; 2], [v; 2])),
            frames: 10 + k,
        })
        .unwrap();
    }
    let mut m = st.fit_pooled(&FitLimits::default()).unwrap();
    for l in 0..2 {
        for lp in 0..2 {
            m.final_distance[l][lp] = with_mean(1.0);
            m.distance_change[l][lp] = with_mean(0.5);
        }
    }
    if let Some((fin, chg)) = &mut m.object {
        *fin = [with_mean(1.0); 2];
        *chg = [with_mean(0.5); 2];
    }
    m
}

/// Agent 2's right hand (1) against agent 1's right hand (1) at the given
/// mean final distance and change.
fn right_right(final_m: f64, change_m: f64) -> SubtaskModel {
    let mut m = far_subtask(false);
    m.final_distance[1][1] = with_mean(final_m);
    m.distance_change[1][1] = with_mean(change_m);
    m
}

#[test]
fn holding_below_both_thresholds() {
    let cfg = LearnConfig::default();
    let r = relation_attributes(&right_right(0.149, 0.099), &cfg);
    assert_eq!(r.len(), 1, "{r:?}");
    assert_eq!((r[0].hand, r[0].target), (1, Target::Hand(1)));
    assert_eq!(r[0].relation, Relation::Holding);
    assert!((r[0].mean_distance - 0.149).abs() < 1e-9);
    assert!((r[0].mean_change - 0.099).abs() < 1e-9);
}

#[test]
fn approaching_when_the_change_is_too_large() {
    let cfg = LearnConfig::default();
    let r = relation_attributes(&right_right(0.149, 0.101), &cfg);
    assert_eq!(r.len(), 1, "{r:?}");
    assert_eq!(r[0].relation, Relation::Approaching);
    // Far away but moving little: no relation at all.
    assert!(relation_attributes(&right_right(0.151, 0.02), &cfg).is_empty());
    assert!(relation_attributes(&right_right(0.151, 0.2), &cfg).is_empty());
    // Everything far: nothing.
    assert!(relation_attributes(&far_subtask(true), &cfg).is_empty());
}

#[test]
fn each_hand_takes_its_nearest_qualifying_target() {
    let cfg = LearnConfig::default();
    // Agent 2's right hand: agent 1's left hand at 0.12 m, right at 0.10 m.
    let mut m = far_subtask(true);
    m.final_distance[0][1] = with_mean(0.12);
    m.distance_change[0][1] = with_mean(0.01);
    m.final_distance[1][1] = with_mean(0.10);
    m.distance_change[1][1] = with_mean(0.3);
    let r = relation_attributes(&m, &cfg);
    assert_eq!(r.len(), 1);
    assert_eq!(
        (r[0].hand, r[0].target, r[0].relation),
        (1, Target::Hand(1), Relation::Approaching)
    );
    // The cup nearer still, and held.
    if let Some((fin, chg)) = &mut m.object {
        fin[1] = with_mean(0.05);
        chg[1] = with_mean(0.02);
    }
    let r = relation_attributes(&m, &cfg);
    assert_eq!(
        (r[0].hand, r[0].target, r[0].relation),
        (1, Target::Object, Relation::Holding)
    );
    // Agent 2's left hand gets its own attribute, independently.
    m.final_distance[0][0] = with_mean(0.08);
    m.distance_change[0][0] = with_mean(0.05);
    let r = relation_attributes(&m, &cfg);
    assert_eq!(r.len(), 2);
    assert_eq!(
        (r[0].hand, r[0].target, r[0].relation),
        (0, Target::Hand(0), Relation::Holding)
    );
    assert_eq!(r[1].target, Target::Object);
    // The cup near but its distance changing by more than 0.1 m: the hand
    // approaches it, by the object's own change term.
    if let Some((_, chg)) = &mut m.object {
        chg[1] = with_mean(0.15);
    }
    let r = relation_attributes(&m, &cfg);
    assert_eq!(
        (r[1].hand, r[1].target, r[1].relation),
        (1, Target::Object, Relation::Approaching)
    );
    assert!((r[1].mean_change - 0.15).abs() < 1e-9);
}

fn action_with_moves(left: f64, right: f64) -> ActionModel {
    let mut st = ActionStats::default();
    for k in 0..3 {
        let limb = LimbFeatures {
            angle_change: [0.1 * k as f64; 4],
            final_angles: [0.2; 4],
            hand_move: DVec3::new(0.1, 0.05 * k as f64, 0.0),
            final_hand: DVec3::new(0.4, 0.2, 0.1 * k as f64),
        };
        st.add(&ActionFeatures {
            limbs: [limb, limb],
            frames: 8 + k,
        })
        .unwrap();
    }
    let mut m = st.fit_pooled(&FitLimits::default()).unwrap();
    m.limbs[0].hand_move = with_mean(left);
    m.limbs[1].hand_move = with_mean(right);
    m
}

#[test]
fn static_below_the_movement_threshold_and_moving_above() {
    let cfg = LearnConfig::default();
    assert_eq!(
        motion_attributes(&action_with_moves(0.199, 0.201), &cfg),
        [Motion::Static, Motion::Moving]
    );
    assert_eq!(
        motion_attributes(&action_with_moves(0.45, 0.02), &cfg),
        [Motion::Moving, Motion::Static]
    );
}

#[test]
fn defaults_are_the_papers_values() {
    // Sec. VI-C: the thresholds "for all interactions".
    let cfg = LearnConfig::default();
    assert_eq!(cfg.near_distance, 0.15);
    assert_eq!(cfg.holding_change, 0.1);
    assert_eq!(cfg.static_hand_movement, 0.2);
    assert_eq!(cfg.prune_transitions, 0.05);
    assert_eq!(cfg.prune_concurrency, 0.1);
}
