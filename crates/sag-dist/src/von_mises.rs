//! The von Mises distribution (the orientation potential psi_o of Sec. V-A) and
//! the product of several independent von Mises (psi_o over the four joint angles).

use std::f64::consts::{PI, TAU};

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::angle::wrap_angle;
use crate::bessel::{bessel_ratio, i0e_i1e, ln_i0};
use crate::error::{DistError, check_finite, check_param};
use crate::prepared::UnitAngle;
use crate::solve::{halley, halley_step};
use crate::{LogDensity, SufficientStats};

/// The von Mises distribution on the circle, `p(x) = exp(kappa cos(x - mu)) / (2 pi I0(kappa))`.
///
/// `mu` is kept wrapped into `(-pi, pi]`. The normaliser is computed once at
/// construction, so [`VonMises::ln_pdf`] costs one cosine. A fit carries
/// it over from its solve, where it can differ from a fresh computation in
/// its last bits (about `kappa` ulp of 1); equality therefore compares the
/// parameters, which is what a grammar file stores.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(try_from = "VonMisesParams", into = "VonMisesParams")]
pub struct VonMises {
    mu: f64,
    kappa: f64,
    ln_norm: f64,
    /// `cos mu` and `sin mu`, for [`VonMises::ln_pdf_unit`].
    cos_mu: f64,
    sin_mu: f64,
}

impl PartialEq for VonMises {
    fn eq(&self, other: &Self) -> bool {
        self.mu == other.mu && self.kappa == other.kappa
    }
}

/// The serialised form of a [`VonMises`]: its two parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VonMisesParams {
    /// Mean direction, radians.
    pub mu: f64,
    /// Concentration, `>= 0`.
    pub kappa: f64,
}

impl TryFrom<VonMisesParams> for VonMises {
    type Error = DistError;
    fn try_from(p: VonMisesParams) -> Result<Self, DistError> {
        VonMises::new(p.mu, p.kappa)
    }
}

impl From<VonMises> for VonMisesParams {
    fn from(d: VonMises) -> Self {
        VonMisesParams {
            mu: d.mu,
            kappa: d.kappa,
        }
    }
}

impl VonMises {
    /// The largest concentration a fit returns. Data whose mean resultant
    /// length is too close to 1 (all angles equal, or a single angle) would
    /// have an infinite MLE; the fit returns this value instead. It is a
    /// circular standard deviation of about 0.18 degrees.
    pub const MAX_KAPPA: f64 = 1e5;

    /// Below this concentration the sampler draws uniformly: the density
    /// differs from uniform by less than `1e-8` relative.
    const UNIFORM_KAPPA: f64 = 1e-8;

    /// A von Mises with mean direction `mu` (any finite angle, wrapped) and
    /// concentration `kappa >= 0` (any finite value).
    pub fn new(mu: f64, kappa: f64) -> Result<Self, DistError> {
        check_param("mu", mu, false)?;
        check_param("kappa", kappa, false)?;
        if kappa < 0.0 {
            return Err(DistError::InvalidParameter {
                name: "kappa",
                value: kappa,
                reason: "must be non-negative",
            });
        }
        let mu = wrap_angle(mu);
        let (sin_mu, cos_mu) = mu.sin_cos();
        Ok(VonMises {
            mu,
            kappa,
            ln_norm: TAU.ln() + ln_i0(kappa),
            cos_mu,
            sin_mu,
        })
    }

    /// A fit's result: the direction from the statistics, `ln I0(kappa)`
    /// from the solve.
    fn solved(dir: Direction, kappa: f64, ln_i0_kappa: f64) -> Result<Self, DistError> {
        check_param("mu", dir.mu, false)?;
        check_param("kappa", kappa, false)?;
        Ok(VonMises {
            mu: dir.mu,
            kappa,
            ln_norm: TAU.ln() + ln_i0_kappa,
            cos_mu: dir.cos,
            sin_mu: dir.sin,
        })
    }

    /// The uniform distribution on the circle (`kappa = 0`).
    pub fn uniform() -> Self {
        VonMises {
            mu: 0.0,
            kappa: 0.0,
            ln_norm: TAU.ln(),
            cos_mu: 1.0,
            sin_mu: 0.0,
        }
    }

    /// The normalised product of this density at `x` and `other`'s at
    /// `x - shift`: a von Mises again, since `k1 cos(x - m1) + k2 cos(x -
    /// shift - m2) = r cos(x - m)` with `r e^(i m) = k1 e^(i m1) + k2 e^(i
    /// (shift + m2))`. With `other` the density of a change and `shift` where
    /// the change starts, it is the density of where the change ends given
    /// both terms. Errors only for a non-finite `shift`.
    pub fn times_shifted(&self, other: &VonMises, shift: f64) -> Result<VonMises, DistError> {
        check_param("shift", shift, false)?;
        let m2 = other.mu + shift;
        let x = self.kappa * self.cos_mu + other.kappa * m2.cos();
        let y = self.kappa * self.sin_mu + other.kappa * m2.sin();
        VonMises::new(y.atan2(x), x.hypot(y))
    }

    /// Mean direction in `(-pi, pi]`.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// Concentration.
    pub fn kappa(&self) -> f64 {
        self.kappa
    }

