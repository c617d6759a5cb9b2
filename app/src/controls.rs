//! The side panel: one small function per section, each returning what it changed so the app knows
//! what to recompute. Sliders only produce plain settings; the app hands them to the core, whose
//! `check()` decides (an invalid combination shows a message and changes nothing).

use egui::{RichText, Ui};
use gpmds::dynamics::Preset;
use gpmds::model::PruneRule;
pub use gpmds::start::{BaseKind, BaseSettings, ModelSliders, app_model_settings, same_bits};

use super::heatmap::HeatLayer;
use super::layout::record;
use super::stats;
use gpmds::interactive::status::{StatusReport, WidgetRects};

/// How the canvas draws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplaySettings {
    /// Distance between streamlines in screen points.
    pub spacing_px: f32,
    /// Streamline width in points.
    pub line_width: f32,
    /// Draw arrowheads along streamlines.
    pub arrows: bool,
    /// Draw the grid, axes and tick labels.
    pub axes: bool,
    /// Animated particles.
    pub particles: bool,
    /// Particle density in [0, 1] (fraction of the maximum count).
    pub particle_density: f32,
    /// Overlay the original dynamics' streamlines faintly.
    pub original_overlay: bool,
    /// Colour layer under the streamlines.
    pub heat: HeatLayer,
    /// Draw the training points.
    pub points: bool,
    /// Shade where starts fail to reach the attractor (see [`super::convergence`]). On by default: it is
    /// paused while a stroke is drawn, so drawing frames pay only for its texture quad.
    pub convergence: bool,
}

impl Default for DisplaySettings {
    fn default() -> Self {
        Self {
            spacing_px: 24.0,
            line_width: 1.3,
            arrows: true,
            axes: true,
            particles: true,
            particle_density: 0.2,
            original_overlay: false,
            heat: HeatLayer::Influence,
            points: true,
            convergence: true,
        }
    }
}

/// What the canvas does with a left click/drag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Left-drag demonstrates; click selects a point.
    #[default]
    Draw,
    /// Left click launches a trajectory.
    Launch,
}

/// Everything the panel can change.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Controls {
    /// Original dynamics.
    pub base: BaseSettings,
    /// Model settings.
    pub model: ModelSliders,
    /// Drawing options.
    pub display: DisplaySettings,
    /// Canvas mode.
    pub mode: Mode,
    /// Show the help overlay.
    pub help: bool,
}

/// What the user changed this frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Changes {
    /// The original dynamics settings changed.
    pub base: bool,
    /// Model sliders changed (apply to future samples).
    pub model: bool,
    /// "Re-judge all" was pressed (replay the history under the current settings).
    pub reselect: bool,
    /// Drawing options changed.
    pub display: bool,
    /// "Fit view" was pressed.
    pub fit_view: bool,
    /// "Undo" was pressed.
    pub undo: bool,
    /// "Redo" was pressed.
    pub redo: bool,
    /// "Clear all" was pressed.
    pub clear: bool,
    /// "Clear trajectories" was pressed.
    pub clear_trajectories: bool,
    /// "Fit hyperparameters" was pressed.
    pub fit_hyperparameters: bool,
    /// An example was chosen (index into the examples list).
    pub example: Option<usize>,
    /// "Save picture" was pressed.
    pub picture: bool,
    /// "3-D" was pressed (show the 3-D view).
    pub view3d: bool,
}

/// Progress of a running hyperparameter fit, for display.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitProgress {
    /// Iterations done.
    pub iterations: u64,
    /// Iteration cap.
    pub max_iters: u64,
    /// Log likelihood at the start and now.
    pub log_likelihood: (f64, f64),
    /// Finished.
    pub done: bool,
}

/// What the panel shows but does not own.
#[derive(Debug, Clone, Copy)]
pub struct PanelInfo<'a> {
    /// The last published status.
    pub status: &'a StatusReport,
    /// Undo / redo depths.
    pub history: (usize, usize),
    /// Names of the examples.
    pub examples: &'a [&'static str],
    /// The hyperparameter fit, if one ran.
    pub fit: Option<FitProgress>,
    /// Prefix of the names under which the panel's controls are recorded (`""` or `"drawer."`).
    pub prefix: &'static str,
    /// Components K of the SEDS model that is the original dynamics, if one is (learned, not set by
    /// the family and sliders).
    pub learned_base: Option<usize>,
}

