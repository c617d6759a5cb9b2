//! The canvas: input, picking, the paint layers in order, hover read-outs.

use super::*;

impl GpmdsApp {
    pub(super) fn canvas_ui(&mut self, ui: &mut Ui) {
        let rect = ui.max_rect();
        if self.canvas.needs_fit && rect.width() > 10.0 && rect.height() > 10.0 {
            self.canvas.view.fit(rect, self.content_bounds(), 24.0);
            self.canvas.needs_fit = false;
        }
        let draw =
            self.controls.mode == Mode::Draw && self.probe.bench.as_ref().is_none_or(|b| b.report().done);
        let (response, input) = self.canvas.interaction.handle(ui, rect, &mut self.canvas.view, draw);
        if input.stroke_began {
            self.begin_stroke();
        }
        for s in &input.samples {
            self.feed(*s);
        }
        if input.stroke_cancelled {
            self.cancel_stroke();
        }
        if input.stroke_ended {
            self.layers.hint.seen |= self.end_stroke();
        }
        self.canvas.rect = Some(rect);

        let to_screen = self.canvas.view.to_screen(rect);
        self.canvas.to_screen = Some(to_screen);
        let visible = self.canvas.view.visible(rect);
        let now = ui.input(|i| i.time);
        if let Some(w) = input.long_press {
            self.launch(w, now);
        }
        if response.clicked()
            && !input.press_consumed
            && let Some(p) = response.interact_pointer_pos().or(response.hover_pos())
        {
            let shift = ui.input(|i| i.modifiers.shift);
            let w = convert::to_world(to_screen.inverse().transform_pos(p));
            if self.controls.mode == Mode::Launch || shift {
                self.launch(w, now);
            } else {
                self.doc.picked = self.pick(p, &to_screen);
            }
        }

        let painter = ui.painter_at(rect);
        let display = self.controls.display;
        let shown = self
            .jobs
            .live_params
            .preview()
            .or_else(|| self.jobs.replay.as_ref().and_then(RunningReplay::preview))
            .unwrap_or(self.doc.session.model());
        let key = FieldKey {
            epoch: self.doc.epoch,
            revision: shown.revision(),
            spacing_px: display.spacing_px,
            coarse: self.doc.session.stroke_active() || self.jobs.live_params.is_running(),
        };
        let scale = self.canvas.view.scale;
        let Layers { cache, heat, convergence, point_sprite, particles, trajectories, .. } = &mut self.layers;
        if display.original_overlay {
            let base = self.doc.session.model().base();
            cache.refresh_base_lines(self.doc.epoch, display.spacing_px, base, visible, scale);
        }
        cache.get(key, shown, visible, scale);
        let rebuilt = cache.rebuilt_last();
        if let Some((accepted, t_first)) = self.probe.accepted_at
            && let Some(b) = self.probe.bench.as_mut()
        {
            b.record_reflect(accepted, clock::now_ms() - t_first);
        }
        let stamp = cache.rebuilds();
        let Some(data) = cache.current() else { return };
        let cx = PaintCx {
            ctx: ui.ctx(),
            painter: &painter,
            rect,
            to_screen: &to_screen,
            visible,
            scale,
            display,
            now,
            dt: f64::from(ui.input(|i| i.stable_dt)).clamp(0.0, 0.05),
            session: &self.doc.session,
            picked: self.doc.picked,
            data,
            field: data.field(self.doc.session.model().base()),
            stamp,
            base_lines: cache.base_lines(),
            demos: self.io.data.loaded.as_ref(),
        };
        // Bottom to top; the groups are the bench's frame parts.
        axes::Axes.paint(&cx);
        let parts = &mut self.probe.parts;
        let mut lap = Lap::start();
        for layer in [heat as &mut dyn Layer, convergence, &mut BaseFlow] {
            layer.paint(&cx);
        }
        parts.heat = lap.split();
        for layer in [&mut Flow as &mut dyn Layer, &mut Demos] {
            layer.paint(&cx);
        }
        let work = cache.work();
        parts.grid = work.grid_ms as f32;
        parts.lines = work.lines_ms as f32;
        parts.shapes = lap.split();
        particles.paint(&cx);
        parts.particles = lap.split();
        let mut moving = false;
        for layer in [&mut Strokes as &mut dyn Layer, point_sprite, trajectories, &mut Attractor] {
            moving |= layer.paint(&cx);
        }
        let (streamlines, render_ms) = (data.lines.len(), data.build_ms);
        let style = legend::LegendStyle {
            background: palette::LEGEND_BG,
            text: palette::TEXT,
            stroke: palette::RAW,
            attractor: palette::ATTRACTOR,
            selected: palette::SELECTED,
            rejected: palette::REJECTED,
            funnel: palette::FUNNEL,
            line: palette::LINE,
            original: palette::ORIGINAL,
        };
        let mut legend_area = rect;
        if self.layout.narrow {
            // A phone's canvas is too small for both legends: they fold away behind a button.
            let label = if self.layout.legend_open { "Hide legend" } else { "Legend" };
            let button =
                Rect::from_min_size(rect.right_top() + egui::vec2(-112.0, 8.0), egui::vec2(104.0, 32.0));
            if ui.put(button, egui::Button::new(label)).clicked() {
                self.layout.legend_open = !self.layout.legend_open;
            }
            legend_area.min.y = button.max.y;
        }
        if !self.layout.narrow || self.layout.legend_open {
            let legend = legend::paint(&painter, legend_area, display.heat, display.original_overlay, style);
            if display.convergence {
                let at = legend.right_bottom() + egui::vec2(0.0, 8.0);
                self.layers.convergence.paint_legend(&painter, at, palette::LEGEND_BG, palette::TEXT);
            }
        }
        let capturing = self.io.picture.busy();
        self.layers.hint_visible = !self.layers.hint.seen
            && self.probe.bench.is_none()
            && !capturing
            && self.strokes().is_empty()
            && !self.doc.session.stroke_active();
        if self.layers.hint_visible {
            hint::paint(&painter, rect, palette::TEXT, palette::LEGEND_BG, palette::RAW);
        }
        if !capturing {
            self.hover(&painter, rect, &response, &input, &to_screen);
        }
        self.probe.parts.shapes += lap.split();
        let base = self.doc.session.model().base();
        let field = self.layers.cache.current().map(|d| d.field(base));
        // A frame that rebuilt the field has had its share of work: the convergence pass (restarted
        // by the rebuild) goes on in the next one.
        let converging = display.convergence
            && ((rebuilt && !self.doc.session.stroke_active())
                || field.is_some_and(|field| {
                    self.layers.convergence.frame(
                        stamp,
                        &field,
                        self.doc.session.model().base(),
                        visible,
                        self.canvas.view.scale,
                        self.doc.session.model().settings().guards.blend_inner,
                        self.doc.session.stroke_active(),
                    )
                }));
        self.probe.parts.convergence = lap.split();
        if moving
            || converging
            || display.particles
            || self.probe.bench.as_ref().is_some_and(|b| !b.report().done)
            || self.jobs.fit.is_some()
            || self.jobs.live_params.is_running()
            || self.jobs.replay.is_some()
            || self.layers.cache.tracing()
        {
            ui.ctx().request_repaint();
        }
        if self.jobs.replay.as_ref().is_some_and(|r| r.overlay(ui, rect)) {
            self.cancel_replay();
        }
        self.probe.status.streamlines = streamlines;
        if rebuilt {
            self.probe.status.render_ms = Some(render_ms as f32);
        }
    }

