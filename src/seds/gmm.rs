//! Gaussian mixture models fitted by expectation–maximisation, used to initialise SEDS on the joint
//! data `(x, xdot)` in `R^{2D}` (any dimension `m` works).
//!
//! Model: `p(z) = sum_k w_k N(z; mu_k, Sigma_k)` with full covariances. EM (Dempster, Laird & Rubin 1977)
//! starts from k-means++ seeds (Arthur & Vassilvitskii 2007) refined by a few Lloyd steps. The
//! regularisation floor is an eigenvalue bound `Sigma_k >= reg I`: the M-step takes the exact maximiser
//! under that constraint (eigenvectors of the weighted scatter, eigenvalues `max(lambda_i, reg)`), so each
//! iteration is a generalised-EM step and the log-likelihood never decreases.

use std::ops::RangeInclusive;

use nalgebra::{DMatrix, SymmetricEigen};

use super::em::EmRun;
use super::rng::SplitMix64;
use crate::error::{Error, Result, ensure_finite};

/// Lloyd iterations run after k-means++ seeding, before EM.
const LLOYD_STEPS: usize = 10;

/// EM settings as the user gives them; [`GmmParams::check`] validates them.
#[derive(Debug, Clone, PartialEq)]
pub struct GmmParams {
    /// Number of components K (>= 1, at most the number of points).
    pub components: usize,
    /// EM iteration cap (>= 1).
    pub max_iterations: usize,
    /// Stop when the mean per-point log-likelihood gains less than this (>= 0).
    pub tolerance: f64,
    /// Covariance eigenvalue floor `reg > 0`, in squared data units.
    pub reg_covar: f64,
    /// Seed of the k-means++ draws.
    pub seed: u64,
}

impl Default for GmmParams {
    fn default() -> Self {
        Self { components: 3, max_iterations: 200, tolerance: 1e-9, reg_covar: 1e-6, seed: 0 }
    }
}

/// [`GmmParams`] that passed [`GmmParams::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedGmmParams(GmmParams);

impl CheckedGmmParams {
    /// The validated values.
    pub fn get(&self) -> &GmmParams {
        &self.0
    }

    /// The same settings with another component count (validated again).
    pub fn with_components(&self, components: usize) -> Result<Self> {
        GmmParams { components, ..self.0.clone() }.check()
    }
}

impl GmmParams {
    /// Validates: `components >= 1`, `max_iterations >= 1`, `tolerance` finite and `>= 0`, `reg_covar`
    /// finite and `> 0`. Errors: [`Error::OutOfRange`]. O(1).
    pub fn check(&self) -> Result<CheckedGmmParams> {
        if self.components == 0 {
            return Err(Error::OutOfRange { what: "GMM components", value: 0.0, allowed: ">= 1" });
        }
        if self.max_iterations == 0 {
            return Err(Error::OutOfRange { what: "EM max_iterations", value: 0.0, allowed: ">= 1" });
        }
        if !(self.tolerance >= 0.0 && self.tolerance.is_finite()) {
            let value = self.tolerance;
            return Err(Error::OutOfRange { what: "EM tolerance", value, allowed: "finite and >= 0" });
        }
        if !(self.reg_covar > 0.0 && self.reg_covar.is_finite()) {
            let value = self.reg_covar;
            return Err(Error::OutOfRange { what: "EM reg_covar", value, allowed: "finite and > 0" });
        }
        Ok(CheckedGmmParams(self.clone()))
    }
}

/// A fitted mixture `p(z) = sum_k w_k N(z; mu_k, Sigma_k)` in `dim` dimensions.
#[derive(Debug, Clone, PartialEq)]
pub struct Gmm {
    dim: usize,
    weights: Vec<f64>,
    /// K x dim, row k is mu_k.
    means: Vec<f64>,
    /// K blocks of dim x dim, row-major.
    covariances: Vec<f64>,
    /// Lower Cholesky factors of the covariances.
    chols: Vec<DMatrix<f64>>,
    /// `log w_k - dim/2 log(2 pi) - log |L_k|`.
    log_coef: Vec<f64>,
}

