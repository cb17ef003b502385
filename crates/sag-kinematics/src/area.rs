//! Certifying an area: two ways at once, each at its own fraction, as two
//! arms each on its own straight line in joint space whatever their pace
//! (an arm slowed by its speed limit lags the other, so the lockstep way
//! of two first-order servos is only one of the timings).
//!
//! The bound of [`crate::way`] on a rectangle of the two fractions: no
//! point of a pair moves further than its sweep along each side, so its
//! distance inside is bounded from the corners ([`Area`]). [`ArmsApart`]
//! places each arm once per fraction it looks at and looks inside only at
//! the pairs the bound over the whole square leaves in doubt. sag-control's
//! eq. 13 and sag-hal's collision guard use it for the pairs between the
//! robot's two arms, so that they judge both arms moving alike.

use std::borrow::Cow;
use std::collections::HashMap;
use std::collections::hash_map::Entry;

use crate::collision::ArmCapsules;
use crate::geometry::Capsule;
use crate::way::{MIN_STEP, POINT_BUDGET, RESOLUTION};
use crate::{Chain, KinematicsError};

/// An area being checked: two ways at once, each at its own parameter
/// (`s` along the first, `u` along the second, both in `[0, 1]`), as two
/// arms each on its own straight line in joint space, whatever their
/// timing. The pair distances at each point (`dists(s, u)`), each pair's
/// floor, and per pair the most its points move per unit of `s` and per
/// unit of `u`.
///
/// A pair whose distances at the four corners of a rectangle
/// `[s0, s1] x [u0, u1]` are known is nowhere inside closer than
/// `(d(s0, u0) + d(s1, u1) - moved) / 2` (and the same with the other
/// diagonal), where `moved = sweep_s (s1 - s0) + sweep_u (u1 - u0)`: from
/// any point inside, the two corners of a diagonal are `moved` apart
/// together in those weights. [`Area::clear_within`] halves the longer
/// side (by what a pair in doubt moves along it) of every rectangle that
/// bound leaves in doubt, until no point of a pair in doubt moves more
/// than [`RESOLUTION`] across it, within the same budget of points as a
/// way ([`POINT_BUDGET`]; [`Area::with_budget`] for another).
pub struct Area<'a, F> {
    dists: F,
    floors: &'a [f64],
    sweeps: [Vec<f64>; 2],
    budget: usize,
    exhausted: bool,
}

/// The pair distances at the four corners of a rectangle of an [`Area`]:
/// `(s0, u0)`, `(s1, u0)`, `(s0, u1)`, `(s1, u1)`.
pub type Corners<'c> = [&'c [f64]; 4];

impl<'a, E, F: FnMut(f64, f64) -> Result<Vec<f64>, E>> Area<'a, F> {
    /// An area whose pairs each move at most `along_s[i]` per unit of `s`
    /// and `along_u[i]` per unit of `u` (lengths the floors'; a missing
    /// sweep counts as without bound).
    pub fn per_pair(
        dists: F,
        floors: &'a [f64],
        mut along_s: Vec<f64>,
        mut along_u: Vec<f64>,
    ) -> Self {
        along_s.resize(floors.len(), f64::INFINITY);
        along_u.resize(floors.len(), f64::INFINITY);
        Area {
            dists,
            floors,
            sweeps: [along_s, along_u],
            budget: POINT_BUDGET,
            exhausted: false,
        }
    }

    /// An area along which no pair moves more than `along_s` per unit of
    /// `s` and `along_u` per unit of `u`.
    pub fn new(dists: F, floors: &'a [f64], along_s: f64, along_u: f64) -> Self {
        let n = floors.len();
        Self::per_pair(dists, floors, vec![along_s; n], vec![along_u; n])
    }

    /// The same area with a budget of `points` instead of
    /// [`POINT_BUDGET`].
    pub fn with_budget(mut self, points: usize) -> Self {
        self.budget = points;
        self
    }

    /// The pair distances at `(s, u)`.
    pub fn at(&mut self, s: f64, u: f64) -> Result<Vec<f64>, E> {
        (self.dists)(s, u)
    }

