//! The learned SEDS velocity field and its (validated) serialised form.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::gmm::log_sum_exp;
use super::layout::{Factors, Layout};
use crate::dynamics::Dynamics;
use crate::error::{Error, Result, ensure_finite, ensure_len, ensure_positive};

/// A SEDS model (Khansari-Zadeh & Billard 2011):
/// `f(x) = sum_k h_k(x) A_k (x - x*)`, i.e. `A_k x + b_k` with `b_k = -A_k x*`, where
/// `h_k(x) = pi_k N(x; mu_k, Sigma_k) / sum_j pi_j N(x; mu_j, Sigma_j)` are GMR gating weights.
///
/// **Stability by construction.** Internally the field is stored in normalised coordinates
/// `e = (x - x*) / s_x`, `f = s_v sum_k h_k A'_k e`, with
/// `A'_k = -(L_k L_k^T + eps I) + S_k` (`L_k` lower-triangular, `S_k` skew-symmetric, `eps > 0` the
/// stability margin), so `A_k = (s_v / s_x) A'_k` and `A_k + A_k^T = -2 (s_v/s_x) (L_k L_k^T + eps I)` is
/// negative definite for every k, whatever the parameter values. Then `V(x) = |x - x*|^2` satisfies
/// `dV/dt = 2 sum_k h_k (x - x*)^T A_k (x - x*) <= -2 eps (s_v/s_x) |x - x*|^2 < 0` for `x != x*`
/// (the `h_k` are positive and sum to 1): `f(x) != 0` away from `x*`, so `x*` is the unique equilibrium,
/// and it is globally (even exponentially, at rate at least `eps s_v / s_x`) asymptotically stable.
/// Deserialisation stores and re-validates the factor parameters, so a loaded model keeps the guarantee.
///
/// Evaluating `f` costs O(K D^2) and allocates nothing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SedsRaw", into = "SedsRaw")]
pub struct Seds {
    layout: Layout,
    attractor: Vec<f64>,
    scale_x: f64,
    scale_v: f64,
    margin: f64,
    theta: Vec<f64>,
    cache: Vec<Component>,
}

/// Derived per-component quantities for fast evaluation.
#[derive(Debug, Clone, PartialEq)]
struct Component {
    /// `log pi_k - log |C_k|` (the common `-D/2 log 2 pi` cancels in `h`).
    log_coef: f64,
    mean: Vec<f64>,
    /// `Sigma_k^{-1} = C_k^{-T} C_k^{-1}`, row-major.
    precision: Vec<f64>,
    /// `A'_k`, row-major.
    a: Vec<f64>,
}

/// On-disk form: the factor parameterisation, never the matrices `A_k`, so stability survives a load.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct SedsRaw {
    dim: usize,
    components: usize,
    attractor: Vec<f64>,
    scale_x: f64,
    scale_v: f64,
    stability_margin: f64,
    theta: Vec<f64>,
}

impl TryFrom<SedsRaw> for Seds {
    type Error = Error;
    fn try_from(r: SedsRaw) -> Result<Self> {
        Seds::from_parameters(
            r.dim,
            r.components,
            r.attractor,
            r.scale_x,
            r.scale_v,
            r.stability_margin,
            r.theta,
        )
    }
}

impl From<Seds> for SedsRaw {
    fn from(s: Seds) -> Self {
        SedsRaw {
            dim: s.layout.dim,
            components: s.layout.k,
            attractor: s.attractor,
            scale_x: s.scale_x,
            scale_v: s.scale_v,
            stability_margin: s.margin,
            theta: s.theta,
        }
    }
}

impl Seds {
    /// Builds a model from its raw parameterisation (see `src/seds/layout.rs` for the order of `theta`,
    /// length `K (1 + D + D(D+1) + D(D-1)/2)`). Checks: `dim, components >= 1`, lengths, everything
    /// finite, `scale_x, scale_v, stability_margin > 0`, and that every gating covariance is usable.
    /// Errors: [`Error::TooFewPoints`], [`Error::DimensionMismatch`], [`Error::NonFinite`],
    /// [`Error::OutOfRange`], [`Error::DegenerateCovariance`]. Cost O(K D^3).
    pub fn from_parameters(
        dim: usize,
        components: usize,
        attractor: Vec<f64>,
        scale_x: f64,
        scale_v: f64,
        stability_margin: f64,
        theta: Vec<f64>,
    ) -> Result<Self> {
        if dim == 0 {
            return Err(Error::TooFewPoints { what: "SEDS dimension", needed: 1, got: 0 });
        }
        if components == 0 {
            return Err(Error::TooFewPoints { what: "SEDS components", needed: 1, got: 0 });
        }
        let layout = Layout { dim, k: components };
        ensure_len("SEDS attractor", &attractor, dim)?;
        ensure_len("SEDS parameters", &theta, layout.len())?;
        ensure_finite("SEDS attractor", &attractor)?;
        ensure_finite("SEDS parameters", &theta)?;
        ensure_positive("SEDS position scale", scale_x)?;
        ensure_positive("SEDS velocity scale", scale_v)?;
        ensure_positive("SEDS stability margin", stability_margin)?;
        let cache = build_cache(layout, &theta, stability_margin)?;
        Ok(Self { layout, attractor, scale_x, scale_v, margin: stability_margin, theta, cache })
    }

    /// Number of components K.
    pub fn components(&self) -> usize {
        self.layout.k
    }

