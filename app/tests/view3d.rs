//! Headless UI tests of the 3-D view (issue 15): its controls, camera input, strokes on the drawing
//! plane, launches, hover, history, and 3-D files (egui_kittest, real frames).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use egui::{Event, Modifiers, PointerButton, Pos2, Rect, vec2};
use egui_kittest::Harness;
use glam::{DVec2, DVec3};
use gpmds_app::GpmdsApp;
use gpmds_app::view3d::{PlaneChoice, Tool, ViewKind};

mod pointer;
use pointer::left_drag;

fn harness_with(app: GpmdsApp, size: egui::Vec2) -> Harness<'static, GpmdsApp> {
    let mut h =
        Harness::builder().with_size(size).build_ui_state(|ui, app: &mut GpmdsApp| app.show(ui, None), app);
    h.run_steps(3);
    h
}

fn fig1() -> Harness<'static, GpmdsApp> {
    let mut h = harness_with(GpmdsApp::new().without_hint().with_fig1(), vec2(1200.0, 800.0));
    settle(&mut h);
    h
}

/// Runs frames until the 3-D scene is complete.
fn settle(h: &mut Harness<'_, GpmdsApp>) {
    for _ in 0..3000 {
        h.step();
        if h.state().space().status().scene.progress >= 1.0
            && h.state().space().status().scene.trajectories > 0
        {
            return;
        }
    }
    panic!("the 3-D scene never settled");
}

fn widget(h: &Harness<'_, GpmdsApp>, name: &str) -> Pos2 {
    let r = h.state().status().widgets.get(name).unwrap_or_else(|| panic!("no widget {name}"));
    Pos2::new(0.5 * (r[0] + r[2]), 0.5 * (r[1] + r[3]))
}

fn click(h: &mut Harness<'_, GpmdsApp>, p: Pos2) {
    h.hover_at(p);
    h.step();
    h.event(Event::PointerButton {
        pos: p,
        button: PointerButton::Primary,
        pressed: true,
        modifiers: Modifiers::NONE,
    });
    h.step();
    h.event(Event::PointerButton {
        pos: p,
        button: PointerButton::Primary,
        pressed: false,
        modifiers: Modifiers::NONE,
    });
    h.run_steps(2);
}

fn canvas(h: &Harness<'_, GpmdsApp>) -> Rect {
    h.state().canvas_rect().expect("a canvas")
}

#[test]
fn the_3d_button_shows_fig1_and_the_2d_button_goes_back_with_both_sessions_kept() {
    let mut h = harness_with(GpmdsApp::new().without_hint(), vec2(1200.0, 800.0));
    assert_eq!(h.state().view_kind(), ViewKind::Planar);
    assert_eq!(h.state().status().space, "2d");
    assert!(h.state().status().spatial.is_none());
    let p = widget(&h, "view_3d");
    click(&mut h, p);
    assert_eq!(h.state().view_kind(), ViewKind::Spatial);
    settle(&mut h);
    let s = h.state().status().spatial.expect("3-D status");
    assert_eq!(h.state().status().space, "3d");
    assert!(s.selected > 5 && s.collected > 200, "{s:?}");
    assert!(s.scene.reshaped > 0 && s.scene.reshaped < s.scene.trajectories, "{:?}", s.scene);
    assert!(s.drawn_triangles > 100, "{s:?}");
    let p = widget(&h, "view_2d");
    click(&mut h, p);
    assert_eq!(h.state().view_kind(), ViewKind::Planar);
    assert!(h.state().strokes().is_empty(), "the 2-D session is untouched");
    // Back in 3-D the example is still there (not reloaded over the user's work).
    let p = widget(&h, "view_3d");
    click(&mut h, p);
    assert_eq!(h.state().space().status().selected, s.selected);
}

