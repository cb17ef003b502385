//! The arm-angle mapping and the relation grounding.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use glam::DVec3;
use proptest::prelude::*;
use sag_dist::angle_diff;
use sag_skeleton::grounding::{
    Arm, FacingSource, GroundingConfig, arm_angles, arm_directions, ground,
};
use sag_skeleton::{Joint, Meta, Sequence, Skeleton};

fn arm() -> impl Strategy<Value = Arm> {
    prop_oneof![Just(Arm::Left), Just(Arm::Right)]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(20170529), ..ProptestConfig::default() })]

    /// Away from the singular poses, angles -> directions -> angles is the identity.
    #[test]
    fn angles_round_trip(arm in arm(), s0 in -3.1f64..3.1, s1 in -1.55f64..1.55, e0 in -3.1f64..3.1, e1 in 0.01f64..3.13) {
        let (u, f) = arm_directions(arm, [s0, s1, e0, e1]);
        prop_assert!((u.length() - 1.0).abs() < 1e-12 && (f.length() - 1.0).abs() < 1e-12);
        let back = arm_angles(arm, u, f, None);
        for (a, b) in [s0, s1, e0, e1].iter().zip(back) {
            prop_assert!(angle_diff(*a, b).abs() < 1e-9, "{:?} -> {:?}", [s0, s1, e0, e1], back);
        }
    }

    /// Directions -> angles -> directions is the identity (any lengths).
    #[test]
    fn directions_round_trip(arm in arm(), u in proptest::array::uniform3(-1.0f64..1.0), f in proptest::array::uniform3(-1.0f64..1.0), lu in 0.1f64..0.5, lf in 0.1f64..0.5) {
        let (u, f) = (DVec3::from_array(u), DVec3::from_array(f));
        prop_assume!(u.length() > 0.1 && f.length() > 0.1);
        let (u, f) = (u.normalize(), f.normalize());
        prop_assume!(u.truncate().length() > 1e-3 && u.cross(f).length() > 1e-3);
        let a = arm_angles(arm, u * lu, f * lf, None);
        let (u2, f2) = arm_directions(arm, a);
        prop_assert!((u2 - u).length() < 1e-9 && (f2 - f).length() < 1e-9);
        prop_assert!(a[1].abs() <= FRAC_PI_2 && (0.0..=PI).contains(&a[3]));
    }
}

#[test]
fn zero_angles_are_baxters_zero_pose() {
    // Both segments horizontal, 45 degrees outward from straight ahead.
    let (u, f) = arm_directions(Arm::Left, [0.0; 4]);
    let out = DVec3::new(FRAC_PI_4.cos(), FRAC_PI_4.sin(), 0.0);
    assert!((u - out).length() < 1e-15 && (f - out).length() < 1e-15);
    let (u, _) = arm_directions(Arm::Right, [0.0; 4]);
    assert!((u - DVec3::new(out.x, -out.y, 0.0)).length() < 1e-15);
}

#[test]
fn signs_follow_baxter() {
    // A hanging arm: s1 = +90 deg.
    let a = arm_angles(Arm::Left, -DVec3::Z, DVec3::new(1.0, 0.0, -1.0), None);
    assert!((a[1] - FRAC_PI_2).abs() < 1e-12);
    // Arm pointing straight ahead: the left arm has swung right of its mount (s0 = -45 deg).
    let a = arm_angles(Arm::Left, DVec3::X, DVec3::X, None);
    assert!((a[0] + FRAC_PI_4).abs() < 1e-12 && a[1].abs() < 1e-12 && a[3].abs() < 1e-12);
    // Raised arm: s1 < 0.
    assert!(arm_angles(Arm::Right, DVec3::new(1.0, 0.0, 1.0), DVec3::Z, None)[1] < 0.0);
    // Horizontal upper arm along the mount, forearm straight down: e0 = 0, e1 = 90 deg.
    let mount = DVec3::new(FRAC_PI_4.cos(), FRAC_PI_4.sin(), 0.0);
    let a = arm_angles(Arm::Left, mount, -DVec3::Z, None);
    assert!(
        a[0].abs() < 1e-12 && a[2].abs() < 1e-12 && (a[3] - FRAC_PI_2).abs() < 1e-12,
        "{a:?}"
    );
}