    /// Whether distances `d` keep every pair at its floor (to 1e-12 m).
    pub fn meets(&self, d: &[f64]) -> bool {
        d.len() == self.floors.len() && d.iter().zip(self.floors).all(|(x, f)| *x >= *f - 1e-12)
    }

    /// Whether the budget ran out in some check.
    pub fn exhausted(&self) -> bool {
        self.exhausted
    }

    /// Whether the whole unit square keeps every pair at its floor: its
    /// corners, then inside ([`Area::clear_within`]).
    pub fn clear(&mut self) -> Result<bool, E> {
        let c = [
            self.at(0.0, 0.0)?,
            self.at(1.0, 0.0)?,
            self.at(0.0, 1.0)?,
            self.at(1.0, 1.0)?,
        ];
        if !c.iter().all(|d| self.meets(d)) {
            return Ok(false);
        }
        self.clear_within((0.0, 1.0), (0.0, 1.0), [&c[0], &c[1], &c[2], &c[3]])
    }

    /// Whether the rectangle `s.0..s.1` by `u.0..u.1`, whose corners meet
    /// the floors (distances `c`, [`Corners`]), keeps every pair at its
    /// floor inside.
    pub fn clear_within(
        &mut self,
        s: (f64, f64),
        u: (f64, f64),
        c: Corners<'_>,
    ) -> Result<bool, E> {
        let (ls, lu) = (s.1 - s.0, u.1 - u.0);
        // The pair in doubt that moves most across the rectangle, and
        // along which side.
        let mut doubt: Option<(f64, bool)> = None;
        if ls > MIN_STEP || lu > MIN_STEP {
            for (i, f) in self.floors.iter().enumerate() {
                let (ms, mu) = (self.sweeps[0][i] * ls, self.sweeps[1][i] * lu);
                let moved = ms + mu;
                let ends = (c[0][i] + c[3][i]).max(c[1][i] + c[2][i]);
                if moved <= RESOLUTION || 0.5 * (ends - moved) >= *f {
                    continue;
                }
                // Halve the side along which it moves more (one that is
                // already as short as halving goes, the other).
                let along_s = if ls <= MIN_STEP {
                    false
                } else {
                    lu <= MIN_STEP || ms >= mu
                };
                let most = if moved.is_nan() { f64::INFINITY } else { moved };
                if doubt.is_none_or(|(m, _)| most > m) {
                    doubt = Some((most, along_s));
                }
            }
        }
        let Some((_, along_s)) = doubt else {
            return Ok(true);
        };
        if self.budget < 2 {
            self.exhausted = true;
            return Ok(false);
        }
        self.budget -= 2;
        if along_s {
            let m = 0.5 * (s.0 + s.1);
            let (lo, hi) = ((self.dists)(m, u.0)?, (self.dists)(m, u.1)?);
            Ok(self.meets(&lo)
                && self.meets(&hi)
                && self.clear_within((s.0, m), u, [c[0], &lo, c[2], &hi])?
                && self.clear_within((m, s.1), u, [&lo, c[1], &hi, c[3]])?)
        } else {
            let m = 0.5 * (u.0 + u.1);
            let (lo, hi) = ((self.dists)(s.0, m)?, (self.dists)(s.1, m)?);
            Ok(self.meets(&lo)
                && self.meets(&hi)
                && self.clear_within(s, (u.0, m), [c[0], c[1], &lo, &hi])?
                && self.clear_within(s, (m, u.1), [&lo, &hi, c[2], c[3]])?)
        }
    }
}

/// Points an [`ArmsApart`] check may add: each is a few capsule distances
/// between arms placed once per fraction (a placement per distinct `s` and
/// per distinct `u`, not per point), so the area affords sixteen times a
/// way's budget. A pair that stays near its floor over the area needs a
/// rectangle per few millimetres of both ways, the square of what a way
/// needs: with four times a way's budget, eq. 13 gave up for want of points
/// on 4 334 of about 10 400 area checks in the Pull Up runs of seed 2017 (39 found
/// a pair too close), and the evaluation's two-handed holds in Pull Up fell
/// from 20 of 30 to 12; with sixteen times, 20 again.
pub const AREA_POINT_BUDGET: usize = 16 * POINT_BUDGET;

