//! # sag-run: Alg. 1 in the simulator, measured
//!
//! A learned grammar, a recorded human (agent 1 of a sequence) and the
//! simulated Baxter of `sag-sim` behind the safety decorators of `sag-hal`
//! ([`sag_hal::SafetyStack`]), driven by the loop of `sag-infer`
//! ([`sag_infer::Runner`]): what `sag run` and the example binaries do. The
//! robot starts where the recording's agent 2 starts (Sec. VIII: the first
//! two frames of both agents are given), or 1.2 m in front of agent 1 when
//! the recording has no agent 2. [`run_in_sim`] returns every step and a
//! [`RunSummary`]: whether the interaction's purpose was reached (contact
//! for approaching and holding, the cup taken for Hand Over), the mean
//! joint-angle difference to agent 2, the smallest clearance, the
//! decorators' interventions and the decision times.
//!
//! Depends on: `sag-infer` (Alg. 1), `sag-sim` (the robot, the cup, the
//! recorder, the pictures), `sag-hal`, `sag-aog`, `sag-skeleton`,
//! `sag-control`, `sag-kinematics`, `rand_xoshiro` (the portable seeded
//! generator), `serde`.
//! Must never depend on: a middleware or a learner (`sag-learn`): it runs
//! a grammar, it does not make one.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use glam::DVec3;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_aog::{Grammar, Relation, Target};
use sag_control::ClarabelSqp;
use sag_hal::{
    ArmSide, Clock, Intervention, LimitTable, Pace, RobotDriver, RobotGeometry, SafetySettings,
    SafetyStack, SequenceSource, SimClock,
};
use sag_infer::{Inference, Runner, RunnerConfig, Tick};
use sag_kinematics::{BasePose, Baxter};
use sag_sim::record::{Recorder, RobotRecord, Step, human_record};
use sag_sim::replay::{Closest, agent2_grounding, frame_at, standby_pose, start_arms};
use sag_sim::world::Cup;
use sag_sim::{SimBaxter, SimConfig, render};
use sag_skeleton::{Joint, Sequence};
use serde::{Deserialize, Serialize};

mod choose;
mod dwell;
mod live;
pub use choose::{ChoosingSummary, run_choosing};
pub use live::{LiveSummary, run_live, run_stepped};

/// What can go wrong.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The input cannot drive a run.
    #[error("{0}")]
    Input(String),
    /// Inference failed.
    #[error(transparent)]
    Infer(#[from] sag_infer::InferError),
    /// The simulator, its recorder or its pictures failed.
    #[error(transparent)]
    Sim(#[from] sag_sim::SimError),
    /// The hardware traits failed.
    #[error(transparent)]
    Hal(#[from] sag_hal::HalError),
    /// A file could not be written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What happened.
        message: String,
    },
}

/// How a run goes.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct RunOptions {
    /// The loop's settings (decision rate, control period, samples, ...).
    pub runner: RunnerConfig,
    /// The seed of the status sampler (Xoshiro256PlusPlus).
    pub seed: u64,
    /// Metres the controller keeps beyond the collision guard's `d_safe`
    /// (`runner.inference.settings.d_safe`), so that the guard, which
    /// checks the path the servo takes, is a safety net rather than a
    /// second controller.
    pub planning_margin: f64,
    /// Metres the collision guard keeps beyond `d_safe`: it checks the
    /// straight paths of the arms and the base one at a time, and the
    /// robot follows neither exactly (the servo's speed limits bend the
    /// arm's path, and the base moves while the arms do), so the guard
    /// stops short of `d_safe` by this much. Less than `planning_margin`,
    /// so that the guard catches what the controller misjudges and leaves
    /// the rest alone.
    pub guard_margin: f64,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            runner: RunnerConfig::default(),
            seed: 2017,
            planning_margin: 0.02,
            guard_margin: 0.01,
        }
    }
}

/// How a new robot action's final state was drawn
/// (`sag_infer::StatusConfig::from_start`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FinalState {
    /// Given where the arm was, from the action's final and change terms.
    FromStart,
    /// From the action's final terms alone.
    Terms,
}

/// What a summary without `final_state` did.
fn terms() -> FinalState {
    FinalState::Terms
}

/// What a summary without `robot_motion` was scored by.
fn likelihood() -> sag_infer::RobotMotionScore {
    sag_infer::RobotMotionScore::Likelihood
}

