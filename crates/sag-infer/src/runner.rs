//! The loop around Alg. 1: frames from a [`SkeletonSource`], decisions at
//! the inference rate, eq. 13 at the control rate, commands to a
//! [`RobotDriver`] (give it a [`sag_hal::SafetyStack`]).

use glam::DVec3;
use rand::Rng;
use sag_control::ArmSolver;
use sag_hal::{
    ArmSide, BaseCommand, Clock, HalError, Heartbeat, HumanFrame, Intervention, JointCommand,
    RobotDriver, RobotGeometry, SharedHuman, SkeletonSource, human_points_or, is_valid,
};
use sag_skeleton::grounding::{AgentFrame, GroundingConfig, OnlineGrounder};

use crate::InferError;
use crate::parse::robot_frame;
use crate::status::RobotStatus;
use crate::step::{Choice, Inference, InferenceConfig, Observation, Outcome, Plan, RobotNow};

/// The loop's settings.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct RunnerConfig {
    /// Decisions (Alg. 1 steps) per second; the paper's 5 by default.
    pub rate: f64,
    /// The step's settings; its `period` is the control period (eq. 13
    /// runs every period, for the decided pair between decisions).
    pub inference: InferenceConfig,
    /// How agent 1 is grounded.
    pub grounding: GroundingConfig,
    /// A contact that ends stays exempt from `d_safe` until its two
    /// capsules are this far apart, metres.
    pub release_distance: f64,
}

impl Default for RunnerConfig {
    fn default() -> Self {
        RunnerConfig {
            rate: 5.0,
            inference: InferenceConfig::default(),
            grounding: GroundingConfig::default(),
            release_distance: 0.1,
        }
    }
}

/// What one control tick did.
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    /// When, seconds.
    pub t: f64,
    /// At a decision: what Alg. 1 chose.
    pub choice: Option<Choice>,
    /// At a decision that acted: the status sampled for the chosen pair
    /// (the base pose, each arm's desired angles, hand and mode), what a
    /// planner of its own (the evaluation's B2) can execute instead.
    pub status: Option<RobotStatus>,
    /// At a decision that acted: the (robot capsule, human capsule) pairs
    /// it allowed to touch.
    pub contacts: Vec<(String, String)>,
    /// At a decision that held the robot: why.
    pub hold: Option<String>,
    /// At a decision: its wall-clock time, seconds.
    pub step_seconds: Option<f64>,
    /// The latest human frame.
    pub human: Option<HumanFrame>,
    /// What the safety decorators changed.
    pub interventions: Vec<Intervention>,
}

/// Alg. 1 in a loop.
#[derive(Debug, Clone)]
pub struct Runner<S> {
    inference: Inference<S>,
    /// The inference's robot geometry, kept here once so that a tick need
    /// not copy it to read it while the inference is borrowed mutably.
    geometry: RobotGeometry,
    cfg: RunnerConfig,
    grounder: OnlineGrounder,
    human: SharedHuman,
    heartbeat: Heartbeat,
    latest: Option<HumanFrame>,
    agent1: Option<AgentFrame>,
    /// Agent 1's frames before initialisation, `(t, frame, object)`.
    first: Vec<(f64, AgentFrame, Option<DVec3>)>,
    agent2: Option<[AgentFrame; 2]>,
    plan: Option<Plan>,
    next_decision: f64,
    last_observed: f64,
    commanded: Option<[Vec<f64>; 2]>,
}

impl<S: ArmSolver> Runner<S> {
    /// A loop around `inference`.
    pub fn new(inference: Inference<S>, cfg: RunnerConfig) -> Result<Self, InferError> {
        if !(cfg.rate > 0.0) || !cfg.rate.is_finite() {
            return Err(InferError::Setting("the decision rate must be positive"));
        }
        let grounder = OnlineGrounder::new(1, cfg.grounding.clone());
        Ok(Runner {
            geometry: inference.geometry().clone(),
            inference,
            cfg,
            grounder,
            human: SharedHuman::new(),
            heartbeat: Heartbeat::new(),
            latest: None,
            agent1: None,
            first: Vec::new(),
            agent2: None,
            plan: None,
            next_decision: f64::NEG_INFINITY,
            last_observed: f64::NEG_INFINITY,
            commanded: None,
        })
    }

    /// A loop around `inference` that shares the human and the heartbeat
    /// another loop hands out (several grammars' loops behind one safety
    /// stack, as [`crate::Chooser`] has them).
    pub fn sharing(
        inference: Inference<S>,
        cfg: RunnerConfig,
        human: SharedHuman,
        heartbeat: Heartbeat,
    ) -> Result<Self, InferError> {
        let mut r = Runner::new(inference, cfg)?;
        r.human = human;
        r.heartbeat = heartbeat;
        Ok(r)
    }

