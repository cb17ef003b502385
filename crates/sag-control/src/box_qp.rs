//! An exact active-set solver for the small box-constrained QPs of steps
//! with no clearance row near.

/// Solves `min 1/2 d' P d + g' d` subject to `lo <= d <= hi` exactly, for a
/// symmetric positive definite `P` of a few variables, by a primal
/// active-set method: solve for the free variables with the bound ones
/// fixed, move the most violated free variable onto its bound, release the
/// bound variable whose multiplier has the wrong sign, repeat. Returns
/// `None` if it does not settle in 100 rounds or the result fails its KKT
/// check (the caller then uses clarabel).
pub(crate) fn box_qp(p: &[Vec<f64>], g: &[f64], lo: &[f64], hi: &[f64]) -> Option<Vec<f64>> {
    let n = g.len();
    // 0 free, -1 at lower, +1 at upper.
    let mut state = vec![0i8; n];
    let mut d = vec![0.0; n];
    for _ in 0..100 {
        let free: Vec<usize> = (0..n).filter(|&i| state[i] == 0).collect();
        for i in 0..n {
            if state[i] < 0 {
                d[i] = lo[i];
            } else if state[i] > 0 {
                d[i] = hi[i];
            }
        }
        let m = free.len();
        let mut a = vec![vec![0.0; m]; m];
        let mut rhs = vec![0.0; m];
        for (r, &i) in free.iter().enumerate() {
            rhs[r] = -g[i]
                - (0..n)
                    .filter(|&j| state[j] != 0)
                    .map(|j| p[i][j] * d[j])
                    .sum::<f64>();
            for (c, &j) in free.iter().enumerate() {
                a[r][c] = p[i][j];
            }
        }
        let x = cholesky_solve(&mut a, &rhs)?;
        let mut worst: Option<(usize, f64, i8)> = None;
        for (r, &i) in free.iter().enumerate() {
            let (amount, side) = if x[r] < lo[i] {
                (lo[i] - x[r], -1)
            } else if x[r] > hi[i] {
                (x[r] - hi[i], 1)
            } else {
                (0.0, 0)
            };
            if side != 0 && worst.is_none_or(|w| amount > w.1) {
                worst = Some((i, amount, side));
            }
        }
        if let Some((i, _, side)) = worst {
            state[i] = side;
            continue;
        }
        for (r, &i) in free.iter().enumerate() {
            d[i] = x[r];
        }
        let grad: Vec<f64> = (0..n)
            .map(|i| g[i] + (0..n).map(|j| p[i][j] * d[j]).sum::<f64>())
            .collect();
        let release = (0..n)
            .filter(|&i| (state[i] < 0 && grad[i] < -1e-12) || (state[i] > 0 && grad[i] > 1e-12))
            .max_by(|&a, &b| grad[a].abs().total_cmp(&grad[b].abs()));
        match release {
            Some(i) => state[i] = 0,
            None => {
                let ok = (0..n).all(|i| {
                    d[i] >= lo[i] - 1e-12
                        && d[i] <= hi[i] + 1e-12
                        && (state[i] != 0 || grad[i].abs() <= 1e-8 * (1.0 + g[i].abs()))
                });
                return ok.then_some(d);
            }
        }
    }
    None
}

/// Solves `A x = b` for a symmetric positive definite `A` (Cholesky, in place).
fn cholesky_solve(a: &mut [Vec<f64>], b: &[f64]) -> Option<Vec<f64>> {
    let n = b.len();
    for j in 0..n {
        let mut s = a[j][j];
        for k in 0..j {
            s -= a[j][k] * a[j][k];
        }
        if !(s > 0.0) {
            return None;
        }
        let ljj = s.sqrt();
        a[j][j] = ljj;
        for i in j + 1..n {
            let mut t = a[i][j];
            for k in 0..j {
                t -= a[i][k] * a[j][k];
            }
            a[i][j] = t / ljj;
        }
    }
    let mut y = vec![0.0; n];
    for i in 0..n {
        let mut t = b[i];
        for k in 0..i {
            t -= a[i][k] * y[k];
        }
        y[i] = t / a[i][i];
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let mut t = y[i];
        for k in i + 1..n {
            t -= a[k][i] * x[k];
        }
        x[i] = t / a[i][i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qp_reference::{clarabel_qp, objective, positive_definite};

    fn clarabel_box(p: &[Vec<f64>], g: &[f64], lo: &[f64], hi: &[f64]) -> Vec<f64> {
        let n = g.len();
        let mut a = Vec::new();
        let mut b = Vec::new();
        for i in 0..n {
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            a.push(e.clone());
            b.push(hi[i]);
            e[i] = -1.0;
            a.push(e);
            b.push(-lo[i]);
        }
        clarabel_qp(p, g, &a, &b).expect("clarabel solves a box QP")
    }

    #[test]
    fn active_set_box_qp_agrees_with_clarabel() {
        // A deterministic stream of random SPD problems (LCG, no dependency).
        let mut seed = 0x2017_0529_u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..300 {
            let n = 7;
            let p = positive_definite(n, &mut next);
            let g: Vec<f64> = (0..n).map(|_| 2.0 * next()).collect();
            let lo: Vec<f64> = (0..n).map(|_| -0.1 - 0.2 * next().abs()).collect();
            let hi: Vec<f64> = (0..n).map(|_| 0.1 + 0.2 * next().abs()).collect();
            let mine = box_qp(&p, &g, &lo, &hi).expect("active set settles");
            let theirs = clarabel_box(&p, &g, &lo, &hi);
            let f = |d: &[f64]| objective(&p, &g, d);
            assert!(
                f(&mine) <= f(&theirs) + 1e-8,
                "{} vs {}",
                f(&mine),
                f(&theirs)
            );
            for i in 0..n {
                assert!((mine[i] - theirs[i]).abs() < 1e-5, "{mine:?} vs {theirs:?}");
            }
        }
    }
}
