//! Incremental Gaussian Process regression with a shared squared-exponential kernel.
//!
//! Model: `P` independent outputs over `D`-dimensional inputs, zero prior mean,
//! `k(x, x') = sigma_f^2 exp(-|x - x'|^2 / (2 l^2))`, observation noise variance `sigma_n^2`.
//! With `K = k(X, X) + sigma_n^2 I = L L^T`, the process keeps
//!
//! * `Z = L^{-1} [Y | 1]` and the weights `W = L^{-T} Z = K^{-1} [Y | 1]`, so that
//! * the posterior mean is `mu(x) = k(x, X)^T W[:, ..P]`, the influence `a(x)^T 1 = k(x, X)^T W[:, P]`
//!   (the GP mean of all-ones targets: about 1 inside the data, 0 far away), and the latent variance
//!   `sigma^2(x) = sigma_f^2 - |L^{-1} k(x, X)|^2`.
//!
//! Adding a sample appends one row `[l^T, d]` to `L` and `z^T` to `Z` (one forward solve, O(M^2 / 2)) and
//! updates `W` by the bordered-inverse identity: with `L_new = [[L, 0], [l^T, d]]` and `Z_new = [Z; z^T]`,
//!
//! ```text
//! W_new = [W - u w^T; w^T],   w = z / d,   u = L^{-T} l      (one back solve of one column, O(M^2 / 2))
//! ```
//!
//! so an add costs about `M^2` multiply-adds instead of the `M^2 (P + 2) / 2` of re-solving all `P + 1`
//! columns; never a refactor. Removing a sample is a rank-one downdate of `L` and a re-solve (O(M^2 P)).
//!
//! **Canonical weights and drift.** The *canonical* weights of `(L, Z)` are the ones
//! [`IncrementalCholesky::back_solve_multi`] returns: a bitwise function of `(L, Z)`, with no trace of
//! the order of earlier weight updates (adds build `L` and `Z` deterministically from the ordered samples;
//! a removal's downdate differs from a fresh factor in rounding).
//! The rank-one updates equal them in exact arithmetic but not in rounding. Both share `Z` bit for bit
//! and differ only in how `L^{-T}` is applied; with backward-stable triangular solves, to first order
//! (max-abs norms, `c` a small constant),
//!
//! ```text
//! |W - W_canonical| <~ c M eps kappa(L) (|W| + sum_j |u_j| |w_j|),   kappa(L) = sqrt(kappa(K)),
//! ```
//!
//! the sum running over the adds since the last canonical solve, and
//! `kappa(K) <= 1 + M sigma_f^2 / sigma_n^2`. That worst case grows with the number of adds and is far
//! from attained in practice, so nothing re-solves during a stroke. Measured on the app's
//! drawing benchmark (`tests/gp_drift.rs`: M = 1073 -> 1249, l = 0.15, sigma_f = 1, sigma_n = 0.05),
//! `max |W - W_canonical| / max |W|` is 1.8e-14 after the 176-add stroke (5.8e-14 at worst during it)
//! and 1.3e-14 with all 1249 adds from empty and no canonical solve, 100 times below the 1.4e-12 at which
//! the canonical weights themselves differ from an independent dense solve; predicted means move by at
//! most 8e-12. [`GaussianProcess::refresh_weights`] re-solves canonically (O(M^2 (P + 1) / 2));
//! [`GaussianProcess::remove_sample`] and [`GaussianProcess::set_params`] end with one, and the
//! model/session layer calls it at the end of every stroke, so a model at rest has canonical weights.
//!
//! **Exact truncation.** The process remembers the lengths at which it solved canonically (its
//! *anchors*). Truncating to `len` re-solves canonically at the last anchor `a <= len` and replays the
//! rank-one updates of rows `a..len` with the very same operations, so it restores the state the process
//! had when it last held `len` samples bit for bit, whether or not that state was canonical.

#[cfg(all(feature = "dense-refactor", not(target_arch = "wasm32")))]
mod dense;
mod fit;
mod grid;
mod likelihood;
mod refactor;

pub use fit::{FitParams, FitReport, HyperparameterFit};
pub use grid::{GridFactors, GridMeans};
pub use refactor::Refactor;

use std::sync::atomic::{AtomicU64, Ordering};

