//! The local modulation `M(x) = (1 + kappa) R(theta)` and its parameters `theta`.
//!
//! GP-MDS reshapes `xdot = f(x)` into `xdot = M(x) f(x)`. Given a demonstrated pair `(f(x), xdot)` the
//! target `theta` is the *minimal* rotation taking the direction of `f` to the direction of `xdot`,
//! plus the speed ratio `1 + kappa = |xdot| / |f|`, so that `apply(theta(f, xdot), f) = xdot`.
//!
//! * 2-D: `theta = (phi, kappa)`, `R(phi)` the planar rotation, `phi` in `(-pi, pi]`.
//! * 3-D: `theta = (r, kappa)` with `r` in R^3 an axis-angle vector (`|r|` = angle in `[0, pi]`,
//!   `r / |r|` = axis), `R(r)` by Rodrigues' formula.
//!
//! [`Modulation`] dispatches on the dimension with flat `&[f64]` theta layouts (kappa always last), so
//! the model can be dimension-generic. Nothing here allocates.
//!
//! The fixed-size maths is glam's (`DVec2`, `DVec3`, `DMat3`, `DQuat`); the public functions keep plain
//! arrays, converted by value at the boundary.

use std::f64::consts::{PI, TAU};

use glam::{DMat3, DQuat, DVec2, DVec3};

use crate::error::{Error, Result, ensure_len};

/// 2-D modulation parameters: `M = (1 + kappa) R(phi)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Theta2 {
    /// Rotation angle in radians (in `(-pi, pi]` when produced by [`theta_2d`]).
    pub phi: f64,
    /// Relative speed change: `|M f| = (1 + kappa) |f|`.
    pub kappa: f64,
}

/// 3-D modulation parameters: `M = (1 + kappa) R(r)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Theta3 {
    /// Axis-angle vector: rotation by `|r|` radians about `r / |r|` (right-hand rule).
    pub r: [f64; 3],
    /// Relative speed change: `|M f| = (1 + kappa) |f|`.
    pub kappa: f64,
}

/// Wraps an angle into `(-pi, pi]`: returns `a + 2 k pi` for the one integer `k` that lands there.
///
/// Exact for inputs already in range (returned unchanged) and odd-symmetric,
/// `wrap_angle(-a) = -wrap_angle(a)` except at the boundary where both are `pi`; the fold uses `%` and a
/// single exact (Sterbenz) subtraction of `TAU`. NaN/infinite inputs give NaN. Cost O(1).
///
/// ```
/// use gpmds::modulation::wrap_angle;
/// use std::f64::consts::PI;
/// assert_eq!(wrap_angle(-PI), PI);
/// assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
/// ```
pub fn wrap_angle(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let r = a % TAU; // exact, |r| < TAU, sign of a
    if r > PI {
        r - TAU
    } else if r <= -PI {
        r + TAU
    } else {
        r
    }
}

/// Angular distance `min_k |phi - phi_hat + 2 k pi|`, in `[0, pi]`, computed as
/// `|wrap_angle(phi - phi_hat)|`. Symmetric in its arguments. Cost O(1).
///
/// ```
/// use gpmds::modulation::angle_error;
/// assert!((angle_error(3.1, -3.1) - (2.0 * std::f64::consts::PI - 6.2)).abs() < 1e-12);
/// ```
pub fn angle_error(phi: f64, phi_hat: f64) -> f64 {
    wrap_angle(phi - phi_hat).abs()
}

/// Streaming angle unwrapper: each output differs from the previous output by a value in `(-pi, pi]`
/// and equals its input modulo `2 pi`. The first angle is passed through unchanged.
///
/// Identity kept: `out_k = out_{k-1} + wrap_angle(in_k - out_{k-1})`. Cost O(1) per angle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AngleUnwrapper {
    /// The last unwrapped angle emitted (`None` before the first).
    pub last: Option<f64>,
}

impl AngleUnwrapper {
    /// A fresh unwrapper (the next angle passes through unchanged).
    pub fn new() -> Self {
        Self { last: None }
    }

    /// Unwraps `phi` against the previous output and remembers the result.
    pub fn next(&mut self, phi: f64) -> f64 {
        let out = match self.last {
            Some(prev) => prev + wrap_angle(phi - prev),
            None => phi,
        };
        self.last = Some(out);
        out
    }
}

/// Unwraps a sequence of angles in place (e.g. the `phi` targets along one stroke) so that every
/// consecutive difference lies in `(-pi, pi]`; each entry changes by a multiple of `2 pi` (up to
/// rounding) and the first is unchanged. Same arithmetic as [`AngleUnwrapper`]. Cost O(n).
///
/// ```
/// use gpmds::modulation::unwrap_angles;
/// let mut a = [3.0, -3.0];
/// unwrap_angles(&mut a);
/// assert!((a[1] - (2.0 * std::f64::consts::PI - 3.0)).abs() < 1e-12);
/// ```
pub fn unwrap_angles(angles: &mut [f64]) {
    let mut unwrapper = AngleUnwrapper::new();
    for a in angles.iter_mut() {
        *a = unwrapper.next(*a);
    }
}

