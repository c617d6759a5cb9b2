//! Pointer gestures shared by the app's headless UI tests (`ui.rs`, `view3d.rs`).

use egui::Pos2;
use egui_kittest::Harness;
use gpmds_app::GpmdsApp;

/// Left-drags along a straight line from `a` to `b` in `steps` pointer moves, one frame each.
pub fn left_drag(h: &mut Harness<'_, GpmdsApp>, a: Pos2, b: Pos2, steps: usize) {
    h.hover_at(a);
    h.step();
    h.drag_at(a);
    h.step();
    for k in 1..=steps {
        h.hover_at(a.lerp(b, k as f32 / steps as f32));
        h.step();
    }
    h.drop_at(b);
    h.step();
    h.run_steps(2);
}