use serde::{Deserialize, Serialize};

use crate::cholesky::{IncrementalCholesky, dot};
use crate::error::{Error, Result, ensure_finite, ensure_len};
use crate::kernel::SquaredExponential;
use crate::spatial::CellIndex;

/// The smallest allowed `noise_std / signal_std`. It bounds `cond(K) <= 1 + M * 1e8`, which keeps the
/// incremental factor accurate (and the pivots positive) even for exact duplicate inputs.
pub const MIN_NOISE_RATIO: f64 = 1e-4;

/// Default relative kernel cut-off of the fast mean path, see [`GaussianProcess::set_cutoff`].
pub const DEFAULT_CUTOFF: f64 = 1e-6;

/// Kernel hyperparameters: length scale `l`, signal std `sigma_f`, noise std `sigma_n`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GpParams {
    /// Length scale `l` of the squared-exponential kernel.
    pub length_scale: f64,
    /// Signal standard deviation `sigma_f` (the prior std of each output).
    pub signal_std: f64,
    /// Observation noise standard deviation `sigma_n`.
    pub noise_std: f64,
}

impl Default for GpParams {
    fn default() -> Self {
        Self { length_scale: 0.1, signal_std: 1.0, noise_std: 0.01 }
    }
}

impl GpParams {
    /// Validates: all finite, `1e-6 <= l <= 1e6`, `1e-6 <= sigma_f <= 1e6`, and
    /// `MIN_NOISE_RATIO * sigma_f <= sigma_n <= 1e6`. Returns the same parameters when valid.
    pub fn check(self) -> Result<Self> {
        let in_range = |what, v: f64, lo: f64, hi: f64, allowed| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(Error::OutOfRange { what, value: v, allowed })
            }
        };
        in_range("length_scale", self.length_scale, 1e-6, 1e6, "1e-6 <= l <= 1e6")?;
        in_range("signal_std", self.signal_std, 1e-6, 1e6, "1e-6 <= sigma_f <= 1e6")?;
        in_range(
            "noise_std",
            self.noise_std,
            MIN_NOISE_RATIO * self.signal_std,
            1e6,
            "1e-4 * sigma_f <= sigma_n <= 1e6",
        )?;
        Ok(self)
    }

    pub(crate) fn kernel(&self) -> SquaredExponential {
        SquaredExponential { length_scale: self.length_scale, signal_var: self.signal_std * self.signal_std }
    }

    pub(crate) fn noise_var(&self) -> f64 {
        self.noise_std * self.noise_std
    }
}

/// Posterior at one input: mean of each output and the latent (noise-free) variance shared by all.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Posterior mean, one entry per output.
    pub mean: Vec<f64>,
    /// Posterior variance of the latent function, `sigma_f^2 - k^T K^{-1} k >= 0`.
    pub variance: f64,
}

/// An incrementally updated GP. See the module docs for the maintained identities.
///
/// ```
/// use gpmds::gp::{GaussianProcess, GpParams};
/// let params = GpParams { length_scale: 0.5, signal_std: 1.0, noise_std: 0.01 };
/// let mut gp = GaussianProcess::new(2, 1, params).unwrap();
/// gp.add_sample(&[0.0, 0.0], &[1.0]).unwrap();
/// gp.add_sample(&[1.0, 0.0], &[-1.0]).unwrap();
/// let p = gp.predict(&[0.0, 0.0]).unwrap();
/// assert!((p.mean[0] - 1.0).abs() < 0.01 && p.variance < 1e-3);
/// let far = gp.predict(&[9.0, 9.0]).unwrap();
/// assert!(far.mean[0].abs() < 1e-12 && (far.variance - 1.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct GaussianProcess {
    /// See [`GaussianProcess::revision`].
    revision: u64,
    /// The adds since the last other change, oldest first, each going from the previous one's `to`
    /// (at most [`MAX_PUBLISHED_UPDATES`]).
    updates: Vec<RankOneUpdate>,
    input_dim: usize,
    output_dim: usize,
    params: GpParams,
    kernel: SquaredExponential,
    /// Row-major M x D.
    inputs: Vec<f64>,
    /// Row-major M x P.
    targets: Vec<f64>,
    chol: IncrementalCholesky,
    /// Row-major M x (P + 1): `L^{-1} [Y | 1]`.
    z: Vec<f64>,
    /// Row-major M x (P + 1): `K^{-1} [Y | 1]`, canonical or rank-one updated (module docs).
    weights: Vec<f64>,
    /// Ascending lengths at which `weights` were solved canonically for the current leading rows;
    /// always starts with 0 (the empty state is canonical).
    anchors: Vec<usize>,
    cutoff: f64,
    index: CellIndex,
    /// Scratch for the kernel column `k(X, x)` of an add.
    scratch: Vec<f64>,
    /// Scratch for the new factor row `l`, then `u = L^{-T} l`.
    row_scratch: Vec<f64>,
}

