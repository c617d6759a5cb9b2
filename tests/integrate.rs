//! Rollouts: convergence of the base systems, RK4 order, Dopri5 accuracy, failure outcomes.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod test_fields;

use glam::DVec2;
use gpmds::Error;
use gpmds::dynamics::{Dynamics, LinearDynamics, Preset, PresetDynamics};
use gpmds::integrate::{Method, Outcome, Rollout, RolloutParams, rollout, rollout_into};
use nalgebra::{DMatrix, DVector};

fn base_systems() -> Vec<Box<dyn Dynamics>> {
    let mut v: Vec<Box<dyn Dynamics>> = vec![
        Box::new(LinearDynamics::planar(1.0, 0.5, [0.3, -0.2]).unwrap()),
        Box::new(LinearDynamics::new(vec![-1.0, 2.0, -0.5, -1.5], vec![0.3, -0.2]).unwrap()),
    ];
    for p in Preset::ALL {
        v.push(Box::new(PresetDynamics::new(p, [0.3, -0.2]).unwrap()));
    }
    v
}

fn grid_starts() -> Vec<[f64; 2]> {
    let mut s = Vec::new();
    for i in 0..9 {
        for j in 0..9 {
            s.push([-2.0 + 0.5 * i as f64, -2.0 + 0.5 * j as f64]);
        }
    }
    s
}

#[test]
fn every_base_system_converges_from_a_grid_with_both_methods() {
    let methods = [Method::Rk4, Method::Dopri5 { rtol: 1e-6, atol: 1e-9 }];
    for method in methods {
        let params = RolloutParams { method, step: 0.02, ..RolloutParams::default() }.check().unwrap();
        for (n, sys) in base_systems().iter().enumerate() {
            for s in grid_starts() {
                let r = rollout(sys.as_ref(), &s, &params).unwrap();
                assert_eq!(r.outcome(), Outcome::Reached, "system {n} {method:?} from {s:?}");
                let end = r.last().unwrap();
                let a = sys.attractor();
                assert!((end[0] - a[0]).hypot(end[1] - a[1]) <= 2e-3, "{end:?}");
                assert!(r.times().windows(2).all(|w| w[1] > w[0]));
                assert_eq!(r.points().len(), 2 * r.len());
            }
        }
    }
}

#[test]
fn three_dimensional_linear_system_converges() {
    let a = vec![-1.0, 0.5, 0.0, -0.5, -1.0, 0.2, 0.0, 0.0, -0.3];
    let sys = LinearDynamics::new(a, vec![1.0, 2.0, 3.0]).unwrap();
    let params = RolloutParams::default().check().unwrap();
    let r = rollout(&sys, &[0.0, 0.0, 0.0], &params).unwrap();
    assert_eq!(r.outcome(), Outcome::Reached);
    assert_eq!(r.dim(), 3);
}

/// `x(T) = x* + exp(A T) (x0 - x*)`.
fn exact(a: &[f64], attractor: &[f64], x0: &[f64], t: f64) -> Vec<f64> {
    let m = DMatrix::from_row_slice(2, 2, a) * t;
    let e = DVector::from_iterator(2, x0.iter().zip(attractor).map(|(x, c)| x - c));
    let y = m.exp() * e;
    y.iter().zip(attractor).map(|(y, c)| y + c).collect()
}

fn rk4_error(sys: &LinearDynamics, h: f64) -> f64 {
    let params = RolloutParams {
        method: Method::Rk4,
        step: h,
        horizon: 2.0,
        max_steps: 1_000_000,
        attractor_radius: 0.0,
        escape_radius: f64::INFINITY,
    }
    .check()
    .unwrap();
    let x0 = [1.7, -1.1];
    let r = rollout(sys, &x0, &params).unwrap();
    assert_eq!(r.outcome(), Outcome::Timeout);
    let t = *r.times().last().unwrap();
    assert!((t - 2.0).abs() < 1e-12, "{t}");
    let want = exact(sys.matrix(), sys.attractor(), &x0, t);
    let got = r.last().unwrap();
    DVec2::from_slice(got).distance(DVec2::from_slice(&want))
}

#[test]
fn rk4_global_error_is_fourth_order_against_the_matrix_exponential() {
    let sys = LinearDynamics::new(vec![-1.0, 2.0, -0.5, -1.5], vec![0.3, -0.2]).unwrap();
    let errors: Vec<f64> = [0.2, 0.1, 0.05, 0.025].iter().map(|&h| rk4_error(&sys, h)).collect();
    eprintln!("RK4 errors at T = 2 for h = 0.2, 0.1, 0.05, 0.025: {errors:?}");
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!((12.0..20.0).contains(&ratio), "errors {errors:?}, ratio {ratio}");
    }
    assert!(errors[3] < 1e-6, "{errors:?}");
}

