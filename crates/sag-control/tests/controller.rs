//! The controller of eq. 13 on Baxter's right arm, with its body, left arm
//! and a human nearby.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::within;

use glam::DVec3;
use proptest::prelude::*;
use sag_control::{ArmSolver, ClarabelSqp, Mode, Request, Scene, Settings, Status, Weights};
use sag_kinematics::Baxter;
use sag_kinematics::geometry::{DisabledPairs, HumanPoints};

const DT: f64 = 0.05;

/// Points along a joint path at which the tests measure it.
const FINE: u32 = 24;

fn baxter() -> Baxter {
    Baxter::load().unwrap()
}

/// The scene for the right arm: torso, head, pedestal, the left arm at
/// rest, and a standing human `distance` in front; pairs the SRDF disables skipped.
fn scene(b: &Baxter, distance: f64) -> Scene {
    let rest = common::LEFT_REST;
    let p = |x: f64, y: f64, z: f64| DVec3::new(distance + x, y, z);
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
    Scene::for_arm(
        &all,
        &b.right_capsules,
        &DisabledPairs::baxter().unwrap(),
        human,
    )
}

/// Distances of every monitored pair of the right arm at `q`, computed
/// independently of the controller (parry3d's distance query; 0 for
/// touching or overlapping capsules).
fn pair_clearances(b: &Baxter, s: &Scene, q: &[f64]) -> Vec<f64> {
    let rest = common::LEFT_REST;
    let caps = b.capsules(&rest, q).unwrap();
    let mut out = Vec::new();
    for c in caps.iter().filter(|c| b.right_capsules.contains(&c.name)) {
        for o in s.robot.iter().chain(&s.human) {
            if s.skip.iter().any(|(a, x)| a == &c.name && x == &o.name) {
                continue;
            }
            out.push(common::parry_distance(c, o));
        }
    }
    out
}