    /// The stability margin `eps` (normalised units; see the type docs).
    pub fn stability_margin(&self) -> f64 {
        self.margin
    }

    /// Position and velocity scales `(s_x, s_v)` of the normalisation.
    pub fn scales(&self) -> (f64, f64) {
        (self.scale_x, self.scale_v)
    }

    /// The raw parameter vector (normalised coordinates).
    pub fn parameters(&self) -> &[f64] {
        &self.theta
    }

    /// Mixing weights `pi_k` (softmax of the logits; sum to 1). O(K).
    pub fn priors(&self) -> Vec<f64> {
        let b = self.layout.block();
        let alphas: Vec<f64> = (0..self.layout.k).map(|k| self.theta[k * b]).collect();
        let lse = log_sum_exp(&alphas);
        alphas.iter().map(|a| (a - lse).exp()).collect()
    }

    /// Gating mean `mu_k` in world coordinates (`x* + s_x mu'_k`), or `None` past the end. O(D).
    pub fn mean(&self, k: usize) -> Option<Vec<f64>> {
        let c = self.cache.get(k)?;
        Some(c.mean.iter().zip(&self.attractor).map(|(m, a)| a + self.scale_x * m).collect())
    }

    /// System matrix `A_k = (s_v/s_x) A'_k` in world units, row-major, or `None` past the end. O(D^2).
    pub fn system_matrix(&self, k: usize) -> Option<Vec<f64>> {
        let c = self.cache.get(k)?;
        let g = self.scale_v / self.scale_x;
        Some(c.a.iter().map(|a| g * a).collect())
    }

    /// `max_k lambda_max((A_k + A_k^T) / 2)` in world units: by construction at most
    /// `-eps s_v / s_x < 0` (an independent numerical check of the guarantee). O(K D^3).
    pub fn max_symmetric_eigenvalue(&self) -> f64 {
        let d = self.layout.dim;
        (0..self.layout.k)
            .filter_map(|k| self.system_matrix(k))
            .map(|a| {
                let m = DMatrix::from_row_slice(d, d, &a);
                ((&m + m.transpose()) * 0.5).symmetric_eigenvalues().max()
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Per-component evaluation data. O(K D^3).
fn build_cache(layout: Layout, theta: &[f64], margin: f64) -> Result<Vec<Component>> {
    let (d, b) = (layout.dim, layout.block());
    let alphas: Vec<f64> = (0..layout.k).map(|k| theta[k * b]).collect();
    let lse = log_sum_exp(&alphas);
    let mut out = Vec::with_capacity(layout.k);
    for k in 0..layout.k {
        let block = &theta[k * b..(k + 1) * b];
        let f = Factors::new(layout, block, margin);
        let weight = (alphas[k] - lse).exp();
        let c = DMatrix::from_row_slice(d, d, &f.c);
        let Some(ci) = c.solve_lower_triangular(&DMatrix::identity(d, d)) else {
            return Err(Error::DegenerateCovariance { component: k, weight });
        };
        let p = ci.transpose() * ci;
        let precision: Vec<f64> = (0..d * d).map(|i| p[(i / d, i % d)]).collect();
        let log_coef = (alphas[k] - lse) - f.log_det_c;
        if !log_coef.is_finite() || precision.iter().any(|v| !v.is_finite()) {
            return Err(Error::DegenerateCovariance { component: k, weight });
        }
        let mean = block[layout.mean()..layout.mean() + d].to_vec();
        out.push(Component { log_coef, mean, precision, a: f.a });
    }
    Ok(out)
}

impl Dynamics for Seds {
    fn dim(&self) -> usize {
        self.layout.dim
    }

    fn attractor(&self) -> &[f64] {
        &self.attractor
    }

    /// Online softmax over components: one pass, no allocation. O(K D^2).
    fn velocity_into(&self, x: &[f64], out: &mut [f64]) {
        let d = self.layout.dim;
        let inv = 1.0 / self.scale_x;
        let e = |i: usize| (x[i] - self.attractor[i]) * inv;
        out.iter_mut().for_each(|o| *o = 0.0);
        let (mut top, mut sum) = (f64::NEG_INFINITY, 0.0);
        for c in &self.cache {
            let mut q = 0.0;
            for i in 0..d {
                let di = e(i) - c.mean[i];
                let row: f64 = (0..d).map(|j| c.precision[i * d + j] * (e(j) - c.mean[j])).sum();
                q += di * row;
            }
            let z = c.log_coef - 0.5 * q;
            if z.is_nan() || z == f64::NEG_INFINITY {
                continue;
            }
            if z > top {
                let r = (top - z).exp();
                sum *= r;
                out.iter_mut().for_each(|o| *o *= r);
                top = z;
            }
            let w = (z - top).exp();
            sum += w;
            for (i, o) in out.iter_mut().enumerate().take(d) {
                *o += w * (0..d).map(|j| c.a[i * d + j] * e(j)).sum::<f64>();
            }
        }
        if sum.is_nan() || sum <= 0.0 {
            // Every gate underflowed (x astronomically far): equal weights keep f a convex combination.
            let w = 1.0 / self.cache.len() as f64;
            for c in &self.cache {
                for (i, o) in out.iter_mut().enumerate().take(d) {
                    *o += w * (0..d).map(|j| c.a[i * d + j] * e(j)).sum::<f64>();
                }
            }
            sum = 1.0;
        }
        let g = self.scale_v / sum;
        out.iter_mut().for_each(|o| *o *= g);
    }
}
