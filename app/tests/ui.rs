//! Headless UI tests: real frames of the app with simulated pointer input (egui_kittest).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use egui::{Event, Modifiers, PointerButton, Pos2, Vec2, pos2, vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use glam::DVec2;
use gpmds::dynamics::Dynamics as _;
use gpmds_app::GpmdsApp;

fn harness() -> Harness<'static, GpmdsApp> {
    let mut h = Harness::builder()
        .with_size(vec2(1200.0, 800.0))
        .build_ui_state(|ui, app: &mut GpmdsApp| app.show(ui, None), GpmdsApp::new());
    h.run_steps(3);
    h
}

mod pointer;
use pointer::left_drag;

fn button(h: &Harness<'_, GpmdsApp>, pos: Pos2, pressed: bool, button: PointerButton) {
    h.event(Event::PointerButton { pos, button, pressed, modifiers: Modifiers::NONE });
}

#[test]
fn left_drag_on_the_canvas_captures_a_stroke_in_world_coordinates() {
    let mut h = harness();
    let (a, b) = (pos2(600.0, 300.0), pos2(900.0, 520.0));
    left_drag(&mut h, a, b, 20);

    let app = h.state();
    assert_eq!(app.strokes().len(), 1, "one stroke expected");
    let samples = &app.strokes()[0].samples;
    assert!(samples.len() >= 15, "only {} samples", samples.len());
    // World coordinates: the ends map back to the screen points that were dragged.
    let first = app.world_to_screen(&samples[0].x).unwrap();
    let last = app.world_to_screen(&samples[samples.len() - 1].x).unwrap();
    assert!(first.distance(a) < 1.5, "first sample at {first:?}, pressed at {a:?}");
    assert!(last.distance(b) < 1.5, "last sample at {last:?}, released at {b:?}");
    assert!(samples[samples.len() - 1].x[1] < samples[0].x[1]);
    assert!(samples.windows(2).all(|w| w[1].t >= w[0].t));
    let status = app.status();
    assert_eq!(status.strokes, 1);
    assert!(status.streamlines > 10, "streamlines: {}", status.streamlines);
}

#[test]
fn drawing_teaches_the_gp_and_bends_the_field_only_near_the_stroke() {
    let mut h = harness();
    // A stroke from left to right across the upper canvas, where the base flow points down-left.
    let (a, b) = (pos2(520.0, 220.0), pos2(860.0, 220.0));
    let w_mid = h.state().screen_to_world(a.lerp(b, 0.5)).unwrap();
    let w_far = h.state().screen_to_world(pos2(1100.0, 720.0)).unwrap();
    let v_mid0 = h.state().model().velocity(&w_mid);
    let v_far0 = h.state().model().velocity(&w_far);
    let rev0 = h.state().status().revision;
    left_drag(&mut h, a, b, 30);

    let app = h.state();
    let s = app.status();
    assert!(s.collected >= 10, "collected {}", s.collected);
    assert!(s.selected >= 3, "selected {}", s.selected);
    let funnel = (0..app.model().len()).filter(|&i| app.model().is_funnel_row(i)).count();
    assert_eq!(s.selected + funnel, app.model().len(), "selected samples and funnel rows are the GP's rows");
    assert!(funnel > 0, "the app's funnel adds rows beside the stroke");
    assert_eq!(s.collected, app.session().points().len());
    assert!(s.revision > rev0);
    let v_mid = app.model().velocity(&w_mid);
    let v_far = app.model().velocity(&w_far);
    assert!(
        DVec2::from_slice(&v_mid).distance(DVec2::from_slice(&v_mid0)) > 0.2,
        "near the stroke {v_mid0:?} -> {v_mid:?}"
    );
    assert!(v_mid[0] > 0.0, "the flow should now move right along the stroke: {v_mid:?}");
    assert_eq!(v_far, v_far0, "far from the stroke the flow must not change");
}

#[test]
fn undo_restores_the_previous_model_exactly_and_keyboard_redo_brings_it_back() {
    let mut h = harness();
    left_drag(&mut h, pos2(520.0, 220.0), pos2(860.0, 240.0), 25);
    let probes: Vec<[f64; 2]> = [pos2(600.0, 230.0), pos2(700.0, 300.0), pos2(800.0, 200.0)]
        .iter()
        .map(|p| h.state().screen_to_world(*p).unwrap())
        .collect();
    let after_one: Vec<Vec<f64>> = probes.iter().map(|p| h.state().model().velocity(p)).collect();
    let m1 = h.state().model().len();
    left_drag(&mut h, pos2(650.0, 500.0), pos2(820.0, 330.0), 25);
    assert!(h.state().model().len() > m1);
    let after_two: Vec<Vec<f64>> = probes.iter().map(|p| h.state().model().velocity(p)).collect();
    assert_ne!(after_one, after_two);

    h.get_by_label("Undo").click();
    h.run_steps(2);
    assert_eq!(h.state().model().len(), m1);
    let undone: Vec<Vec<f64>> = probes.iter().map(|p| h.state().model().velocity(p)).collect();
    assert_eq!(undone, after_one, "undo must restore the model exactly");
    assert_eq!(h.state().strokes().len(), 1);

    // Keyboard: Ctrl+Shift+Z redoes, Ctrl+Z undoes.
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, egui::Key::Z);
    h.run_steps(2);
    let redone: Vec<Vec<f64>> = probes.iter().map(|p| h.state().model().velocity(p)).collect();
    assert_eq!(redone, after_two);
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(2);
    let undone2: Vec<Vec<f64>> = probes.iter().map(|p| h.state().model().velocity(p)).collect();
    assert_eq!(undone2, after_one);
    assert_eq!(h.state().strokes().len(), 1);
}

