//! The collision guard.

use glam::DVec3;
use sag_kinematics::area::{ArmOnWay, ArmsApart};
use sag_kinematics::collision::{capsule_sweep_radii, sweep_along};
use sag_kinematics::geometry::{Capsule, DisabledPairs, HumanPoints};
use sag_kinematics::way::Way;
use sag_kinematics::{ArmCapsules, BasePose, Baxter, Chain, CollisionModel};

use super::{SharedHuman, forward};
use crate::{
    ArmSide, BaseCommand, BaseVelocity, HalError, Intervention, JointCommand, RobotDriver,
    RobotState,
};

/// What the guard knows of the robot's shape.
#[derive(Debug, Clone)]
pub struct RobotGeometry {
    /// Capsules of the body and both arms.
    pub collision: CollisionModel,
    /// `[left, right]` arm chains.
    pub chains: [Chain; 2],
    /// `[left, right]` arm capsules.
    pub arms: [ArmCapsules; 2],
    /// Link pairs never checked (the SRDF's).
    pub disabled: DisabledPairs,
    /// Height of the chains' base above the floor, metres.
    pub height: f64,
}

impl RobotGeometry {
    /// Baxter's, with the SRDF's disabled pairs, at its pedestal height.
    pub fn baxter(b: &Baxter) -> Result<Self, HalError> {
        Ok(RobotGeometry {
            collision: b.collision.clone(),
            chains: [b.left.clone(), b.right.clone()],
            arms: [b.left_capsules.clone(), b.right_capsules.clone()],
            disabled: DisabledPairs::baxter().map_err(|e| HalError::Kinematics(e.to_string()))?,
            height: Baxter::BASE_HEIGHT,
        })
    }

    /// The arm's joint positions in chain order, from a state.
    pub fn arm_q(&self, state: &RobotState, side: ArmSide) -> Result<Vec<f64>, HalError> {
        self.chains[side.index()]
            .joint_names()
            .iter()
            .map(|n| state.joint(side, n))
            .collect()
    }

    /// The human's capsules in the robot's base frame, for the robot's base at `base`.
    pub fn human_in_base(&self, human: &HumanPoints, base: &BasePose) -> Vec<Capsule> {
        let inv = base.to_pose(self.height).inverse();
        let to = |p: DVec3| inv.apply(p);
        let h = HumanPoints {
            pelvis: to(human.pelvis),
            chest: to(human.chest),
            head: to(human.head),
            shoulders: human.shoulders.map(to),
            elbows: human.elbows.map(to),
            wrists: human.wrists.map(to),
            hands: human.hands.map(to),
        };
        h.capsules()
    }

    /// The largest horizontal distance of any point of the robot's
    /// capsules' axes from the base's vertical axis, with the arms at `q`.
    pub fn radius(&self, q: [&[f64]; 2]) -> Result<f64, HalError> {
        let caps = self
            .collision
            .capsules(&[(&self.chains[0], q[0]), (&self.chains[1], q[1])])
            .map_err(|e| HalError::Kinematics(e.to_string()))?;
        Ok(caps
            .iter()
            .flat_map(|c| [c.a, c.b])
            .map(|p| p.x.hypot(p.y))
            .fold(0.0, f64::max))
    }

    /// The smallest clearance, metres, between the capsules of the arms
    /// in `moving` and everything else: the rest of the robot (pairs the
    /// SRDF disables skipped) and the human. With `moving` empty, between
    /// every robot capsule and the human (what moving the base changes).
    pub fn clearance(
        &self,
        q: [&[f64]; 2],
        moving: &[ArmSide],
        human: &[Capsule],
    ) -> Result<f64, HalError> {
        self.clearance_allowing(q, moving, human, &[])
    }

