//! A lower-triangular Cholesky factor `L` (with `L L^T = K`) that grows and shrinks one row at a time.
//!
//! Storage is packed row-major: row `i` holds `L[i][0..=i]` contiguously, so appending a row is a `Vec`
//! push and both triangular solves stream through memory in order.

use crate::error::{Error, Result};

/// Packed lower-triangular factor of an `n x n` symmetric positive definite matrix.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IncrementalCholesky {
    n: usize,
    packed: Vec<f64>,
}

/// Offset of row `i` in packed storage.
#[inline]
fn row_start(i: usize) -> usize {
    i * (i + 1) / 2
}

/// Four-accumulator dot product (lets the compiler vectorise without reassociation licence).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let chunks = n / 4;
    for c in 0..chunks {
        let i = 4 * c;
        acc[0] += a[i] * b[i];
        acc[1] += a[i + 1] * b[i + 1];
        acc[2] += a[i + 2] * b[i + 2];
        acc[3] += a[i + 3] * b[i + 3];
    }
    let mut tail = 0.0;
    for i in 4 * chunks..n {
        tail += a[i] * b[i];
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

impl IncrementalCholesky {
    /// The empty factor (n = 0).
    pub fn new() -> Self {
        Self::default()
    }

    /// Factors a dense symmetric matrix given row-major (`n*n` entries) from scratch. O(n^3 / 3).
    /// Errors with [`Error::NotPositiveDefinite`] if a pivot is not positive.
    pub fn from_dense(n: usize, k: &[f64]) -> Result<Self> {
        let mut chol = Self::new();
        for i in 0..n {
            chol.push_row(&k[i * n..i * n + i], k[i * n + i], &mut vec![0.0; i], 0.0)?;
        }
        Ok(chol)
    }

    /// The factor whose rows are given packed (row `i` is `L[i][0..=i]`, `n (n + 1) / 2` entries in
    /// all), as built by a dense factorisation elsewhere; the caller guarantees the entries are a
    /// Cholesky factor with positive diagonal. O(1).
    #[cfg(all(feature = "dense-refactor", not(target_arch = "wasm32")))]
    pub(crate) fn from_packed_rows(n: usize, packed: Vec<f64>) -> Self {
        debug_assert_eq!(packed.len(), row_start(n));
        Self { n, packed }
    }

    /// Dimension `n`.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when `n = 0`.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Row `i` of `L`: the entries `L[i][0..=i]`.
    #[inline]
    pub fn row(&self, i: usize) -> &[f64] {
        &self.packed[row_start(i)..row_start(i + 1)]
    }

    /// `L[i][i]`.
    #[inline]
    pub fn diag(&self, i: usize) -> f64 {
        self.packed[row_start(i) + i]
    }

    /// `log det(L L^T) = 2 sum_i ln L_ii`. O(n).
    pub fn log_det(&self) -> f64 {
        2.0 * (0..self.n).map(|i| self.diag(i).ln()).sum::<f64>()
    }

    /// Appends the row/column `(a, c)` of the bordered matrix `[[K, a], [a^T, c]]`.
    ///
    /// Computes `l = L^{-1} a` (into `l_out`, length n) and the pivot `d = sqrt(c - l.l)`, then stores
    /// `[l^T, d]` as the new last row. O(n^2).
    ///
    /// `pivot_floor` is a known lower bound on `c - l.l` in exact arithmetic (0 if none): a computed value
    /// in `(floor / 2, floor)` is rounding and is lifted to `floor`; one at or below `floor / 2` (or `<= 0`)
    /// is an [`Error::NotPositiveDefinite`], and then nothing changes.
    pub fn push_row(&mut self, a: &[f64], c: f64, l_out: &mut [f64], pivot_floor: f64) -> Result<()> {
        let n = self.n;
        l_out[..n].copy_from_slice(&a[..n]);
        self.forward_solve(&mut l_out[..n]);
        let pivot_sq = c - dot(&l_out[..n], &l_out[..n]);
        if !(pivot_sq > 0.0 && pivot_sq > 0.5 * pivot_floor && pivot_sq.is_finite()) {
            return Err(Error::NotPositiveDefinite { row: n, pivot: pivot_sq });
        }
        let pivot_sq = pivot_sq.max(pivot_floor);
        self.packed.extend_from_slice(&l_out[..n]);
        self.packed.push(pivot_sq.sqrt());
        self.n += 1;
        Ok(())
    }

    /// Solves `L_k x = b` in place for the leading `k x k` block, `k = min(b.len(), n)` (entries past
    /// `k` are left alone): forward substitution `x_i = (b_i - dot(L[i][..i], x[..i])) / L_ii`, one pass
    /// over `L`. O(k^2 / 2), no allocation.
    ///
    /// Rows are taken four at a time: their dot products with the solved part of `x` share the loads of
    /// `x` and run as independent accumulator chains (four times the instruction-level parallelism of
    /// one row, which is bound by the latency of its additions), while each row keeps exactly the
    /// summation order of the four-accumulator `dot`, so the result is bitwise that of the plain
    /// row-by-row loop.
    pub fn forward_solve(&self, b: &mut [f64]) {
        const R: usize = 4;
        let n = self.n.min(b.len());
        let mut i = 0;
        while i + R <= n {
            let rows: [&[f64]; R] = std::array::from_fn(|r| self.row(i + r));
            // Chunks of four shared by all rows: those of row i (length i).
            let c0 = 4 * (i / 4);
            let mut acc = [[0.0f64; 4]; R];
            for (c, x) in b[..c0].chunks_exact(4).enumerate() {
                for (a, row) in acc.iter_mut().zip(&rows) {
                    let p = &row[4 * c..4 * c + 4];
                    for k in 0..4 {
                        a[k] += p[k] * x[k];
                    }
                }
            }
            for (r, (a, row)) in acc.iter_mut().zip(&rows).enumerate() {
                let len = i + r;
                let c1 = 4 * (len / 4);
                let mut c = c0;
                while c < c1 {
                    for k in 0..4 {
                        a[k] += row[c + k] * b[c + k];
                    }
                    c += 4;
                }
                let mut tail = 0.0;
                for j in c1..len {
                    tail += row[j] * b[j];
                }
                b[len] = (b[len] - ((a[0] + a[1]) + (a[2] + a[3]) + tail)) / row[len];
            }
            i += R;
        }
        while i < n {
            let row = self.row(i);
            b[i] = (b[i] - dot(&row[..i], &b[..i])) / row[i];
            i += 1;
        }
    }

    /// Solves `L_k^T x = b` in place, where `L_k` is the leading `k x k` block of `L` and
    /// `k = min(b.len(), n)` (entries of `b` past `k` are left alone). Since the leading block of a
    /// Cholesky factor is the factor of the leading block of `K`, this solves with `K[..k, ..k]` too.
    ///
    /// Column-oriented back substitution, `x_i = b_i / L_ii` then `b[..i] -= x_i L[i][..i]` for
    /// `i = k-1, ..., 0`. Rows are streamed in that order (the reverse of
    /// [`IncrementalCholesky::forward_solve`], so a preceding forward solve leaves the first rows needed
    /// here in cache) four at a time: each entry of `b[..i-3]` is loaded and stored once for four rows,
    /// with the four subtractions in the same order as one row at a time, so the result is bitwise that
    /// of the plain loop (and of each column of [`IncrementalCholesky::back_solve_multi`]).
    /// O(k^2 / 2), no allocation.
    pub fn back_solve(&self, b: &mut [f64]) {
        let mut i = b.len().min(self.n);
        while i >= 4 {
            let rows = [self.row(i - 1), self.row(i - 2), self.row(i - 3), self.row(i - 4)];
            let mut x = [0.0f64; 4];
            for r in 0..4 {
                let ir = i - 1 - r;
                x[r] = b[ir] / rows[r][ir];
                b[ir] = x[r];
                for s in r + 1..4 {
                    b[i - 1 - s] -= x[r] * rows[r][i - 1 - s];
                }
            }
            let head = i - 4;
            let [r0, r1, r2, r3] = rows.map(|row| &row[..head]);
            for ((((h, a0), a1), a2), a3) in b[..head].iter_mut().zip(r0).zip(r1).zip(r2).zip(r3) {
                let mut v = *h;
                v -= x[0] * a0;
                v -= x[1] * a1;
                v -= x[2] * a2;
                v -= x[3] * a3;
                *h = v;
            }
            i -= 4;
        }
        while i > 0 {
            i -= 1;
            let row = self.row(i);
            let (head, tail) = b.split_at_mut(i);
            let xi = tail[0] / row[i];
            tail[0] = xi;
            for (h, l) in head.iter_mut().zip(&row[..i]) {
                *h -= xi * l;
            }
        }
    }

    /// The diagonal of `(L L^T)^{-1}`: entry `i` is `|L^{-1} e_i|^2`, by forward substitution from row
    /// `i` (the entries above it are zero). What leave-one-out predictions need
    /// ([`crate::gp::GaussianProcess::loo_means`]). O(n^3 / 6), O(n) scratch.
    pub fn inverse_diagonal(&self) -> Vec<f64> {
        let n = self.n;
        let (mut out, mut x) = (vec![0.0; n], vec![0.0; n]);
        for (i, out) in out.iter_mut().enumerate() {
            let mut sum = 0.0;
            for r in i..n {
                let row = self.row(r);
                let rhs = if r == i { 1.0 } else { 0.0 };
                let v = (rhs - dot(&row[i..r], &x[i..r])) / row[r];
                x[r] = v;
                sum += v * v;
            }
            *out = sum;
        }
        out
    }

    /// Solves `L_k^T X = B` in place for `B` with `cols` columns stored row-major, where `L_k` is the
    /// leading `k x k` block of `L` and `k = min(b.len() / cols, n)` (rows of `B` past `k` are left
    /// alone).
    ///
    /// Column-oriented back substitution: row `i` of `L` is streamed from memory once and used for one
    /// contiguous axpy per column (columns are transposed into scratch for that, O(k cols)); each column
    /// gets exactly the operations of [`IncrementalCholesky::back_solve`]. O(k^2 cols / 2).
    pub fn back_solve_multi(&self, b: &mut [f64], cols: usize) {
        if cols == 0 {
            return;
        }
        let n = (b.len() / cols).min(self.n);
        let mut columns: Vec<Vec<f64>> =
            (0..cols).map(|c| (0..n).map(|i| b[i * cols + c]).collect()).collect();
        for i in (0..n).rev() {
            let row = self.row(i);
            for col in columns.iter_mut() {
                let (head, tail) = col.split_at_mut(i);
                let xi = tail[0] / row[i];
                tail[0] = xi;
                for (h, l) in head.iter_mut().zip(&row[..i]) {
                    *h -= xi * l;
                }
            }
        }
        for (c, col) in columns.iter().enumerate() {
            for (i, v) in col.iter().enumerate() {
                b[i * cols + c] = *v;
            }
        }
    }

    /// Reserves packed storage for `additional` more rows.
    pub fn reserve(&mut self, additional: usize) {
        let n = self.n + additional;
        self.packed.reserve(row_start(n).saturating_sub(self.packed.len()));
    }

    /// Solves `L X = B` in place for row-major `B` with `cols` columns, rows `from..n` only, assuming
    /// rows `0..from` of `X` are already solved. O((n - from) n cols).
    pub fn forward_solve_multi_from(&self, b: &mut [f64], cols: usize, from: usize) {
        for i in from..self.n {
            let row = self.row(i);
            for c in 0..cols {
                let mut s = 0.0;
                for (j, &lij) in row[..i].iter().enumerate() {
                    s += lij * b[j * cols + c];
                }
                b[i * cols + c] = (b[i * cols + c] - s) / row[i];
            }
        }
    }

    /// Drops the last rows so that `n = new_len`; exact (the factor of a leading principal block is the
    /// leading block of the factor). O(1).
    pub fn truncate(&mut self, new_len: usize) {
        if new_len < self.n {
            self.n = new_len;
            self.packed.truncate(row_start(new_len));
        }
    }

    /// Removes row and column `j` of `K`, updating the factor in O((n - j)^2 + n).
    ///
    /// With `L = [[A, 0, 0], [a^T, d, 0], [B, b, C]]`, the new factor is `[[A, 0], [B, C']]` where
    /// `C' C'^T = C C^T + b b^T`, a rank-one Cholesky update done with Givens-like rotations.
    pub fn remove(&mut self, j: usize) -> Result<()> {
        let n = self.n;
        if j >= n {
            return Err(Error::IndexOutOfBounds { index: j, len: n });
        }
        let mut x: Vec<f64> = (j + 1..n).map(|i| self.row(i)[j]).collect();
        let mut packed = Vec::with_capacity(row_start(n - 1));
        packed.extend_from_slice(&self.packed[..row_start(j)]);
        for i in j + 1..n {
            let row = self.row(i);
            packed.extend_from_slice(&row[..j]);
            packed.extend_from_slice(&row[j + 1..]);
        }
        // Rank-one update of the trailing block, whose rows/cols now start at j.
        let m = n - 1;
        for k in j..m {
            let xk = x[k - j];
            let kk = row_start(k) + k;
            let lkk = packed[kk];
            let r = lkk.hypot(xk);
            let (c, s) = (r / lkk, xk / lkk);
            packed[kk] = r;
            for i in k + 1..m {
                let ik = row_start(i) + k;
                let lik = (packed[ik] + s * x[i - j]) / c;
                packed[ik] = lik;
                x[i - j] = c * x[i - j] - s * lik;
            }
        }
        self.packed = packed;
        self.n = m;
        Ok(())
    }

    /// Dense row-major `L` (for tests and diagnostics). O(n^2).
    pub fn to_dense(&self) -> Vec<f64> {
        let n = self.n;
        let mut out = vec![0.0; n * n];
        for i in 0..n {
            out[i * n..i * n + i + 1].copy_from_slice(self.row(i));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Random SPD matrix B B^T + n I, row-major.
    fn spd(n: usize, seed: &[f64]) -> Vec<f64> {
        let b: Vec<f64> =
            (0..n * n).map(|i| seed[i % seed.len()] * ((i * 7 + 3) % 11) as f64 / 11.0).collect();
        let mut k = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                k[i * n + j] = (0..n).map(|t| b[i * n + t] * b[j * n + t]).sum::<f64>();
            }
            k[i * n + i] += n as f64;
        }
        k
    }

    fn reconstruct(chol: &IncrementalCholesky) -> Vec<f64> {
        let n = chol.len();
        let l = chol.to_dense();
        let mut k = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                k[i * n + j] = (0..n).map(|t| l[i * n + t] * l[j * n + t]).sum();
            }
        }
        k
    }

    fn remove_row_col(k: &[f64], n: usize, j: usize) -> Vec<f64> {
        let mut out = Vec::with_capacity((n - 1) * (n - 1));
        for r in (0..n).filter(|&r| r != j) {
            for c in (0..n).filter(|&c| c != j) {
                out.push(k[r * n + c]);
            }
        }
        out
    }

    #[test]
    fn blocked_forward_solve_is_bitwise_the_row_by_row_substitution() {
        for n in 0..23 {
            let seed: Vec<f64> = (0..7).map(|i| (i as f64 * 1.7).sin()).collect();
            let chol = IncrementalCholesky::from_dense(n, &spd(n, &seed)).unwrap();
            let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.9).cos()).collect();
            let mut plain = rhs.clone();
            for i in 0..n {
                let row = chol.row(i);
                plain[i] = (plain[i] - dot(&row[..i], &plain[..i])) / row[i];
            }
            let mut paired = rhs;
            chol.forward_solve(&mut paired);
            assert_eq!(paired, plain, "n = {n}");
        }
    }

    #[test]
    fn blocked_back_solve_is_bitwise_the_plain_loop_and_one_column_of_back_solve_multi() {
        for n in 0..23 {
            let seed: Vec<f64> = (0..5).map(|i| (i as f64 * 2.3).cos()).collect();
            let chol = IncrementalCholesky::from_dense(n, &spd(n, &seed)).unwrap();
            let b: Vec<f64> = (0..3 * n).map(|i| (i as f64 * 0.41).sin()).collect();
            let mut multi = b.clone();
            chol.back_solve_multi(&mut multi, 3);
            for c in 0..3 {
                let col: Vec<f64> = (0..n).map(|i| b[i * 3 + c]).collect();
                let mut plain = col.clone();
                for i in (0..n).rev() {
                    let row = chol.row(i);
                    plain[i] /= row[i];
                    for j in 0..i {
                        plain[j] -= plain[i] * row[j];
                    }
                }
                let mut blocked = col;
                chol.back_solve(&mut blocked);
                assert_eq!(blocked, plain, "n = {n}");
                assert_eq!(blocked, (0..n).map(|i| multi[i * 3 + c]).collect::<Vec<_>>(), "n = {n}");
            }
        }
        // A leading block: only the first k entries are solved, with L[..k, ..k].
        let (n, k) = (13, 6);
        let chol = IncrementalCholesky::from_dense(n, &spd(n, &[0.3, -0.7, 0.2])).unwrap();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.41).sin()).collect();
        let mut lead = b.clone();
        chol.back_solve(&mut lead[..k]);
        let full = reconstruct(&chol);
        let leading: Vec<f64> = (0..k * k).map(|t| full[(t / k) * n + t % k]).collect();
        let small = IncrementalCholesky::from_dense(k, &leading).unwrap();
        let mut expect = b[..k].to_vec();
        small.back_solve(&mut expect);
        for (a, e) in lead[..k].iter().zip(&expect) {
            assert!((a - e).abs() < 1e-9);
        }
        assert_eq!(&lead[k..], &b[k..]);
    }

    #[test]
    fn the_inverse_diagonal_is_that_of_the_solved_unit_vectors() {
        let n = 13;
        let k = spd(n, &[0.3, -1.2, 0.7, 2.1, -0.4]);
        let chol = IncrementalCholesky::from_dense(n, &k).unwrap();
        let diag = chol.inverse_diagonal();
        for (i, d) in diag.iter().enumerate() {
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            chol.forward_solve(&mut e);
            chol.back_solve(&mut e);
            assert!((d - e[i]).abs() <= 1e-12 * e[i].abs(), "{i}: {d} vs {}", e[i]);
        }
        assert!(IncrementalCholesky::new().inverse_diagonal().is_empty());
    }

    #[test]
    fn non_positive_pivot_is_an_error_and_changes_nothing() {
        let mut chol = IncrementalCholesky::from_dense(1, &[4.0]).unwrap();
        let before = chol.clone();
        let err = chol.push_row(&[2.0], 1.0, &mut [0.0], 0.0).unwrap_err();
        assert!(matches!(err, Error::NotPositiveDefinite { row: 1, .. }));
        assert_eq!(chol, before);
        assert!(chol.remove(3).is_err());
    }

    proptest! {
        #[test]
        fn factor_solves_and_removals_match_a_fresh_factor(
            seed in prop::collection::vec(-1.0f64..1.0, 5..20),
            n in 2usize..12,
            removals in prop::collection::vec(0usize..100, 1..4),
        ) {
            let mut k = spd(n, &seed);
            let mut chol = IncrementalCholesky::from_dense(n, &k).unwrap();
            let rebuilt = reconstruct(&chol);
            for (a, b) in rebuilt.iter().zip(&k) {
                prop_assert!((a - b).abs() < 1e-9 * (1.0 + b.abs()));
            }
            // Solves: L L^T x = b.
            let rhs: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
            let mut x = rhs.clone();
            chol.forward_solve(&mut x);
            chol.back_solve_multi(&mut x, 1);
            for i in 0..n {
                let kx: f64 = (0..n).map(|j| k[i * n + j] * x[j]).sum();
                prop_assert!((kx - rhs[i]).abs() < 1e-9);
            }
            let mut size = n;
            for r in removals {
                if size <= 1 { break; }
                let j = r % size;
                chol.remove(j).unwrap();
                k = remove_row_col(&k, size, j);
                size -= 1;
                let fresh = IncrementalCholesky::from_dense(size, &k).unwrap();
                for (a, b) in chol.to_dense().iter().zip(&fresh.to_dense()) {
                    prop_assert!((a - b).abs() < 1e-9, "{a} vs {b}");
                }
            }
        }
    }
}