#[test]
fn launch_click_launches_a_trajectory_that_reaches_the_attractor() {
    let mut h = harness();
    h.get_by_label("Launch").click();
    h.run_steps(2);
    let p = pos2(1000.0, 200.0);
    h.hover_at(p);
    h.step();
    button(&h, p, true, PointerButton::Primary);
    h.step();
    button(&h, p, false, PointerButton::Primary);
    h.run_steps(3);
    let app = h.state();
    assert_eq!(app.trajectories().len(), 1);
    assert_eq!(app.status().trajectories, 1);
    let end = app.trajectories()[0].points.last().unwrap();
    assert!(end[0].hypot(end[1]) < 0.01, "ends at {end:?}");
    assert!(app.strokes().is_empty(), "a click must not draw");
}

#[test]
fn examples_load_and_invalid_settings_change_nothing() {
    let mut h = harness();
    h.state_mut().load_example(3);
    h.run_steps(3);
    let app = h.state();
    assert!(app.status().selected > 5, "example 2d selected {}", app.status().selected);
    assert_eq!(app.strokes().len(), 3);
    let settings = *app.model().settings();
    let len = app.model().len();
    // blend_outer below blend_inner is invalid: the core refuses, the model stays.
    h.state_mut().controls_mut().model.blend_inner = 0.9;
    h.state_mut().controls_mut().model.blend_outer = 0.2;
    h.state_mut().apply_model_sliders();
    h.run_steps(2);
    let app = h.state();
    assert_eq!(*app.model().settings(), settings);
    assert_eq!(app.model().len(), len);
    assert!(
        app.status().last_error.as_deref().unwrap_or("").contains("blend_outer"),
        "{:?}",
        app.status().last_error
    );
}

#[test]
fn panning_moves_the_view_but_not_the_stroke_and_undo_removes_it() {
    let mut h = harness();
    left_drag(&mut h, pos2(500.0, 400.0), pos2(700.0, 300.0), 10);
    let stroke = h.state().strokes()[0].clone();
    let screen_before = h.state().world_to_screen(&stroke.samples[0].x).unwrap();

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
    let screen_after = app.world_to_screen(&stroke.samples[0].x).unwrap();
    let moved: Vec2 = screen_after - screen_before;
    assert!((moved - vec2(80.0, 40.0)).length() < 2.0, "content moved by {moved:?}");

    h.get_by_label("Undo").click();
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
    let end = h.state().strokes()[0].samples.last().unwrap().x.clone();
    let d_before = h.state().world_to_screen(&end).unwrap().distance(anchor);

    h.event(Event::Zoom(2.0));
    h.run_steps(2);

    let app = h.state();
    let w_after = app.screen_to_world(anchor).unwrap();
    assert!((w_after[0] - w_before[0]).abs() < 1e-3 && (w_after[1] - w_before[1]).abs() < 1e-3);
    let d_after = app.world_to_screen(&end).unwrap().distance(anchor);
    assert!((d_after / d_before - 2.0).abs() < 0.02, "distance {d_before} -> {d_after}");
    assert_eq!(app.strokes().len(), 1, "zooming must not draw");
}

/// `demos` arcs in "mm" ending at the origin, `n` samples each, as `demo,t,x,y` CSV text.
fn arcs_csv(demos: usize, n: usize, lift: f64) -> String {
    let mut csv = String::from("demo,t,x,y\n");
    for d in 0..demos {
        for i in 0..n {
            let u = i as f64 / (n - 1) as f64;
            let (x, y) =
                (-40.0 * (1.0 - u), (lift + 5.0 * d as f64) * (std::f64::consts::PI * u).sin() * (1.0 - u));
            csv.push_str(&format!("{d},{},{x},{y}\n", 2.0 * u));
        }
    }
    csv
}

/// Probe velocities of the current model at a few world points.
fn probe(app: &GpmdsApp) -> Vec<Vec<f64>> {
    [[0.4, 0.6], [-0.7, -0.2], [1.0, -0.8]].iter().map(|x| app.model().velocity(x)).collect()
}