/// Checks the two norms are usable: finite, strictly positive and at least `min_speed`.
fn comparable(base_norm: f64, demo_norm: f64, min_speed: f64) -> Result<()> {
    let ok = |n: f64| n.is_finite() && n > 0.0 && n >= min_speed;
    if ok(base_norm) && ok(demo_norm) { Ok(()) } else { Err(Error::CannotCompare { base_norm, demo_norm }) }
}

/// Speed factor `kappa = |xdot| / |f| - 1`, rejecting overflow (e.g. a subnormal `|f|`).
fn speed_ratio(base_norm: f64, demo_norm: f64) -> Result<f64> {
    let kappa = demo_norm / base_norm - 1.0;
    if kappa.is_finite() { Ok(kappa) } else { Err(Error::CannotCompare { base_norm, demo_norm }) }
}

/// The 2-D target: `phi = atan2(f x xdot, f . xdot)` wrapped to `(-pi, pi]` (antiparallel gives
/// exactly `pi`) and `kappa = |xdot| / |f| - 1`, so that `apply_2d(theta_2d(f, xdot), f) = xdot`.
///
/// Errors with [`Error::CannotCompare`] (never NaN) when either norm is below `min_speed`, zero or not
/// finite (NaN components included). Both vectors are normalised first, so the result does not
/// overflow for large inputs. Note `1 + kappa` carries an absolute rounding error ~1e-16, i.e. a
/// relative error ~1e-16 `|f| / |xdot|` when the demonstration is much slower than `f`. Cost O(1).
///
/// ```
/// use gpmds::modulation::{apply_2d, theta_2d};
/// let th = theta_2d([1.0, 0.0], [0.0, 2.0], 1e-9).unwrap();
/// assert!((th.phi - std::f64::consts::FRAC_PI_2).abs() < 1e-15 && (th.kappa - 1.0).abs() < 1e-15);
/// let v = apply_2d(th, [1.0, 0.0]);
/// assert!(v[0].abs() < 1e-15 && (v[1] - 2.0).abs() < 1e-15);
/// ```
pub fn theta_2d(f: [f64; 2], xdot: [f64; 2], min_speed: f64) -> Result<Theta2> {
    let (f, xdot) = (DVec2::from_array(f), DVec2::from_array(xdot));
    // `hypot`, not `length`: no overflow or underflow of the squares for extreme inputs.
    let base_norm = f.x.hypot(f.y);
    let demo_norm = xdot.x.hypot(xdot.y);
    comparable(base_norm, demo_norm, min_speed)?;
    let kappa = speed_ratio(base_norm, demo_norm)?;
    let (u, v) = (f / base_norm, xdot / demo_norm);
    Ok(Theta2 { phi: wrap_angle(u.perp_dot(v).atan2(u.dot(v))), kappa })
}

/// `M f = (1 + kappa) R(phi) f` with `R(phi) = [[cos, -sin], [sin, cos]]` (`DMat2::from_angle(phi)`),
/// applied as the complex product `DVec2::from_angle(phi).rotate(f)`. Cost O(1).
pub fn apply_2d(theta: Theta2, f: [f64; 2]) -> [f64; 2] {
    let rotated = DVec2::from_angle(theta.phi).rotate(DVec2::from_array(f));
    (rotated * (1.0 + theta.kappa)).to_array()
}

fn norm_n(v: &[f64]) -> f64 {
    v.iter().map(|c| c * c).sum::<f64>().sqrt()
}

/// `|a|` by nested `hypot`: unlike `DVec3::length` (`sqrt(a . a)`) it neither overflows above 1e154 nor
/// underflows below 1e-154, so raw user input and any `|r|` keep a finite, exact-to-an-ulp norm.
fn hypot3(a: DVec3) -> f64 {
    a.x.hypot(a.y).hypot(a.z)
}

/// `sin(x) / x`, with the series `1 - x^2/6 + x^4/120` below `|x| = 1e-3` (truncation < 1e-22).
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-3 {
        let x2 = x * x;
        1.0 - x2 / 6.0 * (1.0 - x2 / 20.0)
    } else {
        x.sin() / x
    }
}

/// `R(r)` as a `DMat3` by Rodrigues' formula (see [`rotation_matrix`]). Kept instead of
/// `DMat3::from_quat(DQuat::from_scaled_axis(r))` (the same rotation, entries within 4e-15 for
/// `|r| <= 12`, test `rodrigues_matches_glam_quaternion_matrix`) because this is the form the
/// small-angle series test pins to 1e-18; glam's `DMat3::from_axis_angle` needs a unit axis and forms
/// `1 - cos t`. Cost O(1).
fn rodrigues(r: DVec3) -> DMat3 {
    let t = hypot3(r);
    let a = sinc(t);
    let h = sinc(0.5 * t);
    let b = 0.5 * h * h;
    let DVec3 { x, y, z } = r;
    let t2 = t * t;
    // [r]x^2 = r r^T - t^2 I; columns of R.
    DMat3::from_cols(
        DVec3::new(1.0 + b * (x * x - t2), a * z + b * x * y, -a * y + b * x * z),
        DVec3::new(-a * z + b * x * y, 1.0 + b * (y * y - t2), a * x + b * y * z),
        DVec3::new(a * y + b * x * z, -a * x + b * y * z, 1.0 + b * (z * z - t2)),
    )
}

