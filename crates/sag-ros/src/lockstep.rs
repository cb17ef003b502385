//! Lock step over ROS: a [`Stepped`] robot (a simulator) served on Baxter's
//! topics by a [`LockstepServer`], and the client side of
//! [`crate::BaxterDriver`] in lock-step mode ([`RosSettings::lockstep`]).
//!
//! The protocol, on top of Baxter's own topics: the client publishes the
//! step's commands (at most one per arm and one for the base), then a
//! `sag_msgs/Step` with the step's length and the number of messages it
//! has published so far on each command topic; the server applies exactly
//! those (topics are separate connections: a command may arrive after the
//! step that follows it), advances the robot and answers with a
//! `sag_msgs/Stepped`: the robot's state and time after the step. Every
//! number crosses as a `float64`, so the run is the simulator's bit for
//! bit. Base goals, which a real Baxter's base does not take, go as
//! `geometry_msgs/Pose2D` on [`RosSettings::base_goal_topic`].

use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use roslibrust::RosMessageType;
use roslibrust::ros1::{NodeHandle, Publisher, Subscriber};
use sag_hal::{ArmSide, ArmState, BaseCommand, RobotDriver, Stepped};

use crate::convert::{
    base_pose_of, command_of, joint_command, joint_state_msg, pose2d, twist, velocity_of,
};
use crate::msg::{baxter_core_msgs, geometry_msgs, sag_msgs, std_msgs};
use crate::{RosError, RosSettings};

fn topic_error(topic: &str, e: impl std::fmt::Display) -> RosError {
    RosError::Topic {
        topic: topic.to_owned(),
        message: e.to_string(),
    }
}

/// The client's side: its command publishers and what the next step sends.
pub(crate) struct Link {
    arms: [Publisher<baxter_core_msgs::JointCommand>; 2],
    twist: Publisher<geometry_msgs::Twist>,
    goal: Publisher<geometry_msgs::Pose2D>,
    step: Publisher<sag_msgs::Step>,
    /// Messages published so far per topic (`seq` and `dt` unused).
    pub(crate) sent: sag_msgs::Step,
    /// The last step asked for.
    pub(crate) seq: u32,
    /// Each arm's whole target (a command may name some joints only).
    targets: [Vec<f64>; 2],
    /// Each arm's target to send with the next step, if commanded.
    pending: [Option<Vec<f64>>; 2],
    /// The base command to send with the next step.
    pub(crate) base: Option<BaseCommand>,
}

impl Link {
    pub(crate) async fn advertise(
        node: &NodeHandle,
        s: &RosSettings,
        arms: [Publisher<baxter_core_msgs::JointCommand>; 2],
        twist: Publisher<geometry_msgs::Twist>,
    ) -> Result<Link, RosError> {
        let goal = node
            .advertise::<geometry_msgs::Pose2D>(&s.base_goal_topic, 10, false)
            .await
            .map_err(|e| topic_error(&s.base_goal_topic, e))?;
        let step = node
            .advertise::<sag_msgs::Step>(&s.step_topic, 10, false)
            .await
            .map_err(|e| topic_error(&s.step_topic, e))?;
        Ok(Link {
            arms,
            twist,
            goal,
            step,
            sent: sag_msgs::Step::default(),
            seq: 0,
            targets: [Vec::new(), Vec::new()],
            pending: [None, None],
            base: None,
        })
    }

    /// The topics of this link nobody listens to yet.
    pub(crate) fn unheard(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (p, name) in [(&self.arms[0], 0), (&self.arms[1], 1)] {
            if !p.has_connected_clients() {
                out.push(format!(
                    "the {} arm's command topic",
                    ["left", "right"][name]
                ));
            }
        }
        if !self.twist.has_connected_clients() {
            out.push("the base's velocity topic".into());
        }
        if !self.goal.has_connected_clients() {
            out.push("the base's goal topic".into());
        }
        if !self.step.has_connected_clients() {
            out.push("the step topic".into());
        }
        out
    }

