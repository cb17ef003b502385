//! Conversions between ROS messages and sag's types. No I/O: everything
//! here is tested without ROS.

use std::collections::HashMap;

use glam::{DQuat, DVec3};
use sag_hal::{ArmState, BaseVelocity};
use sag_kinematics::{BasePose, Pose};
use sag_skeleton::{Joint, JointState, Skeleton, Tracking};

use crate::RosError;
use crate::msg::{baxter_core_msgs, geometry_msgs, sensor_msgs};

/// `baxter_core_msgs/JointCommand`'s `POSITION_MODE`.
pub const POSITION_MODE: i32 = 1;

/// A position command for the named joints of one arm.
pub fn joint_command(names: &[String], positions: &[f64]) -> baxter_core_msgs::JointCommand {
    baxter_core_msgs::JointCommand {
        mode: POSITION_MODE,
        command: positions.to_vec(),
        names: names.to_vec(),
    }
}

/// One arm's joints, in the order of `names`, from a `sensor_msgs/JointState`
/// (which lists every joint of the robot in any order). Velocities default
/// to 0 when the message has none. An error names the first joint missing
/// and the topic.
pub fn arm_state(
    msg: &sensor_msgs::JointState,
    names: &[String],
    topic: &str,
) -> Result<ArmState, RosError> {
    let index: HashMap<&str, usize> = msg
        .name
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    let mut position = Vec::with_capacity(names.len());
    let mut velocity = Vec::with_capacity(names.len());
    for n in names {
        let i = *index.get(n.as_str()).ok_or_else(|| RosError::Message {
            topic: topic.to_owned(),
            message: format!("joint {n} is not in the message"),
        })?;
        let p = *msg.position.get(i).ok_or_else(|| RosError::Message {
            topic: topic.to_owned(),
            message: format!("joint {n} has no position"),
        })?;
        if !p.is_finite() {
            return Err(RosError::Message {
                topic: topic.to_owned(),
                message: format!("joint {n}: non-finite position {p}"),
            });
        }
        position.push(p);
        velocity.push(
            msg.velocity
                .get(i)
                .copied()
                .filter(|v| v.is_finite())
                .unwrap_or(0.0),
        );
    }
    Ok(ArmState {
        names: names.to_vec(),
        position,
        velocity,
    })
}

/// Both arms from one `sensor_msgs/JointState`.
pub fn arm_states(
    msg: &sensor_msgs::JointState,
    names: [&[String]; 2],
    topic: &str,
) -> Result<[ArmState; 2], RosError> {
    Ok([
        arm_state(msg, names[0], topic)?,
        arm_state(msg, names[1], topic)?,
    ])
}

/// A base velocity (the base's own frame) as a `geometry_msgs/Twist`.
pub fn twist(v: BaseVelocity) -> geometry_msgs::Twist {
    geometry_msgs::Twist {
        linear: geometry_msgs::Vector3 {
            x: v.vx,
            y: v.vy,
            z: 0.0,
        },
        angular: geometry_msgs::Vector3 {
            x: 0.0,
            y: 0.0,
            z: v.wz,
        },
    }
}

/// The base pose after moving at `v` (its own frame) for `dt` seconds:
/// dead reckoning of the commanded velocity, exact for a constant twist.
pub fn integrate_base(pose: BasePose, v: BaseVelocity, dt: f64) -> BasePose {
    if !(dt > 0.0) || !v.is_finite() {
        return pose;
    }
    let dyaw = v.wz * dt;
    // Displacement in the frame at the start, along the arc.
    let (dx, dy) = if dyaw.abs() < 1e-9 {
        (v.vx * dt, v.vy * dt)
    } else {
        let (s, c) = dyaw.sin_cos();
        let a = s / v.wz;
        let b = (1.0 - c) / v.wz;
        (v.vx * a - v.vy * b, v.vx * b + v.vy * a)
    };
    let (s, c) = pose.yaw.sin_cos();
    BasePose {
        x: pose.x + c * dx - s * dy,
        y: pose.y + s * dx + c * dy,
        yaw: sag_dist::wrap_angle(pose.yaw + dyaw),
    }
}

