//! What a stroke keeps besides its training pairs: the raw pen samples (for drawing), and what
//! feeding it did (for the caller's counters).

/// One raw pen sample: time (seconds) and position.
#[derive(Debug, Clone, PartialEq)]
pub struct PenSample {
    /// Time stamp in seconds; non-decreasing within a stroke.
    pub t: f64,
    /// Position (the model's dimension).
    pub x: Vec<f64>,
}

/// The raw samples of one stroke, oldest first. Empty for demonstrations added as pairs; for a loaded
/// session file, the training positions at time 0 (the file keeps no pen samples).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PenStroke {
    /// Samples in time order.
    pub samples: Vec<PenSample>,
}

/// What offering samples to the model did: points added to [`super::Session::points`] and how many of
/// them were selected into the GP.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Offered {
    /// Training pairs offered (each is one new point record).
    pub offered: usize,
    /// Of those, pairs the model selected.
    pub accepted: usize,
}

impl Offered {
    /// Both counts summed.
    pub fn plus(self, other: Offered) -> Offered {
        Offered { offered: self.offered + other.offered, accepted: self.accepted + other.accepted }
    }
}

/// How [`super::Session::end_stroke`] went.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StrokeEnd {
    /// What flushing the stroke's last samples offered.
    pub flushed: Offered,
    /// True if the stroke became a history entry (it produced at least one pair).
    pub recorded: bool,
}
