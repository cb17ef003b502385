//! [`ClarabelSqp`]: eq. 13 by sequential quadratic programming; the ways
//! a servo may take to the step it sends are certified ([`crate::certify`]).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use sag_kinematics::Chain;
use sag_kinematics::area::{ArmOnWay, ArmsApart};
use sag_kinematics::collision::{PlacedCapsule, capsule_sweep_radii, sweep_along};
use sag_kinematics::geometry::Capsule;

use crate::box_qp::box_qp;
use crate::certify::{Origin, Ways};
use crate::clearance::clearances;
use crate::dense_qp::dense_qp;
use crate::{ArmSolver, Command, ControlError, Request, Scene, Settings, Status};

/// Sequential QP with clarabel.
///
/// ```
/// use glam::DVec3;
/// use sag_control::{ArmSolver, ClarabelSqp, Mode, Request, Scene};
///
/// let b = sag_kinematics::Baxter::load()?;
/// let q = [0.0, -0.5, 0.0, 1.0, 0.0, 1.0, 0.0];
/// let target = b.right.tip_position(&q)? + DVec3::new(0.0, 0.0, 0.05);
/// let req = Request {
///     chain: &b.right,
///     arm: &b.right_capsules,
///     previous: &q,
///     desired: &q,
///     measured: None,
///     other: None,
///     hand_target: Some(target),
///     weights: Mode::HandMoving.weights(),
///     dt: 0.05,
/// };
/// let cmd = ClarabelSqp::default().solve(&req, &Scene::default());
/// let after = (b.right.tip_position(&cmd.q)? - target).length();
/// assert!(after < 0.05 * 0.5, "one step closes more than half of 5 cm: {after}");
/// # Ok::<(), sag_kinematics::KinematicsError>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct ClarabelSqp {
    /// Settings.
    pub settings: Settings,
}

fn cost(req: &Request<'_>, q: &[f64]) -> f64 {
    let mut c = 0.0;
    if let (Some(h), Ok(p)) = (req.hand_target, req.chain.tip_position(q)) {
        c += req.weights.hand * (p - h).length_squared();
    }
    for i in 0..q.len() {
        c += req.weights.angles * (q[i] - req.desired[i]).powi(2)
            + req.weights.smooth * (q[i] - req.previous[i]).powi(2);
    }
    c
}

impl ClarabelSqp {
    /// A solver with the given settings.
    pub fn new(settings: Settings) -> Self {
        ClarabelSqp { settings }
    }
}

/// The joint values reachable in one step from `p`: the limits intersected
/// with `p +- v dt`. A `p` outside the limits by more than one step gets the
/// single point one step towards them, never a jump onto them.
fn reach(l: &sag_kinematics::JointLimits, p: f64, dt: f64) -> (f64, f64) {
    let v = l.velocity * dt;
    let lo = l.lower.max(p - v);
    let hi = l.upper.min(p + v);
    if lo <= hi {
        (lo, hi)
    } else if p > l.upper {
        (p - v, p - v)
    } else {
        (p + v, p + v)
    }
}

fn box_of(req: &Request<'_>) -> (Vec<f64>, Vec<f64>) {
    req.chain
        .limits()
        .iter()
        .zip(req.previous)
        .map(|(l, &p)| reach(l, p, req.dt))
        .unzip()
}

