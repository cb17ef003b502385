//! Test support: the QPs of eq. 13's steps solved by clarabel to tight
//! tolerances, as the reference the active-set methods are checked against.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT};

/// `min 1/2 d' P d + g' d` subject to `A d <= b` by clarabel (tolerances
/// 1e-12); `None` unless it reports the problem solved.
pub(crate) fn clarabel_qp(
    p: &[Vec<f64>],
    g: &[f64],
    a: &[Vec<f64>],
    b: &[f64],
) -> Option<Vec<f64>> {
    let n = g.len();
    let upper: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| if j >= i { p[i][j] } else { 0.0 }).collect())
        .collect();
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .build()
        .ok()?;
    let mut s = DefaultSolver::new(
        &CscMatrix::from(&upper),
        g,
        &CscMatrix::from(a),
        b,
        &[NonnegativeConeT(b.len())],
        settings,
    )
    .ok()?;
    s.solve();
    matches!(
        s.solution.status,
        clarabel::solver::SolverStatus::Solved | clarabel::solver::SolverStatus::AlmostSolved
    )
    .then(|| s.solution.x.clone())
}

/// `1/2 d' P d + g' d`.
pub(crate) fn objective(p: &[Vec<f64>], g: &[f64], d: &[f64]) -> f64 {
    let n = g.len();
    0.5 * (0..n)
        .map(|i| d[i] * (0..n).map(|j| p[i][j] * d[j]).sum::<f64>())
        .sum::<f64>()
        + (0..n).map(|i| g[i] * d[i]).sum::<f64>()
}

/// A random symmetric positive definite `n` by `n` matrix: the Gram matrix
/// of `n` vectors with entries from `next`, plus 1e-3 on the diagonal (the
/// damping eq. 13's QPs carry).
pub(crate) fn positive_definite(n: usize, next: &mut impl FnMut() -> f64) -> Vec<Vec<f64>> {
    let m: Vec<Vec<f64>> = (0..n).map(|_| (0..n).map(|_| next()).collect()).collect();
    let mut p = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..n {
            p[i][j] =
                (0..n).map(|k| m[k][i] * m[k][j]).sum::<f64>() + if i == j { 1e-3 } else { 0.0 };
        }
    }
    p
}
