//! Benches: one solve of eq. 13 for Baxter's right arm, without collision
//! constraints and with its body, left arm and a human nearby; and, for
//! comparison on the same start and target, inverse kinematics to
//! convergence by this controller (hand term alone, no speed limits) and by
//! the `k` crate's JacobianIkSolver (position only).
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec3;
use sag_control::{ArmSolver, ClarabelSqp, Mode, Request, Scene};
use sag_kinematics::Baxter;
use sag_kinematics::geometry::{DisabledPairs, HumanPoints};

fn bench(c: &mut Criterion) {
    let b = Baxter::load().unwrap();
    let rest = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];
    let prev = [0.2, -0.4, 0.1, 1.0, 0.0, 0.8, 0.0];
    let target = b.right.tip_position(&prev).unwrap() + DVec3::new(0.05, 0.03, 0.04);
    let req = Request {
        chain: &b.right,
        arm: &b.right_capsules,
        previous: &prev,
        desired: &prev,
        measured: None,
        other: None,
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
    let all = b.capsules(&rest, &rest).unwrap();
    let with_human = Scene::for_arm(
        &all,
        &b.right_capsules,
        &DisabledPairs::baxter().unwrap(),
        human,
    );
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

    // Peer comparison: IK to a target 0.15 m away, from the same start.
    let far = b.right.tip_position(&prev).unwrap() + DVec3::new(0.1, -0.08, 0.08);
    let ik_req = Request {
        hand_target: Some(far),
        weights: sag_control::Weights {
            hand: 1.0,
            angles: 0.0,
            smooth: 0.0,
        },
        dt: 100.0,
        ..req.clone()
    };
    let mut ik = ClarabelSqp::new({
        let mut value = sag_control::Settings::default();
        value.max_iterations = 30;
        value
    });
    let ours = ik.solve(&ik_req, &empty);
    let ours_err = (b.right.tip_position(&ours.q).unwrap() - far).length();
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../sag-kinematics/robots/baxter/baxter.urdf"
    );
    let kchain = k::Chain::<f64>::from_urdf_file(urdf).unwrap();
    let arm = k::SerialChain::from_end(kchain.find("right_hand").unwrap());
    let ksolver = k::JacobianIkSolver::new(1e-4, 1e-2, 0.5, 100);
    let position_only = k::Constraints {
        rotation_x: false,
        rotation_y: false,
        rotation_z: false,
        ..k::Constraints::default()
    };
    let target = k::Isometry3::from_parts(
        k::Translation3::new(far.x, far.y, far.z),
        arm.end_transform().rotation,
    );
    arm.set_joint_positions(&prev).unwrap();
    let k_ok =
        k::InverseKinematicsSolver::solve_with_constraints(&ksolver, &arm, &target, &position_only)
            .is_ok();
    let kp = arm.end_transform().translation.vector;
    let k_err = (DVec3::new(kp.x, kp.y, kp.z) - far).length();
    eprintln!(
        "IK to a target 0.15 m away: sag-control error {ours_err:.2e} m in {} SQP iterations; k JacobianIkSolver error {k_err:.2e} m (converged: {k_ok})",
        ours.iterations
    );
    let mut g = c.benchmark_group("ik_peer_comparison");
    g.bench_function("sag_control_sqp_hand_only", |bn| {
        bn.iter(|| ik.solve(black_box(&ik_req), &empty))
    });
    g.bench_function("k_jacobian_ik_solver", |bn| {
        bn.iter(|| {
            arm.set_joint_positions(&prev).unwrap();
            k::InverseKinematicsSolver::solve_with_constraints(
                &ksolver,
                &arm,
                black_box(&target),
                &position_only,
            )
            .is_ok()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