impl ArmSolver for ClarabelSqp {
    fn solve(&mut self, req: &Request<'_>, scene: &Scene) -> Command {
        let n = req.chain.dof();
        let fallback = |why: ControlError| {
            let dt = if req.dt > 0.0 && req.dt.is_finite() {
                req.dt
            } else {
                0.0
            };
            let q: Vec<f64> = req
                .chain
                .limits()
                .iter()
                .enumerate()
                .map(|(i, l)| {
                    let p = req.previous.get(i).copied().unwrap_or(f64::NAN);
                    if p.is_finite() {
                        let (lo, hi) = reach(l, p, dt);
                        p.max(lo).min(hi)
                    } else if l.lower.is_finite() && l.upper.is_finite() {
                        0.5 * (l.lower + l.upper)
                    } else {
                        0.0
                    }
                })
                .collect();
            Command {
                q,
                status: Status::InvalidInput(why),
                cost: f64::NAN,
                iterations: 0,
                clearance: f64::NAN,
            }
        };
        if req.previous.len() != n || req.desired.len() != n {
            return fallback(ControlError::WrongLength {
                expected: n,
                previous: req.previous.len(),
                desired: req.desired.len(),
            });
        }
        if req.previous.iter().any(|x| !x.is_finite()) {
            return fallback(ControlError::NonFinite("previous joint values"));
        }
        if req.desired.iter().any(|x| !x.is_finite()) {
            return fallback(ControlError::NonFinite("desired joint values"));
        }
        if let Some(m) = req.measured {
            if m.len() != n {
                return fallback(ControlError::MeasuredLength {
                    expected: n,
                    got: m.len(),
                });
            }
            if m.iter().any(|x| !x.is_finite()) {
                return fallback(ControlError::NonFinite("measured joint values"));
            }
        }
        if let Some(o) = req.other {
            let m = o.chain.dof();
            if o.from.len() != m || o.to.len() != m {
                return fallback(ControlError::OtherArmLength {
                    expected: m,
                    from: o.from.len(),
                    to: o.to.len(),
                });
            }
            if o.from.iter().chain(o.to).any(|x| !x.is_finite()) {
                return fallback(ControlError::NonFinite("the other arm's joint values"));
            }
        }
        if req.hand_target.is_some_and(|h| !h.is_finite()) {
            return fallback(ControlError::NonFinite("hand target"));
        }
        let w = req.weights;
        if !(w.hand >= 0.0
            && w.angles >= 0.0
            && w.smooth >= 0.0
            && req.dt > 0.0
            && req.dt.is_finite()
            && (w.hand + w.angles + w.smooth).is_finite()
            && w.hand + w.angles + w.smooth > 0.0)
        {
            return fallback(ControlError::BadWeights);
        }
        let settings = self.settings;
        // The capsules fit the chain (checked on the start below), so this
        // cannot fail for the later iterates.
        let mut poses = Vec::new();
        let mut place = |q: &[f64], out: &mut Vec<PlacedCapsule>| {
            if req.arm.place_into(req.chain, q, &mut poses, out).is_err() {
                out.clear();
            }
        };
        let (lo, hi) = box_of(req);
        // Start from the previous command, clamped into the box.
        let mut q: Vec<f64> = req
            .previous
            .iter()
            .zip(lo.iter().zip(&hi))
            .map(|(p, (l, h))| p.clamp(*l, *h))
            .collect();
        // Without the arm's capsules no clearance can be checked: refuse the
        // request rather than run without collision constraints.
        let start_caps = match req.arm.place(req.chain, &q, &mut Vec::new()) {
            Ok(c) if !c.is_empty() => c,
            Ok(_) => {
                return fallback(ControlError::NoCapsules(
                    "the arm has no capsules".to_owned(),
                ));
            }
            Err(e) => return fallback(ControlError::NoCapsules(e.to_string())),
        };
        // The other arm on its way: its capsules at its target are
        // obstacles too (after the robot's, named as the ones where it is,
        // so that the scene's skips hold for them).
        let mut other_poses = Vec::new();
        let other = match req.other {
            Some(o) if o.from != o.to => {
                let placed = o
                    .arm
                    .place(o.chain, o.from, &mut other_poses)
                    .and_then(|from| Ok((from, o.arm.place(o.chain, o.to, &mut other_poses)?)));
                match placed {
                    Ok((from, to)) => Some((o, from, to)),
                    Err(e) => {
                        return fallback(ControlError::NoCapsules(format!(
                            "the other arm's capsules cannot be placed: {e}"
                        )));
                    }
                }
            }
            _ => None,
        };
        let at_target: Vec<Capsule> = other
            .iter()
            .flat_map(|(_, _, to)| to.iter().map(|p| p.capsule.clone()))
            .collect();
        // The monitored pairs, once: every arm capsule against every
        // obstacle the scene does not skip.
        let obstacles: Vec<&Capsule> = scene
            .robot
            .iter()
            .chain(&at_target)
            .chain(&scene.human)
            .collect();
        let mut monitored = Vec::new();
        for (ci, pc) in start_caps.iter().enumerate() {
            let c = &pc.capsule;
            for (oi, o) in obstacles.iter().enumerate() {
                let skipped = scene
                    .skip
                    .iter()
                    .any(|(a, b)| (a == &c.name && b == &o.name) || (a == &o.name && b == &c.name));
                if !skipped {
                    monitored.push((ci, oi));
                }
            }
        }
        let clearances = |q: &[f64], caps: &[PlacedCapsule], grad: bool| {
            clearances(req, &obstacles, &monitored, q, &settings, caps, grad)
        };
        let start_cl = clearances(&q, &start_caps, false);
        let mut buf = start_caps.clone();
        let start_ok = start_cl.min >= settings.d_safe;
        // Each pair must stay at least d_safe apart, or, if it started
        // closer, get no closer: a pair that starts too close does not
        // lower the floor of the others.
        let floors: Vec<f64> = start_cl
            .pairs
            .iter()
            .map(|d| d.min(settings.d_safe))
            .collect();
        // The straight lines a servo may take to the command: from the
        // start and, if the arm is measured elsewhere, from there, each
        // with the pair distances and floors at its origin.
        let mut origins = vec![Origin {
            q: q.clone(),
            pairs: start_cl.pairs.clone(),
            floors: floors.clone(),
        }];
        if let Some(m) = req.measured
            && m != q.as_slice()
        {
            place(m, &mut buf);
            let pairs = clearances(m, &buf, false).pairs;
            if buf.len() != start_caps.len() || pairs.len() != floors.len() {
                return fallback(ControlError::NoCapsules(
                    "the arm's capsules cannot be placed at the measured joints".to_owned(),
                ));
            }
            let floors = pairs.iter().map(|d| d.min(settings.d_safe)).collect();
            origins.push(Origin {
                q: m.to_vec(),
                pairs,
                floors,
            });
        }
        // The linearised rows aim at the highest floor of a pair over the
        // origins: the line search holds each origin's.
        let row_floors: Vec<f64> = (0..floors.len())
            .map(|i| {
                origins
                    .iter()
                    .filter_map(|o| o.floors.get(i).copied())
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        // Both arms at once: the pairs of this arm's capsules and the other
        // arm's (where it is, in the scene), their floors where this arm is
        // measured, and how far the other arm's capsules move on its way.
        let (between, between_floors, other_swept) = match (&other, origins.last()) {
            (Some((o, from, _)), Some(origin)) => {
                let r = scene.robot.len();
                let (pairs, floors): (Vec<(usize, usize)>, Vec<f64>) = monitored
                    .iter()
                    .enumerate()
                    .filter_map(|(i, &(ci, oi))| {
                        if oi >= r {
                            return None;
                        }
                        let name = &obstacles.get(oi)?.name;
                        let k = o.arm.names().position(|x| x == name)?;
                        Some(((ci, k), *origin.floors.get(i)?))
                    })
                    .unzip();
                let swept: Vec<f64> = capsule_sweep_radii(o.chain, o.from, from)
                    .iter()
                    .map(|r| sweep_along(r, o.from, o.to))
                    .collect();
                (pairs, floors, swept)
            }
            _ => Default::default(),
        };
        // Whether pair distances keep every origin's floors.
        let keeps_floors = |pairs: &[f64]| {
            origins.iter().all(|o| {
                pairs.len() == o.floors.len() && pairs.iter().zip(&o.floors).all(|(d, f)| d >= f)
            })
        };
        let mut ways = Ways {
            chain: req.chain,
            arm: req.arm,
            obstacles: &obstacles,
            monitored: &monitored,
            origins: &origins,
            radii: capsule_sweep_radii(req.chain, &q, &start_caps),
            caps: start_caps.len(),
            other: match (&other, origins.last()) {
                (Some((o, _, _)), Some(origin)) => Some(ArmsApart::new(
                    (req.chain, req.arm, &origin.q),
                    ArmOnWay {
                        chain: o.chain,
                        arm: o.arm,
                        from: o.from,
                        to: o.to,
                        swept: &other_swept,
                    },
                    &between,
                    &between_floors,
                )),
                _ => None,
            },
            poses: Vec::new(),
            buf: start_caps.clone(),
            path_q: Vec::with_capacity(n),
        };
        // The accepted iterates after the start, each with its cost and
        // its pair distances.
        let mut accepted_iterates: Vec<(Vec<f64>, f64, Vec<f64>)> = Vec::new();
        let (start_q, start_cost) = (q.clone(), cost(req, &q));
        let mut current = start_cost;
        let mut status = Status::IterationLimit;
        let mut iterations = 0;
        let mut jac = Vec::with_capacity(n);
        for _ in 0..settings.max_iterations {
            iterations += 1;
            // The QP in delta: 1/2 d' P d + g' d.
            let mut p_mat = vec![vec![0.0; n]; n];
            let mut g = vec![0.0; n];
            if let Some(h) = req.hand_target {
                let Ok(tip) = req.chain.tip_and_jacobian(&q, &mut jac) else {
                    status = Status::QpFailed;
                    break;
                };
                let r = tip - h;
                for i in 0..n {
                    g[i] += 2.0 * w.hand * jac[i].dot(r);
                    for j in 0..n {
                        p_mat[i][j] += 2.0 * w.hand * jac[i].dot(jac[j]);
                    }
                }
            }
            for i in 0..n {
                // Levenberg-Marquardt damping of the model only (the line
                // search judges steps on the true cost): keeps the
                // redundant arm's null-space steps short.
                p_mat[i][i] += 2.0 * (w.angles + w.smooth) + settings.damping;
                g[i] += 2.0 * w.angles * (q[i] - req.desired[i])
                    + 2.0 * w.smooth * (q[i] - req.previous[i]);
            }
            place(&q, &mut buf);
            let cl = clearances(&q, &buf, true);
            // Constraints A d <= b: box, then clearance rows -grad.d <= d - target.
            let mut a_rows: Vec<Vec<f64>> = Vec::new();
            let mut b = Vec::new();
            for i in 0..n {
                let mut e = vec![0.0; n];
                e[i] = 1.0;
                a_rows.push(e.clone());
                b.push(hi[i] - q[i]);
                e[i] = -1.0;
                a_rows.push(e);
                b.push(q[i] - lo[i]);
            }
            for (pair, d, grad) in &cl.rows {
                let target = row_floors.get(*pair).copied().unwrap_or(settings.d_safe);
                a_rows.push(grad.iter().map(|x| -x).collect());
                b.push(d - target - settings.buffer.max(0.0));
            }
            let box_lo: Vec<f64> = (0..n).map(|i| lo[i] - q[i]).collect();
            let box_hi: Vec<f64> = (0..n).map(|i| hi[i] - q[i]).collect();
            // No clearance row: a box-constrained QP, solved exactly by an
            // active-set method; otherwise the dual active-set method; if
            // either fails, clarabel.
            let exact = if cl.rows.is_empty() {
                box_qp(&p_mat, &g, &box_lo, &box_hi)
            } else {
                dense_qp(&p_mat, &g, &a_rows, &b)
            };
            let delta = if let Some(d) = exact {
                d
            } else {
                let upper: Vec<Vec<f64>> = (0..n)
                    .map(|i| {
                        (0..n)
                            .map(|j| if j >= i { p_mat[i][j] } else { 0.0 })
                            .collect()
                    })
                    .collect();
                let p_csc = CscMatrix::from(&upper);
                let a_csc = CscMatrix::from(&a_rows);
                let cones = [NonnegativeConeT(b.len())];
                // A 7-variable QP: equilibration and iterative refinement cost more
                // than they bring, and 1e-7 is far below a millimetre or a milliradian.
                let Ok(qp_settings) = DefaultSettingsBuilder::default()
                    .verbose(false)
                    .max_iter(50)
                    .equilibrate_enable(false)
                    .iterative_refinement_enable(false)
                    .tol_gap_abs(1e-7)
                    .tol_gap_rel(1e-7)
                    .tol_feas(1e-7)
                    .build()
                else {
                    status = Status::QpFailed;
                    break;
                };
                let Ok(mut solver) =
                    DefaultSolver::new(&p_csc, &g, &a_csc, &b, &cones, qp_settings)
                else {
                    status = Status::QpFailed;
                    break;
                };
                solver.solve();
                if !matches!(
                    solver.solution.status,
                    SolverStatus::Solved | SolverStatus::AlmostSolved
                ) {
                    status = Status::QpFailed;
                    break;
                }
                solver.solution.x.clone()
            };
            // Backtracking line search on the true cost and exact clearances.
            let mut alpha = 1.0;
            let mut accepted = false;
            while alpha > 1e-3 {
                let cand: Vec<f64> = q
                    .iter()
                    .zip(&delta)
                    .zip(lo.iter().zip(&hi))
                    .map(|((x, d), (l, h))| (x + alpha * d).clamp(*l, *h))
                    .collect();
                let c = cost(req, &cand);
                // The exact distances at the candidate keep the floors; the
                // ways to it are certified once the SQP has settled (below).
                let kept = (c < current)
                    .then(|| {
                        place(&cand, &mut buf);
                        clearances(&cand, &buf, false).pairs
                    })
                    .filter(|pairs| keeps_floors(pairs));
                if let Some(pairs) = kept {
                    let change = current - c;
                    accepted_iterates.push((cand.clone(), c, pairs));
                    q = cand;
                    current = c;
                    accepted = true;
                    if change <= settings.tolerance * current.max(1e-12) {
                        status = Status::Converged;
                    }
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                // Nothing accepted at all: say so rather than claim convergence.
                status = if iterations == 1 {
                    Status::NoDescent
                } else {
                    Status::Converged
                };
                break;
            }
            if status == Status::Converged {
                break;
            }
        }
        // The ways to the last iterate, certified (sag_kinematics::way); if
        // they are not clear, the iterates before it, last first, then
        // shorter steps along the first one. Each iterate keeps the floors
        // and costs less than the one before, and the start (no motion) is
        // clear, so the command is the best clear one of them. Certifying
        // once here rather than every step of the line search spends its
        // points on the way that is sent.
        let mut chosen = accepted_iterates
            .iter()
            .rev()
            .find(|(x, _, pairs)| ways.clear(x, pairs))
            .map(|(x, c, _)| (x.clone(), *c));
        if chosen.is_none()
            && let Some((first, ..)) = accepted_iterates.first()
        {
            let mut t = 0.5;
            while t > 1e-3 {
                let x: Vec<f64> = start_q
                    .iter()
                    .zip(first)
                    .map(|(s, e)| s + t * (e - s))
                    .collect();
                let c = cost(req, &x);
                if c < start_cost {
                    place(&x, &mut buf);
                    let pairs = clearances(&x, &buf, false).pairs;
                    if keeps_floors(&pairs) && ways.clear(&x, &pairs) {
                        chosen = Some((x, c));
                        break;
                    }
                }
                t *= 0.5;
            }
        }
        match chosen {
            Some((x, c)) => {
                q = x;
                current = c;
            }
            None => {
                if !accepted_iterates.is_empty() {
                    status = Status::NoDescent;
                }
                q = start_q;
                current = start_cost;
            }
        }
        place(&q, &mut buf);
        let clearance = clearances(&q, &buf, false).min;
        if !start_ok {
            status = Status::StartTooClose;
        } else if let Some(h) = req.hand_target {
            let reach = arm_reach(req.chain);
            let base = req
                .chain
                .forward(&vec![0.0; n])
                .ok()
                .and_then(|f| f.first().map(|p| p.translation))
                .unwrap_or_default();
            if (h - base).length() > reach {
                status = Status::TargetUnreachable;
            }
        }
        Command {
            q,
            status,
            cost: current,
            iterations,
            clearance,
        }
    }
}

/// The distance from the first joint to the tip with the arm straight: an
/// upper bound of the reach.
fn arm_reach(chain: &Chain) -> f64 {
    let Ok(frames) = chain.forward(&vec![0.0; chain.dof()]) else {
        return f64::INFINITY;
    };
    frames
        .windows(2)
        .map(|w| (w[1].translation - w[0].translation).length())
        .sum()
}
