//! Painting the 3-D view through egui: every primitive (trajectory segment, surface triangle, sample,
//! axis) is projected by the camera, sorted far to near, and emitted into one [`egui::Mesh`], so
//! nearer lines are drawn over farther ones and the translucent surface blends in depth order.
//! Depth cue: colours fade toward the background with distance. Cost per frame: O(P log P) for P
//! primitives (a few thousand; the surface slice is cached on the mesh revision and the slice).

use egui::{Align2, Color32, FontId, Mesh, Painter, Pos2, Rect, Stroke, pos2, vec2};
use glam::{DVec2, DVec3};
use gpmds::scene3d::camera::OrbitCamera;
use gpmds::surface::TriMesh;

use super::{Slice, Space, Tool, along_axis, vec3};
use crate::palette;

/// Tube radius of trajectories and size of samples (world units), drawn at least this many points.
const TUBE: f64 = 0.008;
const DOT: f64 = 0.012;
const MIN_WIDTH: f32 = 1.0;
/// Colour of trajectories that never enter the reshaped region (the seed draws them black; on the
/// dark canvas they are a muted grey).
const UNTOUCHED: Color32 = Color32::from_rgb(112, 118, 130);
const SURFACE: [u8; 3] = [178, 184, 196];
const SURFACE_ALPHA: f32 = 0.22;
const STROKE: Color32 = Color32::from_rgb(250, 240, 170);
const PLANE: Color32 = Color32::from_rgba_premultiplied(60, 58, 30, 90);
const SLICE: Color32 = Color32::from_rgba_premultiplied(30, 70, 80, 120);
const AXIS_COLOURS: [Color32; 3] =
    [Color32::from_rgb(220, 90, 90), Color32::from_rgb(110, 200, 110), Color32::from_rgb(100, 140, 235)];

/// One primitive on screen, with its depth.
#[derive(Debug, Clone, Copy)]
enum Shape {
    Segment { a: Pos2, b: Pos2, width: f32, colour: Color32 },
    Triangle { p: [Pos2; 3], colour: Color32 },
    Dot { c: Pos2, r: f32, colour: Color32 },
}

/// What painting keeps between frames.
#[derive(Default)]
pub struct PaintCache {
    /// The sliced surface for (mesh revision, slice, slice normal), if slicing is on.
    sliced: Option<(u64, Slice, DVec3, TriMesh)>,
    shapes: Vec<(f32, Shape)>,
    /// Last frame's counts (for the status).
    pub drawn_triangles: usize,
    pub primitives: usize,
}

/// Projection of world points into the view with the depth fade.
#[derive(Debug, Clone, Copy)]
struct Projector {
    camera: OrbitCamera,
    center: DVec2,
    height: f64,
    focal: f64,
    near: f64,
    far: f64,
}

impl Projector {
    fn new(camera: OrbitCamera, rect: Rect, bounds: ([f64; 3], [f64; 3])) -> Self {
        let radius = 0.5 * (DVec3::from_array(bounds.1) - DVec3::from_array(bounds.0)).length();
        let dist = camera.distance();
        let height = f64::from(rect.height());
        Self {
            camera,
            center: DVec2::new(f64::from(rect.center().x), f64::from(rect.center().y)),
            height,
            focal: camera.focal(height),
            near: (dist - radius).max(0.0),
            far: dist + radius,
        }
    }

    fn at(&self, p: DVec3) -> Option<(Pos2, f64)> {
        let s = self.camera.project(p, self.center, self.height)?;
        Some((pos2(s.screen.x as f32, s.screen.y as f32), s.depth))
    }

    /// Points on screen of `world` units at `depth`, at least [`MIN_WIDTH`].
    fn size(&self, world: f64, depth: f64) -> f32 {
        ((self.focal * world / depth) as f32).max(MIN_WIDTH)
    }

    /// `colour` faded toward the background by depth (the far side of the box: 60% background).
    fn fade(&self, colour: Color32, depth: f64) -> Color32 {
        let t = ((depth - self.near) / (self.far - self.near).max(1e-9)).clamp(0.0, 1.0) as f32;
        let faded = colour.lerp_to_gamma(palette::BACKGROUND, 0.6 * t);
        Color32::from_rgba_premultiplied(faded.r(), faded.g(), faded.b(), colour.a())
    }

