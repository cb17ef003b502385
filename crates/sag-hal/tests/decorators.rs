//! Each safety decorator over generated command streams: nothing that
//! leaves it violates its limit, and a command within the limit passes
//! unchanged.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use glam::DVec3;
use parry3d_f64::math::Pose;
use parry3d_f64::shape::Capsule as ParryCapsule;
use proptest::prelude::*;
use sag_hal::{
    ArmSide, BaseCommand, BaseVelocity, CollisionGuard, DummyDriver, Heartbeat, JointCommand,
    JointPositionLimiter, JointVelocityLimiter, LimitTable, RobotDriver, RobotGeometry,
    SharedHuman, SimClock, Watchdog,
};
use sag_kinematics::geometry::{Capsule, DisabledPairs, HumanPoints};
use sag_kinematics::{BasePose, Baxter};

/// Points along a joint path at which the tests measure it.
const FINE: usize = 24;

const NEUTRAL: [f64; 7] = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];

fn baxter() -> Baxter {
    Baxter::load().unwrap()
}

fn dummy(b: &Baxter) -> DummyDriver {
    let mut d = DummyDriver::new(b.left.joint_names(), b.right.joint_names());
    d.state.arms[0].position = NEUTRAL.to_vec();
    d.state.arms[1].position = NEUTRAL.to_vec();
    d
}

fn side(right: bool) -> ArmSide {
    if right { ArmSide::Right } else { ArmSide::Left }
}

/// Fractions in [-0.5, 1.5] of each joint's range: about half the targets
/// lie outside the limits.
fn fractions() -> impl Strategy<Value = Vec<[f64; 7]>> {
    prop::collection::vec(prop::array::uniform7(-0.5f64..1.5), 1..20)
}

fn at(limits: &sag_kinematics::JointLimits, f: f64) -> f64 {
    limits.lower + f * (limits.upper - limits.lower)
}

proptest! {
    #![proptest_config(sag_testkit::config(128, 0x4841_4c01))]

    #[test]
    fn no_target_leaves_the_position_limiter_outside_the_limits(
        stream in fractions(), arms in prop::collection::vec(any::<bool>(), 20)
    ) {
        let b = baxter();
        let mut d = JointPositionLimiter::new(dummy(&b), LimitTable::from_chains(&[&b.left, &b.right]));
        for (k, f) in stream.iter().enumerate() {
            let s = side(arms[k]);
            let chain = if s == ArmSide::Left { &b.left } else { &b.right };
            let q: Vec<f64> = chain.limits().iter().zip(f).map(|(l, f)| at(l, *f)).collect();
            d.command_joints(&JointCommand::new(s, chain.joint_names(), &q)).unwrap();
            let sent = d.inner.joint_commands.last().unwrap();
            for ((p, l), want) in sent.positions.iter().zip(chain.limits()).zip(&q) {
                prop_assert!(*p >= l.lower && *p <= l.upper, "{p} outside [{}, {}]", l.lower, l.upper);
                if *want >= l.lower && *want <= l.upper {
                    prop_assert_eq!(*p, *want, "a target within limits must pass unchanged");
                }
            }
        }
    }

    #[test]
    fn no_target_leaves_the_velocity_limiter_faster_than_allowed(
        steps in prop::collection::vec(prop::array::uniform7(-1.0f64..1.0), 1..30),
        period in 0.01f64..0.1,
    ) {
        let b = baxter();
        let mut d = JointVelocityLimiter::new(dummy(&b), LimitTable::from_chains(&[&b.left, &b.right]), period);
        let mut prev = NEUTRAL.to_vec();
        for s in &steps {
            // Each step asks for up to twice the allowed move.
            let q: Vec<f64> = prev
                .iter()
                .zip(b.right.limits())
                .zip(s)
                .map(|((p, l), u)| p + 2.0 * u * l.velocity * period)
                .collect();
            d.command_joints(&JointCommand::new(ArmSide::Right, b.right.joint_names(), &q)).unwrap();
            let sent = d.inner.joint_commands.last().unwrap().positions.clone();
            for (((a, p), l), want) in sent.iter().zip(&prev).zip(b.right.limits()).zip(&q) {
                let step = l.velocity * period;
                prop_assert!((a - p).abs() <= step * (1.0 + 1e-12), "moved {} > {step}", (a - p).abs());
                if (want - p).abs() <= step {
                    prop_assert_eq!(*a, *want, "a move within the limit must pass unchanged");
                }
            }
            prev = sent;
        }
    }

    #[test]
    fn the_collision_guard_never_sends_a_configuration_closer_than_d_safe(
        targets in prop::collection::vec(prop::array::uniform7(0.0f64..1.0), 1..6),
        hx in 0.5f64..1.3, hy in -0.6f64..0.6,
    ) {
        let b = baxter();
        let geometry = RobotGeometry::baxter(&b).unwrap();
        let human = SharedHuman::new();
        human.set(Some(standing(hx, hy)));
        let d_safe = 0.05;
        let mut d = CollisionGuard::new(dummy(&b), geometry.clone(), human.clone(), d_safe, 0.05);
        let caps = geometry.human_in_base(&human.get().unwrap(), &BasePose::default());
        let clearance = |s: &sag_hal::RobotState| independent_clearance(&b, s, &caps);
        for f in &targets {
            let before = d.inner.state.clone();
            let start = clearance(&before);
            let q: Vec<f64> = b.right.limits().iter().zip(f).map(|(l, f)| at(l, *f)).collect();
            d.command_joints(&JointCommand::new(ArmSide::Right, b.right.joint_names(), &q)).unwrap();
            let after = clearance(&d.inner.state);
            // What the target would give along the whole way, finely (the
            // guard certifies the way between the points it checks).
            let mut wanted = f64::INFINITY;
            for k in 1..=FINE {
                wanted = wanted.min(clearance(&right_arm_along(&before, &q, k as f64 / FINE as f64)));
            }
            // The way to what was sent, as finely.
            let mut path = f64::INFINITY;
            let sent = d.inner.state.arms[1].position.clone();
            for k in 1..=FINE {
                path = path.min(clearance(&right_arm_along(&before, &sent, k as f64 / FINE as f64)));
            }
            if start >= d_safe {
                prop_assert!(after >= d_safe, "sent a configuration {after} m from the human or body (start {start})");
                prop_assert!(path >= d_safe - 1e-6, "the way there comes {path} m close");
            } else {
                prop_assert!(after >= start.min(wanted) - 1e-12, "made an already close configuration closer");
            }
            // (A safe target may be cut here: a jump across the joints'
            // ranges sweeps metres, more than the guard's budget of points
            // certifies; the next test holds it to passing the steps a
            // speed-limited controller sends.)
            // A cut names the pair that made it: one that the way to the
            // target takes below its floor.
            let mut log = Vec::new();
            d.drain_interventions(&mut log);
            // (A cut whose way the guard's budget could not show clear
            // says so and names the pair it was least sure of.)
            if let Some(cut) = log.iter().find(|i| i.by == "collision_guard" && !i.reason.contains("not shown clear")) {
                let named = cut.reason.rsplit_once('(').and_then(|(_, r)| r.split_once(')')).map(|(p, _)| p.to_owned());
                prop_assert!(named.is_some(), "no pair named: {}", cut.reason);
                let named = named.unwrap();
                let (a, o) = named.split_once(" - ").unwrap();
                let pair_at = |st: &sag_hal::RobotState| independent_pair(&b, st, &caps, a, o);
                let floor = pair_at(&before).min(d_safe);
                // Finely along the way to the target (the guard's own
                // points lie between these), to within what a 256th of it
                // can move a pair.
                let mut lowest = f64::INFINITY;
                for k in 1..=256 {
                    lowest = lowest.min(pair_at(&right_arm_along(&before, &q, k as f64 / 256.0)));
                }
                prop_assert!(lowest < floor + 2e-3, "{named} named, but the way keeps it at {lowest} (floor {floor})");
            }
        }
    }
}

