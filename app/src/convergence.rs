//! The convergence layer: where starts fail to reach the attractor — caught in a cycle, stalled, too
//! slow or diverging — shaded over the canvas, with its own legend box.
//!
//! The work is the core's resumable [`ConvergenceJob`] over cells of [`CELL_PX`] screen points
//! covering the view. Its rollouts run on the render data's [`GridField`] — the exact original
//! dynamics times the modulation interpolated on the render grid, O(1) per evaluation whatever M is —
//! not on the exact GP (O(M) per evaluation): the map shows the field the streamlines show. The
//! horizon is [`ConvergenceParams::horizon_factor`] times the base system's time to reach the
//! attractor from the view's edge ([`base_time_scale`]).
//!
//! Scheduling: a pass is keyed on the render data's rebuild stamp and the visible rectangle; a new key
//! restarts it. Each idle frame advances it by whole rollouts for about [`BUDGET_MS`]; while a stroke is
//! drawn it is paused (no work at all), so the drawing frame pays only for one textured quad. The
//! previous map stays on screen until the next pass finishes (no flicker); the legend shows progress
//! when a pass takes longer than [`PROGRESS_AFTER_MS`].

use egui::emath::RectTransform;
use egui::{
    Align2, Color32, ColorImage, CornerRadius, FontId, Painter, Rect, Stroke, StrokeKind, TextureHandle,
    TextureOptions, pos2, vec2,
};

use gpmds::convergence::{
    CellVerdict, ConvergenceJob, ConvergenceMap, ConvergenceParams, ConvergenceTracker, base_time_scale,
};
use gpmds::dynamics::BaseDynamics;

use super::canvas::screen_of;
use super::layer::{Layer, PaintCx};
use gpmds::clock;
use gpmds::geometry;
use gpmds::interactive::status::ConvergenceStatus;
use gpmds::render::GridField;

/// Side of a cell in screen points.
pub const CELL_PX: f64 = 20.0;
/// RK4 steps per base time scale: coarser than the core's default (the map is judged at cell
/// resolution), which halves the cost of a pass.
const STEPS_PER_SCALE: usize = 60;
/// Most cells per axis.
const MAX_CELLS: usize = 200;
/// Rollout time per idle frame, ms.
pub const BUDGET_MS: f64 = 2.0;
/// A pass running longer than this shows its progress in the legend, ms.
pub const PROGRESS_AFTER_MS: f64 = 300.0;

/// What a pass is computed for: the render data's rebuild stamp and the visible rectangle's bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct PassKey {
    stamp: u64,
    view: [u64; 4],
}

/// Overlay colour of a verdict (premultiplied, translucent); reached cells are not shaded.
pub fn colour(v: CellVerdict) -> Color32 {
    let c = |r, g, b| Color32::from_rgba_unmultiplied(r, g, b, 120);
    match v {
        CellVerdict::Reached => Color32::TRANSPARENT,
        CellVerdict::Cycle => c(168, 85, 255),
        CellVerdict::Stall => c(255, 64, 64),
        CellVerdict::TooSlow => c(255, 196, 40),
        CellVerdict::Diverged => c(40, 215, 255),
    }
}

/// The map as an image, one texel per cell, row-flipped so north is up. O(cells).
fn image(map: &ConvergenceMap) -> ColorImage {
    let (nx, ny) = map.cells();
    let mut pixels = Vec::with_capacity(nx * ny);
    for row in 0..ny {
        let j = ny - 1 - row;
        pixels.extend((0..nx).map(|i| map.verdict(i, j).map_or(Color32::TRANSPARENT, colour)));
    }
    ColorImage::new([nx, ny], pixels)
}

/// The layer: the keyed job, the texture of the map on screen, timings.
#[derive(Default)]
pub struct ConvergenceLayer {
    tracker: ConvergenceTracker<PassKey>,
    texture: Option<(TextureHandle, u64)>,
    started_at: f64,
    work_ms: f64,
    last_pass_ms: Option<f64>,
    last_pass_work_ms: Option<f64>,
    paused: bool,
    budget_ms: Option<f64>,
    error: Option<String>,
}

impl ConvergenceLayer {
    /// A layer spending `ms` of rollouts per idle frame instead of [`BUDGET_MS`] (tests, slow builds).
    pub fn with_budget_ms(ms: f64) -> Self {
        Self { budget_ms: Some(ms), ..Self::default() }
    }

