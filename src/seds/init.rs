//! Initial SEDS parameters from an EM mixture over the joint normalised data `(e, v)` in `R^{2D}`.
//!
//! Gate: `pi_k`, `mu_k` and `Sigma_k` are the x-marginal of component k. Dynamics: the
//! responsibility-weighted least-squares matrix `A~_k = (sum g e v^T)^T (sum g e e^T + lambda I)^{-1}`
//! (regression through `x*`, since `b_k = -A_k x*`), projected onto the feasible set: its skew part becomes
//! `S_k`, its symmetric part `M` has eigenvalues clipped to `<= -2 eps`, and `L_k` is the Cholesky factor
//! of `-M_clipped - eps I` (eigenvalues `>= eps`).

use nalgebra::{DMatrix, SymmetricEigen};

use super::gmm::{Gmm, GmmFit};
use super::layout::{Layout, skew_index, tri_index};
use super::params::{CheckedSedsParams, ComponentCount};
use crate::error::{Error, Result};

/// Fits the joint GMM (fixed K or by BIC). Cost: the EM fits, O(iterations n K D^2).
pub(crate) fn fit_joint_gmm(e: &[f64], v: &[f64], dim: usize, params: &CheckedSedsParams) -> Result<GmmFit> {
    let joint = joint_data(e, v, dim);
    match params.get().components {
        ComponentCount::Fixed(_) => Gmm::fit(&joint, 2 * dim, params.em()),
        ComponentCount::Bic { min, max } => Ok(Gmm::fit_bic(&joint, 2 * dim, min..=max, params.em())?.fit),
    }
}

/// The joint points `(e_n, v_n)` in `R^{2D}`, flat. O(n D).
pub(crate) fn joint_data(e: &[f64], v: &[f64], dim: usize) -> Vec<f64> {
    e.chunks_exact(dim).zip(v.chunks_exact(dim)).flat_map(|(a, b)| a.iter().chain(b).copied()).collect()
}

/// Initial `theta` from the joint mixture. O(n K D^2 + K D^3).
pub(crate) fn initial_theta(gmm: &Gmm, e: &[f64], v: &[f64], dim: usize, margin: f64) -> Result<Vec<f64>> {
    let d = dim;
    let k = gmm.components();
    let layout = Layout { dim, k };
    let b = layout.block();
    let mut theta = vec![0.0; layout.len()];
    let mut resp = vec![0.0; k];
    let mut joint = vec![0.0; 2 * d];
    let mut ve = vec![DMatrix::<f64>::zeros(d, d); k];
    let mut ee = vec![DMatrix::<f64>::zeros(d, d); k];
    for (en, vn) in e.chunks_exact(d).zip(v.chunks_exact(d)) {
        joint[..d].copy_from_slice(en);
        joint[d..].copy_from_slice(vn);
        gmm.responsibilities_into(&joint, &mut resp)?;
        for c in 0..k {
            for i in 0..d {
                for j in 0..d {
                    ve[c][(i, j)] += resp[c] * vn[i] * en[j];
                    ee[c][(i, j)] += resp[c] * en[i] * en[j];
                }
            }
        }
    }
    for c in 0..k {
        let blk = &mut theta[c * b..(c + 1) * b];
        let weight = gmm.weights()[c];
        blk[0] = weight.ln();
        blk[layout.mean()..layout.mean() + d].copy_from_slice(&gmm.mean(c)[..d]);
        let full = gmm.covariance(c);
        let sx = DMatrix::from_fn(d, d, |i, j| full[i * 2 * d + j]);
        let Some(chol) = sx.cholesky() else {
            return Err(Error::DegenerateCovariance { component: c, weight });
        };
        let cl = chol.unpack();
        for i in 0..d {
            for j in 0..=i {
                let t = tri_index(i, j);
                blk[layout.chol() + t] = if i == j { cl[(i, i)].ln() } else { cl[(i, j)] };
            }
        }
        let ridge = 1e-8 * (ee[c].trace() + 1.0);
        let gram = &ee[c] + DMatrix::identity(d, d) * ridge;
        // A~ gram = ve  <=>  gram A~^T = ve^T (gram symmetric).
        let a_tilde = match gram.cholesky() {
            Some(ch) => ch.solve(&ve[c].transpose()).transpose(),
            None => -DMatrix::identity(d, d),
        };
        let sym = (&a_tilde + a_tilde.transpose()) * 0.5;
        let eig = SymmetricEigen::new(sym);
        let lam = eig.eigenvalues.map(|l| {
            let clipped = if l.is_finite() { l.min(-2.0 * margin) } else { -1.0 };
            -clipped - margin
        });
        let p = &eig.eigenvectors * DMatrix::from_diagonal(&lam) * eig.eigenvectors.transpose();
        let p = (&p + p.transpose()) * 0.5;
        let l = match p.cholesky() {
            Some(ch) => ch.unpack(),
            None => DMatrix::identity(d, d) * margin.sqrt(),
        };
        for i in 0..d {
            for j in 0..=i {
                blk[layout.lfac() + tri_index(i, j)] = l[(i, j)];
            }
            for j in 0..i {
                blk[layout.skew() + skew_index(i, j)] = 0.5 * (a_tilde[(i, j)] - a_tilde[(j, i)]);
            }
        }
    }
    Ok(theta)
}