/// The rotation matrix `R(r)` of an axis-angle vector, as rows (`R[i][j]`, row `i`, column `j`), by
/// Rodrigues' formula `R = I + A [r]x + B [r]x^2`, `t = |r|`, `A = sin t / t`,
/// `B = (1 - cos t) / t^2 = (sinc(t/2))^2 / 2` (no cancellation near `t = 0`; `r = 0` gives exactly `I`).
/// Any `|r|` is accepted. Cost O(1).
///
/// ```
/// use gpmds::modulation::rotation_matrix;
/// let r = rotation_matrix([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
/// assert!((r[1][0] - 1.0).abs() < 1e-15 && r[0][0].abs() < 1e-15);
/// ```
pub fn rotation_matrix(r: [f64; 3]) -> [[f64; 3]; 3] {
    // The columns of R^T are the rows of R.
    rodrigues(DVec3::from_array(r)).transpose().to_cols_array_2d()
}

/// `M f = (1 + kappa) R(r) f` (Rodrigues, see [`rotation_matrix`]). Cost O(1).
pub fn apply_3d(theta: Theta3, f: [f64; 3]) -> [f64; 3] {
    let rotated = rodrigues(DVec3::from_array(theta.r)) * DVec3::from_array(f);
    (rotated * (1.0 + theta.kappa)).to_array()
}

/// The 3-D target: the minimal rotation taking `f/|f|` to `xdot/|xdot|` as an axis-angle vector
/// `r = angle * axis`, `angle = atan2(|u x v|, u . v)` in `[0, pi]`, `axis = u x v / |u x v|`, and
/// `kappa = |xdot| / |f| - 1`; so `apply_3d(theta_3d(f, xdot), f) = xdot`.
///
/// Robustness: the computed `u x v` is re-orthogonalised against `u` before normalising, so the
/// rotated direction stays accurate (~1e-16) even when `u`, `v` are nearly antiparallel and the axis
/// itself is ill-conditioned. Exactly (anti)parallel vectors are handled explicitly: parallel gives
/// `r = 0`; antiparallel gives angle `pi` about the unit axis `DVec3::any_orthogonal_vector(u)`
/// normalised (`u x e_y` when `|u_x| > |u_y|`, else `u x e_x`; so `f` along `x` turns about `z`).
/// Errors with [`Error::CannotCompare`] when a norm is below `min_speed`, zero or not finite. Cost O(1).
///
/// Same rotation as `DQuat::from_rotation_arc(u, v)` (glam 0.34; matrix entries within 1e-13 when the
/// angle is over 1e-7 from 0 and `|u + v| > 0.1`), which is not used: it builds the quaternion `(u x v, 1 + u . v)`, whose `w` loses
/// all digits below 4e-16 near antiparallel, and snaps to the identity or a half turn within ~3e-8 rad
/// of 0 or pi. Measured over random, nearly parallel and nearly antiparallel unit pairs (test
/// `agrees_with_glam_rotation_arc`): `|R u - v|` up to 1.9e-6 for glam (angle within 1e-9 of pi),
/// 3.5e-8 next to parallel, and at most 1.6e-15 for this construction.
///
/// ```
/// use gpmds::modulation::{apply_3d, theta_3d};
/// let th = theta_3d([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 1e-9).unwrap();
/// let v = apply_3d(th, [1.0, 0.0, 0.0]);
/// assert!((v[0] + 1.0).abs() < 1e-15 && th.r[0] == 0.0);
/// ```
pub fn theta_3d(f: [f64; 3], xdot: [f64; 3], min_speed: f64) -> Result<Theta3> {
    let (f, xdot) = (DVec3::from_array(f), DVec3::from_array(xdot));
    let base_norm = hypot3(f);
    let demo_norm = hypot3(xdot);
    comparable(base_norm, demo_norm, min_speed)?;
    let kappa = speed_ratio(base_norm, demo_norm)?;
    let u = f * (1.0 / base_norm);
    let v = xdot * (1.0 / demo_norm);
    let c = u.cross(v);
    let d = u.dot(v);
    let angle = c.length().atan2(d);
    // Exact u x v is orthogonal to u; remove the rounding component along u.
    let cp = c.reject_from_normalized(u);
    let sp = cp.length();
    let r = if sp > 0.0 && sp.is_finite() {
        cp / sp * angle
    } else if d > 0.0 {
        DVec3::ZERO
    } else {
        u.any_orthogonal_vector().normalize() * PI
    };
    Ok(Theta3 { r: r.to_array(), kappa })
}

/// Angle in `[0, pi]` of `R(r_pred)^T R(r_target)`: the geodesic distance between the two rotations
/// (the 3-D analogue of [`angle_error`]). Computed via quaternions, `q = conj(q_pred) q_target`,
/// `angle = 2 atan2(|vec q|, |w q|)`, which stays accurate near `0` and `pi` (unlike `acos` of the
/// trace). Cost O(1).
///
/// ```
/// use gpmds::modulation::relative_rotation_angle;
/// let a = relative_rotation_angle([0.0, 0.0, 1.0], [0.0, 0.0, -0.5]);
/// assert!((a - 1.5).abs() < 1e-14);
/// ```
pub fn relative_rotation_angle(r_target: [f64; 3], r_pred: [f64; 3]) -> f64 {
    let p = DQuat::from_scaled_axis(DVec3::from_array(r_pred));
    let t = DQuat::from_scaled_axis(DVec3::from_array(r_target));
    // conj(p) t = (p . t, p_w t_v - t_w p_v - p_v x t_v), written out rather than `p.conjugate() * t`:
    // glam's Hamilton product sums the terms in another order and leaves ~1e-17 for p = t, this gives 0.
    let (pv, tv) = (p.xyz(), t.xyz());
    let v = tv * p.w - pv * t.w - pv.cross(tv);
    2.0 * v.length().atan2(p.dot(t).abs())
}

