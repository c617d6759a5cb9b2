//! Axis-aligned 2-D rectangles: the domain of grids, streamlines and stability scans.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, ensure_finite};

/// A closed axis-aligned rectangle `[min_x, max_x] x [min_y, max_y]` with finite corners and positive
/// width and height. Construct with [`Rect::new`], which checks that; every method is O(1).
///
/// ```
/// use gpmds::geometry::Rect;
/// let r = Rect::new([0.0, -1.0], [2.0, 1.0]).unwrap();
/// assert_eq!(r.center(), [1.0, 0.0]);
/// assert!(r.contains([2.0, 1.0]));
/// assert!(Rect::new([0.0, 0.0], [0.0, 1.0]).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RectRaw")]
pub struct Rect {
    min: [f64; 2],
    max: [f64; 2],
}

#[derive(Deserialize)]
struct RectRaw {
    min: [f64; 2],
    max: [f64; 2],
}

impl TryFrom<RectRaw> for Rect {
    type Error = Error;
    fn try_from(raw: RectRaw) -> Result<Self> {
        Self::new(raw.min, raw.max)
    }
}

impl Rect {
    /// The rectangle with lower-left corner `min` and upper-right corner `max`.
    /// Errors: [`Error::NonFinite`] for a NaN/infinite coordinate, [`Error::OutOfRange`] unless
    /// `min[k] < max[k]` for both axes.
    pub fn new(min: [f64; 2], max: [f64; 2]) -> Result<Self> {
        ensure_finite("rect min corner", &min)?;
        ensure_finite("rect max corner", &max)?;
        for k in 0..2 {
            let extent = max[k] - min[k];
            if !(extent > 0.0 && extent.is_finite()) {
                return Err(Error::OutOfRange {
                    what: "rect extent (max - min)",
                    value: extent,
                    allowed: "finite and > 0 on both axes",
                });
            }
        }
        Ok(Self { min, max })
    }

    /// The square of half-side `half` centred on `center` (`half > 0`).
    pub fn centered(center: [f64; 2], half: f64) -> Result<Self> {
        Self::new([center[0] - half, center[1] - half], [center[0] + half, center[1] + half])
    }

    /// Lower-left corner.
    pub fn min(&self) -> [f64; 2] {
        self.min
    }

    /// Upper-right corner.
    pub fn max(&self) -> [f64; 2] {
        self.max
    }

    /// `max_x - min_x > 0`.
    pub fn width(&self) -> f64 {
        self.max[0] - self.min[0]
    }

    /// `max_y - min_y > 0`.
    pub fn height(&self) -> f64 {
        self.max[1] - self.min[1]
    }

    /// `(min + max) / 2`.
    pub fn center(&self) -> [f64; 2] {
        [0.5 * (self.min[0] + self.max[0]), 0.5 * (self.min[1] + self.max[1])]
    }

    /// Whether `min <= p <= max` componentwise (boundary included; NaN is outside).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        (0..2).all(|k| p[k] >= self.min[k] && p[k] <= self.max[k])
    }

    /// The point `min + (u, v) * (max - min)`: `(0, 0)` is `min`, `(1, 1)` is `max`.
    pub fn lerp(&self, u: f64, v: f64) -> [f64; 2] {
        [self.min[0] + u * self.width(), self.min[1] + v * self.height()]
    }

    /// Inverse of [`Rect::lerp`]: the fractional coordinates `(u, v)` of `p`.
    pub fn unlerp(&self, p: [f64; 2]) -> [f64; 2] {
        [(p[0] - self.min[0]) / self.width(), (p[1] - self.min[1]) / self.height()]
    }
}

/// Checks that a field is 2-D, as everything defined over a [`Rect`] requires.
pub(crate) fn ensure_planar<D: crate::dynamics::Dynamics + ?Sized>(
    what: &'static str,
    field: &D,
) -> Result<()> {
    match field.dim() {
        2 => Ok(()),
        got => Err(Error::DimensionMismatch { what, expected: 2, got }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_rects_are_rejected() {
        assert!(matches!(Rect::new([0.0, 0.0], [1.0, -1.0]), Err(Error::OutOfRange { .. })));
        assert!(matches!(Rect::new([f64::NAN, 0.0], [1.0, 1.0]), Err(Error::NonFinite { .. })));
        assert!(matches!(Rect::new([-f64::MAX, 0.0], [f64::MAX, 1.0]), Err(Error::OutOfRange { .. })));
        assert!(Rect::centered([0.0, 0.0], 0.0).is_err());
    }

    #[test]
    fn lerp_and_unlerp_are_inverse() {
        let r = Rect::new([-1.0, 2.0], [3.0, 3.0]).unwrap();
        let p = r.lerp(0.25, 0.75);
        assert_eq!(p, [0.0, 2.75]);
        assert_eq!(r.unlerp(p), [0.25, 0.75]);
        assert!(!r.contains([f64::NAN, 2.5]));
    }

    #[test]
    fn serde_validates() {
        let ok: Rect = serde_json::from_str(r#"{"min":[0,0],"max":[1,2]}"#).unwrap();
        assert_eq!(ok.height(), 2.0);
        assert!(serde_json::from_str::<Rect>(r#"{"min":[0,0],"max":[0,2]}"#).is_err());
    }
}