    /// The mean resultant length `A(kappa) = I1(kappa) / I0(kappa)`.
    pub fn mean_resultant_length(&self) -> f64 {
        bessel_ratio(self.kappa)
    }

    /// Differential entropy, nats: `ln(2 pi I0(kappa)) - kappa A(kappa)`
    /// (`ln 2 pi` for the uniform).
    pub fn entropy(&self) -> f64 {
        self.ln_norm - self.kappa * bessel_ratio(self.kappa)
    }

    /// Log density at angle `x` (any finite angle; the density is periodic).
    /// Non-finite `x` has density zero: `-inf`.
    pub fn ln_pdf(&self, x: f64) -> f64 {
        if !x.is_finite() {
            return f64::NEG_INFINITY;
        }
        self.kappa * (x - self.mu).cos() - self.ln_norm
    }

    /// [`VonMises::ln_pdf`] of a prepared angle: no trigonometry
    /// (`cos(x - mu) = cos x cos mu + sin x sin mu`).
    pub fn ln_pdf_unit(&self, x: &UnitAngle) -> f64 {
        if !x.value().is_finite() {
            return f64::NEG_INFINITY;
        }
        self.kappa * (x.cos() * self.cos_mu + x.sin() * self.sin_mu) - self.ln_norm
    }

    /// Maximum-likelihood fit: circular mean, and `kappa` the root of
    /// `A(kappa) = R` (`R` the mean resultant length), found by Newton's
    /// method from Fisher's closed-form approximation, safeguarded by
    /// bisection. Capped at [`VonMises::MAX_KAPPA`].
    ///
    /// Errors: [`DistError::Empty`] for no data, [`DistError::NonFinite`] for
    /// NaN or infinite angles.
    pub fn fit(data: &[f64]) -> Result<Self, DistError> {
        let mut stats = VonMisesStats::new();
        check_finite(data)?;
        for &x in data {
            stats.push(&UnitAngle::new(x));
        }
        stats.fit()
    }

    /// Draws one angle in `(-pi, pi]` by the rejection method of Best and
    /// Fisher (1979). For `kappa < 1e-8` the draw is uniform; for
    /// `kappa > 1e6` it is the wrapped normal with variance `1/kappa`, which
    /// agrees with the von Mises to `O(1/kappa)`.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let k = self.kappa;
        if k < Self::UNIFORM_KAPPA {
            return wrap_angle(PI * (2.0 * rng.random::<f64>() - 1.0));
        }
        if k > 1e6 {
            let z: f64 = rng.sample(StandardNormal);
            return wrap_angle(self.mu + z / k.sqrt());
        }
        // s = (1 + rho^2) / (2 rho) in Best and Fisher's notation; for small
        // kappa its Taylor form avoids the cancellation in tau - sqrt(2 tau).
        let s = if k < 1e-5 {
            1.0 / k + k
        } else {
            let tau = 1.0 + (1.0 + 4.0 * k * k).sqrt();
            let rho = (tau - (2.0 * tau).sqrt()) / (2.0 * k);
            (1.0 + rho * rho) / (2.0 * rho)
        };
        let w = loop {
            let u1: f64 = rng.random();
            let z = (PI * u1).cos();
            let w = (1.0 + s * z) / (s + z);
            let y = k * (s - w);
            let u2: f64 = rng.random();
            // u2 may be 0: y (2 - y) - 0 >= 0 is then accepted when y <= 2,
            // and ln(y / 0) = inf accepts otherwise, so no NaN can stop the loop.
            if y * (2.0 - y) - u2 >= 0.0 || (y / u2).ln() + 1.0 - y >= 0.0 {
                break w;
            }
        };
        let angle = w.clamp(-1.0, 1.0).acos();
        let signed = if rng.random::<f64>() < 0.5 {
            -angle
        } else {
            angle
        };
        wrap_angle(self.mu + signed)
    }
}

impl LogDensity<f64> for VonMises {
    fn ln_pdf(&self, x: &f64) -> f64 {
        VonMises::ln_pdf(self, *x)
    }
}

impl rand::distr::Distribution<f64> for VonMises {
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        VonMises::sample(self, rng)
    }
}

/// Concentrations from which [`solve_kappa`] uses the asymptotic series.
const ASYMPTOTIC_FROM: f64 = 20.0;
/// Terms of the asymptotic series kept: at `x >= 20` the last is below
/// `3e-18` of the sum.
const ASYMPTOTIC_TERMS: usize = 31;