    /// An arm commanded: joints `idx` to `positions`, the others keep their
    /// target (the measured position before any).
    pub(crate) fn command(
        &mut self,
        side: usize,
        idx: &[usize],
        positions: &[f64],
        measured: &[f64],
    ) {
        if self.targets[side].len() != measured.len() {
            self.targets[side] = measured.to_vec();
        }
        for (&i, &p) in idx.iter().zip(positions) {
            if let Some(t) = self.targets[side].get_mut(i) {
                *t = p;
            }
        }
        self.pending[side] = Some(self.targets[side].clone());
    }

    /// Enabled: the targets are where the arms are; nothing pending.
    pub(crate) fn hold(&mut self, measured: &[ArmState; 2]) {
        for (t, m) in self.targets.iter_mut().zip(measured) {
            t.clone_from(&m.position);
        }
        self.clear();
    }

    /// Disabled or stopped: nothing pending.
    pub(crate) fn clear(&mut self) {
        self.pending = [None, None];
        self.base = None;
    }

    /// Asks for step `seq` of `dt` seconds after what was sent.
    pub(crate) async fn ask(&self, s: &RosSettings, seq: u32, dt: f64) -> Result<(), RosError> {
        let step = sag_msgs::Step {
            seq,
            dt,
            ..self.sent.clone()
        };
        self.step
            .publish(&step)
            .await
            .map_err(|e| topic_error(&s.step_topic, e))
    }

    /// Sends the step's commands, then asks for step `seq`.
    pub(crate) async fn send(
        &mut self,
        s: &RosSettings,
        names: &[Vec<String>; 2],
        seq: u32,
        dt: f64,
    ) -> Result<(), RosError> {
        for side in 0..2 {
            if let Some(q) = self.pending[side].take() {
                self.arms[side]
                    .publish(&joint_command(&names[side], &q))
                    .await
                    .map_err(|e| topic_error(&s.command_topics[side], e))?;
                if side == 0 {
                    self.sent.left += 1;
                } else {
                    self.sent.right += 1;
                }
            }
        }
        match self.base.take() {
            Some(BaseCommand::Velocity(v)) => {
                self.twist
                    .publish(&twist(v))
                    .await
                    .map_err(|e| topic_error(&s.base_topic, e))?;
                self.sent.twist += 1;
            }
            Some(BaseCommand::Goal(g)) => {
                self.goal
                    .publish(&pose2d(g))
                    .await
                    .map_err(|e| topic_error(&s.base_goal_topic, e))?;
                self.sent.goal += 1;
            }
            None => {}
        }
        self.ask(s, seq, dt).await
    }
}

/// What the server has received and not yet applied, per topic.
#[derive(Default)]
struct Inbox {
    enable: VecDeque<bool>,
    stop: VecDeque<()>,
    arms: [VecDeque<baxter_core_msgs::JointCommand>; 2],
    twist: VecDeque<geometry_msgs::Twist>,
    goal: VecDeque<geometry_msgs::Pose2D>,
    /// Received so far per topic (`seq` and `dt` unused).
    received: sag_msgs::Step,
}

impl Inbox {
    fn has(&self, step: &sag_msgs::Step) -> bool {
        let r = &self.received;
        r.enable >= step.enable
            && r.stop >= step.stop
            && r.left >= step.left
            && r.right >= step.right
            && r.twist >= step.twist
            && r.goal >= step.goal
    }
}

/// What a [`LockstepServer`] has done.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ServerStatus {
    /// Steps answered (the state request, step 0, not counted).
    pub steps: u32,
    /// Commands the robot refused and steps that could not be made, in
    /// order (the server goes on, as a robot does).
    pub errors: Vec<String>,
}

