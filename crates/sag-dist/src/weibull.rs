//! The Weibull distribution: the radial factor of the three-dimensional
//! motion potential psi_3v (Sec. V-A).

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::error::{DistError, check_finite, check_param};
use crate::{LogDensity, SufficientStats};

/// The two-parameter Weibull distribution on `[0, inf)`,
/// `p(x) = (k / lambda) (x / lambda)^(k - 1) exp(-(x / lambda)^k)`.
///
/// Values below [`Weibull::FLOOR`] are treated as `FLOOR`, both when fitting
/// and in [`Weibull::ln_pdf`]: a hand that did not move at all (distance 0)
/// then has a finite log density instead of `+inf` (shape < 1) or `-inf`
/// (shape > 1), and a fit on data with exact zeros stays finite.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "WeibullParams", into = "WeibullParams")]
pub struct Weibull {
    shape: f64,
    scale: f64,
    ln_shape_over_scale: f64,
    ln_scale: f64,
}

/// The serialised form of a [`Weibull`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WeibullParams {
    /// Shape `k > 0`.
    pub shape: f64,
    /// Scale `lambda > 0`.
    pub scale: f64,
}

impl TryFrom<WeibullParams> for Weibull {
    type Error = DistError;
    fn try_from(p: WeibullParams) -> Result<Self, DistError> {
        Weibull::new(p.shape, p.scale)
    }
}

impl From<Weibull> for WeibullParams {
    fn from(d: Weibull) -> Self {
        WeibullParams {
            shape: d.shape,
            scale: d.scale,
        }
    }
}

impl Weibull {
    /// Observations below this value are read as this value (for distances in
    /// metres, one nanometre).
    pub const FLOOR: f64 = 1e-9;
    /// The smallest shape a fit returns.
    pub const MIN_SHAPE: f64 = 1e-2;
    /// The largest shape a fit returns: what a single observation, or data
    /// whose values are all equal, is given (the MLE there is infinite). A
    /// Weibull of shape 1000 has a coefficient of variation of about 0.13 %.
    pub const MAX_SHAPE: f64 = 1e3;

    /// A Weibull with the given shape and scale, both finite and positive.
    pub fn new(shape: f64, scale: f64) -> Result<Self, DistError> {
        check_param("shape", shape, true)?;
        check_param("scale", scale, true)?;
        Ok(Weibull {
            shape,
            scale,
            ln_shape_over_scale: shape.ln() - scale.ln(),
            ln_scale: scale.ln(),
        })
    }

    /// Shape `k`.
    pub fn shape(&self) -> f64 {
        self.shape
    }

    /// Scale `lambda`.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The mean, `lambda Gamma(1 + 1/k)`.
    pub fn mean(&self) -> f64 {
        self.scale * gamma(1.0 + 1.0 / self.shape)
    }

    /// Log density; `-inf` for negative or non-finite `x`, and for `x` so
    /// far out in the tail that `(x / lambda)^k` overflows.
    pub fn ln_pdf(&self, x: f64) -> f64 {
        if !(x >= 0.0) || !x.is_finite() {
            return f64::NEG_INFINITY;
        }
        let lx = x.max(Self::FLOOR).ln() - self.ln_scale;
        let t = (self.shape * lx).exp();
        self.ln_shape_over_scale + (self.shape - 1.0) * lx - t
    }

    /// The cumulative distribution function.
    pub fn cdf(&self, x: f64) -> f64 {
        if !(x > 0.0) {
            return 0.0;
        }
        -(-(x / self.scale).powf(self.shape)).exp_m1()
    }

