//! Baxter over ROS 1 as a [`RobotDriver`].

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use roslibrust::ros1::{NodeHandle, Publisher};
use sag_hal::{
    ArmState, BaseCommand, BaseVelocity, HalError, JointCommand, RobotDriver, RobotState, Stepped,
};
use sag_kinematics::BasePose;

use crate::convert::{arm_states, base_pose_of, integrate_base, joint_command, twist, velocity_of};
use crate::lockstep::Link;
use crate::msg::{baxter_core_msgs, geometry_msgs, sag_msgs, sensor_msgs, std_msgs};
use crate::stream::CommandStream;
use crate::{RosError, RosSettings};

/// What the streaming task and the driver's methods share.
#[derive(Debug)]
struct Shared {
    epoch: Instant,
    latest: Option<(Instant, sensor_msgs::JointState)>,
    streams: [CommandStream; 2],
    base: BasePose,
    base_velocity: BaseVelocity,
    base_command: Option<BaseCommand>,
    last_base_command: Option<Instant>,
    enabled: bool,
    stopped: bool,
    /// Joint commands published, per arm.
    published: [u64; 2],
    /// The last publish error, if any (shown by `state`).
    error: Option<String>,
    /// Lock step: the robot's last answer.
    stepped: Option<sag_msgs::Stepped>,
}

impl Shared {
    fn now(&self) -> f64 {
        self.epoch.elapsed().as_secs_f64()
    }
}

fn lock(shared: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    // A panic in the streaming task cannot leave `Shared` inconsistent
    // (every update is a plain assignment): take the data either way.
    shared.lock().unwrap_or_else(|e| e.into_inner())
}

/// Baxter (and its mobility base) over ROS 1 (see the crate docs): state
/// from `sensor_msgs/JointState`, position commands streamed as
/// `baxter_core_msgs/JointCommand` at [`RosSettings::command_rate`] by a
/// [`CommandStream`] per arm, the base as `geometry_msgs/Twist`, enable and
/// stop through Baxter's `std_msgs` topics.
///
/// The base has no odometry topic in the paper's setup; its pose is dead
/// reckoning of the twists sent (exact for a base that follows them).
///
/// With [`RosSettings::lockstep`] it drives a simulator served by a
/// [`crate::LockstepServer`] in lock step instead ([`Stepped`]): no
/// stream; each [`Stepped::advance`] sends the step's commands and waits
/// for the robot's state after it, so a seeded run over ROS is the run in
/// the simulator, command for command.
pub struct BaxterDriver {
    runtime: tokio::runtime::Runtime,
    shared: Arc<Mutex<Shared>>,
    names: [Vec<String>; 2],
    settings: RosSettings,
    enable: Publisher<std_msgs::Bool>,
    stop: Publisher<std_msgs::Empty>,
    /// Lock step: the command publishers and what the step has to send.
    link: Option<Link>,
    _node: NodeHandle,
}

impl std::fmt::Debug for BaxterDriver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BaxterDriver")
            .field("names", &self.names)
            .field("settings", &self.settings)
            .finish_non_exhaustive()
    }
}

