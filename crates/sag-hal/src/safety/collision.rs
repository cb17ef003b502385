//! The collision guard.

use glam::DVec3;
use sag_kinematics::geometry::{Capsule, DisabledPairs, HumanPoints};
use sag_kinematics::{ArmCapsules, BasePose, Baxter, Chain, CollisionModel};

use super::{SharedHuman, forward};
use crate::{
    ArmSide, BaseCommand, BaseVelocity, HalError, Intervention, JointCommand, RobotDriver,
    RobotState,
};

/// What the guard knows of the robot's shape.
#[derive(Debug, Clone)]
pub struct RobotGeometry {
    /// Capsules of the body and both arms.
    pub collision: CollisionModel,
    /// `[left, right]` arm chains.
    pub chains: [Chain; 2],
    /// `[left, right]` arm capsules.
    pub arms: [ArmCapsules; 2],
    /// Link pairs never checked (the SRDF's).
    pub disabled: DisabledPairs,
    /// Height of the chains' base above the floor, metres.
    pub height: f64,
}

impl RobotGeometry {
    /// Baxter's, with the SRDF's disabled pairs, at its pedestal height.
    pub fn baxter(b: &Baxter) -> Result<Self, HalError> {
        Ok(RobotGeometry {
            collision: b.collision.clone(),
            chains: [b.left.clone(), b.right.clone()],
            arms: [b.left_capsules.clone(), b.right_capsules.clone()],
            disabled: DisabledPairs::baxter().map_err(|e| HalError::Kinematics(e.to_string()))?,
            height: Baxter::BASE_HEIGHT,
        })
    }

    /// The arm's joint positions in chain order, from a state.
    pub fn arm_q(&self, state: &RobotState, side: ArmSide) -> Result<Vec<f64>, HalError> {
        self.chains[side.index()]
            .joint_names()
            .iter()
            .map(|n| state.joint(side, n))
            .collect()
    }

    /// The human's capsules in the robot's base frame, for the robot's base at `base`.
    pub fn human_in_base(&self, human: &HumanPoints, base: &BasePose) -> Vec<Capsule> {
        let inv = base.to_pose(self.height).inverse();
        let to = |p: DVec3| inv.apply(p);
        let h = HumanPoints {
            pelvis: to(human.pelvis),
            chest: to(human.chest),
            head: to(human.head),
            shoulders: human.shoulders.map(to),
            elbows: human.elbows.map(to),
            wrists: human.wrists.map(to),
            hands: human.hands.map(to),
        };
        h.capsules()
    }

    /// The smallest clearance, metres, between the capsules of the arms
    /// in `moving` and everything else: the rest of the robot (pairs the
    /// SRDF disables skipped) and the human. With `moving` empty, between
    /// every robot capsule and the human (what moving the base changes).
    pub fn clearance(
        &self,
        q: [&[f64]; 2],
        moving: &[ArmSide],
        human: &[Capsule],
    ) -> Result<f64, HalError> {
        Ok(self
            .closest(q, moving, human)?
            .map_or(f64::INFINITY, |c| c.0))
    }

    /// [`RobotGeometry::clearance`] with the names of the two capsules
    /// that are closest (`None` when no pair is checked).
    pub fn closest(
        &self,
        q: [&[f64]; 2],
        moving: &[ArmSide],
        human: &[Capsule],
    ) -> Result<Option<(f64, String, String)>, HalError> {
        let caps = self
            .collision
            .capsules(&[(&self.chains[0], q[0]), (&self.chains[1], q[1])])
            .map_err(|e| HalError::Kinematics(e.to_string()))?;
        let on = |c: &Capsule, side: ArmSide| self.arms[side.index()].contains(&c.name);
        let moves = |c: &Capsule| moving.is_empty() || moving.iter().any(|&s| on(c, s));
        let same_arm =
            |a: &Capsule, b: &Capsule| ArmSide::BOTH.iter().any(|&s| on(a, s) && on(b, s));
        let mut best: Option<(f64, usize, usize)> = None;
        let mut keep = |d: f64, i: usize, j: usize| {
            if best.is_none_or(|b| d < b.0) {
                best = Some((d, i, j));
            }
        };
        for (i, a) in caps.iter().enumerate() {
            if !moves(a) {
                continue;
            }
            for (j, b) in caps.iter().enumerate() {
                if moving.is_empty() || i == j || same_arm(a, b) || (moves(b) && j < i) {
                    continue;
                }
                if let (Some(la), Some(lb)) = (&a.link, &b.link)
                    && self.disabled.contains(la, lb)
                {
                    continue;
                }
                keep(a.distance(b).0, i, j);
            }
            for (j, h) in human.iter().enumerate() {
                keep(a.distance(h).0, i, caps.len() + j);
            }
        }
        Ok(best.map(|(d, i, j)| {
            let other = match caps.get(j) {
                Some(c) => c.name.clone(),
                None => human
                    .get(j - caps.len())
                    .map_or_else(String::new, |h| format!("human {}", h.name)),
            };
            (d, caps[i].name.clone(), other)
        }))
    }
}

