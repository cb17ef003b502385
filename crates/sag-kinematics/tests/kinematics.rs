//! Baxter's kinematics from its URDF, checked against published figures and
//! an independent Denavit-Hartenberg model.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

use glam::{DMat4, DVec3};
use proptest::prelude::*;
use sag_kinematics::{Baxter, Chain, KinematicsError, Robot};

fn baxter() -> Baxter {
    Baxter::load().unwrap()
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 400,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20170529),
        ..ProptestConfig::default()
    }
}

/// A joint vector within the chain's limits, from unit values.
fn within(chain: &Chain, u: &[f64]) -> Vec<f64> {
    chain
        .limits()
        .iter()
        .zip(u)
        .map(|(l, t)| l.lower + t * (l.upper - l.lower))
        .collect()
}

/// Standard DH parameters of a Baxter arm (d, a, alpha, theta offset), from
/// Ju, Yang and Ma, "Kinematics Modeling and Experimental Verification of
/// Baxter Robot", CCC 2015, as used by Corke's Robotics Toolbox `mdl_baxter`.
const DH: [(f64, f64, f64, f64); 7] = [
    (0.27035, 0.069, -FRAC_PI_2, 0.0),
    (0.0, 0.0, FRAC_PI_2, FRAC_PI_2),
    (0.36435, 0.069, -FRAC_PI_2, 0.0),
    (0.0, 0.0, FRAC_PI_2, 0.0),
    (0.37429, 0.010, -FRAC_PI_2, 0.0),
    (0.0, 0.0, FRAC_PI_2, 0.0),
    (0.229525, 0.0, 0.0, 0.0),
];

/// The hand position by the DH model, in Baxter's base frame: the chain
/// starts at the S0 joint (left (0.064027, 0.259027, 0.129626), right with y
/// negated), turned about z by +-45 degrees.
fn dh_hand(left: bool, q: &[f64]) -> DVec3 {
    let side = if left { 1.0 } else { -1.0 };
    let mut t = DMat4::from_translation(DVec3::new(0.064027, side * 0.259027, 0.129626))
        * DMat4::from_rotation_z(side * FRAC_PI_4);
    for (i, &(d, a, alpha, off)) in DH.iter().enumerate() {
        t = t
            * DMat4::from_rotation_z(q[i] + off)
            * DMat4::from_translation(DVec3::new(a, 0.0, d))
            * DMat4::from_rotation_x(alpha);
    }
    t.transform_point3(DVec3::ZERO)
}

#[test]
fn zero_pose_hands_are_where_baxter_puts_them() {
    let b = baxter();
    assert_eq!(b.left.dof(), 7);
    assert_eq!(
        b.left.joint_names(),
        [
            "left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2"
        ]
    );
    let l = b.left.tip_position(&[0.0; 7]).unwrap();
    let r = b.right.tip_position(&[0.0; 7]).unwrap();
    assert!(
        (l - DVec3::new(0.7975, 0.9925, 0.3210)).length() < 1e-4,
        "{l}"
    );
    assert!(
        (r - DVec3::new(0.7975, -0.9925, 0.3210)).length() < 1e-4,
        "{r}"
    );
    // Limits and speeds come from the URDF.
    let s1 = b.left.limits()[1];
    assert!(
        (s1.lower + 2.147).abs() < 1e-9
            && (s1.upper - 1.047).abs() < 1e-9
            && (s1.velocity - 1.5).abs() < 1e-9
    );
    assert!((b.left.limits()[5].velocity - 4.0).abs() < 1e-9);
}

