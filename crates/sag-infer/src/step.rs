//! One step of Alg. 1: the pairs compatible with agent 1's action, a robot
//! status and an eq. 13 solve for each, and the pair with the highest
//! posterior.

use glam::DVec3;
use rand::Rng;
use sag_aog::{Grammar, Target};
use sag_control::{ArmSolver, Command, Mode, OtherArm, Request, Scene, Settings, Status};
use sag_hal::{ArmSide, RobotGeometry};
use sag_kinematics::BasePose;
use sag_kinematics::geometry::{Capsule, HumanPoints};
use sag_skeleton::grounding::{AgentFrame, RelationFrame, relation_frame};
use serde::{Deserialize, Serialize};

use crate::InferError;
use crate::candidates::{Previous, compatible};
use crate::parse::{RobotMotionScore, RobotParse, Terms, motion_offsets};
use crate::recognize::{ActionRecognizer, RecognizerConfig};
use crate::status::{Agent1, RobotStatus, StatusConfig, sample_status_from};

/// The settings of [`Inference`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct InferenceConfig {
    /// Robot statuses sampled per compatible pair (each solved and scored;
    /// the best counts for the pair).
    pub samples: usize,
    /// The status sampler's thresholds.
    pub status: StatusConfig,
    /// The controller's settings (`d_safe` among them).
    pub settings: Settings,
    /// The control period, seconds: eq. 13's `dt`.
    pub period: f64,
    /// Agent 1's action recogniser.
    pub recognizer: RecognizerConfig,
    /// How the robot's candidate actions are scored on the statuses drawn
    /// for them (default: [`RobotMotionScore::Typicality`]).
    pub robot_motion: RobotMotionScore,
}

impl Default for InferenceConfig {
    fn default() -> Self {
        InferenceConfig {
            samples: 2,
            status: StatusConfig::default(),
            settings: Settings::default(),
            period: 0.05,
            recognizer: RecognizerConfig::default(),
            robot_motion: RobotMotionScore::default(),
        }
    }
}

/// Agent 1 now, as the step needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// When, seconds.
    pub t: f64,
    /// Agent 1 grounded.
    pub agent1: AgentFrame,
    /// The object's centre, world frame, if seen.
    pub object: Option<DVec3>,
    /// Agent 1's body for the clearance constraints, world frame.
    pub body: Option<HumanPoints>,
}

impl Observation {
    fn agent1(&self) -> Agent1 {
        let a = &self.agent1;
        Agent1 {
            base: a.base,
            hands: [a.base.to_world(a.hands[0]), a.base.to_world(a.hands[1])],
            object: self.object,
        }
    }
}

/// The robot now.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotNow {
    /// The base's pose, world frame.
    pub base: BasePose,
    /// `[left, right]` measured joint positions, chain order.
    pub measured: [Vec<f64>; 2],
    /// `[left, right]` the targets last sent (eq. 13's `theta_prev`).
    pub commanded: [Vec<f64>; 2],
}

/// What a step chose, and why: the report users and tests read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Choice {
    /// The joint sub-task.
    pub j: usize,
    /// Agent 1's recognised atomic action.
    pub s1: usize,
    /// The robot's atomic action.
    pub s2: usize,
    /// `[left, right]` control modes: `hand_moving`, `static`,
    /// `motion_mimicking`.
    pub mode: [String; 2],
    /// The step's log posterior (the terms below, summed).
    pub log_posterior: f64,
    /// Its terms.
    pub terms: Terms,
    /// `[left, right]` how eq. 13's solve ended.
    pub solver: [String; 2],
    /// Compatible pairs evaluated.
    pub candidates: usize,
    /// Eq. 13 solves run (candidates asking an arm for the same thing
    /// share one).
    pub solves: usize,
    /// Whether no pair followed the previous one under the pruned edges, so
    /// that the pairs compatible with agent 1's action alone were
    /// considered (the robot re-synchronises with the human).
    pub resynchronised: bool,
}

