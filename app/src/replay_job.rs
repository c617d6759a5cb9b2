//! Replays of the session's history (a new base system from the sliders or from SEDS, "Re-judge all
//! samples", an undo past a deletion, clear or prune, a redo) spread over frames, with progress and a cancel button over the canvas.
//!
//! The canvas shows a preview meanwhile where one exists (for a new base: the current corrections over
//! it, `GpMds::preview_base`), else the session's current model, until the replay is installed
//! (`gpmds::session::Replay`: bit for bit the blocking result). A replay costs the sum of the
//! history's adds, about M^3 / 3 multiply-adds at M points (half a second and more in the browser at
//! M = 1000), so it gets [`FRAME_BUDGET_MS`] per frame.

use egui::{Align2, Ui};

use gpmds::error::Result;
use gpmds::model::GpMds;
use gpmds::session::{Replay, Session};

use super::controls::BaseSettings;
use gpmds::clock;

/// Histories with fewer offered samples replay at once. The replay's cost is the history's (every
/// sample offered again), not the current model's: undoing a clear of M = 1000 starts from M = 0.
pub const LIVE_MIN_OFFERS: usize = 300;
/// CPU per frame given to a replay.
pub const FRAME_BUDGET_MS: f64 = 20.0;
/// Work units between two looks at the clock (an offer is O(M), O(M^2) if selected).
const UNITS_PER_CHECK: usize = 8;

/// What the app does once the replay is installed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum After {
    /// The original dynamics changed to these settings.
    Base(BaseSettings),
    /// The original dynamics became the SEDS model just learned.
    Seds,
    /// Every sample was judged again.
    Rejudge,
    /// The last operation was undone.
    Undo,
    /// The last undone operation was redone.
    Redo,
}

/// A replay in progress.
#[derive(Debug)]
pub struct RunningReplay {
    replay: Replay,
    after: After,
    /// What to draw meanwhile, if not the session's current model.
    preview: Option<GpMds>,
    /// The replay's work is done; it is installed at the next step, so that the frame redrawing the
    /// field for the new model does not also carry a frame's share of replay.
    complete: bool,
}

/// What a frame's step or the overlay asks of the app.
#[derive(Debug)]
pub enum Outcome {
    /// Still running.
    Running,
    /// Installed in the session (or refused as stale: then `Ok(false)`); do the `After` part.
    Finished(Result<bool>, After),
    /// The user cancelled: nothing changed; undo the `After` part's slider, if any.
    Cancelled(After),
}

impl RunningReplay {
    /// A replay to step, and what completes it.
    pub fn new(replay: Replay, after: After) -> Self {
        Self { replay, after, preview: None, complete: false }
    }

    /// Draws `preview` until the replay lands (e.g. the current corrections over a new base).
    pub fn with_preview(mut self, preview: GpMds) -> Self {
        self.preview = Some(preview);
        self
    }

    /// The model to draw while the replay runs, if not the session's.
    pub fn preview(&self) -> Option<&GpMds> {
        self.preview.as_ref()
    }

    /// Replays for about [`FRAME_BUDGET_MS`] and installs the result in `session` at the step after
    /// the one that completed it (the install redraws the whole field); with `hurry`, replays
    /// everything left and installs at once.
    pub fn step(mut self, session: &mut Session, hurry: bool) -> (Option<Self>, Outcome) {
        let t0 = clock::now_ms();
        while !self.complete {
            match self.replay.step(if hurry { usize::MAX } else { UNITS_PER_CHECK }) {
                Ok(true) if hurry => break,
                Ok(true) => {
                    self.complete = true;
                    return (Some(self), Outcome::Running);
                }
                Ok(false) if clock::now_ms() - t0 < FRAME_BUDGET_MS => {}
                Ok(false) => return (Some(self), Outcome::Running),
                Err(e) => return (None, Outcome::Finished(Err(e), self.after)),
            }
        }
        let after = self.after;
        (None, Outcome::Finished(session.finish_replay(self.replay), after))
    }

    /// The progress overlay at the top of the canvas `rect`: what is replayed, a bar, and Cancel.
    /// Returns true if Cancel was clicked.
    pub fn overlay(&self, ui: &Ui, rect: egui::Rect) -> bool {
        let (done, total) = self.replay.progress();
        let what = match self.after {
            After::Base(_) => "New original dynamics: re-deriving every target",
            After::Seds => "SEDS learned: re-deriving every target over it",
            After::Rejudge => "Re-judging every sample",
            After::Undo => "Undo: replaying the history",
            After::Redo => "Redo: replaying the stroke",
        };
        let mut cancel = false;
        egui::Area::new(egui::Id::unique("replay_progress"))
            .fixed_pos(rect.center_top() + egui::vec2(0.0, 12.0))
            .pivot(Align2::CENTER_TOP)
            .show(ui.ctx(), |ui| {
                egui::Frame::popup(ui.style()).show(ui, |ui| {
                    ui.horizontal(|ui| {
                        ui.label(what);
                        let fraction = if total == 0 { 1.0 } else { done as f32 / total as f32 };
                        ui.add(egui::ProgressBar::new(fraction).desired_width(140.0).show_percentage());
                        cancel = ui.button("Cancel").clicked();
                    });
                });
            });
        cancel
    }

    /// What completes this replay (for a cancel).
    pub fn after(&self) -> After {
        self.after
    }

    /// Work units done and in all.
    pub fn progress(&self) -> (usize, usize) {
        self.replay.progress()
    }
}
