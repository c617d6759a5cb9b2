//! Files and jobs around the document: examples, sessions from links, storage and dropped files,
//! demonstrations, SEDS, the saved picture.

use super::*;
use gpmds::demo_csv::{CsvDemos, parse_csv_bytes};

impl GpmdsApp {
    /// Loads example `index` of [`examples::all`] (replaces the session). Unknown index: no change.
    pub fn load_example(&mut self, index: usize) {
        let Some(ex) = examples::all().into_iter().nth(index) else { return };
        let base = match ex.base.build() {
            Ok(b) => b,
            Err(e) => return self.messages.fail(e),
        };
        let settings = self.controls.model.settings(self.doc.session.model().settings());
        let mut session = match Session::new(base, settings, *self.doc.session.demo_params()) {
            Ok(s) => s,
            Err(e) => return self.messages.fail(e),
        };
        for path in &ex.strokes {
            if session.begin_stroke().is_err() {
                continue;
            }
            for &(t, x) in path {
                if let Err(e) = session.push_sample(t, &x) {
                    self.messages.fail(e);
                }
            }
            session.end_stroke();
        }
        self.doc.session = session;
        self.layout.view = ViewKind::Planar;
        self.controls.base = ex.base;
        self.doc.applied_base = ex.base;
        self.layers.trajectories.clear();
        self.doc.picked = None;
        self.canvas.needs_fit = true;
        self.doc.epoch += 1;
        self.messages.clear_error();
    }

    /// Restores the session from the page's link (`#s1.…`, shown in the view of its dimension) or,
    /// without one, from storage: the 2-D and the 3-D session and the view shown last. A bad link or
    /// stored session shows a message and keeps the default session.
    pub fn restore(mut self, storage: Option<&dyn eframe::Storage>) -> Self {
        if let Some(found) = share_io::session_from_url() {
            match found {
                Ok(session) => self.replace_session(session),
                Err(e) => self.messages.fail(AppError::from(e).context("saved session not loaded")),
            }
            return self;
        }
        let saved = [share_io::load_space_session(storage), share_io::load_session(storage)];
        let view = storage.and_then(|s| s.get_string(share_io::VIEW_KEY));
        let mut failed = Vec::new();
        for found in saved.into_iter().flatten() {
            match found {
                Ok(session) => self.replace_session(session),
                Err(e) => failed.push(AppError::from(e).context("saved session not loaded")),
            }
        }
        self.layout.view = if view.as_deref() == Some("3d") { ViewKind::Spatial } else { ViewKind::Planar };
        // (After the loads: installing a session clears the message line.)
        for e in failed {
            self.messages.fail(e);
        }
        self
    }

    /// Opens a file's bytes: a session (`.json`) replaces the current one, a LASA `.mat` or a
    /// `demo,t,x,y` CSV loads demonstrations. A bad file shows a message and changes nothing.
    pub fn open_bytes(&mut self, name: &str, bytes: &[u8]) {
        if name.to_ascii_lowercase().ends_with(".json") {
            let parsed = std::str::from_utf8(bytes)
                .map_err(|e| AppError::Io(e.to_string()))
                .and_then(|text| Session::from_json(text).map_err(AppError::from));
            match parsed {
                Ok(session) => {
                    self.replace_session(session);
                    self.messages.set_note(Some(format!("loaded {name}")));
                }
                Err(e) => self.messages.fail(e.context(format!("{name} not loaded"))),
            }
        } else if let Ok(demos @ CsvDemos::Spatial(_)) = parse_csv_bytes(bytes) {
            match self.space.load_demos(&demos) {
                Ok(()) => {
                    self.layout.view = ViewKind::Spatial;
                    self.messages
                        .set_note(Some(format!("loaded {name}: {} demonstrations in 3-D", demos.len())));
                    self.messages.clear_error();
                }
                Err(e) => self.messages.fail(e.context(format!("{name} not loaded"))),
            }
        } else {
            match self.io.data.load(name, bytes) {
                Ok(()) => {
                    self.io.data.metrics_job = None;
                    self.canvas.needs_fit = true;
                    self.messages.set_note(None);
                    self.messages.clear_error();
                }
                Err(e) => self.messages.fail(e),
            }
        }
    }

