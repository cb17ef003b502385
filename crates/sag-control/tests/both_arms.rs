//! Eq. 13 with the robot's other arm on its way (`Request::other`): the
//! two arms move at once, each on its own line at its own pace, so the
//! controller must keep them apart at every pair of fractions of their
//! two ways (the lockstep way of two first-order servos among them), not
//! only against the other arm where it is and where it is going.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use sag_control::{ArmSolver, ClarabelSqp, OtherArm, Request, Scene, Settings, Weights};
use sag_kinematics::Baxter;
use sag_kinematics::geometry::DisabledPairs;

/// A long control period, so that one step can go far enough to meet the
/// other arm.
const DT: f64 = 0.5;

fn lerp(a: &[f64], b: &[f64], s: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect()
}

/// The smallest distance between a left-arm capsule and a right-arm one
/// (pairs the SRDF disables skipped), by parry3d's distance query.
fn between_arms(b: &Baxter, disabled: &DisabledPairs, l: &[f64], r: &[f64]) -> f64 {
    let caps = b.capsules(l, r).unwrap();
    let (left, right): (Vec<_>, Vec<_>) = caps
        .iter()
        .filter(|c| b.left_capsules.contains(&c.name) || b.right_capsules.contains(&c.name))
        .partition(|c| b.left_capsules.contains(&c.name));
    let mut min = f64::INFINITY;
    for a in &left {
        for c in &right {
            if let (Some(la), Some(lc)) = (&a.link, &c.link)
                && disabled.contains(la, lc)
            {
                continue;
            }
            min = min.min(common::parry_distance(a, c));
        }
    }
    min
}