/// The smallest of [`pair_clearances`].
fn clearance(b: &Baxter, s: &Scene, q: &[f64]) -> f64 {
    pair_clearances(b, s, q)
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

fn eq13(b: &Baxter, req: &Request<'_>, q: &[f64]) -> f64 {
    let mut c = 0.0;
    if let Some(h) = req.hand_target {
        c += req.weights.hand * (b.right.tip_position(q).unwrap() - h).length_squared();
    }
    for i in 0..7 {
        c += req.weights.angles * (q[i] - req.desired[i]).powi(2)
            + req.weights.smooth * (q[i] - req.previous[i]).powi(2);
    }
    c
}

fn mode() -> impl Strategy<Value = Mode> {
    prop_oneof![
        Just(Mode::HandMoving),
        Just(Mode::Static),
        Just(Mode::MotionMimicking)
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(20170529), ..ProptestConfig::default() })]

    /// Limits, speed limits, clearance and cost, for any request.
    #[test]
    fn commands_are_safe_and_never_worse(u in proptest::collection::vec(0.05f64..0.95, 7), v in proptest::collection::vec(0.0f64..1.0, 7), target in proptest::array::uniform3(-0.3f64..0.3), m in mode(), distance in 0.3f64..1.2) {
        let b = baxter();
        let s = scene(&b, distance);
        let prev = within(&b, &u);
        let desired = within(&b, &v);
        let start = clearance(&b, &s, &prev);
        let h = b.right.tip_position(&prev).unwrap() + DVec3::from_array(target);
        let req = Request { chain: &b.right, arm: &b.right_capsules, previous: &prev, desired: &desired, measured: None, other: None, hand_target: Some(h), weights: m.weights(), dt: DT };
        let settings = Settings::default();
        let cmd = ClarabelSqp::new(settings).solve(&req, &s);
        for ((q, p), l) in cmd.q.iter().zip(&prev).zip(b.right.limits()) {
            prop_assert!(*q >= l.lower - 1e-12 && *q <= l.upper + 1e-12, "limit: {q} not in [{}, {}]", l.lower, l.upper);
            prop_assert!((q - p).abs() <= l.velocity * DT + 1e-9, "speed: {} > {}", (q - p).abs(), l.velocity * DT);
        }
        let end = clearance(&b, &s, &cmd.q);
        if start >= settings.d_safe {
            prop_assert!(end >= settings.d_safe - 1e-9, "clearance {end} < d_safe (start {start})");
        } else {
            prop_assert_eq!(&cmd.status, &Status::StartTooClose);
        }
        // Pair by pair: at least d_safe, or no closer than at the start
        // (to 1 um: parry's general capsule distance is iterative and agrees
        // with the exact segment solution to a few 1e-7 m).
        let (before, after) = (pair_clearances(&b, &s, &prev), pair_clearances(&b, &s, &cmd.q));
        for (k, (p0, p1)) in before.iter().zip(&after).enumerate() {
            prop_assert!(*p1 >= p0.min(settings.d_safe) - 1e-6, "pair {k}: {p0} -> {p1}");
        }
        // And on the way: the servo moves the arm along the straight line
        // in joint space, and a guard checking that line (sag-hal's, which
        // certifies all of it) must find nothing to cut. At 24 points, two
        // between each of the eighths the controller once sampled. To 10
        // um: along a path parry's iterative distance was seen 3 um from
        // the exact segment solution the controller uses; the polyline of
        // the SQP's steps dipped 20-90 um below the floors here before the
        // controller checked the line.
        for i in 1..FINE {
            let a = f64::from(i) / f64::from(FINE);
            let on: Vec<f64> = prev.iter().zip(&cmd.q).map(|(p, q)| p + a * (q - p)).collect();
            for (k, (p0, p1)) in before.iter().zip(&pair_clearances(&b, &s, &on)).enumerate() {
                prop_assert!(*p1 >= p0.min(settings.d_safe) - 1e-5, "pair {k} at {a} of the way: {p0} -> {p1}");
            }
        }
        prop_assert!(eq13(&b, &req, &cmd.q) <= eq13(&b, &req, &prev) + 1e-12);
        prop_assert!((cmd.cost - eq13(&b, &req, &cmd.q)).abs() <= 1e-9 * cmd.cost.max(1.0));
        prop_assert!(cmd.q != prev || !matches!(cmd.status, Status::Converged | Status::IterationLimit), "{:?} without a step", cmd.status);
        // Same inputs, same output.
        let again = ClarabelSqp::new(settings).solve(&req, &s);
        prop_assert_eq!(again.q, cmd.q);
    }

    /// A servo that has not arrived moves to the new command from where the
    /// arm is measured, and the guard checks that line: given the measured
    /// joints, the controller's command keeps every pair at its floor there
    /// (d_safe, or no closer than it is) all along the way (at 24 points), and
    /// still keeps the floors of the path from the previous command. A
    /// solve that takes no step sends the previous command again, whose
    /// way from the measured joints the controller cannot change; that is
    /// the guard's to judge. Fails with the measured origin ignored.
    #[test]
    fn the_path_from_the_measured_joints_is_clear_too(u in proptest::collection::vec(0.05f64..0.95, 7), lag in proptest::collection::vec(-0.3f64..0.3, 7), v in proptest::collection::vec(0.0f64..1.0, 7), target in proptest::array::uniform3(-0.3f64..0.3), m in mode(), distance in 0.3f64..0.9) {
        let b = baxter();
        let s = scene(&b, distance);
        let prev = within(&b, &u);
        let measured: Vec<f64> = prev.iter().zip(&lag).zip(b.right.limits()).map(|((p, d), l)| (p + d).clamp(l.lower, l.upper)).collect();
        let desired = within(&b, &v);
        let h = b.right.tip_position(&prev).unwrap() + DVec3::from_array(target);
        let req = Request { chain: &b.right, arm: &b.right_capsules, previous: &prev, desired: &desired, measured: Some(&measured), other: None, hand_target: Some(h), weights: m.weights(), dt: DT };
        let settings = Settings::default();
        let cmd = ClarabelSqp::new(settings).solve(&req, &s);
        let moved = cmd.q != prev;
        // No step taken is never called converged or an iteration limit.
        prop_assert!(moved || !matches!(cmd.status, Status::Converged | Status::IterationLimit), "{:?} without a step", cmd.status);
        for (from, which) in [(&prev, "previous"), (&measured, "measured")] {
            if !moved {
                break;
            }
            let before = pair_clearances(&b, &s, from);
            for i in 1..=FINE {
                let a = f64::from(i) / f64::from(FINE);
                let on: Vec<f64> = from.iter().zip(&cmd.q).map(|(p, q)| p + a * (q - p)).collect();
                for (k, (p0, p1)) in before.iter().zip(&pair_clearances(&b, &s, &on)).enumerate() {
                    prop_assert!(*p1 >= p0.min(settings.d_safe) - 1e-5, "pair {k} at {a} of the way from the {which} joints: {p0} -> {p1}");
                }
            }
        }
        prop_assert!(eq13(&b, &req, &cmd.q) <= eq13(&b, &req, &prev) + 1e-12);
    }

    /// With the hand term alone and no obstacles, a reachable target is
    /// reached to 1 mm within a few control steps (speed limits bind).
    /// Reachable here means reachable by a joint motion of at most 0.4 rad
    /// per joint inside the limits: a local method cannot promise more (from
    /// arbitrary configurations to arbitrary in-limit targets, about 5 % end
    /// at a stationary point where joint limits bind; see
    /// `reach_failure_rate`).
    #[test]
    fn reachable_targets_are_reached(u in proptest::collection::vec(0.1f64..0.9, 7), offset in proptest::collection::vec(-0.4f64..0.4, 7)) {
        let b = baxter();
        let mut q = within(&b, &u);
        let goal: Vec<f64> = q.iter().zip(&offset).zip(b.right.limits()).map(|((x, o), l)| (x + o).clamp(l.lower, l.upper)).collect();
        let target = b.right.tip_position(&goal).unwrap();
        let desired = q.clone();
        let empty = Scene::default();
        let mut solver = ClarabelSqp::new({ let mut value = Settings::default(); value.max_iterations = 10; value });
        let mut err = f64::INFINITY;
        for _ in 0..60 {
            let req = Request { chain: &b.right, arm: &b.right_capsules, previous: &q, desired: &desired, measured: None, other: None, hand_target: Some(target), weights: Weights { hand: 1.0, angles: 0.0, smooth: 0.0 }, dt: DT };
            q = solver.solve(&req, &empty).q;
            err = (b.right.tip_position(&q).unwrap() - target).length();
            if err < 1e-3 {
                break;
            }
        }
        prop_assert!(err < 1e-3, "hand still {err} m from a reachable target");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(20170530), ..ProptestConfig::default() })]

    /// A previous command outside the limits (a measured state past a limit,
    /// a bad start) is brought back at most one speed-limited step: no jump.
    #[test]
    fn a_start_outside_the_limits_moves_back_at_the_speed_limit(u in proptest::collection::vec(-0.5f64..1.5, 7), m in mode(), nan in any::<bool>()) {
        let b = baxter();
        let s = scene(&b, 1.5);
        let prev = within(&b, &u);
        let desired = within(&b, &[0.5; 7]);
        let mut hand = b.right.tip_position(&desired).unwrap();
        if nan {
            // Invalid input takes the fallback path, which must not jump either.
            hand = DVec3::NAN;
        }
        let req = Request { chain: &b.right, arm: &b.right_capsules, previous: &prev, desired: &desired, measured: None, other: None, hand_target: Some(hand), weights: m.weights(), dt: DT };
        let cmd = ClarabelSqp::default().solve(&req, &s);
        for ((q, p), l) in cmd.q.iter().zip(&prev).zip(b.right.limits()) {
            prop_assert!((q - p).abs() <= l.velocity * DT + 1e-9, "jump {} > {}", (q - p).abs(), l.velocity * DT);
            if *p >= l.lower && *p <= l.upper {
                prop_assert!(*q >= l.lower - 1e-12 && *q <= l.upper + 1e-12);
            } else {
                // Outside: one step back towards the range, or into it.
                let inside = p.clamp(l.lower, l.upper);
                let into = *q >= l.lower - 1e-12 && *q <= l.upper + 1e-12;
                prop_assert!(into || (q - inside).abs() < (p - inside).abs(), "did not move back: {p} -> {q}");
            }
        }
    }
}