/// What to send the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The report.
    pub choice: Choice,
    /// The status sampled for the chosen pair.
    pub status: RobotStatus,
    /// `[left, right]` the joint targets.
    pub q: [Vec<f64>; 2],
    /// (robot capsule, human capsule) pairs allowed to touch: the hand of
    /// an approaching or holding attribute and its target.
    pub contacts: Vec<(String, String)>,
}

/// A step's outcome.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Execute this.
    Act(Box<Plan>),
    /// Hold the robot, for this reason.
    Hold(String),
}

/// The name of a control mode in reports.
pub fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::HandMoving => "hand_moving",
        Mode::Static => "static",
        Mode::MotionMimicking => "motion_mimicking",
    }
}

/// The pairs compatible with `s1` after what `parse` executed last, and
/// whether none followed it, so that those concurrent with `s1` alone are
/// returned (the robot re-synchronises with the human).
fn pairs_after(grammar: &Grammar, s1: usize, parse: &RobotParse) -> (Vec<(usize, usize)>, bool) {
    let previous = Previous {
        j: parse.j(),
        s2: parse.s2(),
    };
    let pairs = compatible(grammar, s1, Some(previous));
    if pairs.is_empty() {
        (compatible(grammar, s1, None), true)
    } else {
        (pairs, false)
    }
}

/// The robot grounded as agent 2 at a sampled status: the state the
/// status asks for (desired arm angles, hands at their targets, the
/// sampled base), which is what `PG(t)` hypothesises for the robot.
fn status_frame(status: &RobotStatus) -> AgentFrame {
    let base = sag_skeleton::grounding::BaseFrame {
        origin: DVec3::new(status.base.x, status.base.y, 0.0),
        yaw: status.base.yaw,
    };
    let arm = |a: &crate::ArmTarget| {
        let hand = if a.mode == Mode::HandMoving {
            base.to_local(a.hand + a.offset)
        } else {
            a.hand_local
        };
        (
            [a.desired[0], a.desired[1], a.desired[2], a.desired[3]],
            hand,
        )
    };
    let (l, r) = (arm(&status.arms[0]), arm(&status.arms[1]));
    AgentFrame {
        angles: [l.0, r.0],
        hands: [l.1, r.1],
        base,
        facing: sag_skeleton::grounding::FacingSource::Robot,
    }
}

fn status_name(s: &Status) -> String {
    match s {
        Status::Converged => "converged".into(),
        Status::NoDescent => "no_descent".into(),
        Status::IterationLimit => "iteration_limit".into(),
        Status::QpFailed => "qp_failed".into(),
        Status::TargetUnreachable => "target_unreachable".into(),
        Status::StartTooClose => "start_too_close".into(),
        Status::InvalidInput(e) => format!("invalid_input: {e}"),
        _ => format!("{s:?}"),
    }
}

/// Alg. 1 for one grammar: agent 1's recogniser, the robot's side of the
/// parse, and the solver.
#[derive(Debug, Clone)]
pub struct Inference<S> {
    grammar: Grammar,
    geometry: RobotGeometry,
    solver: S,
    cfg: InferenceConfig,
    recognizer: ActionRecognizer,
    /// Added to each robot action's motion term ([`motion_offsets`]).
    motion_offsets: Vec<f64>,
    parse: Option<RobotParse>,
    status: Option<RobotStatus>,
    /// Solves of this step, by request: candidates that ask an arm for the
    /// same thing share one solve.
    memo: Vec<(SolveKey, Command)>,
    /// This step's draws of a new robot action's final state: `(s2,
    /// sample, [(desired angles, hand in the base frame); 2])`.
    drawn: Vec<(usize, usize, [FinalState; 2])>,
    /// Contacts that ended and have not yet separated.
    releasing: Vec<(String, String)>,
}

/// A robot action's drawn final state for one arm: desired angles, and the
/// hand in the robot's base frame.
type FinalState = ([f64; 7], DVec3);

/// What an arm's solve depends on within a step (bit patterns).
type SolveKey = (usize, [u64; 7], [u64; 3], [u64; 3], usize, Vec<u64>);

