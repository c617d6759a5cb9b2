//! The squared-exponential kernel `k(x, x') = sigma_f^2 exp(-|x - x'|^2 / (2 l^2))` and its cut-off radius.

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

/// Squared Euclidean distance. O(D).
#[inline]
pub fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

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
