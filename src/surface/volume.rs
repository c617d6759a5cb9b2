//! The sampled field: [`Volume`] and its stepped build [`VolumeBuild`].

use glam::DVec3;

use crate::error::{Error, Result, ensure_finite};

/// Values at the nodes of a regular `nx * ny * nz` grid spanning the box `min..max` corner to corner:
/// node `(i, j, k)` sits at `min + (i / (nx - 1), j / (ny - 1), k / (nz - 1)) * (max - min)` and is
/// stored at `values[(k * ny + j) * nx + i]` (x fastest, then y, then z).
///
/// Invariants (checked at construction): every `n >= 2`, `nx * ny * nz` fits in `usize` and equals
/// `values.len()`, `min` and `max` are finite with `min < max` on every axis. The values themselves may
/// be NaN or infinite; [`level_set`](super::level_set) skips the cells that touch such a node.
#[derive(Debug, Clone, PartialEq)]
pub struct Volume {
    min: DVec3,
    max: DVec3,
    dims: [usize; 3],
    values: Vec<f64>,
}

impl Volume {
    /// Wraps `values` (layout as in [`Volume`]). Errors: [`Error::TooFewPoints`] if a dimension is
    /// below 2, [`Error::OutOfRange`] if the node count overflows `usize` or an extent `max - min` is
    /// not finite and positive, [`Error::NonFinite`] for a NaN or infinite corner coordinate,
    /// [`Error::DimensionMismatch`] if `values.len()` is not the node count. O(1).
    pub fn new(min: DVec3, max: DVec3, dims: [usize; 3], values: Vec<f64>) -> Result<Self> {
        let expected = check_shape(min, max, dims)?;
        if values.len() != expected {
            return Err(Error::DimensionMismatch { what: "volume values", expected, got: values.len() });
        }
        Ok(Self { min, max, dims, values })
    }

    /// Evaluates `f` at every node in storage order. Errors as [`Volume::new`] (checked before any call
    /// of `f`). Cost: `nx * ny * nz` calls of `f`, one allocation.
    ///
    /// ```
    /// use glam::DVec3;
    /// use gpmds::surface::Volume;
    /// let v = Volume::from_fn(DVec3::ZERO, DVec3::new(2.0, 1.0, 1.0), [3, 2, 2], |p| p.x + 10.0 * p.z)?;
    /// assert_eq!(v.get(1, 0, 1), Some(11.0));
    /// assert_eq!(v.node(2, 1, 0), DVec3::new(2.0, 1.0, 0.0));
    /// # Ok::<(), gpmds::Error>(())
    /// ```
    pub fn from_fn(
        min: DVec3,
        max: DVec3,
        dims: [usize; 3],
        mut f: impl FnMut(DVec3) -> f64,
    ) -> Result<Self> {
        let count = check_shape(min, max, dims)?;
        let values = (0..count).map(|n| f(node_at(min, max, dims, n))).collect();
        Self::new(min, max, dims, values)
    }

    /// Nodes along x, y and z.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The box's lower corner (node `(0, 0, 0)`).
    pub fn min(&self) -> DVec3 {
        self.min
    }

    /// The box's upper corner (node `(nx - 1, ny - 1, nz - 1)`, up to rounding).
    pub fn max(&self) -> DVec3 {
        self.max
    }

    /// Node spacing `(max - min) / (dims - 1)` per axis.
    pub fn spacing(&self) -> DVec3 {
        let [nx, ny, nz] = self.dims;
        (self.max - self.min) / DVec3::new((nx - 1) as f64, (ny - 1) as f64, (nz - 1) as f64)
    }

    /// The position of node `(i, j, k)` (not bounds-checked: any index extrapolates linearly). O(1).
    pub fn node(&self, i: usize, j: usize, k: usize) -> DVec3 {
        node_position(self.min, self.max, self.dims, [i, j, k])
    }

    /// The value at node `(i, j, k)`, `None` past the edge. O(1).
    pub fn get(&self, i: usize, j: usize, k: usize) -> Option<f64> {
        self.index(i, j, k).and_then(|n| self.values.get(n).copied())
    }

    /// All values in storage order (`values[(k * ny + j) * nx + i]`).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The storage index of node `(i, j, k)`, `None` past the edge.
    pub(super) fn index(&self, i: usize, j: usize, k: usize) -> Option<usize> {
        let [nx, ny, nz] = self.dims;
        (i < nx && j < ny && k < nz).then(|| (k * ny + j) * nx + i)
    }
}

/// [`Volume::from_fn`] spread over calls: each [`VolumeBuild::advance`] evaluates the next nodes in
/// storage order, and [`VolumeBuild::finish`] gives the same volume bit for bit however the work was
/// split (the nodes are evaluated at the same positions in the same order). For an app that keeps the
/// previous surface on screen while a slow field (a GP's variance) is sampled over frames.
#[derive(Debug, Clone)]
pub struct VolumeBuild {
    min: DVec3,
    max: DVec3,
    dims: [usize; 3],
    count: usize,
    values: Vec<f64>,
}

impl VolumeBuild {
    /// An empty build of a volume over `min..max` with `dims` nodes. Errors as [`Volume::new`]. O(1)
    /// (the values are allocated as they come).
    pub fn new(min: DVec3, max: DVec3, dims: [usize; 3]) -> Result<Self> {
        let count = check_shape(min, max, dims)?;
        Ok(Self { min, max, dims, count, values: Vec::new() })
    }

