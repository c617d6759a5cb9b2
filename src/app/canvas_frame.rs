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
        if display.axes {
            let style = axes::AxesStyle { grid: palette::GRID, axis: palette::AXIS, text: palette::TEXT };
            axes::paint(&painter, rect, visible, self.canvas.view.scale, &to_screen, style);
        }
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
        if display.original_overlay {
            let base = self.doc.session.model().base();
            self.layers.cache.refresh_base_lines(
                self.doc.epoch,
                display.spacing_px,
                base,
                visible,
                self.canvas.view.scale,
            );
        }
        self.layers.cache.get(key, shown, visible, self.canvas.view.scale);
        let rebuilt = self.layers.cache.rebuilt_last();
        if let Some((accepted, t_first)) = self.probe.accepted_at
            && let Some(b) = self.probe.bench.as_mut()
        {
            b.record_reflect(accepted, clock::now_ms() - t_first);
        }
        let stamp = self.layers.cache.rebuilds();
        let Some(data) = self.layers.cache.current() else { return };
        let field = data.field(self.doc.session.model().base());
        let mut lap = Lap::start();
        self.layers.heat.paint(ui.ctx(), &painter, &data.grid, stamp, display.heat, &to_screen);
        if display.convergence {
            self.layers.convergence.paint(ui.ctx(), &painter, &to_screen);
        }
        if display.original_overlay {
            let style = LineStyle { width: 1.0, colour: palette::ORIGINAL, arrows: None };
            streamlines::paint_streamlines(&painter, self.layers.cache.base_lines(), &to_screen, style);
        }
        let arrows =
            display.arrows.then(|| (4.0 * display.spacing_px / (0.25 * display.spacing_px)) as usize);
        let style = LineStyle { width: display.line_width, colour: palette::LINE, arrows };
        self.probe.parts.heat = lap.split();
        streamlines::paint_streamlines(&painter, &data.lines, &to_screen, style);
        if let Some(demos) = &self.io.data.loaded {
            demos.paint(&painter, |w| screen_of(&to_screen, w));
        }
        let streamlines = data.lines.len();
        let render_ms = data.build_ms;
        if rebuilt {
            self.probe.parts.grid = data.grid_ms as f32;
            self.probe.parts.lines = (data.build_ms - data.grid_ms) as f32;
        }
        self.probe.parts.shapes = lap.split();
        if display.particles {
            let area = visible.expand(0.02);
            let count = (f64::from(display.particle_density) * MAX_PARTICLES as f64 * f64::from(rect.area())
                / 1.0e6) as usize;
            let dt = f64::from(ui.input(|i| i.stable_dt)).clamp(0.0, 0.05);
            self.layers.particles.step(&field, &area, count, dt);
            self.layers.particles.paint(&painter, &field, &to_screen);
        } else {
            self.layers.particles.step(&field, &visible, 0, 0.0);
        }
        self.probe.parts.particles = lap.split();

        let point_from = self.doc.session.since_clear().points;
        for stroke in self.strokes().iter().chain(self.doc.session.active_stroke()) {
            paint_stroke(&painter, stroke, &to_screen);
        }
        if display.points {
            let style = training::PointStyle { selected: palette::SELECTED, rejected: palette::REJECTED };
            let sprite = self.layers.point_sprite.id(ui.ctx());
            training::paint(
                &painter,
                self.doc.session.points(),
                point_from,
                self.doc.picked,
                &to_screen,
                style,
                sprite,
            );
        }
        let moving = trajectories::paint(&painter, &self.layers.trajectories, &to_screen, now);
        if let Some(a) = self.attractor() {
            legend::attractor_marker(&painter, screen_of(&to_screen, a), palette::ATTRACTOR);
        }
        let style = legend::LegendStyle {
            background: palette::LEGEND_BG,
            text: palette::TEXT,
            stroke: palette::RAW,
            attractor: palette::ATTRACTOR,
            selected: palette::SELECTED,
            rejected: palette::REJECTED,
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
        let converging = display.convergence
            && self.layers.convergence.frame(
                stamp,
                &field,
                self.doc.session.model().base(),
                visible,
                self.canvas.view.scale,
                self.doc.session.model().settings().guards.blend_inner,
                self.doc.session.stroke_active(),
            );
        self.probe.parts.convergence = lap.split();
        if moving
            || converging
            || display.particles
            || self.probe.bench.as_ref().is_some_and(|b| !b.report().done)
            || self.jobs.fit.is_some()
            || self.jobs.live_params.is_running()
            || self.jobs.replay.is_some()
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

/// A raw demonstration: green line with a soft glow.
fn paint_stroke(painter: &egui::Painter, stroke: &PenStroke, to_screen: &RectTransform) {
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
