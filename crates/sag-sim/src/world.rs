//! The world around the robot: the human as capsules, and the cup.

use glam::DVec3;
use sag_hal::ArmSide;
use sag_kinematics::geometry::HumanPoints;
use sag_skeleton::{Joint, Skeleton};

/// The points the human capsules are built from, in the world frame, from a
/// skeleton; `None` if a joint they need is missing or not finite (a
/// missing wrist falls back on the hand, a missing neck on the shoulders'
/// midpoint).
pub fn human_points(s: &Skeleton) -> Option<HumanPoints> {
    human_points_or(s, None)
}

/// [`human_points`], taking a joint the skeleton lacks from `previous`
/// (the last body seen): a frame with a tracking dropout still places the
/// human. `None` if a joint is missing in both.
pub fn human_points_or(s: &Skeleton, previous: Option<&HumanPoints>) -> Option<HumanPoints> {
    let get = |j: Joint| s.get(j).filter(|p| p.is_finite());
    let prev = |f: fn(&HumanPoints) -> DVec3| previous.map(f);
    let shoulders = [
        get(Joint::ShoulderLeft).or(prev(|h| h.shoulders[0]))?,
        get(Joint::ShoulderRight).or(prev(|h| h.shoulders[1]))?,
    ];
    let chest = get(Joint::SpineShoulder)
        .or_else(|| get(Joint::Neck))
        .unwrap_or((shoulders[0] + shoulders[1]) * 0.5);
    let hands = [
        get(Joint::HandLeft).or(prev(|h| h.hands[0]))?,
        get(Joint::HandRight).or(prev(|h| h.hands[1]))?,
    ];
    Some(HumanPoints {
        pelvis: get(Joint::SpineBase)
            .or_else(|| get(Joint::SpineMid))
            .or(prev(|h| h.pelvis))?,
        chest,
        head: get(Joint::Head).or(prev(|h| h.head))?,
        shoulders,
        elbows: [
            get(Joint::ElbowLeft).or(prev(|h| h.elbows[0]))?,
            get(Joint::ElbowRight).or(prev(|h| h.elbows[1]))?,
        ],
        wrists: [
            get(Joint::WristLeft).unwrap_or(hands[0]),
            get(Joint::WristRight).unwrap_or(hands[1]),
        ],
        hands,
    })
}

/// Whether a frame is valid for the watchdog: some joint is tracked and
/// every tracked joint is finite.
pub fn is_valid(s: &Skeleton) -> bool {
    let tracked = s.joints.iter().filter(|j| j.tracking.is_present());
    tracked.clone().count() > 0 && tracked.into_iter().all(|j| j.position.is_finite())
}

/// Where the cup is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CupHolder {
    /// In the human's hand.
    Human,
    /// Taken by a robot hand, at this offset from it (world axes).
    Robot(ArmSide, DVec3),
}

/// The Hand Over cup: it stays in the human's hand unless a robot hand has
/// been within `radius` of its centre for at least `dwell` seconds (the
/// paper: 10 cm, 0.4 s), and from then on moves with that hand.
#[derive(Debug, Clone, PartialEq)]
pub struct Cup {
    /// Take-over distance, metres.
    pub radius: f64,
    /// Take-over dwell, seconds.
    pub dwell: f64,
    /// Who holds it.
    pub holder: CupHolder,
    /// Its centre, world frame.
    pub position: DVec3,
    near_since: [Option<f64>; 2],
}

impl Cup {
    /// A cup in the human's hand at `position`, with the paper's rule.
    pub fn new(position: DVec3) -> Self {
        Cup {
            radius: 0.10,
            dwell: 0.4,
            holder: CupHolder::Human,
            position,
            near_since: [None; 2],
        }
    }

    /// One step at time `t`: the human's cup position (if the human still
    /// holds it and it is seen) and the robot's hands `[left, right]` in
    /// the world. Returns the cup's position.
    pub fn update(&mut self, t: f64, human_cup: Option<DVec3>, hands: [DVec3; 2]) -> DVec3 {
        match self.holder {
            CupHolder::Robot(side, offset) => {
                self.position = hands[side.index()] + offset;
            }
            CupHolder::Human => {
                if let Some(p) = human_cup.filter(|p| p.is_finite()) {
                    self.position = p;
                }
                for side in ArmSide::BOTH {
                    let i = side.index();
                    if (hands[i] - self.position).length() < self.radius {
                        let since = *self.near_since[i].get_or_insert(t);
                        if t - since >= self.dwell {
                            self.holder = CupHolder::Robot(side, self.position - hands[i]);
                            break;
                        }
                    } else {
                        self.near_since[i] = None;
                    }
                }
            }
        }
        self.position
    }
}
