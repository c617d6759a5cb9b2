//! Soak test of the app (issue 14's safety net): seeded random UI events through real frames
//! (egui_kittest), checking after each one that nothing panicked and that the model, the history and
//! what the app reports agree; at the end, that a session saved, loaded and saved again is
//! byte-identical.
//!
//! `GPMDS_SOAK_EVENTS` (default 10 000) and `GPMDS_SOAK_SEED` (default 1) set the run; a failure
//! prints the event number and the seed, so it can be replayed.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use egui::{
    Event, Key, Modifiers, MouseWheelSource, MouseWheelUnit, PointerButton, Pos2, TouchPhase, pos2, vec2,
};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use gpmds::session::{Operation, Session};
use gpmds_app::GpmdsApp;

// The shared test support of both crates (seeded RNG and helpers) lives with the core's tests.
#[path = "../../tests/support/mod.rs"]
mod support;
use support::XorShift;

/// One of `items`, uniformly.
fn pick<'a, T>(rng: &mut XorShift, items: &'a [T]) -> &'a T {
    &items[rng.below(items.len() as u64) as usize]
}

/// Display layers that only cost frame time here (they are tested in app/tests/ui.rs and the e2e tests):
/// the particles and the convergence map would animate and recompute every frame.
const LAYERS_OFF: &str = "particles,convergence";

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// A point on the canvas (right of the side panel).
fn canvas_point(rng: &mut XorShift, h: &Harness<'_, GpmdsApp>) -> Pos2 {
    let r =
        h.state().canvas_rect().unwrap_or(egui::Rect::from_min_max(pos2(300.0, 10.0), pos2(1190.0, 790.0)));
    pos2(r.left() + rng.unit() as f32 * r.width(), r.top() + rng.unit() as f32 * r.height())
}

/// Values a slider can be set to, the absurd ones included.
fn slider_value(rng: &mut XorShift, typical: (f64, f64)) -> f64 {
    match rng.below(10) {
        0 => f64::NAN,
        1 => -1.0,
        2 => 1e12,
        3 => 0.0,
        _ => typical.0 + rng.unit() * (typical.1 - typical.0),
    }
}

fn key(h: &Harness<'_, GpmdsApp>, key: Key, modifiers: Modifiers) {
    for pressed in [true, false] {
        h.event(Event::Key { key, physical_key: None, pressed, repeat: false, modifiers });
    }
}

/// A file dropped on the app: garbage, a truncated or valid session, a valid or broken CSV.
fn file(rng: &mut XorShift, session_json: &str) -> (&'static str, Vec<u8>) {
    match rng.below(5) {
        0 => ("noise.mat", (0..rng.below(400)).map(|_| rng.next() as u8).collect()),
        1 => {
            let cut = rng.below(session_json.len() as u64 + 1) as usize;
            ("cut.json", session_json.as_bytes()[..cut].to_vec())
        }
        2 => ("whole.json", session_json.as_bytes().to_vec()),
        3 => {
            let mut csv = String::from("demo,t,x,y\n");
            for i in 0..60 {
                let u = f64::from(i) / 59.0;
                csv.push_str(&format!(
                    "0,{},{},{}\n",
                    2.0 * u,
                    -30.0 * (1.0 - u),
                    10.0 * (3.0 * u).sin() * (1.0 - u)
                ));
            }
            ("arc.csv", csv.into_bytes())
        }
        _ => ("broken.csv", b"demo,t,x,y\n0,0,1,2\n0,nan,1,2\n0,-1,,\n".to_vec()),
    }
}

/// The checks after every event: the app's report, the session's points and the GP agree.
fn check(h: &Harness<'_, GpmdsApp>, event: u64, seed: u64) {
    let app = h.state();
    let session = app.session();
    let model = session.model();
    let ctx = || format!("event {event}, seed {seed}");
    let status = app.status();
    assert_eq!(status.m, model.len(), "{}: status M", ctx());
    assert_eq!(status.selected, session.counts().selected, "{}: status selected", ctx());
    let mut rows: Vec<usize> = session.points().iter().filter_map(|p| p.gp_index).collect();
    rows.sort_unstable();
    rows.dedup();
    let funnel = (0..model.len()).filter(|&i| model.is_funnel_row(i)).count();
    assert!(rows.iter().all(|&r| !model.is_funnel_row(r)), "{}: no point on a funnel row", ctx());
    assert_eq!(rows.len() + funnel, model.len(), "{}: every other GP row has exactly one point", ctx());
    assert!(rows.last().is_none_or(|&r| r < model.len()), "{}: point rows in range", ctx());
    assert!(model.gp().weights().iter().all(|w| w.is_finite()), "{}: finite weights", ctx());
}