/// The weight change of one [`GaussianProcess::add_sample`], `W_new = [W_old - u w^T; w^T]` (module
/// docs), from the state with revision `from` to the one with revision `to`: what a cache of GP means
/// needs to follow the add in O(nodes) instead of recomputing.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RankOneUpdate {
    /// [`GaussianProcess::revision`] before the add.
    pub from: u64,
    /// [`GaussianProcess::revision`] after it.
    pub to: u64,
    /// `u = L^{-T} l`, one value per earlier sample.
    pub u: Vec<f64>,
    /// `w = z / d`, the new sample's weight row (`P + 1` values).
    pub w: Vec<f64>,
}

/// How many of the latest adds a GP keeps published ([`GaussianProcess::updates_since`]).
pub const MAX_PUBLISHED_UPDATES: usize = 16;

/// Revisions are drawn from one counter for every GP in the process, so equal revisions mean equal
/// states even across clones that changed apart.
static NEXT_REVISION: AtomicU64 = AtomicU64::new(1);

fn next_revision() -> u64 {
    NEXT_REVISION.fetch_add(1, Ordering::Relaxed)
}

impl GaussianProcess {
    /// An empty GP with `input_dim` inputs and `output_dim` outputs (both >= 1). Params are checked.
    pub fn new(input_dim: usize, output_dim: usize, params: GpParams) -> Result<Self> {
        if input_dim == 0 || output_dim == 0 {
            return Err(Error::TooFewPoints { what: "GP input/output dimension", needed: 1, got: 0 });
        }
        let params = params.check()?;
        let kernel = params.kernel();
        Ok(Self {
            revision: next_revision(),
            updates: Vec::new(),
            input_dim,
            output_dim,
            params,
            kernel,
            inputs: Vec::new(),
            targets: Vec::new(),
            chol: IncrementalCholesky::new(),
            z: Vec::new(),
            weights: Vec::new(),
            anchors: vec![0],
            cutoff: DEFAULT_CUTOFF,
            index: CellIndex::new(input_dim, kernel.cutoff_radius(DEFAULT_CUTOFF)),
            scratch: Vec::new(),
            row_scratch: Vec::new(),
        })
    }

    /// Identifies the current state: changes with every change of samples, weights, hyperparameters
    /// or cut-off, and is unique in the process (a clone shares it until either changes). O(1).
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// The rank-one weight change that led to the current revision, if the last change was an add
    /// ([`RankOneUpdate::to`] is then [`GaussianProcess::revision`]). O(1).
    pub fn last_update(&self) -> Option<&RankOneUpdate> {
        self.updates.last().filter(|u| u.to == self.revision)
    }

    /// The adds that lead from revision `from` to the current one, oldest first, if only adds happened
    /// since and at most [`MAX_PUBLISHED_UPDATES`] of them (a caller that draws once per frame while a
    /// sample brings several rows, as the funnel's do, follows them all). `None` otherwise. O(k).
    pub fn updates_since(&self, from: u64) -> Option<&[RankOneUpdate]> {
        let start = self.updates.iter().position(|u| u.from == from)?;
        let chain = &self.updates[start..];
        (chain.last()?.to == self.revision).then_some(chain)
    }

    /// A new revision for a change other than an add.
    fn changed(&mut self) {
        self.revision = next_revision();
        self.updates.clear();
    }

    /// Number of training samples M.
    pub fn len(&self) -> usize {
        self.chol.len()
    }

    /// True when there are no training samples.
    pub fn is_empty(&self) -> bool {
        self.chol.is_empty()
    }

