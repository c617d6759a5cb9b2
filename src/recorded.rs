//! Recorded demonstrations: time-stamped positions with their velocities, as read from data sets
//! ([`crate::lasa`]) or user recordings ([`crate::demo_csv`]).

use crate::demonstration::TrainingPair;
use crate::error::{Error, Result, ensure_finite};

/// One demonstrated trajectory in `D` dimensions: samples `(t_i, x_i, xdot_i)`, `i = 0..n`.
///
/// Invariant kept by every constructor in this crate: `t`, `pos` and `vel` (and `acc` when present) have
/// the same length, all values are finite.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration<const D: usize> {
    /// Sample times.
    pub t: Vec<f64>,
    /// Positions `x_i`.
    pub pos: Vec<[f64; D]>,
    /// Velocities `xdot_i` (recorded, or estimated by [`central_differences`]).
    pub vel: Vec<[f64; D]>,
    /// Accelerations, when the source provides them.
    pub acc: Option<Vec<[f64; D]>>,
}

/// A planar demonstration (LASA handwriting, 2-D recordings).
pub type Demonstration2 = Demonstration<2>;

/// A spatial demonstration.
pub type Demonstration3 = Demonstration<3>;

impl<const D: usize> Demonstration<D> {
    /// Builds a demonstration from times and positions, estimating velocities with
    /// [`central_differences`]. Checks: equal lengths ([`Error::DimensionMismatch`]), at least 2 samples
    /// ([`Error::TooFewPoints`]), finite values ([`Error::NonFinite`]) and strictly increasing `t`
    /// ([`Error::OutOfRange`] naming the first non-positive step). Cost O(n D).
    ///
    /// ```
    /// use gpmds::recorded::Demonstration;
    /// let d = Demonstration::from_positions(vec![0.0, 0.5], vec![[0.0, 0.0], [1.0, 2.0]]).unwrap();
    /// assert_eq!(d.vel, vec![[2.0, 4.0], [2.0, 4.0]]);
    /// assert!(Demonstration::from_positions(vec![0.0, 0.0], vec![[0.0], [1.0]]).is_err());
    /// ```
    pub fn from_positions(t: Vec<f64>, pos: Vec<[f64; D]>) -> Result<Self> {
        if t.len() != pos.len() {
            return Err(Error::DimensionMismatch { what: "sample times", expected: pos.len(), got: t.len() });
        }
        if pos.len() < 2 {
            return Err(Error::TooFewPoints { what: "demonstration samples", needed: 2, got: pos.len() });
        }
        ensure_finite("sample times", &t)?;
        ensure_finite("positions", pos.as_flattened())?;
        if let Some(step) = t.windows(2).map(|w| w[1] - w[0]).find(|step| *step <= 0.0) {
            return Err(Error::OutOfRange {
                what: "time step",
                value: step,
                allowed: "> 0 (t strictly increasing)",
            });
        }
        let vel = central_differences(&t, &pos);
        Ok(Self { t, pos, vel, acc: None })
    }

    /// Every `step`-th sample as a training pair `(x_i, xdot_i)`, in order; `step = 0` counts as 1.
    /// O(n / step).
    pub fn training_pairs(&self, step: usize) -> Vec<TrainingPair> {
        self.pos
            .iter()
            .zip(&self.vel)
            .step_by(step.max(1))
            .map(|(x, v)| TrainingPair { x: x.to_vec(), xdot: v.to_vec() })
            .collect()
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether the demonstration has no samples.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
}

/// Velocity estimate from samples `(t_i, x_i)`:
///
/// - interior points: the central difference `v_i = (x_{i+1} - x_{i-1}) / (t_{i+1} - t_{i-1})`
///   (second-order accurate on a uniform grid; on a non-uniform grid it is the slope of the chord);
/// - end points: one-sided differences `v_0 = (x_1 - x_0)/(t_1 - t_0)` and
///   `v_{n-1} = (x_{n-1} - x_{n-2})/(t_{n-1} - t_{n-2})`.
///
/// Returns zeros for a single sample and an empty vector for none. Requires strictly increasing `t`
/// (otherwise the results are not finite) and `t.len() == pos.len()` (extra entries of the longer slice
/// are ignored). Cost O(n D).
///
/// ```
/// use gpmds::recorded::central_differences;
/// let v = central_differences(&[0.0, 1.0, 2.0], &[[0.0], [1.0], [5.0]]);
/// assert_eq!(v, vec![[1.0], [2.5], [4.0]]);
/// ```
pub fn central_differences<const D: usize>(t: &[f64], pos: &[[f64; D]]) -> Vec<[f64; D]> {
    let n = t.len().min(pos.len());
    if n < 2 {
        return vec![[0.0; D]; n];
    }
    let slope = |a: usize, b: usize| {
        let dt = t[b] - t[a];
        std::array::from_fn(|k| (pos[b][k] - pos[a][k]) / dt)
    };
    (0..n)
        .map(|i| match i {
            0 => slope(0, 1),
            i if i == n - 1 => slope(n - 2, n - 1),
            i => slope(i - 1, i + 1),
        })
        .collect()
}
