//! The human as the safety decorators and the controller see it: the
//! points its capsules are built from, and whether a frame is usable.

use glam::DVec3;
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
