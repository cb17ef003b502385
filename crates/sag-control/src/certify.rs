//! Certifying the ways a servo may take to a command: the straight lines
//! in joint space from each origin (the start, and where the arm is
//! measured), and with the other arm on its way, the two arms' joint way
//! in lockstep ([`sag_kinematics::way`], with each capsule's sweep bound).

use std::convert::Infallible;

use sag_kinematics::collision::{PlacedCapsule, sweep_along};
use sag_kinematics::geometry::Capsule;
use sag_kinematics::way::Way;
use sag_kinematics::{ArmCapsules, Chain, Pose};

use crate::OtherArm;

/// Where a servo's straight path to a candidate may begin: the joints, the
/// monitored pairs' distances there, and each pair's floor.
pub(crate) struct Origin {
    pub(crate) q: Vec<f64>,
    pub(crate) pairs: Vec<f64>,
    pub(crate) floors: Vec<f64>,
}

/// The other arm on its way: the arm, the pairs between the arms
/// (`(pair, the same capsules' pair against the other arm at its target,
/// the other arm's capsule)`), and how far each of its capsules moves.
pub(crate) type Moving<'s> = (OtherArm<'s>, Vec<(usize, usize, usize)>, Vec<f64>);

/// What certifying a candidate's ways needs: the arm, the obstacles and
/// monitored pairs (`(arm capsule, obstacle)`), the origins, each
/// capsule's sweep radii, and the other arm on its way ([`Moving`]); with
/// buffers of its own.
pub(crate) struct Ways<'s> {
    pub(crate) chain: &'s Chain,
    pub(crate) arm: &'s ArmCapsules,
    pub(crate) obstacles: &'s [&'s Capsule],
    pub(crate) monitored: &'s [(usize, usize)],
    pub(crate) origins: &'s [Origin],
    pub(crate) radii: Vec<Vec<f64>>,
    pub(crate) caps: usize,
    pub(crate) other: Option<Moving<'s>>,
    pub(crate) poses: Vec<Pose>,
    pub(crate) buf: Vec<PlacedCapsule>,
    pub(crate) other_poses: Vec<Pose>,
    pub(crate) other_buf: Vec<PlacedCapsule>,
    pub(crate) path_q: Vec<f64>,
    pub(crate) path_o: Vec<f64>,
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
        // The two arms' joint way, from where this arm is measured (the
        // servos start there) with the other on its way: the pairs between
        // the arms, whose two ends are checked above.
        let (Some((o, pairs, o_swept)), Some(origin)) = (&self.other, origins.last()) else {
            return true;
        };
        let (from, from_d, floors) = (&origin.q, &origin.pairs, &origin.floors);
        // A pair of the two arms moves by both capsules' sweeps.
        let swept = self.swept(from, cand);
        let pair_swept = |i: usize, k: usize| -> f64 {
            let mine = swept.get(monitored[i].0).copied();
            mine.unwrap_or(f64::INFINITY) + o_swept.get(k).copied().unwrap_or(f64::INFINITY)
        };
        // The joint way's end keeps the floors it has at its start.
        if !pairs.iter().all(|&(i, e, _)| end_d[e] >= floors[i]) {
            return false;
        }
        let near: Vec<(usize, usize, usize)> = pairs
            .iter()
            .copied()
            .filter(|&(i, e, k)| from_d[i] + end_d[e] - pair_swept(i, k) < 2.0 * floors[i])
            .collect();
        if near.is_empty() {
            return true;
        }
        let da: Vec<f64> = near.iter().map(|p| from_d[p.0]).collect();
        let db: Vec<f64> = near.iter().map(|p| end_d[p.1]).collect();
        let near_floors: Vec<f64> = near.iter().map(|p| floors[p.0]).collect();
        let near_swept: Vec<f64> = near.iter().map(|&(i, _, k)| pair_swept(i, k)).collect();
        let o = *o;
        let (poses, buf, path_q) = (&mut self.poses, &mut self.buf, &mut self.path_q);
        let (other_poses, other_buf, path_o) =
            (&mut self.other_poses, &mut self.other_buf, &mut self.path_o);
        let mut way = Way::per_pair(
            |a: f64| -> Result<Vec<f64>, Infallible> {
                place_at(chain, arm, from, cand, a, path_q, poses, buf);
                place_at(
                    o.chain,
                    o.arm,
                    o.from,
                    o.to,
                    a,
                    path_o,
                    other_poses,
                    other_buf,
                );
                Ok(near
                    .iter()
                    .map(|&(i, _, k)| {
                        let (ci, _) = monitored[i];
                        match (buf.get(ci), other_buf.get(k)) {
                            (Some(a), Some(b)) => a.capsule.distance(&b.capsule).0,
                            _ => f64::NEG_INFINITY,
                        }
                    })
                    .collect())
            },
            &near_floors,
            near_swept,
        );
        matches!(way.clear_between(0.0, &da, 1.0, &db), Ok(true))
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