    /// A segment of `world` width from `a` to `b` (skipped if either end is behind the eye).
    fn segment(&self, a: DVec3, b: DVec3, world: f64, colour: Color32, out: &mut Vec<(f32, Shape)>) {
        if let (Some(pa), Some(pb)) = (self.at(a), self.at(b)) {
            let depth = 0.5 * (pa.1 + pb.1);
            let width = self.size(world, depth);
            out.push((
                depth as f32,
                Shape::Segment { a: pa.0, b: pb.0, width, colour: self.fade(colour, depth) },
            ));
        }
    }

    fn dot(&self, p: DVec3, world: f64, colour: Color32, out: &mut Vec<(f32, Shape)>) {
        if let Some((c, depth)) = self.at(p) {
            let r = self.size(world, depth).max(1.5);
            out.push((depth as f32, Shape::Dot { c, r, colour: self.fade(colour, depth) }));
        }
    }

    fn polyline(&self, points: &[DVec3], world: f64, colour: Color32, out: &mut Vec<(f32, Shape)>) {
        for w in points.windows(2) {
            self.segment(w[0], w[1], world, colour, out);
        }
    }
}

impl Space {
    /// Paints the scene into `painter` over `rect`.
    pub fn paint(&mut self, painter: &Painter, rect: Rect) {
        let mut shapes = std::mem::take(&mut self.paint.shapes);
        shapes.clear();
        let proj = Projector::new(self.camera, rect, self.bounds);
        self.axes(&proj, &mut shapes);
        self.planes(&proj, &mut shapes);
        let reshaped = self.scene.trajectories().iter().filter(|t| t.reshaped).count().max(1);
        let mut hue = 0;
        for t in self.scene.trajectories() {
            let colour = if t.reshaped {
                hue += 1;
                trajectory_colour(hue - 1, reshaped)
            } else {
                UNTOUCHED
            };
            proj.polyline(&t.points, TUBE, colour, &mut shapes);
        }
        self.samples(&proj, &mut shapes);
        if let Some(stroke) = self.session().active_stroke() {
            let points: Vec<DVec3> = stroke.samples.iter().filter_map(|s| vec3(&s.x)).collect();
            proj.polyline(&points, 0.6 * TUBE, STROKE, &mut shapes);
        }
        let triangles = if self.show_surface {
            self.update_slice();
            let mesh = match (&self.paint.sliced, self.slice.on) {
                (Some((_, _, _, m)), true) => m,
                _ => self.scene.mesh(),
            };
            surface_shapes(&proj, mesh, &mut shapes)
        } else {
            0
        };
        shapes.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut mesh = Mesh::default();
        for (_, s) in &shapes {
            emit(&mut mesh, *s);
        }
        painter.add(mesh);
        self.paint.drawn_triangles = triangles;
        self.paint.primitives = shapes.len();
        self.paint.shapes = shapes;
        self.paint_labels(painter, rect, &proj);
    }

    /// Keeps the cached slice of the surface in step with the mesh and the slice settings.
    fn update_slice(&mut self) {
        if !self.slice.on {
            return;
        }
        let key = (self.scene.mesh_revision(), self.slice);
        let (point, normal) = slice_plane(self.slice, self.bounds, self.camera.eye());
        if self.paint.sliced.as_ref().is_none_or(|(r, s, n, _)| (*r, *s, *n) != (key.0, key.1, normal)) {
            self.paint.sliced = Some((key.0, key.1, normal, self.scene.mesh().clipped(point, normal)));
        }
    }

