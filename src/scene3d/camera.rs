//! An orbit camera for the 3-D view: it looks at a target from a point on a sphere around it, with
//! a pinhole projection to the screen.
//!
//! Conventions: world coordinates are right-handed with `z` up. The eye sits at
//! `target + distance (cos(pitch) cos(yaw), cos(pitch) sin(yaw), sin(pitch))`; the camera frame is
//! `forward = (target - eye) / distance`, `right = forward x z / |..|`, `up = right x forward`.
//! Screen coordinates are in points with `y` down; a point at camera depth `d = (p - eye) . forward`
//! lands at `center + focal (p_right, -p_up) / d` with `focal = (viewport height / 2) / tan(fov_y / 2)`.

use glam::{DVec2, DVec3};
use serde::Serialize;

/// Lowest and highest pitch (radians): just short of the poles, where `right` is undefined.
pub const MAX_PITCH: f64 = 89.0 * std::f64::consts::PI / 180.0;
/// Closest and farthest eye distances (world units); zoom is clamped to these.
pub const DISTANCE_RANGE: (f64, f64) = (0.05, 500.0);
/// Points nearer than this depth (world units) in front of the eye are not projected.
pub const NEAR: f64 = 1e-3;

/// An orbit camera (see the module docs for the conventions). Every setter keeps the invariants
/// `|pitch| <= MAX_PITCH`, `distance` within [`DISTANCE_RANGE`], finite target and yaw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    target: DVec3,
    yaw: f64,
    pitch: f64,
    distance: f64,
    fov_y: f64,
}

/// The camera as `gpmdsStatus()` reports it: angles in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CameraStatus {
    /// Azimuth of the eye around `z`, degrees.
    pub yaw_deg: f64,
    /// Elevation of the eye, degrees.
    pub pitch_deg: f64,
    /// Eye-target distance.
    pub distance: f64,
    /// The point looked at.
    pub target: [f64; 3],
}

/// A point projected to the screen: position in points and its depth along the view direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projected {
    /// Screen position (points, `y` down).
    pub screen: DVec2,
    /// Depth `(p - eye) . forward` (> [`NEAR`]).
    pub depth: f64,
}

impl OrbitCamera {
    /// A camera looking at `target` from `distance` (clamped), yaw and pitch in radians (pitch
    /// clamped; non-finite values fall back to 0), vertical field of view 40 degrees. O(1).
    pub fn new(target: [f64; 3], yaw: f64, pitch: f64, distance: f64) -> Self {
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        let target = DVec3::from_array(target);
        Self {
            target: if target.is_finite() { target } else { DVec3::ZERO },
            yaw: finite(yaw),
            pitch: finite(pitch).clamp(-MAX_PITCH, MAX_PITCH),
            distance: clamp_distance(distance, 1.0),
            fov_y: 40f64.to_radians(),
        }
    }

    /// A camera framing the axis-aligned box `min..max` on a viewport `aspect` = width / height
    /// from the default angles (yaw -60, pitch 25 degrees): the box's centre as target, the eye as
    /// close as it can be with all eight corners in view, plus 5%. A non-finite or non-positive
    /// aspect counts as 1. O(1).
    pub fn framing(min: [f64; 3], max: [f64; 3], aspect: f64) -> Self {
        let (min, max) = (DVec3::from_array(min), DVec3::from_array(max));
        let mut camera =
            Self::new(((min + max) * 0.5).to_array(), -60f64.to_radians(), 25f64.to_radians(), 1.0);
        let aspect = if aspect.is_finite() && aspect > 0.0 { aspect } else { 1.0 };
        let (right, up, forward) = camera.frame();
        let tan_y = (0.5 * camera.fov_y).tan();
        // The eye distance at which each corner is just inside the view, the largest of them, plus 5%.
        let needed = (0..8)
            .map(|corner| {
                let pick = |k: usize| if corner >> k & 1 == 1 { max[k] } else { min[k] };
                let rel = DVec3::new(pick(0), pick(1), pick(2)) - camera.target;
                let along = rel.dot(forward);
                (rel.dot(up).abs() / tan_y).max(rel.dot(right).abs() / (aspect * tan_y)) - along
            })
            .fold(0.0, f64::max);
        camera.distance = clamp_distance(1.05 * needed, 1.0);
        camera
    }

    /// The point looked at.
    pub fn target(&self) -> DVec3 {
        self.target
    }

    /// Eye-target distance.
    pub fn distance(&self) -> f64 {
        self.distance
    }