/// Distance, metres, within which a robot hand touches its target.
pub const CONTACT_DISTANCE: f64 = 0.1;
/// How long, seconds, it must stay there for contact to count.
pub const CONTACT_DWELL: f64 = 0.4;

/// `summary.json` of `sag run` (docs/formats.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// The grammar's category.
    pub category: String,
    /// The recording the human came from.
    pub source: String,
    /// Whether a robot hand was within 0.1 m of the target of one of the
    /// grammar's approaching or holding attributes for at least 0.4 s
    /// without a break (`null` when the grammar has no such attribute).
    pub contact: Option<bool>,
    /// Seconds some robot hand was within 0.1 m of such a target, in all
    /// (`null` as `contact`).
    pub contact_seconds: Option<f64>,
    /// The longest unbroken such stretch, seconds (`null` as `contact`).
    pub longest_contact_s: Option<f64>,
    /// The closest any robot hand came to its attribute's target, metres
    /// (`null` as `contact`).
    pub min_target_distance: Option<f64>,
    /// The attributes checked, in words.
    pub contact_targets: Vec<String>,
    /// `[left, right]` how far each robot hand ranged relative to the
    /// robot's base, metres: the diagonal of the box its positions in the
    /// base frame filled over the run (an arm held still gives about 0; a
    /// raised and lowered arm its reach).
    pub hand_extent: [f64; 2],
    /// Whether a robot hand took the cup (`null` without one).
    pub cup_taken: Option<bool>,
    /// Mean absolute difference, radians, between the robot's measured
    /// (s0, s1, e0, e1) of both arms and agent 2's grounded angles, over
    /// every step (`null` without an agent 2).
    pub mean_joint_angle_difference: Option<f64>,
    /// Smallest clearance seen, metres, between each arm and the rest of
    /// the robot and the human, the contacts allowed at that step left out.
    pub min_clearance: f64,
    /// When and where.
    pub min_clearance_at: Option<Closest>,
    /// Control ticks at which the robot's own motion (the human held where
    /// it was) brought the smallest clearance below `d_safe` and lower
    /// than it was: what the controller and the guard answer for. A human
    /// who moves into a robot that stands still lowers `min_clearance`
    /// without counting here.
    pub robot_clearance_violations: usize,
    /// Interventions of the position and velocity limiters.
    pub limit_interventions: usize,
    /// Interventions of the collision guard.
    pub collision_interventions: usize,
    /// Interventions of the watchdog.
    pub watchdog_interventions: usize,
    /// Decisions (Alg. 1 steps) taken.
    pub decisions: usize,
    /// Decisions that held the robot, and why (reason -> count).
    pub holds: BTreeMap<String, usize>,
    /// The (joint sub-task, robot action) pairs executed, in order, each
    /// with the decisions it lasted: `[j, s2, decisions]`.
    pub executed: Vec<[usize; 3]>,
    /// Median wall-clock time of a decision, seconds.
    pub step_time_median_s: f64,
    /// Its 99th percentile, seconds.
    pub step_time_p99_s: f64,
    /// Control ticks simulated (lines of recording.jsonl).
    pub steps: usize,
    /// Seconds simulated.
    pub duration: f64,
    /// Decisions per second.
    pub rate: f64,
    /// The sampler's seed.
    pub seed: u64,
    /// How the robot's candidate actions were scored on the statuses drawn
    /// for them (`typicality` or `likelihood`; absent from summaries
    /// written before the setting existed, which scored by likelihood).
    #[serde(default = "likelihood")]
    pub robot_motion: sag_infer::RobotMotionScore,
    /// How a new robot action's final state was drawn: `from_start` (given
    /// where the arm was) or `terms` (from the action's final terms alone;
    /// what summaries written before the setting existed did).
    #[serde(default = "terms")]
    pub final_state: FinalState,
    /// What the run could not do as usual, in words (empty when nothing).
    pub notes: Vec<String>,
}