/// The modulation family for a state dimension, with flat theta layouts (kappa always last):
/// 2-D `[phi, kappa]`, 3-D `[r_x, r_y, r_z, kappa]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Modulation {
    /// 2-D: `theta = (phi, kappa)`.
    Planar,
    /// 3-D: `theta = (r, kappa)`.
    Spatial,
}

impl Modulation {
    /// The family for state dimension `dim` (2 or 3); otherwise [`Error::OutOfRange`]. Cost O(1).
    pub fn for_dim(dim: usize) -> Result<Self> {
        match dim {
            2 => Ok(Self::Planar),
            3 => Ok(Self::Spatial),
            _ => Err(Error::OutOfRange { what: "state dimension", value: dim as f64, allowed: "2 or 3" }),
        }
    }

    /// State dimension D (2 or 3).
    pub fn dim(self) -> usize {
        match self {
            Self::Planar => 2,
            Self::Spatial => 3,
        }
    }

    /// Number of theta components: 2 in 2-D, 4 in 3-D.
    pub fn theta_len(self) -> usize {
        match self {
            Self::Planar => 2,
            Self::Spatial => 4,
        }
    }

    /// Index of kappa in the flat theta (always the last component).
    pub fn kappa_index(self) -> usize {
        self.theta_len() - 1
    }

    /// Writes `out = M(theta) f` ([`apply_2d`] / [`apply_3d`]). Errors with
    /// [`Error::DimensionMismatch`] on wrong slice lengths; `out` is untouched then. Cost O(1).
    pub fn modulate_into(self, theta: &[f64], f: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_lens(theta, f, out)?;
        match self {
            Self::Planar => {
                let v = apply_2d(Theta2 { phi: theta[0], kappa: theta[1] }, [f[0], f[1]]);
                out.copy_from_slice(&v);
            }
            Self::Spatial => {
                let th = Theta3 { r: [theta[0], theta[1], theta[2]], kappa: theta[3] };
                out.copy_from_slice(&apply_3d(th, [f[0], f[1], f[2]]));
            }
        }
        Ok(())
    }

    /// Writes the target theta for the pair `(f, xdot)` into `out` ([`theta_2d`] / [`theta_3d`]).
    /// Errors: [`Error::DimensionMismatch`], [`Error::CannotCompare`]; `out` is untouched then. Cost O(1).
    pub fn theta_from_pair(self, f: &[f64], xdot: &[f64], min_speed: f64, out: &mut [f64]) -> Result<()> {
        self.check_lens(out, f, xdot)?;
        match self {
            Self::Planar => {
                let th = theta_2d([f[0], f[1]], [xdot[0], xdot[1]], min_speed)?;
                out.copy_from_slice(&[th.phi, th.kappa]);
            }
            Self::Spatial => {
                let th = theta_3d([f[0], f[1], f[2]], [xdot[0], xdot[1], xdot[2]], min_speed)?;
                out.copy_from_slice(&[th.r[0], th.r[1], th.r[2], th.kappa]);
            }
        }
        Ok(())
    }

    /// Rotation distance between two thetas (kappa ignored): [`angle_error`] of the `phi`s in 2-D,
    /// [`relative_rotation_angle`] in 3-D; in `[0, pi]`. Errors with [`Error::DimensionMismatch`].
    /// Cost O(1).
    pub fn rotation_distance(self, theta_target: &[f64], theta_pred: &[f64]) -> Result<f64> {
        ensure_len("theta_target", theta_target, self.theta_len())?;
        ensure_len("theta_pred", theta_pred, self.theta_len())?;
        Ok(match self {
            Self::Planar => angle_error(theta_target[0], theta_pred[0]),
            Self::Spatial => relative_rotation_angle(
                [theta_target[0], theta_target[1], theta_target[2]],
                [theta_pred[0], theta_pred[1], theta_pred[2]],
            ),
        })
    }