/// One arm on its way: the straight line in joint space from `from` to
/// `to`, and per capsule of `arm` how far its points move at most on it
/// (`swept[c]`, [`crate::collision::capsule_sweep_radii`] weighed by the
/// joints' travel; a capsule without one counts as moving without bound).
#[derive(Debug, Clone, Copy)]
pub struct ArmOnWay<'a> {
    /// The arm's chain.
    pub chain: &'a Chain,
    /// The arm's capsules.
    pub arm: &'a ArmCapsules,
    /// Where its way starts, chain order.
    pub from: &'a [f64],
    /// Where its way ends.
    pub to: &'a [f64],
    /// How far each capsule moves on the way.
    pub swept: &'a [f64],
}

/// What an [`ArmsApart`] check found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Apart {
    /// Every pair keeps its floor at every pair of fractions.
    pub clear: bool,
    /// The budget ran out: a "not clear" may mean "not shown clear".
    pub exhausted: bool,
}

/// Two arms each anywhere on its own way whatever their timing: the pairs
/// `pairs` (`(capsule of a, capsule of b)`) and their floors (`floors[k]`
/// for `pairs[k]`), with arm `b`'s way and arm `a`'s start fixed and
/// placed once, so that the ways of `a` to several ends are checked
/// ([`ArmsApart::check`]) without placing them again.
pub struct ArmsApart<'a> {
    a: (&'a Chain, &'a ArmCapsules, &'a [f64]),
    b: ArmOnWay<'a>,
    pairs: &'a [(usize, usize)],
    floors: &'a [f64],
    a0: Vec<Capsule>,
    b0: Vec<Capsule>,
    b1: Vec<Capsule>,
    /// The pair distances at `a`'s start with `b` at either end.
    d00: Vec<f64>,
    d01: Vec<f64>,
}

fn lerp(from: &[f64], to: &[f64], t: f64) -> Vec<f64> {
    from.iter().zip(to).map(|(x, y)| x + t * (y - x)).collect()
}

fn place(
    chain: &Chain,
    arm: &ArmCapsules,
    q: &[f64],
    poses: &mut Vec<crate::Pose>,
) -> Result<Vec<Capsule>, KinematicsError> {
    Ok(arm
        .place(chain, q, poses)?
        .into_iter()
        .map(|p| p.capsule)
        .collect())
}

/// The distances of `pairs` between two arms' capsules (a pair whose
/// capsule is missing reads as not clear).
fn distances(ca: &[Capsule], cb: &[Capsule], pairs: &[(usize, usize)]) -> Vec<f64> {
    pairs
        .iter()
        .map(|&(i, j)| match (ca.get(i), cb.get(j)) {
            (Some(x), Some(y)) => x.distance(y).0,
            _ => f64::NEG_INFINITY,
        })
        .collect()
}

