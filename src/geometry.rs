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
    /// The square `[-1, 1] x [-1, 1]`.
    pub const UNIT: Rect = Rect { min: [-1.0, -1.0], max: [1.0, 1.0] };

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

    /// The rectangle centred on `c` with half-extents `half` (both > 0). Errors as [`Rect::new`].
    pub fn from_center_half(c: [f64; 2], half: [f64; 2]) -> Result<Self> {
        Self::new([c[0] - half[0], c[1] - half[1]], [c[0] + half[0], c[1] + half[1]])
    }

    /// `[width, height]`.
    pub fn size(&self) -> [f64; 2] {
        [self.width(), self.height()]
    }

    /// Whether `other` lies entirely inside `self` (boundary included).
    pub fn contains_rect(&self, other: &Rect) -> bool {
        self.contains(other.min) && self.contains(other.max)
    }

    /// The smallest rectangle holding `self` and `p`; `self` if `p` is not finite.
    pub fn union_point(self, p: [f64; 2]) -> Self {
        if !p.iter().all(|v| v.is_finite()) {
            return self;
        }
        let min = [self.min[0].min(p[0]), self.min[1].min(p[1])];
        let max = [self.max[0].max(p[0]), self.max[1].max(p[1])];
        Self::new(min, max).unwrap_or(self)
    }

    /// `self` grown by `frac` of its size on every side; `self` if that is not a valid rectangle
    /// (e.g. `frac <= -0.5`).
    pub fn expand(self, frac: f64) -> Self {
        let [w, h] = self.size();
        let min = [self.min[0] - frac * w, self.min[1] - frac * h];
        let max = [self.max[0] + frac * w, self.max[1] + frac * h];
        Self::new(min, max).unwrap_or(self)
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
    fn union_and_expand_stay_valid() {
        let r = Rect::from_center_half([0.0, 0.0], [1.0, 0.5]).unwrap();
        assert_eq!(r.union_point([3.0, -2.0]), Rect::new([-1.0, -2.0], [3.0, 0.5]).unwrap());
        assert_eq!(r.union_point([f64::INFINITY, 0.0]), r);
        assert_eq!(r.expand(0.25), Rect::new([-1.5, -0.75], [1.5, 0.75]).unwrap());
        assert_eq!(r.expand(-1.0), r);
        assert!(r.expand(0.1).contains_rect(&r) && !r.contains_rect(&r.expand(0.1)));
    }

    #[test]
    fn serde_validates() {
        let ok: Rect = serde_json::from_str(r#"{"min":[0,0],"max":[1,2]}"#).unwrap();
        assert_eq!(ok.height(), 2.0);
        assert!(serde_json::from_str::<Rect>(r#"{"min":[0,0],"max":[0,2]}"#).is_err());
    }
}
