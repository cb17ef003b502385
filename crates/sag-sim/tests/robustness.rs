//! Damaged recordings and arbitrary commands: refused with their position
//! or an error, never a panic, and the simulated robot stays within its
//! limits whatever it is sent. `cargo xtask fuzz` runs these at length.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::sync::{Arc, OnceLock};

use proptest::prelude::*;
use sag_hal::{
    ArmSide, BaseCommand, BaseVelocity, JointCommand, JointPositionLimiter, JointVelocityLimiter,
    LimitTable, RobotDriver, SimClock,
};
use sag_kinematics::{BasePose, Baxter};
use sag_sim::record::parse_recording;
use sag_sim::replay::{ReplayOptions, replay};
use sag_sim::{SimBaxter, SimConfig, SimError};

fn text() -> &'static str {
    static T: OnceLock<String> = OnceLock::new();
    T.get_or_init(|| {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
        let seq = sag_skeleton::read_any(&root.join("synth/hand-over-s1-000.sagseq")).unwrap();
        let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("robustness");
        std::fs::create_dir_all(&dir).unwrap();
        let run = replay(&seq, &ReplayOptions::default(), &dir).unwrap();
        // A few steps are enough to damage.
        run.steps
            .iter()
            .take(4)
            .map(|s| serde_json::to_string(s).unwrap())
            .collect::<Vec<_>>()
            .join("\n")
    })
}

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        -10.0f64..10.0,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e300),
        Just(-1e300),
    ]
}

proptest! {
    #![proptest_config(sag_testkit::config(256, 0x5349_4d02))]

    #[test]
    fn mutated_recordings_are_refused_with_their_position(muts in sag_testkit::mutations(" a-z0-9.,:{}\\\\[\\\\]\"\\\\n-")) {
        let t = sag_testkit::mutate(text(), &muts);
        match parse_recording(t.as_bytes(), "rec.jsonl") {
            Ok(steps) => prop_assert!(steps.len() <= t.lines().count()),
            Err(e @ SimError::Parse { .. }) => {
                let m = e.to_string();
                prop_assert!(sag_testkit::error_names_position(&m, "rec.jsonl", &t), "{m}");
            }
            Err(other) => prop_assert!(false, "unexpected error {other}"),
        }
    }
}

proptest! {
    #![proptest_config(sag_testkit::config(64, 0x5349_4d03))]

    /// Any numbers, NaN and infinities included, sent to the simulator
    /// behind the limiters: each command is taken or refused with an error,
    /// and the robot's state stays finite and within its limits.
    #[test]
    fn arbitrary_commands_leave_the_robot_within_its_limits(
        cmds in prop::collection::vec((prop::collection::vec(number(), 7), any::<bool>(), number(), number(), number(), 0.0f64..0.2), 1..12)
    ) {
        let b = Baxter::load().unwrap();
        let clock = Arc::new(SimClock::starting_at(0.0));
        let sim = SimBaxter::new(&b, BasePose::default(), clock, SimConfig::default());
        let limits = LimitTable::from_chains(&[&b.left, &b.right]);
        let mut robot = JointVelocityLimiter::new(JointPositionLimiter::new(sim, limits.clone()), limits, 0.05);
        for (q, right, vx, vy, goal, dt) in &cmds {
            let (side, chain) = if *right { (ArmSide::Right, &b.right) } else { (ArmSide::Left, &b.left) };
            let _ = robot.command_joints(&JointCommand::new(side, chain.joint_names(), q));
            let _ = robot.command_base(&BaseCommand::Velocity(BaseVelocity { vx: *vx, vy: *vy, wz: *goal }));
            let _ = robot.command_base(&BaseCommand::Goal(BasePose { x: *vx, y: *vy, yaw: *goal }));
            robot.inner.inner.advance(*dt);
            let s = robot.state().unwrap();
            for (arm, chain) in s.arms.iter().zip([&b.left, &b.right]) {
                for ((p, v), l) in arm.position.iter().zip(&arm.velocity).zip(chain.limits()) {
                    prop_assert!(p.is_finite() && *p >= l.lower && *p <= l.upper);
                    prop_assert!(v.is_finite());
                }
            }
            prop_assert!(s.base.x.is_finite() && s.base.y.is_finite() && s.base.yaw.is_finite());
        }
    }
}
