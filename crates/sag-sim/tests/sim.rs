//! The simulated Baxter: servo limits, the command timeout, the watchdog in
//! simulated time, the cup rule at its boundary, and fault injection.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::sync::Arc;

use glam::DVec3;
use proptest::prelude::*;
use sag_hal::{
    ArmSide, BaseCommand, BaseVelocity, Clock, DummySource, Heartbeat, JointCommand, RobotDriver,
    SimClock, SkeletonSource, Watchdog,
};
use sag_kinematics::{BasePose, Baxter};
use sag_sim::faults::{Fault, FaultySource};
use sag_sim::world::{Cup, CupHolder};
use sag_sim::{SimBaxter, SimConfig};
use sag_skeleton::Skeleton;

fn sim() -> (Baxter, SimBaxter) {
    let b = Baxter::load().unwrap();
    let clock = Arc::new(SimClock::starting_at(0.0));
    let s = SimBaxter::new(&b, BasePose::default(), clock, SimConfig::default());
    (b, s)
}

proptest! {
    #![proptest_config(sag_testkit::config(64, 0x5349_4d01))]

    /// Targets anywhere (half outside the limits), sent at random moments:
    /// at every servo step no joint moves faster than its velocity limit or
    /// leaves its range, and the base keeps its speed limits.
    #[test]
    fn the_servo_never_exceeds_a_velocity_or_position_limit(
        targets in prop::collection::vec((prop::array::uniform7(-0.5f64..1.5), any::<bool>(), 1usize..40), 1..8),
        base in (-3.0f64..3.0, -3.0f64..3.0, -5.0f64..5.0),
    ) {
        let (b, mut s) = sim();
        let cfg = SimConfig::default();
        let h = 1.0 / cfg.servo_rate;
        s.command_base(&BaseCommand::Velocity(BaseVelocity { vx: base.0, vy: base.1, wz: base.2 })).unwrap();
        for (f, right, steps) in &targets {
            let (side, chain) = if *right { (ArmSide::Right, &b.right) } else { (ArmSide::Left, &b.left) };
            let q: Vec<f64> = chain.limits().iter().zip(f).map(|(l, f)| l.lower + f * (l.upper - l.lower)).collect();
            s.command_joints(&JointCommand::new(side, chain.joint_names(), &q)).unwrap();
            s.command_base(&BaseCommand::Velocity(BaseVelocity { vx: base.0, vy: base.1, wz: base.2 })).unwrap();
            for _ in 0..*steps {
                s.advance(h);
                let st = s.state().unwrap();
                for (arm, chain) in st.arms.iter().zip([&b.left, &b.right]) {
                    for ((p, v), l) in arm.position.iter().zip(&arm.velocity).zip(chain.limits()) {
                        prop_assert!(v.abs() <= l.velocity * (1.0 + 1e-9), "{v} faster than {}", l.velocity);
                        prop_assert!(*p >= l.lower && *p <= l.upper);
                    }
                }
                let bv = st.base_velocity;
                prop_assert!(bv.vx.hypot(bv.vy) <= cfg.base_speed * (1.0 + 1e-9));
                prop_assert!(bv.wz.abs() <= cfg.base_turn * (1.0 + 1e-9));
            }
        }
    }

    /// A target within the limits, however far: the arm moves along the
    /// straight line in joint space to it (the path the controller and the
    /// collision guard check), slowed as a whole where a joint would pass
    /// its velocity limit, and gets there. Fails with each joint capped on
    /// its own.
    #[test]
    fn the_arm_keeps_to_the_straight_line_to_its_target(
        from in prop::array::uniform7(0.0f64..1.0),
        to in prop::array::uniform7(0.0f64..1.0),
        right in any::<bool>(),
    ) {
        let (b, mut s) = sim();
        let (side, chain) = if right { (ArmSide::Right, &b.right) } else { (ArmSide::Left, &b.left) };
        let within = |f: &[f64; 7]| -> Vec<f64> {
            chain.limits().iter().zip(f).map(|(l, f)| l.lower + f * (l.upper - l.lower)).collect()
        };
        let (q0, target) = (within(&from), within(&to));
        s.set_arm(side, &q0);
        s.command_joints(&JointCommand::new(side, chain.joint_names(), &target)).unwrap();
        let h = 1.0 / SimConfig::default().servo_rate;
        let way: f64 = q0.iter().zip(&target).map(|(a, b)| (b - a).powi(2)).sum::<f64>().sqrt();
        prop_assume!(way > 1e-3);
        // Under the command timeout (0.2 s): re-sent every 0.1 s.
        for k in 0..800 {
            if k % 20 == 0 {
                s.command_joints(&JointCommand::new(side, chain.joint_names(), &target)).unwrap();
            }
            s.advance(h);
            let st = s.state().unwrap();
            let q = &st.arms[side.index()].position;
            let along: f64 = q.iter().zip(&q0).zip(&target).map(|((q, a), b)| (q - a) * (b - a)).sum::<f64>() / (way * way);
            let off: f64 = q.iter().zip(&q0).zip(&target).map(|((q, a), b)| (q - (a + along * (b - a))).powi(2)).sum::<f64>().sqrt();
            prop_assert!(off <= 1e-9, "{off} rad off the line at {} s", k as f64 * h);
            prop_assert!((-1e-12..=1.0 + 1e-12).contains(&along));
        }
        let q = &s.state().unwrap().arms[side.index()].position;
        for (q, t) in q.iter().zip(&target) {
            prop_assert!((q - t).abs() < 1e-3, "{q} not at {t} after 4 s");
        }
    }

    /// A skeleton stall at any moment: within the watchdog's timeout of the
    /// last frame every joint stands still and the base has stopped; when
    /// frames return the robot follows its commands again. In simulated
    /// time, deterministic.
    #[test]
    fn a_stall_at_any_time_holds_the_robot_within_the_timeout_and_it_recovers(
        stall_at in 0.3f64..2.0, stall_for in 0.3f64..1.0,
    ) {
        let (b, s) = sim();
        let clock = s.clock().clone();
        let beat = Heartbeat::new();
        let period = 0.01;
        let mut robot = Watchdog::new(s, clock.clone(), beat.clone(), 0.2, period);
        let mut last_beat = 0.0;
        let mut held = None;
        let mut moved_after = false;
        let end = stall_at + stall_for + 0.5;
        let mut k = 0usize;
        loop {
            let t = k as f64 * period;
            if t > end {
                break;
            }
            let stalled = t >= stall_at && t < stall_at + stall_for;
            if !stalled {
                beat.beat(t);
                last_beat = t;
            }
            // A target that keeps moving: a slow sine on s0 of both arms.
            let target = 0.5 * (2.0 * t).sin();
            for (side, chain) in [(ArmSide::Left, &b.left), (ArmSide::Right, &b.right)] {
                let mut q = sag_sim::NEUTRAL.to_vec();
                q[0] = target;
                robot.command_joints(&JointCommand::new(side, chain.joint_names(), &q)).unwrap();
            }
            robot.command_base(&BaseCommand::Velocity(BaseVelocity { vx: 0.2, vy: 0.0, wz: 0.3 })).unwrap();
            robot.tick(t).unwrap();
            // Servo step by servo step.
            let h = 1.0 / SimConfig::default().servo_rate;
            let substeps = (period / h).round() as usize;
            for _ in 0..substeps {
                robot.inner.advance(period / substeps as f64);
                let st = robot.state().unwrap();
                let still = st.arms.iter().all(|a| a.velocity.iter().all(|v| v.abs() < 1e-12))
                    && st.base_velocity == BaseVelocity::ZERO;
                let now = clock.now();
                let in_stall = now > stall_at && now < stall_at + stall_for;
                if in_stall && held.is_none() && still {
                    held = Some(now - last_beat);
                }
                if in_stall && held.is_some() {
                    prop_assert!(still, "moved again during the stall at {now}");
                }
                if now > stall_at + stall_for + 0.1 && !still {
                    moved_after = true;
                }
            }
            k += 1;
        }
        let held = held.expect("the robot never stood still during the stall");
        prop_assert!(held <= 0.2 + 1e-9, "held {held} s after the last frame");
        prop_assert!(moved_after, "the robot did not resume");
    }
}

