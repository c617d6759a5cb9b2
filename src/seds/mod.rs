//! SEDS — Stable Estimator of Dynamical Systems (Khansari-Zadeh & Billard, "Learning Stable Nonlinear
//! Dynamical Systems With Gaussian Mixture Models", IEEE T-RO 2011), used as original dynamics.
//!
//! The field is a Gaussian-mixture regression `f(x) = sum_k h_k(x) (A_k x + b_k)` with `b_k = -A_k x*`.
//! Instead of the paper's constrained optimisation, stability is built into the parameters:
//! `A_k = -(L_k L_k^T + eps I) + S_k` (lower-triangular `L_k`, skew-symmetric `S_k`), so
//! `A_k + A_k^T` is negative definite for every parameter value and `V = |x - x*|^2` is a Lyapunov
//! function, `dV/dt = 2 sum_k h_k (x - x*)^T A_k (x - x*) < 0` for `x != x*` (see [`Seds`]). The gate
//! (priors by softmax, free means, covariances by Cholesky factors) only mixes stable systems.
//!
//! Training ([`SedsTrainer`]): normalise `(x - x*)/s_x`, `xdot/s_v`; fit a joint GMM over `(x, xdot)` by
//! EM ([`Gmm`]); project it onto the stable parameterisation; minimise the paper's MSE objective with
//! L-BFGS (argmin) using analytic gradients.

mod em;
mod gmm;
mod init;
mod layout;
mod model;
mod objective;
mod params;
mod rng;
mod train;

pub use em::EmRun;
pub use gmm::{BicSelection, CheckedGmmParams, Gmm, GmmFit, GmmParams};
pub use model::Seds;
pub use params::{CheckedSedsParams, ComponentCount, SedsParams, TrainingSet};
pub use rng::SplitMix64;
pub use train::{Progress, SedsTrainer};
