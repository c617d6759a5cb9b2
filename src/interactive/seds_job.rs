//! SEDS training spread across frames: EM at start, then a bounded number of L-BFGS iterations per
//! [`SedsJob::step`]. Cancel by dropping the job. Also turns drawn strokes into a SEDS training set
//! ("demonstrate mode": the user draws, SEDS becomes the original dynamics).

use super::demos::LoadedDemos;
use crate::demonstration::TrainingPair;
use crate::dynamics::BaseDynamics;
use crate::error::{Error, Result};
use crate::seds::{SedsParams, SedsTrainer, TrainingSet};

/// Where a job stands after a step.
#[derive(Debug, Clone, PartialEq)]
pub enum JobState {
    /// Still optimising.
    Running {
        /// L-BFGS iterations so far.
        iteration: u64,
        /// World-units MSE `1/n sum |f(x_n) - xdot_n|^2` of the best model so far.
        loss: f64,
    },
    /// Finished: the stable SEDS model, ready for [`crate::session::Session::set_base`].
    Done(BaseDynamics),
    /// Could not train (message for the user).
    Failed(String),
}

/// A SEDS fit in progress. See the module docs.
#[derive(Debug)]
pub struct SedsJob {
    trainer: SedsTrainer,
}

impl SedsJob {
    /// Validates `params` and runs EM on `data` (this call costs the EM fit, O(n K D^2) per EM
    /// iteration). Errors: invalid params, too few pairs for K, degenerate mixtures.
    pub fn start(data: &TrainingSet, params: &SedsParams) -> Result<Self> {
        Ok(Self { trainer: SedsTrainer::new(data, &params.check()?)? })
    }

    /// [`SedsJob::start`] on every `subsample`-th sample of loaded demonstrations (world units),
    /// target `attractor`.
    pub fn from_demos(
        demos: &LoadedDemos,
        subsample: usize,
        attractor: [f64; 2],
        params: &SedsParams,
    ) -> Result<Self> {
        let pairs: Vec<TrainingPair> = demos.training_pairs(subsample).concat();
        Self::start(&strokes_to_training_set(&pairs, &attractor)?, params)
    }

    /// Runs up to `budget_iterations` (at least 1) iterations. Cost per iteration: a few objective
    /// evaluations, O(n K D^2) each.
    pub fn step(&mut self, budget_iterations: u64) -> JobState {
        let p = self.trainer.step(budget_iterations.max(1));
        if !p.loss.is_finite() {
            return JobState::Failed(format!("SEDS loss is not finite ({})", p.loss));
        }
        if p.done {
            JobState::Done(BaseDynamics::Seds(self.trainer.model().clone()))
        } else {
            JobState::Running { iteration: p.iteration, loss: p.loss }
        }
    }
}

/// Demonstrate mode: drawn training pairs (world units) as a SEDS training set reaching `attractor`
/// (the model's). Pairs of another dimension are an error. Errors as [`TrainingSet::new`]. O(n D).
pub fn strokes_to_training_set(pairs: &[TrainingPair], attractor: &[f64]) -> Result<TrainingSet> {
    let dim = attractor.len();
    let mut positions = Vec::with_capacity(pairs.len() * dim);
    let mut velocities = Vec::with_capacity(pairs.len() * dim);
    for p in pairs {
        for v in [&p.x, &p.xdot] {
            if v.len() != dim {
                return Err(Error::DimensionMismatch {
                    what: "demonstrated pair",
                    expected: dim,
                    got: v.len(),
                });
            }
        }
        positions.extend_from_slice(&p.x);
        velocities.extend_from_slice(&p.xdot);
    }
    TrainingSet::new(dim, positions, velocities, attractor.to_vec())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
    use super::*;
    use crate::dynamics::Dynamics as _;
    use crate::seds::ComponentCount;

    fn demos() -> LoadedDemos {
        LoadedDemos::from_bytes("arcs.csv", super::super::demos::tests::synthetic_csv().as_bytes()).unwrap()
    }

    fn params() -> SedsParams {
        SedsParams { components: ComponentCount::Fixed(2), max_iterations: 60, ..SedsParams::default() }
    }

    #[test]
    fn job_steps_to_a_stable_base() {
        let mut job = SedsJob::from_demos(&demos(), 4, [0.0, 0.0], &params()).unwrap();
        let mut steps = 0;
        let base = loop {
            steps += 1;
            assert!(steps < 1000, "never finished");
            match job.step(5) {
                JobState::Running { iteration, loss } => assert!(iteration > 0 && loss.is_finite()),
                JobState::Done(base) => break base,
                JobState::Failed(e) => panic!("{e}"),
            }
        };
        assert!(steps > 1);
        assert!(matches!(base, BaseDynamics::Seds(_)));
        // Stable: the flow points towards the attractor (V = |x|^2 decreases) on a ring of probes.
        for k in 0..16 {
            let a = k as f64 * std::f64::consts::TAU / 16.0;
            let x = [1.5 * a.cos(), 1.5 * a.sin()];
            let v = base.velocity(&x);
            assert!(x[0] * v[0] + x[1] * v[1] < 0.0, "{x:?} -> {v:?}");
        }
        assert_eq!(base.velocity(&[0.0, 0.0]), vec![0.0, 0.0]);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let one = [TrainingPair { x: vec![1.0, 0.0], xdot: vec![-1.0, 0.0] }];
        assert!(strokes_to_training_set(&one, &[0.0, 0.0]).is_err());
        let mixed = [one[0].clone(), TrainingPair { x: vec![1.0], xdot: vec![-1.0] }];
        assert!(strokes_to_training_set(&mixed, &[0.0, 0.0]).is_err());
        let bad = SedsParams { max_iterations: 0, ..params() };
        assert!(SedsJob::from_demos(&demos(), 4, [0.0, 0.0], &bad).is_err());
        let too_many = SedsParams { components: ComponentCount::Fixed(500), ..params() };
        assert!(SedsJob::from_demos(&demos(), 4, [0.0, 0.0], &too_many).is_err());
    }
}