#[test]
fn singular_poses_hold_the_previous_frame() {
    // Straight arm: e0 undefined, kept from the previous frame.
    let a = arm_angles(
        Arm::Left,
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(1.0, 1.0, 0.0),
        Some([0.1, 0.2, 0.7, 0.3]),
    );
    assert_eq!(a[2], 0.7);
    assert_eq!(arm_angles(Arm::Left, DVec3::X, DVec3::X, None)[2], 0.0);
    // Vertical upper arm: s0 kept.
    let a = arm_angles(Arm::Right, -DVec3::Z, DVec3::X, Some([0.4, 0.0, 0.0, 0.0]));
    assert_eq!(a[0], 0.4);
}

/// A standing body at `pos` facing `yaw`, arms hanging, built from offsets in its own frame.
fn standing(pos: DVec3, yaw: f64) -> Skeleton {
    let r = glam::DQuat::from_rotation_z(yaw);
    let mut s = Skeleton::default();
    let place = |p: DVec3| pos + r * p;
    for (j, p) in [
        (Joint::SpineBase, DVec3::new(0.0, 0.0, 0.95)),
        (Joint::SpineMid, DVec3::new(0.0, 0.0, 1.2)),
        (Joint::SpineShoulder, DVec3::new(0.0, 0.0, 1.45)),
        (Joint::Neck, DVec3::new(0.0, 0.0, 1.5)),
        (Joint::Head, DVec3::new(0.0, 0.0, 1.65)),
        (Joint::ShoulderLeft, DVec3::new(0.0, 0.18, 1.42)),
        (Joint::ShoulderRight, DVec3::new(0.0, -0.18, 1.42)),
        (Joint::ElbowLeft, DVec3::new(0.0, 0.2, 1.12)),
        (Joint::ElbowRight, DVec3::new(0.0, -0.2, 1.12)),
        (Joint::HandLeft, DVec3::new(0.05, 0.2, 0.85)),
        (Joint::HandRight, DVec3::new(0.05, -0.2, 0.85)),
        (Joint::HipLeft, DVec3::new(0.0, 0.1, 0.92)),
        (Joint::HipRight, DVec3::new(0.0, -0.1, 0.92)),
        (Joint::AnkleLeft, DVec3::new(0.0, 0.1, 0.08)),
        (Joint::AnkleRight, DVec3::new(0.0, -0.1, 0.08)),
        (Joint::FootLeft, DVec3::new(0.12, 0.1, 0.03)),
        (Joint::FootRight, DVec3::new(0.12, -0.1, 0.03)),
    ] {
        s.set(j, place(p));
    }
    s
}

fn two_people(frames: usize, walk: f64) -> Sequence {
    let fps = 30.0;
    let mut seq = Sequence {
        meta: Meta {
            name: "test".into(),
            category: "test".into(),
            source: "test".into(),
        },
        fps,
        ..Sequence::default()
    };
    for f in 0..frames {
        let t = f as f64 / fps;
        seq.timestamps.push(t);
        seq.agent1.push(standing(DVec3::ZERO, 0.0));
        // Agent 2 walks towards agent 1 along -x, facing agent 1.
        seq.agent2
            .push(standing(DVec3::new(3.0 - walk * t, 0.5, 0.0), PI));
    }
    seq
}