    /// Axes from the attractor and a faint ground grid through it.
    fn axes(&self, proj: &Projector, out: &mut Vec<(f32, Shape)>) {
        let origin = self.attractor();
        let length = self.axis_length();
        for (k, colour) in AXIS_COLOURS.iter().enumerate() {
            proj.segment(origin, origin + length * DVec3::AXES[k], 0.5 * TUBE, *colour, out);
        }
        let (lo, hi) = (DVec3::from_array(self.bounds.0), DVec3::from_array(self.bounds.1));
        let lines = 8;
        for i in 0..=lines {
            let f = f64::from(i) / f64::from(lines);
            let x = lo.x + f * (hi.x - lo.x);
            let y = lo.y + f * (hi.y - lo.y);
            proj.segment(
                DVec3::new(x, lo.y, origin.z),
                DVec3::new(x, hi.y, origin.z),
                0.0,
                palette::GRID,
                out,
            );
            proj.segment(
                DVec3::new(lo.x, y, origin.z),
                DVec3::new(hi.x, y, origin.z),
                0.0,
                palette::GRID,
                out,
            );
        }
    }

    /// The drawing plane's outline (Draw and Launch) and the slicing plane's (when slicing).
    fn planes(&self, proj: &Projector, out: &mut Vec<(f32, Shape)>) {
        let half = 0.5 * (DVec3::from_array(self.bounds.1) - DVec3::from_array(self.bounds.0)).max_element();
        if self.tool != Tool::Orbit
            && let Some(plane) = self.drawing_plane()
        {
            square(proj, plane.point, plane.normal, half, PLANE, out);
        }
        if self.slice.on && self.show_surface {
            let (point, normal) = slice_plane(self.slice, self.bounds, self.camera.eye());
            let centre = 0.5 * (DVec3::from_array(self.bounds.0) + DVec3::from_array(self.bounds.1));
            let point = centre + (point - centre).dot(normal) * normal;
            square(proj, point, normal, half, SLICE, out);
        }
    }

    /// The samples since the last clear: collected green, selected magenta.
    fn samples(&self, proj: &Projector, out: &mut Vec<(f32, Shape)>) {
        let from = self.session().since_clear().points;
        for rec in self.session().points().iter().skip(from) {
            let Some(p) = vec3(&rec.x) else { continue };
            if rec.gp_index.is_some() {
                proj.dot(p, DOT, palette::SELECTED, out);
            } else {
                proj.dot(p, 0.5 * DOT, palette::RAW, out);
            }
        }
    }

    /// Axis letters, the attractor, the hovered sample's read-out and the legend (over the mesh).
    fn paint_labels(&self, painter: &Painter, rect: Rect, proj: &Projector) {
        let origin = self.attractor();
        let length = self.axis_length();
        for (k, colour) in AXIS_COLOURS.iter().enumerate() {
            if let Some((at, _)) = proj.at(origin + length * 1.1 * DVec3::AXES[k]) {
                painter.text(
                    at,
                    Align2::CENTER_CENTER,
                    ["x", "y", "z"][k],
                    FontId::proportional(13.0),
                    *colour,
                );
            }
        }
        if let Some((at, _)) = proj.at(origin) {
            painter.circle(at, 5.0, palette::ATTRACTOR, Stroke::new(1.5, Color32::WHITE));
        }
        if let Some(rec) = self.input.hovered.and_then(|i| self.session().points().get(i))
            && let Some((at, _)) = vec3(&rec.x).and_then(|p| proj.at(p))
        {
            crate::training::tooltip(painter, rect, at, rec, palette::LEGEND_BG, palette::TEXT);
        }
        let legend = "coloured: reshaped trajectories   grey: untouched\n\
                      green: collected   magenta: selected\n\
                      grey surface: GP variance = 0.5 sigma_f^2 (inside: altered)";
        painter.text(
            rect.left_bottom() + vec2(10.0, -10.0),
            Align2::LEFT_BOTTOM,
            legend,
            FontId::proportional(11.0),
            palette::TEXT,
        );
    }

    fn axis_length(&self) -> f64 {
        0.35 * (DVec3::from_array(self.bounds.1) - DVec3::from_array(self.bounds.0)).max_element()
    }
}

/// Reshaped trajectory `k` of `n`: hues from orange through yellow-green to cyan.
fn trajectory_colour(k: usize, n: usize) -> Color32 {
    let h = 0.02 + 0.5 * k as f32 / n.max(1) as f32;
    egui::ecolor::Hsva::new(h, 0.75, 1.0, 1.0).into()
}

