//! B2, the paper's second baseline (Sec. VIII): sag's base poses and
//! desired hand positions, the arms moved by an off-the-shelf planner
//! instead of eq. 13. Alg. 1 runs first (sag's own run, its files under
//! `sag/`); then, offline, at each of its decisions every arm's goal
//! configuration is the inverse kinematics of the hand position Alg. 1
//! wanted (damped least squares on `s0, s1, e0, e1`, wrists at 0), and the
//! path to it from where the arm is by then is planned with RRT-connect
//! (openrr's `rrt` crate) in joint space, every configuration checked
//! against the joint limits, the robot's own body and the human as the
//! robot saw them at that decision (`d_safe`, contacts Alg. 1 allowed left
//! out). The paths are timed at a fraction of the joint speed limits and
//! played back through the same tracking loop, eq. 13 (motion-mimicking
//! weights) and decorators as every other method, so that only the arm
//! motion differs. The planner only knows where the target is now: the
//! paper's explanation of why B2's paths are long and its gestures
//! awkward. A decision whose plan fails leaves that arm where it is.
//!
//! The RRT's random configurations come from a Xoshiro256PlusPlus seeded
//! by the run's seed, the decision and the arm, so a seeded run is
//! reproducible bit for bit. `rrt::smooth_path` is not used: it draws from
//! the thread's generator, which no seed reaches.

use std::cell::RefCell;
use std::path::Path;

use glam::{DMat3, DVec3};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_control::{Mode, desired_from_arm_angles};
use sag_hal::{ArmSide, HumanFrame, RobotGeometry, human_points_or};
use sag_kinematics::geometry::Capsule;
use sag_kinematics::{BasePose, Baxter, Chain, JointLimits, KinematicsError};
use sag_run::{RunOptions, run_in_sim};
use sag_sim::SimError;
use sag_sim::replay::{
    ArmPlan, Policy, ReplayOptions, START_MARGIN, TrackPlan, agent2_grounding, start_arms,
};
use sag_skeleton::Sequence;

use crate::EvalError;
use crate::methods::{Method, Sag, Trial};

/// The planner's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct PlannerSettings {
    /// RRT-connect's extension step in joint space, radians (also the
    /// spacing at which a path's configurations are checked).
    pub extend: f64,
    /// RRT-connect's iterations before a plan counts as failed.
    pub max_tries: usize,
    /// The paths' speed as a fraction of each joint's speed limit.
    pub speed_scale: f64,
    /// Inverse-kinematics iterations at most.
    pub ik_iterations: usize,
    /// Inverse kinematics stops when the hand is this close, metres.
    pub ik_tolerance: f64,
    /// Damping of the least squares, metres.
    pub ik_damping: f64,
    /// Inverse-kinematics attempts from random configurations after the
    /// one from where the arm is, until a collision-free solution reaches
    /// the hand position (MoveIt's collision-aware IK does the same).
    pub ik_restarts: usize,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        PlannerSettings {
            extend: 0.05,
            max_tries: 2000,
            speed_scale: 1.0,
            ik_iterations: 100,
            ik_tolerance: 0.005,
            ik_damping: 0.05,
            ik_restarts: 8,
        }
    }
}

/// B2.
#[derive(Debug, Clone, Default)]
pub struct B2 {
    sag: Sag,
    /// The planner's settings.
    pub planner: PlannerSettings,
    /// The tracking loop's settings (its `d_safe` is also the planner's).
    pub options: ReplayOptions,
}

impl B2 {
    /// B2 on top of Alg. 1 run with `options`.
    pub fn with_run_options(options: RunOptions) -> Self {
        let mut sag = Sag::default();
        sag.options = options;
        B2 {
            sag,
            ..B2::default()
        }
    }
}

/// One arm's planned motion from one decision on: configurations and the
/// time, from the decision, at which each is reached.
#[derive(Debug, Clone, PartialEq)]
pub struct TimedPath {
    /// `(s0, s1, e0, e1)` at each waypoint.
    pub points: Vec<[f64; 4]>,
    /// Seconds from the decision to each waypoint (0 for the first).
    pub times: Vec<f64>,
}

