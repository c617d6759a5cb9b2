//! Regular 2-D grids of values over a [`Rect`], with bilinear interpolation.

use glam::DVec2;

use crate::error::{Error, Result};
use crate::geometry::Rect;

/// Values that can be linearly interpolated: `lerp(a, b, t) = (1 - t) a + t b`.
pub trait Lerp: Copy {
    /// `(1 - t) a + t b`, componentwise. O(size of `Self`).
    fn lerp(a: Self, b: Self, t: f64) -> Self;
}

impl Lerp for f64 {
    fn lerp(a: Self, b: Self, t: f64) -> Self {
        a + t * (b - a)
    }
}

/// Fixed-size arrays of any length `N` (glam has no `N`-vector): componentwise `a + t (b - a)`.
impl<const N: usize> Lerp for [f64; N] {
    fn lerp(a: Self, b: Self, t: f64) -> Self {
        std::array::from_fn(|k| a[k] + t * (b[k] - a[k]))
    }
}

/// glam's `DVec2::lerp_monotonic`, `a + (b - a) t`: the same rounding as the `f64` and array forms
/// (not `DVec2::lerp`, which forms `a (1 - t) + b t`).
impl Lerp for DVec2 {
    fn lerp(a: Self, b: Self, t: f64) -> Self {
        a.lerp_monotonic(b, t)
    }
}

/// `nx * ny` values at the nodes of a regular grid spanning `rect` corner to corner, row-major:
/// node `(i, j)` sits at `rect.lerp(i / (nx - 1), j / (ny - 1))` and is stored at `values[j * nx + i]`.
/// Invariants (checked at construction): `nx, ny >= 2`, `values.len() == nx * ny`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid<T> {
    nx: usize,
    ny: usize,
    rect: Rect,
    values: Vec<T>,
}

impl<T> Grid<T> {
    /// Wraps row-major `values`. Errors: [`Error::TooFewPoints`] if `nx < 2` or `ny < 2`,
    /// [`Error::DimensionMismatch`] if `values.len() != nx * ny`. O(1).
    pub fn new(rect: Rect, nx: usize, ny: usize, values: Vec<T>) -> Result<Self> {
        check_shape(nx, ny)?;
        let expected = nx.checked_mul(ny).ok_or(Error::OutOfRange {
            what: "grid node count nx * ny",
            value: f64::INFINITY,
            allowed: "fits in usize",
        })?;
        if values.len() != expected {
            return Err(Error::DimensionMismatch { what: "grid values", expected, got: values.len() });
        }
        Ok(Self { nx, ny, rect, values })
    }

    /// Evaluates `f` at every node, row by row. Cost: `nx * ny` calls of `f`, one allocation.
    ///
    /// ```
    /// use gpmds::{geometry::Rect, grid::Grid};
    /// let r = Rect::new([0.0, 0.0], [1.0, 2.0]).unwrap();
    /// let g = Grid::from_fn(r, 3, 3, |p| p[0] + p[1]).unwrap();
    /// assert_eq!(g.get(2, 1), Some(&2.0));
    /// assert_eq!(g.sample([0.25, 0.5]), Some(0.75));
    /// ```
    pub fn from_fn(rect: Rect, nx: usize, ny: usize, mut f: impl FnMut([f64; 2]) -> T) -> Result<Self> {
        check_shape(nx, ny)?;
        let mut values = Vec::with_capacity(nx.saturating_mul(ny));
        for j in 0..ny {
            for i in 0..nx {
                values.push(f(node_position(&rect, nx, ny, i, j)));
            }
        }
        Self::new(rect, nx, ny, values)
    }

    /// The 2 x 2 grid of `value` over `rect` (a constant field). O(1).
    pub fn constant(rect: Rect, value: T) -> Self
    where
        T: Clone,
    {
        Self { nx: 2, ny: 2, rect, values: vec![value; 4] }
    }

    /// Nodes along x.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Nodes along y.
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// The spanned rectangle (its corners are nodes).
    pub fn rect(&self) -> &Rect {
        &self.rect
    }

    /// Row-major values (`values[j * nx + i]`).
    pub fn values(&self) -> &[T] {
        &self.values
    }

