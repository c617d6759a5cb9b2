//! Changing the GP hyperparameters of a large model without blocking: a preview from a thinned subset
//! of the training points, at once, and the exact refactor in bounded steps.
//!
//! [`GpMds::set_settings`] refactors all `M` training points at once, O(M^3 / 6): about 45 ms at
//! M = 1000 natively and several times that in the browser, too slow for a slider dragged at 60 Hz.
//! Interactive callers instead
//! 1. show [`GpMds::preview_gp_params`]: the same model with a GP over at most `max_points` training
//!    points kept one per cell of a grid (cell side `l / 4` under the new `l`, grown by 1.25x until
//!    few enough cells are occupied), O(M + m^3 / 6) for the `m` points kept;
//! 2. step a [`GpParamsJob`] (a [`Refactor`] of every point) a few milliseconds per frame;
//! 3. apply it with [`GpMds::finish_gp_params`], which gives exactly the model `set_settings` would
//!    have (bit for bit; to rounding natively with the feature `dense-refactor`, whose `set_settings`
//!    factors densely) if the model did not change in between, and refuses a stale job otherwise.

use std::collections::HashSet;

use super::{GpMds, ModelSettings};
use crate::error::{Error, Result};
use crate::gp::{GaussianProcess, GpParams, Refactor};

/// An exact hyperparameter change in progress (see the module docs).
#[derive(Debug, Clone)]
pub struct GpParamsJob {
    refactor: Refactor,
    /// [`GpMds::revision`] of the model the job was started from.
    revision: u64,
}

impl GpParamsJob {
    /// Factors about `work` more multiply-adds' worth of rows (see [`Refactor::step`]); true when
    /// every row is done. Errors: a failed factorisation.
    pub fn step(&mut self, work: f64) -> Result<bool> {
        self.refactor.step(work)
    }

    /// Rows factored and rows in all.
    pub fn progress(&self) -> (usize, usize) {
        (self.refactor.done(), self.refactor.total())
    }

    /// Multiply-adds left, the final weight solve included.
    pub fn remaining_work(&self) -> f64 {
        self.refactor.remaining_work()
    }

    /// The hyperparameters being applied.
    pub fn params(&self) -> GpParams {
        self.refactor.params()
    }

    /// The revision of the model the job belongs to.
    pub fn revision(&self) -> u64 {
        self.revision
    }
}

impl GpMds {
    /// Starts an exact change of the GP hyperparameters (checked together with the other settings).
    /// O(M (D + P)).
    pub fn begin_gp_params(&self, params: GpParams) -> Result<GpParamsJob> {
        ModelSettings { gp: params, ..self.settings }.check()?;
        Ok(GpParamsJob { refactor: Refactor::new(&self.gp, params)?, revision: self.revision })
    }

    /// Applies a finished (or unfinished: the rest is done now) job. Returns `Ok(false)` and changes
    /// nothing if the model changed since the job started (its training points may differ); then
    /// start a new one. Errors: a failed factorisation (nothing changes).
    pub fn finish_gp_params(&mut self, job: GpParamsJob) -> Result<bool> {
        if job.revision != self.revision {
            return Ok(false);
        }
        let settings = ModelSettings { gp: job.params(), ..self.settings }.check()?;
        self.gp = job.refactor.finish()?;
        self.settings = settings;
        self.bump();
        Ok(true)
    }

    /// This model under the hyperparameters `params`, its GP refitted on at most `max_points` training
    /// points spread over the data (module docs), for display while the exact refactor runs. With
    /// `M <= max_points` every point is kept and the preview is exact. Its revision is this model's
    /// plus one. Errors: invalid params, `max_points = 0`.
    pub fn preview_gp_params(&self, params: GpParams, max_points: usize) -> Result<Self> {
        let settings = ModelSettings { gp: params, ..self.settings }.check()?;
        if max_points == 0 {
            return Err(Error::TooFewPoints { what: "preview points", needed: 1, got: 0 });
        }
        let keep = spread_subset(&self.gp, 0.25 * params.length_scale, max_points);
        let mut gp = GaussianProcess::new(self.gp.input_dim(), self.gp.output_dim(), params)?;
        gp.set_cutoff(self.gp.cutoff())?;
        gp.reserve(keep.len());
        for &i in &keep {
            gp.add_sample(self.gp.input(i), self.gp.target(i))?;
        }
        gp.refresh_weights();
        Ok(Self {
            base: self.base.clone(),
            settings,
            modulation: self.modulation,
            gp,
            ages: keep.iter().map(|&i| self.ages[i]).collect(),
            next_age: self.next_age,
            strokes: keep.iter().map(|&i| self.strokes[i]).collect(),
            stroke: self.stroke,
            stroke_speed: self.stroke_speed,
            stroke_moving: self.stroke_moving,
            recent: self.recent.clone(),
            revision: self.revision.wrapping_add(1),
        })
    }
}

