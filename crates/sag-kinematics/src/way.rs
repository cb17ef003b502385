//! Certifying a way: whether a path keeps every monitored pair of capsules
//! at its floor everywhere, not only at the points looked at.
//!
//! Along a path with parameter `a` no point of the robot moves further
//! than `sweep` per unit of `a` (for a straight line in joint space,
//! [`crate::collision::sweep_between`]), and a distance between two sets
//! moves no more than their points do. So a pair whose distances at `a`
//! and `b` are `d_a` and `d_b` is nowhere between them closer than
//! `(d_a + d_b - sweep (b - a)) / 2`, with each pair's own sweep when the
//! caller knows it ([`Way::per_pair`]: a pair of the upper arm moves less
//! than one of the hand). [`Way::clear_between`] halves every
//! stretch that bound leaves in doubt until no point of a pair in doubt
//! moves more than the resolution along it (judged then by its two ends),
//! within a budget of
//! points; what it cannot show clear within the budget counts as not
//! clear. sag-control's line search and sag-hal's collision guard use it,
//! so that a step eq. 13 accepts is one the guard passes.
//!
//! Two arms each on its own way, whatever their timing, make an area, not a
//! way: [`crate::area`] certifies the pairs between them over every pair
//! of fractions of the two ways, by the same bound on rectangles.

/// Metres: a stretch of the way along which no point moves further than
/// this is judged by the distances at its two ends. Capsule distances are
/// smooth away from contact, so what a pair can dip between two ends this
/// close is of the order of ten micrometres (a curvature of 1 / 5 cm times
/// a 3 mm stretch squared over 8). At 1 mm a pair that stays near its
/// floor along a whole control step (a hand beside the person's arm in
/// Pull Up) ran the guard through its budget in one command of twenty.
pub const RESOLUTION: f64 = 0.003;

/// Points one check may add to certify a way; past them the rest of the
/// way counts as not clear.
pub const POINT_BUDGET: usize = 256;

/// The smallest stretch of the parameter that is halved (when `sweep` is
/// not finite, the halving stops here).
pub(crate) const MIN_STEP: f64 = 1.0 / 32768.0;

/// A way being checked: the pair distances at each point of it (`dists`,
/// in a fixed order of pairs), each pair's floor, and per pair the most
/// its two sets' points move (together) per unit of the parameter.
pub struct Way<'a, F> {
    dists: F,
    floors: &'a [f64],
    sweeps: Vec<f64>,
    budget: usize,
    exhausted: bool,
}

impl<'a, E, F: FnMut(f64) -> Result<Vec<f64>, E>> Way<'a, F> {
    /// A way with the default budget ([`POINT_BUDGET`]) along which no
    /// point moves more than `sweep` per unit of the parameter.
    pub fn new(dists: F, floors: &'a [f64], sweep: f64) -> Self {
        Self::per_pair(dists, floors, vec![sweep; floors.len()])
    }

    /// A way whose pairs each have their own sweep (`sweeps[i]`: how far
    /// pair `i`'s points move at most per unit of the parameter, as when
    /// the upper arm moves less than the hand; its length is the floors').
    /// A pair whose sweep is missing counts as moving without bound.
    pub fn per_pair(dists: F, floors: &'a [f64], mut sweeps: Vec<f64>) -> Self {
        sweeps.resize(floors.len(), f64::INFINITY);
        Way {
            dists,
            floors,
            sweeps,
            budget: POINT_BUDGET,
            exhausted: false,
        }
    }

    /// The pair distances at `a`.
    pub fn at(&mut self, a: f64) -> Result<Vec<f64>, E> {
        (self.dists)(a)
    }

    /// Whether distances `d` keep every pair at its floor (to 1e-12 m).
    pub fn meets(&self, d: &[f64]) -> bool {
        d.len() == self.floors.len() && d.iter().zip(self.floors).all(|(x, f)| *x >= *f - 1e-12)
    }

    /// Whether the budget ran out in some check: a "not clear" may then
    /// mean "not shown clear".
    pub fn exhausted(&self) -> bool {
        self.exhausted
    }

    /// Whether the way from `a` to `b`, both of whose ends meet the
    /// floors (distances `da` and `db`), keeps every pair at its floor in
    /// between.
    pub fn clear_between(&mut self, a: f64, da: &[f64], b: f64, db: &[f64]) -> Result<bool, E> {
        // Each pair is settled on this stretch when its points move no
        // more than the resolution along it, or its bound keeps its floor.
        let len = b - a;
        let certain = len <= MIN_STEP
            || da
                .iter()
                .zip(db)
                .zip(self.floors)
                .zip(&self.sweeps)
                .all(|(((x, y), f), s)| {
                    let moved = s * len;
                    moved <= RESOLUTION || 0.5 * (x + y - moved) >= *f
                });
        if certain {
            return Ok(true);
        }
        if self.budget == 0 {
            self.exhausted = true;
            return Ok(false);
        }
        self.budget -= 1;
        let m = 0.5 * (a + b);
        let dm = (self.dists)(m)?;
        Ok(self.meets(&dm)
            && self.clear_between(a, da, m, &dm)?
            && self.clear_between(m, &dm, b, db)?)
    }
}
