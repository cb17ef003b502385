//! The Weibull distribution: the radial factor of the three-dimensional
//! motion potential psi_3v (Sec. V-A).

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::error::{DistError, check_finite, check_param};
use crate::solve::{halley, halley_step};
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
        self.ln_pdf_log(x.max(Self::FLOOR).ln())
    }

    /// [`Weibull::ln_pdf`] at `x` given `ln max(x, FLOOR)` (see
    /// [`crate::SphericalPoint::ln_r`]); `-inf` for a non-finite log.
    pub fn ln_pdf_log(&self, ln_x: f64) -> f64 {
        if !ln_x.is_finite() {
            return f64::NEG_INFINITY;
        }
        let lx = ln_x - self.ln_scale;
        let t = (self.shape * lx).exp();
        if t == f64::INFINITY {
            // So far out in the tail that (x / lambda)^k overflows: the
            // density is 0 (and (k - 1) ln(x / lambda) may be infinite too).
            return f64::NEG_INFINITY;
        }
        self.ln_shape_over_scale + (self.shape - 1.0) * lx - t
    }

    /// Differential entropy, nats: `gamma_E (1 - 1/k) + ln(lambda / k) + 1`
    /// (`gamma_E` the Euler-Mascheroni constant).
    pub fn entropy(&self) -> f64 {
        const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;
        EULER_GAMMA * (1.0 - 1.0 / self.shape) + (self.scale / self.shape).ln() + 1.0
    }

    /// The cumulative distribution function.
    pub fn cdf(&self, x: f64) -> f64 {
        if !(x > 0.0) {
            return 0.0;
        }
        -(-(x / self.scale).powf(self.shape)).exp_m1()
    }

    /// Draws by inversion, `lambda (-ln U)^(1/k)`, with rand_distr's
    /// Weibull (the parameters are valid by construction, so it cannot
    /// refuse them).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        rand_distr::Weibull::new(self.scale, self.shape).map_or(f64::NAN, |d| rng.sample(d))
    }

    /// Maximum-likelihood fit. The shape is the root of the profile-likelihood
    /// equation `sum x^k ln x / sum x^k - 1/k - mean(ln x) = 0`, which is
    /// increasing in `k`; it is found by Halley's method from the log-moment
    /// estimate `pi / (sqrt 6 sd(ln x))`, safeguarded by bisection, with the
    /// data divided by its maximum so that `x^k` cannot overflow. Then
    /// `lambda = (mean x^k)^(1/k)`, from the last pass of the iteration. The shape is clamped to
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
        let logs: Vec<f64> = data.iter().map(|&x| x.max(Self::FLOOR).ln()).collect();
        fit_logs(&logs, None)
    }
}

/// The maximum-likelihood fit from `ln max(x, FLOOR)` of each observation
/// (non-empty, finite), the iteration started at `start` when given.
///
/// The shape solves the profile-likelihood equation
/// `g(k) = sum(y^k l) / sum(y^k) - 1/k - mean(l) = 0` on the logs `l`
/// shifted to `max(l) = 0` (so no power overflows), with Halley's method
/// in a bisection bracket. Each evaluation of `g` is one pass over the data
/// that also yields the cumulants of `l` under the weights `y^k`, and so
/// the expansion of `ln mean(y^k)` around the last evaluated shape: the scale
/// needs no extra pass, and the iteration stops as soon as a Halley step is
/// below `1e-6` relative (its error is then of order `1e-18`).
fn fit_logs(logs: &[f64], start: Option<f64>) -> Result<Weibull, DistError> {
    let n = logs.len() as f64;
    let lmax = logs.iter().fold(f64::NEG_INFINITY, |m, &l| m.max(l));
    let mean_ly = logs.iter().map(|l| l - lmax).sum::<f64>() / n;
    let var_ly = logs
        .iter()
        .map(|l| (l - lmax - mean_ly).powi(2))
        .sum::<f64>()
        / n;
    let (shape, ln_mean_yk) = if var_ly <= 1e-24 {
        let k = Weibull::MAX_SHAPE;
        (k, tilted(logs, lmax, k).mean.ln())
    } else {
        solve_shape(logs, lmax, mean_ly, var_ly.sqrt(), start)
    };
    let scale = (lmax + ln_mean_yk / shape).exp();
    Weibull::new(shape, scale.max(Weibull::FLOOR))
}