#[test]
fn loading_a_corrupt_session_changes_nothing_and_shows_an_error() {
    let mut h = harness();
    left_drag(&mut h, pos2(520.0, 220.0), pos2(860.0, 260.0), 25);
    let before = (probe(h.state()), h.state().status().selected, h.state().strokes().len());
    let good = h.state().session().to_json();
    for (name, bytes) in [
        ("broken.json", b"{\"format\": \"gpmds-session\", \"version\": 1".to_vec()),
        ("tampered.json", good.replace("gpmds-session", "other").into_bytes()),
        ("binary.json", vec![0xff, 0xfe, 0x00, 0x12]),
        ("nonsense.mat", b"MATLAB 5.0 MAT-file, but then nothing".to_vec()),
        ("empty.csv", Vec::new()),
    ] {
        h.state_mut().open_bytes(name, &bytes);
        h.run_steps(2);
        let app = h.state();
        assert_eq!(
            (probe(app), app.status().selected, app.strokes().len()),
            before,
            "{name} changed the state"
        );
        let message = app.messages().error().map(ToString::to_string).expect("an error message");
        assert!(message.contains(name), "{message}");
        // The message is on screen.
        assert!(h.query_all_by_label_contains(name).count() >= 1, "{name}: no message on screen");
    }
}

#[test]
fn a_saved_session_loads_back_with_its_strokes_and_undo() {
    let mut h = harness();
    left_drag(&mut h, pos2(520.0, 220.0), pos2(860.0, 260.0), 25);
    left_drag(&mut h, pos2(500.0, 600.0), pos2(800.0, 500.0), 25);
    let saved = h.state().session().to_json();
    let after_two = probe(h.state());
    h.state_mut().undo();
    h.run_steps(1);
    let after_one = probe(h.state());

    let mut fresh = harness();
    fresh.state_mut().open_bytes("session.json", saved.as_bytes());
    fresh.run_steps(2);
    assert_eq!(probe(fresh.state()), after_two);
    assert_eq!(fresh.state().strokes().len(), 2);
    fresh.state_mut().undo();
    fresh.run_steps(1);
    assert_eq!(probe(fresh.state()), after_one);
}

#[test]
fn loaded_demonstrations_feed_the_gp_frame_by_frame() {
    let csv = arcs_csv(2, 120, 20.0);
    let mut h = harness();
    h.state_mut().open_bytes("arcs.csv", csv.as_bytes());
    h.run_steps(2);
    assert!(h.state().data().loaded.is_some() && h.state().messages().error().is_none());
    h.get_by_label("Feed").click();
    h.run_steps(3);
    let early = h.state().status().collected;
    h.run_steps(40);
    let late = h.state().status().collected;
    assert!(early > 0 && late > early, "collected {early} then {late}");
    assert!(h.state().status().selected > 0);
    h.run_steps(5);
    assert!(h.state().data().metrics.is_some(), "metrics after feeding");
}

#[test]
fn the_repair_pass_is_on_by_default_and_can_be_switched_off() {
    let csv = arcs_csv(2, 120, 20.0);
    let fed = |untick: bool| {
        let mut h = harness();
        h.state_mut().open_bytes("arcs.csv", csv.as_bytes());
        h.run_steps(2);
        assert!(h.state().data().repair, "on by default");
        if untick {
            h.get_by_label("repair pass").click();
            h.run_steps(1);
            assert!(!h.state().data().repair);
        }
        h.get_by_label("Feed").click();
        h.run_steps(40);
        assert!(h.state().data().feeder.is_none(), "feeding finished");
        (h.state().strokes().len(), h.state().status().collected)
    };
    let (with, without) = (fed(false), fed(true));
    assert_eq!(without.0, 2, "one stroke per demonstration");
    assert_eq!(with.0, 4, "and one repair stroke each");
    assert!(with.1 >= without.1, "repairs only add judged points: {with:?} vs {without:?}");
}

