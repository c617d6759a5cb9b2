//! Original dynamics: stable vector fields `xdot = f(x)` with a single attractor `x*`.
//!
//! Everything GP-MDS reshapes implements [`Dynamics`]; the serialisable choice of base system is
//! [`BaseDynamics`].

use glam::DVec2;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, ensure_finite, ensure_len};

/// A first-order dynamical system `xdot = f(x)` in `dim()` dimensions with one attractor.
pub trait Dynamics {
    /// State dimension D.
    fn dim(&self) -> usize;
    /// The attractor `x*` (length D), where `f(x*) = 0`.
    fn attractor(&self) -> &[f64];
    /// Writes `f(x)` into `out`. Both slices have length `dim()`; callers guarantee it.
    fn velocity_into(&self, x: &[f64], out: &mut [f64]);

    /// Allocating convenience around [`Dynamics::velocity_into`].
    fn velocity(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.dim()];
        self.velocity_into(x, &mut out);
        out
    }
}

/// `xdot = A (x - x*)` with every eigenvalue of `A` in the open left half-plane (globally
/// exponentially stable). Construct with [`LinearDynamics::new`], which checks that.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "LinearDynamicsRaw")]
pub struct LinearDynamics {
    /// Row-major D x D system matrix.
    a: Vec<f64>,
    attractor: Vec<f64>,
}

#[derive(Deserialize)]
struct LinearDynamicsRaw {
    a: Vec<f64>,
    attractor: Vec<f64>,
}

impl TryFrom<LinearDynamicsRaw> for LinearDynamics {
    type Error = Error;
    fn try_from(raw: LinearDynamicsRaw) -> Result<Self> {
        Self::new(raw.a, raw.attractor)
    }
}

impl LinearDynamics {
    /// Validates `a` (row-major, `D*D` entries with `D = attractor.len()`): finite, and all eigenvalues
    /// with real part `< 0`. Errors: [`Error::DimensionMismatch`], [`Error::NonFinite`],
    /// [`Error::UnstableSystem`]. Cost O(D^3).
    ///
    /// ```
    /// use gpmds::dynamics::{Dynamics, LinearDynamics};
    /// let sys = LinearDynamics::new(vec![-1.0, 0.0, 0.0, -2.0], vec![0.0, 0.0]).unwrap();
    /// assert_eq!(sys.velocity(&[1.0, 1.0]), vec![-1.0, -2.0]);
    /// assert!(LinearDynamics::new(vec![1.0, 0.0, 0.0, -1.0], vec![0.0, 0.0]).is_err());
    /// ```
    pub fn new(a: Vec<f64>, attractor: Vec<f64>) -> Result<Self> {
        let d = attractor.len();
        if d == 0 {
            return Err(Error::TooFewPoints { what: "attractor dimension", needed: 1, got: 0 });
        }
        ensure_len("system matrix A", &a, d * d)?;
        ensure_finite("system matrix A", &a)?;
        ensure_finite("attractor", &attractor)?;
        let m = DMatrix::from_row_slice(d, d, &a);
        let eig = m.complex_eigenvalues();
        if let Some(bad) = eig.iter().find(|e| e.re >= 0.0 || !e.re.is_finite()) {
            return Err(Error::UnstableSystem { re: bad.re, im: bad.im });
        }
        Ok(Self { a, attractor })
    }

    /// The 2-D system with eigenvalues `-rate ± i·rate·tan(swirl)`:
    /// `A = -rate [[1, -tan s], [tan s, 1]]` (a stable focus; `swirl = 0` is a node).
    /// `rate > 0` and `|swirl| < 90°` are required.
    pub fn planar(rate: f64, swirl: f64, attractor: [f64; 2]) -> Result<Self> {
        if !(rate > 0.0 && rate.is_finite()) {
            return Err(Error::OutOfRange { what: "rate", value: rate, allowed: "finite and > 0" });
        }
        if swirl.is_nan() || swirl.abs() >= std::f64::consts::FRAC_PI_2 {
            return Err(Error::OutOfRange { what: "swirl", value: swirl, allowed: "|swirl| < pi/2" });
        }
        let t = swirl.tan();
        Self::new(vec![-rate, rate * t, -rate * t, -rate], attractor.to_vec())
    }

    /// Row-major system matrix.
    pub fn matrix(&self) -> &[f64] {
        &self.a
    }
}

impl Dynamics for LinearDynamics {
    fn dim(&self) -> usize {
        self.attractor.len()
    }
    fn attractor(&self) -> &[f64] {
        &self.attractor
    }
    fn velocity_into(&self, x: &[f64], out: &mut [f64]) {
        let d = self.attractor.len();
        for (i, o) in out.iter_mut().enumerate().take(d) {
            let row = &self.a[i * d..(i + 1) * d];
            *o = row.iter().zip(x).zip(&self.attractor).map(|((a, xi), c)| a * (xi - c)).sum();
        }
    }
}

/// Nonlinear single-attractor flows in 2-D. Each is `f(x) = -s(x) R(alpha(x)) (x - x*)` with a speed
/// `s(x) > 0` and a turning angle `|alpha(x)| <= alpha_max < 90°`, so `V = |x - x*|^2` strictly
/// decreases along every trajectory (`dV/dt = -2 s |x - x*|^2 cos alpha < 0`): globally
/// asymptotically stable, with `x*` the only equilibrium.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Preset {
    /// Constant inward spiral (alpha = 70°), a slow focus.
    Spiral,
    /// S-shaped streamlines: the turning angle alternates sign with the distance to the attractor.
    SCurve,
    /// A strong bend: flow coming from the right swings around below the attractor (seed Fig. 2c/2d).
    Bend,
}

