//! Pointer input of the 3-D view: orbit, pan, zoom (wheel and pinch), strokes on the drawing plane,
//! launches, and the hovered sample.

use egui::{Modifiers, PointerButton, Pos2, Rect, Response, Ui};
use glam::{DVec2, DVec3};

use super::{Space, vec3};
use crate::AppError;

/// Radians of orbit per point dragged.
const ORBIT_PER_POINT: f64 = 0.008;
/// Zoom per point of wheel scroll: `exp(scroll * ZOOM_PER_POINT)`.
const ZOOM_PER_POINT: f64 = 0.0015;
/// Hover radius around a sample (points).
const HOVER_RADIUS: f32 = 12.0;

/// What a primary drag (or one finger) does.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Tool {
    /// Turn the camera around its target.
    #[default]
    Orbit,
    /// Draw a demonstration on the drawing plane.
    Draw,
    /// A click launches a trajectory from the plane; a drag orbits.
    Launch,
}

impl Tool {
    /// `"orbit"`, `"draw"` or `"launch"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Orbit => "orbit",
            Self::Draw => "draw",
            Self::Launch => "launch",
        }
    }
}

/// Input state kept between frames.
#[derive(Debug, Default)]
pub struct InputState {
    /// A stroke is being drawn (the session has it open).
    drawing: bool,
    /// The sample under the pointer (index into the session's points).
    pub hovered: Option<usize>,
}

fn dvec(p: Pos2) -> DVec2 {
    DVec2::new(f64::from(p.x), f64::from(p.y))
}

impl Space {
    /// The world point on the drawing plane under screen point `p` of the view `rect`.
    pub fn plane_point(&self, p: Pos2, rect: Rect) -> Option<DVec3> {
        let (origin, dir) = self.camera.ray(dvec(p), dvec(rect.center()), f64::from(rect.height()));
        self.drawing_plane()?.intersect(origin, dir)
    }

    /// Handles this frame's pointer input over the view `rect` (`response` is its interaction).
    /// Errors (a sample the session refuses) end the stroke and change nothing else.
    pub fn handle_input(&mut self, ui: &Ui, response: &Response, rect: Rect) -> Result<(), AppError> {
        let height = f64::from(rect.height());
        let (multi, scroll, zoom, time, mods) =
            ui.input(|i| (i.multi_touch(), i.smooth_scroll_delta.y, i.zoom_delta(), i.time, i.modifiers));
        if let Some(touch) = multi {
            // Two fingers: pinch zooms, moving pans; a stroke in progress is dropped.
            self.cancel_stroke()?;
            self.camera.zoom(f64::from(touch.zoom_delta));
            self.camera.pan(
                DVec2::new(f64::from(touch.translation_delta.x), f64::from(touch.translation_delta.y)),
                height,
            );
            return Ok(());
        }
        if response.hovered() {
            if scroll != 0.0 {
                self.camera.zoom((f64::from(scroll) * ZOOM_PER_POINT).exp());
            }
            if zoom != 1.0 {
                self.camera.zoom(f64::from(zoom));
            }
        }
        let delta = response.drag_delta();
        let delta = DVec2::new(f64::from(delta.x), f64::from(delta.y));
        let panning = response.dragged_by(PointerButton::Secondary)
            || response.dragged_by(PointerButton::Middle)
            || (response.dragged_by(PointerButton::Primary) && mods.contains(Modifiers::SHIFT));
        if panning {
            self.camera.pan(delta, height);
        } else if response.dragged_by(PointerButton::Primary) {
            match self.tool {
                Tool::Draw => self.stroke_sample(response, rect, time)?,
                Tool::Orbit | Tool::Launch => {
                    self.camera.orbit(-delta.x * ORBIT_PER_POINT, delta.y * ORBIT_PER_POINT)
                }
            }
        }
        if self.input.drawing && !response.dragged_by(PointerButton::Primary) {
            self.input.drawing = false;
            self.session.end_stroke();
        }
        if self.tool == Tool::Launch
            && response.clicked()
            && let Some(start) = response.interact_pointer_pos().and_then(|p| self.plane_point(p, rect))
        {
            self.launch(start);
        }
        self.input.hovered = response.hover_pos().and_then(|p| self.nearest_sample(p, rect));
        Ok(())
    }

    fn stroke_sample(&mut self, response: &Response, rect: Rect, time: f64) -> Result<(), AppError> {
        let Some(x) = response.interact_pointer_pos().and_then(|p| self.plane_point(p, rect)) else {
            return Ok(());
        };
        if !self.input.drawing {
            self.session.begin_stroke()?;
            self.input.drawing = true;
        }
        if let Err(e) = self.session.push_sample(time, &x.to_array()) {
            self.input.drawing = false;
            self.session.end_stroke();
            return Err(e.into());
        }
        Ok(())
    }

    fn cancel_stroke(&mut self) -> Result<(), AppError> {
        if std::mem::take(&mut self.input.drawing) {
            self.take_back_stroke()?;
        }
        Ok(())
    }

    /// The sample nearest to screen point `p` within [`HOVER_RADIUS`], among those since the last clear.
    fn nearest_sample(&self, p: Pos2, rect: Rect) -> Option<usize> {
        let (center, height) = (dvec(rect.center()), f64::from(rect.height()));
        let from = self.session().since_clear().points;
        let p = dvec(p);
        self.session()
            .points()
            .iter()
            .enumerate()
            .skip(from)
            .filter_map(|(i, r)| {
                let s = self.camera.project(vec3(&r.x)?, center, height)?;
                Some((i, s.screen.distance(p)))
            })
            .filter(|(_, d)| *d <= f64::from(HOVER_RADIUS))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }
}
