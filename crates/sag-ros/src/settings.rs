//! Topic names, rates and the camera's mounting: everything a site may
//! need to change.

use glam::{DQuat, DVec3};
use sag_kinematics::{BasePose, Baxter, Pose};

use crate::RosError;
use crate::convert::Sides;

/// The ROS side's settings (defaults: Baxter's own topics, a master on
/// this machine).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct RosSettings {
    /// The master, `http://host:port` (default: `ROS_MASTER_URI`, else
    /// `http://localhost:11311`).
    pub master_uri: String,
    /// This node's name.
    pub node_name: String,
    /// Baxter's joint states.
    pub joint_states: String,
    /// `[left, right]` joint command topics.
    pub command_topics: [String; 2],
    /// Baxter's enable topic (`std_msgs/Bool`).
    pub enable_topic: String,
    /// Baxter's stop topic (`std_msgs/Empty`).
    pub stop_topic: String,
    /// The mobility base's velocity topic (`geometry_msgs/Twist`).
    pub base_topic: String,
    /// Commands per second per arm (Baxter needs at least 100; the
    /// default, 125, leaves room for the scheduler's jitter).
    pub command_rate: f64,
    /// The longest a target is interpolated over, seconds: a target after
    /// a longer pause is reached in this time.
    pub max_span: f64,
    /// Joint states older than this make `state` fail, seconds.
    pub state_timeout: f64,
    /// How long `connect` waits for the master and the first joint state,
    /// seconds.
    pub connect_timeout: f64,
    /// A base velocity command is followed this long, seconds.
    pub command_timeout: f64,
    /// The base's goal servo: time constant (seconds), top speed (m/s) and
    /// turn rate (rad/s), as the simulator's.
    pub base_tau: f64,
    /// See `base_tau`.
    pub base_speed: f64,
    /// See `base_tau`.
    pub base_turn: f64,
    /// The TF topic `openni_tracker` publishes on.
    pub tf_topic: String,
    /// The frame its transforms are relative to (`openni_depth_frame`).
    pub camera_frame: String,
    /// The camera frame (ROS convention: x along the optical axis, y left,
    /// z up) in the robot's base frame on the floor. Default: Baxter's head
    /// camera (URDF joints `head_pan` and `head_camera`, the head turned
    /// forward), 0.93 m pedestal included.
    pub camera_mount: Pose,
    /// How the tracker's left and right are read.
    pub sides: Sides,
    /// A user not seen for this long is forgotten, seconds.
    pub user_timeout: f64,
    /// Lock step instead of streaming (for a simulator served over ROS by
    /// [`crate::LockstepServer`], never a real Baxter): no command stream;
    /// each `advance` of the driver publishes the step's last command per
    /// arm and for the base, then a `sag_msgs/Step` on `step_topic`, and
    /// waits for the robot's `sag_msgs/Stepped` on `stepped_topic`, whose
    /// state (and time) the driver then reports. Default: off.
    pub lockstep: bool,
    /// Lock step: where steps are asked for (`sag_msgs/Step`).
    pub step_topic: String,
    /// Lock step: where the robot answers (`sag_msgs/Stepped`).
    pub stepped_topic: String,
    /// Lock step: base goals (`geometry_msgs/Pose2D`, which the served
    /// robot servoes to itself); base velocities go on `base_topic`.
    pub base_goal_topic: String,
    /// Lock step: how long a step's answer may take, seconds.
    pub step_timeout: f64,
}

impl Default for RosSettings {
    fn default() -> Self {
        let master_uri = std::env::var("ROS_MASTER_URI")
            .ok()
            .filter(|u| !u.is_empty())
            .unwrap_or_else(|| "http://localhost:11311".to_owned());
        RosSettings {
            master_uri,
            node_name: "sag".into(),
            joint_states: "/robot/joint_states".into(),
            command_topics: [
                "/robot/limb/left/joint_command".into(),
                "/robot/limb/right/joint_command".into(),
            ],
            enable_topic: "/robot/set_super_enable".into(),
            stop_topic: "/robot/set_super_stop".into(),
            base_topic: "/cmd_vel".into(),
            command_rate: 125.0,
            max_span: 0.5,
            state_timeout: 0.5,
            connect_timeout: 10.0,
            command_timeout: 0.2,
            base_tau: 0.3,
            base_speed: 0.6,
            base_turn: 1.0,
            tf_topic: "/tf".into(),
            camera_frame: "openni_depth_frame".into(),
            camera_mount: baxter_head_camera(),
            sides: Sides::Auto,
            user_timeout: 1.0,
            lockstep: false,
            step_topic: "/sag/step".into(),
            stepped_topic: "/sag/stepped".into(),
            base_goal_topic: "/sag/base_goal".into(),
            step_timeout: 5.0,
        }
    }
}

/// Baxter's head camera as a ROS-convention frame in the base frame on the
/// floor: the head at (0.06, 0, 0.686) above the torso, the camera at
/// (0.12839, 0, 0.06368) from it, its optical axis pitched down by
/// 1.75057 - pi/2 rad (URDF `head_camera`'s roll, seen from the optical
/// frame); the torso on the 0.93 m pedestal.
pub fn baxter_head_camera() -> Pose {
    Pose {
        rotation: DQuat::from_rotation_y(1.75057 - std::f64::consts::FRAC_PI_2),
        translation: DVec3::new(0.06 + 0.12839, 0.0, Baxter::BASE_HEIGHT + 0.686 + 0.06368),
    }
}

impl RosSettings {
    /// The shortest interpolation time: one command period.
    pub fn min_span(&self) -> f64 {
        1.0 / self.command_rate
    }

    /// Refuses settings that cannot work.
    pub fn validate(&self) -> Result<(), RosError> {
        let positive = |name: &'static str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(RosError::Setting {
                    name,
                    message: format!("must be positive and finite, got {x}"),
                })
            }
        };
        positive("command_rate", self.command_rate)?;
        positive("max_span", self.max_span)?;
        positive("state_timeout", self.state_timeout)?;
        positive("connect_timeout", self.connect_timeout)?;
        positive("command_timeout", self.command_timeout)?;
        positive("base_tau", self.base_tau)?;
        positive("base_speed", self.base_speed)?;
        positive("base_turn", self.base_turn)?;
        positive("user_timeout", self.user_timeout)?;
        positive("step_timeout", self.step_timeout)?;
        if self.command_rate < 100.0 {
            return Err(RosError::Setting {
                name: "command_rate",
                message: format!(
                    "Baxter holds when commands come slower than 100 Hz; got {}",
                    self.command_rate
                ),
            });
        }
        if !self.master_uri.starts_with("http://") {
            return Err(RosError::Setting {
                name: "master_uri",
                message: format!("expected http://host:port, got {:?}", self.master_uri),
            });
        }
        Ok(())
    }
}

/// Where the robot's base is in the world, as some driver knows it: the
/// skeleton source places the camera with it.
#[derive(Clone)]
pub struct BaseHandle(std::sync::Arc<dyn Fn() -> BasePose + Send + Sync>);

impl BaseHandle {
    /// A handle that asks `f`.
    pub fn new(f: impl Fn() -> BasePose + Send + Sync + 'static) -> Self {
        BaseHandle(std::sync::Arc::new(f))
    }

    /// A base that stays at `pose`.
    pub fn fixed(pose: BasePose) -> Self {
        BaseHandle::new(move || pose)
    }

    /// The base now.
    pub fn get(&self) -> BasePose {
        (self.0)()
    }
}

impl std::fmt::Debug for BaseHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("BaseHandle").field(&self.get()).finish()
    }
}