    /// The eye position.
    pub fn eye(&self) -> DVec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + self.distance * DVec3::new(cp * cy, cp * sy, sp)
    }

    /// The orthonormal camera frame `(right, up, forward)` (right-handed: `right x up = -forward`).
    pub fn frame(&self) -> (DVec3, DVec3, DVec3) {
        let forward = (self.target - self.eye()) / self.distance;
        let right = forward.cross(DVec3::Z).normalize_or(DVec3::X);
        (right, right.cross(forward), forward)
    }

    /// Pixels per world unit at depth 1 for a viewport `height` points high.
    pub fn focal(&self, height: f64) -> f64 {
        0.5 * height / (0.5 * self.fov_y).tan()
    }

    /// `p` on a viewport centred at `center`, `height` points high; `None` if `p` is behind the eye
    /// (depth <= [`NEAR`]) or not finite. O(1).
    pub fn project(&self, p: DVec3, center: DVec2, height: f64) -> Option<Projected> {
        let (right, up, forward) = self.frame();
        let rel = p - self.eye();
        let depth = rel.dot(forward);
        if depth.is_nan() || depth <= NEAR || !rel.is_finite() {
            return None;
        }
        let f = self.focal(height) / depth;
        Some(Projected { screen: center + f * DVec2::new(rel.dot(right), -rel.dot(up)), depth })
    }

    /// The ray through screen point `s`: the eye and a unit direction, the inverse of
    /// [`OrbitCamera::project`] (every point `eye + t dir`, `t > 0`, projects to `s`). O(1).
    pub fn ray(&self, s: DVec2, center: DVec2, height: f64) -> (DVec3, DVec3) {
        let (right, up, forward) = self.frame();
        let d = (s - center) / self.focal(height);
        (self.eye(), (forward + d.x * right - d.y * up).normalize())
    }

    /// Turns the eye around the target: `yaw` and `pitch` change by the given radians (pitch
    /// clamped). Non-finite input changes nothing.
    pub fn orbit(&mut self, d_yaw: f64, d_pitch: f64) {
        if d_yaw.is_finite() && d_pitch.is_finite() {
            self.yaw = (self.yaw + d_yaw).rem_euclid(std::f64::consts::TAU);
            self.pitch = (self.pitch + d_pitch).clamp(-MAX_PITCH, MAX_PITCH);
        }
    }

    /// Moves the eye toward the target by `factor` (> 1 zooms in), distance clamped to
    /// [`DISTANCE_RANGE`]. Non-finite or non-positive factors change nothing.
    pub fn zoom(&mut self, factor: f64) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = clamp_distance(self.distance / factor, self.distance);
        }
    }

    /// Moves target and eye together so the scene follows a drag of `delta` screen points on a
    /// viewport `height` points high (the point at the target's depth stays under the pointer).
    pub fn pan(&mut self, delta: DVec2, height: f64) {
        let (right, up, _) = self.frame();
        let per_point = self.distance / self.focal(height);
        let shift = per_point * (-delta.x * right + delta.y * up);
        if shift.is_finite() {
            self.target += shift;
        }
    }

    /// The camera for the status report.
    pub fn status(&self) -> CameraStatus {
        CameraStatus {
            yaw_deg: self.yaw.to_degrees(),
            pitch_deg: self.pitch.to_degrees(),
            distance: self.distance,
            target: self.target.to_array(),
        }
    }
}

fn clamp_distance(d: f64, fallback: f64) -> f64 {
    if d.is_finite() { d.clamp(DISTANCE_RANGE.0, DISTANCE_RANGE.1) } else { fallback }
}

/// A plane `(x - point) . normal = 0` (unit normal) on which 3-D strokes are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// A point on the plane.
    pub point: DVec3,
    /// Unit normal.
    pub normal: DVec3,
}

impl Plane {
    /// The plane through `point` with normal `normal` (normalised); `None` if `normal` is zero or
    /// either is not finite.
    pub fn new(point: DVec3, normal: DVec3) -> Option<Self> {
        let normal = normal.try_normalize()?;
        point.is_finite().then_some(Self { point, normal })
    }

    /// Where the ray `origin + t dir` (`t > 0`) meets the plane; `None` if it is parallel (within
    /// 1e-9) or the meeting point is behind the origin. O(1).
    pub fn intersect(&self, origin: DVec3, dir: DVec3) -> Option<DVec3> {
        let denom = dir.dot(self.normal);
        if denom.abs() < 1e-9 {
            return None;
        }
        let t = (self.point - origin).dot(self.normal) / denom;
        (t > 0.0 && t.is_finite()).then(|| origin + t * dir)
    }

