//! Painting streamlines (the render data's, see [`gpmds::render`]) as polylines with arrowheads.

use egui::emath::RectTransform;
use egui::{Color32, Painter, Pos2, Shape, Stroke, Vec2};
use gpmds::field::Streamline;

use super::canvas::screen_of;
use super::layer::{Layer, PaintCx};

/// How streamlines are stroked.
#[derive(Debug, Clone, Copy)]
pub struct LineStyle {
    /// Width in points.
    pub width: f32,
    /// Colour.
    pub colour: Color32,
    /// Arrowheads every so many points (`None`: none).
    pub arrows: Option<usize>,
}

/// Paints streamlines as polylines with optional arrowheads. O(total points).
pub fn paint_streamlines(
    painter: &Painter,
    lines: &[Streamline],
    to_screen: &RectTransform,
    style: LineStyle,
) {
    let mut shapes = Vec::with_capacity(lines.len() * 2);
    for line in lines {
        let screen: Vec<Pos2> = line.points.iter().map(|p| screen_of(to_screen, *p)).collect();
        if let Some(every) = style.arrows
            && screen.len() > every / 2 + 1
        {
            let mut i = every / 2;
            while i + 1 < screen.len() {
                let d = screen[i + 1] - screen[i];
                if d.length() > 0.1 {
                    shapes.push(arrowhead(screen[i], d.normalized(), 2.0 + 1.6 * style.width, style.colour));
                }
                i += every;
            }
        }
        shapes.push(Shape::line(screen, Stroke::new(style.width, style.colour)));
    }
    painter.extend(shapes);
}

/// A filled triangle with its tip `size` ahead of `at` along unit `dir`.
fn arrowhead(at: Pos2, dir: Vec2, size: f32, colour: Color32) -> Shape {
    let n = dir.rot90();
    let tip = at + dir * size;
    let back = at - dir * size;
    Shape::convex_polygon(vec![tip, back + n * size * 0.75, back - n * size * 0.75], colour, Stroke::NONE)
}

/// The original dynamics' streamlines, faint (when the overlay is on).
pub struct BaseFlow;

impl Layer for BaseFlow {
    fn paint(&mut self, cx: &PaintCx<'_>) -> bool {
        if cx.display.original_overlay {
            let style = LineStyle { width: 1.0, colour: super::palette::ORIGINAL, arrows: None };
            paint_streamlines(cx.painter, cx.base_lines, cx.to_screen, style);
        }
        false
    }
}

/// The reshaped flow's streamlines, with arrowheads if asked for.
pub struct Flow;

impl Layer for Flow {
    fn paint(&mut self, cx: &PaintCx<'_>) -> bool {
        let d = cx.display;
        let arrows = d.arrows.then(|| (4.0 * d.spacing_px / (0.25 * d.spacing_px)) as usize);
        let style = LineStyle { width: d.line_width, colour: super::palette::LINE, arrows };
        paint_streamlines(cx.painter, &cx.data.lines, cx.to_screen, style);
        false
    }
}