#[test]
fn without_commands_the_simulator_holds_after_its_timeout() {
    let (b, mut s) = sim();
    let mut q = sag_sim::NEUTRAL.to_vec();
    q[0] = 1.0;
    s.command_joints(&JointCommand::new(
        ArmSide::Right,
        b.right.joint_names(),
        &q,
    ))
    .unwrap();
    s.command_base(&BaseCommand::Velocity(BaseVelocity {
        vx: 0.3,
        vy: 0.0,
        wz: 0.0,
    }))
    .unwrap();
    s.advance(0.15);
    let moving = s.state().unwrap();
    assert!(moving.arms[1].velocity[0] > 0.0 && moving.base_velocity.vx > 0.0);
    s.advance(0.1);
    let st = s.state().unwrap();
    assert!(
        st.arms[1].velocity.iter().all(|v| *v == 0.0),
        "{:?}",
        st.arms[1].velocity
    );
    assert_eq!(st.base_velocity, BaseVelocity::ZERO);
    let x = st.base.x;
    s.advance(1.0);
    assert_eq!(s.state().unwrap().base.x, x);
}

proptest! {
    #![proptest_config(sag_testkit::config(64, 0x5349_4d02))]

    /// `BaseCommand::Goal`'s promise, which the collision guard checks: the
    /// base goes straight, every pose on the way `(1 - a) start + a goal`
    /// for one `a` (the yaw by the shorter way), whichever of the speed and
    /// the turn limits binds. (With the turn capped on its own, a goal
    /// that turns far and drives little turned first and swept the arms
    /// through poses the guard never checked.)
    #[test]
    fn a_base_goal_is_followed_along_the_straight_path(
        goal in (-3.0f64..3.0, -3.0f64..3.0, -3.1f64..3.1),
        start_yaw in -3.1f64..3.1,
    ) {
        let b = Baxter::load().unwrap();
        let clock = Arc::new(SimClock::starting_at(0.0));
        let start = BasePose { x: 0.0, y: 0.0, yaw: start_yaw };
        let mut s = SimBaxter::new(&b, start, clock, SimConfig::default());
        let goal = BasePose { x: goal.0, y: goal.1, yaw: goal.2 };
        let turn = sag_dist::wrap_angle(goal.yaw - start.yaw);
        let way = goal.x.hypot(goal.y);
        for _ in 0..400 {
            s.command_base(&BaseCommand::Goal(goal)).unwrap();
            s.advance(0.05);
            let p = s.state().unwrap().base;
            // How far along the way, by the position and by the yaw.
            let by_way = if way > 1e-9 { p.x.hypot(p.y) / way } else { f64::NAN };
            let by_yaw = if turn.abs() > 1e-9 {
                sag_dist::wrap_angle(p.yaw - start.yaw) / turn
            } else {
                f64::NAN
            };
            // On the segment: no sideways step.
            prop_assert!((p.x * goal.y - p.y * goal.x).abs() <= 1e-9 * way.max(1.0), "{p:?} off the segment to {goal:?}");
            if by_way.is_finite() && by_yaw.is_finite() {
                prop_assert!((by_way - by_yaw).abs() < 1e-6, "{p:?}: {by_way} of the way, {by_yaw} of the turn");
            }
        }
        let p = s.state().unwrap().base;
        prop_assert!((p.x - goal.x).abs() < 1e-3 && (p.y - goal.y).abs() < 1e-3);
    }
}