    /// [`RobotGeometry::clearance`] without the (robot capsule, human
    /// capsule) pairs in `allowed` (see [`SharedHuman::allow_contact`]).
    pub fn clearance_allowing(
        &self,
        q: [&[f64]; 2],
        moving: &[ArmSide],
        human: &[Capsule],
        allowed: &[(String, String)],
    ) -> Result<f64, HalError> {
        Ok(self
            .closest_allowing(q, moving, human, allowed)?
            .map_or(f64::INFINITY, |c| c.0))
    }

    /// [`RobotGeometry::clearance`] with the names of the two capsules
    /// that are closest (`None` when no pair is checked).
    pub fn closest(
        &self,
        q: [&[f64]; 2],
        moving: &[ArmSide],
        human: &[Capsule],
    ) -> Result<Option<(f64, String, String)>, HalError> {
        self.closest_allowing(q, moving, human, &[])
    }

    /// [`RobotGeometry::closest`] without the pairs in `allowed`.
    pub fn closest_allowing(
        &self,
        q: [&[f64]; 2],
        moving: &[ArmSide],
        human: &[Capsule],
        allowed: &[(String, String)],
    ) -> Result<Option<(f64, String, String)>, HalError> {
        let (caps, pairs) = self.pairs(q, moving, human, allowed)?;
        let best = pairs.into_iter().min_by(|a, b| a.0.total_cmp(&b.0));
        Ok(best.map(|(d, i, j)| (d, caps[i].name.clone(), pair_name(&caps, human, j))))
    }

    /// The distance of every pair [`RobotGeometry::closest_allowing`]
    /// checks, in an order fixed by the capsules (the same for every
    /// configuration of the same robot and human).
    pub fn pair_distances(
        &self,
        q: [&[f64]; 2],
        moving: &[ArmSide],
        human: &[Capsule],
        allowed: &[(String, String)],
    ) -> Result<Vec<f64>, HalError> {
        Ok(self
            .pairs(q, moving, human, allowed)?
            .1
            .into_iter()
            .map(|p| p.0)
            .collect())
    }

    /// The robot's capsules at `q` and the checked pairs `(distance, i,
    /// j)`: `j` past the robot's capsules indexes `human`.
    #[allow(clippy::type_complexity)]
    fn pairs(
        &self,
        q: [&[f64]; 2],
        moving: &[ArmSide],
        human: &[Capsule],
        allowed: &[(String, String)],
    ) -> Result<(Vec<Capsule>, Vec<(f64, usize, usize)>), HalError> {
        let caps = self
            .collision
            .capsules(&[(&self.chains[0], q[0]), (&self.chains[1], q[1])])
            .map_err(|e| HalError::Kinematics(e.to_string()))?;
        let on = |c: &Capsule, side: ArmSide| self.arms[side.index()].contains(&c.name);
        let moves = |c: &Capsule| moving.is_empty() || moving.iter().any(|&s| on(c, s));
        let same_arm =
            |a: &Capsule, b: &Capsule| ArmSide::BOTH.iter().any(|&s| on(a, s) && on(b, s));
        let mut out = Vec::new();
        for (i, a) in caps.iter().enumerate() {
            if !moves(a) {
                continue;
            }
            for (j, b) in caps.iter().enumerate() {
                if moving.is_empty() || i == j || same_arm(a, b) || (moves(b) && j < i) {
                    continue;
                }
                if let (Some(la), Some(lb)) = (&a.link, &b.link)
                    && self.disabled.contains(la, lb)
                {
                    continue;
                }
                out.push((a.distance(b).0, i, j));
            }
            for (j, h) in human.iter().enumerate() {
                if allowed.iter().any(|(r, x)| r == &a.name && x == &h.name) {
                    continue;
                }
                out.push((a.distance(h).0, i, caps.len() + j));
            }
        }
        Ok((caps, out))
    }
}