    /// The demonstrations panel state (loaded files, feeding, metrics).
    pub fn data(&self) -> &DemosState {
        &self.io.data
    }

    /// What the app tells the user (last error, note, job line).
    pub fn messages(&self) -> &Messages {
        &self.messages
    }

    /// Replaces the session (a loaded file, a link or storage); loaded strokes are drawn through
    /// their training positions.
    /// A 3-D session goes to the 3-D view, which is then shown.
    pub fn replace_session(&mut self, session: Session) {
        if session.model().base().dim() == 3 {
            self.space.install(session);
            self.layout.view = ViewKind::Spatial;
            self.messages.clear_error();
            return;
        }
        self.layout.view = ViewKind::Planar;
        self.controls.model = ModelSliders::from_settings(session.model().settings());
        self.doc.session = session;
        self.layers.trajectories.clear();
        self.doc.picked = None;
        self.jobs.fit = None;
        self.jobs.fit_progress = None;
        self.io.data.metrics_job = None;
        self.canvas.needs_fit = true;
        self.doc.epoch += 1;
        self.messages.clear_error();
    }

    /// Files (picked or dropped), the feeder, the SEDS job and the demonstration metrics.
    pub(super) fn data_frame(
        &mut self,
        ctx: &egui::Context,
        action: DemosAction,
        session_action: SessionAction,
    ) {
        self.io.inbox.collect_dropped(ctx);
        for item in self.io.inbox.take() {
            match item {
                Ok(file) => self.open_bytes(&file.name, &file.bytes),
                Err(e) => self.messages.fail(e),
            }
        }
        if action.open {
            self.io.inbox.open_picker(ctx);
        }
        let attractor = self.attractor().unwrap_or([0.0, 0.0]);
        if action.learn_seds {
            self.learn_seds_from_demos();
        }
        self.session_actions(session_action, attractor);
        match self.io.data.feed_frame(&mut self.doc.session) {
            Ok(false) => {}
            Ok(true) => ctx.request_repaint(),
            Err(e) => {
                self.messages.fail(AppError::from(e).context("feeding stopped"));
                ctx.request_repaint();
            }
        }
        self.step_seds(ctx);
        let revision = self.fingerprint();
        if self.io.data.metrics_frame(self.doc.session.model(), revision, METRICS_BUDGET_MS) {
            ctx.request_repaint();
        }
    }

