//! The simulated robot.

use std::sync::Arc;

use sag_dist::wrap_angle;
use sag_hal::{
    ArmSide, ArmState, BaseCommand, BaseVelocity, Clock, HalError, JointCommand, RobotDriver,
    RobotState, SimClock, Stepped,
};
use sag_kinematics::{BasePose, Baxter, Chain, JointLimits};

/// The simulator's constants.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct SimConfig {
    /// Servo rate, Hz (at least 100).
    pub servo_rate: f64,
    /// Time constant of the joint position servo, seconds: a joint moves
    /// at `(target - q) / tau`, and when one joint would pass its velocity
    /// limit the whole arm is slowed by the same factor, so that it keeps
    /// to the straight line in joint space to its target (a synchronised
    /// point-to-point servo: the path the controller and the collision
    /// guard check).
    pub servo_tau: f64,
    /// Most base speed, metres per second.
    pub base_speed: f64,
    /// Most base turn rate, radians per second.
    pub base_turn: f64,
    /// Time constant of the base's goal servo, seconds.
    pub base_tau: f64,
    /// With no command for this long, joints hold and the base stops
    /// (Baxter's own timeout, 0.2 s).
    pub command_timeout: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            servo_rate: 200.0,
            servo_tau: 0.05,
            base_speed: 0.6,
            base_turn: 1.0,
            base_tau: 0.3,
            command_timeout: 0.2,
        }
    }
}

/// Baxter's neutral arm pose (s0, s1, e0, e1, w0, w1, w2), arms bent in front.
pub const NEUTRAL: [f64; 7] = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];

#[derive(Debug, Clone)]
struct Arm {
    names: Vec<String>,
    limits: Vec<JointLimits>,
    q: Vec<f64>,
    qd: Vec<f64>,
    target: Vec<f64>,
}

impl Arm {
    fn new(chain: &Chain) -> Arm {
        let mut q = NEUTRAL.to_vec();
        q.resize(chain.dof(), 0.0);
        chain.clamp(&mut q);
        Arm {
            names: chain.joint_names().to_vec(),
            limits: chain.limits().to_vec(),
            qd: vec![0.0; q.len()],
            target: q.clone(),
            q,
        }
    }
    fn state(&self) -> ArmState {
        ArmState {
            names: self.names.clone(),
            position: self.q.clone(),
            velocity: self.qd.clone(),
        }
    }
}

/// A kinematic Baxter on a mobility base. See the crate header.
#[derive(Debug, Clone)]
pub struct SimBaxter {
    cfg: SimConfig,
    clock: Arc<SimClock>,
    arms: [Arm; 2],
    base: BasePose,
    base_velocity: BaseVelocity,
    base_command: Option<BaseCommand>,
    last_joint_command: f64,
    last_base_command: f64,
    enabled: bool,
    stopped: bool,
}

impl SimBaxter {
    /// Baxter at `base`, arms in [`NEUTRAL`], enabled, on `clock`.
    pub fn new(b: &Baxter, base: BasePose, clock: Arc<SimClock>, cfg: SimConfig) -> Self {
        let now = clock.now();
        SimBaxter {
            cfg,
            clock,
            arms: [Arm::new(&b.left), Arm::new(&b.right)],
            base,
            base_velocity: BaseVelocity::ZERO,
            base_command: None,
            last_joint_command: now,
            last_base_command: now,
            enabled: true,
            stopped: false,
        }
    }

    /// The clock the simulator moves.
    pub fn clock(&self) -> &Arc<SimClock> {
        &self.clock
    }

    /// The latest targets of an arm, after whatever decorators sent them.
    pub fn commanded(&self, side: ArmSide) -> (&[String], &[f64]) {
        let a = &self.arms[side.index()];
        (&a.names, &a.target)
    }

    /// Puts an arm somewhere at once (tests, initial poses); clamped to the limits.
    pub fn set_arm(&mut self, side: ArmSide, q: &[f64]) {
        let a = &mut self.arms[side.index()];
        for (i, v) in q.iter().enumerate().take(a.q.len()) {
            let l = a.limits[i];
            a.q[i] = v.clamp(l.lower, l.upper);
            a.target[i] = a.q[i];
            a.qd[i] = 0.0;
        }
    }

    /// Puts the base somewhere at once.
    pub fn set_base(&mut self, base: BasePose) {
        self.base = base;
    }