proptest! {
    #![proptest_config(sag_testkit::config(32, 0x4841_4c02))]

    /// The steps a controller behind the velocity limiter sends (each
    /// joint at most its speed limit times the period): one whose way keeps
    /// `d_safe` passes unchanged, and what is sent keeps it on the way.
    #[test]
    fn a_speed_limited_step_whose_way_is_clear_passes_unchanged(
        start in prop::array::uniform7(0.0f64..1.0),
        steps in prop::collection::vec(prop::array::uniform7(-1.0f64..1.0), 1..8),
        period in 0.02f64..0.1,
        hx in 0.5f64..1.3, hy in -0.6f64..0.6,
    ) {
        let b = baxter();
        let geometry = RobotGeometry::baxter(&b).unwrap();
        let human = SharedHuman::new();
        human.set(Some(standing(hx, hy)));
        let d_safe = 0.05;
        let mut d = CollisionGuard::new(dummy(&b), geometry.clone(), human.clone(), d_safe, period);
        d.inner.state.arms[1].position = b.right.limits().iter().zip(&start).map(|(l, f)| at(l, *f)).collect();
        let caps = geometry.human_in_base(&human.get().unwrap(), &BasePose::default());
        let clearance = |s: &sag_hal::RobotState| independent_clearance(&b, s, &caps);
        for u in &steps {
            let before = d.inner.state.clone();
            let mut q: Vec<f64> = before.arms[1].position.iter().zip(b.right.limits()).zip(u)
                .map(|((p, l), u)| p + u * l.velocity * period)
                .collect();
            b.right.clamp(&mut q);
            d.command_joints(&JointCommand::new(ArmSide::Right, b.right.joint_names(), &q)).unwrap();
            let mut wanted = f64::INFINITY;
            let mut path = f64::INFINITY;
            let sent = d.inner.state.arms[1].position.clone();
            for k in 0..=FINE {
                let a = k as f64 / FINE as f64;
                wanted = wanted.min(clearance(&right_arm_along(&before, &q, a)));
                path = path.min(clearance(&right_arm_along(&before, &sent, a)));
            }
            if wanted >= d_safe {
                prop_assert_eq!(&sent, &q, "a step whose way keeps {} m (at least {}) was cut", wanted, d_safe);
            }
            let start = clearance(&before);
            if start >= d_safe {
                prop_assert!(path >= d_safe - 1e-6, "the way to what was sent comes {path} m close");
            }
        }
    }
}

/// The distance between the robot capsule `a` and the robot or human
/// (`human NAME`) capsule `o`, by parry3d.
fn independent_pair(
    b: &Baxter,
    s: &sag_hal::RobotState,
    human: &[Capsule],
    a: &str,
    o: &str,
) -> f64 {
    let caps = b
        .capsules(&s.arms[0].position, &s.arms[1].position)
        .unwrap();
    let find = |n: &str| -> Capsule {
        match n.strip_prefix("human ") {
            Some(h) => human.iter().find(|c| c.name == h).cloned().unwrap(),
            None => caps.iter().find(|c| c.name == n).cloned().unwrap(),
        }
    };
    parry_distance(&find(a), &find(o))
}

/// Two capsules' distance by parry3d's own code.
fn parry_distance(a: &Capsule, c: &Capsule) -> f64 {
    let (pa, pc) = (
        ParryCapsule::new(a.a, a.b, a.radius),
        ParryCapsule::new(c.a, c.b, c.radius),
    );
    parry3d_f64::query::distance(&Pose::IDENTITY, &pa, &Pose::IDENTITY, &pc)
        .unwrap()
        .distance
}

