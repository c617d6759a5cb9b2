//! The drawing canvas: world <-> screen mapping, pan/zoom, and stroke capture in world coordinates.
//!
//! World coordinates are `[f64; 2]` with y pointing up; screen coordinates are egui points with y
//! pointing down. [`View`] owns the mapping (a centre and a scale in points per world unit) and hands
//! out an [`egui::emath::RectTransform`] world -> screen whose source rectangle is flipped in y, plus its
//! inverse. Strokes are recorded in world coordinates, so panning or zooming never moves them.

use egui::emath::RectTransform;
use egui::{Event, PointerButton, Pos2, Rect, Response, Sense, Ui, Vec2};
use glam::DVec2;

use super::convert::{to_dvec2, to_pos2, to_world};
use gpmds::geometry;

/// Smallest and largest scale (points per world unit) the view allows; keeps f32 screen maths exact
/// enough and the streamline density bounded.
const SCALE_RANGE: (f64, f64) = (1e-3, 1e6);

/// Wheel sensitivity: zoom factor `exp(scroll_points * WHEEL_ZOOM)`.
const WHEEL_ZOOM: f64 = 0.0025;

/// A press held this long (seconds) without moving is a long-press: it launches a trajectory (the
/// touch and pen equivalent of Shift+click). Shorter than egui's click limit, so it wins over a click.
pub const LONG_PRESS_S: f64 = 0.5;

/// How far (points) a long-press may wander; egui starts a drag at 6 points.
const LONG_PRESS_SLOP: f32 = 6.0;

/// Centre and zoom of the canvas. The screen rectangle is supplied per frame (it follows the window).
/// The world-side maths (pan, zoom about a point, fit) is glam `DVec2` arithmetic in f64; only the
/// final world -> screen map is egui's f32 [`RectTransform`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// World point shown at the centre of the canvas.
    pub center: DVec2,
    /// Points per world unit (same in x and y, so circles stay round).
    pub scale: f64,
}

impl Default for View {
    fn default() -> Self {
        Self { center: DVec2::ZERO, scale: 150.0 }
    }
}

impl View {
    /// The world rectangle visible in `screen` (a unit square about the centre while `screen` is
    /// empty). O(1).
    pub fn visible(&self, screen: Rect) -> geometry::Rect {
        let half = to_dvec2(screen.size()) / (2.0 * self.scale);
        let center = self.center.to_array();
        geometry::Rect::from_center_half(center, half.to_array())
            .or_else(|_| geometry::Rect::centered(center, 1.0))
            .unwrap_or(geometry::Rect::UNIT)
    }

    /// World -> screen: `screen = to.min + (w - from.min) * to.size / from.size` with the source
    /// rectangle's y flipped (its `min.y` is the world top), so world y up maps to screen y down.
    /// The inverse (screen -> world) is `.inverse()`. O(1).
    pub fn to_screen(&self, screen: Rect) -> RectTransform {
        let v = self.visible(screen);
        let (min, max) = (v.min(), v.max());
        let from = Rect::from_min_max(to_pos2([min[0], max[1]]), to_pos2([max[0], min[1]]));
        RectTransform::from_to(from, screen)
    }

    /// Zooms by `factor` keeping the world point under `anchor` (screen) fixed:
    /// `c' = w + (c - w) s / s'` with `w` the anchored world point. The scale is clamped.
    pub fn zoom_about(&mut self, screen: Rect, anchor: Pos2, factor: f64) {
        if !(factor.is_finite() && factor > 0.0) {
            return;
        }
        let w = DVec2::from(to_world(self.to_screen(screen).inverse().transform_pos(anchor)));
        let new_scale = (self.scale * factor).clamp(SCALE_RANGE.0, SCALE_RANGE.1);
        self.center = w + (self.center - w) * (self.scale / new_scale);
        self.scale = new_scale;
    }

    /// Moves the content by `delta` screen points (drag right -> content moves right):
    /// `c -= (dx, -dy) / scale` (screen y points down, world y up).
    pub fn pan_points(&mut self, delta: Vec2) {
        self.center -= DVec2::new(f64::from(delta.x), -f64::from(delta.y)) / self.scale;
    }

    /// Centres `bounds` in `screen` and picks the largest scale that shows all of it inside a margin of
    /// `margin` points on every side.
    pub fn fit(&mut self, screen: Rect, bounds: geometry::Rect, margin: f32) {
        let avail = to_dvec2(screen.size() - Vec2::splat(2.0 * margin)).max(DVec2::ONE);
        let scale = (avail / DVec2::from(bounds.size()).max(DVec2::splat(1e-9))).min_element();
        self.scale = scale.clamp(SCALE_RANGE.0, SCALE_RANGE.1);
        self.center = bounds.center().into();
    }
}

/// One captured pen sample: time (seconds, egui's input clock) and world position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time stamp in seconds; non-decreasing within a stroke.
    pub t: f64,
    /// World position.
    pub x: [f64; 2],
}

