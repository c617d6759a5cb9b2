//! The interactive app (egui/eframe): a side panel of controls and a central canvas showing the
//! reshaped flow of a [`Session`], the GP's influence, the demonstrations and launched trajectories.
//!
//! Data flows one way per frame: input -> session (samples offered to the GP at once) -> render data
//! (cached on the model revision and the view, see [`render`]) -> painter. This is the only module
//! tree, besides `src/main.rs`, that names egui.

mod axes;
pub mod bench;
pub mod canvas;
mod colormap;
pub mod controls;
pub mod convergence;
mod convert;
pub mod examples;
pub mod exit_after;
pub mod frame_parts;
mod heatmap;
mod help;
pub mod hint;
pub mod layout;
mod legend;
mod messages;
mod params_change;
mod particles;
mod parts;
pub mod picture;
mod replay_job;
pub mod status;
mod streamlines;
mod training;
mod trajectories;
#[cfg(target_arch = "wasm32")]
pub mod web;
// Demonstrations, sharing and SEDS jobs (wt-appio).
pub mod demos;
pub mod seds_job;
pub mod share_io;

use crate::demonstration::DemoParams;
use crate::dynamics::{BaseDynamics, Dynamics as _, LinearDynamics};
use crate::gp::{FitParams, HyperparameterFit};
use crate::model::GpMds;
use crate::seds::SedsParams;
use crate::session::{Offered, Operation, PenStroke, Session, UndoStart};
use egui::emath::RectTransform;
use egui::{Align2, Color32, FontId, Key, Modifiers, Pos2, Rect, Shape, Stroke, Ui};

use crate::clock;
use crate::geometry;
use crate::render::FieldKey;
use bench::{Bench, BenchKind, BenchStep};
use canvas::{Sample, screen_of};
use controls::{Changes, Controls, FitProgress, Mode, ModelSliders, PanelInfo, app_model_settings};
use convergence::ConvergenceLayer;
use frame_parts::{FrameParts, Lap};
use messages::Messages;
use params_change::Step as ParamsStep;
use particles::MAX_PARTICLES;
use parts::{CanvasView, Document, Io, Jobs, Layers, Layout, Probe, RunningFit};
use replay_job::{After, Outcome, RunningReplay};
use status::{StatusReport, WidgetRects};
use streamlines::LineStyle;
use trajectories::{MAX_TRAJECTORIES, Trajectory};

use demos::{DemosAction, DemosState};
use exit_after::ExitAfter;
use seds_job::{JobState, SedsJob};

pub use heatmap::HeatLayer;

pub use parts::StatusSink;

/// Canvas colours (dark theme).
mod palette {
    use egui::Color32;
    pub const BACKGROUND: Color32 = Color32::from_rgb(16, 18, 24);
    pub const GRID: Color32 = Color32::from_rgb(32, 36, 46);
    pub const AXIS: Color32 = Color32::from_rgb(80, 88, 104);
    pub const TEXT: Color32 = Color32::from_rgb(190, 196, 208);
    pub const RAW: Color32 = Color32::from_rgb(80, 220, 120);
    pub const SELECTED: Color32 = Color32::from_rgb(255, 70, 220);
    pub const REJECTED: Color32 = Color32::from_rgba_premultiplied(120, 120, 128, 170);
    pub const LINE: Color32 = Color32::from_rgba_premultiplied(190, 200, 215, 200);
    pub const ORIGINAL: Color32 = Color32::from_rgba_premultiplied(50, 95, 150, 150);
    pub const ATTRACTOR: Color32 = Color32::from_rgb(255, 82, 110);
    pub const LEGEND_BG: Color32 = Color32::from_rgba_premultiplied(12, 14, 19, 230);
}

/// The gpmds app: a small wiring of owned parts (see [`parts`]).
pub struct GpmdsApp {
    controls: Controls,
    doc: Document,
    canvas: CanvasView,
    layout: Layout,
    layers: Layers,
    jobs: Jobs,
    probe: Probe,
    io: Io,
    messages: Messages,
}

impl Default for GpmdsApp {
    fn default() -> Self {
        Self::new()
    }
}

/// The starting session: the default linear system and the app's model settings. These constants
/// are valid (unit-tested), so failing here is a programming error, not a user-reachable path.
#[allow(clippy::expect_used)]
fn default_session(base: &controls::BaseSettings) -> Session {
    let base = base.build().unwrap_or_else(|_| {
        BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).expect("constant stable system"))
    });
    Session::new(base, app_model_settings(), DemoParams::default()).expect("constant valid settings")
}

impl GpmdsApp {
    /// The app with default settings (linear focus around the origin, no strokes).
    pub fn new() -> Self {
        let controls = Controls::default();
        let doc = Document {
            session: default_session(&controls.base),
            epoch: 1,
            applied_base: controls.base,
            picked: None,
            saved_rev: None,
            persist: true,
            pending_example: None,
        };
        Self {
            controls,
            doc,
            canvas: CanvasView { needs_fit: true, ..CanvasView::default() },
            layout: Layout::default(),
            layers: Layers::default(),
            jobs: Jobs::default(),
            probe: Probe::default(),
            io: Io::default(),
            messages: Messages::default(),
        }
    }

    /// Takes the first-visit hint's state from `storage` (it stays away once a stroke was drawn in
    /// this browser; without storage it shows until the first stroke of this run).
    pub fn with_hint_from(mut self, storage: Option<&dyn eframe::Storage>) -> Self {
        self.layers.hint = hint::Hint::from_storage(storage);
        self
    }

    /// Marks the first-visit hint as seen (as after a first stroke), e.g. for scripted runs.
    pub fn without_hint(mut self) -> Self {
        self.layers.hint.seen = true;
        self
    }