    /// Draws by inversion: `lambda (-ln U)^(1/k)` with `U` in `(0, 1]`.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let u = 1.0 - rng.random::<f64>();
        self.scale * (-u.ln()).powf(1.0 / self.shape)
    }

    /// Maximum-likelihood fit. The shape is the root of the profile-likelihood
    /// equation `sum x^k ln x / sum x^k - 1/k - mean(ln x) = 0`, which is
    /// increasing in `k`; it is found by Newton's method from the log-moment
    /// estimate `pi / (sqrt 6 sd(ln x))`, safeguarded by bisection, with the
    /// data divided by its maximum so that `x^k` cannot overflow. Then
    /// `lambda = (mean x^k)^(1/k)`. The shape is clamped to
    /// `[MIN_SHAPE, MAX_SHAPE]`.
    ///
    /// Errors: empty data, non-finite or negative values.
    pub fn fit(data: &[f64]) -> Result<Self, DistError> {
        if data.is_empty() {
            return Err(DistError::Empty);
        }
        check_finite(data)?;
        if let Some(index) = data.iter().position(|&x| x < 0.0) {
            return Err(DistError::OutOfSupport {
                index,
                value: data[index],
                support: "x >= 0",
            });
        }
        let n = data.len() as f64;
        let xmax = data.iter().fold(Self::FLOOR, |m, &x| m.max(x));
        // ln of the data divided by its maximum: all <= 0.
        let ly: Vec<f64> = data
            .iter()
            .map(|&x| (x.max(Self::FLOOR) / xmax).ln())
            .collect();
        let mean_ly = ly.iter().sum::<f64>() / n;
        let var_ly = ly.iter().map(|l| (l - mean_ly).powi(2)).sum::<f64>() / n;
        let shape = if var_ly <= 1e-24 {
            Self::MAX_SHAPE
        } else {
            solve_shape(&ly, mean_ly, var_ly.sqrt())
        };
        let mean_yk = ly
            .iter()
            .map(|l| shape * l)
            .filter(|e| *e >= -700.0)
            .map(f64::exp)
            .sum::<f64>()
            / n;
        let scale = xmax * mean_yk.powf(1.0 / shape);
        Weibull::new(shape, scale.max(Self::FLOOR))
    }
}

/// Halley's method with a bisection bracket on the profile equation
/// `g(k) = S1(k)/S0(k) - 1/k - mean(ly) = 0`, where `Sm = sum y^k (ln y)^m`.
/// One pass over the data per iteration gives `g`, `g'` and `g''` from the
/// same exponentials; convergence is cubic, so three or four passes suffice.
fn solve_shape(ly: &[f64], mean_ly: f64, sd_ly: f64) -> f64 {
    let eval = |k: f64| {
        let (mut s0, mut s1, mut s2, mut s3) = (0.0, 0.0, 0.0, 0.0);
        for &l in ly {
            let e = k * l;
            // exp underflows to 0 below -745; skipping is exact and avoids
            // libm's slow underflow path.
            if e < -700.0 {
                continue;
            }
            let w = e.exp();
            s0 += w;
            s1 += w * l;
            s2 += w * l * l;
            s3 += w * l * l * l;
        }
        let (m1, m2, m3) = (s1 / s0, s2 / s0, s3 / s0);
        let g = m1 - 1.0 / k - mean_ly;
        let dg = (m2 - m1 * m1).max(0.0) + 1.0 / (k * k);
        let d2g = m3 - 3.0 * m2 * m1 + 2.0 * m1 * m1 * m1 - 2.0 / (k * k * k);
        (g, dg, d2g)
    };
    let (mut lo, mut hi) = (Weibull::MIN_SHAPE, Weibull::MAX_SHAPE);
    // The clamp bounds are only evaluated when an iterate tries to cross
    // them (a root outside them is rare): two passes saved per fit.
    let (mut lo_checked, mut hi_checked) = (false, false);
    let mut k = (std::f64::consts::PI / (6.0_f64.sqrt() * sd_ly)).clamp(lo, hi);
    for _ in 0..200 {
        let (g, dg, d2g) = eval(k);
        if g == 0.0 {
            return k;
        }
        if g > 0.0 {
            hi = k;
        } else {
            lo = k;
        }
        let denom = 2.0 * dg * dg - g * d2g;
        let mut next = if denom > 0.0 {
            k - 2.0 * g * dg / denom
        } else {
            k - g / dg
        };
        if next <= Weibull::MIN_SHAPE && !lo_checked {
            lo_checked = true;
            if eval(Weibull::MIN_SHAPE).0 >= 0.0 {
                return Weibull::MIN_SHAPE;
            }
        }
        if next >= Weibull::MAX_SHAPE && !hi_checked {
            hi_checked = true;
            if eval(Weibull::MAX_SHAPE).0 <= 0.0 {
                return Weibull::MAX_SHAPE;
            }
        }
        if !(next > lo && next < hi && next.is_finite()) {
            next = 0.5 * (lo + hi);
        }
        if (next - k).abs() <= 1e-13 * k || hi - lo <= 1e-13 * hi {
            return next;
        }
        k = next;
    }
    k
}

