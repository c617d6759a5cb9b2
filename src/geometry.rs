//! Axis-aligned 2-D rectangles: the domain of grids, streamlines and stability scans.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, ensure_finite};

/// A closed axis-aligned rectangle `[min_x, max_x] x [min_y, max_y]` with finite corners and positive
/// width and height. Construct with [`Rect::new`], which checks that; every method is O(1).
///
/// The corners are stored as glam `DVec2` and every method is glam vector arithmetic; points cross the
/// API as `[f64; 2]` (the core's point type, as in [`crate::dynamics::Dynamics`]), converted by value
/// with no allocation. The results are bit for bit the per-axis formulas in the method docs.
///
/// ```
/// use gpmds::geometry::Rect;
/// let r = Rect::new([0.0, -1.0], [2.0, 1.0]).unwrap();
/// assert_eq!(r.center(), [1.0, 0.0]);
/// assert!(r.contains([2.0, 1.0]));
/// assert!(Rect::new([0.0, 0.0], [0.0, 1.0]).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RectRaw", into = "RectRaw")]
pub struct Rect {
    min: DVec2,
    max: DVec2,
}

/// The serialised form: `{"min": [x, y], "max": [x, y]}`.
#[derive(Clone, Copy, Serialize, Deserialize)]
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

impl From<Rect> for RectRaw {
    fn from(r: Rect) -> Self {
        Self { min: r.min(), max: r.max() }
    }
}

impl Rect {
    /// The square `[-1, 1] x [-1, 1]`.
    pub const UNIT: Rect = Rect { min: DVec2::NEG_ONE, max: DVec2::ONE };

    /// The rectangle with lower-left corner `min` and upper-right corner `max`.
    /// Errors: [`Error::NonFinite`] for a NaN/infinite coordinate, [`Error::OutOfRange`] unless
    /// `min[k] < max[k]` for both axes.
    pub fn new(min: [f64; 2], max: [f64; 2]) -> Result<Self> {
        ensure_finite("rect min corner", &min)?;
        ensure_finite("rect max corner", &max)?;
        let (min, max) = (DVec2::from(min), DVec2::from(max));
        for extent in (max - min).to_array() {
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
        Self::from_center_half(center, [half, half])
    }

    /// Lower-left corner.
    pub fn min(&self) -> [f64; 2] {
        self.min.to_array()
    }

    /// Upper-right corner.
    pub fn max(&self) -> [f64; 2] {
        self.max.to_array()
    }

    /// `max_x - min_x > 0`.
    pub fn width(&self) -> f64 {
        self.max.x - self.min.x
    }

    /// `max_y - min_y > 0`.
    pub fn height(&self) -> f64 {
        self.max.y - self.min.y
    }

    /// `(min + max) / 2` (`DVec2::midpoint`).
    pub fn center(&self) -> [f64; 2] {
        self.min.midpoint(self.max).to_array()
    }

    /// Whether `min <= p <= max` componentwise (boundary included; NaN is outside).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        let p = DVec2::from(p);
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// The point `min + (u, v) * (max - min)`: `(0, 0)` is `min`, `(1, 1)` is `max`.
    pub fn lerp(&self, u: f64, v: f64) -> [f64; 2] {
        (self.min + DVec2::new(u, v) * self.extent()).to_array()
    }

    /// Inverse of [`Rect::lerp`]: the fractional coordinates `(u, v) = (p - min) / (max - min)` of `p`.
    pub fn unlerp(&self, p: [f64; 2]) -> [f64; 2] {
        ((DVec2::from(p) - self.min) / self.extent()).to_array()
    }

    /// The rectangle centred on `c` with half-extents `half` (both > 0), corners `c -+ half`. Errors
    /// as [`Rect::new`].
    pub fn from_center_half(c: [f64; 2], half: [f64; 2]) -> Result<Self> {
        let (c, half) = (DVec2::from(c), DVec2::from(half));
        Self::new((c - half).to_array(), (c + half).to_array())
    }

    /// `[width, height]`.
    pub fn size(&self) -> [f64; 2] {
        self.extent().to_array()
    }

    /// Whether `other` lies entirely inside `self` (boundary included).
    pub fn contains_rect(&self, other: &Rect) -> bool {
        self.contains(other.min()) && self.contains(other.max())
    }

    /// The smallest rectangle holding `self` and `p` (componentwise `min`/`max`); `self` if `p` is not
    /// finite.
    pub fn union_point(self, p: [f64; 2]) -> Self {
        let p = DVec2::from(p);
        if !p.is_finite() {
            return self;
        }
        Self::new(self.min.min(p).to_array(), self.max.max(p).to_array()).unwrap_or(self)
    }

    /// `self` grown by `frac` of its size on every side (corners `min - frac size`, `max + frac size`);
    /// `self` if that is not a valid rectangle (e.g. `frac <= -0.5`).
    pub fn expand(self, frac: f64) -> Self {
        let grow = frac * self.extent();
        Self::new((self.min - grow).to_array(), (self.max + grow).to_array()).unwrap_or(self)
    }

    /// `max - min`.
    fn extent(&self) -> DVec2 {
        self.max - self.min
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