impl<'a> ArmsApart<'a> {
    /// Arm `a` (chain, capsules, where its ways start) against arm `b` on
    /// its way. An error when an arm cannot be placed.
    pub fn new(
        a: (&'a Chain, &'a ArmCapsules, &'a [f64]),
        b: ArmOnWay<'a>,
        pairs: &'a [(usize, usize)],
        floors: &'a [f64],
    ) -> Result<Self, KinematicsError> {
        let mut poses = Vec::new();
        let a0 = place(a.0, a.1, a.2, &mut poses)?;
        let b0 = place(b.chain, b.arm, b.from, &mut poses)?;
        let b1 = place(b.chain, b.arm, b.to, &mut poses)?;
        let (d00, d01) = (distances(&a0, &b0, pairs), distances(&a0, &b1, pairs));
        Ok(ArmsApart {
            a,
            b,
            pairs,
            floors,
            a0,
            b0,
            b1,
            d00,
            d01,
        })
    }

    /// Whether arm `a` on its way from its start to `to` (each capsule
    /// moving at most `swept[c]`) and arm `b` on its own keep every pair
    /// at its floor at every pair of fractions: the corners first, then
    /// inside ([`Area`]) the pairs the bound over the whole square leaves
    /// in doubt, each with its own capsules' sweeps, each arm placed once
    /// per fraction looked at. An error when an arm cannot be placed.
    pub fn check(&self, to: &[f64], swept: &[f64]) -> Result<Apart, KinematicsError> {
        let (pairs, floors) = (self.pairs, self.floors);
        let (chain, arm, from) = self.a;
        let mut poses = Vec::new();
        let a1 = place(chain, arm, to, &mut poses)?;
        let c = [
            self.d00.clone(),
            distances(&a1, &self.b0, pairs),
            self.d01.clone(),
            distances(&a1, &self.b1, pairs),
        ];
        let meets = |d: &[f64]| {
            d.len() == floors.len() && d.iter().zip(floors).all(|(x, f)| *x >= *f - 1e-12)
        };
        if !c.iter().all(|d| meets(d)) {
            return Ok(Apart {
                clear: false,
                exhausted: false,
            });
        }
        let sweeps = |k: usize| -> (f64, f64) {
            let (i, j) = pairs[k];
            (
                swept.get(i).copied().unwrap_or(f64::INFINITY),
                self.b.swept.get(j).copied().unwrap_or(f64::INFINITY),
            )
        };
        // The pairs the bound over the whole square leaves in doubt
        // (written so that a bound that is not a number is in doubt).
        let near: Vec<usize> = (0..pairs.len())
            .filter(|&k| {
                let (ss, su) = sweeps(k);
                let ends = (c[0][k] + c[3][k]).max(c[1][k] + c[2][k]);
                !(0.5 * (ends - ss - su) >= floors[k])
            })
            .collect();
        if near.is_empty() {
            return Ok(Apart {
                clear: true,
                exhausted: false,
            });
        }
        let pick = |d: &[f64]| -> Vec<f64> { near.iter().map(|&k| d[k]).collect() };
        let near_floors = pick(floors);
        let (along_s, along_u): (Vec<f64>, Vec<f64>) = near.iter().map(|&k| sweeps(k)).unzip();
        let near_pairs: Vec<(usize, usize)> = near.iter().map(|&k| pairs[k]).collect();
        // Each arm placed once per fraction, found again by the fraction's
        // bits (the halving's fractions are dyadic, so equal ones are equal
        // bits; a check that spends its budget places each arm at hundreds,
        // and a scan of them per point made it quadratic); the ends placed
        // already are borrowed, not copied.
        let key = |t: f64| (t + 0.0).to_bits();
        let mut placed: [HashMap<u64, Cow<'_, [Capsule]>>; 2] = [
            HashMap::from([
                (key(0.0), Cow::Borrowed(&self.a0[..])),
                (key(1.0), Cow::Owned(a1)),
            ]),
            HashMap::from([
                (key(0.0), Cow::Borrowed(&self.b0[..])),
                (key(1.0), Cow::Borrowed(&self.b1[..])),
            ]),
        ];
        let b = &self.b;
        let mut area = Area::per_pair(
            |s: f64, u: f64| -> Result<Vec<f64>, KinematicsError> {
                for (side, t) in [(0, s), (1, u)] {
                    if let Entry::Vacant(slot) = placed[side].entry(key(t)) {
                        let caps = if side == 0 {
                            arm.place_shapes(chain, &lerp(from, to, t), &mut poses)?
                        } else {
                            b.arm
                                .place_shapes(b.chain, &lerp(b.from, b.to, t), &mut poses)?
                        };
                        slot.insert(Cow::Owned(caps));
                    }
                }
                let find = |side: usize, t: f64| -> &[Capsule] {
                    placed[side].get(&key(t)).map_or(&[], |c| &**c)
                };
                Ok(distances(find(0, s), find(1, u), &near_pairs))
            },
            &near_floors,
            along_s,
            along_u,
        )
        .with_budget(AREA_POINT_BUDGET);
        let cs: Vec<Vec<f64>> = c.iter().map(|d| pick(d)).collect();
        let clear = area.clear_within((0.0, 1.0), (0.0, 1.0), [&cs[0], &cs[1], &cs[2], &cs[3]])?;
        Ok(Apart {
            clear,
            exhausted: area.exhausted(),
        })
    }
}
