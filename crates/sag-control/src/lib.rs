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
//! Gauss-Newton model of the hand term, exact for the others), subject to
//! the box of limits and one linearised row `d + grad d . delta >= d_safe`
//! per monitored pair (`d` and its gradient from the exact f64
//! closest points of two capsules); a backtracking line search accepts a
//! step only if the true cost decreases and the exact distances stay at least
//! `d_safe` (or do not get worse, if the start was already closer) at the
//! new point. The command is then the last iterate whose ways are clear all
//! along: the straight line in joint space from `theta_prev` to it and,
//! when the request gives the measured joints, from there too (the path a
//! servo that has not arrived takes; a safety layer that checks that path,
//! such as sag-hal's collision guard, then has nothing to cut), and with
//! [`Request::other`], the two arms each anywhere on its way, whatever
//! their pace. If the last iterate's are
//! not, the ones before it, last first, then shorter steps along the first.
//! All along, not at a few points: the ways are certified as the guard
//! certifies them ([`sag_kinematics::way`], with each capsule's sweep radii
//! from `sag_kinematics::collision`), once per solve rather than at every
//! step the line search tries. The QPs are small and dense, and are solved
//! exactly by active-set methods: one with no clearance row (nothing near)
//! is box-constrained (a primal active set), the others by Goldfarb and
//! Idnani's dual active set, with clarabel's interior point only for a QP
//! that neither settles (rows that admit no point). So the cost never rises
//! above its value at `theta_prev`, and the command never leaves the
//! limits.
//!
//! Solvers implement [`ArmSolver`], so another backend can be dropped in and
//! compared. [`Mode`] gives the three control modes of Sec. VII-A.
//!
//! Depends on: `sag-kinematics` (chains, capsules), `clarabel`, `glam`.
//! Must never depend on: the grammar crates; it takes joint angles, hand
//! targets and weights.

use glam::DVec3;
use sag_kinematics::geometry::{Capsule, DisabledPairs};
use sag_kinematics::{ArmCapsules, Chain};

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
    /// The robot's other arm, when it is on its way to a target it was
    /// sent: this arm's ways are then also checked against it at that
    /// target, and the way from the measured joints with both arms moving
    /// at once, at any pace each (as sag-hal's collision guard checks them). `None`: the
    /// other arm stays where `Scene::robot` has it.
    pub other: Option<OtherArm<'a>>,
    /// Desired hand position `h`, if any.
    pub hand_target: Option<DVec3>,
    /// Weights.
    pub weights: Weights,
    /// Control period, seconds.
    pub dt: f64,
}

/// The robot's other arm on its way to a target, in the same frame as
/// [`Request::chain`] (Baxter's two chains share the base frame).
///
/// Each arm's servo keeps to its own straight line in joint space, but at
/// its own pace (one slowed by its speed limit lags the other). So while
/// this arm goes from where it is measured to the command, the other is
/// anywhere on its line from `from` to `to`, and the controller certifies
/// the pairs of the two arms at every pair of fractions of the two lines
/// ([`sag_kinematics::area::ArmsApart`]); this arm's every way is also
/// checked against the other parked at `to`, where it is about to be.
/// `Scene::robot` is expected to hold the other arm's capsules at `from`.
#[derive(Debug, Clone, Copy)]
pub struct OtherArm<'a> {
    /// The other arm's chain.
    pub chain: &'a Chain,
    /// The other arm's collision capsules.
    pub arm: &'a ArmCapsules,
    /// Where the other arm is (measured), chain order.
    pub from: &'a [f64],
    /// The target it was last sent (or is about to be sent), chain order.
    pub to: &'a [f64],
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
    /// The other arm's joint vectors do not match its chain.
    #[error(
        "expected {expected} joint values of the other arm, got {from} measured and {to} target"
    )]
    OtherArmLength {
        /// Degrees of freedom of the other arm's chain.
        expected: usize,
        /// Length of `OtherArm::from`.
        from: usize,
        /// Length of `OtherArm::to`.
        to: usize,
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

mod box_qp;
mod certify;
mod clearance;
mod dense_qp;
#[cfg(test)]
mod qp_reference;
mod sqp;

pub use sqp::ClarabelSqp;