fn guard<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // Every update is a plain assignment or push: the data stay usable
    // after a panic elsewhere.
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// A [`Stepped`] robot (sag-sim's `SimBaxter`, say) behind Baxter's ROS
/// topics, in lock step with a [`crate::BaxterDriver`] whose settings say
/// [`RosSettings::lockstep`]: it takes `baxter_core_msgs/JointCommand` on
/// the arms' command topics, `geometry_msgs/Twist` and `Pose2D` for the
/// base, `std_msgs` on the enable and stop topics, and advances the robot
/// when a `sag_msgs/Step` says so (see the module docs). It runs until
/// dropped.
pub struct LockstepServer<D> {
    robot: Arc<Mutex<D>>,
    status: Arc<Mutex<ServerStatus>>,
    _node: NodeHandle,
    // Last: dropping the runtime ends the tasks before the node goes.
    runtime: tokio::runtime::Runtime,
}

impl<D> std::fmt::Debug for LockstepServer<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LockstepServer")
            .field("status", &*guard(&self.status))
            .finish_non_exhaustive()
    }
}

/// Forwards every message of `sub` into the inbox through `put`.
fn pump<T, D>(mut sub: Subscriber<T>, inbox: Arc<Mutex<Inbox>>, put: D)
where
    T: RosMessageType + Send + 'static,
    D: Fn(&mut Inbox, T) + Send + 'static,
{
    tokio::spawn(async move {
        while let Some(msg) = sub.next().await {
            if let Ok(m) = msg {
                put(&mut guard(&inbox), m);
            }
        }
    });
}

