use super::*;
use crate::dynamics::{Dynamics, LinearDynamics, Preset, PresetDynamics};
use crate::model::{Budget, PruneRule};

fn session() -> Session {
    let base = BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.3, [0.0, 0.0]).unwrap());
    Session::new(base, ModelSettings::default(), DemoParams::default()).unwrap()
}

/// Draws an arc from `start` at angle `heading` sampled at 60 Hz.
fn draw(s: &mut Session, start: [f64; 2], heading: f64, t0: f64) {
    s.begin_stroke().unwrap();
    for k in 0..50 {
        let t = t0 + k as f64 / 60.0;
        let h = heading + 0.01 * k as f64;
        s.push_sample(t, &[start[0] + 0.6 * (t - t0) * h.cos(), start[1] + 0.6 * (t - t0) * h.sin()])
            .unwrap();
    }
    s.end_stroke();
}

fn probe(s: &Session) -> Vec<Vec<f64>> {
    [[0.2, 0.5], [-0.4, 0.1], [0.6, -0.6], [0.0, 0.3]].iter().map(|x| s.model().velocity(x)).collect()
}

#[test]
fn strokes_stream_into_the_model_and_undo_redo_are_exact() {
    let mut s = session();
    let empty = probe(&s);
    draw(&mut s, [-0.6, 0.4], 0.0, 0.0);
    let one = probe(&s);
    let c = s.counts();
    assert!(
        c.collected > 20 && c.selected > 0 && c.rejected > 0 && c.selected + c.rejected == c.collected,
        "{c:?}"
    );
    assert_ne!(one, empty);
    draw(&mut s, [0.5, -0.5], 2.0, 2.0);
    let two = probe(&s);
    assert_ne!(two, one);
    assert!(s.undo().unwrap());
    assert_eq!(probe(&s), one);
    assert!(s.undo().unwrap());
    assert_eq!(probe(&s), empty);
    assert_eq!(s.counts(), Counts::default());
    assert!(!s.undo().unwrap());
    assert!(s.redo().unwrap() && s.redo().unwrap());
    assert_eq!(probe(&s), two);
    assert!(!s.redo().unwrap());
}

#[test]
fn undo_after_pruning_and_deletion_replays_exactly() {
    let base = BaseDynamics::Preset(PresetDynamics::new(Preset::Spiral, [0.0, 0.0]).unwrap());
    let settings = ModelSettings {
        budget: Some(Budget { max_points: 8, rule: PruneRule::OldestNearby }),
        ..ModelSettings::default()
    };
    let mut s = Session::new(base, settings, DemoParams::default()).unwrap();
    draw(&mut s, [-0.6, 0.4], 0.0, 0.0);
    let before = probe(&s);
    let len_before = s.model().len();
    draw(&mut s, [-0.6, 0.45], 0.1, 2.0);
    assert!(s.model().len() <= 8);
    s.undo().unwrap();
    assert_eq!(probe(&s), before);
    assert_eq!(s.model().len(), len_before);
    s.delete_point(0).unwrap();
    assert_eq!(s.model().len(), len_before - 1);
    assert!(s.points().iter().all(|p| p.gp_index.is_none_or(|i| i < s.model().len())));
    s.undo().unwrap();
    assert_eq!(probe(&s), before);
    s.clear().unwrap();
    assert_eq!(s.model().len(), 0);
    s.undo().unwrap();
    assert_eq!(probe(&s), before);
    assert!(s.delete_point(99).is_err());
}