/// The name of the second capsule of a pair of [`RobotGeometry::pairs`]:
/// `j` past the robot's capsules indexes `human`.
fn pair_name(caps: &[Capsule], human: &[Capsule], j: usize) -> String {
    match caps.get(j) {
        Some(c) => c.name.clone(),
        None => human
            .get(j - caps.len())
            .map_or_else(String::new, |h| format!("human {}", h.name)),
    }
}

/// Both arms' configurations in [`RobotGeometry`]'s order `[left, right]`,
/// with `side` at `q` and the other arm at `other`.
fn arms<'a>(side: ArmSide, q: &'a [f64], other: &'a [f64]) -> [&'a [f64]; 2] {
    match side {
        ArmSide::Left => [q, other],
        ArmSide::Right => [other, q],
    }
}

/// Points of a command's way the guard checks first (each stretch between
/// two it then certifies or halves).
const PATH_SAMPLES: usize = 8;

/// Refuses or shortens a command that would bring the robot closer than
/// `d_safe` to itself or to the latest human ([`SharedHuman`]), except
/// for the pairs the human's [`SharedHuman::allow_contact`] allows to
/// touch (a hand shaking a hand).
///
/// A joint command for one arm is checked along the whole straight line in
/// joint space to it from the measured configuration (the other arm where
/// it is measured and where it was last sent): the moving arm's capsules
/// against the body, the other arm and the human. Not at a few points: no
/// point of the arm moves further than the joints' travel weighed by their
/// sweep radii ([`sag_kinematics::collision::sweep_along`]), so a pair
/// whose distances at two points of the way are `d_a` and `d_b` is nowhere
/// between them closer than `(d_a + d_b - moved) / 2`, and the guard halves
/// every stretch that bound leaves in doubt until the stretch moves no
/// point more than 3 mm (judged then by its ends), within a budget of 256
/// points a command (what it cannot show clear within it counts as not
/// clear, and the log says so). When the other arm is still on its way to
/// the target it was last sent, the two arms are checked at every pair of
/// fractions of their two lines, whatever their timing (an arm slowed by
/// its speed limit lags the other; the pairs between the arms: this arm's
/// part is a prefix of its own way, already checked against the body and
/// the human), and this arm's part halved until it is clear (the log
/// says "with the other arm moving at once"). If the way comes closer than `d_safe`, the
/// guard sends the furthest point of the line up to which it is clear
/// (found by bisection); a pair that is closer than `d_safe` already may
/// get no closer (each pair its own floor, so that one pair that starts
/// close does not license another to close in). The check holds for a
/// servo that keeps to that line (sag-sim's slows the whole arm when one
/// joint would pass its velocity limit); one that caps each joint on its
/// own leaves it whenever the target leads the arm by more than a joint's
/// speed limit times the servo's time constant, and the arm can then pass
/// closer than any point checked. A base velocity is checked the same way
/// on the way to the pose one `period` ahead and scaled down, and a base
/// goal on the straight way to it (no point of the robot moves more than
/// the base's travel plus its turn times the robot's radius about the
/// base's axis); a goal whose way comes too close is moved back to the
/// furthest point up to which it is clear (a
/// stop when there is none).
#[derive(Debug, Clone)]
pub struct CollisionGuard<D> {
    /// The driver wrapped.
    pub inner: D,
    geometry: RobotGeometry,
    human: SharedHuman,
    d_safe: f64,
    period: f64,
    log: Vec<Intervention>,
    now: f64,
    /// The joint targets last sent per arm, chain order: a base command is
    /// checked with the arms where they are and where they are going.
    targets: [Option<Vec<f64>>; 2],
    /// Each arm's sweep radii (`sag_kinematics::collision::sweep_radii`),
    /// fixed by the links' shapes, so computed once; empty when the arm
    /// cannot be placed (its ways are then never certified between points
    /// closer than the guard's smallest step).
    radii: [Vec<f64>; 2],
    /// The same per capsule of each arm
    /// (`sag_kinematics::collision::capsule_sweep_radii`, in its
    /// `ArmCapsules` order), for the pairs between the two arms.
    rows: [Vec<Vec<f64>>; 2],
}

