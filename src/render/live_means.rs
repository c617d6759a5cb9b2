//! The GP means on the render grid, kept in step with a growing model by rank-one updates.
//!
//! One added sample changes the GP weights by a rank-one term, `W_new = [W - u w^T; w^T]` (see
//! [`crate::gp`]), so the grid of means changes by `w_c (k(x, x_new) - sum_i u_i k(x, x_i))` in every
//! column `c`: one accumulated column instead of `P + 1` ([`GridMeans::add_rank_one`]). While a stroke is
//! drawn, almost every model change is one such add, and the grid follows at about a third of the cost
//! of recomputing it. Anything else (removals, several adds, new hyperparameters) recomputes the grid.

use crate::gp::{GaussianProcess, GpParams, GridFactors, GridMeans};

/// Rank-one updates in a row before the grid is recomputed from scratch, to bound the rounding and
/// cut-off error that updates add up (each is bounded as in [`GridMeans::add_rank_one`]). Measured on
/// the drawing bench's stroke (176 updates from M = 1073): at most 1.0e-11 from a fresh grid in phi,
/// kappa or the influence.
const MAX_UPDATES: usize = 256;
/// Largest relative residual of the weight change off its rank-one fit that counts as rank one
/// (rounding of the weight update is ~1e-14 relative; anything larger is not a single add).
const RANK_ONE_TOLERANCE: f64 = 1e-10;

/// How [`LiveMeans::follow`] brought the means up to date.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Followed {
    /// The GP's samples and weights are the ones the means were computed for.
    Unchanged,
    /// One added sample, applied as a rank-one update.
    RankOne,
    /// Recomputed from scratch.
    Recomputed,
}

/// GP means on a fixed grid plus what they were computed for.
#[derive(Debug, Clone)]
pub struct LiveMeans {
    means: GridMeans,
    inputs: Vec<f64>,
    weights: Vec<f64>,
    params: GpParams,
    cutoff: f64,
    updates: usize,
    /// Kernel factors of the points on this grid, reused by every rank-one update.
    factors: GridFactors,
}

impl LiveMeans {
    /// Means of `gp` on the grid (see [`GaussianProcess::grid_means`]); `None` when the grid is refused.
    pub fn compute(
        gp: &GaussianProcess,
        origin: [f64; 2],
        step: [f64; 2],
        nx: usize,
        ny: usize,
    ) -> Option<Self> {
        let means = gp.grid_means(origin, step, nx, ny).ok()?;
        Some(Self::of(gp, means))
    }

    fn of(gp: &GaussianProcess, means: GridMeans) -> Self {
        Self {
            means,
            inputs: gp.inputs().to_vec(),
            weights: gp.weights().to_vec(),
            params: gp.params(),
            cutoff: gp.cutoff(),
            updates: 0,
            factors: GridFactors::default(),
        }
    }

    /// The means.
    pub fn means(&self) -> &GridMeans {
        &self.means
    }

    /// Brings the means up to `gp`'s current state: a rank-one update when `gp` is the old one plus
    /// one sample (same hyperparameters, same earlier samples, weight change of rank one), else a
    /// recompute; `None` (and the old state kept) when the recompute is refused. O(M) checks, then
    /// [`GridMeans::add_rank_one`] or [`GaussianProcess::grid_means`].
    pub fn follow(&mut self, gp: &GaussianProcess) -> Option<Followed> {
        let same_setup = gp.params() == self.params && gp.cutoff() == self.cutoff;
        let old = self.inputs.len();
        if same_setup && gp.inputs() == self.inputs.as_slice() && gp.weights() == self.weights.as_slice() {
            return Some(Followed::Unchanged);
        }
        let grown_by_one = same_setup
            && gp.inputs().len() == old + 2
            && gp.inputs().get(..old) == Some(self.inputs.as_slice())
            && self.updates < MAX_UPDATES;
        if grown_by_one && let Some(coeffs) = self.rank_one_coefficients(gp) {
            let cols = self.means.columns.len();
            let w = gp.weights().get(gp.weights().len() - cols..)?.to_vec();
            if self.means.add_rank_one_cached(&mut self.factors, gp, &coeffs, &w).is_ok() {
                self.inputs.extend_from_slice(gp.input(gp.len() - 1));
                self.weights.clear();
                self.weights.extend_from_slice(gp.weights());
                self.updates += 1;
                return Some(Followed::RankOne);
            }
        }
        let m = &self.means;
        let means = gp.grid_means(m.origin, m.step, m.nx, m.ny).ok()?;
        // The factors stay valid for the earlier samples only while the samples are extended.
        let extended = gp.inputs().get(..old) == Some(self.inputs.as_slice());
        let factors = if extended { std::mem::take(&mut self.factors) } else { GridFactors::default() };
        *self = Self { factors, ..Self::of(gp, means) };
        Some(Followed::Recomputed)
    }