#[test]
fn learn_seds_from_loaded_demonstrations_switches_the_base_across_frames() {
    // Large enough that training outlasts a frame's 8 ms of SEDS work in an optimised test build.
    let csv = arcs_csv(6, 600, 15.0);
    let mut h = harness();
    h.state_mut().open_bytes("arcs.csv", csv.as_bytes());
    h.run_steps(2);
    h.get_by_label("Learn SEDS").click();
    h.run_steps(2);
    assert!(h.state().messages().job().is_some_and(|s| s.starts_with("SEDS")));
    let mut frames = 0;
    while !matches!(h.state().model().base(), gpmds::dynamics::BaseDynamics::Seds(_)) && frames < 400 {
        h.step();
        frames += 1;
    }
    assert!(frames > 1, "SEDS should take several frames, took {frames}");
    assert!(
        matches!(h.state().model().base(), gpmds::dynamics::BaseDynamics::Seds(_)),
        "no SEDS after {frames} frames"
    );
    // The learned flow follows the demonstrations: at the arcs' start it points towards +x.
    let v = h.state().model().base().velocity(&[-0.8, 0.1]);
    assert!(v[0] > 0.0, "{v:?}");
    // The panel says the base is learned; picking the family the sliders still show brings it back.
    h.run_steps(2);
    assert!(h.query_by_label("SEDS, K = 5: pick a family to replace it").is_some(), "no SEDS line");
    h.get_by_label("family").click();
    h.run_steps(2);
    h.get_by_label("linear").click();
    h.run_steps(3);
    assert!(
        matches!(h.state().model().base(), gpmds::dynamics::BaseDynamics::Linear(_)),
        "SEDS not replaced"
    );
    assert!(h.query_by_label("SEDS, K = 5: pick a family to replace it").is_none());
}

#[test]
fn a_scripted_run_closes_the_window_after_its_frames() {
    let closes = |h: &Harness<'_, GpmdsApp>| {
        h.output()
            .viewport_output
            .get(&egui::ViewportId::ROOT)
            .is_some_and(|v| v.commands.contains(&egui::ViewportCommand::Close))
    };
    // Building the harness already runs a few frames; the count is well past them.
    let exit = gpmds::interactive::exit_after::ExitAfter::parse("30").ok();
    let mut h = Harness::builder()
        .with_size(vec2(1200.0, 800.0))
        .build_ui_state(|ui, app: &mut GpmdsApp| app.show(ui, None), GpmdsApp::new().with_exit_after(exit));
    let mut closed_at = Vec::new();
    for _ in 0..40 {
        h.step();
        if closes(&h) {
            closed_at.push(h.state().status().frames);
        }
    }
    assert_eq!(closed_at, [30], "Close is sent once, on frame 30");
    assert!(h.state().status().streamlines > 0);

    let mut plain = harness();
    plain.run_steps(10);
    assert!(!closes(&plain), "no Close without a scripted exit");
}

#[test]
fn layers_named_in_the_url_are_switched_off_and_unknown_names_are_ignored() {
    let run = |app: GpmdsApp| {
        let mut h = Harness::builder()
            .with_size(vec2(1200.0, 800.0))
            .build_ui_state(|ui, app: &mut GpmdsApp| app.show(ui, None), app);
        h.run_steps(5);
        h.state().status().particles
    };
    assert!(run(GpmdsApp::new()) > 0, "particles are on by default");
    assert_eq!(run(GpmdsApp::new().with_layers_off("heat, particles,no-such-layer")), 0);
    assert!(run(GpmdsApp::new().with_layers_off("")) > 0);
}

/// Textured meshes other than the font atlas in the last frame's output (egui paints images as meshes).
fn image_meshes(h: &Harness<'_, GpmdsApp>) -> usize {
    fn count(shape: &egui::Shape) -> usize {
        match shape {
            egui::Shape::Vec(shapes) => shapes.iter().map(count).sum(),
            egui::Shape::Mesh(mesh) => usize::from(mesh.texture_id != egui::TextureId::default()),
            _ => 0,
        }
    }
    h.output().shapes.iter().map(|c| count(&c.shape)).sum()
}

/// Steps until the convergence layer has finished a pass after `passes` and is idle (at most `cap` frames).
fn until_converged(
    h: &mut Harness<'_, GpmdsApp>,
    passes: u64,
    cap: usize,
) -> gpmds::interactive::status::ConvergenceStatus {
    for _ in 0..cap {
        h.step();
        if let Some(c) = h.state().status().convergence
            && c.passes > passes
            && !c.running
        {
            return c;
        }
    }
    panic!("no finished convergence pass after {cap} frames: {:?}", h.state().status().convergence);
}

