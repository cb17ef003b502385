//! Swapping the skeleton source and the robot: a user's own types,
//! outside the workspace's crates, implement `SkeletonSource` and
//! `RobotDriver` in a few lines each, and the safety decorators stack
//! around them unchanged.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use glam::DVec3;
use sag_hal::{
    ArmSide, ArmState, BaseCommand, HalError, Heartbeat, HumanFrame, JointCommand,
    JointPositionLimiter, LimitTable, RobotDriver, RobotState, SimClock, SkeletonSource, Watchdog,
};
use sag_kinematics::Baxter;
use sag_skeleton::{Joint, Skeleton};

/// A person who stands still, seen at 30 Hz until `until`.
struct StandingPerson {
    next: f64,
    until: f64,
}

impl SkeletonSource for StandingPerson {
    fn poll(&mut self, now: f64) -> Result<Option<HumanFrame>, HalError> {
        if self.next > now || self.next > self.until {
            return Ok(None);
        }
        let mut skeleton = Skeleton::default();
        skeleton.set(Joint::Head, DVec3::new(1.2, 0.0, 1.7));
        let t = self.next;
        self.next += 1.0 / 30.0;
        Ok(Some(HumanFrame {
            t,
            skeleton,
            object: None,
        }))
    }
}

/// A robot whose joints jump to their targets, e.g. a stand-in for a
/// vendor's SDK.
struct MyRobot {
    state: RobotState,
}

impl RobotDriver for MyRobot {
    fn state(&mut self) -> Result<RobotState, HalError> {
        Ok(self.state.clone())
    }
    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), HalError> {
        let arm = &mut self.state.arms[cmd.arm.index()];
        for (i, p) in cmd.indices(&arm.names)?.into_iter().zip(&cmd.positions) {
            arm.position[i] = *p;
        }
        Ok(())
    }
    fn command_base(&mut self, _: &BaseCommand) -> Result<(), HalError> {
        Ok(())
    }
    fn enable(&mut self) -> Result<(), HalError> {
        Ok(())
    }
    fn disable(&mut self) -> Result<(), HalError> {
        Ok(())
    }
    fn emergency_stop(&mut self) -> Result<(), HalError> {
        Ok(())
    }
}

#[test]
fn a_users_source_and_driver_run_behind_the_decorators() {
    let b = Baxter::load().unwrap();
    let arm = |names: &[String]| ArmState {
        names: names.to_vec(),
        position: vec![0.0; names.len()],
        velocity: vec![0.0; names.len()],
    };
    let robot = MyRobot {
        state: RobotState {
            arms: [arm(b.left.joint_names()), arm(b.right.joint_names())],
            enabled: true,
            ..RobotState::default()
        },
    };
    let clock = SimClock::starting_at(0.0);
    let beat = Heartbeat::new();
    let limits = LimitTable::from_chains(&[&b.left, &b.right]);
    let mut robot = Watchdog::new(
        JointPositionLimiter::new(robot, limits),
        &clock,
        beat.clone(),
        0.2,
        0.02,
    );
    let mut person = StandingPerson {
        next: 0.0,
        until: 1.0,
    };
    let too_far = vec![10.0; 7];
    let mut held = false;
    for k in 0..100 {
        let t = k as f64 * 0.02;
        clock.set(t);
        while let Some(f) = person.poll(t).unwrap() {
            beat.beat(f.t);
        }
        robot
            .command_joints(&JointCommand::new(
                ArmSide::Right,
                b.right.joint_names(),
                &too_far,
            ))
            .unwrap();
        robot.tick(t).unwrap();
        let s = robot.state().unwrap();
        if t < 1.0 {
            // The limiter clamped every target into the URDF range.
            for (p, l) in s.arms[1].position.iter().zip(b.right.limits()) {
                assert_eq!(*p, l.upper);
            }
        }
        held |= robot.is_holding();
    }
    assert!(held, "the person's stream ended at 1 s: the watchdog holds");
}
