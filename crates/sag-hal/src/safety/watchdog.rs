//! The watchdog.

use super::{Heartbeat, forward};
use crate::{
    ArmSide, BaseCommand, BaseVelocity, Clock, HalError, Intervention, JointCommand, RobotDriver,
};

/// Why the watchdog holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stall {
    Skeleton,
    Commands,
}

/// Holds the robot when its inputs stall: if no valid skeleton frame has
/// beaten the [`Heartbeat`] for `timeout`, or no joint command has come for
/// `timeout`, it commands every joint to its measured position and the base
/// to a stop, and refuses (replaces by the hold) commands while the
/// skeleton is stale; when both streams are fresh again it lets commands
/// through. It acts on [`RobotDriver::tick`], which the control loop calls
/// every `period` seconds, and triggers once a stream has been silent for
/// `timeout - period`, so that the hold is sent, and obeyed by a servo
/// faster than the loop, within the timeout. Before the first frame the skeleton counts
/// as stale: the robot waits for the human.
#[derive(Debug, Clone)]
pub struct Watchdog<D, C> {
    /// The driver wrapped.
    pub inner: D,
    clock: C,
    heartbeat: Heartbeat,
    timeout: f64,
    period: f64,
    last_command: Option<f64>,
    holding: Option<Stall>,
    log: Vec<Intervention>,
    now: f64,
}

impl<D: RobotDriver, C: Clock> Watchdog<D, C> {
    /// Baxter's own command timeout, seconds.
    pub const DEFAULT_TIMEOUT: f64 = 0.2;

    /// Wraps `inner`: a stall longer than `timeout` on `clock` holds the
    /// robot; the loop ticks every `period`.
    pub fn new(inner: D, clock: C, heartbeat: Heartbeat, timeout: f64, period: f64) -> Self {
        Watchdog {
            inner,
            clock,
            heartbeat,
            timeout,
            period,
            last_command: None,
            holding: None,
            log: Vec::new(),
            now: 0.0,
        }
    }

    /// Whether it is holding the robot now.
    pub fn is_holding(&self) -> bool {
        self.holding.is_some()
    }

    /// Silence that triggers a hold: `timeout - period`, but never less than
    /// half the timeout (a loop slower than that cannot keep the promise,
    /// and a zero limit would hold for ever); a nanosecond less, so that
    /// ticks on a grid of `period` are not missed by rounding.
    fn limit(&self) -> f64 {
        (self.timeout - self.period).max(0.5 * self.timeout) - 1e-9
    }

    fn skeleton_stale(&self, now: f64) -> bool {
        self.heartbeat
            .last()
            .is_none_or(|t| now - t >= self.limit())
    }

    fn commands_stale(&self, now: f64) -> bool {
        self.last_command.is_some_and(|t| now - t >= self.limit())
    }

    fn hold(&mut self, why: Stall, now: f64) -> Result<(), HalError> {
        let state = self.inner.state()?;
        for side in ArmSide::BOTH {
            let arm = state.arm(side);
            if !arm.names.is_empty() {
                self.inner.command_joints(&JointCommand::hold(side, arm))?;
            }
        }
        self.inner
            .command_base(&BaseCommand::Velocity(BaseVelocity::ZERO))?;
        if self.holding.is_none() {
            self.note(
                now,
                match why {
                    Stall::Skeleton => "skeleton stream stalled: holding",
                    Stall::Commands => "command stream stalled: holding",
                },
            );
        }
        self.holding = Some(why);
        Ok(())
    }

    fn resume(&mut self, now: f64) {
        if self.holding.take().is_some() {
            self.note(now, "streams back: resuming");
        }
    }

    fn note(&mut self, t: f64, reason: &str) {
        self.log.push(Intervention {
            t,
            by: "watchdog".into(),
            what: "all".into(),
            requested: None,
            sent: None,
            reason: reason.into(),
        });
    }
}

impl<D: RobotDriver, C: Clock> RobotDriver for Watchdog<D, C> {
    forward!(state);
    forward!(drain);

    fn enable(&mut self) -> Result<(), HalError> {
        self.inner.enable()
    }
    fn disable(&mut self) -> Result<(), HalError> {
        self.inner.disable()
    }
    fn emergency_stop(&mut self) -> Result<(), HalError> {
        self.inner.emergency_stop()
    }

    fn tick(&mut self, now: f64) -> Result<(), HalError> {
        self.now = now;
        self.inner.tick(now)?;
        let t = self.clock.now();
        if self.skeleton_stale(t) {
            if self.holding.is_none() {
                self.hold(Stall::Skeleton, t)?;
            }
        } else if self.commands_stale(t) {
            if self.holding.is_none() {
                self.hold(Stall::Commands, t)?;
            }
        } else {
            self.resume(t);
        }
        Ok(())
    }

    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), HalError> {
        let t = self.clock.now();
        self.last_command = Some(t);
        if self.skeleton_stale(t) {
            // The planner works from a human that is no longer there.
            return self.hold(Stall::Skeleton, t);
        }
        self.resume(t);
        self.inner.command_joints(cmd)
    }

    fn command_base(&mut self, cmd: &BaseCommand) -> Result<(), HalError> {
        let t = self.clock.now();
        if self.skeleton_stale(t) {
            return self.hold(Stall::Skeleton, t);
        }
        self.inner.command_base(cmd)
    }
}
