//! Screen layout: the side panel on wide screens; on narrow ones (phones, below [`NARROW_WIDTH`]
//! points) a one-row toolbar with the main actions over a full-width canvas, and the panel as a
//! drawer that slides over the canvas (closed by default; a tap beside it closes it).

use egui::{Color32, Id, Order, Painter, Rect, RichText, Role, Sense, Stroke, Ui, WidgetInfo, pos2, vec2};

use super::controls::{Controls, Mode, examples_section};
use gpmds::interactive::status::WidgetRects;

/// Screens narrower than this (points, i.e. CSS pixels on the web) get the toolbar and the drawer.
pub const NARROW_WIDTH: f32 = 700.0;

/// Width of the side panel on wide screens (points).
pub const PANEL_WIDTH: f32 = 290.0;

/// Whether `screen` is narrow (see [`NARROW_WIDTH`]).
pub fn is_narrow(screen: Rect) -> bool {
    screen.width() < NARROW_WIDTH
}

/// The drawer's rectangle: from the left edge below `top`, most of the width but at most a panel's.
pub fn drawer_rect(screen: Rect, top: f32) -> Rect {
    let width = (screen.width() * 0.88).min(PANEL_WIDTH + 30.0);
    Rect::from_min_max(pos2(screen.left(), top), pos2(screen.left() + width, screen.bottom()))
}

/// What the toolbar asked for this frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ToolbarAction {
    /// The menu button: open or close the drawer.
    pub menu: bool,
    /// Undo.
    pub undo: bool,
    /// An example was chosen.
    pub example: Option<usize>,
    /// Toggle the help.
    pub help: bool,
    /// Save a picture of the canvas.
    pub picture: bool,
}

/// Touch-sized buttons: at least 36 points tall (a fingertip), with room around the label.
fn touch_spacing(ui: &mut Ui) {
    let s = ui.spacing_mut();
    s.interact_size.y = 36.0;
    s.button_padding = vec2(9.0, 7.0);
    s.item_spacing = vec2(4.0, 4.0);
}