/// The coefficients of the asymptotic expansion
/// `sqrt(2 pi x) exp(-x) I_nu(x) ~ sum_m c_m(nu) x^-m`, with
/// `c_m(nu) = c_(m-1)(nu) (2m - 1 - 2 nu)(2m - 1 + 2 nu) / (8 m)`:
/// `c_m(0)` and `c_m(0) - c_m(1)` (which has no cancellation: the ratio
/// `c_m(1) / c_m(0)` goes from -3 to -1).
fn asymptotic_coefficients() -> &'static ([f64; ASYMPTOTIC_TERMS], [f64; ASYMPTOTIC_TERMS]) {
    static C: std::sync::OnceLock<([f64; ASYMPTOTIC_TERMS], [f64; ASYMPTOTIC_TERMS])> =
        std::sync::OnceLock::new();
    C.get_or_init(|| {
        let (mut c0, mut c1) = ([1.0; ASYMPTOTIC_TERMS], [1.0; ASYMPTOTIC_TERMS]);
        for m in 1..ASYMPTOTIC_TERMS {
            let odd = 2.0 * m as f64 - 1.0;
            let den = 8.0 * m as f64;
            c0[m] = c0[m - 1] * odd * odd / den;
            c1[m] = c1[m - 1] * (odd - 2.0) * (odd + 2.0) / den;
        }
        let mut d = [0.0; ASYMPTOTIC_TERMS];
        for m in 0..ASYMPTOTIC_TERMS {
            d[m] = c0[m] - c1[m];
        }
        (c0, d)
    })
}

/// Solves `A(kappa) = 1 - beta` for `kappa >= 20` in the variable
/// `t = 1 / kappa`, where `1 - A = D(t) / S(t)` with `S(t) = sum c_m(0) t^m`
/// and `D(t) = sum (c_m(0) - c_m(1)) t^m`: Halley's method on the
/// polynomial `D - beta S`, which is about `t / 2 - beta`, so it needs no
/// Bessel evaluation and has no cancellation even where `A` is within
/// `1e-5` of 1. Returns `kappa` and `ln I0(kappa)`.
fn solve_kappa_asymptotic(beta: f64, start: Option<f64>) -> (f64, f64) {
    let (c, d) = asymptotic_coefficients();
    let mut t = match start {
        Some(k) if (ASYMPTOTIC_FROM..=VonMises::MAX_KAPPA).contains(&k) => 1.0 / k,
        _ => 2.0 * beta,
    }
    .clamp(1.0 / VonMises::MAX_KAPPA, 1.0 / ASYMPTOTIC_FROM);
    for _ in 0..50 {
        let (sv, dv) = series_with_derivatives(c, d, t, ASYMPTOTIC_TERMS - 1);
        let step = halley_step(
            dv[0] - beta * sv[0],
            dv[1] - beta * sv[1],
            dv[2] - beta * sv[2],
        );
        let next = (t - step).clamp(0.5 / VonMises::MAX_KAPPA, 1.0 / ASYMPTOTIC_FROM);
        // A Halley step of relative size e leaves an error of order e^3.
        if (next - t).abs() <= 1e-6 * t {
            return asymptotic_result(next, next - t, sv);
        }
        t = next;
    }
    let kappa = 1.0 / t;
    (kappa, ln_i0(kappa))
}

/// The polynomials with coefficients `s` and `d` (up to `degree`) and their
/// first two derivatives at `x`, summed forwards until the terms of `s` fall
/// below `1e-18` (from the third on).
fn series_with_derivatives(s: &[f64], d: &[f64], x: f64, degree: usize) -> ([f64; 3], [f64; 3]) {
    let (mut sv, mut dv) = ([s[0], 0.0, 0.0], [d[0], 0.0, 0.0]);
    let (mut below2, mut below) = (0.0, 1.0); // x^(m-2), x^(m-1)
    for m in 1..=degree {
        let p = below * x;
        let mf = m as f64;
        let mm = mf * (mf - 1.0);
        for (v, c) in [(&mut sv, s[m]), (&mut dv, d[m])] {
            v[0] += c * p;
            v[1] += mf * c * below;
            v[2] += mm * c * below2;
        }
        if m >= 3 && (s[m] * p).abs() < 1e-18 {
            break;
        }
        below2 = below;
        below = p;
    }
    (sv, dv)
}

/// `kappa = 1 / t` and `ln I0(kappa) = kappa + ln S(t) - ln(2 pi kappa) / 2`,
/// with `S` and its derivatives `sv` known at `t - e` (`e` small).
fn asymptotic_result(t: f64, e: f64, sv: [f64; 3]) -> (f64, f64) {
    let [s0, s1, s2] = sv;
    let ln_s = s0.ln() + e * (s1 / s0 + 0.5 * e * (s2 / s0 - (s1 / s0).powi(2)));
    let kappa = 1.0 / t;
    (
        kappa,
        kappa + ln_s - 0.5 * (std::f64::consts::TAU * kappa).ln(),
    )
}

