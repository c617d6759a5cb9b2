//! Training data on the canvas: samples the GP took (magenta), samples it rejected (grey), picking the
//! nearest one under the pointer, and the hover read-out of its J1 / J2 and the reason.

use egui::emath::RectTransform;
use egui::{Color32, FontId, Painter, Pos2, Rect, Shape, Stroke, vec2};

use crate::session::PointRecord;

use super::canvas::screen_of;

/// Point colours.
#[derive(Debug, Clone, Copy)]
pub struct PointStyle {
    /// In the GP.
    pub selected: Color32,
    /// Rejected by the criterion or a guard.
    pub rejected: Color32,
}

fn at(rec: &PointRecord) -> [f64; 2] {
    [rec.x.first().copied().unwrap_or(0.0), rec.x.get(1).copied().unwrap_or(0.0)]
}

/// Points from index `from` on that are shown: in the GP, or rejected (accepted points that were
/// pruned, deleted or cleared are no longer shown).
fn shown(rec: &PointRecord) -> bool {
    rec.gp_index.is_some() || !rec.decision.accepted
}

/// Paints the points from index `from`; `picked` gets a ring. O(points).
pub fn paint(
    painter: &Painter,
    points: &[PointRecord],
    from: usize,
    picked: Option<usize>,
    to_screen: &RectTransform,
    style: PointStyle,
) {
    let mut shapes = Vec::new();
    let clip = painter.clip_rect().expand(4.0);
    for rec in points.iter().skip(from).filter(|r| shown(r) && r.gp_index.is_none()) {
        let p = screen_of(to_screen, at(rec));
        if clip.contains(p) {
            shapes.push(Shape::circle_filled(p, 1.5, style.rejected));
        }
    }
    for rec in points.iter().skip(from).filter(|r| r.gp_index.is_some()) {
        let p = screen_of(to_screen, at(rec));
        if clip.contains(p) {
            shapes.push(Shape::circle_filled(p, 3.0, style.selected));
        }
    }
    if let Some(rec) = picked.and_then(|i| points.get(i)) {
        let p = screen_of(to_screen, at(rec));
        shapes.push(Shape::circle_stroke(p, 7.0, Stroke::new(2.0, Color32::WHITE)));
    }
    painter.extend(shapes);
}

/// Index of the shown point nearest to screen position `p` within `radius` points. O(points).
pub fn nearest(
    points: &[PointRecord],
    from: usize,
    p: Pos2,
    to_screen: &RectTransform,
    radius: f32,
) -> Option<usize> {
    points
        .iter()
        .enumerate()
        .skip(from)
        .filter(|(_, r)| shown(r))
        .map(|(i, r)| (i, screen_of(to_screen, at(r)).distance(p)))
        .filter(|(_, d)| *d <= radius)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

/// The read-out for one point next to the pointer at `p`, kept inside `canvas`.
pub fn tooltip(painter: &Painter, canvas: Rect, p: Pos2, rec: &PointRecord, bg: Color32, text: Color32) {
    let num = |v: f64, f: &dyn Fn(f64) -> String| if v.is_finite() { f(v) } else { "–".to_owned() };
    let state = match rec.gp_index {
        Some(i) => format!("in the GP (row {i}); Delete removes it after a click"),
        None => "not in the GP".to_owned(),
    };
    let lines = format!(
        "{}\nJ1 (speed error) = {}\nJ2 (angle error) = {}\n{}",
        rec.decision.reason.describe(),
        num(rec.decision.j1, &|v| format!("{v:.3}")),
        num(rec.decision.j2, &|v| format!("{:.1}°", v.to_degrees())),
        state
    );
    let galley = painter.layout_no_wrap(lines, FontId::proportional(12.0), text);
    let size = galley.size() + vec2(14.0, 10.0);
    let mut min = p + vec2(14.0, 14.0);
    if min.x + size.x > canvas.right() {
        min.x = p.x - 14.0 - size.x;
    }
    if min.y + size.y > canvas.bottom() {
        min.y = p.y - 14.0 - size.y;
    }
    let r = Rect::from_min_size(min, size);
    painter.rect(r, 5.0, bg, Stroke::new(1.0, Color32::from_gray(90)), egui::StrokeKind::Inside);
    painter.galley(r.min + vec2(7.0, 5.0), galley, text);
}