/// The narrow screens' toolbar: menu (drawer), Draw / Launch, Undo, Examples, picture, help; each one
/// tap. Records where each is drawn in `rects`. Wraps to a second row on very narrow screens.
pub fn toolbar(
    ui: &mut Ui,
    controls: &mut Controls,
    drawer_open: bool,
    history: (usize, usize),
    examples: &[&'static str],
    (rects, planar): (&mut WidgetRects, bool),
) -> ToolbarAction {
    let mut action = ToolbarAction::default();
    touch_spacing(ui);
    ui.horizontal_wrapped(|ui| {
        let menu = icon_button(ui, drawer_open, "Menu", paint_menu_icon)
            .on_hover_text("All settings, demonstrations and the session");
        record(rects, "", "menu", &menu);
        action.menu = menu.clicked();
        // The 2-D canvas's modes; the 3-D view has its own tools on the view.
        if planar {
            let draw = ui.selectable_value(&mut controls.mode, Mode::Draw, "Draw");
            record(rects, "", "mode_draw", &draw);
            let launch = ui.selectable_value(&mut controls.mode, Mode::Launch, "Launch");
            record(rects, "", "mode_launch", &launch);
        }
        let undo = ui.add_enabled(history.0 > 0, egui::Button::new("Undo"));
        record(rects, "", "undo", &undo);
        action.undo = undo.clicked();
        let (chosen, menu) = examples_section(ui, examples);
        record(rects, "", "examples", &menu);
        action.example = chosen;
        let picture = icon_button(ui, false, "Save picture", paint_camera_icon)
            .on_hover_text("Save picture: the canvas as a PNG");
        record(rects, "", "save_picture", &picture);
        action.picture = picture.clicked();
        let help =
            ui.selectable_label(controls.help, RichText::new("?").strong()).on_hover_text("Help (? or F1)");
        record(rects, "", "help", &help);
        action.help = help.clicked();
    });
    action
}

/// A square, touch-sized button showing a painted icon (the default fonts have no icon glyphs); its
/// accessible label is `label`.
fn icon_button(ui: &mut Ui, selected: bool, label: &str, icon: fn(&Painter, Rect, Stroke)) -> egui::Response {
    let side = ui.spacing().interact_size.y;
    let response = ui.add(egui::Button::selectable(selected, "").min_size(vec2(side + 4.0, side)));
    let colour = ui.style().interact_selectable(&response, selected).fg_stroke.color;
    icon(ui.painter(), response.rect.shrink(10.0), Stroke::new(2.0, colour));
    let label = label.to_owned();
    response.widget_info(|| WidgetInfo::selected(Role::Button, true, selected, &label));
    response
}

/// Three bars (the usual menu sign).
fn paint_menu_icon(painter: &Painter, r: Rect, stroke: Stroke) {
    for t in [0.15, 0.5, 0.85] {
        let y = r.top() + t * r.height();
        painter.line_segment([pos2(r.left(), y), pos2(r.right(), y)], stroke);
    }
}

/// A camera: body, lens and the viewfinder bump.
fn paint_camera_icon(painter: &Painter, r: Rect, stroke: Stroke) {
    let body = Rect::from_min_max(pos2(r.left(), r.top() + 0.25 * r.height()), r.max);
    painter.rect_stroke(body, 2.0, stroke, egui::StrokeKind::Middle);
    painter.circle_stroke(body.center(), 0.26 * body.height().min(body.width()) + 1.0, stroke);
    let bump = Rect::from_min_max(
        pos2(r.left() + 0.3 * r.width(), r.top()),
        pos2(r.left() + 0.7 * r.width(), body.top()),
    );
    painter.line_segment([bump.left_bottom(), bump.left_top()], stroke);
    painter.line_segment([bump.left_top(), bump.right_top()], stroke);
    painter.line_segment([bump.right_top(), bump.right_bottom()], stroke);
}

/// Dims the canvas beside the open drawer and catches taps there; returns true when tapped (close
/// the drawer). The canvas below gets no input while the drawer is open.
pub fn scrim(ctx: &egui::Context, rect: Rect) -> bool {
    egui::Area::new(Id::unique("drawer_scrim"))
        .order(Order::Middle)
        .fixed_pos(rect.min)
        .show(ctx, |ui| {
            let (r, response) = ui.allocate_exact_size(rect.size(), Sense::click_and_drag());
            ui.painter().rect_filled(r, 0.0, Color32::from_black_alpha(110));
            response.clicked() || response.drag_started()
        })
        .inner
}

/// Shows `add_contents` in the drawer at `rect` (above everything but popups), scrolling.
pub fn drawer<R>(ctx: &egui::Context, rect: Rect, add_contents: impl FnOnce(&mut Ui) -> R) -> R {
    egui::Area::new(Id::unique("drawer"))
        .order(Order::Foreground)
        .fixed_pos(rect.min)
        .show(ctx, |ui| {
            let frame = egui::Frame::side_top_panel(ui.style()).inner_margin(vec2(10.0, 8.0));
            frame
                .show(ui, |ui| {
                    let inner = rect.shrink2(vec2(10.0, 8.0));
                    ui.set_min_size(inner.size());
                    ui.set_max_size(inner.size());
                    touch_spacing(ui);
                    egui::ScrollArea::vertical().max_height(inner.height()).show(ui, add_contents).inner
                })
                .inner
        })
        .inner
}

/// Records `response`'s rectangle as `prefix` + `name` in `rects` (published in the status).
pub fn record(rects: &mut WidgetRects, prefix: &str, name: &str, response: &egui::Response) {
    let r = response.rect;
    rects.insert(format!("{prefix}{name}"), [r.min.x, r.min.y, r.max.x, r.max.y]);
}