/// The result of [`Gmm::fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct GmmFit {
    /// The mixture after the last EM step.
    pub gmm: Gmm,
    /// Total log-likelihood `sum_n log p(z_n)` after initialisation and after every EM step; the last
    /// entry is that of `gmm`. Non-decreasing up to rounding.
    pub log_likelihood: Vec<f64>,
    /// Whether the tolerance was met before the iteration cap.
    pub converged: bool,
}

/// The result of [`Gmm::fit_bic`]: the best fit and every candidate's score.
#[derive(Debug, Clone, PartialEq)]
pub struct BicSelection {
    /// The fit with the lowest BIC.
    pub fit: GmmFit,
    /// `(K, BIC)` for every K that could be fitted, in increasing K.
    pub scores: Vec<(usize, f64)>,
}

/// Validated view of flat data: `n` points of `dim` coordinates.
pub(super) fn check_data(data: &[f64], dim: usize, needed: usize) -> Result<usize> {
    if dim == 0 {
        return Err(Error::TooFewPoints { what: "GMM dimension", needed: 1, got: 0 });
    }
    if !data.len().is_multiple_of(dim) {
        let expected = data.len().div_ceil(dim) * dim;
        return Err(Error::DimensionMismatch { what: "GMM data (n * dim)", expected, got: data.len() });
    }
    let n = data.len() / dim;
    if n < needed {
        return Err(Error::TooFewPoints { what: "GMM data points (at least 2 and >= K)", needed, got: n });
    }
    ensure_finite("GMM data", data)?;
    Ok(n)
}

/// `sum_i (z_i - mu_i)^2`.
fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// `log sum_k exp(v_k)`, stable; `-inf` for an empty or all `-inf` slice.
pub(crate) fn log_sum_exp(v: &[f64]) -> f64 {
    let m = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + v.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
}

/// `|L^{-1} d|^2` by forward substitution, `scratch.len() == d.len()`. O(dim^2).
fn mahalanobis2(l: &DMatrix<f64>, d: &[f64], scratch: &mut [f64]) -> f64 {
    let mut q = 0.0;
    for i in 0..d.len() {
        let mut s = d[i];
        for j in 0..i {
            s -= l[(i, j)] * scratch[j];
        }
        scratch[i] = s / l[(i, i)];
        q += scratch[i] * scratch[i];
    }
    q
}

/// The covariance closest in the EM objective to `scatter` under `Sigma >= reg I`: same eigenvectors,
/// eigenvalues clipped at `reg`. O(dim^3).
fn floor_eigenvalues(scatter: DMatrix<f64>, reg: f64) -> DMatrix<f64> {
    let sym = (&scatter + scatter.transpose()) * 0.5;
    let eig = SymmetricEigen::new(sym);
    let clipped = eig.eigenvalues.map(|l| if l.is_finite() { l.max(reg) } else { reg });
    let m = &eig.eigenvectors * DMatrix::from_diagonal(&clipped) * eig.eigenvectors.transpose();
    (&m + m.transpose()) * 0.5
}