    pub(super) fn launch(&mut self, w: [f64; 2], now: f64) {
        if let Some(tr) = Trajectory::launch(self.doc.session.model(), w, now) {
            if self.layers.trajectories.len() >= MAX_TRAJECTORIES {
                self.layers.trajectories.remove(0);
            }
            self.layers.trajectories.push(tr);
            self.layers.launched += 1;
        }
    }

    pub(super) fn pick(&self, p: Pos2, to_screen: &RectTransform) -> Option<usize> {
        let from = self.doc.session.since_clear().points;
        training::nearest(self.doc.session.points(), from, p, to_screen, 8.0)
    }

    pub(super) fn hover(
        &self,
        painter: &egui::Painter,
        rect: Rect,
        response: &egui::Response,
        input: &canvas::CanvasInput,
        to_screen: &RectTransform,
    ) {
        if let Some(w) = input.hover {
            let text = format!("x = {:.3}   y = {:.3}", w[0], w[1]);
            let galley = painter.layout_no_wrap(text, FontId::monospace(11.0), palette::TEXT);
            let at =
                Align2::RIGHT_BOTTOM.anchor_size(rect.right_bottom() - egui::vec2(12.0, 24.0), galley.size());
            painter.rect_filled(at.expand(4.0), 4.0, palette::LEGEND_BG);
            painter.galley(at.min, galley, palette::TEXT);
        }
        if self.doc.session.stroke_active() {
            return;
        }
        let Some(p) = response.hover_pos() else { return };
        let from = self.doc.session.since_clear().points;
        let Some(i) = training::nearest(self.doc.session.points(), from, p, to_screen, 8.0) else { return };
        let Some(rec) = self.doc.session.points().get(i) else { return };
        training::tooltip(painter, rect, p, rec, palette::LEGEND_BG, palette::TEXT);
    }

    /// The attractor of the current dynamics.
    pub(super) fn attractor(&self) -> Option<[f64; 2]> {
        let a = self.doc.session.model().attractor();
        Some([*a.first()?, *a.get(1)?])
    }

    /// World box around the attractor (+-1.5) and every stroke sample.
    pub(super) fn content_bounds(&self) -> geometry::Rect {
        let a = self.attractor().unwrap_or(self.controls.base.attractor);
        let mut b = geometry::Rect::from_center_half(a, [1.5, 1.5]).unwrap_or(geometry::Rect::UNIT);
        for x in self.strokes().iter().flat_map(|s| &s.samples).filter_map(|s| convert::planar(&s.x)) {
            b = b.union_point(x);
        }
        if let Some((lo, hi)) = self.io.data.loaded.as_ref().map(|d| d.bounds()) {
            b = b.union_point(lo).union_point(hi);
        }
        b
    }
}
