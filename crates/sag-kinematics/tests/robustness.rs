//! Robot files and joint vectors from anywhere: damaged URDF, SRDF and
//! collision files are refused with an error that names them (and the line,
//! where the format has lines to name), arbitrary joint vectors get an
//! error or a finite answer, never a panic. `cargo xtask fuzz` runs 100 000
//! cases of each file test.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use sag_kinematics::collision::BAXTER_COLLISION;
use sag_kinematics::geometry::{BAXTER_SRDF, DisabledPairs};
use sag_kinematics::{Baxter, CollisionModel, KinematicsError, Robot};

/// The six-joint arm of sag-control's tests: small, so that many cases run.
const SIX: &str = include_str!("../../sag-control/tests/data/six.urdf");

proptest! {
    #![proptest_config(sag_testkit::config(256, 20170603))]

    #[test]
    fn mutated_urdf_files_are_refused_or_load_usable_chains(muts in sag_testkit::mutations(" a-z0-9.=\"/<>\\\\n-")) {
        let t = sag_testkit::mutate(SIX, &muts);
        match Robot::from_urdf_str(&t, "six.urdf") {
            Ok(r) => {
                // Whatever loads has usable limits and computes finite poses.
                if let Ok(c) = r.chain("base", "tool") {
                    for l in c.limits() {
                        prop_assert!(l.lower <= l.upper && l.velocity > 0.0);
                    }
                    // Joint values within the limits always give a pose.
                    let q: Vec<f64> = c.limits().iter().map(|l| l.lower.max(-1.0).min(l.upper)).collect();
                    prop_assert!(c.tip_position(&q).is_ok());
                }
            }
            Err(e) => prop_assert!(e.to_string().starts_with("six.urdf: "), "{e}"),
        }
    }

    #[test]
    fn mutated_srdf_files_are_refused_with_their_line(muts in sag_testkit::mutations(" a-z0-9_=\"/<>!\\\\n-")) {
        let t = sag_testkit::mutate(BAXTER_SRDF, &muts);
        if let Err(e) = DisabledPairs::from_srdf(&t, "b.srdf") {
            let m = e.to_string();
            prop_assert!(sag_testkit::error_names_position(&m, "b.srdf", &t), "{m}");
        }
    }

    #[test]
    fn mutated_collision_files_are_refused_with_their_position(muts in sag_testkit::mutations(" a-z0-9_.,:{}\\\\[\\\\]\"\\\\n-")) {
        let t = sag_testkit::mutate(BAXTER_COLLISION, &muts);
        match CollisionModel::from_json(&t, "c.json") {
            Ok(m) => {
                for c in &m.capsules {
                    prop_assert!(c.radius > 0.0 && c.radius.is_finite());
                }
            }
            Err(e @ KinematicsError::Collision { .. }) => {
                prop_assert!(e.to_string().starts_with("c.json: "), "{e}");
            }
            Err(other) => prop_assert!(false, "unexpected {other}"),
        }
    }
}

fn any_joint() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -10.0f64..10.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
    ]
}

proptest! {
    #![proptest_config(sag_testkit::config(512, 20170604))]

    #[test]
    fn arbitrary_joint_vectors_get_an_error_or_a_finite_answer(q in proptest::collection::vec(any_joint(), 0..10)) {
        let b = Baxter::load().unwrap();
        let finite = q.len() == 7 && q.iter().all(|x| x.is_finite());
        let mut jac = Vec::new();
        let mut poses = Vec::new();
        match b.right.tip_and_jacobian(&q, &mut jac) {
            Ok(p) => {
                prop_assert!(finite);
                // Huge angles lose precision but stay finite.
                prop_assert!(p.is_finite() && jac.iter().all(|c| c.is_finite()));
            }
            Err(_) => prop_assert!(!finite),
        }
        prop_assert_eq!(b.right.link_poses_into(&q, &mut poses).is_ok(), finite);
        prop_assert_eq!(b.right_capsules.place(&b.right, &q, &mut poses).is_ok(), finite);
        prop_assert_eq!(b.capsules(&[0.0; 7], &q).is_ok(), finite);
        let mut c = q.clone();
        if q.len() == 7 {
            b.right.clamp(&mut c);
        }
    }
}
