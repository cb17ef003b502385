//! # sag-aog: the spatiotemporal AND-OR graph
//!
//! The social affordance grammar of one interaction category (Sec. IV-V of
//! Shu et al., ICRA 2017): dictionaries of joint sub-tasks and of each
//! agent's atomic actions with their fitted motion grounding
//! ([`ActionModel`], [`SubtaskModel`]), motion and relation attributes,
//! "followed by" transitions and concurrency ([`Grammar`]), parse graphs
//! ([`ParseGraphs`], [`intervals_of`]), and the log posterior of eq. 1
//! term by term ([`Grammar::log_posterior`], [`LogPosterior`]). The
//! per-interval terms ([`Grammar::action_interval`],
//! [`Grammar::subtask_interval`]) are exposed so that a Gibbs sampler or an
//! online inference scores only the intervals that change: extending a
//! parse by a frame changes the terms of the last interval only.
//!
//! Grammars are versioned JSON files ([`Grammar::write_file`],
//! [`Grammar::read_file`]) that any program can load, and can be drawn
//! ([`Grammar::to_dot`], [`dot::render`]).
//!
//! Depends on: `sag-dist` (the potentials), `sag-skeleton` (the grounding),
//! `serde`, `serde_json`, `thiserror`. Must never depend on: kinematics,
//! control, hardware, or anything that assumes a particular robot.

pub mod dot;
pub mod features;
mod grammar;
pub mod model;

pub use features::{
    ActionFeatures, LimbFeatures, PreparedAction, PreparedLimb, PreparedSubtask, SubtaskFeatures,
    action_features, subtask_features,
};
pub use grammar::{
    AogError, Edge, Edges, FORMAT, Grammar, Interval, LogPosterior, ParseGraphs, Provenance,
    VERSION, intervals_of, labels_of,
};
pub use model::{
    ActionModel, ActionStats, FitLimits, LimbModel, Motion, Relation, RelationAttr, SubtaskModel,
    SubtaskStats, Target,
};
