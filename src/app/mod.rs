//! The interactive app (egui/eframe): a side panel of controls and a central canvas showing the flow,
//! the attractor and the demonstrations.
//!
//! Data flows one way per frame: input -> (strokes, settings) -> render data (cached on the revision)
//! -> painter. This is the only module tree, besides `src/main.rs`, that names egui.

mod axes;
pub mod canvas;
mod colormap;
pub mod controls;
mod convert;
mod legend;
mod render;
pub mod status;
#[cfg(target_arch = "wasm32")]
pub mod web;
// Demonstrations, sharing and SEDS jobs (wt-appio).
pub mod demos;
pub mod seds_job;
pub mod share_io;

use std::cell::RefCell;
use std::rc::Rc;

use crate::dynamics::{BaseDynamics, Dynamics as _};
use egui::emath::RectTransform;
use egui::{Align2, Color32, FontId, Pos2, Shape, Stroke, Ui};

use canvas::{CanvasInteraction, Sample, View, WorldRect, screen_of};
use controls::{Changes, Controls};
use render::{RenderCache, RenderKey};
use status::{FrameTimes, StatusReport};

/// Where the app publishes its [`StatusReport`] after every frame (read by the web entry's JS hook).
pub type StatusSink = Rc<RefCell<StatusReport>>;

/// One demonstration as drawn: samples in world coordinates with time stamps.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CapturedStroke {
    /// Samples in time order.
    pub samples: Vec<Sample>,
}

/// Canvas colours (dark theme).
mod palette {
    use egui::Color32;
    pub const BACKGROUND: Color32 = Color32::from_rgb(18, 20, 26);
    pub const GRID: Color32 = Color32::from_rgb(34, 38, 48);
    pub const AXIS: Color32 = Color32::from_rgb(80, 88, 104);
    pub const TEXT: Color32 = Color32::from_rgb(170, 176, 190);
    pub const STROKE: Color32 = Color32::from_rgb(255, 140, 66);
    pub const ATTRACTOR: Color32 = Color32::from_rgb(255, 82, 110);
    pub const LEGEND_BG: Color32 = Color32::from_rgba_premultiplied(14, 16, 21, 225);
}

/// The gpmds app state.
pub struct GpmdsApp {
    controls: Controls,
    /// `None` only if the settings never built (the canvas then shows no flow).
    base: Option<BaseDynamics>,
    revision: u64,
    view: View,
    needs_fit: bool,
    interaction: CanvasInteraction,
    strokes: Vec<CapturedStroke>,
    current: Option<CapturedStroke>,
    cache: RenderCache,
    times: FrameTimes,
    frames: u64,
    last_error: Option<String>,
    to_screen: Option<RectTransform>,
    status: StatusReport,
    sink: Option<StatusSink>,
}

impl Default for GpmdsApp {
    fn default() -> Self {
        Self::new()
    }
}

impl GpmdsApp {
    /// The app with default settings (linear focus around the origin, no strokes).
    pub fn new() -> Self {
        let controls = Controls::default();
        let (base, last_error) = match controls.base.build() {
            Ok(b) => (Some(b), None),
            Err(e) => (None, Some(e.to_string())),
        };
        Self {
            controls,
            base,
            revision: 1,
            view: View::default(),
            needs_fit: true,
            interaction: CanvasInteraction::default(),
            strokes: Vec::new(),
            current: None,
            cache: RenderCache::default(),
            times: FrameTimes::default(),
            frames: 0,
            last_error,
            to_screen: None,
            status: StatusReport::default(),
            sink: None,
        }
    }

    /// Publishes the status into `sink` after every frame.
    pub fn with_status_sink(mut self, sink: StatusSink) -> Self {
        self.sink = Some(sink);
        self
    }

    /// Style shared by the native and web entries: dark theme.
    pub fn setup_context(ctx: &egui::Context) {
        ctx.set_theme(egui::Theme::Dark);
    }

    /// Finished strokes, oldest first.
    pub fn strokes(&self) -> &[CapturedStroke] {
        &self.strokes
    }

    /// The stroke being drawn, if any.
    pub fn current_stroke(&self) -> Option<&CapturedStroke> {
        self.current.as_ref()
    }

    /// The status as of the last frame.
    pub fn status(&self) -> &StatusReport {
        &self.status
    }

    /// The world point under screen position `p` as of the last frame (`None` before the first).
    pub fn screen_to_world(&self, p: Pos2) -> Option<[f64; 2]> {
        self.to_screen.map(|t| convert::to_world(t.inverse().transform_pos(p)))
    }

    /// The screen position of world point `w` as of the last frame.
    pub fn world_to_screen(&self, w: [f64; 2]) -> Option<Pos2> {
        self.to_screen.map(|t| screen_of(&t, w))
    }