/// The right arm's clearance to the rest of the robot (pairs the SRDF
/// disables skipped) and to the human, by parry3d's own capsule distance:
/// a reference independent of the guard's closest-point code.
fn independent_clearance(b: &Baxter, s: &sag_hal::RobotState, human: &[Capsule]) -> f64 {
    let caps = b
        .capsules(&s.arms[0].position, &s.arms[1].position)
        .unwrap();
    let disabled = DisabledPairs::baxter().unwrap();
    let dist = parry_distance;
    let mut best = f64::INFINITY;
    for a in caps.iter().filter(|c| b.right_capsules.contains(&c.name)) {
        for o in caps.iter().filter(|c| !b.right_capsules.contains(&c.name)) {
            let skip = matches!((&a.link, &o.link), (Some(x), Some(y)) if disabled.contains(x, y));
            if !skip {
                best = best.min(dist(a, o));
            }
        }
        for h in human {
            best = best.min(dist(a, h));
        }
    }
    best
}

/// A person standing `x` m in front of Baxter's base and `y` to its left,
/// arms reaching forward at chest height.
fn standing(x: f64, y: f64) -> HumanPoints {
    let p = |dx: f64, dy: f64, z: f64| DVec3::new(x + dx, y + dy, z);
    HumanPoints {
        pelvis: p(0.0, 0.0, 0.95),
        chest: p(0.0, 0.0, 1.4),
        head: p(0.0, 0.0, 1.65),
        shoulders: [p(0.0, -0.18, 1.4), p(0.0, 0.18, 1.4)],
        elbows: [p(-0.25, -0.2, 1.25), p(-0.25, 0.2, 1.25)],
        wrists: [p(-0.45, -0.2, 1.2), p(-0.45, 0.2, 1.2)],
        hands: [p(-0.52, -0.2, 1.2), p(-0.52, 0.2, 1.2)],
    }
}

#[test]
fn the_guard_slows_a_base_driving_into_the_human_and_stops_a_goal_inside_them() {
    let b = baxter();
    let human = SharedHuman::new();
    human.set(Some(standing(0.9, 0.0)));
    let mut d = CollisionGuard::new(
        dummy(&b),
        RobotGeometry::baxter(&b).unwrap(),
        human,
        0.05,
        0.5,
    );
    // 1 m/s forward for 0.5 s would drive the arms into the person.
    let fast = BaseVelocity {
        vx: 1.0,
        vy: 0.0,
        wz: 0.0,
    };
    d.command_base(&BaseCommand::Velocity(fast)).unwrap();
    let BaseCommand::Velocity(sent) = *d.inner.base_commands.last().unwrap() else {
        panic!("a velocity must stay a velocity");
    };
    assert!(sent.vx < 1.0 && sent.vx >= 0.0, "sent {sent:?}");
    // Backing away passes unchanged.
    let back = BaseVelocity {
        vx: -0.3,
        vy: 0.0,
        wz: 0.0,
    };
    d.command_base(&BaseCommand::Velocity(back)).unwrap();
    assert_eq!(
        *d.inner.base_commands.last().unwrap(),
        BaseCommand::Velocity(back)
    );
    // A goal on the person is moved back along the way to the last pose
    // that keeps d_safe: short of the goal, clear of the person, and not
    // far short of clear (the bisection's resolution is 1 / 4096).
    d.command_base(&BaseCommand::Goal(BasePose {
        x: 0.9,
        y: 0.0,
        yaw: 0.0,
    }))
    .unwrap();
    let BaseCommand::Goal(stop) = *d.inner.base_commands.last().unwrap() else {
        panic!("a goal with a safe part of the way stays a goal");
    };
    assert!(stop.x > 0.0 && stop.x < 0.9 && stop.y == 0.0, "{stop:?}");
    let geometry = RobotGeometry::baxter(&b).unwrap();
    let q = [NEUTRAL.to_vec(), NEUTRAL.to_vec()];
    let person = standing(0.9, 0.0);
    let clear = |x: f64| {
        let pose = BasePose {
            x,
            y: 0.0,
            yaw: 0.0,
        };
        geometry
            .clearance([&q[0], &q[1]], &[], &geometry.human_in_base(&person, &pose))
            .unwrap()
    };
    assert!(
        clear(stop.x) >= 0.05,
        "the shortened goal is {} m away",
        clear(stop.x)
    );
    assert!(
        clear(stop.x + 0.9 / 256.0) < 0.05,
        "stopped further back than needed"
    );
    // From a pose already too close, a goal further in is replaced by a stop.
    let close = (1..=90)
        .map(|k| k as f64 / 100.0)
        .find(|&x| clear(x) < 0.03)
        .unwrap();
    d.inner.state.base = BasePose {
        x: close,
        y: 0.0,
        yaw: 0.0,
    };
    d.command_base(&BaseCommand::Goal(BasePose {
        x: 0.9,
        y: 0.0,
        yaw: 0.0,
    }))
    .unwrap();
    assert_eq!(
        *d.inner.base_commands.last().unwrap(),
        BaseCommand::Velocity(BaseVelocity::ZERO)
    );
    let mut log = Vec::new();
    d.drain_interventions(&mut log);
    assert_eq!(log.len(), 3, "{log:?}");
    assert!(
        log.iter()
            .all(|i| i.by == "collision_guard" && i.what == "base")
    );
}

