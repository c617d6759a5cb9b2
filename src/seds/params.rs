//! SEDS training settings and the demonstration data they apply to.

use super::gmm::{CheckedGmmParams, GmmParams};
use crate::error::{Error, Result, ensure_finite, ensure_len};

/// How many mixture components to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ComponentCount {
    /// Exactly this many (>= 1).
    Fixed(usize),
    /// The EM fit with the lowest BIC among `min..=max` (`1 <= min <= max`).
    Bic {
        /// Smallest K tried.
        min: usize,
        /// Largest K tried.
        max: usize,
    },
}

/// SEDS settings as the user gives them; [`SedsParams::check`] validates them.
#[derive(Debug, Clone, PartialEq)]
pub struct SedsParams {
    /// Number of components, fixed or by BIC.
    pub components: ComponentCount,
    /// L-BFGS iteration cap (>= 1).
    pub max_iterations: u64,
    /// L-BFGS stops when the normalised loss changes by less than this between iterations or the
    /// gradient norm falls below it (finite, >= 0).
    pub tolerance: f64,
    /// `eps > 0` in `A'_k = -(L L^T + eps I) + S`: the guaranteed contraction rate in normalised units.
    pub stability_margin: f64,
    /// L-BFGS history length (>= 1).
    pub memory: usize,
    /// EM iteration cap for the initial GMM (>= 1).
    pub em_iterations: usize,
    /// EM covariance eigenvalue floor in normalised units (> 0).
    pub reg_covar: f64,
    /// Seed of the k-means++ initialisation.
    pub seed: u64,
}

impl Default for SedsParams {
    fn default() -> Self {
        Self {
            components: ComponentCount::Fixed(5),
            max_iterations: 300,
            tolerance: 1e-9,
            stability_margin: 1e-3,
            memory: 10,
            em_iterations: 100,
            reg_covar: 1e-4,
            seed: 0,
        }
    }
}

/// [`SedsParams`] that passed [`SedsParams::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedSedsParams {
    params: SedsParams,
    em: CheckedGmmParams,
}

impl CheckedSedsParams {
    /// The validated values.
    pub fn get(&self) -> &SedsParams {
        &self.params
    }

    /// The EM settings derived from them (K = the fixed count, or the range minimum).
    pub fn em(&self) -> &CheckedGmmParams {
        &self.em
    }
}

impl SedsParams {
    /// Validates every field (ranges in the field docs). Errors: [`Error::OutOfRange`]. O(1).
    pub fn check(&self) -> Result<CheckedSedsParams> {
        let first = match self.components {
            ComponentCount::Fixed(k) => k,
            ComponentCount::Bic { min, max } => {
                if min > max {
                    return Err(Error::OutOfRange {
                        what: "BIC component range minimum",
                        value: min as f64,
                        allowed: "<= maximum",
                    });
                }
                min
            }
        };
        if self.max_iterations == 0 {
            return Err(Error::OutOfRange { what: "SEDS max_iterations", value: 0.0, allowed: ">= 1" });
        }
        if self.memory == 0 {
            return Err(Error::OutOfRange { what: "L-BFGS memory", value: 0.0, allowed: ">= 1" });
        }
        if !(self.tolerance >= 0.0 && self.tolerance.is_finite()) {
            let value = self.tolerance;
            return Err(Error::OutOfRange { what: "SEDS tolerance", value, allowed: "finite and >= 0" });
        }
        if !(self.stability_margin > 0.0 && self.stability_margin.is_finite()) {
            let value = self.stability_margin;
            return Err(Error::OutOfRange {
                what: "SEDS stability margin",
                value,
                allowed: "finite and > 0",
            });
        }
        let em = GmmParams {
            components: first,
            max_iterations: self.em_iterations,
            tolerance: 1e-10,
            reg_covar: self.reg_covar,
            seed: self.seed,
        }
        .check()?;
        Ok(CheckedSedsParams { params: self.clone(), em })
    }
}

/// Demonstrated `(x_n, xdot_n)` pairs in `dim` dimensions, plus the target `x*` the model must reach.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingSet {
    dim: usize,
    positions: Vec<f64>,
    velocities: Vec<f64>,
    attractor: Vec<f64>,
}

