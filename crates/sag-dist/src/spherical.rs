//! The three-dimensional motion potential psi_3v of Sec. V-A: a vector in
//! spherical coordinates `(r, theta, phi)`, a Weibull on `r` and a von Mises on
//! each angle.

use glam::DVec3;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::DistError;
use crate::prepared::SphericalPoint;
use crate::von_mises::{VonMises, VonMisesStats};
use crate::weibull::{Weibull, WeibullStats};
use crate::{LogDensity, SufficientStats};

/// Spherical coordinates of a vector: `r = |v|`, the polar angle
/// `theta = acos(z / r)` in `[0, pi]` from `+z` (up, in the world
/// convention), and the azimuth `phi = atan2(y, x)` in `(-pi, pi]` from `+x`.
/// The zero vector maps to `(0, 0, 0)`.
pub fn to_spherical(v: DVec3) -> (f64, f64, f64) {
    let r = v.length();
    if !(r > 0.0) {
        return (0.0, 0.0, 0.0);
    }
    let theta = (v.z / r).clamp(-1.0, 1.0).acos();
    let phi = v.y.atan2(v.x);
    (r, theta, phi)
}

/// The vector with spherical coordinates `(r, theta, phi)` (any angles).
pub fn from_spherical(r: f64, theta: f64, phi: f64) -> DVec3 {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    DVec3::new(r * st * cp, r * st * sp, r * ct)
}

/// psi_3v: `p(r) p(theta) p(phi)` with a Weibull on `r` and von Mises on the
/// polar angle and the azimuth.
///
/// As in the paper this is a potential on the coordinates `(r, theta, phi)`,
/// not a density on R^3 (there is no `r^2 sin theta` Jacobian, and the von
/// Mises on the polar angle lives on the whole circle although `theta` only
/// takes values in `[0, pi]`). [`Spherical3::ln_pdf`] evaluates it at the
/// coordinates of a vector; [`Spherical3::sample_coords`] draws the
/// coordinates from the three factors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Spherical3 {
    /// Distribution of the length.
    pub radial: Weibull,
    /// Distribution of the polar angle.
    pub polar: VonMises,
    /// Distribution of the azimuth.
    pub azimuth: VonMises,
}

impl Spherical3 {
    /// Log potential at the coordinates of `v` (`-inf` for non-finite `v`).
    pub fn ln_pdf(&self, v: DVec3) -> f64 {
        if !v.is_finite() {
            return f64::NEG_INFINITY;
        }
        let (r, t, p) = to_spherical(v);
        self.radial.ln_pdf(r) + self.polar.ln_pdf(t) + self.azimuth.ln_pdf(p)
    }

    /// Entropy of the potential, nats: `-E[ln_pdf]` under
    /// [`Spherical3::sample_coords`], the three factors' summed.
    pub fn entropy(&self) -> f64 {
        self.radial.entropy() + self.polar.entropy() + self.azimuth.entropy()
    }

    /// [`Spherical3::ln_pdf`] of a prepared point: one exponential.
    pub fn ln_pdf_point(&self, p: &SphericalPoint) -> f64 {
        if !p.is_finite() {
            return f64::NEG_INFINITY;
        }
        self.radial.ln_pdf_log(p.ln_r())
            + self.polar.ln_pdf_unit(&p.polar())
            + self.azimuth.ln_pdf_unit(&p.azimuth())
    }

    /// Draws `(r, theta, phi)` from the three factors.
    pub fn sample_coords<R: Rng + ?Sized>(&self, rng: &mut R) -> (f64, f64, f64) {
        (
            self.radial.sample(rng),
            self.polar.sample(rng),
            self.azimuth.sample(rng),
        )
    }

    /// Draws coordinates and returns the vector they name. Its length follows
    /// the radial factor exactly; a polar draw outside `[0, pi]` is folded
    /// back by the map to Cartesian coordinates.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> DVec3 {
        let (r, t, p) = self.sample_coords(rng);
        from_spherical(r, t, p)
    }

    /// The mean of the radial factor: the "mean hand movement" or "mean hand
    /// distance" that attribute bundling (Sec. VI-C) compares with its thresholds.
    pub fn mean_length(&self) -> f64 {
        self.radial.mean()
    }

    /// Maximum-likelihood fit of the three factors on the coordinates of the data.
    pub fn fit(data: &[DVec3]) -> Result<Self, DistError> {
        let mut stats = Spherical3Stats::new();
        for v in data {
            stats.add(v)?;
        }
        stats.fit()
    }
}

impl LogDensity<DVec3> for Spherical3 {
    fn ln_pdf(&self, x: &DVec3) -> f64 {
        Spherical3::ln_pdf(self, *x)
    }
}

impl rand::distr::Distribution<DVec3> for Spherical3 {
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> DVec3 {
        Spherical3::sample(self, rng)
    }
}

/// Statistics of [`Spherical3`]: the Weibull's stored lengths and the two
/// angles' von Mises statistics.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Spherical3Stats {
    radial: WeibullStats,
    polar: VonMisesStats,
    azimuth: VonMisesStats,
}

impl Spherical3Stats {
    /// No observations.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a prepared point; on error nothing changes.
    pub fn add_point(&mut self, p: &SphericalPoint) -> Result<(), DistError> {
        let v = p.vector();
        if let Some(&value) = v.to_array().iter().find(|x| !x.is_finite()) {
            return Err(DistError::NonFinite {
                index: self.count(),
                value,
            });
        }
        self.radial.add_with_log(p.r(), p.ln_r())?;
        self.polar.add_unit(&p.polar())?;
        self.azimuth.add_unit(&p.azimuth())?;
        Ok(())
    }

    /// Removes a prepared point that was added; on error nothing changes.
    pub fn remove_point(&mut self, p: &SphericalPoint) -> Result<(), DistError> {
        // Remove the length first: it fails, touching nothing, if the point
        // was never added.
        self.radial.remove(&p.r())?;
        self.polar.remove_unit(&p.polar())?;
        self.azimuth.remove_unit(&p.azimuth())?;
        Ok(())
    }
}

impl SufficientStats<DVec3> for Spherical3Stats {
    type Model = Spherical3;

    fn add(&mut self, v: &DVec3) -> Result<(), DistError> {
        self.add_point(&SphericalPoint::new(*v))
    }

    fn remove(&mut self, v: &DVec3) -> Result<(), DistError> {
        self.remove_point(&SphericalPoint::new(*v))
    }

    fn count(&self) -> usize {
        self.radial.count()
    }

    fn fit(&self) -> Result<Spherical3, DistError> {
        Ok(Spherical3 {
            radial: self.radial.fit()?,
            polar: self.polar.fit()?,
            azimuth: self.azimuth.fit()?,
        })
    }

    fn fit_from(&mut self, start: &Spherical3) -> Result<Spherical3, DistError> {
        Ok(Spherical3 {
            radial: self.radial.fit_from(&start.radial)?,
            polar: self.polar.fit_from(&start.polar)?,
            azimuth: self.azimuth.fit_from(&start.azimuth)?,
        })
    }
}
