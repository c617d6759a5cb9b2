//! SEDS training spread across frames: a bounded number of EM iterations per [`SedsJob::step`] (for a
//! fixed K; a BIC choice of K fits its mixtures at start), then a bounded number of L-BFGS iterations
//! per step. Cancel by dropping the job. Also turns drawn strokes into a SEDS training set
//! ("demonstrate mode": the user draws, SEDS becomes the original dynamics).

use super::demos::LoadedDemos;
use crate::clock;
use crate::demonstration::TrainingPair;
use crate::dynamics::BaseDynamics;
use crate::error::Result;
use crate::seds::{CheckedSedsParams, EmRun, GmmFit, SedsParams, SedsTrainer, TrainingSet};

/// EM iterations per step (about 0.3 ms each natively for 700 LASA pairs at K = 5).
const EM_ITERATIONS_PER_STEP: usize = 8;

/// Where a job stands after a step.
#[derive(Debug, Clone, PartialEq)]
pub enum JobState {
    /// Still fitting the initial mixture.
    Mixture {
        /// EM iterations so far.
        em_iteration: usize,
    },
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
    stage: Stage,
}

#[derive(Debug)]
enum Stage {
    /// EM over the joint data, then (a step of its own) the trainer is built from its fit.
    Mixture {
        em: Box<EmRun>,
        data: Box<TrainingSet>,
        params: CheckedSedsParams,
        /// EM's result once it has converged, for the next step to build the trainer from.
        fit: Option<Box<GmmFit>>,
    },
    Optimise(Box<SedsTrainer>),
}

