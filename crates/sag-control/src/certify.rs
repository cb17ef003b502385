//! Certifying the ways a servo may take to a command: the straight lines
//! in joint space from each origin (the start, and where the arm is
//! measured), and with the other arm on its way, the two arms at every
//! pair of fractions of their two ways, whatever their timing
//! ([`sag_kinematics::way`], with each capsule's sweep bound).

use std::convert::Infallible;

use sag_kinematics::area::{Apart, ArmsApart};
use sag_kinematics::collision::{PlacedCapsule, sweep_along};
use sag_kinematics::geometry::Capsule;
use sag_kinematics::way::Way;
use sag_kinematics::{ArmCapsules, Chain, KinematicsError, Pose};

/// Where a servo's straight path to a candidate may begin: the joints, the
/// monitored pairs' distances there, and each pair's floor.
pub(crate) struct Origin {
    pub(crate) q: Vec<f64>,
    pub(crate) pairs: Vec<f64>,
    pub(crate) floors: Vec<f64>,
}

/// What certifying a candidate's ways needs: the arm, the obstacles and
/// monitored pairs (`(arm capsule, obstacle)`), the origins, each
/// capsule's sweep radii, and the pairs between this arm from where it is
/// measured and the other arm on its way ([`ArmsApart`]); with buffers of
/// its own.
pub(crate) struct Ways<'s> {
    pub(crate) chain: &'s Chain,
    pub(crate) arm: &'s ArmCapsules,
    pub(crate) obstacles: &'s [&'s Capsule],
    pub(crate) monitored: &'s [(usize, usize)],
    pub(crate) origins: &'s [Origin],
    pub(crate) radii: Vec<Vec<f64>>,
    pub(crate) caps: usize,
    pub(crate) other: Option<Result<ArmsApart<'s>, KinematicsError>>,
    pub(crate) poses: Vec<Pose>,
    pub(crate) buf: Vec<PlacedCapsule>,
    pub(crate) path_q: Vec<f64>,
}

impl Ways<'_> {
    /// How far each capsule moves at most on the way from `from` to `to`
    /// (without the radii, without bound).
    fn swept(&self, from: &[f64], to: &[f64]) -> Vec<f64> {
        (0..self.caps)
            .map(|c| {
                self.radii
                    .get(c)
                    .map_or(f64::INFINITY, |r| sweep_along(r, from, to))
            })
            .collect()
    }

    /// Whether every way to `cand` keeps every pair at its floor, given
    /// the pair distances at `cand` (`end_d`, which the caller has checked
    /// against every origin's floors).
    pub(crate) fn clear(&mut self, cand: &[f64], end_d: &[f64]) -> bool {
        let Ways {
            chain,
            arm,
            obstacles,
            monitored,
            origins,
            ..
        } = *self;
        for origin in origins {
            let (from, from_d, floors) = (&origin.q, &origin.pairs, &origin.floors);
            // No point of a capsule moves further than its sweep on the
            // way, so a pair clear of its floor at the two ends by more
            // than that allows is clear all along; the others are
            // certified along the way, as the collision guard certifies it.
            let swept = self.swept(from, cand);
            let pair_swept = |i: usize| swept.get(monitored[i].0).copied();
            let near: Vec<usize> = (0..floors.len())
                .filter(|&i| {
                    pair_swept(i).is_none_or(|s| from_d[i] + end_d[i] - s < 2.0 * floors[i])
                })
                .collect();
            if near.is_empty() {
                continue;
            }
            let pick = |d: &[f64]| -> Vec<f64> { near.iter().map(|&i| d[i]).collect() };
            let (da, db, near_floors) = (pick(from_d), pick(end_d), pick(floors));
            let near_swept: Vec<f64> = near
                .iter()
                .map(|&i| pair_swept(i).unwrap_or(f64::INFINITY))
                .collect();
            let (poses, buf, path_q) = (&mut self.poses, &mut self.buf, &mut self.path_q);
            let mut way = Way::per_pair(
                |a: f64| -> Result<Vec<f64>, Infallible> {
                    place_at(chain, arm, from, cand, a, path_q, poses, buf);
                    Ok(near
                        .iter()
                        .map(|&i| {
                            let (ci, oi) = monitored[i];
                            match (buf.get(ci), obstacles.get(oi)) {
                                (Some(pc), Some(o)) => pc.capsule.distance(o).0,
                                _ => f64::NEG_INFINITY,
                            }
                        })
                        .collect())
                },
                &near_floors,
                near_swept,
            );
            if !matches!(way.clear_between(0.0, &da, 1.0, &db), Ok(true)) {
                return false;
            }
        }
        // The two arms at once, from where this arm is measured (the
        // servos start there) with the other on its way, each anywhere on
        // its own line whatever their timing: the pairs between the arms,
        // at every pair of fractions of the two lines.
        let (Some(apart), Some(origin)) = (&self.other, origins.last()) else {
            return true;
        };
        // An arm that cannot be placed is not shown clear.
        apart.as_ref().is_ok_and(|apart| {
            matches!(
                apart.check(cand, &self.swept(&origin.q, cand)),
                Ok(Apart { clear: true, .. })
            )
        })
    }
}

