//! What the app tells the user: the last error and the last note.

/// The messages shown to the user.
#[derive(Debug, Clone, Default)]
pub struct Messages {
    pub last_error: Option<String>,
    pub note: Option<String>,
}
