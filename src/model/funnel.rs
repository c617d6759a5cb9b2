//! The funnel: virtual samples beside each demonstrated one that make a demonstration attract the
//! paths next to it (a contraction term, expressed in GP-MDS's own terms).
//!
//! The seed's modulation copies a demonstration's *direction* into its neighbourhood. It does not pull
//! neighbouring paths onto the demonstration: a reproduction that starts a little off the data, or drifts
//! off it by the 10 degrees J2 tolerates, follows a parallel path and, at a bend, leaves the region the GP
//! reshapes (EVALUATION.md, "Held-out SEDS + GP-MDS: why it fails"). The funnel offers, with every
//! demonstrated sample `(x, xdot)` the model selects, two more (2-D; four in 3-D) at `y = x + d n`,
//! for each unit normal `n` of `xdot` (`n . xdot = 0`), `d = offset l`, with the demonstrated velocity
//! turned by `angle` towards the demonstration:
//!
//! `w = cos(angle) xdot - sin(angle) |xdot| n`.
//!
//! Each candidate is judged like a real sample (J1, J2, branch rule) and enters the GP only when the
//! model predicts it badly, so the funnel costs rows only where the flow does not yet point inwards;
//! and only selected samples bring candidates, so the seed's selection stays what decides where the
//! model learns (offering them with every sample reproduces a held-out LASA demonstration better but
//! costs twice the rows; EVALUATION.md, "The funnel").
//! `M(x)` stays a rotation and a positive scaling, so the funnel adds no equilibria and keeps the
//! reshaped flow equal to the base far from the data.
//!
//! Demonstrations close together (LASA's seven per shape, strokes drawn side by side) would put one's
//! funnel inside the other's path, with opposite turns a millimetre apart. So a candidate is skipped when a
//! training point of *another* stroke lies within `d` of `y`, when `y` is inside the attractor blend's
//! inner radius, and when the budget is full (the funnel never prunes); and an accepted sample removes
//! the nearest funnel row of an earlier stroke within `d` whose rotation differs from its target by more
//! than `angle / 2` (reported as [`crate::selection::Decision::pruned`]). The band of demonstrations then
//! attracts as a whole (on LASA this rule raised e_dot and DTWD below the base from 29 to 30 of 30
//! shapes and cut the rows by a quarter; EVALUATION.md, "The funnel").
//!
//! **A funnel row stays near its sample's modulation.** A candidate's target is its turned velocity
//! against the base *at `y`*, the sample's against the base at `x`; they differ by `angle` plus the base's
//! own turn from `x` to `y`. Where the base turns away from the demonstration across the offset (a SEDS
//! fit near the demonstrations' starts, where its flow fans out or reverses), that difference can be
//! 150 degrees or more: the row then writes a large rotation 3 mm beside the data, the GP spreads it over
//! `l`, and paths that start beside the demonstration are turned against their own flow (on LASA's
//! WShape, held out from SEDS, the other six reproductions met rotations of 54 to 350 degrees at their
//! starts and timed out). So a candidate is skipped when the rotation between its target and the
//! sample's exceeds [`FunnelParams::max_deviation`] (default 60 degrees: the funnel's 35 plus 25 of the
//! base's own turn). On LASA's held-out protocol this took the held-out / others' DTWD from 2.58 / 6.75
//! to 1.38 / 4.84 mm and the fair reproductions from 1353 to 1403 of 1470 (speed-learning); together
//! with [`crate::model::ModelSettings::stroke_rest_ratio`] (without it one Leaf_2 reproduction over
//! SEDS, direction-only, stops reaching) every target count of the main protocol is kept or raised
//! (EVALUATION.md, "Held-out: where the funnel's rows hurt").

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Shape of the funnel (see the module docs). Validate with [`FunnelParams::check`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FunnelParams {
    /// Distance of the virtual samples from the demonstrated one, as a multiple of the length scale `l`,
    /// in `(0, 2]`.
    pub offset: f64,
    /// Turn of the virtual samples' velocity towards the demonstration, radians, in `(0, pi/2)`.
    pub angle: f64,
    /// Largest rotation between a virtual sample's target and its demonstrated sample's target
    /// (`J2`'s wrapped angle, 3-D the angle of the relative rotation), radians, in `[0, pi]`; a
    /// candidate beyond it is skipped (see the module docs). Below `angle` it skips nearly every
    /// candidate; `pi` switches the bound off. Sessions saved
    /// before it existed load with [`DEFAULT_MAX_DEVIATION`].
    #[serde(default = "default_max_deviation")]
    pub max_deviation: f64,
}

/// The default [`FunnelParams::max_deviation`]: 60 degrees (the funnel's default 35 degrees plus 25 of
/// the base's own turn across the offset), chosen on all 30 LASA shapes from 35 to 90 degrees
/// (EVALUATION.md, "Held-out: where the funnel's rows hurt").
pub const DEFAULT_MAX_DEVIATION: f64 = std::f64::consts::FRAC_PI_3;

fn default_max_deviation() -> f64 {
    DEFAULT_MAX_DEVIATION
}

impl Default for FunnelParams {
    /// `offset = 0.3` (3 mm at LASA's l = 10 mm), `angle = 35 degrees`, `max_deviation = 60 degrees`:
    /// chosen on all 30 LASA shapes (EVALUATION.md, "The funnel" and "Held-out: where the funnel's rows
    /// hurt").
    fn default() -> Self {
        Self { offset: 0.3, angle: 35f64.to_radians(), max_deviation: DEFAULT_MAX_DEVIATION }
    }
}

impl FunnelParams {
    /// Checks the ranges above.
    pub fn check(self) -> Result<Self> {
        let offset_ok = self.offset > 0.0 && self.offset <= 2.0;
        let angle_ok = self.angle > 0.0 && self.angle < std::f64::consts::FRAC_PI_2;
        let deviation_ok = (0.0..=std::f64::consts::PI).contains(&self.max_deviation);
        if offset_ok && angle_ok && deviation_ok {
            Ok(self)
        } else {
            Err(Error::OutOfRange {
                what: "funnel",
                value: if !offset_ok {
                    self.offset
                } else if !angle_ok {
                    self.angle
                } else {
                    self.max_deviation
                },
                allowed: "offset in (0, 2] length scales, angle in (0, pi/2) radians, \
                          max_deviation in [0, pi] radians",
            })
        }
    }
}

/// At most this many candidates per sample (3-D: two normals, both signs).
pub(crate) const MAX_CANDIDATES: usize = 4;

/// One virtual sample: where, and the velocity it asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Candidate {
    pub x: [f64; 3],
    pub xdot: [f64; 3],
}