#[test]
fn bad_samples_change_nothing() {
    let mut s = session();
    draw(&mut s, [-0.6, 0.4], 0.0, 0.0);
    s.begin_stroke().unwrap();
    s.push_sample(10.0, &[0.1, 0.1]).unwrap();
    let before = (s.counts(), probe(&s));
    assert!(s.push_sample(f64::NAN, &[0.1, 0.2]).is_err());
    assert!(s.push_sample(10.5, &[f64::INFINITY, 0.2]).is_err());
    assert!(s.push_sample(9.0, &[0.1, 0.2]).is_err());
    assert!(s.push_sample(11.0, &[0.1]).is_err());
    assert_eq!((s.counts(), probe(&s)), before);
    // A stroke of one repeated point produces no pairs and no history entry.
    s.end_stroke();
    let depth = s.history_depth();
    s.begin_stroke().unwrap();
    for k in 0..10 {
        s.push_sample(20.0 + k as f64 * 0.01, &[0.3, 0.3]).unwrap();
    }
    s.end_stroke();
    assert_eq!(s.history_depth(), depth);
}

#[test]
fn save_load_round_trip_and_corrupt_files() {
    let mut s = session();
    draw(&mut s, [-0.6, 0.4], 0.0, 0.0);
    draw(&mut s, [0.5, -0.5], 2.0, 2.0);
    s.delete_point(1).unwrap();
    let text = s.to_json();
    let back = Session::from_json(&text).unwrap();
    assert_eq!(probe(&back), probe(&s));
    assert_eq!(back.counts(), s.counts());
    assert_eq!(back.to_json(), text);
    for bad in [
        text.replace(SESSION_FORMAT, "nope"),
        text.replace("\"version\":1", "\"version\":2"),
        text[..text.len() - 10].to_owned(),
        text.replace("\"delete_point\":1", "\"delete_point\":100000"),
        String::new(),
    ] {
        assert!(Session::from_json(&bad).is_err());
    }
}

#[test]
fn changing_the_base_rederives_targets() {
    let mut s = session();
    draw(&mut s, [-0.6, 0.4], 0.0, 0.0);
    let base = BaseDynamics::Preset(PresetDynamics::new(Preset::Bend, [0.0, 0.0]).unwrap());
    s.set_base(base.clone()).unwrap();
    assert_eq!(s.model().base(), &base);
    // The reshaped flow still follows the stroke direction (+x) on the stroke.
    let v = s.model().velocity(&[-0.3, 0.4]);
    assert!(v[0] > 0.0 && v[0].abs() > 3.0 * v[1].abs(), "{v:?}");
    assert!(s.undo().unwrap());
    assert_eq!(s.model().len(), 0);
}

/// Everything a replay must reproduce: the saved form, the points' decisions and GP rows, the GP's
/// weights bit for bit, and the flow.
fn fingerprint(s: &Session) -> (String, Vec<PointRecord>, Vec<f64>, Vec<Vec<f64>>) {
    (s.to_json(), s.points().to_vec(), s.model().gp().weights().to_vec(), probe(s))
}

/// A session with three strokes, a deletion, one more stroke and an undone stroke (so redo is kept).
fn busy_session() -> Session {
    let mut s = session();
    draw(&mut s, [-0.6, 0.4], 0.0, 0.0);
    draw(&mut s, [0.5, -0.5], 2.0, 2.0);
    s.delete_point(1).unwrap();
    draw(&mut s, [0.3, 0.6], -1.0, 4.0);
    draw(&mut s, [-0.5, -0.6], 0.8, 6.0);
    s.undo().unwrap();
    s
}

/// Steps `replay` in chunks of `units`, checking progress, and returns how many steps it took.
fn step_through(replay: &mut Replay, units: usize) -> usize {
    let mut steps = 0;
    let mut last = replay.progress().0;
    while !replay.step(units).unwrap() {
        let (done, total) = replay.progress();
        assert!(done > last && done <= total, "{done} of {total} after {last}");
        last = done;
        steps += 1;
    }
    assert_eq!(replay.progress().0, replay.progress().1);
    steps
}

