//! The robot: [`RobotDriver`], its state and command types, and
//! [`DummyDriver`].

use sag_kinematics::BasePose;
use serde::{Deserialize, Serialize};

use crate::HalError;

/// One of the two arms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArmSide {
    /// The robot's left arm.
    Left,
    /// The robot's right arm.
    Right,
}

impl ArmSide {
    /// Both, left first.
    pub const BOTH: [ArmSide; 2] = [ArmSide::Left, ArmSide::Right];

    /// 0 for left, 1 for right.
    pub fn index(self) -> usize {
        match self {
            ArmSide::Left => 0,
            ArmSide::Right => 1,
        }
    }

    /// The other arm.
    pub fn other(self) -> ArmSide {
        match self {
            ArmSide::Left => ArmSide::Right,
            ArmSide::Right => ArmSide::Left,
        }
    }

    /// `"left"` or `"right"`.
    pub fn name(self) -> &'static str {
        match self {
            ArmSide::Left => "left",
            ArmSide::Right => "right",
        }
    }
}

/// One arm's measured joints, in chain order.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ArmState {
    /// URDF joint names.
    pub names: Vec<String>,
    /// Positions, radians.
    pub position: Vec<f64>,
    /// Velocities, radians per second.
    pub velocity: Vec<f64>,
}

impl ArmState {
    /// The position of a named joint.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.names
            .iter()
            .position(|n| n == name)
            .and_then(|i| self.position.get(i).copied())
    }
}

/// A base velocity in the base's own frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BaseVelocity {
    /// Forward, metres per second.
    pub vx: f64,
    /// To the left, metres per second.
    pub vy: f64,
    /// Counter-clockwise, radians per second.
    pub wz: f64,
}

impl BaseVelocity {
    /// Standing still.
    pub const ZERO: BaseVelocity = BaseVelocity {
        vx: 0.0,
        vy: 0.0,
        wz: 0.0,
    };

    /// Whether all three are finite.
    pub fn is_finite(&self) -> bool {
        self.vx.is_finite() && self.vy.is_finite() && self.wz.is_finite()
    }

    /// A base's goal servo (the simulator's, and what `sag-ros` sends a
    /// base that takes only velocities): proportional with time constant
    /// `tau` seconds, from `at` towards `goal`, in the base's own frame.
    /// Cap it with [`BaseVelocity::capped`].
    pub fn towards(at: &BasePose, goal: &BasePose, tau: f64) -> BaseVelocity {
        let (s, c) = at.yaw.sin_cos();
        let (dx, dy) = (goal.x - at.x, goal.y - at.y);
        BaseVelocity {
            vx: (c * dx + s * dy) / tau,
            vy: (-s * dx + c * dy) / tau,
            wz: sag_dist::wrap_angle(goal.yaw - at.yaw) / tau,
        }
    }

    /// Scaled down, all three components by one factor, until it moves at
    /// most `speed` m/s in the plane and turns at most `turn` rad/s (the
    /// twist's direction kept). A capped [`BaseVelocity::towards`] thus
    /// still drives straight to the goal with the yaw turning in
    /// proportion, the path [`BaseCommand::Goal`] promises and the
    /// collision guard checks; capping the turn on its own would turn the
    /// base ahead of (or behind) its way and sweep the arms through poses
    /// nobody checked.
    pub fn capped(self, speed: f64, turn: f64) -> BaseVelocity {
        let planar = self.vx.hypot(self.vy);
        let mut k: f64 = 1.0;
        if planar > speed {
            k = k.min(speed / planar);
        }
        if self.wz.abs() > turn {
            k = k.min(turn / self.wz.abs());
        }
        BaseVelocity {
            vx: self.vx * k,
            vy: self.vy * k,
            wz: self.wz * k,
        }
    }
}

/// The robot as measured.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RobotState {
    /// When it was measured, seconds.
    pub t: f64,
    /// `[left, right]`.
    pub arms: [ArmState; 2],
    /// The base in the world.
    pub base: BasePose,
    /// The base's velocity.
    pub base_velocity: BaseVelocity,
    /// Whether the robot accepts commands.
    pub enabled: bool,
    /// Whether an emergency stop is engaged (only `enable` clears it).
    pub stopped: bool,
}

impl RobotState {
    /// The arm's state.
    pub fn arm(&self, side: ArmSide) -> &ArmState {
        &self.arms[side.index()]
    }

    /// The measured position of a named joint of an arm.
    pub fn joint(&self, side: ArmSide, name: &str) -> Result<f64, HalError> {
        self.arm(side)
            .get(name)
            .ok_or_else(|| HalError::unknown_joint(side, name))
    }
}

