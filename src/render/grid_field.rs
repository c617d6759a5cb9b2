//! The reshaped field on a grid: the exact original dynamics times the modulation interpolated
//! between grid nodes, O(1) per evaluation whatever M is.

use glam::DVec2;

use crate::dynamics::{BaseDynamics, Dynamics};
use crate::error::Result;
use crate::geometry::Rect;
use crate::grid::Grid;
use crate::model::ModulationGrid;

/// The reshaped field evaluated from a [`ModulationGrid`]: `xdot = M(x) f(x)` with the exact original
/// dynamics `f` and `M` interpolated bilinearly between grid nodes ([`Grid::sample`]); `M = I` outside
/// the grid. O(1) per evaluation, no trigonometry (the tracer calls it ~5 times per streamline point).
///
/// `M` is interpolated through its gain `g = (1 + kappa) (cos phi, sin phi)`, `M = [[g0, -g1], [g1, g0]]`
/// (see [`modulation_gains`]), applied as the complex product `g.rotate(f)` (`DVec2::rotate`); at the
/// nodes this is exactly the model's `(1 + kappa) R(phi)`.
#[derive(Debug, Clone, Copy)]
pub struct GridField<'a> {
    /// Original dynamics `f`.
    pub base: &'a BaseDynamics,
    /// [`modulation_gains`] of the effective modulation on the grid.
    pub gains: &'a Grid<DVec2>,
}

/// The rectangle spanned by `grid`'s nodes. Errors: a degenerate or non-finite grid.
pub fn grid_rect(grid: &ModulationGrid) -> Result<Rect> {
    let far = |k: usize, n: usize| grid.origin[k] + (n.max(1) - 1) as f64 * grid.step[k];
    Rect::new(grid.origin, [far(0, grid.nx), far(1, grid.ny)])
}

/// Per-node gain `(1 + kappa) (cos phi, sin phi)` (`DVec2::from_angle(phi)` scaled) of `grid`'s
/// modulation, on the same nodes. Errors: a grid [`Grid::new`] refuses. O(nodes).
pub fn modulation_gains(grid: &ModulationGrid) -> Result<Grid<DVec2>> {
    let gains = grid
        .phi
        .iter()
        .zip(&grid.kappa)
        .map(|(&phi, &kappa)| (1.0 + kappa) * DVec2::from_angle(phi))
        .collect();
    Grid::new(grid_rect(grid)?, grid.nx, grid.ny, gains)
}

impl GridField<'_> {
    /// Bilinear gain at `x`; `(1, 0)` (identity) outside the grid. O(1).
    pub fn gain(&self, x: [f64; 2]) -> DVec2 {
        self.gains.sample(x).unwrap_or(DVec2::X)
    }
}

impl Dynamics for GridField<'_> {
    fn dim(&self) -> usize {
        2
    }

    fn attractor(&self) -> &[f64] {
        self.base.attractor()
    }

    fn velocity_into(&self, x: &[f64], out: &mut [f64]) {
        let mut f = [0.0; 2];
        self.base.velocity_into(x, &mut f);
        let (Some(&x0), Some(&x1)) = (x.first(), x.get(1)) else { return };
        out[..2].copy_from_slice(&self.gain([x0, x1]).rotate(DVec2::from(f)).to_array());
    }
}
