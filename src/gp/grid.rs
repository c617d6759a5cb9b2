//! Posterior means on a regular 2-D grid, using the kernel's separability and its cut-off.

use super::GaussianProcess;
use crate::error::{Error, Result, ensure_finite};

/// GP means on an `nx x ny` grid; grid node `(i, j)` sits at `origin + (i step[0], j step[1])`.
#[derive(Debug, Clone, PartialEq)]
pub struct GridMeans {
    /// Nodes along x.
    pub nx: usize,
    /// Nodes along y.
    pub ny: usize,
    /// Position of node (0, 0).
    pub origin: [f64; 2],
    /// Node spacing along x and y.
    pub step: [f64; 2],
    /// `P + 1` columns (each output, then the influence `a(x)^T 1`), each row-major `ny x nx`
    /// (node `(i, j)` at `j * nx + i`).
    pub columns: Vec<Vec<f64>>,
}

impl GridMeans {
    /// Value of column `c` at node `(i, j)`.
    pub fn at(&self, c: usize, i: usize, j: usize) -> f64 {
        self.columns[c][j * self.nx + i]
    }
}

impl GaussianProcess {
    /// Means of all outputs and the influence on a grid (2-D inputs only).
    ///
    /// The kernel factorises, `k(x, x') = sigma_f^2 e_x(x_1 - x'_1) e_y(x_2 - x'_2)`, so each training
    /// point adds `w_i e_y(j) e_x(i)` over the grid window within the cut-off radius: one exponential per
    /// window row/column and a contiguous multiply-add per node. Cost O(M (w_x + w_y) + M w_x w_y (P + 1))
    /// with `w = 2 r / step` the window width (only the disc of radius `r` is visited, ~pi/4 of the square); error bound as [`GaussianProcess::cutoff_error_bound`].
    pub fn grid_means(&self, origin: [f64; 2], step: [f64; 2], nx: usize, ny: usize) -> Result<GridMeans> {
        if self.input_dim != 2 {
            return Err(Error::DimensionMismatch {
                what: "grid_means input dimension",
                expected: 2,
                got: self.input_dim,
            });
        }
        ensure_finite("grid origin", &origin)?;
        for s in step {
            if !(s > 0.0 && s.is_finite()) {
                return Err(Error::OutOfRange { what: "grid step", value: s, allowed: "finite and > 0" });
            }
        }
        if nx == 0 || ny == 0 || nx.saturating_mul(ny) > 1 << 24 {
            return Err(Error::OutOfRange {
                what: "grid size",
                value: nx as f64 * ny as f64,
                allowed: "1 <= nx * ny <= 2^24",
            });
        }
        let cols = self.cols();
        let mut columns = vec![vec![0.0; nx * ny]; cols];
        let radius = self.kernel.cutoff_radius(self.cutoff);
        let scale = self.kernel.exponent_scale();
        let mut ex = vec![0.0; nx];
        let mut ey = vec![0.0; ny];
        let mut coef = vec![0.0; cols];
        for (i, x) in self.inputs.chunks_exact(2).enumerate() {
            let Some((i0, i1)) = window(x[0], origin[0], step[0], radius, nx) else { continue };
            let Some((j0, j1)) = window(x[1], origin[1], step[1], radius, ny) else { continue };
            for (a, e) in ex[i0..=i1].iter_mut().enumerate() {
                let dx = origin[0] + (i0 + a) as f64 * step[0] - x[0];
                *e = (scale * dx * dx).exp();
            }
            for (b, e) in ey[j0..=j1].iter_mut().enumerate() {
                let dy = origin[1] + (j0 + b) as f64 * step[1] - x[1];
                *e = self.kernel.signal_var * (scale * dy * dy).exp();
            }
            let w = &self.weights[i * cols..(i + 1) * cols];
            for j in j0..=j1 {
                // Only the chord of the cut-off disc at this row: |dx| <= sqrt(r^2 - dy^2).
                let dy = origin[1] + j as f64 * step[1] - x[1];
                let half = (radius * radius - dy * dy).max(0.0).sqrt();
                let Some((a0, a1)) = window(x[0], origin[0], step[0], half, nx) else { continue };
                let (a0, a1) = (a0.max(i0), a1.min(i1));
                if a0 > a1 {
                    continue;
                }
                for (c, wc) in coef.iter_mut().zip(w) {
                    *c = ey[j] * wc;
                }
                for (column, &c) in columns.iter_mut().zip(&coef) {
                    let row = &mut column[j * nx + a0..=j * nx + a1];
                    for (out, e) in row.iter_mut().zip(&ex[a0..=a1]) {
                        *out += c * e;
                    }
                }
            }
        }
        Ok(GridMeans { nx, ny, origin, step, columns })
    }
}

/// Index range of grid nodes within `radius` of `x`, or `None` if empty.
fn window(x: f64, origin: f64, step: f64, radius: f64, n: usize) -> Option<(usize, usize)> {
    let lo = ((x - radius - origin) / step).ceil().max(0.0);
    let hi = ((x + radius - origin) / step).floor().min((n - 1) as f64);
    (lo <= hi).then_some((lo as usize, hi as usize))
}
