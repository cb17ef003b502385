//! # sag-control: the collision-aware arm controller of eq. 13
//!
//! For one arm at one control step:
//!
//! ```text
//! min over theta in Omega of  w_h |f(theta) - h|^2 + w_a |theta - theta_hat|^2 + w_s |theta - theta_prev|^2
//! ```
//!
//! where `Omega` is the joint limits intersected with `theta_prev +- v_max dt`,
//! and every monitored capsule pair (this arm against the robot's body, its
//! other arm and the human) keeps at least `d_safe`.
//!
//! [`ClarabelSqp`] solves it by sequential quadratic programming: from
//! `theta_prev`, each iteration solves a QP in the step `delta` (the
//! Gauss-Newton model of the hand term, exact for the others) with clarabel,
//! subject to the box of limits and one linearised row `d + grad d . delta >=
//! d_safe` per monitored pair (`d` and its gradient from the exact f64
//! closest points of two capsules); a backtracking line search accepts a
//! step only if the true cost decreases and the exact distances stay at least
//! `d_safe` (or do not get worse, if the start was already closer), at the
//! new point and all along the straight line in joint space from
//! `theta_prev` to it, and, when the request gives the measured joints, from
//! there too (the path a servo that has not arrived takes; a safety layer
//! that checks that path, such as sag-hal's collision guard, then has
//! nothing to cut). All along, not at a few points: the way is certified
//! as the guard certifies it ([`sag_kinematics::way`], with the sweep radii
//! of `sag_kinematics::collision`). A QP
//! with no clearance row (nothing near) is box-constrained and is solved
//! exactly by a small active-set method instead, ten times faster. So the
//! cost never rises above its value at `theta_prev`, and the command never
//! leaves the limits.
//!
//! Solvers implement [`ArmSolver`], so another backend can be dropped in and
//! compared. [`Mode`] gives the three control modes of Sec. VII-A.
//!
//! Depends on: `sag-kinematics` (chains, capsules), `clarabel`, `glam`.
//! Must never depend on: the grammar crates; it takes joint angles, hand
//! targets and weights.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use glam::DVec3;
use sag_kinematics::collision::{PlacedCapsule, sweep_along, sweep_radii};
use sag_kinematics::geometry::{Capsule, DisabledPairs};
use sag_kinematics::way::Way;
use sag_kinematics::{ArmCapsules, Chain};
use std::convert::Infallible;

/// The weights of eq. 13.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// Hand position `w_h` (per square metre).
    pub hand: f64,
    /// Joint angles `w_a` (per square radian).
    pub angles: f64,
    /// Smoothness `w_s` (per square radian).
    pub smooth: f64,
}

/// The three control modes of Sec. VII-A: the large weight is 1, the others
/// 0 to 0.1, as in the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The sub-task has an approaching or holding attribute: reach the hand target.
    HandMoving,
    /// The limb is static: stay put.
    Static,
    /// Otherwise: copy the human's arm angles.
    MotionMimicking,
}

impl Mode {
    /// The weights of the mode.
    pub fn weights(self) -> Weights {
        match self {
            Mode::HandMoving => Weights {
                hand: 1.0,
                angles: 0.01,
                smooth: 0.05,
            },
            Mode::Static => Weights {
                hand: 0.01,
                angles: 0.01,
                smooth: 1.0,
            },
            Mode::MotionMimicking => Weights {
                hand: 0.05,
                angles: 1.0,
                smooth: 0.05,
            },
        }
    }
}

/// The desired joint angles of a 7-joint Baxter arm from the four grounded
/// arm angles `(s0, s1, e0, e1)`: the wrist angles `w0, w1, w2` are 0, as in
/// the paper (Kinect's hand estimates are too unreliable to ground them).
pub fn desired_from_arm_angles(angles: [f64; 4]) -> [f64; 7] {
    [angles[0], angles[1], angles[2], angles[3], 0.0, 0.0, 0.0]
}

/// One control step's request for one arm. All positions in the chain's base frame.
#[derive(Debug, Clone)]
pub struct Request<'a> {
    /// The arm.
    pub chain: &'a Chain,
    /// The arm's collision capsules, resolved against `chain`
    /// ([`sag_kinematics::CollisionModel::arm`]; Baxter's are
    /// `Baxter::left_capsules` and `right_capsules`).
    pub arm: &'a ArmCapsules,
    /// The previous command `theta_prev`: the targets last sent to the arm
    /// (the measured joint positions when there was none).
    pub previous: &'a [f64],
    /// Desired joint angles `theta_hat`; [`desired_from_arm_angles`] builds
    /// them from grounded arm angles with the wrists at 0.
    pub desired: &'a [f64],
    /// The measured joint positions, when known. A servo that has not
    /// arrived at `previous` moves to the new command from here, and a
    /// collision guard checks that path (sag-hal's `CollisionGuard` does),
    /// so the controller checks the straight line from here too, each pair
    /// against its own floor here (`min(d_safe, distance here)`). `None`
    /// checks the path from `previous` only.
    pub measured: Option<&'a [f64]>,
    /// Desired hand position `h`, if any.
    pub hand_target: Option<DVec3>,
    /// Weights.
    pub weights: Weights,
    /// Control period, seconds.
    pub dt: f64,
}