/// Places `arm` at the point `a` of the straight line from `from` to `to`
/// (`path` holds the joints); no capsules when they cannot be placed, which
/// a pair then reads as not clear.
#[allow(clippy::too_many_arguments)]
fn place_at(
    chain: &Chain,
    arm: &ArmCapsules,
    from: &[f64],
    to: &[f64],
    a: f64,
    path: &mut Vec<f64>,
    poses: &mut Vec<Pose>,
    buf: &mut Vec<PlacedCapsule>,
) {
    path.clear();
    path.extend(from.iter().zip(to).map(|(s, e)| s + a * (e - s)));
    if arm.place_into(chain, path, poses, buf).is_err() {
        buf.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sag_kinematics::Baxter;
    use sag_kinematics::collision::capsule_sweep_radii;

    /// Whether the right arm's way from `from` to `to` is certified clear
    /// of a ball at `at` (radius 0.01 m, floor 0.05 m for every pair).
    fn way_clear(b: &Baxter, from: &[f64], to: &[f64], at: glam::DVec3) -> bool {
        let ball = Capsule {
            name: "ball".into(),
            link: None,
            a: at,
            b: at,
            radius: 0.01,
        };
        let obstacles = [&ball];
        let mut poses = Vec::new();
        let (Ok(start), Ok(end)) = (
            b.right_capsules.place(&b.right, from, &mut poses),
            b.right_capsules.place(&b.right, to, &mut poses),
        ) else {
            panic!("Baxter's right arm is placed");
        };
        let monitored: Vec<(usize, usize)> = (0..start.len()).map(|c| (c, 0)).collect();
        let dist = |caps: &[PlacedCapsule]| -> Vec<f64> {
            caps.iter().map(|p| p.capsule.distance(&ball).0).collect()
        };
        let (from_d, end_d) = (dist(&start), dist(&end));
        let floors = vec![0.05; monitored.len()];
        assert!(
            from_d.iter().chain(&end_d).all(|d| *d > 0.1),
            "both ends are clear: {from_d:?} {end_d:?}"
        );
        let origins = [Origin {
            q: from.to_vec(),
            pairs: from_d,
            floors,
        }];
        let mut ways = Ways {
            chain: &b.right,
            arm: &b.right_capsules,
            obstacles: &obstacles,
            monitored: &monitored,
            origins: &origins,
            radii: capsule_sweep_radii(&b.right, from, &start),
            caps: start.len(),
            other: None,
            poses: Vec::new(),
            buf: start,
            path_q: Vec::new(),
        };
        ways.clear(to, &end_d)
    }

    /// A bend of the elbow by 2.6 rad whose two ends are far (0.54 m) from
    /// a ball at the middle of the hand's arc is not clear; the same bend
    /// with the ball 0.6 m off the arc's plane is. The hand's two end
    /// distances sum to less than its sweep bound (1.88 m) but to more than
    /// half of it, so a pre-filter that under-counts the sweep by half
    /// passes the way unchecked (an elbow, not a shoulder: the bound is
    /// tight enough there for the difference to show).
    #[test]
    fn a_way_through_a_ball_between_clear_ends_is_not_clear() {
        let Ok(b) = Baxter::load() else {
            panic!("Baxter loads");
        };
        let from = [0.0, -0.3, 0.0, 0.0, 0.0, 0.0, 0.0];
        let to = [0.0, -0.3, 0.0, 2.6, 0.0, 0.0, 0.0];
        let mid: Vec<f64> = from.iter().zip(&to).map(|(a, c)| 0.5 * (a + c)).collect();
        let Ok(at) = b.right.tip_position(&mid) else {
            panic!("the middle is placed");
        };
        assert!(!way_clear(&b, &from, &to, at), "through the ball");
        let (Ok(a), Ok(c)) = (b.right.tip_position(&from), b.right.tip_position(&to)) else {
            panic!("the ends are placed");
        };
        let off = at + 0.6 * (a - at).cross(c - at).normalize();
        assert!(way_clear(&b, &from, &to, off), "0.6 m off the arc's plane");
    }
}
