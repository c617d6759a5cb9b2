//! Log marginal likelihood of the GP and its gradient with respect to the log hyperparameters.

use nalgebra::DMatrix;

use super::{GaussianProcess, GpParams};
use crate::error::{Error, Result};
use crate::kernel::sq_dist;

/// `ln p(Y | X)` for `P` independent outputs sharing `K = k(X, X) + sigma_n^2 I`:
/// `sum_p [-y_p^T K^{-1} y_p / 2] - P ln det(K) / 2 - P M ln(2 pi) / 2`, and its gradient with respect to
/// `(ln l, ln sigma_f, ln sigma_n)`: `1/2 tr((sum_p alpha_p alpha_p^T - P K^{-1}) dK/d theta)`.
/// Batch: builds and factors `K` afresh, O(M^3) time and O(M^2) memory.
pub(crate) fn lml_with_gradient(
    inputs: &[f64],
    targets: &[f64],
    input_dim: usize,
    output_dim: usize,
    params: &GpParams,
) -> Result<(f64, [f64; 3])> {
    let m = inputs.len() / input_dim;
    let kernel = params.kernel();
    let noise_var = params.noise_var();
    let mut k = DMatrix::<f64>::zeros(m, m);
    let mut d2 = DMatrix::<f64>::zeros(m, m);
    for i in 0..m {
        let xi = &inputs[i * input_dim..(i + 1) * input_dim];
        for j in 0..=i {
            let r2 = sq_dist(xi, &inputs[j * input_dim..(j + 1) * input_dim]);
            let kij = kernel.from_sq_dist(r2);
            k[(i, j)] = kij;
            k[(j, i)] = kij;
            d2[(i, j)] = r2;
            d2[(j, i)] = r2;
        }
    }
    let mut kn = k.clone();
    for i in 0..m {
        kn[(i, i)] += noise_var;
    }
    let Some(chol) = kn.cholesky() else {
        return Err(Error::NotPositiveDefinite { row: 0, pivot: f64::NAN });
    };
    let y = DMatrix::from_row_slice(m, output_dim, targets);
    let alpha = chol.solve(&y);
    let log_det: f64 = 2.0 * chol.l_dirty().diagonal().iter().take(m).map(|d| d.ln()).sum::<f64>();
    let p = output_dim as f64;
    let fit: f64 = y.iter().zip(alpha.iter()).map(|(a, b)| a * b).sum();
    let lml = -0.5 * fit - 0.5 * p * log_det - 0.5 * p * m as f64 * (2.0 * std::f64::consts::PI).ln();
    let mut inner = &alpha * alpha.transpose();
    inner -= chol.inverse() * p;
    let inv_l2 = 1.0 / (params.length_scale * params.length_scale);
    let mut grad = [0.0; 3];
    for j in 0..m {
        for i in 0..m {
            let a = inner[(i, j)];
            grad[0] += a * k[(i, j)] * d2[(i, j)] * inv_l2;
            grad[1] += a * 2.0 * k[(i, j)];
        }
        grad[2] += inner[(j, j)] * 2.0 * noise_var;
    }
    Ok((lml, grad.map(|g| 0.5 * g)))
}

impl GaussianProcess {
    /// `ln p(Y | X)` from the maintained factor: O(M P). 0 for an empty GP.
    pub fn log_marginal_likelihood(&self) -> f64 {
        let m = self.len();
        let cols = self.cols();
        let fit: f64 =
            (0..m).map(|i| (0..self.output_dim).map(|c| self.z[i * cols + c].powi(2)).sum::<f64>()).sum();
        let p = self.output_dim as f64;
        -0.5 * fit - 0.5 * p * self.chol.log_det() - 0.5 * p * m as f64 * (2.0 * std::f64::consts::PI).ln()
    }

    /// Gradient of [`GaussianProcess::log_marginal_likelihood`] with respect to
    /// `(ln l, ln sigma_f, ln sigma_n)`. O(M^3) (needs `K^{-1}`).
    pub fn log_marginal_likelihood_gradient(&self) -> Result<[f64; 3]> {
        if self.is_empty() {
            return Ok([0.0; 3]);
        }
        lml_with_gradient(&self.inputs, &self.targets, self.input_dim, self.output_dim, &self.params)
            .map(|r| r.1)
    }
}
