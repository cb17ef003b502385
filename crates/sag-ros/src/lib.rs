//! # sag-ros: Baxter and a Kinect over ROS 1
//!
//! A [`sag_hal`] backend that speaks ROS 1, so that the inference that
//! drives the simulated Baxter drives a real one, with nothing of the
//! grammar or the inference changed:
//!
//! - [`BaxterDriver`] is a [`RobotDriver`](sag_hal::RobotDriver): joint
//!   states from `/robot/joint_states`, position commands on
//!   `/robot/limb/{left,right}/joint_command` (`baxter_core_msgs/JointCommand`,
//!   `POSITION_MODE`) streamed at 125 Hz (Baxter needs 100) by interpolating between the
//!   inference's steps ([`CommandStream`]), enable and stop through
//!   `/robot/set_super_enable` and `/robot/set_super_stop`, the mobility base
//!   as `geometry_msgs/Twist` on `/cmd_vel`.
//! - [`KinectSource`] is a [`SkeletonSource`](sag_hal::SkeletonSource): the
//!   TF frames `openni_tracker` publishes (`head_N`, `neck_N`, `torso_N`,
//!   `left_shoulder_N` ... `right_foot_N`), assembled per user, the user
//!   nearest the robot chosen, placed in the world frame of
//!   `docs/conventions.md` by the camera's mounting on the robot.
//! - The safety decorators of `sag-hal` wrap the driver exactly as they wrap
//!   the simulator.
//! - [`LockstepServer`] serves any [`Stepped`](sag_hal::Stepped) robot (a
//!   simulator) on Baxter's topics, and [`BaxterDriver`] drives it in lock
//!   step ([`RosSettings::lockstep`]): a seeded run over ROS is then the
//!   simulator's run, command for command (what the tests check).
//! - Every topic name, rate and timeout is a [`RosSettings`] field.
//!
//! The message types are generated at build time by roslibrust's codegen
//! from the `.msg` files in `msg/` (Baxter's `baxter_core_msgs`, BSD, with
//! its licence; the few standard ones used, BSD, copied from ROS), so no ROS
//! installation is needed to build; running needs a ROS master.
//! [`convert`] and [`CommandStream`] hold everything that can be tested
//! without ROS.
//!
//! Depends on: `sag-hal` (the traits it implements), `sag-kinematics`
//! (poses), `sag-skeleton` (skeletons), `sag-dist` (angles), `roslibrust`
//! (the ros1 client) and `tokio` (its runtime, owned by each connection).
//! Must never depend on: the grammar crates, the inference, the simulator
//! or the CLI: the CLI depends on this crate behind its `ros` feature.

pub mod convert;
mod driver;
mod error;
mod kinect;
mod lockstep;
mod node;
mod settings;
mod stream;

/// The ROS message types, generated from `msg/` by roslibrust's codegen.
#[allow(
    missing_docs,
    unreachable_pub,
    clippy::all,
    non_snake_case,
    non_camel_case_types,
    unused_imports
)]
pub mod msg {
    include!(concat!(env!("OUT_DIR"), "/messages.rs"));
}

pub use driver::BaxterDriver;
pub use error::RosError;
pub use kinect::{Assembler, KinectSource, openni_frame_names};
pub use lockstep::{LockstepServer, ServerStatus};
pub use settings::{BaseHandle, RosSettings, baxter_head_camera};
pub use stream::CommandStream;