/// `exp(x)` for `x <= 0` without a library call, so that four of them
/// overlap in the pipeline: Cody-Waite reduction to `|r| <= ln 2 / 2`, the
/// Taylor polynomial of degree 13 (truncation below `5e-18` relative), and
/// the power of two built from its bits. Within 2 ulp of `f64::exp`; 0 below
/// -708, where the true value is subnormal (the Weibull sums are relative to
/// their largest term, 1, so nothing of weight is lost).
#[inline(always)]
pub(crate) fn exp_nonpositive(x: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52: rounds to an integer
    // ln 2 split so that n * LN2_HI is exact for |n| < 2^11 (fdlibm's split).
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    let xc = x.max(-708.0);
    let t = xc * std::f64::consts::LOG2_E + MAGIC;
    let nf = t - MAGIC;
    let r = (xc - nf * LN2_HI) - nf * LN2_LO;
    let mut p = 1.0 / 6_227_020_800.0; // 1/13!
    for c in [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ] {
        p = p * r + c;
    }
    let n = (t.to_bits() as i64).wrapping_sub(MAGIC.to_bits() as i64);
    let two_n = f64::from_bits(((n + 1023) as u64) << 52);
    if x < -708.0 { 0.0 } else { p * two_n }
}

/// One pass at shape `k`: the profile equation, its first two derivatives,
/// and `ln mean(y^k)` with the cumulants that extend it to nearby shapes.
#[derive(Debug, Clone, Copy)]
struct Tilted {
    g: f64,
    dg: f64,
    d2g: f64,
    /// `mean(y^k)`; its log is taken only when a fit ends.
    mean: f64,
    /// Mean, variance and third cumulant of `l` under the weights `y^k`.
    cumulants: [f64; 3],
}

impl Tilted {
    /// From the weighted sums `S_j = sum y^k l^j`, `j = 0..=3`, of `n` logs:
    /// `g` without its `- mean(l)`, which the caller subtracts.
    fn from_sums([s0, s1, s2, s3]: [f64; 4], k: f64, n: usize) -> Tilted {
        let (m1, m2, m3) = (s1 / s0, s2 / s0, s3 / s0);
        let c2 = (m2 - m1 * m1).max(0.0);
        let c3 = m3 - 3.0 * m2 * m1 + 2.0 * m1 * m1 * m1;
        Tilted {
            g: m1 - 1.0 / k,
            dg: c2 + 1.0 / (k * k),
            d2g: c3 - 2.0 / (k * k * k),
            mean: s0 / n as f64,
            cumulants: [m1, c2, c3],
        }
    }

    /// `ln mean(y^(k + d))` to third order in `d`.
    fn ln_mean_at(&self, d: f64) -> f64 {
        let [c1, c2, c3] = self.cumulants;
        self.mean.ln() + d * (c1 + d * (0.5 * c2 + d * c3 / 6.0))
    }
}

fn tilted(logs: &[f64], lmax: f64, k: f64) -> Tilted {
    // Four independent accumulators: the exponentials overlap.
    let mut acc = [[0.0f64; 4]; 4];
    let mut put = |j: usize, x: f64| {
        let l = x - lmax;
        let w = exp_nonpositive(k * l);
        let wl = w * l;
        acc[0][j] += w;
        acc[1][j] += wl;
        acc[2][j] += wl * l;
        acc[3][j] += wl * l * l;
    };
    let mut chunks = logs.chunks_exact(4);
    for c in &mut chunks {
        for (j, &x) in c.iter().enumerate() {
            put(j, x);
        }
    }
    for (j, &x) in chunks.remainder().iter().enumerate() {
        put(j, x);
    }
    let sum = |a: [f64; 4]| (a[0] + a[1]) + (a[2] + a[3]);
    Tilted::from_sums(acc.map(sum), k, logs.len())
}

