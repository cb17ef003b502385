//! The evaluation's measures, the same for every method: computed from the
//! steps a run recorded and from the recording itself, never from what a
//! method says of itself.

use glam::DVec3;
use sag_dist::angle_diff;
use sag_kinematics::{BasePose, Baxter};
use sag_sim::record::Step;
use sag_skeleton::clean::{CleanConfig, clean};
use sag_skeleton::{Joint, Sequence};
use serde::{Deserialize, Serialize};

use crate::EvalError;

/// `(s0, s1, e0, e1)` of `[left, right]`.
pub type ArmAngles = [[f64; 4]; 2];

/// A hand within this distance, metres, of another touches it (as in
/// `sag run`).
pub const CONTACT_DISTANCE: f64 = sag_run::CONTACT_DISTANCE;
/// How long, seconds, a touch must last to be holding.
pub const CONTACT_DWELL: f64 = sag_run::CONTACT_DWELL;
/// A hand within this distance of another has approached it (the paper's
/// near distance, Sec. VI-C).
pub const NEAR_DISTANCE: f64 = 0.15;

const JOINTS: [&str; 4] = ["s0", "s1", "e0", "e1"];

/// The robot's measured `(s0, s1, e0, e1)` of both arms at a step (`None`
/// when a joint is missing from the record).
pub fn robot_angles(step: &Step) -> Option<ArmAngles> {
    let mut out = [[0.0; 4]; 2];
    for (i, side) in ["left", "right"].iter().enumerate() {
        for (j, name) in JOINTS.iter().enumerate() {
            out[i][j] = *step.robot.joints.get(&format!("{side}_{name}"))?;
        }
    }
    Some(out)
}

/// The paper's measure: the mean absolute difference, radians, between
/// two sequences of both arms' `(s0, s1, e0, e1)`, angles wrapped to
/// `[-pi, pi]` before the absolute value, over every step and the eight
/// angles. `None` when there is nothing to compare (no steps, or the
/// lengths differ).
pub fn mean_joint_angle_difference(robot: &[ArmAngles], reference: &[ArmAngles]) -> Option<f64> {
    if robot.is_empty() || robot.len() != reference.len() {
        return None;
    }
    let mut sum = 0.0;
    for (a, b) in robot.iter().zip(reference) {
        for i in 0..2 {
            for j in 0..4 {
                sum += angle_diff(a[i][j], b[i][j]).abs();
            }
        }
    }
    Some(sum / (robot.len() * 8) as f64)
}

/// Smoothness: the mean over steps and the eight angles of the squared
/// third difference divided by `dt^3` (rad^2 / s^6), the jerk of motion
/// sampled every `dt` seconds. `None` for fewer than four steps or a `dt`
/// that is not positive.
pub fn mean_squared_jerk(q: &[ArmAngles], dt: f64) -> Option<f64> {
    if q.len() < 4 || !(dt > 0.0) || !dt.is_finite() {
        return None;
    }
    let mut sum = 0.0;
    let mut n = 0usize;
    for w in q.windows(4) {
        for i in 0..2 {
            for j in 0..4 {
                let d = w[3][i][j] - 3.0 * w[2][i][j] + 3.0 * w[1][i][j] - w[0][i][j];
                let jerk = d / dt.powi(3);
                sum += jerk * jerk;
                n += 1;
            }
        }
    }
    Some(sum / n as f64)
}

/// What the interaction is for, read off the recorded agent 2 (no labels):
/// the test a robot run passes when it does what agent 2 did.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum Purpose {
    /// Take the object from agent 1 (the recording has one).
    TakeCup,
    /// Hold each `(agent 2's hand, agent 1's hand)` pair (0 left, 1 right):
    /// agent 2 kept them within [`CONTACT_DISTANCE`] for [`CONTACT_DWELL`].
    Hold(Vec<(usize, usize)>),
    /// Bring agent 2's hand within [`NEAR_DISTANCE`] of agent 1's: the pair
    /// agent 2 brought closest, which came that close but did not hold.
    Approach((usize, usize)),
    /// No hand of agent 2 came near agent 1's (Wave Hands): no purpose to
    /// reach that a distance can tell.
    Nothing,
}

fn hands(s: &sag_skeleton::Skeleton) -> [Option<DVec3>; 2] {
    [Joint::HandLeft, Joint::HandRight].map(|j| s.get(j).filter(|p| p.is_finite()))
}