/// A candidate of a step: a compatible pair, a status sampled for it, and
/// its posterior terms.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The joint sub-task.
    pub j: usize,
    /// The robot's atomic action.
    pub s2: usize,
    /// The sampled status.
    pub status: RobotStatus,
    /// The terms of the step's posterior.
    pub terms: Terms,
}

/// One evaluated candidate.
struct Evaluated {
    j: usize,
    s2: usize,
    status: RobotStatus,
    terms: Terms,
    relation: RelationFrame,
    robot: AgentFrame,
}

impl<S: ArmSolver> Inference<S> {
    /// Inference under `grammar` for a robot of `geometry`, solving eq. 13
    /// with `solver`.
    pub fn new(
        grammar: Grammar,
        geometry: RobotGeometry,
        solver: S,
        cfg: InferenceConfig,
    ) -> Result<Self, InferError> {
        grammar
            .validate()
            .map_err(|e| InferError::Grammar(e.to_string()))?;
        if !(cfg.period > 0.0) || !cfg.period.is_finite() {
            return Err(InferError::Setting("the control period must be positive"));
        }
        if cfg.samples == 0 {
            return Err(InferError::Setting("at least one sample per pair"));
        }
        let recognizer = ActionRecognizer::new(&grammar, sag_skeleton::Agent::One, &cfg.recognizer);
        let motion_offsets = motion_offsets(&grammar, cfg.robot_motion);
        if motion_offsets.iter().any(|h| !h.is_finite()) {
            return Err(InferError::Grammar(
                "a robot action's motion terms have no finite entropy".into(),
            ));
        }
        Ok(Inference {
            grammar,
            geometry,
            solver,
            cfg,
            recognizer,
            motion_offsets,
            parse: None,
            status: None,
            memo: Vec::new(),
            drawn: Vec::new(),
            releasing: Vec::new(),
        })
    }

    /// The grammar.
    pub fn grammar(&self) -> &Grammar {
        &self.grammar
    }

    /// The settings.
    pub fn config(&self) -> &InferenceConfig {
        &self.cfg
    }

    /// The robot's geometry.
    pub fn geometry(&self) -> &RobotGeometry {
        &self.geometry
    }

    /// Agent 1's recogniser.
    pub fn recognizer(&self) -> &ActionRecognizer {
        &self.recognizer
    }

    /// Contacts that ended and have not separated yet (the loop tells):
    /// the pairs stay exempt from `d_safe` until they part, so that a hand
    /// that let go is not trapped inside the clearance it was allowed to
    /// enter.
    pub fn set_releasing(&mut self, pairs: Vec<(String, String)>) {
        self.releasing = pairs;
    }

    /// Whether `PG(T0)` has been inferred.
    pub fn is_initialised(&self) -> bool {
        self.parse.is_some()
    }

    /// Takes agent 1's next frame into the recogniser; returns the action
    /// recognised.
    pub fn observe(&mut self, t: f64, agent1: AgentFrame) -> usize {
        self.recognizer.push(&self.grammar, t, agent1).action
    }

