//! The panel's read-only sections: statistics and performance figures from the last status.

use egui::Ui;

use gpmds::interactive::status::StatusReport;

/// Read-only counters (what a learner may want to know).
pub fn status_section(ui: &mut Ui, status: &StatusReport) {
    egui::Grid::new("status_grid").num_columns(2).striped(true).show(ui, |ui| {
        for (k, v) in [
            ("collected", status.collected.to_string()),
            ("selected / rejected", format!("{} / {}", status.selected, status.rejected)),
            ("GP size M", status.m.to_string()),
            ("strokes", status.strokes.to_string()),
            ("trajectories", status.trajectories.to_string()),
        ] {
            ui.label(k);
            ui.monospace(v);
            ui.end_row();
        }
    });
}

/// Timings and rebuild counts (for whoever tunes the app; collapsed by default).
pub fn performance_section(ui: &mut Ui, status: &StatusReport) {
    let ms = |v: Option<f32>| v.map_or_else(|| "–".to_owned(), |v| format!("{v:.2} ms"));
    egui::Grid::new("performance_grid").num_columns(2).striped(true).show(ui, |ui| {
        for (k, v) in [
            ("last GP update", ms(status.gp_update_ms)),
            ("last field rebuild", ms(status.render_ms)),
            ("field rebuilds", status.render_rebuilds.to_string()),
            ("frame CPU p50", ms(status.frame_cpu_ms_p50)),
            ("frame CPU p95", ms(status.frame_cpu_ms_p95)),
            ("streamlines", status.streamlines.to_string()),
            ("particles", status.particles.to_string()),
        ] {
            ui.label(k);
            ui.monospace(v);
            ui.end_row();
        }
    });
}