/// The original-dynamics section: family, rate and swirl (eigenvalues `-rate (1 +- i tan swirl)`, so
/// every choice the sliders allow is stable). While a learned SEDS model (`learned`: its K) is the
/// original dynamics, the family reads "SEDS (learned)", the sliders are hidden (they do not describe
/// it), and picking any family, the one the sliders last had included, replaces it. Returns whether
/// the base should change.
pub fn base_section(ui: &mut Ui, base: &mut BaseSettings, learned: Option<usize>) -> bool {
    let before = *base;
    let shown = if learned.is_some() { "SEDS (learned)" } else { base.kind.label() };
    let mut picked = false;
    egui::ComboBox::from_label("family").selected_text(shown).show_ui(ui, |ui| {
        for kind in std::iter::once(BaseKind::Linear).chain(Preset::ALL.map(BaseKind::Preset)) {
            picked |= ui.selectable_value(&mut base.kind, kind, kind.label()).clicked();
        }
    });
    if let Some(k) = learned {
        ui.label(RichText::new(format!("SEDS, K = {k}: pick a family to replace it")).weak());
        return picked;
    }
    if base.kind == BaseKind::Linear {
        ui.add(egui::Slider::new(&mut base.rate, 0.1..=5.0).logarithmic(true).text("rate (1/s)"));
        ui.add(egui::Slider::new(&mut base.swirl_deg, -80.0..=80.0).text("swirl (deg)"));
        let t = base.swirl_deg.to_radians().tan();
        ui.label(RichText::new(format!("eigenvalues {:.2} ± {:.2}i", -base.rate, base.rate * t)).weak());
    }
    *base != before
}

/// GP hyperparameters on log sliders and the fit button; returns `(changed, fit_pressed)`.
pub fn gp_section(ui: &mut Ui, m: &mut ModelSliders, fit: Option<FitProgress>) -> (bool, bool) {
    let before = *m;
    ui.add(egui::Slider::new(&mut m.length_scale, 0.02..=2.0).logarithmic(true).text("length scale l"));
    ui.add(egui::Slider::new(&mut m.signal_std, 0.05..=5.0).logarithmic(true).text("sigma_f"));
    ui.add(egui::Slider::new(&mut m.noise_std, 1e-3..=1.0).logarithmic(true).text("sigma_n"));
    let running = fit.is_some_and(|f| !f.done);
    let pressed = ui.add_enabled(!running, egui::Button::new("Fit hyperparameters")).clicked();
    if let Some(f) = fit {
        let frac = f.iterations as f32 / f.max_iters.max(1) as f32;
        let text = if f.done {
            format!("done: log L {:.1} -> {:.1}", f.log_likelihood.0, f.log_likelihood.1)
        } else {
            format!("iteration {} / {}  (log L {:.1})", f.iterations, f.max_iters, f.log_likelihood.1)
        };
        ui.add(egui::ProgressBar::new(if f.done { 1.0 } else { frac }).text(text));
    }
    (*m != before, pressed)
}

/// Selection thresholds, direction-only, budget and guards; returns `(changed, rejudge_pressed)`.
pub fn learning_section(ui: &mut Ui, m: &mut ModelSliders) -> (bool, bool) {
    let before = *m;
    ui.horizontal(|ui| {
        ui.checkbox(&mut m.j1_on, "");
        ui.add_enabled(m.j1_on, egui::Slider::new(&mut m.j1, 0.0..=2.0).text("J1 max (speed)"));
    });
    ui.horizontal(|ui| {
        ui.checkbox(&mut m.j2_on, "");
        ui.add_enabled(m.j2_on, egui::Slider::new(&mut m.j2_deg, 0.0..=90.0).text("J2 max (deg)"));
    });
    ui.checkbox(&mut m.direction_only, "direction only (ignore speed)");
    ui.checkbox(&mut m.funnel_on, "funnel: strokes attract nearby paths")
        .on_hover_text("Virtual samples beside each stroke sample, turned towards the stroke");
    ui.horizontal(|ui| {
        ui.checkbox(&mut m.budget_on, "budget");
        ui.add_enabled(
            m.budget_on,
            egui::Slider::new(&mut m.max_points, 10..=5000).logarithmic(true).text("max M"),
        );
    });
    ui.add_enabled_ui(m.budget_on, |ui| {
        egui::ComboBox::from_label("prune")
            .selected_text(match m.prune {
                PruneRule::OldestNearby => "oldest nearby",
                PruneRule::Oldest => "oldest",
            })
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut m.prune, PruneRule::OldestNearby, "oldest nearby");
                ui.selectable_value(&mut m.prune, PruneRule::Oldest, "oldest");
            });
    });
    ui.label(RichText::new("Stability guards").strong());
    ui.add(egui::Slider::new(&mut m.speed_floor, 0.01..=0.5).text("speed floor"));
    ui.add(egui::Slider::new(&mut m.blend_inner, 0.0..=1.0).text("blend inner"));
    ui.add(egui::Slider::new(&mut m.blend_outer, 0.01..=1.5).text("blend outer"));
    let rejudge =
        ui.button("Re-judge all samples").on_hover_text("Replay every stroke under these settings").clicked();
    (*m != before, rejudge)
}