#[test]
fn the_convergence_layer_shades_a_circulation_drawn_against_the_flow_and_switches_off() {
    let app = GpmdsApp::new().with_layers_off("heat,points,particles").with_convergence_budget_ms(40.0);
    let mut h = Harness::builder()
        .with_size(vec2(1200.0, 800.0))
        .build_ui_state(|ui, app: &mut GpmdsApp| app.show(ui, None), app);
    h.run_steps(3);
    let base = until_converged(&mut h, 0, 400);
    assert!(base.cells > 1000, "{base:?}");
    assert_eq!(base.counts.failing(), 0, "the base system converges from everywhere: {base:?}");
    h.step();
    assert_eq!(image_meshes(&h), 1, "the layer's texture is painted");

    // A counter-clockwise circle around the attractor, against the base's clockwise swirl: the
    // rotation the GP learns points the flow outwards along the circle, and a circulation forms.
    let points: Vec<Pos2> = (0..=80)
        .map(|k| {
            let a = std::f64::consts::TAU * 1.1 * f64::from(k) / 80.0;
            h.state().world_to_screen([0.8 * a.cos(), 0.8 * a.sin()]).unwrap()
        })
        .collect();
    h.hover_at(points[0]);
    h.step();
    h.drag_at(points[0]);
    h.step();
    for p in &points[1..] {
        h.hover_at(*p);
        h.step();
        let c = h.state().status().convergence.unwrap();
        assert!(c.paused, "the pass is paused while drawing");
        assert_eq!(c.passes, base.passes, "no pass finishes while drawing");
    }
    h.drop_at(points[points.len() - 1]);
    h.step();
    let after = until_converged(&mut h, base.passes, 600);
    assert!(h.state().model().len() > 10);
    assert!(after.counts.failing() > 20, "the circulation should trap starts: {after:?}");
    assert!(after.counts.reached > 100, "near x* starts still reach it: {after:?}");
    // x* still attracts inside the loop (its local stability is kept); far outside, starts are caught
    // (this slowly drawn loop turns so slowly that most do not close a loop within the horizon).
    let map = h.state().convergence_map().unwrap();
    assert_eq!(map.verdict_at([0.15, 0.1]), Some(gpmds::convergence::CellVerdict::Reached));
    let far = h.state().screen_to_world(pos2(1150.0, 760.0)).unwrap();
    assert!(map.verdict_at(far).is_some_and(|v| v.fails()), "{far:?}");
    // The same loop drawn at a brisk pace (the "Limits" example): starts close the loop, a cycle.
    h.state_mut().load_example(4);
    let example = until_converged(&mut h, after.passes, 600);
    assert!(example.counts.cycle > example.counts.reached, "{example:?}");

    h.get_by_label("convergence").click();
    h.run_steps(2);
    assert_eq!(h.state().status().convergence, None, "switched off");
    assert_eq!(image_meshes(&h), 0, "nothing painted once off");
}

/// A session holding at least `m` selected points: curved strokes across the view, offered whole.
fn large_session(h: &Harness<'_, GpmdsApp>, m: usize) -> gpmds::session::Session {
    let mut session = h.state().session().clone();
    let mut k = 0u32;
    while session.model().len() < m {
        let (c, a0) = (f64::from(k % 9) * 0.37 - 1.5, f64::from(k) * 2.4);
        let pairs = (0..40)
            .map(|i| {
                let a = a0 + 0.08 * f64::from(i);
                let x = vec![c + 0.3 * a.cos(), f64::from(k % 7) * 0.4 - 1.2 + 0.3 * a.sin()];
                gpmds::demonstration::TrainingPair { x, xdot: vec![-0.8 * a.sin(), 0.8 * a.cos()] }
            })
            .collect();
        session.add_pairs(pairs).unwrap();
        k += 1;
        assert!(k < 500, "the strokes stopped adding points at M = {}", session.model().len());
    }
    session
}

#[test]
fn the_length_scale_slider_previews_at_once_and_lands_on_the_exact_model() {
    let mut h = harness();
    let session = large_session(&h, 400);
    h.state_mut().replace_session(session.clone());
    h.run_steps(2);
    let old = h.state().model().settings().gp;
    let new_l = 2.0 * old.length_scale;
    let rebuilds = h.state().status().render_rebuilds;
    h.state_mut().controls_mut().model.length_scale = new_l;
    h.state_mut().apply_model_sliders();
    h.step();
    let status = h.state().status().clone();
    assert!(status.refactor.running, "{:?}", status.refactor);
    assert_eq!(status.refactor.rows, h.state().model().len());
    assert!(status.render_rebuilds > rebuilds, "the preview is drawn in the same frame");
    assert_eq!(h.state().model().settings().gp, old, "the exact model is not in place yet");
    let mut frames = 0;
    while h.state().status().refactor.running {
        h.step();
        frames += 1;
        assert!(frames < 2000, "the refactor never completed");
    }
    let mut exact = session;
    let gp = gpmds::gp::GpParams { length_scale: new_l, ..old };
    exact.set_settings(gpmds::model::ModelSettings { gp, ..*exact.model().settings() }, false).unwrap();
    let app = h.state();
    assert_eq!(app.model().settings().gp, gp);
    assert_eq!(app.model().gp().weights(), exact.model().gp().weights());
    assert!(app.status().refactor.last_ms.is_some() && app.status().last_error.is_none());
}

/// Frames until the app's history replay is done (at most `limit`).
fn until_replayed(h: &mut Harness<'_, GpmdsApp>, limit: usize) -> usize {
    let mut frames = 0;
    while h.state().status().replay.is_some() {
        h.step();
        frames += 1;
        assert!(frames < limit, "the replay never completed");
    }
    frames
}

