//! A uniform hash grid over the first (up to three) coordinates, for radius queries.

use std::collections::HashMap;

/// Buckets point indices by the cell of side `cell` containing their first `min(D, 3)` coordinates.
///
/// A query at `x` visits the `3^k` cells around `x` (k = indexed coordinates), so with `cell >= r` it
/// returns a superset of the points within distance `r` of `x` (projection never increases distances).
/// Insert O(1), query O(3^k + points returned).
#[derive(Debug, Clone, Default)]
pub struct CellIndex {
    cell: f64,
    dims: usize,
    cells: HashMap<[i64; 3], Vec<u32>>,
}

impl CellIndex {
    /// An empty index for `input_dim`-dimensional points with cell side `cell > 0`.
    pub fn new(input_dim: usize, cell: f64) -> Self {
        Self { cell, dims: input_dim.min(3), cells: HashMap::new() }
    }

    /// Cell side.
    pub fn cell(&self) -> f64 {
        self.cell
    }

    fn key(&self, x: &[f64]) -> [i64; 3] {
        let mut key = [0i64; 3];
        for (k, xi) in key.iter_mut().zip(x).take(self.dims) {
            // `as` saturates for huge or non-finite values, which keeps every point in some cell.
            *k = (xi / self.cell).floor() as i64;
        }
        key
    }

    /// Adds point `index` located at `x`.
    pub fn insert(&mut self, index: usize, x: &[f64]) {
        let key = self.key(x);
        self.cells.entry(key).or_default().push(index as u32);
    }

    /// Replaces the contents with `points` (row-major, `dim` coordinates each). O(M).
    pub fn rebuild(&mut self, points: &[f64], dim: usize) {
        self.cells.clear();
        for (i, x) in points.chunks_exact(dim.max(1)).enumerate() {
            self.insert(i, x);
        }
    }

    /// Calls `visit(i)` for every indexed point whose cell neighbours the cell of `x`.
    pub fn for_each_near(&self, x: &[f64], mut visit: impl FnMut(usize)) {
        let centre = self.key(x);
        let span = |d: usize| if d < self.dims { -1..=1 } else { 0..=0 };
        for dx in span(0) {
            for dy in span(1) {
                for dz in span(2) {
                    let key = [
                        centre[0].saturating_add(dx),
                        centre[1].saturating_add(dy),
                        centre[2].saturating_add(dz),
                    ];
                    if let Some(bucket) = self.cells.get(&key) {
                        bucket.iter().for_each(|&i| visit(i as usize));
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn query_returns_every_point_within_one_cell_side() {
        let pts: Vec<f64> = (0..400)
            .flat_map(|i| [((i * 37) % 101) as f64 / 50.0 - 1.0, ((i * 53) % 97) as f64 / 48.0 - 1.0])
            .collect();
        let mut index = CellIndex::new(2, 0.3);
        index.rebuild(&pts, 2);
        let q = [0.1, -0.2];
        let mut found = Vec::new();
        index.for_each_near(&q, |i| found.push(i));
        for (i, p) in pts.chunks_exact(2).enumerate() {
            if (p[0] - q[0]).hypot(p[1] - q[1]) <= 0.3 {
                assert!(found.contains(&i), "point {i} at {p:?} missed");
            }
        }
        assert!(found.len() < 400);
    }
}
