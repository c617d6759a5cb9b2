//! The 3-D view's panel section: example, tool, drawing plane, surface and slice, history.

use egui::{RichText, Ui};
use glam::DVec3;
use gpmds::scene3d::camera::{OrbitCamera, Plane};

use super::{Space, Tool, along_axis};
use crate::layout::record;
use gpmds::interactive::status::WidgetRects;

const AXES: [&str; 3] = ["x", "y", "z"];

/// Where strokes are drawn and launches start: the plane through the attractor facing the camera,
/// or the plane `axis = const` at fraction `at` (0..1) of the shown box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneChoice {
    /// Facing the camera (else axis-aligned).
    pub facing: bool,
    /// Axis index of the axis-aligned plane.
    pub axis: usize,
    /// Its position, 0..1 of the box along `axis`.
    pub at: f64,
}

impl Default for PlaneChoice {
    fn default() -> Self {
        Self { facing: true, axis: 2, at: 0.5 }
    }
}

impl PlaneChoice {
    /// The plane this frame (`None` only for a degenerate camera or box).
    pub fn plane(
        &self,
        camera: &OrbitCamera,
        attractor: DVec3,
        bounds: ([f64; 3], [f64; 3]),
    ) -> Option<Plane> {
        if self.facing {
            return Plane::new(attractor, -camera.frame().2);
        }
        let axis = self.axis.min(2);
        let mut point = attractor;
        point[axis] = along_axis(bounds, axis, self.at);
        Plane::new(point, DVec3::AXES[axis])
    }
}

/// What the section asked for this frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SpaceChanges {
    /// "Fig. 1 example".
    pub fig1: bool,
    /// "Undo".
    pub undo: bool,
    /// "Redo".
    pub redo: bool,
    /// "Clear all".
    pub clear: bool,
    /// "Clear trajectories" (the launched ones).
    pub clear_launched: bool,
    /// "Reset camera".
    pub reset_camera: bool,
    /// "Open 3-D file".
    pub open: bool,
    /// "2-D" (back to the canvas).
    pub planar: bool,
}

/// The section; edits `space`'s view settings in place and returns the actions.
pub fn panel(ui: &mut Ui, space: &mut Space, (rects, prefix): (&mut WidgetRects, &str)) -> SpaceChanges {
    let mut out = SpaceChanges::default();
    ui.horizontal(|ui| {
        ui.heading("GP-MDS in 3-D");
        ui.add_space(8.0);
        let planar = ui.button("2-D").on_hover_text("Back to the 2-D canvas (its session is kept)");
        record(rects, prefix, "view_2d", &planar);
        out.planar = planar.clicked();
    });
    ui.separator();
    ui.horizontal_wrapped(|ui| {
        let fig1 =
            ui.button("Fig. 1 example").on_hover_text("A linear system reshaped to an expanding spiral");
        record(rects, prefix, "view3d.fig1", &fig1);
        out.fig1 = fig1.clicked();
        out.open = ui
            .button("Open 3-D file")
            .on_hover_text("A CSV with columns demo,t,x,y,z, or a saved 3-D session")
            .clicked();
    });
    ui.label(RichText::new("Drag: the tool; right-drag or Shift+drag: pan; wheel or pinch: zoom").weak());
    ui.horizontal(|ui| {
        ui.selectable_value(&mut space.tool, Tool::Orbit, "Orbit");
        ui.selectable_value(&mut space.tool, Tool::Draw, "Draw")
            .on_hover_text("Strokes on the drawing plane");
        ui.selectable_value(&mut space.tool, Tool::Launch, "Launch")
            .on_hover_text("A click on the plane launches a trajectory");
    });
    let (undo, redo) = space.history();
    ui.horizontal_wrapped(|ui| {
        out.undo = ui.add_enabled(undo > 0, egui::Button::new("Undo")).clicked();
        out.redo = ui.add_enabled(redo > 0, egui::Button::new("Redo")).clicked();
        out.clear = ui.button("Clear all").clicked();
        out.clear_launched = ui.button("Clear trajectories").clicked();
        out.reset_camera = ui.button("Reset camera").clicked();
    });
    ui.separator();
    ui.label(RichText::new("Drawing plane").strong());
    let p = &mut space.plane;
    let label =
        if p.facing { "facing the camera".to_owned() } else { format!("{} = const", AXES[p.axis.min(2)]) };
    egui::ComboBox::from_id_salt("plane3d").selected_text(label).show_ui(ui, |ui| {
        ui.selectable_value(&mut p.facing, true, "facing the camera");
        for (k, name) in AXES.iter().enumerate() {
            if ui.selectable_label(!p.facing && p.axis == k, format!("{name} = const")).clicked() {
                p.facing = false;
                p.axis = k;
            }
        }
    });
    ui.add_enabled(!p.facing, egui::Slider::new(&mut p.at, 0.0..=1.0).text("depth"));
    ui.separator();
    ui.checkbox(&mut space.show_surface, "influence surface (GP variance = 0.5 sigma_f^2)");
    let s = &mut space.slice;
    ui.horizontal(|ui| {
        ui.checkbox(&mut s.on, "slice");
        egui::ComboBox::from_id_salt("slice3d").width(48.0).selected_text(AXES[s.axis.min(2)]).show_ui(
            ui,
            |ui| {
                for (k, name) in AXES.iter().enumerate() {
                    ui.selectable_value(&mut s.axis, k, *name);
                }
            },
        );
    });
    ui.add_enabled(s.on, egui::Slider::new(&mut s.at, 0.0..=1.0).text("slice at"));
    ui.separator();
    let status = space.status();
    egui::Grid::new("space_grid").num_columns(2).striped(true).show(ui, |ui| {
        for (k, v) in [
            ("collected / selected", format!("{} / {}", status.collected, status.selected)),
            ("trajectories (reshaped)", format!("{} ({})", status.scene.trajectories, status.scene.reshaped)),
            ("surface triangles", status.scene.surface_triangles.to_string()),
        ] {
            ui.label(k);
            ui.monospace(v);
            ui.end_row();
        }
    });
    if status.scene.progress < 1.0 {
        ui.add(
            egui::ProgressBar::new(status.scene.progress as f32).text("updating trajectories and surface"),
        );
    }
    out
}