    pub(super) fn session_actions(&mut self, action: SessionAction, attractor: [f64; 2]) {
        if action.save {
            match share_io::download("gpmds-session.json", self.shown_session().to_json().as_bytes()) {
                Ok(Some(path)) => self.messages.set_note(Some(format!("saved {}", path.display()))),
                Ok(None) => self.messages.set_note(Some("session downloaded".to_owned())),
                Err(e) => self.messages.fail(e.context("not saved")),
            }
        }
        if action.share {
            match share_io::session_to_url(self.shown_session()) {
                Ok(()) => {
                    self.messages.set_note(Some("link to this session is now in the address bar".to_owned()))
                }
                Err(e) => self.messages.fail(e.context("no link")),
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
                    Operation::Stroke(pairs) | Operation::Demonstration { pairs, .. } => Some(pairs),
                    // A repair re-offers pairs a demonstration brought already.
                    Operation::Repair { .. } | Operation::DeletePoint(_) | Operation::Clear => None,
                })
                .flatten()
                .collect();
            let job = seds_job::strokes_to_training_set(&pairs, &attractor)
                .and_then(|set| SedsJob::start(&set, &SedsParams::default()));
            self.start_seds(job);
        }
        if action.cancel_seds && self.jobs.seds.take().is_some() {
            self.messages.set_job("SEDS cancelled");
        }
    }

    /// "Learn SEDS": starts a fit to the loaded demonstrations (none loaded: nothing happens).
    pub(super) fn learn_seds_from_demos(&mut self) {
        let attractor = self.attractor().unwrap_or([0.0, 0.0]);
        if let Some(loaded) = &self.io.data.loaded {
            let params = SedsParams::default();
            self.start_seds(SedsJob::from_demos(loaded, self.io.data.subsample, attractor, &params));
        }
    }

    pub(super) fn start_seds(&mut self, job: gpmds::Result<SedsJob>) {
        match job {
            Ok(job) => {
                self.jobs.seds = Some(job);
                self.messages.set_job("SEDS: fitting the mixture");
            }
            Err(e) => self.messages.fail(AppError::from(e).context("SEDS not started")),
        }
    }

    pub(super) fn step_seds(&mut self, ctx: &egui::Context) {
        let Some(job) = self.jobs.seds.as_mut() else { return };
        match job.step_within(SEDS_BUDGET_MS) {
            JobState::Mixture { em_iteration } => {
                self.messages.set_job(format!("SEDS: fitting the mixture (EM iteration {em_iteration})"));
                ctx.request_repaint();
            }
            JobState::Running { iteration, loss } => {
                self.messages.set_job(format!("SEDS: iteration {iteration}, loss {loss:.4}"));
                ctx.request_repaint();
            }
            JobState::Done(base) if self.replays_live() => {
                self.jobs.seds = None;
                self.settle_replay();
                match self.doc.session.begin_set_base(base) {
                    Ok(replay) => self.jobs.replay = Some(RunningReplay::new(replay, After::Seds)),
                    Err(e) => self.messages.fail(AppError::from(e).context("SEDS result not applied")),
                }
            }
            JobState::Done(base) => {
                self.jobs.seds = None;
                match self.doc.session.set_base(base) {
                    Ok(()) => {
                        self.doc.epoch += 1;
                        self.messages.set_job(SEDS_LEARNED);
                    }
                    Err(e) => self.messages.fail(AppError::from(e).context("SEDS result not applied")),
                }
            }
            JobState::Failed(message) => {
                self.jobs.seds = None;
                self.messages.fail(AppError::Job(message).context("SEDS failed"));
            }
        }
    }

    /// Saves the picture once its frame has arrived (see [`picture::PictureJob`]).
    pub(super) fn poll_picture(&mut self, ctx: &egui::Context) {
        let Some(result) = self.io.picture.poll(ctx) else { return };
        let saved =
            result.map_err(AppError::from).and_then(|png| share_io::download("gpmds-picture.png", &png));
        match saved {
            Ok(path) => {
                self.io.pictures += 1;
                self.messages.set_note(Some(path.map_or_else(
                    || "picture downloaded".to_owned(),
                    |p| format!("picture saved: {}", p.display()),
                )));
            }
            Err(e) => self.messages.fail(e.context("picture not saved")),
        }
    }
}

/// What the user asked for in [`session_section`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct SessionAction {
    save: bool,
    share: bool,
    seds_from_strokes: bool,
    cancel_seds: bool,
}

/// CPU per frame given to the demonstration metrics (7000 LASA samples at M = 1000 take tens of
/// milliseconds in the browser).
const METRICS_BUDGET_MS: f64 = 3.0;
/// Wall time of SEDS training per frame ([`SedsJob::step_within`]). On `?bench=seds` it took the fit
/// from 78 frames and 5.2 s (five L-BFGS iterations a frame) to about 22 frames and 1.9 s.
const SEDS_BUDGET_MS: f64 = 8.0;

/// The job line once SEDS has replaced the original dynamics.
pub(super) const SEDS_LEARNED: &str = "SEDS learned: the flow follows the demonstrations; draw corrections";

/// Save / share the session and learn the original dynamics from the drawn strokes (SEDS).
/// `seds_running` is `None` in the 3-D view (SEDS is learned from 2-D strokes only: its row is hidden).
pub(super) fn session_section(ui: &mut Ui, seds_running: Option<bool>) -> SessionAction {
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
    let Some(seds_running) = seds_running else { return action };
    ui.horizontal(|ui| {
        action.seds_from_strokes = ui
            .add_enabled(!seds_running, egui::Button::new("SEDS from strokes"))
            .on_hover_text("Learn a globally stable base system from the strokes drawn so far")
            .clicked();
        action.cancel_seds = ui.add_enabled(seds_running, egui::Button::new("Cancel SEDS")).clicked();
    });
    action
}