impl GpMds {
    /// This model's corrections over another original system of the same dimension: the same GP
    /// (targets as learned against the current base) modulating `base`. A preview while the history is
    /// replayed over `base`, which re-derives the targets; it differs from that result where the two
    /// bases' directions or speeds differ at the data. Revision: this model's plus one. Errors: a base
    /// of another dimension. O(M^2) to copy the factor.
    pub fn preview_base(&self, base: crate::dynamics::BaseDynamics) -> Result<Self> {
        use crate::dynamics::Dynamics as _;
        if base.dim() != self.base.dim() {
            return Err(Error::DimensionMismatch {
                what: "preview base",
                expected: self.base.dim(),
                got: base.dim(),
            });
        }
        let mut preview = self.clone();
        preview.base = base;
        preview.revision = self.revision.wrapping_add(1);
        Ok(preview)
    }
}

/// Indices (ascending) of at most `max_points` training points, the first one in each occupied cell of
/// a grid of side `cell` (grown by 1.25x until few enough cells are occupied). All points if
/// `M <= max_points`. O(M) per grid tried.
fn spread_subset(gp: &GaussianProcess, cell: f64, max_points: usize) -> Vec<usize> {
    let m = gp.len();
    if m <= max_points {
        return (0..m).collect();
    }
    let mut side = cell.max(f64::MIN_POSITIVE);
    loop {
        let mut seen = HashSet::with_capacity(2 * max_points);
        let mut keep = Vec::with_capacity(max_points);
        for i in 0..m {
            let key: Vec<i64> = gp.input(i).iter().map(|c| (c / side).floor() as i64).collect();
            if seen.insert(key) {
                keep.push(i);
                if keep.len() > max_points {
                    break;
                }
            }
        }
        if keep.len() <= max_points || !side.is_finite() {
            keep.truncate(max_points);
            return keep;
        }
        side *= 1.25;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{Dynamics as _, LinearDynamics};
    use crate::gp::assert_refactor_eq;

    fn linear() -> crate::dynamics::BaseDynamics {
        crate::dynamics::BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap())
    }

    /// `n` training points on three curved strokes over [-1, 1]^2, smooth targets, l = 0.15.
    fn model(n: usize) -> GpMds {
        let settings = ModelSettings {
            gp: GpParams { length_scale: 0.15, signal_std: 1.0, noise_std: 0.05 },
            ..ModelSettings::default()
        };
        let mut m = GpMds::new(linear(), settings).unwrap();
        for i in 0..n {
            let s = i as f64 / n as f64;
            let (k, t) = ((3.0 * s).floor(), (3.0 * s).fract());
            let x = [-0.9 + 1.8 * t, -0.6 + 0.6 * k + 0.25 * (6.0 * t).sin()];
            m.begin_stroke();
            m.insert_trained(&x, &[0.8 * (2.0 * x[0]).sin(), 0.3 * (3.0 * x[1]).cos()]).unwrap();
        }
        m
    }

    fn grid() -> impl Iterator<Item = [f64; 2]> {
        (0..41).flat_map(|j| (0..41).map(move |i| [-1.0 + 0.05 * f64::from(i), -1.0 + 0.05 * f64::from(j)]))
    }

    #[test]
    fn a_stepped_job_gives_the_model_set_settings_gives() {
        let m = model(300);
        let new = GpParams { length_scale: 0.3, ..m.settings().gp };
        let mut direct = m.clone();
        direct.set_settings(ModelSettings { gp: new, ..*m.settings() }).unwrap();
        let mut stepped = m.clone();
        let mut job = stepped.begin_gp_params(new).unwrap();
        let mut steps = 0;
        while !job.step(2.0e5).unwrap() {
            steps += 1;
        }
        assert!(steps > 10, "a small budget takes many steps ({steps})");
        assert_eq!(job.progress(), (300, 300));
        assert!(stepped.finish_gp_params(job).unwrap());
        assert_eq!(stepped.settings(), direct.settings());
        assert_refactor_eq(&stepped.gp().factor().to_dense(), &direct.gp().factor().to_dense());
        assert_refactor_eq(stepped.gp().weights(), direct.gp().weights());
        assert_ne!(stepped.revision(), m.revision());
        let (a, b): (Vec<_>, Vec<_>) = grid().map(|x| (stepped.velocity(&x), direct.velocity(&x))).unzip();
        assert_refactor_eq(&a.concat(), &b.concat());
    }

    #[test]
    fn a_stale_job_is_refused_and_changes_nothing() {
        let mut m = model(50);
        let job = m.begin_gp_params(GpParams { length_scale: 0.4, ..m.settings().gp }).unwrap();
        m.insert_trained(&[0.5, 0.5], &[0.3, 0.0]).unwrap();
        let before = m.clone();
        assert!(!m.finish_gp_params(job).unwrap());
        assert_eq!(m.settings(), before.settings());
        assert_eq!(m.revision(), before.revision());
        assert_eq!(m.gp().weights(), before.gp().weights());
        let bad = GpParams { length_scale: -1.0, ..m.settings().gp };
        assert!(m.begin_gp_params(bad).is_err());
        assert!(m.preview_gp_params(bad, 100).is_err());
        assert!(m.preview_gp_params(m.settings().gp, 0).is_err());
    }

    #[test]
    fn a_base_preview_keeps_the_corrections_over_the_new_flow() {
        let m = model(80);
        let faster =
            crate::dynamics::BaseDynamics::Linear(LinearDynamics::planar(2.0, 0.0, [0.0, 0.0]).unwrap());
        let preview = m.preview_base(faster.clone()).unwrap();
        assert_eq!(preview.gp().weights(), m.gp().weights());
        assert_ne!(preview.revision(), m.revision());
        for x in [[0.3, 0.2], [-0.5, 0.4], [2.5, 2.5]] {
            let (old, new) = (m.velocity(&x), preview.velocity(&x));
            assert!((new[0] - 2.0 * old[0]).abs() < 1e-12 && (new[1] - 2.0 * old[1]).abs() < 1e-12, "{x:?}");
        }
        let three = crate::dynamics::BaseDynamics::Linear(
            LinearDynamics::new(vec![-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0], vec![0.0; 3]).unwrap(),
        );
        assert!(m.preview_base(three).is_err());
    }

    #[test]
    fn a_preview_of_a_small_model_is_exact() {
        let m = model(120);
        let new = GpParams { length_scale: 0.25, ..m.settings().gp };
        let preview = m.preview_gp_params(new, 200).unwrap();
        let mut exact = m.clone();
        exact.set_settings(ModelSettings { gp: new, ..*m.settings() }).unwrap();
        assert_eq!(preview.len(), 120);
        let (a, b): (Vec<_>, Vec<_>) = grid().map(|x| (preview.velocity(&x), exact.velocity(&x))).unzip();
        assert_refactor_eq(&a.concat(), &b.concat());
    }

    /// The preview's error against the exact model on a 41 x 41 grid, for M = 1200 and 256 kept
    /// points: `(max, mean)` of `|phi_preview - phi_exact|` (rad) over the nodes.
    fn preview_error(length_scale: f64) -> (f64, f64, usize) {
        let m = model(1200);
        let new = GpParams { length_scale, ..m.settings().gp };
        let preview = m.preview_gp_params(new, 256).unwrap();
        let mut exact = m.clone();
        exact.set_settings(ModelSettings { gp: new, ..*m.settings() }).unwrap();
        let (mut max, mut sum, mut n) = (0.0f64, 0.0, 0.0);
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        for x in grid() {
            preview.theta_at(&x, &mut a).unwrap();
            exact.theta_at(&x, &mut b).unwrap();
            let e = (a[0] - b[0]).abs();
            max = max.max(e);
            sum += e;
            n += 1.0;
        }
        (max, sum / n, preview.len())
    }

    #[test]
    fn a_preview_of_a_large_model_keeps_at_most_its_points_and_follows_the_exact_field() {
        for (l, max_bound, mean_bound) in [(0.05, 0.4, 0.005), (0.15, 0.1, 0.005), (0.4, 0.1, 0.01)] {
            let (max, mean, kept) = preview_error(l);
            eprintln!("preview l = {l}: {kept} points, |dphi| max {max:.2e} mean {mean:.2e} rad");
            assert!((40..=256).contains(&kept), "l = {l}: {kept} points");
            assert!(max < max_bound && mean < mean_bound, "l = {l}: max {max}, mean {mean}");
        }
    }
}
