//! # sag: social affordance grammar for human-robot interaction
//!
//! The facade of the workspace (in the manner of ripgrep's `grep` crate):
//! each `sag-*` crate as a module, a [`prelude`] of the types a program
//! needs together, and one [`Error`] that every crate's error converts
//! into, so that `?` works across them. Depending on `sag` alone is enough
//! to learn a grammar from recordings and drive an arm with the controller
//! of eq. 13; the crates can still be used one by one.
//!
//! | module | crate | what |
//! |---|---|---|
//! | [`dist`] | `sag-dist` | the potentials of Sec. V, fits, samplers |
//! | [`segment`] | `sag-segment` | turning points and interval proposals |
//! | [`skeleton`] | `sag-skeleton` | skeletons, datasets, motion grounding |
//! | [`synth`] | `sag-synth` | the synthetic corpus of Table I |
//! | [`aog`] | `sag-aog` | the ST-AOG, parse graphs, the posterior |
//! | [`learn`] | `sag-learn` | Gibbs learning of the grammar |
//! | [`kinematics`] | `sag-kinematics` | URDF arms, FK, Jacobians, collision models |
//! | [`control`] | `sag-control` | the collision-aware arm controller |
//! | [`infer`] | `sag-infer` | real-time inference (Alg. 1): recognition, status sampling, the posterior, the loop |
//! | [`hal`] | `sag-hal` | skeleton source, robot driver and clock traits, safety decorators |
//! | [`sim`] | `sag-sim` | the kinematic Baxter simulator, recorder, pictures, `replay` |
//! | [`run`] | `sag-run` | Alg. 1 in the simulator against a recorded human, measured |
//!
//! ## Learn a grammar from recordings and read it back
//!
//! ```
//! use sag::prelude::*;
//!
//! # fn main() -> Result<(), sag::Error> {
//! // Real two-person Kinect recordings (the SBU subset shipped in fixtures/).
//! let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/sbu");
//! let handshakes: Vec<Sequence> = sag::skeleton::datasets::sbu::read(&root)?
//!     .into_iter()
//!     .filter(|s| s.meta.category == "shake-hands")
//!     .collect();
//! let mut cfg = LearnConfig::default();
//! cfg.restarts = 2;
//! let learned = learn("shake-hands", &handshakes, &cfg, &Silent)?;
//! let path = std::env::temp_dir().join(format!("sag-doc-{}.json", std::process::id()));
//! learned.grammar.write_file(&path)?;
//! let grammar = Grammar::read_file(&path)?;
//! assert_eq!(grammar.category, "shake-hands");
//! assert_eq!(grammar.subtask_count(), cfg.joint_subtasks);
//! # std::fs::remove_file(&path).ok();
//! # Ok(())
//! # }
//! ```
//!
//! ## Forward kinematics, a Jacobian, and one controller step
//!
//! ```
//! use sag::prelude::*;
//!
//! # fn main() -> Result<(), sag::Error> {
//! let baxter = Baxter::load()?;
//! let q = [0.2, -0.5, 0.1, 1.2, 0.0, 0.9, 0.0];
//! let mut jacobian = Vec::new();
//! let hand = baxter.right.tip_and_jacobian(&q, &mut jacobian)?;
//! assert_eq!(jacobian.len(), 7);
//! // Move the hand 5 cm forward, with the body and the other arm as obstacles.
//! let rest = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];
//! let scene = Scene::for_arm(
//!     &baxter.capsules(&rest, &q)?,
//!     &baxter.right_capsules,
//!     &DisabledPairs::baxter()?,
//!     Vec::new(),
//! );
//! let request = Request {
//!     chain: &baxter.right,
//!     arm: &baxter.right_capsules,
//!     previous: &q,
//!     desired: &desired_from_arm_angles([0.2, -0.5, 0.1, 1.2]),
//!     measured: None,
//!     other: None,
//!     hand_target: Some(hand + DVec3::new(0.05, 0.0, 0.0)),
//!     weights: Mode::HandMoving.weights(),
//!     dt: 0.05,
//! };
//! let command = ClarabelSqp::default().solve(&request, &scene);
//! let moved = baxter.right.tip_position(&command.q)?;
//! assert!((moved - (hand + DVec3::new(0.05, 0.0, 0.0))).length() < 0.05);
//! assert!(command.clearance >= Settings::default().d_safe);
//! # Ok(())
//! # }
//! ```
//!
//! ## A robot behind safety decorators
//!
//! ```
//! use std::sync::Arc;
//! use sag::prelude::*;
//!
//! # fn main() -> Result<(), sag::Error> {
//! let baxter = Baxter::load()?;
//! let clock = Arc::new(SimClock::starting_at(0.0));
//! let sim = SimBaxter::new(&baxter, BasePose::default(), clock.clone(), SimConfig::default());
//! let limits = LimitTable::from_chains(&[&baxter.left, &baxter.right]);
//! let heartbeat = Heartbeat::new();
//! let mut robot = Watchdog::new(
//!     JointVelocityLimiter::new(JointPositionLimiter::new(sim, limits.clone()), limits, 0.05),
//!     clock.clone(),
//!     heartbeat.clone(),
//!     0.2,
//!     0.05,
//! );
//! heartbeat.beat(0.0);
//! // Far beyond s0's range and speed: the limiters cut it to one safe step.
//! let target = [3.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];
//! robot.command_joints(&JointCommand::new(ArmSide::Right, baxter.right.joint_names(), &target))?;
//! robot.tick(0.0)?;
//! let mut changed = Vec::new();
//! robot.drain_interventions(&mut changed);
//! assert!(changed.iter().any(|i| i.by == "velocity_limit" && i.what == "right_s0"));
//! # Ok(())
//! # }
//! ```
//!
//! Depends on: every library crate of the workspace. Must never be depended
//! on by them: it is the top of the stack, for users.