/// A `geometry_msgs/Twist` as a base velocity (its planar part).
pub fn velocity_of(t: &geometry_msgs::Twist) -> BaseVelocity {
    BaseVelocity {
        vx: t.linear.x,
        vy: t.linear.y,
        wz: t.angular.z,
    }
}

/// A planar pose as a `geometry_msgs/Pose2D` (`theta` the yaw).
pub fn pose2d(p: BasePose) -> geometry_msgs::Pose2D {
    geometry_msgs::Pose2D {
        x: p.x,
        y: p.y,
        theta: p.yaw,
    }
}

/// A `geometry_msgs/Pose2D` as a planar pose.
pub fn base_pose_of(p: &geometry_msgs::Pose2D) -> BasePose {
    BasePose {
        x: p.x,
        y: p.y,
        yaw: p.theta,
    }
}

/// Both arms as one `sensor_msgs/JointState` (what a robot publishes on
/// `/robot/joint_states`): names, positions and velocities, left then
/// right.
pub fn joint_state_msg(arms: &[ArmState; 2]) -> sensor_msgs::JointState {
    let mut m = sensor_msgs::JointState::default();
    for a in arms {
        m.name.extend(a.names.iter().cloned());
        m.position.extend(a.position.iter().copied());
        m.velocity
            .extend((0..a.names.len()).map(|i| a.velocity.get(i).copied().unwrap_or(0.0)));
    }
    m
}

/// A `baxter_core_msgs/JointCommand` received for `arm` as a sag-hal
/// command. Only `POSITION_MODE` is understood; the names and the values
/// must pair up.
pub fn command_of(
    msg: &baxter_core_msgs::JointCommand,
    arm: sag_hal::ArmSide,
    topic: &str,
) -> Result<sag_hal::JointCommand, RosError> {
    let bad = |message: String| RosError::Message {
        topic: topic.to_owned(),
        message,
    };
    if msg.mode != POSITION_MODE {
        return Err(bad(format!(
            "mode {} (only POSITION_MODE, {POSITION_MODE}, is understood)",
            msg.mode
        )));
    }
    if msg.names.len() != msg.command.len() {
        return Err(bad(format!(
            "{} names but {} values",
            msg.names.len(),
            msg.command.len()
        )));
    }
    Ok(sag_hal::JointCommand {
        arm,
        names: msg.names.clone(),
        positions: msg.command.clone(),
    })
}

/// The frames `openni_tracker` publishes for each user `N` (`head_N`,
/// `neck_N`, ...), and the joints of sag's vocabulary they are. NITE's
/// `hand` is at the wrist end of the forearm and its `foot` at the ankle;
/// `torso` is the middle of the spine.
pub const OPENNI_FRAMES: [(&str, Joint); 15] = [
    ("head", Joint::Head),
    ("neck", Joint::SpineShoulder),
    ("torso", Joint::SpineMid),
    ("left_shoulder", Joint::ShoulderLeft),
    ("left_elbow", Joint::ElbowLeft),
    ("left_hand", Joint::HandLeft),
    ("right_shoulder", Joint::ShoulderRight),
    ("right_elbow", Joint::ElbowRight),
    ("right_hand", Joint::HandRight),
    ("left_hip", Joint::HipLeft),
    ("left_knee", Joint::KneeLeft),
    ("left_foot", Joint::FootLeft),
    ("right_hip", Joint::HipRight),
    ("right_knee", Joint::KneeRight),
    ("right_foot", Joint::FootRight),
];

