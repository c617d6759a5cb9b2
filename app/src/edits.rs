//! Edits of the session from the pen, the history buttons and the keyboard; the session does them,
//! the app follows up.

use super::*;

impl GpmdsApp {
    pub(super) fn begin_stroke(&mut self) {
        // Pending model changes land first: a stroke must be judged by the model it is drawn on.
        self.step_params_change(true);
        self.settle_replay();
        if let Err(e) = self.doc.session.begin_stroke() {
            self.messages.fail(e);
        }
    }

    /// Ends the stroke being drawn; true if it became a history entry.
    pub(super) fn end_stroke(&mut self) -> bool {
        let t0 = clock::now_ms();
        let end = self.doc.session.end_stroke();
        self.note_accepted(end.flushed, t0);
        end.recorded
    }

    /// Offers one pen sample to the session (the GP learns at once).
    pub(super) fn feed(&mut self, s: Sample) {
        let t0 = clock::now_ms();
        let offered = self.doc.session.push_sample(s.t, &s.x).unwrap_or_else(|e| {
            self.messages.fail(e);
            Offered::default()
        });
        self.note_accepted(offered, t0);
    }

    /// Times the GP's share of the frame and the first selected sample (for the bench's latency).
    pub(super) fn note_accepted(&mut self, offered: Offered, t0: f64) {
        let now = clock::now_ms();
        self.probe.gp_ms += now - t0;
        let accepted = offered.accepted;
        if accepted > 0 {
            let (count, first) = self.probe.accepted_at.unwrap_or((0, now));
            self.probe.accepted_at = Some((count + accepted, first));
        }
    }

    /// Undoes the last stroke (or deletion / clear).
    pub fn undo(&mut self) {
        if self.layout.view == ViewKind::Spatial {
            if let Err(e) = self.space.undo() {
                self.messages.fail(e);
            }
            return;
        }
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
            Err(e) => self.messages.fail(e),
        }
    }

    /// Takes back the stroke being drawn (a gesture that became a pan or a long-press); not redoable.
    pub(super) fn cancel_stroke(&mut self) {
        self.settle_replay();
        let start = self.doc.session.cancel_stroke();
        self.undo_started(start);
        if !self.replays_live() {
            self.settle_replay();
        }
    }

    /// Follows up an undo the session started: done, or a replay to step over frames.
    pub(super) fn undo_started(&mut self, start: gpmds::Result<UndoStart>) {
        match start {
            Ok(UndoStart::Done) => self.undone(),
            Ok(UndoStart::Replay(replay)) => {
                self.jobs.replay = Some(RunningReplay::new(*replay, After::Undo))
            }
            Ok(UndoStart::Nothing) => {}
            Err(e) => self.messages.fail(e),
        }
    }

    /// The app's side of an undo the session did.
    pub(super) fn undone(&mut self) {
        self.doc.picked = None;
        self.doc.epoch += 1;
    }

    /// Redoes the last undone operation (spread over frames in a large model: a stroke's redo offers
    /// every one of its samples again).
    pub fn redo(&mut self) {
        if self.layout.view == ViewKind::Spatial {
            if let Err(e) = self.space.redo() {
                self.messages.fail(e);
            }
            return;
        }
        self.settle_replay();
        if self.replays_live() {
            if let Some(replay) = self.doc.session.begin_redo() {
                self.jobs.replay = Some(RunningReplay::new(replay, After::Redo));
            }
            return;
        }
        match self.doc.session.redo() {
            Ok(true) => self.doc.epoch += 1,
            Ok(false) => {}
            Err(e) => self.messages.fail(e),
        }
    }

    pub(super) fn clear(&mut self) {
        self.settle_replay();
        match self.doc.session.clear() {
            Ok(()) => {
                self.doc.picked = None;
                self.doc.epoch += 1;
            }
            Err(e) => self.messages.fail(e),
        }
    }

    pub(super) fn delete_picked(&mut self) {
        self.settle_replay();
        let Some(gp) =
            self.doc.picked.and_then(|i| self.doc.session.points().get(i)).and_then(|p| p.gp_index)
        else {
            return;
        };
        match self.doc.session.delete_point(gp) {
            Ok(()) => self.doc.epoch += 1,
            Err(e) => self.messages.fail(e),
        }
        self.doc.picked = None;
    }

    pub(super) fn keyboard(&mut self, ui: &Ui) {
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
}