/// Solves the profile equation; returns the shape and `ln mean(y^shape)`.
fn solve_shape(
    logs: &[f64],
    lmax: f64,
    mean_ly: f64,
    sd_ly: f64,
    start: Option<f64>,
) -> (f64, f64) {
    let eval = |k: f64| {
        let mut t = tilted(logs, lmax, k);
        t.g -= mean_ly;
        t
    };
    let (mut lo, mut hi) = (Weibull::MIN_SHAPE, Weibull::MAX_SHAPE);
    // The clamp bounds are only evaluated when an iterate tries to cross
    // them (a root outside them is rare).
    let (mut lo_checked, mut hi_checked) = (false, false);
    let mut k = match start {
        Some(s) if s > lo && s < hi => s,
        _ => (std::f64::consts::PI / (6.0_f64.sqrt() * sd_ly)).clamp(lo, hi),
    };
    for _ in 0..200 {
        let t = eval(k);
        if t.g == 0.0 {
            return (k, t.mean.ln());
        }
        if t.g > 0.0 {
            hi = k;
        } else {
            lo = k;
        }
        let (step, halley) = halley(t.g, t.dg, t.d2g);
        let mut next = k - step;
        if next <= Weibull::MIN_SHAPE && !lo_checked {
            lo_checked = true;
            let b = eval(Weibull::MIN_SHAPE);
            if b.g >= 0.0 {
                return (Weibull::MIN_SHAPE, b.mean.ln());
            }
        }
        if next >= Weibull::MAX_SHAPE && !hi_checked {
            hi_checked = true;
            let b = eval(Weibull::MAX_SHAPE);
            if b.g <= 0.0 {
                return (Weibull::MAX_SHAPE, b.mean.ln());
            }
        }
        let inside = next > lo && next < hi && next.is_finite();
        if !inside {
            next = 0.5 * (lo + hi);
        }
        // A Halley step of relative size e leaves an error of order e^3.
        let tol = if halley && inside { 1e-6 } else { 1e-13 };
        if (next - k).abs() <= tol * k || hi - lo <= 1e-13 * hi {
            return (next, t.ln_mean_at(next - k));
        }
        k = next;
    }
    (k, eval(k).mean.ln())
}

