//! The bivariate Gaussian: the two-dimensional position potential psi_2v
//! (Sec. V-A), used for the relative base position seen from above.

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::error::DistError;
use crate::welford::Moments;
use crate::{LogDensity, SufficientStats};

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// A bivariate Gaussian with mean `mean` and covariance `cov`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Gaussian2Params", into = "Gaussian2Params")]
pub struct Gaussian2 {
    mean: [f64; 2],
    cov: [[f64; 2]; 2],
    // Cholesky factor: cov = L L^T, L = [[l11, 0], [l21, l22]].
    l11: f64,
    l21: f64,
    l22: f64,
    ln_norm: f64,
}

/// The serialised form of a [`Gaussian2`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gaussian2Params {
    /// Mean.
    pub mean: [f64; 2],
    /// Covariance, symmetric positive definite.
    pub cov: [[f64; 2]; 2],
}

impl TryFrom<Gaussian2Params> for Gaussian2 {
    type Error = DistError;
    fn try_from(p: Gaussian2Params) -> Result<Self, DistError> {
        Gaussian2::new(p.mean, p.cov)
    }
}

impl From<Gaussian2> for Gaussian2Params {
    fn from(d: Gaussian2) -> Self {
        Gaussian2Params {
            mean: d.mean,
            cov: d.cov,
        }
    }
}

impl Gaussian2 {
    /// Added to both variances by [`Gaussian2::fit`], in squared data units
    /// (for positions in metres, a standard deviation of 1 mm), so that one
    /// observation, or observations on a line, still give a positive
    /// definite covariance. Negligible against any real spread of base
    /// positions (centimetres and more).
    pub const RIDGE: f64 = 1e-6;

    /// A Gaussian with the given mean and a symmetric positive definite covariance.
    pub fn new(mean: [f64; 2], cov: [[f64; 2]; 2]) -> Result<Self, DistError> {
        let all = [mean[0], mean[1], cov[0][0], cov[0][1], cov[1][0], cov[1][1]];
        if let Some(&value) = all.iter().find(|v| !v.is_finite()) {
            return Err(DistError::InvalidParameter {
                name: "mean/cov",
                value,
                reason: "must be finite",
            });
        }
        let (a, b, c) = (cov[0][0], cov[0][1], cov[1][1]);
        if (cov[1][0] - b).abs() > 1e-12 * (a.abs() + c.abs()) || a <= 0.0 {
            return Err(DistError::NotPositiveDefinite);
        }
        let l11 = a.sqrt();
        let l21 = b / l11;
        let d = c - l21 * l21;
        if !(d > 0.0) {
            return Err(DistError::NotPositiveDefinite);
        }
        let l22 = d.sqrt();
        Ok(Gaussian2 {
            mean,
            cov: [[a, b], [b, c]],
            l11,
            l21,
            l22,
            ln_norm: LN_2PI + (l11 * l22).ln(),
        })
    }

    /// Mean.
    pub fn mean(&self) -> [f64; 2] {
        self.mean
    }

    /// Covariance.
    pub fn cov(&self) -> [[f64; 2]; 2] {
        self.cov
    }

    /// Log density; `-inf` for non-finite input.
    pub fn ln_pdf(&self, x: [f64; 2]) -> f64 {
        if !x[0].is_finite() || !x[1].is_finite() {
            return f64::NEG_INFINITY;
        }
        // Solve L z = x - mean.
        let z1 = (x[0] - self.mean[0]) / self.l11;
        if !z1.is_finite() {
            // Infinitely many deviations away (0 x inf would make z2 NaN).
            return f64::NEG_INFINITY;
        }
        let z2 = (x[1] - self.mean[1] - self.l21 * z1) / self.l22;
        let q = z1 * z1 + z2 * z2;
        if !(q < f64::INFINITY) {
            return f64::NEG_INFINITY;
        }
        -self.ln_norm - 0.5 * q
    }

    /// `mean + L z` with `z` two standard normals.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> [f64; 2] {
        let z1: f64 = rng.sample(StandardNormal);
        let z2: f64 = rng.sample(StandardNormal);
        [
            self.mean[0] + self.l11 * z1,
            self.mean[1] + self.l21 * z1 + self.l22 * z2,
        ]
    }

    /// Maximum-likelihood fit: sample mean and the covariance with divisor
    /// `n`, plus [`Gaussian2::RIDGE`] on the diagonal. Errors: empty or non-finite data.
    pub fn fit(data: &[[f64; 2]]) -> Result<Self, DistError> {
        let mut stats = Gaussian2Stats::new();
        for x in data {
            stats.add(x)?;
        }
        stats.fit()
    }
}

impl LogDensity<[f64; 2]> for Gaussian2 {
    fn ln_pdf(&self, x: &[f64; 2]) -> f64 {
        Gaussian2::ln_pdf(self, *x)
    }
}

impl rand::distr::Distribution<[f64; 2]> for Gaussian2 {
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> [f64; 2] {
        Gaussian2::sample(self, rng)
    }
}

/// Sufficient statistics of the bivariate Gaussian (count, mean, co-moments;
/// Welford), O(1) to add, remove and refit.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Gaussian2Stats {
    moments: Moments<2>,
}

impl Gaussian2Stats {
    /// No observations.
    pub fn new() -> Self {
        Self::default()
    }
}

fn check_point(index: usize, x: &[f64; 2]) -> Result<(), DistError> {
    match x.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(DistError::NonFinite { index, value }),
        None => Ok(()),
    }
}

impl SufficientStats<[f64; 2]> for Gaussian2Stats {
    type Model = Gaussian2;

    fn add(&mut self, x: &[f64; 2]) -> Result<(), DistError> {
        check_point(self.moments.n, x)?;
        self.moments.add(x);
        Ok(())
    }

    fn remove(&mut self, x: &[f64; 2]) -> Result<(), DistError> {
        check_point(self.moments.n, x)?;
        if self.moments.n == 0 {
            return Err(DistError::NotPresent);
        }
        self.moments.remove(x);
        Ok(())
    }

    fn count(&self) -> usize {
        self.moments.n
    }

    fn fit(&self) -> Result<Gaussian2, DistError> {
        let m = &self.moments;
        if m.n == 0 {
            return Err(DistError::Empty);
        }
        let n = m.n as f64;
        let a = m.m2[0][0] / n + Gaussian2::RIDGE;
        let c = m.m2[1][1] / n + Gaussian2::RIDGE;
        // Keep the correlation inside (-1, 1) whatever rounding did.
        let lim = (a * c).sqrt() * (1.0 - 1e-12);
        let b = (0.5 * (m.m2[0][1] + m.m2[1][0]) / n).clamp(-lim, lim);
        Gaussian2::new(m.mean, [[a, b], [b, c]])
    }
}
