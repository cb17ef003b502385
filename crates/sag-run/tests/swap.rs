//! Swapping the skeleton source and the robot driver for a user's own
//! types leaves a seeded run of Alg. 1 unchanged: the grammar and the
//! inference see only the sag-hal traits.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::sync::Arc;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_control::ClarabelSqp;
use sag_hal::{
    BaseCommand, HalError, HumanFrame, Intervention, JointCommand, LimitTable, Pace, RobotDriver,
    RobotGeometry, RobotState, SafetySettings, SafetyStack, SequenceSource, SimClock,
    SkeletonSource,
};
use sag_infer::{Inference, InferenceConfig, Runner, RunnerConfig};
use sag_kinematics::{BasePose, Baxter};
use sag_learn::{LearnConfig, Silent, learn};
use sag_sim::{SimBaxter, SimConfig};
use sag_synth::{Category, SynthConfig, generate};

/// A user's source: frames handed over in a list, each due at its time.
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

/// A user's driver: a vendor SDK stand-in that forwards to a robot it owns
/// (here the simulator) and counts what it was asked.
struct VendorRobot {
    inner: SimBaxter,
    commands: usize,
}

impl RobotDriver for VendorRobot {
    fn state(&mut self) -> Result<RobotState, HalError> {
        self.inner.state()
    }
    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), HalError> {
        self.commands += 1;
        self.inner.command_joints(cmd)
    }
    fn command_base(&mut self, cmd: &BaseCommand) -> Result<(), HalError> {
        self.inner.command_base(cmd)
    }
    fn enable(&mut self) -> Result<(), HalError> {
        self.inner.enable()
    }
    fn disable(&mut self) -> Result<(), HalError> {
        self.inner.disable()
    }
    fn emergency_stop(&mut self) -> Result<(), HalError> {
        self.inner.emergency_stop()
    }
    fn drain_interventions(&mut self, out: &mut Vec<Intervention>) {
        self.inner.drain_interventions(out)
    }
}

/// Runs the loop for 3 s; returns every tick's choice and the robot's
/// joints and base after it.
/// A Shake Hands loop as every test here has it: the grammar learned from
/// six synthetic recordings (one restart), a held-out human, the simulated
/// Baxter facing them on its own clock, and Alg. 1's loop.
struct Setup {
    runner: Runner<ClarabelSqp>,
    human: sag_skeleton::Sequence,
    b: Baxter,
    geometry: RobotGeometry,
    clock: Arc<SimClock>,
    sim: SimBaxter,
}

fn setup() -> Setup {
    let c = Category::ShakeHands;
    let seqs: Vec<_> = (0..6)
        .map(|i| generate(c, 1, i, 2017, &SynthConfig::default()).unwrap())
        .collect();
    let mut lc = LearnConfig::default();
    lc.restarts = 1;
    let grammar = learn(c.name(), &seqs, &lc, &Silent).unwrap().grammar;
    let human = generate(c, 1, 15, 2017, &SynthConfig::default()).unwrap();
    let b = Baxter::load().unwrap();
    let geometry = RobotGeometry::baxter(&b).unwrap();
    let clock = Arc::new(SimClock::starting_at(0.0));
    let start = BasePose {
        x: 2.4,
        y: 0.0,
        yaw: std::f64::consts::PI,
    };
    let sim = SimBaxter::new(&b, start, clock.clone(), SimConfig::default());
    let inference = Inference::new(
        grammar,
        geometry.clone(),
        ClarabelSqp::default(),
        InferenceConfig::default(),
    )
    .unwrap();
    let runner = Runner::new(inference, RunnerConfig::default()).unwrap();
    Setup {
        runner,
        human,
        b,
        geometry,
        clock,
        sim,
    }
}

