//! `sag replay`: agent 2's own grounded arm angles and base pose drive the
//! simulated Baxter through the eq. 13 controller (motion-mimicking mode)
//! behind the safety decorators, with agent 1 as the human. The best case
//! an evaluation compares against: the robot copying the recorded second
//! person. [`track`] runs the same loop for any [`Policy`].

use std::path::Path;
use std::sync::Arc;

use sag_control::{
    ArmSolver, ClarabelSqp, Mode, OtherArm, Request, Scene, Settings, desired_from_arm_angles,
};
use sag_dist::angle_diff;
use sag_hal::{
    ArmSide, BaseCommand, Clock, Heartbeat, Intervention, JointCommand, LimitTable, Pace,
    RobotDriver, RobotGeometry, SafetySettings, SafetyStack, SequenceSource, SharedHuman, SimClock,
    SkeletonSource,
};
use sag_kinematics::{BasePose, Baxter};
use sag_skeleton::clean::{CleanConfig, clean};
use sag_skeleton::grounding::{Grounding, GroundingConfig, ground};
use sag_skeleton::{Joint, Sequence};
use serde::{Deserialize, Serialize};

use crate::faults::{Fault, FaultySource};
use crate::record::{Recorder, RobotRecord, Step, human_record};
use crate::world::{Cup, human_points_or, is_valid};
use crate::{SimBaxter, SimConfig, SimError};

/// How a replay runs.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ReplayOptions {
    /// Control period, seconds (the controller's `dt`).
    pub period: f64,
    /// Skeleton stalls to inject: `(start, length)`, seconds.
    pub stalls: Vec<(f64, f64)>,
    /// The watchdog's timeout, seconds.
    pub timeout: f64,
    /// Controller settings (`d_safe` is also the collision guard's).
    pub settings: Settings,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        ReplayOptions {
            period: 0.05,
            stalls: Vec::new(),
            timeout: 0.2,
            settings: Settings::default(),
        }
    }
}

/// One injected stall and how the robot answered it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StallHeld {
    /// When the stall began, seconds.
    pub at: f64,
    /// How long it lasted, seconds.
    pub duration: f64,
    /// Seconds from the last frame before the stall until every joint and
    /// the base stood still (`null` if they never did during the stall).
    pub held_after: Option<f64>,
}

/// Where a run came closest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Closest {
    /// When, seconds.
    pub t: f64,
    /// The two capsules (robot capsule names; a human one is `human NAME`).
    pub between: [String; 2],
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Mean absolute difference, radians, between the robot's measured
    /// (s0, s1, e0, e1) of both arms and agent 2's grounded angles, over
    /// every step (`null` without an agent 2).
    pub mean_joint_angle_difference: Option<f64>,
    /// Smallest clearance seen, metres: each arm against the rest of the
    /// robot and the human, measured at every step.
    pub min_clearance: f64,
    /// When and between which capsules the smallest clearance was seen.
    pub min_clearance_at: Option<Closest>,
    /// Interventions of the position and velocity limiters.
    pub limit_interventions: usize,
    /// Interventions of the collision guard.
    pub collision_interventions: usize,
    /// Interventions of the watchdog (holds and resumptions).
    pub watchdog_interventions: usize,
    /// Simulation steps recorded.
    pub steps: usize,
    /// Seconds simulated.
    pub duration: f64,
    /// Each injected stall.
    pub stalls_held: Vec<StallHeld>,
    /// Whether a robot hand took the cup (`null` without one).
    #[serde(default)]
    pub cup_taken: Option<bool>,
    /// The recording replayed.
    pub source: String,
}

/// What a replay produced, in memory.
#[derive(Debug, Clone)]
pub struct Replay {
    /// The summary.
    pub summary: Summary,
    /// Every step.
    pub steps: Vec<Step>,
}

/// What a [`Policy`] asks of one arm at a control tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmPlan {
    /// Desired `(s0, s1, e0, e1)` (wrists 0), or `None` for the neutral
    /// pose.
    pub angles: Option<[f64; 4]>,
    /// Eq. 13's weights.
    pub mode: Mode,
    /// A desired hand position, world frame (hand-moving mode).
    pub hand: Option<glam::DVec3>,
    /// Agent 1's hand (0 left, 1 right) this arm's hand may touch: the
    /// pair (and the hand with that forearm) is exempt from `d_safe` for
    /// the controller and the collision guard, as Alg. 1's hand-moving arms
    /// are. `None`: every pair keeps `d_safe`.
    pub touch: Option<usize>,
}