    /// Simulates `dt` seconds in servo steps of at most `1 / servo_rate`,
    /// and moves the clock with it.
    pub fn advance(&mut self, dt: f64) {
        if !(dt > 0.0) || !dt.is_finite() {
            return;
        }
        let h_max = 1.0 / self.cfg.servo_rate.max(100.0);
        let steps = (dt / h_max).ceil().max(1.0) as usize;
        let h = dt / steps as f64;
        for _ in 0..steps {
            self.servo_step(h);
            self.clock.advance(h);
        }
    }

    fn servo_step(&mut self, h: f64) {
        let now = self.clock.now();
        let moving = self.enabled && !self.stopped;
        if now - self.last_joint_command > self.cfg.command_timeout {
            for a in &mut self.arms {
                a.target.clone_from(&a.q);
            }
            self.last_joint_command = now;
        }
        for a in &mut self.arms {
            // Every joint at (target - q) / tau, all slowed by one factor
            // when one would pass its velocity limit: the arm keeps to the
            // straight line in joint space to its target, the path the
            // controller and the collision guard check.
            let mut scale = 1.0f64;
            if moving {
                for i in 0..a.q.len() {
                    let v = ((a.target[i] - a.q[i]) / self.cfg.servo_tau).abs();
                    let limit = a.limits[i].velocity;
                    if v > limit {
                        scale = scale.min(limit / v);
                    }
                }
            }
            for i in 0..a.q.len() {
                let l = a.limits[i];
                let v = if moving {
                    scale * (a.target[i] - a.q[i]) / self.cfg.servo_tau
                } else {
                    0.0
                };
                let next = (a.q[i] + v * h).clamp(l.lower, l.upper);
                a.qd[i] = (next - a.q[i]) / h;
                a.q[i] = next;
            }
        }
        // The base.
        let stale = now - self.last_base_command > self.cfg.command_timeout;
        let v = match (moving, self.base_command) {
            (true, Some(BaseCommand::Velocity(v))) if !stale => v,
            (true, Some(BaseCommand::Goal(g))) => {
                BaseVelocity::towards(&self.base, &g, self.cfg.base_tau)
            }
            _ => BaseVelocity::ZERO,
        }
        .capped(self.cfg.base_speed, self.cfg.base_turn);
        let (s, c) = self.base.yaw.sin_cos();
        self.base.x += (c * v.vx - s * v.vy) * h;
        self.base.y += (s * v.vx + c * v.vy) * h;
        self.base.yaw = wrap_angle(self.base.yaw + v.wz * h);
        self.base_velocity = v;
    }

    fn ready(&self) -> Result<(), HalError> {
        HalError::check_ready(self.enabled, self.stopped)
    }
}

impl RobotDriver for SimBaxter {
    fn state(&mut self) -> Result<RobotState, HalError> {
        Ok(RobotState {
            t: self.clock.now(),
            arms: [self.arms[0].state(), self.arms[1].state()],
            base: self.base,
            base_velocity: self.base_velocity,
            enabled: self.enabled,
            stopped: self.stopped,
        })
    }

    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), HalError> {
        self.ready()?;
        cmd.validate()?;
        let a = &mut self.arms[cmd.arm.index()];
        let idx = cmd.indices(&a.names)?;
        for (i, p) in idx.into_iter().zip(&cmd.positions) {
            let l = a.limits[i];
            a.target[i] = p.clamp(l.lower, l.upper);
        }
        self.last_joint_command = self.clock.now();
        Ok(())
    }

    fn command_base(&mut self, cmd: &BaseCommand) -> Result<(), HalError> {
        self.ready()?;
        if !cmd.is_finite() {
            return Err(HalError::NonFinite {
                what: "base command".into(),
            });
        }
        self.base_command = Some(*cmd);
        self.last_base_command = self.clock.now();
        Ok(())
    }

    fn enable(&mut self) -> Result<(), HalError> {
        self.enabled = true;
        self.stopped = false;
        for a in &mut self.arms {
            a.target.clone_from(&a.q);
        }
        self.base_command = None;
        Ok(())
    }

    fn disable(&mut self) -> Result<(), HalError> {
        self.enabled = false;
        Ok(())
    }

    fn emergency_stop(&mut self) -> Result<(), HalError> {
        self.stopped = true;
        for a in &mut self.arms {
            a.target.clone_from(&a.q);
            a.qd.iter_mut().for_each(|v| *v = 0.0);
        }
        self.base_command = None;
        self.base_velocity = BaseVelocity::ZERO;
        Ok(())
    }
}

impl Stepped for SimBaxter {
    fn advance(&mut self, dt: f64) -> Result<(), HalError> {
        SimBaxter::advance(self, dt);
        Ok(())
    }
}