#[test]
fn a_base_goal_is_reached_within_the_speed_limits() {
    let (_, mut s) = sim();
    let goal = BasePose {
        x: 1.0,
        y: -0.5,
        yaw: 1.0,
    };
    for _ in 0..100 {
        s.command_base(&BaseCommand::Goal(goal)).unwrap();
        s.advance(0.05);
    }
    let st = s.state().unwrap();
    assert!(
        (st.base.x - 1.0).abs() < 1e-3
            && (st.base.y + 0.5).abs() < 1e-3
            && (st.base.yaw - 1.0).abs() < 1e-3,
        "{:?}",
        st.base
    );
}

#[test]
fn an_emergency_stop_refuses_commands_until_enabled() {
    let (b, mut s) = sim();
    s.emergency_stop().unwrap();
    let q = sag_sim::NEUTRAL.to_vec();
    assert!(
        s.command_joints(&JointCommand::new(ArmSide::Left, b.left.joint_names(), &q))
            .is_err()
    );
    s.enable().unwrap();
    assert!(
        s.command_joints(&JointCommand::new(ArmSide::Left, b.left.joint_names(), &q))
            .is_ok()
    );
}

/// The robot's right hand at `d` from the cup's centre for `dwell`
/// seconds, in steps of 10 ms; then it leaves.
fn cup_run(d: f64, dwell: f64) -> CupHolder {
    let mut cup = Cup::new(DVec3::new(1.0, 0.0, 1.0));
    let far = DVec3::new(0.0, 0.5, 1.0);
    let near = DVec3::new(1.0 - d, 0.0, 1.0);
    let steps = (dwell / 0.01).round() as usize;
    let mut t = 0.0;
    for k in 0..=steps + 10 {
        let right = if k <= steps { near } else { far };
        cup.update(t, Some(DVec3::new(1.0, 0.0, 1.0)), [far, right]);
        t += 0.01;
    }
    cup.holder
}