/// The longest unbroken stretch, seconds, of `near` at times `t` (each
/// true sample counts until the next sample).
fn longest_run(t: &[f64], near: &[bool]) -> f64 {
    let mut best = 0.0f64;
    let mut start: Option<f64> = None;
    for k in 0..near.len() {
        let next = t.get(k + 1).copied().unwrap_or(t[k] + median_step(t));
        match (near[k], start) {
            (true, None) => start = Some(t[k]),
            (false, Some(_)) => start = None,
            _ => {}
        }
        if let Some(s) = start {
            best = best.max(next - s);
        }
    }
    best
}

fn median_step(t: &[f64]) -> f64 {
    let mut d: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    d.sort_by(f64::total_cmp);
    d.get(d.len() / 2).copied().unwrap_or(0.0)
}

/// The purpose of `seq` (cleaned first, as the learner sees it).
pub fn purpose(seq: &Sequence) -> Result<Purpose, EvalError> {
    if seq
        .object
        .as_ref()
        .is_some_and(|o| o.iter().any(Option::is_some))
    {
        return Ok(Purpose::TakeCup);
    }
    let mut s = seq.clone();
    clean(&mut s, &CleanConfig::default()).map_err(|e| EvalError::Input {
        what: seq.meta.name.clone(),
        why: e.to_string(),
    })?;
    let t0 = s.timestamps.first().copied().unwrap_or(0.0);
    let t: Vec<f64> = s.timestamps.iter().map(|x| x - t0).collect();
    let mut held = Vec::new();
    let mut closest = (f64::INFINITY, (0, 0));
    for l in 0..2 {
        for h in 0..2 {
            let d: Vec<f64> = s
                .agent2
                .iter()
                .zip(&s.agent1)
                .map(|(a2, a1)| match (hands(a2)[l], hands(a1)[h]) {
                    (Some(p), Some(q)) => (p - q).length(),
                    _ => f64::INFINITY,
                })
                .collect();
            let near: Vec<bool> = d.iter().map(|x| *x < CONTACT_DISTANCE).collect();
            if longest_run(&t, &near) + 1e-9 >= CONTACT_DWELL {
                held.push((l, h));
            }
            let m = d.iter().copied().fold(f64::INFINITY, f64::min);
            if m < closest.0 {
                closest = (m, (l, h));
            }
        }
    }
    Ok(if !held.is_empty() {
        Purpose::Hold(held)
    } else if closest.0 < NEAR_DISTANCE {
        Purpose::Approach(closest.1)
    } else {
        Purpose::Nothing
    })
}

/// The robot's hands, world frame, at a step.
fn robot_hands(b: &Baxter, step: &Step) -> Result<Option<[DVec3; 2]>, EvalError> {
    let base = BasePose {
        x: step.robot.base[0],
        y: step.robot.base[1],
        yaw: step.robot.base[2],
    };
    let mut out = [DVec3::ZERO; 2];
    for (i, chain) in [&b.left, &b.right].into_iter().enumerate() {
        let q: Option<Vec<f64>> = chain
            .joint_names()
            .iter()
            .map(|n| step.robot.joints.get(n.as_str()).copied())
            .collect();
        let Some(q) = q else { return Ok(None) };
        out[i] = chain
            .tip_position_world(&q, &base, Baxter::BASE_HEIGHT)
            .map_err(|e| EvalError::Input {
                what: "the robot".into(),
                why: e.to_string(),
            })?;
    }
    Ok(Some(out))
}

/// Whether a run reached `purpose`: every held pair within
/// [`CONTACT_DISTANCE`] for [`CONTACT_DWELL`] without a break, the
/// approached pair within [`NEAR_DISTANCE`] once, the cup in a robot hand
/// at the end (`cup_taken`). `None` for [`Purpose::Nothing`].
pub fn reached(
    purpose: &Purpose,
    steps: &[Step],
    cup_taken: Option<bool>,
) -> Result<Option<bool>, EvalError> {
    let b = Baxter::load().map_err(|e| EvalError::Input {
        what: "the Baxter model".into(),
        why: e.to_string(),
    })?;
    reached_by(&b, purpose, steps, cup_taken)
}