/// A base goal whose straight way brushes past the person between the
/// points a sampled check would look at (every eighth of the way) is cut
/// short: the guard certifies the whole way, and the way to what it sends
/// keeps `d_safe` everywhere. The case is found by search, so that it is
/// one the eight points miss.
#[test]
fn a_base_goal_that_brushes_past_the_person_between_checked_points_is_cut() {
    let b = baxter();
    let geometry = RobotGeometry::baxter(&b).unwrap();
    let q = [NEUTRAL.to_vec(), NEUTRAL.to_vec()];
    let goal = BasePose {
        x: 0.0,
        y: 3.0,
        yaw: 0.0,
    };
    let along = |to: &BasePose, a: f64| BasePose {
        x: a * to.x,
        y: a * to.y,
        yaw: a * to.yaw,
    };
    let clear = |person: &HumanPoints, pose: &BasePose| {
        geometry
            .clearance([&q[0], &q[1]], &[], &geometry.human_in_base(person, pose))
            .unwrap()
    };
    let fine = |person: &HumanPoints, to: &BasePose| {
        (0..=1500)
            .map(|k| clear(person, &along(to, k as f64 / 1500.0)))
            .fold(f64::INFINITY, f64::min)
    };
    let mut found = None;
    'search: for i in 0..30 {
        let hx = 1.3 + 0.005 * i as f64;
        for j in 0..40 {
            let hy = 1.0 + 0.01 * j as f64;
            let person = standing(hx, hy);
            let eighths = (1..=8)
                .map(|k| clear(&person, &along(&goal, k as f64 / 8.0)))
                .fold(clear(&person, &BasePose::default()), f64::min);
            if eighths >= 0.05 && fine(&person, &goal) < 0.04 {
                found = Some(person);
                break 'search;
            }
        }
    }
    let person = found.expect("a way the eighths miss");
    let human = SharedHuman::new();
    human.set(Some(person));
    let mut d = CollisionGuard::new(dummy(&b), geometry.clone(), human, 0.05, 0.05);
    d.command_base(&BaseCommand::Goal(goal)).unwrap();
    let sent = match *d.inner.base_commands.last().unwrap() {
        BaseCommand::Goal(g) => g,
        BaseCommand::Velocity(_) => BasePose::default(),
    };
    assert!(sent.y < goal.y, "the goal passed unchanged: {sent:?}");
    let way = fine(&person, &sent);
    assert!(
        way >= 0.05 - 1e-6,
        "the way to {sent:?} comes {way} m close"
    );
    // And not cut far short of where the way first comes too close.
    let first = (0..=1500)
        .map(|k| k as f64 / 1500.0)
        .find(|&a| clear(&person, &along(&goal, a)) < 0.05)
        .unwrap();
    assert!(
        sent.y >= (first - 2.0 / 1500.0) * goal.y,
        "stopped at {} m, the way first comes too close at {} m",
        sent.y,
        first * goal.y
    );
}

/// A configuration of `chain` drawn from the middle 60 % of each joint's
/// range.
fn pick(chain: &sag_kinematics::Chain, next: &mut dyn FnMut() -> f64) -> Vec<f64> {
    chain
        .limits()
        .iter()
        .map(|l| at(l, 0.2 + 0.6 * next()))
        .collect()
}

/// The point `s` of the straight line from `a` to `c` in joint space.
fn lerp(a: &[f64], c: &[f64], s: f64) -> Vec<f64> {
    a.iter().zip(c).map(|(x, y)| x + s * (y - x)).collect()
}

/// A guard over a dummy with the arms at `l[0]` and `r[0]`: the right arm
/// is sent to `r[1]` (its way alone is clear, so it goes), then, with the
/// right arm not moved yet, the left to `l[1]`, which the guard must cut.
/// The guard and what it sent the left arm.
fn right_then_left(
    b: &Baxter,
    geometry: &RobotGeometry,
    d_safe: f64,
    l: [&[f64]; 2],
    r: [&[f64]; 2],
) -> (CollisionGuard<DummyDriver>, Vec<f64>) {
    let mut driver = dummy(b);
    driver.state.arms[0].position = l[0].to_vec();
    driver.state.arms[1].position = r[0].to_vec();
    let mut d = CollisionGuard::new(driver, geometry.clone(), SharedHuman::new(), d_safe, 0.05);
    d.command_joints(&JointCommand::new(
        ArmSide::Right,
        b.right.joint_names(),
        r[1],
    ))
    .unwrap();
    assert_eq!(
        d.sent(ArmSide::Right).unwrap(),
        r[1],
        "the right arm's way alone is clear"
    );
    // The dummy arrives at once; a servo has not moved yet.
    d.inner.state.arms[1].position = r[0].to_vec();
    d.command_joints(&JointCommand::new(
        ArmSide::Left,
        b.left.joint_names(),
        l[1],
    ))
    .unwrap();
    let sent = d.sent(ArmSide::Left).unwrap().to_vec();
    assert_ne!(sent, l[1], "the left arm was sent into the right one");
    (d, sent)
}