impl<D: Stepped + Send + 'static> LockstepServer<D> {
    /// Serves `robot` on the topics of `settings` as node `name`.
    pub fn serve(settings: &RosSettings, name: &str, robot: D) -> Result<Self, RosError> {
        settings.validate()?;
        let runtime = crate::node::runtime(settings)?;
        let robot = Arc::new(Mutex::new(robot));
        let status = Arc::new(Mutex::new(ServerStatus::default()));
        let inbox = Arc::new(Mutex::new(Inbox::default()));
        let s = settings.clone();
        let node = runtime.block_on(async {
            let node = crate::node::node(&s, name).await?;
            macro_rules! sub {
                ($t:ty, $topic:expr) => {
                    node.subscribe::<$t>($topic, 100)
                        .await
                        .map_err(|e| topic_error($topic, e))?
                };
            }
            let [lt, rt] = &s.command_topics;
            pump(
                sub!(baxter_core_msgs::JointCommand, lt),
                inbox.clone(),
                |i, m| {
                    i.arms[0].push_back(m);
                    i.received.left += 1;
                },
            );
            pump(
                sub!(baxter_core_msgs::JointCommand, rt),
                inbox.clone(),
                |i, m| {
                    i.arms[1].push_back(m);
                    i.received.right += 1;
                },
            );
            pump(
                sub!(geometry_msgs::Twist, &s.base_topic),
                inbox.clone(),
                |i, m| {
                    i.twist.push_back(m);
                    i.received.twist += 1;
                },
            );
            pump(
                sub!(geometry_msgs::Pose2D, &s.base_goal_topic),
                inbox.clone(),
                |i, m| {
                    i.goal.push_back(m);
                    i.received.goal += 1;
                },
            );
            pump(
                sub!(std_msgs::Bool, &s.enable_topic),
                inbox.clone(),
                |i, m| {
                    i.enable.push_back(m.data);
                    i.received.enable += 1;
                },
            );
            pump(
                sub!(std_msgs::Empty, &s.stop_topic),
                inbox.clone(),
                |i, _| {
                    i.stop.push_back(());
                    i.received.stop += 1;
                },
            );
            let mut steps = sub!(sag_msgs::Step, &s.step_topic);
            let answers = node
                .advertise::<sag_msgs::Stepped>(&s.stepped_topic, 10, false)
                .await
                .map_err(|e| topic_error(&s.stepped_topic, e))?;
            let (robot, status) = (robot.clone(), status.clone());
            tokio::spawn(async move {
                while let Some(msg) = steps.next().await {
                    let Ok(step) = msg else { continue };
                    // Wait for what the step counts on.
                    let deadline = Instant::now() + Duration::from_secs_f64(s.step_timeout);
                    while !guard(&inbox).has(&step) && Instant::now() < deadline {
                        tokio::time::sleep(Duration::from_micros(100)).await;
                    }
                    let answer = {
                        let mut inbox = guard(&inbox);
                        if !inbox.has(&step) {
                            guard(&status).errors.push(format!(
                                "step {}: its commands did not all arrive within {} s",
                                step.seq, s.step_timeout
                            ));
                            continue;
                        }
                        let mut robot = guard(&robot);
                        let errors = apply(&mut *robot, &mut inbox, &s);
                        let mut st = guard(&status);
                        st.errors.extend(
                            errors
                                .into_iter()
                                .map(|e| format!("step {}: {e}", step.seq)),
                        );
                        if step.dt > 0.0 {
                            if let Err(e) = robot.advance(step.dt) {
                                st.errors.push(format!("step {}: {e}", step.seq));
                                continue;
                            }
                            st.steps += 1;
                        }
                        match robot.state() {
                            Ok(state) => sag_msgs::Stepped {
                                seq: step.seq,
                                t: state.t,
                                joints: joint_state_msg(&state.arms),
                                base: pose2d(state.base),
                                base_velocity: twist(state.base_velocity),
                                enabled: state.enabled,
                                stopped: state.stopped,
                            },
                            Err(e) => {
                                st.errors.push(format!("step {}: state: {e}", step.seq));
                                continue;
                            }
                        }
                    };
                    if let Err(e) = answers.publish(&answer).await {
                        guard(&status)
                            .errors
                            .push(format!("step {}: {e}", step.seq));
                    }
                }
            });
            Ok::<_, RosError>(node)
        })?;
        Ok(LockstepServer {
            robot,
            status,
            _node: node,
            runtime,
        })
    }

    /// What it has done so far.
    pub fn status(&self) -> ServerStatus {
        guard(&self.status).clone()
    }

    /// Calls `f` with the robot (between steps).
    pub fn with_robot<T>(&self, f: impl FnOnce(&mut D) -> T) -> T {
        let _enter = self.runtime.enter();
        f(&mut guard(&self.robot))
    }
}

/// Applies what the inbox holds, in the order a step's commands are made:
/// enable and stop, the arms, the base. Returns what the robot refused.
fn apply<D: RobotDriver>(robot: &mut D, inbox: &mut Inbox, s: &RosSettings) -> Vec<String> {
    let mut errors = Vec::new();
    let mut note = |what: &str, r: Result<(), sag_hal::HalError>| {
        if let Err(e) = r {
            errors.push(format!("{what}: {e}"));
        }
    };
    while let Some(on) = inbox.enable.pop_front() {
        let r = if on { robot.enable() } else { robot.disable() };
        note(&s.enable_topic, r);
    }
    while inbox.stop.pop_front().is_some() {
        note(&s.stop_topic, robot.emergency_stop());
    }
    for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
        let topic = &s.command_topics[i];
        while let Some(m) = inbox.arms[i].pop_front() {
            let r = command_of(&m, side, topic)
                .map_err(sag_hal::HalError::from)
                .and_then(|cmd| robot.command_joints(&cmd));
            note(topic, r);
        }
    }
    while let Some(t) = inbox.twist.pop_front() {
        note(
            &s.base_topic,
            robot.command_base(&BaseCommand::Velocity(velocity_of(&t))),
        );
    }
    while let Some(g) = inbox.goal.pop_front() {
        note(
            &s.base_goal_topic,
            robot.command_base(&BaseCommand::Goal(base_pose_of(&g))),
        );
    }
    errors
}
