//! The error type of this crate.

use thiserror::Error;

/// Everything that can go wrong when building, fitting or updating a distribution.
///
/// Errors about data name the offending observation by its index in the slice
/// that was passed (or, for sufficient statistics, by the number of
/// observations held when it arrived), so that a caller can point at the file
/// and line it came from.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum DistError {
    /// A fit was asked for with no observations.
    #[error("no observations to fit")]
    Empty,
    /// An observation is NaN or infinite.
    #[error("observation {index} is not finite ({value})")]
    NonFinite {
        /// Index of the observation.
        index: usize,
        /// The value itself.
        value: f64,
    },
    /// An observation lies outside the support of the family.
    #[error("observation {index} = {value} lies outside the support ({support})")]
    OutOfSupport {
        /// Index of the observation.
        index: usize,
        /// The value itself.
        value: f64,
        /// The support, in words.
        support: &'static str,
    },
    /// A parameter passed to a constructor is not allowed.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Name of the parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// Why it is refused.
        reason: &'static str,
    },
    /// A category index is not below the number of categories.
    #[error("category {index} is out of range for {len} categories")]
    CategoryOutOfRange {
        /// The index given.
        index: usize,
        /// The number of categories.
        len: usize,
    },
    /// A category table was asked for with no categories.
    #[error("a categorical distribution needs at least one category")]
    NoCategories,
    /// An observation was removed that the statistics do not hold.
    #[error("cannot remove an observation that was never added")]
    NotPresent,
    /// Lengths that must agree do not.
    #[error("dimension mismatch: expected {expected}, got {got}")]
    DimensionMismatch {
        /// The length required.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A covariance matrix is not symmetric positive definite.
    #[error("covariance matrix is not symmetric positive definite")]
    NotPositiveDefinite,
}

/// Checks that every value is finite, naming the first that is not.
pub(crate) fn check_finite(data: &[f64]) -> Result<(), DistError> {
    match data.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(DistError::NonFinite {
            index,
            value: data[index],
        }),
        None => Ok(()),
    }
}

/// Checks one parameter for finiteness and a lower bound.
pub(crate) fn check_param(name: &'static str, value: f64, positive: bool) -> Result<(), DistError> {
    if !value.is_finite() {
        return Err(DistError::InvalidParameter {
            name,
            value,
            reason: "must be finite",
        });
    }
    if positive && value <= 0.0 {
        return Err(DistError::InvalidParameter {
            name,
            value,
            reason: "must be positive",
        });
    }
    Ok(())
}
