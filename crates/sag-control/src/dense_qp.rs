//! An exact dual active-set solver (Goldfarb and Idnani, 1983) for the
//! small dense QPs of eq. 13's SQP steps with clearance rows.
//!
//! Each step's QP has seven variables, fourteen box rows and a few
//! clearance rows. clarabel, a sparse interior-point solver, sets up a
//! solver, orders and factors a KKT system at every interior-point
//! iteration for it; that was two thirds of a Pull Up decision. The dual
//! method starts from the unconstrained minimum (no feasible point is
//! needed: the clearance rows of a start already at its floor are not
//! met by `delta = 0` when a buffer is asked for) and adds the most
//! violated row at a time, dropping rows whose multiplier would turn
//! negative, with the factors updated by plane rotations. The result is
//! checked against the KKT conditions; the caller falls back to clarabel
//! when it is not settled.

/// A plane rotation `(c, s)` taking `(a, b)` to `(hypot(a, b), 0)`.
fn rotation(a: f64, b: f64) -> Option<(f64, f64)> {
    let h = a.hypot(b);
    (h > 0.0 && h.is_finite()).then(|| (a / h, b / h))
}

/// Rotates columns `i` and `i + 1` of `j` (`n` by `n`, row-major) by `(c, s)`.
fn rotate_columns(j: &mut [Vec<f64>], i: usize, (c, s): (f64, f64)) {
    for row in j.iter_mut() {
        let (x, y) = (row[i], row[i + 1]);
        row[i] = c * x + s * y;
        row[i + 1] = -s * x + c * y;
    }
}