/// Solves `A(kappa) = rbar` for `kappa` in `[0, MAX_KAPPA]`. From
/// [`ASYMPTOTIC_FROM`] on with [`solve_kappa_asymptotic`]; below by Halley's
/// method in a bisection bracket, from `start` when it is given (a previous
/// fit's concentration) and otherwise from Fisher's approximation. Returns
/// `kappa` and `ln I0(kappa)`, which the density needs: it comes from the
/// last Bessel evaluation, extended to the returned `kappa` by its Taylor
/// series (`d ln I0 / dk = A`), so a fit costs no evaluation beyond the
/// iteration's. The iteration stops once a Halley step is below `1e-6`
/// relative, which leaves an error of order `1e-18`.
pub(crate) fn solve_kappa(rbar: f64, start: Option<f64>) -> (f64, f64) {
    let rbar = rbar.clamp(0.0, 1.0);
    if rbar <= 0.0 {
        return (0.0, 0.0);
    }
    let max = VonMises::MAX_KAPPA;
    static AT_MAX: std::sync::OnceLock<(f64, f64)> = std::sync::OnceLock::new();
    let &(ratio_at_max, ln_i0_at_max) = AT_MAX.get_or_init(|| {
        (
            bessel_ratio(VonMises::MAX_KAPPA),
            ln_i0(VonMises::MAX_KAPPA),
        )
    });
    if rbar >= ratio_at_max {
        return (max, ln_i0_at_max);
    }
    static RATIO_AT_ASYMPTOTIC: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
    if rbar >= *RATIO_AT_ASYMPTOTIC.get_or_init(|| bessel_ratio(ASYMPTOTIC_FROM)) {
        return solve_kappa_asymptotic(1.0 - rbar, start);
    }
    let (mut lo, mut hi) = (0.0_f64, max);
    let mut k = match start {
        Some(s) if s > 0.0 && s < max => s,
        // Fisher (1993), Statistical Analysis of Circular Data, eq. 4.40.
        _ if rbar < 0.53 => 2.0 * rbar + rbar.powi(3) + 5.0 * rbar.powi(5) / 6.0,
        _ if rbar < 0.85 => -0.4 + 1.39 * rbar + 0.43 / (1.0 - rbar),
        _ => 1.0 / (rbar.powi(3) - 4.0 * rbar * rbar + 3.0 * rbar),
    }
    .clamp(lo, hi);
    let mut last = (k, f64::NAN);
    for _ in 0..200 {
        let (i0e, i1e) = i0e_i1e(k);
        let a = i1e / i0e;
        let ln_i0_k = i0e.ln() + k;
        let f = a - rbar;
        // A' = 1 - A/k - A^2 and A'' = A/k^2 - A'/k - 2 A A', from the same
        // evaluation of A (series forms near 0).
        let (d1, d2) = if k < 1e-6 {
            (0.5 - 3.0 * k * k / 16.0, -3.0 * k / 8.0)
        } else {
            let d1 = 1.0 - a / k - a * a;
            (d1, a / (k * k) - d1 / k - 2.0 * a * d1)
        };
        last = (k, ln_i0_k);
        if f == 0.0 {
            return (k, ln_i0_k);
        }
        if f > 0.0 {
            hi = k;
        } else {
            lo = k;
        }
        let (step, halley) = halley(f, d1, d2);
        let mut next = k - step;
        let inside = next > lo && next < hi && next.is_finite();
        if !inside {
            next = 0.5 * (lo + hi);
        }
        let tol = if halley && inside { 1e-6 } else { 1e-15 };
        if (next - k).abs() <= tol * k.max(1e-300) || hi - lo <= 1e-15 * hi {
            let d = next - k;
            return (next, ln_i0_k + d * (a + 0.5 * d * d1));
        }
        k = next;
    }
    last
}

/// Terms of the Taylor series of `A` kept by a [`KappaAnchor`].
const SERIES: usize = 12;
/// Largest relative distance from the anchor the series is used at.
const SERIES_REACH: f64 = 0.05;
/// No Riccati anchor above this concentration: the asymptotic form takes over.
const ANCHOR_MAX: f64 = ASYMPTOTIC_FROM;

/// The Taylor series of `A(k) = I1(k) / I0(k)` around a concentration `k`,
/// with `ln I0(k)`: from one Bessel evaluation, the coefficients follow
/// from the Riccati equation `A' = 1 - A / k - A^2`. `A` is analytic away
/// from the zeros of `I0`, on the imaginary axis, so around `k` the series
/// converges within `sqrt(k^2 + 2.4^2) > k`; used within `0.05 k` (and with
/// `k >= 1e-3`, where the recurrence loses at most `(d / k)^n` of its
/// accuracy), its 13 terms leave a relative error below `0.05^13 = 1e-17`.
/// For large `k` the recurrence cancels: `A' = 1 - A/k - A^2` is about
/// `1 / (2 k^2)`, and each further coefficient loses another factor `k`, so
/// that term `n` carries an error of about `d^n` ulp. Anchors are therefore
/// only made up to [`ANCHOR_MAX`], where the reach `0.05 k` keeps `d <= 1`;
/// larger concentrations are solved afresh from the warm start.
#[derive(Debug, Clone, Copy)]
struct KappaAnchor {
    k: f64,
    ln_i0: f64,
    a: [f64; SERIES + 1],
}

impl KappaAnchor {
    fn at(k: f64) -> Option<KappaAnchor> {
        if !(1e-3..=ANCHOR_MAX).contains(&k) {
            return None;
        }
        let (i0e, i1e) = i0e_i1e(k);
        let mut a = [0.0; SERIES + 1];
        a[0] = i1e / i0e;
        // q_n: the coefficients of 1 / (k + d).
        let mut q = [0.0; SERIES + 1];
        q[0] = 1.0 / k;
        for n in 1..=SERIES {
            q[n] = -q[n - 1] / k;
        }
        for n in 0..SERIES {
            let mut rhs = if n == 0 { 1.0 } else { 0.0 };
            for i in 0..=n {
                rhs -= a[i] * (q[n - i] + a[n - i]);
            }
            a[n + 1] = rhs / (n as f64 + 1.0);
        }
        Some(KappaAnchor {
            k,
            ln_i0: i0e.ln() + k,
            a,
        })
    }

