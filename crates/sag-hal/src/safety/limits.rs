//! Joint position and velocity limiters.

use std::collections::HashMap;

use super::{LimitTable, forward};
use crate::{HalError, Intervention, JointCommand, RobotDriver};

/// Clamps every joint target into the joint's URDF position limits.
/// A command with a non-finite target, or a name the table does not know,
/// is refused with an error and nothing is sent.
#[derive(Debug, Clone)]
pub struct JointPositionLimiter<D> {
    /// The driver wrapped.
    pub inner: D,
    limits: LimitTable,
    log: Vec<Intervention>,
    now: f64,
}

impl<D: RobotDriver> JointPositionLimiter<D> {
    /// Wraps `inner` with `limits`.
    pub fn new(inner: D, limits: LimitTable) -> Self {
        JointPositionLimiter {
            inner,
            limits,
            log: Vec::new(),
            now: 0.0,
        }
    }
}

impl<D: RobotDriver> RobotDriver for JointPositionLimiter<D> {
    forward!(state);
    forward!(command_base);
    forward!(switches);
    forward!(tick);
    forward!(drain);

    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), HalError> {
        cmd.validate()?;
        let mut out = cmd.clone();
        for (n, p) in out.names.iter().zip(out.positions.iter_mut()) {
            let l = self.limits.require(cmd.arm, n)?;
            let c = p.clamp(l.lower, l.upper);
            if c != *p {
                self.log.push(Intervention {
                    t: self.now,
                    by: "position_limit".into(),
                    what: n.clone(),
                    requested: Some(*p),
                    sent: Some(c),
                    reason: format!("outside [{:.4}, {:.4}] rad", l.lower, l.upper),
                });
                *p = c;
            }
        }
        self.inner.command_joints(&out)
    }
}

/// Keeps every joint within its velocity limit: a target may differ from
/// the last target this limiter passed for that joint (or, for the first,
/// from the measured position) by at most `velocity x period`, where
/// `period` is the control period. A target further away is moved to that
/// bound. Refuses what [`JointPositionLimiter`] refuses.
#[derive(Debug, Clone)]
pub struct JointVelocityLimiter<D> {
    /// The driver wrapped.
    pub inner: D,
    limits: LimitTable,
    period: f64,
    last: HashMap<String, f64>,
    log: Vec<Intervention>,
    now: f64,
}

impl<D: RobotDriver> JointVelocityLimiter<D> {
    /// Wraps `inner`: commands come every `period` seconds.
    pub fn new(inner: D, limits: LimitTable, period: f64) -> Self {
        JointVelocityLimiter {
            inner,
            limits,
            period,
            last: HashMap::new(),
            log: Vec::new(),
            now: 0.0,
        }
    }

    /// Forgets the targets passed, so the next command is measured from the
    /// robot's state (after a hold or a re-enable, say).
    pub fn reset(&mut self) {
        self.last.clear();
    }

    /// Takes `positions` of the named joints as the targets last passed:
    /// for a stack whose inner decorators change what this one passes (a
    /// collision guard that shortens a command), so that the next command
    /// is measured from what the robot was sent.
    pub fn sync(&mut self, names: &[String], positions: &[f64]) {
        for (n, p) in names.iter().zip(positions) {
            if p.is_finite() {
                self.last.insert(n.clone(), *p);
            }
        }
    }
}

impl<D: RobotDriver> RobotDriver for JointVelocityLimiter<D> {
    forward!(state);
    forward!(command_base);
    forward!(tick);
    forward!(drain);

    fn enable(&mut self) -> Result<(), HalError> {
        self.reset();
        self.inner.enable()
    }
    fn disable(&mut self) -> Result<(), HalError> {
        self.inner.disable()
    }
    fn emergency_stop(&mut self) -> Result<(), HalError> {
        self.inner.emergency_stop()
    }

    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), HalError> {
        cmd.validate()?;
        let need_state = cmd.names.iter().any(|n| !self.last.contains_key(n));
        let state = if need_state {
            Some(self.inner.state()?)
        } else {
            None
        };
        let mut out = cmd.clone();
        let mut sent = Vec::with_capacity(out.names.len());
        for (n, p) in out.names.iter().zip(out.positions.iter_mut()) {
            let l = self.limits.require(cmd.arm, n)?;
            let from = match (self.last.get(n), &state) {
                (Some(v), _) => *v,
                (None, Some(s)) => s.joint(cmd.arm, n)?,
                (None, None) => return Err(HalError::unknown_joint(cmd.arm, n)),
            };
            let step = (l.velocity * self.period).max(0.0);
            let c = p.clamp(from - step, from + step);
            if c != *p {
                self.log.push(Intervention {
                    t: self.now,
                    by: "velocity_limit".into(),
                    what: n.clone(),
                    requested: Some(*p),
                    sent: Some(c),
                    reason: format!(
                        "faster than {:.3} rad/s over {:.3} s",
                        l.velocity, self.period
                    ),
                });
                *p = c;
            }
            sent.push((n.clone(), c));
        }
        self.inner.command_joints(&out)?;
        self.last.extend(sent);
        Ok(())
    }
}