impl TimedPath {
    /// Standing at `q`.
    pub fn still(q: [f64; 4]) -> Self {
        TimedPath {
            points: vec![q],
            times: vec![0.0],
        }
    }

    /// `points` timed so that no joint between two waypoints moves faster
    /// than its `speeds`.
    pub fn timed(points: Vec<[f64; 4]>, speeds: [f64; 4]) -> Self {
        let mut times = Vec::with_capacity(points.len());
        let mut t = 0.0;
        for (k, p) in points.iter().enumerate() {
            if k > 0 {
                let prev = points[k - 1];
                let dt = (0..4)
                    .map(|j| (p[j] - prev[j]).abs() / speeds[j])
                    .fold(0.0, f64::max);
                t += dt;
            }
            times.push(t);
        }
        TimedPath { points, times }
    }

    /// Where the arm is `tau` seconds after the decision (linear between
    /// waypoints; the last one after the path's end).
    pub fn at(&self, tau: f64) -> [f64; 4] {
        let Some(&last) = self.points.last() else {
            return [0.0; 4];
        };
        let k = self.times.partition_point(|&s| s <= tau);
        if k == 0 {
            return self.points[0];
        }
        if k >= self.points.len() {
            return last;
        }
        let (t0, t1) = (self.times[k - 1], self.times[k]);
        let a = if t1 > t0 { (tau - t0) / (t1 - t0) } else { 1.0 };
        let (p0, p1) = (self.points[k - 1], self.points[k]);
        std::array::from_fn(|j| p0[j] + a * (p1[j] - p0[j]))
    }