impl<D: RobotDriver> CollisionGuard<D> {
    /// Wraps `inner`; `human` is updated by whoever reads the skeletons;
    /// base velocities are checked `period` seconds ahead.
    pub fn new(
        inner: D,
        geometry: RobotGeometry,
        human: SharedHuman,
        d_safe: f64,
        period: f64,
    ) -> Self {
        let rows = [0, 1].map(|i| {
            let chain = &geometry.chains[i];
            let mid: Vec<f64> = chain
                .limits()
                .iter()
                .map(|l| 0.5 * (l.lower + l.upper))
                .collect();
            geometry.arms[i]
                .place(chain, &mid, &mut Vec::new())
                .map(|caps| capsule_sweep_radii(chain, &mid, &caps))
                .unwrap_or_default()
        });
        let radii = rows.clone().map(|r| {
            let mut out = vec![0.0_f64; r.first().map_or(0, Vec::len)];
            for row in &r {
                for (x, y) in out.iter_mut().zip(row) {
                    *x = x.max(*y);
                }
            }
            out
        });
        CollisionGuard {
            inner,
            geometry,
            human,
            d_safe,
            period,
            log: Vec::new(),
            now: 0.0,
            targets: [None, None],
            radii,
            rows,
        }
    }

    /// The required clearance, metres.
    pub fn d_safe(&self) -> f64 {
        self.d_safe
    }

    /// What the guard knows of the robot's shape.
    pub fn geometry(&self) -> &RobotGeometry {
        &self.geometry
    }

    /// The joint targets last sent to an arm, chain order (after any
    /// shortening), if one was.
    pub fn sent(&self, side: ArmSide) -> Option<&[f64]> {
        self.targets[side.index()].as_deref()
    }

    fn human_at(&self, base: &BasePose) -> Vec<Capsule> {
        self.human
            .get()
            .map(|h| self.geometry.human_in_base(&h, base))
            .unwrap_or_default()
    }

