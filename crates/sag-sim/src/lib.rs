//! # sag-sim: a kinematic Baxter on a mobility base
//!
//! The first backend of [`sag_hal`]: [`SimBaxter`] implements
//! [`RobotDriver`](sag_hal::RobotDriver) with a joint position servo at a
//! fixed internal rate (200 Hz by default) that respects every joint's URDF
//! velocity and position limits, a base with linear and angular speed
//! limits at Baxter's pedestal height, and Baxter's own command timeout
//! (0.2 s: joints hold and the base stops when commands stop). It is
//! deterministic: time moves only through [`SimBaxter::advance`], on a shared
//! [`SimClock`](sag_hal::SimClock).
//!
//! Around it:
//! - [`world`]: the human in the world frame of `docs/conventions.md`, as
//!   capsules, and the Hand Over cup, which stays in the human's hand until a
//!   robot hand has been within 10 cm of its centre for 0.4 s (the paper's
//!   rule) and then moves with that hand.
//! - [`record`]: one JSON object per step (`recording.jsonl`, documented in
//!   `docs/formats.md`), written and read back.
//! - [`render`]: a still (SVG, side and top views) and an animation (GIF,
//!   rasterised with tiny-skia and encoded with gif) of a run.
//! - [`faults`]: a [`SkeletonSource`](sag_hal::SkeletonSource) decorator that
//!   stalls, drops, delays or corrupts frames.
//! - [`replay`]: `sag replay`'s chain: agent 2's grounded arm angles and base
//!   pose drive the simulated robot through the eq. 13 controller
//!   (motion-mimicking mode) behind the safety decorators.
//! - [`scripted_person`]: a synthetic person of `sag-synth` as a source.
//!
//! Depends on: `sag-hal` (the traits it implements), `sag-kinematics`,
//! `sag-skeleton`, `sag-dist` (angles), `sag-control` (the controller [`replay`] drives),
//! `sag-synth` (scripted people), `tiny-skia`, `gif`, `serde`.
//! Must never depend on: the grammar crates (`sag-aog`, `sag-learn`) or a
//! middleware.

mod error;
pub mod faults;
pub mod record;
pub mod render;
pub mod replay;
mod robot;
pub mod world;

pub use error::SimError;
pub use replay::{Agent2Policy, ArmPlan, Policy, TrackPlan, track};
pub use robot::{NEUTRAL, SimBaxter, SimConfig};

use sag_hal::{Pace, SequenceSource};
use sag_synth::{Category, SynthConfig};

/// A scripted synthetic person (agent 1 of a `sag-synth` recording), as a
/// real-time source starting at `start`.
pub fn scripted_person(
    category: Category,
    scenario: u8,
    index: usize,
    seed: u64,
    start: f64,
) -> Result<SequenceSource, SimError> {
    let seq = sag_synth::generate(category, scenario, index, seed, &SynthConfig::default())
        .map_err(|e| SimError::Input(e.to_string()))?;
    Ok(SequenceSource::new(seq, Pace::RealTime, start))
}