impl ArmPlan {
    /// The neutral pose, held still: what a policy asks of an arm it has
    /// nothing for yet.
    pub const NEUTRAL: ArmPlan = ArmPlan {
        angles: None,
        mode: Mode::Static,
        hand: None,
        touch: None,
    };
}

/// What a [`Policy`] asks of the robot at a control tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackPlan {
    /// Where the base should go.
    pub base: BasePose,
    /// `[left, right]`.
    pub arms: [ArmPlan; 2],
}

impl TrackPlan {
    /// The base sent to `base`, both arms [`ArmPlan::NEUTRAL`].
    pub fn hold(base: BasePose) -> Self {
        TrackPlan {
            base,
            arms: [ArmPlan::NEUTRAL; 2],
        }
    }
}

/// A robot behaviour that [`track`] executes through eq. 13 and the
/// safety decorators: at every control tick it says where the base goes
/// and what each arm should do, from the time and the human as last seen.
/// Agent 2's recorded motion ([`replay`]) is one; the evaluation's
/// reference methods are others.
pub trait Policy {
    /// Where the base stands at the start.
    fn start(&self) -> BasePose;
    /// The plan at `t` seconds from the start, the human as last seen
    /// (`None` before the first valid frame).
    fn plan(&mut self, t: f64, human: Option<&sag_hal::HumanFrame>) -> Result<TrackPlan, SimError>;
}

/// Agent 2's own grounded base pose and arm angles, frame by frame
/// (motion mimicking); without an agent 2, the neutral pose 1.2 m from
/// agent 1 ([`standby_pose`]).
#[derive(Debug, Clone)]
pub struct Agent2Policy {
    seq: Sequence,
    g: Option<Grounding>,
    standby: BasePose,
}

impl Agent2Policy {
    /// The policy of `seq`'s agent 2.
    pub fn new(seq: &Sequence) -> Result<Self, SimError> {
        Ok(Agent2Policy {
            seq: seq.clone(),
            g: agent2_grounding(seq)?,
            standby: standby_pose(seq)?,
        })
    }

    fn base_of(&self, k: usize) -> BasePose {
        match &self.g {
            Some(g) => {
                let b = g.agent2[k].base;
                BasePose {
                    x: b.origin.x,
                    y: b.origin.y,
                    yaw: b.yaw,
                }
            }
            None => self.standby,
        }
    }
}

impl Policy for Agent2Policy {
    fn start(&self) -> BasePose {
        self.base_of(0)
    }

    fn plan(&mut self, t: f64, _: Option<&sag_hal::HumanFrame>) -> Result<TrackPlan, SimError> {
        let k = frame_at(&self.seq, t);
        let arm = |i: usize| match &self.g {
            Some(g) => ArmPlan {
                angles: Some(g.agent2[k].angles[i]),
                mode: Mode::MotionMimicking,
                hand: None,
                touch: None,
            },
            None => ArmPlan::NEUTRAL,
        };
        Ok(TrackPlan {
            base: self.base_of(k),
            arms: [arm(0), arm(1)],
        })
    }
}

/// Runs the replay and writes `recording.jsonl` into `out` as it goes
/// (pictures are [`crate::render`]'s): [`track`] of [`Agent2Policy`].
pub fn replay(seq: &Sequence, opts: &ReplayOptions, out: &Path) -> Result<Replay, SimError> {
    if seq.is_empty() {
        return Err(SimError::Input(format!("{}: no frames", seq.meta.name)));
    }
    let mut policy = Agent2Policy::new(seq)?;
    track(seq, &mut policy, opts, out)
}