#[test]
fn a_new_base_and_rejudging_replay_over_frames_and_land_on_the_blocking_result() {
    let mut h = harness();
    // Large enough that each replay outlasts a frame (20 ms of replay per frame) in an optimised test
    // build too.
    let session = large_session(&h, 1500);
    h.state_mut().replace_session(session.clone());
    h.run_steps(2);
    let before = h.state().session().to_json();
    let rebuilds = h.state().status().render_rebuilds;
    h.state_mut().controls_mut().base.rate = 1.7;
    h.state_mut().apply_base_sliders();
    h.step();
    let (done, total) = h.state().status().replay.expect("a replay runs");
    assert!(h.state().status().render_rebuilds > rebuilds, "the preview over the new base is drawn at once");
    assert!(done < total && total == session.points().len(), "{done} of {total}");
    assert_eq!(h.state().session().to_json(), before, "the old model stays until the replay lands");
    until_replayed(&mut h, 5000);
    let mut blocking = session.clone();
    let base = h.state_mut().controls_mut().base.build().unwrap();
    blocking.set_base(base).unwrap();
    assert_eq!(h.state().session().to_json(), blocking.to_json());
    assert_eq!(h.state().model().gp().weights(), blocking.model().gp().weights());

    // Re-judge under a stricter speed threshold.
    h.state_mut().controls_mut().model.j1 = 0.1;
    h.state_mut().rejudge();
    h.step();
    assert!(h.state().status().replay.is_some());
    until_replayed(&mut h, 5000);
    let settings = *h.state().model().settings();
    assert_eq!(settings.selection.j1_max, Some(0.1));
    blocking.set_settings(settings, true).unwrap();
    assert_eq!(h.state().session().to_json(), blocking.to_json());
    assert!(h.state().status().last_error.is_none(), "{:?}", h.state().status().last_error);
}

#[test]
fn cancelling_a_replay_keeps_the_model_and_the_sliders() {
    let mut h = harness();
    // Large enough that the replay outlasts the frames before the click (20 ms of replay per frame),
    // in an optimised test build too.
    let session = large_session(&h, 1500);
    h.state_mut().replace_session(session);
    h.run_steps(2);
    let before = h.state().session().to_json();
    let old_rate = h.state_mut().controls_mut().base.rate;
    h.state_mut().controls_mut().base.rate = 2.5;
    h.state_mut().apply_base_sliders();
    h.step();
    assert!(h.state().status().replay.is_some());
    h.step();
    assert!(h.state().status().replay.is_some(), "still replaying in the next frame");
    h.get_by_label("Cancel").click();
    h.run_steps(2);
    assert!(h.state().status().replay.is_none());
    assert_eq!(h.state().session().to_json(), before);
    assert_eq!(h.state_mut().controls_mut().base.rate, old_rate, "the slider goes back");
}

/// The app at a phone's size (points = CSS pixels), a few frames in.
fn phone() -> Harness<'static, GpmdsApp> {
    let mut h = Harness::builder()
        .with_size(vec2(400.0, 820.0))
        .build_ui_state(|ui, app: &mut GpmdsApp| app.show(ui, None), GpmdsApp::new());
    h.run_steps(3);
    h
}

#[test]
fn on_a_narrow_screen_the_canvas_takes_the_width_and_the_drawer_opens_and_closes() {
    let mut h = phone();
    // (kittest puts an 8-point margin around the app.)
    let canvas = h.state().canvas_rect().unwrap();
    assert_eq!(canvas.width(), 400.0 - 16.0, "the canvas shares the screen: {canvas:?}");
    assert!(canvas.top() < 90.0 && canvas.bottom() == 820.0 - 8.0, "{canvas:?}");
    assert!(h.state().status().narrow);
    assert!(!h.state().drawer_open(), "the drawer starts closed");
    assert!(h.query_by_label("Original dynamics").is_none(), "panel contents shown with the drawer closed");
    // The main actions are one tap away on the toolbar.
    for name in ["Draw", "Launch", "Undo", "Examples", "Save picture", "?"] {
        assert!(h.query_by_label(name).is_some(), "no {name} on the toolbar");
    }

    h.get_by_label("Menu").click();
    h.run_steps(3); // (a new area is laid out invisibly in its first frame)
    assert!(h.state().drawer_open());
    assert!(h.query_by_label("Original dynamics").is_some(), "the drawer shows the panel");
    let drawer = h.state().status().widgets["drawer"];
    assert!(drawer[2] < 380.0 && drawer[2] > 300.0, "drawer {drawer:?}");
    // A tap beside the drawer closes it and draws nothing.
    let beside = pos2(0.5 * (drawer[2] + 392.0), 500.0);
    h.hover_at(beside);
    h.step();
    button(&h, beside, true, PointerButton::Primary);
    h.step();
    button(&h, beside, false, PointerButton::Primary);
    h.run_steps(2);
    assert!(!h.state().drawer_open(), "a tap beside the drawer closes it");
    assert!(h.state().strokes().is_empty());
    assert_eq!(h.state().status().trajectories, 0);

    // Escape closes it too; the canvas is the same as before.
    h.get_by_label("Menu").click();
    h.run_steps(2);
    assert!(h.state().drawer_open());
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    assert!(!h.state().drawer_open());
    assert_eq!(h.state().canvas_rect().unwrap(), canvas);
}

