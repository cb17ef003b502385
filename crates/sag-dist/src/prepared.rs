//! Observations prepared once and then scored or counted many times.
//!
//! A Gibbs step scores one interval under every candidate label, and online
//! inference scores one frame under every candidate parse graph: the
//! transcendental functions of the observation (an angle's cosine and
//! sine, a vector's length, logarithm and spherical angles) do not depend
//! on the model, so they are computed here once. The `*_unit`, `*_point`
//! and `*_log` methods of the families take these forms and agree with
//! their plain counterparts to rounding (tested). For a single evaluation
//! the plain methods are the faster ones; preparing pays from the second
//! model on.

use glam::DVec3;

use crate::spherical::to_spherical;
use crate::weibull::Weibull;

/// An angle (radians) with its cosine and sine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitAngle {
    value: f64,
    cos: f64,
    sin: f64,
}

impl UnitAngle {
    /// The angle `x` (any value; a non-finite one scores `-inf`).
    pub fn new(x: f64) -> Self {
        let (sin, cos) = x.sin_cos();
        UnitAngle { value: x, cos, sin }
    }

    /// The angle itself.
    pub fn value(&self) -> f64 {
        self.value
    }

    /// `cos x`.
    pub fn cos(&self) -> f64 {
        self.cos
    }

    /// `sin x`.
    pub fn sin(&self) -> f64 {
        self.sin
    }
}

/// A vector in the coordinates psi_3v scores (see [`to_spherical`]): its
/// length `r`, `ln max(r, Weibull::FLOOR)`, and the polar angle and azimuth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphericalPoint {
    vector: DVec3,
    r: f64,
    ln_r: f64,
    polar: UnitAngle,
    azimuth: UnitAngle,
}

impl SphericalPoint {
    /// The coordinates of `v` (a non-finite vector scores `-inf`).
    pub fn new(v: DVec3) -> Self {
        let (r, theta, phi) = to_spherical(v);
        SphericalPoint {
            vector: v,
            r,
            ln_r: r.max(Weibull::FLOOR).ln(),
            polar: UnitAngle::new(theta),
            azimuth: UnitAngle::new(phi),
        }
    }

    /// The vector.
    pub fn vector(&self) -> DVec3 {
        self.vector
    }

    /// Whether every component of the vector is finite.
    pub fn is_finite(&self) -> bool {
        self.vector.is_finite()
    }

    /// Its length.
    pub fn r(&self) -> f64 {
        self.r
    }

    /// `ln max(r, Weibull::FLOOR)`.
    pub fn ln_r(&self) -> f64 {
        self.ln_r
    }

    /// The polar angle from `+z`.
    pub fn polar(&self) -> UnitAngle {
        self.polar
    }

    /// The azimuth from `+x`.
    pub fn azimuth(&self) -> UnitAngle {
        self.azimuth
    }
}