    /// Whether the drawer (narrow screens) is open.
    pub fn drawer_open(&self) -> bool {
        self.layout.drawer_open
    }

    /// The drawing canvas as of the last frame (points).
    pub fn canvas_rect(&self) -> Option<Rect> {
        self.canvas.rect
    }

    /// Publishes the status into `sink` after every frame.
    pub fn with_status_sink(mut self, sink: StatusSink) -> Self {
        self.probe.sink = Some(sink);
        self
    }

    /// Runs a scripted benchmark (see [`bench`]) from the next frame on.
    pub fn with_bench(mut self, kind: Option<BenchKind>) -> Self {
        self.probe.bench = kind.map(Bench::new);
        self.doc.persist &= kind.is_none();
        self
    }

    /// Turns display layers off by name (comma-separated: `heat`, `particles`, `points`, `axes`,
    /// `arrows`, `convergence`), e.g. to measure what each costs in the benchmark (`?bench=draw&off=heat`). Unknown
    /// names are ignored.
    pub fn with_layers_off(mut self, names: &str) -> Self {
        let d = &mut self.controls.display;
        for name in names.split(',') {
            match name.trim() {
                "heat" => d.heat = HeatLayer::Off,
                "particles" => d.particles = false,
                "points" => d.points = false,
                "axes" => d.axes = false,
                "arrows" => d.arrows = false,
                "convergence" => d.convergence = false,
                _ => {}
            }
        }
        self
    }

    /// Spends `ms` of convergence rollouts per idle frame instead of
    /// [`convergence::BUDGET_MS`] (tests in unoptimised builds).
    pub fn with_convergence_budget_ms(mut self, ms: f64) -> Self {
        self.layers.convergence = ConvergenceLayer::with_budget_ms(ms);
        self
    }

    /// The convergence layer's last finished map, if any.
    pub fn convergence_map(&self) -> Option<&crate::convergence::ConvergenceMap> {
        self.layers.convergence.map()
    }

    /// Closes the window by itself once a scripted run is over, if `Some` (see [`exit_after`]).
    pub fn with_exit_after(mut self, exit: Option<ExitAfter>) -> Self {
        self.probe.exit_after = exit;
        self
    }

    /// Loads example `index` (see [`examples::NAMES`]) on the first frame, if `Some`.
    pub fn with_example(mut self, index: Option<usize>) -> Self {
        self.doc.pending_example = index;
        self.doc.persist &= index.is_none();
        self
    }

    /// Style shared by the native and web entries: dark theme.
    pub fn setup_context(ctx: &egui::Context) {
        ctx.set_theme(egui::Theme::Dark);
    }

    /// Raw strokes currently shown (the session's after its last clear), oldest first.
    pub fn strokes(&self) -> &[PenStroke] {
        let strokes = self.doc.session.strokes();
        strokes.get(self.doc.session.since_clear().strokes..).unwrap_or_default()
    }

    /// The stroke being drawn, if any.
    pub fn current_stroke(&self) -> Option<&PenStroke> {
        self.doc.session.active_stroke()
    }

    /// The session (model, points, history).
    pub fn session(&self) -> &Session {
        &self.doc.session
    }

    /// The reshaped model.
    pub fn model(&self) -> &GpMds {
        self.doc.session.model()
    }

    /// Launched trajectories.
    pub fn trajectories(&self) -> &[Trajectory] {
        &self.layers.trajectories
    }

    /// The status as of the last frame.
    pub fn status(&self) -> &StatusReport {
        &self.probe.status
    }

    /// The controls (for tests: the current mode and settings).
    pub fn controls_mut(&mut self) -> &mut Controls {
        &mut self.controls
    }

    /// The world point under screen position `p` as of the last frame (`None` before the first).
    pub fn screen_to_world(&self, p: Pos2) -> Option<[f64; 2]> {
        self.canvas.to_screen.map(|t| convert::to_world(t.inverse().transform_pos(p)))
    }

    /// The screen position of world point `w` (its first two coordinates) as of the last frame.
    pub fn world_to_screen(&self, w: impl AsRef<[f64]>) -> Option<Pos2> {
        let w = convert::planar(w.as_ref())?;
        self.canvas.to_screen.map(|t| screen_of(&t, w))
    }

    /// Loads example `index` of [`examples::all`] (replaces the session). Unknown index: no change.
    pub fn load_example(&mut self, index: usize) {
        let Some(ex) = examples::all().into_iter().nth(index) else { return };
        let base = match ex.base.build() {
            Ok(b) => b,
            Err(e) => return self.messages.last_error = Some(e.to_string()),
        };
        let settings = self.controls.model.settings(self.doc.session.model().settings());
        let mut session = match Session::new(base, settings, *self.doc.session.demo_params()) {
            Ok(s) => s,
            Err(e) => return self.messages.last_error = Some(e.to_string()),
        };
        for path in &ex.strokes {
            if session.begin_stroke().is_err() {
                continue;
            }
            for &(t, x) in path {
                if let Err(e) = session.push_sample(t, &x) {
                    self.messages.last_error = Some(e.to_string());
                }
            }
            session.end_stroke();
        }
        self.doc.session = session;
        self.controls.base = ex.base;
        self.doc.applied_base = ex.base;
        self.layers.trajectories.clear();
        self.doc.picked = None;
        self.canvas.needs_fit = true;
        self.doc.epoch += 1;
        self.messages.last_error = None;
    }

    /// Restores the session from the page's link (`#s1.…`) or else from storage; a bad link or stored
    /// session shows a message and keeps the default session.
    pub fn restore(mut self, storage: Option<&dyn eframe::Storage>) -> Self {
        if let Some(found) = share_io::session_from_url().or_else(|| share_io::load_session(storage)) {
            match found {
                Ok(session) => self.replace_session(session),
                Err(e) => self.report_error(format!("saved session not loaded: {e}")),
            }
        }
        self
    }