/// The gamma function, from libm (`tgamma`).
pub(crate) fn gamma(x: f64) -> f64 {
    libm::tgamma(x)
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

/// Statistics for refitting a Weibull. The Weibull has no fixed-size
/// sufficient statistic, so the observations themselves are kept (with
/// their logarithms, so that a refit takes none), and [`SufficientStats::fit`]
/// rescans them: O(n) per Halley step, usually three steps.
///
/// [`SufficientStats::fit_from`] is O(1) most of the time. After an exact
/// fit it anchors at the fitted shape `k_a`: it keeps the moments
/// `T_p = sum exp(k_a (l - c)) (l - c)^p`, `p = 0..=13`, of the logs `l`
/// about their maximum `c`, and updates them on every add and remove. The
/// profile equation at a nearby shape `k_a + d` then follows from the
/// Taylor series of `exp(d (l - c))`; with every `|l - c| <= L` its
/// relative truncation error is at most `(|d| L)^11 / 11! exp(2 |d| L)`,
/// below `1e-14` while `|d| L <= 1/4`. The fit falls back on the exact
/// rescan, and anchors again, when the root lies outside that range, when a
/// new observation exceeds `c`, when a removal has taken away most of a
/// moment (which would leave its rounding error exposed), or after 128
/// changes (bounding the accumulated rounding). Both fits agree to about
/// `1e-13` relative (tested to `1e-10`).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(from = "WeibullSamples", into = "WeibullSamples")]
pub struct WeibullStats {
    samples: Vec<f64>,
    /// `ln max(x, FLOOR)` of each sample, in the same order.
    logs: Vec<f64>,
    anchor: Option<Anchor>,
}

impl PartialEq for WeibullStats {
    /// The same observations in the same order (the anchor is a cache).
    fn eq(&self, other: &Self) -> bool {
        self.samples == other.samples
    }
}

/// Number of moments an [`Anchor`] keeps: the series of order 10 for
/// `S_0 ..= S_3` needs `T_0 ..= T_13`.
const MOMENTS: usize = 14;
/// Order of the Taylor series in `d`.
const ORDER: usize = 10;
/// Largest `|d| L` the series is trusted with.
const REACH: f64 = 0.25;
/// Changes after which an anchor is renewed.
const MAX_CHANGES: u32 = 128;

/// The moments of the logs about `c` at the anchor shape `k`.
#[derive(Debug, Clone, Copy)]
struct Anchor {
    k: f64,
    c: f64,
    /// `L`: no held log lies below `c - span`.
    span: f64,
    t: [f64; MOMENTS],
    /// The largest `|T_p|` since anchoring.
    peak: [f64; MOMENTS],
    /// `sum (l - c)`.
    sum: f64,
    changes: u32,
}

impl Anchor {
    fn new(logs: &[f64], k: f64) -> Option<Anchor> {
        let c = logs.iter().fold(f64::NEG_INFINITY, |m, &l| m.max(l));
        let mut a = Anchor {
            k,
            c,
            span: 0.0,
            t: [0.0; MOMENTS],
            peak: [0.0; MOMENTS],
            sum: 0.0,
            changes: 0,
        };
        for &l in logs {
            a.apply(l, 1.0);
        }
        a.peak = a.t.map(f64::abs);
        a.changes = 0;
        (a.t[0] > 1e-200).then_some(a)
    }

    /// Adds (`sign = 1`) or removes (`-1`) the log `l`; `false` when the
    /// anchor can no longer be trusted.
    fn apply(&mut self, l: f64, sign: f64) -> bool {
        let y = l - self.c;
        if y > 0.0 {
            return false;
        }
        let mut term = sign * exp_nonpositive(self.k * y);
        for tp in &mut self.t {
            *tp += term;
            term *= y;
        }
        self.sum += sign * y;
        self.span = self.span.max(-y);
        self.changes += 1;
        if sign > 0.0 {
            for (pk, tp) in self.peak.iter_mut().zip(&self.t) {
                *pk = pk.max(tp.abs());
            }
            true
        } else {
            self.changes <= MAX_CHANGES
                && self
                    .t
                    .iter()
                    .zip(&self.peak)
                    .all(|(tp, pk)| tp.abs() >= 0.25 * pk)
        }
    }

    /// `S_j(d) = sum exp(k (l - c)) (l - c)^j exp(d (l - c))` for
    /// `j = 0..=3`, to order `order` in `d`.
    fn sums(&self, d: f64, order: usize) -> [f64; 4] {
        /// `1 / m!`.
        const INV_FACT: [f64; ORDER + 1] = {
            let mut f = [1.0; ORDER + 1];
            let mut m = 1;
            while m <= ORDER {
                f[m] = f[m - 1] / m as f64;
                m += 1;
            }
            f
        };
        std::array::from_fn(|j| {
            let mut acc = 0.0;
            for m in (0..=order).rev() {
                acc = acc * d + self.t[j + m] * INV_FACT[m];
            }
            acc
        })
    }

    /// The order the series needs at `d`: the smallest `m` whose remainder
    /// bound `x^(m+1) / (m+1)! e^(2x)`, `x = 1.5 |d| L`, is below `1e-17`;
    /// at most [`ORDER`].
    fn order_at(&self, d: f64) -> usize {
        let x = 1.5 * d.abs() * self.span;
        let mut term = x; // x^(m+1) / (m+1)! for m = 0
        let mut m = 0;
        // e^(2x) <= 2.2 while |d| L stays within the reach.
        while m < ORDER && 2.2 * term > 1e-17 {
            m += 1;
            term *= x / (m as f64 + 1.0);
        }
        m
    }

    /// The fit of the `n` logs held, or `None` when the series cannot be
    /// trusted with it.
    fn solve(&self, n: usize) -> Option<(f64, f64)> {
        if self.changes > MAX_CHANGES || n == 0 {
            return None;
        }
        let mean = self.sum / n as f64;
        let limit = REACH / self.span.max(1e-300);
        // Halley's method on the profile equation; at d = 0 the sums are
        // the moments themselves.
        let mut d = 0.0_f64;
        let mut sums = [self.t[0], self.t[1], self.t[2], self.t[3]];
        for _ in 0..30 {
            if !(sums[0] > 1e-250) {
                return None;
            }
            let t = Tilted::from_sums(sums, self.k + d, n);
            let step = halley_step(t.g - mean, t.dg, t.d2g);
            d -= step;
            let k = self.k + d;
            if !(d.abs() <= limit && k > Weibull::MIN_SHAPE && k < Weibull::MAX_SHAPE) {
                return None;
            }
            let order = self.order_at(d);
            // A Halley step of relative size e leaves an error of order e^3.
            if step.abs() <= 1e-6 * k {
                let s0 = self.sums(d, order)[0];
                if !(s0 > 1e-250) {
                    return None;
                }
                let ln_mean = (s0 / n as f64).ln();
                return Some((k, (self.c + ln_mean / k).exp()));
            }
            sums = self.sums(d, order);
        }
        None
    }
}

/// The serialised form of [`WeibullStats`]: the observations.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct WeibullSamples {
    samples: Vec<f64>,
}

impl From<WeibullSamples> for WeibullStats {
    fn from(s: WeibullSamples) -> Self {
        let logs = s
            .samples
            .iter()
            .map(|x| x.max(Weibull::FLOOR).ln())
            .collect();
        WeibullStats {
            samples: s.samples,
            logs,
            anchor: None,
        }
    }
}

impl From<WeibullStats> for WeibullSamples {
    fn from(s: WeibullStats) -> Self {
        WeibullSamples { samples: s.samples }
    }
}

