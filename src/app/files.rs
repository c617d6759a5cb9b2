//! Files and jobs around the document: examples, sessions from links, storage and dropped files,
//! demonstrations, SEDS, the saved picture.

use super::*;

impl GpmdsApp {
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

    pub(super) fn report_error(&mut self, message: String) {
        self.io.data.error = Some(message.clone());
        self.messages.last_error = Some(message);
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

    pub(super) fn session_actions(&mut self, action: SessionAction, attractor: [f64; 2]) {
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

    pub(super) fn start_seds(&mut self, job: crate::Result<SedsJob>) {
        match job {
            Ok(job) => {
                self.jobs.seds = Some(job);
                self.io.data.seds_status = Some("SEDS: fitting the mixture".to_owned());
            }
            Err(e) => self.report_error(format!("SEDS not started: {e}")),
        }
    }

    pub(super) fn step_seds(&mut self, ctx: &egui::Context) {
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

    /// Saves the picture once its frame has arrived (see [`picture::PictureJob`]).
    pub(super) fn poll_picture(&mut self, ctx: &egui::Context) {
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
}

/// What the user asked for in [`session_section`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct SessionAction {
    save: bool,
    share: bool,
    seds_from_strokes: bool,
    cancel_seds: bool,
}

/// Save / share the session and learn the original dynamics from the drawn strokes (SEDS).
pub(super) fn session_section(ui: &mut Ui, seds_running: bool, note: Option<&str>) -> SessionAction {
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
