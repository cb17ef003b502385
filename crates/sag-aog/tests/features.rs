//! The features an interval is scored by (eq. 2 and eq. 6), from its first
//! and last frames, against values worked out by hand.
#![allow(clippy::unwrap_used)]

use glam::{DVec2, DVec3};
use sag_aog::{ActionFeatures, SubtaskFeatures};
use sag_skeleton::grounding::{AgentFrame, BaseFrame, FacingSource, RelationFrame};

fn agent(angles: [[f64; 4]; 2], hands: [DVec3; 2]) -> AgentFrame {
    AgentFrame {
        angles,
        hands,
        base: BaseFrame::default(),
        facing: FacingSource::Hips,
    }
}

#[test]
fn an_actions_features_are_its_last_frame_and_the_change_to_it() {
    let first = agent(
        [[0.1, 0.2, 3.0, 0.4], [-0.5, 0.0, 0.3, 1.0]],
        [DVec3::new(0.2, 0.3, 0.9), DVec3::new(0.2, -0.3, 0.9)],
    );
    let last = agent(
        [[0.3, 0.1, -3.0, 0.4], [-0.5, 0.6, 0.3, 1.5]],
        [DVec3::new(0.4, 0.3, 1.2), DVec3::new(0.1, -0.3, 0.8)],
    );
    let f = ActionFeatures::between(&first, &last, 12);
    assert_eq!(f.frames, 12);
    // Left: e0 from 3.0 to -3.0 turns by 2 pi - 6, forward, not by -6.
    let turn = 2.0 * std::f64::consts::PI - 6.0;
    let want = [[0.2, -0.1, turn, 0.0], [0.0, 0.6, 0.0, 0.5]];
    for l in 0..2 {
        let g = &f.limbs[l];
        for k in 0..4 {
            assert!(
                (g.angle_change[k] - want[l][k]).abs() < 1e-12,
                "limb {l} angle {k}"
            );
        }
        assert_eq!(g.final_angles, last.angles[l]);
        assert!((g.hand_move - (last.hands[l] - first.hands[l])).length() < 1e-12);
        assert_eq!(g.final_hand, last.hands[l]);
    }
    assert!((f.limbs[0].hand_move - DVec3::new(0.2, 0.0, 0.3)).length() < 1e-12);
}

#[test]
fn a_subtasks_features_are_its_last_relations_and_their_change() {
    // d[l][l']: agent 2's hand l' minus agent 1's hand l, each entry its
    // own.
    let d = |s: f64| -> [[DVec3; 2]; 2] {
        [
            [DVec3::new(1.0, 0.0, 0.0) * s, DVec3::new(0.0, 2.0, 0.0) * s],
            [DVec3::new(0.0, 0.0, 3.0) * s, DVec3::new(4.0, 4.0, 0.0) * s],
        ]
    };
    // object[i][l]: the object minus agent i + 1's hand l.
    let obj = |s: f64| -> [[DVec3; 2]; 2] {
        [
            [DVec3::splat(9.0), DVec3::splat(-9.0)],
            [DVec3::new(0.1, 0.0, 0.0) * s, DVec3::new(0.0, 0.0, 0.2) * s],
        ]
    };
    let first = RelationFrame {
        o: 0.5,
        x: DVec2::new(1.0, 0.2),
        d: d(1.0),
        object: Some(obj(1.0)),
    };
    let last = RelationFrame {
        o: 3.0,
        x: DVec2::new(0.6, -0.1),
        d: d(0.25),
        object: Some(obj(3.0)),
    };
    let f = SubtaskFeatures::between(&first, &last, Some((obj(1.0), obj(3.0))), 20);
    assert_eq!(f.frames, 20);
    assert_eq!(f.facing, 3.0);
    assert_eq!(f.base, [0.6, -0.1]);
    assert_eq!(f.final_distance, d(0.25));
    for l in 0..2 {
        for lp in 0..2 {
            let want = d(0.25)[l][lp] - d(1.0)[l][lp];
            assert!(
                (f.distance_change[l][lp] - want).abs().max_element() < 1e-12,
                "[{l}][{lp}]"
            );
        }
    }
    // The object terms are agent 2's hands': the last frame's and the
    // change to it, per hand.
    let (fin, chg) = f.object.unwrap();
    assert_eq!(fin, obj(3.0)[1]);
    for lp in 0..2 {
        let want = obj(3.0)[1][lp] - obj(1.0)[1][lp];
        assert!((chg[lp] - want).abs().max_element() < 1e-12, "hand {lp}");
    }
    assert!(
        SubtaskFeatures::between(&first, &last, None, 20)
            .object
            .is_none()
    );
}
