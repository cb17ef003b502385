//! The log-normal distribution of interval durations (the duration priors of eq. 8).

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::error::{DistError, check_finite, check_param};
use crate::welford::Moments;
use crate::{LogDensity, SufficientStats};

const LN_SQRT_2PI: f64 = 0.918_938_533_204_672_8;

/// The log-normal distribution: `ln X ~ N(mu, sigma^2)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "LogNormalParams", into = "LogNormalParams")]
pub struct LogNormal {
    mu: f64,
    sigma: f64,
    ln_sigma: f64,
}

/// The serialised form of a [`LogNormal`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LogNormalParams {
    /// Mean of `ln X`.
    pub mu: f64,
    /// Standard deviation of `ln X`, `> 0`.
    pub sigma: f64,
}

impl TryFrom<LogNormalParams> for LogNormal {
    type Error = DistError;
    fn try_from(p: LogNormalParams) -> Result<Self, DistError> {
        LogNormal::new(p.mu, p.sigma)
    }
}

impl From<LogNormal> for LogNormalParams {
    fn from(d: LogNormal) -> Self {
        LogNormalParams {
            mu: d.mu,
            sigma: d.sigma,
        }
    }
}

impl LogNormal {
    /// The smallest `sigma` a fit returns: a single duration, or durations all
    /// equal, would otherwise give `sigma = 0`. `1e-3` is a 0.1 % spread.
    pub const MIN_SIGMA: f64 = 1e-3;

    /// A log-normal with finite `mu` and finite positive `sigma`.
    pub fn new(mu: f64, sigma: f64) -> Result<Self, DistError> {
        check_param("mu", mu, false)?;
        check_param("sigma", sigma, true)?;
        Ok(LogNormal {
            mu,
            sigma,
            ln_sigma: sigma.ln(),
        })
    }

    /// Mean of `ln X`.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// Standard deviation of `ln X`.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The median, `exp(mu)`.
    pub fn median(&self) -> f64 {
        self.mu.exp()
    }

    /// Log density; `-inf` for `x <= 0` or non-finite `x`.
    pub fn ln_pdf(&self, x: f64) -> f64 {
        if !(x > 0.0) || !x.is_finite() {
            return f64::NEG_INFINITY;
        }
        let lx = x.ln();
        let z = (lx - self.mu) / self.sigma;
        -lx - self.ln_sigma - LN_SQRT_2PI - 0.5 * z * z
    }

    /// ln of the survival function `P(X >= x)` (0 for `x <= 0`): what a
    /// duration prior gives an interval still open after `x`. Computed from
    /// `erfc`, accurate far into the upper tail.
    pub fn ln_survival(&self, x: f64) -> f64 {
        if x.is_nan() {
            return f64::NAN;
        }
        if !(x > 0.0) {
            return 0.0;
        }
        let z = (x.ln() - self.mu) / self.sigma;
        let s = 0.5 * libm::erfc(z * std::f64::consts::FRAC_1_SQRT_2);
        if s > 0.0 {
            s.ln()
        } else {
            // Mills' ratio: ln S ~ ln phi(z) - ln z for large z.
            -0.5 * z * z - LN_SQRT_2PI - z.ln()
        }
    }

    /// [`LogNormal::ln_pdf`] at `x > 0` given `ln x`; `-inf` for a
    /// non-finite log (`x` zero or infinite).
    pub fn ln_pdf_log(&self, ln_x: f64) -> f64 {
        if !ln_x.is_finite() {
            return f64::NEG_INFINITY;
        }
        let z = (ln_x - self.mu) / self.sigma;
        -ln_x - self.ln_sigma - LN_SQRT_2PI - 0.5 * z * z
    }

    /// `exp(mu + sigma Z)` with `Z` standard normal, drawn by rand_distr's
    /// log-normal (the parameters are valid by construction, so it cannot
    /// refuse them).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        rand_distr::LogNormal::new(self.mu, self.sigma).map_or(f64::NAN, |d| rng.sample(d))
    }

    /// Maximum-likelihood fit (location 0): `mu` the mean of `ln x`, `sigma`
    /// the population standard deviation of `ln x`, at least
    /// [`LogNormal::MIN_SIGMA`]. Errors: empty, non-finite, or `x <= 0`.
    pub fn fit(data: &[f64]) -> Result<Self, DistError> {
        check_finite(data)?;
        let mut stats = LogNormalStats::new();
        for x in data {
            stats.add(x)?;
        }
        stats.fit()
    }
}

impl LogDensity<f64> for LogNormal {
    fn ln_pdf(&self, x: &f64) -> f64 {
        LogNormal::ln_pdf(self, *x)
    }
}

impl rand::distr::Distribution<f64> for LogNormal {
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        LogNormal::sample(self, rng)
    }
}

/// Sufficient statistics of the log-normal: count, mean and summed squared
/// deviation of `ln x` (Welford), O(1) to add, remove and refit.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LogNormalStats {
    moments: Moments<1>,
}

impl LogNormalStats {
    /// No observations.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `x > 0` given `ln x` (a non-finite log is refused).
    pub fn add_log(&mut self, ln_x: f64) -> Result<(), DistError> {
        if !ln_x.is_finite() {
            return Err(DistError::NonFinite {
                index: self.moments.n,
                value: ln_x,
            });
        }
        self.moments.add(&[ln_x]);
        Ok(())
    }

    /// Removes `x` given `ln x`, as added by [`LogNormalStats::add_log`].
    pub fn remove_log(&mut self, ln_x: f64) -> Result<(), DistError> {
        if !ln_x.is_finite() {
            return Err(DistError::NonFinite {
                index: self.moments.n,
                value: ln_x,
            });
        }
        if self.moments.n == 0 {
            return Err(DistError::NotPresent);
        }
        self.moments.remove(&[ln_x]);
        Ok(())
    }
}

fn check_positive(index: usize, x: f64) -> Result<f64, DistError> {
    if !x.is_finite() {
        return Err(DistError::NonFinite { index, value: x });
    }
    if x <= 0.0 {
        return Err(DistError::OutOfSupport {
            index,
            value: x,
            support: "x > 0",
        });
    }
    Ok(x.ln())
}

impl SufficientStats<f64> for LogNormalStats {
    type Model = LogNormal;

    fn add(&mut self, x: &f64) -> Result<(), DistError> {
        self.add_log(check_positive(self.moments.n, *x)?)
    }

    fn remove(&mut self, x: &f64) -> Result<(), DistError> {
        self.remove_log(check_positive(self.moments.n, *x)?)
    }

    fn count(&self) -> usize {
        self.moments.n
    }

    fn fit(&self) -> Result<LogNormal, DistError> {
        let m = &self.moments;
        if m.n == 0 {
            return Err(DistError::Empty);
        }
        let sigma = (m.m2[0][0] / m.n as f64).sqrt().max(LogNormal::MIN_SIGMA);
        LogNormal::new(m.mean[0], sigma)
    }
}