    /// The path's length in joint space, radians.
    pub fn length(&self) -> f64 {
        self.points
            .windows(2)
            .map(|w| {
                (0..4)
                    .map(|j| (w[1][j] - w[0][j]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .sum()
    }
}

/// One decision of the offline schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// When it starts, seconds.
    pub t: f64,
    /// Where the base goes.
    pub base: BasePose,
    /// `[left, right]` the arms' motion.
    pub arms: [TimedPath; 2],
    /// `[left, right]` the human hand each robot hand may touch.
    pub touch: [Option<usize>; 2],
    /// `[left, right]` whether the plan failed (the arm stood still).
    pub failed: [bool; 2],
    /// Whether Alg. 1 held the robot at this decision (nothing planned).
    pub held: bool,
    /// Wall-clock seconds the inverse kinematics and both plans took.
    pub seconds: f64,
}

/// The damped-least-squares inverse kinematics of `target` (the chain's
/// base frame) over `(s0, s1, e0, e1)` with the wrists at 0, from `from`,
/// within `limits`: the closest configuration it reaches (the target may be
/// out of reach).
pub fn inverse_kinematics(
    chain: &Chain,
    limits: &[JointLimits],
    from: [f64; 4],
    target: DVec3,
    settings: &PlannerSettings,
) -> Result<[f64; 4], KinematicsError> {
    let mut q = from;
    let mut jac = Vec::with_capacity(7);
    let lambda2 = settings.ik_damping * settings.ik_damping;
    for _ in 0..settings.ik_iterations {
        let tip = chain.tip_and_jacobian(&desired_from_arm_angles(q), &mut jac)?;
        let e = target - tip;
        if e.length() < settings.ik_tolerance {
            break;
        }
        // dq = J^T (J J^T + lambda^2 I)^-1 e over the four joints.
        let mut m = DMat3::IDENTITY * lambda2;
        for c in jac.iter().take(4) {
            m += DMat3::from_cols(*c * c.x, *c * c.y, *c * c.z);
        }
        let y = m.inverse() * e;
        let mut moved = 0.0f64;
        for j in 0..4 {
            let step = jac[j].dot(y).clamp(-0.2, 0.2);
            let (lo, hi) = limits
                .get(j)
                .map_or((f64::NEG_INFINITY, f64::INFINITY), |l| (l.lower, l.upper));
            let next = (q[j] + step).clamp(lo, hi);
            moved = moved.max((next - q[j]).abs());
            q[j] = next;
        }
        if moved < 1e-7 {
            break;
        }
    }
    Ok(q)
}

fn four(q: &[f64]) -> [f64; 4] {
    std::array::from_fn(|j| q.get(j).copied().unwrap_or(0.0))
}

fn full(q: [f64; 4]) -> Vec<f64> {
    desired_from_arm_angles(q).to_vec()
}

fn four_gap(a: [f64; 4], b: [f64; 4]) -> f64 {
    (0..4).map(|j| (a[j] - b[j]).powi(2)).sum::<f64>().sqrt()
}

/// Whether `q` (`s0, s1, e0, e1` of `side`, wrists at 0; the other arm at
/// `both`) is within the joint limits and at least `d_safe` from the rest
/// of the robot and from `human` (the pairs in `allowed` left out).
pub fn is_free(
    geometry: &RobotGeometry,
    side: ArmSide,
    both: [[f64; 4]; 2],
    q: &[f64],
    human: &[Capsule],
    allowed: &[(String, String)],
    d_safe: f64,
) -> bool {
    let i = side.index();
    let within = q.len() == 4
        && q.iter()
            .zip(geometry.chains[i].limits())
            .all(|(v, l)| *v >= l.lower && *v <= l.upper);
    if !within {
        return false;
    }
    let mut arms = [full(both[0]), full(both[1])];
    arms[i] = full(four(q));
    geometry
        .clearance_allowing([&arms[0], &arms[1]], &[side], human, allowed)
        .is_ok_and(|d| d >= d_safe)
}

/// The goal configuration of `side` for the hand at `target` (the chain's
/// base frame): [`inverse_kinematics`] from where the arm is and from
/// [`PlannerSettings::ik_restarts`] configurations drawn uniformly within
/// the limits (a Xoshiro256PlusPlus seeded with `seed`), as MoveIt's
/// collision-aware IK tries seeds; of the [`is_free`] solutions, the
/// nearest in joint space to where the arm is among those that reach the
/// target within twice [`PlannerSettings::ik_tolerance`], else the one
/// that came closest to it; with none free, the first (in collision: the
/// plan will refuse it).
#[allow(clippy::too_many_arguments)]
pub fn goal_configuration(
    geometry: &RobotGeometry,
    side: ArmSide,
    now: [[f64; 4]; 2],
    target: DVec3,
    human: &[Capsule],
    allowed: &[(String, String)],
    d_safe: f64,
    settings: &PlannerSettings,
    seed: u64,
) -> Result<[f64; 4], KinematicsError> {
    let i = side.index();
    let chain = &geometry.chains[i];
    let limits = chain.limits();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut first = None;
    // (reaches, how far off or how far from now, q): the least is best.
    let mut best: Option<(bool, f64, [f64; 4])> = None;
    for attempt in 0..=settings.ik_restarts {
        let from = if attempt == 0 {
            now[i]
        } else {
            uniform(&mut rng, limits)
        };
        let q = inverse_kinematics(chain, limits, from, target, settings)?;
        first.get_or_insert(q);
        if !is_free(geometry, side, now, &q, human, allowed, d_safe) {
            continue;
        }
        let off = (chain.tip_position(&full(q))? - target).length();
        let reaches = off < 2.0 * settings.ik_tolerance;
        let key = (!reaches, if reaches { four_gap(q, now[i]) } else { off });
        if best.is_none_or(|b| key < (b.0, b.1)) {
            best = Some((key.0, key.1, q));
        }
    }
    Ok(best.map(|b| b.2).or(first).unwrap_or(now[i]))
}

/// A configuration uniform within `limits` (a joint without finite limits
/// over `[-pi, pi)`).
fn uniform<R: rand::Rng + ?Sized>(rng: &mut R, limits: &[JointLimits]) -> [f64; 4] {
    std::array::from_fn(|j| match limits.get(j) {
        Some(l) if l.lower.is_finite() && l.upper.is_finite() && l.upper > l.lower => {
            rng.random_range(l.lower..l.upper)
        }
        _ => rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
    })
}

/// RRT-connect for one arm from `now[side]` to `goal` in joint space, every
/// configuration [`is_free`]; the random configurations uniform within the
/// joint limits from a Xoshiro256PlusPlus seeded with `seed`. `None` when
/// the goal is in collision (refused before planning, as MoveIt does) or
/// no path was found within [`PlannerSettings::max_tries`]; the start alone
/// when the goal is where the arm is.
#[allow(clippy::too_many_arguments)]
pub fn plan_arm(
    geometry: &RobotGeometry,
    side: ArmSide,
    now: [[f64; 4]; 2],
    goal: [f64; 4],
    human: &[Capsule],
    allowed: &[(String, String)],
    d_safe: f64,
    settings: &PlannerSettings,
    seed: u64,
) -> Option<Vec<[f64; 4]>> {
    let i = side.index();
    if four_gap(goal, now[i]) < 1e-6 {
        return Some(vec![now[i]]);
    }
    let free = |q: &[f64]| is_free(geometry, side, now, q, human, allowed, d_safe);
    if !free(&goal) {
        return None;
    }
    let rng = RefCell::new(Xoshiro256PlusPlus::seed_from_u64(seed));
    let limits = geometry.chains[i].limits();
    let sample = || -> Vec<f64> { uniform(&mut *rng.borrow_mut(), limits).to_vec() };
    rrt::dual_rrt_connect(
        &now[i],
        &goal,
        free,
        sample,
        settings.extend,
        settings.max_tries,
    )
    .ok()
    .map(|path| path.iter().map(|p| four(p)).collect())
}

/// The offline schedule: Alg. 1's decisions in `ticks` turned into
/// planned arm motions, the base starting at `start` and the arms at
/// `arms`.
pub fn schedule(
    geometry: &RobotGeometry,
    ticks: &[sag_infer::Tick],
    start: BasePose,
    arms: [[f64; 4]; 2],
    settings: &PlannerSettings,
    d_safe: f64,
    seed: u64,
) -> Result<Vec<Segment>, EvalError> {
    let kin = |e: KinematicsError| EvalError::Input {
        what: "Baxter".into(),
        why: e.to_string(),
    };
    let speeds: [[f64; 4]; 2] = std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            geometry.chains[i]
                .limits()
                .get(j)
                .map_or(1.0, |l| l.velocity * settings.speed_scale)
                .max(1e-3)
        })
    });
    let mut now = arms;
    let mut base = start;
    let mut human = None;
    let mut out: Vec<Segment> = Vec::new();
    for (k, tick) in ticks.iter().enumerate() {
        if let Some(f) = &tick.human {
            human = human_points_or(&f.skeleton, human.as_ref()).or(human);
        }
        // Where the arms are by now along the previous plan.
        if let Some(prev) = out.last() {
            let tau = tick.t - prev.t;
            now = [prev.arms[0].at(tau), prev.arms[1].at(tau)];
        }
        if tick.status.is_none() && tick.hold.is_none() {
            continue;
        }
        let started = std::time::Instant::now();
        let Some(status) = tick.status else {
            // Alg. 1 held: the arms stop where they are.
            out.push(Segment {
                t: tick.t,
                base,
                arms: [TimedPath::still(now[0]), TimedPath::still(now[1])],
                touch: [None; 2],
                failed: [false; 2],
                held: true,
                seconds: started.elapsed().as_secs_f64(),
            });
            continue;
        };
        base = status.base;
        let human_caps = human
            .as_ref()
            .map(|h| geometry.human_in_base(h, &base))
            .unwrap_or_default();
        let to_base = base.to_pose(geometry.height).inverse();
        let mut arms = [TimedPath::still(now[0]), TimedPath::still(now[1])];
        let mut failed = [false; 2];
        let mut touch = [None; 2];
        for side in ArmSide::BOTH {
            let i = side.index();
            let names = geometry.arms[i].names().collect::<Vec<_>>();
            // The person's hand this arm's hand may touch (the last one
            // Alg. 1 allowed it).
            touch[i] = tick
                .contacts
                .iter()
                .filter(|(r, _)| names.contains(&r.as_str()))
                .filter_map(|(_, h)| {
                    if h.starts_with("human_left") {
                        Some(0)
                    } else if h.starts_with("human_right") {
                        Some(1)
                    } else {
                        None
                    }
                })
                .next_back();
            let target = to_base.apply(status.arms[i].hand);
            let seed = seed ^ ((k as u64) << 1 | i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
            let goal = goal_configuration(
                geometry,
                side,
                now,
                target,
                &human_caps,
                &tick.contacts,
                d_safe,
                settings,
                seed.rotate_left(17),
            )
            .map_err(kin)?;
            match plan_arm(
                geometry,
                side,
                now,
                goal,
                &human_caps,
                &tick.contacts,
                d_safe,
                settings,
                seed,
            ) {
                Some(path) => arms[i] = TimedPath::timed(path, speeds[i]),
                None => failed[i] = true,
            }
            // The other arm plans around this one where it is now.
        }
        out.push(Segment {
            t: tick.t,
            base,
            arms,
            touch,
            failed,
            held: false,
            seconds: started.elapsed().as_secs_f64(),
        });
    }
    Ok(out)
}

