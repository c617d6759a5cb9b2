//! Where each SEDS parameter lives in the flat vector `theta` that L-BFGS optimises, and how a block of
//! it turns into the matrices of one component.
//!
//! Per component k (in this order, `T = D(D+1)/2`, `Q = D(D-1)/2`):
//! `alpha_k` (1, prior logit), `mu_k` (D, gating mean), `C_k` (T, lower Cholesky factor of the gating
//! covariance row by row, diagonal stored as its logarithm), `L_k` (T, lower-triangular, free),
//! `S_k` (Q, strict lower triangle of a skew-symmetric matrix). All in normalised coordinates.

/// Shape of the parameter vector for dimension `dim` and `k` components.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Layout {
    /// State dimension D.
    pub dim: usize,
    /// Number of components K.
    pub k: usize,
}

/// `i (i + 1) / 2 + j` for `j <= i`: row-major index into a packed lower triangle.
pub(crate) fn tri_index(i: usize, j: usize) -> usize {
    i * (i + 1) / 2 + j
}

/// `i (i - 1) / 2 + j` for `j < i`: row-major index into a packed strict lower triangle.
pub(crate) fn skew_index(i: usize, j: usize) -> usize {
    i * (i - 1) / 2 + j
}

impl Layout {
    /// Packed lower-triangle length `D(D+1)/2`.
    pub fn tri(&self) -> usize {
        self.dim * (self.dim + 1) / 2
    }
    /// Offset of `mu_k` in a block.
    pub fn mean(&self) -> usize {
        1
    }
    /// Offset of `C_k` in a block.
    pub fn chol(&self) -> usize {
        1 + self.dim
    }
    /// Offset of `L_k` in a block.
    pub fn lfac(&self) -> usize {
        1 + self.dim + self.tri()
    }
    /// Offset of `S_k` in a block.
    pub fn skew(&self) -> usize {
        1 + self.dim + 2 * self.tri()
    }
    /// Parameters per component, `1 + D + 2T + Q`.
    pub fn block(&self) -> usize {
        self.skew() + self.dim * self.dim.saturating_sub(1) / 2
    }
    /// Total length `K * block`.
    pub fn len(&self) -> usize {
        self.k * self.block()
    }
}

/// The matrices of one component, all `D x D` row-major.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Factors {
    /// Lower Cholesky factor of the gating covariance (positive diagonal).
    pub c: Vec<f64>,
    /// `log |C| = sum_i log C_ii`.
    pub log_det_c: f64,
    /// The free lower-triangular factor L.
    pub l: Vec<f64>,
    /// `A = -(L L^T + margin I) + S`, so `A + A^T = -2 (L L^T + margin I)` is negative definite.
    pub a: Vec<f64>,
}

impl Factors {
    /// Unpacks one block (length `layout.block()`). O(D^3).
    pub fn new(layout: Layout, block: &[f64], margin: f64) -> Self {
        let d = layout.dim;
        let mut c = vec![0.0; d * d];
        let mut l = vec![0.0; d * d];
        let mut log_det_c = 0.0;
        for i in 0..d {
            for j in 0..=i {
                let t = tri_index(i, j);
                let raw = block[layout.chol() + t];
                if i == j {
                    c[i * d + j] = raw.exp();
                    log_det_c += raw;
                } else {
                    c[i * d + j] = raw;
                }
                l[i * d + j] = block[layout.lfac() + t];
            }
        }
        let mut a = vec![0.0; d * d];
        for i in 0..d {
            for j in 0..d {
                let llt: f64 = (0..=i.min(j)).map(|m| l[i * d + m] * l[j * d + m]).sum();
                a[i * d + j] = -llt - if i == j { margin } else { 0.0 };
            }
        }
        for i in 1..d {
            for j in 0..i {
                let s = block[layout.skew() + skew_index(i, j)];
                a[i * d + j] += s;
                a[j * d + i] -= s;
            }
        }
        Self { c, log_det_c, l, a }
    }

    /// Solves `C u = rhs` (forward substitution) into `u`; returns `|u|^2`. O(D^2).
    pub fn forward(&self, rhs: &[f64], u: &mut [f64]) -> f64 {
        let d = rhs.len();
        let mut q = 0.0;
        for i in 0..d {
            let row = &self.c[i * d..i * d + i];
            let s = rhs[i] - row.iter().zip(&u[..i]).map(|(c, x)| c * x).sum::<f64>();
            u[i] = s / self.c[i * d + i];
            q += u[i] * u[i];
        }
        q
    }

    /// Solves `C^T w = u` (back substitution) into `w`. O(D^2).
    pub fn backward(&self, u: &[f64], w: &mut [f64]) {
        let d = u.len();
        for i in (0..d).rev() {
            let s = u[i] - (i + 1..d).map(|j| self.c[j * d + i] * w[j]).sum::<f64>();
            w[i] = s / self.c[i * d + i];
        }
    }
}
