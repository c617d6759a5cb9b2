//! The evaluation pipeline: synthetic shapes (no data files) and, when present, one LASA shape.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::print_stderr)]

use gpmds::dynamics::{BaseDynamics, LinearDynamics};
use gpmds::evaluation::{
    BaseChoice, CellVerdict, DisplacedParams, EvalParams, evaluate, fit_base, held_out, score, train_gpmds,
};
use gpmds::integrate::Outcome;
use gpmds::lasa::parse_lasa;
use gpmds::recorded::Demonstration2;
use gpmds::scaling::Scaled;
use gpmds::seds::{ComponentCount, SedsParams};

const LASA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/lasa");

/// Three demonstrations sweeping a three-quarter turn into the origin (unit-sized, 3 s, 300 samples),
/// which the straight-in linear base cannot follow.
fn curled_demos() -> Vec<Demonstration2> {
    [(0.0, 1.0), (0.15, 0.92), (-0.15, 1.08)]
        .iter()
        .map(|&(phase, radius)| {
            let n = 300;
            let t: Vec<f64> = (0..n).map(|i| 3.0 * i as f64 / (n - 1) as f64).collect();
            let pos = t
                .iter()
                .map(|&t| {
                    let s = t / 3.0;
                    let r = radius * (1.0 - s) * (1.0 - s * 0.2);
                    let a = phase + 1.5 * std::f64::consts::PI * s;
                    [r * a.cos(), r * a.sin()]
                })
                .collect();
            Demonstration2::from_positions(t, pos).unwrap()
        })
        .collect()
}

fn unit_params() -> EvalParams {
    EvalParams {
        scale: 1.0,
        reach_radius: 0.02,
        horizon_factor: 2.0,
        displaced: None,
        ..EvalParams::default()
    }
}

#[test]
fn training_improves_every_metric_over_the_base_on_a_synthetic_shape() {
    let demos = curled_demos();
    let params = unit_params().check().unwrap();
    let eval = evaluate(&demos, [0.0, 0.0], &params).unwrap();
    let (b, g) = (eval.base_scores, eval.gpmds_scores);
    eprintln!(
        "synthetic: base {b:?}\n           GP-MDS {g:?}; M {} of {}",
        eval.trained.selected, eval.trained.collected
    );
    assert_eq!(eval.trained.collected, 3 * 60, "every 5th of 300 samples, 3 strokes");
    assert!(eval.trained.selected > 3 && eval.trained.selected < eval.trained.collected);
    assert_eq!(eval.trained.training_points().len(), eval.trained.selected);
    assert!(g.vrmse < 0.5 * b.vrmse, "Vrmse {} vs base {}", g.vrmse, b.vrmse);
    assert!(g.edot < 0.5 * b.edot, "e_dot {} vs base {}", g.edot, b.edot);
    assert!(g.dtwd < 0.5 * b.dtwd, "DTWD {} vs base {}", g.dtwd, b.dtwd);
    assert!(g.sea < 0.5 * b.sea, "SEA {} vs base {}", g.sea, b.sea);
    assert_eq!((b.rollouts(), g.rollouts()), (3, 3));
    assert!(b.all_reached() && g.all_reached(), "base {} GP-MDS {} reached", b.reached(), g.reached());
    assert!(eval.base_convergence.is_none() && eval.gpmds_convergence.is_none(), "displaced: None");
    for (rep, demo) in eval.gpmds_reproductions.iter().zip(&demos) {
        assert_eq!(rep.points[0], demo.pos[0]);
        assert_eq!(rep.outcome, Outcome::Reached);
    }
}