    /// Input dimension D.
    pub fn input_dim(&self) -> usize {
        self.input_dim
    }

    /// Output count P.
    pub fn output_dim(&self) -> usize {
        self.output_dim
    }

    /// Current hyperparameters.
    pub fn params(&self) -> GpParams {
        self.params
    }

    /// The kernel built from the current hyperparameters.
    pub fn kernel(&self) -> SquaredExponential {
        self.kernel
    }

    /// Training input `i` (length D).
    pub fn input(&self, i: usize) -> &[f64] {
        &self.inputs[i * self.input_dim..(i + 1) * self.input_dim]
    }

    /// Training target `i` (length P).
    pub fn target(&self, i: usize) -> &[f64] {
        &self.targets[i * self.output_dim..(i + 1) * self.output_dim]
    }

    /// All training inputs, row-major M x D.
    pub fn inputs(&self) -> &[f64] {
        &self.inputs
    }

    /// Weights `K^{-1} [Y | 1]`, row-major M x (P + 1): canonical, or within the drift bound of the
    /// module docs after adds (see [`GaussianProcess::weights_are_canonical`]).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// True when [`GaussianProcess::weights`] are the canonical solve of the current samples (no add
    /// since the last canonical solve). O(1).
    pub fn weights_are_canonical(&self) -> bool {
        self.anchors.last() == Some(&self.len())
    }

    /// Re-solves the weights canonically, `W = L^{-T} Z` by back substitution of all `P + 1` columns,
    /// removing the rank-one drift; returns false (and does nothing) when they already are canonical.
    /// Afterwards the weights are a bitwise function of `(L, Z)`, so two processes fed the same samples
    /// by adds agree bit for bit whatever else their weight history was. O(M^2 (P + 1) / 2).
    pub fn refresh_weights(&mut self) -> bool {
        if self.weights_are_canonical() {
            return false;
        }
        let m = self.len();
        self.solve_weights(m);
        self.anchors.push(m);
        self.changed();
        true
    }

    /// Leave-one-out means, row-major M x P: row `i` is the posterior mean at `x_i` of the GP without
    /// sample `i`, by the identity `y_i - [K^{-1} Y]_i / [K^{-1}]_ii` (exact for canonical weights,
    /// within their drift bound otherwise; the kernel is not cut off here). O(M^3 / 6) for the diagonal
    /// of `K^{-1}` ([`IncrementalCholesky::inverse_diagonal`]), then O(M P).
    pub fn loo_means(&self) -> Vec<f64> {
        let (p, cols) = (self.output_dim, self.cols());
        let diag = self.chol.inverse_diagonal();
        let mut out = Vec::with_capacity(self.len() * p);
        for (i, d) in diag.iter().enumerate() {
            let (y, w) = (&self.targets[i * p..(i + 1) * p], &self.weights[i * cols..i * cols + p]);
            out.extend(y.iter().zip(w).map(|(y, w)| y - w / d));
        }
        out
    }

    /// The Cholesky factor of `K = k(X, X) + sigma_n^2 I`.
    pub fn factor(&self) -> &IncrementalCholesky {
        &self.chol
    }

    fn cols(&self) -> usize {
        self.output_dim + 1
    }

    fn check_input(&self, x: &[f64]) -> Result<()> {
        ensure_len("GP input", x, self.input_dim)?;
        ensure_finite("GP input", x)
    }

    /// Adds one sample `(x, y)`: appends a row to `L` and `Z` (O(M^2 / 2)) and rank-one updates the
    /// weights, `W_new = [W - u w^T; w^T]` with `w = z / d` and `u = L^{-T} l` (O(M^2 / 2 + M P)), see
    /// the module docs for the identity and its drift. About `M^2` multiply-adds in all, amortised O(M)
    /// allocation; never refactors.
    ///
    /// Since `c - l^T l = sigma_n^2 + sigma^2(x) >= sigma_n^2` in exact arithmetic, a computed pivot a
    /// little below `sigma_n^2` is rounding and is lifted to `sigma_n^2` (the documented jitter); one below
    /// `sigma_n^2 / 2` means the factor has lost accuracy and is an [`Error::NotPositiveDefinite`].
    /// On any error the GP is unchanged.
    /// Publishes the change as [`GaussianProcess::last_update`].
    pub fn add_sample(&mut self, x: &[f64], y: &[f64]) -> Result<()> {
        self.push_row(x, y)?;
        let mut l = std::mem::take(&mut self.row_scratch);
        self.append_weights(&mut l);
        let mut update = if self.updates.len() >= MAX_PUBLISHED_UPDATES {
            self.updates.remove(0)
        } else {
            RankOneUpdate::default()
        };
        update.from = self.revision;
        self.revision = next_revision();
        update.to = self.revision;
        update.u.clear();
        update.u.extend_from_slice(&l);
        update.w.clear();
        update.w.extend_from_slice(self.weights.get(l.len() * self.cols()..).unwrap_or_default());
        self.updates.push(update);
        self.row_scratch = l;
        Ok(())
    }