proptest! {
    #![proptest_config(config())]

    /// URDF forward kinematics against the independent DH model, within limits.
    #[test]
    fn matches_the_dh_model(u in proptest::collection::vec(0.0f64..1.0, 7), left in any::<bool>()) {
        let b = baxter();
        let chain = if left { &b.left } else { &b.right };
        let q = within(chain, &u);
        let urdf = chain.tip_position(&q).unwrap();
        let dh = dh_hand(left, &q);
        prop_assert!((urdf - dh).length() < 1e-4, "{urdf} vs {dh} at {q:?}");
    }

    /// The position Jacobian against central finite differences.
    #[test]
    fn jacobian_matches_finite_differences(u in proptest::collection::vec(0.0f64..1.0, 7), left in any::<bool>()) {
        let b = baxter();
        let chain = if left { &b.left } else { &b.right };
        let q = within(chain, &u);
        let mut jac = Vec::new();
        let tip = chain.tip_and_jacobian(&q, &mut jac).unwrap();
        prop_assert!((tip - chain.tip_position(&q).unwrap()).length() < 1e-12);
        let h = 1e-6;
        for i in 0..7 {
            let (mut a, mut c) = (q.clone(), q.clone());
            a[i] += h;
            c[i] -= h;
            let fd = (chain.tip_position(&a).unwrap() - chain.tip_position(&c).unwrap()) / (2.0 * h);
            prop_assert!((fd - jac[i]).length() < 1e-6, "joint {i}: {fd} vs {}", jac[i]);
        }
    }

    /// Every frame from `forward` is a rigid motion, and the last is the tip.
    #[test]
    fn forward_frames_end_at_the_tip(u in proptest::collection::vec(0.0f64..1.0, 7)) {
        let b = baxter();
        let q = within(&b.left, &u);
        let frames = b.left.forward(&q).unwrap();
        prop_assert_eq!(frames.len(), 8);
        prop_assert!((frames[7].translation - b.left.tip_position(&q).unwrap()).length() < 1e-12);
        for f in &frames {
            prop_assert!((f.rotation.length() - 1.0).abs() < 1e-12);
        }
    }
}

const TINY: &str = r#"<robot name="tiny">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/><link name="loose"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="2"/></joint>
  <joint name="j2" type="prismatic"><parent link="a"/><child link="b"/><origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="a"/><child link="c"/><origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="2"/></joint>
</robot>"#;

#[test]
fn bad_models_and_requests_give_clear_errors() {
    assert!(matches!(
        Robot::from_urdf_file(std::path::Path::new("/nonexistent/robot.urdf")),
        Err(KinematicsError::Io { .. })
    ));
    assert!(matches!(
        Robot::from_urdf_str("<robot name='x'><link", "broken.urdf"),
        Err(KinematicsError::Urdf { .. })
    ));
    let r = Robot::from_urdf_str(TINY, "tiny.urdf").unwrap();
    assert!(matches!(
        r.chain("base", "nowhere"),
        Err(KinematicsError::UnknownLink(_))
    ));
    assert!(matches!(
        r.chain("base", "loose"),
        Err(KinematicsError::BrokenChain { .. })
    ));
    let e = r.chain("base", "b").unwrap_err();
    assert!(
        matches!(e, KinematicsError::Unsupported { .. }) && e.to_string().contains("j2"),
        "{e}"
    );
    assert!(matches!(
        r.joint_limits("j9"),
        Err(KinematicsError::UnknownJoint(_))
    ));
    let c = r.chain("base", "c").unwrap();
    assert_eq!(c.dof(), 2);
    // A two-joint arm with known geometry: j1 about z at height 1, j3 about y one metre out.
    let p = c.tip_position(&[FRAC_PI_2, 0.0]).unwrap();
    assert!((p - DVec3::new(0.0, 1.0, 1.0)).length() < 1e-12, "{p}");
    assert!(matches!(
        c.tip_position(&[0.0]),
        Err(KinematicsError::WrongJointCount {
            expected: 2,
            got: 1
        })
    ));
    assert!(matches!(
        c.tip_position(&[0.0, f64::NAN]),
        Err(KinematicsError::NonFiniteJoint { index: 1 })
    ));
    let mut q = [5.0, -5.0];
    c.clamp(&mut q);
    assert_eq!(q, [1.0, -1.0]);
}