    /// Replaces `theta`'s rotation by its equivalent representative nearest `reference`'s rotation
    /// (kappa untouched), so that averaging the two never mixes branches:
    ///
    /// * 2-D: `phi + 2 k pi` nearest `phi_ref`, i.e. `phi_ref + wrap_angle(phi - phi_ref)`: the result
    ///   lies within pi of the reference.
    /// * 3-D: with `r = a u` (`a = |r|`, `|u| = 1`) the representatives of the same rotation are
    ///   `(a + 2 k pi) u` (`k = -1` flips the axis: `-(2 pi - a) u`); the one nearest `r_ref` in the
    ///   Euclidean norm has `a + 2 k pi` nearest `u . r_ref`. `r = 0` (the identity, axis undefined)
    ///   is left as it is.
    ///
    /// The rotation `R(theta)` is unchanged up to rounding. Errors: [`Error::DimensionMismatch`] on
    /// wrong lengths. Cost O(1).
    ///
    /// ```
    /// use gpmds::modulation::Modulation;
    /// let mut theta = [-3.1, 0.2];
    /// Modulation::Planar.nearest_representative(&mut theta, &[3.0, 0.0]).unwrap();
    /// assert!((theta[0] - (std::f64::consts::TAU - 3.1)).abs() < 1e-12 && theta[1] == 0.2);
    /// ```
    pub fn nearest_representative(self, theta: &mut [f64], reference: &[f64]) -> Result<()> {
        ensure_len("theta", theta, self.theta_len())?;
        ensure_len("reference theta", reference, self.theta_len())?;
        match self {
            Self::Planar => theta[0] = reference[0] + wrap_angle(theta[0] - reference[0]),
            Self::Spatial => {
                let r = DVec3::from_slice(theta);
                let a = hypot3(r);
                if a > 0.0 && a.is_finite() {
                    let u = r * (1.0 / a);
                    let along = u.dot(DVec3::from_slice(reference));
                    let k = ((along - a) / TAU).round();
                    if k != 0.0 && k.is_finite() {
                        (u * (a + k * TAU)).write_to_slice(&mut theta[..3]);
                    }
                }
            }
        }
        Ok(())
    }

    /// Like [`Modulation::nearest_representative`] but only among the representatives whose rotation
    /// angle stays within `pi + overlap` (`overlap` in `[0, pi)`): in 2-D `|phi| <= pi + overlap`, in
    /// 3-D `|r| <= pi + overlap`. A principal `theta` (from [`Modulation::theta_from_pair`]) thus keeps
    /// its value unless its angle is within `overlap` of pi, where the representative on the other
    /// side of the seam (`phi - 2 pi sign(phi)`, 3-D `-(2 pi - |r|) r / |r|`) is taken if it is nearer
    /// `reference`. Errors: [`Error::DimensionMismatch`]. Cost O(1).
    pub fn nearest_bounded_representative(
        self,
        theta: &mut [f64],
        reference: &[f64],
        overlap: f64,
    ) -> Result<()> {
        ensure_len("theta", theta, self.theta_len())?;
        ensure_len("reference theta", reference, self.theta_len())?;
        let rot = self.theta_len() - 1;
        let angle = norm_n(&theta[..rot]);
        if !(angle > PI - overlap && angle.is_finite()) {
            return Ok(());
        }
        // The other side of the seam: the same rotation, angle 2 pi - |r|, the opposite axis.
        let flip = (angle - TAU) / angle;
        let distance = |t: &[f64], s: f64| -> f64 {
            t[..rot].iter().zip(&reference[..rot]).map(|(a, b)| (s * a - b).powi(2)).sum()
        };
        if TAU - angle <= PI + overlap && distance(theta, flip) < distance(theta, 1.0) {
            theta[..rot].iter_mut().for_each(|v| *v *= flip);
        }
        Ok(())
    }