    /// Appends `(x, y)` to the samples, `L` and `Z`, leaving the weights one row short, and leaves the
    /// new row of `L` without its diagonal (`l`, length M) in `row_scratch`. O(M^2 / 2 + M P). On error
    /// nothing changes.
    fn push_row(&mut self, x: &[f64], y: &[f64]) -> Result<()> {
        self.check_input(x)?;
        ensure_len("GP target", y, self.output_dim)?;
        ensure_finite("GP target", y)?;
        let m = self.len();
        let mut a = std::mem::take(&mut self.scratch);
        a.clear();
        a.extend(self.inputs.chunks_exact(self.input_dim).map(|xi| self.kernel.eval(x, xi)));
        let noise_var = self.params.noise_var();
        let c = self.kernel.signal_var + noise_var;
        let mut l = std::mem::take(&mut self.row_scratch);
        l.clear();
        l.resize(m, 0.0);
        let pushed = self.chol.push_row(&a, c, &mut l, noise_var);
        self.scratch = a;
        if let Err(e) = pushed {
            self.row_scratch = l;
            return Err(e);
        }
        let d = self.chol.diag(m);
        let cols = self.cols();
        for (col, rhs) in y.iter().copied().chain([1.0]).enumerate() {
            let s: f64 = l.iter().enumerate().map(|(i, li)| li * self.z[i * cols + col]).sum();
            self.z.push((rhs - s) / d);
        }
        self.inputs.extend_from_slice(x);
        self.targets.extend_from_slice(y);
        self.index.insert(m, x);
        self.row_scratch = l;
        Ok(())
    }

    /// Extends weights for the first `k` rows to the first `k + 1` by the rank-one identity of the module
    /// docs, given `row = L[k][..k]` (overwritten with `u = L_k^{-T} row`). Deterministic: replaying it
    /// on the same `(L, Z)` and weights gives the same bits. O(k^2 / 2 + k P).
    fn append_weights(&mut self, row: &mut [f64]) {
        let k = row.len();
        let cols = self.cols();
        let d = self.chol.diag(k);
        self.chol.back_solve(row);
        self.weights.truncate(k * cols);
        self.weights.extend(self.z[k * cols..(k + 1) * cols].iter().map(|zk| zk / d));
        let (top, new) = self.weights.split_at_mut(k * cols);
        for (w, ui) in top.chunks_exact_mut(cols).zip(row.iter()) {
            for (wc, nc) in w.iter_mut().zip(new.iter()) {
                *wc -= ui * nc;
            }
        }
    }

    /// Removes sample `index`, downdating the factor and re-solving the weights canonically (the rows
    /// from `index` on change, so anchors above it are dropped). O(M^2 P).
    pub fn remove_sample(&mut self, index: usize) -> Result<()> {
        let m = self.len();
        if index >= m {
            return Err(Error::IndexOutOfBounds { index, len: m });
        }
        self.chol.remove(index)?;
        self.changed();
        let (d, p, cols) = (self.input_dim, self.output_dim, self.cols());
        self.inputs.drain(index * d..(index + 1) * d);
        self.targets.drain(index * p..(index + 1) * p);
        self.z.truncate(index * cols);
        for i in index..m - 1 {
            self.z.extend_from_slice(&self.targets[i * p..(i + 1) * p]);
            self.z.push(1.0);
        }
        self.chol.forward_solve_multi_from(&mut self.z, cols, index);
        self.index.rebuild(&self.inputs, d);
        self.anchors.retain(|&a| a <= index);
        self.solve_weights(m - 1);
        if !self.weights_are_canonical() {
            self.anchors.push(m - 1);
        }
        Ok(())
    }

