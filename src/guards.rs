//! Stability guards applied to the GP's raw prediction before it modulates the flow.
//!
//! 1. **Speed floor.** The effective speed factor `s = 1 + kappa` goes through the C^1, monotone floor
//!    `g(s) = s` for `s >= 2 f`, `g(s) = f + f exp((s - 2 f) / f)` below, so `g(s) >= f > 0` always (strictly above `f` in exact arithmetic) and the
//!    modulation `M = g(s) R` is invertible.
//! 2. **Attractor blend.** `theta_eff = beta(|x - x*|) theta_hat` with `beta` a smoothstep rising from 0
//!    at `blend_inner` to 1 at `blend_outer`: inside `blend_inner`, `M = I` exactly, so the reshaped
//!    system coincides with the original one around `x*` and inherits its local asymptotic stability.
//! 3. **Sample exclusion.** Samples closer than `blend_inner` to `x*` are not used for training.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Guard settings (world units). Validate with [`GuardParams::check`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GuardParams {
    /// Floor `f` on the speed factor `1 + kappa` (in (0, 0.5]).
    pub speed_floor: f64,
    /// Radius around the attractor where `M = I` and no samples are taken.
    pub blend_inner: f64,
    /// Radius beyond which the GP's modulation applies in full (`> blend_inner`).
    pub blend_outer: f64,
}

impl Default for GuardParams {
    fn default() -> Self {
        Self { speed_floor: 0.1, blend_inner: 0.05, blend_outer: 0.15 }
    }
}

impl GuardParams {
    /// Validates: `0 < speed_floor <= 0.5`, `0 <= blend_inner < blend_outer`, all finite.
    pub fn check(self) -> Result<Self> {
        if !(self.speed_floor > 0.0 && self.speed_floor <= 0.5) {
            return Err(Error::OutOfRange {
                what: "speed_floor",
                value: self.speed_floor,
                allowed: "0 < f <= 0.5",
            });
        }
        if !(self.blend_inner >= 0.0 && self.blend_inner.is_finite()) {
            return Err(Error::OutOfRange {
                what: "blend_inner",
                value: self.blend_inner,
                allowed: "finite >= 0",
            });
        }
        if !(self.blend_outer > self.blend_inner && self.blend_outer.is_finite()) {
            return Err(Error::OutOfRange {
                what: "blend_outer",
                value: self.blend_outer,
                allowed: "finite and > blend_inner",
            });
        }
        Ok(self)
    }

    /// The floored speed factor `g(s)`, see the module docs. O(1).
    pub fn floor_speed(&self, s: f64) -> f64 {
        let f = self.speed_floor;
        if s >= 2.0 * f { s } else { f + f * ((s - 2.0 * f) / f).exp() }
    }

    /// Blend weight `beta(r)` in [0, 1] for distance `r` to the attractor (smoothstep). O(1).
    pub fn blend(&self, r: f64) -> f64 {
        let t = ((r - self.blend_inner) / (self.blend_outer - self.blend_inner)).clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    }

    /// Applies both guards to a raw theta (kappa last) at distance `r` from the attractor, in place.
    pub fn apply(&self, theta: &mut [f64], r: f64) {
        let beta = self.blend(r);
        let Some((kappa, rotation)) = theta.split_last_mut() else { return };
        rotation.iter_mut().for_each(|v| *v *= beta);
        *kappa = self.floor_speed(1.0 + beta * *kappa) - 1.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_is_c1_monotone_and_positive() {
        let g = GuardParams::default();
        let f = g.speed_floor;
        assert_eq!(g.floor_speed(1.0), 1.0);
        assert!((g.floor_speed(2.0 * f) - 2.0 * f).abs() < 1e-15);
        let h = 1e-7;
        let slope = (g.floor_speed(2.0 * f) - g.floor_speed(2.0 * f - h)) / h;
        assert!((slope - 1.0).abs() < 1e-5);
        let mut prev = 0.0;
        for i in 0..400 {
            let s = -10.0 + i as f64 * 0.03;
            let v = g.floor_speed(s);
            assert!(v >= f && v >= prev);
            prev = v;
        }
    }

    #[test]
    fn blend_is_identity_inside_and_full_outside() {
        let g = GuardParams::default();
        let mut theta = [1.0, -2.0];
        g.apply(&mut theta, 0.01);
        assert_eq!(theta, [0.0, 0.0]);
        let mut theta = [1.0, 0.5];
        g.apply(&mut theta, 1.0);
        assert_eq!(theta, [1.0, 0.5]);
        let mut theta = [1.0, -5.0];
        g.apply(&mut theta, 1.0);
        assert!(theta[1] >= -1.0 + g.speed_floor);
        assert!(GuardParams { blend_outer: 0.01, ..g }.check().is_err());
        assert!(GuardParams { speed_floor: 0.0, ..g }.check().is_err());
    }
}
