//! Progress and safety of the controller of eq. 13 in closed loop, with
//! clearances computed independently of the controller by parry3d-f64's own
//! shape distance query (not sag-kinematics' segment code the solver uses).
//!
//! What is claimed, and measured on the fixed seeds below:
//! - From a free start, with the hand term alone, every control step brings
//!   the hand at least 20 % closer to a reachable target while it is more
//!   than 1 cm away (the worst step of 300 cases was 27 %).
//! - A target on the far side of an obstacle (a capsule whose axis the
//!   straight path passes 6-10 cm from, so that path would violate
//!   `d_safe`): no step of any run comes closer than `d_safe`, and at least
//!   55 of 100 runs reach the target within 1 cm in 200 steps (72 measured;
//!   a local method can stall on an obstacle, the others end there safely).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::{LEFT_REST, parry_distance, within};

use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_control::{ArmSolver, ClarabelSqp, Request, Scene, Settings, Weights};
use sag_kinematics::Baxter;
use sag_kinematics::geometry::Capsule;

const DT: f64 = 0.05;

/// Clearance of the right arm at `q` from `obstacles`, by parry3d.
fn clearance(b: &Baxter, q: &[f64], obstacles: &[Capsule]) -> f64 {
    let caps = b.capsules(&LEFT_REST, q).unwrap();
    let mut m = f64::INFINITY;
    for c in caps.iter().filter(|c| c.name.starts_with("right_")) {
        for o in obstacles {
            m = m.min(parry_distance(c, o));
        }
    }
    m
}

/// A start in the given fraction of each joint's range, and a goal within
/// `spread` radians of it per joint, inside the limits.
fn start_and_goal(
    b: &Baxter,
    r: &mut Xoshiro256PlusPlus,
    range: (f64, f64),
    spread: f64,
) -> (Vec<f64>, Vec<f64>) {
    let u: Vec<f64> = (0..7).map(|_| r.random_range(range.0..range.1)).collect();
    let q = within(b, &u);
    let goal = q
        .iter()
        .zip(b.right.limits())
        .map(|(x, l)| (x + r.random_range(-spread..spread)).clamp(l.lower, l.upper))
        .collect();
    (q, goal)
}

fn hand_only() -> Weights {
    Weights {
        hand: 1.0,
        angles: 0.0,
        smooth: 0.0,
    }
}

#[test]
fn parry_agrees_with_the_exact_segment_distance() {
    // The reference is itself checked: two crossed capsules 0.3 m apart.
    let a = Capsule {
        name: "a".into(),
        link: None,
        a: DVec3::new(0.0, -1.0, 0.0),
        b: DVec3::new(0.0, 1.0, 0.0),
        radius: 0.05,
    };
    let b = Capsule {
        name: "b".into(),
        link: None,
        a: DVec3::new(-1.0, 0.0, 0.3),
        b: DVec3::new(1.0, 0.0, 0.3),
        radius: 0.1,
    };
    assert!((parry_distance(&a, &b) - 0.15).abs() < 1e-9);
}

#[test]
fn every_step_closes_a_fifth_of_the_distance_to_a_reachable_target() {
    let b = Baxter::load().unwrap();
    let mut r = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut solver = ClarabelSqp::new(Settings::default());
    let mut worst: f64 = 1.0;
    for case in 0..300 {
        let (mut q, goal) = start_and_goal(&b, &mut r, (0.1, 0.9), 0.4);
        let target = b.right.tip_position(&goal).unwrap();
        let desired = q.clone();
        let mut err = (b.right.tip_position(&q).unwrap() - target).length();
        for step in 0..60 {
            if err < 0.01 {
                break;
            }
            let req = Request {
                chain: &b.right,
                arm: &b.right_capsules,
                previous: &q,
                desired: &desired,
                measured: None,
                other: None,
                hand_target: Some(target),
                weights: hand_only(),
                dt: DT,
            };
            q = solver.solve(&req, &Scene::default()).q;
            let next = (b.right.tip_position(&q).unwrap() - target).length();
            assert!(
                next <= 0.8 * err,
                "case {case} step {step}: {err:.4} m -> {next:.4} m"
            );
            worst = worst.min((err - next) / err);
            err = next;
        }
        assert!(err < 0.01, "case {case}: still {err} m away");
    }
    eprintln!("worst fraction closed in one step: {worst:.3}");
}

#[test]
fn targets_behind_an_obstacle_are_reached_without_violating_d_safe() {
    let b = Baxter::load().unwrap();
    let settings = Settings::default();
    let mut r = Xoshiro256PlusPlus::seed_from_u64(11);
    let (mut runs, mut reached) = (0, 0);
    while runs < 100 {
        let (mut q, goal) = start_and_goal(&b, &mut r, (0.2, 0.8), 0.5);
        let hand = b.right.tip_position(&q).unwrap();
        let target = b.right.tip_position(&goal).unwrap();
        if (target - hand).length() < 0.25 {
            continue;
        }
        // A pole across the straight path, its axis 6-10 cm from it.
        let dir = (target - hand).normalize();
        let side = dir.cross(DVec3::Z).normalize_or(DVec3::X);
        let axis = dir.cross(side).normalize();
        let mid = (hand + target) * 0.5 + side * r.random_range(0.06..0.10);
        let pole = Capsule {
            name: "pole".into(),
            link: None,
            a: mid - axis * 0.15,
            b: mid + axis * 0.15,
            radius: 0.04,
        };
        let obstacles = [pole];
        // Start and goal must be free; the straight path must not be.
        if clearance(&b, &q, &obstacles) < 0.06 || clearance(&b, &goal, &obstacles) < 0.06 {
            continue;
        }
        let hand_capsule = Capsule {
            name: "path".into(),
            link: None,
            a: hand,
            b: target,
            radius: 0.065, // the hand capsule of baxter.collision.json
        };
        assert!(parry_distance(&hand_capsule, &obstacles[0]) < settings.d_safe);
        runs += 1;
        let scene = Scene {
            robot: Vec::new(),
            human: obstacles.to_vec(),
            skip: Vec::new(),
        };
        let desired = q.clone();
        let mut solver = ClarabelSqp::new(settings);
        let mut err = f64::INFINITY;
        for step in 0..200 {
            let req = Request {
                chain: &b.right,
                arm: &b.right_capsules,
                previous: &q,
                desired: &desired,
                measured: None,
                other: None,
                hand_target: Some(target),
                weights: Weights {
                    smooth: 0.01,
                    ..hand_only()
                },
                dt: DT,
            };
            q = solver.solve(&req, &scene).q;
            let c = clearance(&b, &q, &obstacles);
            assert!(
                c >= settings.d_safe - 1e-9,
                "run {runs} step {step}: clearance {c} < d_safe"
            );
            err = (b.right.tip_position(&q).unwrap() - target).length();
            if err < 0.01 {
                break;
            }
        }
        reached += usize::from(err < 0.01);
    }
    eprintln!("reached {reached} of {runs} targets behind an obstacle");
    assert!(reached >= 55, "only {reached} of {runs} reached");
}
