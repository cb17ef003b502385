//! The descriptor's classifier: a multinomial logistic regression with an
//! L2 penalty over standardised inputs, fitted by L-BFGS.

use serde::{Deserialize, Serialize};

use crate::InferError;

/// How far a standardised feature may be from its training mean (in
/// training standard deviations) when scored: one odd frame of another
/// person does not decide alone.
const Z_CAP: f64 = 6.0;

/// A multinomial logistic regression over standardised inputs: per class
/// a weight per input and an intercept.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Model {
    /// Per input, its training mean.
    pub mean: Vec<f64>,
    /// Per input, its training standard deviation (at least 1e-3).
    pub sd: Vec<f64>,
    /// Per class, a weight per standardised input, then the intercept.
    pub weights: Vec<Vec<f64>>,
    /// The L2 penalty it was fitted with (on the weights, not the
    /// intercepts; per example of the mean log loss).
    pub l2: f64,
}

impl Model {
    /// The standardised inputs, each within [`Z_CAP`] of 0; a missing or
    /// non-finite input at its training mean (0); then 1 for the
    /// intercept. (A model whose `sd` is shorter than its `mean`, which
    /// [`super::Descriptor::validate`] refuses, divides the rest by 1
    /// rather than panic.)
    fn standardise(&self, x: &[Option<f64>]) -> Vec<f64> {
        let mut z: Vec<f64> = (0..self.mean.len())
            .map(|j| match x.get(j).copied().flatten() {
                Some(v) if v.is_finite() => {
                    let sd = self.sd.get(j).copied().unwrap_or(1.0);
                    ((v - self.mean[j]) / sd).clamp(-Z_CAP, Z_CAP)
                }
                _ => 0.0,
            })
            .collect();
        z.push(1.0);
        z
    }

    /// Per class, `ln p(class | x)`.
    pub fn ln_probabilities(&self, x: &[Option<f64>]) -> Vec<f64> {
        let z = self.standardise(x);
        log_softmax(&scores(&self.weights, &z))
    }

    /// Fits the model to `examples` (inputs and the index of their class,
    /// below `classes`) by minimising the mean log loss plus `l2 / 2` times
    /// the squared weights (intercepts free): L-BFGS with a backtracking
    /// line search, until the gradient's largest component is below 1e-6
    /// or 500 iterations. Deterministic.
    pub fn fit(
        examples: &[(Vec<Option<f64>>, usize)],
        classes: usize,
        l2: f64,
    ) -> Result<Model, InferError> {
        let bad = |why: String| InferError::Interaction(format!("descriptor: {why}"));
        let d = examples.first().map(|(x, _)| x.len()).unwrap_or(0);
        if examples.is_empty() || classes < 2 {
            return Err(bad(format!(
                "needs examples of at least two classes (got {} examples, {classes} classes)",
                examples.len()
            )));
        }
        if !(l2 > 0.0 && l2.is_finite()) {
            return Err(bad(format!("the L2 penalty must be positive, got {l2}")));
        }
        if let Some((x, y)) = examples.iter().find(|(x, y)| x.len() != d || *y >= classes) {
            return Err(bad(format!(
                "an example of {} inputs and class {y} among examples of {d} inputs and {classes} classes",
                x.len()
            )));
        }
        let (mean, sd) = moments(examples, d);
        let mut model = Model {
            mean,
            sd,
            weights: vec![vec![0.0; d + 1]; classes],
            l2,
        };
        let z: Vec<(Vec<f64>, usize)> = examples
            .iter()
            .map(|(x, y)| (model.standardise(x), *y))
            .collect();
        let objective = |w: &[f64]| penalised_loss(w, &z, classes, l2);
        let w = lbfgs(vec![0.0; classes * (d + 1)], objective, 500, 1e-6);
        model.weights = w.chunks(d + 1).map(<[f64]>::to_vec).collect();
        Ok(model)
    }

    /// The gradient of the penalised loss [`Model::fit`] minimises, at this
    /// model's weights, on `examples`: 0 at the fit's optimum.
    pub fn gradient(&self, examples: &[(Vec<Option<f64>>, usize)]) -> Vec<f64> {
        let z: Vec<(Vec<f64>, usize)> = examples
            .iter()
            .map(|(x, y)| (self.standardise(x), *y))
            .collect();
        let w: Vec<f64> = self.weights.iter().flatten().copied().collect();
        penalised_loss(&w, &z, self.weights.len(), self.l2).1
    }
}

/// Per input, the mean and standard deviation (at least 1e-3) of the
/// examples that have it (0 and 1 for an input none has).
fn moments(examples: &[(Vec<Option<f64>>, usize)], d: usize) -> (Vec<f64>, Vec<f64>) {
    let mut mean = vec![0.0; d];
    let mut sd = vec![1.0; d];
    for j in 0..d {
        let v: Vec<f64> = examples
            .iter()
            .filter_map(|(x, _)| x[j].filter(|v| v.is_finite()))
            .collect();
        if v.is_empty() {
            continue;
        }
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len() as f64;
        mean[j] = m;
        sd[j] = var.sqrt().max(1e-3);
    }
    (mean, sd)
}