impl TrainingSet {
    /// Flat `n * dim` positions and velocities (point n at `[n*dim..(n+1)*dim]`). Checks: `dim >= 1`,
    /// equal lengths that are multiples of `dim`, `n >= 2`, all finite, and some spread (not every
    /// position at `x*`, not every velocity zero). Errors: [`Error::TooFewPoints`],
    /// [`Error::DimensionMismatch`], [`Error::NonFinite`], [`Error::OutOfRange`]. O(n dim).
    pub fn new(dim: usize, positions: Vec<f64>, velocities: Vec<f64>, attractor: Vec<f64>) -> Result<Self> {
        if dim == 0 {
            return Err(Error::TooFewPoints { what: "SEDS dimension", needed: 1, got: 0 });
        }
        ensure_len("SEDS attractor", &attractor, dim)?;
        ensure_len("SEDS velocities", &velocities, positions.len())?;
        if !positions.len().is_multiple_of(dim) {
            let expected = positions.len().div_ceil(dim) * dim;
            return Err(Error::DimensionMismatch { what: "SEDS positions", expected, got: positions.len() });
        }
        let n = positions.len() / dim;
        if n < 2 {
            return Err(Error::TooFewPoints { what: "SEDS training pairs", needed: 2, got: n });
        }
        ensure_finite("SEDS positions", &positions)?;
        ensure_finite("SEDS velocities", &velocities)?;
        ensure_finite("SEDS attractor", &attractor)?;
        let set = Self { dim, positions, velocities, attractor };
        let (sx, sv) = set.scales();
        if !(sx > 0.0 && sx.is_finite()) {
            return Err(Error::OutOfRange {
                what: "RMS distance of positions to the attractor",
                value: sx,
                allowed: "finite and > 0",
            });
        }
        if !(sv > 0.0 && sv.is_finite()) {
            return Err(Error::OutOfRange {
                what: "RMS demonstrated speed",
                value: sv,
                allowed: "finite and > 0",
            });
        }
        Ok(set)
    }

    /// From fixed-size `(x, xdot)` pairs, e.g. `&[([f64; 2], [f64; 2])]` in 2-D. Same checks as
    /// [`TrainingSet::new`].
    pub fn from_pairs<const D: usize>(pairs: &[([f64; D], [f64; D])], attractor: [f64; D]) -> Result<Self> {
        let positions = pairs.iter().flat_map(|(x, _)| *x).collect();
        let velocities = pairs.iter().flat_map(|(_, v)| *v).collect();
        Self::new(D, positions, velocities, attractor.to_vec())
    }

    /// State dimension D.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of pairs n.
    pub fn len(&self) -> usize {
        self.positions.len() / self.dim
    }

    /// Always false (a set has at least 2 pairs).
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Flat positions.
    pub fn positions(&self) -> &[f64] {
        &self.positions
    }

    /// Flat velocities.
    pub fn velocities(&self) -> &[f64] {
        &self.velocities
    }

    /// The target `x*`.
    pub fn attractor(&self) -> &[f64] {
        &self.attractor
    }

    /// `(s_x, s_v)`: RMS of `|x_n - x*|` and of `|xdot_n|`, the normalisation SEDS trains in. O(n dim).
    pub fn scales(&self) -> (f64, f64) {
        let n = self.len() as f64;
        let sx: f64 = self
            .positions
            .chunks_exact(self.dim)
            .map(|x| x.iter().zip(&self.attractor).map(|(a, b)| (a - b) * (a - b)).sum::<f64>())
            .sum();
        let sv: f64 = self.velocities.iter().map(|v| v * v).sum();
        ((sx / n).sqrt(), (sv / n).sqrt())
    }

    /// Normalised positions `(x - x*) / s_x` and velocities `xdot / s_v`, flat. O(n dim).
    pub(crate) fn normalised(&self) -> (Vec<f64>, Vec<f64>) {
        let (sx, sv) = self.scales();
        let e = self
            .positions
            .chunks_exact(self.dim)
            .flat_map(|x| x.iter().zip(&self.attractor).map(move |(a, b)| (a - b) / sx))
            .collect();
        let v = self.velocities.iter().map(|v| v / sv).collect();
        (e, v)
    }
}