    /// Keeps only the first `len` samples. Exact: the state equals, bit for bit, the one the process had
    /// when it last held `len` samples (right after the `len`-th add, or after the
    /// [`GaussianProcess::refresh_weights`] that followed it). A removal at `j` changes rows `j..`; for
    /// `len > j` there is no such earlier state and the result is the replay below on the new rows.
    ///
    /// Re-solves canonically at the last anchor `a <= len` and replays the rank-one updates of rows
    /// `a..len`: O(a^2 (P + 1) / 2 + (len - a) len^2 / 2). Truncating to a canonical state (`a = len`,
    /// e.g. the end of a stroke, see [`GaussianProcess::refresh_weights`]) is O(len^2 (P + 1) / 2).
    pub fn truncate(&mut self, len: usize) {
        if len >= self.len() {
            return;
        }
        self.changed();
        self.chol.truncate(len);
        self.inputs.truncate(len * self.input_dim);
        self.targets.truncate(len * self.output_dim);
        self.z.truncate(len * self.cols());
        self.index.rebuild(&self.inputs, self.input_dim);
        while self.anchors.last().is_some_and(|&a| a > len) {
            self.anchors.pop();
        }
        let anchor = self.anchors.last().copied().unwrap_or(0);
        self.solve_weights(anchor);
        let mut row = std::mem::take(&mut self.row_scratch);
        for k in anchor..len {
            row.clear();
            row.extend_from_slice(&self.chol.row(k)[..k]);
            self.append_weights(&mut row);
        }
        self.row_scratch = row;
    }

    /// Reserves memory for `additional` more samples, so that the next adds do not reallocate the
    /// O(M^2) factor.
    pub fn reserve(&mut self, additional: usize) {
        self.chol.reserve(additional);
        self.inputs.reserve(additional * self.input_dim);
        self.targets.reserve(additional * self.output_dim);
        self.z.reserve(additional * self.cols());
        self.weights.reserve(additional * self.cols());
    }

    /// Removes every sample.
    pub fn clear(&mut self) {
        self.truncate(0);
    }

    /// Replaces the hyperparameters and refactors from scratch, O(M^3 / 6), then solves the weights
    /// canonically once. Afterwards `L L^T = K + sigma_n^2 I` under the new kernel with the rows in
    /// insertion order, `Z = L^{-1} [Y | 1]`, and the weights are the canonical solve of `(L, Z)` (so
    /// exact truncation keeps working). On error (invalid params, or a failed factorisation) the GP
    /// keeps its previous parameters and state.
    ///
    /// By default (and always on wasm32) the factor is rebuilt row by row at about 3.4e9 multiply-adds
    /// per second natively: the result equals a fresh GP fed the same samples by
    /// [`GaussianProcess::add_sample`] and then [`GaussianProcess::refresh_weights`], bit for bit, and
    /// [`Refactor`] does the same work in bounded steps with the same bits. With the feature
    /// `dense-refactor`, natively, `K + sigma_n^2 I` is factored densely by faer's blocked Cholesky
    /// (3.5-4.4x faster at M = 1000, see BENCHMARKS.md) and the result equals those up to rounding
    /// only (property-tested to `1e-9` relative); a pivot the row-by-row path would lift or reject
    /// sends it to that path, so errors are the same.
    pub fn set_params(&mut self, params: GpParams) -> Result<()> {
        #[cfg(all(feature = "dense-refactor", not(target_arch = "wasm32")))]
        let fresh = dense::refactor(self, params)?;
        #[cfg(not(all(feature = "dense-refactor", not(target_arch = "wasm32"))))]
        let fresh = Refactor::new(self, params)?.finish()?;
        *self = fresh;
        self.changed();
        Ok(())
    }