    /// Sec. VIII's initialisation: the first two frames of both agents
    /// (agent 1 at `t[k]` with the object at `object[k]`) give `PG(T0)`,
    /// the `(j, s1, s2)` of the highest posterior (eq. 1) over the two
    /// frames, among the triples the pruned graph connects (`j` has
    /// concurrency edges to `s1` and to `s2`). Agent 1's frames go into the recogniser. Returns `(j, s1,
    /// s2)`.
    pub fn initialise(
        &mut self,
        t: [f64; 2],
        agent1: [AgentFrame; 2],
        agent2: [AgentFrame; 2],
        object: [Option<DVec3>; 2],
    ) -> (usize, usize, usize) {
        let g = &self.grammar;
        let fps = g.provenance.frame_rate_or_default();
        let rel = [
            relation_frame(&agent1[0], &agent2[0], object[0]),
            relation_frame(&agent1[1], &agent2[1], object[1]),
        ];
        let d = ((t[1] - t[0]) * fps).max(0.0) + 1.0;
        let frames = d.round() as usize;
        let f1 = sag_aog::ActionFeatures::between(&agent1[0], &agent1[1], frames);
        let f2 = sag_aog::ActionFeatures::between(&agent2[0], &agent2[1], frames);
        let obj = rel[0].object.or(rel[1].object).zip(rel[1].object);
        let fj = sag_aog::SubtaskFeatures::between(&rel[0], &rel[1], obj, frames);
        let score = |a: &sag_aog::ActionModel, f: &sag_aog::ActionFeatures| {
            a.ln_likelihood(f) + a.duration.ln_survival(d)
        };
        let a1: Vec<f64> = g.actions[0].iter().map(|a| score(a, &f1)).collect();
        let a2: Vec<f64> = g.actions[1].iter().map(|a| score(a, &f2)).collect();
        let ln = |p: f64| if p > 0.0 { p.ln() } else { f64::NEG_INFINITY };
        // Only triples the pruned graph connects, unless it connects none.
        let edge = |i: usize, j: usize, s: usize| {
            g.edges.concurrency[i]
                .iter()
                .any(|e| e.from == j && e.to == s)
        };
        let any = (0..g.subtasks.len())
            .any(|j| (0..a1.len()).any(|s| edge(0, j, s)) && (0..a2.len()).any(|s| edge(1, j, s)));
        let mut best = (f64::NEG_INFINITY, 0, 0, 0);
        for (j, m) in g.subtasks.iter().enumerate() {
            let sj = m.ln_likelihood(&fj) + m.duration.ln_survival(d);
            for (s1, v1) in a1.iter().enumerate() {
                for (s2, v2) in a2.iter().enumerate() {
                    if any && !(edge(0, j, s1) && edge(1, j, s2)) {
                        continue;
                    }
                    let c = &g.concurrency[j];
                    let v = sj + v1 + v2 + 2.0 * (ln(c[0][s1]) + ln(c[1][s2]));
                    if v > best.0 {
                        best = (v, j, s1, s2);
                    }
                }
            }
        }
        let (_, j, s1, s2) = best;
        self.recognizer.push(&self.grammar, t[0], agent1[0]);
        self.recognizer.push(&self.grammar, t[1], agent1[1]);
        self.parse = Some(RobotParse::start(j, s2, t[1], rel[1], agent2[1], fps));
        self.status = None;
        (j, s1, s2)
    }