#[test]
fn the_cup_is_taken_at_9_9_cm_for_0_41_s_and_not_at_10_1_cm_or_for_0_39_s() {
    assert!(matches!(
        cup_run(0.099, 0.41),
        CupHolder::Robot(ArmSide::Right, _)
    ));
    assert_eq!(cup_run(0.101, 0.41), CupHolder::Human);
    assert_eq!(cup_run(0.099, 0.39), CupHolder::Human);
}

/// The dwell must be unbroken: near for 0.3 s, away for a tick, near for
/// 0.3 s again is not 0.4 s. And a cup position the sensor gets wrong
/// (not finite) leaves the cup where it was last seen.
#[test]
fn the_dwell_restarts_when_the_hand_leaves_and_a_bad_reading_is_ignored() {
    let mut cup = Cup::new(DVec3::new(1.0, 0.0, 1.0));
    let far = DVec3::new(0.0, 0.5, 1.0);
    let near = DVec3::new(0.95, 0.0, 1.0);
    let mut t = 0.0;
    for k in 0..61 {
        let right = if k == 30 { far } else { near };
        cup.update(t, Some(DVec3::new(1.0, 0.0, 1.0)), [far, right]);
        t += 0.01;
    }
    assert_eq!(cup.holder, CupHolder::Human, "0.3 s, a tick away, 0.3 s");
    let p = cup.update(t, Some(DVec3::new(f64::NAN, 0.0, 1.0)), [far, far]);
    assert_eq!(p, DVec3::new(1.0, 0.0, 1.0));
}

#[test]
fn a_taken_cup_moves_with_the_robot_hand() {
    let mut cup = Cup::new(DVec3::new(1.0, 0.0, 1.0));
    let hand = DVec3::new(0.95, 0.0, 1.0);
    let mut t = 0.0;
    while t < 0.5 {
        cup.update(t, Some(DVec3::new(1.0, 0.0, 1.0)), [DVec3::ZERO, hand]);
        t += 0.01;
    }
    let moved = hand + DVec3::new(-0.3, 0.2, 0.1);
    let p = cup.update(t, Some(DVec3::new(1.0, 0.0, 1.0)), [DVec3::ZERO, moved]);
    assert!(
        (p - (moved + DVec3::new(0.05, 0.0, 0.0))).length() < 1e-12,
        "{p}"
    );
}