#[test]
fn a_stepped_base_change_equals_the_blocking_one_bit_for_bit() {
    let new_base = BaseDynamics::Preset(PresetDynamics::new(Preset::Spiral, [0.0, 0.0]).unwrap());
    let mut blocking = busy_session();
    blocking.set_base(new_base.clone()).unwrap();
    for units in [1, 7, 1000] {
        let mut stepped = busy_session();
        let before = fingerprint(&stepped);
        let mut replay = stepped.begin_set_base(new_base.clone()).unwrap();
        let steps = step_through(&mut replay, units);
        assert!(units > 100 || steps > 5, "{units} units per step took {steps} steps");
        assert_eq!(fingerprint(&stepped), before, "nothing changes until the replay is installed");
        assert!(stepped.finish_replay(replay).unwrap());
        assert_eq!(fingerprint(&stepped), fingerprint(&blocking), "{units} units per step");
        assert!(stepped.redo().unwrap(), "the redo stack survives the replay");
    }
}

#[test]
fn stepped_rejudge_and_undo_equal_the_blocking_ones() {
    let selection = crate::selection::SelectionParams { j1_max: Some(0.1), ..Default::default() };
    let settings = ModelSettings { selection, ..ModelSettings::default() };
    let mut blocking = busy_session();
    blocking.set_settings(settings, true).unwrap();
    let mut stepped = busy_session();
    let mut replay = stepped.begin_rejudge(settings).unwrap();
    step_through(&mut replay, 3);
    assert!(stepped.finish_replay(replay).unwrap());
    assert_eq!(fingerprint(&stepped), fingerprint(&blocking));

    // The last operation of a busy session is a stroke after a deletion: its undo truncates.
    let mut s = busy_session();
    let depth = s.history_depth();
    assert!(matches!(s.begin_undo().unwrap(), UndoStart::Done));
    assert_eq!(s.history_depth(), (depth.0 - 1, depth.1 + 1));
    // Now the last operation is the deletion: its undo replays, stepped or blocking alike.
    let mut blocking = s.clone();
    assert!(blocking.undo().unwrap());
    let UndoStart::Replay(mut replay) = s.begin_undo().unwrap() else { panic!("a deletion replays") };
    step_through(&mut replay, 5);
    assert!(s.finish_replay(*replay).unwrap());
    assert_eq!(fingerprint(&s), fingerprint(&blocking));
    assert_eq!(s.history_depth(), blocking.history_depth());
    let mut empty = session();
    assert!(matches!(empty.begin_undo().unwrap(), UndoStart::Nothing));
}

#[test]
fn a_stepped_redo_equals_the_blocking_one_and_keeps_the_rest_of_the_redo_stack() {
    let mut s = busy_session();
    s.undo().unwrap(); // two undone operations: the last stroke and the one before it
    assert_eq!(s.history_depth().1, 2);
    let mut blocking = s.clone();
    assert!(blocking.redo().unwrap());
    let before = fingerprint(&s);
    let Some(mut replay) = s.begin_redo() else { panic!("there is something to redo") };
    let steps = step_through(&mut replay, 2);
    assert!(steps > 3, "a stroke's redo is spread over {steps} steps");
    assert_eq!(fingerprint(&s), before, "nothing changes until the redo is installed");
    assert!(s.finish_replay(replay).unwrap());
    assert_eq!(fingerprint(&s), fingerprint(&blocking));
    assert_eq!(s.history_depth(), blocking.history_depth());
    assert_eq!(s.strokes(), blocking.strokes(), "the redone stroke's pen samples are back");
    // The other undone operation is still redoable, and a stale redo is refused.
    let stale = s.begin_redo().unwrap();
    draw(&mut s, [0.1, -0.7], 0.3, 9.0);
    assert!(!s.finish_replay(stale).unwrap());
    assert!(s.begin_redo().is_none(), "a new stroke empties the redo stack");
}