    /// One step of Alg. 1 at `obs.t`, with agent 1's latest recognised
    /// action. Holds (with the reason) before initialisation, when nothing
    /// is compatible, or when the chosen pair's solve failed on an arm.
    pub fn step<R: Rng + ?Sized>(
        &mut self,
        obs: &Observation,
        robot: &RobotNow,
        rng: &mut R,
    ) -> Result<Outcome, InferError> {
        let Some(parse) = self.parse.as_ref() else {
            return Ok(Outcome::Hold("PG(T0) is not inferred yet".into()));
        };
        let Some(s1) = self.recognizer.latest().map(|r| r.action) else {
            return Ok(Outcome::Hold("no frame of agent 1 yet".into()));
        };
        let (pairs, resynchronised) = pairs_after(&self.grammar, s1, parse);
        if pairs.is_empty() {
            return Ok(Outcome::Hold(format!(
                "no joint sub-task of {} is concurrent with agent 1's action {s1}",
                self.grammar.category
            )));
        }
        let human = obs
            .body
            .map(|h| self.geometry.human_in_base(&h, &robot.base))
            .unwrap_or_default();
        let (mut evaluated, unseen) = self.evaluate_pairs(&pairs, s1, obs, robot, rng)?;
        if evaluated.is_empty()
            && let Some(j) = unseen
        {
            return Ok(Outcome::Hold(format!(
                "joint sub-task {j} relates a hand to the object, and no object is seen"
            )));
        }
        // Highest posterior first (a stable sort: ties keep pair order).
        evaluated.sort_by(|a, b| b.terms.total().total_cmp(&a.terms.total()));
        let mut failures = Vec::new();
        let mut chosen = None;
        for e in evaluated {
            let contacts = self.contacts(&e.status, obs);
            let commands = self.solve_arms(&e.status, robot, &human, &contacts);
            let failed: Vec<String> = commands
                .iter()
                .zip(ArmSide::BOTH)
                .filter_map(|(c, side)| match &c.status {
                    Status::InvalidInput(err) => Some(format!("{} arm: {err}", side.name())),
                    _ => None,
                })
                .collect();
            if failed.is_empty() {
                chosen = Some((e, commands, contacts));
                break;
            }
            failures.push(format!("(j {}, s2 {}): {}", e.j, e.s2, failed.join("; ")));
        }
        let Some((e, commands, contacts)) = chosen else {
            return Ok(Outcome::Hold(format!(
                "eq. 13 could not be solved for any compatible pair: {}",
                failures.join(", ")
            )));
        };
        let choice = Choice {
            j: e.j,
            s1,
            s2: e.s2,
            mode: e.status.arms.map(|a| mode_name(a.mode).to_owned()),
            log_posterior: e.terms.total(),
            terms: e.terms,
            solver: [
                status_name(&commands[0].status),
                status_name(&commands[1].status),
            ],
            candidates: pairs.len(),
            solves: self.memo.len(),
            resynchronised,
        };
        if let Some(p) = self.parse.as_mut() {
            p.advance(e.j, e.s2, obs.t, e.relation, e.robot);
        }
        self.status = Some(e.status);
        let [l, r] = commands;
        Ok(Outcome::Act(Box::new(Plan {
            choice,
            status: e.status,
            q: [l.q, r.q],
            contacts,
        })))
    }

    /// Every candidate a step at `obs.t` would weigh, in evaluation order
    /// (pairs in increasing `(j, s2)`, then samples), with its status and
    /// posterior terms, and whether the pairs had to be re-synchronised;
    /// the step executes the first of highest posterior whose eq. 13
    /// solves. For users who want to see the alternatives, and for tests.
    /// Draws from `rng` as the step would.
    pub fn candidates<R: Rng + ?Sized>(
        &mut self,
        obs: &Observation,
        robot: &RobotNow,
        rng: &mut R,
    ) -> Result<(Vec<Candidate>, bool), InferError> {
        let (Some(parse), Some(s1)) = (
            self.parse.as_ref(),
            self.recognizer.latest().map(|r| r.action),
        ) else {
            return Ok((Vec::new(), false));
        };
        let (pairs, resynchronised) = pairs_after(&self.grammar, s1, parse);
        let (evaluated, _) = self.evaluate_pairs(&pairs, s1, obs, robot, rng)?;
        Ok((
            evaluated
                .into_iter()
                .map(|e| Candidate {
                    j: e.j,
                    s2: e.s2,
                    status: e.status,
                    terms: e.terms,
                })
                .collect(),
            resynchronised,
        ))
    }

    /// Samples and scores `samples` statuses of every pair; a pair whose
    /// sub-task needs the object while none is seen is left out (the
    /// sub-task is returned).
    #[allow(clippy::type_complexity)]
    fn evaluate_pairs<R: Rng + ?Sized>(
        &mut self,
        pairs: &[(usize, usize)],
        s1: usize,
        obs: &Observation,
        robot: &RobotNow,
        rng: &mut R,
    ) -> Result<(Vec<Evaluated>, Option<usize>), InferError> {
        self.memo.clear();
        self.drawn.clear();
        let agent1 = obs.agent1();
        let mut evaluated = Vec::with_capacity(pairs.len() * self.cfg.samples);
        let mut unseen = None;
        for &(j, s2) in pairs {
            for sample in 0..self.cfg.samples {
                match self.evaluate(j, s1, s2, sample, obs, &agent1, robot, rng) {
                    Ok(e) => evaluated.push(e),
                    // A pair whose sub-task relates a hand to an object
                    // that is not in view cannot be executed now.
                    Err(InferError::NoObject(j)) => {
                        unseen = Some(j);
                        break;
                    }
                    Err(e) => return Err(e),
                }
            }
        }
        Ok((evaluated, unseen))
    }

