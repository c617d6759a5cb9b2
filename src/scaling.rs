//! A change of units for dynamical systems: train a model in normalised coordinates, use it in data
//! units.
//!
//! With `u = (x - c) / s` (`s > 0` data units per model unit, `c` the offset), a system `u' = f(u)`
//! becomes `x' = s f((x - c) / s)` in data units. Time is unchanged: if `u(t)` solves the model, then
//! `x(t) = c + s u(t)` solves the scaled system, so rollouts, velocities and trajectory metrics can be
//! computed directly in data units. The attractor maps to `c + s u*`.

use crate::dynamics::Dynamics;
use crate::error::{Error, Result, ensure_finite, ensure_len};

/// Largest state dimension handled without allocating per evaluation.
const STACK_DIM: usize = 8;

/// `x' = s f((x - c) / s)`: the system `inner` (in model units) seen in data units. See the module docs.
///
/// ```
/// use gpmds::dynamics::{Dynamics, LinearDynamics};
/// use gpmds::scaling::Scaled;
/// let unit = LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap();
/// let mm = Scaled::new(unit, 50.0, vec![10.0, 0.0]).unwrap();
/// assert_eq!(mm.attractor(), &[10.0, 0.0]);
/// assert_eq!(mm.velocity(&[60.0, 0.0]), vec![-50.0, 0.0]); // x' = -(x - c), as before
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Scaled<D> {
    inner: D,
    scale: f64,
    offset: Vec<f64>,
    attractor: Vec<f64>,
}

impl<D: Dynamics> Scaled<D> {
    /// Wraps `inner` with data units per model unit `scale` (finite, > 0) and offset `c` (length
    /// `inner.dim()`, finite). Errors: [`Error::OutOfRange`], [`Error::DimensionMismatch`],
    /// [`Error::NonFinite`]. O(D).
    pub fn new(inner: D, scale: f64, offset: Vec<f64>) -> Result<Self> {
        if !(scale > 0.0 && scale.is_finite()) {
            return Err(Error::OutOfRange { what: "unit scale", value: scale, allowed: "finite and > 0" });
        }
        ensure_len("unit offset", &offset, inner.dim())?;
        ensure_finite("unit offset", &offset)?;
        let attractor = offset.iter().zip(inner.attractor()).map(|(c, a)| c + scale * a).collect();
        Ok(Self { inner, scale, offset, attractor })
    }

    /// The wrapped system (model units).
    pub fn inner(&self) -> &D {
        &self.inner
    }

    /// Data units per model unit `s`.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The offset `c`.
    pub fn offset(&self) -> &[f64] {
        &self.offset
    }

    /// Data units to model units, `u = (x - c) / s`, in place. O(D).
    pub fn to_model(&self, x: &mut [f64]) {
        for (v, c) in x.iter_mut().zip(&self.offset) {
            *v = (*v - c) / self.scale;
        }
    }

    /// A data-unit velocity in model units, `u' = x' / s`, in place. O(D).
    pub fn velocity_to_model(&self, v: &mut [f64]) {
        v.iter_mut().for_each(|v| *v /= self.scale);
    }
}

impl<D: Dynamics> Dynamics for Scaled<D> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    fn attractor(&self) -> &[f64] {
        &self.attractor
    }

    /// `s f((x - c) / s)`: one evaluation of `inner` plus O(D).
    fn velocity_into(&self, x: &[f64], out: &mut [f64]) {
        let d = x.len();
        let mut stack = [0.0; STACK_DIM];
        let mut heap = Vec::new();
        let u: &mut [f64] = if d <= STACK_DIM {
            &mut stack[..d]
        } else {
            heap.resize(d, 0.0);
            &mut heap
        };
        u.copy_from_slice(x);
        self.to_model(u);
        self.inner.velocity_into(u, out);
        out.iter_mut().for_each(|v| *v *= self.scale);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::LinearDynamics;
    use crate::integrate::{RolloutParams, rollout};

    #[test]
    fn rollouts_commute_with_the_change_of_units() {
        let unit = LinearDynamics::planar(1.3, 0.4, [0.2, -0.1]).unwrap();
        let scaled = Scaled::new(unit.clone(), 40.0, vec![5.0, -3.0]).unwrap();
        let params = RolloutParams { attractor_radius: 0.0, horizon: 2.0, ..RolloutParams::default() };
        let params = params.check().unwrap();
        let a = rollout(&unit, &[1.0, 0.5], &params).unwrap();
        let b = rollout(&scaled, &[45.0, 17.0], &params).unwrap();
        assert_eq!(a.len(), b.len());
        for (p, q) in a.iter_points().zip(b.iter_points()) {
            assert!((5.0 + 40.0 * p[0] - q[0]).abs() < 1e-9 && (-3.0 + 40.0 * p[1] - q[1]).abs() < 1e-9);
        }
        assert_eq!(scaled.attractor(), &[13.0, -7.0]);
    }

    #[test]
    fn bad_units_are_rejected() {
        let unit = LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap();
        assert!(Scaled::new(unit.clone(), 0.0, vec![0.0, 0.0]).is_err());
        assert!(Scaled::new(unit.clone(), f64::NAN, vec![0.0, 0.0]).is_err());
        assert!(Scaled::new(unit.clone(), 1.0, vec![0.0]).is_err());
        assert!(Scaled::new(unit, 1.0, vec![f64::INFINITY, 0.0]).is_err());
    }
}