impl Gmm {
    /// Builds a mixture from weights (normalised here), K x dim means and K row-major covariance blocks.
    /// Errors: [`Error::DimensionMismatch`], [`Error::NonFinite`], [`Error::DegenerateCovariance`] if a
    /// weight is not positive or a covariance is not positive definite. O(K dim^3).
    pub fn new(dim: usize, weights: Vec<f64>, means: Vec<f64>, covariances: Vec<f64>) -> Result<Self> {
        let k = weights.len();
        if dim == 0 || k == 0 {
            return Err(Error::TooFewPoints { what: "GMM dimension and components", needed: 1, got: 0 });
        }
        crate::error::ensure_len("GMM means", &means, k * dim)?;
        crate::error::ensure_len("GMM covariances", &covariances, k * dim * dim)?;
        ensure_finite("GMM weights", &weights)?;
        ensure_finite("GMM means", &means)?;
        ensure_finite("GMM covariances", &covariances)?;
        let total: f64 = weights.iter().sum();
        let mut chols = Vec::with_capacity(k);
        let mut log_coef = Vec::with_capacity(k);
        let half_log_2pi = 0.5 * (2.0 * std::f64::consts::PI).ln();
        for c in 0..k {
            let weight = weights[c];
            if weight.is_nan() || weight <= 0.0 {
                return Err(Error::DegenerateCovariance { component: c, weight });
            }
            let block = &covariances[c * dim * dim..(c + 1) * dim * dim];
            let Some(chol) = DMatrix::from_row_slice(dim, dim, block).cholesky() else {
                return Err(Error::DegenerateCovariance { component: c, weight });
            };
            let l = chol.unpack();
            let log_det_l: f64 = (0..dim).map(|i| l[(i, i)].ln()).sum();
            log_coef.push((weight / total).ln() - dim as f64 * half_log_2pi - log_det_l);
            chols.push(l);
        }
        let weights = weights.iter().map(|w| w / total).collect();
        Ok(Self { dim, weights, means, covariances, chols, log_coef })
    }

    /// Dimension of the modelled space.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of components K.
    pub fn components(&self) -> usize {
        self.weights.len()
    }

    /// Mixing weights `w_k` (sum to 1).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Mean `mu_k` (length dim). Panics never: returns an empty slice past the end.
    pub fn mean(&self, k: usize) -> &[f64] {
        self.means.get(k * self.dim..(k + 1) * self.dim).unwrap_or(&[])
    }

    /// Covariance `Sigma_k`, row-major dim x dim (empty past the end).
    pub fn covariance(&self, k: usize) -> &[f64] {
        let s = self.dim * self.dim;
        self.covariances.get(k * s..(k + 1) * s).unwrap_or(&[])
    }

    /// Writes `log(w_k N(z; mu_k, Sigma_k))` for every k into `out` (length K); `z` has length dim.
    /// O(K dim^2).
    fn joint_log_into(&self, z: &[f64], out: &mut [f64], scratch: &mut [f64], diff: &mut [f64]) {
        for (k, o) in out.iter_mut().enumerate() {
            for ((d, zi), mi) in diff.iter_mut().zip(z).zip(self.mean(k)) {
                *d = zi - mi;
            }
            *o = self.log_coef[k] - 0.5 * mahalanobis2(&self.chols[k], diff, scratch);
        }
    }

    /// `log p(z)`; `z` must have length dim ([`Error::DimensionMismatch`]). O(K dim^2).
    pub fn log_density(&self, z: &[f64]) -> Result<f64> {
        crate::error::ensure_len("GMM point", z, self.dim)?;
        let mut out = vec![0.0; self.components()];
        let (mut s, mut d) = (vec![0.0; self.dim], vec![0.0; self.dim]);
        self.joint_log_into(z, &mut out, &mut s, &mut d);
        Ok(log_sum_exp(&out))
    }

    /// Posterior responsibilities `gamma_k(z) = w_k N(z; mu_k, Sigma_k) / p(z)` into `out` (length K);
    /// they sum to 1. Errors: [`Error::DimensionMismatch`]. O(K dim^2).
    pub fn responsibilities_into(&self, z: &[f64], out: &mut [f64]) -> Result<()> {
        crate::error::ensure_len("GMM point", z, self.dim)?;
        crate::error::ensure_len("GMM responsibilities", out, self.components())?;
        let (mut s, mut d) = (vec![0.0; self.dim], vec![0.0; self.dim]);
        self.joint_log_into(z, out, &mut s, &mut d);
        let lse = log_sum_exp(out);
        out.iter_mut().for_each(|o| *o = (*o - lse).exp());
        Ok(())
    }

    /// Total log-likelihood `sum_n log p(z_n)` of flat data (`n * dim` values). O(n K dim^2).
    pub fn log_likelihood(&self, data: &[f64]) -> Result<f64> {
        check_data(data, self.dim, 1)?;
        let mut out = vec![0.0; self.components()];
        let (mut s, mut d) = (vec![0.0; self.dim], vec![0.0; self.dim]);
        Ok(data
            .chunks_exact(self.dim)
            .map(|z| {
                self.joint_log_into(z, &mut out, &mut s, &mut d);
                log_sum_exp(&out)
            })
            .sum())
    }