#[test]
fn a_replay_of_a_session_that_changed_since_is_refused() {
    let mut s = busy_session();
    let replay = s.begin_rejudge(ModelSettings::default()).unwrap();
    draw(&mut s, [0.1, -0.7], 0.3, 9.0);
    let before = fingerprint(&s);
    assert!(!s.finish_replay(replay).unwrap());
    assert_eq!(fingerprint(&s), before);
    let bad = ModelSettings { rest_ratio: f64::NAN, ..ModelSettings::default() };
    assert!(s.begin_rejudge(bad).is_err());
    assert_eq!(fingerprint(&s), before);
}

#[test]
fn funnel_rows_leave_every_point_on_its_own_gp_row() {
    let base = BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.3, [0.0, 0.0]).unwrap());
    let settings =
        ModelSettings { funnel: Some(crate::model::FunnelParams::default()), ..ModelSettings::default() };
    let mut s = Session::new(base, settings, DemoParams::default()).unwrap();
    draw(&mut s, [-0.6, 0.4], 0.0, 0.0);
    draw(&mut s, [0.5, -0.5], 2.0, 2.0);
    let funnel: usize = s.points().iter().map(|p| usize::from(p.decision.funnel)).sum();
    let own = s.points().iter().filter(|p| p.gp_index.is_some()).count();
    assert!(funnel > 0 && own > 0, "funnel rows {funnel}, own rows {own}");
    assert_eq!(own + funnel, s.model().len());
    for p in s.points() {
        if let Some(i) = p.gp_index {
            assert_eq!(s.model().training_point(i).0, p.x.as_slice(), "point at {:?}", p.x);
        }
    }
    // Undo and redo keep the bookkeeping exact.
    let before = fingerprint(&s);
    s.undo().unwrap();
    s.redo().unwrap();
    assert_eq!(fingerprint(&s), before);
}

#[test]
fn strokes_keep_their_pen_samples_through_undo_redo_replay_and_clear() {
    let mut s = session();
    s.begin_stroke().unwrap();
    let fed = s.push_sample(0.0, &[-0.6, 0.4]).unwrap();
    assert_eq!(fed, Offered::default(), "one sample makes no pair yet");
    for k in 1..50 {
        s.push_sample(k as f64 / 60.0, &[-0.6 + 0.01 * k as f64, 0.4]).unwrap();
    }
    assert_eq!(s.active_stroke().map(|p| p.samples.len()), Some(50));
    let end = s.end_stroke();
    assert!(end.recorded);
    assert_eq!(s.strokes().len(), 1);
    let pen = s.strokes()[0].clone();
    assert_eq!(pen.samples[3], PenSample { t: 3.0 / 60.0, x: vec![-0.57, 0.4] });
    draw(&mut s, [0.5, -0.5], 2.0, 2.0);
    s.delete_point(0).unwrap();
    assert!(s.undo().unwrap(), "a deletion's undo replays");
    assert_eq!(s.strokes()[0], pen, "the replay keeps the pen samples");
    assert!(s.undo().unwrap() && s.redo().unwrap());
    assert_eq!(s.strokes().len(), 2);
    s.clear().unwrap();
    assert_eq!(s.since_clear(), SinceClear { strokes: 2, points: s.points().len() });
    draw(&mut s, [0.3, 0.6], -1.0, 4.0);
    assert_eq!(s.strokes().len(), 3);
    // A cancelled stroke is gone, and not redoable.
    let depth = s.history_depth();
    draw(&mut s, [-0.5, -0.6], 0.8, 6.0);
    s.begin_stroke().unwrap();
    for k in 0..30 {
        s.push_sample(8.0 + k as f64 / 60.0, &[0.1 * k as f64 / 30.0, -0.2]).unwrap();
    }
    assert!(matches!(s.cancel_stroke().unwrap(), UndoStart::Done));
    assert_eq!(s.history_depth(), (depth.0 + 1, 0));
    // A loaded file draws its strokes through the training positions.
    let back = Session::from_json(&s.to_json()).unwrap();
    assert_eq!(back.strokes().len(), 4);
    assert!(back.strokes()[0].samples.iter().all(|p| p.t == 0.0));
}