/// The smallest distance between the arms over 200 points of a joint way.
fn along(way: impl Fn(f64) -> (Vec<f64>, Vec<f64>), dist: impl Fn(&[f64], &[f64]) -> f64) -> f64 {
    (0..=200)
        .map(|k| {
            let (l, r) = way(k as f64 / 200.0);
            dist(&l, &r)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The smallest distance between the arms over a 31 by 31 grid of the
/// fractions of two ways, each arm anywhere on its own.
fn over_area(
    l: (&[f64], &[f64]),
    r: (&[f64], &[f64]),
    dist: impl Fn(&[f64], &[f64]) -> f64,
) -> f64 {
    let mut min = f64::INFINITY;
    for a in 0..=30 {
        let la = lerp(l.0, l.1, a as f64 / 30.0);
        for c in 0..=30 {
            min = min.min(dist(&la, &lerp(r.0, r.1, c as f64 / 30.0)));
        }
    }
    min
}

/// A case: the left arm at `l0` (asked for a target within a step), the
/// right arm going from `r0` to `r1`; the left arm's way is clear of the
/// right where it is and where it goes, the right's way of the left where
/// it is; the command of a controller unaware of the right arm's way
/// (`blind`).
struct Case {
    l0: Vec<f64>,
    r0: Vec<f64>,
    r1: Vec<f64>,
    blind: Vec<f64>,
}

/// Searches (a fixed generator) for `want` cases that `keep` accepts, and
/// checks each with `check`, given the command of a controller aware of the
/// right arm's way.
fn search(
    seed: u64,
    want: usize,
    keep: impl Fn(&Case, &dyn Fn(&[f64], &[f64]) -> f64) -> bool,
    check: impl Fn(usize, &Case, &[f64], &dyn Fn(&[f64], &[f64]) -> f64),
) {
    let b = Baxter::load().unwrap();
    let disabled = DisabledPairs::baxter().unwrap();
    let d_safe = Settings::default().d_safe;
    let dist = |l: &[f64], r: &[f64]| between_arms(&b, &disabled, l, r);
    let mut next = sag_testkit::uniform_stream(seed);
    let pick = |chain: &sag_kinematics::Chain, next: &mut dyn FnMut() -> f64| -> Vec<f64> {
        chain
            .limits()
            .iter()
            .map(|l| l.lower + (0.2 + 0.6 * next()) * (l.upper - l.lower))
            .collect()
    };
    let mut cases = 0;
    let mut tries = 0;
    while cases < want {
        tries += 1;
        assert!(tries < 200_000, "only {cases} cases of {want}");
        let (l0, r0, r1) = (
            pick(&b.left, &mut next),
            pick(&b.right, &mut next),
            pick(&b.right, &mut next),
        );
        // The left arm's target within one step of where it is.
        let l1: Vec<f64> = l0
            .iter()
            .zip(b.left.limits())
            .map(|(q, l)| {
                let v = l.velocity * DT;
                (q + v * (2.0 * next() - 1.0)).clamp(l.lower, l.upper)
            })
            .collect();
        if dist(&l0, &r0) < d_safe + 0.01 || dist(&l0, &r1) < d_safe + 0.01 {
            continue;
        }
        // Cheapest filters first, each at 50 points of the way (the
        // assertions measure finer).
        let coarse = |way: &dyn Fn(f64) -> (Vec<f64>, Vec<f64>)| {
            (0..=50)
                .map(|k| {
                    let (l, r) = way(k as f64 / 50.0);
                    dist(&l, &r)
                })
                .fold(f64::INFINITY, f64::min)
        };
        // Some timing of the two ways comes too close (the lockstep one,
        // or one arm ahead at a coarse grid).
        if coarse(&|s| (lerp(&l0, &l1, s), lerp(&r0, &r1, s))) > d_safe - 0.01 {
            let mut min = f64::INFINITY;
            for a in 0..=6 {
                let la = lerp(&l0, &l1, a as f64 / 6.0);
                for c in 0..=6 {
                    min = min.min(dist(&la, &lerp(&r0, &r1, c as f64 / 6.0)));
                }
            }
            if min > d_safe - 0.01 {
                continue;
            }
        }
        // The left arm's way is clear of the right where it is and where it
        // is going, and the right arm's way of the left where it is (the
        // left arm staying put is safe): only the two moving at once meet.
        if coarse(&|s| (lerp(&l0, &l1, s), r0.clone())) < d_safe + 0.01
            || coarse(&|s| (lerp(&l0, &l1, s), r1.clone())) < d_safe + 0.01
            || coarse(&|s| (l0.clone(), lerp(&r0, &r1, s))) < d_safe + 0.01
        {
            continue;
        }
        let scene = Scene::for_arm(
            &b.capsules(&l0, &r0).unwrap(),
            &b.left_capsules,
            &disabled,
            Vec::new(),
        );
        let blind_request = Request {
            chain: &b.left,
            arm: &b.left_capsules,
            previous: &l0,
            desired: &l1,
            measured: Some(&l0),
            other: None,
            hand_target: Some(b.left.tip_position(&l1).unwrap()),
            weights: Weights {
                hand: 1.0,
                angles: 1.0,
                smooth: 0.0,
            },
            dt: DT,
        };
        let mut solver = ClarabelSqp::default();
        let blind = solver.solve(&blind_request, &scene).q;
        let case = Case {
            l0: l0.clone(),
            r0: r0.clone(),
            r1: r1.clone(),
            blind,
        };
        if !keep(&case, &dist) {
            continue;
        }
        let other = OtherArm {
            chain: &b.right,
            arm: &b.right_capsules,
            from: &r0,
            to: &r1,
        };
        let aware = Request {
            other: Some(other),
            ..blind_request.clone()
        };
        let cmd = solver.solve(&aware, &scene);
        check(cases, &case, &cmd.q, &dist);
        assert!(
            along(|s| (lerp(&l0, &cmd.q, s), r1.clone()), dist) >= d_safe - 1e-6,
            "case {cases}: the way to the command passes the right arm at its target"
        );
        cases += 1;
    }
}

#[test]
fn the_left_arm_keeps_clear_of_the_right_arm_moving_at_once() {
    let d_safe = Settings::default().d_safe;
    let lockstep = |c: &Case, l: &[f64], dist: &dyn Fn(&[f64], &[f64]) -> f64| {
        along(|s| (lerp(&c.l0, l, s), lerp(&c.r0, &c.r1, s)), dist)
    };
    search(
        0x13,
        3,
        // Unaware of the right arm's way, the controller drives into it
        // in lockstep (else the case shows nothing: try another).
        |c, dist| lockstep(c, &c.blind, dist) <= d_safe - 0.005,
        |k, c, q, dist| {
            let way = lockstep(c, q, dist);
            assert!(
                way >= d_safe - 1e-6,
                "case {k}: the arms' joint way to the command comes {way} m close \
                 (blind: {} m)",
                lockstep(c, &c.blind, dist)
            );
        },
    );
}

/// An arm slowed by its speed limit lags the other: the controller keeps
/// the arms apart at every pair of fractions of their two ways, in cases
/// where the blind command's lockstep way is clear and only one arm ahead
/// of the other meets.
#[test]
fn the_left_arm_keeps_clear_of_the_right_arm_at_any_pace() {
    let d_safe = Settings::default().d_safe;
    let area = |c: &Case, l: &[f64], dist: &dyn Fn(&[f64], &[f64]) -> f64| {
        over_area((&c.l0, l), (&c.r0, &c.r1), dist)
    };
    search(
        0x14,
        2,
        |c, dist| {
            along(|s| (lerp(&c.l0, &c.blind, s), lerp(&c.r0, &c.r1, s)), dist) >= d_safe + 0.005
                && area(c, &c.blind, dist) <= d_safe - 0.005
        },
        |k, c, q, dist| {
            let clear = area(c, q, dist);
            assert!(
                clear >= d_safe - 1e-6,
                "case {k}: with one arm ahead of the other, the ways to the command come \
                 {clear} m close (blind: {} m)",
                area(c, &c.blind, dist)
            );
        },
    );
}