#[test]
fn a_system_scores_zero_on_its_own_trajectories() {
    // x(t) = x0 exp(-1.5 t): the linear base reproduces these demonstrations exactly.
    let demos: Vec<Demonstration2> = [[1.0, 0.5], [-0.8, 0.3]]
        .iter()
        .map(|x0| {
            let t: Vec<f64> = (0..401).map(|i| 0.01 * i as f64).collect();
            let pos = t.iter().map(|t| [x0[0] * (-1.5 * t).exp(), x0[1] * (-1.5 * t).exp()]).collect();
            Demonstration2::from_positions(t, pos).unwrap()
        })
        .collect();
    let params = EvalParams { scale: 1.0, reach_radius: 0.01, horizon_factor: 1.0, ..EvalParams::default() }
        .check()
        .unwrap();
    let base = fit_base(&demos, [0.0, 0.0], &params).unwrap();
    let (s, reps) = score(&base, &demos, &params).unwrap();
    assert!(s.vrmse < 1e-3 && s.edot < 1e-6, "{s:?}");
    assert!(s.dtwd < 5e-3 && s.sea < 1e-3, "{s:?}");
    assert_eq!(s.reached(), 2);
    // x(t) = x0 exp(-1.5 t) enters the 0.01 ball at t = ln(|x0| / 0.01) / 1.5, of a 4 s demonstration.
    for (rep, x0) in reps.iter().zip([[1.0f64, 0.5], [-0.8, 0.3]]) {
        let expected = (x0[0].hypot(x0[1]) / 0.01).ln() / 1.5 / 4.0;
        let rho = rep.reach_ratio().unwrap();
        assert!((rho - expected).abs() < 0.011 / 4.0, "t/T {rho} vs {expected}");
    }
    assert_eq!(s.reach.within_duration, 2);
    assert!(reps.iter().all(|r| r.points.len() < 401), "stops in the reach ball before the horizon");

    // A wrong rate is penalised by every metric, and scaling changes the units consistently.
    let slow = Scaled::new(
        BaseDynamics::Linear(LinearDynamics::planar(0.5, 0.0, [0.0, 0.0]).unwrap()),
        1.0,
        vec![0.0, 0.0],
    )
    .unwrap();
    let (w, _) = score(&slow, &demos, &params).unwrap();
    assert!(w.vrmse > 0.1 && w.dtwd > 0.01, "{w:?}");
    // Same straight paths, different timing: SEA (an area between the paths) cannot see it.
    assert!(w.sea < 1e-9, "{w:?}");
    assert!(w.edot < 1e-6, "same directions: {w:?}");
    assert_eq!(w.reached(), 0, "rate 0.5 cannot reach 1% in 4 s");
    let mm: Vec<Demonstration2> = demos
        .iter()
        .map(|d| Demonstration2 {
            t: d.t.clone(),
            pos: d.pos.iter().map(|p| [50.0 * p[0], 50.0 * p[1]]).collect(),
            vel: d.vel.iter().map(|v| [50.0 * v[0], 50.0 * v[1]]).collect(),
            acc: None,
        })
        .collect();
    let mm_params = EvalParams {
        scale: 50.0,
        reach_radius: 0.5,
        horizon_factor: 1.0,
        base: BaseChoice::Linear { rate: 0.5 },
        ..EvalParams::default()
    }
    .check()
    .unwrap();
    let (v, _) = score(&fit_base(&mm, [0.0, 0.0], &mm_params).unwrap(), &mm, &mm_params).unwrap();
    assert!((v.vrmse - 50.0 * w.vrmse).abs() < 1e-9 * v.vrmse, "{} vs {}", v.vrmse, w.vrmse);
    assert!((v.dtwd - 50.0 * w.dtwd).abs() < 1e-6 * v.dtwd);
    assert!((v.sea - 2500.0 * w.sea).abs() < 1e-6);
}