    fn check_lens(self, theta: &[f64], a: &[f64], b: &[f64]) -> Result<()> {
        ensure_len("theta", theta, self.theta_len())?;
        ensure_len("velocity", a, self.dim())?;
        ensure_len("velocity", b, self.dim())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;
    use std::f64::consts::FRAC_PI_2;

    fn v3(a: [f64; 3]) -> DVec3 {
        DVec3::from_array(a)
    }

    /// `m v` for `m` given as rows (the layout of [`rotation_matrix`]).
    fn mat_vec(m: [[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
        (DMat3::from_cols_array_2d(&m).transpose() * v3(v)).to_array()
    }

    #[test]
    fn planar_hand_cases() {
        let t = theta_2d([1.0, 0.0], [0.0, 3.0], 1e-9).unwrap();
        assert_relative_eq!(t.phi, FRAC_PI_2, epsilon = 1e-15);
        assert_relative_eq!(t.kappa, 2.0, epsilon = 1e-15);
        let t = theta_2d([0.0, 2.0], [1.0, 0.0], 1e-9).unwrap();
        assert_relative_eq!(t.phi, -FRAC_PI_2, epsilon = 1e-15);
        assert_relative_eq!(t.kappa, -0.5, epsilon = 1e-15);
        // Antiparallel: exactly pi, also when the cross product comes out as -0.0.
        assert_eq!(theta_2d([1.0, 0.0], [-1.0, 0.0], 1e-9).unwrap().phi, PI);
        assert_eq!(theta_2d([1.0, 0.0], [-1.0, -0.0], 1e-9).unwrap().phi, PI);
        assert_eq!(theta_2d([-2.0, 0.0], [1.0, 0.0], 1e-9).unwrap().phi, PI);
        let t = theta_2d([1.0, 1.0], [1.0, 1.0], 1e-9).unwrap();
        assert_eq!((t.phi, t.kappa), (0.0, 0.0));
    }

    #[test]
    fn small_or_bad_norms_are_typed_errors() {
        let e = theta_2d([0.0, 0.0], [1.0, 0.0], 1e-9);
        assert_eq!(e, Err(Error::CannotCompare { base_norm: 0.0, demo_norm: 1.0 }));
        assert!(matches!(theta_2d([1.0, 0.0], [1e-6, 0.0], 1e-3), Err(Error::CannotCompare { .. })));
        assert!(matches!(theta_2d([f64::NAN, 0.0], [1.0, 0.0], 1e-3), Err(Error::CannotCompare { .. })));
        assert!(matches!(theta_2d([1e-310, 0.0], [1.0, 0.0], 0.0), Err(Error::CannotCompare { .. })));
        assert!(matches!(theta_2d([0.0, 0.0], [0.0, 0.0], 0.0), Err(Error::CannotCompare { .. })));
        assert!(matches!(
            theta_3d([1.0, 0.0, 0.0], [f64::INFINITY, 0.0, 0.0], 1e-3),
            Err(Error::CannotCompare { .. })
        ));
        assert!(matches!(theta_3d([0.0; 3], [1.0, 0.0, 0.0], 1e-9), Err(Error::CannotCompare { .. })));
    }

    #[test]
    fn wrap_and_angle_error_edges() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert_eq!(wrap_angle(3.0 * PI), PI);
        assert_eq!(wrap_angle(0.5), 0.5);
        assert_relative_eq!(wrap_angle(-1.5 * PI), FRAC_PI_2, epsilon = 1e-15);
        assert_relative_eq!(wrap_angle(10.0), 10.0 - 4.0 * PI, epsilon = 1e-14);
        assert_relative_eq!(angle_error(PI - 0.1, -PI + 0.1), 0.2, epsilon = 1e-14);
        assert_eq!(angle_error(0.0, PI), PI);
    }

    #[test]
    fn spatial_hand_cases() {
        let t = theta_3d([1.0, 0.0, 0.0], [0.0, 2.0, 0.0], 1e-9).unwrap();
        assert!(v3(t.r).abs_diff_eq(v3([0.0, 0.0, FRAC_PI_2]), 1e-15));
        assert_relative_eq!(t.kappa, 1.0, epsilon = 1e-15);
        let m = rotation_matrix(t.r);
        assert!(v3(mat_vec(m, [1.0, 0.0, 0.0])).abs_diff_eq(v3([0.0, 1.0, 0.0]), 1e-15));

        let t = theta_3d([2.0, 2.0, 2.0], [2.0, 2.0, 2.0], 1e-9).unwrap();
        assert_eq!(t.r, [0.0; 3]);

        for f in [[1.0, 2.0, 3.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.3, -5.0, 0.2]] {
            let xdot = (v3(f) * -2.0).to_array();
            let t = theta_3d(f, xdot, 1e-9).unwrap();
            let nf = v3(f).length();
            assert_relative_eq!(v3(t.r).length(), PI, epsilon = 1e-12);
            assert!(v3(t.r).dot(v3(f)).abs() <= 1e-12 * nf, "axis not perpendicular: {:?}", t.r);
            let rf = mat_vec(rotation_matrix(t.r), (v3(f) / nf).to_array());
            assert!(v3(rf).abs_diff_eq(v3(v3(xdot).normalize().to_array()), 1e-12), "{rf:?}");
            assert_relative_eq!(t.kappa, 1.0, epsilon = 1e-14);
        }
        // An exact antiparallel pair: a half turn about an axis perpendicular to f that maps f onto
        // xdot (the axis is a documented choice: z for f along x).
        let t = theta_3d([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 1e-9).unwrap();
        assert_eq!(t.r, [0.0, 0.0, PI]);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        for f in [[0.0, 1.0, 0.0], [s, s, 0.0], [0.0, 0.0, 2.0], [0.3, -0.4, 1.2]] {
            let xdot = (v3(f) * -1.5).to_array();
            let t = theta_3d(f, xdot, 1e-9).unwrap();
            assert_relative_eq!(v3(t.r).length(), PI, epsilon = 1e-12);
            assert!(
                v3(t.r).dot(v3(f)).abs() < 1e-12 * v3(f).length(),
                "axis {:?} not perpendicular to {f:?}",
                t.r
            );
            assert!(v3(apply_3d(t, f)).abs_diff_eq(v3(xdot), 1e-12), "{f:?} -> {:?}", apply_3d(t, f));
        }
    }

    #[test]
    fn nearly_antiparallel_is_accurate() {
        for eps in [1e-6, 1e-9, 1e-12, 1e-15] {
            let f = [1.0, 2.0, -0.5];
            let xdot = [-1.0 + eps, -2.0, 0.5 + eps];
            let t = theta_3d(f, xdot, 1e-9).unwrap();
            let out = apply_3d(t, f);
            assert!(v3(out).abs_diff_eq(v3(xdot), 1e-14), "eps {eps}: {out:?} vs {xdot:?}");
        }
    }

    #[test]
    fn rodrigues_small_angle_matches_series() {
        // R = I + K + K^2/2 + K^3/6 + O(t^4) with K = [r]x.
        let r = [3e-5, -2e-5, 1e-5];
        let [x, y, z] = r;
        let k = [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]];
        let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
            let mut c = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    c[i][j] = (0..3).map(|l| a[i][l] * b[l][j]).sum();
                }
            }
            c
        };
        let k2 = mul(k, k);
        let k3 = mul(k2, k);
        let m = rotation_matrix(r);
        for i in 0..3 {
            for j in 0..3 {
                let id = if i == j { 1.0 } else { 0.0 };
                let series = id + k[i][j] + k2[i][j] / 2.0 + k3[i][j] / 6.0;
                assert!((m[i][j] - series).abs() < 1e-18, "{i}{j}: {} vs {series}", m[i][j]);
            }
        }
        assert_eq!(rotation_matrix([0.0; 3]), [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        // Continuity across the series threshold.
        for t in [0.999_999_9e-3, 1e-3, 1.000_000_1e-3, 3e-4, -5e-4] {
            let m = rotation_matrix([0.0, 0.0, t]);
            assert!((m[1][0] - t.sin()).abs() < 1e-19 && (m[0][0] - t.cos()).abs() < 1e-16, "{t}");
        }
    }

    #[test]
    fn spiral_stroke_unwraps_to_cumulative_angle() {
        let n = 400;
        let truth: Vec<f64> = (0..n).map(|i| 0.3 + 0.05 * i as f64 + 0.02 * (i as f64 * 0.1).sin()).collect();
        assert!(truth[n - 1] > 4.0 * PI);
        let mut wrapped: Vec<f64> = truth.iter().map(|&a| wrap_angle(a)).collect();
        unwrap_angles(&mut wrapped);
        for (i, (u, t)) in wrapped.iter().zip(&truth).enumerate() {
            assert!((u - t).abs() < 1e-12, "index {i}: {u} vs {t}");
        }
        assert!(wrapped.windows(2).all(|w| (w[1] - w[0]).abs() < PI));
        // Streaming equals batch exactly (same arithmetic).
        let mut s = AngleUnwrapper::new();
        let streamed: Vec<f64> = truth.iter().map(|&a| s.next(wrap_angle(a))).collect();
        assert_eq!(streamed, wrapped);
    }

    #[test]
    fn generic_front_dispatches_and_checks_lengths() {
        assert!(Modulation::for_dim(4).is_err());
        let m = Modulation::for_dim(3).unwrap();
        let mut th = [0.0; 4];
        m.theta_from_pair(&[1.0, 0.0, 0.0], &[0.0, 0.0, 3.0], 1e-9, &mut th).unwrap();
        assert_relative_eq!(th[3], 2.0, epsilon = 1e-15);
        let mut out = [0.0; 3];
        m.modulate_into(&th, &[1.0, 0.0, 0.0], &mut out).unwrap();
        assert!(v3(out).abs_diff_eq(v3([0.0, 0.0, 3.0]), 1e-15));
        assert!(matches!(
            m.modulate_into(&th[..2], &[1.0, 0.0, 0.0], &mut out),
            Err(Error::DimensionMismatch { .. })
        ));
        let p = Modulation::Planar;
        let mut th2 = [9.0; 2];
        assert!(p.theta_from_pair(&[0.0, 0.0], &[1.0, 0.0], 1e-9, &mut th2).is_err());
        assert_eq!(th2, [9.0, 9.0]);
        assert_relative_eq!(
            p.rotation_distance(&[3.0, 0.0], &[-3.0, 5.0]).unwrap(),
            TAU - 6.0,
            epsilon = 1e-14
        );
    }

    /// Unit pairs `(u, v)`: independent, nearly parallel or nearly antiparallel (`v = +-u + eps w`
    /// normalised, `eps` log-uniform in `[1e-15, 1e-1]`).
    fn arc_pair() -> impl Strategy<Value = (DVec3, DVec3)> {
        (vec3(), vec3(), 0usize..3, -15.0f64..-1.0).prop_map(|(a, w, kind, e)| {
            let (u, w, eps) = (v3(a).normalize(), v3(w), 10f64.powf(e));
            let v = match kind {
                0 => w.normalize(),
                1 => (u + eps * w).normalize(),
                _ => (-u + eps * w).normalize(),
            };
            (u, v)
        })
    }

    fn max_entry_diff(a: DMat3, b: DMat3) -> f64 {
        (a - b).to_cols_array().iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    #[test]
    fn exactly_antiparallel_matches_glam_half_turn() {
        for f in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [0.3, -0.4, 1.2], [-2.0, 1e-9, 5.0]] {
            let u = v3(f).normalize();
            let t = theta_3d(u.to_array(), (-u).to_array(), 1e-9).unwrap();
            let q = DQuat::from_rotation_arc(u, -u);
            // Both are half turns about an axis perpendicular to u; the axes are different choices.
            assert!((v3(apply_3d(t, u.to_array())) + u).length() <= 1e-15, "{f:?}");
            assert!((q * u + u).length() <= 1e-15, "{f:?}");
            assert_relative_eq!(q.to_axis_angle().1, PI, epsilon = 1e-15);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4096))]

