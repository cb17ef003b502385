//! # sag-skeleton: two people over time, and what the grammar sees of them
//!
//! Skeleton types over the 25-joint Kinect v2 vocabulary ([`Joint`],
//! [`Skeleton`], [`Sequence`] of two agents with timestamps, an optional
//! object track and optional ground-truth labels); our canonical text format
//! ([`format`](mod@format), specified in `docs/formats.md`); readers for the SBU Kinect
//! Interaction and NTU RGB+D datasets ([`datasets`]); gap filling and
//! smoothing ([`clean`]); the one vocabulary of interaction names
//! ([`vocabulary`]); and the motion grounding of Sec. IV
//! ([`grounding`]): Baxter-mapped arm angles, hands, facing, base positions
//! and hand distances. The world convention (right-handed, z up, metres) is
//! in `docs/conventions.md`.
//!
//! Depends on: `glam` (f64 vectors), `sag-dist` (angle wrapping), `serde`,
//! `thiserror`. Must never depend on: robot models, kinematics, solvers,
//! hardware or the grammar crates. The Baxter mapping of arm angles is a
//! convention of the grounding (all-zero angles mean Baxter's zero pose), not
//! a dependency on a robot model.

pub mod clean;
pub mod datasets;
mod error;
pub mod format;
pub mod grounding;
mod joint;
mod sequence;
pub mod vocabulary;

pub use error::SkeletonError;
pub use joint::{JOINT_COUNT, Joint, Tracking};
pub use sequence::{Agent, JointState, Labels, Meta, Sequence, Skeleton};

/// Reads a sequence file of any known format, chosen by name: `*.sagseq`
/// (ours), `skeleton_pos.txt` (SBU), `*.skeleton` (NTU RGB+D).
///
/// ```
/// let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
///     .join("../../fixtures/sbu/s01s02/05/001/skeleton_pos.txt");
/// let seq = sag_skeleton::read_any(&file)?;
/// assert_eq!(seq.meta.category, "shake-hands");
/// assert_eq!(seq.fps, 15.0);
/// let g = sag_skeleton::grounding::ground(&seq, &Default::default())?;
/// assert_eq!(g.len(), seq.len());
/// # Ok::<(), sag_skeleton::SkeletonError>(())
/// ```
pub fn read_any(path: &std::path::Path) -> Result<Sequence, SkeletonError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    if name == "skeleton_pos.txt" {
        datasets::sbu::read_file(path)
    } else if name.ends_with(".skeleton") {
        datasets::ntu::read_file(path)
    } else {
        format::read_file(path)
    }
}
