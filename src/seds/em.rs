//! EM as a resumable run: [`Gmm::fit`] is `EmRun::new` then [`EmRun::step`] to the end, so an app can
//! spread the fit over frames (tens of milliseconds for a LASA shape in the browser) and get the same
//! mixture bit for bit.

use super::gmm::{CheckedGmmParams, Gmm, GmmFit, check_data, e_step, kmeans_labels, m_step};
use super::rng::SplitMix64;
use crate::error::Result;

/// An EM fit in progress (see the module docs and [`Gmm::fit`]).
#[derive(Debug, Clone)]
pub struct EmRun {
    data: Vec<f64>,
    dim: usize,
    k: usize,
    reg_covar: f64,
    tolerance: f64,
    max_iterations: usize,
    resp: Vec<f64>,
    gmm: Gmm,
    trace: Vec<f64>,
    iterations: usize,
    converged: bool,
}

impl EmRun {
    /// Seeds the run: k-means++ labels, one M-step and one E-step on flat `data` (`n * dim` values).
    /// Errors as [`Gmm::fit`]. Cost O(n K dim (Lloyd steps) + n K dim^2).
    pub fn new(data: Vec<f64>, dim: usize, params: &CheckedGmmParams) -> Result<Self> {
        let p = params.get();
        let k = p.components;
        let n = check_data(&data, dim, k.max(2))?;
        let mut rng = SplitMix64::new(p.seed);
        let labels = kmeans_labels(&data, dim, n, k, &mut rng);
        let mut resp = vec![0.0; n * k];
        for (i, &c) in labels.iter().enumerate() {
            resp[i * k + c] = 1.0;
        }
        let gmm = m_step(&data, dim, &resp, k, p.reg_covar)?;
        let trace = vec![e_step(&gmm, &data, &mut resp)];
        Ok(Self {
            data,
            dim,
            k,
            reg_covar: p.reg_covar,
            tolerance: p.tolerance,
            max_iterations: p.max_iterations,
            resp,
            gmm,
            trace,
            iterations: 0,
            converged: false,
        })
    }

    /// Runs up to `iterations` more EM iterations; true once converged or at the cap. Errors: a
    /// component lost all its weight ([`crate::Error::DegenerateCovariance`]). O(n K dim^2) each.
    pub fn step(&mut self, iterations: usize) -> Result<bool> {
        let n = self.data.len() / self.dim;
        for _ in 0..iterations {
            if self.is_done() {
                break;
            }
            self.gmm = m_step(&self.data, self.dim, &self.resp, self.k, self.reg_covar)?;
            let ll = e_step(&self.gmm, &self.data, &mut self.resp);
            let gain = (ll - self.trace[self.trace.len() - 1]) / n as f64;
            self.trace.push(ll);
            self.iterations += 1;
            self.converged = gain.abs() <= self.tolerance;
        }
        Ok(self.is_done())
    }

    /// Converged or at the iteration cap.
    pub fn is_done(&self) -> bool {
        self.converged || self.iterations >= self.max_iterations
    }

    /// EM iterations so far.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// The mixture and its log-likelihood trace so far.
    pub fn into_fit(self) -> GmmFit {
        GmmFit { gmm: self.gmm, log_likelihood: self.trace, converged: self.converged }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::seds::GmmParams;

    #[test]
    fn a_run_stepped_one_iteration_at_a_time_equals_the_fit() {
        let data: Vec<f64> = (0..200)
            .flat_map(|i| {
                let t = f64::from(i) * 0.1;
                [t.sin() * 3.0 + (i % 3) as f64 * 4.0, t.cos() + (i % 3) as f64]
            })
            .collect();
        let params = GmmParams { components: 3, ..GmmParams::default() }.check().unwrap();
        let whole = Gmm::fit(&data, 2, &params).unwrap();
        let mut run = EmRun::new(data, 2, &params).unwrap();
        let mut steps = 0;
        while !run.step(1).unwrap() {
            steps += 1;
        }
        assert!(steps > 3, "{steps} steps");
        assert_eq!(run.iterations(), whole.log_likelihood.len() - 1);
        let stepped = run.into_fit();
        assert_eq!(stepped.log_likelihood, whole.log_likelihood, "bit for bit");
        assert_eq!(stepped.converged, whole.converged);
        assert_eq!(stepped.gmm.weights(), whole.gmm.weights());
        assert_eq!(stepped.gmm.mean(2), whole.gmm.mean(2));
    }
}