/// [`reached`] with the robot model already loaded.
pub(crate) fn reached_by(
    b: &Baxter,
    purpose: &Purpose,
    steps: &[Step],
    cup_taken: Option<bool>,
) -> Result<Option<bool>, EvalError> {
    let human = |s: &Step, h: usize| {
        let name = if h == 0 {
            Joint::HandLeft.name()
        } else {
            Joint::HandRight.name()
        };
        s.human.get(name).map(|p| DVec3::from_array(*p))
    };
    let distances = |(l, h): (usize, usize)| -> Result<Vec<f64>, EvalError> {
        steps
            .iter()
            .map(|s| {
                Ok(match (robot_hands(b, s)?, human(s, h)) {
                    (Some(r), Some(p)) => (r[l] - p).length(),
                    _ => f64::INFINITY,
                })
            })
            .collect()
    };
    let t: Vec<f64> = steps.iter().map(|s| s.t).collect();
    Ok(match purpose {
        Purpose::TakeCup => Some(cup_taken == Some(true)),
        Purpose::Nothing => None,
        Purpose::Approach(pair) => Some(distances(*pair)?.iter().any(|d| *d < NEAR_DISTANCE)),
        Purpose::Hold(pairs) => {
            let mut all = true;
            for &pair in pairs {
                let near: Vec<bool> = distances(pair)?
                    .iter()
                    .map(|d| *d < CONTACT_DISTANCE)
                    .collect();
                all &= longest_run(&t, &near) + 1e-9 >= CONTACT_DWELL;
            }
            Some(all)
        }
    })
}

/// What the robot's own motion did to its clearance from the person
/// ([`robot_clearance`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OwnClearance {
    /// Control steps at which the robot's own motion brought it within
    /// `d_safe` of the person, closer than it was.
    pub violations: usize,
    /// The deepest, metres, that one control step of the robot's own
    /// motion took it into `d_safe` (`min(d0, d_safe) - d1` over the
    /// violations; 0 without any). A person who walked deep into the robot
    /// is not the robot's depth: only what its step added counts.
    pub intrusion: f64,
}

/// Control steps at which the robot's own motion brought it within
/// `d_safe` of the person, closer than it was, and how deep one such step
/// went: between two recorded steps, the clearance of the robot where it ended, against the person where
/// they were at the first (agent 1 of `seq` at that time), is below
/// `d_safe` and below the clearance it started from. A person who moves
/// into a robot that stands still does not count: what the controller and
/// the guard answer for (as `sag run`'s `robot_clearance_violations`).
/// Every robot hand may touch the person's hands and forearms, the only
/// contacts any method is allowed.
pub fn robot_clearance(
    steps: &[Step],
    seq: &Sequence,
    geometry: &sag_hal::RobotGeometry,
    d_safe: f64,
) -> Result<OwnClearance, EvalError> {
    let bad = |why: String| EvalError::Input {
        what: seq.meta.name.clone(),
        why,
    };
    let mut allowed = Vec::new();
    for arm in &geometry.arms {
        if let Some(hand) = arm.names().last() {
            for part in ["hand", "forearm"] {
                for side in ["left", "right"] {
                    allowed.push((hand.to_owned(), format!("human_{side}_{part}")));
                }
            }
        }
    }
    let arm_q = |s: &Step, i: usize| -> Result<Vec<f64>, EvalError> {
        geometry.chains[i]
            .joint_names()
            .iter()
            .map(|n| {
                s.robot
                    .joints
                    .get(n)
                    .copied()
                    .ok_or_else(|| bad(format!("joint {n} missing at t = {}", s.t)))
            })
            .collect()
    };
    let base = |s: &Step| BasePose {
        x: s.robot.base[0],
        y: s.robot.base[1],
        yaw: s.robot.base[2],
    };
    let mut human: Option<sag_kinematics::geometry::HumanPoints> = None;
    let mut count = 0;
    let mut intrusion = 0.0f64;
    for w in steps.windows(2) {
        let (s0, s1) = (&w[0], &w[1]);
        if let Some(sk) = seq.agent1.get(sag_sim::replay::frame_at(seq, s0.t)) {
            human = sag_hal::human_points_or(sk, human.as_ref()).or(human);
        }
        let Some(h) = &human else { continue };
        let (q0, q1) = (
            [arm_q(s0, 0)?, arm_q(s0, 1)?],
            [arm_q(s1, 0)?, arm_q(s1, 1)?],
        );
        let clearance = |q: &[Vec<f64>; 2], b: &BasePose| {
            geometry
                .clearance_allowing([&q[0], &q[1]], &[], &geometry.human_in_base(h, b), &allowed)
                .map_err(|e| bad(e.to_string()))
        };
        let d0 = clearance(&q0, &base(s0))?;
        let d1 = clearance(&q1, &base(s1))?;
        if d1 < d_safe - 1e-6 && d1 < d0 - 1e-6 {
            count += 1;
            intrusion = intrusion.max(d0.min(d_safe) - d1);
        }
    }
    Ok(OwnClearance {
        violations: count,
        intrusion,
    })
}