#[test]
fn dragging_orbits_the_wheel_zooms_and_reset_frames_the_box_again() {
    let mut h = fig1();
    let c = canvas(&h).center();
    let before = h.state().space().camera.status();
    left_drag(&mut h, c, c + vec2(120.0, 40.0), 12);
    let after = h.state().space().camera.status();
    assert!((after.yaw_deg - before.yaw_deg).abs() > 20.0, "{before:?} -> {after:?}");
    assert!(after.pitch_deg > before.pitch_deg + 5.0, "{before:?} -> {after:?}");
    assert_eq!(after.distance, before.distance, "orbiting keeps the distance");
    h.hover_at(c);
    h.event(Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: vec2(0.0, 200.0),
        phase: egui::TouchPhase::Move,
        source: egui::MouseWheelSource::Unknown,
        modifiers: Modifiers::NONE,
    });
    h.run_steps(4);
    assert!(h.state().space().camera.distance() < before.distance, "the wheel zooms in");
    // Right-drag pans: the target moves, the angles stay.
    let angles = h.state().space().camera.status();
    h.hover_at(c);
    h.step();
    h.event(Event::PointerButton {
        pos: c,
        button: PointerButton::Secondary,
        pressed: true,
        modifiers: Modifiers::NONE,
    });
    for k in 1..=8 {
        h.hover_at(c + vec2(8.0 * k as f32, 0.0));
        h.step();
    }
    h.event(Event::PointerButton {
        pos: c + vec2(64.0, 0.0),
        button: PointerButton::Secondary,
        pressed: false,
        modifiers: Modifiers::NONE,
    });
    h.run_steps(2);
    let panned = h.state().space().camera.status();
    assert_ne!(panned.target, angles.target);
    assert_eq!((panned.yaw_deg, panned.pitch_deg), (angles.yaw_deg, angles.pitch_deg));
    let p = widget(&h, "view3d.reset");
    click(&mut h, p);
    assert_eq!(h.state().space().camera.status(), before, "reset frames the box as on load");
}

#[test]
fn a_stroke_in_draw_mode_lies_on_the_plane_facing_the_camera_and_undo_redo_follow() {
    let mut h = fig1();
    let p = widget(&h, "view3d.draw");
    click(&mut h, p);
    assert_eq!(h.state().space().tool, Tool::Draw);
    let before = h.state().space().session().points().len();
    let c = canvas(&h).center();
    left_drag(&mut h, c + vec2(-150.0, -80.0), c + vec2(120.0, -120.0), 30);
    let space = h.state().space();
    assert_eq!(space.session().strokes().len(), 2);
    let points = &space.session().points()[before..];
    assert!(points.len() > 10, "{} samples", points.len());
    let (_, _, forward) = space.camera.frame();
    for p in points {
        let x = DVec3::from_slice(&p.x);
        assert!(x.dot(forward).abs() < 1e-9, "sample {x} off the plane through the attractor");
    }
    h.event(Event::Key {
        key: egui::Key::Z,
        physical_key: None,
        pressed: true,
        repeat: false,
        modifiers: Modifiers::COMMAND,
    });
    h.run_steps(2);
    assert_eq!(h.state().space().session().strokes().len(), 1, "undo takes the stroke back");
    assert_eq!(h.state().space().session().points().len(), before);
    h.event(Event::Key {
        key: egui::Key::Z,
        physical_key: None,
        pressed: true,
        repeat: false,
        modifiers: Modifiers::COMMAND | Modifiers::SHIFT,
    });
    h.run_steps(2);
    assert_eq!(h.state().space().session().strokes().len(), 2, "redo brings it back");
}

#[test]
fn an_axis_aligned_plane_at_a_depth_takes_the_stroke() {
    let mut h = fig1();
    let space = h.state_mut().space_mut();
    space.tool = Tool::Draw;
    space.plane = PlaneChoice { facing: false, axis: 2, at: 0.75 };
    let (lo, hi) = h.state().space().bounds();
    let z = lo[2] + 0.75 * (hi[2] - lo[2]);
    let before = h.state().space().session().points().len();
    let c = canvas(&h).center();
    left_drag(&mut h, c + vec2(-100.0, -150.0), c + vec2(100.0, -130.0), 25);
    let points = &h.state().space().session().points()[before..];
    assert!(points.len() > 10);
    assert!(points.iter().all(|p| (p.x[2] - z).abs() < 1e-9), "every sample at z = {z}");
}

#[test]
fn a_click_in_launch_mode_adds_a_trajectory_from_the_plane() {
    let mut h = fig1();
    h.state_mut().space_mut().tool = Tool::Launch;
    let n = h.state().space().status().scene.trajectories;
    let c = canvas(&h).center();
    click(&mut h, c + vec2(80.0, -60.0));
    settle(&mut h);
    let scene = h.state().space().status().scene;
    assert_eq!(scene.trajectories, n + 1);
    assert_eq!(h.state().space().session().strokes().len(), 1, "a launch draws nothing");
    let start = h.state().space().scene().trajectories()[n].points[0];
    assert!(start.dot(h.state().space().camera.frame().2).abs() < 1e-9, "starts on the plane");
}