#[test]
fn a_start_that_is_already_best_is_not_called_converged() {
    let b = baxter();
    let prev = [0.0, -0.5, 0.0, 1.0, 0.0, 1.0, 0.0];
    let req = Request {
        chain: &b.right,
        arm: &b.right_capsules,
        previous: &prev,
        desired: &prev,
        measured: None,
        other: None,
        hand_target: None,
        weights: Mode::MotionMimicking.weights(),
        dt: DT,
    };
    let cmd = ClarabelSqp::default().solve(&req, &Scene::default());
    assert_eq!(cmd.status, Status::NoDescent);
    assert_eq!(cmd.q, prev);
    // A step that does go somewhere is not NoDescent.
    let desired = [0.1, -0.5, 0.0, 1.0, 0.0, 1.0, 0.0];
    let cmd = ClarabelSqp::default().solve(
        &Request {
            desired: &desired,
            ..req
        },
        &Scene::default(),
    );
    assert_ne!(cmd.status, Status::NoDescent);
    // An infinite time step is refused, not taken as "no speed limit".
    let cmd = ClarabelSqp::default().solve(
        &Request {
            dt: f64::INFINITY,
            ..req
        },
        &Scene::default(),
    );
    assert!(matches!(
        cmd.status,
        Status::InvalidInput(sag_control::ControlError::BadWeights)
    ));
}