#[test]
fn on_a_phone_a_stroke_started_at_a_quarter_of_the_width_draws() {
    let mut h = phone();
    let (a, b) = (pos2(100.0, 400.0), pos2(300.0, 560.0));
    left_drag(&mut h, a, b, 16);
    let app = h.state();
    assert_eq!(app.strokes().len(), 1);
    let first = app.world_to_screen(&app.strokes()[0].samples[0].x).unwrap();
    assert!(first.distance(a) < 1.5, "first sample at {first:?}");
}

#[test]
fn a_wide_screen_keeps_the_side_panel() {
    let h = harness();
    let canvas = h.state().canvas_rect().unwrap();
    assert!(!h.state().status().narrow);
    assert!((canvas.left() - 290.0).abs() < 12.0 && canvas.right() > 1185.0, "{canvas:?}");
    assert!(h.query_by_label("Original dynamics").is_some());
    assert!(h.query_by_label("Menu").is_none(), "no drawer button on a wide screen");
}

#[test]
fn question_mark_and_f1_toggle_the_help_and_escape_closes_it() {
    let mut h = harness();
    let title = "What am I looking at?";
    assert!(h.query_by_label(title).is_none());
    h.key_press(egui::Key::F1);
    h.run_steps(2);
    assert!(h.state().status().help_open && h.query_by_label(title).is_some(), "F1 opens the help");
    h.key_press(egui::Key::F1);
    h.run_steps(2);
    assert!(!h.state().status().help_open, "F1 again closes it");
    h.key_press_modifiers(Modifiers::SHIFT, egui::Key::Questionmark);
    h.run_steps(2);
    assert!(h.query_by_label(title).is_some(), "? opens the help");
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    assert!(h.query_by_label(title).is_none(), "Escape closes it");
    // On a phone the help fits the screen.
    let mut p = phone();
    p.get_by_label("?").click();
    p.run_steps(3);
    let window = p.get_by_label(title).rect();
    assert!(window.left() >= 0.0 && window.right() <= 400.0, "help window {window:?} off a 400-point screen");
}

/// eframe storage in memory (what localStorage is on the web).
#[derive(Default)]
struct MemoryStorage(std::collections::HashMap<String, String>);

