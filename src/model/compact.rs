//! Compaction: the seed's selection criterion run backwards over the rows a model already holds.
//!
//! The seed judges each sample once, against the model of its moment, so a row that later rows made
//! redundant stays. A row whose target the model *without it* predicts within `J1_max` and `J2_max` (the
//! GP's leave-one-out mean at its input, [`crate::gp::GaussianProcess::loo_means`], judged exactly as
//! [`GpMds::offer`] judges a sample) would not be selected if it were offered now; [`GpMds::compact`]
//! removes such rows, or with a tolerance below 1 only those predicted within that fraction of the
//! thresholds. On LASA over SEDS (speed-learning) it takes the mean rows from 36% to 21% of the samples
//! at tolerance 1 and to 31% at 0.5, for the same mean DTWD, but it gives back the direction error on
//! the shapes where GP-MDS was only just below SEDS's, so `gpmds-eval` keeps it off by default
//! (EVALUATION.md, "Compaction").

use super::GpMds;
use crate::error::{Error, Result};

/// Rounds of [`GpMds::compact`] at most (each removes at least one row, so this only bounds the work).
const MAX_ROUNDS: usize = 64;

/// Errors unless `tolerance` is a valid [`GpMds::compact`] tolerance, in `(0, 1]`. O(1).
pub fn check_tolerance(tolerance: f64) -> Result<f64> {
    if tolerance > 0.0 && tolerance <= 1.0 {
        return Ok(tolerance);
    }
    Err(Error::OutOfRange { what: "compaction tolerance", value: tolerance, allowed: "0 < tolerance <= 1" })
}

impl GpMds {
    /// Removes the rows that the model without them predicts well (module docs); returns how many.
    ///
    /// A row's score is the larger of `J1 / J1_max` and `J2 / J2_max` of its leave-one-out errors
    /// (a test that is off counts 0); rows the selection would not accept and that score below
    /// `tolerance` are removable (`tolerance` in `(0, 1]`: 1 is the seed's criterion, 0.5 asks for half
    /// the thresholds). In rounds: the scores of every row against the current model; the removable
    /// rows, best predicted first, each removed unless a row removed in the same round lies within one
    /// length scale of it (their leave-one-out means counted on each other); until a round removes
    /// nothing. Nothing is removed when both tests are off. The weights end canonical (each removal
    /// re-solves them). Errors: [`crate::Error::OutOfRange`] for a `tolerance` outside `(0, 1]`, and
    /// nothing changes. Cost per round O(M^3 / 6) for the leave-one-out means plus O(M^2 (P + 1)) per
    /// removed row.
    pub fn compact(&mut self, tolerance: f64) -> Result<usize> {
        check_tolerance(tolerance)?;
        let selection = self.settings.selection;
        if selection.j1_max.is_none() && selection.j2_max.is_none() {
            return Ok(0);
        }
        let n = self.modulation.theta_len();
        let score = |e: f64, max: Option<f64>| max.map_or(0.0, |m| e / m.max(f64::MIN_POSITIVE));
        let separation2 = self.settings.gp.length_scale.powi(2);
        let mut removed = 0;
        for _ in 0..MAX_ROUNDS {
            let loo = self.gp.loo_means();
            let mut candidates = Vec::new();
            for i in 0..self.gp.len() {
                let (j1, j2) = self.errors_against(self.gp.target(i), &loo[i * n..(i + 1) * n])?;
                let s = score(j1, selection.j1_max).max(score(j2, selection.j2_max));
                if !selection.judge(j1, j2).accepts() && s < tolerance {
                    candidates.push((s, i));
                }
            }
            candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut chosen: Vec<usize> = Vec::new();
            for &(_, i) in &candidates {
                let x = self.gp.input(i);
                if chosen.iter().all(|&j| crate::kernel::sq_dist(x, self.gp.input(j)) > separation2) {
                    chosen.push(i);
                }
            }
            if chosen.is_empty() {
                break;
            }
            chosen.sort_unstable_by(|a, b| b.cmp(a));
            for &i in &chosen {
                self.remove_point(i)?;
            }
            removed += chosen.len();
        }
        Ok(removed)
    }
}

#[cfg(test)]
mod tests {
    use crate::dynamics::{BaseDynamics, Dynamics, LinearDynamics};
    use crate::model::{GpMds, ModelSettings};
    use crate::selection::SelectionParams;