impl RunSummary {
    /// The outcome in words, a line each: contact, the cup, the joint-angle
    /// difference, clearances and interventions, notes, holds, decision
    /// times (what `sag run` and the examples print).
    pub fn outcome(&self) -> Vec<String> {
        let mut out = Vec::new();
        out.push(match self.contact {
            Some(c) => format!(
                "contact ({}): {} ({:.2} s in all, longest {:.2} s, closest {:.3} m)",
                self.contact_targets.join(", "),
                if c { "reached" } else { "not reached" },
                self.contact_seconds.unwrap_or(0.0),
                self.longest_contact_s.unwrap_or(0.0),
                self.min_target_distance.unwrap_or(f64::NAN)
            ),
            None => "the grammar has no approaching or holding: no contact to reach".into(),
        });
        if let Some(c) = self.cup_taken {
            out.push(format!("cup taken: {}", if c { "yes" } else { "no" }));
        }
        if let Some(d) = self.mean_joint_angle_difference {
            out.push(format!(
                "mean joint-angle difference to agent 2 (s0, s1, e0, e1): {:.3} rad ({:.1} deg)",
                d,
                d.to_degrees()
            ));
        }
        out.push(format!(
            "smallest clearance {:.3} m ({} ticks where the robot's own motion went below d_safe); \
             interventions: {} limit, {} collision, {} watchdog",
            self.min_clearance,
            self.robot_clearance_violations,
            self.limit_interventions,
            self.collision_interventions,
            self.watchdog_interventions
        ));
        out.extend(self.notes.iter().map(|n| format!("note: {n}")));
        out.extend(
            self.holds
                .iter()
                .map(|(why, n)| format!("held {n} time(s): {why}")),
        );
        out.push(format!(
            "decision time: median {:.3} ms, 99th percentile {:.3} ms",
            self.step_time_median_s * 1e3,
            self.step_time_p99_s * 1e3
        ));
        out
    }
}

/// A run, in memory.
#[derive(Debug, Clone)]
pub struct SimRun {
    /// The summary.
    pub summary: RunSummary,
    /// Every control tick.
    pub steps: Vec<Step>,
    /// Every decision's report, in order.
    pub ticks: Vec<Tick>,
}

/// The targets of the grammar's approaching and holding attributes:
/// `(robot hand, target)`, each once.
fn contact_targets(grammar: &Grammar) -> Vec<(usize, Target)> {
    let mut out: Vec<(usize, Target)> = Vec::new();
    for s in &grammar.subtasks {
        for r in &s.relations {
            if matches!(r.relation, Relation::Approaching | Relation::Holding)
                && !out.contains(&(r.hand, r.target))
            {
                out.push((r.hand, r.target));
            }
        }
    }
    out
}

/// The `p` quantile (`0..=1`) of ascending `sorted` by the nearest rank
/// (`None` when empty): how `sag run` and `sag eval` report decision
/// times.
pub fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let k = ((p * (sorted.len() - 1) as f64).round() as usize).min(sorted.len() - 1);
    sorted.get(k).copied()
}

/// Where the robot starts: agent 2's first frame, or in front of agent 1.
pub(crate) fn start_pose(
    g: Option<&sag_skeleton::grounding::Grounding>,
    seq: &Sequence,
) -> Result<BasePose, RunError> {
    Ok(match g {
        Some(g) => {
            let f = &g.agent2[0].base;
            BasePose {
                x: f.origin.x,
                y: f.origin.y,
                yaw: f.yaw,
            }
        }
        None => standby_pose(seq)?,
    })
}

/// A tick's `choice` in `recording.jsonl`: the pair executed, or
/// `{"hold": why}` when the robot held (docs/formats.md).
pub(crate) fn choice_record(tick: &sag_infer::Tick) -> Option<serde_json::Value> {
    match (&tick.choice, &tick.hold) {
        (Some(c), _) => serde_json::to_value(c).ok(),
        (None, Some(why)) => Some(serde_json::json!({ "hold": why })),
        _ => None,
    }
}

/// The controller's settings: `d_safe` widened by the planning margin
/// (both margins checked).
fn planning_settings(opts: &RunOptions) -> Result<sag_control::Settings, RunError> {
    if !(opts.planning_margin >= 0.0) || !opts.planning_margin.is_finite() {
        return Err(RunError::Input(
            "the planning margin must be at least 0".into(),
        ));
    }
    if !(opts.guard_margin >= 0.0) || !(opts.guard_margin <= opts.planning_margin) {
        return Err(RunError::Input(
            "the guard margin must be at least 0 and at most the planning margin".into(),
        ));
    }
    let mut planning = opts.runner.inference.settings;
    planning.d_safe += opts.planning_margin;
    Ok(planning)
}

