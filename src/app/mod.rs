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
mod params_change;
mod particles;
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

use std::cell::RefCell;
use std::rc::Rc;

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
use crate::render::{FieldKey, RenderCache};
use bench::{Bench, BenchKind, BenchStep};
use canvas::{CanvasInteraction, Sample, View, screen_of};
use controls::{Changes, Controls, FitProgress, Mode, ModelSliders, PanelInfo, app_model_settings};
use convergence::ConvergenceLayer;
use frame_parts::{FrameParts, Lap};
use heatmap::HeatTexture;
use params_change::{LiveParams, Step as ParamsStep};
use particles::{MAX_PARTICLES, Particles};
use replay_job::{After, Outcome, RunningReplay};
use status::{FrameTimes, StatusReport, WidgetRects};
use streamlines::LineStyle;
use trajectories::{MAX_TRAJECTORIES, Trajectory};

use demos::{DemosAction, DemosState};
use exit_after::ExitAfter;
use seds_job::{JobState, SedsJob};
use share_io::FileInbox;

pub use heatmap::HeatLayer;

/// Where the app publishes its [`StatusReport`] after every frame (read by the web entry's JS hook).
pub type StatusSink = Rc<RefCell<StatusReport>>;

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

/// A hyperparameter fit running a few iterations per frame.
struct RunningFit {
    fit: HyperparameterFit,
    max_iters: u64,
}