    /// Reads every frame `source` has due at `t` into the loop (the human,
    /// agent 1's parse; `PG(T0)` as soon as two frames are in, from
    /// `robot`'s state when agent 2's frames were not given) without
    /// deciding or commanding anything: what a loop that is not acting does
    /// to keep up. What it keeps does not grow with the wait.
    pub fn observe(
        &mut self,
        t: f64,
        source: &mut dyn SkeletonSource,
        robot: &mut dyn RobotDriver,
    ) -> Result<(), InferError> {
        self.read(t, source)?;
        if !self.inference.is_initialised() && self.first.len() >= 2 {
            let state = robot.state()?;
            let measured = self.measured(&state)?;
            self.initialise(&state, &measured)?;
        }
        Ok(())
    }

    /// `[left, right]` joint positions of `state`, chain order.
    fn measured(&self, state: &sag_hal::RobotState) -> Result<[Vec<f64>; 2], InferError> {
        Ok([
            self.geometry.arm_q(state, ArmSide::Left)?,
            self.geometry.arm_q(state, ArmSide::Right)?,
        ])
    }

    /// `PG(T0)` from the first two frames of agent 1 and agent 2's (given,
    /// or the robot's own state for both), then the frames read since.
    fn initialise(
        &mut self,
        state: &sag_hal::RobotState,
        measured: &[Vec<f64>; 2],
    ) -> Result<(), InferError> {
        let (f0, f1) = (self.first[0], self.first[1]);
        let agent2 = match self.agent2 {
            Some(a) => a,
            None => {
                let own = robot_frame(
                    &self.geometry,
                    [&measured[0], &measured[1]],
                    &state.base,
                    &state.base,
                )?;
                [own, own]
            }
        };
        self.inference
            .initialise([f0.0, f1.0], [f0.1, f1.1], agent2, [f0.2, f1.2]);
        for &(ft, a1, _) in &self.first[2..] {
            self.inference.observe(ft, a1);
        }
        self.first.clear();
        Ok(())
    }

    /// Forgets what the loop last commanded and planned, so that its next
    /// tick starts from the robot as measured (a loop taking over from
    /// another, or from a hold of its own long ago).
    pub fn resume(&mut self) {
        self.commanded = None;
        self.plan = None;
        self.next_decision = f64::NEG_INFINITY;
    }

    /// The human the loop sees: give it to the [`sag_hal::CollisionGuard`].
    pub fn human(&self) -> SharedHuman {
        self.human.clone()
    }

    /// The skeleton stream's heartbeat: give it to the [`sag_hal::Watchdog`].
    pub fn heartbeat(&self) -> Heartbeat {
        self.heartbeat.clone()
    }

    /// The inference inside.
    pub fn inference(&self) -> &Inference<S> {
        &self.inference
    }

    /// The settings.
    pub fn config(&self) -> &RunnerConfig {
        &self.cfg
    }

    /// The control period, seconds.
    pub fn period(&self) -> f64 {
        self.cfg.inference.period
    }

    /// Gives agent 2's first two frames (Sec. VIII's initialisation from a
    /// recording). Without them the robot's own state stands for both.
    pub fn give_agent2(&mut self, frames: [AgentFrame; 2]) {
        self.agent2 = Some(frames);
    }

    /// One control tick at `t`: reads every frame due, decides if a
    /// decision is due, commands both arms and the base, ticks the driver.
    pub fn tick<R: Rng + ?Sized>(
        &mut self,
        t: f64,
        source: &mut dyn SkeletonSource,
        robot: &mut dyn RobotDriver,
        rng: &mut R,
    ) -> Result<Tick, InferError> {
        self.read(t, source)?;
        let state = robot.state()?;
        let measured = self.measured(&state)?;
        if !self.inference.is_initialised() && self.first.len() >= 2 {
            self.initialise(&state, &measured)?;
        }
        let geometry = &self.geometry;
        let commanded = self.commanded.clone().unwrap_or_else(|| measured.clone());
        let now = RobotNow {
            base: state.base,
            measured: measured.clone(),
            commanded,
        };
        let mut out = Tick {
            t,
            choice: None,
            status: None,
            contacts: Vec::new(),
            hold: None,
            step_seconds: None,
            human: self.latest.clone(),
            interventions: Vec::new(),
        };
        let obs = self.agent1.map(|a| Observation {
            t,
            agent1: a,
            object: self.latest.as_ref().and_then(|f| f.object),
            body: self.human.get(),
        });
        // Contacts that were allowed and have not parted yet.
        let releasing = self.releasing(&measured, &state.base);
        self.inference.set_releasing(releasing.clone());
        let period = 1.0 / self.cfg.rate;
        let target: Option<([Vec<f64>; 2], sag_kinematics::BasePose)> = if t + 1e-9
            >= self.next_decision
        {
            self.next_decision = if self.next_decision.is_finite() {
                (self.next_decision + period).max(t + 0.5 * period)
            } else {
                t + period
            };
            let started = std::time::Instant::now();
            let outcome = match &obs {
                Some(o) if self.inference.is_initialised() => self.inference.step(o, &now, rng)?,
                _ => Outcome::Hold("waiting for the first two frames of the human".into()),
            };
            out.step_seconds = Some(started.elapsed().as_secs_f64());
            match outcome {
                Outcome::Act(plan) => {
                    out.choice = Some(plan.choice.clone());
                    out.status = Some(plan.status);
                    out.contacts = plan.contacts.clone();
                    self.human.allow_contact(plan.contacts.clone());
                    let q = plan.q.clone();
                    let base = plan.status.base;
                    self.plan = Some(*plan);
                    Some((q, base))
                }
                Outcome::Hold(why) => {
                    out.hold = Some(why);
                    self.plan = None;
                    self.human.allow_contact(releasing);
                    None
                }
            }
        } else {
            match (&self.plan, &obs) {
                (Some(plan), Some(o)) => {
                    let q = self.inference.track(plan, o, &now);
                    Some((q, plan.status.base))
                }
                _ => None,
            }
        };
        let (q, base) = match target {
            Some(x) => (x.0, BaseCommand::Goal(x.1)),
            None => (
                measured.clone(),
                BaseCommand::Velocity(sag_hal::BaseVelocity::ZERO),
            ),
        };
        for side in ArmSide::BOTH {
            let i = side.index();
            robot.command_joints(&JointCommand::new(
                side,
                geometry.chains[i].joint_names(),
                &q[i],
            ))?;
        }
        robot.command_base(&base)?;
        robot.tick(t)?;
        robot.drain_interventions(&mut out.interventions);
        // Eq. 13's theta_prev: what the robot was sent, after every
        // decorator (a target the guard shortened is where the arm goes, so
        // the next box is around it, not around a target it never got).
        let mut sent = q;
        for iv in &out.interventions {
            let Some(v) = iv.sent else { continue };
            for (i, chain) in geometry.chains.iter().enumerate() {
                if let Some(k) = chain.joint_names().iter().position(|n| n == &iv.what) {
                    sent[i][k] = v;
                }
            }
        }
        self.commanded = Some(sent);
        Ok(out)
    }