/// Points checked along a joint command's path from the measured configuration.
const PATH_SAMPLES: usize = 4;

/// Refuses or shortens a command that would bring the robot closer than
/// `d_safe` to itself or to the latest human ([`SharedHuman`]).
///
/// A joint command for one arm is checked at the configuration it asks
/// for and at three points on the straight line in joint space to it from
/// the measured configuration (the other arm where it is measured): the moving arm's capsules
/// against the body, the other arm and the human. If that is closer than
/// `d_safe`, the guard sends the furthest point of the straight line from
/// the measured configuration that keeps `d_safe` (found by bisection); if
/// the measured configuration itself is closer already, it passes only a
/// command that increases the clearance and otherwise holds. A base
/// velocity is checked at the pose one `period` ahead and scaled down the
/// same way; a base goal whose pose would be too close is replaced by a
/// stop.
#[derive(Debug, Clone)]
pub struct CollisionGuard<D> {
    /// The driver wrapped.
    pub inner: D,
    geometry: RobotGeometry,
    human: SharedHuman,
    d_safe: f64,
    period: f64,
    log: Vec<Intervention>,
    now: f64,
}

impl<D: RobotDriver> CollisionGuard<D> {
    /// Wraps `inner`; `human` is updated by whoever reads the skeletons;
    /// base velocities are checked `period` seconds ahead.
    pub fn new(
        inner: D,
        geometry: RobotGeometry,
        human: SharedHuman,
        d_safe: f64,
        period: f64,
    ) -> Self {
        CollisionGuard {
            inner,
            geometry,
            human,
            d_safe,
            period,
            log: Vec::new(),
            now: 0.0,
        }
    }

    /// The required clearance, metres.
    pub fn d_safe(&self) -> f64 {
        self.d_safe
    }

    fn human_at(&self, base: &BasePose) -> Vec<Capsule> {
        self.human
            .get()
            .map(|h| self.geometry.human_in_base(&h, base))
            .unwrap_or_default()
    }