/// The app's visible strokes are the session's strokes since its last clear.
fn check_strokes(h: &Harness<'_, GpmdsApp>, event: u64, seed: u64) {
    let app = h.state();
    if app.session().stroke_active() {
        return;
    }
    let ops = app.session().to_file().operations;
    let since_clear = ops.iter().rposition(|op| matches!(op, Operation::Clear)).map_or(0, |i| i + 1);
    let strokes = ops[since_clear..].iter().filter(|op| matches!(op, Operation::Stroke(_))).count();
    assert_eq!(
        app.strokes().len(),
        strokes,
        "event {event}, seed {seed}: the canvas's strokes and the history"
    );
}

#[test]
fn ten_thousand_random_ui_events_keep_model_history_and_screen_in_agreement() {
    let events = env("GPMDS_SOAK_EVENTS", 10_000);
    let seed = env("GPMDS_SOAK_SEED", 1).max(1);
    let mut rng = XorShift(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let mut h = Harness::builder().with_size(vec2(1200.0, 800.0)).build_ui_state(
        |ui, app: &mut GpmdsApp| app.show(ui, None),
        GpmdsApp::new().with_layers_off(LAYERS_OFF),
    );
    h.run_steps(3);
    let mut max_m = 0;
    let mut saved = h.state().session().to_json();
    let mut counts = [0u64; 12];
    let mut event = 0;
    let trace = std::env::var("GPMDS_SOAK_TRACE").is_ok();
    while event < events {
        // Keep M in the range the live jobs cover (>= 300) without letting debug frames crawl.
        let kind = if h.state().model().len() > 700 && rng.below(4) == 0 { 91 } else { rng.below(100) };
        if trace {
            let app = h.state();
            eprintln!(
                "event {event}: kind {kind}, M {}, strokes {}, history {:?}, replay {:?}",
                app.model().len(),
                app.strokes().len(),
                app.session().history_depth(),
                app.status().replay
            );
        }
        match kind {
            // A stroke of a few pointer moves, one frame each (each move counts as an event).
            0..=24 => {
                counts[0] += 1;
                let (a, b) = (canvas_point(&mut rng, &h), canvas_point(&mut rng, &h));
                let bend = vec2(rng.unit() as f32 - 0.5, rng.unit() as f32 - 0.5) * 200.0;
                let moves = 3 + rng.below(12);
                h.hover_at(a);
                h.step();
                h.drag_at(a);
                h.step();
                for k in 1..=moves {
                    let t = k as f32 / moves as f32;
                    h.hover_at(a.lerp(b, t) + bend * (4.0 * t * (1.0 - t)));
                    h.step();
                    if trace {
                        let base = h.state_mut().controls_mut().base;
                        let app = h.state();
                        eprintln!(
                            "  move {k}: base {base:?}, strokes {}, history {:?}, active {}, current {}",
                            app.strokes().len(),
                            app.session().history_depth(),
                            app.session().stroke_active(),
                            app.current_stroke().is_some()
                        );
                    }
                    event += 1;
                }
                h.drop_at(b);
            }
            // Clicks: pick a point, or launch with Shift.
            25..=34 => {
                counts[1] += 1;
                let p = canvas_point(&mut rng, &h);
                let modifiers = if rng.below(3) == 0 { Modifiers::SHIFT } else { Modifiers::NONE };
                h.hover_at(p);
                h.step();
                for pressed in [true, false] {
                    h.event(Event::PointerButton {
                        pos: p,
                        button: PointerButton::Primary,
                        pressed,
                        modifiers,
                    });
                }
            }
            // Keys: undo, redo, delete, help.
            35..=49 => {
                counts[2] += 1;
                let (k, m) = *pick(
                    &mut rng,
                    &[
                        (Key::Z, Modifiers::COMMAND),
                        (Key::Z, Modifiers::COMMAND | Modifiers::SHIFT),
                        (Key::Delete, Modifiers::NONE),
                        (Key::Backspace, Modifiers::NONE),
                        (Key::Questionmark, Modifiers::NONE),
                        (Key::Escape, Modifiers::NONE),
                        (Key::F1, Modifiers::NONE),
                    ],
                );
                key(&h, k, m);
            }
            // GP and selection sliders, valid or not.
            50..=57 => {
                counts[3] += 1;
                let app = h.state_mut();
                let m = &mut app.controls_mut().model;
                match rng.below(6) {
                    0 | 1 => m.length_scale = slider_value(&mut rng, (0.03, 1.0)),
                    2 => m.noise_std = slider_value(&mut rng, (0.01, 0.3)),
                    3 => m.j1 = slider_value(&mut rng, (0.05, 1.0)),
                    4 => m.blend_inner = slider_value(&mut rng, (0.0, 0.5)),
                    _ => m.blend_outer = slider_value(&mut rng, (0.0, 0.8)),
                }
                app.apply_model_sliders();
            }
            // Original-dynamics sliders (a swirl of +-90 degrees is invalid).
            58..=63 => {
                counts[4] += 1;
                let app = h.state_mut();
                let b = &mut app.controls_mut().base;
                if rng.below(2) == 0 {
                    b.rate = slider_value(&mut rng, (0.2, 3.0));
                } else {
                    b.swirl_deg = slider_value(&mut rng, (-95.0, 95.0));
                }
                app.apply_base_sliders();
            }
            64..=66 => {
                counts[5] += 1;
                h.state_mut().rejudge();
            }
            67..=76 => {
                counts[6] += 1;
                if rng.below(2) == 0 { h.state_mut().undo() } else { h.state_mut().redo() }
            }
            77..=81 => {
                counts[7] += 1;
                let (name, bytes) = file(&mut rng, &saved);
                h.state_mut().open_bytes(name, &bytes);
            }
            82..=83 => {
                counts[8] += 1;
                h.state_mut().load_example(rng.below(4) as usize);
            }
            84..=90 => {
                counts[9] += 1;
                let p = canvas_point(&mut rng, &h);
                h.hover_at(p);
                let delta = vec2(0.0, (rng.unit() as f32 - 0.5) * 6.0);
                h.event(Event::MouseWheel {
                    unit: MouseWheelUnit::Line,
                    delta,
                    phase: TouchPhase::Move,
                    source: MouseWheelSource::Unknown,
                    modifiers: Modifiers::NONE,
                });
            }
            91..=92 => {
                counts[10] += 1;
                key(&h, Key::Z, Modifiers::COMMAND); // (and a clear below, via the button)
                if let Some(clear) = h.query_by_label("Clear all") {
                    clear.click();
                }
            }
            _ => counts[11] += 1, // idle frame
        }
        h.step();
        event += 1;
        check(&h, event, seed);
        max_m = max_m.max(h.state().model().len());
        if event % 16 == 0 || trace {
            check_strokes(&h, event, seed);
        }
        if event % 500 == 0 {
            saved = h.state().session().to_json();
        }
    }
    h.run_steps(400); // let replays and refactors land
    check(&h, event, seed);
    check_strokes(&h, event, seed);
    let first = h.state().session().to_json();
    let loaded = Session::from_json(&first).unwrap();
    assert_eq!(loaded.to_json(), first, "save -> load -> save is byte-identical");
    eprintln!(
        "soak: {event} events (seed {seed}): strokes {}, clicks {}, keys {}, model sliders {}, base sliders {}, \
         rejudge {}, undo/redo {}, files {}, examples {}, wheel {}, clear {}, idle {}; M = {} (at most {max_m})",
        counts[0],
        counts[1],
        counts[2],
        counts[3],
        counts[4],
        counts[5],
        counts[6],
        counts[7],
        counts[8],
        counts[9],
        counts[10],
        counts[11],
        h.state().model().len()
    );
}