    /// Node spacing `(width / (nx - 1), height / (ny - 1))`.
    pub fn spacing(&self) -> [f64; 2] {
        [self.rect.width() / (self.nx - 1) as f64, self.rect.height() / (self.ny - 1) as f64]
    }

    /// The position of node `(i, j)` (not bounds-checked: any index extrapolates linearly). O(1).
    pub fn node(&self, i: usize, j: usize) -> [f64; 2] {
        node_position(&self.rect, self.nx, self.ny, i, j)
    }

    /// The value at node `(i, j)`, `None` past the edge. O(1).
    pub fn get(&self, i: usize, j: usize) -> Option<&T> {
        if i < self.nx && j < self.ny { self.values.get(j * self.nx + i) } else { None }
    }

    /// Consumes the grid, returning its row-major values.
    pub fn into_values(self) -> Vec<T> {
        self.values
    }
}

impl<T: Lerp> Grid<T> {
    /// Bilinear interpolation of the four nodes around `p`:
    /// `v = (1-u)(1-w) v00 + u(1-w) v10 + (1-u)w v01 + u w v11` with cell fractions `(u, w)`.
    /// Exact at nodes; `None` if `p` is outside the rect or not finite. O(1).
    pub fn sample(&self, p: [f64; 2]) -> Option<T> {
        if !self.rect.contains(p) {
            return None;
        }
        let [u, w] = self.rect.unlerp(p);
        let fx = u * (self.nx - 1) as f64;
        let fy = w * (self.ny - 1) as f64;
        // `contains` bounds these to [0, n - 1]; the clamps keep the top edge in the last cell.
        let i = (fx.floor() as usize).min(self.nx - 2);
        let j = (fy.floor() as usize).min(self.ny - 2);
        let (tx, ty) = (fx - i as f64, fy - j as f64);
        let v00 = *self.get(i, j)?;
        let v10 = *self.get(i + 1, j)?;
        let v01 = *self.get(i, j + 1)?;
        let v11 = *self.get(i + 1, j + 1)?;
        Some(T::lerp(T::lerp(v00, v10, tx), T::lerp(v01, v11, tx), ty))
    }
}

fn check_shape(nx: usize, ny: usize) -> Result<()> {
    if nx < 2 {
        return Err(Error::TooFewPoints { what: "grid nodes along x", needed: 2, got: nx });
    }
    if ny < 2 {
        return Err(Error::TooFewPoints { what: "grid nodes along y", needed: 2, got: ny });
    }
    Ok(())
}

fn node_position(rect: &Rect, nx: usize, ny: usize, i: usize, j: usize) -> [f64; 2] {
    rect.lerp(i as f64 / (nx - 1) as f64, j as f64 / (ny - 1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_reproduces_affine_functions() {
        let r = Rect::new([-1.0, 0.5], [2.0, 3.0]).unwrap();
        let f = |p: [f64; 2]| [2.0 * p[0] - p[1] + 0.5, p[0] + 3.0 * p[1]];
        let g = Grid::from_fn(r, 7, 4, f).unwrap();
        for k in 0..50 {
            let p = r.lerp((k as f64 * 0.137) % 1.0, (k as f64 * 0.291) % 1.0);
            let s = g.sample(p).unwrap();
            let e = f(p);
            assert!((s[0] - e[0]).abs() < 1e-12 && (s[1] - e[1]).abs() < 1e-12, "{p:?}");
        }
        assert_eq!(g.sample(r.max()), Some(f(r.max())));
        assert_eq!(g.sample([3.0, 1.0]), None);
    }

    #[test]
    fn shape_is_validated() {
        let r = Rect::new([0.0, 0.0], [1.0, 1.0]).unwrap();
        assert!(matches!(Grid::new(r, 1, 3, vec![0.0; 3]), Err(Error::TooFewPoints { .. })));
        assert!(matches!(Grid::new(r, 2, 3, vec![0.0; 5]), Err(Error::DimensionMismatch { .. })));
        assert!(Grid::new(r, 2, 3, vec![0.0; 6]).is_ok());
    }
}