fn frames(src: &mut dyn SkeletonSource, until: f64) -> Vec<(f64, sag_hal::HumanFrame)> {
    let mut out = Vec::new();
    let mut t = 0.0;
    while t <= until {
        while let Some(f) = src.poll(t).unwrap() {
            out.push((t, f));
        }
        t += 0.005;
    }
    out
}

#[test]
fn faults_stall_drop_delay_and_corrupt_frames() {
    let mut sk = Skeleton::default();
    sk.set(sag_skeleton::Joint::Head, DVec3::new(1.0, 0.0, 1.7));
    let base = || DummySource::new(sk, 0.1, 30);
    let all = frames(&mut base(), 3.0);
    assert_eq!(all.len(), 30);
    let stalled = frames(
        &mut FaultySource::new(
            base(),
            vec![Fault::Stall {
                at: 1.0,
                duration: 0.5,
            }],
        ),
        3.0,
    );
    assert_eq!(stalled.len(), 25, "frames at 1.0-1.4 lost");
    assert!(
        stalled
            .iter()
            .all(|(_, f)| !(f.t >= 1.0 - 1e-9 && f.t < 1.5 - 1e-9))
    );
    let dropped = frames(
        &mut FaultySource::new(base(), vec![Fault::Drop { every: 3 }]),
        3.0,
    );
    assert_eq!(dropped.len(), 20);
    let late = frames(
        &mut FaultySource::new(base(), vec![Fault::Delay { by: 0.25 }]),
        4.0,
    );
    assert_eq!(late.len(), 30);
    assert!(
        late.iter()
            .all(|(arrived, f)| arrived - f.t >= 0.25 - 1e-9 && arrived - f.t < 0.25 + 0.006)
    );
    let bad = frames(
        &mut FaultySource::new(
            base(),
            vec![Fault::NonFinite {
                at: 0.5,
                duration: 0.2,
            }],
        ),
        3.0,
    );
    let nan: Vec<f64> = bad
        .iter()
        .filter(|(_, f)| {
            f.skeleton
                .joint(sag_skeleton::Joint::Head)
                .position
                .is_nan()
        })
        .map(|(_, f)| f.t)
        .collect();
    assert_eq!(nan.len(), 2, "{nan:?}");
}

#[test]
fn a_replay_source_releases_frames_at_their_own_timestamps() {
    let seq = sag_synth::generate(
        sag_synth::Category::WaveHands,
        2,
        0,
        7,
        &sag_synth::SynthConfig::default(),
    )
    .unwrap();
    let n = seq.len();
    let clock = SimClock::starting_at(0.0);
    let mut src = sag_hal::SequenceSource::new(seq.clone(), sag_hal::Pace::RealTime, 0.0);
    let mut got = 0;
    while let Some(f) = src.wait(&clock, 100.0).unwrap() {
        assert!((f.t - (seq.timestamps[got] - seq.timestamps[0])).abs() < 1e-12);
        assert!(clock.now() >= f.t - 1e-12);
        got += 1;
    }
    assert_eq!(got, n);
    let mut fast = sag_hal::SequenceSource::new(seq, sag_hal::Pace::AsFastAsAsked, 0.0);
    let mut k = 0;
    while fast.poll(0.0).unwrap().is_some() {
        k += 1;
    }
    assert_eq!(k, n, "as fast as asked: every frame at once");
}

#[test]
fn a_scripted_synthetic_person_is_a_real_time_source() {
    let mut src =
        sag_sim::scripted_person(sag_synth::Category::ShakeHands, 1, 0, 2017, 10.0).unwrap();
    assert!(
        src.poll(9.99).unwrap().is_none(),
        "nothing before its start"
    );
    let clock = SimClock::starting_at(10.0);
    let mut n = 0;
    let mut last = f64::NEG_INFINITY;
    while let Some(f) = src.wait(&clock, 100.0).unwrap() {
        assert!(f.t >= 10.0 && f.t > last);
        assert!(sag_sim::world::human_points(&f.skeleton).is_some() || n > 0);
        last = f.t;
        n += 1;
    }
    assert_eq!(n, src.sequence().len());
    assert!((last - 10.0 - src.duration()).abs() < 1e-9);
}
