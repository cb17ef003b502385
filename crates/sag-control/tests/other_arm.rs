//! The controller on an arm that is not Baxter: a six-joint arm described
//! only by a URDF and a collision file (`tests/data/six.*`), with the same
//! properties as on Baxter: limits, speed limits, clearance from an
//! obstacle (checked by parry3d), and progress towards reachable targets.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use std::path::Path;

use common::parry_distance;
use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_control::{ArmSolver, ClarabelSqp, Request, Scene, Settings, Weights};
use sag_kinematics::geometry::{Capsule, DisabledPairs};
use sag_kinematics::{CollisionModel, Robot};

const DT: f64 = 0.05;

fn data(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

#[test]
fn a_six_joint_arm_from_its_urdf_and_collision_file() {
    let robot = Robot::from_urdf_file(&data("six.urdf")).unwrap();
    let chain = robot.chain("base", "tool").unwrap();
    assert_eq!(chain.dof(), 6);
    let text = std::fs::read_to_string(data("six.collision.json")).unwrap();
    let model = CollisionModel::from_json(&text, "six.collision.json").unwrap();
    let arm = model.arm(&chain).unwrap();
    assert_eq!(arm.names().collect::<Vec<_>>(), ["upper", "fore", "hand"]);
    let settings = Settings::default();
    let mut r = Xoshiro256PlusPlus::seed_from_u64(6);
    let (mut runs, mut reached) = (0, 0);
    while runs < 60 {
        let q0: Vec<f64> = chain
            .limits()
            .iter()
            .map(|l| r.random_range(0.6 * l.lower..0.6 * l.upper))
            .collect();
        let goal: Vec<f64> = q0
            .iter()
            .zip(chain.limits())
            .map(|(x, l)| (x + r.random_range(-0.5..0.5)).clamp(l.lower, l.upper))
            .collect();
        let target = chain.tip_position(&goal).unwrap();
        // A ball beside the straight path of the hand.
        let start = chain.tip_position(&q0).unwrap();
        let side = (target - start).cross(DVec3::Z).normalize_or(DVec3::X);
        let centre = (start + target) * 0.5 + side * 0.1;
        let ball = Capsule {
            name: "ball".into(),
            link: None,
            a: centre,
            b: centre,
            radius: 0.04,
        };
        let all = model.capsules(&[(&chain, &q0)]).unwrap();
        // The upper arm sits on the column: the pair an SRDF disables.
        let srdf = r#"<robot name="six"><disable_collisions link1="base" link2="l2" reason="Adjacent"/></robot>"#;
        let disabled = DisabledPairs::from_srdf(srdf, "six.srdf").unwrap();
        let scene = Scene::for_arm(&all, &arm, &disabled, vec![ball.clone()]);
        assert_eq!(scene.skip, [("upper".to_owned(), "column".to_owned())]);
        // The body column is an obstacle of the arm; the arm's own capsules are not.
        assert_eq!(scene.robot.len(), 1);
        let clearance = |q: &[f64]| {
            let caps = model.capsules(&[(&chain, q)]).unwrap();
            caps.iter()
                .filter(|c| arm.contains(&c.name))
                .map(|c| {
                    let mut d = parry_distance(c, &ball);
                    // The hand may touch the column only if the start did.
                    if c.name != "upper" {
                        d = d.min(parry_distance(c, &caps[0]));
                    }
                    d
                })
                .fold(f64::INFINITY, f64::min)
        };
        if clearance(&q0) < 0.06 || clearance(&goal) < 0.06 {
            continue;
        }
        runs += 1;
        let mut q = q0.clone();
        let mut err = f64::INFINITY;
        for step in 0..150 {
            let req = Request {
                chain: &chain,
                arm: &arm,
                previous: &q,
                desired: &q0,
                measured: None,
                other: None,
                hand_target: Some(target),
                weights: Weights {
                    hand: 1.0,
                    angles: 0.0,
                    smooth: 0.01,
                },
                dt: DT,
            };
            let cmd = ClarabelSqp::new(settings).solve(&req, &scene);
            for ((x, p), l) in cmd.q.iter().zip(&q).zip(chain.limits()) {
                assert!(*x >= l.lower - 1e-12 && *x <= l.upper + 1e-12);
                assert!((x - p).abs() <= l.velocity * DT + 1e-9);
            }
            q = cmd.q;
            let c = clearance(&q);
            assert!(
                c >= settings.d_safe - 1e-9,
                "run {runs} step {step}: clearance {c}"
            );
            err = (chain.tip_position(&q).unwrap() - target).length();
            if err < 0.01 {
                break;
            }
        }
        reached += usize::from(err < 0.01);
    }
    eprintln!("six-joint arm: reached {reached} of {runs}");
    assert!(reached >= 45, "reached only {reached} of {runs}");
}
