//! Helpers shared by the controller's tests.
#![allow(dead_code, unreachable_pub)]

use parry3d_f64::math::Pose;
use parry3d_f64::shape::Capsule as ParryCapsule;
use sag_kinematics::Baxter;
use sag_kinematics::geometry::Capsule;

/// Surface distance of two capsules by parry3d-f64's own distance query (0
/// when they touch or overlap): a reference independent of the segment
/// closest-point code the controller uses.
pub fn parry_distance(a: &Capsule, b: &Capsule) -> f64 {
    let ca = ParryCapsule::new(a.a, a.b, a.radius);
    let cb = ParryCapsule::new(b.a, b.b, b.radius);
    parry3d_f64::query::distance(&Pose::IDENTITY, &ca, &Pose::IDENTITY, &cb)
        .map(|d| d.distance)
        .unwrap_or(f64::NAN)
}

/// Baxter's left arm at rest, out of the right arm's way.
pub const LEFT_REST: [f64; 7] = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];

/// The right arm's joint values at fractions `u` of each joint's range.
pub fn within(b: &Baxter, u: &[f64]) -> Vec<f64> {
    b.right
        .limits()
        .iter()
        .zip(u)
        .map(|(l, t)| l.lower + t * (l.upper - l.lower))
        .collect()
}
