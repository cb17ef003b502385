//! Attribute bundling (Sec. VI-C): the semantics a grammar hands the robot.
//!
//! - **Motion attributes**, per limb of an atomic action: *static* when the
//!   mean of the fitted hand-movement distribution is below
//!   [`LearnConfig::static_hand_movement`] (the paper's 0.2 m), *moving*
//!   otherwise. The paper's sentence names the two the other way round,
//!   which contradicts their meaning; we follow the meaning.
//! - **Relation attributes**, per hand of agent 2 in a joint sub-task: among
//!   the targets (agent 1's two hands, and the object when there is one)
//!   whose mean final distance is below [`LearnConfig::near_distance`]
//!   (0.15 m), the nearest; *holding* when its mean distance change is also
//!   below [`LearnConfig::holding_change`] (0.1 m), *approaching* otherwise.

use sag_aog::{ActionModel, Motion, Relation, RelationAttr, SubtaskModel, Target};

use crate::LearnConfig;

/// The motion attribute of each limb `[left, right]` of an atomic action.
pub fn motion_attributes(m: &ActionModel, cfg: &LearnConfig) -> [Motion; 2] {
    std::array::from_fn(|l| {
        if m.limbs[l].hand_move.mean_length() < cfg.static_hand_movement {
            Motion::Static
        } else {
            Motion::Moving
        }
    })
}

/// The relation attributes of a joint sub-task: for each hand of agent 2,
/// the nearest qualifying target (agent 1's hands, or the object), if any.
pub fn relation_attributes(m: &SubtaskModel, cfg: &LearnConfig) -> Vec<RelationAttr> {
    let mut out = Vec::new();
    for lp in 0..2 {
        let mut cands: Vec<(Target, f64, f64)> = (0..2)
            .map(|l| {
                (
                    Target::Hand(l),
                    m.final_distance[l][lp].mean_length(),
                    m.distance_change[l][lp].mean_length(),
                )
            })
            .collect();
        if let Some((fin, chg)) = &m.object {
            cands.push((Target::Object, fin[lp].mean_length(), chg[lp].mean_length()));
        }
        let best = cands
            .into_iter()
            .filter(|c| c.1 < cfg.near_distance)
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((target, d, c)) = best {
            let relation = if c < cfg.holding_change {
                Relation::Holding
            } else {
                Relation::Approaching
            };
            out.push(RelationAttr {
                hand: lp,
                target,
                relation,
                mean_distance: d,
                mean_change: c,
            });
        }
    }
    out
}