#[test]
fn the_seds_base_is_fitted_to_the_same_samples_and_reshaped() {
    let demos = curled_demos();
    let seds =
        SedsParams { components: ComponentCount::Fixed(2), max_iterations: 60, ..SedsParams::default() };
    // The seed's selection alone (the funnel adds rows on purpose: checked at the end).
    let mut plain = unit_params();
    plain.model.funnel = None;
    let params = EvalParams { base: BaseChoice::Seds(seds.clone()), ..plain }.check().unwrap();
    let eval = evaluate(&demos, [0.0, 0.0], &params).unwrap();
    let BaseDynamics::Seds(model) = eval.base.inner() else { panic!("expected a SEDS base") };
    assert_eq!(model.components(), 2);
    let linear = evaluate(&demos, [0.0, 0.0], &unit_params().check().unwrap()).unwrap();
    let (s, g) = (eval.base_scores, eval.gpmds_scores);
    eprintln!("synthetic SEDS: base {s:?}\n                GP-MDS {g:?}; M {}", eval.trained.selected);
    assert!(s.vrmse < linear.base_scores.vrmse, "SEDS fits the curl better than the straight-in base");
    // SEDS already fits this curl, so the selection keeps few points and GP-MDS does no harm.
    assert!(eval.trained.selected < eval.trained.collected / 10, "M = {}", eval.trained.selected);
    assert!(eval.trained.selected < linear.trained.selected);
    assert!(g.vrmse <= 1.05 * s.vrmse, "GP-MDS {} vs SEDS {}", g.vrmse, s.vrmse);
    assert!(g.all_reached(), "{g:?}");
    // The funnel alone (no repair pass) pulls the reproductions onto the demonstrations.
    let funnel = |repair| {
        let params = EvalParams { base: BaseChoice::Seds(seds.clone()), repair, ..unit_params() };
        evaluate(&demos, [0.0, 0.0], &params.check().unwrap()).unwrap()
    };
    let (one_pass, repaired) = (funnel(false), funnel(true));
    let f = one_pass.gpmds_scores;
    assert!(f.all_reached(), "{f:?}");
    assert!(f.dtwd <= 1.05 * s.dtwd, "{f:?} vs SEDS {s:?}");
    // Its rows turn the flow beside each curl by the funnel's angle, over the neighbouring curls'
    // samples, which SEDS already followed; the repair pass turns it back there (a few more rows) and
    // gives up part of the pull: e_dot and Vrmse fall towards SEDS's, DTWD rises to about SEDS's.
    let r = repaired.gpmds_scores;
    eprintln!(
        "funnel: one pass {f:?}, M {}\n        repaired {r:?}, M {}",
        one_pass.trained.selected, repaired.trained.selected
    );
    assert!(r.all_reached(), "{r:?}");
    assert!(repaired.trained.selected > one_pass.trained.selected);
    assert!(r.edot < 0.5 * f.edot && r.vrmse < 0.5 * f.vrmse, "repaired {r:?} vs one pass {f:?}");
    assert!(r.edot < 1.2 * s.edot, "repaired e_dot {} vs SEDS {}", r.edot, s.edot);
}

#[test]
fn training_errors_are_reported_not_panics() {
    let demos = curled_demos();
    let params = unit_params().check().unwrap();
    let base = fit_base(&demos, [0.0, 0.0], &params).unwrap();
    let single = Demonstration2 { t: vec![0.0], pos: vec![[1.0, 0.0]], vel: vec![[0.0, 0.0]], acc: None };
    let trained = train_gpmds(&base, &demos, &params).unwrap();
    assert!(score(&trained.model, &[single], &params).is_err());
    assert!(score(&trained.model, &[], &params).is_err());
}

#[test]
fn gpmds_beats_the_linear_base_on_a_lasa_shape() {
    let dir = std::path::Path::new(LASA);
    if !dir.is_dir() {
        eprintln!("skipping: ../shared/lasa not found");
        return;
    }
    let shape = parse_lasa("Sshape", &std::fs::read(dir.join("Sshape.mat")).unwrap()).unwrap();
    let params = EvalParams { displaced: None, ..EvalParams::default() }.check().unwrap();
    let eval = evaluate(&shape.demos, [0.0, 0.0], &params).unwrap();
    let (b, g) = (eval.base_scores, eval.gpmds_scores);
    eprintln!(
        "Sshape: base {b:?}\n        GP-MDS {g:?}; M {} of {}",
        eval.trained.selected, eval.trained.collected
    );
    assert_eq!(eval.trained.collected, 7 * 200);
    assert!(eval.trained.selected < eval.trained.collected / 2);
    assert!(g.vrmse < 0.5 * b.vrmse && g.dtwd < b.dtwd && g.sea < b.sea);
}

#[test]
fn displaced_starts_are_counted_for_both_systems() {
    let demos = curled_demos();
    let displaced = DisplacedParams {
        ring_starts: 4,
        ring_radius: 0.1,
        grid_nodes: 5,
        cycle_radius: 0.01,
        ..DisplacedParams::default()
    };
    let params = EvalParams { displaced: Some(displaced), ..unit_params() }.check().unwrap();
    let eval = evaluate(&demos, [0.0, 0.0], &params).unwrap();
    let (b, g) = (eval.base_convergence.unwrap(), eval.gpmds_convergence.unwrap());
    eprintln!("synthetic displaced: base {:?}\n                     GP-MDS {:?}", b.all(), g.all());
    assert_eq!((b.ring.total(), g.ring.total()), (12, 12));
    // The 5 x 5 grid over the enlarged box has no node within 0.02 of the origin but the centre one
    // may: both systems get the same starts.
    assert_eq!(b.grid.total(), g.grid.total());
    assert!(b.grid.total() >= 24);
    assert!(b.all().reached == b.all().total() && b.failures.is_empty(), "the linear base converges: {b:?}");
    assert_eq!(g.failures.len(), g.all().failing());
    assert!(g.failures.iter().all(|f| f.fate != CellVerdict::Reached));
}