#[test]
fn bad_requests_get_a_status_and_a_safe_command() {
    let b = baxter();
    let s = scene(&b, 0.8);
    let prev = [0.0, -0.5, 0.0, 1.0, 0.0, 1.0, 0.0];
    let mut solver = ClarabelSqp::default();
    let nan = [f64::NAN, -0.5, 0.0, 1.0, 0.0, 1.0, 0.0];
    let req = Request {
        chain: &b.right,
        arm: &b.right_capsules,
        previous: &nan,
        desired: &prev,
        measured: None,
        other: None,
        hand_target: None,
        weights: Mode::MotionMimicking.weights(),
        dt: DT,
    };
    let cmd = solver.solve(&req, &s);
    assert!(matches!(cmd.status, Status::InvalidInput(_)));
    for (q, l) in cmd.q.iter().zip(b.right.limits()) {
        assert!(q.is_finite() && *q >= l.lower && *q <= l.upper);
    }
    let short = [0.0; 3];
    let req = Request {
        previous: &short,
        ..req
    };
    assert!(matches!(
        solver.solve(&req, &s).status,
        Status::InvalidInput(_)
    ));
    // Measured joints of the wrong length, or not finite: refused, and the
    // command stays at the previous one.
    for measured in [&short[..], &nan[..]] {
        let req = Request {
            previous: &prev,
            measured: Some(measured),
            other: None,
            ..req
        };
        let cmd = solver.solve(&req, &s);
        assert!(
            matches!(
                cmd.status,
                Status::InvalidInput(
                    sag_control::ControlError::MeasuredLength { .. }
                        | sag_control::ControlError::NonFinite("measured joint values")
                )
            ),
            "{:?}",
            cmd.status
        );
        assert_eq!(cmd.q, prev);
    }
    // A target far out of reach: a safe command towards it, and the status says so.
    let req = Request {
        chain: &b.right,
        arm: &b.right_capsules,
        previous: &prev,
        desired: &prev,
        measured: None,
        other: None,
        hand_target: Some(DVec3::new(3.0, -2.0, 0.3)),
        weights: Mode::HandMoving.weights(),
        dt: DT,
    };
    let cmd = solver.solve(&req, &s);
    assert_eq!(cmd.status, Status::TargetUnreachable);
    let before = (b.right.tip_position(&prev).unwrap() - DVec3::new(3.0, -2.0, 0.3)).length();
    let after = (b.right.tip_position(&cmd.q).unwrap() - DVec3::new(3.0, -2.0, 0.3)).length();
    assert!(after < before);
    // Starting inside the human: never deeper.
    let close = scene(&b, 0.35);
    let start = clearance(&b, &close, &prev);
    assert!(start < 0.05, "{start}");
    let req = Request {
        hand_target: Some(DVec3::new(0.5, -0.2, 0.2)),
        ..req
    };
    let cmd = solver.solve(&req, &close);
    assert_eq!(cmd.status, Status::StartTooClose);
    assert!(clearance(&b, &close, &cmd.q) >= start.min(0.05) - 1e-9);
}