    /// One frame of work: restarts the pass if `stamp` (the render data's rebuild count) or `visible`
    /// changed, then advances it for the frame's budget; nothing while `drawing`. `scale` is screen
    /// points per world unit, `blend_inner` the guards' radius inside which `M = I` (the attractor
    /// ball). Returns whether a pass is still running (the caller keeps frames coming).
    #[allow(clippy::too_many_arguments)]
    pub fn frame(
        &mut self,
        stamp: u64,
        field: &GridField<'_>,
        base: &BaseDynamics,
        visible: geometry::Rect,
        scale: f64,
        blend_inner: f64,
        drawing: bool,
    ) -> bool {
        self.paused = drawing;
        if drawing {
            return false;
        }
        let view = [visible.min()[0], visible.min()[1], visible.max()[0], visible.max()[1]].map(f64::to_bits);
        let key = PassKey { stamp, view };
        if self.tracker.needs(&key) {
            match Self::job(base, visible, scale, blend_inner) {
                Ok(job) => {
                    self.tracker.restart(key, job);
                    self.started_at = clock::now_ms();
                    self.work_ms = 0.0;
                    self.error = None;
                }
                Err(e) => {
                    self.tracker.cancel();
                    self.error = Some(e.to_string());
                    return false;
                }
            }
        }
        let passes = self.tracker.passes();
        let t0 = clock::now_ms();
        let budget = self.budget_ms.unwrap_or(BUDGET_MS);
        let progress = self.tracker.advance(field, |_| clock::now_ms() - t0 < budget);
        let now = clock::now_ms();
        self.work_ms += now - t0;
        if self.tracker.passes() > passes {
            self.last_pass_ms = Some(now - self.started_at);
            self.last_pass_work_ms = Some(self.work_ms);
        }
        progress.is_some_and(|p| !p.finished())
    }

    /// A job over `visible` with cells of about [`CELL_PX`] points.
    fn job(
        base: &BaseDynamics,
        visible: geometry::Rect,
        scale: f64,
        blend_inner: f64,
    ) -> gpmds::Result<ConvergenceJob> {
        let rect = visible;
        let [w, h] = visible.size();
        let cells = |len: f64| ((len * scale / CELL_PX).round() as usize).clamp(1, MAX_CELLS);
        let (nx, ny) = (cells(w), cells(h));
        let cell = (w / nx as f64).max(h / ny as f64);
        let params = ConvergenceParams {
            // Inside blend_inner the flow is the base's, which converges from there; never below a
            // cell's half so a start next to the attractor is not judged on sub-pixel motion.
            attractor_radius: blend_inner.max(0.5 * cell),
            cycle_radius: cell,
            stall_distance: 0.5 * cell,
            steps_per_scale: STEPS_PER_SCALE,
            ..ConvergenceParams::default()
        }
        .check()?;
        let time_scale = base_time_scale(base, &rect, params.get().attractor_radius)?;
        ConvergenceJob::new(rect, nx, ny, time_scale, &params)
    }

    /// The map on screen, if a pass has finished.
    pub fn map(&self) -> Option<&ConvergenceMap> {
        self.tracker.shown().map(|(_, m)| m)
    }

    /// The layer's state for the status report.
    pub fn status(&self) -> ConvergenceStatus {
        let map = self.map();
        ConvergenceStatus {
            counts: map.map(ConvergenceMap::counts).unwrap_or_default(),
            cells: map.map_or(0, |m| m.cells().0 * m.cells().1),
            passes: self.tracker.passes(),
            running: self.tracker.progress().is_some(),
            paused: self.paused,
            progress: self.tracker.progress().map_or(1.0, |p| p.fraction()),
            last_pass_ms: self.last_pass_ms,
            last_pass_work_ms: self.last_pass_work_ms,
            steps: map.map_or(0, ConvergenceMap::steps),
            horizon: map.map_or(0.0, ConvergenceMap::horizon),
        }
    }