    /// The largest `alpha` in `[0, 1]` whose clearance keeps `d_safe`, if
    /// `clear(0)` does; `None` if it does not.
    fn furthest_safe(
        &self,
        clear: impl Fn(f64) -> Result<f64, HalError>,
    ) -> Result<Option<f64>, HalError> {
        if clear(1.0)? >= self.d_safe {
            return Ok(Some(1.0));
        }
        if clear(0.0)? < self.d_safe {
            return Ok(None);
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..12 {
            let mid = 0.5 * (lo + hi);
            if clear(mid)? >= self.d_safe {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(Some(lo))
    }
}

impl<D: RobotDriver> RobotDriver for CollisionGuard<D> {
    forward!(state);
    forward!(switches);
    forward!(tick);
    forward!(drain);

    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), HalError> {
        cmd.validate()?;
        let state = self.inner.state()?;
        let side = cmd.arm;
        let names = self.geometry.chains[side.index()].joint_names();
        let idx = cmd.indices(names)?;
        let cur = self.geometry.arm_q(&state, side)?;
        let mut cand = cur.clone();
        for (&i, p) in idx.iter().zip(&cmd.positions) {
            cand[i] = *p;
        }
        let other = self.geometry.arm_q(&state, side.other())?;
        let human = self.human_at(&state.base);
        let at = |alpha: f64| -> Vec<f64> {
            cur.iter()
                .zip(&cand)
                .map(|(a, b)| a + alpha * (b - a))
                .collect()
        };
        let clear_at = |alpha: f64| -> Result<f64, HalError> {
            let q = at(alpha);
            let both: [&[f64]; 2] = if side == ArmSide::Left {
                [&q, &other]
            } else {
                [&other, &q]
            };
            self.geometry.clearance(both, &[side], &human)
        };
        // The clearance along the way, not only at its end: the servo moves
        // the arm along the straight line in joint space.
        let clear = |alpha: f64| -> Result<f64, HalError> {
            let mut c = f64::INFINITY;
            for k in 1..=PATH_SAMPLES {
                c = c.min(clear_at(alpha * k as f64 / PATH_SAMPLES as f64)?);
            }
            Ok(c)
        };
        let alpha = match self.furthest_safe(clear)? {
            Some(a) => a,
            None if clear(1.0)? >= clear(0.0)? => 1.0,
            None => 0.0,
        };
        if alpha >= 1.0 {
            return self.inner.command_joints(cmd);
        }
        let q = at(alpha);
        let mut out = cmd.clone();
        for ((n, p), &i) in out.names.iter().zip(out.positions.iter_mut()).zip(&idx) {
            self.log.push(Intervention {
                t: self.now,
                by: "collision_guard".into(),
                what: n.clone(),
                requested: Some(*p),
                sent: Some(q[i]),
                reason: format!(
                    "the target comes closer than {:.3} m; {:.0} % of the way sent",
                    self.d_safe,
                    alpha * 100.0
                ),
            });
            *p = q[i];
        }
        self.inner.command_joints(&out)
    }

    fn command_base(&mut self, cmd: &BaseCommand) -> Result<(), HalError> {
        let state = self.inner.state()?;
        if self.human.get().is_none() {
            return self.inner.command_base(cmd);
        }
        let q = [
            self.geometry.arm_q(&state, ArmSide::Left)?,
            self.geometry.arm_q(&state, ArmSide::Right)?,
        ];
        let clear_at = |pose: &BasePose| -> Result<f64, HalError> {
            self.geometry
                .clearance([&q[0], &q[1]], &[], &self.human_at(pose))
        };
        match cmd {
            BaseCommand::Velocity(v) => {
                let ahead = |alpha: f64| {
                    let b = state.base;
                    let (s, c) = b.yaw.sin_cos();
                    let dt = alpha * self.period;
                    BasePose {
                        x: b.x + (c * v.vx - s * v.vy) * dt,
                        y: b.y + (s * v.vx + c * v.vy) * dt,
                        yaw: b.yaw + v.wz * dt,
                    }
                };
                let clear = |alpha: f64| clear_at(&ahead(alpha));
                let alpha = match self.furthest_safe(clear)? {
                    Some(a) => a,
                    None if clear(1.0)? >= clear(0.0)? => 1.0,
                    None => 0.0,
                };
                if alpha >= 1.0 {
                    return self.inner.command_base(cmd);
                }
                let scaled = BaseVelocity {
                    vx: v.vx * alpha,
                    vy: v.vy * alpha,
                    wz: v.wz * alpha,
                };
                self.log.push(Intervention {
                    t: self.now,
                    by: "collision_guard".into(),
                    what: "base".into(),
                    requested: Some(v.vx.hypot(v.vy)),
                    sent: Some(scaled.vx.hypot(scaled.vy)),
                    reason: format!(
                        "the base would come closer than {:.3} m to the human",
                        self.d_safe
                    ),
                });
                self.inner.command_base(&BaseCommand::Velocity(scaled))
            }
            BaseCommand::Goal(goal) => {
                let (now, then) = (clear_at(&state.base)?, clear_at(goal)?);
                if then >= self.d_safe || then >= now {
                    return self.inner.command_base(cmd);
                }
                self.log.push(Intervention {
                    t: self.now,
                    by: "collision_guard".into(),
                    what: "base".into(),
                    requested: None,
                    sent: Some(0.0),
                    reason: format!(
                        "the goal is closer than {:.3} m to the human; stopped",
                        self.d_safe
                    ),
                });
                self.inner
                    .command_base(&BaseCommand::Velocity(BaseVelocity::ZERO))
            }
        }
    }
}