    /// One frame of UI into `ui`. `cpu_usage` is the previous frame's CPU time in seconds (eframe's
    /// `frame.info().cpu_usage`), `None` when unknown.
    pub fn show(&mut self, ui: &mut Ui, cpu_usage: Option<f32>) {
        if let Some(s) = cpu_usage {
            self.times.push(s * 1000.0);
        }
        let status = self.status.clone();
        let changes = egui::Panel::left("controls")
            .resizable(false)
            .exact_size(270.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical()
                    .show(ui, |ui| controls::panel(ui, &mut self.controls, &status))
                    .inner
            })
            .inner;
        self.apply(changes);
        egui::CentralPanel::default().frame(egui::Frame::NONE.fill(palette::BACKGROUND)).show(ui, |ui| {
            self.canvas(ui);
        });
        self.frames += 1;
        self.publish();
    }

    fn apply(&mut self, changes: Changes) {
        if changes.base {
            match self.controls.base.build() {
                Ok(base) => {
                    self.base = Some(base);
                    self.last_error = None;
                }
                Err(e) => self.last_error = Some(e.to_string()),
            }
        }
        if changes.base || changes.display {
            self.revision += 1;
        }
        if changes.undo && self.strokes.pop().is_some() {
            self.revision += 1;
        }
        if changes.clear && !self.strokes.is_empty() {
            self.strokes.clear();
            self.revision += 1;
        }
        self.needs_fit |= changes.fit_view;
    }

    fn canvas(&mut self, ui: &mut Ui) {
        let rect = ui.max_rect();
        if self.needs_fit && rect.width() > 10.0 && rect.height() > 10.0 {
            self.view.fit(rect, self.content_bounds(), 24.0);
            self.needs_fit = false;
        }
        let (_response, input) = self.interaction.handle(ui, rect, &mut self.view);
        if input.stroke_began {
            self.current = Some(CapturedStroke::default());
        }
        if input.stroke_cancelled {
            self.current = None;
        }
        if let Some(cur) = &mut self.current {
            cur.samples.extend_from_slice(&input.samples);
        }
        if input.stroke_ended
            && let Some(done) = self.current.take()
            && done.samples.len() >= 2
        {
            self.strokes.push(done);
            self.revision += 1;
        }

        let to_screen = self.view.to_screen(rect);
        self.to_screen = Some(to_screen);
        let visible = self.view.visible(rect);
        let painter = ui.painter_at(rect);
        let display = self.controls.display;
        if display.axes {
            let style = axes::AxesStyle { grid: palette::GRID, axis: palette::AXIS, text: palette::TEXT };
            axes::paint(&painter, rect, visible, self.view.scale, &to_screen, style);
        }
        let key = RenderKey { revision: self.revision, spacing_px: display.spacing_px };
        let (mut streamlines, mut speed_range) = (0, (0.0, 1.0));
        if let Some(base) = &self.base {
            let data = self.cache.get(key, base, visible, self.view.scale);
            render::paint_streamlines(&painter, data, &to_screen, display.line_width, display.arrows);
            (streamlines, speed_range) = (data.lines.len(), data.speed_range);
        }

        for stroke in self.strokes.iter().chain(self.current.as_ref()) {
            paint_stroke(&painter, stroke, &to_screen);
        }
        if let Some(a) = self.attractor() {
            legend::attractor_marker(&painter, screen_of(&to_screen, a), palette::ATTRACTOR);
        }
        let style = legend::LegendStyle {
            background: palette::LEGEND_BG,
            text: palette::TEXT,
            stroke: palette::STROKE,
            attractor: palette::ATTRACTOR,
        };
        legend::paint(&painter, rect, speed_range, style);
        if let Some(w) = input.hover {
            let text = format!("x = {:.3}   y = {:.3}", w[0], w[1]);
            let galley = painter.layout_no_wrap(text, FontId::monospace(11.0), palette::TEXT);
            let at =
                Align2::RIGHT_BOTTOM.anchor_size(rect.right_bottom() - egui::vec2(12.0, 24.0), galley.size());
            painter.rect_filled(at.expand(4.0), 4.0, palette::LEGEND_BG);
            painter.galley(at.min, galley, palette::TEXT);
        }
        self.status.streamlines = streamlines;
    }

    /// The attractor of the current dynamics.
    fn attractor(&self) -> Option<[f64; 2]> {
        let a = self.base.as_ref()?.attractor();
        Some([*a.first()?, *a.get(1)?])
    }

    /// World box around the attractor (+-1.5) and every stroke sample.
    fn content_bounds(&self) -> WorldRect {
        let a = self.attractor().unwrap_or(self.controls.base.attractor);
        let mut b = WorldRect::from_center_half(a, [1.5, 1.5]);
        for s in self.strokes.iter().flat_map(|s| &s.samples) {
            b = b.union_point(s.x);
        }
        b
    }

    fn publish(&mut self) {
        let collected = self.strokes.iter().chain(self.current.as_ref()).map(|s| s.samples.len()).sum();
        self.status = StatusReport {
            frames: self.frames,
            collected,
            selected: 0,
            rejected: 0,
            strokes: self.strokes.len(),
            revision: self.revision,
            streamlines: self.status.streamlines,
            render_rebuilds: self.cache.rebuilds(),
            frame_cpu_ms_p50: self.times.percentile(0.5),
            frame_cpu_ms_p95: self.times.percentile(0.95),
            last_error: self.last_error.clone(),
        };
        if let Some(sink) = &self.sink
            && let Ok(mut slot) = sink.try_borrow_mut()
        {
            slot.clone_from(&self.status);
        }
    }
}

impl eframe::App for GpmdsApp {
    fn ui(&mut self, ui: &mut Ui, frame: &mut eframe::Frame) {
        self.show(ui, frame.info().cpu_usage);
    }
}

/// A demonstration: glow, line, and sample dots.
fn paint_stroke(painter: &egui::Painter, stroke: &CapturedStroke, to_screen: &RectTransform) {
    let pts: Vec<Pos2> = stroke.samples.iter().map(|s| screen_of(to_screen, s.x)).collect();
    if pts.len() >= 2 {
        painter.add(Shape::line(pts.clone(), Stroke::new(6.0, palette::STROKE.gamma_multiply(0.25))));
        painter.add(Shape::line(pts.clone(), Stroke::new(2.5, palette::STROKE)));
    }
    for p in pts.iter().step_by(4) {
        painter.circle_filled(*p, 2.0, Color32::WHITE);
    }
    if let Some(first) = pts.first() {
        painter.circle_stroke(*first, 4.0, Stroke::new(1.5, palette::STROKE));
    }
}
