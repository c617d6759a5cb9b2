//! Model-level tests of the funnel ([`super::FunnelParams`]).

use super::*;
use crate::dynamics::LinearDynamics;

fn linear() -> BaseDynamics {
    BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap())
}

fn with_funnel(funnel: Option<FunnelParams>) -> ModelSettings {
    ModelSettings { funnel, ..ModelSettings::default() }
}

/// A straight demonstration at height `y` moving right at speed 0.8 (against the base's pull
/// towards the origin), sampled every 0.01.
fn line(y: f64) -> Vec<([f64; 2], [f64; 2])> {
    (0..100).map(|i| ([-0.6 + 0.01 * i as f64, y], [0.8, 0.0])).collect()
}

fn trained(settings: ModelSettings, strokes: &[Vec<([f64; 2], [f64; 2])>]) -> (GpMds, Vec<Decision>) {
    let mut model = GpMds::new(linear(), settings).unwrap();
    let mut decisions = Vec::new();
    for stroke in strokes {
        model.begin_stroke();
        for (x, v) in stroke {
            decisions.push(model.offer(x, v).unwrap());
        }
        model.end_stroke();
    }
    (model, decisions)
}

/// Lateral distance from the line `y = 0.5` after following the flow (explicit Euler, dt 1e-3) from
/// `(-0.55, 0.5 + offset)` until `x` passes 0.3.
fn lateral_error_downstream(model: &GpMds, offset: f64) -> Option<f64> {
    let mut x = [-0.55, 0.5 + offset];
    for _ in 0..20_000 {
        if x[0] >= 0.3 {
            break;
        }
        let v = model.velocity(&x);
        x = [x[0] + 1e-3 * v[0], x[1] + 1e-3 * v[1]];
    }
    (x[0] >= 0.3).then(|| (x[1] - 0.5).abs())
}

#[test]
fn a_funnel_pulls_neighbouring_paths_onto_the_demonstration() {
    let l = ModelSettings::default().gp.length_scale;
    let (plain, _) = trained(with_funnel(None), &[line(0.5)]);
    let (funnel, _) = trained(with_funnel(Some(FunnelParams::default())), &[line(0.5)]);
    for offset in [0.3 * l, -0.3 * l, 0.6 * l, -0.6 * l, 1.0 * l] {
        let without = lateral_error_downstream(&plain, offset);
        let with = lateral_error_downstream(&funnel, offset);
        // Without the funnel, paths above drift (the base pulls them down) and paths below leave the
        // demonstration for the attractor; with it, every one ends within a tenth of its offset.
        let with = with.unwrap_or_else(|| panic!("offset {offset}: left the demonstration"));
        assert!(with < 0.1 * offset.abs(), "offset {offset}: with the funnel {with}");
        assert!(without.is_none_or(|w| w > 5.0 * with), "offset {offset}: {with} vs {without:?}");
    }
}

#[test]
fn the_funnel_rows_are_counted_in_the_decisions_and_sit_beside_the_samples() {
    let params = FunnelParams::default();
    let (model, decisions) = trained(with_funnel(Some(params)), &[line(0.5)]);
    let rows: usize = decisions.iter().map(|d| usize::from(d.accepted) + usize::from(d.funnel)).sum();
    assert_eq!(rows, model.len());
    let funnel_rows: usize = decisions.iter().map(|d| usize::from(d.funnel)).sum();
    assert!(funnel_rows > 0 && funnel_rows < 2 * decisions.len(), "{funnel_rows} of {}", decisions.len());
    let d = params.offset * model.settings().gp.length_scale;
    let beside = (0..model.len()).filter(|&i| (model.gp().input(i)[1] - 0.5).abs() > 0.5 * d).count();
    assert_eq!(beside, funnel_rows, "every funnel row is d beside the line, no real one is");
}

#[test]
fn a_second_stroke_puts_no_funnel_row_near_the_first_strokes_rows() {
    let params = FunnelParams::default();
    let l = ModelSettings::default().gp.length_scale;
    let d = params.offset * l;
    let mut model = GpMds::new(linear(), with_funnel(Some(params))).unwrap();
    for (x, v) in line(0.5) {
        model.offer(&x, &v).unwrap();
    }
    let mut first: Vec<Vec<f64>> = (0..model.len()).map(|i| model.gp().input(i).to_vec()).collect();
    model.begin_stroke();
    let mut funnel_rows = 0;
    for (x, v) in line(0.5 + 0.8 * d) {
        let decision = model.offer(&x, &v).unwrap();
        if let Some(removed) = decision.pruned {
            first.remove(removed); // a first-stroke row the second displaced (removals are of old rows)
        }
        // The funnel's rows are the last `decision.funnel` ones.
        for i in model.len() - usize::from(decision.funnel)..model.len() {
            let y = model.gp().input(i);
            let nearest = first.iter().map(|p| crate::kernel::sq_dist(y, p).sqrt());
            assert!(nearest.fold(f64::INFINITY, f64::min) > d, "funnel row {i} at {y:?}");
            funnel_rows += 1;
        }
    }
    assert!(funnel_rows > 0, "the second stroke's outer side gets a funnel");
}