    /// The largest `alpha` in `[0, 1]` such that on the whole way from 0
    /// to `alpha` every pair distance of `dists` stays at least `d_safe`,
    /// or, for a pair closer than that at `alpha = 0`, no closer than it
    /// was (a pair that starts too close may part, never close in; it does
    /// not lower the floor of the others). 0 when no motion keeps that.
    ///
    /// `sweep` bounds how far any point of the robot moves per unit of
    /// `alpha`, so that the way between the points checked is certified,
    /// not sampled ([`sag_kinematics::way`]): the way is checked at
    /// [`PATH_SAMPLES`] points and each stretch in doubt is halved.
    fn furthest_safe(
        &self,
        mut dists: impl FnMut(f64) -> Result<Vec<f64>, HalError>,
        sweep: f64,
    ) -> Result<Reach, HalError> {
        let d0 = dists(0.0)?;
        let floors: Vec<f64> = d0.iter().map(|d| d.min(self.d_safe)).collect();
        let mut way = Way::new(dists, &floors, sweep);
        let (mut a, mut da) = (0.0, d0);
        for k in 1..=PATH_SAMPLES {
            let b = k as f64 / PATH_SAMPLES as f64;
            let db = way.at(b)?;
            if way.meets(&db) && way.clear_between(a, &da, b, &db)? {
                (a, da) = (b, db);
                continue;
            }
            // The way is clear up to `a` and not to `b`: the furthest
            // point in between up to which it is, by bisection.
            let (mut lo, mut hi) = (a, b);
            for _ in 0..12 {
                let mid = 0.5 * (lo + hi);
                let dm = way.at(mid)?;
                if way.meets(&dm) && way.clear_between(lo, &da, mid, &dm)? {
                    (lo, da) = (mid, dm);
                } else {
                    hi = mid;
                }
            }
            return Ok(Reach {
                alpha: lo,
                unproven: way.exhausted(),
            });
        }
        Ok(Reach {
            alpha: 1.0,
            unproven: false,
        })
    }
    /// The pair of the two arms furthest below its floor (where it was
    /// with both arms at the start, at most `d_safe`) over a grid of the
    /// area of `side`'s way `mine` and the other arm's `theirs` (each
    /// `[from, to]`), named for the log.
    fn worst_arm_pair(
        &self,
        side: ArmSide,
        mine: [&[f64]; 2],
        theirs: [&[f64]; 2],
    ) -> Result<String, HalError> {
        let lerp = |w: [&[f64]; 2], s: f64| -> Vec<f64> {
            w[0].iter()
                .zip(w[1])
                .map(|(a, b)| a + s * (b - a))
                .collect()
        };
        let other = &self.geometry.arms[side.other().index()];
        let arm_pairs = |q: &[f64], o: &[f64]| -> Result<_, HalError> {
            let (caps, pairs) = self.geometry.pairs(arms(side, q, o), &[side], &[], &[])?;
            let between: Vec<(f64, usize, usize)> = pairs
                .into_iter()
                .filter(|&(_, _, j)| caps.get(j).is_some_and(|c| other.contains(&c.name)))
                .collect();
            Ok((caps, between))
        };
        let (_, start) = arm_pairs(mine[0], theirs[0])?;
        let mut worst: Option<(f64, String)> = None;
        for a in 0..=PATH_SAMPLES {
            for b in 0..=PATH_SAMPLES {
                let n = PATH_SAMPLES as f64;
                let (caps, pairs) =
                    arm_pairs(&lerp(mine, a as f64 / n), &lerp(theirs, b as f64 / n))?;
                for (&(d, i, j), &(floor, ..)) in pairs.iter().zip(&start) {
                    let short = floor.min(self.d_safe) - d;
                    if worst.as_ref().is_none_or(|w| short >= w.0) {
                        let name = format!(
                            " ({} - {})",
                            pair_name(&caps, &[], i),
                            pair_name(&caps, &[], j)
                        );
                        worst = Some((short, name));
                    }
                }
            }
        }
        Ok(worst.map(|w| w.1).unwrap_or_default())
    }
}

/// How far along a way the guard lets a command go.
#[derive(Debug, Clone, Copy)]
struct Reach {
    /// The part of the way that is clear, in `[0, 1]`.
    alpha: f64,
    /// The way past `alpha` was cut because the budget of points ran out
    /// before it could be shown clear, not because a pair was found closer
    /// than its floor.
    unproven: bool,
}

impl Reach {
    /// What the log adds when the cut is `unproven`.
    fn note(self) -> &'static str {
        if self.unproven {
            " (not shown clear within the guard's budget of points)"
        } else {
            ""
        }
    }
}

impl<D: RobotDriver> RobotDriver for CollisionGuard<D> {
    forward!(state);
    forward!(switches);
    forward!(tick);
    forward!(drain);