    /// The pairs allowed to touch now that are still closer than the
    /// release distance.
    fn releasing(
        &self,
        q: &[Vec<f64>; 2],
        base: &sag_kinematics::BasePose,
    ) -> Vec<(String, String)> {
        let allowed = self.human.contacts();
        let Some(body) = self.human.get() else {
            return Vec::new();
        };
        if allowed.is_empty() {
            return allowed;
        }
        let geometry = &self.geometry;
        let robot = geometry
            .collision
            .capsules(&[(&geometry.chains[0], &q[0]), (&geometry.chains[1], &q[1])])
            .unwrap_or_default();
        let human = geometry.human_in_base(&body, base);
        allowed
            .into_iter()
            .filter(|(r, h)| {
                let a = robot.iter().find(|c| &c.name == r);
                let b = human.iter().find(|c| &c.name == h);
                matches!((a, b), (Some(a), Some(b)) if a.distance(b).0 < self.cfg.release_distance)
            })
            .collect()
    }

    /// Reads every frame due at `t`: the human for the guard and the
    /// watchdog, agent 1's grounding, the recogniser (at most at the
    /// grammar's frame rate).
    fn read(&mut self, t: f64, source: &mut dyn SkeletonSource) -> Result<(), HalError> {
        let fps = self.inference.grammar().provenance.frame_rate_or_default();
        while let Some(f) = source.poll(t)? {
            if !is_valid(&f.skeleton) {
                continue;
            }
            let previous = self.human.get();
            let Some(points) = human_points_or(&f.skeleton, previous.as_ref()) else {
                continue;
            };
            self.heartbeat.beat(f.t);
            self.human.set(Some(points));
            // A frame the grounding cannot use (a joint missing) still
            // places the human; it only does not enter the parse.
            if let Ok(a1) = self.grounder.push(f.t, &f.skeleton) {
                self.agent1 = Some(a1);
                if f.t - self.last_observed >= 0.9 / fps {
                    self.last_observed = f.t;
                    if self.inference.is_initialised() {
                        self.inference.observe(f.t, a1);
                    } else {
                        self.first.push((f.t, a1, f.object));
                    }
                }
            }
            self.latest = Some(f);
        }
        Ok(())
    }
}

/// Runs the loop in real time on `clock` until the source is finished (or
/// `until`, seconds, if given), calling `on_tick` after every tick; it stops
/// early when `on_tick` returns false. For hardware; a simulator advances
/// its own time (see `sag-run`).
pub fn run<S: ArmSolver, R: Rng + ?Sized>(
    runner: &mut Runner<S>,
    source: &mut dyn SkeletonSource,
    robot: &mut dyn RobotDriver,
    clock: &dyn Clock,
    until: Option<f64>,
    rng: &mut R,
    mut on_tick: impl FnMut(&Tick) -> bool,
) -> Result<(), InferError> {
    let period = runner.period();
    let mut t = clock.now();
    loop {
        let tick = runner.tick(t, source, robot, rng)?;
        if !on_tick(&tick) || source.is_finished() || until.is_some_and(|u| t >= u) {
            return Ok(());
        }
        t += period;
        clock.sleep_until(t);
    }
}