impl BaxterDriver {
    /// Connects to the master of `settings`, subscribes to the joint
    /// states, advertises the command topics and starts streaming. `names`
    /// are each arm's joints in chain order (`left_s0` ... `left_w2`), what
    /// [`JointCommand`]s name and [`RobotState`] reports. Waits at most
    /// [`RosSettings::connect_timeout`] for the first joint state.
    pub fn connect(settings: RosSettings, names: [Vec<String>; 2]) -> Result<Self, RosError> {
        settings.validate()?;
        let runtime = crate::node::runtime(&settings)?;
        let s = settings.clone();
        let shared = Arc::new(Mutex::new(Shared {
            epoch: Instant::now(),
            latest: None,
            streams: [
                CommandStream::new(names[0].clone(), s.min_span(), s.max_span),
                CommandStream::new(names[1].clone(), s.min_span(), s.max_span),
            ],
            base: BasePose::default(),
            base_velocity: BaseVelocity::ZERO,
            base_command: None,
            last_base_command: None,
            enabled: false,
            stopped: false,
            published: [0; 2],
            error: None,
            stepped: None,
        }));
        let (node, enable, stop, link) = runtime.block_on(async {
            let node = crate::node::node(&s, &s.node_name).await?;
            let topic = |t: &str, e: String| RosError::Topic {
                topic: t.to_owned(),
                message: e,
            };
            if s.lockstep {
                let mut answers = node
                    .subscribe::<sag_msgs::Stepped>(&s.stepped_topic, 10)
                    .await
                    .map_err(|e| topic(&s.stepped_topic, e.to_string()))?;
                let sh = shared.clone();
                tokio::spawn(async move {
                    while let Some(msg) = answers.next().await {
                        if let Ok(m) = msg {
                            let mut g = lock(&sh);
                            g.latest = Some((Instant::now(), m.joints.clone()));
                            g.stepped = Some(m);
                        }
                    }
                });
            } else {
                let mut states = node
                    .subscribe::<sensor_msgs::JointState>(&s.joint_states, 1)
                    .await
                    .map_err(|e| topic(&s.joint_states, e.to_string()))?;
                // Joint states, as they come.
                let sh = shared.clone();
                tokio::spawn(async move {
                    while let Some(msg) = states.next().await {
                        if let Ok(m) = msg {
                            lock(&sh).latest = Some((Instant::now(), m));
                        }
                    }
                });
            }
            let arms = [
                node.advertise::<baxter_core_msgs::JointCommand>(&s.command_topics[0], 10, false)
                    .await
                    .map_err(|e| topic(&s.command_topics[0], e.to_string()))?,
                node.advertise::<baxter_core_msgs::JointCommand>(&s.command_topics[1], 10, false)
                    .await
                    .map_err(|e| topic(&s.command_topics[1], e.to_string()))?,
            ];
            let base = node
                .advertise::<geometry_msgs::Twist>(&s.base_topic, 10, false)
                .await
                .map_err(|e| topic(&s.base_topic, e.to_string()))?;
            let enable = node
                .advertise::<std_msgs::Bool>(&s.enable_topic, 1, true)
                .await
                .map_err(|e| topic(&s.enable_topic, e.to_string()))?;
            let stop = node
                .advertise::<std_msgs::Empty>(&s.stop_topic, 1, false)
                .await
                .map_err(|e| topic(&s.stop_topic, e.to_string()))?;
            if s.lockstep {
                let link = Link::advertise(&node, &s, arms, base).await?;
                return Ok::<_, RosError>((node, enable, stop, Some(link)));
            }
            // The command stream.
            let sh = shared.clone();
            let period = Duration::from_secs_f64(1.0 / s.command_rate);
            let settings = s.clone();
            tokio::spawn(async move {
                let mut tick = tokio::time::interval(period);
                tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
                let mut last = Instant::now();
                loop {
                    tick.tick().await;
                    let (commands, twist_msg) = {
                        let mut g = lock(&sh);
                        let now = g.now();
                        let dt = last.elapsed().as_secs_f64();
                        last = Instant::now();
                        let v = base_velocity(&mut g, &settings);
                        g.base = integrate_base(g.base, v, dt);
                        g.base_velocity = v;
                        let live = g.enabled && !g.stopped;
                        let commands: Vec<(usize, baxter_core_msgs::JointCommand)> = if live {
                            (0..2)
                                .filter_map(|i| {
                                    let q = g.streams[i].at(now)?;
                                    Some((i, joint_command(g.streams[i].names(), &q)))
                                })
                                .collect()
                        } else {
                            Vec::new()
                        };
                        (commands, g.base_command.map(|_| twist(v)))
                    };
                    for (i, c) in commands {
                        match arms[i].publish(&c).await {
                            Ok(()) => lock(&sh).published[i] += 1,
                            Err(e) => lock(&sh).error = Some(e.to_string()),
                        }
                    }
                    if let Some(t) = twist_msg
                        && let Err(e) = base.publish(&t).await
                    {
                        lock(&sh).error = Some(e.to_string());
                    }
                }
            });
            Ok::<_, RosError>((node, enable, stop, None))
        })?;
        let mut driver = BaxterDriver {
            runtime,
            shared,
            names,
            settings,
            enable,
            stop,
            link,
            _node: node,
        };
        if driver.link.is_some() {
            driver.handshake()?;
            return Ok(driver);
        }
        // The first joint state.
        let deadline = Instant::now() + Duration::from_secs_f64(driver.settings.connect_timeout);
        while lock(&driver.shared).latest.is_none() {
            if Instant::now() > deadline {
                return Err(RosError::Topic {
                    topic: driver.settings.joint_states.clone(),
                    message: format!(
                        "no joint state within {} s",
                        driver.settings.connect_timeout
                    ),
                });
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        Ok(driver)
    }

    /// The settings it runs with.
    pub fn settings(&self) -> &RosSettings {
        &self.settings
    }

    /// Joint commands published so far, `[left, right]`.
    pub fn published(&self) -> [u64; 2] {
        lock(&self.shared).published
    }

    /// The base pose the driver believes (dead reckoning), for a skeleton
    /// source that places the camera.
    pub fn base_pose(&self) -> BasePose {
        lock(&self.shared).base
    }

    /// Where the driver's shared state lives, for [`crate::BaseHandle`].
    pub fn base_handle(&self) -> crate::BaseHandle {
        let sh = self.shared.clone();
        crate::BaseHandle::new(move || lock(&sh).base)
    }

    fn measured(&self) -> Result<[ArmState; 2], HalError> {
        let g = lock(&self.shared);
        let Some((at, msg)) = &g.latest else {
            return Err(HalError::Backend(format!(
                "no joint state on {} yet",
                self.settings.joint_states
            )));
        };
        let age = at.elapsed().as_secs_f64();
        // In lock step the state is the robot's after the last step, however
        // long ago that was.
        if self.link.is_none() && age > self.settings.state_timeout {
            return Err(HalError::Backend(format!(
                "the last joint state on {} is {age:.2} s old",
                self.settings.joint_states
            )));
        }
        Ok(arm_states(
            msg,
            [&self.names[0], &self.names[1]],
            &self.settings.joint_states,
        )?)
    }

    fn publish_enable(&mut self, on: bool) -> Result<(), HalError> {
        self.runtime
            .block_on(self.enable.publish(&std_msgs::Bool { data: on }))
            .map_err(|e| HalError::Backend(format!("{}: {e}", self.settings.enable_topic)))?;
        if let Some(link) = &mut self.link {
            link.sent.enable += 1;
        }
        Ok(())
    }

    /// Lock step: waits until the served robot listens on every topic
    /// this driver publishes, then asks for its state (step 0, repeated
    /// until it answers: the answer is lost if it comes before the
    /// robot's publisher has connected back).
    fn handshake(&mut self) -> Result<(), RosError> {
        let deadline = Instant::now() + Duration::from_secs_f64(self.settings.connect_timeout);
        let late = |what: String| RosError::Topic {
            topic: self.settings.stepped_topic.clone(),
            message: format!(
                "lock step: {what} within {} s (is a LockstepServer running?)",
                self.settings.connect_timeout
            ),
        };
        let Some(link) = &self.link else {
            return Ok(());
        };
        loop {
            let mut deaf = link.unheard();
            if !self.enable.has_connected_clients() {
                deaf.push(self.settings.enable_topic.clone());
            }
            if !self.stop.has_connected_clients() {
                deaf.push(self.settings.stop_topic.clone());
            }
            if deaf.is_empty() {
                break;
            }
            if Instant::now() > deadline {
                return Err(late(format!("nobody subscribed to {}", deaf.join(", "))));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        loop {
            self.runtime.block_on(link.ask(&self.settings, 0, 0.0))?;
            let wait = Instant::now() + Duration::from_millis(50);
            while Instant::now() < wait {
                if lock(&self.shared)
                    .stepped
                    .as_ref()
                    .is_some_and(|m| m.seq == 0)
                {
                    return Ok(());
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            if Instant::now() > deadline {
                return Err(late(format!(
                    "no answer on {}",
                    self.settings.stepped_topic
                )));
            }
        }
    }

    /// Forgets every command not yet sent (disabled or stopped): the
    /// streams stop, the base gets nothing more.
    fn halt(&mut self) {
        let mut g = lock(&self.shared);
        g.base_command = None;
        for s in &mut g.streams {
            s.clear();
        }
        if let Some(link) = &mut self.link {
            link.clear();
        }
    }

    /// Checks that commands may be sent now.
    fn ready(g: &Shared) -> Result<(), HalError> {
        HalError::check_ready(g.enabled, g.stopped)
    }
}

/// The base velocity the streaming task sends now: the last velocity
/// command while it is fresh, or towards the goal (the simulator's goal
/// servo: proportional with time constant `base_tau`, capped), else zero.
fn base_velocity(g: &mut Shared, s: &RosSettings) -> BaseVelocity {
    if !g.enabled || g.stopped {
        return BaseVelocity::ZERO;
    }
    let fresh = g
        .last_base_command
        .is_some_and(|t| t.elapsed().as_secs_f64() <= s.command_timeout);
    match g.base_command {
        Some(BaseCommand::Velocity(v)) if fresh => v,
        Some(BaseCommand::Goal(goal)) => BaseVelocity::towards(&g.base, &goal, s.base_tau),
        _ => BaseVelocity::ZERO,
    }
    .capped(s.base_speed, s.base_turn)
}

impl RobotDriver for BaxterDriver {
    fn state(&mut self) -> Result<RobotState, HalError> {
        let arms = self.measured()?;
        let g = lock(&self.shared);
        if self.link.is_some()
            && let Some(m) = &g.stepped
        {
            return Ok(RobotState {
                t: m.t,
                arms,
                base: base_pose_of(&m.base),
                base_velocity: velocity_of(&m.base_velocity),
                enabled: g.enabled,
                stopped: g.stopped,
            });
        }
        Ok(RobotState {
            t: g.now(),
            arms,
            base: g.base,
            base_velocity: g.base_velocity,
            enabled: g.enabled,
            stopped: g.stopped,
        })
    }

    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), HalError> {
        cmd.validate()?;
        let side = cmd.arm.index();
        let names = &self.names[side];
        let idx = cmd.indices(names)?;
        let measured = self.measured()?;
        let mut g = lock(&self.shared);
        Self::ready(&g)?;
        if let Some(link) = &mut self.link {
            link.command(side, &idx, &cmd.positions, &measured[side].position);
            return Ok(());
        }
        let now = g.now();
        // Joints the command leaves out keep their current target.
        let mut target = g.streams[side]
            .at(now)
            .unwrap_or_else(|| measured[side].position.clone());
        for (&i, &p) in idx.iter().zip(&cmd.positions) {
            target[i] = p;
        }
        g.streams[side].command(now, &target, &measured[side].position);
        Ok(())
    }

    fn command_base(&mut self, cmd: &BaseCommand) -> Result<(), HalError> {
        if !cmd.is_finite() {
            return Err(HalError::NonFinite {
                what: "base command".into(),
            });
        }
        let mut g = lock(&self.shared);
        Self::ready(&g)?;
        if let Some(link) = &mut self.link {
            link.base = Some(*cmd);
            return Ok(());
        }
        g.base_command = Some(*cmd);
        g.last_base_command = Some(Instant::now());
        Ok(())
    }

    fn enable(&mut self) -> Result<(), HalError> {
        self.publish_enable(true)?;
        let measured = self.measured()?;
        let mut g = lock(&self.shared);
        g.enabled = true;
        g.stopped = false;
        let now = g.now();
        for (s, m) in g.streams.iter_mut().zip(&measured) {
            s.hold(now, &m.position);
        }
        if let Some(link) = &mut self.link {
            link.hold(&measured);
        }
        Ok(())
    }

    fn disable(&mut self) -> Result<(), HalError> {
        {
            let mut g = lock(&self.shared);
            g.enabled = false;
        }
        self.halt();
        self.publish_enable(false)
    }

    fn emergency_stop(&mut self) -> Result<(), HalError> {
        {
            let mut g = lock(&self.shared);
            g.stopped = true;
        }
        self.halt();
        self.runtime
            .block_on(self.stop.publish(&std_msgs::Empty {}))
            .map_err(|e| HalError::Backend(format!("{}: {e}", self.settings.stop_topic)))?;
        if let Some(link) = &mut self.link {
            link.sent.stop += 1;
        }
        Ok(())
    }

    fn tick(&mut self, _now: f64) -> Result<(), HalError> {
        if let Some(e) = lock(&self.shared).error.take() {
            return Err(HalError::Backend(e));
        }
        Ok(())
    }
}

impl Stepped for BaxterDriver {
    /// Lock step only ([`RosSettings::lockstep`]): sends the step's last
    /// command per arm and for the base, asks the served robot to advance
    /// by `dt`, and waits at most [`RosSettings::step_timeout`] for its
    /// state after the step.
    fn advance(&mut self, dt: f64) -> Result<(), HalError> {
        let Some(link) = &mut self.link else {
            return Err(HalError::Backend(
                "advance needs lock step (RosSettings::lockstep); a streaming Baxter moves on its own"
                    .into(),
            ));
        };
        if !(dt >= 0.0) || !dt.is_finite() {
            return Err(HalError::NonFinite {
                what: "step length".into(),
            });
        }
        let seq = link.seq + 1;
        self.runtime
            .block_on(link.send(&self.settings, &self.names, seq, dt))?;
        link.seq = seq;
        let deadline = Instant::now() + Duration::from_secs_f64(self.settings.step_timeout);
        loop {
            if lock(&self.shared)
                .stepped
                .as_ref()
                .is_some_and(|m| m.seq == seq)
            {
                return Ok(());
            }
            if Instant::now() > deadline {
                return Err(HalError::Backend(format!(
                    "lock step: no answer to step {seq} on {} within {} s",
                    self.settings.stepped_topic, self.settings.step_timeout
                )));
            }
            std::thread::sleep(Duration::from_micros(200));
        }
    }
}