/// What happened on the canvas this frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CanvasInput {
    /// A left-button (or one-finger) stroke started this frame.
    pub stroke_began: bool,
    /// New samples of the current stroke, in time order.
    pub samples: Vec<Sample>,
    /// The current stroke ended this frame.
    pub stroke_ended: bool,
    /// The current stroke was abandoned (a second finger turned it into a pan/pinch): discard it.
    pub stroke_cancelled: bool,
    /// The view (pan or zoom) changed.
    pub view_changed: bool,
    /// World position under the pointer, if it is over the canvas.
    pub hover: Option<[f64; 2]>,
    /// A long-press fired this frame at this world point (launch a trajectory there).
    pub long_press: Option<[f64; 2]>,
    /// The press in progress (or released this frame) was a long-press: its click is not a click.
    pub press_consumed: bool,
}

/// A press on the canvas that has not moved (yet): a long-press candidate.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Hold {
    origin: Pos2,
    t0: f64,
    still: bool,
    fired: bool,
}

/// Stateful input handling for the canvas (it remembers the last sample of the stroke in progress
/// and the press that may become a long-press).
#[derive(Debug, Clone, Default)]
pub struct CanvasInteraction {
    last: Option<(f64, Pos2)>,
    hold: Option<Hold>,
}

impl CanvasInteraction {
    /// Allocates `rect` for the canvas, applies pan/zoom gestures to `view`, and reports stroke
    /// samples. Left drag draws (only when `draw` is true); middle drag or two fingers pan; the wheel
    /// zooms about the pointer, a pinch about the fingers' centre. A press held still for
    /// [`LONG_PRESS_S`] is reported as a long-press (and cancels a stroke it may have begun).
    ///
    /// Sample times: egui stamps a frame, not each event, so the `n` pointer moves that arrive in one
    /// frame get times spread evenly over `(t_last, t_frame]`; the first sample is the press origin at
    /// the press time. Moves shorter than one point are dropped. Cost O(events this frame).
    pub fn handle(
        &mut self,
        ui: &mut Ui,
        rect: Rect,
        view: &mut View,
        draw: bool,
    ) -> (Response, CanvasInput) {
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        let mut out = CanvasInput::default();
        let (time, scroll, zoom, touch, moves, press, down, latest) = ui.input(|i| {
            let moves: Vec<Pos2> = i
                .events
                .iter()
                .filter_map(|e| match e {
                    Event::PointerMoved(p) => Some(*p),
                    _ => None,
                })
                .collect();
            let press = i.pointer.press_origin().zip(i.pointer.press_start_time());
            let down = i.pointer.primary_down();
            (
                i.time,
                i.smooth_scroll_delta,
                i.zoom_delta(),
                i.multi_touch(),
                moves,
                press,
                down,
                i.pointer.latest_pos(),
            )
        });

        // Pan and zoom.
        if response.dragged_by(PointerButton::Middle) {
            view.pan_points(response.drag_delta());
            out.view_changed = true;
        }
        if let Some(t) = touch {
            view.pan_points(t.translation_delta);
            out.view_changed |= t.translation_delta != Vec2::ZERO;
        }
        let fingers = touch.map(|t| t.center_pos).filter(|p| rect.contains(*p));
        if let Some(anchor) = fingers.or_else(|| response.hover_pos()) {
            let factor = (f64::from(scroll.y) * WHEEL_ZOOM).exp() * f64::from(zoom);
            if (factor - 1.0).abs() > 1e-6 {
                view.zoom_about(rect, anchor, factor);
                out.view_changed = true;
            }
        }

        // Strokes (recorded after the view update so samples use this frame's mapping).
        let from_screen = view.to_screen(rect).inverse();
        let world = |p: Pos2| to_world(from_screen.transform_pos(p));
        let drawing = touch.is_none() && (draw || self.last.is_some());
        if self.track_hold(&response, press, down, latest, touch.is_some(), time, ui) {
            out.long_press = self.hold.map(|h| world(h.origin));
            if self.last.take().is_some() {
                out.stroke_cancelled = true;
            }
        }
        let consumed = self.hold.is_some_and(|h| h.fired);
        if response.drag_started_by(PointerButton::Primary) && drawing && !consumed {
            out.stroke_began = true;
            let (origin, t0) =
                press.unwrap_or((response.interact_pointer_pos().unwrap_or(rect.center()), time));
            out.samples.push(Sample { t: t0, x: world(origin) });
            self.last = Some((t0, origin));
        }
        if self.last.is_some() && !drawing {
            out.stroke_cancelled = true;
            self.last = None;
        }
        let stopped = response.drag_stopped_by(PointerButton::Primary);
        if self.last.is_some() && (response.dragged_by(PointerButton::Primary) || out.stroke_began || stopped)
        {
            self.push_moves(&moves, time, &world, &mut out.samples);
            if stopped {
                out.stroke_ended = true;
                self.last = None;
            }
        }
        out.hover = response.hover_pos().map(world);
        out.press_consumed = consumed;
        if !down {
            self.hold = None;
        }
        (response, out)
    }