        /// `theta_3d` and `DQuat::from_rotation_arc` give the same minimal rotation; near antiparallel
        /// (gap `|u + v|` small) and next to parallel glam's is the less accurate one (see [`theta_3d`]).
        #[test]
        fn agrees_with_glam_rotation_arc((u, v) in arc_pair()) {
            let t = theta_3d(u.to_array(), v.to_array(), 1e-9).unwrap();
            let ours = DMat3::from_cols_array_2d(&rotation_matrix(t.r)).transpose();
            let q = DQuat::from_rotation_arc(u, v);
            let ours_err = (ours * u - v).length();
            let glam_err = (q * u - v).length();
            prop_assert!(ours_err <= 4e-15, "ours {ours_err:e}");
            let gap = (u + v).length();
            // glam: w = 1 + u.v to 4e-16 absolute gives an error ~1e-15 / gap; the snaps add up to ~3.5e-8.
            prop_assert!(glam_err <= 1e-14 + 5e-8 + 1e-14 / gap, "glam {glam_err:e} gap {gap:e}");
            if gap > 0.1 && (u - v).length() > 1e-7 {
                let d = max_entry_diff(ours, DMat3::from_quat(q));
                prop_assert!(d <= 1e-13, "matrices differ by {d:e}");
            }
        }

