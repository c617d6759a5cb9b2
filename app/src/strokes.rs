//! The drawn strokes (raw pen samples since the last clear, and the one being drawn).

use egui::emath::RectTransform;
use egui::{Color32, Pos2, Shape, Stroke};

use super::canvas::screen_of;
use super::convert;
use super::layer::{Layer, PaintCx};
use super::palette;
use gpmds::session::PenStroke;

/// The strokes layer.
pub struct Strokes;

impl Layer for Strokes {
    fn paint(&mut self, cx: &PaintCx<'_>) -> bool {
        let shown = cx.session.strokes().get(cx.session.since_clear().strokes..).unwrap_or_default();
        for stroke in shown.iter().chain(cx.session.active_stroke()) {
            paint_stroke(cx.painter, stroke, cx.to_screen);
        }
        false
    }
}

/// A raw demonstration: green line with a soft glow.
pub fn paint_stroke(painter: &egui::Painter, stroke: &PenStroke, to_screen: &RectTransform) {
    let pts: Vec<Pos2> =
        stroke.samples.iter().filter_map(|s| Some(screen_of(to_screen, convert::planar(&s.x)?))).collect();
    if pts.len() >= 2 {
        painter.add(Shape::line(pts.clone(), Stroke::new(7.0, palette::RAW.gamma_multiply(0.18))));
        painter.add(Shape::line(pts.clone(), Stroke::new(2.2, palette::RAW)));
    }
    if let Some(first) = pts.first() {
        painter.circle(*first, 4.0, Color32::from_black_alpha(180), Stroke::new(1.5, palette::RAW));
    }
}