    /// Free parameters: `(K - 1) + K dim + K dim (dim + 1) / 2`.
    pub fn parameter_count(&self) -> usize {
        let (k, m) = (self.components(), self.dim);
        (k - 1) + k * m + k * m * (m + 1) / 2
    }

    /// Bayesian information criterion `-2 log L + p ln n` (lower is better). O(n K dim^2).
    pub fn bic(&self, data: &[f64]) -> Result<f64> {
        let n = check_data(data, self.dim, 1)?;
        Ok(-2.0 * self.log_likelihood(data)? + self.parameter_count() as f64 * (n as f64).ln())
    }

    /// Fits K = `params.components` components to flat data (`n * dim` values, `n >= max(2, K)`) by EM
    /// from a seeded k-means++ start. Errors: [`Error::TooFewPoints`] (too few points, or K > n),
    /// [`Error::DimensionMismatch`], [`Error::NonFinite`], [`Error::DegenerateCovariance`] (a component
    /// lost all its weight). Cost O(iterations n K dim^2 + K dim^3).
    pub fn fit(data: &[f64], dim: usize, params: &CheckedGmmParams) -> Result<GmmFit> {
        let mut run = EmRun::new(data.to_vec(), dim, params)?;
        while !run.step(usize::MAX)? {}
        Ok(run.into_fit())
    }

    /// Fits every K in `range` (same seed and settings otherwise) and keeps the lowest BIC. Candidates
    /// that fail with [`Error::DegenerateCovariance`] or have K > n are skipped; if none succeeds the last
    /// error is returned. Errors also: [`Error::OutOfRange`] for an empty range or K = 0.
    /// Cost: the sum of the fits.
    pub fn fit_bic(
        data: &[f64],
        dim: usize,
        range: RangeInclusive<usize>,
        params: &CheckedGmmParams,
    ) -> Result<BicSelection> {
        let (lo, hi) = (*range.start(), *range.end());
        if lo == 0 || lo > hi {
            return Err(Error::OutOfRange {
                what: "BIC component range start",
                value: lo as f64,
                allowed: ">= 1 and <= range end",
            });
        }
        let mut best: Option<(f64, GmmFit)> = None;
        let mut scores = Vec::new();
        let mut last_err = None;
        for k in lo..=hi {
            let fit = match Gmm::fit(data, dim, &params.with_components(k)?) {
                Ok(fit) => fit,
                Err(e @ (Error::DegenerateCovariance { .. } | Error::TooFewPoints { .. })) => {
                    last_err = Some(e);
                    continue;
                }
                Err(e) => return Err(e),
            };
            let score = fit.gmm.bic(data)?;
            scores.push((k, score));
            if best.as_ref().is_none_or(|(b, _)| score < *b) {
                best = Some((score, fit));
            }
        }
        match (best, last_err) {
            (Some((_, fit)), _) => Ok(BicSelection { fit, scores }),
            (None, Some(e)) => Err(e),
            (None, None) => Err(Error::TooFewPoints { what: "BIC candidates", needed: 1, got: 0 }),
        }
    }
}