#[test]
fn hovering_a_selected_sample_picks_it_for_the_read_out() {
    let mut h = fig1();
    let space = h.state().space();
    let rect = canvas(&h);
    let (center, height) = (DVec2::new(rect.center().x as f64, rect.center().y as f64), rect.height() as f64);
    let (i, screen) = space
        .session()
        .points()
        .iter()
        .enumerate()
        .filter(|(_, p)| p.gp_index.is_some())
        .find_map(|(i, p)| {
            space.camera.project(DVec3::from_slice(&p.x), center, height).map(|s| (i, s.screen))
        })
        .expect("a selected sample in view");
    h.hover_at(Pos2::new(screen.x as f32, screen.y as f32));
    h.run_steps(2);
    let hovered = h.state().space().hovered().expect("a sample under the pointer");
    let rec = &h.state().space().session().points()[hovered];
    let at = DVec3::from_slice(&rec.x);
    let picked = DVec3::from_slice(&h.state().space().session().points()[i].x);
    assert!(at.distance(picked) < 0.05, "the hovered sample is the one under the pointer");
}

#[test]
fn a_3d_session_saves_and_loads_back_into_the_3d_view_also_through_a_link() {
    let h = fig1();
    let json = h.state().space().session().to_json();
    let counts = h.state().space().session().counts();
    let mut fresh = harness_with(GpmdsApp::new().without_hint(), vec2(1200.0, 800.0));
    fresh.state_mut().open_bytes("fig1.json", json.as_bytes());
    fresh.run_steps(2);
    assert_eq!(fresh.state().view_kind(), ViewKind::Spatial);
    assert_eq!(fresh.state().space().session().counts(), counts);
    assert_eq!(fresh.state().space().session().to_json(), json, "byte-identical after a load");
    let link = gpmds::share::encode_session(h.state().space().session());
    let back = gpmds::share::decode_session(&link).unwrap();
    let mut linked = harness_with(GpmdsApp::new().without_hint(), vec2(1200.0, 800.0));
    linked.state_mut().replace_session(back);
    linked.run_steps(2);
    assert_eq!(linked.state().view_kind(), ViewKind::Spatial);
    assert_eq!(linked.state().space().session().to_json(), json);
}

/// Two helices down to the origin as a `demo,t,x,y,z` file.
fn helices_csv() -> String {
    let mut csv = String::from("demo,t,x,y,z\n");
    for d in 0..2 {
        for k in 0..=120 {
            let s = k as f64 / 120.0;
            let a = 3.0 * std::f64::consts::PI * s + d as f64;
            let r = 0.8 * (1.0 - s);
            csv.push_str(&format!("{d},{},{},{},{}\n", 2.0 * s, r * a.cos(), r * a.sin(), 0.9 * (1.0 - s)));
        }
    }
    csv
}

#[test]
fn a_3d_csv_opens_in_the_3d_view_and_a_bad_one_changes_nothing() {
    let mut h = harness_with(GpmdsApp::new().without_hint(), vec2(1200.0, 800.0));
    h.state_mut().open_bytes("helices.csv", helices_csv().as_bytes());
    h.run_steps(2);
    assert_eq!(h.state().view_kind(), ViewKind::Spatial);
    let session = h.state().space().session();
    assert_eq!(session.strokes().len(), 2, "one demonstration each");
    let counts = session.counts();
    assert!(counts.selected > 3 && counts.collected > 100, "{counts:?}");
    settle(&mut h);
    let before = h.state().space().session().to_json();
    let bad = helices_csv().replace("0,0.1,", "0,NaN,");
    h.state_mut().open_bytes("bad.csv", bad.as_bytes());
    h.run_steps(2);
    assert_eq!(h.state().space().session().to_json(), before, "a bad file changes nothing");
    let message = h.state().messages().error().map(ToString::to_string).expect("an error");
    assert!(message.contains("bad.csv"), "{message}");
}

#[test]
fn on_a_phone_the_3d_view_takes_the_screen_and_its_tools_are_on_it() {
    let mut h = harness_with(GpmdsApp::new().without_hint().with_fig1(), vec2(400.0, 820.0));
    settle(&mut h);
    let rect = canvas(&h);
    // (kittest puts an 8-point margin around the app.)
    assert!(rect.width() == 400.0 - 16.0 && rect.height() > 700.0, "the view takes the screen: {rect:?}");
    for name in ["view3d.orbit", "view3d.draw", "view3d.launch", "view3d.reset"] {
        let p = widget(&h, name);
        assert!(rect.contains(p), "{name} at {p:?} outside the view {rect:?}");
    }
    let p = widget(&h, "view3d.draw");
    click(&mut h, p);
    assert_eq!(h.state().space().tool, Tool::Draw);
}