    /// Opens a file's bytes: a session (`.json`) replaces the current one, a LASA `.mat` or a
    /// `demo,t,x,y` CSV loads demonstrations. A bad file shows a message and changes nothing.
    pub fn open_bytes(&mut self, name: &str, bytes: &[u8]) {
        if name.to_ascii_lowercase().ends_with(".json") {
            let parsed = std::str::from_utf8(bytes)
                .map_err(|e| e.to_string())
                .and_then(|text| Session::from_json(text).map_err(|e| e.to_string()));
            match parsed {
                Ok(session) => {
                    self.replace_session(session);
                    self.messages.note = Some(format!("loaded {name}"));
                }
                Err(e) => self.report_error(format!("{name} not loaded: {e}")),
            }
        } else if self.io.data.load(name, bytes) {
            self.io.metrics_rev = None;
            self.canvas.needs_fit = true;
            self.messages.note = None;
        } else {
            self.messages.last_error = self.io.data.error.clone();
        }
    }

    /// The demonstrations panel state (loaded files, feeding, metrics, last data error).
    pub fn data(&self) -> &DemosState {
        &self.io.data
    }

    /// Replaces the session (a loaded file, a link or storage); loaded strokes are drawn through
    /// their training positions.
    pub fn replace_session(&mut self, session: Session) {
        self.controls.model = ModelSliders::from_settings(session.model().settings());
        self.doc.session = session;
        self.layers.trajectories.clear();
        self.doc.picked = None;
        self.jobs.fit = None;
        self.jobs.fit_progress = None;
        self.io.metrics_rev = None;
        self.canvas.needs_fit = true;
        self.doc.epoch += 1;
        self.messages.last_error = None;
        self.io.data.error = None;
    }

    /// Changes whenever what is shown may have changed: the model's revision plus the app's epoch
    /// (bumped on session replacement, base or settings changes, undo/redo).
    fn fingerprint(&self) -> u64 {
        self.doc.session.model().revision() + (self.doc.epoch << 32)
    }

    fn report_error(&mut self, message: String) {
        self.io.data.error = Some(message.clone());
        self.messages.last_error = Some(message);
    }

    /// Files (picked or dropped), the feeder, the SEDS job and the demonstration metrics.
    fn data_frame(&mut self, ctx: &egui::Context, action: DemosAction, session_action: SessionAction) {
        self.io.inbox.collect_dropped(ctx);
        for item in self.io.inbox.take() {
            match item {
                Ok(file) => self.open_bytes(&file.name, &file.bytes),
                Err(e) => self.report_error(e),
            }
        }
        if action.open {
            self.io.inbox.open_picker(ctx);
        }
        let attractor = self.attractor().unwrap_or([0.0, 0.0]);
        if action.learn_seds
            && let Some(loaded) = &self.io.data.loaded
        {
            self.start_seds(SedsJob::from_demos(
                loaded,
                self.io.data.subsample,
                attractor,
                &SedsParams::default(),
            ));
        }
        self.session_actions(session_action, attractor);
        if self.io.data.feed_frame(&mut self.doc.session) {
            ctx.request_repaint();
        }
        self.step_seds(ctx);
        let revision = self.fingerprint();
        if self.io.data.loaded.is_some()
            && self.io.data.feeder.is_none()
            && self.io.metrics_rev != Some(revision)
        {
            self.io.data.refresh_metrics(self.doc.session.model());
            self.io.metrics_rev = Some(revision);
        }
    }

    fn session_actions(&mut self, action: SessionAction, attractor: [f64; 2]) {
        if action.save {
            match share_io::download("gpmds-session.json", self.doc.session.to_json().as_bytes()) {
                Ok(Some(path)) => self.messages.note = Some(format!("saved {}", path.display())),
                Ok(None) => self.messages.note = Some("session downloaded".to_owned()),
                Err(e) => self.report_error(format!("not saved: {e}")),
            }
        }
        if action.share {
            match share_io::session_to_url(&self.doc.session) {
                Ok(()) => {
                    self.messages.note = Some("link to this session is now in the address bar".to_owned())
                }
                Err(e) => self.report_error(format!("no link: {e}")),
            }
        }
        if action.seds_from_strokes {
            let pairs: Vec<_> = self
                .doc
                .session
                .to_file()
                .operations
                .into_iter()
                .filter_map(|op| match op {
                    Operation::Stroke(pairs) => Some(pairs),
                    _ => None,
                })
                .flatten()
                .collect();
            let job = seds_job::strokes_to_training_set(&pairs, &attractor)
                .and_then(|set| SedsJob::start(&set, &SedsParams::default()));
            self.start_seds(job);
        }
        if action.cancel_seds && self.jobs.seds.take().is_some() {
            self.io.data.seds_status = Some("SEDS cancelled".to_owned());
        }
    }

    fn start_seds(&mut self, job: crate::Result<SedsJob>) {
        match job {
            Ok(job) => {
                self.jobs.seds = Some(job);
                self.io.data.seds_status = Some("SEDS: fitting the mixture".to_owned());
            }
            Err(e) => self.report_error(format!("SEDS not started: {e}")),
        }
    }

