//! The whole stack of decorators in the recommended order, as one driver.

use super::{
    CollisionGuard, Heartbeat, JointPositionLimiter, JointVelocityLimiter, LimitTable,
    RobotGeometry, SharedHuman, Watchdog,
};
use crate::{BaseCommand, Clock, HalError, Intervention, JointCommand, RobotDriver, RobotState};

/// The settings of a [`SafetyStack`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct SafetySettings {
    /// The least clearance the collision guard lets a command reach, metres.
    pub d_safe: f64,
    /// The control period, seconds: the velocity limiter's step and the
    /// guard's look-ahead for base velocities.
    pub period: f64,
    /// The watchdog's timeout, seconds.
    pub timeout: f64,
}

impl SafetySettings {
    /// Settings for a loop commanding every `period` seconds, with `d_safe`
    /// and Baxter's own timeout (0.2 s).
    pub fn new(d_safe: f64, period: f64) -> Self {
        SafetySettings {
            d_safe,
            period,
            timeout: Watchdog::<crate::DummyDriver, crate::SimClock>::DEFAULT_TIMEOUT,
        }
    }

    /// The same with another watchdog timeout.
    pub fn with_timeout(self, timeout: f64) -> Self {
        SafetySettings { timeout, ..self }
    }
}

/// `Watchdog(JointVelocityLimiter(JointPositionLimiter(CollisionGuard(driver))))`:
/// the decorators in the order [`crate::safety`] recommends, built in one
/// call so that a loop cannot forget one or stack them in an unsafe order.
/// The velocity limiter measures each command from what the robot was
/// last sent, after the guard (which it cannot see on its own).
/// [`SafetyStack::driver`] reaches the driver inside (a simulator to
/// advance, a hardware driver to inspect).
#[derive(Debug, Clone)]
pub struct SafetyStack<D, C> {
    stack: Watchdog<JointVelocityLimiter<JointPositionLimiter<CollisionGuard<D>>>, C>,
}

impl<D: RobotDriver, C: Clock> SafetyStack<D, C> {
    /// Wraps `driver`. The guard reads the human from `human`; the watchdog
    /// watches `heartbeat` on `clock`.
    pub fn new(
        driver: D,
        geometry: RobotGeometry,
        limits: LimitTable,
        human: SharedHuman,
        heartbeat: Heartbeat,
        clock: C,
        settings: SafetySettings,
    ) -> Self {
        let guard = CollisionGuard::new(driver, geometry, human, settings.d_safe, settings.period);
        let position = JointPositionLimiter::new(guard, limits.clone());
        let velocity = JointVelocityLimiter::new(position, limits, settings.period);
        SafetyStack {
            stack: Watchdog::new(
                velocity,
                clock,
                heartbeat,
                settings.timeout,
                settings.period,
            ),
        }
    }

    /// The driver inside the stack.
    pub fn driver(&self) -> &D {
        &self.stack.inner.inner.inner.inner
    }

    /// The driver inside the stack, mutably (what it is sent then bypasses
    /// every decorator: for simulators and tests, not for commands).
    pub fn driver_mut(&mut self) -> &mut D {
        &mut self.stack.inner.inner.inner.inner
    }

    /// Whether the watchdog holds the robot now.
    pub fn is_holding(&self) -> bool {
        self.stack.is_holding()
    }
}

impl<D: RobotDriver, C: Clock> RobotDriver for SafetyStack<D, C> {
    fn state(&mut self) -> Result<RobotState, HalError> {
        self.stack.state()
    }
    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), HalError> {
        self.stack.command_joints(cmd)?;
        // The velocity limiter measures the next command from what the
        // robot got, which the guard may have shortened.
        let velocity = &mut self.stack.inner;
        let guard = &velocity.inner.inner;
        if let Some(sent) = guard.sent(cmd.arm) {
            let names = guard.geometry().chains[cmd.arm.index()].joint_names();
            let (names, sent) = (names.to_vec(), sent.to_vec());
            velocity.sync(&names, &sent);
        }
        Ok(())
    }
    fn command_base(&mut self, cmd: &BaseCommand) -> Result<(), HalError> {
        self.stack.command_base(cmd)
    }
    fn enable(&mut self) -> Result<(), HalError> {
        self.stack.enable()
    }
    fn disable(&mut self) -> Result<(), HalError> {
        self.stack.disable()
    }
    fn emergency_stop(&mut self) -> Result<(), HalError> {
        self.stack.emergency_stop()
    }
    fn tick(&mut self, now: f64) -> Result<(), HalError> {
        self.stack.tick(now)
    }
    fn drain_interventions(&mut self, out: &mut Vec<Intervention>) {
        self.stack.drain_interventions(out)
    }
}
