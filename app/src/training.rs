//! Training data on the canvas: samples the GP took (magenta), samples it rejected (grey), picking the
//! nearest one under the pointer, and the hover read-out of its J1 / J2 and the reason.

use egui::emath::RectTransform;
use egui::{
    Color32, ColorImage, Context, FontId, Mesh, Painter, Pos2, Rect, Shape, Stroke, TextureHandle, TextureId,
    TextureOptions, pos2, vec2,
};

use gpmds::session::{PointRecord, Session};

use super::canvas::screen_of;
use super::layer::{Layer, PaintCx};

/// Point colours.
#[derive(Debug, Clone, Copy)]
pub struct PointStyle {
    /// In the GP.
    pub selected: Color32,
    /// Rejected by the criterion or a guard.
    pub rejected: Color32,
    /// Funnel rows (virtual samples).
    pub funnel: Color32,
}

fn at(rec: &PointRecord) -> [f64; 2] {
    [rec.x.first().copied().unwrap_or(0.0), rec.x.get(1).copied().unwrap_or(0.0)]
}

/// Points from index `from` on that are shown: in the GP, or rejected (accepted points that were
/// pruned, deleted or cleared are no longer shown).
fn shown(rec: &PointRecord) -> bool {
    rec.gp_index.is_some() || !rec.decision.accepted
}

/// Paints the session's points since its last clear, and the model's funnel rows (smaller, paler:
/// virtual samples with no point of their own); `picked` gets a ring. O(points + M).
pub fn paint(
    painter: &Painter,
    session: &Session,
    picked: Option<usize>,
    to_screen: &RectTransform,
    style: PointStyle,
    sprite: TextureId,
) {
    let (points, model, from) = (session.points(), session.model(), session.since_clear().points);
    // One textured quad per point (4 vertices) instead of a tessellated anti-aliased circle (~16-32
    // vertices): thousands of points stay cheap to tessellate and upload every frame.
    let mut mesh = Mesh::with_texture(sprite);
    // Room for every point up front: growing a mesh of thousands of quads vertex by vertex reallocates
    // and copies it several times a frame.
    let n = points.len().saturating_sub(from);
    mesh.reserve_vertices(4 * n);
    mesh.reserve_triangles(2 * n);
    let clip = painter.clip_rect().expand(4.0);
    let uv = Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0));
    let mut dot = |x: [f64; 2], radius: f32, colour: Color32| {
        let p = screen_of(to_screen, x);
        if clip.contains(p) {
            mesh.add_rect_with_uv(Rect::from_center_size(p, vec2(2.0, 2.0) * (radius + 0.5)), uv, colour);
        }
    };
    for rec in points.iter().skip(from).filter(|r| shown(r) && r.gp_index.is_none()) {
        dot(at(rec), 1.5, style.rejected);
    }
    for i in (0..model.len()).filter(|&i| model.is_funnel_row(i)) {
        let x = model.training_point(i).0;
        dot([x[0], x.get(1).copied().unwrap_or(0.0)], 2.0, style.funnel);
    }
    for rec in points.iter().skip(from).filter(|r| r.gp_index.is_some()) {
        dot(at(rec), 3.0, style.selected);
    }
    painter.add(Shape::mesh(mesh));
    if let Some(rec) = picked.and_then(|i| points.get(i)) {
        let p = screen_of(to_screen, at(rec));
        painter.add(Shape::circle_stroke(p, 7.0, Stroke::new(2.0, Color32::WHITE)));
    }
}

/// A white disc with an anti-aliased rim on a transparent square, the sprite [`paint`] draws points
/// with (tinted by the vertex colour). Loaded once per context.
#[derive(Default)]
pub struct DiscSprite {
    handle: Option<TextureHandle>,
}

impl DiscSprite {
    /// Sprite side in texels; the disc's radius is half of it minus the one-texel rim.
    const SIZE: usize = 32;

    /// The texture, loaded on first use.
    pub fn id(&mut self, ctx: &Context) -> TextureId {
        self.handle
            .get_or_insert_with(|| {
                let r = Self::SIZE as f32 / 2.0;
                let image = ColorImage::from_rgba_unmultiplied(
                    [Self::SIZE, Self::SIZE],
                    &(0..Self::SIZE * Self::SIZE)
                        .flat_map(|k| {
                            let (x, y) =
                                ((k % Self::SIZE) as f32 + 0.5 - r, (k / Self::SIZE) as f32 + 0.5 - r);
                            let coverage = (r - (x * x + y * y).sqrt()).clamp(0.0, 1.0);
                            [255, 255, 255, (255.0 * coverage) as u8]
                        })
                        .collect::<Vec<u8>>(),
                );
                ctx.load_texture("gpmds-point", image, TextureOptions::LINEAR)
            })
            .id()
    }
}

impl std::fmt::Debug for DiscSprite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DiscSprite").field("loaded", &self.handle.is_some()).finish()
    }
}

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

/// The training points (selected and rejected, since the last clear), drawn with this sprite.
impl Layer for DiscSprite {
    fn paint(&mut self, cx: &PaintCx<'_>) -> bool {
        if cx.display.points {
            use super::palette::{FUNNEL, REJECTED, SELECTED};
            let style = PointStyle { selected: SELECTED, rejected: REJECTED, funnel: FUNNEL };
            let sprite = self.id(cx.ctx);
            paint(cx.painter, cx.session, cx.picked, cx.to_screen, style, sprite);
        }
        false
    }
}