    /// Sets the relative kernel cut-off `eps` of the fast mean path (`0 < eps < 1`, default
    /// [`DEFAULT_CUTOFF`]). Points farther than `l sqrt(2 ln(1/eps))` are skipped; the mean error is at
    /// most [`GaussianProcess::cutoff_error_bound`]. O(M) to rebuild the spatial index.
    pub fn set_cutoff(&mut self, eps: f64) -> Result<()> {
        if !(eps > 0.0 && eps < 1.0) {
            return Err(Error::OutOfRange { what: "cutoff", value: eps, allowed: "0 < eps < 1" });
        }
        self.cutoff = eps;
        self.index = CellIndex::new(self.input_dim, self.kernel.cutoff_radius(eps));
        self.index.rebuild(&self.inputs, self.input_dim);
        self.changed();
        Ok(())
    }

    /// The relative cut-off in use.
    pub fn cutoff(&self) -> f64 {
        self.cutoff
    }

    /// Upper bound on `|mu_fast(x) - mu(x)|` over all x and outputs (influence column included):
    /// `eps sigma_f^2 max_c sum_i |W_ic|`. O(M P).
    pub fn cutoff_error_bound(&self) -> f64 {
        let cols = self.cols();
        let worst = (0..cols)
            .map(|c| self.weights.iter().skip(c).step_by(cols).map(|w| w.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        self.cutoff * self.kernel.signal_var * worst
    }

    /// Sets the weights of the first `len` rows to their canonical solve `L_len^{-T} Z[..len]`
    /// (bitwise a function of those rows only). O(len^2 (P + 1) / 2).
    fn solve_weights(&mut self, len: usize) {
        let cols = self.cols();
        self.weights.clear();
        self.weights.extend_from_slice(&self.z[..len * cols]);
        self.chol.back_solve_multi(&mut self.weights, cols);
    }

    /// Posterior mean and latent variance at `x`, exact (no cut-off). O(M^2 + M D).
    pub fn predict(&self, x: &[f64]) -> Result<Prediction> {
        self.check_input(x)?;
        let cols = self.cols();
        let mut k: Vec<f64> =
            self.inputs.chunks_exact(self.input_dim).map(|xi| self.kernel.eval(x, xi)).collect();
        let mean = (0..self.output_dim)
            .map(|c| k.iter().enumerate().map(|(i, ki)| ki * self.weights[i * cols + c]).sum())
            .collect();
        self.chol.forward_solve(&mut k);
        let variance = (self.kernel.signal_var - dot(&k, &k)).max(0.0);
        Ok(Prediction { mean, variance })
    }

    /// Fast posterior mean into `mean` (length P), returning the influence `a(x)^T 1`. Uses the kernel
    /// cut-off and the spatial index: O(neighbours * (D + P)), no allocation. Non-finite `x` yields zeros.
    pub fn predict_mean_into(&self, x: &[f64], mean: &mut [f64]) -> Result<f64> {
        ensure_len("GP input", x, self.input_dim)?;
        ensure_len("GP mean output", mean, self.output_dim)?;
        mean.fill(0.0);
        let mut influence = 0.0;
        let cols = self.cols();
        let r2 = self.index.cell() * self.index.cell();
        self.index.for_each_near(x, |i| {
            let d2 = crate::kernel::sq_dist(x, self.input(i));
            if d2 <= r2 {
                let k = self.kernel.from_sq_dist(d2);
                let w = &self.weights[i * cols..(i + 1) * cols];
                for (m, wi) in mean.iter_mut().zip(w) {
                    *m += k * wi;
                }
                influence += k * w[self.output_dim];
            }
        });
        Ok(influence)
    }

    /// Kernel-weighted mean of the training *targets* near `x` (a Nadaraya–Watson average, not the GP
    /// posterior): `mean = sum_i k_i y_i / sum_i k_i` with `k_i = k(x, x_i) / sigma_f^2` over the
    /// training points within the cut-off radius; returns the weight `sum_i k_i` (0 and `mean` all
    /// zeros when no point is that close). Unlike the posterior mean it does not decay towards the zero
    /// prior between or beyond the data, so it tells which values the data *near* `x` hold: the model
    /// uses it to pick consistent angle branches. O(neighbours * (D + P)), no allocation.
    pub fn local_target_mean_into(&self, x: &[f64], mean: &mut [f64]) -> Result<f64> {
        ensure_len("GP input", x, self.input_dim)?;
        ensure_len("GP local mean output", mean, self.output_dim)?;
        mean.fill(0.0);
        let mut weight = 0.0;
        self.for_each_correlated(x, |i, k| {
            for (m, y) in mean.iter_mut().zip(self.target(i)) {
                *m += k * y;
            }
            weight += k;
        });
        if weight > 0.0 {
            mean.iter_mut().for_each(|m| *m /= weight);
        }
        Ok(weight)
    }

    /// The *target envelope* at `x`: per output component `c`,
    /// `lo_c = min(0, min_i k_i y_{i,c})` and `hi_c = max(0, max_i k_i y_{i,c})`, with
    /// `k_i = exp(-|x - x_i|^2 / (2 l^2))` in `(0, 1]` over the training points within the cut-off
    /// radius (both 0 when none is that close). Each target is discounted by its correlation with `x`,
    /// and the prior mean 0 is always inside, so `[lo, hi]` is what the data near `x` can justify: the
    /// whole range of the nearby targets on the data, shrinking continuously to `{0}` away from it
    /// (up to the cut-off, a jump of at most `eps |y|` where a point leaves the radius). The posterior
    /// mean of a nearly interpolating GP (`sigma_n << sigma_f`) with large weights of alternating sign
    /// can leave this interval far beyond the data; the model clamps to it
    /// ([`crate::model::ModelSettings::envelope`]). O(neighbours * (D + P)), no allocation.
    pub fn target_envelope_into(&self, x: &[f64], lo: &mut [f64], hi: &mut [f64]) -> Result<()> {
        ensure_len("GP input", x, self.input_dim)?;
        ensure_len("GP envelope output", lo, self.output_dim)?;
        ensure_len("GP envelope output", hi, self.output_dim)?;
        lo.fill(0.0);
        hi.fill(0.0);
        self.for_each_correlated(x, |i, k| {
            for ((l, h), y) in lo.iter_mut().zip(hi.iter_mut()).zip(self.target(i)) {
                let v = k * y;
                *l = l.min(v);
                *h = h.max(v);
            }
        });
        Ok(())
    }

    /// Calls `f(i, k_i)` for each training point `i` within the cut-off radius of `x`, with
    /// `k_i = exp(-|x - x_i|^2 / (2 l^2))` in `(0, 1]` its kernel correlation with `x` (the kernel
    /// over `sigma_f^2`). O(neighbours * D).
    fn for_each_correlated(&self, x: &[f64], mut f: impl FnMut(usize, f64)) {
        let r2 = self.index.cell() * self.index.cell();
        let scale = self.kernel.exponent_scale();
        self.index.for_each_near(x, |i| {
            let d2 = crate::kernel::sq_dist(x, self.input(i));
            if d2 <= r2 {
                f(i, (d2 * scale).exp());
            }
        });
    }

    /// Exact predictions at many points (row-major N x D). O(N M^2).
    pub fn predict_batch(&self, xs: &[f64]) -> Result<Vec<Prediction>> {
        if !xs.len().is_multiple_of(self.input_dim) {
            return Err(Error::DimensionMismatch {
                what: "GP batch input",
                expected: xs.len().div_ceil(self.input_dim) * self.input_dim,
                got: xs.len(),
            });
        }
        xs.chunks_exact(self.input_dim).map(|x| self.predict(x)).collect()
    }
}

/// True when [`GaussianProcess::set_params`] is the row-by-row refactor (then bitwise [`Refactor`]'s):
/// always on wasm32, and natively without the feature `dense-refactor`.
#[cfg(test)]
pub(crate) const SET_PARAMS_IS_ROW_BY_ROW: bool =
    !cfg!(all(feature = "dense-refactor", not(target_arch = "wasm32")));

/// Asserts `a` equals `b` as a refactor by [`GaussianProcess::set_params`] may: bit for bit when it is
/// the row-by-row one ([`SET_PARAMS_IS_ROW_BY_ROW`]), else within `1e-9` of `max |b|` entry by entry.
#[cfg(test)]
#[track_caller]
pub(crate) fn assert_refactor_eq(a: &[f64], b: &[f64]) {
    if SET_PARAMS_IS_ROW_BY_ROW {
        assert_eq!(a, b);
        return;
    }
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(f64::MIN_POSITIVE, |s, v| s.max(v.abs()));
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() <= 1e-9 * scale, "entry {i}: {x} vs {y} (max |b| {scale})");
    }
}

#[cfg(test)]
mod tests;