#[test]
fn a_full_budget_gets_no_funnel_rows() {
    let budget = Budget { max_points: 12, rule: PruneRule::Oldest };
    let settings = ModelSettings { budget: Some(budget), ..with_funnel(Some(FunnelParams::default())) };
    let (model, decisions) = trained(settings, &[line(0.5), line(-0.4)]);
    assert!(model.len() <= 12);
    let late = decisions.iter().skip(40).map(|d| d.funnel).max();
    assert!(decisions.iter().any(|d| d.funnel > 0), "the funnel adds rows until the budget is full");
    assert_eq!(late, Some(0), "a full budget makes the funnel add nothing");
}

#[test]
fn three_d_funnel_rows_surround_the_demonstration() {
    let base = BaseDynamics::Linear(
        LinearDynamics::new(vec![-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0], vec![0.0; 3]).unwrap(),
    );
    let settings = with_funnel(Some(FunnelParams::default()));
    let mut model = GpMds::new(base, settings).unwrap();
    let mut funnel = 0;
    for i in 0..60 {
        let d = model.offer(&[-0.6 + 0.01 * i as f64, 0.5, 0.2], &[0.8, 0.0, 0.0]).unwrap();
        funnel += usize::from(d.funnel);
    }
    assert!(funnel >= 4, "{funnel}");
    // Above and below, left and right of the line: the flow turns back towards it.
    let d = 0.3 * model.settings().gp.length_scale;
    for (dy, dz) in [(d, 0.0), (-d, 0.0), (0.0, d), (0.0, -d)] {
        let v = model.velocity(&[-0.3, 0.5 + dy, 0.2 + dz]);
        assert!(v[0] > 0.0, "still along the demonstration: {v:?}");
        assert!(v[1] * dy + v[2] * dz < 0.0, "offset ({dy}, {dz}): {v:?} points away");
    }
}

#[test]
fn a_later_demonstration_displaces_the_funnel_rows_it_passes_through() {
    let params = FunnelParams::default();
    let d = params.offset * ModelSettings::default().gp.length_scale;
    let mut model = GpMds::new(linear(), with_funnel(Some(params))).unwrap();
    for (x, v) in line(0.5) {
        model.offer(&x, &v).unwrap();
    }
    // A second demonstration along the first one's upper funnel rows, in the same direction, sampled
    // half-way between the first one's samples (so that rows on the first one's grid are its funnel's).
    let on_first_grid = |x: f64| ((x + 0.6) / 0.01 - ((x + 0.6) / 0.01).round()).abs() < 1e-6;
    let funnel_rows_on = |m: &GpMds| {
        (0..m.len())
            .map(|i| m.gp().input(i))
            .filter(|y| (y[1] - (0.5 + d)).abs() < 1e-9 && on_first_grid(y[0]))
            .count()
    };
    let before = funnel_rows_on(&model);
    assert!(before > 0);
    model.begin_stroke();
    let mut pruned = 0;
    for (x, v) in line(0.5 + d) {
        pruned += usize::from(model.offer(&[x[0] + 0.005, x[1]], &v).unwrap().pruned.is_some());
    }
    assert!(pruned > 0, "the second demonstration displaced nothing");
    assert!(funnel_rows_on(&model) < before, "{} of {before} funnel rows left", funnel_rows_on(&model));
    // Where it passed, the flow now follows the second demonstration, not the first one's funnel.
    let v = model.velocity(&[-0.2, 0.5 + d]);
    assert!(v[1].abs() < 0.25 * v[0], "{v:?}");
}

/// For each funnel row, the rotation between its target and its sample's: the funnel rows of a
/// sample follow its own row (one stroke, nothing removed).
fn funnel_deviations(model: &GpMds) -> Vec<f64> {
    let mut sample = None;
    let mut out = Vec::new();
    for i in 0..model.len() {
        if !model.is_funnel_row(i) {
            sample = Some(i);
        } else if let Some(s) = sample {
            out.push(
                model.modulation().rotation_distance(model.gp().target(i), model.gp().target(s)).unwrap(),
            );
        }
    }
    out
}

#[test]
fn no_funnel_row_turns_much_further_than_its_sample_where_the_base_turns_away() {
    // A wide funnel (0.2) beside a stroke passing 0.2 above the attractor: right of x = 0 the stroke
    // moves away from it, the base's direction turns away across the offset, and without the bound
    // funnel rows ask for up to about 100 degrees more than their samples (60 with the bound).
    let wide = FunnelParams { offset: 2.0, ..FunnelParams::default() };
    let unbounded = FunnelParams { max_deviation: std::f64::consts::PI, ..wide };
    let (free, _) = trained(with_funnel(Some(unbounded)), &[line(0.2)]);
    let (bounded, _) = trained(with_funnel(Some(wide)), &[line(0.2)]);
    let free_dev = funnel_deviations(&free);
    let bounded_dev = funnel_deviations(&bounded);
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    assert!(max(&free_dev) > wide.max_deviation + 0.1, "unbounded: {:.1} deg", max(&free_dev).to_degrees());
    assert!(!bounded_dev.is_empty(), "the bound keeps the funnel where the base does not turn away");
    assert!(
        max(&bounded_dev) <= wide.max_deviation + 1e-9,
        "bounded: {:.1} deg",
        max(&bounded_dev).to_degrees()
    );
}
