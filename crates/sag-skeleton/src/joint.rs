//! The joint vocabulary: the 25 joints of Kinect v2, in the order of the
//! Kinect SDK's `JointType` (and of NTU RGB+D files).

use serde::{Deserialize, Serialize};

/// A body joint. Sources provide subsets: SBU (OpenNI) has 15, a robot's
/// upper-body tracker may have 8.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[allow(missing_docs)]
pub enum Joint {
    SpineBase,
    SpineMid,
    Neck,
    Head,
    ShoulderLeft,
    ElbowLeft,
    WristLeft,
    HandLeft,
    ShoulderRight,
    ElbowRight,
    WristRight,
    HandRight,
    HipLeft,
    KneeLeft,
    AnkleLeft,
    FootLeft,
    HipRight,
    KneeRight,
    AnkleRight,
    FootRight,
    SpineShoulder,
    HandTipLeft,
    ThumbLeft,
    HandTipRight,
    ThumbRight,
}

/// Number of joints in the vocabulary.
pub const JOINT_COUNT: usize = 25;

impl Joint {
    /// All joints, in vocabulary order (`Joint::ALL[j.index()] == j`).
    pub const ALL: [Joint; JOINT_COUNT] = [
        Joint::SpineBase,
        Joint::SpineMid,
        Joint::Neck,
        Joint::Head,
        Joint::ShoulderLeft,
        Joint::ElbowLeft,
        Joint::WristLeft,
        Joint::HandLeft,
        Joint::ShoulderRight,
        Joint::ElbowRight,
        Joint::WristRight,
        Joint::HandRight,
        Joint::HipLeft,
        Joint::KneeLeft,
        Joint::AnkleLeft,
        Joint::FootLeft,
        Joint::HipRight,
        Joint::KneeRight,
        Joint::AnkleRight,
        Joint::FootRight,
        Joint::SpineShoulder,
        Joint::HandTipLeft,
        Joint::ThumbLeft,
        Joint::HandTipRight,
        Joint::ThumbRight,
    ];

    /// Position in the vocabulary, 0 to 24.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The name used in files: snake case, e.g. `shoulder_left`.
    pub fn name(self) -> &'static str {
        NAMES[self.index()]
    }

    /// The joint with this file name.
    pub fn from_name(name: &str) -> Option<Joint> {
        NAMES.iter().position(|n| *n == name).map(|i| Joint::ALL[i])
    }

    /// The same joint on the other side of the body (itself for the spine and head).
    pub fn mirror(self) -> Joint {
        use Joint::*;
        match self {
            ShoulderLeft => ShoulderRight,
            ElbowLeft => ElbowRight,
            WristLeft => WristRight,
            HandLeft => HandRight,
            HipLeft => HipRight,
            KneeLeft => KneeRight,
            AnkleLeft => AnkleRight,
            FootLeft => FootRight,
            HandTipLeft => HandTipRight,
            ThumbLeft => ThumbRight,
            ShoulderRight => ShoulderLeft,
            ElbowRight => ElbowLeft,
            WristRight => WristLeft,
            HandRight => HandLeft,
            HipRight => HipLeft,
            KneeRight => KneeLeft,
            AnkleRight => AnkleLeft,
            FootRight => FootLeft,
            HandTipRight => HandTipLeft,
            ThumbRight => ThumbLeft,
            other => other,
        }
    }
}

const NAMES: [&str; JOINT_COUNT] = [
    "spine_base",
    "spine_mid",
    "neck",
    "head",
    "shoulder_left",
    "elbow_left",
    "wrist_left",
    "hand_left",
    "shoulder_right",
    "elbow_right",
    "wrist_right",
    "hand_right",
    "hip_left",
    "knee_left",
    "ankle_left",
    "foot_left",
    "hip_right",
    "knee_right",
    "ankle_right",
    "foot_right",
    "spine_shoulder",
    "hand_tip_left",
    "thumb_left",
    "hand_tip_right",
    "thumb_right",
];

/// How far a joint's position can be trusted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum Tracking {
    /// Seen by the sensor.
    Tracked,
    /// Estimated by the tracker from neighbouring joints (Kinect "inferred").
    Inferred,
    /// Not available in this frame; the position is meaningless.
    #[default]
    Missing,
}

impl Tracking {
    /// The one-letter code used in files: `T`, `I`, `M`.
    pub fn code(self) -> char {
        match self {
            Tracking::Tracked => 'T',
            Tracking::Inferred => 'I',
            Tracking::Missing => 'M',
        }
    }

    /// The tracking state with this code.
    pub fn from_code(c: &str) -> Option<Tracking> {
        match c {
            "T" => Some(Tracking::Tracked),
            "I" => Some(Tracking::Inferred),
            "M" => Some(Tracking::Missing),
            _ => None,
        }
    }

    /// Whether the position is there at all (tracked or inferred).
    pub fn is_present(self) -> bool {
        self != Tracking::Missing
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_mirror_is_an_involution() {
        for j in Joint::ALL {
            assert_eq!(Joint::from_name(j.name()), Some(j));
            assert_eq!(Joint::ALL[j.index()], j);
            assert_eq!(j.mirror().mirror(), j);
        }
        assert_eq!(Joint::from_name("elbow"), None);
    }
}