    /// Paints the map on screen as a translucent overlay (re-uploaded once per pass, else O(1)).
    pub fn paint(&mut self, ctx: &egui::Context, painter: &Painter, to_screen: &RectTransform) {
        let Some((_, map)) = self.tracker.shown() else { return };
        let pass = self.tracker.passes();
        match &mut self.texture {
            Some((handle, uploaded)) if *uploaded != pass => {
                handle.set(image(map), TextureOptions::NEAREST);
                *uploaded = pass;
            }
            Some(_) => {}
            None => {
                let handle = ctx.load_texture("gpmds-convergence", image(map), TextureOptions::NEAREST);
                self.texture = Some((handle, pass));
            }
        }
        let Some((handle, _)) = &self.texture else { return };
        let (lo, hi) = (map.rect().min(), map.rect().max());
        let rect =
            Rect::from_two_pos(screen_of(to_screen, [lo[0], hi[1]]), screen_of(to_screen, [hi[0], lo[1]]));
        let uv = Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0));
        painter.image(handle.id(), rect, uv, Color32::WHITE);
    }

    /// Paints the legend box with its top-right corner at `top_right`: one row per failing verdict with
    /// its count, the share that reached, and the pass's progress or pause. O(1) shapes.
    pub fn paint_legend(&self, painter: &Painter, top_right: egui::Pos2, background: Color32, text: Color32) {
        let status = self.status();
        let now = clock::now_ms();
        let note = if let Some(e) = &self.error {
            Some(format!("not computed: {e}"))
        } else if status.paused && status.running {
            Some("paused while drawing".to_owned())
        } else if status.running && (now - self.started_at > PROGRESS_AFTER_MS || status.passes == 0) {
            Some(format!("updating… {:.0} %", 100.0 * status.progress))
        } else {
            None
        };
        let rows = 4 + 1 + usize::from(note.is_some());
        let size = vec2(228.0, 48.0 + 17.0 * rows as f32);
        let rect = Rect::from_min_size(top_right - vec2(size.x, 0.0), size);
        painter.rect(
            rect,
            CornerRadius::same(6),
            background,
            Stroke::new(1.0, Color32::from_gray(70)),
            StrokeKind::Inside,
        );
        let left = rect.left() + 10.0;
        let small = FontId::proportional(11.5);
        let horizon = self.map().map_or(3.0, |m| m.horizon() / m.time_scale());
        painter.text(
            pos2(left, rect.top() + 8.0),
            Align2::LEFT_TOP,
            "starts that never reach x*",
            FontId::proportional(12.5),
            text,
        );
        painter.text(
            pos2(left, rect.top() + 25.0),
            Align2::LEFT_TOP,
            format!("within {horizon:.0}× the original flow's time"),
            small.clone(),
            text.gamma_multiply(0.8),
        );
        let total = status.counts.total();
        let mut y = rect.top() + 45.0;
        for v in [CellVerdict::Cycle, CellVerdict::Stall, CellVerdict::TooSlow, CellVerdict::Diverged] {
            let swatch = Rect::from_min_size(pos2(left + 2.0, y + 2.0), vec2(16.0, 11.0));
            painter.rect_filled(swatch, CornerRadius::ZERO, colour(v));
            painter.rect_stroke(
                swatch,
                CornerRadius::ZERO,
                Stroke::new(1.0, colour(v).to_opaque()),
                StrokeKind::Inside,
            );
            let n = status.counts.of(v);
            painter.text(pos2(left + 26.0, y + 7.5), Align2::LEFT_CENTER, describe(v), small.clone(), text);
            painter.text(
                pos2(rect.right() - 10.0, y + 7.5),
                Align2::RIGHT_CENTER,
                n.to_string(),
                small.clone(),
                text,
            );
            y += 17.0;
        }
        let reached = if total == 0 {
            "reached: –".to_owned()
        } else {
            format!(
                "reached (unshaded): {:.1} % of {total}",
                100.0 * status.counts.reached as f64 / total as f64
            )
        };
        painter.text(pos2(left, y + 7.5), Align2::LEFT_CENTER, reached, small.clone(), text);
        y += 17.0;
        if let Some(note) = note {
            painter.text(pos2(left, y + 7.5), Align2::LEFT_CENTER, note, small, text.gamma_multiply(0.8));
        }
    }
}

/// Legend text of a failing verdict.
fn describe(v: CellVerdict) -> &'static str {
    match v {
        CellVerdict::Reached => "reached",
        CellVerdict::Cycle => "cycle (closed orbit)",
        CellVerdict::Stall => "stall (at rest, not at x*)",
        CellVerdict::TooSlow => "too slow (still moving)",
        CellVerdict::Diverged => "diverged",
    }
}

impl Layer for ConvergenceLayer {
    fn paint(&mut self, cx: &PaintCx<'_>) -> bool {
        if cx.display.convergence {
            ConvergenceLayer::paint(self, cx.ctx, cx.painter, cx.to_screen);
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reached_cells_are_clear_and_every_failure_has_its_own_colour() {
        assert_eq!(colour(CellVerdict::Reached).a(), 0);
        let failing: Vec<Color32> =
            CellVerdict::ALL.iter().filter(|v| v.fails()).map(|&v| colour(v)).collect();
        assert_eq!(failing.len(), 4);
        for (k, a) in failing.iter().enumerate() {
            assert!(a.a() > 60 && a.a() < 200, "translucent: {a:?}");
            assert!(failing.iter().skip(k + 1).all(|b| b != a));
        }
    }
}
