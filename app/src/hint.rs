//! The first-visit hint ("draw a stroke across the flow"): shown on an empty canvas until the user's
//! first stroke, then never again in this browser (remembered in eframe's storage, i.e. the page's
//! localStorage on the web).

use egui::{Align2, Color32, CornerRadius, FontId, Painter, Rect, Stroke, StrokeKind, pos2, vec2};

/// Storage key of the "hint seen" flag.
pub const STORAGE_KEY: &str = "gpmds_hint_seen";

/// Whether the hint was seen, and whether that is stored yet.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Hint {
    /// The user has drawn a stroke (here or on an earlier visit).
    pub seen: bool,
    stored: bool,
}

impl Hint {
    /// The state as remembered in `storage` (unseen without storage).
    pub fn from_storage(storage: Option<&dyn eframe::Storage>) -> Self {
        let seen = storage.and_then(|s| s.get_string(STORAGE_KEY)).is_some_and(|v| v == "1");
        Self { seen, stored: seen }
    }

    /// Writes the flag once it is newly seen.
    pub fn save(&mut self, storage: &mut dyn eframe::Storage) {
        if self.seen && !self.stored {
            storage.set_string(STORAGE_KEY, "1".to_owned());
            self.stored = true;
        }
    }
}

/// Paints the hint centred near the bottom of `canvas` (clear of the legend at the top right and of
/// the coordinate read-out at the bottom right). O(1) shapes.
pub fn paint(painter: &Painter, canvas: Rect, text: Color32, background: Color32, accent: Color32) {
    let title =
        painter.layout_no_wrap("Draw a stroke across the flow".to_owned(), FontId::proportional(17.0), text);
    let sub = painter.layout(
        "drag with a finger, a pen or the mouse: the flow bends to follow it".to_owned(),
        FontId::proportional(12.5),
        text.gamma_multiply(0.8),
        (canvas.width() - 48.0).max(120.0),
    );
    let size = vec2(title.size().x.max(sub.size().x), title.size().y + 4.0 + sub.size().y) + vec2(28.0, 18.0);
    let at = Align2::CENTER_BOTTOM.anchor_size(pos2(canvas.center().x, canvas.bottom() - 48.0), size);
    painter.rect(at, CornerRadius::same(10), background, Stroke::new(1.5, accent), StrokeKind::Inside);
    let top = at.top() + 9.0;
    painter.galley(pos2(at.center().x - 0.5 * title.size().x, top), title.clone(), text);
    painter.galley(pos2(at.center().x - 0.5 * sub.size().x, top + title.size().y + 4.0), sub, text);
}