    /// Between decisions: eq. 13 again for the executed pair's status, the
    /// hand targets of approaching and holding arms moved to where their
    /// targets are now. Returns the joint targets.
    pub fn track(&mut self, plan: &Plan, obs: &Observation, robot: &RobotNow) -> [Vec<f64>; 2] {
        let mut status = plan.status;
        let agent1 = obs.agent1();
        self.retarget(&mut status, plan.choice.j, &agent1);
        let human = obs
            .body
            .map(|h| self.geometry.human_in_base(&h, &robot.base))
            .unwrap_or_default();
        let contacts = self.contacts(&status, obs);
        self.memo.clear();
        let [l, r] = self.solve_arms(&status, robot, &human, &contacts);
        [l.q, r.q]
    }

    /// The hand targets of `j`'s approaching and holding attributes, moved
    /// to where agent 1's hands (or the object) are now.
    fn retarget(&self, status: &mut RobotStatus, j: usize, agent1: &Agent1) {
        let Some(sub) = self.grammar.subtasks.get(j) else {
            return;
        };
        for (l, arm) in status.arms.iter_mut().enumerate() {
            if arm.mode != Mode::HandMoving {
                continue;
            }
            if let Some(r) = crate::status::hand_attribute(sub, l) {
                match r.target {
                    Target::Hand(h) => arm.hand = agent1.hands[h.min(1)],
                    Target::Object => {
                        if let Some(o) = agent1.object {
                            arm.hand = o;
                        }
                    }
                }
            }
        }
    }

    /// The (robot hand capsule, human capsule) pairs allowed to touch: each
    /// hand-moving arm's hand and agent 1's hand and forearm nearest its
    /// target.
    fn contacts(&self, status: &RobotStatus, obs: &Observation) -> Vec<(String, String)> {
        let a1 = obs.agent1();
        let mut out = Vec::new();
        for (i, arm) in status.arms.iter().enumerate() {
            if arm.mode != Mode::HandMoving {
                continue;
            }
            let Some(hand) = self.geometry.arms[i].names().last() else {
                continue;
            };
            let h = if (a1.hands[0] - arm.hand).length() <= (a1.hands[1] - arm.hand).length() {
                0
            } else {
                1
            };
            let side = if h == 0 { "left" } else { "right" };
            // A hand that shakes or holds closes around the other's hand
            // and wrist.
            out.push((hand.to_owned(), format!("human_{side}_hand")));
            out.push((hand.to_owned(), format!("human_{side}_forearm")));
        }
        for p in &self.releasing {
            if !out.contains(p) {
                out.push(p.clone());
            }
        }
        out
    }

