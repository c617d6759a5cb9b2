//! Fitting SEDS: EM initialisation, then L-BFGS (argmin, More–Thuente line search) on the MSE objective,
//! driven one iteration at a time so an app can spread training across frames.

use argmin::core::{IterState, Problem, Solver, State as _, TerminationStatus};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;

use super::em::EmRun;
use super::gmm::GmmFit;
use super::init::{fit_joint_gmm, initial_theta, joint_data};
use super::layout::Layout;
use super::model::Seds;
use super::objective::MseObjective;
use super::params::{CheckedSedsParams, ComponentCount, TrainingSet};
use crate::error::{Error, Result};

type LineSearch = MoreThuenteLineSearch<Vec<f64>, Vec<f64>, f64>;
type Lbfgs = LBFGS<LineSearch, Vec<f64>, Vec<f64>, f64>;
type Iterate = IterState<Vec<f64>, Vec<f64>, (), (), (), f64>;

/// Where training stands after a [`SedsTrainer::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// L-BFGS iterations done so far.
    pub iteration: u64,
    /// Mean squared velocity error of the current model on the training set, world units:
    /// `1/n sum_n |f(x_n) - xdot_n|^2`.
    pub loss: f64,
    /// Training has stopped (converged, hit the cap, or the line search could make no progress).
    pub done: bool,
}

/// Stepwise SEDS training. `new` runs EM and builds the initial model; each [`SedsTrainer::step`] runs a
/// bounded number of L-BFGS iterations; [`SedsTrainer::model`] is always a valid, stable model (the best
/// seen so far). To cancel, stop calling `step`.
///
/// ```
/// use gpmds::dynamics::Dynamics;
/// use gpmds::seds::{ComponentCount, SedsParams, SedsTrainer, TrainingSet};
/// // Samples of a curved flow converging to the origin.
/// let pairs: Vec<([f64; 2], [f64; 2])> = (0..60)
///     .map(|i| {
///         let t = 3.0 - 0.05 * i as f64;
///         let x = [t, (2.0 * t).sin()];
///         ([x[0], x[1]], [-x[0], -x[1] + x[0]])
///     })
///     .collect();
/// let data = TrainingSet::from_pairs(&pairs, [0.0, 0.0]).unwrap();
/// let params = SedsParams { components: ComponentCount::Fixed(2), ..SedsParams::default() };
/// let mut trainer = SedsTrainer::new(&data, &params.check().unwrap()).unwrap();
/// let first = trainer.step(5); // e.g. once per frame
/// assert!(first.loss <= trainer.initial_loss());
/// let done = trainer.run();
/// assert!(done.done && done.loss <= first.loss);
/// let f = trainer.model().velocity(&[1.0, 1.0]);
/// assert!(f[0] * 1.0 + f[1] * 1.0 < 0.0); // points towards x* everywhere
/// ```
pub struct SedsTrainer {
    problem: Problem<MseObjective>,
    solver: Lbfgs,
    state: Option<Iterate>,
    model: Seds,
    best: f64,
    initial_loss: f64,
    iteration: u64,
    done: bool,
    scale_v: f64,
}

impl std::fmt::Debug for SedsTrainer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SedsTrainer")
            .field("iteration", &self.iteration)
            .field("loss", &self.loss())
            .field("done", &self.done)
            .finish_non_exhaustive()
    }
}

/// Maps an optimiser set-up error (only reachable through invalid settings, which `check` rules out).
fn setup_error(what: &'static str, value: f64) -> Error {
    Error::OutOfRange { what, value, allowed: "accepted by the L-BFGS solver" }
}

impl SedsTrainer {
    /// Normalises the data, fits the EM mixture (fixed K or BIC), projects it onto the stable
    /// parameterisation and evaluates the loss once. Errors: those of [`crate::seds::Gmm::fit`]
    /// (e.g. [`Error::TooFewPoints`] when K exceeds the pairs, [`Error::DegenerateCovariance`]),
    /// [`Error::NonFinite`] if the initial loss is not finite. Cost: EM plus O(n K D^2).
    pub fn new(data: &TrainingSet, params: &CheckedSedsParams) -> Result<Self> {
        let (e, v) = data.normalised();
        let fit = fit_joint_gmm(&e, &v, data.dim(), params)?;
        Self::from_fit(data, params, &fit)
    }

    /// The EM part of [`SedsTrainer::new`] as a resumable run, for a fixed K (`None` when K is chosen
    /// by BIC, which fits several mixtures: use `new`). Step it to the end, then
    /// [`SedsTrainer::from_fit`]: the trainer equals `new`'s. Errors as `new`'s EM.
    pub fn start_em(data: &TrainingSet, params: &CheckedSedsParams) -> Result<Option<EmRun>> {
        if !matches!(params.get().components, ComponentCount::Fixed(_)) {
            return Ok(None);
        }
        let (e, v) = data.normalised();
        Ok(Some(EmRun::new(joint_data(&e, &v, data.dim()), 2 * data.dim(), params.em())?))
    }

