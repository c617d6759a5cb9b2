//! Maximum-marginal-likelihood hyperparameters by bounded L-BFGS (argmin), runnable in steps.
//!
//! Each log-parameter is mapped from an unconstrained `u` by `ln theta = lo + (hi - lo) sigmoid(u)`, so
//! every iterate lies inside the bounds by construction and L-BFGS runs unconstrained on `u`.

use argmin::core::{CostFunction, Executor, Gradient, State as _};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;

use super::likelihood::lml_with_gradient;
use super::{GaussianProcess, GpParams, MIN_NOISE_RATIO};
use crate::error::{Error, Result};

/// Settings of a hyperparameter fit. Use [`FitParams::check`] (done by the fit itself).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitParams {
    /// Iteration cap over all steps (each iteration costs O(M'^3), M' = used points).
    pub max_iters: u64,
    /// At most this many training points enter the likelihood (evenly spaced subsample): caps the time.
    pub max_points: usize,
    /// Bounds (lo, hi) on `l`.
    pub length_scale: (f64, f64),
    /// Bounds (lo, hi) on `sigma_f`.
    pub signal_std: (f64, f64),
    /// Bounds (lo, hi) on `sigma_n`; `lo >= 1e-4 * signal_std.hi` is required.
    pub noise_std: (f64, f64),
}

impl Default for FitParams {
    fn default() -> Self {
        Self {
            max_iters: 60,
            max_points: 400,
            length_scale: (1e-3, 10.0),
            signal_std: (1e-2, 10.0),
            noise_std: (1e-3, 1.0),
        }
    }
}

impl FitParams {
    /// Validates the bounds (finite, `0 < lo < hi`, noise bound compatible with [`MIN_NOISE_RATIO`]).
    pub fn check(self) -> Result<Self> {
        for (what, (lo, hi)) in [
            ("length_scale bounds", self.length_scale),
            ("signal_std bounds", self.signal_std),
            ("noise_std bounds", self.noise_std),
        ] {
            if !(lo > 0.0 && hi > lo && hi.is_finite()) {
                return Err(Error::OutOfRange { what, value: lo, allowed: "finite 0 < lo < hi" });
            }
        }
        if self.noise_std.0 < MIN_NOISE_RATIO * self.signal_std.1 {
            return Err(Error::OutOfRange {
                what: "noise_std lower bound",
                value: self.noise_std.0,
                allowed: ">= 1e-4 * signal_std upper bound",
            });
        }
        if self.max_points < 2 || self.max_iters == 0 {
            return Err(Error::OutOfRange {
                what: "max_points/max_iters",
                value: self.max_points as f64,
                allowed: ">= 2 / >= 1",
            });
        }
        Ok(self)
    }

    fn log_bounds(&self) -> [(f64, f64); 3] {
        [self.length_scale, self.signal_std, self.noise_std].map(|(lo, hi)| (lo.ln(), hi.ln()))
    }
}

/// Where a fit stands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitReport {
    /// Best parameters found so far.
    pub params: GpParams,
    /// Log marginal likelihood (on the used points) at the start.
    pub initial_log_likelihood: f64,
    /// Log marginal likelihood at `params`.
    pub log_likelihood: f64,
    /// Iterations done.
    pub iterations: u64,
    /// True once converged or out of iterations.
    pub done: bool,
}

struct Objective<'a> {
    inputs: &'a [f64],
    targets: &'a [f64],
    dims: (usize, usize),
    bounds: [(f64, f64); 3],
}

fn sigmoid(u: f64) -> f64 {
    1.0 / (1.0 + (-u).exp())
}

fn logit(s: f64) -> f64 {
    let s = s.clamp(1e-9, 1.0 - 1e-9);
    (s / (1.0 - s)).ln()
}

impl Objective<'_> {
    fn params(&self, u: &[f64]) -> GpParams {
        let t: Vec<f64> =
            u.iter().zip(&self.bounds).map(|(u, (lo, hi))| (lo + (hi - lo) * sigmoid(*u)).exp()).collect();
        GpParams { length_scale: t[0], signal_std: t[1], noise_std: t[2] }
    }

    fn eval(&self, u: &[f64]) -> Result<(f64, [f64; 3])> {
        let params = self.params(u).check()?;
        let (lml, g) = lml_with_gradient(self.inputs, self.targets, self.dims.0, self.dims.1, &params)?;
        let mut grad = [0.0; 3];
        for k in 0..3 {
            let (lo, hi) = self.bounds[k];
            let s = sigmoid(u[k]);
            grad[k] = -g[k] * (hi - lo) * s * (1.0 - s);
        }
        Ok((-lml, grad))
    }
}

impl CostFunction for Objective<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Self::Param) -> std::result::Result<f64, argmin::core::Error> {
        Ok(self.eval(u)?.0)
    }
}

impl Gradient for Objective<'_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, u: &Self::Param) -> std::result::Result<Vec<f64>, argmin::core::Error> {
        Ok(self.eval(u)?.1.to_vec())
    }
}