fn run(user_types: bool) -> Vec<String> {
    let Setup {
        mut runner,
        human,
        b,
        geometry,
        clock,
        sim,
    } = setup();
    let limits = LimitTable::from_chains(&[&b.left, &b.right]);
    let safety = SafetySettings::new(0.05, 0.05);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let mut out = Vec::new();
    let mut source: Box<dyn SkeletonSource> = if user_types {
        let frames = (0..human.len())
            .map(|k| HumanFrame {
                t: human.timestamps[k] - human.timestamps[0],
                skeleton: human.agent1[k],
                object: None,
            })
            .collect();
        Box::new(ListSource { frames, next: 0 })
    } else {
        Box::new(SequenceSource::new(human.clone(), Pace::RealTime, 0.0))
    };
    macro_rules! drive {
        ($robot:expr, $advance:expr) => {{
            let mut robot = $robot;
            for _ in 0..60 {
                let t = sag_hal::Clock::now(&*clock);
                let tick = runner
                    .tick(t, source.as_mut(), &mut robot, &mut rng)
                    .unwrap();
                let s = robot.state().unwrap();
                out.push(format!(
                    "{t:.3} {:?} {:?} {:?} {:?}",
                    tick.choice,
                    tick.hold,
                    s.arms
                        .iter()
                        .map(|a| a.position.clone())
                        .collect::<Vec<_>>(),
                    s.base
                ));
                $advance(&mut robot);
            }
        }};
    }
    if user_types {
        let vendor = VendorRobot {
            inner: sim,
            commands: 0,
        };
        let stack = SafetyStack::new(
            vendor,
            geometry,
            limits,
            runner.human(),
            runner.heartbeat(),
            clock.clone(),
            safety,
        );
        drive!(stack, |r: &mut SafetyStack<VendorRobot, Arc<SimClock>>| {
            assert!(r.driver().commands > 0);
            r.driver_mut().inner.advance(0.05)
        });
    } else {
        let stack = SafetyStack::new(
            sim,
            geometry,
            limits,
            runner.human(),
            runner.heartbeat(),
            clock.clone(),
            safety,
        );
        drive!(stack, |r: &mut SafetyStack<SimBaxter, Arc<SimClock>>| r
            .driver_mut()
            .advance(0.05));
    }
    out
}

#[test]
fn a_user_source_and_driver_give_the_same_seeded_run() {
    let ours = run(false);
    let theirs = run(true);
    assert_eq!(ours.len(), theirs.len());
    for (a, b) in ours.iter().zip(&theirs) {
        assert_eq!(a, b);
    }
    // The run did something: decisions were taken and the robot moved.
    assert!(ours.iter().any(|l| l.contains("Some(Choice")));
    assert_ne!(ours.first(), ours.last());
}

/// A loop that only observes (as the chooser's loops do until one acts)
/// infers `PG(T0)` as soon as two frames are in and takes every later
/// frame into its recogniser at once, so that what it keeps does not grow
/// with the wait and taking over costs one step.
#[test]
fn an_observing_loop_initialises_at_once_and_keeps_up() {
    let Setup {
        mut runner,
        human,
        mut sim,
        ..
    } = setup();
    let mut source = SequenceSource::new(human.clone(), Pace::RealTime, 0.0);
    let period = runner.period();
    let mut initialised_at = None;
    for k in 0..100 {
        let t = k as f64 * period;
        runner.observe(t, &mut source, &mut sim).unwrap();
        if initialised_at.is_none() && runner.inference().is_initialised() {
            initialised_at = Some(t);
        }
    }
    let t = initialised_at.expect("PG(T0) was never inferred while observing");
    assert!(t <= 2.0 / human.fps + period, "initialised only at {t} s");
    // The frames taken (at most at the grammar's rate; the synthetic
    // sensor loses some joints, and such frames do not enter the parse)
    // are in the recogniser already.
    let fps = runner
        .inference()
        .grammar()
        .provenance
        .frame_rate_or_default()
        .min(human.fps);
    let frames = runner.inference().recognizer().frames();
    let expected = (99.0 * period * fps).floor() as usize;
    assert!(
        2 * frames >= expected && frames <= expected + 2,
        "{frames} frames in the recogniser after {} s at {fps} fps",
        99.0 * period
    );
}