    /// Follows a press on the canvas: marks it moved past [`LONG_PRESS_SLOP`], fires the long-press
    /// once it has been held still for [`LONG_PRESS_S`] (returns true in that frame only), and asks
    /// for a frame when it will be due (a finger held still sends no events).
    #[allow(clippy::too_many_arguments)]
    fn track_hold(
        &mut self,
        response: &Response,
        press: Option<(Pos2, f64)>,
        down: bool,
        latest: Option<Pos2>,
        multi_touch: bool,
        time: f64,
        ui: &Ui,
    ) -> bool {
        if self.hold.is_none()
            && down
            && response.is_pointer_button_down_on()
            && let Some((origin, t0)) = press
        {
            self.hold = Some(Hold { origin, t0, still: true, fired: false });
        }
        let Some(hold) = self.hold.as_mut() else { return false };
        if multi_touch || latest.is_some_and(|p| p.distance(hold.origin) > LONG_PRESS_SLOP) {
            hold.still = false;
        }
        if !(down && hold.still && !hold.fired) {
            return false;
        }
        let held = time - hold.t0;
        if held >= LONG_PRESS_S {
            hold.fired = true;
            return true;
        }
        ui.ctx().request_repaint_after(std::time::Duration::from_secs_f64(LONG_PRESS_S - held + 0.01));
        false
    }

    fn push_moves(
        &mut self,
        moves: &[Pos2],
        time: f64,
        world: &impl Fn(Pos2) -> [f64; 2],
        out: &mut Vec<Sample>,
    ) {
        let Some((t_last, mut p_last)) = self.last else {
            return;
        };
        let fresh: Vec<Pos2> = moves
            .iter()
            .copied()
            .filter(|p| {
                let keep = p.distance(p_last) >= 1.0;
                if keep {
                    p_last = *p;
                }
                keep
            })
            .collect();
        let n = fresh.len();
        let mut t = t_last;
        for (k, p) in fresh.into_iter().enumerate() {
            t = t_last + (time - t_last).max(0.0) * (k + 1) as f64 / n as f64;
            out.push(Sample { t, x: world(p) });
        }
        self.last = Some((t, p_last));
    }
}

/// Screen position of a world point under `to_screen`. O(1).
pub fn screen_of(to_screen: &RectTransform, w: [f64; 2]) -> Pos2 {
    to_screen.transform_pos(to_pos2(w))
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui::pos2;

    fn screen() -> Rect {
        Rect::from_min_size(pos2(100.0, 50.0), Vec2::new(400.0, 300.0))
    }

    #[test]
    fn transform_flips_y_and_inverts() {
        let view = View { center: DVec2::new(1.0, 2.0), scale: 100.0 };
        let t = view.to_screen(screen());
        assert_eq!(screen_of(&t, [1.0, 2.0]), screen().center());
        let up = screen_of(&t, [1.0, 3.0]);
        assert!((up.y - (screen().center().y - 100.0)).abs() < 1e-3, "{up:?}");
        let back = to_world(t.inverse().transform_pos(pos2(130.0, 70.0)));
        let again = screen_of(&t, back);
        assert!(again.distance(pos2(130.0, 70.0)) < 1e-3);
    }

    #[test]
    fn zoom_keeps_the_anchor_fixed_and_fit_shows_the_bounds() {
        let mut view = View { center: DVec2::ZERO, scale: 50.0 };
        let anchor = pos2(420.0, 80.0);
        let before = to_world(view.to_screen(screen()).inverse().transform_pos(anchor));
        view.zoom_about(screen(), anchor, 2.5);
        let after = to_world(view.to_screen(screen()).inverse().transform_pos(anchor));
        assert!((before[0] - after[0]).abs() < 1e-4 && (before[1] - after[1]).abs() < 1e-4);
        assert_eq!(view.scale, 125.0);

        let bounds = geometry::Rect::new([-3.0, -1.0], [5.0, 1.0]).unwrap();
        view.fit(screen(), bounds, 20.0);
        assert!(view.visible(screen()).contains_rect(&bounds));
        assert!((view.scale - 360.0 / 8.0).abs() < 1e-9);
    }

    #[test]
    fn pan_moves_content_with_the_pointer() {
        let mut view = View::default();
        let t0 = view.to_screen(screen());
        let p0 = screen_of(&t0, [0.5, 0.5]);
        view.pan_points(Vec2::new(30.0, -10.0));
        let p1 = screen_of(&view.to_screen(screen()), [0.5, 0.5]);
        assert!((p1 - p0 - Vec2::new(30.0, -10.0)).length() < 1e-3);
    }
}