/// The display section.
pub fn display_section(ui: &mut Ui, display: &mut DisplaySettings) -> bool {
    let before = *display;
    egui::ComboBox::from_label("colour layer").selected_text(display.heat.label()).show_ui(ui, |ui| {
        for layer in HeatLayer::ALL {
            ui.selectable_value(&mut display.heat, layer, layer.label());
        }
    });
    ui.add(egui::Slider::new(&mut display.spacing_px, 12.0..=60.0).text("line spacing (px)"));
    ui.add(egui::Slider::new(&mut display.line_width, 0.5..=3.0).text("line width (px)"));
    ui.horizontal_wrapped(|ui| {
        ui.checkbox(&mut display.arrows, "arrows");
        ui.checkbox(&mut display.axes, "axes");
        ui.checkbox(&mut display.points, "points");
    });
    ui.checkbox(&mut display.original_overlay, "original flow overlay");
    // One row, so the panel is no taller than before the convergence layer (the sections below stay
    // in view on an 800-point window).
    ui.horizontal(|ui| {
        ui.checkbox(&mut display.particles, "particles");
        ui.checkbox(&mut display.convergence, "convergence").on_hover_text(
            "Shade the starts that do not reach the attractor: cycle, stall, too slow, diverged",
        );
    });
    ui.add_enabled(
        display.particles,
        egui::Slider::new(&mut display.particle_density, 0.02..=1.0).text("particle density"),
    );
    *display != before
}

/// Mode and history actions; records where the main ones are drawn in `rects` (names prefixed with
/// `prefix`).
pub fn actions_section(
    ui: &mut Ui,
    controls: &mut Controls,
    history: (usize, usize),
    changes: &mut Changes,
    (rects, prefix): (&mut WidgetRects, &str),
) {
    ui.horizontal(|ui| {
        let draw = ui.selectable_value(&mut controls.mode, Mode::Draw, "Draw");
        record(rects, prefix, "mode_draw", &draw);
        let launch = ui.selectable_value(&mut controls.mode, Mode::Launch, "Launch").on_hover_text(
            "A click (or a long-press) launches a trajectory; Shift+click does it in Draw mode too",
        );
        record(rects, prefix, "mode_launch", &launch);
    });
    ui.horizontal_wrapped(|ui| {
        let undo = ui.add_enabled(history.0 > 0, egui::Button::new("Undo"));
        record(rects, prefix, "undo", &undo);
        changes.undo = undo.clicked();
        changes.redo = ui.add_enabled(history.1 > 0, egui::Button::new("Redo")).clicked();
        changes.clear = ui.button("Clear all").clicked();
        changes.clear_trajectories = ui.button("Clear trajectories").clicked();
        changes.fit_view = ui.button("Fit view").clicked();
        let picture =
            ui.button("Save picture").on_hover_text("Download the canvas as a PNG at screen resolution");
        record(rects, prefix, "save_picture", &picture);
        changes.picture = picture.clicked();
        let help = ui.selectable_label(controls.help, "? Help").on_hover_text("Also: the ? key or F1");
        record(rects, prefix, "help", &help);
        if help.clicked() {
            controls.help = !controls.help;
        }
    });
}

