//! A loop taking over the robot after another moved it (what
//! `Chooser` does when it switches back to an interaction it acted on
//! before): `Runner::resume` makes it plan from the robot as measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_control::ClarabelSqp;
use sag_hal::{ArmSide, DummyDriver, Pace, RobotGeometry, SequenceSource};
use sag_infer::{Inference, InferenceConfig, Runner, RunnerConfig};
use sag_kinematics::Baxter;
use sag_synth::{Category, SynthConfig, generate};

/// The largest joint change of the first arm command after another loop
/// held the robot for `away` seconds, from where that loop left it, with
/// this loop resumed or not; the tick that takes over must decide (not
/// track the plan of before).
fn first_move_after_takeover(away: f64, resume: bool) -> f64 {
    let b = Baxter::load().unwrap();
    let inference = Inference::new(
        common::shake().clone(),
        RobotGeometry::baxter(&b).unwrap(),
        ClarabelSqp::default(),
        InferenceConfig::default(),
    )
    .unwrap();
    let mut runner = Runner::new(inference, RunnerConfig::default()).unwrap();
    let human = generate(Category::ShakeHands, 1, 9, 2017, &SynthConfig::default()).unwrap();
    let mut source = SequenceSource::new(human, Pace::RealTime, 0.0);
    let mut robot = DummyDriver::new(b.left.joint_names(), b.right.joint_names());
    let neutral = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];
    for arm in &mut robot.state.arms {
        arm.position = neutral.to_vec();
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let period = runner.period();
    // The loop acts for two seconds (the dummy goes where it is told),
    // ending on a decision: its next one is due a fifth of a second later.
    let mut t = 0.0;
    loop {
        let tick = runner.tick(t, &mut source, &mut robot, &mut rng).unwrap();
        t += period;
        if t >= 1.8 && (tick.choice.is_some() || tick.hold.is_some()) {
            break;
        }
    }
    // Another loop takes over and moves the arms elsewhere; this one only
    // watches.
    let elsewhere: Vec<Vec<f64>> = robot
        .state
        .arms
        .iter()
        .map(|a| a.position.iter().map(|x| x + 0.6).collect())
        .collect();
    for (arm, q) in robot.state.arms.iter_mut().zip(&elsewhere) {
        arm.position = q.clone();
    }
    let back = t + away;
    while t < back - 1e-9 {
        runner.observe(t, &mut source, &mut robot).unwrap();
        t += period;
    }
    // It takes the robot back.
    if resume {
        runner.resume();
    }
    let before = robot.joint_commands.len();
    let tick = runner.tick(t, &mut source, &mut robot, &mut rng).unwrap();
    assert!(
        tick.choice.is_some() || tick.hold.is_some(),
        "no decision on taking over after {away} s"
    );
    let mut most: f64 = 0.0;
    for cmd in &robot.joint_commands[before..] {
        let k = match cmd.arm {
            ArmSide::Left => 0,
            ArmSide::Right => 1,
        };
        let names = if k == 0 {
            b.left.joint_names()
        } else {
            b.right.joint_names()
        };
        for (n, p) in cmd.names.iter().zip(&cmd.positions) {
            let i = names.iter().position(|x| x == n).unwrap();
            most = most.max((p - elsewhere[k][i]).abs());
        }
    }
    assert!(robot.joint_commands.len() > before, "no arm command");
    most
}

#[test]
fn a_resumed_loop_decides_at_once_and_moves_on_from_where_the_robot_is() {
    // Eq. 13 keeps a step within the joints' speed limits from the last
    // command: resumed, that is the robot as measured (Baxter's fastest
    // joint, 4 rad/s, moves 0.2 rad in a 50 ms period). After a second
    // away and after a tenth of one (before this loop's next decision was
    // due: resumed, it decides at once instead of tracking its old plan).
    for away in [1.0, 0.1] {
        let resumed = first_move_after_takeover(away, true);
        assert!(
            resumed <= 0.2 + 1e-9,
            "resumed after {away} s: a jump of {resumed} rad"
        );
    }
    // Not resumed, it plans from its own last command, 0.6 rad away from
    // where the other loop left each joint: the case is one where resuming
    // matters.
    let stale = first_move_after_takeover(1.0, false);
    assert!(stale > 0.4, "not resumed: {stale} rad");
}