/// A demonstration starting with a slow hook: 10 pairs at speed 0.5, then 30 at speed 2, heading up
/// from (0.5, -0.6) across the base's flow (|f| ~ 0.8 there).
fn hooked_demonstration() -> Vec<TrainingPair> {
    (0..40)
        .map(|k| {
            let speed = if k < 10 { 0.5 } else { 2.0 };
            TrainingPair { x: vec![0.5, -0.6 + 0.02 * f64::from(k)], xdot: vec![0.0, speed] }
        })
        .collect()
}

/// [`fingerprint`] as text: the NaN J1/J2 of samples at rest compare equal.
fn printed(s: &Session) -> String {
    format!("{:?}", fingerprint(s))
}

fn at_rest(s: &Session) -> usize {
    s.points().iter().filter(|p| p.decision.reason == crate::selection::Reason::AtRest).count()
}

#[test]
fn a_demonstration_is_judged_against_its_reference_speed_and_keeps_it_through_the_history() {
    let pairs = hooked_demonstration();
    let v = crate::demonstration::median_speed(pairs.iter().map(|p| p.xdot.as_slice()));
    assert_eq!(v, 2.0);
    let mut stroke = session();
    stroke.add_pairs(pairs.clone()).unwrap();
    let mut demo = session();
    demo.begin_demonstration(v).unwrap();
    demo.push_pairs(pairs.clone()).unwrap();
    demo.end_stroke();
    // The hook is slower than 0.4 v, not than 0.2 |f|: at rest only in the demonstration.
    assert_eq!(at_rest(&stroke), 0);
    assert_eq!(at_rest(&demo), 10);
    assert_ne!(stroke.model().gp().weights(), demo.model().gp().weights());
    // As `gpmds-eval` trains: the model's own stroke reference.
    let mut model = GpMds::new(demo.model().base().clone(), *demo.model().settings()).unwrap();
    model.begin_stroke();
    model.set_stroke_speed(v);
    for p in &pairs {
        model.offer(&p.x, &p.xdot).unwrap();
    }
    model.end_stroke();
    assert_eq!(model.gp().weights(), demo.model().gp().weights());
    // Saved, loaded, undone, redone and re-judged, it stays a demonstration.
    let json = demo.to_json();
    assert!(json.contains("reference_speed"), "{json}");
    let loaded = Session::from_json(&json).unwrap();
    assert_eq!(loaded.to_json(), json);
    assert_eq!(printed(&loaded), printed(&demo));
    assert!(demo.undo().unwrap() && demo.redo().unwrap());
    assert_eq!(printed(&demo), printed(&loaded));
    demo.set_settings(*demo.model().settings(), true).unwrap();
    assert_eq!(printed(&demo), printed(&loaded));
    // The stepped redo (the app's) starts the demonstration's stroke with its reference too.
    assert!(demo.undo().unwrap());
    let mut replay = demo.begin_redo().unwrap();
    while !replay.step(3).unwrap() {}
    demo.finish_replay(replay).unwrap();
    assert_eq!(printed(&demo), printed(&loaded));
}

#[test]
fn a_bad_reference_speed_is_refused_and_changes_nothing() {
    let mut s = session();
    draw(&mut s, [-0.6, 0.4], 0.0, 0.0);
    let before = fingerprint(&s);
    for v in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(s.begin_demonstration(v).is_err(), "{v}");
        assert_eq!(s.active_stroke_number(), None);
        assert_eq!(fingerprint(&s), before);
    }
    let mut demo = session();
    demo.begin_demonstration(2.0).unwrap();
    demo.push_pairs(hooked_demonstration()).unwrap();
    demo.end_stroke();
    let json = demo.to_json().replace("\"reference_speed\":2.0", "\"reference_speed\":0.0");
    assert!(json.contains("\"reference_speed\":0.0"));
    let err = Session::from_json(&json).unwrap_err().to_string();
    assert!(err.contains("reference speed"), "{err}");
}