#[test]
#[ignore = "diagnostic: how often arbitrary in-limit targets are not reached"]
fn reach_failure_rate() {
    use rand::{RngExt, SeedableRng};
    let b = baxter();
    let mut r = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
    let empty = Scene::default();
    for (lo, hi) in [(0.1, 0.9), (0.2, 0.8)] {
        let mut fails = Vec::new();
        for _ in 0..200 {
            let u: Vec<f64> = (0..7).map(|_| r.random_range(lo..hi)).collect();
            let g: Vec<f64> = (0..7).map(|_| r.random_range(lo..hi)).collect();
            let mut q = within(&b, &u);
            let target = b.right.tip_position(&within(&b, &g)).unwrap();
            let desired = q.clone();
            let mut solver = ClarabelSqp::new({
                let mut value = Settings::default();
                value.max_iterations = 10;
                value
            });
            let mut err = 0.0;
            for _ in 0..60 {
                let req = Request {
                    chain: &b.right,
                    arm: &b.right_capsules,
                    previous: &q,
                    desired: &desired,
                    measured: None,
                    other: None,
                    hand_target: Some(target),
                    weights: Weights {
                        hand: 1.0,
                        angles: 0.0,
                        smooth: 0.0,
                    },
                    dt: DT,
                };
                q = solver.solve(&req, &empty).q;
                err = (b.right.tip_position(&q).unwrap() - target).length();
                if err < 1e-3 {
                    break;
                }
            }
            if err >= 1e-3 {
                fails.push(err);
            }
        }
        eprintln!(
            "range {lo}-{hi}: {} of 200 not reached: {:?}",
            fails.len(),
            fails
        );
    }
}

#[test]
#[ignore = "diagnostic"]
fn iterations_used() {
    let b = baxter();
    let s = scene(&b, 0.75);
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
        dt: DT,
    };
    for sc in [Scene::default(), s] {
        let cmd = ClarabelSqp::default().solve(&req, &sc);
        eprintln!(
            "iterations {} status {:?} cost {:.6}",
            cmd.iterations, cmd.status, cmd.cost
        );
    }
}

#[test]
fn wrists_default_to_zero() {
    assert_eq!(
        sag_control::desired_from_arm_angles([0.1, 0.2, 0.3, 0.4]),
        [0.1, 0.2, 0.3, 0.4, 0.0, 0.0, 0.0]
    );
}