/// Executes `policy` against agent 1 of `seq` (the human, through the
/// recording's timing) in the simulator: every control period eq. 13 for
/// each arm towards what the policy asks, the base sent to its goal, all
/// behind the safety decorators; `recording.jsonl` is written into `out`
/// as it goes. The summary compares the robot with agent 2 when `seq` has
/// one, whatever the policy.
pub fn track(
    seq: &Sequence,
    policy: &mut dyn Policy,
    opts: &ReplayOptions,
    out: &Path,
) -> Result<Replay, SimError> {
    if !(opts.period > 0.0) || !opts.period.is_finite() {
        return Err(SimError::Input(
            "the control period must be positive".into(),
        ));
    }
    if seq.is_empty() {
        return Err(SimError::Input(format!("{}: no frames", seq.meta.name)));
    }
    // Agent 2, for the comparison (none when it cannot be grounded whole:
    // the run goes on without one).
    let g = agent2_grounding(seq).ok().flatten();
    let frame_at = |t: f64| frame_at(seq, t);
    let angles_of =
        |k: usize, arm: usize| -> Option<[f64; 4]> { g.as_ref().map(|g| g.agent2[k].angles[arm]) };

    let b = Baxter::load()?;
    let geometry = RobotGeometry::baxter(&b)?;
    let clock = Arc::new(SimClock::starting_at(0.0));
    let mut sim = SimBaxter::new(&b, policy.start(), clock.clone(), SimConfig::default());
    let arms = start_arms(g.as_ref(), &geometry, opts.settings.d_safe + START_MARGIN)?;
    for side in ArmSide::BOTH {
        sim.set_arm(side, &arms[side.index()]);
    }
    let limits = LimitTable::from_chains(&[&b.left, &b.right]);
    let heartbeat = Heartbeat::new();
    let human = SharedHuman::new();
    let mut robot = SafetyStack::new(
        sim,
        geometry.clone(),
        limits,
        human.clone(),
        heartbeat.clone(),
        clock.clone(),
        SafetySettings::new(opts.settings.d_safe, opts.period).with_timeout(opts.timeout),
    );
    let faults = opts
        .stalls
        .iter()
        .map(|&(at, duration)| Fault::Stall { at, duration })
        .collect();
    let mut source = FaultySource::new(
        SequenceSource::new(seq.clone(), Pace::RealTime, 0.0),
        faults,
    );
    let mut solver = ClarabelSqp::new(opts.settings);
    let disabled = &geometry.disabled;
    let mut recorder = Recorder::create(&out.join("recording.jsonl"))?;
    let mut steps = Vec::new();
    let mut cup = seq
        .object
        .as_ref()
        .and_then(|o| o.iter().flatten().next().copied())
        .map(Cup::new);
    let mut latest = None;
    let mut diff_sum = 0.0;
    let mut diff_n = 0usize;
    let mut min_clearance = f64::INFINITY;
    let mut closest = None;
    let mut stalls: Vec<StallHeld> = opts
        .stalls
        .iter()
        .map(|&(at, duration)| StallHeld {
            at,
            duration,
            held_after: None,
        })
        .collect();
    let duration = source.inner.duration();
    let n_steps = (duration / opts.period).floor() as usize + 1;
    for _ in 0..n_steps {
        let t = clock.now();
        // The human.
        while let Some(f) = source.poll(t)? {
            if !is_valid(&f.skeleton) {
                continue;
            }
            if let Some(p) = human_points_or(&f.skeleton, human.get().as_ref()) {
                heartbeat.beat(f.t);
                human.set(Some(p));
                latest = Some(f);
            }
        }
        let state = robot.state()?;
        let k = frame_at(t);
        let plan = policy.plan(t, latest.as_ref())?;
        // The contacts the plan allows, for the controller and the guard.
        let mut contacts: Vec<(String, String)> = Vec::new();
        for (i, ask) in plan.arms.iter().enumerate() {
            if let (Some(h), Some(hand)) = (ask.touch, geometry.arms[i].names().last()) {
                let side = if h == 0 { "left" } else { "right" };
                contacts.push((hand.to_owned(), format!("human_{side}_hand")));
                contacts.push((hand.to_owned(), format!("human_{side}_forearm")));
            }
        }
        // Measured under the contacts the robot moved with.
        let allowed = human.contacts();
        human.allow_contact(contacts.clone());
        // The arms: the policy's angles through eq. 13.
        let q = [
            geometry.arm_q(&state, ArmSide::Left)?,
            geometry.arm_q(&state, ArmSide::Right)?,
        ];
        let all = b.capsules(&q[0], &q[1])?;
        let human_caps = human
            .get()
            .map(|h| geometry.human_in_base(&h, &state.base))
            .unwrap_or_default();
        // Eq. 13's theta_prev is the previous command: the targets the robot
        // last received, after the decorators (the measured joints lag them
        // by the servo's time constant).
        let commanded: [Vec<f64>; 2] = {
            let sim = robot.driver();
            ArmSide::BOTH.map(|s| sim.commanded(s).1.to_vec())
        };
        let to_base = state.base.to_pose(geometry.height).inverse();
        // Where each arm is going: the left arm's way is checked against
        // the right on its way to its last command, the right's against
        // the left on its way to the one just sent, after the decorators
        // (as the guard checks them).
        let mut going = commanded.clone();
        for side in ArmSide::BOTH {
            let i = side.index();
            let (chain, arm) = if side == ArmSide::Left {
                (&b.left, &b.left_capsules)
            } else {
                (&b.right, &b.right_capsules)
            };
            let mut scene = Scene::for_arm(&all, arm, disabled, human_caps.clone());
            scene.skip.extend(contacts.iter().cloned());
            let ask = plan.arms[i];
            let desired = ask.angles.map_or(crate::NEUTRAL, desired_from_arm_angles);
            let hand_target = ask.hand.map(|h| to_base.apply(h));
            let req = Request {
                chain,
                arm,
                previous: &commanded[i],
                desired: &desired,
                measured: Some(&q[i]),
                other: Some(OtherArm {
                    chain: &geometry.chains[1 - i],
                    arm: &geometry.arms[1 - i],
                    from: &q[1 - i],
                    to: &going[1 - i],
                }),
                hand_target,
                weights: ask.mode.weights(),
                dt: opts.period,
            };
            let cmd = solver.solve(&req, &scene);
            robot.command_joints(&JointCommand::new(side, chain.joint_names(), &cmd.q))?;
            going[i] = robot.driver().commanded(side).1.to_vec();
        }
        robot.command_base(&BaseCommand::Goal(plan.base))?;
        robot.tick(t)?;
        // What happened.
        // Commands move the robot only in `advance`: `state`, `q` and the
        // human's capsules read above still hold.
        let mut interventions: Vec<Intervention> = Vec::new();
        robot.drain_interventions(&mut interventions);
        if let Some((d, a, c)) =
            geometry.closest_allowing([&q[0], &q[1]], &ArmSide::BOTH, &human_caps, &allowed)?
            && d < min_clearance
        {
            min_clearance = d;
            closest = Some(Closest { t, between: [a, c] });
        }
        for i in 0..2 {
            if let Some(a) = angles_of(k, i) {
                for j in 0..4 {
                    diff_sum += angle_diff(q[i][j], a[j]).abs();
                    diff_n += 1;
                }
            }
        }
        let hands = [
            b.left
                .tip_position_world(&q[0], &state.base, geometry.height)?,
            b.right
                .tip_position_world(&q[1], &state.base, geometry.height)?,
        ];
        let cup_at = cup.as_mut().map(|c| {
            let seen = latest.as_ref().and_then(|f: &sag_hal::HumanFrame| f.object);
            c.update(t, seen, hands).to_array()
        });
        let step = Step {
            t,
            robot: RobotRecord::of(&state, robot.driver()),
            human: human_record(latest.as_ref()),
            human_t: latest.as_ref().map(|h| h.t),
            cup: cup_at,
            interventions,
            choice: None,
        };
        recorder.push(&step)?;
        steps.push(step);
        // Servo step by servo step, so that a hold is timed to the step the
        // robot stood still in.
        let sim = robot.driver_mut();
        let substeps = (opts.period * SimConfig::default().servo_rate)
            .ceil()
            .max(1.0) as usize;
        for _ in 0..substeps {
            sim.advance(opts.period / substeps as f64);
            let now = clock.now();
            let waiting: Vec<&mut StallHeld> = stalls
                .iter_mut()
                .filter(|s| s.held_after.is_none() && now > s.at && now < s.at + s.duration)
                .collect();
            if waiting.is_empty() {
                continue;
            }
            let st = sim.state()?;
            let still = st
                .arms
                .iter()
                .all(|a| a.velocity.iter().all(|v| v.abs() < 1e-9))
                && st.base_velocity.vx.hypot(st.base_velocity.vy) < 1e-9
                && st.base_velocity.wz.abs() < 1e-9;
            if still {
                for s in waiting {
                    let last = heartbeat.last().unwrap_or(s.at).min(s.at);
                    s.held_after = Some(now - last);
                }
            }
        }
    }
    recorder.finish()?;
    let count = |by: &[&str]| {
        steps
            .iter()
            .flat_map(|s| &s.interventions)
            .filter(|i| by.contains(&i.by.as_str()))
            .count()
    };
    let summary = Summary {
        mean_joint_angle_difference: (diff_n > 0).then(|| diff_sum / diff_n as f64),
        min_clearance,
        min_clearance_at: closest,
        limit_interventions: count(&["position_limit", "velocity_limit"]),
        collision_interventions: count(&["collision_guard"]),
        watchdog_interventions: count(&["watchdog"]),
        steps: steps.len(),
        duration: clock.now(),
        stalls_held: stalls,
        cup_taken: cup
            .as_ref()
            .map(|c| matches!(c.holder, crate::world::CupHolder::Robot(..))),
        source: seq.meta.name.clone(),
    };
    Ok(Replay { summary, steps })
}

