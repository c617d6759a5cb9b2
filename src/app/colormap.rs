//! A perceptually uniform colour map (viridis, sampled at 9 stops, linearly interpolated in sRGB).

use egui::Color32;

/// Viridis at t = 0, 1/8, ..., 1 (sRGB bytes).
const VIRIDIS: [[u8; 3]; 9] = [
    [68, 1, 84],
    [71, 44, 122],
    [59, 81, 139],
    [44, 113, 142],
    [33, 144, 141],
    [39, 173, 129],
    [92, 200, 99],
    [170, 220, 50],
    [253, 231, 37],
];

/// Viridis colour at `t` (clamped to [0, 1]; NaN maps to 0). O(1).
pub fn viridis(t: f32) -> Color32 {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (VIRIDIS.len() - 1) as f32;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f32;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |k: usize| (f32::from(a[k]) + f * (f32::from(b[k]) - f32::from(a[k]))).round() as u8;
    Color32::from_rgb(mix(0), mix(1), mix(2))
}

/// The flow-speed colour: viridis without its darkest fifth (which vanishes on the dark canvas),
/// `flow(t) = viridis(0.2 + 0.8 clamp(t, 0, 1))`. O(1).
pub fn flow(t: f32) -> Color32 {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    viridis(0.2 + 0.8 * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_and_clamping() {
        assert_eq!(viridis(0.0), Color32::from_rgb(68, 1, 84));
        assert_eq!(viridis(1.0), Color32::from_rgb(253, 231, 37));
        assert_eq!(viridis(7.0), viridis(1.0));
        assert_eq!(viridis(f32::NAN), viridis(0.0));
        assert_eq!(viridis(0.5), Color32::from_rgb(33, 144, 141));
        assert_eq!(flow(-1.0), viridis(0.2));
        assert_eq!(flow(2.0), viridis(1.0));
    }
}