    fn command_joints(&mut self, cmd: &JointCommand) -> Result<(), HalError> {
        cmd.validate()?;
        let state = self.inner.state()?;
        let side = cmd.arm;
        let names = self.geometry.chains[side.index()].joint_names();
        let idx = cmd.indices(names)?;
        let cur = self.geometry.arm_q(&state, side)?;
        let mut cand = cur.clone();
        for (&i, p) in idx.iter().zip(&cmd.positions) {
            cand[i] = *p;
        }
        let other = self.geometry.arm_q(&state, side.other())?;
        let human = self.human_at(&state.base);
        let allowed = self.human.contacts();
        let at = |alpha: f64| -> Vec<f64> {
            cur.iter()
                .zip(&cand)
                .map(|(a, b)| a + alpha * (b - a))
                .collect()
        };
        // The other arm where it is and where it was last sent: both arms
        // move at once.
        let other_going = match &self.targets[side.other().index()] {
            Some(t) if t.len() == other.len() && *t != other => Some(t.clone()),
            _ => None,
        };
        let dists_at = |alpha: f64, out: &mut Vec<f64>| -> Result<(), HalError> {
            let q = at(alpha);
            for o in std::iter::once(&other).chain(other_going.as_ref()) {
                out.extend(self.geometry.pair_distances(
                    arms(side, &q, o),
                    &[side],
                    &human,
                    &allowed,
                )?);
            }
            Ok(())
        };
        // Along the way, not only at its end: the servo moves the arm
        // along the straight line in joint space, and no point of the arm
        // moves further than the joints' travel weighed by their sweep radii.
        let point = |alpha: f64| -> Result<Vec<f64>, HalError> {
            let mut out = Vec::new();
            dists_at(alpha, &mut out)?;
            Ok(out)
        };
        let sweep = sweep_along(&self.radii[side.index()], &cur, &cand);
        let mut reach = self.furthest_safe(point, sweep)?;
        let mut alpha = reach.alpha;
        // Both arms at once: the other arm is on its way to its last target
        // while this one moves, each on its own line but at whatever pace
        // its servo and speed limit give it. So every pair of fractions
        // of the two lines is checked (`sag_kinematics::area::ArmsApart`),
        // and this arm's part halved until it is clear; at none of it, this
        // arm stays, and the other's own command was checked against it
        // where it is. Only the pairs of the two arms: this arm's part of
        // the area is the prefix of its way already certified against the
        // body and the human, which do not move.
        let mut together = None;
        if let Some(going) = &other_going
            && alpha > 0.0
        {
            let (me, them) = (side.index(), side.other().index());
            let kin = |e: sag_kinematics::KinematicsError| HalError::Kinematics(e.to_string());
            let (chains, caps) = (&self.geometry.chains, &self.geometry.arms);
            let mine = caps[me]
                .place(&chains[me], &cur, &mut Vec::new())
                .map_err(kin)?;
            let theirs = caps[them]
                .place(&chains[them], &other, &mut Vec::new())
                .map_err(kin)?;
            let mut pairs = Vec::new();
            let mut floors = Vec::new();
            for (i, x) in mine.iter().enumerate() {
                for (j, y) in theirs.iter().enumerate() {
                    if let (Some(lx), Some(ly)) = (&x.capsule.link, &y.capsule.link)
                        && self.geometry.disabled.contains(lx, ly)
                    {
                        continue;
                    }
                    pairs.push((i, j));
                    floors.push(x.capsule.distance(&y.capsule).0.min(self.d_safe));
                }
            }
            let swept = |rows: &[Vec<f64>], from: &[f64], to: &[f64]| -> Vec<f64> {
                rows.iter().map(|r| sweep_along(r, from, to)).collect()
            };
            let their_swept = swept(&self.rows[them], &other, going);
            let apart = ArmsApart::new(
                (&chains[me], &caps[me], &cur),
                ArmOnWay {
                    chain: &chains[them],
                    arm: &caps[them],
                    from: &other,
                    to: going,
                    swept: &their_swept,
                },
                &pairs,
                &floors,
            )
            .map_err(kin)?;
            let mut clear = false;
            for _ in 0..12 {
                let to = at(alpha);
                let apart = apart
                    .check(&to, &swept(&self.rows[me], &cur, &to))
                    .map_err(kin)?;
                if apart.clear {
                    clear = true;
                    break;
                }
                reach.unproven = apart.exhausted;
                together = Some(alpha);
                alpha *= 0.5;
            }
            if !clear {
                alpha = 0.0;
            }
        }
        if alpha >= 1.0 {
            self.targets[side.index()] = Some(cand);
            return self.inner.command_joints(cmd);
        }
        // The pair that stopped it, for the log: the one furthest below its
        // floor (where it was at the start, at most d_safe) at one of the
        // path's points just past the part of the way sent, or with the
        // other arm moving, over the area last refused. Runs only when a
        // command is cut.
        let pair = match (together, &other_going) {
            (Some(refused), Some(going)) => {
                self.worst_arm_pair(side, [&cur, &at(refused)], [&other, going])?
            }
            _ => {
                let beyond = (alpha + 1.0 / 4096.0).min(1.0);
                let others: Vec<&[f64]> = std::iter::once(other.as_slice())
                    .chain(other_going.as_deref())
                    .collect();
                let named = |q: &[f64], o: &[f64]| {
                    self.geometry
                        .pairs(arms(side, q, o), &[side], &human, &allowed)
                };
                let starts = others
                    .iter()
                    .map(|o| named(&cur, o).map(|(_, p)| p))
                    .collect::<Result<Vec<_>, _>>()?;
                let mut worst: Option<(f64, String)> = None;
                for k in 1..=PATH_SAMPLES {
                    let q = at(beyond * k as f64 / PATH_SAMPLES as f64);
                    for (o, start) in others.iter().zip(&starts) {
                        let (caps, pairs) = named(&q, o)?;
                        for (&(d, i, j), &(floor, ..)) in pairs.iter().zip(start) {
                            let short = floor.min(self.d_safe) - d;
                            if worst.as_ref().is_none_or(|w| short >= w.0) {
                                let name = format!(
                                    " ({} - {})",
                                    pair_name(&caps, &human, i),
                                    pair_name(&caps, &human, j)
                                );
                                worst = Some((short, name));
                            }
                        }
                    }
                }
                worst.map(|w| w.1).unwrap_or_default()
            }
        };
        let q = at(alpha);
        self.targets[side.index()] = Some(q.clone());
        let mut out = cmd.clone();
        for ((n, p), &i) in out.names.iter().zip(out.positions.iter_mut()).zip(&idx) {
            self.log.push(Intervention {
                t: self.now,
                by: "collision_guard".into(),
                what: n.clone(),
                requested: Some(*p),
                sent: Some(q[i]),
                reason: format!(
                    "the target comes closer than {:.3} m{pair}{}{}; {:.0} % of the way sent",
                    self.d_safe,
                    reach.note(),
                    if together.is_some() {
                        " (with the other arm moving at once)"
                    } else {
                        ""
                    },
                    alpha * 100.0
                ),
            });
            *p = q[i];
        }
        self.inner.command_joints(&out)
    }