#[test]
fn the_mobile_base_moves_the_arm_in_the_world() {
    use sag_kinematics::BasePose;
    let b = baxter();
    let q = [0.0; 7];
    let local = b.left.tip_position(&q).unwrap();
    // Base 2 m ahead, 1 m to the left, turned a quarter left.
    let base = BasePose {
        x: 2.0,
        y: 1.0,
        yaw: FRAC_PI_2,
    };
    let world = b
        .left
        .tip_position_world(&q, &base, Baxter::BASE_HEIGHT)
        .unwrap();
    let want = DVec3::new(2.0 - local.y, 1.0 + local.x, Baxter::BASE_HEIGHT + local.z);
    assert!((world - want).length() < 1e-12, "{world} vs {want}");
    let frames = b
        .left
        .forward_world(&q, &base, Baxter::BASE_HEIGHT)
        .unwrap();
    assert!((frames[7].translation - world).length() < 1e-12);
}

#[test]
fn every_link_of_the_chain_has_a_pose() {
    let b = baxter();
    let q = [0.3, -0.4, 0.2, 1.0, -0.3, 0.5, 0.1];
    let poses = b.left.link_poses(&q).unwrap();
    let names: Vec<&str> = poses.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "base",
            "torso",
            "left_arm_mount",
            "left_upper_shoulder",
            "left_lower_shoulder",
            "left_upper_elbow",
            "left_lower_elbow",
            "left_upper_forearm",
            "left_lower_forearm",
            "left_wrist",
            "left_hand"
        ]
    );
    let mount = &poses[2].1;
    assert!((mount.translation - DVec3::new(0.024645, 0.219645, 0.118588)).length() < 1e-12);
    let hand = &poses[10].1;
    let frames = b.left.forward(&q).unwrap();
    assert!((hand.translation - frames[7].translation).length() < 1e-12);
    assert!(hand.rotation.dot(frames[7].rotation).abs() > 1.0 - 1e-12);
    // The moving links are the joint frames.
    assert!((poses[3].1.translation - frames[0].translation).length() < 1e-12);
}

#[test]
fn unusable_joint_limits_are_refused_with_the_joint_named() {
    let j1 = r#"<limit lower="-1" upper="1" effort="1" velocity="2"/>"#;
    for (limit, says) in [
        (
            r#"<limit lower="1" upper="-1" effort="1" velocity="2"/>"#,
            "above upper",
        ),
        (
            r#"<limit lower="NaN" upper="1" effort="1" velocity="2"/>"#,
            "finite",
        ),
        (
            r#"<limit lower="-1" upper="inf" effort="1" velocity="2"/>"#,
            "finite",
        ),
        (
            r#"<limit lower="-1" upper="1" effort="1" velocity="0"/>"#,
            "velocity",
        ),
        (
            r#"<limit lower="-1" upper="1" effort="1" velocity="-3"/>"#,
            "velocity",
        ),
        ("", "no <limit>"),
    ] {
        let text = TINY.replacen(j1, limit, 1);
        assert_ne!(text, TINY, "the test must change j1's limit");
        match Robot::from_urdf_str(&text, "bad.urdf") {
            Err(e @ KinematicsError::BadLimits { .. }) => {
                let m = e.to_string();
                assert!(
                    m.contains("bad.urdf") && m.contains("\"j1\"") && m.contains(says),
                    "{m}"
                );
            }
            other => panic!("{limit}: {other:?}"),
        }
    }
    // Clamping with the limits of a model that loads never panics.
    let r = Robot::from_urdf_str(TINY, "tiny.urdf").unwrap();
    let c = r.chain("base", "c").unwrap();
    let mut q = [f64::NAN, 7.0];
    c.clamp(&mut q);
    assert!(q[1] == 1.0);
}