impl eframe::Storage for MemoryStorage {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_owned(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

#[test]
fn the_first_visit_hint_goes_after_the_first_stroke_and_stays_away_next_time() {
    let mut h = harness();
    assert!(h.state().status().hint, "a fresh visit shows the hint");
    // Pan and zoom do not dismiss it; a click does not either.
    h.event(Event::Zoom(1.5));
    h.run_steps(2);
    assert!(h.state().status().hint);
    left_drag(&mut h, pos2(600.0, 300.0), pos2(900.0, 500.0), 12);
    assert!(!h.state().status().hint, "the hint stays after the first stroke");
    // Undo brings the empty canvas back, not the hint.
    h.get_by_label("Undo").click();
    h.run_steps(2);
    assert!(h.state().strokes().is_empty() && !h.state().status().hint);

    let mut storage = MemoryStorage::default();
    eframe::App::save(h.state_mut(), &mut storage);
    assert_eq!(storage.0.get(gpmds_app::hint::STORAGE_KEY).map(String::as_str), Some("1"));
    let mut again = Harness::builder().with_size(vec2(1200.0, 800.0)).build_ui_state(
        |ui, app: &mut GpmdsApp| app.show(ui, None),
        GpmdsApp::new().with_hint_from(Some(&storage as &dyn eframe::Storage)),
    );
    again.run_steps(3);
    assert!(!again.state().status().hint, "the hint came back on the next visit");
    // An unvisited browser (empty storage) shows it.
    let empty = MemoryStorage::default();
    let mut fresh = Harness::builder().with_size(vec2(1200.0, 800.0)).build_ui_state(
        |ui, app: &mut GpmdsApp| app.show(ui, None),
        GpmdsApp::new().with_hint_from(Some(&empty as &dyn eframe::Storage)),
    );
    fresh.run_steps(3);
    assert!(fresh.state().status().hint);
}

#[test]
fn performance_statistics_are_collapsed_until_asked_for() {
    let mut h = harness();
    assert!(h.query_by_label("collected").is_some(), "the learner's counters are shown");
    for label in ["frame CPU p50", "frame CPU p95", "last field rebuild", "field rebuilds"] {
        assert!(h.query_by_label(label).is_none(), "{label} shown before Performance is opened");
    }
    h.get_by_label("Performance").click();
    h.run_steps(2);
    for label in ["frame CPU p50", "frame CPU p95", "last field rebuild", "field rebuilds"] {
        assert!(h.query_by_label(label).is_some(), "{label} missing under Performance");
    }
}

#[test]
fn a_long_press_launches_a_trajectory_and_draws_nothing() {
    let mut h = Harness::builder()
        .with_size(vec2(1200.0, 800.0))
        .with_step_dt(0.1)
        .build_ui_state(|ui, app: &mut GpmdsApp| app.show(ui, None), GpmdsApp::new());
    h.run_steps(3);
    let p = pos2(1000.0, 250.0);
    h.hover_at(p);
    h.step();
    button(&h, p, true, PointerButton::Primary);
    h.step();
    h.run_steps(3); // 0.3 s: not yet
    assert_eq!(h.state().status().trajectories, 0, "launched before the long-press was due");
    h.run_steps(4); // 0.7 s
    assert_eq!(h.state().status().trajectories, 1, "a long-press launches");
    button(&h, p, false, PointerButton::Primary);
    h.run_steps(3);
    let app = h.state();
    assert_eq!(app.status().trajectories, 1, "the release must not launch again");
    assert!(app.strokes().is_empty(), "a long-press must not draw");
    let start = app.trajectories()[0].points[0];
    let at = app.world_to_screen(start).unwrap();
    assert!(at.distance(p) < 1.5, "launched at {at:?}, pressed at {p:?}");
}

#[test]
fn a_two_finger_pinch_zooms_about_the_fingers() {
    let mut h = harness();
    let touch = |h: &Harness<'_, GpmdsApp>, id: u64, phase: egui::TouchPhase, pos: Pos2| {
        h.event(Event::Touch {
            device_id: egui::TouchDeviceId(1),
            id: egui::TouchId(id),
            phase,
            pos,
            force: None,
        });
    };
    // As eframe's web backend does: the first finger is also the pointer (press, moves, release).
    let centre = pos2(800.0, 420.0);
    let w_before = h.state().screen_to_world(centre).unwrap();
    let scale_before = h.state().status().view[2];
    let d0 = 40.0;
    let left = |d: f32| centre - vec2(d, 0.0);
    h.hover_at(left(d0));
    touch(&h, 1, egui::TouchPhase::Start, left(d0));
    button(&h, left(d0), true, PointerButton::Primary);
    h.step();
    touch(&h, 2, egui::TouchPhase::Start, centre + vec2(d0, 0.0));
    h.step();
    for k in 1..=10 {
        let d = d0 * (1.0 + k as f32 / 10.0);
        h.hover_at(left(d));
        touch(&h, 1, egui::TouchPhase::Move, left(d));
        touch(&h, 2, egui::TouchPhase::Move, centre + vec2(d, 0.0));
        h.step();
    }
    touch(&h, 2, egui::TouchPhase::End, centre + vec2(2.0 * d0, 0.0));
    touch(&h, 1, egui::TouchPhase::End, left(2.0 * d0));
    button(&h, left(2.0 * d0), false, PointerButton::Primary);
    h.run_steps(3);
    let app = h.state();
    let ratio = app.status().view[2] / scale_before;
    assert!((ratio - 2.0).abs() < 0.1, "fingers twice as far apart zoom by {ratio}");
    let w_after = app.screen_to_world(centre).unwrap();
    let moved_pts = DVec2::from(w_after).distance(w_before.into()) * app.status().view[2];
    assert!(moved_pts < 3.0, "the point between the fingers moved by {moved_pts} points");
    assert!(app.strokes().is_empty(), "a pinch must not draw");
}

#[test]
fn save_picture_without_a_renderer_reports_a_clear_error() {
    // kittest paints nothing, so no frame arrives: the app must say so, not hang or panic.
    let mut h = harness();
    h.get_by_label("Save picture").click();
    h.run_steps(40);
    let status = h.state().status();
    let err = status.last_error.as_deref().unwrap_or("");
    assert!(err.contains("picture not saved") && err.contains("no picture"), "{err:?}");
    assert_eq!(status.pictures, 0);
    assert!(status.hint, "the hint is back after the capture gave up");
}

#[test]
fn on_a_narrow_screen_the_legends_fold_away_and_come_back() {
    let mut h = phone();
    assert!(!h.state().status().legend, "the legends start folded on a phone");
    h.get_by_label("Legend").click();
    h.run_steps(2);
    assert!(h.state().status().legend);
    h.get_by_label("Hide legend").click();
    h.run_steps(2);
    assert!(!h.state().status().legend);
    assert!(h.state().strokes().is_empty(), "the taps drew nothing");
    let wide = harness();
    assert!(
        wide.state().status().legend && wide.query_by_label("Legend").is_none(),
        "wide screens keep them"
    );
}