/// What the controller may not touch, and how close it may get.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    /// Capsules of the robot's other parts (torso, head, pedestal, the other
    /// arm), at their current positions. Capsules of this arm are recomputed.
    pub robot: Vec<Capsule>,
    /// The human's capsules.
    pub human: Vec<Capsule>,
    /// Pairs (this arm's capsule name, robot capsule name) not to check
    /// (from the SRDF, and neighbours on the arm).
    pub skip: Vec<(String, String)>,
}

impl Scene {
    /// The scene for one arm: every capsule of `robot` (all of the robot's
    /// capsules, at their current positions) that is not one of `arm`'s is
    /// an obstacle, the pairs of this arm's capsules and obstacles whose
    /// links `disabled` lists are skipped, and `human` is the person's
    /// capsules.
    pub fn for_arm(
        robot: &[Capsule],
        arm: &ArmCapsules,
        disabled: &DisabledPairs,
        human: Vec<Capsule>,
    ) -> Scene {
        let (arm, others): (Vec<&Capsule>, Vec<&Capsule>) =
            robot.iter().partition(|c| arm.contains(&c.name));
        let mut skip = Vec::new();
        for c in &arm {
            for o in &others {
                if let (Some(a), Some(l)) = (&c.link, &o.link)
                    && disabled.contains(a, l)
                {
                    skip.push((c.name.clone(), o.name.clone()));
                }
            }
        }
        Scene {
            robot: others.into_iter().cloned().collect(),
            human,
            skip,
        }
    }
}

/// Controller settings.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Settings {
    /// Required clearance between monitored capsules, metres.
    pub d_safe: f64,
    /// SQP iterations at most.
    pub max_iterations: usize,
    /// Stop when a step changes the cost by less than this (relative).
    pub tolerance: f64,
    /// Only pairs closer than this are linearised into the QP, metres.
    pub activation: f64,
    /// Levenberg-Marquardt damping added to the QP's Hessian.
    pub damping: f64,
    /// Metres the linearised clearance rows ask beyond each pair's floor:
    /// the distance between capsules is not linear in the joints, so a
    /// step that the linear model keeps exactly at `d_safe` ends a little
    /// inside it, and the line search would refuse every step of an arm
    /// sliding along an obstacle. With the rows tightened the step keeps
    /// clear by the curvature's error, and the exact check stays at
    /// `d_safe`.
    pub buffer: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            d_safe: 0.05,
            max_iterations: 5,
            tolerance: 1e-9,
            activation: 0.3,
            damping: 1e-3,
            buffer: 0.005,
        }
    }
}

/// Why a request cannot be solved: the controller's error type. A solve
/// never fails outright (a robot needs a command every step); it returns a
/// safe command with [`Status::InvalidInput`] holding one of these.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// The joint vectors do not match the chain.
    #[error("expected {expected} joint values, got {previous} previous and {desired} desired")]
    WrongLength {
        /// Degrees of freedom of the chain.
        expected: usize,
        /// Length of `previous`.
        previous: usize,
        /// Length of `desired`.
        desired: usize,
    },
    /// The measured joint values do not match the chain.
    #[error("expected {expected} measured joint values, got {got}")]
    MeasuredLength {
        /// Degrees of freedom of the chain.
        expected: usize,
        /// Length of `measured`.
        got: usize,
    },
    /// A joint value or the hand target is NaN or infinite.
    #[error("non-finite input: {0}")]
    NonFinite(&'static str),
    /// Weights negative, infinite or all zero, or a time step that is not
    /// positive and finite.
    #[error("weights must be finite, non-negative and not all zero, dt positive and finite")]
    BadWeights,
    /// The arm's collision capsules cannot be built for this chain, so no
    /// clearance could be checked: the controller will not run unconstrained.
    #[error("cannot build the arm's collision capsules: {0}")]
    NoCapsules(String),
}

