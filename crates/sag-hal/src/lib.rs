//! # sag-hal: the hardware abstraction of sag
//!
//! Three traits stand between the grammar's inference and the world, so that
//! a user swaps the Baxter driver, the simulator or the skeleton source
//! without touching anything else:
//!
//! - [`SkeletonSource`]: frames of the human (a timestamp, agent 1's
//!   [`Skeleton`](sag_skeleton::Skeleton), the object if one is tracked), polled
//!   without blocking or awaited until a deadline. [`SequenceSource`] replays
//!   a recorded [`Sequence`](sag_skeleton::Sequence) at its own timestamps,
//!   in real time or as fast as the consumer asks.
//! - [`RobotDriver`]: the robot's state (joint positions and velocities per
//!   arm, the base pose, a timestamp) and its commands (joint position
//!   targets for named joints of one arm; a base velocity or a base pose
//!   goal), enable, disable and emergency stop. Every method returns a
//!   [`Result`] with a [`HalError`].
//! - [`Clock`]: [`WallClock`] and the simulated [`SimClock`].
//!
//! Safety is a stack of decorators that implement [`RobotDriver`] around
//! another one (the pattern of openrr's `arci`), so they stack in any order:
//! [`JointPositionLimiter`], [`JointVelocityLimiter`], [`CollisionGuard`]
//! and [`Watchdog`]. Each logs what it changed as [`Intervention`]s, which
//! [`RobotDriver::drain_interventions`] collects through the whole stack.
//! [`SafetyStack`] is the four in the recommended order, in one call.
//! [`human_points`] turns a skeleton into the points of the human's
//! capsules, which the guard and the controller keep clear of.
//! [`DummySource`] and [`DummyDriver`] are the smallest implementations,
//! for tests and examples.
//!
//! Depends on: `sag-skeleton` (skeleton types), `sag-dist` (angle
//! arithmetic), `sag-kinematics` (joint
//! limits, base poses, capsules), `glam`, `serde`, `thiserror`.
//! Must never depend on: a solver, the grammar crates, a simulator or a
//! middleware; backends (`sag-sim`, the ROS driver) depend on this crate,
//! never the reverse.

mod clock;
mod driver;
mod error;
mod human;
pub mod safety;
mod source;

pub use clock::{Clock, SimClock, WallClock};
pub use driver::{
    ArmSide, ArmState, BaseCommand, BaseVelocity, DummyDriver, Intervention, JointCommand,
    RobotDriver, RobotState, Stepped,
};
pub use error::HalError;
pub use human::{human_points, human_points_or, is_valid};
pub use safety::{
    CollisionGuard, Heartbeat, JointPositionLimiter, JointVelocityLimiter, LimitTable,
    RobotGeometry, SafetySettings, SafetyStack, SharedHuman, Watchdog,
};
pub use source::{DummySource, HumanFrame, Pace, SequenceSource, SkeletonSource};