    /// [`SedsTrainer::new`] after its EM fit `fit` (of the joint normalised data, as
    /// [`SedsTrainer::start_em`] runs it). Errors as `new`'s after EM. Cost O(n K D^2).
    pub fn from_fit(data: &TrainingSet, params: &CheckedSedsParams, fit: &GmmFit) -> Result<Self> {
        let p = params.get();
        let dim = data.dim();
        let (sx, sv) = data.scales();
        let (e, v) = data.normalised();
        let theta = initial_theta(&fit.gmm, &e, &v, dim, p.stability_margin)?;
        let layout = Layout { dim, k: fit.gmm.components() };
        let model = Seds::from_parameters(
            dim,
            layout.k,
            data.attractor().to_vec(),
            sx,
            sv,
            p.stability_margin,
            theta.clone(),
        )?;
        let objective = MseObjective::new(layout, p.stability_margin, e, v);
        let (j0, _) = objective.value_and_gradient(&theta);
        if !j0.is_finite() {
            return Err(Error::NonFinite { what: "initial SEDS loss", value: j0 });
        }
        let solver = LBFGS::new(MoreThuenteLineSearch::new(), p.memory)
            .with_tolerance_grad(p.tolerance)
            .map_err(|_| setup_error("SEDS tolerance", p.tolerance))?
            .with_tolerance_cost(p.tolerance)
            .map_err(|_| setup_error("SEDS tolerance", p.tolerance))?;
        let mut trainer = Self {
            problem: Problem::new(objective),
            solver,
            state: None,
            model,
            best: j0,
            initial_loss: j0,
            iteration: 0,
            done: false,
            scale_v: sv,
        };
        let state = IterState::new().param(theta).max_iters(p.max_iterations);
        match trainer.solver.init(&mut trainer.problem, state) {
            Ok((mut s, _)) => {
                s.update();
                trainer.state = Some(s);
            }
            Err(_) => trainer.done = true,
        }
        Ok(trainer)
    }

    /// Runs up to `iterations` L-BFGS iterations (fewer if training ends) and reports progress.
    /// Cost per iteration: a few objective evaluations, each O(n K D^2).
    pub fn step(&mut self, iterations: u64) -> Progress {
        for _ in 0..iterations {
            if self.done {
                break;
            }
            let Some(state) = self.state.take() else {
                self.done = true;
                break;
            };
            if let TerminationStatus::Terminated(_) =
                Solver::<MseObjective, Iterate>::terminate_internal(&mut self.solver, &state)
            {
                self.done = true;
                self.state = Some(state);
                break;
            }
            let Ok((mut next, _)) = self.solver.next_iter(&mut self.problem, state) else {
                // The line search found no acceptable step: the best model so far stands.
                self.done = true;
                break;
            };
            next.update();
            next.increment_iter();
            self.iteration += 1;
            let cost = next.get_best_cost();
            if cost < self.best
                && let Some(theta) = next.get_best_param()
                && let Ok(model) = self.with_theta(theta.clone())
            {
                self.best = cost;
                self.model = model;
            }
            if next.terminated() {
                self.done = true;
            }
            self.state = Some(next);
        }
        self.progress()
    }

    /// Runs to completion (convergence, the cap, or a stalled line search). Cost: up to the cap
    /// iterations.
    pub fn run(&mut self) -> Progress {
        while !self.done {
            self.step(u64::MAX);
        }
        self.progress()
    }

    fn with_theta(&self, theta: Vec<f64>) -> Result<Seds> {
        let m = &self.model;
        let (sx, sv) = m.scales();
        use crate::dynamics::Dynamics as _;
        Seds::from_parameters(
            m.dim(),
            m.components(),
            m.attractor().to_vec(),
            sx,
            sv,
            m.stability_margin(),
            theta,
        )
    }

    /// Current progress without stepping.
    pub fn progress(&self) -> Progress {
        Progress { iteration: self.iteration, loss: self.loss(), done: self.done }
    }

    /// World-units MSE `1/n sum |f(x_n) - xdot_n|^2 = 2 s_v^2 J` of the current model.
    pub fn loss(&self) -> f64 {
        2.0 * self.scale_v * self.scale_v * self.best
    }

    /// World-units MSE of the EM-initialised model, before any L-BFGS iteration.
    pub fn initial_loss(&self) -> f64 {
        2.0 * self.scale_v * self.scale_v * self.initial_loss
    }

    /// The best model so far (stable whatever the training state).
    pub fn model(&self) -> &Seds {
        &self.model
    }

    /// Consumes the trainer, returning the best model.
    pub fn into_model(self) -> Seds {
        self.model
    }
}

impl Seds {
    /// Trains to completion: `SedsTrainer::new(data, params)?.run()`, returning the model and the final
    /// progress. Errors as [`SedsTrainer::new`].
    pub fn fit(data: &TrainingSet, params: &CheckedSedsParams) -> Result<(Seds, Progress)> {
        let mut trainer = SedsTrainer::new(data, params)?;
        let progress = trainer.run();
        Ok((trainer.into_model(), progress))
    }
}