impl WeibullStats {
    /// No observations.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `x` with its log `ln max(x, FLOOR)` already computed (the
    /// caller's, so that a later removal finds the same bits).
    pub(crate) fn add_with_log(&mut self, x: f64, ln_x: f64) -> Result<(), DistError> {
        let index = self.samples.len();
        if !x.is_finite() {
            return Err(DistError::NonFinite { index, value: x });
        }
        if x < 0.0 {
            return Err(DistError::OutOfSupport {
                index,
                value: x,
                support: "x >= 0",
            });
        }
        self.samples.push(x);
        self.logs.push(ln_x);
        if let Some(a) = &mut self.anchor
            && !a.apply(ln_x, 1.0)
        {
            self.anchor = None;
        }
        Ok(())
    }

    /// The observations held, in no particular order.
    pub fn samples(&self) -> &[f64] {
        &self.samples
    }
}

impl SufficientStats<f64> for WeibullStats {
    type Model = Weibull;

    fn add(&mut self, x: &f64) -> Result<(), DistError> {
        self.add_with_log(*x, x.max(Weibull::FLOOR).ln())
    }

    fn remove(&mut self, x: &f64) -> Result<(), DistError> {
        let pos = self
            .samples
            .iter()
            .rposition(|s| s.to_bits() == x.to_bits())
            .ok_or(DistError::NotPresent)?;
        self.samples.swap_remove(pos);
        let l = self.logs.swap_remove(pos);
        if let Some(a) = &mut self.anchor
            && (self.logs.is_empty() || !a.apply(l, -1.0))
        {
            self.anchor = None;
        }
        Ok(())
    }

    fn count(&self) -> usize {
        self.samples.len()
    }

    fn fit(&self) -> Result<Weibull, DistError> {
        if self.logs.is_empty() {
            return Err(DistError::Empty);
        }
        fit_logs(&self.logs, None)
    }

    fn fit_from(&mut self, start: &Weibull) -> Result<Weibull, DistError> {
        if self.logs.is_empty() {
            return Err(DistError::Empty);
        }
        if let Some((shape, scale)) = self.anchor.as_ref().and_then(|a| a.solve(self.logs.len())) {
            return Weibull::new(shape, scale.max(Weibull::FLOOR));
        }
        let fit = fit_logs(&self.logs, Some(start.shape))?;
        self.anchor = if fit.shape > Weibull::MIN_SHAPE && fit.shape < Weibull::MAX_SHAPE {
            Anchor::new(&self.logs, fit.shape)
        } else {
            None
        };
        Ok(fit)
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
    fn exp_nonpositive_matches_libm() {
        let mut worst = 0.0f64;
        let mut x = 0.0f64;
        while x > -708.0 {
            let (a, b) = (exp_nonpositive(x), x.exp());
            worst = worst.max((a - b).abs() / b);
            x -= 0.000_731_3;
        }
        assert!(worst <= 4.5e-16, "worst relative error {worst:e}");
        for x in [0.0, -0.0, -1e-300, -0.5 * std::f64::consts::LN_2] {
            assert!((exp_nonpositive(x) - x.exp()).abs() <= 2.3e-16 * x.exp());
        }
        assert_eq!(exp_nonpositive(-708.5), 0.0);
        assert_eq!(exp_nonpositive(-1e6), 0.0);
        assert_eq!(exp_nonpositive(f64::NEG_INFINITY), 0.0);
    }

    #[test]
    fn anchored_refits_skip_the_rescan_and_agree() {
        let xs: Vec<f64> = (1..=80).map(|i| 0.2 + 0.01 * f64::from(i % 37)).collect();
        let mut s = WeibullStats::new();
        for x in &xs {
            s.add(x).unwrap();
        }
        let mut m = s.fit().unwrap();
        m = s.fit_from(&m).unwrap();
        let k_anchor = s.anchor.map(|a| a.k).unwrap();
        for x in [0.31, 0.22, 0.47] {
            s.add(&x).unwrap();
            m = s.fit_from(&m).unwrap();
            let cold = s.fit().unwrap();
            assert!((m.shape() - cold.shape()).abs() <= 1e-12 * cold.shape());
            assert!((m.scale() - cold.scale()).abs() <= 1e-12 * cold.scale());
        }
        // Still the same anchor: the three refits came from the series.
        assert_eq!(s.anchor.map(|a| (a.k, a.changes)), Some((k_anchor, 3)));
        // A new maximum drops the anchor; the next refit renews it.
        s.add(&2.0).unwrap();
        assert!(s.anchor.is_none());
        s.fit_from(&m).unwrap();
        assert!(s.anchor.is_some_and(|a| a.changes == 0));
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