/// Metres beyond `d_safe` that [`track`]'s first arm pose keeps from the
/// robot's own body: as `sag run`'s (its planning margin, 0.02, and a
/// centimetre), so that every method starts from the same pose.
pub const START_MARGIN: f64 = 0.03;

/// Where a run's arms start (Sec. VIII gives every method the first two
/// frames of both agents): agent 2's first grounded angles, wrists at 0,
/// when `g` has them, else [`crate::NEUTRAL`]; if that pose comes closer
/// than `clearance` to the robot's own body, the furthest point on the
/// straight line from [`crate::NEUTRAL`] towards it that does not (a
/// person's hanging arms put Baxter's hands into its pedestal).
pub fn start_arms(
    g: Option<&Grounding>,
    geometry: &RobotGeometry,
    clearance: f64,
) -> Result<[[f64; 7]; 2], SimError> {
    let arms = match g.and_then(|g| g.agent2.first()) {
        Some(a2) => ArmSide::BOTH.map(|s| desired_from_arm_angles(a2.angles[s.index()])),
        None => return Ok([crate::NEUTRAL; 2]),
    };
    let at = |alpha: f64| -> [[f64; 7]; 2] {
        arms.map(|q| {
            std::array::from_fn(|k| crate::NEUTRAL[k] + alpha * (q[k] - crate::NEUTRAL[k]))
        })
    };
    let clear = |alpha: f64| -> Result<f64, SimError> {
        let q = at(alpha);
        Ok(geometry.clearance([&q[0], &q[1]], &ArmSide::BOTH, &[])?)
    };
    if clear(1.0)? >= clearance {
        return Ok(arms);
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..20 {
        let mid = 0.5 * (lo + hi);
        if clear(mid)? >= clearance {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(at(lo))
}

/// The motion grounding of a recording (cleaned first) when it has an
/// agent 2, `None` when it has not: what a run compares the robot with.
pub fn agent2_grounding(seq: &Sequence) -> Result<Option<Grounding>, SimError> {
    let has_agent2 = seq
        .agent2
        .iter()
        .any(|s| s.joints.iter().any(|j| j.tracking.is_present()));
    if !has_agent2 {
        return Ok(None);
    }
    let mut cleaned = seq.clone();
    clean(&mut cleaned, &CleanConfig::default())
        .map_err(|e| SimError::Input(format!("{}: {e}", seq.meta.name)))?;
    ground(&cleaned, &GroundingConfig::default())
        .map(Some)
        .map_err(|e| SimError::Input(format!("{}: {e}", seq.meta.name)))
}

/// The index of the frame of `seq` shown at `t` seconds from its start
/// (the last one at or before `t`).
pub fn frame_at(seq: &Sequence, t: f64) -> usize {
    let t0 = seq.timestamps.first().copied().unwrap_or(0.0);
    let k = seq.timestamps.partition_point(|&s| s - t0 <= t + 1e-9);
    k.saturating_sub(1).min(seq.len().saturating_sub(1))
}

/// Where the robot stands without an agent 2: 1.2 m from agent 1's first
/// pelvis towards the sensor (the world origin), facing agent 1.
pub fn standby_pose(seq: &Sequence) -> Result<BasePose, SimError> {
    let pelvis = seq
        .agent1
        .iter()
        .find_map(|s| s.get(Joint::SpineBase).or_else(|| s.get(Joint::SpineMid)))
        .filter(|p| p.is_finite())
        .ok_or_else(|| SimError::Input(format!("{}: agent 1 is never seen", seq.meta.name)))?;
    let to_sensor = glam::DVec2::new(-pelvis.x, -pelvis.y);
    let dir = if to_sensor.length() > 1e-6 {
        to_sensor.normalize()
    } else {
        glam::DVec2::NEG_X
    };
    let at = glam::DVec2::new(pelvis.x, pelvis.y) + 1.2 * dir;
    Ok(BasePose {
        x: at.x,
        y: at.y,
        yaw: (-dir.y).atan2(-dir.x),
    })
}
