//! swap-backends: the loop of Alg. 1 with a skeleton source and a robot
//! driver written here, outside the workspace's crates, in a few lines
//! each: a person handed over as a list of frames, and a robot whose
//! joints jump to their targets (a stand-in for a vendor's SDK). The
//! grammar, the inference and the safety decorators are the same as in
//! the simulator examples; only the two trait implementations change.
//!
//! ```text
//! cargo run --release -p sag-examples --bin swap-backends
//! ```
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::process::ExitCode;
use std::sync::Arc;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_control::ClarabelSqp;
use sag_hal::{
    ArmState, BaseCommand, BaseVelocity, HalError, HumanFrame, JointCommand, LimitTable,
    RobotDriver, RobotGeometry, RobotState, SafetySettings, SafetyStack, SimClock, SkeletonSource,
};
use sag_infer::{Inference, InferenceConfig, Runner, RunnerConfig, run};
use sag_kinematics::{BasePose, Baxter};
use sag_learn::{LearnConfig, Silent, learn};
use sag_synth::{Category, SynthConfig, generate, protocol_split};

/// Your skeleton source: frames from wherever you get them.
struct ListSource {
    frames: Vec<HumanFrame>,
    next: usize,
}

impl SkeletonSource for ListSource {
    fn poll(&mut self, now: f64) -> Result<Option<HumanFrame>, HalError> {
        match self.frames.get(self.next) {
            Some(f) if f.t <= now => {
                self.next += 1;
                Ok(Some(f.clone()))
            }
            _ => Ok(None),
        }
    }
    fn is_finished(&self) -> bool {
        self.next >= self.frames.len()
    }
}

/// Your robot: here its joints and base jump to whatever they are sent.
struct JumpRobot {
    state: RobotState,
}

impl RobotDriver for JumpRobot {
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
    fn command_base(&mut self, cmd: &BaseCommand) -> Result<(), HalError> {
        if let BaseCommand::Goal(g) = cmd {
            self.state.base = *g;
        }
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

fn main() -> ExitCode {
    match go() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn go() -> Result<(), String> {
    let c = Category::ShakeHands;
    let (train, test) = protocol_split(c);
    let cfg = SynthConfig::default();
    let seqs = train
        .iter()
        .map(|&(c, s, i)| generate(c, s, i, 2017, &cfg))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let grammar = learn(c.name(), &seqs, &LearnConfig::default(), &Silent)
        .map_err(|e| e.to_string())?
        .grammar;
    let (c2, s, i) = test[0];
    let person = generate(c2, s, i, 2017, &cfg).map_err(|e| e.to_string())?;
    let t0 = person.timestamps.first().copied().unwrap_or(0.0);
    let mut source = ListSource {
        frames: (0..person.len())
            .map(|k| HumanFrame {
                t: person.timestamps[k] - t0,
                skeleton: person.agent1[k],
                object: None,
            })
            .collect(),
        next: 0,
    };
    let b = Baxter::load().map_err(|e| e.to_string())?;
    let neutral = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];
    let arm = |names: &[String]| ArmState {
        names: names.to_vec(),
        position: neutral.to_vec(),
        velocity: vec![0.0; names.len()],
    };
    let robot = JumpRobot {
        state: RobotState {
            t: 0.0,
            arms: [arm(b.left.joint_names()), arm(b.right.joint_names())],
            base: BasePose {
                x: 2.4,
                y: 0.0,
                yaw: std::f64::consts::PI,
            },
            base_velocity: BaseVelocity::ZERO,
            enabled: true,
            stopped: false,
        },
    };
    let geometry = RobotGeometry::baxter(&b).map_err(|e| e.to_string())?;
    let inference = Inference::new(
        grammar,
        geometry.clone(),
        ClarabelSqp::default(),
        InferenceConfig::default(),
    )
    .map_err(|e| e.to_string())?;
    let mut runner = Runner::new(inference, RunnerConfig::default()).map_err(|e| e.to_string())?;
    // Simulated time, so the example runs at once; a real robot takes a
    // `WallClock`.
    let clock = Arc::new(SimClock::starting_at(0.0));
    let mut stack = SafetyStack::new(
        robot,
        geometry,
        LimitTable::from_chains(&[&b.left, &b.right]),
        runner.human(),
        runner.heartbeat(),
        clock.clone(),
        SafetySettings::new(0.05, runner.period()),
    );
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2017);
    let (mut decisions, mut pairs) = (0usize, Vec::new());
    run(
        &mut runner,
        &mut source,
        &mut stack,
        &*clock,
        None,
        &mut rng,
        |tick| {
            if let Some(c) = &tick.choice {
                decisions += 1;
                if pairs.last() != Some(&(c.j, c.s2)) {
                    pairs.push((c.j, c.s2));
                }
            }
            true
        },
    )
    .map_err(|e| e.to_string())?;
    let s = stack.driver().state.clone();
    println!(
        "{decisions} decisions against {}; (joint sub-task, robot action) pairs in order: {pairs:?}",
        person.meta.name
    );
    println!(
        "the robot ended at base ({:.2}, {:.2}, {:.2} rad), right arm {:?}",
        s.base.x,
        s.base.y,
        s.base.yaw,
        s.arms[1]
            .position
            .iter()
            .map(|q| (q * 100.0).round() / 100.0)
            .collect::<Vec<_>>()
    );
    Ok(())
}