fn lasa_shape(name: &str) -> Option<gpmds::lasa::LasaShape> {
    let dir = std::path::Path::new(LASA);
    if !dir.is_dir() {
        eprintln!("skipping: ../shared/lasa not found");
        return None;
    }
    Some(parse_lasa(name, &std::fs::read(dir.join(format!("{name}.mat"))).unwrap()).unwrap())
}

#[test]
fn the_linear_base_converges_from_displaced_starts_on_a_lasa_shape() {
    let Some(shape) = lasa_shape("Snake") else { return };
    let displaced = DisplacedParams { grid_nodes: 4, ..DisplacedParams::default() };
    let params = EvalParams { displaced: Some(displaced), ..EvalParams::default() }.check().unwrap();
    let eval = evaluate(&shape.demos, [0.0, 0.0], &params).unwrap();
    let (b, g) = (eval.base_convergence.unwrap(), eval.gpmds_convergence.unwrap());
    eprintln!("Snake displaced: base {:?}\n                 GP-MDS {:?}", b.all(), g.all());
    assert_eq!(b.ring.total(), 7 * 8);
    assert_eq!(b.grid.total(), 16);
    assert_eq!(b.all().reached, b.all().total(), "the linear base reaches from everywhere");
    assert!(eval.base_scores.reach.all_fair());
    // Straight in at rate 1.5 from 30-50 mm: ln(40) / 1.5 = 2.5 s, a fraction of a demonstration.
    let rho = eval.base_scores.reach.ratio_mean().unwrap();
    assert!(rho > 0.05 && rho < 1.0, "linear base t/T {rho}");
    assert_eq!(eval.base_scores.reach.within_duration, 7);
}

#[test]
fn the_held_out_protocol_runs_on_a_lasa_shape() {
    let Some(shape) = lasa_shape("Angle") else { return };
    let params = EvalParams { displaced: None, ..EvalParams::default() }.check().unwrap();
    let seds = SedsParams { max_iterations: 80, ..SedsParams::default() };
    let s = held_out(&shape.demos, [0.0, 0.0], &params, &seds, Some(&[2])).unwrap();
    eprintln!("Angle held out #3: {:?}", s.runs[0]);
    assert_eq!(s.runs.len(), 1);
    assert_eq!(s.runs[0].collected, 200, "GP-MDS sees the held-out demonstration only");
    assert_eq!((s.reach_seds.rollouts, s.reach_gpmds.rollouts), (7, 7));
    assert!(s.held_out_seds > 0.0 && s.held_out_gpmds > 0.0 && s.others_seds > 0.0);
}

/// The held-out protocol's narrow kernel (issue 11, EVALUATION.md "Held-out: a length scale on the
/// demonstrations' spacing"): on Multi_Models_1 with demonstration 1 held out, the correction at
/// 10 mm turns the neighbours' flow (others 16.5 mm against SEDS's 0.64, 5 of 7 reaching fairly);
/// at the default 3.75 mm they stay within the "kept" tolerance and all reach.
#[test]
fn a_held_out_correction_at_the_demonstrations_spacing_keeps_the_others() {
    let Some(shape) = lasa_shape("Multi_Models_1") else { return };
    let seds = SedsParams::default();
    let run = |l: f64| {
        let params = EvalParams { displaced: None, held_out_length_scale: l, ..EvalParams::default() };
        held_out(&shape.demos, [0.0, 0.0], &params.check().unwrap(), &seds, Some(&[0])).unwrap()
    };
    let (narrow, wide) = (run(gpmds::evaluation::HELD_OUT_LENGTH_SCALE), run(0.2));
    eprintln!("Multi_Models_1 held out #1: 3.75 mm {:?}\n10 mm {:?}", narrow.runs[0], wide.runs[0]);
    assert!(narrow.held_out_improved() && wide.held_out_improved());
    assert!(narrow.others_kept(), "others {} vs SEDS {}", narrow.others_gpmds, narrow.others_seds);
    assert!(!wide.others_kept(), "others {} vs SEDS {}", wide.others_gpmds, wide.others_seds);
    assert_eq!(narrow.reach_gpmds.fair, narrow.reach_seds.fair, "every reproduction SEDS gets, GP-MDS gets");
    assert!(wide.reach_gpmds.fair < wide.reach_seds.fair);
}
