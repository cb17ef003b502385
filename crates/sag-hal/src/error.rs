//! The crate's error type.

/// What can go wrong talking to hardware.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum HalError {
    /// A command names a joint the arm does not have.
    #[error("unknown joint {joint:?} on the {arm} arm")]
    UnknownJoint {
        /// The arm.
        arm: &'static str,
        /// The joint name.
        joint: String,
    },
    /// A command's names and positions differ in length.
    #[error("a command names {names} joints but gives {positions} positions")]
    LengthMismatch {
        /// Names given.
        names: usize,
        /// Positions given.
        positions: usize,
    },
    /// A command or a frame holds NaN or an infinity.
    #[error("non-finite {what}")]
    NonFinite {
        /// What was not finite.
        what: String,
    },
    /// The robot refuses commands (disabled or emergency-stopped).
    #[error("the robot is {0}; enable it first")]
    NotEnabled(&'static str),
    /// The driver lost its connection or its backend failed.
    #[error("driver: {0}")]
    Backend(String),
    /// Kinematics (a decorator's model) failed.
    #[error("kinematics: {0}")]
    Kinematics(String),
    /// The source has no more frames.
    #[error("the skeleton source is finished")]
    Finished,
}

impl HalError {
    /// Whether a robot in this state takes commands: an emergency stop
    /// refuses them until `enable`, and so does a disabled robot.
    pub fn check_ready(enabled: bool, stopped: bool) -> Result<(), HalError> {
        if stopped {
            Err(HalError::NotEnabled("emergency-stopped"))
        } else if !enabled {
            Err(HalError::NotEnabled("disabled"))
        } else {
            Ok(())
        }
    }

    /// [`HalError::UnknownJoint`] for a joint of an arm.
    pub fn unknown_joint(arm: crate::ArmSide, joint: &str) -> Self {
        HalError::UnknownJoint {
            arm: arm.name(),
            joint: joint.to_owned(),
        }
    }
}