/// k-means++ seeds followed by [`LLOYD_STEPS`] Lloyd iterations; returns a label per point. O(n K dim).
pub(super) fn kmeans_labels(
    data: &[f64],
    dim: usize,
    n: usize,
    k: usize,
    rng: &mut SplitMix64,
) -> Vec<usize> {
    let point = |i: usize| &data[i * dim..(i + 1) * dim];
    let mut centers: Vec<f64> = point(rng.below(n)).to_vec();
    let mut d2: Vec<f64> = (0..n).map(|i| dist2(point(i), &centers[..dim])).collect();
    while centers.len() < k * dim {
        let total: f64 = d2.iter().sum();
        let pick = if total > 0.0 {
            let mut target = rng.next_f64() * total;
            let mut chosen = n - 1;
            for (i, &d) in d2.iter().enumerate() {
                if target < d {
                    chosen = i;
                    break;
                }
                target -= d;
            }
            chosen
        } else {
            rng.below(n)
        };
        let c = point(pick).to_vec();
        for (i, d) in d2.iter_mut().enumerate() {
            *d = d.min(dist2(point(i), &c));
        }
        centers.extend_from_slice(&c);
    }
    let mut labels = vec![0; n];
    for _ in 0..=LLOYD_STEPS {
        for (i, l) in labels.iter_mut().enumerate() {
            let mut best = (f64::INFINITY, 0);
            for c in 0..k {
                let d = dist2(point(i), &centers[c * dim..(c + 1) * dim]);
                if d < best.0 {
                    best = (d, c);
                }
            }
            *l = best.1;
        }
        let mut sums = vec![0.0; k * dim];
        let mut counts = vec![0usize; k];
        for (i, &l) in labels.iter().enumerate() {
            counts[l] += 1;
            for (s, z) in sums[l * dim..(l + 1) * dim].iter_mut().zip(point(i)) {
                *s += z;
            }
        }
        for c in 0..k {
            if counts[c] > 0 {
                for j in 0..dim {
                    centers[c * dim + j] = sums[c * dim + j] / counts[c] as f64;
                }
            }
        }
    }
    // A cluster Lloyd emptied takes the point farthest from its centre among clusters with >= 2 points.
    for c in 0..k {
        let mut counts = vec![0usize; k];
        labels.iter().for_each(|&l| counts[l] += 1);
        if counts[c] > 0 {
            continue;
        }
        let far = (0..n)
            .filter(|&i| counts[labels[i]] > 1)
            .map(|i| (dist2(point(i), &centers[labels[i] * dim..(labels[i] + 1) * dim]), i))
            .max_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((_, i)) = far {
            labels[i] = c;
        }
    }
    labels
}

/// M-step: weights `N_k / n`, weighted means, and covariances floored at `reg`. O(n K dim^2 + K dim^3).
pub(super) fn m_step(data: &[f64], dim: usize, resp: &[f64], k: usize, reg: f64) -> Result<Gmm> {
    let n = data.len() / dim;
    let mut weights = vec![0.0; k];
    let mut means = vec![0.0; k * dim];
    for (z, r) in data.chunks_exact(dim).zip(resp.chunks_exact(k)) {
        for c in 0..k {
            weights[c] += r[c];
            for j in 0..dim {
                means[c * dim + j] += r[c] * z[j];
            }
        }
    }
    let mut covariances = Vec::with_capacity(k * dim * dim);
    for c in 0..k {
        let weight = weights[c];
        if weight.is_nan() || weight <= n as f64 * 1e3 * f64::EPSILON {
            return Err(Error::DegenerateCovariance { component: c, weight });
        }
        means[c * dim..(c + 1) * dim].iter_mut().for_each(|m| *m /= weight);
        let mu = &means[c * dim..(c + 1) * dim];
        let mut scatter = DMatrix::<f64>::zeros(dim, dim);
        for (z, r) in data.chunks_exact(dim).zip(resp.chunks_exact(k)) {
            let w = r[c] / weight;
            for i in 0..dim {
                let di = z[i] - mu[i];
                for j in 0..=i {
                    scatter[(i, j)] += w * di * (z[j] - mu[j]);
                }
            }
        }
        for i in 0..dim {
            for j in 0..i {
                scatter[(j, i)] = scatter[(i, j)];
            }
        }
        let cov = floor_eigenvalues(scatter, reg);
        for i in 0..dim {
            for j in 0..dim {
                covariances.push(cov[(i, j)]);
            }
        }
    }
    let weights = weights.iter().map(|w| w / n as f64).collect();
    Gmm::new(dim, weights, means, covariances)
}