    /// `kappa` with `A(kappa) = rbar` and `ln I0(kappa)`, or `None` when the
    /// root lies outside the series' reach.
    fn solve(&self, rbar: f64) -> Option<(f64, f64)> {
        let reach = SERIES_REACH * self.k;
        // Halley's method; at d = 0 the series is its first three terms.
        let (mut d, mut p, mut dp, mut d2p) = (0.0_f64, self.a[0], self.a[1], 2.0 * self.a[2]);
        for _ in 0..30 {
            let step = halley_step(p - rbar, dp, d2p);
            d -= step;
            // Iterates may leave the reach for a while, the root may not.
            if !(d.abs() <= 2.0 * reach && dp > 0.0) {
                return None;
            }
            let terms = self.terms_at(d);
            // A Halley step of relative size e leaves an error of order e^3.
            if step.abs() <= 1e-6 * self.k {
                if d.abs() > reach {
                    return None;
                }
                // ln I0(k + d) = ln I0(k) + integral of A.
                let mut int = 0.0;
                for n in (0..=terms).rev() {
                    int = int * d + self.a[n] / (n as f64 + 1.0);
                }
                return Some((self.k + d, self.ln_i0 + int * d));
            }
            // The series, its derivative and half its second derivative.
            let (mut v, mut v1, mut v2) = (0.0, 0.0, 0.0);
            for n in (0..=terms).rev() {
                v2 = v2 * d + v1;
                v1 = v1 * d + v;
                v = v * d + self.a[n];
            }
            (p, dp, d2p) = (v, v1, 2.0 * v2);
        }
        None
    }

    /// The last term needed at `d`: the smallest `m` with
    /// `(1.5 |d| / k)^(m + 1) <= 1e-17` (the series' terms fall at least
    /// like `(|d| / k)^n`), at most [`SERIES`].
    fn terms_at(&self, d: f64) -> usize {
        let ratio = 1.5 * d.abs() / self.k;
        let mut pow = ratio * ratio;
        let mut m = 1;
        while m < SERIES && pow > 1e-17 {
            pow *= ratio;
            m += 1;
        }
        m
    }
}

/// The asymptotic series of [`solve_kappa_asymptotic`] re-expanded around
/// `t_a = 1 / kappa_a`: `S(t_a + u)` and `D(t_a + u)` as polynomials in `u`
/// (an exact Taylor shift of polynomials whose coefficients are all
/// positive, so without cancellation). Near `t_a` their terms fall quickly:
/// within twice the reach (`|u| <= 0.1 t_a`) the terms past `u^9` are below
/// `1e-18` for every `kappa >= 20`, so [`SHIFTED_TERMS`] are kept and a refit
/// sums a few of them instead of up to 31.
#[derive(Debug, Clone, Copy)]
struct TAnchor {
    t: f64,
    /// Degree kept.
    degree: usize,
    s: [f64; SHIFTED_TERMS],
    d: [f64; SHIFTED_TERMS],
}

/// Coefficients a [`TAnchor`] keeps.
const SHIFTED_TERMS: usize = 12;

impl TAnchor {
    fn at(kappa: f64) -> Option<TAnchor> {
        if !(ASYMPTOTIC_FROM..VonMises::MAX_KAPPA).contains(&kappa) {
            return None;
        }
        let t = 1.0 / kappa;
        let (c, d) = asymptotic_coefficients();
        // The original terms needed anywhere within the reach.
        let t_hi = (t * (1.0 + 2.0 * SERIES_REACH)).min(1.0 / ASYMPTOTIC_FROM);
        let mut degree = ASYMPTOTIC_TERMS - 1;
        let mut p = 1.0;
        for (m, cm) in c.iter().enumerate().skip(1) {
            p *= t_hi;
            if cm * p < 1e-18 {
                degree = m;
                break;
            }
        }
        let (mut s, mut dd) = (*c, *d);
        for i in 0..degree {
            for j in (i..degree).rev() {
                s[j] += t * s[j + 1];
                dd[j] += t * dd[j + 1];
            }
        }
        Some(TAnchor {
            t,
            degree: degree.min(SHIFTED_TERMS - 1),
            s: std::array::from_fn(|i| s[i]),
            d: std::array::from_fn(|i| dd[i]),
        })
    }

    /// `kappa` with `A(kappa) = 1 - beta` and `ln I0(kappa)`, or `None`
    /// outside the reach (or below [`ASYMPTOTIC_FROM`]).
    fn solve(&self, beta: f64) -> Option<(f64, f64)> {
        let reach = SERIES_REACH * self.t;
        // Halley's method on f = D - beta S from u = 0.
        let mut u = 0.0_f64;
        for _ in 0..30 {
            let (sv, dv) = series_with_derivatives(&self.s, &self.d, u, self.degree);
            let f1 = dv[1] - beta * sv[1];
            let step = halley_step(dv[0] - beta * sv[0], f1, dv[2] - beta * sv[2]);
            u -= step;
            let t = self.t + u;
            if !(u.abs() <= 2.0 * reach && f1 > 0.0) {
                return None;
            }
            if step.abs() <= 1e-6 * t {
                if u.abs() > reach
                    || !(1.0 / VonMises::MAX_KAPPA..=1.0 / ASYMPTOTIC_FROM).contains(&t)
                {
                    return None;
                }
                return Some(asymptotic_result(t, -step, sv));
            }
        }
        None
    }
}