/// The funnel's candidates for the sample `(x, xdot)` (2-D or 3-D) at distance `d`, turned by `angle`
/// (see the module docs), into `out`; returns how many (0 when `|xdot|` is below `min_speed`). O(D).
pub(crate) fn candidates(
    x: &[f64],
    xdot: &[f64],
    d: f64,
    angle: f64,
    min_speed: f64,
    out: &mut [Candidate; MAX_CANDIDATES],
) -> usize {
    let dim = x.len().min(3);
    let speed = xdot.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !(speed >= min_speed && speed > 0.0) || xdot.len() != dim {
        return 0;
    }
    let mut normals = [[0.0; 3]; 2];
    let count = unit_normals(&xdot[..dim], speed, &mut normals);
    let (sin, cos) = angle.sin_cos();
    let mut n_out = 0;
    for normal in &normals[..count] {
        for side in [1.0, -1.0] {
            let mut c = Candidate { x: [0.0; 3], xdot: [0.0; 3] };
            for k in 0..dim {
                let n = side * normal[k];
                c.x[k] = x[k] + d * n;
                c.xdot[k] = cos * xdot[k] - sin * speed * n;
            }
            out[n_out] = c;
            n_out += 1;
        }
    }
    n_out
}

/// Orthonormal normals of `v` (length `speed > 0`): one in 2-D (`v / speed` turned by +90 degrees,
/// `DVec2::perp`), two in 3-D (`DVec3::any_orthonormal_pair` of `v / speed`: with it a right-handed
/// orthonormal basis, continuous except where `v_z` changes sign). O(1).
fn unit_normals(v: &[f64], speed: f64, out: &mut [[f64; 3]; 2]) -> usize {
    match *v {
        [x, y] => {
            out[0] = (DVec2::new(x, y) / speed).perp().extend(0.0).to_array();
            1
        }
        [x, y, z] => {
            let (a, b) = (DVec3::new(x, y, z) / speed).any_orthonormal_pair();
            *out = [a.to_array(), b.to_array()];
            2
        }
        _ => 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidates_sit_beside_the_sample_and_turn_towards_it() {
        let mut out = [Candidate { x: [0.0; 3], xdot: [0.0; 3] }; MAX_CANDIDATES];
        let angle = 30f64.to_radians();
        let n = candidates(&[1.0, 2.0], &[0.0, 2.0], 0.5, angle, 1e-6, &mut out);
        assert_eq!(n, 2);
        // Moving up: the left candidate (x - 0.5) turns right (+x), the right one turns left.
        assert_eq!(out[0].x[..2], [0.5, 2.0]);
        assert_eq!(out[1].x[..2], [1.5, 2.0]);
        assert!((out[0].xdot[0] - 2.0 * angle.sin()).abs() < 1e-12);
        assert!((out[1].xdot[0] + 2.0 * angle.sin()).abs() < 1e-12);
        for c in &out[..2] {
            assert!((c.xdot[1] - 2.0 * angle.cos()).abs() < 1e-12);
        }
    }

    #[test]
    fn three_d_candidates_are_four_at_distance_d_with_the_same_speed() {
        let mut out = [Candidate { x: [0.0; 3], xdot: [0.0; 3] }; MAX_CANDIDATES];
        let (x, v) = ([0.1, -0.2, 0.3], [0.3, -1.2, 0.5]);
        let angle = 0.4;
        assert_eq!(candidates(&x, &v, 0.25, angle, 1e-6, &mut out), 4);
        let (x, v) = (DVec3::from(x), DVec3::from(v));
        let speed = v.length();
        for c in &out {
            let (offset, xdot) = (DVec3::from(c.x) - x, DVec3::from(c.xdot));
            assert!((offset.length() - 0.25).abs() < 1e-12);
            assert!(offset.dot(v).abs() < 1e-12, "offset normal to the velocity");
            assert!((xdot.length() - speed).abs() < 1e-12);
            // Turned by `angle`, towards the sample (against the offset).
            assert!((xdot.dot(v) / (speed * speed) - angle.cos()).abs() < 1e-12);
            assert!(xdot.dot(offset) < 0.0);
        }
    }

    #[test]
    fn no_candidates_for_a_sample_too_slow_to_have_a_direction() {
        let mut out = [Candidate { x: [0.0; 3], xdot: [0.0; 3] }; MAX_CANDIDATES];
        assert_eq!(candidates(&[0.0, 0.0], &[0.0, 0.0], 0.5, 0.3, 1e-6, &mut out), 0);
        assert_eq!(candidates(&[0.0, 0.0], &[f64::NAN, 0.0], 0.5, 0.3, 1e-6, &mut out), 0);
    }

    #[test]
    fn out_of_range_parameters_are_refused() {
        assert!(FunnelParams::default().check().is_ok());
        for (offset, angle) in
            [(0.0, 0.5), (2.5, 0.5), (f64::NAN, 0.5), (0.3, 0.0), (0.3, 1.6), (0.3, f64::NAN)]
        {
            let params = FunnelParams { offset, angle, ..FunnelParams::default() };
            assert!(params.check().is_err(), "{offset} {angle}");
        }
        for max_deviation in [-0.1, 3.2, f64::NAN] {
            let params = FunnelParams { angle: 0.6, max_deviation, ..FunnelParams::default() };
            assert!(params.check().is_err(), "{max_deviation}");
        }
        let off = FunnelParams { max_deviation: std::f64::consts::PI, ..FunnelParams::default() };
        assert!(off.check().is_ok(), "pi switches the bound off");
    }
}