/// `head_3` -> `("head", 3)`, for the frames of [`OPENNI_FRAMES`].
pub fn parse_openni_frame(child: &str) -> Option<(usize, u32)> {
    let child = child.trim_start_matches('/');
    let (name, user) = child.rsplit_once('_')?;
    let user: u32 = user.parse().ok()?;
    let k = OPENNI_FRAMES.iter().position(|(n, _)| *n == name)?;
    Some((k, user))
}

/// How the tracker's left and right relate to the person's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Sides {
    /// Decided on the first complete skeleton of a user, who is assumed to
    /// face the camera (NITE tracks only people who do): their own left
    /// shoulder is then on the camera's right. A tracker that names the
    /// sides as the camera sees them (a mirrored view) is swapped.
    #[default]
    Auto,
    /// The tracker's `left_*` frames are the person's left.
    AsNamed,
    /// The tracker's `left_*` frames are the person's right.
    Swapped,
}

/// The 15 joint positions of one user, in the camera frame (ROS
/// convention: x forward, y left, z up), as [`OPENNI_FRAMES`] orders them.
pub type OpenniFrames = [DVec3; 15];

/// Whether the tracker's sides must be swapped for a person facing the
/// camera: their own left shoulder appears on the camera's right (smaller y).
pub fn sides_swapped(frames: &OpenniFrames) -> bool {
    let left = frames[3];
    let right = frames[6];
    left.y > right.y
}

/// One user's frames as a skeleton in the world: `camera` is the camera's
/// pose in the world (the robot's base pose, its height and the camera's
/// mounting). Joints NITE does not give (hand tips, thumbs, wrists,
/// ankles, the spine base) are filled from their neighbours where the
/// grounding needs them (the spine base between the hips, wrists at the
/// hands, ankles at the feet) and left missing otherwise.
pub fn skeleton_from_openni(frames: &OpenniFrames, camera: &Pose, swap: bool) -> Skeleton {
    let mut sk = Skeleton::default();
    let put = |sk: &mut Skeleton, j: Joint, p: DVec3| {
        sk.joints[j.index()] = JointState {
            position: p,
            tracking: Tracking::Tracked,
        };
    };
    for (k, (_, joint)) in OPENNI_FRAMES.iter().enumerate() {
        let joint = if swap { joint.mirror() } else { *joint };
        put(&mut sk, joint, camera.apply(frames[k]));
    }
    let at = |sk: &Skeleton, j: Joint| sk.joints[j.index()].position;
    let base = 0.5 * (at(&sk, Joint::HipLeft) + at(&sk, Joint::HipRight));
    let inferred = |sk: &mut Skeleton, j: Joint, p: DVec3| {
        sk.joints[j.index()] = JointState {
            position: p,
            tracking: Tracking::Inferred,
        };
    };
    inferred(&mut sk, Joint::SpineBase, base);
    let neck = at(&sk, Joint::SpineShoulder);
    let head = at(&sk, Joint::Head);
    inferred(&mut sk, Joint::Neck, neck + 0.3 * (head - neck));
    for (hand, wrist) in [
        (Joint::HandLeft, Joint::WristLeft),
        (Joint::HandRight, Joint::WristRight),
    ] {
        let p = at(&sk, hand);
        inferred(&mut sk, wrist, p);
    }
    for (foot, ankle) in [
        (Joint::FootLeft, Joint::AnkleLeft),
        (Joint::FootRight, Joint::AnkleRight),
    ] {
        let p = at(&sk, foot);
        inferred(&mut sk, ankle, p);
    }
    sk
}

/// A `geometry_msgs/Transform` as a pose.
pub fn pose_of(t: &geometry_msgs::Transform) -> Option<Pose> {
    let p = DVec3::new(t.translation.x, t.translation.y, t.translation.z);
    let q = DQuat::from_xyzw(t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w);
    if !p.is_finite() || !q.is_finite() || q.length() < 1e-9 {
        return None;
    }
    Some(Pose {
        rotation: q.normalize(),
        translation: p,
    })
}