/// The gamma function for positive arguments (Lanczos, g = 7, 9 terms;
/// relative error below 1e-15 on `[1, 2]`, used only for the Weibull mean).
pub(crate) fn gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return std::f64::consts::PI / ((std::f64::consts::PI * x).sin() * gamma(1.0 - x));
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    (2.0 * std::f64::consts::PI).sqrt() * t.powf(x + 0.5) * (-t).exp() * a
}

impl LogDensity<f64> for Weibull {
    fn ln_pdf(&self, x: &f64) -> f64 {
        Weibull::ln_pdf(self, *x)
    }
}

impl rand::distr::Distribution<f64> for Weibull {
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        Weibull::sample(self, rng)
    }
}

/// Statistics for refitting a Weibull: the Weibull has no fixed-size
/// sufficient statistic, so the observations themselves are kept. Adding is
/// O(1); removing finds the value (O(n)); refitting rescans (O(n) per Newton
/// step).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct WeibullStats {
    samples: Vec<f64>,
}

impl WeibullStats {
    /// No observations.
    pub fn new() -> Self {
        Self::default()
    }

    /// The observations held, in no particular order.
    pub fn samples(&self) -> &[f64] {
        &self.samples
    }
}

impl SufficientStats<f64> for WeibullStats {
    type Model = Weibull;

    fn add(&mut self, x: &f64) -> Result<(), DistError> {
        let index = self.samples.len();
        if !x.is_finite() {
            return Err(DistError::NonFinite { index, value: *x });
        }
        if *x < 0.0 {
            return Err(DistError::OutOfSupport {
                index,
                value: *x,
                support: "x >= 0",
            });
        }
        self.samples.push(*x);
        Ok(())
    }

    fn remove(&mut self, x: &f64) -> Result<(), DistError> {
        let pos = self
            .samples
            .iter()
            .rposition(|s| s.to_bits() == x.to_bits())
            .ok_or(DistError::NotPresent)?;
        self.samples.swap_remove(pos);
        Ok(())
    }

    fn count(&self) -> usize {
        self.samples.len()
    }

    fn fit(&self) -> Result<Weibull, DistError> {
        Weibull::fit(&self.samples)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_known_values() {
        assert!((gamma(1.0) - 1.0).abs() < 1e-14);
        assert!((gamma(0.5) - std::f64::consts::PI.sqrt()).abs() < 1e-14);
        assert!((gamma(5.0) - 24.0).abs() < 1e-12);
        assert!((gamma(1.5) - 0.886_226_925_452_758).abs() < 1e-14);
    }

    #[test]
    fn zeros_stay_finite() {
        let w = Weibull::fit(&[0.0, 0.0, 1e-12, 0.3, 0.5, 0.2]).unwrap();
        assert!(w.shape().is_finite() && w.scale().is_finite());
        assert!(w.ln_pdf(0.0).is_finite());
        let all_zero = Weibull::fit(&[0.0; 5]).unwrap();
        assert!(all_zero.ln_pdf(0.0).is_finite());
        assert!(!all_zero.ln_pdf(0.1).is_nan());
    }
}