/// Both arms moving at once: the right arm is sent on its way, then the
/// left; each way is clear with the other arm at either end of its own,
/// but the two in lockstep (as two first-order servos given targets move)
/// come closer than `d_safe`. The guard cuts the left arm, and the joint way
/// to what it sends is clear. The case is found by search (a fixed
/// generator), so that it is one the one-arm checks miss.
#[test]
fn two_arms_closing_on_each_other_at_once_are_cut() {
    let b = baxter();
    let geometry = RobotGeometry::baxter(&b).unwrap();
    let d_safe = 0.05;
    let mut next = sag_testkit::uniform_stream(0x2a);
    // The smallest clearance of the left arm to the right arm and the body
    // over 200 points of a way.
    let fine = |way: &dyn Fn(f64) -> [Vec<f64>; 2]| {
        (0..=200)
            .map(|k| {
                let [l, r] = way(k as f64 / 200.0);
                geometry.clearance([&l, &r], &[ArmSide::Left], &[]).unwrap()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let mut found = None;
    for _ in 0..20_000 {
        let (l0, r0) = (pick(&b.left, &mut next), pick(&b.right, &mut next));
        let (l1, r1) = (pick(&b.left, &mut next), pick(&b.right, &mut next));
        if geometry
            .clearance([&l0, &r0], &[ArmSide::Left], &[])
            .unwrap()
            < d_safe
            || geometry
                .clearance([&l0, &r0], &[ArmSide::Right], &[])
                .unwrap()
                < d_safe
        {
            continue;
        }
        let right_alone = fine(&|s| [l0.clone(), lerp(&r0, &r1, s)]);
        let left_at_start = fine(&|s| [lerp(&l0, &l1, s), r0.clone()]);
        let left_at_end = fine(&|s| [lerp(&l0, &l1, s), r1.clone()]);
        if right_alone < d_safe + 0.01
            || left_at_start < d_safe + 0.01
            || left_at_end < d_safe + 0.01
        {
            continue;
        }
        let together = fine(&|s| [lerp(&l0, &l1, s), lerp(&r0, &r1, s)]);
        if together < d_safe - 0.01 {
            found = Some((l0, r0, l1, r1));
            break;
        }
    }
    let (l0, r0, l1, r1) = found.expect("two ways that only the lockstep check catches");
    let (mut d, sent) = right_then_left(&b, &geometry, d_safe, [&l0, &l1], [&r0, &r1]);
    let way = fine(&|s| [lerp(&l0, &sent, s), lerp(&r0, &r1, s)]);
    assert!(
        way >= d_safe - 1e-6,
        "the joint way to what was sent comes {way} m close"
    );
    let mut log = Vec::new();
    d.drain_interventions(&mut log);
    assert!(
        log.iter()
            .any(|i| i.reason.contains("other arm moving at once")),
        "{log:?}"
    );
}

/// Both arms moving, at whatever pace: the right arm is sent on its way,
/// then the left; each way is clear with the other arm at either end of
/// its own, and so is the joint way in lockstep, but with one arm ahead of
/// the other (as an arm slowed by its speed limit lags) they come closer
/// than `d_safe`. The guard cuts the left arm, names a pair of the two
/// arms, and with what it sends every pair of fractions of the two ways is
/// clear. Found by search (a fixed generator), so that it is a case the
/// lockstep check misses.
#[test]
fn two_arms_meeting_when_one_lags_the_other_are_cut() {
    let b = baxter();
    let geometry = RobotGeometry::baxter(&b).unwrap();
    let d_safe = 0.05;
    let mut next = sag_testkit::uniform_stream(0x2b);
    let clearance =
        |l: &[f64], r: &[f64]| geometry.clearance([l, r], &[ArmSide::Left], &[]).unwrap();
    // The smallest clearance of the left arm over `n + 1` points of a way.
    let line = |n: usize, way: &dyn Fn(f64) -> [Vec<f64>; 2]| {
        (0..=n)
            .map(|k| {
                let [l, r] = way(k as f64 / n as f64);
                clearance(&l, &r)
            })
            .fold(f64::INFINITY, f64::min)
    };
    // ... over an `n + 1` by `n + 1` grid of the two ways' fractions.
    let area = |n: usize, l0: &[f64], l1: &[f64], r0: &[f64], r1: &[f64]| {
        let mut min = f64::INFINITY;
        for a in 0..=n {
            let l = lerp(l0, l1, a as f64 / n as f64);
            for c in 0..=n {
                min = min.min(clearance(&l, &lerp(r0, r1, c as f64 / n as f64)));
            }
        }
        min
    };
    let mut found = None;
    for _ in 0..400_000 {
        // Each arm's target within 0.2 s at its speed limits of where it
        // is (one period of a 5 Hz loop, the paper's rate).
        let step = |q: &[f64], chain: &sag_kinematics::Chain, next: &mut dyn FnMut() -> f64| {
            q.iter()
                .zip(chain.limits())
                .map(|(x, l)| (x + 0.2 * l.velocity * (2.0 * next() - 1.0)).clamp(l.lower, l.upper))
                .collect::<Vec<f64>>()
        };
        let (l0, r0) = (pick(&b.left, &mut next), pick(&b.right, &mut next));
        // Arms near each other, else no short way can meet.
        let start = clearance(&l0, &r0);
        if !(d_safe + 0.02..d_safe + 0.15).contains(&start) {
            continue;
        }
        let (l1, r1) = (
            step(&l0, &b.left, &mut next),
            step(&r0, &b.right, &mut next),
        );
        if clearance(&l0, &r0) < d_safe
            || geometry
                .clearance([&l0, &r0], &[ArmSide::Right], &[])
                .unwrap()
                < d_safe
        {
            continue;
        }
        // Cheap filters first: the two ways at once come too close at some
        // point of a coarse grid...
        if area(6, &l0, &l1, &r0, &r1) >= d_safe - 0.01 {
            continue;
        }
        // ... but not with one arm still, nor in lockstep, nor the right
        // arm's way alone against the body.
        let ways: [&dyn Fn(f64) -> [Vec<f64>; 2]; 4] = [
            &|s| [l0.clone(), lerp(&r0, &r1, s)],
            &|s| [lerp(&l0, &l1, s), r0.clone()],
            &|s| [lerp(&l0, &l1, s), r1.clone()],
            &|s| [lerp(&l0, &l1, s), lerp(&r0, &r1, s)],
        ];
        if ways.iter().any(|w| line(40, *w) < d_safe + 0.01) {
            continue;
        }
        let right_way = (0..=40)
            .map(|k| {
                let r = lerp(&r0, &r1, k as f64 / 40.0);
                geometry
                    .clearance([&l0, &r], &[ArmSide::Right], &[])
                    .unwrap()
            })
            .fold(f64::INFINITY, f64::min);
        if right_way >= d_safe + 0.01 && ways.iter().all(|w| line(200, *w) >= d_safe + 0.005) {
            found = Some((l0, r0, l1, r1));
            break;
        }
    }
    let (l0, r0, l1, r1) = found.expect("two ways that only the area check catches");
    let (mut d, sent) = right_then_left(&b, &geometry, d_safe, [&l0, &l1], [&r0, &r1]);
    let clear = area(60, &l0, &sent, &r0, &r1);
    assert!(
        clear >= d_safe - 1e-6,
        "with one arm ahead of the other, the ways to what was sent come {clear} m close"
    );
    let mut log = Vec::new();
    d.drain_interventions(&mut log);
    let reason = &log.first().expect("a cut is logged").reason;
    assert!(reason.contains("other arm moving at once"), "{reason}");
    // The pair named is the pair of the two arms that comes closest over
    // the area last refused (twice the part of the way sent, against the
    // right arm's whole way), at the guard's nine by nine points, by
    // parry3d: not one of the one-arm checks' pairs.
    let k = (0..l0.len())
        .max_by(|&i, &j| (l1[i] - l0[i]).abs().total_cmp(&(l1[j] - l0[j]).abs()))
        .unwrap();
    let sent_part = (sent[k] - l0[k]) / (l1[k] - l0[k]);
    assert!(sent_part > 0.0, "some of the way is clear");
    let refused = lerp(&l0, &l1, 2.0 * sent_part);
    let disabled = DisabledPairs::baxter().unwrap();
    let mut worst = (f64::INFINITY, String::new());
    for a in 0..=8 {
        let l = lerp(&l0, &refused, a as f64 / 8.0);
        for c in 0..=8 {
            let caps = b.capsules(&l, &lerp(&r0, &r1, c as f64 / 8.0)).unwrap();
            let on = |x: &Capsule, arm: &sag_kinematics::ArmCapsules| arm.contains(&x.name);
            for x in caps.iter().filter(|x| on(x, &b.left_capsules)) {
                for y in caps.iter().filter(|y| on(y, &b.right_capsules)) {
                    if let (Some(lx), Some(ly)) = (&x.link, &y.link)
                        && disabled.contains(lx, ly)
                    {
                        continue;
                    }
                    let dist = parry_distance(x, y);
                    if dist < worst.0 {
                        worst = (dist, format!("({} - {})", x.name, y.name));
                    }
                }
            }
        }
    }
    assert!(
        worst.0 < d_safe,
        "the refused area comes {} m close ({sent_part}: {reason})",
        worst.0
    );
    assert!(
        reason.contains(&worst.1),
        "the cut should name {} ({} m): {reason}",
        worst.1,
        worst.0
    );
}

#[test]
fn a_non_finite_or_unknown_target_is_refused_and_nothing_is_sent() {
    let b = baxter();
    let limits = LimitTable::from_chains(&[&b.left, &b.right]);
    let mut d = JointVelocityLimiter::new(
        JointPositionLimiter::new(dummy(&b), limits.clone()),
        limits,
        0.05,
    );
    let mut q = NEUTRAL.to_vec();
    q[3] = f64::NAN;
    assert!(
        d.command_joints(&JointCommand::new(ArmSide::Left, b.left.joint_names(), &q))
            .is_err()
    );
    let bad = JointCommand {
        arm: ArmSide::Left,
        names: vec!["left_nothing".into()],
        positions: vec![0.0],
    };
    assert!(d.command_joints(&bad).is_err());
    assert!(d.inner.inner.joint_commands.is_empty());
}

#[test]
fn decorators_stack_in_either_order_and_log_through_the_stack() {
    let b = baxter();
    let limits = LimitTable::from_chains(&[&b.left, &b.right]);
    let upper = b.right.limits()[1].upper;
    let far = [0.0, upper + 1.0, 0.0, 0.75, 0.0, 1.26, 0.0];
    let a = JointVelocityLimiter::new(
        JointPositionLimiter::new(dummy(&b), limits.clone()),
        limits.clone(),
        0.05,
    );
    let c = JointPositionLimiter::new(
        JointVelocityLimiter::new(dummy(&b), limits.clone(), 0.05),
        limits,
    );
    let mut stacks: Vec<Box<dyn RobotDriver>> = vec![Box::new(a), Box::new(c)];
    for d in &mut stacks {
        d.command_joints(&JointCommand::new(
            ArmSide::Right,
            b.right.joint_names(),
            &far,
        ))
        .unwrap();
        let s = d.state().unwrap();
        let moved = s.arms[1].position[1] - NEUTRAL[1];
        let allowed = b.right.limits()[1].velocity * 0.05;
        assert!(
            moved > 0.0 && moved <= allowed * (1.0 + 1e-12),
            "moved {moved}, allowed {allowed}"
        );
        let mut log = Vec::new();
        d.drain_interventions(&mut log);
        assert!(
            log.iter()
                .any(|i| i.by == "velocity_limit" && i.what == "right_s1"),
            "{log:?}"
        );
        let mut again = Vec::new();
        d.drain_interventions(&mut again);
        assert!(again.is_empty(), "draining empties the logs");
    }
}

#[test]
fn the_watchdog_holds_before_the_timeout_and_resumes_when_frames_return() {
    let b = baxter();
    let clock = SimClock::starting_at(0.0);
    let beat = Heartbeat::new();
    let period = 0.01;
    let mut d = Watchdog::new(dummy(&b), &clock, beat.clone(), 0.2, period);
    let go = [0.1, -0.5, 0.0, 0.8, 0.0, 1.2, 0.0];
    // Before the first frame the robot waits: commands become holds.
    d.command_joints(&JointCommand::new(
        ArmSide::Right,
        b.right.joint_names(),
        &go,
    ))
    .unwrap();
    assert_eq!(d.inner.state.arms[1].position, NEUTRAL.to_vec());
    assert!(d.is_holding());
    beat.beat(0.0);
    d.tick(0.0).unwrap();
    assert!(!d.is_holding());
    d.command_joints(&JointCommand::new(
        ArmSide::Right,
        b.right.joint_names(),
        &go,
    ))
    .unwrap();
    assert_eq!(d.inner.state.arms[1].position, go.to_vec());
    // Frames stop after t = 0.5; commands keep coming every period.
    let mut held_at = None;
    let mut last_beat = 0.0;
    for k in 1..100 {
        let t = k as f64 * period;
        clock.set(t);
        if k <= 50 {
            beat.beat(t);
            last_beat = t;
        }
        d.command_joints(&JointCommand::new(
            ArmSide::Right,
            b.right.joint_names(),
            &NEUTRAL,
        ))
        .unwrap();
        d.tick(t).unwrap();
        if d.is_holding() && held_at.is_none() {
            held_at = Some(t);
        }
    }
    let held_at = held_at.expect("the watchdog must hold");
    let after = held_at - last_beat;
    assert!(
        after <= 0.2 && after > 0.2 - 2.0 * period,
        "held {after} s after the last frame (timeout 0.2 s, period {period} s)"
    );
    assert_eq!(
        *d.inner.base_commands.last().unwrap(),
        BaseCommand::Velocity(BaseVelocity::ZERO)
    );
    // A base command while the skeleton is stale is replaced by the stop.
    let drive = BaseCommand::Velocity(BaseVelocity {
        vx: 0.3,
        vy: 0.0,
        wz: 0.0,
    });
    d.command_base(&drive).unwrap();
    assert_eq!(
        *d.inner.base_commands.last().unwrap(),
        BaseCommand::Velocity(BaseVelocity::ZERO),
        "a base command passed a stale skeleton"
    );
    beat.beat(1.0);
    clock.set(1.0);
    d.tick(1.0).unwrap();
    assert!(!d.is_holding(), "frames are back");
    d.command_base(&drive).unwrap();
    assert_eq!(*d.inner.base_commands.last().unwrap(), drive);
    // The command stream stalls after a last command at 1.0: the watchdog
    // holds on its own ticks, within the timeout of it.
    d.command_joints(&JointCommand::new(
        ArmSide::Right,
        b.right.joint_names(),
        &NEUTRAL,
    ))
    .unwrap();
    let mut t = 1.0;
    let mut held_at = None;
    while t < 1.5 {
        clock.set(t);
        beat.beat(t);
        d.tick(t).unwrap();
        if d.is_holding() && held_at.is_none() {
            held_at = Some(t);
        }
        t += period;
    }
    let after = held_at.expect("no command for 0.5 s must hold") - 1.0;
    assert!(
        after <= 0.2 && after > 0.2 - 2.0 * period,
        "held {after} s after the last command (timeout 0.2 s)"
    );
    let mut log = Vec::new();
    d.drain_interventions(&mut log);
    let reasons: Vec<&str> = log.iter().map(|i| i.reason.as_str()).collect();
    assert!(
        reasons.iter().any(|r| r.contains("command stream")),
        "{reasons:?}"
    );
}

#[test]
fn a_reach_into_the_human_is_shortened_to_the_last_safe_point() {
    let b = baxter();
    let geometry = RobotGeometry::baxter(&b).unwrap();
    let human = SharedHuman::new();
    human.set(Some(standing(1.1, -0.25)));
    let mut d = CollisionGuard::new(dummy(&b), geometry.clone(), human.clone(), 0.05, 0.05);
    // The right arm straight ahead at shoulder height, into the person.
    let reach = [0.785, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let caps = geometry.human_in_base(&human.get().unwrap(), &BasePose::default());
    let c = |q: &[f64]| {
        geometry
            .clearance([&NEUTRAL, q], &[ArmSide::Right], &caps)
            .unwrap()
    };
    assert!(
        c(&NEUTRAL) > 0.05 && c(&reach) < 0.0,
        "the setting: {} {}",
        c(&NEUTRAL),
        c(&reach)
    );
    d.command_joints(&JointCommand::new(
        ArmSide::Right,
        b.right.joint_names(),
        &reach,
    ))
    .unwrap();
    let sent = d.inner.state.arms[1].position.clone();
    assert!(c(&sent) >= 0.05, "{}", c(&sent));
    // On the line from the start to the target, and most of the way that is safe.
    let alpha = (sent[0] - NEUTRAL[0]) / (reach[0] - NEUTRAL[0]);
    assert!(alpha > 0.0 && alpha < 1.0, "{alpha}");
    for k in 0..7 {
        let on_line = NEUTRAL[k] + alpha * (reach[k] - NEUTRAL[k]);
        assert!((sent[k] - on_line).abs() < 1e-12);
    }
    let further: Vec<f64> = NEUTRAL
        .iter()
        .zip(&reach)
        .map(|(a, r)| a + (alpha + 0.01) * (r - a))
        .collect();
    assert!(
        c(&further) < 0.05 + 0.01,
        "it stopped well short of the limit"
    );
    let mut log = Vec::new();
    d.drain_interventions(&mut log);
    assert_eq!(log.len(), 7);
}

#[test]
fn a_watchdog_ticking_as_slowly_as_its_timeout_still_passes_fresh_commands() {
    let b = baxter();
    let clock = SimClock::starting_at(0.0);
    let beat = Heartbeat::new();
    let mut d = Watchdog::new(dummy(&b), &clock, beat.clone(), 0.2, 0.2);
    let go = [0.1, -0.5, 0.0, 0.8, 0.0, 1.2, 0.0];
    for k in 0..5 {
        let t = k as f64 * 0.2;
        clock.set(t);
        beat.beat(t);
        d.tick(t).unwrap();
        d.command_joints(&JointCommand::new(
            ArmSide::Right,
            b.right.joint_names(),
            &go,
        ))
        .unwrap();
        assert!(!d.is_holding(), "held at {t} with a frame just in");
    }
    assert_eq!(d.inner.state.arms[1].position, go.to_vec());
}

#[test]
fn allowed_contacts_are_left_out_of_the_clearance_and_nothing_else() {
    // The right arm reaching across a person 0.7 m away: whatever pair of
    // a robot capsule and a human capsule is closest, allowing it to touch
    // leaves it out of the clearance (the next pair is reported, no
    // closer) and leaves every other pair in.
    let b = baxter();
    let geometry = RobotGeometry::baxter(&b).unwrap();
    let person = standing(0.7, -0.2);
    let human = geometry.human_in_base(&person, &BasePose::default());
    let q = [NEUTRAL.to_vec(), vec![0.3, -0.2, 0.0, 0.6, 0.0, 0.9, 0.0]];
    let (d, a, h) = geometry
        .closest([&q[0], &q[1]], &[ArmSide::Right], &human)
        .unwrap()
        .unwrap();
    let name = h
        .strip_prefix("human ")
        .expect("the closest is a human capsule");
    let allowed = vec![(a.clone(), name.to_owned())];
    let (d2, a2, h2) = geometry
        .closest_allowing([&q[0], &q[1]], &[ArmSide::Right], &human, &allowed)
        .unwrap()
        .unwrap();
    assert!(
        (a2.clone(), h2.clone()) != (a.clone(), h.clone()) && d2 >= d,
        "{d} {a} {h} / {d2} {a2} {h2}"
    );
    let all = geometry
        .pair_distances([&q[0], &q[1]], &[ArmSide::Right], &human, &[])
        .unwrap();
    let some = geometry
        .pair_distances([&q[0], &q[1]], &[ArmSide::Right], &human, &allowed)
        .unwrap();
    assert_eq!(
        some.len() + 1,
        all.len(),
        "exactly the one pair is left out"
    );
}

/// `state` with the right arm the fraction `a` of the straight way in joint
/// space from where it is to `to`.
fn right_arm_along(state: &sag_hal::RobotState, to: &[f64], a: f64) -> sag_hal::RobotState {
    let mut s = state.clone();
    s.arms[1].position = state.arms[1]
        .position
        .iter()
        .zip(to)
        .map(|(x, y)| x + (y - x) * a)
        .collect();
    s
}

/// A robot that lags: it reports where it started whatever it is told
/// (as a real arm does within a control period), and refuses commands
/// while `refuse` is set.
struct Lagging {
    inner: DummyDriver,
    start: sag_hal::RobotState,
    refuse: bool,
}

impl RobotDriver for Lagging {
    fn state(&mut self) -> Result<sag_hal::RobotState, sag_hal::HalError> {
        Ok(self.start.clone())
    }
    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), sag_hal::HalError> {
        if self.refuse {
            return Err(sag_hal::HalError::NotEnabled("refusing"));
        }
        self.inner.command_joints(cmd)
    }
    fn command_base(&mut self, cmd: &sag_hal::BaseCommand) -> Result<(), sag_hal::HalError> {
        self.inner.command_base(cmd)
    }
    fn enable(&mut self) -> Result<(), sag_hal::HalError> {
        self.inner.enable()
    }
    fn disable(&mut self) -> Result<(), sag_hal::HalError> {
        self.inner.disable()
    }
    fn emergency_stop(&mut self) -> Result<(), sag_hal::HalError> {
        self.inner.emergency_stop()
    }
}

/// The velocity limiter bounds each target by the last target it passed
/// (the measured position only before the first), so that a robot
/// lagging its commands still gets a target a step further each period;
/// and a target the driver refused is not the last one passed.
#[test]
fn the_velocity_limiter_steps_from_the_last_target_it_passed() {
    let b = baxter();
    let d = dummy(&b);
    let lagging = Lagging {
        start: d.state.clone(),
        inner: d,
        refuse: false,
    };
    let period = 0.05;
    let mut v = JointVelocityLimiter::new(
        lagging,
        LimitTable::from_chains(&[&b.left, &b.right]),
        period,
    );
    let far: Vec<f64> = NEUTRAL.iter().map(|x| x + 1.0).collect();
    let cmd = JointCommand::new(ArmSide::Right, b.right.joint_names(), &far);
    let steps: Vec<f64> = b
        .right
        .limits()
        .iter()
        .map(|l| l.velocity * period)
        .collect();
    let sent = |v: &JointVelocityLimiter<Lagging>| {
        v.inner
            .inner
            .joint_commands
            .last()
            .unwrap()
            .positions
            .clone()
    };
    for k in 1..=3 {
        v.command_joints(&cmd).unwrap();
        for ((got, n), s) in sent(&v).iter().zip(NEUTRAL).zip(&steps) {
            assert!(
                (got - (n + k as f64 * s)).abs() < 1e-12,
                "period {k}: {got} from {n}"
            );
        }
    }
    // Refused: nothing passed, and the next target steps from the third.
    v.inner.refuse = true;
    assert!(v.command_joints(&cmd).is_err());
    v.inner.refuse = false;
    v.command_joints(&cmd).unwrap();
    for ((got, n), s) in sent(&v).iter().zip(NEUTRAL).zip(&steps) {
        assert!(
            (got - (n + 4.0 * s)).abs() < 1e-12,
            "after a refusal: {got} from {n}"
        );
    }
}