/// What a [`VonMisesStats`] keeps of its last solve.
#[derive(Debug, Clone, Copy)]
enum Anchor {
    /// Below [`ASYMPTOTIC_FROM`].
    Small(KappaAnchor),
    /// From [`ASYMPTOTIC_FROM`] on.
    Large(TAnchor),
}

impl Anchor {
    fn at(kappa: f64) -> Option<Anchor> {
        KappaAnchor::at(kappa)
            .map(Anchor::Small)
            .or_else(|| TAnchor::at(kappa).map(Anchor::Large))
    }

    fn solve(&self, rbar: f64) -> Option<(f64, f64)> {
        match self {
            Anchor::Small(a) => a.solve(rbar),
            Anchor::Large(a) => a.solve(1.0 - rbar),
        }
    }
}

/// Sufficient statistics of the von Mises: the count and the sums of cosines
/// and sines. Adding and removing an observation is O(1), and so is refitting.
/// [`SufficientStats::fit_from`] keeps the Taylor series of the Bessel ratio
/// at its last solution, so that most refits evaluate no Bessel function.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct VonMisesStats {
    n: usize,
    sum_cos: f64,
    sum_sin: f64,
    #[serde(skip)]
    anchor: Option<Anchor>,
}

/// A circular mean with its cosine and sine, and the mean resultant length.
#[derive(Debug, Clone, Copy)]
struct Direction {
    mu: f64,
    cos: f64,
    sin: f64,
    rbar: f64,
}

impl PartialEq for VonMisesStats {
    /// The same sums (the anchor is a cache).
    fn eq(&self, other: &Self) -> bool {
        (self.n, self.sum_cos, self.sum_sin) == (other.n, other.sum_cos, other.sum_sin)
    }
}

impl VonMisesStats {
    /// No observations.
    pub fn new() -> Self {
        Self::default()
    }

    fn push(&mut self, x: &UnitAngle) {
        self.n += 1;
        self.sum_cos += x.cos();
        self.sum_sin += x.sin();
    }

    /// Adds a prepared angle ([`SufficientStats::add`] without the sine and
    /// cosine).
    pub fn add_unit(&mut self, x: &UnitAngle) -> Result<(), DistError> {
        if !x.value().is_finite() {
            return Err(DistError::NonFinite {
                index: self.n,
                value: x.value(),
            });
        }
        self.push(x);
        Ok(())
    }

    /// Removes a prepared angle that was added.
    pub fn remove_unit(&mut self, x: &UnitAngle) -> Result<(), DistError> {
        if !x.value().is_finite() {
            return Err(DistError::NonFinite {
                index: self.n,
                value: x.value(),
            });
        }
        if self.n == 0 {
            return Err(DistError::NotPresent);
        }
        self.n -= 1;
        if self.n == 0 {
            *self = Self::default();
        } else {
            self.sum_cos -= x.cos();
            self.sum_sin -= x.sin();
        }
        Ok(())
    }

    /// The circular mean with its cosine and sine, and the mean resultant
    /// length, from one `hypot` of the sums.
    fn direction(&self) -> Direction {
        let h = self.sum_cos.hypot(self.sum_sin);
        let (cos, sin) = if h > 0.0 {
            (self.sum_cos / h, self.sum_sin / h)
        } else {
            (1.0, 0.0)
        };
        Direction {
            mu: self.circular_mean(),
            cos,
            sin,
            rbar: if self.n == 0 {
                0.0
            } else {
                (h / self.n as f64).min(1.0)
            },
        }
    }

    /// The mean resultant length of the observations held (0 when empty).
    pub fn mean_resultant_length(&self) -> f64 {
        self.direction().rbar
    }

    /// The circular mean of the observations held (0 when empty or balanced).
    pub fn circular_mean(&self) -> f64 {
        wrap_angle(self.sum_sin.atan2(self.sum_cos))
    }
}

impl SufficientStats<f64> for VonMisesStats {
    type Model = VonMises;

    fn add(&mut self, x: &f64) -> Result<(), DistError> {
        self.add_unit(&UnitAngle::new(*x))
    }

    fn remove(&mut self, x: &f64) -> Result<(), DistError> {
        self.remove_unit(&UnitAngle::new(*x))
    }

    fn count(&self) -> usize {
        self.n
    }

    fn fit(&self) -> Result<VonMises, DistError> {
        if self.n == 0 {
            return Err(DistError::Empty);
        }
        let dir = self.direction();
        let (kappa, ln_i0_kappa) = solve_kappa(dir.rbar, None);
        VonMises::solved(dir, kappa, ln_i0_kappa)
    }

