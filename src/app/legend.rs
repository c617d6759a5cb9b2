//! The canvas legend: speed colour bar with its range, and the marker key.

use egui::{
    Align2, Color32, CornerRadius, FontId, Painter, Pos2, Rect, Stroke, StrokeKind, Vec2, pos2, vec2,
};

use super::colormap::flow;

/// Colours the legend shares with the canvas painters.
#[derive(Debug, Clone, Copy)]
pub struct LegendStyle {
    /// Panel background.
    pub background: Color32,
    /// Text colour.
    pub text: Color32,
    /// Demonstration stroke colour.
    pub stroke: Color32,
    /// Attractor marker colour.
    pub attractor: Color32,
}

/// Paints the attractor marker (ring with a cross) centred at `at`.
pub fn attractor_marker(painter: &Painter, at: Pos2, colour: Color32) {
    painter.circle_filled(at, 7.0, Color32::from_black_alpha(160));
    painter.circle_stroke(at, 7.0, Stroke::new(2.0, colour));
    let s = Stroke::new(1.5, colour);
    painter.line_segment([at - vec2(11.0, 0.0), at - vec2(4.0, 0.0)], s);
    painter.line_segment([at + vec2(4.0, 0.0), at + vec2(11.0, 0.0)], s);
    painter.line_segment([at - vec2(0.0, 11.0), at - vec2(0.0, 4.0)], s);
    painter.line_segment([at + vec2(0.0, 4.0), at + vec2(0.0, 11.0)], s);
}

/// Paints the legend box in the top-right corner of `canvas`. O(1) shapes (a 32-step colour bar).
pub fn paint(painter: &Painter, canvas: Rect, speed_range: (f64, f64), style: LegendStyle) {
    let size = vec2(190.0, 92.0);
    let rect = Rect::from_min_size(pos2(canvas.right() - size.x - 12.0, canvas.top() + 12.0), size);
    painter.rect(
        rect,
        CornerRadius::same(6),
        style.background,
        Stroke::new(1.0, Color32::from_gray(70)),
        StrokeKind::Inside,
    );
    let font = FontId::proportional(12.0);
    let small = FontId::proportional(10.5);
    let left = rect.left() + 10.0;
    painter.text(
        pos2(left, rect.top() + 8.0),
        Align2::LEFT_TOP,
        "flow speed |f(x)|",
        font.clone(),
        style.text,
    );

    let bar = Rect::from_min_size(pos2(left, rect.top() + 27.0), vec2(size.x - 20.0, 9.0));
    let n = 32;
    let w = bar.width() / n as f32;
    for i in 0..n {
        let cell = Rect::from_min_size(bar.min + vec2(i as f32 * w, 0.0), vec2(w + 0.5, bar.height()));
        painter.rect_filled(cell, CornerRadius::ZERO, flow(i as f32 / (n - 1) as f32));
    }
    let fmt = |v: f64| if v.abs() >= 100.0 { format!("{v:.0}") } else { format!("{v:.2}") };
    painter.text(
        bar.left_bottom() + vec2(0.0, 2.0),
        Align2::LEFT_TOP,
        fmt(speed_range.0),
        small.clone(),
        style.text,
    );
    painter.text(
        bar.right_bottom() + vec2(0.0, 2.0),
        Align2::RIGHT_TOP,
        fmt(speed_range.1),
        small.clone(),
        style.text,
    );

    let row = rect.top() + 72.0;
    attractor_marker(painter, pos2(left + 8.0, row), style.attractor);
    painter.text(pos2(left + 22.0, row), Align2::LEFT_CENTER, "attractor x*", small.clone(), style.text);
    let s0 = pos2(left + 100.0, row);
    painter.line_segment([s0, s0 + Vec2::new(18.0, 0.0)], Stroke::new(2.5, style.stroke));
    painter.text(s0 + vec2(24.0, 0.0), Align2::LEFT_CENTER, "demo", small, style.text);
}
