//! The side panel (or the narrow screens' toolbar and drawer), what its changes do to the base
//! system and the model, and the jobs they start (live hyperparameters, replays, the fit).

use super::*;

impl GpmdsApp {
    pub(super) fn apply(&mut self, changes: Changes) {
        // Over a learned base the sliders' settings may equal the last applied ones: any pick applies.
        if changes.base && (self.controls.base != self.doc.applied_base || self.learned_base().is_some()) {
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
        if changes.view3d {
            self.show_space();
        }
        if changes.picture && !self.io.picture.busy() {
            self.io.picture = picture::PictureJob::Requested;
        }
        self.canvas.needs_fit |= changes.fit_view;
    }

    /// Switches the original dynamics to the sliders': a replay spread over frames (drawing the current
    /// corrections over the new base meanwhile) for a large model, at once otherwise.
    pub(super) fn apply_base(&mut self) {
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
                self.messages.clear_error();
            }
            Err(e) => {
                self.messages.fail(AppError::from(e).context("original dynamics not changed"));
                self.controls.base = self.doc.applied_base;
            }
        }
    }

    /// Components K of the session's original dynamics when it is a learned SEDS model.
    pub(super) fn learned_base(&self) -> Option<usize> {
        match self.doc.session.model().base() {
            BaseDynamics::Seds(seds) => Some(seds.components()),
            _ => None,
        }
    }

    /// A slider being dragged replaces its own running replay (`same`); any other one finishes first.
    pub(super) fn replace_or_settle_replay(&mut self, same: fn(After) -> bool) {
        if self.jobs.replay.as_ref().is_some_and(|r| same(r.after())) {
            self.jobs.replay = None;
        }
        self.settle_replay();
    }

    /// Shows why `settings` were refused and puts the sliders back to the model's.
    pub(super) fn settings_refused(&mut self, e: gpmds::Error) {
        self.messages.fail(AppError::from(e).context("settings not applied"));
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

    pub(super) fn apply_model(&mut self, reselect: bool) {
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
                    self.messages.clear_error();
                }
                Err(e) => self.settings_refused(e),
            }
            return;
        }
        let result = self.doc.session.set_settings(settings, reselect);
        match result {
            Ok(()) => {
                self.doc.epoch += 1;
                self.messages.clear_error();
            }
            Err(e) => self.settings_refused(e),
        }
    }

    /// Applies `settings` except the GP hyperparameters now and starts the live change of those: the
    /// preview is drawn from this frame on, the exact refactor runs in [`Self::step_params_change`].
    pub(super) fn start_params_change(&mut self, settings: gpmds::model::ModelSettings) {
        let others = gpmds::model::ModelSettings { gp: self.doc.session.model().settings().gp, ..settings };
        let started = self
            .doc
            .session
            .set_settings(others, false)
            .and_then(|()| self.jobs.live_params.start(self.doc.session.model(), settings.gp));
        self.doc.epoch += 1;
        match started {
            Ok(()) => self.messages.clear_error(),
            Err(e) => self.settings_refused(e),
        }
    }

    /// One frame's share of the exact refactor, applied when complete; all of it if `hurry` (a stroke
    /// begins). A stroke or any other change of the model meanwhile finishes it at once (blocking, as
    /// the slider did before).
    pub(super) fn step_params_change(&mut self, hurry: bool) {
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
                        let settings = gpmds::model::ModelSettings {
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

    /// True when replays of the history are large enough to spread over frames.
    pub(super) fn replays_live(&self) -> bool {
        self.doc.session.points().len() >= replay_job::LIVE_MIN_OFFERS
    }

    /// Finishes a running replay now (blocking): anything that edits the session first waits for it.
    pub(super) fn settle_replay(&mut self) {
        if let Some(running) = self.jobs.replay.take() {
            let (_, outcome) = running.step(&mut self.doc.session, true);
            self.replay_outcome(outcome);
        }
    }

    /// One frame's share of a running replay, and its Cancel button.
    pub(super) fn step_replay(&mut self) {
        let Some(running) = self.jobs.replay.take() else { return };
        let (left, outcome) = running.step(&mut self.doc.session, false);
        self.jobs.replay = left;
        self.replay_outcome(outcome);
    }

    pub(super) fn cancel_replay(&mut self) {
        if let Some(running) = self.jobs.replay.take() {
            self.replay_outcome(Outcome::Cancelled(running.after()));
        }
    }

    pub(super) fn replay_outcome(&mut self, outcome: Outcome) {
        match outcome {
            Outcome::Running => {}
            Outcome::Finished(Ok(true), after) => {
                match after {
                    After::Base(base) => self.doc.applied_base = base,
                    After::Seds => self.messages.set_job(SEDS_LEARNED),
                    After::Rejudge => {}
                    After::Undo => self.undone(),
                    After::Redo => {}
                }
                self.doc.epoch += 1;
                self.messages.clear_error();
            }
            Outcome::Finished(Ok(false), _) => {
                self.messages.fail(AppError::StaleReplay);
                self.controls.base = self.doc.applied_base;
            }
            Outcome::Finished(Err(e), _) => {
                self.messages.fail(AppError::from(e).context("replay failed, nothing changed"));
                self.controls.base = self.doc.applied_base;
            }
            Outcome::Cancelled(after) => {
                // The preview, if any, goes: redraw from the session's model.
                self.doc.epoch += 1;
                match after {
                    After::Base(_) => self.controls.base = self.doc.applied_base,
                    After::Seds => self.messages.set_job("SEDS result discarded"),
                    After::Rejudge | After::Undo | After::Redo => {}
                }
            }
        }
    }

    pub(super) fn start_fit(&mut self) {
        let params = FitParams::default();
        match HyperparameterFit::new(self.doc.session.model().gp(), params) {
            Ok(fit) => {
                self.jobs.fit = Some(RunningFit { fit, max_iters: params.max_iters });
                self.messages.clear_error();
            }
            Err(e) => self.messages.fail(AppError::from(e).context("cannot fit")),
        }
    }

    /// Two iterations of the running fit per frame; applies the result when done.
    pub(super) fn step_fit(&mut self) {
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

    /// The wide layout: the side panel of every control.
    pub(super) fn side_panel(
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
    pub(super) fn narrow_panels(
        &mut self,
        ui: &mut Ui,
        info: PanelInfo<'_>,
        rects: &mut WidgetRects,
    ) -> (Changes, DemosAction, SessionAction) {
        let planar = self.layout.view == ViewKind::Planar;
        let history = if planar { info.history } else { self.space.history() };
        let bar = egui::Panel::top("toolbar").show(ui, |ui| {
            let open = self.layout.drawer_open;
            layout::toolbar(ui, &mut self.controls, open, history, info.examples, (rects, planar))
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
    pub(super) fn panel_contents(
        &mut self,
        ui: &mut Ui,
        info: PanelInfo<'_>,
        rects: &mut WidgetRects,
    ) -> (Changes, DemosAction, SessionAction) {
        let seds_running = self.jobs.seds.is_some();
        if self.layout.view == ViewKind::Spatial {
            let asked = view3d::panel(ui, &mut self.space, (rects, info.prefix));
            self.apply_space(asked, ui.ctx());
            ui.separator();
            let session = session_section(ui, None);
            self.messages.show(ui);
            return (Changes::default(), DemosAction::default(), session);
        }
        let changes = controls::panel(ui, &mut self.controls, info, rects);
        ui.separator();
        let data = demos::demos_panel(ui, &mut self.io.data);
        ui.separator();
        let session = session_section(ui, Some(seds_running));
        self.messages.show(ui);
        (changes, data, session)
    }

    /// Shows the 3-D view; the first time, with the Fig. 1 example (an empty 3-D view says little).
    pub(super) fn show_space(&mut self) {
        let untouched = self.space.session().points().is_empty() && self.space.history() == (0, 0);
        if untouched {
            self.load_fig1();
        }
        self.layout.view = ViewKind::Spatial;
        self.layout.drawer_open = false;
    }

    /// Carries out what the 3-D panel asked for.
    fn apply_space(&mut self, asked: view3d::SpaceChanges, ctx: &egui::Context) {
        if asked.fig1 {
            self.load_fig1();
        }
        let edits = [
            (asked.undo, Space::undo as fn(&mut Space) -> Result<(), AppError>),
            (asked.redo, Space::redo),
            (asked.clear, Space::clear),
        ];
        for (pressed, edit) in edits {
            if pressed && let Err(e) = edit(&mut self.space) {
                self.messages.fail(e);
            }
        }
        if asked.clear_launched {
            self.space.clear_launched();
        }
        if asked.reset_camera {
            self.space.reset_camera();
        }
        if asked.open {
            self.io.inbox.open_picker(ctx);
        }
        if asked.planar {
            self.layout.view = ViewKind::Planar;
        }
    }
}