    fn fit_from(&mut self, start: &VonMises) -> Result<VonMises, DistError> {
        if self.n == 0 {
            return Err(DistError::Empty);
        }
        let dir = self.direction();
        if let Some((kappa, ln_i0_kappa)) = self.anchor.as_ref().and_then(|a| a.solve(dir.rbar)) {
            return VonMises::solved(dir, kappa, ln_i0_kappa);
        }
        let (kappa, ln_i0_kappa) = solve_kappa(dir.rbar, Some(start.kappa));
        self.anchor = Anchor::at(kappa);
        VonMises::solved(dir, kappa, ln_i0_kappa)
    }
}

/// A product of `N` independent von Mises, one per angle (psi_o over the
/// joint angles `(s0, s1, e0, e1)` of an arm is `VonMisesProduct<4>`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Vec<VonMises>", into = "Vec<VonMises>")]
pub struct VonMisesProduct<const N: usize> {
    factors: [VonMises; N],
}

impl<const N: usize> TryFrom<Vec<VonMises>> for VonMisesProduct<N> {
    type Error = DistError;
    fn try_from(v: Vec<VonMises>) -> Result<Self, DistError> {
        let got = v.len();
        let factors: [VonMises; N] = v
            .try_into()
            .map_err(|_| DistError::DimensionMismatch { expected: N, got })?;
        Ok(Self { factors })
    }
}

impl<const N: usize> From<VonMisesProduct<N>> for Vec<VonMises> {
    fn from(p: VonMisesProduct<N>) -> Self {
        p.factors.to_vec()
    }
}

impl<const N: usize> VonMisesProduct<N> {
    /// The product of the given factors.
    pub fn new(factors: [VonMises; N]) -> Self {
        Self { factors }
    }

    /// The factors, one per angle.
    pub fn factors(&self) -> &[VonMises; N] {
        &self.factors
    }

    /// Sum of the factors' log densities.
    pub fn ln_pdf(&self, x: &[f64; N]) -> f64 {
        self.factors
            .iter()
            .zip(x)
            .map(|(d, &xi)| d.ln_pdf(xi))
            .sum()
    }

    /// [`VonMisesProduct::ln_pdf`] of prepared angles.
    pub fn ln_pdf_units(&self, x: &[UnitAngle; N]) -> f64 {
        self.factors
            .iter()
            .zip(x)
            .map(|(d, xi)| d.ln_pdf_unit(xi))
            .sum()
    }

    /// Fits each factor by maximum likelihood on its own column.
    pub fn fit(data: &[[f64; N]]) -> Result<Self, DistError> {
        let mut stats = VonMisesProductStats::<N>::new();
        for x in data {
            stats.add(x)?;
        }
        stats.fit()
    }

    /// Differential entropy, nats: the factors' summed.
    pub fn entropy(&self) -> f64 {
        self.factors.iter().map(VonMises::entropy).sum()
    }

    /// One draw of every factor.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> [f64; N] {
        self.factors.map(|d| d.sample(rng))
    }
}

impl<const N: usize> LogDensity<[f64; N]> for VonMisesProduct<N> {
    fn ln_pdf(&self, x: &[f64; N]) -> f64 {
        VonMisesProduct::ln_pdf(self, x)
    }
}

impl<const N: usize> rand::distr::Distribution<[f64; N]> for VonMisesProduct<N> {
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> [f64; N] {
        VonMisesProduct::sample(self, rng)
    }
}

/// Sufficient statistics of a [`VonMisesProduct`], one [`VonMisesStats`] per angle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Vec<VonMisesStats>", into = "Vec<VonMisesStats>")]
pub struct VonMisesProductStats<const N: usize> {
    parts: [VonMisesStats; N],
}

impl<const N: usize> Default for VonMisesProductStats<N> {
    fn default() -> Self {
        Self {
            parts: [VonMisesStats::default(); N],
        }
    }
}

impl<const N: usize> TryFrom<Vec<VonMisesStats>> for VonMisesProductStats<N> {
    type Error = DistError;
    fn try_from(v: Vec<VonMisesStats>) -> Result<Self, DistError> {
        let got = v.len();
        let parts: [VonMisesStats; N] = v
            .try_into()
            .map_err(|_| DistError::DimensionMismatch { expected: N, got })?;
        Ok(Self { parts })
    }
}

impl<const N: usize> From<VonMisesProductStats<N>> for Vec<VonMisesStats> {
    fn from(p: VonMisesProductStats<N>) -> Self {
        p.parts.to_vec()
    }
}

impl<const N: usize> VonMisesProductStats<N> {
    /// No observations.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds prepared angles; on error nothing changes.
    pub fn add_units(&mut self, x: &[UnitAngle; N]) -> Result<(), DistError> {
        if let Some(bad) = x.iter().find(|v| !v.value().is_finite()) {
            return Err(DistError::NonFinite {
                index: self.count(),
                value: bad.value(),
            });
        }
        for (p, v) in self.parts.iter_mut().zip(x) {
            p.push(v);
        }
        Ok(())
    }