/// Alg. 1's loop for `grammar` and the [`SafetyStack`] it commands
/// `driver` through (Baxter's limits, the guard at `d_safe` plus the guard
/// margin, the watchdog on `clock`): what every run shares, simulated or
/// live.
pub(crate) fn runner_and_stack<D: RobotDriver, C: Clock>(
    grammar: &Grammar,
    b: &Baxter,
    geometry: &RobotGeometry,
    driver: D,
    clock: C,
    opts: &RunOptions,
    watchdog_timeout: f64,
) -> Result<(Runner<ClarabelSqp>, SafetyStack<D, C>), RunError> {
    let planning = planning_settings(opts)?;
    let inference = Inference::new(
        grammar.clone(),
        geometry.clone(),
        ClarabelSqp::new(planning),
        opts.runner.inference,
    )?;
    let runner = Runner::new(inference, opts.runner.clone())?;
    let robot = SafetyStack::new(
        driver,
        geometry.clone(),
        LimitTable::from_chains(&[&b.left, &b.right]),
        runner.human(),
        runner.heartbeat(),
        clock,
        SafetySettings::new(
            opts.runner.inference.settings.d_safe + opts.guard_margin,
            opts.runner.inference.period,
        )
        .with_timeout(watchdog_timeout),
    );
    Ok((runner, robot))
}

