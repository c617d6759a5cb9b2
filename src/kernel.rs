//! The squared-exponential kernel `k(x, x') = sigma_f^2 exp(-|x - x'|^2 / (2 l^2))` and its cut-off radius.
//!
//! Convention: `l` is a length (world units), as in Rasmussen & Williams. The GP-MDS paper writes the
//! exponent as `-|x - x'|^2 / (2 l)`; its `l` is the square of ours (`l_paper = l^2`), so a paper
//! setting `l = 0.01` is `length_scale = 0.1` here.

/// Squared-exponential kernel with length scale `l` and signal variance `sigma_f^2`.
///
/// Parameters are validated by [`crate::gp::GpParams::check`]; this type only evaluates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SquaredExponential {
    /// Length scale `l > 0`.
    pub length_scale: f64,
    /// Signal variance `sigma_f^2 > 0`.
    pub signal_var: f64,
}

impl SquaredExponential {
    /// `-1 / (2 l^2)`: the factor multiplying the squared distance in the exponent.
    #[inline]
    pub fn exponent_scale(&self) -> f64 {
        -0.5 / (self.length_scale * self.length_scale)
    }

    /// `k(x, x')` for a given squared distance `r2 = |x - x'|^2`. O(1).
    #[inline]
    pub fn from_sq_dist(&self, r2: f64) -> f64 {
        self.signal_var * (r2 * self.exponent_scale()).exp()
    }

    /// `k(a, b)` for two points of equal length. O(D).
    #[inline]
    pub fn eval(&self, a: &[f64], b: &[f64]) -> f64 {
        self.from_sq_dist(sq_dist(a, b))
    }

    /// The radius beyond which `k(x, x') < eps * sigma_f^2`: `r = l sqrt(2 ln(1/eps))`.
    ///
    /// Dropping every training point farther than `r` changes a GP mean `sum_i k(x, x_i) w_i` by at most
    /// `eps * sigma_f^2 * sum_i |w_i|` (each dropped term is below `eps sigma_f^2 |w_i|`).
    /// `eps` must lie in (0, 1).
    pub fn cutoff_radius(&self, eps: f64) -> f64 {
        self.length_scale * (2.0 * (1.0 / eps).ln()).sqrt()
    }
}

/// `out[k] = exp(scale (d0 + k h)^2)` for `k = 0..out.len()`: one factor of the separable kernel along a
/// row of regularly spaced grid nodes (`scale` is [`SquaredExponential::exponent_scale`], `d0` the offset
/// of the first node from the training point, `h` the node spacing).
///
/// Four `exp` calls in all instead of one per node: from the node `c` nearest the peak, outward both
/// ways, `e_{k+1} = e_k r_k`, `r_{k+1} = r_k q` with `r_c = exp(scale (2 d_c h + h^2))` and
/// `q = exp(2 scale h^2)` (backward the same with `-h`). Each step adds one rounding to `r` and one to
/// `e`, so the relative error after `j` steps is about `j^2 / 2` ulp (5e-14 at `j = 30`). O(n).
pub fn gaussian_line(scale: f64, d0: f64, h: f64, out: &mut [f64]) {
    let n = out.len();
    if n == 0 {
        return;
    }
    let c = if h != 0.0 { (-d0 / h).round().clamp(0.0, (n - 1) as f64) as usize } else { 0 };
    let dc = d0 + c as f64 * h;
    let q = (2.0 * scale * h * h).exp();
    out[c] = (scale * dc * dc).exp();
    for (dir, range) in [(1.0, c + 1..n), (-1.0, 0..c)] {
        let hd = dir * h;
        let mut r = (scale * (2.0 * dc * hd + h * h)).exp();
        let mut e = out[c];
        let mut step = |slot: &mut f64| {
            e *= r;
            r *= q;
            *slot = e;
        };
        if dir > 0.0 {
            out[range].iter_mut().for_each(&mut step);
        } else {
            out[range].iter_mut().rev().for_each(&mut step);
        }
    }
}

/// Squared Euclidean distance. O(D).
#[inline]
pub fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_line_matches_direct_exponentials() {
        let scale = SquaredExponential { length_scale: 0.15, signal_var: 1.0 }.exponent_scale();
        // Peak inside, at either end, and outside the row; short and long rows.
        for (d0, h, n) in
            [(-0.79, 0.06, 27), (0.0, 0.06, 14), (-0.8, 0.06, 14), (0.2, 0.01, 80), (-3.0, 0.1, 1)]
        {
            let mut out = vec![f64::NAN; n];
            gaussian_line(scale, d0, h, &mut out);
            for (k, &e) in out.iter().enumerate() {
                let d = d0 + k as f64 * h;
                let want = (scale * d * d).exp();
                assert!((e - want).abs() <= 1e-12 * want, "d0 {d0}, k {k}: {e} vs {want}");
            }
        }
        gaussian_line(scale, 0.0, 0.1, &mut []);
    }

    #[test]
    fn kernel_matches_its_definition_and_the_cutoff_bound() {
        let k = SquaredExponential { length_scale: 0.5, signal_var: 4.0 };
        assert_eq!(k.eval(&[1.0, 2.0], &[1.0, 2.0]), 4.0);
        let expected = 4.0 * (-(0.09f64 + 0.16) / 0.5).exp();
        assert!((k.eval(&[0.0, 0.0], &[0.3, 0.4]) - expected).abs() < 1e-15);
        let eps = 1e-6;
        let r = k.cutoff_radius(eps);
        assert!((k.from_sq_dist(r * r) - eps * 4.0).abs() < 1e-18);
        assert!(k.from_sq_dist((1.01 * r) * (1.01 * r)) < eps * 4.0);
    }
}