/// A hyperparameter fit that can run a few iterations at a time (so an app stays responsive).
///
/// Each [`HyperparameterFit::step`] restarts L-BFGS (memory 5) from the best point so far; the result is
/// applied to a GP with [`GaussianProcess::set_params`].
#[derive(Debug, Clone)]
pub struct HyperparameterFit {
    inputs: Vec<f64>,
    targets: Vec<f64>,
    dims: (usize, usize),
    settings: FitParams,
    u: Vec<f64>,
    report: FitReport,
}

impl HyperparameterFit {
    /// Prepares a fit from `gp`'s data (subsampled to `settings.max_points`), starting at its current
    /// parameters clamped into the bounds. Needs at least 2 samples. O(M'^3) for the initial likelihood.
    pub fn new(gp: &GaussianProcess, settings: FitParams) -> Result<Self> {
        let settings = settings.check()?;
        let m = gp.len();
        if m < 2 {
            return Err(Error::TooFewPoints { what: "hyperparameter fit", needed: 2, got: m });
        }
        let used = m.min(settings.max_points);
        let mut inputs = Vec::with_capacity(used * gp.input_dim);
        let mut targets = Vec::with_capacity(used * gp.output_dim);
        for s in 0..used {
            let i = s * m / used;
            inputs.extend_from_slice(gp.input(i));
            targets.extend_from_slice(gp.target(i));
        }
        let bounds = settings.log_bounds();
        let dims = (gp.input_dim, gp.output_dim);
        let objective = Objective { inputs: &inputs, targets: &targets, dims, bounds };
        // Start from the better of the current parameters and a data-driven guess, so that a poor
        // current setting (e.g. everything explained as noise) does not trap L-BFGS in a local optimum.
        let mut best: Option<(Vec<f64>, f64)> = None;
        for start in [gp.params(), heuristic_params(&inputs, &targets, dims)] {
            let u: Vec<f64> = [start.length_scale, start.signal_std, start.noise_std]
                .iter()
                .zip(&bounds)
                .map(|(t, (lo, hi))| logit((t.ln() - lo) / (hi - lo)))
                .collect();
            if let Ok((cost, _)) = objective.eval(&u)
                && best.as_ref().is_none_or(|(_, c)| cost < *c)
            {
                best = Some((u, cost));
            }
        }
        let Some((u, cost)) = best else {
            return Err(Error::NotPositiveDefinite { row: 0, pivot: f64::NAN });
        };
        let params = objective.params(&u);
        let report = FitReport {
            params,
            initial_log_likelihood: -cost,
            log_likelihood: -cost,
            iterations: 0,
            done: false,
        };
        Ok(Self { inputs, targets, dims, settings, u, report })
    }

    /// Runs up to `iterations` more L-BFGS iterations and returns the progress.
    pub fn step(&mut self, iterations: u64) -> FitReport {
        if self.report.done {
            return self.report;
        }
        let budget = iterations.max(1).min(self.settings.max_iters - self.report.iterations);
        let objective = Objective {
            inputs: &self.inputs,
            targets: &self.targets,
            dims: self.dims,
            bounds: self.settings.log_bounds(),
        };
        let solver = LBFGS::new(MoreThuenteLineSearch::new(), 5);
        let run =
            Executor::new(objective, solver).configure(|s| s.param(self.u.clone()).max_iters(budget)).run();
        let before = self.report.log_likelihood;
        let mut converged = true;
        if let Ok(result) = run {
            let state = result.state();
            let iters = state.get_iter();
            converged = iters < budget;
            self.report.iterations += iters.max(1);
            let cost = state.get_best_cost();
            if let Some(best) = state.get_best_param()
                && -cost >= before
            {
                self.u = best.clone();
                self.report.log_likelihood = -cost;
                self.report.params =
                    result.problem.problem.as_ref().map_or(self.report.params, |p| p.params(best));
            }
        } else {
            self.report.iterations += budget;
        }
        let stalled = (self.report.log_likelihood - before).abs() <= 1e-9 * before.abs().max(1.0);
        self.report.done = converged || stalled || self.report.iterations >= self.settings.max_iters;
        self.report
    }

    /// The progress so far.
    pub fn report(&self) -> FitReport {
        self.report
    }
}

/// A scale-aware starting point: `sigma_f` = RMS target, `l` = 1/4 of the input extent,
/// `sigma_n = 0.1 sigma_f`.
fn heuristic_params(inputs: &[f64], targets: &[f64], (d, _): (usize, usize)) -> GpParams {
    let rms = (targets.iter().map(|t| t * t).sum::<f64>() / targets.len().max(1) as f64).sqrt().max(1e-3);
    let extent = (0..d)
        .map(|k| {
            let col = inputs.iter().skip(k).step_by(d);
            let (lo, hi) =
                col.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
            hi - lo
        })
        .fold(0.0, f64::max)
        .max(1e-3);
    GpParams { length_scale: 0.25 * extent, signal_std: rms, noise_std: 0.1 * rms }
}

impl GaussianProcess {
    /// Fits `(l, sigma_f, sigma_n)` by maximum marginal likelihood within `settings`' bounds and applies
    /// them. O(iterations * M'^3 + M^3). On error the GP is unchanged.
    pub fn fit_hyperparameters(&mut self, settings: FitParams) -> Result<FitReport> {
        let mut fit = HyperparameterFit::new(self, settings)?;
        while !fit.step(10).done {}
        let report = fit.report();
        self.set_params(report.params)?;
        Ok(report)
    }
}