/// How a solve ended.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Status {
    /// Converged (the last step changed the cost by less than the tolerance).
    Converged,
    /// No step from the start lowers the cost within the limits and the
    /// clearances (a constrained stationary point, or one the linearised
    /// model cannot leave): the command is the start.
    NoDescent,
    /// Stopped at the iteration limit; the command is the best safe one found.
    IterationLimit,
    /// A QP of the SQP could not be solved (clarabel did not converge, or
    /// the hand's Jacobian could not be computed); the command is the best
    /// safe one found before it, the start if none.
    QpFailed,
    /// The hand target is farther than the arm reaches; the command goes towards it.
    TargetUnreachable,
    /// Some monitored pair was closer than `d_safe` at the start; the command
    /// brings no such pair closer, and every other pair stays at least
    /// `d_safe` apart.
    StartTooClose,
    /// The input was not usable (NaN, wrong lengths, a chain whose arm capsules
    /// cannot be built, so that no clearance could be checked); the command
    /// is the previous one moved into the limits at most one speed-limited
    /// step (NaN entries replaced by the middle of their range).
    InvalidInput(ControlError),
}

/// The controller's answer.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// Joint positions to send.
    pub q: Vec<f64>,
    /// How the solve ended.
    pub status: Status,
    /// Cost of eq. 13 at `q`.
    pub cost: f64,
    /// SQP iterations run.
    pub iterations: usize,
    /// Smallest monitored clearance at `q`, metres (infinite if nothing is monitored).
    pub clearance: f64,
}

/// A solver of eq. 13.
pub trait ArmSolver {
    /// Solves one control step. Never panics, and never returns a command
    /// outside the joint limits or the speed limits of `previous`.
    fn solve(&mut self, req: &Request<'_>, scene: &Scene) -> Command;
}

/// Sequential QP with clarabel.
///
/// ```
/// use glam::DVec3;
/// use sag_control::{ArmSolver, ClarabelSqp, Mode, Request, Scene};
///
/// let b = sag_kinematics::Baxter::load()?;
/// let q = [0.0, -0.5, 0.0, 1.0, 0.0, 1.0, 0.0];
/// let target = b.right.tip_position(&q)? + DVec3::new(0.0, 0.0, 0.05);
/// let req = Request {
///     chain: &b.right,
///     arm: &b.right_capsules,
///     previous: &q,
///     desired: &q,
///     measured: None,
///     hand_target: Some(target),
///     weights: Mode::HandMoving.weights(),
///     dt: 0.05,
/// };
/// let cmd = ClarabelSqp::default().solve(&req, &Scene::default());
/// let after = (b.right.tip_position(&cmd.q)? - target).length();
/// assert!(after < 0.05 * 0.5, "one step closes more than half of 5 cm: {after}");
/// # Ok::<(), sag_kinematics::KinematicsError>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct ClarabelSqp {
    /// Settings.
    pub settings: Settings,
}

fn cost(req: &Request<'_>, q: &[f64]) -> f64 {
    let mut c = 0.0;
    if let (Some(h), Ok(p)) = (req.hand_target, req.chain.tip_position(q)) {
        c += req.weights.hand * (p - h).length_squared();
    }
    for i in 0..q.len() {
        c += req.weights.angles * (q[i] - req.desired[i]).powi(2)
            + req.weights.smooth * (q[i] - req.previous[i]).powi(2);
    }
    c
}

/// Distances of the monitored pairs at `q` and, for those within
/// `activation`, the gradient of the distance with respect to `q`.
struct Clearances {
    min: f64,
    /// The distance of every monitored pair, in a fixed order.
    pairs: Vec<f64>,
    /// `(pair, distance, gradient)` of the pairs within `activation`.
    rows: Vec<(usize, f64, Vec<f64>)>,
}

/// Where a servo's straight path to a candidate may begin: the joints, the
/// monitored pairs' distances there, and each pair's floor.
struct Origin {
    q: Vec<f64>,
    pairs: Vec<f64>,
    floors: Vec<f64>,
}