pub use glam;
pub use sag_aog as aog;
pub use sag_control as control;
pub use sag_dist as dist;
pub use sag_hal as hal;
pub use sag_infer as infer;
pub use sag_kinematics as kinematics;
pub use sag_learn as learn;
pub use sag_run as run;
pub use sag_segment as segment;
pub use sag_sim as sim;
pub use sag_skeleton as skeleton;
pub use sag_synth as synth;

/// Any error of the workspace's crates.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// From `sag-dist`.
    #[error(transparent)]
    Dist(#[from] sag_dist::DistError),
    /// From `sag-segment`.
    #[error(transparent)]
    Segment(#[from] sag_segment::SegmentError),
    /// From `sag-skeleton`.
    #[error(transparent)]
    Skeleton(#[from] sag_skeleton::SkeletonError),
    /// From `sag-synth`.
    #[error(transparent)]
    Synth(#[from] sag_synth::SynthError),
    /// From `sag-aog`.
    #[error(transparent)]
    Aog(#[from] sag_aog::AogError),
    /// From `sag-learn`.
    #[error(transparent)]
    Learn(#[from] sag_learn::LearnError),
    /// From `sag-kinematics`.
    #[error(transparent)]
    Kinematics(#[from] sag_kinematics::KinematicsError),
    /// From `sag-control`.
    #[error(transparent)]
    Control(#[from] sag_control::ControlError),
    /// From `sag-hal`.
    #[error(transparent)]
    Hal(#[from] sag_hal::HalError),
    /// From `sag-infer`.
    #[error(transparent)]
    Infer(#[from] sag_infer::InferError),
    /// From `sag-sim`.
    #[error(transparent)]
    Sim(#[from] sag_sim::SimError),
    /// From `sag-run`.
    #[error(transparent)]
    Run(#[from] sag_run::RunError),
}

/// The types a program needs together: read recordings, learn and read a
/// grammar, load a robot, and control an arm.
pub mod prelude {
    pub use glam::{DQuat, DVec3};
    pub use sag_aog::{Grammar, Motion, ParseGraphs, Relation, RelationAttr, Target};
    pub use sag_control::{
        ArmSolver, ClarabelSqp, Command, ControlError, Mode, Request, Scene, Settings, Status,
        Weights, desired_from_arm_angles,
    };
    pub use sag_hal::{
        ArmSide, BaseCommand, BaseVelocity, Clock, CollisionGuard, Heartbeat, JointCommand,
        JointPositionLimiter, JointVelocityLimiter, LimitTable, RobotDriver, RobotGeometry,
        RobotState, SharedHuman, SimClock, SkeletonSource, Watchdog,
    };
    pub use sag_kinematics::geometry::{Capsule, DisabledPairs, HumanPoints};
    pub use sag_kinematics::{ArmCapsules, BasePose, Baxter, Chain, CollisionModel, Robot};
    pub use sag_learn::{ActionSizes, LearnConfig, Learned, Observer, Silent, learn, learn_many};
    pub use sag_segment::SegmentConfig;
    pub use sag_sim::{SimBaxter, SimConfig};
    pub use sag_skeleton::clean::{CleanConfig, clean};
    pub use sag_skeleton::grounding::{Grounding, GroundingConfig, ground};
    pub use sag_skeleton::{Agent, Joint, Sequence, Skeleton, read_any};
    pub use sag_synth::{Category, SynthConfig};

    pub use crate::Error;
}
