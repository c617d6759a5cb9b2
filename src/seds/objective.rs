//! The SEDS "MSE" objective and its analytic gradient, in normalised coordinates:
//! `J(theta) = 1/(2n) sum_n |f'(e_n) - v_n|^2` with `f'(e) = sum_k h_k(e) A'_k e`.
//!
//! Gradient (with `r_n = f'(e_n) - v_n`, `y_k = A'_k e`, `g_k = r^T y_k`, `z_k = log pi_k + log N_k`):
//! `dJ/dA'_k = 1/n sum_n h_k r e^T`; `dJ/dz_k = h_k (g_k - sum_j h_j g_j)`; through the gate
//! `d log N_k/d mu_k = C^{-T} u`, `d log N_k / dC_ij = w_i u_j - delta_ij / C_ii` (`u = C^{-1}(e - mu)`,
//! `w = C^{-T} u`); `dJ/dL = -(G + G^T) L`, `dJ/ds_ij = G_ij - G_ji`, `dJ/dalpha_j = sum_k dJ/dz_k
//! (delta_kj - pi_j)`, and the log-diagonal picks up the factor `C_ii`.

use std::cell::RefCell;

use argmin::core::{CostFunction, Gradient};

use super::gmm::log_sum_exp;
use super::layout::{Factors, Layout, tri_index};

/// A cached evaluation: `(theta, J, dJ/dtheta)`.
type Evaluation = (Vec<f64>, f64, Vec<f64>);

/// Normalised data and the shape of `theta`; caches the last (theta, J, grad) because L-BFGS asks for
/// the cost and the gradient at the same point one after the other.
#[derive(Debug)]
pub(crate) struct MseObjective {
    layout: Layout,
    margin: f64,
    e: Vec<f64>,
    v: Vec<f64>,
    last: RefCell<Option<Evaluation>>,
}

impl MseObjective {
    pub fn new(layout: Layout, margin: f64, e: Vec<f64>, v: Vec<f64>) -> Self {
        Self { layout, margin, e, v, last: RefCell::new(None) }
    }

    /// `(J, dJ/dtheta)`, cached. O(n K D^2 + K D^3).
    pub fn value_and_gradient(&self, theta: &[f64]) -> (f64, Vec<f64>) {
        if let Some((t, j, g)) = self.last.borrow().as_ref()
            && t.as_slice() == theta
        {
            return (*j, g.clone());
        }
        let (j, g) = evaluate(self.layout, self.margin, theta, &self.e, &self.v);
        *self.last.borrow_mut() = Some((theta.to_vec(), j, g.clone()));
        (j, g)
    }
}

impl CostFunction for MseObjective {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, theta: &Self::Param) -> Result<f64, argmin::core::Error> {
        Ok(self.value_and_gradient(theta).0)
    }
}

impl Gradient for MseObjective {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, theta: &Self::Param) -> Result<Vec<f64>, argmin::core::Error> {
        Ok(self.value_and_gradient(theta).1)
    }
}

