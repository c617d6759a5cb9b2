//! f32 (egui's screen and paint types) <-> f64 (the core's world coordinates).
//!
//! World points live in `[f64; 2]` everywhere outside this crate. egui works in `f32`; these two helpers
//! are the only place the precision changes. Both are O(1); the f64 -> f32 cast rounds to nearest and
//! saturates to +-inf past `f32::MAX`, which the view never produces (it clamps its zoom).

use egui::{Pos2, Vec2};
use glam::DVec2;

/// `[x, y]` (f64, world) -> `Pos2` (f32) in the same frame; no axis flip (that is the view's job).
pub fn to_pos2(w: [f64; 2]) -> Pos2 {
    Pos2::new(w[0] as f32, w[1] as f32)
}

/// `Pos2` (f32) -> `[x, y]` (f64), exact (every f32 is an f64).
pub fn to_world(p: Pos2) -> [f64; 2] {
    [f64::from(p.x), f64::from(p.y)]
}

/// An egui `Vec2` (f32: a screen size or offset in points) as a glam `DVec2`, exact.
pub fn to_dvec2(v: Vec2) -> DVec2 {
    DVec2::new(f64::from(v.x), f64::from(v.y))
}

/// The first two coordinates of a world point (`None` if it has fewer).
pub fn planar(x: &[f64]) -> Option<[f64; 2]> {
    Some([*x.first()?, *x.get(1)?])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact_for_f32_values() {
        let p = Pos2::new(1.25, -3.5e3);
        assert_eq!(to_pos2(to_world(p)), p);
        assert_eq!(to_world(to_pos2([0.1, 2.0])), [f64::from(0.1f32), 2.0]);
    }
}