/// Solves `min 1/2 d' P d + g' d` subject to `A d <= b` (one row of
/// `a_rows` per constraint) for a symmetric positive definite `P` of a few
/// variables. Returns `None` when `P` is not positive definite, the rows
/// admit no solution, it does not settle within `10 (n + m)` rounds, or
/// its result fails the KKT check (the caller then uses clarabel).
pub(crate) fn dense_qp(
    p: &[Vec<f64>],
    g: &[f64],
    a_rows: &[Vec<f64>],
    b: &[f64],
) -> Option<Vec<f64>> {
    let n = g.len();
    let m = b.len();
    if p.len() != n || a_rows.len() != m || a_rows.iter().any(|r| r.len() != n) {
        return None;
    }
    // P = L L'; J = L^-T, so that J' P J = I.
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for k in 0..=i {
            let s: f64 = p[i][k] - (0..k).map(|t| l[i][t] * l[k][t]).sum::<f64>();
            if i == k {
                if !(s > 0.0) {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][k] = s / l[k][k];
            }
        }
    }
    // L^-1 by forward substitution, then its transpose.
    let mut linv = vec![vec![0.0; n]; n];
    for c in 0..n {
        for i in c..n {
            let e = if i == c { 1.0 } else { 0.0 };
            let s: f64 = e - (c..i).map(|t| l[i][t] * linv[t][c]).sum::<f64>();
            linv[i][c] = s / l[i][i];
        }
    }
    let mut jm: Vec<Vec<f64>> = (0..n)
        .map(|r| (0..n).map(|c| linv[c][r]).collect())
        .collect();
    // The unconstrained minimum: d = -J J' g.
    let jt_g: Vec<f64> = (0..n)
        .map(|c| (0..n).map(|r| jm[r][c] * g[r]).sum())
        .collect();
    let mut x: Vec<f64> = (0..n)
        .map(|r| -(0..n).map(|c| jm[r][c] * jt_g[c]).sum::<f64>())
        .collect();
    // The active rows, their multipliers, and R (upper triangular, J1' N).
    let mut active: Vec<usize> = Vec::with_capacity(n);
    let mut u: Vec<f64> = Vec::with_capacity(n);
    let mut r = vec![vec![0.0; n]; n];
    let norms: Vec<f64> = a_rows
        .iter()
        .map(|a| a.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-300))
        .collect();
    let slack = |x: &[f64], i: usize| -> f64 {
        b[i] - a_rows[i].iter().zip(x).map(|(a, v)| a * v).sum::<f64>()
    };
    let tol = 1e-11;
    let mut rounds = 0;
    loop {
        // The most violated row (by its distance in the row's own scale).
        let mut worst: Option<(usize, f64)> = None;
        for i in 0..m {
            if active.contains(&i) {
                continue;
            }
            let v = slack(&x, i) / norms[i];
            if v < -tol && worst.is_none_or(|w| v < w.1) {
                worst = Some((i, v));
            }
        }
        let Some((pi, _)) = worst else {
            break;
        };
        // In the form of the method, n_p' d >= b_p with n_p = -a_p.
        let np: Vec<f64> = a_rows[pi].iter().map(|v| -v).collect();
        let mut u_p = 0.0;
        loop {
            rounds += 1;
            if rounds > 10 * (n + m) {
                return None;
            }
            let q = active.len();
            // d = J' n_p; z = J2 d2 (the primal direction); rr = R^-1 d1.
            let d: Vec<f64> = (0..n)
                .map(|c| (0..n).map(|row| jm[row][c] * np[row]).sum())
                .collect();
            let z: Vec<f64> = (0..n)
                .map(|row| (q..n).map(|c| jm[row][c] * d[c]).sum())
                .collect();
            let mut rr = vec![0.0; q];
            for i in (0..q).rev() {
                let s: f64 = d[i] - (i + 1..q).map(|k| r[i][k] * rr[k]).sum::<f64>();
                rr[i] = s / r[i][i];
            }
            // The partial step (a multiplier reaching zero) and the full
            // step (the row met).
            let mut t1 = f64::INFINITY;
            let mut drop = None;
            for (k, (&uk, &rk)) in u.iter().zip(&rr).enumerate() {
                if rk > 0.0 && uk / rk < t1 {
                    t1 = uk / rk;
                    drop = Some(k);
                }
            }
            let zn: f64 = z.iter().zip(&np).map(|(a, v)| a * v).sum();
            // The row is met after a step of `-slack / (z' n_p)` along z.
            let t2 = if zn > 1e-14 * norms[pi] * norms[pi] {
                -slack(&x, pi) / zn
            } else {
                f64::INFINITY
            };
            let t = t1.min(t2);
            if !t.is_finite() {
                return None;
            }
            for (uk, rk) in u.iter_mut().zip(&rr) {
                *uk -= t * rk;
            }
            u_p += t;
            if t2.is_finite() {
                for (xi, zi) in x.iter_mut().zip(&z) {
                    *xi += t * zi;
                }
            }
            if t2 <= t1 {
                // Add the row: rotate d's tail into its entry q.
                let mut d = d;
                for c in (q + 1..n).rev() {
                    if d[c] == 0.0 {
                        continue;
                    }
                    let rot = rotation(d[c - 1], d[c])?;
                    rotate_columns(&mut jm, c - 1, rot);
                    d[c - 1] = rot.0 * d[c - 1] + rot.1 * d[c];
                    d[c] = 0.0;
                }
                for (i, row) in r.iter_mut().enumerate().take(q + 1) {
                    row[q] = d[i];
                }
                if r[q][q].abs() <= 1e-14 * norms[pi] {
                    return None;
                }
                active.push(pi);
                u.push(u_p);
                break;
            }
            // Drop the row whose multiplier reached zero, and restore R to
            // triangular by rotations.
            let k = drop?;
            active.remove(k);
            u.remove(k);
            for row in r.iter_mut() {
                row.remove(k);
                row.push(0.0);
            }
            for c in k..q - 1 {
                let rot = rotation(r[c][c], r[c + 1][c])?;
                for col in c..q - 1 {
                    let (a, v) = (r[c][col], r[c + 1][col]);
                    r[c][col] = rot.0 * a + rot.1 * v;
                    r[c + 1][col] = -rot.1 * a + rot.0 * v;
                }
                r[c + 1][c] = 0.0;
                rotate_columns(&mut jm, c, rot);
            }
            for row in r.iter_mut() {
                row[q - 1] = 0.0;
            }
        }
    }
    // KKT check: feasible, multipliers not negative, stationary.
    let scale = 1.0 + g.iter().map(|v| v.abs()).fold(0.0, f64::max);
    if (0..m).any(|i| slack(&x, i) / norms[i] < -1e-9) {
        return None;
    }
    if u.iter().any(|&v| v < -1e-9 * scale || !v.is_finite()) {
        return None;
    }
    let mut grad: Vec<f64> = (0..n)
        .map(|i| g[i] + (0..n).map(|j| p[i][j] * x[j]).sum::<f64>())
        .collect();
    for (&i, &ui) in active.iter().zip(&u) {
        for (gr, a) in grad.iter_mut().zip(&a_rows[i]) {
            *gr += ui * a;
        }
    }
    let p_scale = 1.0 + p.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
    if grad.iter().any(|v| !(v.abs() <= 1e-7 * scale * p_scale)) {
        return None;
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qp_reference::{clarabel_qp, objective, positive_definite};
    use proptest::prelude::*;

    /// A problem of eq. 13's shape: `n` variables, a positive definite `P`
    /// (a random Gram matrix plus damping), the box rows of a step and
    /// `extra` random rows, some of them repeated (a pair monitored from
    /// two origins) and some tight at a random point inside the box, so
    /// that the problem is feasible and often degenerate.
    #[allow(clippy::type_complexity)]
    fn problem(
        seed: u64,
        n: usize,
        extra: usize,
    ) -> (Vec<Vec<f64>>, Vec<f64>, Vec<Vec<f64>>, Vec<f64>) {
        let mut u = sag_testkit::uniform_stream(seed);
        let mut next = move || 2.0 * u() - 1.0;
        let p = positive_definite(n, &mut next);
        let g: Vec<f64> = (0..n).map(|_| 2.0 * next()).collect();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for i in 0..n {
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            a.push(e.clone());
            b.push(0.1 + 0.2 * next().abs());
            e[i] = -1.0;
            a.push(e);
            b.push(0.1 + 0.2 * next().abs());
        }
        let x0: Vec<f64> = (0..n).map(|_| 0.09 * next()).collect();
        for k in 0..extra {
            if k > 0 && next() > 0.7 {
                let (row, rhs) = (a[a.len() - 1].clone(), b[b.len() - 1]);
                a.push(row);
                b.push(rhs);
                continue;
            }
            let row: Vec<f64> = (0..n).map(|_| next()).collect();
            let at: f64 = row.iter().zip(&x0).map(|(r, x)| r * x).sum();
            let gap = if next() > 0.5 {
                0.0
            } else {
                0.1 * next().abs()
            };
            a.push(row);
            b.push(at + gap);
        }
        (p, g, a, b)
    }

    proptest! {
        #![proptest_config(sag_testkit::config(512, 0xde05_e001))]

        /// The dual method finds the QP's minimum, as clarabel does: as low
        /// an objective (to 1e-9 of its size) at a point that keeps every row
        /// (to 1e-9), on feasible problems of eq. 13's shape; and it settles
        /// on every one of them (a `None` would fall back to clarabel, so it
        /// would cost time, not safety).
        #[test]
        fn the_dual_active_set_finds_the_minimum_clarabel_finds(
            seed in any::<u64>(),
            n in 1usize..8,
            extra in 0usize..12,
        ) {
            let (p, g, a, b) = problem(seed, n, extra);
            let mine = dense_qp(&p, &g, &a, &b);
            prop_assert!(mine.is_some(), "did not settle");
            let mine = mine.unwrap_or_default();
            for (row, rhs) in a.iter().zip(&b) {
                let at: f64 = row.iter().zip(&mine).map(|(r, x)| r * x).sum();
                prop_assert!(at <= rhs + 1e-9, "a row is broken by {}", at - rhs);
            }
            if let Some(theirs) = clarabel_qp(&p, &g, &a, &b) {
                let (fm, ft) = (objective(&p, &g, &mine), objective(&p, &g, &theirs));
                prop_assert!(fm <= ft + 1e-9 * (1.0 + ft.abs()), "{fm} against clarabel's {ft}");
                prop_assert!(fm >= ft - 1e-6 * (1.0 + ft.abs()), "{fm} below clarabel's {ft}: clarabel's is not feasible?");
            }
        }
    }

    /// Rows no point keeps are refused, not answered.
    #[test]
    fn infeasible_rows_are_refused() {
        let p = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
        let g = vec![0.0, 0.0];
        let a = vec![vec![1.0, 0.0], vec![-1.0, 0.0]];
        let b = vec![-1.0, -1.0];
        assert_eq!(dense_qp(&p, &g, &a, &b), None);
    }
}
