//! The side panel: one small function per section, each returning what it changed so the app knows
//! what to recompute.

use crate::dynamics::{BaseDynamics, LinearDynamics, Preset, PresetDynamics};
use egui::{Color32, RichText, Ui};

use super::status::StatusReport;

/// Which family of original dynamics is selected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseKind {
    /// `xdot = A (x - x*)` from the rate and swirl sliders.
    Linear,
    /// One of the nonlinear presets.
    Preset(Preset),
}

impl BaseKind {
    fn label(self) -> &'static str {
        match self {
            BaseKind::Linear => "linear",
            BaseKind::Preset(p) => p.label(),
        }
    }
}

/// Slider values for the original dynamics (unchecked: [`BaseSettings::build`] validates them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseSettings {
    /// Family.
    pub kind: BaseKind,
    /// Contraction rate (1/s) of the linear system, > 0.
    pub rate: f64,
    /// Swirl angle in degrees (|swirl| < 90); 0 is a node, larger spirals more.
    pub swirl_deg: f64,
    /// The attractor x*.
    pub attractor: [f64; 2],
}

impl Default for BaseSettings {
    fn default() -> Self {
        Self { kind: BaseKind::Linear, rate: 1.0, swirl_deg: 30.0, attractor: [0.0, 0.0] }
    }
}

impl BaseSettings {
    /// The checked dynamics; errors are the core's (e.g. a swirl of +-90 degrees). Cost O(1).
    pub fn build(&self) -> crate::Result<BaseDynamics> {
        Ok(match self.kind {
            BaseKind::Linear => BaseDynamics::Linear(LinearDynamics::planar(
                self.rate,
                self.swirl_deg.to_radians(),
                self.attractor,
            )?),
            BaseKind::Preset(p) => BaseDynamics::Preset(PresetDynamics::new(p, self.attractor)?),
        })
    }
}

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
}

impl Default for DisplaySettings {
    fn default() -> Self {
        Self { spacing_px: 26.0, line_width: 1.4, arrows: true, axes: true }
    }
}

/// Everything the panel can change.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Controls {
    /// Original dynamics.
    pub base: BaseSettings,
    /// Drawing options.
    pub display: DisplaySettings,
}

/// What the user changed this frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Changes {
    /// The original dynamics settings changed (rebuild the field).
    pub base: bool,
    /// Drawing options changed (rebuild render data; the model is untouched).
    pub display: bool,
    /// "Fit view" was pressed.
    pub fit_view: bool,
    /// "Undo stroke" was pressed.
    pub undo: bool,
    /// "Clear" was pressed.
    pub clear: bool,
}

/// The original-dynamics section: family, rate and swirl.
pub fn base_section(ui: &mut Ui, base: &mut BaseSettings) -> bool {
    let before = *base;
    egui::ComboBox::from_label("family").selected_text(base.kind.label()).show_ui(ui, |ui| {
        for kind in std::iter::once(BaseKind::Linear).chain(Preset::ALL.map(BaseKind::Preset)) {
            ui.selectable_value(&mut base.kind, kind, kind.label());
        }
    });
    if base.kind == BaseKind::Linear {
        ui.add(egui::Slider::new(&mut base.rate, 0.1..=5.0).logarithmic(true).text("rate (1/s)"));
        ui.add(egui::Slider::new(&mut base.swirl_deg, -80.0..=80.0).text("swirl (deg)"));
    }
    *base != before
}

/// The display section.
pub fn display_section(ui: &mut Ui, display: &mut DisplaySettings) -> bool {
    let before = *display;
    ui.label("Streamlines");
    ui.add(egui::Slider::new(&mut display.spacing_px, 12.0..=60.0).text("spacing (px)"));
    ui.add(egui::Slider::new(&mut display.line_width, 0.5..=3.0).text("width (px)"));
    ui.checkbox(&mut display.arrows, "arrows");
    ui.checkbox(&mut display.axes, "grid and axes");
    *display != before
}

/// Stroke and view actions; returns `(fit_view, undo, clear)`.
pub fn actions_section(ui: &mut Ui, strokes: usize) -> (bool, bool, bool) {
    let mut out = (false, false, false);
    ui.horizontal_wrapped(|ui| {
        out.0 = ui.button("Fit view").clicked();
        out.1 = ui.add_enabled(strokes > 0, egui::Button::new("Undo stroke")).clicked();
        out.2 = ui.add_enabled(strokes > 0, egui::Button::new("Clear")).clicked();
    });
    ui.label(
        RichText::new("left-drag: demonstrate\nmiddle-drag or two fingers: pan\nwheel or pinch: zoom").weak(),
    );
    out
}

/// Read-only counters and timings.
pub fn status_section(ui: &mut Ui, status: &StatusReport) {
    let ms = |v: Option<f32>| v.map_or_else(|| "–".to_owned(), |v| format!("{v:.2} ms"));
    egui::Grid::new("status_grid").num_columns(2).striped(true).show(ui, |ui| {
        for (k, v) in [
            ("strokes", status.strokes.to_string()),
            ("samples collected", status.collected.to_string()),
            ("selected / rejected", format!("{} / {}", status.selected, status.rejected)),
            ("streamlines", status.streamlines.to_string()),
            ("revision", status.revision.to_string()),
            ("frame CPU p50", ms(status.frame_cpu_ms_p50)),
            ("frame CPU p95", ms(status.frame_cpu_ms_p95)),
        ] {
            ui.label(k);
            ui.monospace(v);
            ui.end_row();
        }
    });
    if let Some(err) = &status.last_error {
        ui.colored_label(Color32::from_rgb(255, 120, 110), err);
    }
}

/// The whole panel. Cost: a few dozen widgets.
pub fn panel(ui: &mut Ui, controls: &mut Controls, status: &StatusReport) -> Changes {
    let mut changes = Changes::default();
    ui.heading("GP-MDS");
    ui.label(RichText::new("Reshape a stable flow by demonstration").weak());
    ui.separator();
    egui::CollapsingHeader::new("Original dynamics").default_open(true).show(ui, |ui| {
        changes.base = base_section(ui, &mut controls.base);
    });
    egui::CollapsingHeader::new("Display").default_open(true).show(ui, |ui| {
        changes.display = display_section(ui, &mut controls.display);
    });
    egui::CollapsingHeader::new("Demonstrations").default_open(true).show(ui, |ui| {
        (changes.fit_view, changes.undo, changes.clear) = actions_section(ui, status.strokes);
    });
    egui::CollapsingHeader::new("Status").default_open(true).show(ui, |ui| status_section(ui, status));
    changes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Dynamics as _;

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
}
