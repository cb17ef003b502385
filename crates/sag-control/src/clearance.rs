//! The monitored pairs' exact distances at a configuration, with the
//! gradients of the near ones for the QP's linearised rows.

use glam::DVec3;
use sag_kinematics::collision::PlacedCapsule;
use sag_kinematics::geometry::Capsule;

use crate::{Request, Settings};

/// Distances of the monitored pairs at `q` and, for those within
/// `activation`, the gradient of the distance with respect to `q`.
pub(crate) struct Clearances {
    pub(crate) min: f64,
    /// The distance of every monitored pair, in a fixed order.
    pub(crate) pairs: Vec<f64>,
    /// `(pair, distance, gradient)` of the pairs within `activation`.
    pub(crate) rows: Vec<(usize, f64, Vec<f64>)>,
}

pub(crate) fn clearances(
    req: &Request<'_>,
    obstacles: &[&Capsule],
    monitored: &[(usize, usize)],
    q: &[f64],
    settings: &Settings,
    caps: &[PlacedCapsule],
    with_gradients: bool,
) -> Clearances {
    let mut axes = Vec::new();
    if with_gradients {
        let _ = req.chain.axes_into(q, &mut axes);
    }
    let mut min = f64::INFINITY;
    let mut rows = Vec::new();
    let mut pairs = Vec::with_capacity(monitored.len());
    for &(ci, oi) in monitored {
        let (Some(placed), Some(o)) = (caps.get(ci), obstacles.get(oi)) else {
            pairs.push(f64::NEG_INFINITY);
            continue;
        };
        let c = &placed.capsule;
        let (d, p, other) = c.distance(o);
        min = min.min(d);
        pairs.push(d);
        if with_gradients && d < settings.activation && !axes.is_empty() {
            let n = (p - other).normalize_or(DVec3::Z);
            // The closest point p = a + s (b - a) moves as its two ends
            // do, each with the joints up to the last one that moves it.
            let ab = c.b - c.a;
            let s = if ab.length_squared() > 0.0 {
                ((p - c.a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let moves = |end: Option<usize>, i: usize| end.is_some_and(|k| i <= k);
            let grad: Vec<f64> = (0..q.len())
                .map(|i| {
                    let (axis, origin) = axes[i];
                    let mut v = DVec3::ZERO;
                    if moves(placed.moved_by[0], i) {
                        v += (1.0 - s) * axis.cross(c.a - origin);
                    }
                    if moves(placed.moved_by[1], i) {
                        v += s * axis.cross(c.b - origin);
                    }
                    n.dot(v)
                })
                .collect();
            rows.push((pairs.len() - 1, d, grad));
        }
    }
    Clearances { min, pairs, rows }
}