    /// Signed distance of `p` from the plane (positive on the normal's side).
    pub fn signed_distance(&self, p: DVec3) -> f64 {
        (p - self.point).dot(self.normal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn camera() -> OrbitCamera {
        OrbitCamera::new([0.2, -0.1, 0.3], 0.7, 0.4, 3.0)
    }

    #[test]
    fn the_target_projects_to_the_centre_and_the_eye_is_at_distance() {
        let c = camera();
        let center = DVec2::new(400.0, 300.0);
        let p = c.project(c.target(), center, 600.0).unwrap();
        assert_relative_eq!(p.screen.x, 400.0, epsilon = 1e-9);
        assert_relative_eq!(p.screen.y, 300.0, epsilon = 1e-9);
        assert_relative_eq!(p.depth, 3.0, epsilon = 1e-12);
        assert_relative_eq!((c.eye() - c.target()).length(), 3.0, epsilon = 1e-12);
    }

    #[test]
    fn ray_inverts_project_and_up_is_up_on_screen() {
        let c = camera();
        let center = DVec2::new(400.0, 300.0);
        for s in [DVec2::new(10.0, 20.0), DVec2::new(700.0, 550.0), center] {
            let (o, d) = c.ray(s, center, 600.0);
            assert_relative_eq!(d.length(), 1.0, epsilon = 1e-12);
            let back = c.project(o + 2.5 * d, center, 600.0).unwrap();
            assert_relative_eq!(back.screen.x, s.x, epsilon = 1e-8);
            assert_relative_eq!(back.screen.y, s.y, epsilon = 1e-8);
        }
        let above = c.project(c.target() + 0.1 * DVec3::Z, center, 600.0).unwrap();
        assert!(above.screen.y < 300.0, "z up is screen up");
        assert!(c.project(c.eye() - c.frame().2, center, 600.0).is_none(), "behind the eye");
    }

    #[test]
    fn orbit_zoom_and_pan_keep_their_invariants() {
        let mut c = camera();
        c.orbit(1.0, 10.0);
        assert_relative_eq!(c.status().pitch_deg, 89.0, epsilon = 1e-9);
        assert_relative_eq!((c.eye() - c.target()).length(), 3.0, epsilon = 1e-12);
        c.orbit(f64::NAN, 0.0);
        assert!(c.eye().is_finite());
        c.zoom(2.0);
        assert_relative_eq!(c.distance(), 1.5, epsilon = 1e-12);
        c.zoom(1e9);
        assert_eq!(c.distance(), DISTANCE_RANGE.0);
        c.zoom(-1.0);
        c.zoom(f64::INFINITY);
        assert_eq!(c.distance(), DISTANCE_RANGE.0);

        // A pan moves the point at the target's depth with the pointer.
        let mut c = camera();
        let center = DVec2::new(400.0, 300.0);
        let p = c.target() + 0.05 * c.frame().0;
        let before = c.project(p, center, 600.0).unwrap().screen;
        c.pan(DVec2::new(30.0, -12.0), 600.0);
        let after = c.project(p, center, 600.0).unwrap().screen;
        assert_relative_eq!(after.x - before.x, 30.0, epsilon = 1e-6);
        assert_relative_eq!(after.y - before.y, -12.0, epsilon = 1e-6);
    }

    #[test]
    fn framing_keeps_the_whole_box_in_view() {
        let (min, max) = ([-1.0, -2.0, 0.0], [1.0, 2.0, 1.5]);
        // A square viewport and a phone's (narrower than high).
        for (w, h) in [(600.0, 600.0), (400.0, 800.0)] {
            let c = OrbitCamera::framing(min, max, w / h);
            let center = DVec2::new(0.5 * w, 0.5 * h);
            for corner in 0..8 {
                let pick = |k: usize| if corner >> k & 1 == 1 { max[k] } else { min[k] };
                let p = c.project(DVec3::new(pick(0), pick(1), pick(2)), center, h).unwrap();
                assert!((0.0..=w).contains(&p.screen.x) && (0.0..=h).contains(&p.screen.y), "{w}x{h}: {p:?}");
            }
        }
    }

    #[test]
    fn plane_intersection() {
        let plane = Plane::new(DVec3::new(0.0, 0.0, 1.0), DVec3::new(0.0, 0.0, 2.0)).unwrap();
        let hit = plane.intersect(DVec3::new(1.0, 1.0, 3.0), DVec3::new(0.0, 0.0, -1.0)).unwrap();
        assert_relative_eq!(hit.z, 1.0);
        assert!(plane.intersect(DVec3::new(1.0, 1.0, 3.0), DVec3::X).is_none(), "parallel");
        assert!(plane.intersect(DVec3::new(1.0, 1.0, 3.0), DVec3::Z).is_none(), "behind");
        assert!(Plane::new(DVec3::ZERO, DVec3::ZERO).is_none());
        assert_relative_eq!(plane.signed_distance(DVec3::new(5.0, 5.0, 3.0)), 2.0);
    }
}