fn clearances(
    req: &Request<'_>,
    obstacles: &[&Capsule],
    monitored: &[(usize, usize)],
    q: &[f64],
    settings: &Settings,
    caps: &[PlacedCapsule],
    with_gradients: bool,
) -> Clearances {
    let mut axes = Vec::new();
    if with_gradients {
        let _ = req.chain.axes_into(q, &mut axes);
    }
    let mut min = f64::INFINITY;
    let mut rows = Vec::new();
    let mut pairs = Vec::with_capacity(monitored.len());
    for &(ci, oi) in monitored {
        let (Some(placed), Some(o)) = (caps.get(ci), obstacles.get(oi)) else {
            pairs.push(f64::NEG_INFINITY);
            continue;
        };
        let c = &placed.capsule;
        let (d, p, other) = c.distance(o);
        min = min.min(d);
        pairs.push(d);
        if with_gradients && d < settings.activation && !axes.is_empty() {
            let n = (p - other).normalize_or(DVec3::Z);
            // The closest point p = a + s (b - a) moves as its two ends
            // do, each with the joints up to the last one that moves it.
            let ab = c.b - c.a;
            let s = if ab.length_squared() > 0.0 {
                ((p - c.a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let moves = |end: Option<usize>, i: usize| end.is_some_and(|k| i <= k);
            let grad: Vec<f64> = (0..q.len())
                .map(|i| {
                    let (axis, origin) = axes[i];
                    let mut v = DVec3::ZERO;
                    if moves(placed.moved_by[0], i) {
                        v += (1.0 - s) * axis.cross(c.a - origin);
                    }
                    if moves(placed.moved_by[1], i) {
                        v += s * axis.cross(c.b - origin);
                    }
                    n.dot(v)
                })
                .collect();
            rows.push((pairs.len() - 1, d, grad));
        }
    }
    Clearances { min, pairs, rows }
}

impl ClarabelSqp {
    /// A solver with the given settings.
    pub fn new(settings: Settings) -> Self {
        ClarabelSqp { settings }
    }
}

/// The joint values reachable in one step from `p`: the limits intersected
/// with `p +- v dt`. A `p` outside the limits by more than one step gets the
/// single point one step towards them, never a jump onto them.
fn reach(l: &sag_kinematics::JointLimits, p: f64, dt: f64) -> (f64, f64) {
    let v = l.velocity * dt;
    let lo = l.lower.max(p - v);
    let hi = l.upper.min(p + v);
    if lo <= hi {
        (lo, hi)
    } else if p > l.upper {
        (p - v, p - v)
    } else {
        (p + v, p + v)
    }
}

fn box_of(req: &Request<'_>) -> (Vec<f64>, Vec<f64>) {
    req.chain
        .limits()
        .iter()
        .zip(req.previous)
        .map(|(l, &p)| reach(l, p, req.dt))
        .unzip()
}

impl ArmSolver for ClarabelSqp {
    fn solve(&mut self, req: &Request<'_>, scene: &Scene) -> Command {
        let n = req.chain.dof();
        let fallback = |why: ControlError| {
            let dt = if req.dt > 0.0 && req.dt.is_finite() {
                req.dt
            } else {
                0.0
            };
            let q: Vec<f64> = req
                .chain
                .limits()
                .iter()
                .enumerate()
                .map(|(i, l)| {
                    let p = req.previous.get(i).copied().unwrap_or(f64::NAN);
                    if p.is_finite() {
                        let (lo, hi) = reach(l, p, dt);
                        p.max(lo).min(hi)
                    } else if l.lower.is_finite() && l.upper.is_finite() {
                        0.5 * (l.lower + l.upper)
                    } else {
                        0.0
                    }
                })
                .collect();
            Command {
                q,
                status: Status::InvalidInput(why),
                cost: f64::NAN,
                iterations: 0,
                clearance: f64::NAN,
            }
        };
        if req.previous.len() != n || req.desired.len() != n {
            return fallback(ControlError::WrongLength {
                expected: n,
                previous: req.previous.len(),
                desired: req.desired.len(),
            });
        }
        if req.previous.iter().any(|x| !x.is_finite()) {
            return fallback(ControlError::NonFinite("previous joint values"));
        }
        if req.desired.iter().any(|x| !x.is_finite()) {
            return fallback(ControlError::NonFinite("desired joint values"));
        }
        if let Some(m) = req.measured {
            if m.len() != n {
                return fallback(ControlError::MeasuredLength {
                    expected: n,
                    got: m.len(),
                });
            }
            if m.iter().any(|x| !x.is_finite()) {
                return fallback(ControlError::NonFinite("measured joint values"));
            }
        }
        if req.hand_target.is_some_and(|h| !h.is_finite()) {
            return fallback(ControlError::NonFinite("hand target"));
        }
        let w = req.weights;
        if !(w.hand >= 0.0
            && w.angles >= 0.0
            && w.smooth >= 0.0
            && req.dt > 0.0
            && req.dt.is_finite()
            && (w.hand + w.angles + w.smooth).is_finite()
            && w.hand + w.angles + w.smooth > 0.0)
        {
            return fallback(ControlError::BadWeights);
        }
        let settings = self.settings;
        // The capsules fit the chain (checked on the start below), so this
        // cannot fail for the later iterates.
        let mut poses = Vec::new();
        let mut place = |q: &[f64], out: &mut Vec<PlacedCapsule>| {
            if req.arm.place_into(req.chain, q, &mut poses, out).is_err() {
                out.clear();
            }
        };
        let (lo, hi) = box_of(req);
        // Start from the previous command, clamped into the box.
        let mut q: Vec<f64> = req
            .previous
            .iter()
            .zip(lo.iter().zip(&hi))
            .map(|(p, (l, h))| p.clamp(*l, *h))
            .collect();
        // Without the arm's capsules no clearance can be checked: refuse the
        // request rather than run without collision constraints.
        let start_caps = match req.arm.place(req.chain, &q, &mut Vec::new()) {
            Ok(c) if !c.is_empty() => c,
            Ok(_) => {
                return fallback(ControlError::NoCapsules(
                    "the arm has no capsules".to_owned(),
                ));
            }
            Err(e) => return fallback(ControlError::NoCapsules(e.to_string())),
        };
        // The monitored pairs, once: every arm capsule against every
        // obstacle the scene does not skip.
        let obstacles: Vec<&Capsule> = scene.robot.iter().chain(&scene.human).collect();
        let mut monitored = Vec::new();
        for (ci, pc) in start_caps.iter().enumerate() {
            let c = &pc.capsule;
            for (oi, o) in obstacles.iter().enumerate() {
                let skipped = scene
                    .skip
                    .iter()
                    .any(|(a, b)| (a == &c.name && b == &o.name) || (a == &o.name && b == &c.name));
                if !skipped {
                    monitored.push((ci, oi));
                }
            }
        }
        let clearances = |q: &[f64], caps: &[PlacedCapsule], grad: bool| {
            clearances(req, &obstacles, &monitored, q, &settings, caps, grad)
        };
        let start_cl = clearances(&q, &start_caps, false);
        let mut buf = start_caps.clone();
        let start_ok = start_cl.min >= settings.d_safe;
        // Each pair must stay at least d_safe apart, or, if it started
        // closer, get no closer: a pair that starts too close does not
        // lower the floor of the others.
        let floors: Vec<f64> = start_cl
            .pairs
            .iter()
            .map(|d| d.min(settings.d_safe))
            .collect();
        // The straight lines a servo may take to the command: from the
        // start and, if the arm is measured elsewhere, from there, each
        // with the pair distances and floors at its origin.
        let mut origins = vec![Origin {
            q: q.clone(),
            pairs: start_cl.pairs.clone(),
            floors: floors.clone(),
        }];
        if let Some(m) = req.measured
            && m != q.as_slice()
        {
            place(m, &mut buf);
            let pairs = clearances(m, &buf, false).pairs;
            if buf.len() != start_caps.len() || pairs.len() != floors.len() {
                return fallback(ControlError::NoCapsules(
                    "the arm's capsules cannot be placed at the measured joints".to_owned(),
                ));
            }
            let floors = pairs.iter().map(|d| d.min(settings.d_safe)).collect();
            origins.push(Origin {
                q: m.to_vec(),
                pairs,
                floors,
            });
        }
        // The linearised rows aim at the highest floor of a pair over the
        // origins: the line search holds each origin's.
        let row_floors: Vec<f64> = (0..floors.len())
            .map(|i| {
                origins
                    .iter()
                    .filter_map(|o| o.floors.get(i).copied())
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        let mut path_q = Vec::with_capacity(n);
        let mut end_d = Vec::with_capacity(floors.len());
        let radii = sweep_radii(req.chain, &q, &start_caps);
        let mut current = cost(req, &q);
        let mut status = Status::IterationLimit;
        let mut iterations = 0;
        let mut jac = Vec::with_capacity(n);
        for _ in 0..settings.max_iterations {
            iterations += 1;
            // The QP in delta: 1/2 d' P d + g' d.
            let mut p_mat = vec![vec![0.0; n]; n];
            let mut g = vec![0.0; n];
            if let Some(h) = req.hand_target {
                let Ok(tip) = req.chain.tip_and_jacobian(&q, &mut jac) else {
                    status = Status::QpFailed;
                    break;
                };
                let r = tip - h;
                for i in 0..n {
                    g[i] += 2.0 * w.hand * jac[i].dot(r);
                    for j in 0..n {
                        p_mat[i][j] += 2.0 * w.hand * jac[i].dot(jac[j]);
                    }
                }
            }
            for i in 0..n {
                // Levenberg-Marquardt damping of the model only (the line
                // search judges steps on the true cost): keeps the
                // redundant arm's null-space steps short.
                p_mat[i][i] += 2.0 * (w.angles + w.smooth) + settings.damping;
                g[i] += 2.0 * w.angles * (q[i] - req.desired[i])
                    + 2.0 * w.smooth * (q[i] - req.previous[i]);
            }
            place(&q, &mut buf);
            let cl = clearances(&q, &buf, true);
            // Constraints A d <= b: box, then clearance rows -grad.d <= d - target.
            let mut a_rows: Vec<Vec<f64>> = Vec::new();
            let mut b = Vec::new();
            for i in 0..n {
                let mut e = vec![0.0; n];
                e[i] = 1.0;
                a_rows.push(e.clone());
                b.push(hi[i] - q[i]);
                e[i] = -1.0;
                a_rows.push(e);
                b.push(q[i] - lo[i]);
            }
            for (pair, d, grad) in &cl.rows {
                let target = row_floors.get(*pair).copied().unwrap_or(settings.d_safe);
                a_rows.push(grad.iter().map(|x| -x).collect());
                b.push(d - target - settings.buffer.max(0.0));
            }
            let box_lo: Vec<f64> = (0..n).map(|i| lo[i] - q[i]).collect();
            let box_hi: Vec<f64> = (0..n).map(|i| hi[i] - q[i]).collect();
            // No clearance row: a box-constrained QP, solved exactly by an
            // active-set method; otherwise (or if that fails) clarabel.
            let exact_box = if cl.rows.is_empty() {
                box_qp(&p_mat, &g, &box_lo, &box_hi)
            } else {
                None
            };
            let delta = if let Some(d) = exact_box {
                d
            } else {
                let upper: Vec<Vec<f64>> = (0..n)
                    .map(|i| {
                        (0..n)
                            .map(|j| if j >= i { p_mat[i][j] } else { 0.0 })
                            .collect()
                    })
                    .collect();
                let p_csc = CscMatrix::from(&upper);
                let a_csc = CscMatrix::from(&a_rows);
                let cones = [NonnegativeConeT(b.len())];
                // A 7-variable QP: equilibration and iterative refinement cost more
                // than they bring, and 1e-7 is far below a millimetre or a milliradian.
                let Ok(qp_settings) = DefaultSettingsBuilder::default()
                    .verbose(false)
                    .max_iter(50)
                    .equilibrate_enable(false)
                    .iterative_refinement_enable(false)
                    .tol_gap_abs(1e-7)
                    .tol_gap_rel(1e-7)
                    .tol_feas(1e-7)
                    .build()
                else {
                    status = Status::QpFailed;
                    break;
                };
                let Ok(mut solver) =
                    DefaultSolver::new(&p_csc, &g, &a_csc, &b, &cones, qp_settings)
                else {
                    status = Status::QpFailed;
                    break;
                };
                solver.solve();
                if !matches!(
                    solver.solution.status,
                    SolverStatus::Solved | SolverStatus::AlmostSolved
                ) {
                    status = Status::QpFailed;
                    break;
                }
                solver.solution.x.clone()
            };
            // Backtracking line search on the true cost and exact clearances.
            let mut alpha = 1.0;
            let mut accepted = false;
            while alpha > 1e-3 {
                let cand: Vec<f64> = q
                    .iter()
                    .zip(&delta)
                    .zip(lo.iter().zip(&hi))
                    .map(|((x, d), (l, h))| (x + alpha * d).clamp(*l, *h))
                    .collect();
                let c = cost(req, &cand);
                // The exact distances at the candidate, and along the
                // straight line in joint space from the start, which is the
                // path a servo takes to it: the SQP's steps add up to a
                // polyline, and a candidate clear of every obstacle can
                // still be reached only by passing closer than the floors.
                let mut keeps = |x: &[f64], buf: &mut Vec<PlacedCapsule>, d: &mut Vec<f64>| {
                    place(x, buf);
                    let m = clearances(x, buf, false);
                    let ok = origins.iter().all(|o| {
                        m.pairs.len() == o.floors.len()
                            && m.pairs.iter().zip(&o.floors).all(|(d, f)| d >= f)
                    });
                    *d = m.pairs;
                    ok
                };
                let mut safe = c < current && keeps(&cand, &mut buf, &mut end_d);
                for origin in &origins {
                    if !safe {
                        break;
                    }
                    let (from, from_d, floors) = (&origin.q, &origin.pairs, &origin.floors);
                    // No point of the arm moves further than `swept` on the
                    // way, so a pair clear of its floor at the two ends by
                    // more than that allows is clear all along; the others
                    // are certified along the way (sag_kinematics::way), as
                    // the collision guard certifies it.
                    let swept = sweep_along(&radii, from, &cand);
                    let near: Vec<usize> = (0..floors.len())
                        .filter(|&i| from_d[i] + end_d[i] - swept < 2.0 * floors[i])
                        .collect();
                    if near.is_empty() {
                        continue;
                    }
                    let pick = |d: &[f64]| -> Vec<f64> { near.iter().map(|&i| d[i]).collect() };
                    let (da, db, near_floors) = (pick(from_d), pick(&end_d), pick(floors));
                    let mut way = Way::new(
                        |a: f64| -> Result<Vec<f64>, Infallible> {
                            path_q.clear();
                            path_q.extend(from.iter().zip(&cand).map(|(s, e)| s + a * (e - s)));
                            place(&path_q, &mut buf);
                            Ok(near
                                .iter()
                                .map(|&i| {
                                    let (ci, oi) = monitored[i];
                                    match (buf.get(ci), obstacles.get(oi)) {
                                        (Some(pc), Some(o)) => pc.capsule.distance(o).0,
                                        _ => f64::NEG_INFINITY,
                                    }
                                })
                                .collect())
                        },
                        &near_floors,
                        swept,
                    );
                    safe = matches!(way.clear_between(0.0, &da, 1.0, &db), Ok(true));
                }
                if safe {
                    let change = current - c;
                    q = cand;
                    current = c;
                    accepted = true;
                    if change <= settings.tolerance * current.max(1e-12) {
                        status = Status::Converged;
                    }
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                // Nothing accepted at all: say so rather than claim convergence.
                status = if iterations == 1 {
                    Status::NoDescent
                } else {
                    Status::Converged
                };
                break;
            }
            if status == Status::Converged {
                break;
            }
        }
        place(&q, &mut buf);
        let clearance = clearances(&q, &buf, false).min;
        if !start_ok {
            status = Status::StartTooClose;
        } else if let Some(h) = req.hand_target {
            let reach = arm_reach(req.chain);
            let base = req
                .chain
                .forward(&vec![0.0; n])
                .ok()
                .and_then(|f| f.first().map(|p| p.translation))
                .unwrap_or_default();
            if (h - base).length() > reach {
                status = Status::TargetUnreachable;
            }
        }
        Command {
            q,
            status,
            cost: current,
            iterations,
            clearance,
        }
    }
}

/// Solves `min 1/2 d' P d + g' d` subject to `lo <= d <= hi` exactly, for a
/// symmetric positive definite `P` of a few variables, by a primal
/// active-set method: solve for the free variables with the bound ones
/// fixed, move the most violated free variable onto its bound, release the
/// bound variable whose multiplier has the wrong sign, repeat. Returns
/// `None` if it does not settle in 100 rounds or the result fails its KKT
/// check (the caller then uses clarabel).
fn box_qp(p: &[Vec<f64>], g: &[f64], lo: &[f64], hi: &[f64]) -> Option<Vec<f64>> {
    let n = g.len();
    // 0 free, -1 at lower, +1 at upper.
    let mut state = vec![0i8; n];
    let mut d = vec![0.0; n];
    for _ in 0..100 {
        let free: Vec<usize> = (0..n).filter(|&i| state[i] == 0).collect();
        for i in 0..n {
            if state[i] < 0 {
                d[i] = lo[i];
            } else if state[i] > 0 {
                d[i] = hi[i];
            }
        }
        let m = free.len();
        let mut a = vec![vec![0.0; m]; m];
        let mut rhs = vec![0.0; m];
        for (r, &i) in free.iter().enumerate() {
            rhs[r] = -g[i]
                - (0..n)
                    .filter(|&j| state[j] != 0)
                    .map(|j| p[i][j] * d[j])
                    .sum::<f64>();
            for (c, &j) in free.iter().enumerate() {
                a[r][c] = p[i][j];
            }
        }
        let x = cholesky_solve(&mut a, &rhs)?;
        let mut worst: Option<(usize, f64, i8)> = None;
        for (r, &i) in free.iter().enumerate() {
            let (amount, side) = if x[r] < lo[i] {
                (lo[i] - x[r], -1)
            } else if x[r] > hi[i] {
                (x[r] - hi[i], 1)
            } else {
                (0.0, 0)
            };
            if side != 0 && worst.is_none_or(|w| amount > w.1) {
                worst = Some((i, amount, side));
            }
        }
        if let Some((i, _, side)) = worst {
            state[i] = side;
            continue;
        }
        for (r, &i) in free.iter().enumerate() {
            d[i] = x[r];
        }
        let grad: Vec<f64> = (0..n)
            .map(|i| g[i] + (0..n).map(|j| p[i][j] * d[j]).sum::<f64>())
            .collect();
        let release = (0..n)
            .filter(|&i| (state[i] < 0 && grad[i] < -1e-12) || (state[i] > 0 && grad[i] > 1e-12))
            .max_by(|&a, &b| grad[a].abs().total_cmp(&grad[b].abs()));
        match release {
            Some(i) => state[i] = 0,
            None => {
                let ok = (0..n).all(|i| {
                    d[i] >= lo[i] - 1e-12
                        && d[i] <= hi[i] + 1e-12
                        && (state[i] != 0 || grad[i].abs() <= 1e-8 * (1.0 + g[i].abs()))
                });
                return ok.then_some(d);
            }
        }
    }
    None
}

/// Solves `A x = b` for a symmetric positive definite `A` (Cholesky, in place).
fn cholesky_solve(a: &mut [Vec<f64>], b: &[f64]) -> Option<Vec<f64>> {
    let n = b.len();
    for j in 0..n {
        let mut s = a[j][j];
        for k in 0..j {
            s -= a[j][k] * a[j][k];
        }
        if !(s > 0.0) {
            return None;
        }
        let ljj = s.sqrt();
        a[j][j] = ljj;
        for i in j + 1..n {
            let mut t = a[i][j];
            for k in 0..j {
                t -= a[i][k] * a[j][k];
            }
            a[i][j] = t / ljj;
        }
    }
    let mut y = vec![0.0; n];
    for i in 0..n {
        let mut t = b[i];
        for k in 0..i {
            t -= a[i][k] * y[k];
        }
        y[i] = t / a[i][i];
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let mut t = y[i];
        for k in i + 1..n {
            t -= a[k][i] * x[k];
        }
        x[i] = t / a[i][i];
    }
    Some(x)
}

/// The distance from the first joint to the tip with the arm straight: an
/// upper bound of the reach.
fn arm_reach(chain: &Chain) -> f64 {
    let Ok(frames) = chain.forward(&vec![0.0; chain.dof()]) else {
        return f64::INFINITY;
    };
    frames
        .windows(2)
        .map(|w| (w[1].translation - w[0].translation).length())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clarabel_box(p: &[Vec<f64>], g: &[f64], lo: &[f64], hi: &[f64]) -> Vec<f64> {
        let n = g.len();
        let upper: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..n).map(|j| if j >= i { p[i][j] } else { 0.0 }).collect())
            .collect();
        let mut a = Vec::new();
        let mut b = Vec::new();
        for i in 0..n {
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            a.push(e.clone());
            b.push(hi[i]);
            e[i] = -1.0;
            a.push(e);
            b.push(-lo[i]);
        }
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-12)
            .tol_gap_rel(1e-12)
            .tol_feas(1e-12)
            .build()
            .unwrap();
        let mut s = DefaultSolver::new(
            &CscMatrix::from(&upper),
            g,
            &CscMatrix::from(&a),
            &b,
            &[NonnegativeConeT(2 * n)],
            settings,
        )
        .unwrap();
        s.solve();
        s.solution.x.clone()
    }

    #[test]
    fn active_set_box_qp_agrees_with_clarabel() {
        // A deterministic stream of random SPD problems (LCG, no dependency).
        let mut seed = 0x2017_0529_u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..300 {
            let n = 7;
            let m: Vec<Vec<f64>> = (0..n).map(|_| (0..n).map(|_| next()).collect()).collect();
            let mut p = vec![vec![0.0; n]; n];
            for i in 0..n {
                for j in 0..n {
                    p[i][j] = (0..n).map(|k| m[k][i] * m[k][j]).sum::<f64>()
                        + if i == j { 1e-3 } else { 0.0 };
                }
            }
            let g: Vec<f64> = (0..n).map(|_| 2.0 * next()).collect();
            let lo: Vec<f64> = (0..n).map(|_| -0.1 - 0.2 * next().abs()).collect();
            let hi: Vec<f64> = (0..n).map(|_| 0.1 + 0.2 * next().abs()).collect();
            let mine = box_qp(&p, &g, &lo, &hi).expect("active set settles");
            let theirs = clarabel_box(&p, &g, &lo, &hi);
            let f = |d: &[f64]| {
                0.5 * (0..n)
                    .map(|i| d[i] * (0..n).map(|j| p[i][j] * d[j]).sum::<f64>())
                    .sum::<f64>()
                    + (0..n).map(|i| g[i] * d[i]).sum::<f64>()
            };
            assert!(
                f(&mine) <= f(&theirs) + 1e-8,
                "{} vs {}",
                f(&mine),
                f(&theirs)
            );
            for i in 0..n {
                assert!((mine[i] - theirs[i]).abs() < 1e-5, "{mine:?} vs {theirs:?}");
            }
        }
    }
}
