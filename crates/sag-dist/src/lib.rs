//! # sag-dist: the potentials of the social affordance grammar
//!
//! Probability distributions, maximum-likelihood fits and incremental
//! sufficient statistics for every term of the posterior of Shu et al.,
//! ICRA 2017 (Sec. V):
//!
//! | paper | here |
//! |---|---|
//! | orientation potential psi_o, one angle | [`VonMises`] |
//! | psi_o over several angles (`s0, s1, e0, e1`) | [`VonMisesProduct`] |
//! | three-dimensional motion potential psi_3v | [`Spherical3`] (a [`Weibull`] on the length, von Mises on both angles) |
//! | two-dimensional position potential psi_2v | [`Gaussian2`] |
//! | duration priors (eq. 8) | [`LogNormal`] |
//! | transition and concurrency priors (eq. 8) | [`Categorical`], [`CategoricalStats`], [`TransitionTable`] |
//!
//! Every family has `ln_pdf`, `sample(&mut R)` for any `R: rand::Rng + ?Sized`
//! (also through [`rand::distr::Distribution`]), and a maximum-likelihood
//! `fit`. Every family also has a [`SufficientStats`] type that adds and
//! removes one observation without rescanning (O(1) except the Weibull,
//! which keeps its observations), because the Gibbs sampler of `sag-learn`
//! refits the affected distributions after every label change. Its
//! [`SufficientStats::fit_from`] refits from a nearby fit, in O(1) for the
//! Weibull too (anchored series, see [`WeibullStats`]), and
//! [`UnitAngle`] / [`SphericalPoint`] hold an observation's transcendental
//! values so that scoring it under many models costs no trigonometry.
//!
//! Conventions: all in f64; angles in radians, wrapped to `(-pi, pi]`; log
//! densities are natural logarithms and never NaN for finite parameters
//! (non-finite or out-of-support points get `-inf`). Data errors are a
//! [`DistError`] naming the observation; degenerate data (a single sample,
//! all samples equal) gets the finite, documented fallback of each family
//! ([`VonMises::MAX_KAPPA`], [`Weibull::MAX_SHAPE`], [`LogNormal::MIN_SIGMA`],
//! [`Gaussian2::RIDGE`]).
//!
//! Depends on: `rand`, `rand_distr` (standard normal draws), `glam` (the
//! `DVec3` of psi_3v), `serde`, `thiserror`.
//! Must never depend on: any other `sag-*` crate, robot kinematics, solvers
//! or hardware. It is the bottom of the grammar stack.

pub mod angle;
pub mod bessel;
mod categorical;
mod error;
mod gaussian2;
mod lognormal;
mod prepared;
mod solve;
mod spherical;
mod von_mises;
mod weibull;
mod welford;

pub use angle::{angle_diff, wrap_angle};
pub use categorical::{Categorical, CategoricalParams, CategoricalStats, TransitionTable};
pub use error::DistError;
pub use gaussian2::{Gaussian2, Gaussian2Params, Gaussian2Stats};
pub use lognormal::{LogNormal, LogNormalParams, LogNormalStats};
pub use prepared::{SphericalPoint, UnitAngle};
pub use spherical::{Spherical3, Spherical3Stats, from_spherical, to_spherical};
pub use von_mises::{
    VonMises, VonMisesParams, VonMisesProduct, VonMisesProductStats, VonMisesStats,
};
pub use weibull::{Weibull, WeibullParams, WeibullStats};

/// A fitted model that scores values of type `T`.
pub trait LogDensity<T: ?Sized> {
    /// Natural log of the density (or probability, or potential) at `x`.
    fn ln_pdf(&self, x: &T) -> f64;
}

/// Statistics of a multiset of observations from which a model is refitted.
///
/// `add` followed by `remove` of the same value restores the statistics,
/// and so the fit, to within rounding (1e-12 relative in the tests).
pub trait SufficientStats<T: ?Sized> {
    /// What [`SufficientStats::fit`] returns.
    type Model;
    /// Adds one observation; on error nothing changes.
    fn add(&mut self, x: &T) -> Result<(), DistError>;
    /// Removes one observation that was added before; on error nothing changes.
    fn remove(&mut self, x: &T) -> Result<(), DistError>;
    /// Number of observations held.
    fn count(&self) -> usize;
    /// The maximum-likelihood model of the observations held.
    fn fit(&self) -> Result<Self::Model, DistError>;
    /// The same fit, with its iteration (where it has one) started at the
    /// parameters of `start`: typically the fit of these observations before
    /// one was added or removed, since the Gibbs sampler of `sag-learn` refits
    /// after every change. It may also renew a cache that makes the next
    /// `fit_from` cheaper (the Weibull's). It agrees with
    /// [`SufficientStats::fit`] to about 1e-13 relative (1e-10 in the tests).
    /// The default is `fit`.
    fn fit_from(&mut self, start: &Self::Model) -> Result<Self::Model, DistError> {
        let _ = start;
        self.fit()
    }
}