#[test]
fn a_chain_without_baxter_arm_capsules_is_refused() {
    // The shoulder-to-elbow part of the arm: four joints, so the arm's
    // capsules (which need all seven) cannot be built and no clearance could
    // be checked. The controller must say so, not run unconstrained.
    let b = baxter();
    let s = scene(&b, 0.8);
    let short = b.robot.chain("base", "right_lower_elbow").unwrap();
    let prev = vec![0.0; short.dof()];
    let req = Request {
        chain: &short,
        arm: &b.right_capsules,
        previous: &prev,
        desired: &prev,
        measured: None,
        other: None,
        hand_target: Some(DVec3::new(0.6, -0.4, 0.2)),
        weights: Mode::HandMoving.weights(),
        dt: DT,
    };
    let cmd = ClarabelSqp::default().solve(&req, &s);
    assert!(
        matches!(cmd.status, Status::InvalidInput(ref why) if why.to_string().contains("capsules")),
        "{:?}",
        cmd.status
    );
    assert_eq!(cmd.q, prev);
}

#[test]
fn the_arm_scene_holds_the_rest_of_the_robot_and_skips_the_srdf_pairs() {
    let b = baxter();
    let s = scene(&b, 0.8);
    let names: Vec<&str> = s.robot.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "torso",
            "head",
            "pedestal",
            "left_upper_shoulder",
            "left_upper_arm",
            "left_forearm",
            "left_hand"
        ]
    );
    assert_eq!(s.human.len(), 8);
    let skipped = |a: &str, o: &str| s.skip.iter().any(|(x, y)| x == a && y == o);
    // The SRDF disables the shoulder against the torso (they touch by
    // construction); the hand must still be checked against the torso.
    assert!(skipped("right_upper_shoulder", "torso"));
    assert!(skipped("right_forearm", "left_upper_shoulder"));
    assert!(!skipped("right_hand", "torso"));
    assert!(
        !s.skip
            .iter()
            .any(|(a, o)| a == "right_hand" || !a.starts_with("right_") || o.starts_with("right_"))
    );
    assert_eq!(s.skip.len(), 13);
}

/// With nothing near, every iterate's ways are clear, so the command is
/// the last iterate: a second SQP iteration lowers the cost of the first.
#[test]
fn with_nothing_near_the_command_is_the_last_iterate() {
    let b = baxter();
    let q = [0.0, -0.5, 0.0, 1.0, 0.0, 1.0, 0.0];
    let target = b.right.tip_position(&q).unwrap() + DVec3::new(0.15, -0.1, 0.1);
    let req = Request {
        chain: &b.right,
        arm: &b.right_capsules,
        previous: &q,
        desired: &q,
        measured: None,
        other: None,
        hand_target: Some(target),
        weights: Weights {
            hand: 1.0,
            angles: 0.0,
            smooth: 0.0,
        },
        dt: DT,
    };
    let solve = |iterations: usize| {
        let mut settings = Settings::default();
        settings.max_iterations = iterations;
        settings.tolerance = 0.0;
        ClarabelSqp::new(settings).solve(&req, &Scene::default())
    };
    let (one, two) = (solve(1), solve(2));
    assert_eq!(two.iterations, 2);
    assert!(
        two.cost < one.cost,
        "two iterations cost {} against one's {}",
        two.cost,
        one.cost
    );
}

/// A request for the right arm alone in `mode`, with a time step (2 s)
/// long enough that the speed limits do not bind.
fn long_step<'a>(
    b: &'a Baxter,
    previous: &'a [f64],
    desired: &'a [f64],
    hand_target: Option<DVec3>,
    mode: Mode,
) -> Request<'a> {
    Request {
        chain: &b.right,
        arm: &b.right_capsules,
        previous,
        desired,
        measured: None,
        other: None,
        hand_target,
        weights: mode.weights(),
        dt: 2.0,
    }
}