    /// Coefficients `a` with `W_new = W_old + a w^T` (`w` the new sample's weight row, `a_new = 1`), by
    /// a least-squares fit of each old row's change onto `w`; `None` unless the fit is exact to
    /// [`RANK_ONE_TOLERANCE`]. O(M (P + 1)).
    fn rank_one_coefficients(&self, gp: &GaussianProcess) -> Option<Vec<f64>> {
        let cols = self.means.columns.len();
        let (new, old) = (gp.weights(), &self.weights);
        let m_old = old.len() / cols;
        let w = new.get(m_old * cols..(m_old + 1) * cols)?;
        let ww: f64 = w.iter().map(|v| v * v).sum();
        if !(ww > 0.0 && ww.is_finite()) {
            return None;
        }
        let mut coeffs = Vec::with_capacity(m_old + 1);
        let (mut residual, mut scale) = (0.0f64, 0.0f64);
        for (row_new, row_old) in new.chunks_exact(cols).zip(old.chunks_exact(cols)) {
            let change = || row_new.iter().zip(row_old).map(|(a, b)| a - b);
            let a = change().zip(w).map(|(x, y)| x * y).sum::<f64>() / ww;
            for (x, y) in change().zip(w) {
                residual = residual.max((x - a * y).abs());
                scale = scale.max(x.abs());
            }
            coeffs.push(a);
        }
        coeffs.push(1.0);
        (residual <= RANK_ONE_TOLERANCE * scale.max(f64::MIN_POSITIVE)).then_some(coeffs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gp_with(n: usize) -> GaussianProcess {
        let params = GpParams { length_scale: 0.2, signal_std: 1.0, noise_std: 0.05 };
        let mut gp = GaussianProcess::new(2, 2, params).unwrap();
        for k in 0..n {
            let t = k as f64 * 0.21;
            gp.add_sample(&[0.8 * t.cos(), 0.6 * t.sin()], &[t.sin(), 0.2]).unwrap();
        }
        gp
    }

    fn max_diff(a: &GridMeans, b: &GridMeans) -> f64 {
        a.columns
            .iter()
            .zip(&b.columns)
            .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
            .fold(0.0, f64::max)
    }

    #[test]
    fn adds_follow_by_rank_one_updates_and_match_a_fresh_grid() {
        let mut gp = gp_with(60);
        let (origin, step) = ([-1.0, -1.0], [0.05, 0.05]);
        let mut live = LiveMeans::compute(&gp, origin, step, 41, 41).unwrap();
        assert_eq!(live.follow(&gp), Some(Followed::Unchanged));
        for k in 0..10 {
            let x = [-0.5 + 0.1 * f64::from(k), 0.1];
            gp.add_sample(&x, &[0.5, -0.3]).unwrap();
            assert_eq!(live.follow(&gp), Some(Followed::RankOne));
        }
        let fresh = gp.grid_means(origin, step, 41, 41).unwrap();
        assert!(max_diff(live.means(), &fresh) < 1e-9, "{}", max_diff(live.means(), &fresh));
        // Two adds at once, a removal, new hyperparameters: recomputed, and exact.
        gp.add_sample(&[0.3, 0.3], &[0.1, 0.1]).unwrap();
        gp.add_sample(&[0.35, 0.3], &[0.1, 0.1]).unwrap();
        assert_eq!(live.follow(&gp), Some(Followed::Recomputed));
        gp.remove_sample(3).unwrap();
        assert_eq!(live.follow(&gp), Some(Followed::Recomputed));
        gp.set_params(GpParams { length_scale: 0.3, signal_std: 1.0, noise_std: 0.05 }).unwrap();
        assert_eq!(live.follow(&gp), Some(Followed::Recomputed));
        assert_eq!(max_diff(live.means(), &gp.grid_means(origin, step, 41, 41).unwrap()), 0.0);
    }

    #[test]
    fn long_runs_of_adds_are_recomputed_now_and_then() {
        let mut gp = gp_with(20);
        let mut live = LiveMeans::compute(&gp, [-1.0, -1.0], [0.1, 0.1], 21, 21).unwrap();
        let mut recomputed = 0;
        for k in 0..(2 * MAX_UPDATES + 2) {
            gp.add_sample(&[-0.9 + 0.027 * k as f64, -0.5], &[0.2, 0.0]).unwrap();
            recomputed += usize::from(live.follow(&gp) == Some(Followed::Recomputed));
        }
        assert_eq!(recomputed, 2);
    }
}
