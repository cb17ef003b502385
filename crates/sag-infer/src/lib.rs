//! # sag-infer: real-time motion inference (Alg. 1)
//!
//! Alg. 1 of the paper turns a learned grammar and a live human into robot
//! motion: each step it recognises the human's atomic action, enumerates the
//! (joint sub-task, robot action) pairs compatible with it, samples a robot
//! status for each, scores the posterior of the parse graph, and executes
//! the best pair through eq. 13 per arm.
//!
//! - [`recognize`]: agent 1's atomic action frame by frame, a semi-Markov
//!   Viterbi over the grammar's actions with a bounded look-back, so each
//!   frame costs the same however long the interaction.
//! - [`interaction`]: which interaction the human is starting: an online
//!   posterior over several grammars (and a background grammar for "none
//!   of these"), each scoring agent 1's frames by the forward algorithm,
//!   and a descriptor's log-probabilities as a fourth track.
//! - [`descriptor`]: the descriptor: a multinomial logistic regression over
//!   running summaries of features the grammars do not have (legs, head,
//!   the motion between an interval's ends), trained to tell the
//!   interactions apart.
//! - [`chooser`]: Alg. 1 without a given interaction: a neutral pose until
//!   the recogniser is sure, then the chosen grammar's loop.
//! - [`status`]: the robot status sampler of Sec. VII-B: base position and
//!   facing from the sub-task's relation terms (likelihoods at least 0.05
//!   and 0.3, the previous base kept while it still meets them), desired
//!   arm angles and hand positions from the robot action's motion terms
//!   (wrists 0), the hand target of an approaching or holding attribute,
//!   and the control mode those attributes give.
//! - [`candidates`]: the pairs `(j, s2)` compatible with agent 1's action
//!   under the pruned edges, given what the previous step executed.
//! - [`parse`]: the robot's side of the parse graph and the posterior terms
//!   of extending it by one step; the robot grounded as agent 2.
//! - [`step`]: [`Inference`], the initialisation `PG(T0)` and one step, with
//!   the report of what it chose and why ([`Choice`]).
//! - [`runner`]: [`Runner`], the loop over a [`sag_hal::SkeletonSource`] and
//!   a [`sag_hal::RobotDriver`] (give it a [`sag_hal::SafetyStack`]):
//!   decisions at the paper's 5 Hz, eq. 13 at the control rate, holds with
//!   their reasons.
//!
//! Sampling is seeded: every sampler takes `&mut R` with `R: rand::Rng +
//! ?Sized`, and a seeded run is reproducible bit for bit.
//!
//! Depends on: `sag-aog` (the grammar), `sag-dist` (its potentials),
//! `sag-skeleton` (grounding), `sag-control` (eq. 13), `sag-kinematics`
//! (base poses), `sag-hal` (the robot and the human), `rand`, `glam`,
//! `libm`, `serde`.
//! Must never depend on: `sag-sim`, a ROS crate or any concrete backend
//! (it talks to robots only through `sag-hal`), or `sag-learn`.

pub mod candidates;
pub mod chooser;
pub mod descriptor;
pub mod interaction;
pub mod parse;
pub mod recognize;
pub mod runner;
pub mod status;
pub mod step;

pub use candidates::{Previous, compatible};
pub use chooser::{Chooser, ChooserConfig, ChooserTick};
pub use descriptor::{Descriptor, DescriptorTracker};
pub use interaction::{
    Belief, Calibration, InteractionConfig, InteractionRecognizer, NONE, TRACKS, biased_prior,
    combine, descriptor_none, fit_calibration, fit_temperature, fit_track_weights, held_out_loss,
    posterior, prior, scoring_limits, without_option,
};
pub use parse::{RobotMotionScore, RobotParse, Terms, motion_offsets, robot_frame};
pub use recognize::{ActionRecognizer, Combine, Recognition, RecognizerConfig, in_graph};
pub use runner::{Runner, RunnerConfig, Tick, run};
pub use status::{
    Agent1, ArmTarget, RobotStatus, StatusConfig, draw_finals_from, sample_status,
    sample_status_from,
};
pub use step::{
    Candidate, Choice, Inference, InferenceConfig, Observation, Outcome, Plan, RobotNow, mode_name,
};

/// What can go wrong inferring.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InferError {
    /// A label the grammar does not have.
    #[error("the grammar of {category} has no {what} {index} (it has {count})")]
    NoSuchLabel {
        /// The grammar's category.
        category: String,
        /// `joint sub-task` or `atomic action of agent 2`.
        what: &'static str,
        /// The label asked for.
        index: usize,
        /// How many there are.
        count: usize,
    },
    /// An input is NaN or infinite.
    #[error("non-finite {0}")]
    NonFinite(&'static str),
    /// A relation attribute names the object, and none is seen.
    #[error("joint sub-task {0} relates a hand to the object, and no object is seen")]
    NoObject(usize),
    /// The grammar does not hold together.
    #[error("{0}")]
    Grammar(String),
    /// A setting out of range.
    #[error("bad setting: {0}")]
    Setting(&'static str),
    /// The interaction recogniser's grammars, settings or a frame given it
    /// cannot be used.
    #[error("interaction recognition: {0}")]
    Interaction(String),
    /// The robot's state does not fit its geometry.
    #[error("robot: {0}")]
    Robot(String),
    /// The skeleton source or the robot driver failed.
    #[error(transparent)]
    Hal(#[from] sag_hal::HalError),
}
