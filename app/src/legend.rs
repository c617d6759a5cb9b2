//! The canvas legend: what the colour layer means, and the key of every marker.

use egui::{Align2, Color32, CornerRadius, FontId, Painter, Pos2, Rect, Stroke, StrokeKind, pos2, vec2};

use super::canvas::screen_of;
use super::colormap::{copper_overlay, diverging_overlay};
use super::heatmap::HeatLayer;
use super::layer::{Layer, PaintCx};
use gpmds::dynamics::Dynamics as _;

/// Colours the legend shares with the canvas painters.
#[derive(Debug, Clone, Copy)]
pub struct LegendStyle {
    /// Panel background.
    pub background: Color32,
    /// Text colour.
    pub text: Color32,
    /// Raw demonstration stroke colour.
    pub stroke: Color32,
    /// Attractor marker colour.
    pub attractor: Color32,
    /// Selected point colour.
    pub selected: Color32,
    /// Rejected point colour.
    pub rejected: Color32,
    /// Funnel row colour.
    pub funnel: Color32,
    /// Streamline colour.
    pub line: Color32,
    /// Original-flow overlay colour.
    pub original: Color32,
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

/// Title and end labels of the colour bar for `layer`.
fn bar_text(layer: HeatLayer) -> (&'static str, &'static str, &'static str) {
    match layer {
        HeatLayer::Influence => ("GP influence (where data reshapes)", "none", "full"),
        HeatLayer::Phi => ("rotation phi(x)", "-90° (cw)", "+90° (ccw)"),
        HeatLayer::Kappa => ("speed change kappa(x)", "-1 (slower)", "+1 (faster)"),
        HeatLayer::Off => ("", "", ""),
    }
}

/// Paints the legend box in the top-right corner of `canvas`; `overlay` adds the original-flow key.
/// Returns the box (other legends stack under it). O(1) shapes (a 48-step colour bar).
pub fn paint(painter: &Painter, canvas: Rect, layer: HeatLayer, overlay: bool, style: LegendStyle) -> Rect {
    let rows = 5 + usize::from(overlay);
    let bar_h = if layer == HeatLayer::Off { 0.0 } else { 44.0 };
    let size = vec2(228.0, 14.0 + bar_h + 19.0 * rows as f32);
    let rect = Rect::from_min_size(pos2(canvas.right() - size.x - 12.0, canvas.top() + 12.0), size);
    painter.rect(
        rect,
        CornerRadius::same(6),
        style.background,
        Stroke::new(1.0, Color32::from_gray(70)),
        StrokeKind::Inside,
    );
    let font = FontId::proportional(12.5);
    let small = FontId::proportional(11.5);
    let left = rect.left() + 10.0;
    let mut y = rect.top() + 9.0;
    if layer != HeatLayer::Off {
        let (title, lo, hi) = bar_text(layer);
        painter.text(pos2(left, y), Align2::LEFT_TOP, title, font, style.text);
        let bar = Rect::from_min_size(pos2(left, y + 18.0), vec2(size.x - 20.0, 9.0));
        painter.rect_filled(bar, CornerRadius::ZERO, Color32::from_rgb(18, 20, 26));
        let n = 48;
        let w = bar.width() / n as f32;
        for i in 0..n {
            let t = i as f32 / (n - 1) as f32;
            let c = match layer {
                HeatLayer::Influence => copper_overlay(t),
                _ => diverging_overlay(2.0 * t - 1.0),
            };
            let cell = Rect::from_min_size(bar.min + vec2(i as f32 * w, 0.0), vec2(w + 0.5, bar.height()));
            painter.rect_filled(cell, CornerRadius::ZERO, c);
        }
        painter.text(bar.left_bottom() + vec2(0.0, 2.0), Align2::LEFT_TOP, lo, small.clone(), style.text);
        painter.text(bar.right_bottom() + vec2(0.0, 2.0), Align2::RIGHT_TOP, hi, small.clone(), style.text);
        y += bar_h;
    }
    let row = |y: &mut f32, draw: &dyn Fn(Pos2), label: &str| {
        let at = pos2(left + 10.0, *y + 8.0);
        draw(at);
        painter.text(at + vec2(20.0, 0.0), Align2::LEFT_CENTER, label, small.clone(), style.text);
        *y += 19.0;
    };
    row(&mut y, &|at| attractor_marker(painter, at, style.attractor), "attractor x*");
    row(
        &mut y,
        &|at| {
            painter.line_segment([at - vec2(9.0, 0.0), at + vec2(9.0, 0.0)], Stroke::new(1.5, style.line));
        },
        "reshaped flow (1+κ) R(φ) f(x)",
    );
    if overlay {
        row(
            &mut y,
            &|at| {
                painter.line_segment(
                    [at - vec2(9.0, 0.0), at + vec2(9.0, 0.0)],
                    Stroke::new(1.5, style.original),
                );
            },
            "original flow f(x)",
        );
    }
    row(
        &mut y,
        &|at| {
            painter.line_segment([at - vec2(9.0, 0.0), at + vec2(9.0, 0.0)], Stroke::new(2.5, style.stroke));
        },
        "raw stroke",
    );
    row(
        &mut y,
        &|at| {
            painter.circle_filled(at - vec2(7.0, 0.0), 3.0, style.selected);
            painter.circle_filled(at, 2.5, style.funnel);
            painter.circle_filled(at + vec2(7.0, 0.0), 2.5, style.rejected);
        },
        "selected / funnel / rejected samples",
    );
    row(
        &mut y,
        &|at| {
            painter.line_segment(
                [at - vec2(9.0, 0.0), at + vec2(9.0, 0.0)],
                Stroke::new(4.0, Color32::from_rgba_unmultiplied(235, 235, 240, 150)),
            );
            painter
                .line_segment([at - vec2(9.0, 0.0), at + vec2(9.0, 0.0)], Stroke::new(2.0, Color32::BLACK));
        },
        "launched trajectory",
    );
    rect
}

/// The attractor's marker.
pub struct Attractor;

impl Layer for Attractor {
    fn paint(&mut self, cx: &PaintCx<'_>) -> bool {
        let a = cx.session.model().attractor();
        if let (Some(&x), Some(&y)) = (a.first(), a.get(1)) {
            attractor_marker(cx.painter, screen_of(cx.to_screen, [x, y]), super::palette::ATTRACTOR);
        }
        false
    }
}