/// The examples menu; returns the chosen index and the menu button's response.
pub fn examples_section(ui: &mut Ui, names: &[&'static str]) -> (Option<usize>, egui::Response) {
    let mut chosen = None;
    let menu = ui.menu_button("Examples", |ui| {
        for (i, name) in names.iter().enumerate() {
            if ui.add(egui::Button::new(*name).min_size(egui::vec2(0.0, 30.0))).clicked() {
                chosen = Some(i);
                ui.close();
            }
        }
    });
    (chosen, menu.response)
}

/// The whole panel. Cost: a few dozen widgets.
pub fn panel(ui: &mut Ui, controls: &mut Controls, info: PanelInfo<'_>, rects: &mut WidgetRects) -> Changes {
    let mut changes = Changes::default();
    ui.horizontal(|ui| {
        ui.heading("GP-MDS");
        ui.add_space(8.0);
        let (chosen, menu) = examples_section(ui, info.examples);
        changes.example = chosen;
        record(rects, info.prefix, "examples", &menu);
        let view3d = ui.button("3-D").on_hover_text("The 3-D view: the seed's Fig. 1, strokes on a plane");
        record(rects, info.prefix, "view_3d", &view3d);
        changes.view3d = view3d.clicked();
    });
    ui.label(RichText::new("Draw corrections; the flow bends under the pen").weak());
    ui.separator();
    actions_section(ui, controls, info.history, &mut changes, (rects, info.prefix));
    ui.separator();
    egui::CollapsingHeader::new("Original dynamics").default_open(true).show(ui, |ui| {
        changes.base = base_section(ui, &mut controls.base, info.learned_base);
    });
    egui::CollapsingHeader::new("Display").default_open(true).show(ui, |ui| {
        changes.display = display_section(ui, &mut controls.display);
    });
    egui::CollapsingHeader::new("GP hyperparameters").default_open(false).show(ui, |ui| {
        let (changed, fit) = gp_section(ui, &mut controls.model, info.fit);
        changes.model |= changed;
        changes.fit_hyperparameters = fit;
    });
    egui::CollapsingHeader::new("Selection, budget, guards").default_open(false).show(ui, |ui| {
        let (changed, rejudge) = learning_section(ui, &mut controls.model);
        changes.model |= changed;
        changes.reselect = rejudge;
    });
    egui::CollapsingHeader::new("Statistics")
        .default_open(true)
        .show(ui, |ui| stats::status_section(ui, info.status));
    egui::CollapsingHeader::new("Performance")
        .default_open(false)
        .show(ui, |ui| stats::performance_section(ui, info.status));
    changes
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpmds::dynamics::Dynamics as _;

    #[test]
    fn build_validates_and_places_the_attractor() {
        let mut base = BaseSettings { attractor: [0.5, -1.0], ..Default::default() };
        let sys = base.build().unwrap();
        assert_eq!(sys.attractor(), &[0.5, -1.0]);
        base.swirl_deg = 90.0;
        assert!(base.build().is_err());
        base.kind = BaseKind::Preset(Preset::Bend);
        assert!(base.build().is_ok());
    }

    #[test]
    fn change_detection_ignores_unused_values_and_sees_nan_as_itself() {
        let a =
            BaseSettings { kind: BaseKind::Preset(Preset::Bend), rate: f64::NAN, ..BaseSettings::default() };
        assert_eq!(a, a, "a NaN rate must not look like a change every frame");
        assert_eq!(a, BaseSettings { rate: 2.0, swirl_deg: 10.0, ..a }, "a preset ignores rate and swirl");
        let lin = BaseSettings::default();
        assert_ne!(lin, BaseSettings { rate: 2.0, ..lin });
        assert_ne!(lin, BaseSettings { attractor: [0.1, 0.0], ..lin });
        assert_eq!(BaseSettings { swirl_deg: f64::NAN, ..lin }, BaseSettings { swirl_deg: f64::NAN, ..lin });
        let m = ModelSliders { j1: f64::NAN, ..ModelSliders::default() };
        assert_eq!(m, m);
        assert_ne!(m, ModelSliders::default());
        assert_ne!(ModelSliders::default(), ModelSliders { budget_on: true, ..ModelSliders::default() });
    }
}
