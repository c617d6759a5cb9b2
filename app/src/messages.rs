//! What the app tells the user, in one place: the last error ([`AppError`]), the last note (a file
//! saved, a session loaded) and the running job's line (SEDS), shown at the foot of the panel.

use egui::{Color32, Ui};

use super::picture::PictureError;
use gpmds::interactive::demos::DemosError;

/// Everything that can go wrong in the app; each message names what failed and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AppError {
    /// The core refused (bad settings, a file that does not parse, a failed replay...).
    #[error(transparent)]
    Core(#[from] gpmds::Error),
    /// A shared link or the stored session could not be read.
    #[error(transparent)]
    Share(#[from] gpmds::share::ShareError),
    /// A demonstrations file could not be used.
    #[error(transparent)]
    Demos(#[from] DemosError),
    /// No picture came out of the renderer.
    #[error(transparent)]
    Picture(#[from] PictureError),
    /// Reading or writing outside the app failed (browser, file system, text decoding), in its own
    /// words.
    #[error("{0}")]
    Io(String),
    /// A job over frames gave up, in its own words.
    #[error("{0}")]
    Job(String),
    /// A replay was started from a history that changed since.
    #[error("the history changed during the replay; nothing was replayed")]
    StaleReplay,
    /// `what` failed because of `source`.
    #[error("{what}: {source}")]
    Failed {
        /// What was being done, e.g. "settings not applied".
        what: String,
        /// Why it failed.
        source: Box<AppError>,
    },
}

impl From<String> for AppError {
    fn from(message: String) -> Self {
        Self::Io(message)
    }
}

impl AppError {
    /// `self` as the reason `what` failed.
    pub fn context(self, what: impl Into<String>) -> Self {
        Self::Failed { what: what.into(), source: Box::new(self) }
    }
}

/// The messages shown to the user.
#[derive(Debug, Clone, Default)]
pub struct Messages {
    error: Option<AppError>,
    note: Option<String>,
    job: Option<String>,
}

impl Messages {
    /// The last error, until an action succeeds.
    pub fn error(&self) -> Option<&AppError> {
        self.error.as_ref()
    }

    /// The last note.
    pub fn note(&self) -> Option<&str> {
        self.note.as_deref()
    }

    /// The running (or last) job's line.
    pub fn job(&self) -> Option<&str> {
        self.job.as_deref()
    }

    /// Shows `error` (replacing the last one).
    pub fn fail(&mut self, error: impl Into<AppError>) {
        self.error = Some(error.into());
    }

    /// An action succeeded: the last error goes.
    pub fn clear_error(&mut self) {
        self.error = None;
    }

    /// Shows `note` (`None`: no note).
    pub fn set_note(&mut self, note: Option<String>) {
        self.note = note;
    }

    /// Shows the job line `text`.
    pub fn set_job(&mut self, text: impl Into<String>) {
        self.job = Some(text.into());
    }

    /// The one place messages are drawn: job line, note, then the error in red.
    pub fn show(&self, ui: &mut Ui) {
        if let Some(job) = &self.job {
            ui.label(job);
        }
        if let Some(note) = &self.note {
            ui.label(note);
        }
        if let Some(e) = &self.error {
            ui.colored_label(Color32::from_rgb(255, 110, 110), e.to_string());
        }
    }
}
