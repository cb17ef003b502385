//! The controller on requests from anywhere: NaN and infinite joints,
//! targets, weights and time steps, wrong lengths, obstacles anywhere. The
//! command is always finite and within the limits when the start was, and
//! never more than one speed-limited step from a finite start.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use glam::DVec3;
use proptest::prelude::*;
use sag_control::{ArmSolver, ClarabelSqp, Request, Scene, Status, Weights};
use sag_kinematics::Baxter;
use sag_kinematics::geometry::Capsule;

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -3.0f64..3.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1e300),
        1 => Just(0.0),
    ]
}

proptest! {
    #![proptest_config(sag_testkit::config(256, 20170609))]

    #[test]
    fn arbitrary_requests_get_a_safe_command(
        prev in proptest::collection::vec(any_f64(), 5..9),
        desired in proptest::collection::vec(any_f64(), 5..9),
        target in proptest::option::of(proptest::array::uniform3(any_f64())),
        w in proptest::array::uniform3(any_f64()),
        dt in any_f64(),
        obstacle in proptest::array::uniform3(-1.0f64..1.0),
        radius in 0.0f64..0.5,
    ) {
        let b = Baxter::load().unwrap();
        let scene = Scene {
            robot: Vec::new(),
            human: vec![Capsule { name: "o".into(), link: None, a: DVec3::from_array(obstacle), b: DVec3::from_array(obstacle) + DVec3::Z * 0.2, radius }],
            skip: Vec::new(),
        };
        let req = Request {
            chain: &b.right,
            arm: &b.right_capsules,
            previous: &prev,
            desired: &desired,
            measured: None,
            other: None,
            hand_target: target.map(DVec3::from_array),
            weights: Weights { hand: w[0], angles: w[1], smooth: w[2] },
            dt,
        };
        let cmd = ClarabelSqp::default().solve(&req, &scene);
        prop_assert_eq!(cmd.q.len(), 7);
        prop_assert!(cmd.q.iter().all(|x| x.is_finite()), "{:?}", cmd.q);
        let usable = prev.len() == 7 && desired.len() == 7
            && prev.iter().chain(&desired).all(|x| x.is_finite())
            && target.is_none_or(|t| t.iter().all(|x| x.is_finite()))
            && w.iter().all(|x| *x >= 0.0 && x.is_finite()) && w.iter().sum::<f64>() > 0.0
            && dt > 0.0 && dt.is_finite();
        prop_assert_eq!(matches!(cmd.status, Status::InvalidInput(_)), !usable, "{:?}", cmd.status);
        for (i, (q, l)) in cmd.q.iter().zip(b.right.limits()).enumerate() {
            if let Some(p) = prev.get(i).filter(|p| p.is_finite()) {
                if *p >= l.lower && *p <= l.upper {
                    prop_assert!(*q >= l.lower - 1e-12 && *q <= l.upper + 1e-12);
                }
                if dt > 0.0 && dt.is_finite() {
                    prop_assert!((q - p).abs() <= l.velocity * dt + 1e-9);
                }
            } else {
                prop_assert!(*q >= l.lower && *q <= l.upper);
            }
        }
    }
}