    fn solve_arms(
        &mut self,
        status: &RobotStatus,
        robot: &RobotNow,
        human: &[Capsule],
        contacts: &[(String, String)],
    ) -> [Command; 2] {
        let g = &self.geometry;
        let to_base = robot.base.to_pose(g.height).inverse();
        let q = [robot.measured[0].as_slice(), robot.measured[1].as_slice()];
        let all = g
            .collision
            .capsules(&[(&g.chains[0], q[0]), (&g.chains[1], q[1])])
            .unwrap_or_default();
        let memo = &mut self.memo;
        // The left arm is commanded first: its ways are checked against
        // the right on its way to its last command, and the right's
        // against the left on its way to this step's (sag-hal's collision
        // guard checks them so).
        let mut solve = |solver: &mut S, i: usize, going: &[f64]| {
            let arm = &status.arms[i];
            let hand = to_base.apply(arm.hand);
            let w = arm.mode.weights();
            let key: SolveKey = (
                i,
                arm.desired.map(f64::to_bits),
                hand.to_array().map(f64::to_bits),
                [w.hand, w.angles, w.smooth].map(f64::to_bits),
                contacts.len(),
                going.iter().map(|x| x.to_bits()).collect(),
            );
            if let Some((_, c)) = memo.iter().find(|(k, _)| *k == key) {
                return c.clone();
            }
            let mut scene = Scene::for_arm(&all, &g.arms[i], &g.disabled, human.to_vec());
            scene.skip.extend(contacts.iter().cloned());
            let req = Request {
                chain: &g.chains[i],
                arm: &g.arms[i],
                previous: &robot.commanded[i],
                desired: &arm.desired,
                measured: Some(q[i]),
                other: Some(OtherArm {
                    chain: &g.chains[1 - i],
                    arm: &g.arms[1 - i],
                    from: q[1 - i],
                    to: going,
                }),
                hand_target: Some(hand),
                weights: w,
                dt: self.cfg.period,
            };
            let c = solver.solve(&req, &scene);
            memo.push((key, c.clone()));
            c
        };
        let left = solve(&mut self.solver, 0, &robot.commanded[1]);
        let right = solve(&mut self.solver, 1, &left.q);
        [left, right]
    }

    #[allow(clippy::too_many_arguments)]
    fn evaluate<R: Rng + ?Sized>(
        &mut self,
        j: usize,
        s1: usize,
        s2: usize,
        sample: usize,
        obs: &Observation,
        agent1: &Agent1,
        robot: &RobotNow,
        rng: &mut R,
    ) -> Result<Evaluated, InferError> {
        let previous = self.status.as_ref();
        // The robot's action goes on: its arms keep the final state they
        // were given when it began (it is not redrawn every step). A new
        // action draws it once per step and sample, shared by every
        // sub-task it pairs with; with `from_start`, given where the arm is.
        let continuing = previous.is_some() && self.parse.as_ref().is_some_and(|p| p.s2() == s2);
        let cached = if continuing {
            None
        } else {
            self.drawn
                .iter()
                .find(|d| d.0 == s2 && d.1 == sample)
                .map(|d| d.2)
        };
        let start = match &self.parse {
            Some(p) if self.cfg.status.from_start && !continuing && cached.is_none() => {
                Some(p.last_robot())
            }
            _ => None,
        };
        let mut status = sample_status_from(
            &self.grammar,
            j,
            s2,
            agent1,
            previous,
            start,
            &self.cfg.status,
            rng,
        )?;
        let kept = match (previous, cached) {
            (Some(p), _) if continuing => Some(p.arms.map(|a| (a.desired, a.hand_local))),
            (_, Some(d)) => Some(d),
            _ => None,
        };
        match kept {
            Some(finals) => {
                for (a, (desired, local)) in status.arms.iter_mut().zip(finals) {
                    a.desired = desired;
                    a.hand_local = local;
                }
            }
            None => self
                .drawn
                .push((s2, sample, status.arms.map(|a| (a.desired, a.hand_local)))),
        }
        // A hand without a target goes where the action puts it relative
        // to the robot's body, which is where the base is now.
        let here = sag_skeleton::grounding::BaseFrame {
            origin: DVec3::new(robot.base.x, robot.base.y, 0.0),
            yaw: robot.base.yaw,
        };
        for a in &mut status.arms {
            if a.mode != Mode::HandMoving {
                a.hand = here.to_world(a.hand_local);
            }
        }
        let predicted = status_frame(&status);
        let relation = relation_frame(&obs.agent1, &predicted, obs.object);
        let parse = self
            .parse
            .as_ref()
            .ok_or(InferError::Setting("PG(T0) is not inferred yet"))?;
        let terms = parse.terms(
            &self.grammar,
            &self.motion_offsets,
            j,
            s1,
            s2,
            obs.t,
            &relation,
            &predicted,
        )?;
        Ok(Evaluated {
            j,
            s2,
            status,
            terms,
            relation,
            robot: predicted,
        })
    }
}