/// Per class, its weights dotted with `z`.
fn scores(weights: &[Vec<f64>], z: &[f64]) -> Vec<f64> {
    weights
        .iter()
        .map(|w| w.iter().zip(z).map(|(a, b)| a * b).sum())
        .collect()
}

/// `ln softmax(s)`.
fn log_softmax(s: &[f64]) -> Vec<f64> {
    let m = s.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let z = m + s.iter().map(|v| (v - m).exp()).sum::<f64>().ln();
    s.iter().map(|v| v - z).collect()
}

/// The mean log loss of `z` (standardised inputs with the intercept's 1,
/// class) under the flattened weights `w`, plus `l2 / 2` times the squared
/// weights but the intercepts; and its gradient.
fn penalised_loss(w: &[f64], z: &[(Vec<f64>, usize)], classes: usize, l2: f64) -> (f64, Vec<f64>) {
    let d1 = w.len() / classes.max(1);
    let rows: Vec<Vec<f64>> = w.chunks(d1).map(<[f64]>::to_vec).collect();
    let n = z.len().max(1) as f64;
    let mut loss = 0.0;
    let mut grad = vec![0.0; w.len()];
    for (x, y) in z {
        let lp = log_softmax(&scores(&rows, x));
        loss -= lp[*y] / n;
        for (c, l) in lp.iter().enumerate() {
            let r = l.exp() - if c == *y { 1.0 } else { 0.0 };
            if r == 0.0 {
                continue;
            }
            for (g, xi) in grad[c * d1..(c + 1) * d1].iter_mut().zip(x) {
                *g += r * xi / n;
            }
        }
    }
    for c in 0..classes {
        for j in 0..d1.saturating_sub(1) {
            let v = w[c * d1 + j];
            loss += 0.5 * l2 * v * v;
            grad[c * d1 + j] += l2 * v;
        }
    }
    (loss, grad)
}

/// Minimises `f` (value and gradient) from `x` by L-BFGS (ten pairs kept)
/// with a backtracking line search on the sufficient decrease; stops when
/// the gradient's largest component is below `tol`, after `iterations`, or
/// when no step decreases `f`.
fn lbfgs(
    mut x: Vec<f64>,
    f: impl Fn(&[f64]) -> (f64, Vec<f64>),
    iterations: usize,
    tol: f64,
) -> Vec<f64> {
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
    let (mut fx, mut g) = f(&x);
    let mut pairs: std::collections::VecDeque<(Vec<f64>, Vec<f64>, f64)> =
        std::collections::VecDeque::new();
    for _ in 0..iterations {
        if g.iter().fold(0.0f64, |m, v| m.max(v.abs())) < tol {
            break;
        }
        // The two-loop recursion: the direction -H g.
        let mut q = g.clone();
        let mut alphas = Vec::with_capacity(pairs.len());
        for (s, y, rho) in pairs.iter().rev() {
            let a = rho * dot(s, &q);
            for (qi, yi) in q.iter_mut().zip(y) {
                *qi -= a * yi;
            }
            alphas.push(a);
        }
        if let Some((s, y, _)) = pairs.back() {
            let gamma = dot(s, y) / dot(y, y);
            for qi in &mut q {
                *qi *= gamma;
            }
        }
        for ((s, y, rho), a) in pairs.iter().zip(alphas.iter().rev()) {
            let b = rho * dot(y, &q);
            for (qi, si) in q.iter_mut().zip(s) {
                *qi += (a - b) * si;
            }
        }
        let mut dir: Vec<f64> = q.iter().map(|v| -v).collect();
        let mut slope = dot(&g, &dir);
        if slope >= 0.0 {
            // Not a descent direction: the gradient's.
            dir = g.iter().map(|v| -v).collect();
            slope = dot(&g, &dir);
            pairs.clear();
        }
        let mut step = if pairs.is_empty() {
            1.0 / g.iter().map(|v| v * v).sum::<f64>().sqrt().max(1.0)
        } else {
            1.0
        };
        let mut accepted = None;
        for _ in 0..40 {
            let xn: Vec<f64> = x.iter().zip(&dir).map(|(a, b)| a + step * b).collect();
            let (fn_, gn) = f(&xn);
            if fn_.is_finite() && fn_ <= fx + 1e-4 * step * slope {
                accepted = Some((xn, fn_, gn));
                break;
            }
            step *= 0.5;
        }
        let Some((xn, fn_, gn)) = accepted else {
            break;
        };
        let s: Vec<f64> = xn.iter().zip(&x).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = gn.iter().zip(&g).map(|(a, b)| a - b).collect();
        let sy = dot(&s, &y);
        if sy > 1e-12 {
            pairs.push_back((s, y, 1.0 / sy));
            if pairs.len() > 10 {
                pairs.pop_front();
            }
        }
        x = xn;
        fx = fn_;
        g = gn;
    }
    x
}
