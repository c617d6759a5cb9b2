//! The GP means on the render grid, kept in step with a growing model by the GP's published updates.
//!
//! One added sample changes the GP weights by a rank-one term, `W_new = [W - u w^T; w^T]`, which the GP
//! publishes with its revisions ([`GaussianProcess::last_update`]); the grid of means then changes by
//! `w_c (k(x, x_new) - sum_i u_i k(x, x_i))` in every column `c`: one accumulated column instead of
//! `P + 1` ([`GridMeans::add_rank_one`]). While a stroke is drawn, almost every model change is one such
//! add, and the grid follows at about a third of the cost of recomputing it. Anything else (removals,
//! several adds, new hyperparameters, a re-solve) recomputes the grid.

use crate::gp::{GaussianProcess, GridFactors, GridMeans};

/// Rank-one updates in a row before the grid is recomputed from scratch, to bound the rounding and
/// cut-off error that updates add up (each is bounded as in [`GridMeans::add_rank_one`]). Measured on
/// the drawing bench's stroke (176 updates from M = 1073): at most 1.0e-11 from a fresh grid in phi,
/// kappa or the influence.
const MAX_UPDATES: usize = 256;

/// How [`LiveMeans::follow`] brought the means up to date.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Followed {
    /// The GP is at the revision the means were computed for.
    Unchanged,
    /// One added sample, applied as a rank-one update.
    RankOne,
    /// Recomputed from scratch.
    Recomputed,
}

/// GP means on a fixed grid plus the GP revision they are for.
#[derive(Debug, Clone)]
pub struct LiveMeans {
    means: GridMeans,
    revision: u64,
    /// The GP's inputs at that revision: the kernel factors below stay valid while they are extended.
    inputs: Vec<f64>,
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
        Some(Self::of(gp, means, GridFactors::default()))
    }

    fn of(gp: &GaussianProcess, means: GridMeans, factors: GridFactors) -> Self {
        Self { means, revision: gp.revision(), inputs: gp.inputs().to_vec(), updates: 0, factors }
    }

    /// The means.
    pub fn means(&self) -> &GridMeans {
        &self.means
    }

    /// Brings the means up to `gp`'s revision: the published rank-one update when `gp` is one add past
    /// the means' revision, else a recompute; `None` (and the old state kept) when the recompute is
    /// refused. O(1) to decide, then [`GridMeans::add_rank_one`] or [`GaussianProcess::grid_means`].
    pub fn follow(&mut self, gp: &GaussianProcess) -> Option<Followed> {
        if gp.revision() == self.revision {
            return Some(Followed::Unchanged);
        }
        if let Some(update) = gp.last_update().filter(|u| u.from == self.revision)
            && self.updates < MAX_UPDATES
        {
            let coeffs: Vec<f64> = update.u.iter().map(|u| -u).chain([1.0]).collect();
            if self.means.add_rank_one_cached(&mut self.factors, gp, &coeffs, &update.w).is_ok() {
                self.revision = gp.revision();
                self.inputs.extend_from_slice(gp.input(gp.len() - 1));
                self.updates += 1;
                return Some(Followed::RankOne);
            }
        }
        let m = &self.means;
        let means = gp.grid_means(m.origin, m.step, m.nx, m.ny).ok()?;
        let extended = gp.inputs().get(..self.inputs.len()) == Some(self.inputs.as_slice());
        let factors = if extended { std::mem::take(&mut self.factors) } else { GridFactors::default() };
        *self = Self::of(gp, means, factors);
        Some(Followed::Recomputed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::GpParams;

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

#[cfg(test)]
mod model_tests {
    use super::*;
    use crate::dynamics::{BaseDynamics, LinearDynamics};
    use crate::model::{GpMds, ModelSettings};

    #[test]
    fn a_model_drawing_a_stroke_publishes_one_rank_one_update_per_selected_sample() {
        let base = BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.3, [0.0, 0.0]).unwrap());
        let mut m = GpMds::new(base, ModelSettings::default()).unwrap();
        m.offer(&[-0.5, 0.6], &[0.0, 0.8]).unwrap();
        let mut live = LiveMeans::compute(m.gp(), [-1.0, -1.0], [0.05, 0.05], 41, 41).unwrap();
        m.begin_stroke();
        let mut rank_one = 0;
        for k in 1..30 {
            let before = m.len();
            m.offer(&[-0.5 + 0.03 * f64::from(k), 0.6], &[0.0, 0.8]).unwrap();
            let followed = live.follow(m.gp());
            if m.len() == before + 1 {
                assert_eq!(followed, Some(Followed::RankOne));
                rank_one += 1;
            } else {
                assert_eq!(followed, Some(Followed::Unchanged));
            }
        }
        assert!(rank_one > 3, "{rank_one}");
        m.end_stroke();
        assert_eq!(live.follow(m.gp()), Some(Followed::Recomputed), "the stroke's canonical re-solve");
    }
}