/// Position targets for some named joints of one arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointCommand {
    /// The arm.
    pub arm: ArmSide,
    /// URDF joint names.
    pub names: Vec<String>,
    /// Targets, radians, one per name.
    pub positions: Vec<f64>,
}

impl JointCommand {
    /// Targets for every joint of an arm.
    pub fn new(arm: ArmSide, names: &[String], positions: &[f64]) -> Self {
        JointCommand {
            arm,
            names: names.to_vec(),
            positions: positions.to_vec(),
        }
    }

    /// Holding every joint of `state` where it is.
    pub fn hold(arm: ArmSide, state: &ArmState) -> Self {
        JointCommand::new(arm, &state.names, &state.position)
    }

    /// Where each commanded joint is in `names` (an arm's joints in chain
    /// order); an error names the first joint not there.
    pub fn indices(&self, names: &[String]) -> Result<Vec<usize>, HalError> {
        self.names
            .iter()
            .map(|n| {
                names
                    .iter()
                    .position(|m| m == n)
                    .ok_or_else(|| HalError::unknown_joint(self.arm, n))
            })
            .collect()
    }

    /// Names and positions agree in length and every position is finite.
    pub fn validate(&self) -> Result<(), HalError> {
        if self.names.len() != self.positions.len() {
            return Err(HalError::LengthMismatch {
                names: self.names.len(),
                positions: self.positions.len(),
            });
        }
        if let Some((n, _)) = self
            .names
            .iter()
            .zip(&self.positions)
            .find(|(_, p)| !p.is_finite())
        {
            return Err(HalError::NonFinite {
                what: format!("target of {n}"),
            });
        }
        Ok(())
    }
}

/// What the base is told.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BaseCommand {
    /// Move at this velocity until told otherwise (or the driver's command
    /// timeout passes).
    Velocity(BaseVelocity),
    /// Go to this pose in the world and stop there, straight: the position
    /// on the segment to the goal and the yaw turning in proportion (by
    /// the shorter way), so that every pose on the way is `(1 - a) start +
    /// a goal` for one `a`. The collision guard checks that path; a driver
    /// whose base takes another must not accept goals.
    Goal(BasePose),
}

impl BaseCommand {
    /// Whether every number of it is finite (what a driver accepts).
    pub fn is_finite(&self) -> bool {
        match self {
            BaseCommand::Velocity(v) => v.is_finite(),
            BaseCommand::Goal(g) => g.x.is_finite() && g.y.is_finite() && g.yaw.is_finite(),
        }
    }
}

/// A change a safety decorator made to a command.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Intervention {
    /// When, seconds.
    pub t: f64,
    /// The decorator: `position_limit`, `velocity_limit`, `collision_guard`, `watchdog`.
    pub by: String,
    /// The joint, or `base`, or `all` (a hold).
    pub what: String,
    /// What was asked (a joint position, a speed), if one number says it.
    pub requested: Option<f64>,
    /// What was sent instead.
    pub sent: Option<f64>,
    /// Why, in words.
    pub reason: String,
}

/// A robot: state, commands, and its safety switches. Implemented by
/// backends (`sag-sim`, a ROS driver) and by the decorators of
/// [`crate::safety`] around them.
pub trait RobotDriver {
    /// The latest measured state.
    fn state(&mut self) -> Result<RobotState, HalError>;
    /// Sends position targets to named joints of one arm.
    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), HalError>;
    /// Sends a base velocity or goal.
    fn command_base(&mut self, cmd: &BaseCommand) -> Result<(), HalError>;
    /// Enables the motors (and clears an emergency stop).
    fn enable(&mut self) -> Result<(), HalError>;
    /// Disables the motors; the robot holds or goes limp as its hardware does.
    fn disable(&mut self) -> Result<(), HalError>;
    /// Stops everything now; commands are refused until [`RobotDriver::enable`].
    fn emergency_stop(&mut self) -> Result<(), HalError>;
    /// Called by the control loop at its rate with the loop's time, so that
    /// time-driven decorators (the [`crate::Watchdog`]) act even when no
    /// command comes. Backends need not do anything.
    fn tick(&mut self, now: f64) -> Result<(), HalError> {
        let _ = now;
        Ok(())
    }
    /// Moves the interventions logged since the last call into `out`,
    /// from this driver and everything it wraps.
    fn drain_interventions(&mut self, out: &mut Vec<Intervention>) {
        let _ = out;
    }
}

