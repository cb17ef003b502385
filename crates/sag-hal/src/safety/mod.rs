//! Safety decorators: each wraps a [`RobotDriver`](crate::RobotDriver) and
//! is one, so they stack in any order (openrr `arci`'s pattern).
//!
//! - [`JointPositionLimiter`]: clamps every target into the URDF limits.
//! - [`JointVelocityLimiter`]: no target moves a joint further from the
//!   last target it passed than the joint's velocity limit allows in one
//!   control period.
//! - [`CollisionGuard`]: refuses, or shortens along the straight line from
//!   the measured configuration, a command that would bring the robot's
//!   capsules closer than `d_safe` to the rest of the robot or to the
//!   latest human capsules ([`SharedHuman`]); a base command likewise.
//! - [`Watchdog`]: when the skeleton stream ([`Heartbeat`]) or the command
//!   stream stalls for longer than its timeout, holds the joints where they
//!   are and stops the base, within the timeout; resumes when data returns.
//!
//! Every change is logged as an [`Intervention`](crate::Intervention).
//!
//! Any order type-checks and each decorator keeps its own promise, but
//! each sees only what the decorators outside it let through, and the robot
//! receives what the innermost one sends. Put the collision guard next to
//! the robot, so that the configuration it checks is the one sent (a
//! limiter inside it could clip a checked target into an unchecked one),
//! and the watchdog outermost, so that its hold passes through every limit:
//!
//! ```text
//! Watchdog(JointVelocityLimiter(JointPositionLimiter(CollisionGuard(robot))))
//! ```
//!
//! [`SafetyStack`] builds exactly that in one call.

mod collision;
mod limits;
mod stack;
mod watchdog;

use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError};

use sag_kinematics::geometry::HumanPoints;
use sag_kinematics::{Chain, JointLimits};

use crate::{ArmSide, HalError};

pub use collision::{CollisionGuard, RobotGeometry};
pub use limits::{JointPositionLimiter, JointVelocityLimiter};
pub use stack::{SafetySettings, SafetyStack};
pub use watchdog::Watchdog;

/// Joint limits by URDF joint name.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LimitTable {
    limits: HashMap<String, JointLimits>,
}

impl LimitTable {
    /// The limits of every joint of the given chains.
    pub fn from_chains(chains: &[&Chain]) -> Self {
        let mut limits = HashMap::new();
        for c in chains {
            for (n, l) in c.joint_names().iter().zip(c.limits()) {
                limits.insert(n.clone(), *l);
            }
        }
        LimitTable { limits }
    }

    /// A joint's limits, if it has any here.
    pub fn get(&self, name: &str) -> Option<&JointLimits> {
        self.limits.get(name)
    }

    /// A joint's limits, or the error that the arm has no such joint.
    pub fn require(&self, arm: ArmSide, name: &str) -> Result<&JointLimits, HalError> {
        self.get(name)
            .ok_or_else(|| HalError::unknown_joint(arm, name))
    }
}

/// The last time a valid skeleton frame arrived, shared between whoever
/// reads the skeleton stream and the [`Watchdog`]. Cloning shares it.
#[derive(Debug, Clone, Default)]
pub struct Heartbeat {
    last: Arc<Mutex<Option<f64>>>,
}

impl Heartbeat {
    /// A heartbeat that has not beaten.
    pub fn new() -> Self {
        Heartbeat::default()
    }
    /// A valid frame arrived at `t`.
    pub fn beat(&self, t: f64) {
        let mut g = self.last.lock().unwrap_or_else(PoisonError::into_inner);
        if g.is_none_or(|l| t > l) {
            *g = Some(t);
        }
    }
    /// When the last one did.
    pub fn last(&self) -> Option<f64> {
        *self.last.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// The latest human body, in the world frame, shared between whoever reads
/// the skeleton stream and the [`CollisionGuard`]. Cloning shares it.
#[derive(Debug, Clone, Default)]
pub struct SharedHuman {
    body: Arc<Mutex<Option<HumanPoints>>>,
    contacts: Arc<Mutex<Vec<(String, String)>>>,
}

impl SharedHuman {
    /// No human seen yet.
    pub fn new() -> Self {
        SharedHuman::default()
    }
    /// The human is now here (world frame).
    pub fn set(&self, body: Option<HumanPoints>) {
        *self.body.lock().unwrap_or_else(PoisonError::into_inner) = body;
    }
    /// Allows contact between these (robot capsule, human capsule) pairs,
    /// by name (`right_hand`, `human_left_hand`): the hand that is to shake,
    /// hold or take may touch its target; every other pair keeps `d_safe`.
    /// Replaces the pairs allowed before; an empty list allows none.
    pub fn allow_contact(&self, pairs: Vec<(String, String)>) {
        *self.contacts.lock().unwrap_or_else(PoisonError::into_inner) = pairs;
    }
    /// The pairs allowed to touch.
    pub fn contacts(&self) -> Vec<(String, String)> {
        self.contacts
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }
    /// The latest body.
    pub fn get(&self) -> Option<HumanPoints> {
        *self.body.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// The decorator boilerplate: forward a method to `self.inner` (`tick`
/// also keeps the time, which stamps the interventions).
macro_rules! forward {
    (state) => {
        fn state(&mut self) -> Result<$crate::RobotState, $crate::HalError> {
            self.inner.state()
        }
    };
    (command_base) => {
        fn command_base(&mut self, cmd: &$crate::BaseCommand) -> Result<(), $crate::HalError> {
            self.inner.command_base(cmd)
        }
    };
    (switches) => {
        fn enable(&mut self) -> Result<(), $crate::HalError> {
            self.inner.enable()
        }
        fn disable(&mut self) -> Result<(), $crate::HalError> {
            self.inner.disable()
        }
        fn emergency_stop(&mut self) -> Result<(), $crate::HalError> {
            self.inner.emergency_stop()
        }
    };
    (tick) => {
        fn tick(&mut self, now: f64) -> Result<(), $crate::HalError> {
            self.now = now;
            self.inner.tick(now)
        }
    };
    (drain) => {
        fn drain_interventions(&mut self, out: &mut Vec<$crate::Intervention>) {
            out.append(&mut self.log);
            self.inner.drain_interventions(out);
        }
    };
}
pub(crate) use forward;