    fn step_seds(&mut self, ctx: &egui::Context) {
        let Some(job) = self.jobs.seds.as_mut() else { return };
        match job.step(5) {
            JobState::Running { iteration, loss } => {
                self.io.data.seds_status = Some(format!("SEDS: iteration {iteration}, loss {loss:.4}"));
                ctx.request_repaint();
            }
            JobState::Done(base) if self.replays_live() => {
                self.jobs.seds = None;
                self.settle_replay();
                match self.doc.session.begin_set_base(base) {
                    Ok(replay) => self.jobs.replay = Some(RunningReplay::new(replay, After::Seds)),
                    Err(e) => self.report_error(format!("SEDS result not applied: {e}")),
                }
            }
            JobState::Done(base) => {
                self.jobs.seds = None;
                match self.doc.session.set_base(base) {
                    Ok(()) => {
                        self.doc.epoch += 1;
                        self.io.data.seds_status = Some(
                            "SEDS learned: the flow follows the demonstrations; draw corrections".to_owned(),
                        );
                    }
                    Err(e) => self.report_error(format!("SEDS result not applied: {e}")),
                }
            }
            JobState::Failed(message) => {
                self.jobs.seds = None;
                self.report_error(format!("SEDS failed: {message}"));
            }
        }
    }

    /// One frame of UI into `ui`. `cpu_usage` is the previous frame's CPU time in seconds (eframe's
    /// `frame.info().cpu_usage`), `None` when unknown.
    pub fn show(&mut self, ui: &mut Ui, cpu_usage: Option<f32>) {
        let t_update = clock::now_ms();
        let cpu_ms = cpu_usage.map(|s| s * 1000.0);
        if let Some(ms) = cpu_ms {
            self.probe.times.push(ms);
        }
        self.probe.gp_ms = 0.0;
        self.probe.accepted_at = None;
        if let Some(i) = self.doc.pending_example.take() {
            self.load_example(i);
        }
        self.probe.parts = FrameParts::default();
        self.run_bench(cpu_ms);
        let status = self.probe.status.clone();
        let info = PanelInfo {
            status: &status,
            history: self.doc.session.history_depth(),
            examples: &examples::NAMES,
            fit: self.jobs.fit_progress,
            prefix: "",
        };
        let ctx = ui.ctx().clone();
        self.poll_picture(&ctx);
        let screen = ui.max_rect();
        self.layout.narrow = layout::is_narrow(screen);
        self.layout.drawer_open &= self.layout.narrow;
        let mut rects = WidgetRects::new();
        let mut lap = Lap::start();
        let (changes, data_action, session_action) = if self.layout.narrow {
            self.narrow_panels(ui, info, &mut rects)
        } else {
            self.side_panel(ui, info, &mut rects)
        };
        self.layout.widgets = rects;
        self.probe.parts.panel = lap.split();
        self.apply(changes);
        self.data_frame(&ctx, data_action, session_action);
        self.step_fit();
        self.step_params_change(false);
        self.step_replay();
        self.keyboard(ui);
        // No fill: the canvas background is the clear colour (see `clear_color`), which saves the
        // renderer one blended quad over the whole canvas every frame.
        egui::CentralPanel::default().frame(egui::Frame::NONE).show(ui, |ui| {
            self.canvas_ui(ui);
        });
        if self.controls.help && !self.io.picture.busy() {
            let mut open = true;
            let width = (screen.width() - 24.0).min(420.0);
            let offset = if self.layout.narrow {
                egui::Vec2::ZERO
            } else {
                egui::vec2(0.5 * layout::PANEL_WIDTH, 0.0)
            };
            egui::Window::new("What am I looking at?")
                .open(&mut open)
                .default_width(width)
                .max_width(width)
                .max_height((screen.height() - 120.0).max(160.0))
                .vscroll(true)
                .anchor(Align2::CENTER_CENTER, offset)
                .collapsible(false)
                .show(&ctx, help::contents);
            self.controls.help = open;
        }
        if let Some(canvas) = self.canvas.rect {
            self.io.picture.start(&ctx, canvas);
        }
        if self.probe.gp_ms > 0.0 {
            self.probe.gp_update_ms = Some(self.probe.gp_ms as f32);
        }
        if let Some(b) = self.probe.bench.as_mut() {
            let parts = FrameParts {
                gp: self.probe.gp_ms as f32,
                update: (clock::now_ms() - t_update) as f32,
                ..self.probe.parts
            };
            b.record_parts(parts, t_update);
        }
        self.probe.frames += 1;
        self.publish(ui.ctx().pixels_per_point());
        self.scripted_exit(ui.ctx());
    }