#[test]
fn relations_of_two_people_facing_each_other() {
    let seq = two_people(30, 0.0);
    let g = ground(&seq, &GroundingConfig::default()).unwrap();
    let r = g.relations[10];
    assert!((r.o.abs() - PI).abs() < 1e-9, "face to face: o = {}", r.o);
    assert!((r.x - glam::DVec2::new(3.0, 0.5)).length() < 1e-9);
    // Agent 2's right hand is on agent 1's left side: d[right][right] = h2R - h1R.
    let h1r = DVec3::new(0.05, -0.2, 0.85);
    let h2r = DVec3::new(3.0 - 0.05, 0.5 + 0.2, 0.85);
    assert!((r.d[1][1] - (h2r - h1r)).length() < 1e-9, "{:?}", r.d[1][1]);
    assert_eq!(g.agent1[0].facing, FacingSource::Feet);
    // Hands in the own base frame do not depend on where the agent stands.
    assert!((g.agent2[5].hands[1] - g.agent1[5].hands[1]).length() < 1e-9);
    // Hanging arms: s1 near +90 deg for both arms of both agents.
    for a in [&g.agent1[0], &g.agent2[0]] {
        for arm in a.angles {
            assert!(arm[1] > 1.3, "{arm:?}");
        }
    }
}

#[test]
fn walking_agents_face_where_they_go() {
    let seq = two_people(60, 1.0);
    let g = ground(&seq, &GroundingConfig::default()).unwrap();
    assert_eq!(g.agent2[30].facing, FacingSource::Moving);
    assert!(angle_diff(g.agent2[30].base.yaw, PI).abs() < 1e-9);
    // Walking backwards is not a change of facing.
    let mut back = two_people(60, -1.0);
    back.meta.name = "backwards".into();
    let g = ground(&back, &GroundingConfig::default()).unwrap();
    assert_eq!(g.agent2[30].facing, FacingSource::Feet);
}

#[test]
fn missing_joints_are_named() {
    let mut seq = two_people(5, 0.0);
    seq.agent2[3].clear(Joint::ElbowRight);
    let e = ground(&seq, &GroundingConfig::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("frame 3") && e.contains("agent 2") && e.contains("elbow_right"),
        "{e}"
    );
}

#[test]
fn online_grounding_equals_the_batch_grounding_frame_by_frame() {
    use sag_skeleton::grounding::{FacingSource, GroundingConfig, OnlineGrounder, ground};
    // Real recordings in which people walk (approaching, class 01 is not
    // shipped; the exchanges, class 07, have steps) and stand (05).
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/sbu");
    let mut compared = 0usize;
    let mut yaw_compared = 0usize;
    for pair in ["s01s02", "s03s02", "s04s03"] {
        for class in ["05", "07"] {
            let file = root
                .join(pair)
                .join(class)
                .join("001")
                .join("skeleton_pos.txt");
            if !file.exists() {
                continue;
            }
            let mut seq = sag_skeleton::read_any(&file).unwrap();
            sag_skeleton::clean::clean(&mut seq, &sag_skeleton::clean::CleanConfig::default())
                .unwrap();
            let batch = ground(&seq, &GroundingConfig::default()).unwrap();
            let mut online = OnlineGrounder::new(1, GroundingConfig::default());
            for (k, s) in seq.agent1.iter().enumerate() {
                let f = online.push(seq.timestamps[k], s).unwrap();
                let b = &batch.agent1[k];
                // The arm angles and the base position do not depend on the
                // facing: equal to the last bit.
                assert_eq!(f.angles, b.angles, "{pair}/{class} frame {k}");
                assert_eq!(f.base.origin, b.base.origin);
                // Where neither walks, the facing and so the hands agree.
                if f.facing != FacingSource::Moving && b.facing != FacingSource::Moving {
                    assert_eq!(f.base.yaw, b.base.yaw);
                    assert_eq!(f.hands, b.hands);
                    yaw_compared += 1;
                }
                compared += 1;
            }
            assert_eq!(online.frames(), seq.len());
        }
    }
    assert!(
        compared > 100 && yaw_compared > 100,
        "{compared} {yaw_compared}"
    );
}
