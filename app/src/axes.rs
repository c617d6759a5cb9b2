//! Grid lines, axis ticks and labels for the canvas.
//!
//! Tick spacing is a "nice" number (1, 2 or 5 times a power of ten) chosen so ticks land roughly
//! [`TARGET_SPACING`] points apart at the current zoom.

use egui::emath::RectTransform;
use egui::{Align2, Color32, FontId, Painter, Rect, Stroke, pos2};

use super::canvas::screen_of;
use super::layer::{Layer, PaintCx};
use gpmds::geometry;

/// Desired distance between ticks, in screen points.
const TARGET_SPACING: f64 = 90.0;

/// Smallest 1-2-5 step `>= raw` (`raw > 0`); `None` for non-finite or non-positive input. O(1).
pub fn nice_step(raw: f64) -> Option<f64> {
    if !(raw.is_finite() && raw > 0.0) {
        return None;
    }
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * mag).find(|s| *s >= raw * (1.0 - 1e-12))?;
    Some(step)
}

/// Tick values `k * step` inside `[lo, hi]`. O((hi - lo) / step), capped at 200 ticks.
pub fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).take(200).map(|k| k as f64 * step).collect()
}

/// Label text for a tick value with enough decimals for `step` (no "-0").
pub fn label(value: f64, step: f64) -> String {
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let text = format!("{value:.decimals$}");
    if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') { "0".into() } else { text }
}

/// Colours of the axes layer.
#[derive(Debug, Clone, Copy)]
pub struct AxesStyle {
    /// Minor grid line colour.
    pub grid: Color32,
    /// The x = 0 and y = 0 lines.
    pub axis: Color32,
    /// Tick label colour.
    pub text: Color32,
}

/// Paints grid lines, the coordinate axes and tick labels along the bottom and left edges.
/// Cost O(number of ticks) shapes.
pub fn paint(
    painter: &Painter,
    rect: Rect,
    visible: geometry::Rect,
    scale: f64,
    to_screen: &RectTransform,
    style: AxesStyle,
) {
    let Some(step) = nice_step(TARGET_SPACING / scale) else {
        return;
    };
    let font = FontId::proportional(11.0);
    for x in ticks(visible.min()[0], visible.max()[0], step) {
        let sx = screen_of(to_screen, [x, 0.0]).x;
        let colour = if x == 0.0 { style.axis } else { style.grid };
        painter.line_segment([pos2(sx, rect.top()), pos2(sx, rect.bottom())], Stroke::new(1.0, colour));
        painter.text(
            pos2(sx + 3.0, rect.bottom() - 3.0),
            Align2::LEFT_BOTTOM,
            label(x, step),
            font.clone(),
            style.text,
        );
    }
    for y in ticks(visible.min()[1], visible.max()[1], step) {
        let sy = screen_of(to_screen, [0.0, y]).y;
        let colour = if y == 0.0 { style.axis } else { style.grid };
        painter.line_segment([pos2(rect.left(), sy), pos2(rect.right(), sy)], Stroke::new(1.0, colour));
        painter.text(
            pos2(rect.left() + 4.0, sy - 2.0),
            Align2::LEFT_BOTTOM,
            label(y, step),
            font.clone(),
            style.text,
        );
    }
}

/// The grid, axes and tick labels (when [`super::controls::DisplaySettings::axes`] is on).
pub struct Axes;

impl Layer for Axes {
    fn paint(&mut self, cx: &PaintCx<'_>) -> bool {
        if cx.display.axes {
            use super::palette::{AXIS, GRID, TEXT};
            let style = AxesStyle { grid: GRID, axis: AXIS, text: TEXT };
            paint(cx.painter, cx.rect, cx.visible, cx.scale, cx.to_screen, style);
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_one_two_five() {
        assert_eq!(nice_step(0.7), Some(1.0));
        assert_eq!(nice_step(1.0), Some(1.0));
        assert_eq!(nice_step(1.3), Some(2.0));
        assert_eq!(nice_step(0.031), Some(0.05));
        assert_eq!(nice_step(420.0), Some(500.0));
        assert_eq!(nice_step(0.0), None);
        assert_eq!(nice_step(f64::NAN), None);
    }

    #[test]
    fn ticks_and_labels() {
        assert_eq!(ticks(-1.1, 1.9, 0.5), vec![-1.0, -0.5, 0.0, 0.5, 1.0, 1.5]);
        assert_eq!(label(0.5, 0.5), "0.5");
        assert_eq!(label(2.0, 1.0), "2");
        assert_eq!(label(-0.0, 0.1), "0");
        assert_eq!(label(0.05, 0.05), "0.05");
    }
}