impl Preset {
    /// All presets, for menus.
    pub const ALL: [Preset; 3] = [Preset::Spiral, Preset::SCurve, Preset::Bend];

    /// A short human-readable name.
    pub fn label(self) -> &'static str {
        match self {
            Preset::Spiral => "spiral",
            Preset::SCurve => "S-curve",
            Preset::Bend => "bend",
        }
    }

    /// Turning angle alpha(x) for offset `e = x - x*` (radians, |alpha| <= 80°).
    fn turning_angle(self, e: [f64; 2]) -> f64 {
        let r = (e[0] * e[0] + e[1] * e[1]).sqrt();
        match self {
            Preset::Spiral => 70f64.to_radians(),
            Preset::SCurve => 75f64.to_radians() * (std::f64::consts::PI * r).sin(),
            Preset::Bend => {
                let polar = e[1].atan2(e[0]);
                80f64.to_radians() * (0.5 * polar).cos() * (1.0 - (-2.0 * r * r).exp())
            }
        }
    }

    /// Speed gain s(x) > 0.
    fn speed(self, e: [f64; 2]) -> f64 {
        let r2 = e[0] * e[0] + e[1] * e[1];
        match self {
            Preset::Spiral => 1.0,
            Preset::SCurve => 1.0 + 0.5 / (1.0 + r2),
            Preset::Bend => 1.5 / (1.0 + 0.5 * r2).sqrt(),
        }
    }
}

/// A [`Preset`] flow around a chosen attractor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PresetDynamics {
    /// Which flow.
    pub preset: Preset,
    attractor: [f64; 2],
}

impl PresetDynamics {
    /// A preset around `attractor` (must be finite).
    pub fn new(preset: Preset, attractor: [f64; 2]) -> Result<Self> {
        ensure_finite("attractor", &attractor)?;
        Ok(Self { preset, attractor })
    }
}

impl Dynamics for PresetDynamics {
    fn dim(&self) -> usize {
        2
    }
    fn attractor(&self) -> &[f64] {
        &self.attractor
    }
    fn velocity_into(&self, x: &[f64], out: &mut [f64]) {
        // xdot = -s(e) R(alpha(e)) e, R(alpha) e as the complex product `DVec2::rotate`. The offset
        // stays an array for the presets' scalar formulas, and the speed is taken first: other
        // arrangements of the same operations ran up to 10% slower in the rollout bench (code
        // generation, not arithmetic; BENCHMARKS.md, "glam, third part").
        let e = [x[0] - self.attractor[0], x[1] - self.attractor[1]];
        let v =
            -self.preset.speed(e) * DVec2::from_angle(self.preset.turning_angle(e)).rotate(DVec2::from(e));
        out[0] = v.x;
        out[1] = v.y;
    }
}

/// The serialisable choice of original dynamics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BaseDynamics {
    /// A validated linear system.
    Linear(LinearDynamics),
    /// A nonlinear 2-D preset.
    Preset(PresetDynamics),
    /// A learned SEDS model (stable by construction, validated on load).
    Seds(crate::seds::Seds),
}

impl BaseDynamics {
    fn inner(&self) -> &dyn Dynamics {
        match self {
            BaseDynamics::Linear(d) => d,
            BaseDynamics::Preset(d) => d,
            BaseDynamics::Seds(d) => d,
        }
    }
}

impl Dynamics for BaseDynamics {
    fn dim(&self) -> usize {
        self.inner().dim()
    }
    fn attractor(&self) -> &[f64] {
        self.inner().attractor()
    }
    fn velocity_into(&self, x: &[f64], out: &mut [f64]) {
        self.inner().velocity_into(x, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unstable_and_marginal_matrices_are_rejected() {
        assert!(matches!(
            LinearDynamics::new(vec![0.0, 1.0, -1.0, 0.0], vec![0.0, 0.0]),
            Err(Error::UnstableSystem { .. })
        ));
        assert!(matches!(
            LinearDynamics::new(vec![-1.0, 0.0, 0.0], vec![0.0, 0.0]),
            Err(Error::DimensionMismatch { .. })
        ));
        assert!(matches!(
            LinearDynamics::new(vec![f64::NAN, 0.0, 0.0, -1.0], vec![0.0, 0.0]),
            Err(Error::NonFinite { .. })
        ));
        assert!(LinearDynamics::planar(1.0, 1.6, [0.0, 0.0]).is_err());
    }

    #[test]
    fn presets_vanish_only_at_the_attractor_and_point_inwards() {
        for preset in Preset::ALL {
            let sys = PresetDynamics::new(preset, [0.3, -0.2]).unwrap();
            assert_eq!(sys.velocity(&[0.3, -0.2]), vec![0.0, 0.0]);
            for i in 0..41 {
                for j in 0..41 {
                    let x = [-2.0 + 0.1 * i as f64, -2.0 + 0.1 * j as f64];
                    let e = [x[0] - 0.3, x[1] + 0.2];
                    if e[0].hypot(e[1]) < 1e-9 {
                        continue;
                    }
                    let v = sys.velocity(&x);
                    let radial = v[0] * e[0] + v[1] * e[1];
                    assert!(radial < 0.0, "{preset:?} at {x:?}: dV/dt = {radial}");
                }
            }
        }
    }
}
