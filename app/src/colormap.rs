//! Colour maps: copper (the seed's influence map) and a
//! blue-red diverging map for signed fields; the overlay variants carry alpha so the dark canvas
//! shows through where the value is zero.

use egui::Color32;

/// Matplotlib's copper at `t` (clamped): `(min(1, 1.25 t), 0.7812 t, 0.4975 t)`. O(1).
pub fn copper(t: f32) -> Color32 {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let c = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    Color32::from_rgb(c(1.25 * t), c(0.7812 * t), c(0.4975 * t))
}

/// Copper with opacity rising with `t` (`alpha = 0.85 sqrt(t)`), premultiplied, for the overlay. O(1).
pub fn copper_overlay(t: f32) -> Color32 {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let c = copper(0.25 + 0.75 * t);
    Color32::from_rgba_unmultiplied(c.r(), c.g(), c.b(), (0.85 * t.sqrt() * 255.0) as u8)
}

/// Signed value `s` in [-1, 1] (clamped): blue for negative, red for positive, transparent at 0. O(1).
pub fn diverging_overlay(s: f32) -> Color32 {
    let s = if s.is_nan() { 0.0 } else { s.clamp(-1.0, 1.0) };
    let (r, g, b) = if s >= 0.0 { (235, 90, 70) } else { (70, 140, 240) };
    Color32::from_rgba_unmultiplied(r, g, b, (0.8 * s.abs().sqrt() * 255.0) as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_and_clamping() {
        assert_eq!(copper(1.0), Color32::from_rgb(255, 199, 127));
        assert_eq!(copper_overlay(0.0).a(), 0);
        assert!(diverging_overlay(-1.0).b() > diverging_overlay(-1.0).r());
    }
}