    /// Removes prepared angles that were added; on error nothing changes.
    pub fn remove_units(&mut self, x: &[UnitAngle; N]) -> Result<(), DistError> {
        if let Some(bad) = x.iter().find(|v| !v.value().is_finite()) {
            return Err(DistError::NonFinite {
                index: self.count(),
                value: bad.value(),
            });
        }
        if self.count() == 0 {
            return Err(DistError::NotPresent);
        }
        for (p, v) in self.parts.iter_mut().zip(x) {
            p.remove_unit(v)?;
        }
        Ok(())
    }
}

impl<const N: usize> SufficientStats<[f64; N]> for VonMisesProductStats<N> {
    type Model = VonMisesProduct<N>;

    fn add(&mut self, x: &[f64; N]) -> Result<(), DistError> {
        self.add_units(&x.map(UnitAngle::new))
    }

    fn remove(&mut self, x: &[f64; N]) -> Result<(), DistError> {
        self.remove_units(&x.map(UnitAngle::new))
    }

    fn count(&self) -> usize {
        self.parts.first().map_or(0, |p| p.n)
    }

    fn fit(&self) -> Result<VonMisesProduct<N>, DistError> {
        let mut factors = [VonMises::uniform(); N];
        for (f, p) in factors.iter_mut().zip(&self.parts) {
            *f = p.fit()?;
        }
        Ok(VonMisesProduct { factors })
    }

    fn fit_from(&mut self, start: &VonMisesProduct<N>) -> Result<VonMisesProduct<N>, DistError> {
        let mut factors = [VonMises::uniform(); N];
        for ((f, p), s) in factors.iter_mut().zip(&mut self.parts).zip(&start.factors) {
            *f = p.fit_from(s)?;
        }
        Ok(VonMisesProduct { factors })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_anchor_series_solves_like_the_bessel_iteration() {
        for k in [1e-3, 0.01, 0.5, 3.0, 11.0, ANCHOR_MAX] {
            let anchor = KappaAnchor::at(k).unwrap();
            for f in [-0.049, -0.01, 0.0, 1e-7, 0.02, 0.049] {
                let target = k * (1.0 + f);
                let rbar = bessel_ratio(target);
                let Some((kappa, ln_i0_kappa)) = anchor.solve(rbar) else {
                    panic!("k {k}, f {f}: no solution")
                };
                let (cold, cold_ln_i0) = solve_kappa(rbar, None);
                // Both solve A = rbar, the cold one with the Bessel ratio
                // itself near the root, the series from the anchor's: they
                // differ by the ratio's own error (1e-15) over A' >= 1e-3.
                assert!(
                    (kappa - cold).abs() <= 1e-12 * cold,
                    "k {k}, f {f}: {kappa} vs {cold}"
                );
                assert!(
                    (ln_i0_kappa - cold_ln_i0).abs() <= 1e-12 * cold_ln_i0.max(1.0),
                    "k {k}, f {f}: ln I0 {ln_i0_kappa} vs {cold_ln_i0}"
                );
            }
            // Out of reach: no answer rather than a wrong one.
            assert!(anchor.solve(bessel_ratio(k * 1.2)).is_none());
        }
        assert!(KappaAnchor::at(ANCHOR_MAX * 1.01).is_none());
    }

    #[test]
    fn the_large_anchor_solves_like_the_asymptotic_iteration() {
        for k in [20.0, 21.0, 40.0, 200.0, 3e3, 9e4] {
            let anchor = TAnchor::at(k).unwrap();
            for f in [-0.045, -0.01, 0.0, 1e-7, 0.02, 0.045] {
                let target = k * (1.0 + f);
                let rbar = bessel_ratio(target);
                let got = anchor.solve(1.0 - rbar);
                if target < ASYMPTOTIC_FROM {
                    assert!(got.is_none());
                    continue;
                }
                let Some((kappa, ln_i0_kappa)) = got else {
                    panic!("k {k}, f {f}: no solution")
                };
                let (cold, cold_ln_i0) = solve_kappa(rbar, None);
                assert!(
                    (kappa - cold).abs() <= 1e-13 * cold,
                    "k {k}, f {f}: {kappa} vs {cold}"
                );
                assert!(
                    (ln_i0_kappa - cold_ln_i0).abs() <= 1e-14 * cold_ln_i0,
                    "k {k}, f {f}: ln I0 {ln_i0_kappa} vs {cold_ln_i0}"
                );
            }
            assert!(anchor.solve(1.0 - bessel_ratio(k * 0.8)).is_none());
        }
    }

    #[test]
    fn the_asymptotic_solve_inverts_the_bessel_ratio() {
        for k in [20.0, 20.5, 25.0, 60.0, 200.0, 1e3, 9e4] {
            let rbar = bessel_ratio(k);
            for start in [None, Some(k * 1.01), Some(5.0)] {
                let (kappa, ln_i0_kappa) = solve_kappa(rbar, start);
                // A' is about 1 / (2 k^2): the rounding of rbar alone moves
                // kappa by about k^2 ulp.
                assert!(
                    (kappa - k).abs() <= 1e-15 * k * k.max(30.0),
                    "{k} from {start:?}: {kappa}"
                );
                assert!((ln_i0_kappa - ln_i0(kappa)).abs() <= 1e-14 * kappa);
            }
        }
    }
}