    /// The wide layout: the side panel of every control.
    fn side_panel(
        &mut self,
        ui: &mut Ui,
        info: PanelInfo<'_>,
        rects: &mut WidgetRects,
    ) -> (Changes, DemosAction, SessionAction) {
        egui::Panel::left("controls")
            .resizable(false)
            .exact_size(layout::PANEL_WIDTH)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.panel_contents(ui, info, rects)).inner
            })
            .inner
    }

    /// The narrow layout: the toolbar on top, the panel's contents in a drawer over the canvas.
    fn narrow_panels(
        &mut self,
        ui: &mut Ui,
        info: PanelInfo<'_>,
        rects: &mut WidgetRects,
    ) -> (Changes, DemosAction, SessionAction) {
        let history = info.history;
        let bar = egui::Panel::top("toolbar").show(ui, |ui| {
            layout::toolbar(ui, &mut self.controls, self.layout.drawer_open, history, info.examples, rects)
        });
        let (tools, top) = (bar.inner, bar.response.rect.bottom());
        let screen = ui.max_rect();
        let mut out = (Changes::default(), DemosAction::default(), SessionAction::default());
        if self.layout.drawer_open && !self.io.picture.busy() {
            let ctx = ui.ctx().clone();
            let drawer = layout::drawer_rect(screen, top);
            let beside = Rect::from_min_max(egui::pos2(drawer.right(), top), screen.max);
            if layout::scrim(&ctx, beside) {
                self.layout.drawer_open = false;
            }
            let info = PanelInfo { prefix: "drawer.", ..info };
            out = layout::drawer(&ctx, drawer, |ui| self.panel_contents(ui, info, rects));
            let r = drawer;
            rects.insert("drawer".to_owned(), [r.min.x, r.min.y, r.max.x, r.max.y]);
        }
        if tools.menu {
            self.layout.drawer_open = !self.layout.drawer_open;
        }
        if tools.help {
            self.controls.help = !self.controls.help;
        }
        let changes = &mut out.0;
        changes.undo |= tools.undo;
        changes.picture |= tools.picture;
        changes.example = changes.example.or(tools.example);
        out
    }

    /// Everything the side panel (or the drawer) shows.
    fn panel_contents(
        &mut self,
        ui: &mut Ui,
        info: PanelInfo<'_>,
        rects: &mut WidgetRects,
    ) -> (Changes, DemosAction, SessionAction) {
        let seds_running = self.jobs.seds.is_some();
        let changes = controls::panel(ui, &mut self.controls, info, rects);
        ui.separator();
        let data = demos::demos_panel(ui, &mut self.io.data);
        ui.separator();
        let session = session_section(ui, seds_running, self.messages.note.as_deref());
        (changes, data, session)
    }

    /// Saves the picture once its frame has arrived (see [`picture::PictureJob`]).
    fn poll_picture(&mut self, ctx: &egui::Context) {
        let Some(result) = self.io.picture.poll(ctx) else { return };
        let saved =
            result.map_err(|e| e.to_string()).and_then(|png| share_io::download("gpmds-picture.png", &png));
        match saved {
            Ok(path) => {
                self.io.pictures += 1;
                self.messages.note = Some(path.map_or_else(
                    || "picture downloaded".to_owned(),
                    |p| format!("picture saved: {}", p.display()),
                ));
            }
            Err(e) => self.report_error(format!("picture not saved: {e}")),
        }
    }

    /// Ends a scripted run ([`ExitAfter`]) once it is due: prints the final status on stderr and
    /// asks the window to close. Until then keeps frames coming.
    fn scripted_exit(&mut self, ctx: &egui::Context) {
        let Some(exit) = self.probe.exit_after else { return };
        let bench_running = self.probe.bench.as_ref().is_some_and(|b| !b.report().done);
        if exit.due(self.probe.frames, bench_running) {
            self.probe.exit_after = None;
            eprintln!("{}", exit_after::status_line(&self.probe.status));
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        } else {
            ctx.request_repaint();
        }
    }

    fn run_bench(&mut self, cpu_ms: Option<f32>) {
        let Some(bench) = self.probe.bench.as_mut() else { return };
        let busy = self.jobs.live_params.is_running() || self.jobs.replay.is_some();
        bench.observe(self.doc.session.model().settings().gp.length_scale, busy, clock::now_ms());
        let step = bench.tick(cpu_ms, self.doc.session.model().len());
        match step {
            BenchStep::Fill(strokes) => {
                for pairs in strokes {
                    if let Err(e) = self.doc.session.add_pairs(pairs) {
                        self.messages.last_error = Some(e.to_string());
                    }
                }
            }
            BenchStep::Begin => self.begin_stroke(),
            BenchStep::Sample(t, x) => self.feed(Sample { t, x }),
            BenchStep::End => {
                self.end_stroke();
            }
            BenchStep::Undo => self.undo(),
            BenchStep::Rejudge => self.apply_model(true),
            BenchStep::SetLengthScale(l) => {
                self.controls.model.length_scale = l;
                self.apply_model(false);
            }
            BenchStep::Idle => {}
        }
    }

    fn begin_stroke(&mut self) {
        // Pending model changes land first: a stroke must be judged by the model it is drawn on.
        self.step_params_change(true);
        self.settle_replay();
        if let Err(e) = self.doc.session.begin_stroke() {
            self.messages.last_error = Some(e.to_string());
        }
    }

    /// Ends the stroke being drawn; true if it became a history entry.
    fn end_stroke(&mut self) -> bool {
        let t0 = clock::now_ms();
        let end = self.doc.session.end_stroke();
        self.note_accepted(end.flushed, t0);
        end.recorded
    }

    /// Offers one pen sample to the session (the GP learns at once).
    fn feed(&mut self, s: Sample) {
        let t0 = clock::now_ms();
        let offered = self.doc.session.push_sample(s.t, &s.x).unwrap_or_else(|e| {
            self.messages.last_error = Some(e.to_string());
            Offered::default()
        });
        self.note_accepted(offered, t0);
    }

    /// Times the GP's share of the frame and the first selected sample (for the bench's latency).
    fn note_accepted(&mut self, offered: Offered, t0: f64) {
        let now = clock::now_ms();
        self.probe.gp_ms += now - t0;
        let accepted = offered.accepted;
        if accepted > 0 {
            let (count, first) = self.probe.accepted_at.unwrap_or((0, now));
            self.probe.accepted_at = Some((count + accepted, first));
        }
    }

    fn apply(&mut self, changes: Changes) {
        if changes.base && self.controls.base != self.doc.applied_base {
            self.apply_base();
        }
        if changes.model || changes.reselect {
            self.apply_model(changes.reselect);
        }
        if changes.undo {
            self.undo();
        }
        if changes.redo {
            self.redo();
        }
        if changes.clear {
            self.clear();
        }
        if changes.clear_trajectories {
            self.layers.trajectories.clear();
        }
        if changes.fit_hyperparameters {
            self.start_fit();
        }
        if let Some(i) = changes.example {
            self.load_example(i);
            self.layout.drawer_open = false;
        }
        if changes.picture && !self.io.picture.busy() {
            self.io.picture = picture::PictureJob::Requested;
        }
        self.canvas.needs_fit |= changes.fit_view;
    }

    /// Switches the original dynamics to the sliders': a replay spread over frames (drawing the current
    /// corrections over the new base meanwhile) for a large model, at once otherwise.
    fn apply_base(&mut self) {
        let live = self.replays_live();
        if live {
            self.replace_or_settle_replay(|a| matches!(a, After::Base(_)));
        }
        let result = self.controls.base.build().and_then(|b| {
            if !live {
                return self.doc.session.set_base(b).map(|()| None);
            }
            let preview = self.doc.session.model().preview_base(b.clone())?;
            let replay =
                RunningReplay::new(self.doc.session.begin_set_base(b)?, After::Base(self.controls.base));
            Ok(Some(replay.with_preview(preview)))
        });
        match result {
            Ok(replay) => {
                match replay {
                    Some(running) => self.jobs.replay = Some(running),
                    None => self.doc.applied_base = self.controls.base,
                }
                self.doc.epoch += 1;
                self.messages.last_error = None;
            }
            Err(e) => {
                self.messages.last_error = Some(format!("original dynamics not changed: {e}"));
                self.controls.base = self.doc.applied_base;
            }
        }
    }

    /// A slider being dragged replaces its own running replay (`same`); any other one finishes first.
    fn replace_or_settle_replay(&mut self, same: fn(After) -> bool) {
        if self.jobs.replay.as_ref().is_some_and(|r| same(r.after())) {
            self.jobs.replay = None;
        }
        self.settle_replay();
    }

    /// Shows why `settings` were refused and puts the sliders back to the model's.
    fn settings_refused(&mut self, e: crate::Error) {
        self.messages.last_error = Some(format!("settings not applied: {e}"));
        self.controls.model = ModelSliders::from_settings(self.doc.session.model().settings());
    }

    /// Applies the model sliders now (as the panel does when they change); an invalid combination
    /// shows the core's message and changes nothing.
    pub fn apply_model_sliders(&mut self) {
        self.apply_model(false);
    }

    /// Applies the original-dynamics sliders now (as the panel does when they change).
    pub fn apply_base_sliders(&mut self) {
        self.apply(Changes { base: true, ..Changes::default() });
    }

    /// Judges every sample again under the current sliders ("Re-judge all samples").
    pub fn rejudge(&mut self) {
        self.apply(Changes { reselect: true, ..Changes::default() });
    }

    fn apply_model(&mut self, reselect: bool) {
        let current = *self.doc.session.model().settings();
        let settings = self.controls.model.settings(&current);
        let live = !reselect
            && settings.gp != current.gp
            && self.doc.session.model().len() >= params_change::LIVE_MIN_POINTS
            && !self.doc.session.stroke_active();
        if live {
            self.start_params_change(settings);
            return;
        }
        self.jobs.live_params.cancel();
        if reselect && self.replays_live() {
            self.replace_or_settle_replay(|a| a == After::Rejudge);
            match self.doc.session.begin_rejudge(settings) {
                Ok(replay) => {
                    self.jobs.replay = Some(RunningReplay::new(replay, After::Rejudge));
                    self.messages.last_error = None;
                }
                Err(e) => self.settings_refused(e),
            }
            return;
        }
        let result = self.doc.session.set_settings(settings, reselect);
        match result {
            Ok(()) => {
                self.doc.epoch += 1;
                self.messages.last_error = None;
            }
            Err(e) => self.settings_refused(e),
        }
    }

    /// Applies `settings` except the GP hyperparameters now and starts the live change of those: the
    /// preview is drawn from this frame on, the exact refactor runs in [`Self::step_params_change`].
    fn start_params_change(&mut self, settings: crate::model::ModelSettings) {
        let others = crate::model::ModelSettings { gp: self.doc.session.model().settings().gp, ..settings };
        let started = self
            .doc
            .session
            .set_settings(others, false)
            .and_then(|()| self.jobs.live_params.start(self.doc.session.model(), settings.gp));
        self.doc.epoch += 1;
        match started {
            Ok(()) => self.messages.last_error = None,
            Err(e) => self.settings_refused(e),
        }
    }

    /// One frame's share of the exact refactor, applied when complete; all of it if `hurry` (a stroke
    /// begins). A stroke or any other change of the model meanwhile finishes it at once (blocking, as
    /// the slider did before).
    fn step_params_change(&mut self, hurry: bool) {
        let hurry = hurry || self.doc.session.stroke_active();
        let result = match self.jobs.live_params.step(self.doc.session.model().revision(), hurry) {
            ParamsStep::Pending => return,
            ParamsStep::Failed(e) => Err(e),
            ParamsStep::Apply(job) => {
                let params = job.params();
                match self.doc.session.finish_gp_params(*job) {
                    Ok(true) => Ok(()),
                    // The model changed under the job: apply the parameters directly.
                    Ok(false) => {
                        let settings = crate::model::ModelSettings {
                            gp: params,
                            ..*self.doc.session.model().settings()
                        };
                        self.doc.session.set_settings(settings, false)
                    }
                    Err(e) => Err(e),
                }
            }
        };
        self.doc.epoch += 1;
        if let Err(e) = result {
            self.settings_refused(e);
        }
    }

    /// Undoes the last stroke (or deletion / clear).
    pub fn undo(&mut self) {
        if self.doc.session.stroke_active() {
            self.end_stroke();
        }
        self.settle_replay();
        if self.replays_live() {
            let start = self.doc.session.begin_undo();
            self.undo_started(start);
            return;
        }
        match self.doc.session.undo() {
            Ok(true) => self.undone(),
            Ok(false) => {}
            Err(e) => self.messages.last_error = Some(e.to_string()),
        }
    }

    /// Takes back the stroke being drawn (a gesture that became a pan or a long-press); not redoable.
    fn cancel_stroke(&mut self) {
        self.settle_replay();
        let start = self.doc.session.cancel_stroke();
        self.undo_started(start);
        if !self.replays_live() {
            self.settle_replay();
        }
    }

    /// Follows up an undo the session started: done, or a replay to step over frames.
    fn undo_started(&mut self, start: crate::Result<UndoStart>) {
        match start {
            Ok(UndoStart::Done) => self.undone(),
            Ok(UndoStart::Replay(replay)) => {
                self.jobs.replay = Some(RunningReplay::new(*replay, After::Undo))
            }
            Ok(UndoStart::Nothing) => {}
            Err(e) => self.messages.last_error = Some(e.to_string()),
        }
    }

    /// The app's side of an undo the session did.
    fn undone(&mut self) {
        self.doc.picked = None;
        self.doc.epoch += 1;
    }

    /// True when replays of the history are large enough to spread over frames.
    fn replays_live(&self) -> bool {
        self.doc.session.model().len() >= replay_job::LIVE_MIN_POINTS
    }

    /// Finishes a running replay now (blocking): anything that edits the session first waits for it.
    fn settle_replay(&mut self) {
        if let Some(running) = self.jobs.replay.take() {
            let (_, outcome) = running.step(&mut self.doc.session, true);
            self.replay_outcome(outcome);
        }
    }

    /// One frame's share of a running replay, and its Cancel button.
    fn step_replay(&mut self) {
        let Some(running) = self.jobs.replay.take() else { return };
        let (left, outcome) = running.step(&mut self.doc.session, false);
        self.jobs.replay = left;
        self.replay_outcome(outcome);
    }

    fn cancel_replay(&mut self) {
        if let Some(running) = self.jobs.replay.take() {
            self.replay_outcome(Outcome::Cancelled(running.after()));
        }
    }

    fn replay_outcome(&mut self, outcome: Outcome) {
        match outcome {
            Outcome::Running => {}
            Outcome::Finished(Ok(true), after) => {
                match after {
                    After::Base(base) => self.doc.applied_base = base,
                    After::Seds => {
                        self.io.data.seds_status = Some(
                            "SEDS learned: the flow follows the demonstrations; draw corrections".to_owned(),
                        );
                    }
                    After::Rejudge => {}
                    After::Undo => self.undone(),
                }
                self.doc.epoch += 1;
                self.messages.last_error = None;
            }
            Outcome::Finished(Ok(false), _) => {
                self.messages.last_error =
                    Some("the history changed during the replay; nothing was replayed".into());
                self.controls.base = self.doc.applied_base;
            }
            Outcome::Finished(Err(e), _) => {
                self.messages.last_error = Some(format!("replay failed, nothing changed: {e}"));
                self.controls.base = self.doc.applied_base;
            }
            Outcome::Cancelled(after) => {
                // The preview, if any, goes: redraw from the session's model.
                self.doc.epoch += 1;
                match after {
                    After::Base(_) => self.controls.base = self.doc.applied_base,
                    After::Seds => self.io.data.seds_status = Some("SEDS result discarded".to_owned()),
                    After::Rejudge | After::Undo => {}
                }
            }
        }
    }

    /// Redoes the last undone operation.
    pub fn redo(&mut self) {
        self.settle_replay();
        match self.doc.session.redo() {
            Ok(true) => self.doc.epoch += 1,
            Ok(false) => {}
            Err(e) => self.messages.last_error = Some(e.to_string()),
        }
    }

    fn clear(&mut self) {
        self.settle_replay();
        match self.doc.session.clear() {
            Ok(()) => {
                self.doc.picked = None;
                self.doc.epoch += 1;
            }
            Err(e) => self.messages.last_error = Some(e.to_string()),
        }
    }

    fn delete_picked(&mut self) {
        self.settle_replay();
        let Some(gp) =
            self.doc.picked.and_then(|i| self.doc.session.points().get(i)).and_then(|p| p.gp_index)
        else {
            return;
        };
        match self.doc.session.delete_point(gp) {
            Ok(()) => self.doc.epoch += 1,
            Err(e) => self.messages.last_error = Some(e.to_string()),
        }
        self.doc.picked = None;
    }

    fn start_fit(&mut self) {
        let params = FitParams::default();
        match HyperparameterFit::new(self.doc.session.model().gp(), params) {
            Ok(fit) => {
                self.jobs.fit = Some(RunningFit { fit, max_iters: params.max_iters });
                self.messages.last_error = None;
            }
            Err(e) => self.messages.last_error = Some(format!("cannot fit: {e}")),
        }
    }

    /// Two iterations of the running fit per frame; applies the result when done.
    fn step_fit(&mut self) {
        let Some(run) = self.jobs.fit.as_mut() else { return };
        let r = run.fit.step(2);
        self.jobs.fit_progress = Some(FitProgress {
            iterations: r.iterations,
            max_iters: run.max_iters,
            log_likelihood: (r.initial_log_likelihood, r.log_likelihood),
            done: r.done,
        });
        if r.done {
            self.jobs.fit = None;
            self.controls.model.length_scale = r.params.length_scale;
            self.controls.model.signal_std = r.params.signal_std;
            self.controls.model.noise_std = r.params.noise_std;
            self.apply_model(false);
        }
    }

    fn keyboard(&mut self, ui: &Ui) {
        // `?` (any layout: the key that types it) and F1 toggle the help; Escape closes help and
        // drawer. Not while a text field has the keyboard.
        if !ui.ctx().egui_wants_keyboard_input() {
            let (help, escape) = ui.input_mut(|i| {
                let question = i.consume_key(Modifiers::NONE, Key::Questionmark)
                    || i.consume_key(Modifiers::SHIFT, Key::Questionmark);
                (
                    question || i.consume_key(Modifiers::NONE, Key::F1),
                    i.consume_key(Modifiers::NONE, Key::Escape),
                )
            });
            if help {
                self.controls.help = !self.controls.help;
            }
            if escape {
                self.controls.help = false;
                self.layout.drawer_open = false;
            }
        }
        let (redo, undo, delete) = ui.input_mut(|i| {
            let redo = i.consume_key(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
            let undo = i.consume_key(Modifiers::COMMAND, Key::Z);
            let delete =
                i.consume_key(Modifiers::NONE, Key::Delete) || i.consume_key(Modifiers::NONE, Key::Backspace);
            (redo, undo, delete)
        });
        if redo {
            self.redo();
        } else if undo {
            self.undo();
        }
        if delete {
            self.delete_picked();
        }
    }

    fn canvas_ui(&mut self, ui: &mut Ui) {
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

    fn launch(&mut self, w: [f64; 2], now: f64) {
        if let Some(tr) = Trajectory::launch(self.doc.session.model(), w, now) {
            if self.layers.trajectories.len() >= MAX_TRAJECTORIES {
                self.layers.trajectories.remove(0);
            }
            self.layers.trajectories.push(tr);
            self.layers.launched += 1;
        }
    }

    fn pick(&self, p: Pos2, to_screen: &RectTransform) -> Option<usize> {
        let from = self.doc.session.since_clear().points;
        training::nearest(self.doc.session.points(), from, p, to_screen, 8.0)
    }

    fn hover(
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
    fn attractor(&self) -> Option<[f64; 2]> {
        let a = self.doc.session.model().attractor();
        Some([*a.first()?, *a.get(1)?])
    }

    /// World box around the attractor (+-1.5) and every stroke sample.
    fn content_bounds(&self) -> geometry::Rect {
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

    fn publish(&mut self, ppp: f32) {
        let counts = self.doc.session.counts();
        self.probe.status = StatusReport {
            frames: self.probe.frames,
            collected: counts.collected,
            selected: counts.selected,
            rejected: counts.rejected,
            strokes: self.strokes().len(),
            revision: self.fingerprint(),
            streamlines: self.probe.status.streamlines,
            render_rebuilds: self.layers.cache.rebuilds(),
            frame_cpu_ms_p50: self.probe.times.percentile(0.5),
            frame_cpu_ms_p95: self.probe.times.percentile(0.95),
            last_error: self.messages.last_error.clone(),
            m: self.doc.session.model().len(),
            gp_update_ms: self.probe.gp_update_ms,
            render_ms: self.probe.status.render_ms,
            trajectories: self.layers.launched,
            particles: self.layers.particles.len(),
            convergence: self.controls.display.convergence.then(|| self.layers.convergence.status()),
            refactor: self.jobs.live_params.status(),
            replay: self.jobs.replay.as_ref().map(RunningReplay::progress),
            bench: self.probe.bench.as_ref().map(|b| b.report().clone()),
            narrow: self.layout.narrow,
            drawer_open: self.layout.drawer_open,
            legend: !self.layout.narrow || self.layout.legend_open,
            help_open: self.controls.help,
            hint: self.layers.hint_visible,
            mode: match self.controls.mode {
                Mode::Draw => "draw",
                Mode::Launch => "launch",
            },
            canvas: self.canvas.rect.map_or([0.0; 4], |r| [r.min.x, r.min.y, r.max.x, r.max.y]),
            canvas_px: self.canvas.rect.map_or([0; 4], |r| picture::device_region(r, ppp)),
            pixels_per_point: ppp,
            view: [self.canvas.view.center[0], self.canvas.view.center[1], self.canvas.view.scale],
            pictures: self.io.pictures,
            widgets: std::mem::take(&mut self.layout.widgets),
        };
        if let Some(sink) = &self.probe.sink
            && let Ok(mut slot) = sink.try_borrow_mut()
        {
            slot.clone_from(&self.probe.status);
        }
    }
}

impl eframe::App for GpmdsApp {
    /// The canvas background (the central panel has no fill of its own).
    fn clear_color(&self, _: &egui::Visuals) -> [f32; 4] {
        palette::BACKGROUND.to_normalized_gamma_f32()
    }

    fn ui(&mut self, ui: &mut Ui, frame: &mut eframe::Frame) {
        self.show(ui, frame.info().cpu_usage);
    }

    /// Persists the session (as its share link) whenever it changed since the last save.
    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.layers.hint.save(storage);
        let fingerprint = self.fingerprint();
        // Scripted pages (benchmark, examples) never overwrite the user's saved session.
        if self.doc.persist && self.doc.saved_rev != Some(fingerprint) {
            share_io::save_session(storage, &self.doc.session);
            self.doc.saved_rev = Some(fingerprint);
        }
    }

    /// Checked every second; [`eframe::App::save`] writes only after a change.
    fn auto_save_interval(&self) -> std::time::Duration {
        std::time::Duration::from_secs(1)
    }
}

/// What the user asked for in [`session_section`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct SessionAction {
    save: bool,
    share: bool,
    seds_from_strokes: bool,
    cancel_seds: bool,
}

/// Save / share the session and learn the original dynamics from the drawn strokes (SEDS).
fn session_section(ui: &mut Ui, seds_running: bool, note: Option<&str>) -> SessionAction {
    let mut action = SessionAction::default();
    ui.heading("Session");
    ui.horizontal(|ui| {
        action.save = ui
            .button("Save")
            .on_hover_text("Download the session as JSON (open it again, or drop it here)")
            .clicked();
        action.share =
            ui.button("Share link").on_hover_text("Put the whole session into the page's URL").clicked();
    });
    ui.horizontal(|ui| {
        action.seds_from_strokes = ui
            .add_enabled(!seds_running, egui::Button::new("SEDS from strokes"))
            .on_hover_text("Learn a globally stable base system from the strokes drawn so far")
            .clicked();
        action.cancel_seds = ui.add_enabled(seds_running, egui::Button::new("Cancel SEDS")).clicked();
    });
    if let Some(note) = note {
        ui.label(note);
    }
    action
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