    fn command_base(&mut self, cmd: &BaseCommand) -> Result<(), HalError> {
        let state = self.inner.state()?;
        if self.human.get().is_none() {
            return self.inner.command_base(cmd);
        }
        let q = [
            self.geometry.arm_q(&state, ArmSide::Left)?,
            self.geometry.arm_q(&state, ArmSide::Right)?,
        ];
        // The arms where they are and where they were last sent (the base
        // and the arms move together); targets of another length than the
        // chain (none yet) count as where the arm is.
        let going: [Vec<f64>; 2] = [0, 1].map(|i| match &self.targets[i] {
            Some(t) if t.len() == q[i].len() => t.clone(),
            _ => q[i].clone(),
        });
        let allowed = self.human.contacts();
        // No point of the robot is further from the base's axis than this,
        // with the arms where they are or where they are going: a turn by
        // `w` moves none by more than `radius * w`.
        let radius = self
            .geometry
            .radius([&q[0], &q[1]])?
            .max(self.geometry.radius([&going[0], &going[1]])?);
        let dists_at = |pose: &BasePose, out: &mut Vec<f64>| -> Result<(), HalError> {
            let human = self.human_at(pose);
            out.extend(
                self.geometry
                    .pair_distances([&q[0], &q[1]], &[], &human, &allowed)?,
            );
            if going != q {
                out.extend(self.geometry.pair_distances(
                    [&going[0], &going[1]],
                    &[],
                    &human,
                    &allowed,
                )?);
            }
            Ok(())
        };
        match cmd {
            BaseCommand::Velocity(v) => {
                let ahead = |alpha: f64| {
                    let b = state.base;
                    let (s, c) = b.yaw.sin_cos();
                    let dt = alpha * self.period;
                    BasePose {
                        x: b.x + (c * v.vx - s * v.vy) * dt,
                        y: b.y + (s * v.vx + c * v.vy) * dt,
                        yaw: b.yaw + v.wz * dt,
                    }
                };
                let point = |alpha: f64| -> Result<Vec<f64>, HalError> {
                    let mut out = Vec::new();
                    dists_at(&ahead(alpha), &mut out)?;
                    Ok(out)
                };
                let sweep = (v.vx.hypot(v.vy) + v.wz.abs() * radius) * self.period;
                let reach = self.furthest_safe(point, sweep)?;
                let alpha = reach.alpha;
                if alpha >= 1.0 {
                    return self.inner.command_base(cmd);
                }
                let scaled = BaseVelocity {
                    vx: v.vx * alpha,
                    vy: v.vy * alpha,
                    wz: v.wz * alpha,
                };
                self.log.push(Intervention {
                    t: self.now,
                    by: "collision_guard".into(),
                    what: "base".into(),
                    requested: Some(v.vx.hypot(v.vy)),
                    sent: Some(scaled.vx.hypot(scaled.vy)),
                    reason: format!(
                        "the base would come closer than {:.3} m to the human{}",
                        self.d_safe,
                        reach.note()
                    ),
                });
                self.inner.command_base(&BaseCommand::Velocity(scaled))
            }
            BaseCommand::Goal(goal) => {
                // The base drives straight to the goal, the yaw turning
                // with it: checked along the way, not only at its end.
                let b = state.base;
                let along = |alpha: f64| BasePose {
                    x: b.x + alpha * (goal.x - b.x),
                    y: b.y + alpha * (goal.y - b.y),
                    yaw: b.yaw + alpha * sag_dist::wrap_angle(goal.yaw - b.yaw),
                };
                let point = |alpha: f64| -> Result<Vec<f64>, HalError> {
                    let mut out = Vec::new();
                    dists_at(&along(alpha), &mut out)?;
                    Ok(out)
                };
                let sweep = (goal.x - b.x).hypot(goal.y - b.y)
                    + sag_dist::wrap_angle(goal.yaw - b.yaw).abs() * radius;
                // The furthest pose on the way that keeps d_safe: a goal
                // next to the person is approached as far as is safe.
                let reach = self.furthest_safe(point, sweep)?;
                let alpha = reach.alpha;
                if alpha >= 1.0 {
                    return self.inner.command_base(cmd);
                }
                if alpha > 1e-3 {
                    let stop = along(alpha);
                    self.log.push(Intervention {
                        t: self.now,
                        by: "collision_guard".into(),
                        what: "base".into(),
                        requested: Some((goal.x - b.x).hypot(goal.y - b.y)),
                        sent: Some((stop.x - b.x).hypot(stop.y - b.y)),
                        reason: format!(
                            "the goal is closer than {:.3} m to the human{}; {:.0} % of the way sent",
                            self.d_safe,
                            reach.note(),
                            alpha * 100.0
                        ),
                    });
                    return self.inner.command_base(&BaseCommand::Goal(stop));
                }
                self.log.push(Intervention {
                    t: self.now,
                    by: "collision_guard".into(),
                    what: "base".into(),
                    requested: Some((goal.x - b.x).hypot(goal.y - b.y)),
                    sent: Some(0.0),
                    reason: format!(
                        "the goal is closer than {:.3} m to the human{} and no part of the way is clear; stopped",
                        self.d_safe,
                        reach.note()
                    ),
                });
                self.inner
                    .command_base(&BaseCommand::Velocity(BaseVelocity::ZERO))
            }
        }
    }
}
