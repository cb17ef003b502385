//! Benches: one solve of eq. 13 for Baxter's right arm, without collision
//! constraints and with its body, left arm and a human nearby.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec3;
use sag_control::{ArmSolver, ClarabelSqp, Mode, Request, Scene};
use sag_kinematics::Baxter;
use sag_kinematics::geometry::HumanPoints;

fn bench(c: &mut Criterion) {
    let b = Baxter::load().unwrap();
    let rest = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];
    let prev = [0.2, -0.4, 0.1, 1.0, 0.0, 0.8, 0.0];
    let target = b.right.tip_position(&prev).unwrap() + DVec3::new(0.05, 0.03, 0.04);
    let req = Request {
        chain: &b.right,
        arm_prefix: "right_",
        previous: &prev,
        desired: &prev,
        hand_target: Some(target),
        weights: Mode::HandMoving.weights(),
        dt: 0.05,
    };
    let p = |x: f64, y: f64, z: f64| DVec3::new(0.75 + x, y, z);
    let human = HumanPoints {
        pelvis: p(0.0, 0.0, 0.0),
        chest: p(0.0, 0.0, 0.5),
        head: p(0.0, 0.0, 0.75),
        shoulders: [p(0.0, -0.18, 0.47), p(0.0, 0.18, 0.47)],
        elbows: [p(-0.1, -0.2, 0.2), p(-0.1, 0.2, 0.2)],
        wrists: [p(-0.3, -0.2, 0.15), p(-0.3, 0.2, 0.15)],
        hands: [p(-0.38, -0.2, 0.15), p(-0.38, 0.2, 0.15)],
    }
    .capsules();
    let robot: Vec<_> = b
        .capsules(&rest, &rest)
        .unwrap()
        .into_iter()
        .filter(|c| !c.name.starts_with("right_"))
        .collect();
    let skip = vec![("right_upper_shoulder".to_owned(), "torso".to_owned())];
    let with_human = Scene { robot, human, skip };
    let empty = Scene::default();
    let mut solver = ClarabelSqp::default();
    let mut g = c.benchmark_group("eq13_right_arm");
    g.bench_function("no_collision_constraints", |bn| {
        bn.iter(|| solver.solve(black_box(&req), &empty))
    });
    g.bench_function("body_left_arm_and_human", |bn| {
        bn.iter(|| solver.solve(black_box(&req), &with_human))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