impl SedsJob {
    /// Validates `params` and seeds EM on `data` (k-means; with a BIC choice of K this call runs
    /// every EM fit). Errors: invalid params, too few pairs for K, degenerate mixtures.
    pub fn start(data: &TrainingSet, params: &SedsParams) -> Result<Self> {
        let params = params.check()?;
        let stage = match SedsTrainer::start_em(data, &params)? {
            Some(em) => Stage::Mixture { em: Box::new(em), data: Box::new(data.clone()), params, fit: None },
            None => Stage::Optimise(Box::new(SedsTrainer::new(data, &params)?)),
        };
        Ok(Self { stage })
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

    /// Runs [`EM_ITERATIONS_PER_STEP`] EM iterations while the mixture is fitted (O(n K D^2) each),
    /// then up to `budget_iterations` (at least 1) L-BFGS iterations per call (a few objective
    /// evaluations, O(n K D^2) each).
    pub fn step(&mut self, budget_iterations: u64) -> JobState {
        let trainer = match &mut self.stage {
            Stage::Mixture { data, params, fit: Some(fit), .. } => {
                let em_iteration = fit.log_likelihood.len() - 1;
                match SedsTrainer::from_fit(data, params, fit) {
                    Ok(trainer) => self.stage = Stage::Optimise(Box::new(trainer)),
                    Err(e) => return JobState::Failed(e.to_string()),
                }
                return JobState::Mixture { em_iteration };
            }
            Stage::Mixture { em, fit, .. } => {
                match em.step(EM_ITERATIONS_PER_STEP) {
                    Ok(false) => {}
                    Ok(true) => *fit = Some(Box::new(em.as_ref().clone().into_fit())),
                    Err(e) => return JobState::Failed(e.to_string()),
                }
                return JobState::Mixture { em_iteration: em.iterations() };
            }
            Stage::Optimise(trainer) => trainer,
        };
        let p = trainer.step(budget_iterations.max(1));
        if !p.loss.is_finite() {
            return JobState::Failed(format!("SEDS loss is not finite ({})", p.loss));
        }
        if p.done {
            JobState::Done(BaseDynamics::Seds(trainer.model().clone()))
        } else {
            JobState::Running { iteration: p.iteration, loss: p.loss }
        }
    }

    /// Steps (8 EM iterations, building the optimiser from EM's fit, or one L-BFGS iteration) while
    /// `budget_ms` of wall time is not spent, at least one; returns the last state. A step is not
    /// started when the previous one, taken again, would end past the budget, so a call overruns it by
    /// at most the difference between two steps' costs. The model it ends with is the one counted
    /// steps give: L-BFGS resumes from its state whatever the split.
    pub fn step_within(&mut self, budget_ms: f64) -> JobState {
        let t0 = clock::now_ms();
        loop {
            let t_step = clock::now_ms();
            let state = self.step(1);
            let now = clock::now_ms();
            let working = matches!(state, JobState::Mixture { .. } | JobState::Running { .. });
            if !working || now - t0 + (now - t_step) >= budget_ms {
                return state;
            }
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
        p.check_dim(dim, "demonstrated pair")?;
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
        let (mut steps, mut em_steps, mut trainer_steps) = (0, 0, 0);
        let base = loop {
            steps += 1;
            assert!(steps < 1000, "never finished");
            match job.step(5) {
                JobState::Mixture { em_iteration } => {
                    assert!(trainer_steps == 0, "EM comes first");
                    em_steps += 1;
                    assert!(em_iteration > 0);
                }
                JobState::Running { iteration, loss } => {
                    trainer_steps += 1;
                    assert!(iteration > 0 && loss.is_finite());
                }
                JobState::Done(base) => break base,
                JobState::Failed(e) => panic!("{e}"),
            }
        };
        assert!(
            steps > 1 && em_steps > 1 && trainer_steps > 0,
            "{em_steps} EM and {trainer_steps} L-BFGS steps"
        );
        assert!(matches!(base, BaseDynamics::Seds(_)));
        // The same model as training in one go (EM at start).
        let pairs: Vec<TrainingPair> = demos().training_pairs(4).concat();
        let data = strokes_to_training_set(&pairs, &[0.0, 0.0]).unwrap();
        let (whole, _) = crate::seds::Seds::fit(&data, &params().check().unwrap()).unwrap();
        let probe = [0.7, -0.4];
        assert_eq!(base.velocity(&probe), BaseDynamics::Seds(whole).velocity(&probe));
        // Stable: the flow points towards the attractor (V = |x|^2 decreases) on a ring of probes.
        for k in 0..16 {
            let a = k as f64 * std::f64::consts::TAU / 16.0;
            let x = [1.5 * a.cos(), 1.5 * a.sin()];
            let v = base.velocity(&x);
            assert!(x[0] * v[0] + x[1] * v[1] < 0.0, "{x:?} -> {v:?}");
        }
        assert_eq!(base.velocity(&[0.0, 0.0]), vec![0.0, 0.0]);
    }

    /// Runs `job` to its end with `step`, returning the base and how many calls it took.
    fn run_to_end(
        job: &mut SedsJob,
        mut step: impl FnMut(&mut SedsJob) -> JobState,
    ) -> (BaseDynamics, usize) {
        for calls in 1..10_000 {
            match step(job) {
                JobState::Done(base) => return (base, calls),
                JobState::Failed(e) => panic!("{e}"),
                JobState::Mixture { .. } | JobState::Running { .. } => {}
            }
        }
        panic!("never finished")
    }

    #[test]
    fn a_time_budget_splits_the_work_without_changing_the_model() {
        let start = || SedsJob::from_demos(&demos(), 4, [0.0, 0.0], &params()).unwrap();
        let (counted, _) = run_to_end(&mut start(), |j| j.step(5));
        let (one_each, calls_at_zero) = run_to_end(&mut start(), |j| j.step_within(0.0));
        let (at_once, calls_unbounded) = run_to_end(&mut start(), |j| j.step_within(f64::INFINITY));
        assert!(calls_at_zero > 10, "a zero budget runs one step per call ({calls_at_zero} calls)");
        assert_eq!(calls_unbounded, 1, "an unbounded budget finishes in one call");
        for probe in [[0.7, -0.4], [-1.2, 0.3], [0.1, 1.1]] {
            let v = counted.velocity(&probe);
            assert_eq!(one_each.velocity(&probe), v, "{probe:?}");
            assert_eq!(at_once.velocity(&probe), v, "{probe:?}");
        }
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