/// E-step: writes responsibilities and returns the total log-likelihood. O(n K dim^2).
pub(super) fn e_step(gmm: &Gmm, data: &[f64], resp: &mut [f64]) -> f64 {
    let dim = gmm.dim;
    let (mut s, mut d) = (vec![0.0; dim], vec![0.0; dim]);
    let mut ll = 0.0;
    for (z, r) in data.chunks_exact(dim).zip(resp.chunks_exact_mut(gmm.components())) {
        gmm.joint_log_into(z, r, &mut s, &mut d);
        let lse = log_sum_exp(r);
        r.iter_mut().for_each(|v| *v = (*v - lse).exp());
        ll += lse;
    }
    ll
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three well separated blobs in 2-D, deterministic.
    fn blobs() -> Vec<f64> {
        let mut rng = SplitMix64::new(3);
        let centres = [[0.0, 0.0], [5.0, 5.0], [-5.0, 4.0]];
        let mut data = Vec::new();
        for c in centres {
            for _ in 0..60 {
                data.push(c[0] + rng.next_f64() - 0.5);
                data.push(c[1] + 0.5 * (rng.next_f64() - 0.5));
            }
        }
        data
    }

    #[test]
    fn em_recovers_separated_blobs_and_is_monotone() {
        let data = blobs();
        let params = GmmParams { components: 3, ..GmmParams::default() }.check().unwrap();
        let fit = Gmm::fit(&data, 2, &params).unwrap();
        for w in fit.log_likelihood.windows(2) {
            assert!(w[1] >= w[0] - 1e-9 * w[0].abs(), "log-likelihood fell: {w:?}");
        }
        let mut found: Vec<f64> = (0..3).map(|k| fit.gmm.mean(k)[0]).collect();
        found.sort_by(f64::total_cmp);
        for (f, want) in found.iter().zip([-5.0, 0.0, 5.0]) {
            assert!((f - want).abs() < 0.2, "means {found:?}");
        }
        assert!((fit.gmm.weights().iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bic_prefers_three_blobs() {
        let data = blobs();
        let params = GmmParams::default().check().unwrap();
        let sel = Gmm::fit_bic(&data, 2, 1..=5, &params).unwrap();
        assert_eq!(sel.fit.gmm.components(), 3, "scores {:?}", sel.scores);
    }

    #[test]
    fn covariance_floor_holds_for_collinear_data() {
        let data: Vec<f64> = (0..50).flat_map(|i| [i as f64, 2.0 * i as f64]).collect();
        let reg = 1e-3;
        let params = GmmParams { components: 2, reg_covar: reg, ..GmmParams::default() }.check().unwrap();
        let fit = Gmm::fit(&data, 2, &params).unwrap();
        for k in 0..2 {
            let c = DMatrix::from_row_slice(2, 2, fit.gmm.covariance(k));
            let min = c.symmetric_eigenvalues().min();
            assert!(min >= reg * (1.0 - 1e-9), "eigenvalue {min}");
        }
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let params = GmmParams { components: 4, ..GmmParams::default() }.check().unwrap();
        assert!(matches!(Gmm::fit(&[1.0, 2.0], 2, &params), Err(Error::TooFewPoints { .. })));
        let three = [0.0, 0.0, 1.0, 1.0, 2.0, 0.5];
        assert!(matches!(Gmm::fit(&three, 2, &params), Err(Error::TooFewPoints { needed: 4, got: 3, .. })));
        let nan = [0.0, 0.0, f64::NAN, 1.0, 2.0, 0.5, 1.0, 1.0, 3.0, 3.0];
        let two = params.with_components(2).unwrap();
        assert!(matches!(Gmm::fit(&nan, 2, &two), Err(Error::NonFinite { .. })));
        assert!(matches!(Gmm::fit(&three[..5], 2, &two), Err(Error::DimensionMismatch { .. })));
        assert!(GmmParams { components: 0, ..GmmParams::default() }.check().is_err());
        assert!(GmmParams { reg_covar: 0.0, ..GmmParams::default() }.check().is_err());
        assert!(matches!(
            Gmm::new(1, vec![1.0], vec![0.0], vec![-1.0]),
            Err(Error::DegenerateCovariance { component: 0, .. })
        ));
    }
}
