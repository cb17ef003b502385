//! # sag-infer: real-time motion inference (Alg. 1), in progress
//!
//! Alg. 1 of the paper turns a learned grammar and a live human into robot
//! motion: each step it recognises the human's atomic action, enumerates the
//! (joint sub-task, robot action) pairs compatible with it, samples a robot
//! status for each, solves eq. 13 per arm and executes the pair with the
//! highest posterior. This crate builds it piece by piece; so far:
//!
//! - [`status`]: the robot status sampler of Sec. VII-B: for a joint
//!   sub-task `j` and a robot atomic action `s2`, the robot's base position
//!   and facing from `j`'s relation terms (likelihoods at least 0.05 and
//!   0.3, the previous base kept while it still meets them), and per arm the
//!   desired joint angles and hand position from `s2`'s motion terms (wrists
//!   0), the hand target of an approaching or holding attribute, and the
//!   control mode those attributes give.
//! - [`candidates`]: the pairs `(j, s2)` compatible with agent 1's atomic
//!   action under the pruned edges, given what the previous step executed.
//!
//! Depends on: `sag-aog` (the grammar), `sag-dist` (its potentials),
//! `sag-control` (control modes), `sag-kinematics` (base poses),
//! `sag-skeleton` (base frames), `rand`, `glam`.
//! Must never depend on: `sag-sim`, a ROS crate or any concrete backend; it
//! will talk to robots only through `sag-hal`.

pub mod candidates;
pub mod status;

pub use candidates::{Previous, compatible};
pub use status::{Agent1, ArmTarget, RobotStatus, StatusConfig, sample_status};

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
}