impl<D: RobotDriver + ?Sized> RobotDriver for Box<D> {
    fn state(&mut self) -> Result<RobotState, HalError> {
        (**self).state()
    }
    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), HalError> {
        (**self).command_joints(cmd)
    }
    fn command_base(&mut self, cmd: &BaseCommand) -> Result<(), HalError> {
        (**self).command_base(cmd)
    }
    fn enable(&mut self) -> Result<(), HalError> {
        (**self).enable()
    }
    fn disable(&mut self) -> Result<(), HalError> {
        (**self).disable()
    }
    fn emergency_stop(&mut self) -> Result<(), HalError> {
        (**self).emergency_stop()
    }
    fn tick(&mut self, now: f64) -> Result<(), HalError> {
        (**self).tick(now)
    }
    fn drain_interventions(&mut self, out: &mut Vec<Intervention>) {
        (**self).drain_interventions(out)
    }
}

/// A robot whose time moves only when told: a simulator, or a robot in
/// lock step with one (`sag-ros` serves any of these over ROS and drives
/// one as a client). The loop reads the state, commands, then advances the
/// robot by its period, so a seeded run is the same however long each
/// step took to compute.
pub trait Stepped: RobotDriver {
    /// Moves the robot on by `dt` seconds under the commands received
    /// since the last call; its [`RobotState::t`] is then the new time.
    fn advance(&mut self, dt: f64) -> Result<(), HalError>;
}

impl<D: Stepped + ?Sized> Stepped for Box<D> {
    fn advance(&mut self, dt: f64) -> Result<(), HalError> {
        (**self).advance(dt)
    }
}

/// A robot that does what it is told at once: joints jump to their targets,
/// a base goal is reached at once and a base velocity is stored. It keeps
/// every command it accepted, for tests.
#[derive(Debug, Clone, Default)]
pub struct DummyDriver {
    /// The state reported.
    pub state: RobotState,
    /// Joint commands accepted, in order.
    pub joint_commands: Vec<JointCommand>,
    /// Base commands accepted, in order.
    pub base_commands: Vec<BaseCommand>,
}

impl DummyDriver {
    /// An enabled robot with these joints per arm, all at 0.
    pub fn new(left: &[String], right: &[String]) -> Self {
        let arm = |names: &[String]| ArmState {
            names: names.to_vec(),
            position: vec![0.0; names.len()],
            velocity: vec![0.0; names.len()],
        };
        DummyDriver {
            state: RobotState {
                arms: [arm(left), arm(right)],
                enabled: true,
                ..RobotState::default()
            },
            ..DummyDriver::default()
        }
    }

    fn ready(&self) -> Result<(), HalError> {
        if self.state.stopped {
            Err(HalError::NotEnabled("emergency-stopped"))
        } else if !self.state.enabled {
            Err(HalError::NotEnabled("disabled"))
        } else {
            Ok(())
        }
    }
}

impl RobotDriver for DummyDriver {
    fn state(&mut self) -> Result<RobotState, HalError> {
        Ok(self.state.clone())
    }
    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), HalError> {
        self.ready()?;
        cmd.validate()?;
        let arm = &mut self.state.arms[cmd.arm.index()];
        let idx = cmd.indices(&arm.names)?;
        for (i, p) in idx.into_iter().zip(&cmd.positions) {
            arm.position[i] = *p;
        }
        self.joint_commands.push(cmd.clone());
        Ok(())
    }
    fn command_base(&mut self, cmd: &BaseCommand) -> Result<(), HalError> {
        self.ready()?;
        match cmd {
            BaseCommand::Velocity(v) if v.is_finite() => self.state.base_velocity = *v,
            BaseCommand::Goal(p) if p.x.is_finite() && p.y.is_finite() && p.yaw.is_finite() => {
                self.state.base = *p;
                self.state.base_velocity = BaseVelocity::ZERO;
            }
            _ => {
                return Err(HalError::NonFinite {
                    what: "base command".into(),
                });
            }
        }
        self.base_commands.push(*cmd);
        Ok(())
    }
    fn enable(&mut self) -> Result<(), HalError> {
        self.state.enabled = true;
        self.state.stopped = false;
        Ok(())
    }
    fn disable(&mut self) -> Result<(), HalError> {
        self.state.enabled = false;
        Ok(())
    }
    fn emergency_stop(&mut self) -> Result<(), HalError> {
        self.state.stopped = true;
        self.state.base_velocity = BaseVelocity::ZERO;
        Ok(())
    }
}