#[test]
fn dopri5_meets_its_tolerance_with_few_steps() {
    let sys = LinearDynamics::new(vec![-1.0, 2.0, -0.5, -1.5], vec![0.3, -0.2]).unwrap();
    let params = RolloutParams {
        method: Method::Dopri5 { rtol: 1e-9, atol: 1e-9 },
        step: 1.0,
        horizon: 2.0,
        max_steps: 10_000,
        attractor_radius: 0.0,
        escape_radius: f64::INFINITY,
    }
    .check()
    .unwrap();
    let x0 = [1.7, -1.1];
    let r = rollout(&sys, &x0, &params).unwrap();
    assert_eq!(r.outcome(), Outcome::Timeout);
    let t = *r.times().last().unwrap();
    let want = exact(sys.matrix(), sys.attractor(), &x0, t);
    let got = r.last().unwrap();
    let err = DVec2::from_slice(got).distance(DVec2::from_slice(&want));
    assert!(err < 1e-7, "error {err}");
    assert!(r.len() < 200, "{} steps", r.len());
}

#[test]
fn failure_outcomes_are_reported() {
    let base = RolloutParams::default();
    let rep = test_fields::Repeller { c: [0.0, 0.0] };
    let p = RolloutParams { escape_radius: 100.0, ..base }.check().unwrap();
    assert_eq!(rollout(&rep, &[0.1, 0.0], &p).unwrap().outcome(), Outcome::Diverged);
    let dp = RolloutParams { method: Method::Dopri5 { rtol: 1e-6, atol: 1e-6 }, ..base }.check().unwrap();
    for p in [base.check().unwrap(), dp] {
        let r = rollout(&test_fields::Broken, &[1.0, 0.0], &p).unwrap();
        assert_eq!(r.outcome(), Outcome::NonFinite);
        assert_eq!(r.len(), 1);
    }
    let sys = LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap();
    let p = RolloutParams { horizon: 0.5, ..base }.check().unwrap();
    assert_eq!(rollout(&sys, &[1.0, 0.0], &p).unwrap().outcome(), Outcome::Timeout);
    let p = RolloutParams { max_steps: 7, ..base }.check().unwrap();
    let r = rollout(&sys, &[1.0, 0.0], &p).unwrap();
    assert_eq!((r.outcome(), r.len()), (Outcome::StepCap, 8));
    let r = rollout(&sys, &[0.0, 1e-4], &base.check().unwrap()).unwrap();
    assert_eq!((r.outcome(), r.len()), (Outcome::Reached, 1));
}

#[test]
fn large_steps_do_not_jump_over_the_attractor_ball() {
    // One Euler-like overshoot would cross the ball; the segment test still reports Reached.
    let sys = LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap();
    let p = RolloutParams { step: 1.9, attractor_radius: 0.05, ..RolloutParams::default() }.check().unwrap();
    let r = rollout(&sys, &[1.0, 0.01], &p).unwrap();
    assert_eq!(r.outcome(), Outcome::Reached);
}

#[test]
fn bad_inputs_are_errors() {
    let sys = LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap();
    let p = RolloutParams::default().check().unwrap();
    assert!(matches!(rollout(&sys, &[1.0], &p), Err(Error::DimensionMismatch { .. })));
    assert!(matches!(rollout(&sys, &[f64::NAN, 1.0], &p), Err(Error::NonFinite { .. })));
    let bad = [
        RolloutParams { step: 0.0, ..RolloutParams::default() },
        RolloutParams { horizon: f64::INFINITY, ..RolloutParams::default() },
        RolloutParams { max_steps: 0, ..RolloutParams::default() },
        RolloutParams { attractor_radius: -1.0, ..RolloutParams::default() },
        RolloutParams { escape_radius: 1e-4, ..RolloutParams::default() },
        RolloutParams { method: Method::Dopri5 { rtol: 0.0, atol: 1.0 }, ..RolloutParams::default() },
    ];
    for b in bad {
        assert!(matches!(b.check(), Err(Error::OutOfRange { .. })), "{b:?}");
    }
}

#[test]
fn rollout_into_reuses_buffers_and_matches_rollout() {
    let sys = PresetDynamics::new(Preset::Bend, [0.0, 0.0]).unwrap();
    let p = RolloutParams::default().check().unwrap();
    let mut buf = Rollout::empty(2);
    rollout_into(&sys, &[2.0, 2.0], &p, &mut buf).unwrap();
    rollout_into(&sys, &[1.0, -1.5], &p, &mut buf).unwrap();
    assert_eq!(buf, rollout(&sys, &[1.0, -1.5], &p).unwrap());
    // Against an independent oracle: a linear system's rollout follows x(t) = e^{-t} x0.
    let lin = LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap();
    rollout_into(&lin, &[0.8, -0.6], &p, &mut buf).unwrap();
    for (x, &t) in buf.points().chunks_exact(2).zip(buf.times()) {
        let e = (-t).exp();
        assert!((x[0] - 0.8 * e).abs() < 1e-4 && (x[1] + 0.6 * e).abs() < 1e-4, "x({t}) = {x:?}");
    }
}
