//! The sweep bound of `sag_kinematics::collision::sweep_between`: no point
//! of an arm's capsules moves further than it allows, and some move a good
//! part of it (a bound that is never approached would make every caller
//! check more than it needs).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use sag_kinematics::collision::{capsule_sweep_radii, sweep_along, sweep_between};
use sag_kinematics::{ArmCapsules, Baxter, Chain, CollisionModel, Robot};

/// A configuration anywhere in the limits and a motion of up to 0.3 rad a
/// joint from it.
fn random_motion(chain: &Chain, next: &mut dyn FnMut() -> f64) -> (Vec<f64>, Vec<f64>) {
    let q: Vec<f64> = chain
        .limits()
        .iter()
        .map(|l| l.lower + next() * (l.upper - l.lower))
        .collect();
    let mut q1: Vec<f64> = q.iter().map(|x| x + 0.6 * next() - 0.3).collect();
    chain.clamp(&mut q1);
    (q, q1)
}

/// The length of each capsule end's path along the straight line in joint
/// space from `q` to `q1`, summed over fine steps: what the bounds bound.
fn travelled(chain: &Chain, arm: &ArmCapsules, q: &[f64], q1: &[f64]) -> Vec<[f64; 2]> {
    let steps = 64;
    let mut last = arm.place(chain, q, &mut Vec::new()).expect("placed");
    let mut out = vec![[0.0_f64; 2]; last.len()];
    for k in 1..=steps {
        let a = k as f64 / steps as f64;
        let qk: Vec<f64> = q.iter().zip(q1).map(|(x, y)| x + a * (y - x)).collect();
        let ck = arm.place(chain, &qk, &mut Vec::new()).expect("placed");
        for ((t, p), c) in out.iter_mut().zip(&last).zip(&ck) {
            t[0] += (c.capsule.a - p.capsule.a).length();
            t[1] += (c.capsule.b - p.capsule.b).length();
        }
        last = ck;
    }
    out
}

/// The largest share of the sweep bound any capsule end used over 500
/// random motions of up to 0.3 rad a joint; panics if one exceeds it.
fn tightest_sweep(chain: &Chain, arm: &ArmCapsules) -> f64 {
    let mut next = sag_testkit::uniform_stream(0x5a6);
    let mut tightest = 0.0_f64;
    for _ in 0..500 {
        let (q, q1) = random_motion(chain, &mut next);
        let c0 = arm.place(chain, &q, &mut Vec::new()).expect("placed");
        let bound = sweep_between(chain, &q, &q1, &c0);
        let travelled = travelled(chain, arm, &q, &q1);
        for (c, t) in c0.iter().zip(&travelled) {
            for moved in *t {
                assert!(
                    moved <= bound + 1e-12,
                    "{} moved {moved} > {bound}",
                    c.capsule.name
                );
                if bound > 0.0 {
                    tightest = tightest.max(moved / bound);
                }
            }
        }
    }
    tightest
}

#[test]
fn no_capsule_end_of_baxter_moves_further_than_the_sweep_radius_allows() {
    let b = Baxter::load().expect("Baxter's model");
    let tightest = tightest_sweep(&b.right, &b.right_capsules);
    // A bound, not a guess: some end moves a good part of it.
    assert!(
        tightest > 0.3,
        "the bound is loose: at most {tightest} of it used"
    );
}

/// Two joints 2 cm apart and a paddle reaching 0.8 m past the last:
/// the capsule's end, not the chain, makes the sweep.
#[test]
fn a_paddle_far_beyond_its_last_joint_is_within_the_sweep_radius() {
    let urdf = r#"<robot name="paddle">
      <link name="base"/><link name="l1"/><link name="l2"/><link name="tip"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.02 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="tip_fixed" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.8 0 0" rpy="0 0 0"/></joint>
    </robot>"#;
    let robot = Robot::from_urdf_str(urdf, "paddle.urdf").expect("URDF");
    let chain = robot.chain("base", "tip").expect("chain");
    let json = r#"{ "format": "sag-collision", "version": 1, "capsules": [
      { "name": "paddle", "radius": 0.02, "a": { "link": "l2" }, "b": { "link": "tip" } } ] }"#;
    let model = CollisionModel::from_json(json, "paddle.collision.json").expect("model");
    let arm = model.arm(&chain).expect("arm");
    let tightest = tightest_sweep(&chain, &arm);
    assert!(
        tightest > 0.3,
        "the bound is loose: at most {tightest} of it used"
    );
}

/// Each capsule's own row of `capsule_sweep_radii` bounds its own ends'
/// paths, and the upper arm's is tighter than the arm's (it leaves the
/// elbow and the wrist out), which is what makes it worth having.
#[test]
fn each_capsule_moves_within_its_own_sweep_and_the_upper_arm_within_less() {
    let b = Baxter::load().expect("Baxter's model");
    let (chain, arm) = (&b.right, &b.right_capsules);
    let mut next = sag_testkit::uniform_stream(0x5a7);
    let mut tighter = 0;
    for _ in 0..200 {
        let (q, q1) = random_motion(chain, &mut next);
        let c0 = arm.place(chain, &q, &mut Vec::new()).expect("placed");
        let rows = capsule_sweep_radii(chain, &q, &c0);
        assert_eq!(rows.len(), c0.len());
        let whole = sweep_between(chain, &q, &q1, &c0);
        let travelled = travelled(chain, arm, &q, &q1);
        for ((c, row), t) in c0.iter().zip(&rows).zip(&travelled) {
            let own = sweep_along(row, &q, &q1);
            assert!(
                own <= whole + 1e-12,
                "{}: own {own} > whole {whole}",
                c.capsule.name
            );
            for moved in *t {
                assert!(
                    moved <= own + 1e-12,
                    "{} moved {moved} > {own}",
                    c.capsule.name
                );
            }
            if c.capsule.name.contains("upper_arm") && own < 0.8 * whole {
                tighter += 1;
            }
        }
    }
    assert!(
        tighter > 150,
        "the upper arm's own sweep was tighter in only {tighter} of 200"
    );
}

/// Radii that do not fit the joints (as when the arm could not be placed
/// and the radii are empty) bound nothing: the sweep is infinite, so that
/// no check takes a way for one that does not move.
#[test]
fn radii_that_do_not_fit_the_joints_bound_nothing() {
    let q = [0.0; 7];
    let q1 = [0.1; 7];
    assert_eq!(sweep_along(&[], &q, &q1), f64::INFINITY);
    assert_eq!(sweep_along(&[1.0; 6], &q, &q1), f64::INFINITY);
    assert_eq!(sweep_along(&[1.0; 7], &q, &q1[..6]), f64::INFINITY);
    assert!((sweep_along(&[1.0; 7], &q, &q1) - 0.7).abs() < 1e-12);
}
