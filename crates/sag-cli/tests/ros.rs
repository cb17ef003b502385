//! `sag run --backend ros` end to end against a real roscore: the program
//! drives a rospy Baxter stand-in from a rospy Kinect stand-in that plays
//! a recorded person as `openni_tracker`'s TF frames and loses them for a
//! second. Built with `--features ros` (the README's test command enables
//! every feature).
#![cfg(feature = "ros")]
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::print_stderr
)]

use std::path::{Path, PathBuf};
use std::process::Command;

use std::sync::Arc;

use sag_hal::{
    ArmSide, BaseCommand, Clock, HalError, JointCommand, Pace, RobotDriver, RobotState,
    SequenceSource, SimClock, Stepped,
};
use sag_kinematics::{BasePose, Baxter};
use sag_ros::baxter_head_camera;
use sag_ros::convert::OPENNI_FRAMES;
use sag_sim::{SimBaxter, SimConfig};
use sag_skeleton::Joint;
use sag_testkit::ros::{Roscore, record_lines};

fn sag(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_sag"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "sag {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn records(path: &Path) -> Vec<serde_json::Value> {
    record_lines(path)
        .iter()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

/// The largest change of any commanded joint of `topic` over `[t0, t1]`.
fn spread(recs: &[serde_json::Value], topic: &str, t0: f64, t1: f64) -> f64 {
    let cmds: Vec<Vec<f64>> = recs
        .iter()
        .filter(|r| r["topic"] == topic)
        .filter(|r| (t0..=t1).contains(&r["t"].as_f64().unwrap()))
        .map(|r| {
            r["command"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        })
        .collect();
    assert!(
        cmds.len() > 10,
        "{topic}: {} commands in [{t0}, {t1}]",
        cmds.len()
    );
    (0..cmds[0].len())
        .map(|j| {
            let col = cmds.iter().map(|c| c[j]);
            col.clone().fold(f64::NEG_INFINITY, f64::max) - col.fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// A Shake Hands grammar learnt by `sag` from a small synthetic corpus in
/// `dir`: the grammar's path and the corpus's directory.
fn learn_shake_hands(dir: &Path) -> (PathBuf, PathBuf) {
    let corpus = dir.join("corpus");
    sag(&[
        "synth",
        "--category",
        "shake-hands",
        "--count",
        "4",
        "--clean",
        "--out",
        corpus.to_str().unwrap(),
    ]);
    let grammar = dir.join("shake-hands.json");
    sag(&[
        "learn",
        "--category",
        "shake-hands",
        "--data",
        corpus.to_str().unwrap(),
        "--out",
        grammar.to_str().unwrap(),
    ]);
    (grammar, corpus)
}

#[test]
fn run_over_ros_streams_holds_when_the_person_is_lost_and_recovers() {
    let core = Roscore::start("cli-run");
    let dir = core.dir.clone();
    let (grammar, corpus) = learn_shake_hands(&dir);
    let seq = sag_skeleton::read_any(&corpus.join("shake-hands-s1-000.sagseq")).unwrap();
    // The robot starts where agent 2 did: the person in its camera frame.
    let g = sag_sim::replay::agent2_grounding(&seq).unwrap().unwrap();
    let start = g.agent2[0].base;
    let world_to_base = sag_kinematics::BasePose {
        x: start.origin.x,
        y: start.origin.y,
        yaw: start.yaw,
    }
    .to_pose(0.0)
    .inverse();
    let to_camera = baxter_head_camera().inverse();
    let frames: Vec<Vec<[f64; 3]>> = seq
        .agent1
        .iter()
        .map(|sk| {
            OPENNI_FRAMES
                .iter()
                .map(|(_, j)| {
                    let p = sk
                        .get(*j)
                        .or_else(|| {
                            (*j == Joint::SpineShoulder)
                                .then(|| sk.get(Joint::Neck))
                                .flatten()
                        })
                        .unwrap();
                    to_camera.apply(world_to_base.apply(p)).to_array()
                })
                .collect()
        })
        .collect();
    let (stall_at, stall_for) = (1.5, 1.0);
    let spec = dir.join("kinect.json");
    std::fs::write(
        &spec,
        serde_json::json!({ "fps": seq.fps, "frames": frames, "stall": [stall_at, stall_for] })
            .to_string(),
    )
    .unwrap();
    let baxter_log = dir.join("baxter.jsonl");
    let kinect_log = dir.join("kinect.json.log");
    let _baxter = core.standin("baxter.py", &[&baxter_log]);
    let _kinect = core.standin("kinect.py", &[&spec, &kinect_log]);
    let out = dir.join("run");
    let text = sag(&[
        "run",
        "--backend",
        "ros",
        "--master",
        &core.uri(),
        "--grammar",
        grammar.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--duration",
        "5",
    ]);
    assert!(text.contains("decisions over"), "{text}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary["decisions"].as_u64().unwrap() > 5, "{summary}");
    assert!(summary["frames"].as_u64().unwrap() > 30, "{summary}");
    assert!(summary["watchdog_ticks"].as_u64().unwrap() > 0, "{summary}");
    assert!(out.join("recording.jsonl").exists());
    let kinect: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&kinect_log).unwrap()).unwrap();
    let [s0, s1] = [0, 1].map(|i| kinect["stall"][i].as_f64().unwrap());
    let start = kinect["start"].as_f64().unwrap();
    let recs = records(&baxter_log);
    let b = Baxter::load().unwrap();
    for (side, arm) in [("left", &b.left), ("right", &b.right)] {
        let topic = format!("/robot/limb/{side}/joint_command");
        let n = recs
            .iter()
            .filter(|r| r["topic"] == topic.as_str())
            .filter(|r| (start + 0.5..=s1 + 1.5).contains(&r["t"].as_f64().unwrap()))
            .count();
        let rate = n as f64 / (s1 + 1.0 - start);
        eprintln!("{topic}: {rate:.1} commands per second");
        assert!(rate >= 100.0, "{topic}: {rate:.1} commands per second");
        // Held within 0.2 s of losing the person, until they are back.
        let held = spread(&recs, &topic, s0 + 0.2, s1);
        let settled = spread(&recs, &topic, s0 + 0.3, s1);
        eprintln!(
            "{topic}: {held:.2e} rad of motion from 0.2 s after the loss until the person is back, {settled:.2e} from 0.3 s"
        );
        // Held: what is left is the arm settling into the hold (the
        // watchdog holds at the measured position, which lags the
        // commands by the servo's time constant): 1e-7 to 1e-3 rad
        // measured, against 0.97 rad with the watchdog off.
        assert!(
            held < 0.01,
            "{topic}: moved {held} rad while the person was lost"
        );
        // Every command within Baxter's limits.
        for r in recs.iter().filter(|r| r["topic"] == topic.as_str()) {
            for (name, v) in arm
                .joint_names()
                .iter()
                .zip(r["command"].as_array().unwrap())
            {
                let v = v.as_f64().unwrap();
                let l = arm.limits()[arm.joint_names().iter().position(|n| n == name).unwrap()];
                assert!(v >= l.lower - 1e-9 && v <= l.upper + 1e-9, "{name}: {v}");
            }
        }
    }
    // The base stopped while the person was lost.
    let twists: Vec<&serde_json::Value> = recs
        .iter()
        .filter(|r| r["topic"] == "/cmd_vel")
        .filter(|r| (s0 + 0.2..=s1).contains(&r["t"].as_f64().unwrap()))
        .collect();
    assert!(!twists.is_empty());
    for t in twists {
        let v: Vec<f64> = ["linear", "angular"]
            .iter()
            .flat_map(|k| {
                t[*k]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
            })
            .collect();
        assert!(v.iter().all(|x| x.abs() < 1e-9), "the base moved: {t}");
    }
    // Latency: from a frame published by the Kinect stand-in to the first
    // joint command the Baxter stand-in received after the tick that used
    // it (every clock here is this machine's wall clock).
    let epoch = summary["clock_epoch_unix_s"].as_f64().unwrap();
    let published: Vec<f64> = kinect["published"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let mut received: Vec<f64> = recs
        .iter()
        .filter(|r| r["topic"] == "/robot/limb/right/joint_command")
        .map(|r| r["t"].as_f64().unwrap())
        .collect();
    received.sort_by(f64::total_cmp);
    let mut latency = Vec::new();
    let mut last = None;
    for line in std::fs::read_to_string(out.join("recording.jsonl"))
        .unwrap()
        .lines()
    {
        let step: serde_json::Value = serde_json::from_str(line).unwrap();
        let Some(arrived) = step["human_t"].as_f64() else {
            continue;
        };
        if last == Some(arrived) {
            continue;
        }
        last = Some(arrived);
        let sent = published
            .iter()
            .copied()
            .filter(|&p| p <= epoch + arrived + 1e-3)
            .fold(f64::NAN, f64::max);
        let tick = epoch + step["t"].as_f64().unwrap();
        if let Some(&got) = received.iter().find(|&&r| r >= tick)
            && sent.is_finite()
        {
            latency.push(got - sent);
        }
    }
    latency.sort_by(f64::total_cmp);
    assert!(latency.len() > 30, "{} frames used", latency.len());
    let q = |p: f64| latency[((latency.len() - 1) as f64 * p).round() as usize];
    eprintln!(
        "frame published -> joint command received: median {:.1} ms, 99th percentile {:.1} ms over {} frames",
        q(0.5) * 1e3,
        q(0.99) * 1e3,
        latency.len()
    );
    assert!(latency[0] >= 0.0, "a command before its frame: {latency:?}");
    // A frame waits at most one control period (50 ms) for its tick, and
    // the command goes out within one stream period (10 ms).
    assert!(q(0.5) < 0.08 && q(0.99) < 0.15, "{latency:?}");
    // Moving before the loss and again after it, with either arm.
    let moving = |t0: f64, t1: f64| {
        ["left", "right"]
            .iter()
            .map(|s| spread(&recs, &format!("/robot/limb/{s}/joint_command"), t0, t1))
            .fold(0.0, f64::max)
    };
    let before = moving(start + 0.3, s0);
    let after = moving(s1 + 0.3, s1 + 1.5);
    assert!(before > 0.02, "before the loss the arms moved {before} rad");
    assert!(after > 0.02, "after the loss the arms moved {after} rad");
}

/// The simulator with a log of what it was told: after each step's
/// commands, the targets it holds and the base command it was given.
struct Logged {
    sim: SimBaxter,
    base: Option<BaseCommand>,
    log: Vec<(f64, [Vec<f64>; 2], Option<BaseCommand>)>,
}

impl RobotDriver for Logged {
    fn state(&mut self) -> Result<RobotState, HalError> {
        self.sim.state()
    }
    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), HalError> {
        self.sim.command_joints(cmd)
    }
    fn command_base(&mut self, cmd: &BaseCommand) -> Result<(), HalError> {
        self.sim.command_base(cmd)?;
        self.base = Some(*cmd);
        Ok(())
    }
    fn enable(&mut self) -> Result<(), HalError> {
        self.sim.enable()
    }
    fn disable(&mut self) -> Result<(), HalError> {
        self.sim.disable()
    }
    fn emergency_stop(&mut self) -> Result<(), HalError> {
        self.sim.emergency_stop()
    }
}

impl Stepped for Logged {
    fn advance(&mut self, dt: f64) -> Result<(), HalError> {
        let targets = ArmSide::BOTH.map(|s| self.sim.commanded(s).1.to_vec());
        self.log
            .push((self.sim.clock().now(), targets, self.base.take()));
        self.sim.advance(dt);
        Ok(())
    }
}

#[test]
fn a_seeded_run_over_ros_in_lock_step_commands_what_the_simulator_run_does() {
    let core = Roscore::start("cli-parity");
    let dir = core.dir.clone();
    let (grammar, corpus) = learn_shake_hands(&dir);
    let grammar = sag_aog::Grammar::read_file(&grammar).unwrap();
    let seq = sag_skeleton::read_any(&corpus.join("shake-hands-s1-001.sagseq")).unwrap();
    let g = sag_sim::replay::agent2_grounding(&seq).unwrap().unwrap();
    let b = Baxter::load().unwrap();
    let start = BasePose {
        x: g.agent2[0].base.origin.x,
        y: g.agent2[0].base.origin.y,
        yaw: g.agent2[0].base.yaw,
    };
    let sim = || Logged {
        sim: SimBaxter::new(
            &b,
            start,
            Arc::new(SimClock::starting_at(0.0)),
            SimConfig::default(),
        ),
        base: None,
        log: Vec::new(),
    };
    let opts = sag_run::RunOptions::default();
    let duration = 4.0;
    let source = || SequenceSource::new(seq.clone(), Pace::RealTime, 0.0);

    // In the simulator.
    let out_sim = dir.join("sim");
    std::fs::create_dir_all(&out_sim).unwrap();
    let (summary_sim, log_sim) = {
        let mut robot = Shared(Arc::new(std::sync::Mutex::new(sim())));
        let s = sag_run::run_stepped(
            &grammar,
            &mut source(),
            robot.clone(),
            &opts,
            duration,
            &out_sim,
        )
        .unwrap();
        (s, robot.take_log())
    };

    // Over ROS: the same simulator served on Baxter's topics, the driver in
    // lock step.
    let mut settings = sag_ros::RosSettings::default();
    settings.master_uri = core.uri();
    settings.lockstep = true;
    let server = sag_ros::LockstepServer::serve(&settings, "sim_baxter", sim()).unwrap();
    let names = [
        b.left.joint_names().to_vec(),
        b.right.joint_names().to_vec(),
    ];
    let driver = sag_ros::BaxterDriver::connect(settings, names).unwrap();
    let out_ros = dir.join("ros");
    std::fs::create_dir_all(&out_ros).unwrap();
    let summary_ros =
        sag_run::run_stepped(&grammar, &mut source(), driver, &opts, duration, &out_ros).unwrap();
    let log_ros = server.with_robot(|r| std::mem::take(&mut r.log));
    let status = server.status();
    assert!(
        status.errors.is_empty(),
        "{} errors, the first: {:?}",
        status.errors.len(),
        &status.errors[..status.errors.len().min(3)]
    );

    // The same decisions, the same commands, bit for bit.
    eprintln!(
        "{} steps, {} decisions in the simulator; {} steps over ROS",
        log_sim.len(),
        summary_sim.decisions,
        status.steps
    );
    assert!(summary_sim.decisions > 10, "{summary_sim:?}");
    assert_eq!(summary_sim.decisions, summary_ros.decisions);
    assert_eq!(summary_sim.holds, summary_ros.holds);
    assert_eq!(log_sim.len(), log_ros.len());
    let mut moved = 0;
    for (k, (a, r)) in log_sim.iter().zip(&log_ros).enumerate() {
        assert_eq!(
            a.0.to_bits(),
            r.0.to_bits(),
            "step {k}: time {} vs {}",
            a.0,
            r.0
        );
        assert_eq!(a.1, r.1, "step {k} (t = {}): arm targets", a.0);
        assert_eq!(a.2, r.2, "step {k} (t = {}): base command", a.0);
        if k > 0 && a.1 != log_sim[k - 1].1 {
            moved += 1;
        }
    }
    assert!(
        moved > 10,
        "the arms were commanded to move at {moved} steps"
    );
    let choices = |out: &Path| -> Vec<String> {
        std::fs::read_to_string(out.join("recording.jsonl"))
            .unwrap()
            .lines()
            .map(|l| {
                let v: serde_json::Value = serde_json::from_str(l).unwrap();
                format!("{} {} {}", v["t"], v["choice"], v["robot"])
            })
            .collect()
    };
    assert_eq!(choices(&out_sim), choices(&out_ros));
}

/// A driver shared with the test, which reads its log after the run.
#[derive(Clone)]
struct Shared(Arc<std::sync::Mutex<Logged>>);

impl Shared {
    fn take_log(&mut self) -> Vec<(f64, [Vec<f64>; 2], Option<BaseCommand>)> {
        std::mem::take(&mut self.0.lock().unwrap().log)
    }
}

impl RobotDriver for Shared {
    fn state(&mut self) -> Result<RobotState, HalError> {
        self.0.lock().unwrap().state()
    }
    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), HalError> {
        self.0.lock().unwrap().command_joints(cmd)
    }
    fn command_base(&mut self, cmd: &BaseCommand) -> Result<(), HalError> {
        self.0.lock().unwrap().command_base(cmd)
    }
    fn enable(&mut self) -> Result<(), HalError> {
        self.0.lock().unwrap().enable()
    }
    fn disable(&mut self) -> Result<(), HalError> {
        self.0.lock().unwrap().disable()
    }
    fn emergency_stop(&mut self) -> Result<(), HalError> {
        self.0.lock().unwrap().emergency_stop()
    }
}

impl Stepped for Shared {
    fn advance(&mut self, dt: f64) -> Result<(), HalError> {
        self.0.lock().unwrap().advance(dt)
    }
}