    /// Evaluates `f` at up to `max_nodes` further nodes; returns true once every node is done (at once
    /// if it already was, whatever `max_nodes`). Cost: that many calls of `f`.
    pub fn advance(&mut self, max_nodes: usize, mut f: impl FnMut(DVec3) -> f64) -> bool {
        let start = self.values.len();
        let end = start.saturating_add(max_nodes).min(self.count);
        let (min, max, dims) = (self.min, self.max, self.dims);
        self.values.extend((start..end).map(|n| f(node_at(min, max, dims, n))));
        self.is_done()
    }

    /// Whether every node has been evaluated.
    pub fn is_done(&self) -> bool {
        self.values.len() == self.count
    }

    /// Nodes evaluated so far.
    pub fn nodes_done(&self) -> usize {
        self.values.len()
    }

    /// The total node count `nx * ny * nz`.
    pub fn node_count(&self) -> usize {
        self.count
    }

    /// The fraction of nodes evaluated, in `[0, 1]` (1 once done).
    pub fn progress(&self) -> f64 {
        self.values.len() as f64 / self.count as f64
    }

    /// The volume once every node is done, `None` before.
    pub fn finish(self) -> Option<Volume> {
        if !self.is_done() {
            return None;
        }
        Some(Volume { min: self.min, max: self.max, dims: self.dims, values: self.values })
    }
}

/// Validates a volume's box and dimensions, returning the node count.
fn check_shape(min: DVec3, max: DVec3, dims: [usize; 3]) -> Result<usize> {
    const AXES: [&str; 3] = ["volume nodes along x", "volume nodes along y", "volume nodes along z"];
    for (what, &n) in AXES.into_iter().zip(&dims) {
        if n < 2 {
            return Err(Error::TooFewPoints { what, needed: 2, got: n });
        }
    }
    ensure_finite("volume min corner", &min.to_array())?;
    ensure_finite("volume max corner", &max.to_array())?;
    for extent in (max - min).to_array() {
        if !(extent > 0.0 && extent.is_finite()) {
            return Err(Error::OutOfRange {
                what: "volume extent (max - min)",
                value: extent,
                allowed: "finite and > 0 on every axis",
            });
        }
    }
    dims.iter().try_fold(1_usize, |acc, &n| acc.checked_mul(n)).ok_or(Error::OutOfRange {
        what: "volume node count nx * ny * nz",
        value: f64::INFINITY,
        allowed: "fits in usize",
    })
}

/// The position of node `(i, j, k)`, the one formula every constructor uses.
fn node_position(min: DVec3, max: DVec3, dims: [usize; 3], [i, j, k]: [usize; 3]) -> DVec3 {
    let [nx, ny, nz] = dims;
    let u = DVec3::new(i as f64 / (nx - 1) as f64, j as f64 / (ny - 1) as f64, k as f64 / (nz - 1) as f64);
    min + u * (max - min)
}

/// The position of the node at storage index `n`.
fn node_at(min: DVec3, max: DVec3, dims: [usize; 3], n: usize) -> DVec3 {
    let [nx, ny, _] = dims;
    node_position(min, max, dims, [n % nx, (n / nx) % ny, n / (nx * ny)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_is_validated() {
        let (lo, hi) = (DVec3::ZERO, DVec3::ONE);
        assert!(matches!(Volume::new(lo, hi, [2, 1, 2], vec![0.0; 4]), Err(Error::TooFewPoints { .. })));
        assert!(matches!(Volume::new(lo, hi, [2, 2, 2], vec![0.0; 7]), Err(Error::DimensionMismatch { .. })));
        let flat = DVec3::new(1.0, 0.0, 1.0);
        assert!(matches!(Volume::new(lo, flat, [2, 2, 2], vec![0.0; 8]), Err(Error::OutOfRange { .. })));
        let nan = DVec3::new(f64::NAN, 0.0, 0.0);
        assert!(matches!(Volume::new(nan, hi, [2, 2, 2], vec![0.0; 8]), Err(Error::NonFinite { .. })));
        let huge = [usize::MAX / 2, 3, 2];
        assert!(matches!(VolumeBuild::new(lo, hi, huge), Err(Error::OutOfRange { .. })));
        assert!(Volume::new(lo, hi, [2, 2, 2], vec![f64::NAN; 8]).is_ok());
    }

    #[test]
    fn layout_is_x_fastest() {
        let v = Volume::from_fn(DVec3::ZERO, DVec3::new(3.0, 2.0, 1.0), [4, 3, 2], |p| {
            p.x + 10.0 * p.y + 100.0 * p.z
        })
        .unwrap();
        assert_eq!(v.values()[(3 + 2) * 4 + 3], 123.0); // (k * ny + j) * nx + i at (3, 2, 1)
        assert_eq!(v.get(3, 2, 1), Some(123.0));
        assert_eq!(v.get(4, 0, 0), None);
        assert_eq!(v.index(3, 2, 1), Some(23));
        assert_eq!(v.spacing(), DVec3::ONE);
    }

    #[test]
    fn build_reports_progress() {
        let mut b = VolumeBuild::new(DVec3::ZERO, DVec3::ONE, [2, 2, 3]).unwrap();
        assert_eq!(b.progress(), 0.0);
        assert!(!b.advance(0, |_| 0.0));
        assert!(!b.advance(6, |_| 1.0));
        assert_eq!((b.nodes_done(), b.node_count(), b.progress()), (6, 12, 0.5));
        assert!(b.clone().finish().is_none());
        assert!(b.advance(usize::MAX, |_| 2.0));
        assert!(b.advance(5, |_| unreachable!()));
        assert_eq!(b.progress(), 1.0);
        assert_eq!(b.finish().unwrap().values().len(), 12);
    }
}