/// Sec. VII-A's three modes: one weight large (1) and the other two
/// between 0 and 0.1, and each does what its name says when the desired
/// angles, the hand target and the last command disagree (no obstacle,
/// a time step long enough that the speed limits do not bind): static
/// stays near the last command, motion mimicking goes to the desired
/// angles, hand moving puts the hand on the target.
#[test]
fn each_mode_follows_what_it_weighs_most() {
    for (m, large) in [
        (Mode::HandMoving, 0),
        (Mode::Static, 2),
        (Mode::MotionMimicking, 1),
    ] {
        let w = m.weights();
        let all = [w.hand, w.angles, w.smooth];
        for (k, x) in all.iter().enumerate() {
            if k == large {
                assert_eq!(*x, 1.0, "{m:?}");
            } else {
                assert!((0.0..=0.1).contains(x), "{m:?}: {all:?}");
            }
        }
    }
    let b = baxter();
    let prev = [0.2, -0.4, 0.1, 1.1, 0.0, 0.9, 0.0];
    let desired = [0.5, -0.1, 0.3, 0.7, 0.0, 0.0, 0.0];
    // A target the desired angles miss by 15 cm.
    let target = b.right.tip_position(&desired).unwrap() + DVec3::new(0.0, 0.1, 0.11);
    let solve = |m: Mode| {
        let req = long_step(&b, &prev, &desired, Some(target), m);
        ClarabelSqp::default().solve(&req, &Scene::default()).q
    };
    let dist = |a: &[f64], b: &[f64]| -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let hand_error = |q: &[f64]| (b.right.tip_position(q).unwrap() - target).length();
    let apart = dist(&prev, &desired);
    let still = solve(Mode::Static);
    assert!(
        dist(&still, &prev) < 0.25 * apart,
        "static moved {}",
        dist(&still, &prev)
    );
    let mimic = solve(Mode::MotionMimicking);
    assert!(
        dist(&mimic, &desired) < 0.25 * apart,
        "mimicking is {} off",
        dist(&mimic, &desired)
    );
    // Hand moving: the hand goes at least halfway to the target from the
    // nearer of the two others (one solve of five SQP iterations from
    // 15 cm away), and ends at least twice as near as in either other mode.
    let q = solve(Mode::HandMoving);
    let miss = hand_error(&desired).min(hand_error(&prev));
    let others = hand_error(&still).min(hand_error(&mimic));
    assert!(
        hand_error(&q) < 0.5 * miss.min(others),
        "hand {} off (the ends {miss}, the other modes {others})",
        hand_error(&q)
    );
}

/// A step whose two ends are far from an obstacle but whose way passes
/// through it (the hand swings by 1.5 rad, the obstacle at the
/// middle of its arc): the command keeps d_safe all along the way from the
/// last command, looked at every 1/96 of it. The ends alone would pass;
/// only certifying the way does not.
#[test]
fn a_way_through_an_obstacle_between_clear_ends_is_not_taken() {
    let b = baxter();
    let prev = [-1.2, -0.3, 0.0, 0.9, 0.0, 0.9, 0.0];
    let desired = [0.3, -0.3, 0.0, 0.9, 0.0, 0.9, 0.0];
    let mid: Vec<f64> = prev
        .iter()
        .zip(&desired)
        .map(|(a, c)| 0.5 * (a + c))
        .collect();
    let at = b.right.tip_position(&mid).unwrap();
    let obstacle = sag_kinematics::geometry::Capsule {
        name: "obstacle".into(),
        link: None,
        a: at,
        b: at,
        radius: 0.05,
    };
    let scene = Scene {
        robot: Vec::new(),
        human: vec![obstacle],
        skip: Vec::new(),
    };
    let settings = Settings::default();
    let ends = [
        clearance(&b, &scene, &prev),
        clearance(&b, &scene, &desired),
    ];
    assert!(
        ends.iter().all(|d| *d > 0.2),
        "the ends are clear: {ends:?}"
    );
    let req = long_step(&b, &prev, &desired, None, Mode::MotionMimicking);
    let cmd = ClarabelSqp::new(settings).solve(&req, &scene);
    for i in 0..=96 {
        let a = f64::from(i) / 96.0;
        let on: Vec<f64> = prev
            .iter()
            .zip(&cmd.q)
            .map(|(p, q)| p + a * (q - p))
            .collect();
        let d = clearance(&b, &scene, &on);
        assert!(
            d >= settings.d_safe - 1e-5,
            "{d} m at {a} of the way to {:?}",
            cmd.q
        );
    }
}