/// Runs Alg. 1 under `grammar` against agent 1 of `seq` in the simulator
/// and writes `recording.jsonl` into `out` as it goes.
pub fn run_in_sim(
    grammar: &Grammar,
    seq: &Sequence,
    opts: &RunOptions,
    out: &Path,
) -> Result<SimRun, RunError> {
    let period = opts.runner.inference.period;
    if seq.is_empty() {
        return Err(RunError::Input(format!("{}: no frames", seq.meta.name)));
    }
    // A recording whose frames cannot all be grounded (a joint lost past
    // what cleaning fills) still has a human to run against: the robot
    // then starts in front of agent 1, and nothing is compared with agent 2.
    let mut notes = Vec::new();
    let g = match agent2_grounding(seq) {
        Ok(g) => g,
        Err(e) => {
            notes.push(format!(
                "the recording could not be grounded ({e}): the robot started in front of agent 1 and no joint-angle difference was measured"
            ));
            None
        }
    };
    let b = Baxter::load().map_err(sag_sim::SimError::from)?;
    let geometry = RobotGeometry::baxter(&b)?;
    let planning = planning_settings(opts)?;
    let clock = Arc::new(SimClock::starting_at(0.0));
    let start = start_pose(g.as_ref(), seq)?;
    let mut sim = SimBaxter::new(&b, start, clock.clone(), SimConfig::default());
    // Clear of the body by the planner's margin and a centimetre more, so
    // that the first solves do not start too close.
    let arms = start_arms(g.as_ref(), &geometry, planning.d_safe + 0.01)?;
    for side in ArmSide::BOTH {
        sim.set_arm(side, &arms[side.index()]);
    }
    let (mut runner, mut robot) = runner_and_stack(
        grammar,
        &b,
        &geometry,
        sim,
        clock.clone(),
        opts,
        sag_hal::Watchdog::<sag_hal::DummyDriver, SimClock>::DEFAULT_TIMEOUT,
    )?;
    if let Some(g) = &g
        && g.len() >= 2
    {
        runner.give_agent2([g.agent2[0], g.agent2[1]]);
    }
    let mut source = SequenceSource::new(seq.clone(), Pace::RealTime, 0.0);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(opts.seed);
    let mut recorder = Recorder::create(&out.join("recording.jsonl"))?;
    let mut cup = seq
        .object
        .as_ref()
        .and_then(|o| o.iter().flatten().next().copied())
        .map(Cup::new);
    let targets = contact_targets(grammar);
    let mut steps = Vec::new();
    let mut ticks = Vec::new();
    let mut times = Vec::new();
    let mut holds: BTreeMap<String, usize> = BTreeMap::new();
    let mut executed: Vec<[usize; 3]> = Vec::new();
    let (mut diff_sum, mut diff_n) = (0.0, 0usize);
    let mut min_clearance = f64::INFINITY;
    let mut closest = None;
    let mut dwell = dwell::Dwell::default();
    let mut min_target = f64::INFINITY;
    let mut boxes = [(DVec3::INFINITY, DVec3::NEG_INFINITY); 2];
    let d_safe = opts.runner.inference.settings.d_safe;
    let mut violations = 0usize;
    let mut before: Option<(
        [Vec<f64>; 2],
        BasePose,
        sag_kinematics::geometry::HumanPoints,
    )> = None;
    let duration = source.duration();
    let n_steps = (duration / period).floor() as usize + 1;
    for _ in 0..n_steps {
        let t = clock.now();
        let state = robot.state()?;
        // The contacts under which the robot moved to where it is now.
        let allowed = runner.human().contacts();
        let tick = runner.tick(t, &mut source, &mut robot, &mut rng)?;
        if let Some(s) = tick.step_seconds {
            times.push(s);
        }
        if let Some(why) = &tick.hold {
            *holds.entry(why.clone()).or_default() += 1;
        }
        if let Some(c) = &tick.choice {
            match executed.last_mut() {
                Some(e) if e[0] == c.j && e[1] == c.s2 => e[2] += 1,
                _ => executed.push([c.j, c.s2, 1]),
            }
        }
        // What happened: `state` is the robot before this tick's commands,
        // which move it only when the simulator advances.
        let q = [
            geometry.arm_q(&state, ArmSide::Left)?,
            geometry.arm_q(&state, ArmSide::Right)?,
        ];
        let human_caps = runner
            .human()
            .get()
            .map(|h| geometry.human_in_base(&h, &state.base))
            .unwrap_or_default();
        if let Some((d, a, c)) =
            geometry.closest_allowing([&q[0], &q[1]], &ArmSide::BOTH, &human_caps, &allowed)?
            && d < min_clearance
        {
            min_clearance = d;
            closest = Some(Closest { t, between: [a, c] });
        }
        // The robot's own share: its motion since the last tick against the
        // human where it was then.
        if let Some((q0, b0, h0)) = &before {
            let caps0 = geometry.human_in_base(h0, b0);
            let caps1 = geometry.human_in_base(h0, &state.base);
            let d0 =
                geometry.clearance_allowing([&q0[0], &q0[1]], &ArmSide::BOTH, &caps0, &allowed)?;
            let d1 =
                geometry.clearance_allowing([&q[0], &q[1]], &ArmSide::BOTH, &caps1, &allowed)?;
            if d1 < d_safe - 1e-6 && d1 < d0 - 1e-6 {
                violations += 1;
            }
        }
        before = runner.human().get().map(|h| (q.clone(), state.base, h));
        let k = frame_at(seq, t);
        if let Some(g) = &g {
            for (i, qi) in q.iter().enumerate() {
                for (j, a) in g.agent2[k].angles[i].iter().enumerate() {
                    diff_sum += sag_dist::angle_diff(qi[j], *a).abs();
                    diff_n += 1;
                }
            }
        }
        let hands = [
            b.left
                .tip_position_world(&q[0], &state.base, geometry.height)
                .map_err(sag_sim::SimError::from)?,
            b.right
                .tip_position_world(&q[1], &state.base, geometry.height)
                .map_err(sag_sim::SimError::from)?,
        ];
        for (b, h) in boxes.iter_mut().zip(hands) {
            let (sin, cos) = state.base.yaw.sin_cos();
            let d = h - DVec3::new(state.base.x, state.base.y, 0.0);
            let local = DVec3::new(cos * d.x + sin * d.y, -sin * d.x + cos * d.y, d.z);
            *b = (b.0.min(local), b.1.max(local));
        }
        let seen_cup = tick.human.as_ref().and_then(|f| f.object);
        let cup_at = cup.as_mut().map(|c| c.update(t, seen_cup, hands));
        // Contact: some robot hand near its attribute's target.
        let human_hand = |h: usize| {
            let j = if h == 0 {
                Joint::HandLeft
            } else {
                Joint::HandRight
            };
            tick.human
                .as_ref()
                .and_then(|f| f.skeleton.get(j))
                .filter(|p| p.is_finite())
        };
        let nearest = targets
            .iter()
            .filter_map(|&(l, target)| {
                let at: Option<DVec3> = match target {
                    Target::Hand(h) => human_hand(h),
                    Target::Object => cup_at,
                };
                at.map(|p| (hands[l.min(1)] - p).length())
            })
            .fold(f64::INFINITY, f64::min);
        min_target = min_target.min(nearest);
        dwell.tick(nearest < CONTACT_DISTANCE, period);
        let step = Step {
            t,
            robot: RobotRecord::of(&state, robot.driver()),
            human: human_record(tick.human.as_ref()),
            human_t: tick.human.as_ref().map(|h| h.t),
            cup: cup_at.map(|c| c.to_array()),
            interventions: tick.interventions.clone(),
            choice: choice_record(&tick),
        };
        recorder.push(&step)?;
        steps.push(step);
        if tick.step_seconds.is_some() {
            ticks.push(tick);
        }
        robot.driver_mut().advance(period);
    }
    recorder.finish()?;
    let count = |by: &[&str]| {
        steps
            .iter()
            .flat_map(|s| &s.interventions)
            .filter(|i: &&Intervention| by.contains(&i.by.as_str()))
            .count()
    };
    times.sort_by(f64::total_cmp);
    let has_targets = !targets.is_empty();
    let summary = RunSummary {
        category: grammar.category.clone(),
        source: seq.meta.name.clone(),
        contact: has_targets.then_some(dwell.reached(CONTACT_DWELL)),
        contact_seconds: has_targets.then_some(dwell.total()),
        longest_contact_s: has_targets.then_some(dwell.longest()),
        min_target_distance: (has_targets && min_target.is_finite()).then_some(min_target),
        contact_targets: targets
            .iter()
            .map(|(l, t)| {
                let target = match t {
                    Target::Hand(h) => format!("agent 1's {} hand", sag_aog::model::hand_word(*h)),
                    Target::Object => "the object".to_owned(),
                };
                format!("robot's {} hand - {target}", sag_aog::model::hand_word(*l))
            })
            .collect(),
        hand_extent: boxes.map(|(lo, hi)| {
            if lo.is_finite() && hi.is_finite() {
                (hi - lo).length()
            } else {
                0.0
            }
        }),
        cup_taken: cup
            .as_ref()
            .map(|c| matches!(c.holder, sag_sim::world::CupHolder::Robot(..))),
        mean_joint_angle_difference: (diff_n > 0).then(|| diff_sum / diff_n as f64),
        min_clearance,
        min_clearance_at: closest,
        robot_clearance_violations: violations,
        limit_interventions: count(&["position_limit", "velocity_limit"]),
        collision_interventions: count(&["collision_guard"]),
        watchdog_interventions: count(&["watchdog"]),
        decisions: times.len(),
        holds,
        executed,
        step_time_median_s: percentile(&times, 0.5).unwrap_or(0.0),
        step_time_p99_s: percentile(&times, 0.99).unwrap_or(0.0),
        steps: steps.len(),
        duration: clock.now(),
        rate: opts.runner.rate,
        seed: opts.seed,
        robot_motion: opts.runner.inference.robot_motion,
        final_state: if opts.runner.inference.status.from_start {
            FinalState::FromStart
        } else {
            FinalState::Terms
        },
        notes,
    };
    Ok(SimRun {
        summary,
        steps,
        ticks,
    })
}

