//! Headless UI tests: real frames of the app with simulated pointer input (egui_kittest).
#![cfg(feature = "app")]
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use egui::{Event, Modifiers, PointerButton, Pos2, Vec2, pos2, vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use gpmds::app::GpmdsApp;

fn harness() -> Harness<'static, GpmdsApp> {
    let mut h = Harness::builder()
        .with_size(vec2(1200.0, 800.0))
        .build_ui_state(|ui, app: &mut GpmdsApp| app.show(ui, None), GpmdsApp::new());
    h.run_steps(3);
    h
}

/// Left-drags along a straight line from `a` to `b` in `steps` pointer moves, one frame each.
fn left_drag(h: &mut Harness<'_, GpmdsApp>, a: Pos2, b: Pos2, steps: usize) {
    h.hover_at(a);
    h.step();
    h.drag_at(a);
    h.step();
    for k in 1..=steps {
        h.hover_at(a.lerp(b, k as f32 / steps as f32));
        h.step();
    }
    h.drop_at(b);
    h.step();
    h.run_steps(2);
}

fn button(h: &Harness<'_, GpmdsApp>, pos: Pos2, pressed: bool, button: PointerButton) {
    h.event(Event::PointerButton { pos, button, pressed, modifiers: Modifiers::NONE });
}

#[test]
fn left_drag_on_the_canvas_captures_a_stroke_in_world_coordinates() {
    let mut h = harness();
    let revision_before = h.state().status().revision;
    let (a, b) = (pos2(600.0, 300.0), pos2(900.0, 520.0));
    left_drag(&mut h, a, b, 20);

    let app = h.state();
    assert_eq!(app.strokes().len(), 1, "one stroke expected");
    let samples = &app.strokes()[0].samples;
    assert!(samples.len() >= 15, "only {} samples", samples.len());
    // World coordinates: the ends map back to the screen points that were dragged.
    let first = app.world_to_screen(samples[0].x).unwrap();
    let last = app.world_to_screen(samples[samples.len() - 1].x).unwrap();
    assert!(first.distance(a) < 1.5, "first sample at {first:?}, pressed at {a:?}");
    assert!(last.distance(b) < 1.5, "last sample at {last:?}, released at {b:?}");
    // Screen y grows downwards, world y upwards.
    assert!(samples[samples.len() - 1].x[1] < samples[0].x[1]);
    assert!(samples[samples.len() - 1].x[0] > samples[0].x[0]);
    // Time stamps increase along the stroke.
    assert!(samples.windows(2).all(|w| w[1].t >= w[0].t));
    assert!(samples[samples.len() - 1].t > samples[0].t);

    let status = app.status();
    assert_eq!(status.strokes, 1);
    assert_eq!(status.collected, samples.len());
    assert!(status.revision > revision_before);
    assert!(status.streamlines > 10, "streamlines: {}", status.streamlines);
    assert!(status.frames >= 25);
}

#[test]
fn panning_moves_the_view_but_not_the_stroke_and_undo_removes_it() {
    let mut h = harness();
    left_drag(&mut h, pos2(500.0, 400.0), pos2(700.0, 300.0), 10);
    let stroke = h.state().strokes()[0].clone();
    let screen_before = h.state().world_to_screen(stroke.samples[0].x).unwrap();

    // Middle-drag by (+80, +40) points: pans, draws nothing.
    let (m0, m1) = (pos2(800.0, 600.0), pos2(880.0, 640.0));
    h.hover_at(m0);
    h.step();
    button(&h, m0, true, PointerButton::Middle);
    h.step();
    for k in 1..=8 {
        h.hover_at(m0.lerp(m1, k as f32 / 8.0));
        h.step();
    }
    button(&h, m1, false, PointerButton::Middle);
    h.step();
    h.run_steps(2);

    let app = h.state();
    assert_eq!(app.strokes().len(), 1, "a middle drag must not add a stroke");
    assert_eq!(app.strokes()[0], stroke, "world coordinates must not change with the view");
    let screen_after = app.world_to_screen(stroke.samples[0].x).unwrap();
    let moved: Vec2 = screen_after - screen_before;
    assert!((moved - vec2(80.0, 40.0)).length() < 2.0, "content moved by {moved:?}");

    h.get_by_label("Undo stroke").click();
    h.run_steps(2);
    assert!(h.state().strokes().is_empty());
    assert_eq!(h.state().status().strokes, 0);
}

#[test]
fn zoom_about_the_pointer_keeps_the_world_point_under_it() {
    let mut h = harness();
    left_drag(&mut h, pos2(500.0, 400.0), pos2(700.0, 300.0), 10);
    let anchor = pos2(650.0, 450.0);
    h.hover_at(anchor);
    h.run_steps(2);
    let w_before = h.state().screen_to_world(anchor).unwrap();
    let end = h.state().strokes()[0].samples.last().unwrap().x;
    let d_before = h.state().world_to_screen(end).unwrap().distance(anchor);

    h.event(Event::Zoom(2.0));
    h.run_steps(2);

    let app = h.state();
    let w_after = app.screen_to_world(anchor).unwrap();
    assert!((w_after[0] - w_before[0]).abs() < 1e-3 && (w_after[1] - w_before[1]).abs() < 1e-3);
    let d_after = app.world_to_screen(end).unwrap().distance(anchor);
    assert!((d_after / d_before - 2.0).abs() < 0.02, "distance {d_before} -> {d_after}");
    assert_eq!(app.strokes().len(), 1, "zooming must not draw");
}