/// One full pass over the data computing `J` and its gradient. O(n K D^2 + K D^3).
pub(crate) fn evaluate(layout: Layout, margin: f64, theta: &[f64], e: &[f64], v: &[f64]) -> (f64, Vec<f64>) {
    let (d, k, b) = (layout.dim, layout.k, layout.block());
    let n = e.len() / d;
    let factors: Vec<Factors> =
        (0..k).map(|c| Factors::new(layout, &theta[c * b..(c + 1) * b], margin)).collect();
    let alphas: Vec<f64> = (0..k).map(|c| theta[c * b]).collect();
    let lse_alpha = log_sum_exp(&alphas);
    let priors: Vec<f64> = alphas.iter().map(|a| (a - lse_alpha).exp()).collect();
    let base: Vec<f64> = (0..k).map(|c| alphas[c] - lse_alpha - factors[c].log_det_c).collect();

    let (mut u, mut y) = (vec![0.0; k * d], vec![0.0; k * d]);
    let (mut z, mut g) = (vec![0.0; k], vec![0.0; k]);
    let (mut diff, mut r, mut w) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
    let mut grad_a = vec![0.0; k * d * d];
    let mut grad_c = vec![0.0; k * d * d];
    let mut grad_z = vec![0.0; k];
    let mut grad_mu = vec![0.0; k * d];
    let mut cost = 0.0;

    for (en, vn) in e.chunks_exact(d).zip(v.chunks_exact(d)) {
        for c in 0..k {
            let mean = &theta[c * b + layout.mean()..c * b + layout.mean() + d];
            diff.iter_mut().zip(en).zip(mean).for_each(|((t, x), m)| *t = x - m);
            let q = factors[c].forward(&diff, &mut u[c * d..(c + 1) * d]);
            z[c] = base[c] - 0.5 * q;
            let a = &factors[c].a;
            for i in 0..d {
                y[c * d + i] = (0..d).map(|j| a[i * d + j] * en[j]).sum();
            }
        }
        let lse = log_sum_exp(&z);
        z.iter_mut().for_each(|t| *t = (*t - lse).exp());
        let h = &z;
        for i in 0..d {
            r[i] = (0..k).map(|c| h[c] * y[c * d + i]).sum::<f64>() - vn[i];
        }
        cost += 0.5 * r.iter().map(|t| t * t).sum::<f64>();
        for c in 0..k {
            g[c] = (0..d).map(|i| r[i] * y[c * d + i]).sum();
        }
        let g_bar: f64 = (0..k).map(|c| h[c] * g[c]).sum();
        for c in 0..k {
            let dz = h[c] * (g[c] - g_bar);
            for i in 0..d {
                for j in 0..d {
                    grad_a[c * d * d + i * d + j] += h[c] * r[i] * en[j];
                }
            }
            grad_z[c] += dz;
            let uc = &u[c * d..(c + 1) * d];
            factors[c].backward(uc, &mut w);
            let cm = &factors[c].c;
            for i in 0..d {
                grad_mu[c * d + i] += dz * w[i];
                for j in 0..=i {
                    let diag = if i == j { 1.0 / cm[i * d + i] } else { 0.0 };
                    grad_c[c * d * d + i * d + j] += dz * (w[i] * uc[j] - diag);
                }
            }
        }
    }

    let inv_n = 1.0 / n as f64;
    let sum_grad_z: f64 = grad_z.iter().sum();
    let mut grad = vec![0.0; theta.len()];
    for c in 0..k {
        let blk = &mut grad[c * b..(c + 1) * b];
        let f = &factors[c];
        let ga = &grad_a[c * d * d..(c + 1) * d * d];
        blk[0] = (grad_z[c] - priors[c] * sum_grad_z) * inv_n;
        for i in 0..d {
            blk[layout.mean() + i] = grad_mu[c * d + i] * inv_n;
            for j in 0..=i {
                let t = tri_index(i, j);
                let gc = grad_c[c * d * d + i * d + j] * inv_n;
                blk[layout.chol() + t] = if i == j { gc * f.c[i * d + i] } else { gc };
                // dJ/dL_ij = -sum_m (G_im + G_mi) L_mj  (L lower: m >= j)
                let gl: f64 = (j..d).map(|m| (ga[i * d + m] + ga[m * d + i]) * f.l[m * d + j]).sum();
                blk[layout.lfac() + t] = -gl * inv_n;
            }
            for j in 0..i {
                blk[layout.skew() + super::layout::skew_index(i, j)] =
                    (ga[i * d + j] - ga[j * d + i]) * inv_n;
            }
        }
    }
    (cost * inv_n, grad)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seds::rng::SplitMix64;

    #[test]
    fn analytic_gradient_matches_central_differences() {
        for dim in [1, 2, 3] {
            let layout = Layout { dim, k: 3 };
            let mut rng = SplitMix64::new(11 + dim as u64);
            let mut draw = || 2.0 * rng.next_f64() - 1.0;
            let theta: Vec<f64> = (0..layout.len()).map(|_| 0.7 * draw()).collect();
            let e: Vec<f64> = (0..40 * dim).map(|_| draw()).collect();
            let v: Vec<f64> = (0..40 * dim).map(|_| draw()).collect();
            let (_, g) = evaluate(layout, 1e-2, &theta, &e, &v);
            for p in 0..theta.len() {
                let h = 1e-6;
                let (mut tp, mut tm) = (theta.clone(), theta.clone());
                tp[p] += h;
                tm[p] -= h;
                let fd = (evaluate(layout, 1e-2, &tp, &e, &v).0 - evaluate(layout, 1e-2, &tm, &e, &v).0)
                    / (2.0 * h);
                assert!(
                    (fd - g[p]).abs() <= 1e-6 * (1.0 + fd.abs()),
                    "dim {dim} param {p}: fd {fd} vs {}",
                    g[p]
                );
            }
        }
    }
}