/// Writes `path` through `write` into `NAME.partial` and renames it; on
/// failure the partial file is removed, so nothing half-written is left.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), RunError> {
    let mut name = path.as_os_str().to_owned();
    name.push(".partial");
    let partial = std::path::PathBuf::from(name);
    let done = write(&partial).and_then(|()| {
        std::fs::rename(&partial, path).map_err(|e| format!("{}: {e}", path.display()))
    });
    if done.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    done.map_err(|message| RunError::Io {
        path: path.display().to_string(),
        message,
    })
}

/// Writes `text` to `path` as [`write_atomic`] does: whole or not at all.
pub fn write_text(path: &Path, text: &str) -> Result<(), RunError> {
    write_atomic(path, |p| {
        std::fs::write(p, text.as_bytes()).map_err(|e| format!("{}: {e}", p.display()))
    })
}

/// Writes `value` to `path` as pretty JSON, whole or not at all.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), RunError> {
    let json = serde_json::to_string_pretty(value).map_err(|e| RunError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    write_text(path, &json)
}

/// Writes `run.svg` (a still), `run.gif` (the animation, 10 frames per
/// second of simulated time) and `summary.json` (any serialisable summary)
/// into `out`, each atomically.
pub fn write_outputs<T: Serialize>(
    steps: &[Step],
    period: f64,
    summary: &T,
    out: &Path,
) -> Result<(), RunError> {
    let b = Baxter::load().map_err(sag_sim::SimError::from)?;
    write_text(&out.join("run.svg"), &render::still(&b, steps)?)?;
    let every = ((0.1 / period).round() as usize).max(1);
    write_atomic(&out.join("run.gif"), |p| {
        render::animation(&b, steps, every, 1.0 / (every as f64 * period), p)
            .map_err(|e| e.to_string())
    })?;
    write_json(&out.join("summary.json"), summary)
}
