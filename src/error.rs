//! The crate's one error type. Every message carries the offending values.

use thiserror::Error;

/// Everything that can go wrong in the core. Operations that return an `Error` leave the value they were
/// called on unchanged.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// A slice had the wrong length for the object's dimension.
    #[error("{what}: expected length {expected}, got {got}")]
    DimensionMismatch {
        /// What was being checked.
        what: &'static str,
        /// Required length.
        expected: usize,
        /// Length received.
        got: usize,
    },
    /// A number was NaN or infinite.
    #[error("{what} is not finite ({value})")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// The value received.
        value: f64,
    },
    /// A parameter was outside its valid range.
    #[error("{what} = {value} is out of range: {allowed}")]
    OutOfRange {
        /// Which parameter.
        what: &'static str,
        /// The value received.
        value: f64,
        /// Human-readable description of the valid range.
        allowed: &'static str,
    },
    /// A linear system matrix has an eigenvalue with non-negative real part.
    #[error("system matrix is not stable: eigenvalue {re} + {im}i has real part >= 0")]
    UnstableSystem {
        /// Real part of the offending eigenvalue.
        re: f64,
        /// Imaginary part of the offending eigenvalue.
        im: f64,
    },
    /// An index was past the end of a collection.
    #[error("index {index} is out of bounds for length {len}")]
    IndexOutOfBounds {
        /// Index requested.
        index: usize,
        /// Collection length.
        len: usize,
    },
    /// A factorisation lost positive definiteness (the pivot is the value found).
    #[error("matrix is not numerically positive definite (pivot {pivot:e} at row {row})")]
    NotPositiveDefinite {
        /// Row at which the factorisation failed.
        row: usize,
        /// The non-positive or tiny pivot.
        pivot: f64,
    },
    /// An input collection was empty or too short to be used.
    #[error("{what}: need at least {needed} items, got {got}")]
    TooFewPoints {
        /// What was being built.
        what: &'static str,
        /// Minimum count.
        needed: usize,
        /// Count received.
        got: usize,
    },
    /// Two vectors cannot be compared to define a rotation (one is (near) zero).
    #[error("cannot compare velocities: |f(x)| = {base_norm:e}, |xdot| = {demo_norm:e}")]
    CannotCompare {
        /// Norm of the original velocity.
        base_norm: f64,
        /// Norm of the demonstrated velocity.
        demo_norm: f64,
    },
    /// A serialised model could not be parsed or failed validation.
    #[error("invalid model file: {0}")]
    Format(String),
    /// A format version this build does not understand.
    #[error("unsupported format version {found} (this build reads version {supported})")]
    UnsupportedVersion {
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        supported: u32,
    },
    /// A demonstration sample had a NaN or infinite time or coordinate.
    #[error("sample {index}: {what} is not finite ({value})")]
    NonFiniteSample {
        /// Index of the sample in its stroke.
        index: usize,
        /// `"time"` or `"position"`.
        what: &'static str,
        /// The value received.
        value: f64,
    },
    /// Demonstration sample times went backwards.
    #[error("sample {index}: time {time} is before the previous sample's time {previous}")]
    TimeDecreasing {
        /// Index of the sample in its stroke.
        index: usize,
        /// Time of the previous sample.
        previous: f64,
        /// Time received.
        time: f64,
    },
    /// A mixture component lost (almost) all its weight or its covariance is not positive definite.
    #[error("mixture component {component} is degenerate (weight {weight:e})")]
    DegenerateCovariance {
        /// Index of the component.
        component: usize,
        /// Its total responsibility (sum over the data) when the problem was found.
        weight: f64,
    },
}

/// Shorthand for `Result<T, gpmds::Error>`.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Checks that every value is finite, naming the first offender.
pub(crate) fn ensure_finite(what: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(Error::NonFinite { what, value }),
        None => Ok(()),
    }
}

/// Checks that `value` is finite and > 0 ([`Error::OutOfRange`] naming `what` otherwise).
pub(crate) fn ensure_positive(what: &'static str, value: f64) -> Result<()> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(Error::OutOfRange { what, value, allowed: "finite and > 0" })
    }
}

/// Checks that `value` is finite and >= 0 ([`Error::OutOfRange`] naming `what` otherwise).
pub(crate) fn ensure_non_negative(what: &'static str, value: f64) -> Result<()> {
    if value >= 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(Error::OutOfRange { what, value, allowed: "finite and >= 0" })
    }
}

/// Checks a slice length.
pub(crate) fn ensure_len(what: &'static str, values: &[f64], expected: usize) -> Result<()> {
    if values.len() == expected {
        Ok(())
    } else {
        Err(Error::DimensionMismatch { what, expected, got: values.len() })
    }
}