    fn linear() -> BaseDynamics {
        BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap())
    }

    /// Two passes of one bending stroke, the second 0.02 beside the first: the second pass adds rows
    /// where the first's neighbours already predict it.
    fn trained() -> GpMds {
        let gp = crate::gp::GpParams { length_scale: 0.15, signal_std: 1.0, noise_std: 0.05 };
        let settings = ModelSettings { gp, ..ModelSettings::default() };
        let mut model = GpMds::new(linear(), settings).unwrap();
        for (pass, offset) in [(0, 0.0), (1, 0.02)] {
            model.begin_stroke();
            for k in 0..60 {
                let t = f64::from(k) / 59.0;
                let x = [1.2 - 1.6 * t, 0.6 + offset + 0.3 * (5.0 * t).sin()];
                let a = 0.8 * (4.0 * t + f64::from(pass)).sin();
                let f = model.base().velocity(&x);
                let v = [a.cos() * f[0] - a.sin() * f[1], a.sin() * f[0] + a.cos() * f[1]];
                let _ = model.offer(&x, &[0.9 * v[0], 0.9 * v[1]]).unwrap();
            }
        }
        model.end_stroke();
        model
    }

    #[test]
    fn compaction_removes_rows_the_rest_predicts_and_keeps_the_flow_within_the_thresholds() {
        let before = trained();
        let mut after = before.clone();
        let removed = after.compact(1.0).unwrap();
        assert!(removed > 0, "the second pass left redundant rows");
        assert_eq!(after.len() + removed, before.len());
        // Every row still held is one the rest would not predict well; every removed row's target is
        // predicted by the compacted model within the thresholds (up to the neighbours removed with it).
        let loo = after.gp().loo_means();
        let sel = after.settings().selection;
        for i in 0..after.len() {
            let (t, p) = (after.gp().target(i), &loo[2 * i..2 * i + 2]);
            let j1 = (t[1] - p[1]).abs() / (1.0 + t[1]);
            let j2 = crate::modulation::angle_error(t[0], p[0]);
            assert!(sel.judge(j1, j2).accepts(), "row {i} is redundant after compaction: {j1} {j2}");
        }
        for i in 0..before.len() {
            let (x, t) = (before.gp().input(i), before.gp().target(i));
            let p = after.gp().predict(x).unwrap().mean;
            let j2 = crate::modulation::angle_error(t[0], p[0]);
            assert!(j2 < 2.0 * sel.j2_max.unwrap(), "row {i}: the compacted flow turned by {j2} rad there");
        }
        // A second compaction finds nothing; compaction is deterministic.
        assert_eq!(after.clone().compact(1.0).unwrap(), 0);
        let mut again = before.clone();
        assert_eq!(again.compact(1.0).unwrap(), removed);
        assert_eq!(again.gp().inputs(), after.gp().inputs());
        assert!(after.gp().weights_are_canonical());
        // A smaller tolerance removes a subset's worth; a bad one is an error that changes nothing.
        let mut strict = before.clone();
        let fewer = strict.compact(0.3).unwrap();
        assert!(fewer < removed, "{fewer} vs {removed}");
        for bad in [0.0, -1.0, 1.5, f64::NAN] {
            let mut m = before.clone();
            assert!(m.compact(bad).is_err(), "{bad}");
            assert_eq!(m.gp().inputs(), before.gp().inputs());
        }
    }

    #[test]
    fn compaction_judges_three_dimensional_rotations_as_the_selection_does() {
        let base = BaseDynamics::Linear(
            LinearDynamics::new(vec![-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0], vec![0.0; 3]).unwrap(),
        );
        let mut model = GpMds::new(base, ModelSettings::default()).unwrap();
        // Two passes of a line whose velocity turns about it, the second 0.01 beside the first.
        for offset in [0.0, 0.01] {
            model.begin_stroke();
            for k in 0..40 {
                let s = f64::from(k) / 39.0;
                let x = [0.5 + offset, -0.4 + 0.8 * s, 0.2];
                let a = 1.2 * s;
                let _ = model.offer(&x, &[0.0, 0.7 * a.sin(), 0.7 * a.cos()]).unwrap();
            }
        }
        model.end_stroke();
        let before = model.len();
        let removed = model.compact(1.0).unwrap();
        assert!(removed > 0 && model.len() + removed == before, "{removed} of {before}");
        let loo = model.gp().loo_means();
        let sel = model.settings().selection;
        for i in 0..model.len() {
            let (t, p) = (model.gp().target(i), &loo[4 * i..4 * i + 4]);
            let j1 = (t[3] - p[3]).abs() / (1.0 + t[3]);
            let j2 = crate::modulation::Modulation::Spatial.rotation_distance(t, p).unwrap();
            assert!(sel.judge(j1, j2).accepts(), "row {i} is redundant after compaction");
        }
    }

    #[test]
    fn without_tests_or_rows_nothing_is_removed() {
        // With both tests off only the first point enters; the rest of the (empty) model would not
        // predict it, but there is no criterion to judge by, so it stays.
        let off = SelectionParams { j1_max: None, j2_max: None, direction_only: false };
        let mut model =
            GpMds::new(linear(), ModelSettings { selection: off, ..ModelSettings::default() }).unwrap();
        assert!(model.offer(&[0.5, 0.5], &[0.3, -0.6]).unwrap().accepted);
        assert_eq!(model.compact(1.0).unwrap(), 0);
        assert_eq!(model.len(), 1);
        let mut empty = GpMds::new(linear(), ModelSettings::default()).unwrap();
        assert_eq!(empty.compact(1.0).unwrap(), 0);
    }
}
