//! The demonstrations panel (open / feed / clear / learn SEDS, settings, metrics) and the loaded
//! demonstrations' layer (dots on the canvas); the data side is [`gpmds::interactive::demos`].

use egui::{Color32, Ui};

use super::canvas::screen_of;
use super::layer::{Layer, PaintCx};
use gpmds::interactive::demos::{DemosState, Feeder};

/// Dot colour of loaded demonstrations.
const DOT: Color32 = Color32::from_rgb(230, 60, 60);

/// What the user asked for in [`demos_panel`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DemosAction {
    /// "Open…" pressed: start the file picker.
    pub open: bool,
    /// "Feed" pressed: [`DemosState::start_feed`] was called; the app should call
    /// [`DemosState::feed_frame`] each frame.
    pub feed: bool,
    /// "Clear" pressed: the demonstrations were dropped.
    pub clear: bool,
    /// "Learn SEDS" pressed: start a [`super::seds_job::SedsJob`] from the loaded demonstrations.
    pub learn_seds: bool,
}

/// The demonstrations panel: open / feed / clear / learn SEDS, settings, metrics and the last error.
pub fn demos_panel(ui: &mut Ui, state: &mut DemosState) -> DemosAction {
    let mut action = DemosAction::default();
    ui.heading("Demonstrations");
    ui.horizontal(|ui| {
        action.open = ui.button("Open…").on_hover_text("A LASA .mat shape or a demo,t,x,y CSV").clicked();
        let loaded = state.loaded.is_some();
        if ui.add_enabled(loaded && state.feeder.is_none(), egui::Button::new("Feed")).clicked() {
            state.start_feed();
            action.feed = true;
        }
        if ui.add_enabled(loaded, egui::Button::new("Clear")).clicked() {
            *state = DemosState {
                subsample: state.subsample,
                per_frame: state.per_frame,
                repair: state.repair,
                ..Default::default()
            };
            action.clear = true;
        }
        action.learn_seds = ui.add_enabled(loaded, egui::Button::new("Learn SEDS")).clicked();
    });
    ui.add(egui::Slider::new(&mut state.subsample, 1..=50).text("every n-th sample"));
    ui.add(egui::Slider::new(&mut state.per_frame, 1..=50).text("pairs per frame"));
    ui.checkbox(&mut state.repair, "repair pass").on_hover_text(
        "After the demonstrations, offer each sample again where the original system followed it \
         and the reshaped flow no longer does (as gpmds-eval trains)",
    );
    if let Some(d) = &state.loaded {
        ui.label(format!(
            "{}: {} demos, {} samples, 1 unit = {:.1} data units",
            d.name(),
            d.demos().len(),
            d.sample_count(),
            d.scale()
        ));
    }
    if let Some(p) = state.feeder.as_ref().map(Feeder::progress) {
        ui.add(egui::ProgressBar::new(p.offered as f32 / p.total.max(1) as f32).text(format!(
            "{} {}/{}",
            if p.repairing { "repairing" } else { "feeding" },
            p.offered,
            p.total
        )));
    }
    if let Some(m) = state.metrics {
        let updating = if state.metrics_updating() { "  (updating)" } else { "" };
        ui.monospace(format!("Vrmse {:.3}   e_dot {:.3}{updating}", m.vrmse, m.edot));
    }
    action
}

/// The loaded demonstrations, if any.
pub struct Demos;

impl Layer for Demos {
    /// Every 4th sample as a small red dot. O(samples / 4) shapes.
    fn paint(&mut self, cx: &PaintCx<'_>) -> bool {
        let Some(demos) = cx.demos else { return false };
        for p in demos.demos().iter().flat_map(|d| d.pos.iter().step_by(4)) {
            cx.painter.circle_filled(screen_of(cx.to_screen, *p), 1.6, DOT);
        }
        false
    }
}