/// Plays a schedule back.
struct Playback {
    start: BasePose,
    segments: Vec<Segment>,
}

impl Policy for Playback {
    fn start(&self) -> BasePose {
        self.start
    }

    fn plan(&mut self, t: f64, _: Option<&HumanFrame>) -> Result<TrackPlan, SimError> {
        let k = self.segments.partition_point(|s| s.t <= t + 1e-9);
        let Some(seg) = k.checked_sub(1).and_then(|k| self.segments.get(k)) else {
            return Ok(TrackPlan::hold(self.start));
        };
        let arm = |i: usize| ArmPlan {
            angles: Some(seg.arms[i].at(t - seg.t)),
            mode: Mode::MotionMimicking,
            hand: None,
            touch: seg.touch[i],
        };
        Ok(TrackPlan {
            base: seg.base,
            arms: [arm(0), arm(1)],
        })
    }
}

impl Method for B2 {
    fn name(&self) -> &str {
        "b2"
    }

    fn train(&mut self, category: &str, train: &[Sequence], seed: u64) -> Result<(), EvalError> {
        self.sag.train(category, train, seed)
    }

    fn run(&self, seq: &Sequence, dir: &Path, seed: u64) -> Result<Trial, EvalError> {
        let g = self.sag.grammar().ok_or(EvalError::Untrained("b2"))?;
        let mut opts = self.sag.options.clone();
        opts.seed = seed;
        let sag_dir = dir.join("sag");
        std::fs::create_dir_all(&sag_dir).map_err(|source| EvalError::Io {
            path: sag_dir.clone(),
            source,
        })?;
        let r = run_in_sim(g, seq, &opts, &sag_dir).map_err(|e| EvalError::Input {
            what: seq.meta.name.clone(),
            why: e.to_string(),
        })?;
        let start = crate::reference::start_pose(seq)?;
        let geometry = Baxter::load()
            .map_err(|e| e.to_string())
            .and_then(|b| RobotGeometry::baxter(&b).map_err(|e| e.to_string()))
            .map_err(|why| EvalError::Input {
                what: "Baxter".into(),
                why,
            })?;
        let d_safe = self.options.settings.d_safe;
        let g = agent2_grounding(seq).ok().flatten();
        let arms = start_arms(g.as_ref(), &geometry, d_safe + START_MARGIN).map_err(|e| {
            EvalError::Input {
                what: seq.meta.name.clone(),
                why: e.to_string(),
            }
        })?;
        let segments = schedule(
            &geometry,
            &r.ticks,
            start,
            arms.map(|q| four(&q)),
            &self.planner,
            d_safe,
            seed,
        )?;
        let seconds: Vec<f64> = segments
            .iter()
            .filter(|s| !s.held)
            .map(|s| s.seconds)
            .collect();
        let mut p = Playback { start, segments };
        let mut trial = crate::reference::run_policy(seq, &mut p, &self.options, dir)?;
        trial.planning_seconds = seconds.iter().sum();
        trial.decision_seconds = seconds;
        Ok(trial)
    }
}