/// The outline of a square of half-side `half` centred on `point` in the plane with `normal`, its
/// sides along the camera's right and up where the plane faces the camera, else along world axes.
fn square(
    proj: &Projector,
    point: DVec3,
    normal: DVec3,
    half: f64,
    colour: Color32,
    out: &mut Vec<(f32, Shape)>,
) {
    let (right, up, forward) = proj.camera.frame();
    let (u, v) = if normal.dot(forward).abs() > 1.0 - 1e-9 {
        (right, up)
    } else {
        let axis = normal.abs().max_position();
        (DVec3::AXES[(axis + 1) % 3], DVec3::AXES[(axis + 2) % 3])
    };
    let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0)]
        .map(|(a, b)| point + half * (a * u + b * v));
    proj.polyline(&corners, 0.0, colour, out);
}

/// The surface's triangles as shapes, lit by the view direction; returns how many.
fn surface_shapes(proj: &Projector, mesh: &TriMesh, out: &mut Vec<(f32, Shape)>) -> usize {
    let (_, _, forward) = proj.camera.frame();
    let mut count = 0;
    for tri in &mesh.triangles {
        let [a, b, c] = tri.map(|i| i as usize);
        let (Some(pa), Some(pb), Some(pc)) =
            (mesh.positions.get(a), mesh.positions.get(b), mesh.positions.get(c))
        else {
            continue;
        };
        let (Some(sa), Some(sb), Some(sc)) = (proj.at(*pa), proj.at(*pb), proj.at(*pc)) else { continue };
        let n =
            [a, b, c].iter().filter_map(|&i| mesh.normals.get(i)).copied().sum::<DVec3>().normalize_or_zero();
        let light = 0.35 + 0.65 * n.dot(forward).abs() as f32;
        let depth = (sa.1 + sb.1 + sc.1) / 3.0;
        let [r, g, bl] = SURFACE.map(|v| (f32::from(v) * light) as u8);
        let colour = proj.fade(Color32::from_rgb(r, g, bl), depth).gamma_multiply(SURFACE_ALPHA);
        out.push((depth as f32, Shape::Triangle { p: [sa.0, sb.0, sc.0], colour }));
        count += 1;
    }
    count
}

/// Appends `shape`'s triangles to `mesh` (segments as quads, dots as octagons).
fn emit(mesh: &mut Mesh, shape: Shape) {
    match shape {
        Shape::Segment { a, b, width, colour } => {
            let d = b - a;
            let len = d.length();
            if len < 1e-3 {
                return;
            }
            let n = vec2(-d.y, d.x) * (0.5 * width / len);
            let i = mesh.vertices.len() as u32;
            for p in [a + n, a - n, b - n, b + n] {
                mesh.colored_vertex(p, colour);
            }
            mesh.add_triangle(i, i + 1, i + 2);
            mesh.add_triangle(i, i + 2, i + 3);
        }
        Shape::Triangle { p, colour } => {
            let i = mesh.vertices.len() as u32;
            for q in p {
                mesh.colored_vertex(q, colour);
            }
            mesh.add_triangle(i, i + 1, i + 2);
        }
        Shape::Dot { c, r, colour } => {
            let i = mesh.vertices.len() as u32;
            mesh.colored_vertex(c, colour);
            for k in 0..8 {
                let a = std::f32::consts::TAU * k as f32 / 8.0;
                mesh.colored_vertex(c + r * vec2(a.cos(), a.sin()), colour);
            }
            for k in 0..8 {
                mesh.add_triangle(i, i + 1 + k, i + 1 + (k + 1) % 8);
            }
        }
    }
}

/// The slicing plane of `slice` over `bounds` (point, normal), the normal toward the `eye`: the
/// surface is kept on the far side of the plane, so the cut opens it toward the camera.
fn slice_plane(slice: Slice, bounds: ([f64; 3], [f64; 3]), eye: DVec3) -> (DVec3, DVec3) {
    let axis = slice.axis.min(2);
    let mut point = DVec3::from_array(bounds.0);
    point[axis] = along_axis(bounds, axis, slice.at);
    let normal = DVec3::AXES[axis];
    (point, if (eye - point).dot(normal) < 0.0 { -normal } else { normal })
}