        #[test]
        fn rodrigues_matches_glam_quaternion_matrix(r in axis_angle()) {
            let q = DMat3::from_quat(DQuat::from_scaled_axis(v3(r)));
            let d = max_entry_diff(rodrigues(v3(r)), q);
            prop_assert!(d <= 4e-15, "{d:e}");
        }
    }

    fn vec2() -> impl Strategy<Value = [f64; 2]> {
        (0.1f64..10.0, -4.0f64..4.0).prop_map(|(n, a)| [n * a.cos(), n * a.sin()])
    }

    fn vec3() -> impl Strategy<Value = [f64; 3]> {
        (0.1f64..10.0, -1.0f64..1.0, -4.0f64..4.0).prop_map(|(n, z, a)| {
            let s = (1.0 - z * z).sqrt();
            [n * s * a.cos(), n * s * a.sin(), n * z]
        })
    }

    fn axis_angle() -> impl Strategy<Value = [f64; 3]> {
        (vec3(), 0.0f64..1.2).prop_map(|(v, s)| (v3(v) * s).to_array())
    }

    proptest! {
        #[test]
        fn planar_round_trip(f in vec2(), xdot in vec2()) {
            let t = theta_2d(f, xdot, 1e-9).unwrap();
            prop_assert!(t.phi > -PI && t.phi <= PI);
            let out = apply_2d(t, f);
            let n = xdot[0].hypot(xdot[1]);
            prop_assert!((out[0] - xdot[0]).hypot(out[1] - xdot[1]) <= 1e-12 * n, "{:?} vs {:?}", out, xdot);
        }

        #[test]
        fn spatial_round_trip(f in vec3(), xdot in vec3()) {
            let t = theta_3d(f, xdot, 1e-9).unwrap();
            prop_assert!(v3(t.r).length() <= PI + 1e-15);
            let out = apply_3d(t, f);
            let n = v3(xdot).length();
            prop_assert!(v3(out).abs_diff_eq(v3(xdot), 1e-12 * n), "{:?} vs {:?}", out, xdot);
        }

        #[test]
        fn rotation_matrices_are_proper_orthonormal(r in axis_angle()) {
            let m = rotation_matrix(r);
            for i in 0..3 {
                for j in 0..3 {
                    let g: f64 = (0..3).map(|l| m[l][i] * m[l][j]).sum();
                    let id = if i == j { 1.0 } else { 0.0 };
                    prop_assert!((g - id).abs() < 1e-14);
                }
            }
            let det = v3(m[0]).dot(v3(m[1]).cross(v3(m[2])));
            prop_assert!((det - 1.0).abs() < 1e-14);
            // The axis is fixed.
            prop_assert!(v3(mat_vec(m, r)).abs_diff_eq(v3(r), 1e-14));
        }

        #[test]
        fn angle_error_is_symmetric_and_bounded(a in -50.0f64..50.0, b in -50.0f64..50.0) {
            let e = angle_error(a, b);
            prop_assert_eq!(e, angle_error(b, a));
            prop_assert!((0.0..=PI).contains(&e));
            // It is a distance to some 2 k pi shift.
            let k = ((a - b - e) / TAU).round();
            let k2 = ((a - b + e) / TAU).round();
            prop_assert!(((a - b - e) - k * TAU).abs() < 1e-12 || ((a - b + e) - k2 * TAU).abs() < 1e-12);
        }

        #[test]
        fn relative_angle_matches_trace_formula(rt in axis_angle(), rp in axis_angle()) {
            let a = relative_rotation_angle(rt, rp);
            prop_assert!((0.0..=PI).contains(&a));
            let mt = rotation_matrix(rt);
            let mp = rotation_matrix(rp);
            // trace(Mp^T Mt) = sum_ij Mp_ij Mt_ij
            let tr: f64 = (0..3).flat_map(|i| (0..3).map(move |j| (i, j))).map(|(i, j)| mp[i][j] * mt[i][j]).sum();
            let c = ((tr - 1.0) / 2.0).clamp(-1.0, 1.0);
            // acos is ill-conditioned near 0 and pi; compare cosines instead.
            prop_assert!((a.cos() - c).abs() < 1e-12, "{} vs acos {}", a, c.acos());
            prop_assert_eq!(relative_rotation_angle(rt, rt), 0.0);
            prop_assert!((relative_rotation_angle(rp, rt) - a).abs() < 1e-12);
        }
    }
}