/// The gpmds app state.
pub struct GpmdsApp {
    controls: Controls,
    applied_base: controls::BaseSettings,
    session: Session,
    epoch: u64,
    view: View,
    needs_fit: bool,
    interaction: CanvasInteraction,
    cache: RenderCache,
    heat: HeatTexture,
    convergence: ConvergenceLayer,
    point_sprite: training::DiscSprite,
    particles: Particles,
    trajectories: Vec<Trajectory>,
    launched: usize,
    picked: Option<usize>,
    fit: Option<RunningFit>,
    fit_progress: Option<FitProgress>,
    /// GP hyperparameter changes: preview shown at once, exact refactor spread over frames.
    live_params: LiveParams,
    /// A replay of the history (new base, re-judge, undo past a deletion) spread over frames.
    replay: Option<RunningReplay>,
    bench: Option<Bench>,
    exit_after: Option<ExitAfter>,
    pending_example: Option<usize>,
    accepted_at: Option<(usize, f64)>,
    gp_ms: f64,
    /// This frame's parts so far (for the bench); `grid` and `lines` are zero without a rebuild.
    parts: FrameParts,
    gp_update_ms: Option<f32>,
    times: FrameTimes,
    frames: u64,
    last_error: Option<String>,
    to_screen: Option<RectTransform>,
    status: StatusReport,
    sink: Option<StatusSink>,
    data: DemosState,
    inbox: FileInbox,
    seds: Option<SedsJob>,
    metrics_rev: Option<u64>,
    note: Option<String>,
    saved_rev: Option<u64>,
    persist: bool,
    /// Narrow screen (see [`layout::NARROW_WIDTH`]) as of the last frame.
    narrow: bool,
    drawer_open: bool,
    /// On narrow screens the legends fold away behind a button (open when true).
    legend_open: bool,
    hint: hint::Hint,
    hint_visible: bool,
    picture: picture::PictureJob,
    pictures: usize,
    canvas_rect: Option<Rect>,
    widgets: WidgetRects,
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
        Self {
            applied_base: controls.base,
            session: default_session(&controls.base),
            controls,
            epoch: 1,
            view: View::default(),
            needs_fit: true,
            interaction: CanvasInteraction::default(),
            cache: RenderCache::default(),
            heat: HeatTexture::default(),
            convergence: ConvergenceLayer::default(),
            point_sprite: training::DiscSprite::default(),
            particles: Particles::default(),
            trajectories: Vec::new(),
            launched: 0,
            picked: None,
            fit: None,
            fit_progress: None,
            live_params: LiveParams::default(),
            replay: None,
            bench: None,
            exit_after: None,
            pending_example: None,
            accepted_at: None,
            gp_ms: 0.0,
            parts: FrameParts::default(),
            gp_update_ms: None,
            times: FrameTimes::default(),
            frames: 0,
            last_error: None,
            to_screen: None,
            status: StatusReport::default(),
            sink: None,
            data: DemosState::default(),
            inbox: FileInbox::default(),
            seds: None,
            metrics_rev: None,
            note: None,
            saved_rev: None,
            persist: true,
            narrow: false,
            drawer_open: false,
            legend_open: false,
            hint: hint::Hint::default(),
            hint_visible: false,
            picture: picture::PictureJob::Idle,
            pictures: 0,
            canvas_rect: None,
            widgets: WidgetRects::new(),
        }
    }

    /// Takes the first-visit hint's state from `storage` (it stays away once a stroke was drawn in
    /// this browser; without storage it shows until the first stroke of this run).
    pub fn with_hint_from(mut self, storage: Option<&dyn eframe::Storage>) -> Self {
        self.hint = hint::Hint::from_storage(storage);
        self
    }

    /// Marks the first-visit hint as seen (as after a first stroke), e.g. for scripted runs.
    pub fn without_hint(mut self) -> Self {
        self.hint.seen = true;
        self
    }

    /// Whether the drawer (narrow screens) is open.
    pub fn drawer_open(&self) -> bool {
        self.drawer_open
    }

    /// The drawing canvas as of the last frame (points).
    pub fn canvas_rect(&self) -> Option<Rect> {
        self.canvas_rect
    }

    /// Publishes the status into `sink` after every frame.
    pub fn with_status_sink(mut self, sink: StatusSink) -> Self {
        self.sink = Some(sink);
        self
    }

    /// Runs a scripted benchmark (see [`bench`]) from the next frame on.
    pub fn with_bench(mut self, kind: Option<BenchKind>) -> Self {
        self.bench = kind.map(Bench::new);
        self.persist &= kind.is_none();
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
        self.convergence = ConvergenceLayer::with_budget_ms(ms);
        self
    }

    /// The convergence layer's last finished map, if any.
    pub fn convergence_map(&self) -> Option<&crate::convergence::ConvergenceMap> {
        self.convergence.map()
    }

    /// Closes the window by itself once a scripted run is over, if `Some` (see [`exit_after`]).
    pub fn with_exit_after(mut self, exit: Option<ExitAfter>) -> Self {
        self.exit_after = exit;
        self
    }

    /// Loads example `index` (see [`examples::NAMES`]) on the first frame, if `Some`.
    pub fn with_example(mut self, index: Option<usize>) -> Self {
        self.pending_example = index;
        self.persist &= index.is_none();
        self
    }

    /// Style shared by the native and web entries: dark theme.
    pub fn setup_context(ctx: &egui::Context) {
        ctx.set_theme(egui::Theme::Dark);
    }

    /// Raw strokes currently shown (the session's after its last clear), oldest first.
    pub fn strokes(&self) -> &[PenStroke] {
        let strokes = self.session.strokes();
        strokes.get(self.session.since_clear().strokes..).unwrap_or_default()
    }

    /// The stroke being drawn, if any.
    pub fn current_stroke(&self) -> Option<&PenStroke> {
        self.session.active_stroke()
    }

    /// The session (model, points, history).
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// The reshaped model.
    pub fn model(&self) -> &GpMds {
        self.session.model()
    }

    /// Launched trajectories.
    pub fn trajectories(&self) -> &[Trajectory] {
        &self.trajectories
    }

    /// The status as of the last frame.
    pub fn status(&self) -> &StatusReport {
        &self.status
    }

    /// The controls (for tests: the current mode and settings).
    pub fn controls_mut(&mut self) -> &mut Controls {
        &mut self.controls
    }

    /// The world point under screen position `p` as of the last frame (`None` before the first).
    pub fn screen_to_world(&self, p: Pos2) -> Option<[f64; 2]> {
        self.to_screen.map(|t| convert::to_world(t.inverse().transform_pos(p)))
    }

    /// The screen position of world point `w` (its first two coordinates) as of the last frame.
    pub fn world_to_screen(&self, w: impl AsRef<[f64]>) -> Option<Pos2> {
        let w = convert::planar(w.as_ref())?;
        self.to_screen.map(|t| screen_of(&t, w))
    }

    /// Loads example `index` of [`examples::all`] (replaces the session). Unknown index: no change.
    pub fn load_example(&mut self, index: usize) {
        let Some(ex) = examples::all().into_iter().nth(index) else { return };
        let base = match ex.base.build() {
            Ok(b) => b,
            Err(e) => return self.last_error = Some(e.to_string()),
        };
        let settings = self.controls.model.settings(self.session.model().settings());
        let mut session = match Session::new(base, settings, *self.session.demo_params()) {
            Ok(s) => s,
            Err(e) => return self.last_error = Some(e.to_string()),
        };
        for path in &ex.strokes {
            if session.begin_stroke().is_err() {
                continue;
            }
            for &(t, x) in path {
                if let Err(e) = session.push_sample(t, &x) {
                    self.last_error = Some(e.to_string());
                }
            }
            session.end_stroke();
        }
        self.session = session;
        self.controls.base = ex.base;
        self.applied_base = ex.base;
        self.trajectories.clear();
        self.picked = None;
        self.needs_fit = true;
        self.epoch += 1;
        self.last_error = None;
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
                    self.note = Some(format!("loaded {name}"));
                }
                Err(e) => self.report_error(format!("{name} not loaded: {e}")),
            }
        } else if self.data.load(name, bytes) {
            self.metrics_rev = None;
            self.needs_fit = true;
            self.note = None;
        } else {
            self.last_error = self.data.error.clone();
        }
    }

    /// The demonstrations panel state (loaded files, feeding, metrics, last data error).
    pub fn data(&self) -> &DemosState {
        &self.data
    }

    /// Replaces the session (a loaded file, a link or storage); loaded strokes are drawn through
    /// their training positions.
    pub fn replace_session(&mut self, session: Session) {
        self.controls.model = ModelSliders::from_settings(session.model().settings());
        self.session = session;
        self.trajectories.clear();
        self.picked = None;
        self.fit = None;
        self.fit_progress = None;
        self.metrics_rev = None;
        self.needs_fit = true;
        self.epoch += 1;
        self.last_error = None;
        self.data.error = None;
    }

    /// Changes whenever what is shown may have changed: the model's revision plus the app's epoch
    /// (bumped on session replacement, base or settings changes, undo/redo).
    fn fingerprint(&self) -> u64 {
        self.session.model().revision() + (self.epoch << 32)
    }

    fn report_error(&mut self, message: String) {
        self.data.error = Some(message.clone());
        self.last_error = Some(message);
    }

    /// Files (picked or dropped), the feeder, the SEDS job and the demonstration metrics.
    fn data_frame(&mut self, ctx: &egui::Context, action: DemosAction, session_action: SessionAction) {
        self.inbox.collect_dropped(ctx);
        for item in self.inbox.take() {
            match item {
                Ok(file) => self.open_bytes(&file.name, &file.bytes),
                Err(e) => self.report_error(e),
            }
        }
        if action.open {
            self.inbox.open_picker(ctx);
        }
        let attractor = self.attractor().unwrap_or([0.0, 0.0]);
        if action.learn_seds
            && let Some(loaded) = &self.data.loaded
        {
            self.start_seds(SedsJob::from_demos(
                loaded,
                self.data.subsample,
                attractor,
                &SedsParams::default(),
            ));
        }
        self.session_actions(session_action, attractor);
        if self.data.feed_frame(&mut self.session) {
            ctx.request_repaint();
        }
        self.step_seds(ctx);
        let revision = self.fingerprint();
        if self.data.loaded.is_some() && self.data.feeder.is_none() && self.metrics_rev != Some(revision) {
            self.data.refresh_metrics(self.session.model());
            self.metrics_rev = Some(revision);
        }
    }

    fn session_actions(&mut self, action: SessionAction, attractor: [f64; 2]) {
        if action.save {
            match share_io::download("gpmds-session.json", self.session.to_json().as_bytes()) {
                Ok(Some(path)) => self.note = Some(format!("saved {}", path.display())),
                Ok(None) => self.note = Some("session downloaded".to_owned()),
                Err(e) => self.report_error(format!("not saved: {e}")),
            }
        }
        if action.share {
            match share_io::session_to_url(&self.session) {
                Ok(()) => self.note = Some("link to this session is now in the address bar".to_owned()),
                Err(e) => self.report_error(format!("no link: {e}")),
            }
        }
        if action.seds_from_strokes {
            let pairs: Vec<_> = self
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
        if action.cancel_seds && self.seds.take().is_some() {
            self.data.seds_status = Some("SEDS cancelled".to_owned());
        }
    }

    fn start_seds(&mut self, job: crate::Result<SedsJob>) {
        match job {
            Ok(job) => {
                self.seds = Some(job);
                self.data.seds_status = Some("SEDS: fitting the mixture".to_owned());
            }
            Err(e) => self.report_error(format!("SEDS not started: {e}")),
        }
    }

    fn step_seds(&mut self, ctx: &egui::Context) {
        let Some(job) = self.seds.as_mut() else { return };
        match job.step(5) {
            JobState::Running { iteration, loss } => {
                self.data.seds_status = Some(format!("SEDS: iteration {iteration}, loss {loss:.4}"));
                ctx.request_repaint();
            }
            JobState::Done(base) if self.replays_live() => {
                self.seds = None;
                self.settle_replay();
                match self.session.begin_set_base(base) {
                    Ok(replay) => self.replay = Some(RunningReplay::new(replay, After::Seds)),
                    Err(e) => self.report_error(format!("SEDS result not applied: {e}")),
                }
            }
            JobState::Done(base) => {
                self.seds = None;
                match self.session.set_base(base) {
                    Ok(()) => {
                        self.epoch += 1;
                        self.data.seds_status = Some(
                            "SEDS learned: the flow follows the demonstrations; draw corrections".to_owned(),
                        );
                    }
                    Err(e) => self.report_error(format!("SEDS result not applied: {e}")),
                }
            }
            JobState::Failed(message) => {
                self.seds = None;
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
            self.times.push(ms);
        }
        self.gp_ms = 0.0;
        self.accepted_at = None;
        if let Some(i) = self.pending_example.take() {
            self.load_example(i);
        }
        self.parts = FrameParts::default();
        self.run_bench(cpu_ms);
        let status = self.status.clone();
        let info = PanelInfo {
            status: &status,
            history: self.session.history_depth(),
            examples: &examples::NAMES,
            fit: self.fit_progress,
            prefix: "",
        };
        let ctx = ui.ctx().clone();
        self.poll_picture(&ctx);
        let screen = ui.max_rect();
        self.narrow = layout::is_narrow(screen);
        self.drawer_open &= self.narrow;
        let mut rects = WidgetRects::new();
        let mut lap = Lap::start();
        let (changes, data_action, session_action) = if self.narrow {
            self.narrow_panels(ui, info, &mut rects)
        } else {
            self.side_panel(ui, info, &mut rects)
        };
        self.widgets = rects;
        self.parts.panel = lap.split();
        self.apply(changes);
        self.data_frame(&ctx, data_action, session_action);
        self.step_fit();
        self.step_params_change(false);
        self.step_replay();
        self.keyboard(ui);
        // No fill: the canvas background is the clear colour (see `clear_color`), which saves the
        // renderer one blended quad over the whole canvas every frame.
        egui::CentralPanel::default().frame(egui::Frame::NONE).show(ui, |ui| {
            self.canvas(ui);
        });
        if self.controls.help && !self.picture.busy() {
            let mut open = true;
            let width = (screen.width() - 24.0).min(420.0);
            let offset =
                if self.narrow { egui::Vec2::ZERO } else { egui::vec2(0.5 * layout::PANEL_WIDTH, 0.0) };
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
        if let Some(canvas) = self.canvas_rect {
            self.picture.start(&ctx, canvas);
        }
        if self.gp_ms > 0.0 {
            self.gp_update_ms = Some(self.gp_ms as f32);
        }
        if let Some(b) = self.bench.as_mut() {
            let parts = FrameParts {
                gp: self.gp_ms as f32,
                update: (clock::now_ms() - t_update) as f32,
                ..self.parts
            };
            b.record_parts(parts, t_update);
        }
        self.frames += 1;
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
            layout::toolbar(ui, &mut self.controls, self.drawer_open, history, info.examples, rects)
        });
        let (tools, top) = (bar.inner, bar.response.rect.bottom());
        let screen = ui.max_rect();
        let mut out = (Changes::default(), DemosAction::default(), SessionAction::default());
        if self.drawer_open && !self.picture.busy() {
            let ctx = ui.ctx().clone();
            let drawer = layout::drawer_rect(screen, top);
            let beside = Rect::from_min_max(egui::pos2(drawer.right(), top), screen.max);
            if layout::scrim(&ctx, beside) {
                self.drawer_open = false;
            }
            let info = PanelInfo { prefix: "drawer.", ..info };
            out = layout::drawer(&ctx, drawer, |ui| self.panel_contents(ui, info, rects));
            let r = drawer;
            rects.insert("drawer".to_owned(), [r.min.x, r.min.y, r.max.x, r.max.y]);
        }
        if tools.menu {
            self.drawer_open = !self.drawer_open;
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
        let seds_running = self.seds.is_some();
        let changes = controls::panel(ui, &mut self.controls, info, rects);
        ui.separator();
        let data = demos::demos_panel(ui, &mut self.data);
        ui.separator();
        let session = session_section(ui, seds_running, self.note.as_deref());
        (changes, data, session)
    }

    /// Saves the picture once its frame has arrived (see [`picture::PictureJob`]).
    fn poll_picture(&mut self, ctx: &egui::Context) {
        let Some(result) = self.picture.poll(ctx) else { return };
        let saved =
            result.map_err(|e| e.to_string()).and_then(|png| share_io::download("gpmds-picture.png", &png));
        match saved {
            Ok(path) => {
                self.pictures += 1;
                self.note = Some(path.map_or_else(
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
        let Some(exit) = self.exit_after else { return };
        let bench_running = self.bench.as_ref().is_some_and(|b| !b.report().done);
        if exit.due(self.frames, bench_running) {
            self.exit_after = None;
            eprintln!("{}", exit_after::status_line(&self.status));
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        } else {
            ctx.request_repaint();
        }
    }

    fn run_bench(&mut self, cpu_ms: Option<f32>) {
        let Some(bench) = self.bench.as_mut() else { return };
        let busy = self.live_params.is_running() || self.replay.is_some();
        bench.observe(self.session.model().settings().gp.length_scale, busy, clock::now_ms());
        let step = bench.tick(cpu_ms, self.session.model().len());
        match step {
            BenchStep::Fill(strokes) => {
                for pairs in strokes {
                    if let Err(e) = self.session.add_pairs(pairs) {
                        self.last_error = Some(e.to_string());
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
        if let Err(e) = self.session.begin_stroke() {
            self.last_error = Some(e.to_string());
        }
    }

    /// Ends the stroke being drawn; true if it became a history entry.
    fn end_stroke(&mut self) -> bool {
        let t0 = clock::now_ms();
        let end = self.session.end_stroke();
        self.note_accepted(end.flushed, t0);
        end.recorded
    }

    /// Offers one pen sample to the session (the GP learns at once).
    fn feed(&mut self, s: Sample) {
        let t0 = clock::now_ms();
        let offered = self.session.push_sample(s.t, &s.x).unwrap_or_else(|e| {
            self.last_error = Some(e.to_string());
            Offered::default()
        });
        self.note_accepted(offered, t0);
    }

    /// Times the GP's share of the frame and the first selected sample (for the bench's latency).
    fn note_accepted(&mut self, offered: Offered, t0: f64) {
        let now = clock::now_ms();
        self.gp_ms += now - t0;
        let accepted = offered.accepted;
        if accepted > 0 {
            let (count, first) = self.accepted_at.unwrap_or((0, now));
            self.accepted_at = Some((count + accepted, first));
        }
    }

    fn apply(&mut self, changes: Changes) {
        if changes.base && self.controls.base != self.applied_base {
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
            self.trajectories.clear();
        }
        if changes.fit_hyperparameters {
            self.start_fit();
        }
        if let Some(i) = changes.example {
            self.load_example(i);
            self.drawer_open = false;
        }
        if changes.picture && !self.picture.busy() {
            self.picture = picture::PictureJob::Requested;
        }
        self.needs_fit |= changes.fit_view;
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
                return self.session.set_base(b).map(|()| None);
            }
            let preview = self.session.model().preview_base(b.clone())?;
            let replay = RunningReplay::new(self.session.begin_set_base(b)?, After::Base(self.controls.base));
            Ok(Some(replay.with_preview(preview)))
        });
        match result {
            Ok(replay) => {
                match replay {
                    Some(running) => self.replay = Some(running),
                    None => self.applied_base = self.controls.base,
                }
                self.epoch += 1;
                self.last_error = None;
            }
            Err(e) => {
                self.last_error = Some(format!("original dynamics not changed: {e}"));
                self.controls.base = self.applied_base;
            }
        }
    }

    /// A slider being dragged replaces its own running replay (`same`); any other one finishes first.
    fn replace_or_settle_replay(&mut self, same: fn(After) -> bool) {
        if self.replay.as_ref().is_some_and(|r| same(r.after())) {
            self.replay = None;
        }
        self.settle_replay();
    }

    /// Shows why `settings` were refused and puts the sliders back to the model's.
    fn settings_refused(&mut self, e: crate::Error) {
        self.last_error = Some(format!("settings not applied: {e}"));
        self.controls.model = ModelSliders::from_settings(self.session.model().settings());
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
        let current = *self.session.model().settings();
        let settings = self.controls.model.settings(&current);
        let live = !reselect
            && settings.gp != current.gp
            && self.session.model().len() >= params_change::LIVE_MIN_POINTS
            && !self.session.stroke_active();
        if live {
            self.start_params_change(settings);
            return;
        }
        self.live_params.cancel();
        if reselect && self.replays_live() {
            self.replace_or_settle_replay(|a| a == After::Rejudge);
            match self.session.begin_rejudge(settings) {
                Ok(replay) => {
                    self.replay = Some(RunningReplay::new(replay, After::Rejudge));
                    self.last_error = None;
                }
                Err(e) => self.settings_refused(e),
            }
            return;
        }
        let result = self.session.set_settings(settings, reselect);
        match result {
            Ok(()) => {
                self.epoch += 1;
                self.last_error = None;
            }
            Err(e) => self.settings_refused(e),
        }
    }

    /// Applies `settings` except the GP hyperparameters now and starts the live change of those: the
    /// preview is drawn from this frame on, the exact refactor runs in [`Self::step_params_change`].
    fn start_params_change(&mut self, settings: crate::model::ModelSettings) {
        let others = crate::model::ModelSettings { gp: self.session.model().settings().gp, ..settings };
        let started = self
            .session
            .set_settings(others, false)
            .and_then(|()| self.live_params.start(self.session.model(), settings.gp));
        self.epoch += 1;
        match started {
            Ok(()) => self.last_error = None,
            Err(e) => self.settings_refused(e),
        }
    }

    /// One frame's share of the exact refactor, applied when complete; all of it if `hurry` (a stroke
    /// begins). A stroke or any other change of the model meanwhile finishes it at once (blocking, as
    /// the slider did before).
    fn step_params_change(&mut self, hurry: bool) {
        let hurry = hurry || self.session.stroke_active();
        let result = match self.live_params.step(self.session.model().revision(), hurry) {
            ParamsStep::Pending => return,
            ParamsStep::Failed(e) => Err(e),
            ParamsStep::Apply(job) => {
                let params = job.params();
                match self.session.finish_gp_params(*job) {
                    Ok(true) => Ok(()),
                    // The model changed under the job: apply the parameters directly.
                    Ok(false) => {
                        let settings =
                            crate::model::ModelSettings { gp: params, ..*self.session.model().settings() };
                        self.session.set_settings(settings, false)
                    }
                    Err(e) => Err(e),
                }
            }
        };
        self.epoch += 1;
        if let Err(e) = result {
            self.settings_refused(e);
        }
    }

    /// Undoes the last stroke (or deletion / clear).
    pub fn undo(&mut self) {
        if self.session.stroke_active() {
            self.end_stroke();
        }
        self.settle_replay();
        if self.replays_live() {
            let start = self.session.begin_undo();
            self.undo_started(start);
            return;
        }
        match self.session.undo() {
            Ok(true) => self.undone(),
            Ok(false) => {}
            Err(e) => self.last_error = Some(e.to_string()),
        }
    }

    /// Takes back the stroke being drawn (a gesture that became a pan or a long-press); not redoable.
    fn cancel_stroke(&mut self) {
        self.settle_replay();
        let start = self.session.cancel_stroke();
        self.undo_started(start);
        if !self.replays_live() {
            self.settle_replay();
        }
    }

    /// Follows up an undo the session started: done, or a replay to step over frames.
    fn undo_started(&mut self, start: crate::Result<UndoStart>) {
        match start {
            Ok(UndoStart::Done) => self.undone(),
            Ok(UndoStart::Replay(replay)) => self.replay = Some(RunningReplay::new(*replay, After::Undo)),
            Ok(UndoStart::Nothing) => {}
            Err(e) => self.last_error = Some(e.to_string()),
        }
    }

    /// The app's side of an undo the session did.
    fn undone(&mut self) {
        self.picked = None;
        self.epoch += 1;
    }

    /// True when replays of the history are large enough to spread over frames.
    fn replays_live(&self) -> bool {
        self.session.model().len() >= replay_job::LIVE_MIN_POINTS
    }

    /// Finishes a running replay now (blocking): anything that edits the session first waits for it.
    fn settle_replay(&mut self) {
        if let Some(running) = self.replay.take() {
            let (_, outcome) = running.step(&mut self.session, true);
            self.replay_outcome(outcome);
        }
    }

    /// One frame's share of a running replay, and its Cancel button.
    fn step_replay(&mut self) {
        let Some(running) = self.replay.take() else { return };
        let (left, outcome) = running.step(&mut self.session, false);
        self.replay = left;
        self.replay_outcome(outcome);
    }

    fn cancel_replay(&mut self) {
        if let Some(running) = self.replay.take() {
            self.replay_outcome(Outcome::Cancelled(running.after()));
        }
    }

    fn replay_outcome(&mut self, outcome: Outcome) {
        match outcome {
            Outcome::Running => {}
            Outcome::Finished(Ok(true), after) => {
                match after {
                    After::Base(base) => self.applied_base = base,
                    After::Seds => {
                        self.data.seds_status = Some(
                            "SEDS learned: the flow follows the demonstrations; draw corrections".to_owned(),
                        );
                    }
                    After::Rejudge => {}
                    After::Undo => self.undone(),
                }
                self.epoch += 1;
                self.last_error = None;
            }
            Outcome::Finished(Ok(false), _) => {
                self.last_error = Some("the history changed during the replay; nothing was replayed".into());
                self.controls.base = self.applied_base;
            }
            Outcome::Finished(Err(e), _) => {
                self.last_error = Some(format!("replay failed, nothing changed: {e}"));
                self.controls.base = self.applied_base;
            }
            Outcome::Cancelled(after) => {
                // The preview, if any, goes: redraw from the session's model.
                self.epoch += 1;
                match after {
                    After::Base(_) => self.controls.base = self.applied_base,
                    After::Seds => self.data.seds_status = Some("SEDS result discarded".to_owned()),
                    After::Rejudge | After::Undo => {}
                }
            }
        }
    }

    /// Redoes the last undone operation.
    pub fn redo(&mut self) {
        self.settle_replay();
        match self.session.redo() {
            Ok(true) => self.epoch += 1,
            Ok(false) => {}
            Err(e) => self.last_error = Some(e.to_string()),
        }
    }

    fn clear(&mut self) {
        self.settle_replay();
        match self.session.clear() {
            Ok(()) => {
                self.picked = None;
                self.epoch += 1;
            }
            Err(e) => self.last_error = Some(e.to_string()),
        }
    }

    fn delete_picked(&mut self) {
        self.settle_replay();
        let Some(gp) = self.picked.and_then(|i| self.session.points().get(i)).and_then(|p| p.gp_index) else {
            return;
        };
        match self.session.delete_point(gp) {
            Ok(()) => self.epoch += 1,
            Err(e) => self.last_error = Some(e.to_string()),
        }
        self.picked = None;
    }

    fn start_fit(&mut self) {
        let params = FitParams::default();
        match HyperparameterFit::new(self.session.model().gp(), params) {
            Ok(fit) => {
                self.fit = Some(RunningFit { fit, max_iters: params.max_iters });
                self.last_error = None;
            }
            Err(e) => self.last_error = Some(format!("cannot fit: {e}")),
        }
    }

    /// Two iterations of the running fit per frame; applies the result when done.
    fn step_fit(&mut self) {
        let Some(run) = self.fit.as_mut() else { return };
        let r = run.fit.step(2);
        self.fit_progress = Some(FitProgress {
            iterations: r.iterations,
            max_iters: run.max_iters,
            log_likelihood: (r.initial_log_likelihood, r.log_likelihood),
            done: r.done,
        });
        if r.done {
            self.fit = None;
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
                self.drawer_open = false;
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

    fn canvas(&mut self, ui: &mut Ui) {
        let rect = ui.max_rect();
        if self.needs_fit && rect.width() > 10.0 && rect.height() > 10.0 {
            self.view.fit(rect, self.content_bounds(), 24.0);
            self.needs_fit = false;
        }
        let draw = self.controls.mode == Mode::Draw && self.bench.as_ref().is_none_or(|b| b.report().done);
        let (response, input) = self.interaction.handle(ui, rect, &mut self.view, draw);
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
            self.hint.seen |= self.end_stroke();
        }
        self.canvas_rect = Some(rect);

        let to_screen = self.view.to_screen(rect);
        self.to_screen = Some(to_screen);
        let visible = self.view.visible(rect);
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
                self.picked = self.pick(p, &to_screen);
            }
        }

        let painter = ui.painter_at(rect);
        let display = self.controls.display;
        if display.axes {
            let style = axes::AxesStyle { grid: palette::GRID, axis: palette::AXIS, text: palette::TEXT };
            axes::paint(&painter, rect, visible, self.view.scale, &to_screen, style);
        }
        let shown = self
            .live_params
            .preview()
            .or_else(|| self.replay.as_ref().and_then(RunningReplay::preview))
            .unwrap_or(self.session.model());
        let key = FieldKey {
            epoch: self.epoch,
            revision: shown.revision(),
            spacing_px: display.spacing_px,
            coarse: self.session.stroke_active() || self.live_params.is_running(),
        };
        if display.original_overlay {
            let base = self.session.model().base();
            self.cache.refresh_base_lines(self.epoch, display.spacing_px, base, visible, self.view.scale);
        }
        self.cache.get(key, shown, visible, self.view.scale);
        let rebuilt = self.cache.rebuilt_last();
        if let Some((accepted, t_first)) = self.accepted_at
            && let Some(b) = self.bench.as_mut()
        {
            b.record_reflect(accepted, clock::now_ms() - t_first);
        }
        let stamp = self.cache.rebuilds();
        let Some(data) = self.cache.current() else { return };
        let field = data.field(self.session.model().base());
        let mut lap = Lap::start();
        self.heat.paint(ui.ctx(), &painter, &data.grid, stamp, display.heat, &to_screen);
        if display.convergence {
            self.convergence.paint(ui.ctx(), &painter, &to_screen);
        }
        if display.original_overlay {
            let style = LineStyle { width: 1.0, colour: palette::ORIGINAL, arrows: None };
            streamlines::paint_streamlines(&painter, self.cache.base_lines(), &to_screen, style);
        }
        let arrows =
            display.arrows.then(|| (4.0 * display.spacing_px / (0.25 * display.spacing_px)) as usize);
        let style = LineStyle { width: display.line_width, colour: palette::LINE, arrows };
        self.parts.heat = lap.split();
        streamlines::paint_streamlines(&painter, &data.lines, &to_screen, style);
        if let Some(demos) = &self.data.loaded {
            demos.paint(&painter, |w| screen_of(&to_screen, w));
        }
        let streamlines = data.lines.len();
        let render_ms = data.build_ms;
        if rebuilt {
            self.parts.grid = data.grid_ms as f32;
            self.parts.lines = (data.build_ms - data.grid_ms) as f32;
        }
        self.parts.shapes = lap.split();
        if display.particles {
            let area = visible.expand(0.02);
            let count = (f64::from(display.particle_density) * MAX_PARTICLES as f64 * f64::from(rect.area())
                / 1.0e6) as usize;
            let dt = f64::from(ui.input(|i| i.stable_dt)).clamp(0.0, 0.05);
            self.particles.step(&field, &area, count, dt);
            self.particles.paint(&painter, &field, &to_screen);
        } else {
            self.particles.step(&field, &visible, 0, 0.0);
        }
        self.parts.particles = lap.split();

        let point_from = self.session.since_clear().points;
        for stroke in self.strokes().iter().chain(self.session.active_stroke()) {
            paint_stroke(&painter, stroke, &to_screen);
        }
        if display.points {
            let style = training::PointStyle { selected: palette::SELECTED, rejected: palette::REJECTED };
            let sprite = self.point_sprite.id(ui.ctx());
            training::paint(
                &painter,
                self.session.points(),
                point_from,
                self.picked,
                &to_screen,
                style,
                sprite,
            );
        }
        let moving = trajectories::paint(&painter, &self.trajectories, &to_screen, now);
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
        if self.narrow {
            // A phone's canvas is too small for both legends: they fold away behind a button.
            let label = if self.legend_open { "Hide legend" } else { "Legend" };
            let button =
                Rect::from_min_size(rect.right_top() + egui::vec2(-112.0, 8.0), egui::vec2(104.0, 32.0));
            if ui.put(button, egui::Button::new(label)).clicked() {
                self.legend_open = !self.legend_open;
            }
            legend_area.min.y = button.max.y;
        }
        if !self.narrow || self.legend_open {
            let legend = legend::paint(&painter, legend_area, display.heat, display.original_overlay, style);
            if display.convergence {
                let at = legend.right_bottom() + egui::vec2(0.0, 8.0);
                self.convergence.paint_legend(&painter, at, palette::LEGEND_BG, palette::TEXT);
            }
        }
        let capturing = self.picture.busy();
        self.hint_visible = !self.hint.seen
            && self.bench.is_none()
            && !capturing
            && self.strokes().is_empty()
            && !self.session.stroke_active();
        if self.hint_visible {
            hint::paint(&painter, rect, palette::TEXT, palette::LEGEND_BG, palette::RAW);
        }
        if !capturing {
            self.hover(&painter, rect, &response, &input, &to_screen);
        }
        self.parts.shapes += lap.split();
        let converging = display.convergence
            && self.convergence.frame(
                stamp,
                &field,
                self.session.model().base(),
                visible,
                self.view.scale,
                self.session.model().settings().guards.blend_inner,
                self.session.stroke_active(),
            );
        self.parts.convergence = lap.split();
        if moving
            || converging
            || display.particles
            || self.bench.as_ref().is_some_and(|b| !b.report().done)
            || self.fit.is_some()
            || self.live_params.is_running()
            || self.replay.is_some()
        {
            ui.ctx().request_repaint();
        }
        if self.replay.as_ref().is_some_and(|r| r.overlay(ui, rect)) {
            self.cancel_replay();
        }
        self.status.streamlines = streamlines;
        if rebuilt {
            self.status.render_ms = Some(render_ms as f32);
        }
    }

    fn launch(&mut self, w: [f64; 2], now: f64) {
        if let Some(tr) = Trajectory::launch(self.session.model(), w, now) {
            if self.trajectories.len() >= MAX_TRAJECTORIES {
                self.trajectories.remove(0);
            }
            self.trajectories.push(tr);
            self.launched += 1;
        }
    }

    fn pick(&self, p: Pos2, to_screen: &RectTransform) -> Option<usize> {
        let from = self.session.since_clear().points;
        training::nearest(self.session.points(), from, p, to_screen, 8.0)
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
        if self.session.stroke_active() {
            return;
        }
        let Some(p) = response.hover_pos() else { return };
        let from = self.session.since_clear().points;
        let Some(i) = training::nearest(self.session.points(), from, p, to_screen, 8.0) else { return };
        let Some(rec) = self.session.points().get(i) else { return };
        training::tooltip(painter, rect, p, rec, palette::LEGEND_BG, palette::TEXT);
    }

    /// The attractor of the current dynamics.
    fn attractor(&self) -> Option<[f64; 2]> {
        let a = self.session.model().attractor();
        Some([*a.first()?, *a.get(1)?])
    }

    /// World box around the attractor (+-1.5) and every stroke sample.
    fn content_bounds(&self) -> geometry::Rect {
        let a = self.attractor().unwrap_or(self.controls.base.attractor);
        let mut b = geometry::Rect::from_center_half(a, [1.5, 1.5]).unwrap_or(geometry::Rect::UNIT);
        for x in self.strokes().iter().flat_map(|s| &s.samples).filter_map(|s| convert::planar(&s.x)) {
            b = b.union_point(x);
        }
        if let Some((lo, hi)) = self.data.loaded.as_ref().map(|d| d.bounds()) {
            b = b.union_point(lo).union_point(hi);
        }
        b
    }

    fn publish(&mut self, ppp: f32) {
        let counts = self.session.counts();
        self.status = StatusReport {
            frames: self.frames,
            collected: counts.collected,
            selected: counts.selected,
            rejected: counts.rejected,
            strokes: self.strokes().len(),
            revision: self.fingerprint(),
            streamlines: self.status.streamlines,
            render_rebuilds: self.cache.rebuilds(),
            frame_cpu_ms_p50: self.times.percentile(0.5),
            frame_cpu_ms_p95: self.times.percentile(0.95),
            last_error: self.last_error.clone(),
            m: self.session.model().len(),
            gp_update_ms: self.gp_update_ms,
            render_ms: self.status.render_ms,
            trajectories: self.launched,
            particles: self.particles.len(),
            convergence: self.controls.display.convergence.then(|| self.convergence.status()),
            refactor: self.live_params.status(),
            replay: self.replay.as_ref().map(RunningReplay::progress),
            bench: self.bench.as_ref().map(|b| b.report().clone()),
            narrow: self.narrow,
            drawer_open: self.drawer_open,
            legend: !self.narrow || self.legend_open,
            help_open: self.controls.help,
            hint: self.hint_visible,
            mode: match self.controls.mode {
                Mode::Draw => "draw",
                Mode::Launch => "launch",
            },
            canvas: self.canvas_rect.map_or([0.0; 4], |r| [r.min.x, r.min.y, r.max.x, r.max.y]),
            canvas_px: self.canvas_rect.map_or([0; 4], |r| picture::device_region(r, ppp)),
            pixels_per_point: ppp,
            view: [self.view.center[0], self.view.center[1], self.view.scale],
            pictures: self.pictures,
            widgets: std::mem::take(&mut self.widgets),
        };
        if let Some(sink) = &self.sink
            && let Ok(mut slot) = sink.try_borrow_mut()
        {
            slot.clone_from(&self.status);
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
        self.hint.save(storage);
        let fingerprint = self.fingerprint();
        // Scripted pages (benchmark, examples) never overwrite the user's saved session.
        if self.persist && self.saved_rev != Some(fingerprint) {
            share_io::save_session(storage, &self.session);
            self.saved_rev = Some(fingerprint);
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
